"""The results store: schema, round trips, keys that never mix settings, jobs."""

import shutil
import sqlite3

import numpy as np
import pytest
from conftest import CURVE

from bsb_explorer import paths
from bsb_explorer.conditions import Op3Condition, ReducedCondition, stable_hash
from bsb_explorer.store import SCHEMA_VERSION, FileInUse, QueueFull, Store, blob_digits, condition_columns


def test_new_file_is_wal_with_current_schema_and_a_column_per_parameter(store):
    assert store.db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert store.db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    assert set(condition_columns()) <= set(store.db["results"].columns_dict)
    assert {"torque_scale", "hip_height", "step_length", "task", "constraint"} <= set(condition_columns())


def test_reopening_keeps_data_and_a_newer_schema_is_refused(tmp_path, curve_solves):
    path = tmp_path / "bsb.sqlite"
    Store(path).put_results(curve_solves)
    assert Store(path).counts()["results"] == {"reduced": 3}
    sqlite3.connect(path).execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(RuntimeError, match="newer"):
        Store(path)


def test_result_round_trip_keeps_outcome_exactly_and_trajectory_to_storage_precision(store, curve_solves):
    original = curve_solves[1]
    store.put_results([original])
    back = store.get_result(ReducedCondition(mass=0.5))
    assert set(back) == set(original)
    for key in ("model", "condition", "settings_hash", "velocity", "success", "status", "iterations",
                "solve_time_s", "active", "momentum_rates"):
        assert back[key] == original[key], key
    rtol = 10.0 ** (1 - blob_digits("reduced"))  # rounding to the stored significant digits
    np.testing.assert_allclose(back["trajectory"]["q"], original["trajectory"]["q"], rtol=rtol, atol=1e-12)
    assert back["trajectory"]["joint_names"] == original["trajectory"]["joint_names"]


def test_results_of_other_settings_are_refused_and_never_read(store, curve_solves):
    stale = {**curve_solves[0], "settings_hash": "0000000000000000"}
    with pytest.raises(ValueError, match="settings"):
        store.put_results([stale])
    assert store.counts()["results"] == {}
    store.put_results(curve_solves)
    store._settings["reduced"] = ({"other": True}, "ffffffffffffffff")  # as if the solver changed
    assert store.get_result(ReducedCondition(mass=0.5)) is None
    assert store.curve("reduced", CURVE) is None


def test_curve_points_sorted_by_mass_and_stored_only_once_swept(store, curve_solves):
    store.put_results(curve_solves[::-1])
    curve = store.curve("reduced", CURVE)
    assert [p["mass"] for p in curve["points"]] == [0.0, 0.5, 1.0]
    assert curve["stored"] is False and curve["summary"] is None
    summary = {"critical_mass": 0.5, "transition_mass": 0.2}
    store.put_sweep({"condition": CURVE, "points": curve_solves, "summary": summary})
    assert store.curve("reduced", CURVE)["stored"] is True
    assert store.summary() == [{**CURVE, **summary}]


def test_float_noise_in_a_condition_finds_the_same_row(store, curve_solves):
    store.put_results(curve_solves)
    assert store.get_result(ReducedCondition(torque_scale=0.1 + 0.9, mass=0.1 * 5)) is not None
    assert len(store.curve("reduced", {**CURVE, "torque_scale": 0.3 + 0.7})["points"]) == 3


def test_jobs_dedupe_by_key_cap_per_client_and_requeue(store):
    job, created = store.submit_job("solve", "k1", {"x": 1}, client="a", max_queued=2)
    again, created_again = store.submit_job("solve", "k1", {"x": 1}, client="a", max_queued=2)
    assert created and not created_again and again["id"] == job["id"]
    store.submit_job("solve", "k2", {}, client="a", max_queued=2)
    with pytest.raises(QueueFull):
        store.submit_job("solve", "k3", {}, client="a", max_queued=2)
    store.submit_job("solve", "k3", {}, client="b", max_queued=2)
    with pytest.raises(sqlite3.IntegrityError):  # the database itself forbids two live jobs per key
        store.db.execute("INSERT INTO jobs (key, kind, payload, state) VALUES ('k1', 'solve', '{}', 'queued')")

    claimed = store.claim_job("test")
    assert claimed["id"] == job["id"] and claimed["state"] == "running"
    assert store.requeue_interrupted(max_attempts=2) == 1
    assert store.job(job["id"])["state"] == "queued"
    store.claim_job("test")
    store.requeue_interrupted(max_attempts=2)
    assert store.job(job["id"])["state"] == "failed"
    assert "interrupted" in store.job(job["id"])["error"]
    assert store.submit_job("solve", "k1", {})[1]  # a failed key may be asked again


def test_cancel_queued_and_running_jobs_once(store):
    job, _ = store.submit_job("solve", "k", {})
    cancelled, was = store.cancel_job(job["id"])
    assert cancelled["state"] == "cancelled" and was == "queued"
    assert store.cancel_job(job["id"]) == (cancelled, None)  # once only
    running, _ = store.submit_job("solve", "r", {})
    store.claim_job("test")
    assert store.cancel_job(running["id"]) == (store.job(running["id"]), "running")
    store.finish_job(running["id"], "done")  # a result arriving after the cancel changes nothing
    assert store.job(running["id"])["state"] == "cancelled"
    assert store.cancel_job(999) == (None, None)


def test_job_ids_are_random_and_listed_newest_first(store):
    made = [store.submit_job("solve", f"k{i}", {}, owner="a" if i % 2 else "b")[0] for i in range(6)]
    ids = [j["id"] for j in made]
    assert any(b - a != 1 for a, b in zip(ids, ids[1:]))  # not counted up
    assert all(0 < i < 2**53 for i in ids)
    assert [j["id"] for j in store.jobs()] == ids[::-1]
    assert [j["id"] for j in store.jobs(owner="a")] == ids[1::2][::-1]


