"""Screenshots of the page for the docs, made by script: the real app and viewer on a copy of the
shipped database, driven by headless Debian Chromium at 1400x900.

Run: python scripts/screenshots.py [--out docs]
Writes page.png (the first screen), page_full.png (the whole page), viewer.png (the 3D view), and
op3_figures.png and lifting_figures.png (the OP3 and lifting panels, for docs/RESULTS.md).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bsb_explorer import livepage

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs", help="folder for the PNG files")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        db = livepage.working_db(Path(tmp) / "bsb.sqlite")
        with livepage.live_server(db, workers=0) as live, livepage.chromium() as browser:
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
            for name in ("page.png", "page_full.png", "viewer.png", "op3_figures.png", "lifting_figures.png"):
                print(args.out / name)
            if errors:
                raise SystemExit("console errors: " + "; ".join(errors))


if __name__ == "__main__":
    main()
