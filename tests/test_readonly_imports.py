"""Reading what is stored loads no solver: the GET routes serving stored curves and `bsb-explorer summary`
run in a fresh interpreter without CasADi ever being imported, and the settings that key the shipped
results are the registered families' pure data."""

import json
import shutil
import subprocess
import sys
import textwrap

import orjson
import pytest

from bsb_explorer import paths, registry
from bsb_explorer.store import Store

READ_ONLY = textwrap.dedent("""
    import sys
    import bsb_explorer
    from fastapi.testclient import TestClient
    from bsb_explorer.api.app import create_app
    from bsb_explorer.cli import main

    db = sys.argv[1]
    with TestClient(create_app(db, workers=0), base_url="http://127.0.0.1") as client:
        for url in ("/api/bsb/curve?torque_scale=1&bos_scale=1&direction=forward",
                    "/api/bsb/point?torque_scale=1&bos_scale=1&direction=forward&mass=0.5",
                    "/api/op3/height-curve?mass=0.6&step_length=0", "/api/op3/basin?mass=0.6&hip_height=0.19",
                    "/api/lifting?task=hold&constraint=bsb&mass=0.6", "/api/summary", "/api/models"):
            response = client.get(url)
            assert response.status_code == 200, (url, response.text)
        # both critical-mass readings, with their intervals, are read from the stored points here
        curve = client.get("/api/op3/mass-curve?com_y=0.22&step_length=0").json()
        for reading in (curve, curve["com_y_reading"]):
            low, high = reading["critical_mass_interval"]
            assert low <= reading["critical_mass"] <= high, reading
    assert main(["summary", "--db", db, "--json"]) == 0
    loaded = [m for m in ("casadi", "pinocchio") if m in sys.modules]
    print("LOADED", loaded, file=sys.stderr)
    sys.exit(1 if "casadi" in sys.modules else 0)
""")


@pytest.fixture(scope="module")
def shipped_copy(tmp_path_factory):
    """The shipped database, copied: the app opens its file for writing."""
    path = tmp_path_factory.mktemp("shipped") / "bsb.sqlite"
    shutil.copy(paths.shipped_db(), path)
    return path


def test_stored_curves_and_the_summary_are_served_without_casadi(shipped_copy):
    run = subprocess.run([sys.executable, "-c", READ_ONLY, str(shipped_copy)], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    summary = json.loads(run.stdout)
    assert len(summary["rows"]) == len(Store(paths.shipped_db(), readonly=True).summary()) > 0


def test_the_families_settings_hash_to_the_shipped_databases_keys():
    manifest = orjson.loads((paths.shipped_db().parent / paths.MANIFEST_NAME).read_bytes())
    assert manifest["settings_hash"] == {m: registry.settings_hash(m) for m in manifest["settings_hash"]}
    # as JSON holds them: the settings' tuples (joint ranges, collision pairs) come back as lists
    assert manifest["solver_settings"] == {m: orjson.loads(orjson.dumps(registry.settings(m)))
                                           for m in manifest["solver_settings"]}
    store = Store(paths.shipped_db(), readonly=True)
    stored = dict(store.db.execute("SELECT model, settings_hash FROM results GROUP BY model").fetchall())
    assert stored == {m: registry.settings_hash(m) for m in ("reduced", "op3", "lifting")}
    store.close()

