"""The information box over a mode's page, as HTML text: title, configuration, scaling, timing,
the colour legend (the zero colour and the scale) and the table of spring shares.

One function, :func:`info_box`, builds it for both faces: a static page appends it to meshcat's
``static_html``, the live server shows it over its scene (``serve``); :func:`page_title` is the
title of both. Pure: a
:class:`~bs_pin.model.layout.Layout` and a :class:`~bs_pin.viewer.shapes.ModeView` in, a string out.
Units in the text: Hz, ms, mm, m, % of the strain energy.
"""

from __future__ import annotations

import html

from ..model.layout import Layout
from .shapes import (
    DEFAULT_PERIOD_S,
    SCALE_STOPS,
    ZERO_RGB,
    ZERO_SHARE,
    ModeView,
    rgb_hex,
)

BOX_ID = "bs-pin-info"  # the element id of the box, which a live page replaces as modes change

OPEN_SHARES_MAX = 24  # more springs (a refined screw's segments): the list starts folded, the scene visible


def page_title(view: ModeView) -> str:
    """The browser's title of a mode's page (the tab, the window)."""
    return f"bs_pin {view.title()}"


def timing_text(view: ModeView, period_s: float) -> str:
    """How the display period [s] relates to the real one (a rigid mode has none)."""
    if view.rigid or view.frequency_hz <= 0.0:
        return f"a rigid-body mode (0 Hz), shown with a period of {period_s:g} s"
    return f"slow motion: one period shown in {period_s:g} s (the real one is " \
           f"{1e3 / view.frequency_hz:.3g} ms)"


def legend_html(view: ModeView) -> str:
    """The colour legend: the zero colour's swatch, then the scale bar with its ticks [%]."""
    gradient = ", ".join(f"{rgb_hex(c)} {100 * s:g}%" for s, c in SCALE_STOPS)
    ticks = "".join(f"<span>{100 * s * view.scale_max:.3g} %</span>" for s in (0.0, 0.5, 1.0))
    zero = rgb_hex(ZERO_RGB)
    return f"""<div class="bs-pin-legend">
<div class="bs-pin-zero"><span class="sw" style="background:{zero}"></span>none</div>
<div class="bs-pin-bar"><div id="bs-pin-scale" style="background: linear-gradient(to right, {gradient})"></div>
<div class="bs-pin-ticks">{ticks}</div></div>
</div>
<div>none: below {100 * ZERO_SHARE:g} % of the strain energy; the scale runs from 0 to the largest share</div>"""


def info_box(layout: Layout, view: ModeView, period_s: float = DEFAULT_PERIOD_S, links: str = "") -> str:
    """The box (a <style> and a <div id="bs-pin-info">) for mode ``view`` of ``layout``, shown
    with a display period of ``period_s`` [s]; ``links`` is HTML put at its foot."""
    wp = layout.workpiece
    work = f"workpiece {wp.mass:g} kg at ({wp.at[0]:g}, {wp.at[1]:g}) m" if wp else "no workpiece"
    rows = "".join(
        f'<tr><td><span class="sw" style="background:{rgb_hex(s.rgb)}"></span>{html.escape(s.name)}</td>'
        f"<td>{html.escape(s.kind)}</td><td class=n>{100 * s.share:.2f} %</td></tr>" for s in view.shares)
    return f"""
<style>
#{BOX_ID} {{position: absolute; left: 8px; top: 8px; max-width: 27em; padding: 4px 8px;
  background: rgba(255,255,255,0.85); font: 11px sans-serif; color: #111; border-radius: 4px}}
#{BOX_ID} h1 {{font-size: 14px; margin: 2px 0 4px}} #{BOX_ID} table {{border-collapse: collapse}}
#{BOX_ID} td {{padding: 0 6px 0 0}} #{BOX_ID} td.n {{text-align: right}}
#{BOX_ID} .sw {{display: inline-block; width: 10px; height: 10px; margin-right: 4px; border: 1px solid #444;
  vertical-align: middle}}
#{BOX_ID} .bs-pin-legend {{display: flex; align-items: flex-start; gap: 10px; margin: 4px 0 2px}}
#{BOX_ID} .bs-pin-zero {{white-space: nowrap; line-height: 12px}}
#{BOX_ID} .bs-pin-bar {{flex: 1}}
#{BOX_ID} .bs-pin-ticks {{display: flex; justify-content: space-between}}
#bs-pin-scale {{height: 10px; border: 1px solid #444}}
</style>
<div id="{BOX_ID}">
<h1>{html.escape(view.title())}</h1>
<div>{html.escape(layout.machine_name)}, stroke {layout.stroke:g} m, {html.escape(layout.support)}, {html.escape(work)}</div>
<div>{html.escape(view.amplitude_text())}</div>
<div>{html.escape(timing_text(view, period_s))}</div>
<div>springs, coloured by their share of the mode's strain energy:</div>
{legend_html(view)}
<details{" open" if len(view.shares) <= OPEN_SHARES_MAX else ""}><summary>spring shares ({len(view.shares)})</summary><table>{rows}</table></details>
<div>{links}</div>
</div>
"""
