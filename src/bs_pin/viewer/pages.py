"""Static, self-contained HTML pages of the modes: meshcat's ``static_html`` of the scene with
the animation, plus an information box (title, scaling, timing, spring shares and their
colours, links); with several modes, an index page and one page per mode beside it.

A page inlines meshcat's JavaScript and the scene as data: URLs, so it opens from a file with no
server and no network. Units in the text: Hz, ms, mm, m, % of the strain energy.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from ..io_files import atomic_write_text
from .model import ViewModel
from .scene import load_scene, show_mode
from .server import meshcat_server
from .shapes import DEFAULT_PERIOD_S, SCALE_STOPS, ModeView, rgb_hex

if TYPE_CHECKING:
    import meshcat


def _timing_text(view: ModeView, period_s: float) -> str:
    """How the display period [s] relates to the real one (a rigid mode has none)."""
    if view.rigid or view.frequency_hz <= 0.0:
        return f"a rigid-body mode (0 Hz), shown with a period of {period_s:g} s"
    return f"slow motion: one period shown in {period_s:g} s (the real one is " \
           f"{1e3 / view.frequency_hz:.3g} ms)"


def _overlay(vm: ViewModel, view: ModeView, period_s: float, links: str) -> str:
    """The HTML box over a static page: title, scaling, springs with their colours, links."""
    wp = vm.layout.workpiece
    work = f"workpiece {wp.mass:g} kg at ({wp.at[0]:g}, {wp.at[1]:g}) m" if wp else "no workpiece"
    rows = "".join(
        f'<tr><td><span class="sw" style="background:{rgb_hex(s.rgb)}"></span>{html.escape(s.name)}</td>'
        f"<td>{html.escape(s.kind)}</td><td class=n>{100 * s.share:.2f} %</td></tr>" for s in view.shares)
    gradient = ", ".join(f"{rgb_hex(c)} {100 * s:g}%" for s, c in SCALE_STOPS)
    ticks = "".join(f"<span>{100 * s * view.scale_max:.3g} %</span>" for s in (0.0, 0.5, 1.0))
    return f"""
<style>
#bs-pin-info {{position: absolute; left: 8px; top: 8px; max-width: 27em; padding: 4px 8px;
  background: rgba(255,255,255,0.85); font: 11px sans-serif; color: #111; border-radius: 4px}}
#bs-pin-info h1 {{font-size: 14px; margin: 2px 0 4px}} #bs-pin-info table {{border-collapse: collapse}}
#bs-pin-info td {{padding: 0 6px 0 0}} #bs-pin-info td.n {{text-align: right}}
#bs-pin-info .sw {{display: inline-block; width: 10px; height: 10px; margin-right: 4px; border: 1px solid #444}}
#bs-pin-scale {{height: 10px; margin: 4px 0 0; border: 1px solid #444; background: linear-gradient(to right, {gradient})}}
</style>
<div id="bs-pin-info">
<h1>{html.escape(view.title())}</h1>
<div>{html.escape(vm.layout.machine_name)}, stroke {vm.layout.stroke:g} m, {html.escape(vm.layout.support)}, {html.escape(work)}</div>
<div>{html.escape(view.amplitude_text())}</div>
<div>{html.escape(_timing_text(view, period_s))}</div>
<div>springs, coloured by their share of the mode's strain energy (scale up to the largest):</div>
<div id="bs-pin-scale"></div><div style="display:flex; justify-content:space-between">{ticks}</div>
<details open><summary>spring shares</summary><table>{rows}</table></details>
<div>{links}</div>
</div>
"""


def static_page(vis: meshcat.Visualizer, vm: ViewModel, view: ModeView, node_names: dict[str, str],
                period_s: float = DEFAULT_PERIOD_S, links: str = "") -> str:
    """A self-contained HTML page of one mode: meshcat's static_html + the information box.

    ``vis`` holds the scene of :func:`~bs_pin.viewer.scene.load_scene` (``node_names`` is what
    it returned); the mode is shown on it with a display period of ``period_s`` [s].
    """
    show_mode(vis, vm, view, node_names, period_s, legend_panel=False)
    page = vis.static_html()
    cut = page.rfind("</body>")
    return page[:cut] + _overlay(vm, view, period_s, links) + page[cut:]


def page_names(html_path: Path, indices: Sequence[int]) -> dict[int, Path]:
    """One page per mode beside the index page: ``<stem>-mode-<NN>.html``."""
    return {j: html_path.with_name(f"{html_path.stem}-mode-{j + 1:02d}.html") for j in indices}


def index_page(vm: ViewModel, views: Sequence[ModeView], pages: dict[int, Path]) -> str:
    """The page linking one static page per mode, with frequency and kind."""
    rows = "".join(
        f'<tr><td>{v.index + 1}</td><td><a href="{html.escape(pages[v.index].name)}">{v.frequency_hz:.2f} Hz</a></td>'
        f"<td>{html.escape(v.kind)}{' (rigid)' if v.rigid else ''}</td><td>{'feed mode' if v.feed else ''}</td></tr>"
        for v in views)
    layout = vm.layout
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>bs_pin modes: {html.escape(layout.machine_name)}</title>
<style>body {{font: 14px sans-serif; margin: 2em}} td, th {{padding: 2px 12px 2px 0; text-align: left}}</style>
</head><body>
<h1>Mode shapes of {html.escape(layout.machine_name)}</h1>
<p>stroke {layout.stroke:g} m, {html.escape(layout.support)}. Each page animates one mode
(slow motion) and colours the springs by their share of its strain energy.</p>
<table><tr><th>#</th><th>frequency</th><th>kind</th><th></th></tr>{rows}</table>
</body></html>
"""


def _nav_links(views: Sequence[ModeView], pages: dict[int, Path], at: int, index_name: str) -> str:
    """The links of mode page ``at``: the index, the previous and the next mode page."""
    parts = [f'<a href="{html.escape(index_name)}">all modes</a>']
    if at > 0:
        parts.append(f'<a href="{html.escape(pages[views[at - 1].index].name)}">previous</a>')
    if at + 1 < len(views):
        parts.append(f'<a href="{html.escape(pages[views[at + 1].index].name)}">next</a>')
    return " | ".join(parts)


def write_pages(vm: ViewModel, views: Sequence[ModeView], html_path: str | Path, all_modes: bool,
                period_s: float = DEFAULT_PERIOD_S, zmq_url: str | None = None) -> list[Path]:
    """Write the static page of one mode to ``html_path``, or with ``all_modes`` an index page
    there and one page per mode beside it. Returns the files written (the index first).

    The scene is drawn on a meshcat server (a new one on 127.0.0.1, or the one at ``zmq_url``);
    a page needs none once written.
    """
    html_path = Path(html_path)
    with meshcat_server(zmq_url) as vis:
        names = load_scene(vis, vm)
        if not all_modes:
            return [atomic_write_text(html_path, static_page(vis, vm, views[0], names, period_s))]
        pages = page_names(html_path, [v.index for v in views])
        written = [atomic_write_text(html_path, index_page(vm, views, pages))]
        for at, view in enumerate(views):
            links = _nav_links(views, pages, at, html_path.name)
            written.append(atomic_write_text(pages[view.index],
                                             static_page(vis, vm, view, names, period_s, links)))
    return written
