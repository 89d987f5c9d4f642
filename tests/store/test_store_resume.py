"""A run stopped mid-way and resumed from its checkpoint gives the results of a run that was
never interrupted (small SPH shock case, through the real solver and RunWriter).

Which round-off: with the solver's neighbour lists rebuilt every step, the resumed run is
bitwise identical to the continuous one (every row, every snapshot field), which shows that the
checkpoint holds the whole state and that no row is lost or repeated. That is the store's test.

With the solver's default Verlet-list reuse (lists built with a skin and kept while no particle
moved SKIN h / 2) a resumed run differs from the continuous one by summation round-off only
(``restore`` rebuilds the lists where the continuous run kept older ones, so the neighbour order
differs). Bound: ~15 steps x 4 RK4 stages x ~50 neighbour terms x 2.2e-16 ~ 1e-12 relative,
times 10 for margin: rtol 1e-11. For scale, two continuous runs, one reusing lists and one
rebuilding them every step, differ by at most 9e-11 Pa on ~1e5 Pa (1e-15). Until 2026-12-15 the
resumed run missed this bound by 1e4-1e5 (gauge pressure off by 8e-6 Pa, the time step at 33 us
by 2.6e-8 relative) and the case was a strict expected failure. It passes since particle shifting
sums over both phases and no longer removes the component along the interface normal
(solver/motion.py): that normal was a normalised sum over other-phase neighbours, and for a
particle whose only other-phase neighbours sit at the kernel's edge the sum is tiny, so round-off
in it (the neighbour order) turned the unit normal, and the shift, by O(1) -- the likely amplifier
(measured only through this test passing).
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import cases
import solver
import solver.step
import store
from store.checkpoints import checkpoint_marks

STOP_AT_CHUNK = 6


def tiny_case():
    """The library shock case at 3 particles per charge radius, auto-sized domain, 40 us
    (about 15 steps), a gauge at 0.5 m, two snapshots, a checkpoint after every chunk of steps."""
    return cases.load("shock-tnt-8.3kg", {
        "resolution.particles_per_radius": 3, "domain.size": "auto", "time.t_end": 4e-5,
        "gauges.0.r": 0.5, "output.gauge_dt": 1e-6, "output.checkpoint_every": 1e-9,
        "output.snapshot_times": [1e-5, 3e-5],
    })


def compare(a, b, rtol):
    if rtol == 0:
        np.testing.assert_array_equal(a, b)
    else:
        np.testing.assert_allclose(a, b, rtol=rtol, atol=0)


@pytest.mark.parametrize("reuse_lists, rtol", [
    pytest.param(False, 0.0, id="rebuilt-lists-bitwise"),
    pytest.param(True, 1e-11, id="verlet-lists-roundoff"),
])
def test_resumed_run_matches_a_continuous_run(tmp_path, monkeypatch, reuse_lists, rtol):
    # chunks of one step each (a step takes far more than 1 ms): a checkpoint after every step,
    # and the stop lands at a known chunk whatever the machine's speed
    monkeypatch.setattr(importlib.import_module("solver.run"), "CHUNK_SECONDS", 1e-3)
    if not reuse_lists:
        monkeypatch.setattr(solver.step.Stage, "valid_for", lambda self, y, h: False)
    case = tiny_case()
    solver.run(solver.build(case), store.RunWriter(tmp_path / "continuous", flush_rows=8))

    polls = iter(range(1, 10**6))
    stopped = solver.run(solver.build(case), store.RunWriter(tmp_path / "resumed", flush_rows=8),
                         should_stop=lambda: next(polls) >= STOP_AT_CHUNK)
    assert stopped["status"] == "dismissed"
    # the stop came one chunk after the last checkpoint, so rows past it were written (and must go)
    marks = checkpoint_marks(tmp_path / "resumed" / store.CHECKPOINT)
    assert store.open_run(tmp_path / "resumed").gauges.sizes["time"] > marks["rows"]["gauges"] > 0

    state = store.latest_checkpoint(tmp_path / "resumed")
    summary = solver.run(solver.restore(case, state), store.RunWriter(tmp_path / "resumed", flush_rows=8))
    assert summary["status"] == "successful"
    a, b = store.open_run(tmp_path / "continuous"), store.open_run(tmp_path / "resumed")
    assert b.attrs["resumes"] == 1 and b.attrs["status"] == "successful"
    for group in ("gauges", "diagnostics"):
        xa, xb = getattr(a, group).load(), getattr(b, group).load()
        np.testing.assert_array_equal(xb.time.values, xa.time.values)  # no row lost or repeated
        for name in xa.data_vars:
            compare(xb[name].values, xa[name].values, rtol)
    assert [t for t, _ in a.snapshots] == [t for t, _ in b.snapshots] == [1e-5, 3e-5]
    for (_, pa), (_, pb) in zip(a.snapshots, b.snapshots):
        fa, fb = store.read_snapshot(pa)[1], store.read_snapshot(pb)[1]
        assert fa.keys() == fb.keys()
        for name in fa:
            compare(fb[name], fa[name], rtol)
