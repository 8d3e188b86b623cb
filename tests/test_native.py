"""Compiling in the background (`native.compiled_later`): no caller waits, one process compiles, the
compiled functions take over once they are there, and for the reduced engine's SQP they compute
bitwise what CasADi's virtual machine does, so switching changes no solve."""

import casadi as ca
import numpy as np
import pytest
import queue_helpers

from bsb_explorer import native
from bsb_explorer.problems.reduced_bsb import reduced_problem

needs_compiler = pytest.mark.skipif(native._compiler() is None or not native.enabled(), reason="no C compiler")


def _small() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("small", [x], [ca.cos(x[1]) * x[0] - ca.exp(x[2] / 3)])


@needs_compiler
def test_a_background_compile_takes_over_when_done_and_runs_once(tmp_path, monkeypatch):
    monkeypatch.setenv("BSB_EXPLORER_CACHE", str(tmp_path))
    small = _small()
    deferred = native.compiled_later([small], "small")
    assert deferred.current() == [small]  # at once, before any compile has finished
    again = native.compiled_later([small], "small")  # while the first compile holds its lock
    assert len(list(tmp_path.glob("*.c"))) <= 1
    (fast,) = queue_helpers.wait_for(lambda: (f := again.current()) != [small] and f, timeout_s=120)
    assert fast.class_name() == "External"
    assert float(fast([0.3, -1.2, 2.0])) == float(small([0.3, -1.2, 2.0]))
    assert deferred.current()[0].class_name() == "External"
    assert [p.suffix for p in tmp_path.iterdir()] == [".so"]  # the source and the lock are gone


@needs_compiler
def test_a_failed_background_compile_is_noted_and_not_tried_again(tmp_path, monkeypatch):
    monkeypatch.setenv("BSB_EXPLORER_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "false")
    small = _small()
    native.compiled_later([small], "small")
    (failed,) = queue_helpers.wait_for(lambda: list(tmp_path.glob("*.failed")), timeout_s=60)
    assert not list(tmp_path.glob("*.compiling"))
    native.compiled_later([small], "small")
    assert not list(tmp_path.glob("*.c")) and not list(tmp_path.glob("*.compiling"))
    assert native.compiled_later([small], "small").current() == [small]


@needs_compiler
def test_the_reduced_sqp_functions_compiled_are_bitwise_the_virtual_machines():
    deferred = reduced_problem()._sqp_functions
    compiled = queue_helpers.wait_for(lambda: (f := deferred.current())[0].class_name() == "External" and f,
                                      timeout_s=600, interval_s=1.0)
    rng = np.random.default_rng(3)
    for vm, fast in zip(deferred._functions, compiled):
        for _ in range(5):
            args = [rng.normal(size=vm.size_in(i)) for i in range(vm.n_in())]
            for ours, theirs in zip(fast(*args) if vm.n_out() > 1 else [fast(*args)],
                                    vm(*args) if vm.n_out() > 1 else [vm(*args)]):
                assert np.array_equal(np.array(ours), np.array(theirs), equal_nan=True)
