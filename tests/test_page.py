"""The page in a real browser: Debian's headless Chromium against the real app under uvicorn, on a
copy of the shipped database (or a small one solved here when none is built), with the job queue
and the viser viewer running. One server and one page serve the whole file to keep it short."""

import io
import os
import time
from urllib.parse import urlsplit

import httpx
import pytest

from bsb_explorer import livepage

# CI installs Debian's chromium (.ci/run) and runs these; elsewhere they say why they did not run.
pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(not os.path.exists(livepage.CHROMIUM),
                                 reason=f"needs Debian's chromium at {livepage.CHROMIUM} (apt-get install chromium)")]
Image = pytest.importorskip("PIL.Image")

REDUCED_PANELS = ["fig4_torque", "fig4_bos", "fig5", "bands", "motion"]
ALL_PANELS = REDUCED_PANELS + ["fig6", "fig7", "fig8", "fig9", "fig10", "fig13", "fig11"]


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    db = livepage.working_db(tmp_path_factory.mktemp("page") / "bsb.sqlite")
    with livepage.live_server(db, workers=1) as server:
        yield server


@pytest.fixture(scope="module")
def browser():
    with livepage.chromium() as b:
        yield b


@pytest.fixture(scope="module")
def opened(live, browser):
    return livepage.open_page(browser, live.url + "/")


@pytest.fixture(scope="module")
def page(opened):
    return opened[0]


def renders(page) -> int:
    return int(page.evaluate("Number(document.body.dataset.renders)"))


def press(page, input_id: str, key: str, times: int = 1) -> None:
    """Move a native input with the keyboard, as a user would, and wait for the redraw it causes."""
    before = renders(page)
    page.focus(f"#{input_id}")
    for _ in range(times):
        page.keyboard.press(key)
    page.wait_for_function(f"Number(document.body.dataset.renders) > {before}")
    page.wait_for_function("document.body.dataset.renders === String(Number(document.body.dataset.renders))")


def trace(page, panel: str, name: str) -> dict:
    return page.evaluate("([id, name]) => { const t = document.getElementById(id).data.find((t) => t.name === name);"
                         " return t && {x: Array.from(t.x), y: Array.from(t.y)}; }", [panel, name])


def selected_mark(page, panel: str) -> dict:
    """The selected point of a Fig. 4 panel, a one-point trace at (mass, velocity)."""
    t = trace(page, panel, "selected")
    return {"x": t["x"][0], "y": t["y"][0]}


def undrawn_traces(page) -> dict:
    """Panels whose SVG lacks some of their traces: a slider move animates a few traces of a chart,
    and plotly clears those it is not given in some layouts (see moveMarks in static/render.js)."""
    return page.evaluate("""(ids) => Object.fromEntries(ids.map((id) => document.getElementById(id))
        .filter((gd) => gd.data && gd.querySelectorAll('g.trace').length !== gd.data.length)
        .map((gd) => [gd.id, [gd.querySelectorAll('g.trace').length, gd.data.length]]))""", ALL_PANELS)


def test_every_stored_panel_is_drawn_with_labelled_axes(page):
    shown = page.evaluate("""(ids) => ids.filter((id) => !document.getElementById(id).closest('[hidden]'))""",
                          ALL_PANELS)
    assert set(REDUCED_PANELS) <= set(shown)
    for panel in shown:
        info = page.evaluate("""(id) => { const gd = document.getElementById(id);
            return {plot: gd.classList.contains('js-plotly-plot'), traces: gd.data.length,
                    points: gd.data.reduce((n, t) => n + (t.x ? t.x.length : 0), 0),
                    x: gd.layout.xaxis?.title?.text, y: gd.layout.yaxis?.title?.text}; }""",
                             panel)
        assert info["plot"] and info["traces"] > 0 and info["points"] > 0, panel
        assert info["x"] and (info["y"] or panel == "bands"), (panel, info)
    # Units on every axis of the reduced panels.
    for panel in ("fig4_torque", "fig5", "motion"):
        title = page.evaluate("(id) => document.getElementById(id).layout.xaxis.title.text", panel)
        assert "(" in title and ")" in title
    # Critical (circle) and transition (square) markers on Fig. 4.
    assert trace(page, "fig4_torque", "critical")["x"] and trace(page, "fig4_torque", "transition")["x"]
    # The frame connects under this page's own view key (its selections drive that view only).
    src = page.get_attribute("#viewer_frame", "src")
    assert src.startswith(f"http://127.0.0.1:{livepage_viewer_port(page)}/?websocket=") and "%2Fview%2F" in src


def test_fig7_marks_each_critical_mass_with_its_interval(page, live):
    """Both readings of Fig. 7 carry a bar over the masses within 0.5 % of the peak, from the route's
    numbers, and the caption says them."""
    if page.evaluate("document.getElementById('fig7').closest('[hidden]') !== null"):
        pytest.skip("no OP3 results in this database")
    state = page.evaluate("Object.fromEntries(new URLSearchParams(location.search))")
    for name, reading in (("critical mass", lambda c: c), ("critical mass (fit)", lambda c: c["com_y_reading"])):
        t = page.evaluate("([id, name]) => { const t = document.getElementById(id).data.find((t) => t.name === name);"
                          " return {x: Array.from(t.x), minus: Array.from(t.error_x.arrayminus),"
                          " plus: Array.from(t.error_x.array)}; }", ["fig7", name])
        assert t["x"], name
        curve = httpx.get(f"{live.url}/api/op3/mass-curve", params={"com_y": state.get("com_y", 0.22),
                          "step_length": 0.0, "direction": "forward", "description": "paper"}).json()
        low, high = reading(curve)["critical_mass_interval"]
        assert t["x"][0] == pytest.approx(reading(curve)["critical_mass"])
        assert [t["x"][0] - t["minus"][0], t["x"][0] + t["plus"][0]] == pytest.approx([low, high])
    assert "within 0.5 % of the peak" in page.text_content("#fig7_critical")


