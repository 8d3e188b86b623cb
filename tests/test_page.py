"""The page in a real browser: Debian's headless Chromium against the real app under uvicorn, on a
copy of the shipped database (or a small one solved here when none is built), with the job queue
and the viser viewer running. One server and one page serve the whole file to keep it short; the
browser and that page are started again after a crash (livepage.Relaunching)."""

import csv
import io
import os
import signal
import time
from pathlib import Path
from urllib.parse import unquote, urlsplit

import httpx
import numpy as np
import pytest

from bsb_explorer import livepage

# CI installs Debian's chromium (.ci/run) and runs these; elsewhere they say why they did not run.
# A browser crash (the driver's connection gone, which no assertion causes) is retried once on a
# browser started again; any other failure fails at once.
pytestmark = [pytest.mark.browser, pytest.mark.flaky(reruns=1, only_rerun=["TargetClosedError"]),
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
def chromium(live):
    with livepage.Relaunching(live.url + "/") as c:
        yield c


@pytest.fixture
def browser(chromium):
    return chromium.browser()


@pytest.fixture
def opened(chromium):
    return chromium.shared_page()


@pytest.fixture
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


def test_fig10_draws_every_reported_optimum_of_both_holds_distinguishably(page):
    lines = page.evaluate("""() => document.getElementById('fig10').data
        .filter((t) => t.mode === 'lines' && t.meta && t.meta.optimum !== undefined)
        .map((t) => ({name: t.name, style: [t.line.color, t.line.dash, t.line.width], meta: t.meta}))""")
    reported = page.evaluate("""() => Promise.all(['bsb', 'cop-margin'].map((c) =>
        fetch(`/api/lifting?task=hold&constraint=${c}&mass=0.6`).then((r) => r.json())
          .then((r) => r.optima.filter((o) => o.trajectory.t.length).length)))""")
    assert len(lines) == sum(reported) > 2
    assert len({ln["name"] for ln in lines}) == len({tuple(ln["style"]) for ln in lines}) == len(lines)
    assert {ln["meta"]["constraint"] for ln in lines} == {"bsb", "cop-margin"}


def simulated_marks(page, panel: str) -> dict[str, list]:
    """The (x, y) points of a panel's simulated-push traces, by outcome, sorted."""
    marks = page.evaluate("""(id) => document.getElementById(id).data
        .filter((t) => t.name && t.name.startsWith('sim. '))
        .map((t) => [t.name, Array.from(t.x).map((x, i) => [x, t.y[i]])])""", panel)
    out: dict[str, list] = {"sim. balanced": [], "sim. failed": []}
    for name, points in marks:
        out[name] += points
    return {name: sorted(points) for name, points in out.items()}


def stored_pushes(rows: list[dict], x) -> dict[str, list]:
    """The same points from the stored validation rows, each push at (x(row), k x the row's BSB)."""
    out: dict[str, list] = {"sim. balanced": [], "sim. failed": []}
    for row in rows:
        for push in row["pushes"]:
            name = "sim. balanced" if push["balanced"] else "sim. failed"
            out[name].append([x(row), push["k"] * row["bsb_velocity"]])
    return {name: sorted(points) for name, points in out.items()}


def test_simulated_pushes_are_marked_where_mujoco_ran_them(page, live):
    """Fig. 4 marks each stored MuJoCo push of the selected condition, Fig. 6 those of the OP3 poses,
    balanced or not as the simulation said, at k x BSB."""
    state = page.evaluate("Object.fromEntries(new URLSearchParams(location.search))")
    ts, bs = float(state.get("torque_scale", 1)), float(state.get("bos_scale", 1))
    reduced = [r for r in httpx.get(f"{live.url}/api/simulations", params={"model": "reduced", "variant": "ideal"})
               .json()["rows"] if r["direction"] == "forward" and (r["torque_scale"], r["bos_scale"]) == (ts, bs)]
    if not reduced:
        pytest.skip("no validation rows of the selected condition in this database")
    expected = stored_pushes(reduced, lambda r: r["mass"])
    assert expected["sim. balanced"] and expected["sim. failed"]
    drawn = simulated_marks(page, "fig4_torque")
    for name, points in expected.items():
        assert np.allclose(drawn[name], points), name
    op3 = [r for r in httpx.get(f"{live.url}/api/simulations", params={"model": "op3", "variant": "ideal"})
           .json()["rows"] if r["com_x"] is None and r["direction"] == "forward"]
    if op3:
        drawn = simulated_marks(page, "fig6")
        expected = stored_pushes(op3, lambda r: 0.0)
        for name, points in expected.items():  # x is the pose's CoM height, read off its curve
            assert sorted(y for _, y in drawn[name]) == pytest.approx(sorted(y for _, y in points)), name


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
    first = np.asarray(canvas_shot(page))
    # Several later shots, 0.37 s apart: a looping motion whose period divides one spacing would
    # otherwise show the same frame twice.
    changed = []
    for _ in range(5):
        time.sleep(0.37)
        changed.append(int((first != np.asarray(canvas_shot(page))).any(axis=2).sum()))
        if changed[-1] > 50:
            break
    assert changed[-1] > 50, f"the 3D view did not move between shots (pixels changed: {changed})"
    # viser's notice that WebGL runs on the CPU (as here) is taken off the scene.
    assert frame.get_by_text("Software WebGL rendering detected").count() == 0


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


def test_an_unstored_condition_is_queued_and_drawn_when_solved(page, live):
    press(page, "torque_scale", "ArrowRight")  # 1.05: between the grid's 1.0 and 1.1, not stored
    assert page.input_value("#torque_scale") == "1.05"
    # While it is solved the chart says so, and draws no point for it (not a BSB of zero).
    pending = page.evaluate("(document.getElementById('fig4_torque').layout.annotations || []).map((a) => a.text)")
    assert "selected condition: being solved…" in pending
    page.wait_for_selector("#jobs li", timeout=10_000)
    page.wait_for_function("document.querySelector('#jobs li').dataset.state === 'done'", timeout=80_000)
    page.wait_for_function("document.getElementById('fig4_torque').data.some((t) => (t.name || '').startsWith('1.05'))",
                           timeout=10_000)
    assert selected_mark(page, "fig4_torque")["y"] > 0
    # Once stored, the 3D view plays it.
    key = page.evaluate("VIEW_KEY")
    deadline = time.monotonic() + 15
    while (live.viewer.selected_for(key) or {}).get("condition", {}).get("torque_scale") != pytest.approx(1.05):
        assert time.monotonic() < deadline, live.viewer.selected_for(key)
        time.sleep(0.1)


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


# --- teaching with the page (issue 17): each test opens its own page where it changes the state ----
def wait_selected(live, key: str, model: str, timeout: float = 15) -> dict:
    """The {model, condition} view `key` shows once it shows a `model` motion."""
    deadline = time.monotonic() + timeout
    while (live.viewer.selected_for(key) or {}).get("model") != model:
        assert time.monotonic() < deadline, live.viewer.selected_for(key)
        time.sleep(0.1)
    return live.viewer.selected_for(key)


def point_on_screen(page, panel: str, name: str, i: int) -> tuple[float, float]:
    """Where point i of trace `name` of a plot lies on the screen (the plot scrolled into view)."""
    page.locator(f"#{panel}").scroll_into_view_if_needed()
    return tuple(page.evaluate("""([id, name, i]) => {
        const gd = document.getElementById(id);
        const k = gd.data.findIndex((t) => t.name === name);
        const t = gd._fullData[k];
        const xa = gd._fullLayout[(t.xaxis === 'x' ? 'xaxis' : 'xaxis' + t.xaxis.slice(1))];
        const ya = gd._fullLayout[(t.yaxis === 'y' ? 'yaxis' : 'yaxis' + t.yaxis.slice(1))];
        const box = gd.querySelector('.nsewdrag').getBoundingClientRect();
        const plot = gd.getBoundingClientRect();
        return [plot.left + xa._offset + xa.d2p(t.x[i]), plot.top + ya._offset + ya.d2p(t.y[i])];
    }""", [panel, name, i]))


def test_lesson_steps_by_link_buttons_and_keys(live, browser):
    page, errors = livepage.open_page(browser, live.url + "/#lesson=3")
    try:
        page.wait_for_function("document.getElementById('lesson').dataset.drawn === '3'")
        assert page.text_content("#lesson_count") == "Step 3 of 6"
        # Torque-limited step: the sliders are set, the note says which limit and why eq. 10 is missing.
        assert page.input_value("#torque_scale") == "0.3"
        text = page.text_content("#lesson_text")
        assert "torque limit" in text and "Eq. 10 is not drawn" in text
        notes = page.evaluate("document.getElementById('fig4_torque').layout.annotations.map((a) => a.text)")
        assert any("motors limit" in n for n in notes)
        assert page.evaluate("document.getElementById('fig4_torque').closest('.panel')"
                             ".classList.contains('lesson-focus')")
        # Keyboard next and back (as a presenter's clicker sends), the buttons, and the link follows.
        page.locator("#lesson_title").click()
        page.keyboard.press("PageDown")
        page.wait_for_function("document.getElementById('lesson').dataset.drawn === '4'")
        assert page.input_value("#bos_scale") == "2"
        assert "#lesson=4" in page.url
        page.keyboard.press("ArrowLeft")
        page.wait_for_function("document.getElementById('lesson').dataset.drawn === '3'")
        page.click("#lesson-back")
        page.wait_for_function("document.getElementById('lesson').dataset.drawn === '2'")
        # The critical-mass step reads the critical mass from the stored curve, and points at it.
        critical = page.evaluate("document.getElementById('fig4_torque').layout.annotations"
                                 ".find((a) => a.text.startsWith('critical')).x")
        summary = httpx.get(live.url + "/api/bsb/curve", params={"model": "reduced", "torque_scale": 1, "bos_scale": 1,
                                                                 "direction": "forward"}).json()["summary"]
        assert critical == pytest.approx(summary["critical_mass"])
        assert float(page.input_value("#mass")) == pytest.approx(round(summary["critical_mass"] / 0.05) * 0.05)
        page.click("#lesson-next")
        page.click("#lesson-next")
        page.click("#lesson-next")
        page.wait_for_function("document.getElementById('lesson').dataset.drawn === '5'")
        # The OP3 step says what Fig. 7's stored curves say, read at CoM Y = 0.22 m.
        readings = [httpx.get(live.url + "/api/op3/mass-curve", params={
            "com_y": 0.22, "step_length": sl, "direction": "forward", "description": "paper"}).json()["com_y_reading"]
            for sl in (0.0, 0.0635)]
        text = page.text_content("#lesson_text")
        for r in readings:
            said = f"{r['critical_mass_interval'][1]:.1f} kg" if r["critical_mass_interval_open"][1] \
                else f"highest at {r['critical_mass']:.2f} kg"
            assert said in text, (said, text)
        page.keyboard.press("Escape")
        page.wait_for_function("document.getElementById('lesson').hidden")
        assert "lesson=" not in page.url
        assert not errors
    finally:
        page.close()


def test_compare_draws_the_pinned_condition_in_every_panel_and_a_second_3d_view(live, browser):
    page, errors = livepage.open_page(browser, live.url + "/?mass=0.6")
    try:
        page.click("#compare")
        press(page, "torque_scale", "ArrowLeft", times=10)  # 0.5: a stored condition
        page.wait_for_function("document.getElementById('torque_scale').value === '0.5'")
        page.evaluate("bsb.update(true)")
        pinned = page.evaluate("""(ids) => Object.fromEntries(ids.map((id) => [id,
            document.getElementById(id).data.filter((t) => (t.name || '').startsWith('pinned')).length]))""",
                               ["fig4_torque", "fig4_bos", "fig5", "motion", "fig6", "fig8", "fig9"])
        assert all(n > 0 for n in pinned.values()), pinned
        # The pinned selected point is the 1.0 tau_ref one, the current one the 0.5 tau_ref one.
        curve = trace(page, "fig4_torque", "pinned: selected")
        assert curve["x"] == [pytest.approx(0.6)] and curve["y"][0] != selected_mark(page, "fig4_torque")["y"]
        assert page.is_visible("#viewer_pin_box")
        src = page.get_attribute("#viewer_frame_pin", "src")
        assert "%2Fview%2F" in src and src != page.get_attribute("#viewer_frame", "src")
        page.click("#compare")  # unpin
        page.wait_for_function("!document.getElementById('fig4_torque').data"
                               ".some((t) => (t.name || '').startsWith('pinned'))")
        assert page.is_hidden("#viewer_pin_box")
        assert not errors
    finally:
        page.close()


def test_push_and_recover_plays_a_push_inside_and_one_outside_the_bsb_side_by_side(live, browser):
    page, errors = livepage.open_page(browser, live.url + "/?mass=1")
    try:
        page.click("#push_recover")  # the runs are simulated here (queued) unless stored
        page.wait_for_function("['done', 'failed', 'unavailable'].includes(document.getElementById('push_state')"
                               ".dataset.state)", timeout=120_000)
        assert page.get_attribute("#push_state", "data-state") == "done", page.text_content("#push_state")
        assert page.is_visible("#viewer_pin_box") and page.text_content("#viewer_pin_word") == "outside the BSB"
        pin_src = page.get_attribute("#viewer_frame_pin", "src")
        keys = [page.evaluate("VIEW_KEY"), unquote(pin_src).split("/view/")[1].split("?")[0]]
        shown = [httpx.get(live.url + "/api/viewer", params={"view": key}).json()["selected"] for key in keys]
        # Each frame plays the simulated run of its push, of the motion the view showed before.
        assert [s["simulation"]["velocity_scale"] for s in shown] == [0.9, 1.1]
        assert all(s["model"] == "reduced" and s["condition"]["mass"] == pytest.approx(1.0) for s in shown)
        # The MuJoCo verdicts, as the runs' own rows say: recovered inside the BSB, not outside it.
        runs = [httpx.post(live.url + "/api/simulations", json={"model": "reduced", "condition": s["condition"],
                                                                  "velocity_scale": s["simulation"]["velocity_scale"],
                                                                  "variant": "ideal"}).json()["result"] for s in shown]
        assert [r["outcome"] for r in runs] == [s["simulation"]["outcome"] for s in shown]
        assert runs[0]["balanced"] and not runs[1]["balanced"]
        assert "recovered" in page.text_content("#viewer_selected")
        assert "recovered" not in page.text_content("#viewer_selected_pin")
        page.click("#push_recover")  # back: the plan in the main view, no second frame
        page.wait_for_function("document.getElementById('viewer_pin_box').hidden")
        back = httpx.get(live.url + "/api/viewer", params={"view": keys[0]}).json()["selected"]
        assert "simulation" not in back and back["condition"]["mass"] == pytest.approx(1.0)
        assert not errors
    finally:
        page.close()


def test_op3_click_plays_that_pose_without_moving_the_reduced_panels(page, live):
    mass_before = page.input_value("#mass")
    marker_before = selected_mark(page, "fig4_torque")
    # Fig. 7 (the page invites clicking it too): the sl = 0 curve's point at 1.0 kg.
    name = page.evaluate("document.getElementById('fig7').data[0].name")
    masses = trace(page, "fig7", name)["x"]
    i = min(range(len(masses)), key=lambda k: abs(masses[k] - 1.0))
    x, y = point_on_screen(page, "fig7", name, i)
    page.mouse.move(x, y)
    # Hovering highlights the curve a click would pick.
    page.wait_for_function("(n) => document.getElementById('fig7').data.find((t) => t.name === n).line.width > 4",
                           arg=name)
    page.mouse.click(x, y)
    key = page.evaluate("VIEW_KEY")
    selected = wait_selected(live, key, "op3")
    assert selected["condition"]["mass"] == pytest.approx(masses[i])
    page.wait_for_function("!document.getElementById('op3_state').hidden")
    assert page.input_value("#mass") == mass_before
    assert selected_mark(page, "fig4_torque") == marker_before
    page.click("#op3_follow")
    page.wait_for_function("document.getElementById('op3_state').hidden")


def test_markers_read_apart_and_inside_the_axes(page):
    fig = page.evaluate("""() => { const gd = document.getElementById('fig4_torque');
        const t = (n) => gd._fullData.find((d) => d.name === n);
        return {crit: t('critical').marker.size, trans: t('transition').marker.size,
                sel: t('selected').marker.symbol, x0: gd._fullLayout.xaxis.range[0]}; }""")
    # Concentric glyphs of clearly different sizes (they coincide at 1 tau_ref), an open selection
    # diamond, and a mass axis that starts before 0 kg so markers at 0 kg are whole.
    assert fig["trans"] >= fig["crit"] + 6
    assert fig["sel"] == "diamond-open"
    assert fig["x0"] < 0
    # Left and right joints of Fig. 11 are told apart by their dash.
    dashes = page.evaluate("""() => Object.fromEntries(document.getElementById('fig11').data
        .map((t) => [t.name, t.line.dash]))""")
    assert dashes["l_knee"] == "solid" and dashes["r_knee"] == "dash"
    # Legends sit under the axes (outside the data), on every chart that has one inside before.
    for panel in ("fig5", "fig7", "fig9", "fig10", "fig13"):
        assert page.evaluate("(id) => document.getElementById(id).layout.legend.y", panel) < 0, panel


def test_panel_exports_are_named_after_the_condition(page):
    condition = "reduced_tau{:.2f}_bos{:.2f}_m{:.2f}kg_".format(*(float(page.input_value(f"#{k}"))
                                                                 for k in ("torque_scale", "bos_scale", "mass")))
    page.locator("#fig4_torque").hover()
    for fmt in ("svg", "png"):
        with page.expect_download() as got:
            page.locator(f'#fig4_torque .modebar-btn[data-title="Download this chart as {fmt.upper()}"]').click()
        name = got.value.suggested_filename
        assert name.startswith(f"bsb-explorer_fig4_torque_{condition}") and name.endswith(f".{fmt}"), name
        if fmt == "svg":
            assert open(got.value.path()).read().lstrip().startswith("<svg")
    with page.expect_download() as got:
        page.click("#download_csv")
    assert got.value.suggested_filename.startswith(f"bsb-explorer_{condition}")
    text = open(got.value.path()).read()
    # Band rows: each run of one limit from its start mass to its end mass.
    rows = list(csv.reader(io.StringIO(text)))
    band = [r for r in rows if r[0] == "bands" and not r[1].startswith("transition mass")]
    assert band and all(r[2] == "object mass from (kg)" and r[4] == "object mass to (kg)" and float(r[5]) > float(r[3])
                        for r in band)
    assert all(r[4] for r in rows[1:]), "every row names its y"
    # Figs. 6 and 8: the series of the two step lengths keep apart.
    fig6 = {r[1] for r in rows if r[0] == "fig6"}
    assert any("sl = 0 (BoS = fl)" in s for s in fig6) and any("sl = 0.5 fl" in s for s in fig6)


def test_fig9_offers_the_basin_of_a_mass_that_is_not_solved(live, browser):
    page, errors = livepage.open_page(browser, live.url + "/?mass=0.3&show_viewer=0")
    try:
        notes = page.evaluate("(document.getElementById('fig9').layout.annotations || []).map((a) => a.text)")
        assert any("not solved at this pose" in n for n in notes), notes
        assert page.is_visible("#basin_solve") and "0.3 kg" in page.text_content("#basin_solve")
        # Nothing is drawn as if it were the 0.3 kg basin.
        assert not page.evaluate("document.getElementById('fig9').data.some((t) => t.name === 'BSB (0.3 kg)')")
        assert not errors
    finally:
        page.close()


def test_phone_layout_projector_theme_and_print(live, browser):
    phone = browser.new_page(viewport={"width": 390, "height": 844}, is_mobile=True, has_touch=True)
    try:
        phone.goto(live.url + "/?projector=1")
        phone.wait_for_function("document.body.dataset.ready === '1'", timeout=30_000)
        assert phone.evaluate("document.documentElement.scrollWidth") <= 390
        # The title, the results chip and the buttons do not overlap and stay on screen.
        boxes = phone.evaluate("""() => ['h1', '#db_status', '#lesson_start', '#compare', '#download_csv',
            '#download_json'].map((s) => document.querySelector(s).getBoundingClientRect())
            .map((r) => [r.left, r.top, r.right, r.bottom])""")
        for i, a in enumerate(boxes):
            assert a[0] >= 0 and a[2] <= 390, a
            for b in boxes[i + 1:]:
                assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1], (a, b)
        # No plotly toolbar over the titles; stacked OP3 subplots; two-line titles.
        assert phone.evaluate("[...document.querySelectorAll('.modebar-container')]"
                              ".every((e) => getComputedStyle(e).display === 'none')")
        assert phone.evaluate("document.getElementById('fig6').layout.grid.rows") == 2
        assert "<br>" in phone.evaluate("document.getElementById('fig4_torque').layout.title.text")
        # The projector theme: large black type on the charts and the page.
        assert phone.evaluate("document.body.classList.contains('projector')")
        assert phone.evaluate("document.getElementById('fig4_torque')._fullLayout.font.size") >= 15
        # Print: the controls and the 3D view are left out.
        phone.emulate_media(media="print")
        assert phone.evaluate("getComputedStyle(document.querySelector('.controls')).display") == "none"
        assert phone.evaluate("getComputedStyle(document.getElementById('viewer_panel')).display") == "none"
    finally:
        phone.close()


def _driver_pids() -> list[int]:
    """This process's Playwright driver processes (node, started with `run-driver`)."""
    pids = []
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            ppid = int(next(line for line in status.read_text().splitlines() if line.startswith("PPid:")).split()[1])
            cmdline = (status.parent / "cmdline").read_bytes()
        except (OSError, StopIteration):
            continue
        if ppid == os.getpid() and b"run-driver" in cmdline:
            pids.append(int(status.parent.name))
    return pids


def test_a_crash_costs_one_test_the_browser_and_page_start_again(chromium):
    before = chromium.shared_page()
    (pid,) = _driver_pids()
    os.kill(pid, signal.SIGKILL)  # the driver gone takes the browser with it, as a crash would
    deadline = time.monotonic() + 10  # asyncio's child watcher reaps it
    while pid in _driver_pids() and time.monotonic() < deadline:
        time.sleep(0.05)
    page, errors = chromium.shared_page()
    assert page is not before[0] and _driver_pids() != [pid]
    assert page.evaluate("document.body.dataset.ready") == "1" and errors == []
