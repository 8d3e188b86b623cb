"""The precomputed simulation suite: its conditions per family, and the incremental build."""

import pytest

from bsb_explorer import paths
from bsb_explorer.precompute import precompute, suite_names
from bsb_explorer.simulation import suite, validate
from bsb_explorer.store import Store, copy_database


def _row(condition: dict, variant: str) -> dict:
    fake = {"balanced": True, "outcome": "balanced", "recovered": True, "reference": "from_start",
            "foot_tilt_max": 0.0, "contact_changes": 0, "settle_time": 0.5, "initial_velocity": 0.1,
            "bsb_velocity": 0.4}
    return {"condition": condition, "variant": variant, **validate.largest_balancing(lambda k: fake)}


def test_every_family_of_the_suite_is_a_precompute_suite():
    assert {f"simulation-{f}" for f in suite.FAMILIES} | {"simulation"} <= set(suite_names())
    basin = suite.conditions("basin")
    assert {c["direction"] for c in basin} == {"forward", "backward"} and all(c["com_x"] is not None for c in basin)
    op3 = suite.conditions("op3")
    assert len(op3) == len(suite.OP3_HIP_HEIGHTS) * len(suite.OP3_MASSES) * 2
    assert [c["task"] for c in suite.conditions("lifting")] == ["hold", "hold", "release"]
    with pytest.raises(ValueError, match="unknown simulation family"):
        suite.conditions("walker")


def test_a_condition_is_missing_until_both_variants_are_stored(tmp_path):
    store = Store(tmp_path / "s.sqlite")
    keys = suite.conditions("op3")[:2]
    assert suite._missing(store, keys) == keys
    store.put_simulations([_row(keys[0], "ideal")])
    assert suite._missing(store, keys) == keys  # servo still missing
    store.put_simulations([_row(keys[0], "servo")])
    assert suite._missing(store, keys) == keys[1:]


def test_a_change_of_the_simulation_settings_retires_the_stored_rows(tmp_path):
    from bsb_explorer.simulation.settings import settings

    condition = suite.conditions("op3")[0]
    Store(tmp_path / "s.sqlite").put_simulations([_row(condition, "ideal")])
    assert len(Store(tmp_path / "s.sqlite").simulations("op3")) == 1
    stiffer = lambda: settings() | {"controller": {**settings()["controller"], "kp": 30.0}}  # noqa: E731
    changed = Store(tmp_path / "s.sqlite", simulation_settings=stiffer)
    assert changed.simulations("op3") == [] and changed.simulation_counts() == {}
    assert suite._missing(changed, [condition]) == [condition]


@pytest.mark.slow
def test_the_lifting_family_builds_once_and_then_is_skipped(tmp_path):
    db = tmp_path / "bsb.sqlite"
    copy_database(paths.shipped_db(), db)
    first = precompute(db, suite="simulation-lifting", workers=1, progress=False)
    assert first["simulations"]["last_build"]["conditions"] == 3
    assert first["simulations"]["counts"] == {"lifting/ideal": 3, "lifting/servo": 3}
    again = precompute(db, suite="simulation-lifting", workers=1, progress=False)
    assert again["simulations"]["last_build"]["conditions"] == 0
    rows = Store(db, readonly=True).simulations("lifting", "ideal")
    assert all(isinstance(r["pushes"][0]["balanced"], bool) for r in rows)
