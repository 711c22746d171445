"""The mode viewer: what the animation moves, what the browser shows, and the command line.

(a) The exported animation, read back from the static page, moves every body by exactly the
    twist a sin(2 pi t / T) phi_body (pin.integrate is the exponential map), and the amplitude
    rule holds on the drawn geometry; the table is see-through, the screw opaque.
(b) Headless Chromium draws the static page offline: machine colours present, two instants differ,
    the screw shows through the table.
(c) The live meshcat server on 127.0.0.1 serves the same scene to headless Chromium, with the
    static page's information box (title, legend, spring table).
(d) Bad input through the command line ends with exit code 2.

Browser tests need /usr/bin/chromium and /usr/bin/chromedriver (Debian chromium, chromium-driver)
and the selenium package. Set BS_PIN_VIEWER_SCREENSHOT=docs/viewer-screenshot.png to save the
static page's screenshot there.
"""

from __future__ import annotations

import base64
import io
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from bs_pin import viewer
from bs_pin.cli import main as cli
from bs_pin.cli.view import select_modes
from bs_pin.errors import BsPinError
from bs_pin.model.layout import (
    NUT_RGBA,
    SCREW_RGBA,
    TABLE_RGBA,
    WORKPIECE_RGBA,
    Workpiece,
    build_layout,
)
from bs_pin.model.machine import reference_machine
from bs_pin.viewer import scene, shapes

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--window-size=1200,800"]
needs_chromium = pytest.mark.skipif(not CHROMIUM.exists(),
                                    reason="/usr/bin/chromium is missing (Debian package chromium)")
STROKE = 0.9
# XML namespace names appear in three.js as identifiers; nothing fetches them
NAMESPACE_URIS = {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def vm() -> viewer.ViewModel:
    return viewer.build_view_model(build_layout(reference_machine(), STROKE))


@pytest.fixture(scope="module")
def feed_page(vm, tmp_path_factory) -> tuple[Path, viewer.ModeView]:
    """The static page of the feed mode, written by the library (a meshcat server is started)."""
    view = viewer.mode_view(vm, vm.analysis.feed_mode)
    path = tmp_path_factory.mktemp("view") / "feed.html"
    assert viewer.write_pages(vm, [view], path, all_modes=False) == [path]
    return path, view


def page_commands(page: str) -> list[dict]:
    """The meshcat commands embedded in a static page (msgpack in base64 data: URLs)."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', page)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def track_poses(clip: dict) -> tuple[list[int], list[pin.SE3]]:
    """(key frames, poses) of one node's clip: its ``.position`` and ``.quaternion`` tracks."""
    tracks = {t["name"]: t["keys"] for t in clip["tracks"]}
    frames = [key["time"] for key in tracks[".position"]]
    assert frames == [key["time"] for key in tracks[".quaternion"]]
    poses = []
    for p, q in zip(tracks[".position"], tracks[".quaternion"]):
        x, y, z, w = q["value"]  # three.js order
        poses.append(pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.asarray(p["value"], dtype=float)))
    return frames, poses


