"""Static, self-contained HTML pages of the modes: meshcat's ``static_html`` of the scene with
the animation, plus the information box of ``info.info_box`` (title, scaling, timing, the colour
legend, spring shares and their colours, links); with several modes, an index page and one page
per mode beside it.

A page inlines meshcat's JavaScript and the scene as data: URLs, so it opens from a file with no
server and no network. Units in the text: Hz, ms, mm, m, % of the strain energy.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from ..report.files import atomic_write_text
from .info import info_box, page_title
from .model import ViewModel
from .scene import load_scene, show_mode
from .server import meshcat_server
from .shapes import DEFAULT_PERIOD_S, ModeView

if TYPE_CHECKING:
    import meshcat


def static_page(vis: meshcat.Visualizer, vm: ViewModel, view: ModeView, node_names: dict[str, str],
                period_s: float = DEFAULT_PERIOD_S, links: str = "") -> str:
    """A self-contained HTML page of one mode: meshcat's static_html + the information box.

    ``vis`` holds the scene of :func:`~bs_pin.viewer.scene.load_scene` (``node_names`` is what
    it returned); the mode is shown on it with a display period of ``period_s`` [s].
    """
    show_mode(vis, vm, view, node_names, period_s, legend_panel=False)
    page = vis.static_html().replace("<title>MeshCat</title>", f"<title>{html.escape(page_title(view))}</title>", 1)
    cut = page.rfind("</body>")
    return page[:cut] + info_box(vm.layout, view, period_s, links) + page[cut:]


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
