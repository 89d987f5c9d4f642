"""Quiet particles (solver/quiet.py, docs/method.md §3): pass 2 skips the still water ahead of the
wave without changing the answer."""

import numpy as np

import cases
import solver
from solver import quiet
from solver.sink import MemorySink
from solver.step import Stepper

SHOCK = {"resolution.particles_per_radius": 5, "domain.size": "auto", "time.t_end": 1.0e-3}
# The dropped force is at most TOL c^2/h per unit mass: after T = 1 ms, TOL c^2 T / h = 8e-5 m/s
# at 5 per radius (h = 28 mm), 1.6e-6 of the ~50 m/s behind the front at 1 m; the gauge may move
# by a few times that relative to its peak.
GAUGE_RTOL = 1.0e-5


def run(case, skip: bool, monkeypatch):
    init = Stepper.__init__
    steppers = []

    def patched(self, model):
        init(self, model)
        self.quiet = self.quiet and skip
        steppers.append(self)

    monkeypatch.setattr(Stepper, "__init__", patched)
    model = solver.build(case)
    sink = MemorySink()
    assert solver.run(model, sink)["status"] == "successful"
    monkeypatch.setattr(Stepper, "__init__", init)
    return sink.series("gauges", "pressure"), steppers[-1]


def test_skipping_quiet_water_keeps_the_gauge_history(monkeypatch):
    case = cases.load("shock-tnt-8.3kg", SHOCK)
    (t, p), _ = run(case, False, monkeypatch)
    (t_q, p_q), st = run(case, True, monkeypatch)
    assert np.array_equal(t, t_q)
    over = p[:, 0] - p[0, 0]
    assert np.max(np.abs(p_q[:, 0] - p[:, 0])) <= GAUGE_RTOL * over.max()
    assert st.quiet


def test_quiet_particles_lie_ahead_of_the_wave():
    """Early in the shock run most of the water is quiet, and none of it within the wave."""
    case = cases.load("shock-tnt-8.3kg", SHOCK)
    st = Stepper(solver.build(case))
    for _ in range(60):
        st.step(1.0)
    s = st.last_stage
    mask = quiet.quiet(s.n, s.ext, s.ptr, s.nbr, quiet.TOL)
    P = st.model.parts
    speed = np.hypot(P.y[2], P.y[3])
    assert 0.3 < mask.mean() < 0.99, mask.mean()
    assert np.all(speed[mask] <= quiet.TOL * P.c[mask])
    moving = speed > 1e-3  # m/s: inside the wave
    r = np.hypot(P.y[0], P.y[1] - case.charges[0].z)
    assert r[mask].min() > r[moving].max()


def test_no_skipping_with_gravity_or_bubbles():
    shock = cases.load("shock-tnt-8.3kg", {**SHOCK, "environment.gravity": True})
    bubble = cases.load("bubble-single", {"resolution.dx": 3.0e-3})
    assert not Stepper(solver.build(shock)).quiet
    assert not Stepper(solver.build(bubble)).quiet
