"""Result blobs: zlib or zstd with a trained dictionary, read back alike, in a shipped file and a user copy."""

from __future__ import annotations

import random

import orjson
import pytest

from bsb_explorer import blobs, engine
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.store import Store


def _payloads(n: int) -> list[bytes]:
    rng = random.Random(1)
    return [orjson.dumps({"trajectory": {"q": [[round(rng.uniform(-2, 2), 3) for _ in range(2)] for _ in range(41)]}})
            for _ in range(n)]


def test_both_encodings_round_trip_and_only_zstd_names_a_dictionary():
    samples = _payloads(blobs.MIN_SAMPLES)
    dictionary = blobs.train(samples)
    assert blobs.train(samples[:-1]) is None
    known = {dictionary.dict_id(): dictionary}
    for payload in samples[:5]:
        plain, packed = blobs.encode(payload), blobs.encode(payload, dictionary)
        assert blobs.dictionary_id(plain) is None and blobs.dictionary_id(packed) == dictionary.dict_id()
        assert blobs.decode(plain, known.__getitem__) == blobs.decode(packed, known.__getitem__) == payload
    with pytest.raises(KeyError):
        blobs.decode(blobs.encode(samples[0], dictionary), {}.__getitem__)


@pytest.fixture(scope="module")
def many_solved() -> list[dict]:
    """Enough real solves along two curves for a dictionary (a few ms each)."""
    return [engine.solve(ReducedCondition(mass=round(0.02 * i, 2), direction=d))
            for d in ("forward", "backward") for i in range(blobs.MIN_SAMPLES // 2 + 5)]


def test_shipping_trains_a_dictionary_that_the_user_copy_inherits(tmp_path, many_solved):
    shipped = Store(tmp_path / "shipped.sqlite")
    shipped.put_results(many_solved)
    before = {r["condition"]["mass"]: shipped.get_result(ReducedCondition(**r["condition"])) for r in many_solved[:3]}
    zlib_bytes = shipped.db.execute("SELECT sum(length(blob)) FROM results").fetchone()[0]
    shipped.finalize()
    assert shipped.db.execute("SELECT count(*), min(model) FROM dictionaries").fetchone() == (1, "reduced")
    assert shipped.db.execute("SELECT sum(length(blob)) FROM results").fetchone()[0] < 0.9 * zlib_bytes
    shipped.close()

    readonly = Store(tmp_path / "shipped.sqlite", readonly=True)
    for mass, result in before.items():
        assert readonly.get_result(ReducedCondition(mass=mass)) == result
    user = Store(tmp_path / "user.sqlite")
    assert user.merge_from(tmp_path / "shipped.sqlite") == len(many_solved)
    assert user.get_result(ReducedCondition(mass=0.0)) == before[0.0]
    new = engine.solve(ReducedCondition(mass=0.01))
    user.put_results([new])
    key = user.result_key(ReducedCondition(mass=0.01))
    blob = user.db.execute("SELECT blob FROM results WHERE key = ?", [key]).fetchone()[0]
    assert blobs.dictionary_id(blob) == readonly.db.execute("SELECT id FROM dictionaries").fetchone()[0]
    stored = user.get_result(ReducedCondition(mass=0.01))
    assert stored["trajectory"]["t"] == pytest.approx(new["trajectory"]["t"], abs=1e-3)


def test_a_decision_vector_is_stored_exact_and_the_motion_rounded(tmp_path, many_solved):
    """`warm_start` (an OP3 result's decision vector: its motion) keeps every digit through a store
    and its shipping, while the trajectory is rounded to the model's digits."""
    x = [random.Random(7).uniform(-2.0, 2.0) for _ in range(104)]
    result = {**many_solved[0], "warm_start": {"x": x}}
    store = Store(tmp_path / "exact.sqlite")
    store.put_results([result])
    condition = ReducedCondition(**result["condition"])
    assert store.get_result(condition)["warm_start"]["x"] == x
    store.finalize()
    stored = store.get_result(condition)
    assert stored["warm_start"]["x"] == x
    q = [v for row in result["trajectory"]["q"] for v in row]
    rounded = [v for row in stored["trajectory"]["q"] for v in row]
    assert rounded == pytest.approx(q, rel=10.0 ** (1 - blobs.digits("reduced"))) and rounded != q
