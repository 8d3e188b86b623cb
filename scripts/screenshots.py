"""Screenshots of the page for the docs, made by script: the real app and viewer on a copy of the
shipped database, driven by headless Debian Chromium at 1400x900.

Run: python scripts/screenshots.py [--out docs]
Writes page.png (the first screen), page_full.png (the whole page) and viewer.png (the 3D view).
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
            for name in ("page.png", "page_full.png", "viewer.png"):
                print(args.out / name)
            if errors:
                raise SystemExit("console errors: " + "; ".join(errors))


if __name__ == "__main__":
    main()
