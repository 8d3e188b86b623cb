"""The page for real, in-process: the app and its 3D viewer under uvicorn on loopback, and headless
Chromium to drive it. Shared by the browser tests, scripts/screenshots.py and benchmarks/page.py.

Chromium is Debian's (/usr/bin/chromium), never a downloaded one; Playwright is a test dependency and
imported only when a browser is asked for.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import uvicorn

from . import paths
from .api.app import create_app
from .viewer import Viewer

CHROMIUM = "/usr/bin/chromium"
# --disable-dev-shm-usage: a container's /dev/shm can be as small as 64 MB, too small for the 3D views.
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage"]
VIEWPORT = {"width": 1400, "height": 900}
# Small stand-in for the shipped database: the paper's reference condition and one neighbour per axis.
FALLBACK_SWEEPS = [(1.0, 1.0), (0.5, 1.0), (1.0, 2.0)]


def free_port() -> int:
    """A TCP port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def working_db(target: Path) -> Path:
    """A writable database at `target`: a copy of the shipped one (SQLite's backup API, so a database
    still being built copies consistently), with any of FALLBACK_SWEEPS it lacks solved here (about
    5 s a sweep), so the page always has the paper's reference curves to draw. The copy's jobs are
    dropped: a build's queued jobs would otherwise run ahead of the caller's."""
    shipped = paths.shipped_db()
    from .jobs import sweep_task
    from .store import Store, copy_database

    if shipped.exists():
        copy_database(shipped, target)

    store = Store(target)
    try:
        for torque_scale, bos_scale in FALLBACK_SWEEPS:
            fixed = {"torque_scale": torque_scale, "bos_scale": bos_scale, "direction": "forward"}
            if store.curve_summary("reduced", fixed) is None:
                store.put_sweep(sweep_task({"model": "reduced", "condition": fixed}, lambda done, total: None))
        store.clear_jobs()
    finally:
        store.close()
    return target


@dataclass
class LiveServer:
    """A running app: its URL, the viewer it drives, and the uvicorn server (to stop it)."""

    url: str
    viewer: Viewer
    server: uvicorn.Server = field(repr=False)


@contextmanager
def live_server(db: Path, workers: int = 1, warm_up: bool = False) -> Iterator[LiveServer]:
    """Serve `db` with the real app, a job queue of `workers` processes (building the on-demand NLPs
    while idle if `warm_up`, as `bsb-explorer serve` does) and a viser viewer, each on a free loopback
    port, for the duration of the block."""
    viewer = Viewer(port=free_port())
    port = free_port()
    app = create_app(db, workers=workers, viewer=viewer, warm_up=warm_up)
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, name="uvicorn", daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            viewer.close()
            raise RuntimeError("the app did not start")
        time.sleep(0.05)
    try:
        yield LiveServer(f"http://127.0.0.1:{port}", viewer, server)
    finally:
        server.should_exit = True
        thread.join(timeout=15)
        viewer.close()


@contextmanager
def chromium() -> Iterator[Any]:
    """A headless Debian Chromium (a Playwright Browser)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            yield browser
        finally:
            browser.close()


class Relaunching:
    """A Chromium, and one page of `url` shared by many callers, both started again (with their
    Playwright driver) when a crash has taken them down: a crash then costs the caller it happened
    to, not every caller after it. A context manager; leaving it stops the browser and the driver."""

    def __init__(self, url: str) -> None:
        self._url = url
        self._playwright: Any = None
        self._browser: Any = None
        self._shared: tuple[Any, list[str]] | None = None

    def __enter__(self) -> Relaunching:
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop()

    def browser(self) -> Any:
        """The running browser, launched again first if it (or its driver) no longer answers."""
        from playwright.sync_api import Error

        if self._browser is not None:
            try:
                self._browser.new_context().close()  # a round trip to the browser through the driver
                return self._browser
            except Error:
                self._stop()
        from playwright.sync_api import sync_playwright

        self._playwright = sync_playwright().start()
        self._browser = self._playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        return self._browser

    def shared_page(self) -> tuple[Any, list[str]]:
        """The shared page (see `open_page`), opened again in a new browser should the old one be gone."""
        browser = self.browser()
        if self._shared is None or self._shared[0].context.browser is not browser:
            self._shared = open_page(browser, self._url)
        return self._shared

    def _stop(self) -> None:
        from playwright.sync_api import Error

        # After a crash closing can fail; what is left is gone with the driver either way.
        for close in (self._browser and self._browser.close, self._playwright and self._playwright.stop):
            try:
                if close:
                    close()
            except Error:
                pass
        self._playwright = self._browser = self._shared = None


def open_page(browser: Any, url: str, timeout_ms: float = 30_000) -> tuple[Any, list[str]]:
    """A 1400x900 page at `url`, returned once every panel is drawn (the page sets data-ready), with
    the list that collects its console errors and uncaught exceptions from then on (iframes included)."""
    page = browser.new_page(viewport=VIEWPORT)
    errors: list[str] = []
    # A console error's location names the resource that failed to load (a 404's address).
    page.on("console", lambda m: errors.append(f"console: {m.text} {m.location.get('url', '')}".rstrip())
            if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"exception: {e}"))
    page.goto(url)
    page.wait_for_function("document.body.dataset.ready === '1'", timeout=timeout_ms)
    return page, errors
