"""What the machine is, before any physics is solved:

- ``units``: quantities with units in machine files (pint), engineering units to read;
- ``catalogue``: catalogue values -> model values (nut, bearing sets, guides), critical speed;
- ``machine``: the machine file -> a typed, validated, frozen :class:`~bs_pin.model.machine.Machine`;
- ``rigid``: rigid-body primitives every engine may share;
- ``layout``: machine + configuration -> bodies and springs (the one place that knows where they are);
- ``urdf``: layout <-> URDF text with ``bs_pin:bushing`` elements.
"""
