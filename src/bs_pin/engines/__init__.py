"""The engines: independent builders of (M, K, g) -> :class:`bs_pin.modal.System`.

Each is a separate derivation on purpose, and the tests hold them to one answer:

- ``multibody``: the URDF text through Pinocchio (CRBA mass matrix, frame Jacobians for the
  bushings): generic for any URDF with ``bs_pin:bushing`` elements;
- ``lumped``: the paper's Lagrange equations written out by hand in numpy, from the layout;
- ``fe``: an OpenSees beam model of the screw (optional: ``pip install bs_pin[fe]``) that
  validates the idealisation itself;
- ``robots``: example-robot-data arms with joint bushings, and a Pinocchio-free finite
  difference reference (optional: ``pip install bs_pin[robots]``).

They may share the primitives of :mod:`bs_pin.model.rigid`, never a formula of the model.
"""
