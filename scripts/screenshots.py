"""Screenshots of the page for the docs, made by script: the real app and viewer on a copy of the
shipped database, driven by headless Debian Chromium (1400x900 unless said).

Run: python scripts/screenshots.py [--out docs] [--simulation-only]
Writes page.png (the first screen), page_full.png (the whole page), viewer.png (the 3D view),
op3_figures.png and lifting_figures.png (the OP3 and lifting panels, for docs/RESULTS.md), the
teaching views: lesson.png (a lesson step), compare.png (a pinned condition beside the current one,
with both 3D views), projector.png (the high-contrast theme), phone.png (390x844), push.png (push and
recover: 0.9 and 1.1 x BSB side by side), and
simulation_pair.png: the 3D view of two simulated pushes of the OP3 side by side, a recovery (0.8 x
its BSB) and a fall (1.2 x), each with its planned motion as a ghost, held near the end of the run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

import httpx

from bsb_explorer import livepage
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.store import Store

ROOT = Path(__file__).resolve().parents[1]
WAIT_MS = 120_000  # generous: on a loaded machine a page with the 3D view can take tens of seconds
SHOTS = ("page.png", "page_full.png", "viewer.png", "op3_figures.png", "lifting_figures.png", "lesson.png",
         "compare.png", "projector.png", "phone.png", "push.png", "simulation_pair.png")


def tall_page(browser, url: str):
    """`url` in a 1400x1300 window, once drawn: tall enough for two stacked 3D views (Chromium does
    not paint a frame out of sight)."""
    page = browser.new_page(viewport={"width": 1400, "height": 1300})
    page.goto(url, timeout=WAIT_MS)
    page.wait_for_function("document.body.dataset.ready === '1'", timeout=WAIT_MS)
    return page


def settle_view(page, frame: str = "#viewer_frame", seconds: float = 3.0) -> None:
    """Wait for a 3D view's canvas and its first frames (the view fades its scene in)."""
    page.frame_locator(frame).locator("canvas").first.wait_for(timeout=WAIT_MS)
    time.sleep(seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs", help="folder for the PNG files")
    parser.add_argument("--simulation-only", action="store_true", help="only simulation_pair.png")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        db = livepage.working_db(Path(tmp) / "bsb.sqlite")
        # One worker, as `bsb-explorer serve` runs: push and recover simulates what the store lacks.
        with livepage.live_server(db, workers=1) as live, livepage.chromium() as browser:
            if args.simulation_only:
                simulation_pair(browser, live, db, args.out / "simulation_pair.png")
                print(args.out / "simulation_pair.png")
                return
            page, errors = livepage.open_page(browser, live.url + "/?mass=1.5&overlay_lipm=1", WAIT_MS)
            settle_view(page)
            page.screenshot(path=args.out / "page.png")
            page.screenshot(path=args.out / "page_full.png", full_page=True)
            page.locator("#viewer_panel").screenshot(path=args.out / "viewer.png")
            page.close()
            # The paper's OP3 and lifting figures as the page draws them from the shipped results, for
            # docs/RESULTS.md: at 0.6 kg, whose basin is stored beside the unloaded one, without the
            # sticky top bar that would cover the top of a panel scrolled into view.
            figures, more = livepage.open_page(browser, live.url + "/?mass=0.6&show_viewer=0", WAIT_MS)
            errors += more
            figures.add_style_tag(content=".topbar { position: static !important; }")
            figures.locator("#op3_grid").screenshot(path=args.out / "op3_figures.png")
            figures.locator("#lifting_grid").screenshot(path=args.out / "lifting_figures.png")
            figures.close()
            # A lesson step: the torque-limited one, its notes on the charts and its words.
            lesson, more = livepage.open_page(browser, live.url + "/?show_viewer=0#lesson=3", WAIT_MS)
            errors += more
            lesson.wait_for_function("document.getElementById('lesson').dataset.drawn === '3'", timeout=WAIT_MS)
            lesson.evaluate("window.scrollTo(0, 0)")
            lesson.screenshot(path=args.out / "lesson.png")
            lesson.close()
            # Compare: the paper's reference condition pinned, half the torque limit beside it.
            # A taller window, so both 3D views are on screen (Chromium does not paint a frame out of sight).
            compare = tall_page(browser, live.url + "/?mass=0.6")
            compare.click("#compare")
            compare.evaluate("document.getElementById('torque_scale').value = '0.5';"
                             "document.getElementById('torque_scale').dispatchEvent(new Event('change'));")
            compare.wait_for_function("document.getElementById('fig4_torque').data"
                                      ".some((t) => (t.name || '').startsWith('pinned'))", timeout=WAIT_MS)
            settle_view(compare, "#viewer_frame_pin", 12.0)
            compare.evaluate("window.scrollTo(0, 0)")
            compare.screenshot(path=args.out / "compare.png")
            compare.close()
            projector, more = livepage.open_page(browser, live.url + "/?projector=1&show_viewer=0", WAIT_MS)
            errors += more
            projector.screenshot(path=args.out / "projector.png")
            projector.close()
            phone = browser.new_page(viewport={"width": 390, "height": 844}, is_mobile=True, has_touch=True)
            phone.goto(live.url + "/?show_viewer=0#lesson=2", timeout=WAIT_MS)
            phone.wait_for_function("document.getElementById('lesson').dataset.drawn === '2'", timeout=WAIT_MS)
            phone.screenshot(path=args.out / "phone.png")
            phone.close()
            # Push and recover at the paper's reference condition: 0.9 and 1.1 x BSB in the two frames.
            pushed = tall_page(browser, live.url + "/?mass=1")
            pushed.click("#push_recover")
            pushed.wait_for_function("['done', 'failed'].includes(document.getElementById('push_state').dataset.state)",
                                     timeout=WAIT_MS)
            settle_view(pushed, "#viewer_frame_pin", 12.0)
            pushed.locator("#viewer_panel").screenshot(path=args.out / "push.png")
            pushed.close()
            simulation_pair(browser, live, db, args.out / "simulation_pair.png")
            for name in SHOTS:
                print(args.out / name)
            if errors:
                raise SystemExit("console errors: " + "; ".join(errors))


PAIR = Op3Condition(mass=0.6, hip_height=0.19, step_length=0.0)
PAIR_PUSHES = {"recovery": 0.8, "fall": 1.2}
PAIR_AT = 1.2
"""s after the push at which both views are held: the recovery has come to rest, the fall lies on the ground."""


def simulation_pair(browser, live, db: Path, out: Path) -> None:
    """Simulate PAIR pushed with PAIR_PUSHES, store both runs, show each in a view of its own and
    screenshot the two frames side by side."""
    from bsb_explorer.problems.op3_bsb import solve_op3
    from bsb_explorer.simulation import cases

    store = Store(db)
    bsb = solve_op3(PAIR, warm=store.get_result(PAIR))
    condition = {k: v for k, v in PAIR.key().items() if k != "model"}
    frames = []
    for name, k in PAIR_PUSHES.items():
        run = cases.simulate_op3(PAIR, k, bsb=bsb)
        store.put_simulation_run(run)
        key = f"screenshot{name}view0"
        body = {"model": "op3", "condition": condition, "velocity_scale": k, "variant": "ideal"}
        httpx.post(f"{live.url}/api/viewer/simulation", params={"view": key}, json=body).raise_for_status()
        ws = f"ws://127.0.0.1:{live.viewer.port}/view/{key}"
        frames.append((key, f"{live.viewer.url}/?websocket={quote(ws, safe='')}", f"{k:g} x BSB: {run['outcome']}"))
    store.close()
    # each view opened as a page of its own (the viewer answers only pages of its allowed origins),
    # then the two shots put side by side
    shots = []
    for key, url, caption in frames:
        page = browser.new_page(viewport={"width": 692, "height": 580})
        page.goto(url)
        page.locator("canvas").first.wait_for(timeout=60_000)
        time.sleep(2.0)
        live.viewer.hold_at(PAIR_AT, key)
        time.sleep(1.5)
        shots.append((page.screenshot(), caption))
        page.close()
    _side_by_side(shots, out)


def _side_by_side(shots: list[tuple[bytes, str]], out: Path) -> None:
    """PNG shots next to each other, each with its caption underneath."""
    import io

    from PIL import Image, ImageDraw

    images = [Image.open(io.BytesIO(png)).convert("RGB") for png, _ in shots]
    gap, caption = 8, 36
    width = sum(im.width for im in images) + gap * (len(images) - 1)
    sheet = Image.new("RGB", (width, max(im.height for im in images) + caption), "white")
    draw, x = ImageDraw.Draw(sheet), 0
    for im, (_, text) in zip(images, shots):
        sheet.paste(im, (x, 0))
        draw.text((x + im.width // 2 - 4 * len(text), im.height + 10), text, fill="black")
        x += im.width + gap
    sheet.save(out)


if __name__ == "__main__":
    main()
