"""The error types a user of bs_pin can meet, one per kind of bad input.

Every error carries a message that names the field, the value and what is allowed, so the
command line can print it as it is (exit code 2) without a traceback.
"""

from __future__ import annotations


class BsPinError(Exception):
    """Base class of every error bs_pin raises on purpose."""


class FieldError(BsPinError):
    """One field of an input that is not valid: what every input error names.

    Attributes:
        field: Dotted name of the offending field, e.g. ``"nut.axial"``.
        value: The value that was given (or ``None`` when the field is missing).
        allowed: What would have been accepted.
        where: ``file:line`` where the value stands, when it comes from a file.
        shown: The value as the message shows it (default: its repr).
    """

    def __init__(self, field: str, value: object, allowed: str, where: str | None = None,
                 shown: str | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        self.where = where
        self.shown = shown
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}{field} = {shown if shown is not None else repr(value)}: {allowed}")


class ConfigError(FieldError):
    """A machine description (TOML or in-memory) that is not a valid machine."""


class MeasurementError(FieldError):
    """A measured-data file (modal table, sensors, shapes, FRFs) that cannot be read as one."""


class StrokeError(BsPinError):
    """A nut position outside the admissible travel ``[stroke.min, stroke.max]``."""

    def __init__(self, value: float, lo: float, hi: float, why: str = ""):
        self.value, self.lo, self.hi = value, lo, hi
        tail = f" ({why})" if why else ""
        super().__init__(f"stroke = {value!r} m: must lie in [{lo!r}, {hi!r}] m{tail}")


class WorkpieceError(BsPinError):
    """A workpiece that is not physical or does not sit on the table."""

    def __init__(self, field: str, value: object, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"workpiece {field} = {value!r}: {allowed}")


class ArgumentError(BsPinError, ValueError):
    """An argument of a library call outside what the call accepts (the Python API's
    counterpart of a bad command-line option). It is a ``ValueError`` too, as Python's own
    argument errors are.

    Attributes:
        field: The argument's name, e.g. ``"path"``.
        value: The value that was given.
        allowed: What would have been accepted.
    """

    def __init__(self, message: str, field: str, value: object, allowed: str):
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(message)


class UrdfError(BsPinError):
    """A URDF text that cannot be turned into a spring-mass model."""


class ImplausibleValue(UserWarning):
    """A machine value or result far outside what machine-tool feed axes have, let through on
    request (``plausibility="warn"``, ``bs-pin --allow-implausible``)."""


class ModelError(BsPinError):
    """A model that is well-formed but cannot be analysed as asked (e.g. a free direction)."""