def livepage_viewer_port(page) -> int:
    return int(page.evaluate("fetch('/api/viewer').then((r) => r.json()).then((v) => v.port)"))


def test_mass_slider_moves_the_marker_and_the_plotted_motion(page, live, browser):
    marker = selected_mark(page, "fig4_torque")
    motion = page.evaluate("document.getElementById('motion').data[0].y.slice()")
    press(page, "mass", "ArrowRight", times=4)  # 0.05 kg a step
    # Each key press redraws; wait for the redraw of the last one.
    page.wait_for_function("(x) => Math.abs(document.getElementById('fig4_torque').data"
                           ".find((t) => t.name === 'selected').x[0] - x) < 1e-6", arg=marker["x"] + 0.2)
    moved = selected_mark(page, "fig4_torque")
    assert moved["x"] == pytest.approx(marker["x"] + 0.2)
    assert moved["y"] != marker["y"]
    # The motion panel lies out of sight below the 3D view: it catches up once the slider rests.
    page.wait_for_function("document.body.dataset.stale === '0'", timeout=5_000)
    assert page.evaluate("document.getElementById('motion').data[0].y.slice()") != motion
    assert undrawn_traces(page) == {}
    page.wait_for_url("**mass=0.8**", timeout=5_000)
    # Releasing the slider selects that motion in this page's own 3D view (its frame's view key).
    key = page.evaluate("VIEW_KEY")
    deadline = time.monotonic() + 10
    while (live.viewer.selected_for(key) or {}).get("condition", {}).get("mass") != pytest.approx(0.8):
        assert time.monotonic() < deadline, live.viewer.selected_for(key)
        time.sleep(0.1)
    # The URL reproduces the view in a new page.
    other, errors = livepage.open_page(browser, page.url)
    try:
        assert other.input_value("#mass") == "0.8"
        assert selected_mark(other, "fig4_torque") == moved
        assert not errors
    finally:
        other.close()


def test_downloads_hold_the_shown_series(page):
    with page.expect_download() as got:
        page.click("#download_csv")
    text = open(got.value.path()).read()
    assert text.startswith("panel,series,x_label,x,y_label,y\n")
    assert "fig4_torque,selected,object mass mobject (kg)," in text
    with page.expect_download() as got:
        page.click("#download_json")
    assert '"panels"' in open(got.value.path()).read()


def canvas_shot(page) -> "Image.Image":
    frame = page.frame_locator("#viewer_frame")
    return Image.open(io.BytesIO(frame.locator("canvas").first.screenshot())).convert("RGB")


def test_viewer_frame_connects_and_its_canvas_animates(page):
    frame = page.frame_locator("#viewer_frame")
    frame.locator("canvas").first.wait_for(timeout=20_000)
    page.locator("#viewer_panel").scroll_into_view_if_needed()
    time.sleep(1.0)  # the first frames of the scene arrive over the websocket
    first = canvas_shot(page)
    time.sleep(0.6)
    second = canvas_shot(page)
    changed = sum(a != b for a, b in zip(first.getdata(), second.getdata()))
    assert changed > 50, "the 3D view did not move between two shots"


def test_viewer_frame_has_a_renderer_process_of_its_own(page, live, browser):
    # The page's Origin-Agent-Cluster header keeps viser's WebGL drawing off the charts' main thread:
    # Chromium then runs the viewer's frame out of process, a target of its own.
    page.frame_locator("#viewer_frame").locator("canvas").first.wait_for(timeout=20_000)
    cdp = browser.new_browser_cdp_session()
    try:
        targets = cdp.send("Target.getTargets")["targetInfos"]
    finally:
        cdp.detach()
    viewer = f":{live.viewer.port}/?websocket="  # the frame's URL names its view's websocket
    assert [t["type"] for t in targets if viewer in t["url"]] == ["iframe"], targets


def test_an_unstored_condition_is_queued_and_drawn_when_solved(page):
    press(page, "torque_scale", "ArrowRight")  # 1.05: between the grid's 1.0 and 1.1, not stored
    assert page.input_value("#torque_scale") == "1.05"
    page.wait_for_selector("#jobs li", timeout=10_000)
    page.wait_for_function("document.querySelector('#jobs li').dataset.state === 'done'", timeout=80_000)
    page.wait_for_function("document.getElementById('fig4_torque').data.some((t) => (t.name || '').startsWith('1.05'))",
                           timeout=10_000)
    assert selected_mark(page, "fig4_torque")["y"] > 0


def test_no_console_errors(opened):
    assert opened[1] == []


def test_api_docs_list_every_operation_with_no_request_leaving_the_machine(live, browser):
    # Every request the docs page makes goes through `local`; one elsewhere is recorded and refused,
    # as it would fail on a network without internet.
    context = browser.new_context()
    elsewhere: list[str] = []

    def local(route) -> None:
        if urlsplit(route.request.url).hostname in ("127.0.0.1", "localhost"):
            route.continue_()
        else:
            elsewhere.append(route.request.url)
            route.abort()

    context.route("**/*", local)
    try:
        docs = context.new_page()
        docs.goto(live.url + "/docs")
        docs.wait_for_selector(".opblock", timeout=30_000)
        shown = docs.locator(".opblock").count()
    finally:
        context.close()
    spec = httpx.get(live.url + "/openapi.json").json()
    assert shown == sum(len(methods) for methods in spec["paths"].values()) > 10
    assert elsewhere == []