# ------------------------------------------------------------- (a) the animation data
@pytest.mark.slow
def test_page_animation_moves_each_body_by_its_mode_shape(vm, feed_page):
    path, view = feed_page
    page = path.read_text(encoding="utf-8")
    animations = [c for c in page_commands(page) if c["type"] == "set_animation"]
    assert len(animations) == 1
    clips = {a["path"]: a["clip"] for a in animations[0]["animations"]}
    model, labels = vm.model, vm.analysis.system.labels
    # an independent geometry model from the same URDF text: the placements of visuals on bodies
    geometry = pin.buildGeomFromUrdfString(model, vm.urdf_text, pin.GeometryType.VISUAL)
    checked = set()
    for obj in geometry.geometryObjects:
        node = f"/meshcat/{scene.ROOT}/visuals/{obj.name}"
        if node not in clips:  # the URDF's fixed-colour markers are replaced by energy markers
            continue
        body = labels[model.joints[obj.parentJoint].idx_v][0]
        frames, poses = track_poses(clips[node])
        fps, period = clips[node]["fps"], (frames[-1] - frames[0]) / clips[node]["fps"]
        assert period == pytest.approx(viewer.DEFAULT_PERIOD_S)
        joint_poses = [m * obj.placement.inverse() for m in poses]  # world pose of the body frame
        np.testing.assert_allclose(joint_poses[0].translation,
                                   vm.layout.body(body).reference_world, atol=1e-12)
        phi = np.concatenate(shapes.body_motion(labels, view.shape, body))
        u, theta = view.amplitude * phi[:3], view.amplitude * phi[3:]
        for k, m in zip(frames, joint_poses):
            s = np.sin(2 * np.pi * k / (fps * period))
            # pin.integrate of a free-flyer is M0 exp6(v): the pose is exactly that of the twist
            # s a phi_body (linear, angular; world axes at rest). The screw turns by whole radians
            # in the lead-coupled feed mode, so poses are compared, not log6 (it wraps at pi).
            expected = joint_poses[0] * pin.exp6(pin.Motion(s * u, s * theta))
            scale = np.linalg.norm(u) + 1e-300
            np.testing.assert_allclose(m.translation - joint_poses[0].translation,
                                       expected.translation - joint_poses[0].translation,
                                       rtol=1e-6, atol=1e-9 * scale)
            np.testing.assert_allclose(m.rotation, expected.rotation, rtol=1e-6, atol=1e-9)
            if np.linalg.norm(s * theta) < 1.0:  # below the branch cut: the twist itself
                np.testing.assert_allclose(pin.log6(joint_poses[0].inverse() * m).vector,
                                           s * np.concatenate([u, theta]), rtol=1e-6,
                                           atol=1e-9 * np.abs(np.concatenate([u, theta])).max())
            # the translation itself is s a u up to the exponential map's coupling term:
            # |V(w) - E| <= |w|/2 + |w|^2/6 for a rotation vector w
            shift, w = m.translation - joint_poses[0].translation, np.linalg.norm(s * theta)
            assert np.linalg.norm(shift - s * u) <= (w / 2 + w**2 / 6) * np.linalg.norm(s * u) + 1e-12
        checked.add(body)
    assert checked == {b.name for b in vm.layout.bodies}


