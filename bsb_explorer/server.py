"""`bsb-explorer serve`: the API, the page and the job queue in one uvicorn process (plus its workers),
with the 3D viewer on its own port.

With no --db it works on the user's copy of the shipped database (made on first start, so the
installed package is never written), and merges in the rows of a newer shipped database after an
upgrade. Listening beyond loopback requires a token for writes. Requests must name this server in
their Host header (loopback names, and the served name when bound elsewhere), and X-Forwarded-For is
believed only from the proxies named by --forwarded-allow-ips.
"""

from __future__ import annotations

import ipaddress
import logging
import os
import secrets
import socket
import sys
from pathlib import Path

import uvicorn

from . import paths
from .api.app import create_app
from .api.guard import LOOPBACK_NAMES
from .store import Store

log = logging.getLogger(__name__)
TOKEN_ENV = "BSB_EXPLORER_TOKEN"


def is_loopback(host: str) -> bool:
    """Whether `host` only listens on this machine (a name other than localhost counts as not)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def read_token_file(path: str | Path) -> str:
    """The token kept in a file (its first line): unlike --token, it does not show in the process list."""
    lines = Path(path).read_text().splitlines()
    token = lines[0].strip() if lines else ""
    if not token:
        raise SystemExit(f"bsb-explorer: {path} holds no token")
    return token


def allowed_hosts(host: str, extra: list[str] | tuple[str, ...] = ()) -> set[str]:
    """The Host names the server answers to: loopback names, plus `host` when it binds a name or an
    address of its own, plus this machine's names when it binds every address (0.0.0.0, ::), plus
    `extra` (--allowed-hosts)."""
    names = set(LOOPBACK_NAMES) | set(extra)
    if not is_loopback(host):
        if host in ("", "0.0.0.0", "::"):
            names |= {socket.gethostname(), socket.getfqdn()}
        else:
            names.add(host)
    return {n.lower() for n in names if n}


def write_token(host: str, token: str | None) -> str | None:
    """The token writes need: `token`, else $BSB_EXPLORER_TOKEN; beyond loopback one is required, so a
    random one is made and printed when neither is given."""
    token = token or os.environ.get(TOKEN_ENV) or None
    if token is None and not is_loopback(host):
        token = secrets.token_urlsafe(24)
        print(f"bsb-explorer: listening on {host}; POST and DELETE need  Authorization: Bearer {token}",
              file=sys.stderr)
    return token


def prepare_db(db: str | Path | None) -> Path:
    """The database to serve: `db`, or the user's copy of the shipped one, brought up to date with
    a newer shipped build (its new results merged in, the user's own kept)."""
    path = paths.writable_db(db)
    shipped = paths.shipped_db()
    if db is None and shipped.exists():
        source = Store(shipped, readonly=True)
        build = source.meta("build_id")
        source.close()
        store = Store(path)
        if build is not None and store.meta("shipped_build_id") != build:
            added = store.merge_from(shipped)
            store.set_meta("shipped_build_id", build)
            log.info("merged %d results from the shipped database", added)
        store.close()
    return path


def serve(host: str = "127.0.0.1", port: int = 8000, viewer_port: int | None = 8080, db: str | Path | None = None,
          workers: int | None = None, dask_scheduler: str | None = None, token: str | None = None, *,
          token_file: str | Path | None = None, forwarded_allow_ips: str | None = None,
          extra_hosts: list[str] | tuple[str, ...] = ()) -> None:
    """Run the server until interrupted; `viewer_port` None runs it without the 3D view.
    `forwarded_allow_ips` (comma-separated addresses or networks, "*" for any) are the proxies whose
    X-Forwarded-For / -Proto headers are believed; None believes no one."""
    if token_file is not None:
        token = read_token_file(token_file)
    path = prepare_db(db)
    token = write_token(host, token)
    viewer = None
    if viewer_port is not None:
        from .viewer import Viewer  # viser: only when the 3D view is wanted

        # The view is as private as writes, and answers the same host names.
        viewer = Viewer(host=host, port=viewer_port, token=token, allowed_hosts=allowed_hosts(host, extra_hosts))
    app = create_app(path, workers, dask_scheduler, token, viewer,
                     allowed_hosts=allowed_hosts(host, extra_hosts), warm_up=True)
    print(f"bsb-explorer: http://{host}:{port}/  (database {path})", file=sys.stderr)
    try:
        # No access log: at thousands of requests a second it costs more than the requests.
        # uvicorn would believe X-Forwarded-For from 127.0.0.1 by default: any local process could then
        # pose as any client (the per-client cap); only configured proxies are believed.
        uvicorn.run(app, host=host, port=port, access_log=False, log_level="warning",
                    proxy_headers=forwarded_allow_ips is not None, forwarded_allow_ips=forwarded_allow_ips or "")
    finally:
        if viewer is not None:
            viewer.close()
