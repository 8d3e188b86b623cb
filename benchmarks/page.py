"""Speed of the page in a real browser (headless Debian Chromium) against the real app on loopback:
the first render of every panel with warm caches, a slider update drawn from stored data (the
panels in view; those out of sight catch up once the slider rests, timed as well), a torque limit
that is not stored from slider release to its curve drawn (queued, solved by the job queue's worker,
drawn), and an OP3 point: its motion shown in the 3D view after a click, and one not stored solved.
Targets (docs/BENCHMARKS.md): first render <= 1.5 s, slider update <= 100 ms, new reduced curve
<= 2 s after release, OP3 point <= 3 s.

Run: python benchmarks/page.py [--repeats 5] [--moves 30] [--new-curves 4]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import httpx
import numpy as np

from bsb_explorer import livepage

# Resolves once what the page drew has been painted: the next animation frame runs before that
# frame's style, layout and paint, a task queued from it runs after them.
PAINTED = "() => new Promise((painted) => requestAnimationFrame(() => setTimeout(painted)))"

# One slider move measured in the page: from the input event to the redraw having been painted
# (the page's bsb:rendered event, then PAINTED).
MOVE = f"""async ([id, value]) => {{
  const el = document.getElementById(id);
  const drawn = new Promise((done) =>
    document.addEventListener('bsb:rendered', (e) => done(e.detail), {{ once: true }}));
  const t0 = performance.now();
  el.value = value;
  el.dispatchEvent(new Event('input', {{ bubbles: true }}));
  const detail = await drawn;
  await ({PAINTED})();
  return {{ ms: performance.now() - t0, drawn: detail.drawn }};
}}"""

# After one more slider move, the time until every panel out of sight has caught up too (the page
# waits for the inputs to rest, then draws them) and that has been painted.
CAUGHT_UP = f"""async ([id, value]) => {{
  const el = document.getElementById(id);
  const current = new Promise((done) => {{
    const seen = (e) => {{ if (!e.detail.stale) {{ document.removeEventListener('bsb:rendered', seen); done(); }} }};
    document.addEventListener('bsb:rendered', seen);
  }});
  const t0 = performance.now();
  el.value = value;
  el.dispatchEvent(new Event('input', {{ bubbles: true }}));
  await current;
  await ({PAINTED})();
  return performance.now() - t0;
}}"""

# Time from the start of navigation to every panel drawn and painted.
FIRST_RENDER = f"""async () => {{
  if (document.body.dataset.ready !== '1')
    await new Promise((ready) => document.addEventListener('bsb:ready', ready, {{ once: true }}));
  await ({PAINTED})();
  return performance.now();
}}"""


# A torque limit the store lacks, from the slider's release (input and change events, as a mouse
# gives) to its curve drawn on Fig. 4 and painted. The sweep is queued, solved and stored on the way.
RELEASE_TO_CURVE = f"""async (value) => {{
  const el = document.getElementById('torque_scale');
  const label = Number(value).toFixed(2) + '·τ';
  const t0 = performance.now();
  el.value = value;
  el.dispatchEvent(new Event('input', {{ bubbles: true }}));
  el.dispatchEvent(new Event('change', {{ bubbles: true }}));
  // When this page's job for it is done (polled): the rest is the page's own wait and drawing.
  let solved = null;
  const poll = setInterval(() => {{
    if ([...document.querySelectorAll('#jobs li')].some((li) => li.dataset.state === 'done'
        && li.textContent.includes(label.slice(0, 4)))) {{ solved = performance.now() - t0; clearInterval(poll); }}
  }}, 10);
  await new Promise((drawn) => {{
    const seen = () => {{
      if (!document.getElementById('fig4_torque').data.some((t) => (t.name || '').startsWith(label))) return;
      document.removeEventListener('bsb:rendered', seen);
      drawn();
    }};
    document.addEventListener('bsb:rendered', seen);
  }});
  await ({PAINTED})();
  clearInterval(poll);
  return [performance.now() - t0, solved];
}}"""

# An OP3 point's motion shown in the page's 3D view: the selection a click on Figs. 6-8 makes, until
# the viewer answers with the animation built (the frame then plays it).
OP3_SELECT = """async (condition) => {
  const t0 = performance.now();
  await bsb.selectMotion('op3', condition);
  return performance.now() - t0;
}"""


def describe(name: str, values: list[float], unit: str = "ms") -> None:
    v = np.asarray(values)
    print(f"{name:<46} n={v.size:3d}  median {np.median(v):7.1f} {unit}  p90 {np.percentile(v, 90):7.1f} {unit}"
          f"  max {v.max():7.1f} {unit}")


def first_renders(browser, url: str, repeats: int, viewer: bool) -> tuple[list[float], list[float]]:
    """Times of the warm first render and, with `viewer`, of the 3D view's canvas appearing after it
    (the page loads the view once the panels are drawn), both from the start of navigation."""
    page, _ = livepage.open_page(browser, url)  # cold: fills the browser's and the server's caches
    panels, views = [], []
    for _ in range(repeats):
        page.reload()
        panels.append(page.evaluate(FIRST_RENDER))
        if viewer:
            page.frame_locator("#viewer_frame").locator("canvas").first.wait_for(timeout=60_000)
            views.append(page.evaluate("performance.now()"))
    page.close()
    return panels, views


def slider_moves(page, input_id: str, values: list[float]) -> tuple[list[float], list[int]]:
    times, drawn = [], []
    for v in values:
        r = page.evaluate(MOVE, [input_id, str(v)])
        times.append(r["ms"])
        drawn.append(r["drawn"])
    return times, drawn


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="warm reloads timed")
    parser.add_argument("--moves", type=int, default=30, help="slider moves timed per slider")
    parser.add_argument("--new-curves", type=int, default=4, help="torque limits not stored, timed release to curve")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        db = livepage.working_db(Path(tmp) / "bsb.sqlite")
        # One worker, as `bsb-explorer serve` runs by default: it solves what the page queues.
        with livepage.live_server(db, workers=1, warm_up=True) as live, livepage.chromium() as browser:
            # Headless Chromium draws the 3D view with SwiftShader, on the CPU the charts use too, so the
            # page is timed with the view and without it (a GPU takes that load off in a real browser).
            for label, query in (("3D view on", ""), ("3D view off", "?show_viewer=0")):
                # The machine may be shared: the load average tells how far the figures can be compared.
                print(f"-- {label}, load average " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
                measure(browser, live.url + "/" + query, args.repeats, args.moves, viewer=not query)
            # Solves too: SwiftShader's drawing of the playing 3D view takes 1.2-1.5 cores at nice -8
            # (measured, Chromium's GPU process), and the workers run at nice 10 beside it.
            runs = (("3D view on", "", 1.15, 0.0131), ("3D view off", "?show_viewer=0", 1.55, 0.0123))
            for label, query, torque, com_x in runs:
                print(f"-- solves, {label}, load average " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
                solves(browser, live.url, query, args.new_curves, torque, com_x)


def solves(browser, url: str, query: str, n: int, torque: float, com_x: float) -> None:
    """New reduced curves from slider release (`n` torque limits from `torque` on, between the stored
    0.1 grid), and OP3 points: stored ones shown in the 3D view (unless `query` hides it), and ones not
    stored (initial CoM X from `com_x` on, off the basin's samples) solved."""
    page, errors = livepage.open_page(browser, url + "/" + (query + "&" if query else "?") + "mass=0.6")
    values = [round(torque + 0.1 * i, 2) for i in range(n)]
    timed = [page.evaluate(RELEASE_TO_CURVE, str(v)) for v in values]
    describe("new reduced curve, slider release to drawn", [t for t, _ in timed])
    describe("  of which queued to its job done (solve, poll)", [s for _, s in timed if s is not None])
    if not query:
        stored = [{"model": "op3", "mass": m, "hip_height": 0.19, "step_length": 0.0, "direction": "forward",
                   "description": "paper"} for m in (0.3, 0.7, 1.1, 1.4)]
        page.evaluate(OP3_SELECT, stored[0])  # the viewer's first OP3 motion loads the model
        describe("OP3 point, click to its motion in the 3D view", [page.evaluate(OP3_SELECT, c) for c in stored[1:]])
    describe("OP3 point not stored, queued to solved (one NLP)",
             [op3_solve(url, round(com_x + 0.0023 * i, 4)) for i in range(4)], "s")
    if errors:
        print("console errors:", *errors, sep="\n  ")
    page.close()


def op3_solve(url: str, com_x: float) -> float:
    """Seconds from queueing one OP3 point the store lacks (an initial CoM X off the basin's samples,
    as Fig. 9's basins on demand ask) to its result stored."""
    condition = {"mass": 0.6, "hip_height": 0.19, "step_length": 0.0, "com_x": com_x, "direction": "forward",
                 "description": "paper"}
    t0 = time.perf_counter()
    job = httpx.post(url + "/api/solves", json={"model": "op3", "condition": condition}).json()
    while job["state"] in ("queued", "running"):
        time.sleep(0.05)
        job = httpx.get(f"{url}/api/solves/{job['id']}").json()
    assert job["state"] == "done", job
    return time.perf_counter() - t0


def measure(browser, url: str, repeats: int, moves: int, viewer: bool) -> None:
    panels, views = first_renders(browser, url, repeats, viewer)
    describe("first render, every panel, warm (reload)", panels)
    if views:
        describe("3D view canvas shown (loads after the panels)", views)
    page, errors = livepage.open_page(browser, url)
    masses = [round(0.6 + 0.05 * (i % 20), 2) for i in range(moves)]
    scales = [1.0, 0.5] * (moves // 2)
    # The panels in view follow a slider at once and the others catch up when it rests, so each slider
    # is timed at the top of the page (the reduced-order panels) and scrolled down to the OP3 ones.
    for where, selector in (("top", None), ("OP3 panels", "#sec_op3")):
        if selector:
            page.locator(selector).scroll_into_view_if_needed()
            page.evaluate(PAINTED)
        slider_moves(page, "mass", masses[:20])  # the first visit of each mass fetches its motion
        times, drawn = slider_moves(page, "mass", masses)
        describe(f"mass slider, {where} ({np.mean(drawn):.1f} panels redrawn)", times)
        slider_moves(page, "torque_scale", scales[:2])
        times, drawn = slider_moves(page, "torque_scale", scales)
        describe(f"torque slider, {where} ({np.mean(drawn):.1f} panels redrawn)", times)
    caught_up = [page.evaluate(CAUGHT_UP, ["mass", str(m)]) for m in masses[:max(moves // 3, 1)]]
    describe("every panel current after a mass move (a rest + draws)", caught_up)
    if errors:
        print("console errors:", *errors, sep="\n  ")
    page.close()


if __name__ == "__main__":
    main()
