"""The API's response cache: a write by this process drops exactly the entries it touches, a write by
another process (seen through the store's generation) drops them all; repeated reads are answered
before routing with the routes' own answers."""

import time
import warnings

from conftest import CURVE

with warnings.catch_warnings():  # starlette's TestClient warns about its httpx dependency
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from bsb_explorer.api import routes_reduced
from bsb_explorer.api.app import create_app
from bsb_explorer.api.cache import SYNC_S, ResponseCache
from bsb_explorer.api.deps import read_query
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


def test_repeated_reads_answered_before_routing_are_the_routes_answers(tmp_path, curve_solves, monkeypatch):
    store = Store(tmp_path / "bsb.sqlite")
    store.put_results(curve_solves[:2], curve=(CURVE, {"critical_mass": None}))
    store.close()
    app = create_app(tmp_path / "bsb.sqlite", workers=0)
    routed = []
    monkeypatch.setattr(routes_reduced, "read_query", lambda *a: routed.append(1) or read_query(*a))
    url = "/api/bsb/curve?torque_scale=1&bos_scale=1&direction=forward"
    with TestClient(app, base_url="http://127.0.0.1") as client:
        first, again = client.get(url), client.get(url)
        assert len(routed) == 1  # the second never reached the route
        assert (again.status_code, again.content) == (first.status_code, first.content) == (200, first.content)
        assert {k: again.headers[k] for k in ("etag", "cache-control", "content-type", "content-length")} == \
            {k: first.headers[k] for k in ("etag", "cache-control", "content-type", "content-length")}
        assert client.get(url, headers={"If-None-Match": first.headers["etag"]}).status_code == 304
        assert client.head(url).headers["content-length"] == first.headers["content-length"]
        # Still behind the Guard: another Host name is refused, fast or not.
        assert client.get(url, headers={"Host": "rebind.example"}).status_code == 400
        # A write that touches the curve drops the fast answer with its entry.
        app.state.store.put_results(curve_solves[2:])
        fresh = client.get(url)
        assert len(routed) == 2 and fresh.content != first.content and b'"mass":1.0' in fresh.content
        # Queries the route refuses are never answered fast.
        bad = "/api/bsb/curve?torque_scale=-1&bos_scale=1&direction=forward"
        assert [client.get(bad).status_code for _ in range(2)] == [422, 422] and len(routed) == 4
