"""Screenshots of the page for the docs, made by script: the real app and viewer on a copy of the
shipped database, driven by headless Debian Chromium at 1400x900.

Run: python scripts/screenshots.py [--out docs] [--simulation-only]
Writes page.png (the first screen), page_full.png (the whole page), viewer.png (the 3D view),
op3_figures.png and lifting_figures.png (the OP3 and lifting panels, for docs/RESULTS.md), and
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs", help="folder for the PNG files")
    parser.add_argument("--simulation-only", action="store_true", help="only simulation_pair.png")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        db = livepage.working_db(Path(tmp) / "bsb.sqlite")
        with livepage.live_server(db, workers=0) as live, livepage.chromium() as browser:
            if args.simulation_only:
                simulation_pair(browser, live, db, args.out / "simulation_pair.png")
                print(args.out / "simulation_pair.png")
                return
            page, errors = livepage.open_page(browser, live.url + "/?mass=1.5&overlay_lipm=1")
            frame = page.frame_locator("#viewer_frame")
            frame.locator("canvas").first.wait_for(timeout=20_000)
            # Headless Chromium renders WebGL in software, and viser says so in a notice: not for the docs.
            notice = frame.locator(".mantine-Notification-closeButton")
            time.sleep(2.0)
            for i in range(notice.count()):
                notice.nth(i).click()
            time.sleep(1.0)
            page.screenshot(path=args.out / "page.png")
            page.screenshot(path=args.out / "page_full.png", full_page=True)
            page.locator("#viewer_panel").screenshot(path=args.out / "viewer.png")
            # The paper's OP3 and lifting figures as the page draws them from the shipped results, for
            # docs/RESULTS.md: at 0.6 kg, whose basin is stored beside the unloaded one, without the
            # sticky top bar that would cover the top of a panel scrolled into view.
            figures, more_errors = livepage.open_page(browser, live.url + "/?mass=0.6&show_viewer=0")
            errors += more_errors
            figures.add_style_tag(content=".topbar { position: static !important; }")
            figures.locator("#op3_grid").screenshot(path=args.out / "op3_figures.png")
            figures.locator("#lifting_grid").screenshot(path=args.out / "lifting_figures.png")
            simulation_pair(browser, live, db, args.out / "simulation_pair.png")
            for name in ("page.png", "page_full.png", "viewer.png", "op3_figures.png", "lifting_figures.png",
                         "simulation_pair.png"):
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