def test_claim_is_fair_across_clients(store):
    for i in range(3):
        store.submit_job("solve", f"a{i}", {}, client="a")
    store.submit_job("solve", "b0", {}, client="b")
    first = store.claim_job("w", per_client=1)
    assert first["client"] == "a"
    assert store.claim_job("w", per_client=1)["client"] == "b"  # a already runs one: b's turn
    assert store.claim_job("w", per_client=1) is None  # both at their limit; a's others wait
    store.finish_job(first["id"], "done")
    assert store.claim_job("w", per_client=1)["client"] == "a"


def test_the_last_failure_of_a_key(store):
    job, _ = store.submit_job("solve", "k", {})
    assert store.last_failure("k") is None
    store.claim_job("w")
    store.finish_job(job["id"], "failed", "too long")
    assert store.last_failure("k")["error"] == "too long"


def test_jobs_that_ended_long_ago_are_pruned_and_live_ones_kept(store):
    ended = {state: store.submit_job("solve", state, {})[0]["id"] for state in ("done", "failed", "cancelled")}
    live = store.submit_job("solve", "live", {})[0]["id"]
    for state, job_id in ended.items():
        store.db.execute("UPDATE jobs SET state = ?, finished = 100.0 WHERE id = ?", [state, job_id])
    recent = store.submit_job("solve", "recent", {})[0]["id"]
    store.db.execute("UPDATE jobs SET state = 'failed', finished = 300.0 WHERE id = ?", [recent])
    assert store.prune_jobs(200.0) == 3
    assert store.job(live)["state"] == "queued" and store.last_failure("recent") is not None
    assert all(store.job(i) is None for i in ended.values())


def test_shipping_and_merging_into_a_user_copy(tmp_path, curve_solves):
    shipped = Store(tmp_path / "shipped.sqlite")
    shipped.put_results(curve_solves)
    shipped.submit_job("solve", "k", {})
    superseded = next(shipped.db["results"].rows) | {"key": "old", "settings_hash": "superseded"}
    shipped.db["results"].insert(superseded)
    assert shipped.counts()["results"] == {"reduced": 3}  # what the routes serve
    shipped.finalize()
    assert shipped.db.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    assert shipped.counts()["jobs"]["queued"] == 0
    assert shipped.db.execute("SELECT count(*) FROM results WHERE key = 'old'").fetchone()[0] == 0
    shipped.close()

    readonly = Store(tmp_path / "shipped.sqlite", readonly=True)
    assert readonly.get_result(ReducedCondition(mass=1.0)) is not None
    user = Store(tmp_path / "user.sqlite")
    user.put_results(curve_solves[:1])
    assert user.merge_from(tmp_path / "shipped.sqlite") == 2
    assert user.counts()["results"] == {"reduced": 3}
    assert user.integrity() == "ok"


def test_finalize_beside_another_open_store_changes_nothing(tmp_path, curve_solves):
    path = tmp_path / "bsb.sqlite"
    ours, theirs = Store(path), Store(path)  # two builds over one file
    ours.put_results(curve_solves)
    queued = theirs.submit_job("solve", "theirs", {})[0]["id"]
    with pytest.raises(FileInUse, match="open in another process"):
        ours.finalize()
    assert theirs.job(queued)["state"] == "queued"
    assert ours.db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    theirs.close()
    ours.finalize()
    assert ours.counts()["jobs"]["queued"] == 0
    ours.close()


def test_export_rows_flatten_active_flags_and_momentum(store, curve_solves):
    store.put_results(curve_solves)
    rows = store.export_rows("reduced", {"mass": 0.5})
    assert len(rows) == 1
    assert rows[0]["active.cop"] == curve_solves[1]["active"]["cop"]
    assert rows[0]["momentum_rates.Hdot"] == curve_solves[1]["momentum_rates"]["Hdot"]
    assert "trajectory" not in rows[0]


def test_a_file_of_the_old_field_name_is_migrated_and_rekeyed(tmp_path):
    # The shipped file as a schema-2 file wrote it: the OP3 description's column named `masses`, and
    # keys hashed from conditions with that field name.
    path = tmp_path / "old.sqlite"
    shutil.copy(paths.shipped_db(), path)
    new = Store(path)
    condition = Op3Condition(mass=0.0, hip_height=0.19, step_length=0.0)
    expected = new.get_result(condition)
    assert expected is not None
    current = new.settings("op3")
    old_keys = {}
    for key, *values in new.db.execute("SELECT key, mass, hip_height, step_length, com_x, direction, description "
                                       "FROM results WHERE model = 'op3' AND settings_hash = ?", [current[1]]):
        fields = dict(zip(("mass", "hip_height", "step_length", "com_x", "direction", "masses"), values))
        old_keys[key] = stable_hash({"condition": {"model": "op3", **fields}, "settings": current[0]})
    new.close()
    conn = sqlite3.connect(path)
    conn.executemany("UPDATE results SET key = ? WHERE key = ?", [(old, new) for new, old in old_keys.items()])
    for table in ("results", "curves"):
        conn.execute(f"ALTER TABLE {table} RENAME COLUMN description TO masses")
    conn.execute("PRAGMA user_version = 2")
    conn.commit()
    conn.close()

    migrated = Store(path)
    assert "masses" not in migrated.db["results"].columns_dict
    assert migrated.get_result(condition)["velocity"] == expected["velocity"]
    keys = {r[0] for r in migrated.db.execute("SELECT key FROM results WHERE model = 'op3'")}
    assert keys == set(old_keys) and not keys & set(old_keys.values())
