"""Speed of the page in a real browser (headless Debian Chromium) against the real app on loopback:
the first render of every panel with warm caches, and a slider update drawn from stored data.
Targets (docs/BENCHMARKS.md): first render <= 1.5 s, slider update <= 100 ms.

Run: python benchmarks/page.py [--repeats 5] [--moves 30]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from bsb_explorer import livepage

# One slider move measured in the page: from the input event to the redraw having been painted
# (the page's bsb:rendered event, then one animation frame).
MOVE = """async ([id, value]) => {
  const el = document.getElementById(id);
  const drawn = new Promise((done) => document.addEventListener('bsb:rendered', (e) => done(e.detail), { once: true }));
  const t0 = performance.now();
  el.value = value;
  el.dispatchEvent(new Event('input', { bubbles: true }));
  const detail = await drawn;
  await new Promise((painted) => requestAnimationFrame(() => painted()));
  return { ms: performance.now() - t0, drawn: detail.drawn };
}"""

# Time from the start of navigation to every panel drawn, and the share spent before app.js ran.
FIRST_RENDER = """() => new Promise((resolve) => {
  const report = () => resolve({ ready: performance.now(),
    script: performance.getEntriesByType('resource').find((e) => e.name.endsWith('/app.js'))?.responseEnd ?? null });
  if (document.body.dataset.ready === '1') report(); else document.addEventListener('bsb:ready', report, { once: true });
})"""


def describe(name: str, values: list[float], unit: str = "ms") -> None:
    v = np.asarray(values)
    print(f"{name:<46} n={v.size:3d}  median {np.median(v):7.1f} {unit}  p90 {np.percentile(v, 90):7.1f} {unit}"
          f"  max {v.max():7.1f} {unit}")


def first_renders(browser, url: str, repeats: int) -> list[float]:
    page, _ = livepage.open_page(browser, url)  # cold: fills the browser's and the server's caches
    times = []
    for _ in range(repeats):
        page.reload()
        times.append(page.evaluate(FIRST_RENDER)["ready"])
    page.close()
    return times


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
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        db = livepage.working_db(Path(tmp) / "bsb.sqlite")
        with livepage.live_server(db, workers=0) as live, livepage.chromium() as browser:
            # Headless Chromium draws the 3D view with SwiftShader, on the CPU the charts use too, so the
            # page is timed with the view and without it (a GPU takes that load off in a real browser).
            for label, query in (("3D view on", ""), ("3D view off", "?show_viewer=0")):
                print(f"-- {label}")
                measure(browser, live.url + "/" + query, args.repeats, args.moves)


def measure(browser, url: str, repeats: int, moves: int) -> None:
    describe("first render, every panel, warm (reload)", first_renders(browser, url, repeats))
    page, errors = livepage.open_page(browser, url)
    masses = [round(0.6 + 0.05 * (i % 20), 2) for i in range(moves)]
    slider_moves(page, "mass", masses[:20])  # the first visit of each mass fetches its motion
    times, drawn = slider_moves(page, "mass", masses)
    describe(f"mass slider update, stored ({np.mean(drawn):.0f} panels redrawn)", times)
    scales = [1.0, 0.5] * (moves // 2)
    slider_moves(page, "torque_scale", scales[:2])
    times, drawn = slider_moves(page, "torque_scale", scales)
    describe(f"torque slider update, stored ({np.mean(drawn):.0f} panels redrawn)", times)
    if errors:
        print("console errors:", *errors, sep="\n  ")
    page.close()

if __name__ == "__main__":
    main()
