"""The validation sweep's bookkeeping: the largest balancing k and the confusion table."""

import pytest

from bsb_explorer.simulation import validate


def _fake(limit):
    calls = []

    def simulate(k):
        calls.append(k)
        ok = k <= limit
        return {"balanced": ok, "outcome": "balanced" if ok else "tipped", "recovered": ok, "reference": "x",
                "foot_tilt_max": 0.0, "contact_changes": 0, "settle_time": None, "initial_velocity": k,
                "bsb_velocity": 1.0}

    return simulate, calls


@pytest.mark.parametrize("limit", [0.5, 0.83, 1.0, 1.07, 1.5])
def test_bisection_brackets_the_limit(limit):
    simulate, calls = _fake(limit)
    out = validate.largest_balancing(simulate)
    assert out["limit"] <= limit < out["limit_upper"]
    assert len(calls) == len(validate.K_GRID) + validate.BISECTIONS


def test_confusion_counts_the_bsb_verdict_against_the_simulation():
    rows = [validate.largest_balancing(_fake(limit)[0]) for limit in (1.0, 0.9)]
    table = validate.confusion(rows)
    # limit 1.0: all 4 inside balance, 3 outside fail; limit 0.9: 2 inside balance, 2 do not
    assert table["inside"] == {"balanced": 6, "not_balanced": 2}
    assert table["outside"] == {"balanced": 0, "not_balanced": 6}
    assert table["pushes"] == 14 and table["agreement"] == pytest.approx(12 / 14)


@pytest.mark.slow
def test_validate_reduced_one_condition_agrees_in_the_ideal_variant():
    row = validate._reduced_point(({"torque_scale": 1.0, "bos_scale": 1.0, "mass": 0.5, "direction": "forward"},
                                   "ideal"))
    assert 0.95 <= row["limit"] <= 1.05


def test_validation_rows_round_trip_through_the_store(tmp_path):
    from bsb_explorer.store import Store

    store = Store(tmp_path / "sim.sqlite")
    assert store.simulations("reduced") == []  # no table yet: nothing stored, nothing broken
    row = validate.largest_balancing(_fake(1.0)[0])
    condition = {"model": "reduced", "torque_scale": 1.0, "bos_scale": 1.0, "mass": 0.5, "direction": "forward"}
    assert store.put_simulations([{"condition": condition, "variant": "ideal", **row}]) == 1
    assert store.put_simulations([{"condition": condition, "variant": "ideal", **row}]) == 1  # replaces
    stored = store.simulations("reduced", "ideal")
    assert len(stored) == 1 and stored[0]["limit"] == row["limit"] and stored[0]["mass"] == 0.5
    assert len(stored[0]["pushes"]) == len(validate.K_GRID) + validate.BISECTIONS
    assert store.simulations("reduced", "servo") == []
