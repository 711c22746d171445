"""bs_pin's version, from the installed package's metadata (one place for the facade and the faces)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    VERSION = version("bs_pin")
except PackageNotFoundError:  # run from a source tree that was never installed
    VERSION = "0+unknown"
