"""Stored multipliers and the warm starts they give a queued OP3 solve (`store.duals`,
`sweeps_op3.nearest_start`, `sweeps_op3.solve_point`)."""

from __future__ import annotations

import numpy as np
import pytest

from bsb_explorer import engine, registry
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.jobs import JobQueue
from bsb_explorer.problems.op3_bsb import dense_duals, sparse_duals
from bsb_explorer.problems.op3_settings import DUAL_FLOOR
from bsb_explorer.store import Store, copy_database
from bsb_explorer.store.duals import pack, unpack
from bsb_explorer.sweeps_op3 import nearest_start, solve_chain

BASIN = [Op3Condition(mass=0.6, hip_height=0.19, com_x=x) for x in (0.003, 0.011)]
FIG6 = Op3Condition(mass=0.6, hip_height=0.19)  # no CoM X: the pose's own


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A store holding a two-point Fig. 9 chain and a Fig. 6 point, as the precomputed suite stores them."""
    store = Store(tmp_path_factory.mktemp("duals") / "bsb.sqlite")
    store.put_results(solve_chain(BASIN) + solve_chain([FIG6]))
    yield store
    store.close()


def test_stored_multipliers_keep_every_one_at_or_above_the_floor_to_float32():
    rng = np.random.default_rng(0)
    lam_g, lam_x = rng.normal(size=500) * 10.0 ** rng.uniform(-12, 1, 500), np.zeros(40)
    lam_x[[3, 7]] = [-2.0, DUAL_FLOOR]
    sparse = sparse_duals({"lam_g": lam_g, "lam_x": lam_x})
    exact, stored = dense_duals(sparse), dense_duals(unpack(pack(sparse)))
    big = np.abs(lam_g) >= DUAL_FLOOR
    assert 0 < big.sum() < lam_g.size
    assert np.array_equal(exact["lam_g"][big], lam_g[big]) and not exact["lam_g"][~big].any()
    assert np.array_equal(exact["lam_x"], lam_x)
    for name in ("lam_g", "lam_x"):
        assert np.allclose(stored[name], exact[name], rtol=1e-7, atol=0)
        assert np.array_equal(stored[name] != 0, exact[name] != 0)


def test_the_store_keeps_a_chains_multipliers_apart_from_its_results(stored):
    assert stored.duals_count() == len(BASIN) + 1
    result = stored.get_result(BASIN[1])
    assert result["success"] and "duals" not in result and set(result["warm_start"]) == {"x"}


def test_the_nearest_stored_neighbour_matches_every_other_field(stored):
    near = stored.nearest_with_duals(Op3Condition(mass=0.6, hip_height=0.19, com_x=0.0123),
                                     {"mass": 0.1, "com_x": 0.008})
    assert near["condition"]["com_x"] == 0.011
    assert len(near["warm_start"]["x"]) == len(stored.get_result(BASIN[1])["warm_start"]["x"])
    assert near["warm_start"]["duals"]["size_g"] > len(near["warm_start"]["duals"]["g"]) > 0
    assert stored.nearest_with_duals(Op3Condition(mass=0.6, hip_height=0.19, com_x=0.005),
                                     {"com_x": 0.008})["condition"]["com_x"] == 0.003
    # a Fig. 6 point's neighbour is the Fig. 6 point, never a basin's (nor the other way round)
    assert nearest_start(stored, Op3Condition(mass=0.65, hip_height=0.1885))["warm"]["condition"]["com_x"] is None
    # another step length or direction has no neighbour here
    for other in (Op3Condition(mass=0.6, hip_height=0.19, com_x=0.011, step_length=0.0635),
                  Op3Condition(mass=0.6, hip_height=0.19, com_x=0.011, direction="backward")):
        assert nearest_start(stored, other) == {}


def test_a_queued_solve_starts_from_its_neighbour_and_is_stored_with_its_own_multipliers(stored):
    target = Op3Condition(mass=0.6, hip_height=0.19, com_x=0.0123)
    queue = JobQueue(stored)
    job, created = queue.submit_solve(target)
    assert created and job["payload"]["inputs"]["warm"]["condition"]["com_x"] == 0.011
    result = engine.solve(target, inputs=job["payload"]["inputs"])
    # from the neighbour's motion and multipliers: 5 IPOPT iterations here, against 108 cold
    assert result["success"] and result["iterations"] <= 40
    assert result["warm_from"]["com_x"] == 0.011
    assert abs(result["velocity"] - stored.get_result(BASIN[1])["velocity"]) < 0.02
    stored.put_results([result])
    assert stored.duals_count() == len(BASIN) + 2
    stored.clear_jobs()


def test_merge_copies_the_multipliers_and_finalize_drops_those_of_superseded_results(stored, tmp_path):
    shipped = tmp_path / "shipped.sqlite"  # merge reads a shipped file: one file, no WAL
    copy_database(stored.path, shipped)
    copy = Store(tmp_path / "copy.sqlite")
    copy.merge_from(shipped)
    assert copy.duals_count() == stored.duals_count() > 0
    copy.close()
    changed = Store(tmp_path / "copy.sqlite", settings=lambda model: {**registry.settings(model), "changed": 1})
    changed.finalize()
    assert changed.duals_count() == 0
