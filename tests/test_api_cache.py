"""The API's response cache: a write by this process drops exactly the entries it touches, a write by
another process (seen through the store's generation) drops them all."""

import time

import pytest

from bsb_explorer import engine
from bsb_explorer.api.cache import SYNC_S, ResponseCache
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.store import Store

CURVE = {"model": "reduced", "torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward"}


@pytest.fixture(scope="module")
def solved() -> list[dict]:
    return [engine.solve(ReducedCondition(mass=m)) for m in (0.0, 0.5, 1.0)]


@pytest.fixture
def store(tmp_path) -> Store:
    s = Store(tmp_path / "bsb.sqlite")
    yield s
    s.close()


def test_cache_drops_only_what_a_write_touches(store, solved):
    cache = ResponseCache(store)

    def cached(fixed):
        return cache.json(("curve", *sorted(fixed.items())), fixed, lambda: store.curve("reduced", fixed))

    other = {**CURVE, "bos_scale": 2.0}
    store.put_results(solved[:1])
    first, unrelated = cached(CURVE), cached(other)
    assert cached(CURVE) is first and unrelated.body is None
    store.put_results(solved[1:2])
    assert cached(CURVE) is not first and b'"mass":0.5' in cached(CURVE).body
    assert cached(other) is unrelated


def test_a_write_by_another_process_clears_the_cache(tmp_path, solved):
    path = tmp_path / "bsb.sqlite"
    reader, writer = Store(path), Store(path)
    cache = ResponseCache(reader)

    def cached():
        return cache.json(("curve",), CURVE, lambda: reader.curve("reduced", CURVE))

    assert cached().body is None
    writer.put_results(solved)
    time.sleep(SYNC_S)  # the reader looks for foreign writes this often
    assert cached().body is not None
