"""The parallel kernels' serial twins and the choice between them (solver/threads.py)."""

import math

import numpy as np
import pytest

import cases
from solver import MemorySink, SolverError, rates, run, threads
from solver.build import build
from solver.step import Stepper
from tests.servers import SPH

# Round-off of one right-hand side: the fused pass 2 under fastmath, which LLVM contracts
# differently in the two compilations, sums ~50 neighbour terms per row; some tens of ulps of a
# row's largest value, so 1e-13 of it is far above that and far below any difference of physics.
ROUND_OFF = 1.0e-13


@pytest.mark.parametrize("name, overrides", [
    # walls, the quiet-water skip, shifting, the products' VAS
    ("shock-tnt-8.3kg", SPH["set"]),
    # gas and water, the far-field sphere and its mirror plane
    ("bubble-single", {"resolution.dx": 2.4e-3, "environment.gravity": False, "domain.mirror_z": 0.0}),
])
def test_the_serial_twins_give_the_parallel_numbers(name, overrides, monkeypatch):
    """Every twin but pass 2's gives the same bits over whole steps; pass 2 the same rates to
    round-off. Steps are not compared with pass 2 serial: in the detonation products a rate is
    the small difference of GPa terms, so its round-off is amplified ~10^4 in the next step's state."""
    after, stage = {}, {}
    for parallel in (True, False):
        model = build(cases.load(name, overrides))
        stepper = Stepper(model)
        with threads.use(parallel), monkeypatch.context() as m:
            m.setattr(rates.rates, "serial", rates.rates.parallel)
            for _ in range(3):
                stepper.step(math.inf)
        after[parallel] = model.parts.y.copy()
        stage[parallel] = (stepper, model.parts.y.copy())
    assert np.array_equal(after[True], after[False])
    stepper, y = stage[True]
    k = {}
    for parallel in (True, False):
        with threads.use(parallel):
            k[parallel] = stepper.evaluate(y.copy())
    scale = np.max(np.abs(k[True]), axis=1, keepdims=True)
    assert np.all(np.abs(k[True] - k[False]) <= ROUND_OFF * scale)


def test_use_restores_the_previous_twin():
    with threads.use(False):
        with threads.use(True):
            assert threads._parallel
        assert not threads._parallel
    assert threads._parallel


def test_a_short_run_steps_serially_and_a_long_one_in_parallel(monkeypatch):
    short = build(cases.load("shock-tnt-8.3kg", SPH["set"]))  # ~4 400 particles, ~210 steps
    long = build(cases.load("bubble-single", {}))  # ~11 000 particles, ~6 000 steps
    for n in (1, 2, 16):
        monkeypatch.setattr(threads.numba, "get_num_threads", lambda: n)
        assert not threads.choose(short) and threads.choose(long)
    assert threads.payback_s(1) > threads.payback_s(2) == threads.payback_s(16) > threads.COMPILE_EXTRA_S


def test_the_run_records_which_kernels_it_stepped_with(monkeypatch):
    monkeypatch.setattr(threads.numba, "get_num_threads", lambda: 2)
    model = build(cases.load("shock-tnt-8.3kg", SPH["set"] | {"time.max_steps": 2}))
    with pytest.raises(SolverError, match="max_steps"):
        run(model, MemorySink())
    assert model.info["parallel"] is False