def test_amplitude_rule_on_the_drawn_geometry(vm, feed_page):
    """Over the drawn period, the largest displacement of the drawn solids' box corners and
    cylinder end centres is 5 % of the span."""
    path, view = feed_page
    clips = {a["path"]: a["clip"] for c in page_commands(path.read_text(encoding="utf-8"))
             if c["type"] == "set_animation" for a in c["animations"]}
    peak = 0.0
    for obj in vm.visual_model.geometryObjects:
        frames, poses = track_poses(clips[f"/meshcat/{scene.ROOT}/visuals/{obj.name}"])
        geom = obj.geometry
        if type(geom).__name__ == "Box":
            half = np.asarray(geom.halfSide)
            corners = [half * (sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        else:  # a cylinder along its local z: the centres of its two ends
            corners = [np.array([0.0, 0.0, z]) for z in (-geom.halfLength, geom.halfLength)]
        rest = poses[frames.index(0)]
        for moved in poses:
            peak = max(peak, max(np.linalg.norm(moved.act(c) - rest.act(c)) for c in corners))
    span = reference_machine().screw.span
    assert view.peak_displacement_m == pytest.approx(viewer.DEFAULT_FRACTION * span, rel=1e-12)
    assert peak == pytest.approx(viewer.DEFAULT_FRACTION * span, rel=1e-9)


def test_given_amplitude_is_the_factor_on_the_mass_normalised_shape(vm):
    auto = viewer.mode_view(vm, 0)
    given = viewer.mode_view(vm, 0, amplitude=0.25)
    assert given.amplitude == 0.25 and given.amplitude_given and not auto.amplitude_given
    assert given.peak_displacement_m == pytest.approx(
        shapes.peak_displacement(vm.layout, vm.analysis.system.labels, auto.shape, 0.25), rel=1e-15)
    assert "given: --amplitude" in given.amplitude_text()
    np.testing.assert_allclose(auto.shape @ vm.analysis.system.mass @ auto.shape, 1.0, rtol=1e-10)


def test_share_table_prints_each_spring_with_its_colour(vm):
    """The printed table has a row per spring, in the layout's order, with the share [%] and the
    marker colour. (The shares themselves are checked against independently computed strain
    energies in tests/viewer/test_viewer_energy.py, the colours by their look in test_viewer_colours.py.)"""
    for j in range(6):
        view = viewer.mode_view(vm, j)
        table = viewer.share_table(view).splitlines()
        assert [row.split()[0] for row in table[1:len(view.shares) + 1]] == [b.name for b in vm.layout.bushings]
        for s, row in zip(view.shares, table[1:]):
            assert re.fullmatch(rf"{s.name}\s+{s.kind}\s+{100 * s.share:.2f}%\s+{shapes.rgb_hex(s.rgb)}", row)


@pytest.mark.slow
def test_index_page_links_one_page_per_mode(vm, tmp_path):
    views = [viewer.mode_view(vm, j) for j in range(3)]
    written = viewer.write_pages(vm, views, tmp_path / "modes.html", all_modes=True)
    assert [p.name for p in written] == ["modes.html", "modes-mode-01.html", "modes-mode-02.html",
                                         "modes-mode-03.html"]
    index = written[0].read_text(encoding="utf-8")
    for view, page in zip(views, written[1:]):
        assert f'href="{page.name}"' in index and f"{view.frequency_hz:.2f} Hz" in index
        assert view.title() in page.read_text(encoding="utf-8")
    assert 'href="modes-mode-02.html">next' in written[1].read_text(encoding="utf-8")


def test_static_page_fetches_nothing_from_the_network(feed_page):
    page = feed_page[0].read_text(encoding="utf-8")
    assert set(re.findall(r"https?://[^\s\"'<>()]+", page)) <= NAMESPACE_URIS
    assert not re.search(r"""(?:src|href)\s*=\s*["']?(?:https?:)?//""", page)
    assert "viewer.connect(" not in page  # no websocket to a server either


def page_objects(page: str) -> dict[str, dict]:
    """meshcat node -> the object of its last set_object command in a static page."""
    return {c["path"]: c["object"] for c in page_commands(page) if c["type"] == "set_object"}


def body_kinds(vm) -> dict[str, str]:
    """Pinocchio geometry name -> the kind of the body it is drawn on."""
    model, labels = vm.model, vm.analysis.system.labels
    kinds = {b.name: b.kind for b in vm.layout.bodies}
    return {obj.name: kinds[labels[model.joints[obj.parentJoint].idx_v][0]]
            for obj in vm.visual_model.geometryObjects}


def test_the_table_is_see_through_and_the_screw_opaque(vm, feed_page):
    """The table's material is transparent with opacity 0.35, the screw segments' and the nut's
    opaque; the spring markers come after the table in three.js's render order, so that a marker
    under the table keeps its colour."""
    objects = page_objects(feed_page[0].read_text(encoding="utf-8"))
    kinds = body_kinds(vm)
    assert sorted(kinds.values()).count("screw") == 3 and "table" in kinds.values()
    for name, kind in kinds.items():
        (material,) = objects[f"/meshcat/{scene.ROOT}/visuals/{name}"]["materials"]
        if kind == "table":
            assert material["transparent"] is True and material["opacity"] == pytest.approx(0.35), name
        else:
            assert not material.get("transparent") and material["opacity"] == 1.0, name
    table_order = objects[f"/meshcat/{scene.ROOT}/visuals/table_0"]["object"].get("renderOrder", 0)
    for b in vm.layout.bushings:
        marker = objects[f"/meshcat/{scene.ROOT}/springs/{b.name}"]
        assert marker["object"]["renderOrder"] > table_order, b.name
        assert marker["materials"][0]["depthTest"] is False


def test_the_workpiece_is_see_through_too():
    """The workpiece sits on the table and can hide the screw from above: drawn like the table."""
    layout = build_layout(reference_machine(), 0.5, workpiece=Workpiece(40.0, (0.1, 0.05), 0.15))
    vm = viewer.build_view_model(layout)
    colours = {obj.name: tuple(obj.meshColor) for obj in vm.visual_model.geometryObjects}
    assert colours["workpiece_0"] == pytest.approx(WORKPIECE_RGBA[:3] + (0.35,))
    assert colours["table_0"] == pytest.approx(TABLE_RGBA[:3] + (0.35,))
    assert colours["screw_nut_0"] == pytest.approx(NUT_RGBA)
    assert colours["screw_left_0"] == pytest.approx(SCREW_RGBA)


# ---------------------------------------------------------------------- browser helpers
def chrome(tmp_path: Path):
    """A headless Chromium driven by chromedriver, with a fresh profile."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = str(CHROMIUM)
    for flag in CHROMIUM_FLAGS + [f"--user-data-dir={tmp_path / 'chromium-profile'}"]:
        options.add_argument(flag)
    return webdriver.Chrome(options=options, service=Service(str(CHROMEDRIVER)))


def wait_for_animation(driver, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    script = ("return (typeof viewer !== 'undefined' && viewer.animator) ? "
              "viewer.animator.actions.length : -1")
    while driver.execute_script(script) <= 0:
        assert time.monotonic() < deadline, "the page never loaded its animation"
        time.sleep(0.1)


def screenshot_at(driver, t_s: float) -> np.ndarray:
    """RGB pixels of the page with the animation held at time ``t_s`` [s]."""
    from PIL import Image

    driver.execute_script(f"viewer.animator.pause(); viewer.animator.seek({t_s});")
    time.sleep(0.4)  # a few animation frames: the seek is rendered
    return np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB"))


def colour_pixels(image: np.ndarray, rgba, mask: np.ndarray | None = None) -> int:
    """Pixels that are the colour ``rgba`` under some shading: p = k c, 0.6 <= k <= 1.3, within
    5/255 per pixel. Neutral greys never match the screw's bluish grey this way (residual
    >= 0.085 x grey level), so background, floor lines and text do not count."""
    c = np.asarray(rgba[:3]) * 255.0
    p = image.astype(float)
    k = (p @ c) / (c @ c)
    residual = np.linalg.norm(p - k[..., None] * c, axis=-1)
    hits = (residual < 5.0) & (k >= 0.6) & (k <= 1.3)
    if mask is not None:
        hits &= mask
    return int(hits.sum())


def outside_info_box(driver, shape) -> np.ndarray:
    """Mask of the pixels not under the page's information box (its text is grey)."""
    mask = np.ones(shape[:2], dtype=bool)
    rect = driver.execute_script(
        "var e = document.getElementById('bs-pin-info'); if (!e) return null;"
        "var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom];")
    if rect:
        x0, y0, x1, y1 = (int(round(v)) for v in rect)
        mask[max(y0, 0):y1 + 1, max(x0, 0):x1 + 1] = False
    return mask


def tinted_pixels(image: np.ndarray, rgba, mask: np.ndarray | None = None) -> int:
    """Pixels of a see-through solid of colour ``rgba`` over a neutral background: p = k c + g w
    (w white, k >= 0.15, g >= 0) within 5/255, as alpha blending over grey gives. A neutral grey
    alone (k = 0) does not count; the pure colour (g = 0) does."""
    basis = np.stack([np.asarray(rgba[:3]) * 255.0, np.full(3, 255.0)], axis=1)
    p = image.reshape(-1, 3).astype(float)
    (k, g), *_ = np.linalg.lstsq(basis, p.T, rcond=None)
    residual = np.linalg.norm(p.T - basis @ np.stack([k, g]), axis=0)
    hits = ((residual < 5.0) & (k >= 0.15) & (g >= -0.02)).reshape(image.shape[:2])
    if mask is not None:
        hits &= mask
    return int(hits.sum())


def assert_machine_drawn(image: np.ndarray, mask: np.ndarray) -> None:
    assert image.shape[0] > 300 and image.shape[1] > 400
    distinct = len(np.unique(image.reshape(-1, 3), axis=0))
    assert distinct > 50, f"a blank page ({distinct} colours)"
    screw, table = colour_pixels(image, SCREW_RGBA, mask), tinted_pixels(image, TABLE_RGBA, mask)
    assert screw > 300, f"screw grey: {screw} pixels"
    assert table > 5000, f"table blue: {table} pixels"


# ---------------------------------------------------------------- (b) the static page
@pytest.mark.slow
@needs_chromium
def test_static_page_in_headless_chromium_offline(feed_page, tmp_path):
    path, view = feed_page
    driver = chrome(tmp_path)
    try:
        driver.execute_cdp_cmd("Network.enable", {})
        driver.execute_cdp_cmd("Network.emulateNetworkConditions",
                               {"offline": True, "latency": 0, "downloadThroughput": -1,
                                "uploadThroughput": -1})
        driver.get(path.resolve().as_uri())
        wait_for_animation(driver)
        # it plays by itself: the animation clock advances
        assert driver.execute_script("return viewer.animator.playing")
        t0 = driver.execute_script("return viewer.animator.time")
        time.sleep(0.5)
        assert driver.execute_script("return viewer.animator.time") != t0
        period = viewer.DEFAULT_PERIOD_S
        first, second = screenshot_at(driver, period / 4), screenshot_at(driver, 3 * period / 4)
        mask = outside_info_box(driver, first.shape)
        fetched = driver.execute_script(
            "return performance.getEntriesByType('resource').map(e => e.name)")
    finally:
        driver.quit()
    assert all(not name.startswith(("http:", "https:", "ws:", "wss:")) for name in fetched), fetched
    assert_machine_drawn(first, mask)
    assert_machine_drawn(second, mask)
    changed = np.abs(first.astype(int) - second.astype(int)).sum(axis=-1) > 30
    assert changed.sum() > 2000, f"the two instants look the same ({changed.sum()} pixels changed)"
    target = os.environ.get("BS_PIN_VIEWER_SCREENSHOT")
    if target:
        from PIL import Image

        Image.fromarray(first).save(target)


def set_visible(driver, names, visible: bool) -> None:
    """Show or hide meshcat's nodes of these Pinocchio geometries in the page."""
    for name in names:
        driver.execute_script(f"viewer.set_property(['meshcat', '{scene.ROOT}', 'visuals', '{name}'], "
                              f"'visible', {'true' if visible else 'false'}); viewer.set_dirty();")


@pytest.mark.slow
@needs_chromium
def test_the_screw_shows_through_the_table(vm, feed_page, tmp_path):
    """Hiding the screw changes pixels inside the table's outline: the screw under the table is
    seen through it. Pixels that change both when the screw is hidden and when the table is hidden
    are where the screw shows through the table (an opaque table leaves next to none)."""
    kinds = body_kinds(vm)
    screw = [n for n, k in kinds.items() if k == "screw"]
    table = [n for n, k in kinds.items() if k == "table"]
    driver = chrome(tmp_path)
    try:
        driver.get(feed_page[0].resolve().as_uri())
        wait_for_animation(driver)
        everything = screenshot_at(driver, 0.0)  # at rest
        mask = outside_info_box(driver, everything.shape)
        set_visible(driver, screw, False)
        no_screw = screenshot_at(driver, 0.0)
        set_visible(driver, screw, True)
        set_visible(driver, table, False)
        no_table = screenshot_at(driver, 0.0)
    finally:
        driver.quit()

    def changed(a, b):
        return (np.abs(a.astype(int) - b.astype(int)).sum(axis=-1) > 30) & mask

    screw_px, table_px = changed(everything, no_screw), changed(everything, no_table)
    assert screw_px.sum() > 1000 and table_px.sum() > 20000, (screw_px.sum(), table_px.sum())
    through = (screw_px & table_px).sum()
    assert through > 1500, f"only {through} pixels of the screw show through the table"


# --------------------------------------------------------------------- (c) the live server
@pytest.mark.slow
@needs_chromium
def test_live_server_in_headless_chromium(vm, tmp_path):
    view = viewer.mode_view(vm, vm.analysis.feed_mode)
    with viewer.meshcat_server() as vis:
        server = vis.window.server_proc
        assert vis.url().startswith("http://127.0.0.1:")
        names = viewer.load_scene(vis, vm)
        viewer.show_mode(vis, vm, view, names)
        driver = chrome(tmp_path)
        try:
            driver.get(vis.url())
            wait_for_animation(driver)
            image = screenshot_at(driver, viewer.DEFAULT_PERIOD_S / 4)
        finally:
            driver.quit()
    assert server.poll() is not None, "the meshcat server outlived its context"
    assert_machine_drawn(image, np.ones(image.shape[:2], dtype=bool))


def box_of(driver, timeout_s: float = 20.0) -> dict:
    """What the page shows in its information box: title, text, spring rows, legend colours."""
    deadline = time.monotonic() + timeout_s
    while not driver.execute_script("return !!document.getElementById('bs-pin-info')"):
        assert time.monotonic() < deadline, "the page never showed its information box"
        time.sleep(0.1)
    return driver.execute_script("""
        var box = document.getElementById('bs-pin-info');
        var rows = Array.from(box.querySelectorAll('table tr')).map(
            tr => Array.from(tr.cells).map(td => td.innerText.trim()));
        var swatches = Array.from(box.querySelectorAll('table .sw')).map(
            e => getComputedStyle(e).backgroundColor);
        return {doc_title: document.title, h1: box.querySelector('h1').innerText, text: box.innerText,
                rows: rows, swatches: swatches,
                zero: getComputedStyle(box.querySelector('.bs-pin-zero .sw')).backgroundColor,
                scale: getComputedStyle(document.getElementById('bs-pin-scale')).backgroundImage,
                scale_width: document.getElementById('bs-pin-scale').getBoundingClientRect().width};""")


def css_rgb(rgb) -> str:
    return "rgb({}, {}, {})".format(*(round(255 * c) for c in rgb))


@pytest.mark.slow
@needs_chromium
def test_the_live_page_has_the_static_pages_title_legend_and_table(vm, feed_page, tmp_path):
    """``run_live`` on a server: the page at its URL shows the box of the static page of the same
    mode, word for word: the title, the legend (zero swatch, scale) and a row per spring."""
    path, view = feed_page
    with viewer.meshcat_server() as vis:
        assert viewer.run_live(vm, [view], vis.window.zmq_url, duration_s=0.3, say=lambda s: None) == 0
        driver = chrome(tmp_path)
        try:
            driver.get(vis.url())
            wait_for_animation(driver)
            live = box_of(driver)
            driver.get(path.resolve().as_uri())
            static = box_of(driver)
        finally:
            driver.quit()
    assert live == static
    assert live["doc_title"] == f"bs_pin {view.title()}" and live["h1"] == view.title()
    assert live["rows"] == [[s.name, s.kind, f"{100 * s.share:.2f} %"] for s in view.shares]
    assert live["swatches"] == [css_rgb(s.rgb) for s in view.shares]
    assert live["zero"] == css_rgb(shapes.ZERO_RGB)
    assert live["scale"].startswith("linear-gradient") and live["scale_width"] > 100
    assert css_rgb(shapes.SCALE_STOPS[0][1]) in live["scale"] and css_rgb(shapes.SCALE_STOPS[-1][1]) in live["scale"]
    assert "none" in live["text"] and f"{100 * view.scale_max:.3g} %" in live["text"]


def test_the_live_box_is_the_static_pages_box(vm):
    """The server serves exactly ``info.info_box`` of the mode shown, a new version per mode."""
    import json

    from bs_pin.viewer import info
    from bs_pin.viewer.server import show_info

    views = [viewer.mode_view(vm, j) for j in (0, vm.analysis.feed_mode)]
    with viewer.meshcat_server() as vis:
        url = vis.url().replace("/static/", "/bs-pin/info")
        assert json.loads(urllib.request.urlopen(url, timeout=5).read())["version"] == 0
        for n, view in enumerate(views, start=1):
            box = info.info_box(vm.layout, view, 1.5)
            assert show_info(vis, info.page_title(view), box)
            served = json.loads(urllib.request.urlopen(url, timeout=5).read())
            assert served == {"version": n, "title": f"bs_pin {view.title()}", "html": box}
        page = urllib.request.urlopen(vis.url(), timeout=5).read().decode("utf-8")
    assert "/bs-pin/info" in page and 'src="main.min.js"' in page  # meshcat's page, with the box's script


def test_show_info_on_a_server_without_the_box_says_so():
    """meshcat's own server does not know the box's command (it answers so): ``show_info`` says
    False."""
    import threading
    import types

    import zmq

    from bs_pin.viewer.server import show_info

    context = zmq.Context.instance()
    rep, req = context.socket(zmq.REP), context.socket(zmq.REQ)
    port = rep.bind_to_random_port("tcp://127.0.0.1")
    req.connect(f"tcp://127.0.0.1:{port}")
    received = []

    def answer():
        received.append(rep.recv_multipart())
        rep.send(b"error: unrecognized comand")  # meshcat 0.3.2's reply, spelling included

    thread = threading.Thread(target=answer)
    thread.start()
    try:
        assert show_info(types.SimpleNamespace(window=types.SimpleNamespace(zmq_socket=req)), "t", "<p>x</p>") is False
    finally:
        thread.join(timeout=5)
        rep.close(0)
        req.close(0)
    assert received == [[b"bs_pin_info", b"t", b"<p>x</p>"]]


@pytest.mark.slow
def test_run_live_draws_the_legend_into_the_scene_only_without_the_box(vm, monkeypatch):
    from bs_pin.viewer import server

    view = viewer.mode_view(vm, 0)
    legend = f"/meshcat/{scene.ROOT}/legend/scale"
    with viewer.meshcat_server() as vis:
        assert viewer.run_live(vm, [view], vis.window.zmq_url, duration_s=0.1, say=lambda s: None) == 0
        assert legend not in page_objects(vis.static_html())  # the page's box has it
        monkeypatch.setattr(server, "show_info", lambda vis, title, box: False)
        assert viewer.run_live(vm, [view], vis.window.zmq_url, duration_s=0.1, say=lambda s: None) == 0
        panel = page_objects(vis.static_html())[legend]
    png = base64.b64decode(panel["images"][0]["url"].split(",", 1)[1])
    assert png == scene.legend_png(view.scale_max)


# ------------------------------------------------------------------- (d) the command line
def run_cli(argv: list[str]) -> int:
    """``bs-pin argv`` as ``cli.main`` runs it."""
    return cli.main(argv)


@pytest.mark.parametrize("mode", ["0", "25", "-1", "two"])
def test_bad_mode_index_exits_2(mode, capsys):
    assert run_cli(["view", "--stroke", str(STROKE), "--mode", mode, "--no-browser", "--segments", "3"]) == 2
    err = capsys.readouterr().err
    assert "--mode" in err and mode in err and "1..24" in err and "feed" in err and "all" in err


@pytest.mark.parametrize("argv", [["--stroke", "2.0"], ["--stroke", "0.9", "--fraction", "0"],
                                  ["--stroke", "0.9", "--amplitude", "nan"],
                                  ["--stroke", "0.9", "--count", "0", "--mode", "all"]])
def test_bad_configuration_exits_2(argv, capsys):
    assert run_cli(["view", *argv, "--no-browser", "--html", "unused.html"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bs-pin: error: ") and "Traceback" not in err
    assert not Path("unused.html").exists()


def test_unreachable_server_exits_2(capsys):
    assert run_cli(["view", "--stroke", str(STROKE), "--no-browser", "--duration-s", "1",
                    "--zmq-url", "no-such-transport://x"]) == 2
    assert "--zmq-url = 'no-such-transport://x': no meshcat server answers" in capsys.readouterr().err


def test_help_states_the_viewer_defaults():
    from bs_pin.cli import view as cli_view

    assert float(cli_view.FRACTION_HELP) == viewer.DEFAULT_FRACTION
    assert float(cli_view.PERIOD_HELP) == viewer.DEFAULT_PERIOD_S


def test_select_modes():
    assert select_modes("feed", 24, 4, 10) == [4]
    assert select_modes("ALL", 24, 4, 30) == list(range(24))
    assert select_modes("3", 24, 4, 10) == [2]
    with pytest.raises(BsPinError, match=r"--mode = 25: must be feed, all or a mode number 1\.\.24"):
        select_modes("25", 24, 4, 10)


@pytest.mark.slow
def test_html_through_the_cli(tmp_path, capsys):
    out = tmp_path / "mode2.html"
    assert run_cli(["view", "--stroke", "0.5", "--support", "fixed-floating", "--mode", "2",
                    "--no-browser", "--html", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "mode 2:" in printed and "nut" in printed and f"wrote {out}" in printed
    assert "mode 2:" in out.read_text(encoding="utf-8")


def test_no_browser_without_a_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert viewer.can_open_browser() is (sys.platform in ("darwin", "win32"))


@pytest.mark.slow
def test_live_run_for_a_set_time_ends_its_server(capsys):
    assert run_cli(["view", "--stroke", str(STROKE), "--no-browser", "--duration-s", "0.5"]) == 0
    printed = capsys.readouterr().out
    url = re.search(r"meshcat viewer: (http://127\.0\.0\.1:\d+/static/)", printed).group(1)
    assert "feed mode" in printed
    with pytest.raises(OSError):  # the server is gone with the command
        urllib.request.urlopen(url, timeout=2)


LIVE_SCRIPT = """
import sys
sys.argv[0] = "bs-pin"
from tests.viewer.test_viewer import run_cli
sys.exit(run_cli(sys.argv[1:]))
"""


@pytest.mark.slow
def test_live_ctrl_c_ends_cleanly():
    # SIGINT restored for the child (a harness may start pytest with it ignored, as a shell does
    # for a background job), its own session so the whole tree can be ended whatever happens
    proc = subprocess.Popen([sys.executable, "-c", LIVE_SCRIPT, "view", "--stroke", str(STROKE),
                             "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=Path(__file__).resolve().parents[2], start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        line = proc.stdout.readline()
        url = re.search(r"(http://127\.0\.0\.1:\d+/static/)", line).group(1)
        assert urllib.request.urlopen(url, timeout=5).status == 200
        server = _children(proc.pid)  # the meshcat server, in a session of its own
        assert server, "no server process below bs-pin view"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, err
    assert "stopped" in out and "Traceback" not in err
    # the server ended with it (not "the URL stops answering": another test's viewer on another
    # xdist worker may take the freed port at once, as it did once under load)
    deadline = time.monotonic() + 10.0
    while any(_running(pid) for pid in server):
        assert time.monotonic() < deadline, f"the viewer's server {server} outlived bs-pin view's Ctrl-C"
        time.sleep(0.05)


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(stat.parent.name))
        except (OSError, IndexError, ValueError):
            continue  # ended while read
    return out


def _running(pid: int) -> bool:
    """``pid`` exists and is no zombie (an ended child not yet reaped by its new parent)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return False


@pytest.mark.slow
def test_live_on_a_given_server_leaves_it_running(capsys):
    with viewer.meshcat_server() as vis:
        server = vis.window.server_proc
        assert run_cli(["view", "--stroke", str(STROKE), "--no-browser", "--duration-s", "0.3",
                        "--zmq-url", vis.window.zmq_url]) == 0
        assert server.poll() is None, "bs-pin view ended a server it had not started"
        assert vis.url() in capsys.readouterr().out


@pytest.mark.slow
def test_a_server_that_stops_answering_is_an_error_not_a_hang(vm, monkeypatch):
    """meshcat's client waits for every answer forever: with the server frozen (SIGSTOP; a killed
    one frees its port, which another viewer of a parallel run may take and answer from), the
    next scene command (a report's next mode page) ends in one error naming the server."""
    from bs_pin.errors import BsPinError
    from bs_pin.viewer import server as server_module

    monkeypatch.setattr(server_module, "SERVER_ANSWER_S", 1.0)
    with pytest.raises(BsPinError) as info:
        with viewer.meshcat_server() as vis:
            viewer.load_scene(vis, vm)  # answered
            os.kill(vis.window.server_proc.pid, signal.SIGSTOP)  # ended with SIGKILL on the way out
            viewer.load_scene(vis, vm)
    assert str(info.value) == (f"the meshcat server at {vis.window.zmq_url} gave no answer within 1 s "
                               "(it ended or froze)")


# ------------------------------------------------------- (e) who can reach the live viewer
def _descendants(pid: int) -> list[int]:
    """pid and every process below it (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += children.get(p, [])
    return out


def _listening_addresses(pids: list[int]) -> set[str]:
    """The local addresses of the TCP sockets in LISTEN state that these processes hold."""
    import ipaddress

    inodes = set()
    for pid in pids:
        for fd in Path(f"/proc/{pid}/fd").glob("*"):
            try:
                target = os.readlink(fd)
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    found = set()
    for table, width in (("/proc/net/tcp", 4), ("/proc/net/tcp6", 16)):
        for line in Path(table).read_text().splitlines()[1:]:
            cols = line.split()
            if cols[3] == "0A" and cols[9] in inodes:  # 0A: LISTEN
                raw = bytes.fromhex(cols[1].split(":")[0])
                # /proc stores each 32-bit word in host (little-endian) order
                words = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
                found.add(str(ipaddress.ip_address(words if width == 16 else words)))
    return found


def _live_view_listening(extra: list[str]) -> tuple[set[str], str]:
    proc = subprocess.Popen([sys.executable, "-m", "bs_pin.cli", "view", "--stroke", str(STROKE), "--no-browser",
                             "--duration-s", "30", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        line = ""
        while "meshcat viewer:" not in line and time.monotonic() < deadline:
            line = proc.stdout.readline()
        assert "meshcat viewer:" in line, proc.stderr.read()
        addresses = _listening_addresses(_descendants(proc.pid))
    finally:
        tree = _descendants(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=20)
    # the server ends with bs-pin, even when bs-pin is killed outright
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{p}").exists() and "zombie" not in _state(p) for p in tree[1:]) \
            and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in tree[1:] if Path(f"/proc/{p}").exists() and "zombie" not in _state(p)], \
        "a meshcat server outlived the bs-pin that started it"
    return addresses, err


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/status").read_text().split("State:")[1].split("\n")[0].lower()
    except (OSError, IndexError):
        return "zombie"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_the_live_viewer_listens_on_loopback_only_by_default():
    addresses, err = _live_view_listening([])
    assert addresses, "no listening socket found: the check would see nothing"
    assert all(a.startswith("127.") or a == "::1" for a in addresses), addresses
    assert "warning" not in err


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_the_live_viewer_on_another_address_only_when_asked_and_with_a_warning():
    addresses, err = _live_view_listening(["--host", "0.0.0.0"])
    assert "0.0.0.0" in addresses  # the web server: reachable from the network, as asked
    assert all(a.startswith("127.") or a == "0.0.0.0" for a in addresses), addresses  # ZeroMQ stays local
    assert "bs-pin: warning: the live viewer is served on 0.0.0.0" in err
