"""The API's response cache: a write by this process drops exactly the entries it touches, a write by
another process (seen through the store's generation) drops them all."""

import time

from conftest import CURVE

from bsb_explorer.api.cache import SYNC_S, ResponseCache
from bsb_explorer.store import Store


def test_cache_drops_only_what_a_write_touches(store, curve_solves):
    cache = ResponseCache(store)

    def cached(fixed):
        return cache.json(("curve", *sorted(fixed.items())), fixed, lambda: store.curve("reduced", fixed))

    other = {**CURVE, "bos_scale": 2.0}
    store.put_results(curve_solves[:1])
    first, unrelated = cached(CURVE), cached(other)
    assert cached(CURVE) is first and unrelated.body is None
    store.put_results(curve_solves[1:2])
    assert cached(CURVE) is not first and b'"mass":0.5' in cached(CURVE).body
    assert cached(other) is unrelated


def test_a_write_by_another_process_clears_the_cache(tmp_path, curve_solves):
    path = tmp_path / "bsb.sqlite"
    reader, writer = Store(path), Store(path)
    cache = ResponseCache(reader)

    def cached():
        return cache.json(("curve",), CURVE, lambda: reader.curve("reduced", CURVE))

    assert cached().body is None
    writer.put_results(curve_solves)
    time.sleep(SYNC_S)  # the reader looks for foreign writes this often
    assert cached().body is not None
