"""See the modes: a meshcat animation of one mode shape of the feed axis at a time.

The picture is built from the same URDF text the multibody path analyses, through its
Pinocchio model (without a Data: ~66 nv^3 bytes would rule out a refined screw): layout ->
``urdf.layout_to_urdf`` -> ``multibody.build_model`` -> the visuals
(``pin.buildGeomFromUrdfString``, VISUAL); the modes are those ``bs-pin modes`` reports (the
three-block screw through that URDF and Pinocchio, a refined one by the banded path, any N up
to 1000). Mode j is shown as the looping motion

    q(t) = q0 (+) a sin(2 pi t / T) phi_j   (each body: oMi(q0) exp6(a sin(2 pi t / T) phi_body)),

the exponential map of the twist a sin(2 pi t / T) phi_j on each body's free-flyer (not
q0 + v), with phi_j mass-normalised (phi^T M phi = 1, so a is in kg^0.5 m) and T the *display*
period (slow motion: a 140 Hz mode is shown at 0.5 Hz). The amplitude a is chosen so the largest
displacement, in the drawn motion, of any probe point of any body (cylinder end centres, box
corners) is ``fraction`` x the screw span; a given amplitude is used as it is. Each bushing is a
marker at its point, coloured by its share of the mode's strain energy,
1/2 (J_rel phi)^T diag(k) (J_rel phi) / (1/2 phi^T K phi): viridis (dark to light) up to the
largest share, light grey for none (below 0.005 %).

Modules, in dependency order (each imports only those before it):

- ``shapes``: pure functions over arrays and frozen dataclasses (:class:`ModeView`,
  ``SpringShare``): probe points, body motion, peak displacement, automatic amplitude, span,
  share colours, key frames and phase, camera framing, marker offsets, the printed share table.
  No Pinocchio, no meshcat.
- ``info``: :func:`info_box`, the HTML box over a page (title, scaling, colour legend, spring
  shares), the same for a static page and the live one. Pure text.
- ``model``: :class:`ViewModel` and :func:`build_view_model` (the Pinocchio model, the modes),
  :func:`mode_view` (one mode scaled, with its spring shares).
- ``scene``: the meshcat side: :func:`load_scene`, :func:`show_mode`, the animation clip, the
  colour-scale panel, camera and floor.
- ``server``: :func:`meshcat_server` (a server on 127.0.0.1 or a given one), :func:`run_live`
  (until Ctrl-C or SIGTERM, with the static page's information box over the live page through
  ``show_info``), :func:`can_open_browser`. The server process itself is ``serve``.
- ``pages``: self-contained static HTML: :func:`static_page`, :func:`write_pages` (one page,
  or an index page and one page per mode).

Units: m, kg, s, Hz, rad. Importing this package is cheap and starts nothing: the names below
are loaded from their module on first use (Pinocchio and meshcat come with ``model``, ``scene``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__all__ = ["DEFAULT_FRACTION", "DEFAULT_PERIOD_S", "ModeView", "ViewModel", "build_view_model",
           "can_open_browser", "load_scene", "meshcat_server", "mode_view", "run_live", "share_table",
           "show_mode", "static_page", "write_pages"]

# public name -> the module of this package that defines it
_HOME = {"DEFAULT_FRACTION": "shapes", "DEFAULT_PERIOD_S": "shapes", "ModeView": "shapes",
         "share_table": "shapes", "ViewModel": "model", "build_view_model": "model",
         "mode_view": "model", "load_scene": "scene", "show_mode": "scene",
         "meshcat_server": "server", "run_live": "server", "can_open_browser": "server",
         "static_page": "pages", "write_pages": "pages"}

if TYPE_CHECKING:
    from .model import ViewModel, build_view_model, mode_view
    from .pages import static_page, write_pages
    from .scene import load_scene, show_mode
    from .server import can_open_browser, meshcat_server, run_live
    from .shapes import DEFAULT_FRACTION, DEFAULT_PERIOD_S, ModeView, share_table


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use (PEP 562): Pinocchio and meshcat are
    imported only when something of theirs is asked for."""
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_HOME[name]}", __name__), name)
    globals()[name] = value  # once loaded, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
