"""Schemathesis over the app's OpenAPI: generated requests, valid and not, never get a 5xx."""

import tempfile
import warnings
from pathlib import Path

import schemathesis
from hypothesis import HealthCheck, settings

from bsb_explorer.api.app import create_app
from bsb_explorer.api.guard import LOOPBACK_NAMES

warnings.filterwarnings("ignore", module="starlette.testclient")
# workers=0: generated solves only queue, so the fuzzing writes rows but starts no processes.
# Schemathesis's ASGI client names the host "testserver".
_tmp = tempfile.TemporaryDirectory()  # removed at exit
app = create_app(Path(_tmp.name) / "bsb.sqlite", workers=0, allowed_hosts={*LOOPBACK_NAMES, "testserver"})
schema = schemathesis.openapi.from_asgi("/openapi.json", app)


@schema.parametrize()
@settings(max_examples=20, deadline=None, suppress_health_check=list(HealthCheck))
def test_no_server_errors(case):
    response = case.call()
    assert response.status_code < 500, f"{case.method} {case.formatted_path} -> {response.status_code}: {response.text}"
