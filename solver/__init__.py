"""axisph solver: the axisymmetric delta+-SPH model (docs/method.md) and the fast model tiers.

``build(case) -> Model | TierModel``; ``run(model, sink, progress=None, should_stop=None) -> dict``;
``restore(case, state) -> Model``; ``estimate(case) -> {"n_particles", "memory_bytes"}``.
``build`` gives a case with ``model = "sph"`` its particle ``Model``, one of the fast tiers
("empirical", "ode", "1d") a ``solver.tiers.TierModel``; ``run`` runs either.
"""

from solver import kernel_cache  # noqa: F401  (first: sets Numba's cache folder before any kernel)
from solver.build import build as _build_sph
from solver.run import VERSION as __version__
from solver.run import estimate, restore, run_sph
from solver.sink import MemorySink, Sink
from solver.step import SolverError
from solver.tiers.run import TierModel, run_tier


def build(case):
    """The model of a validated case: a particle Model for "sph", a ``TierModel`` for the fast
    tiers (they build their scene when they run)."""
    return _build_sph(case) if case.model == "sph" else TierModel(case)


def run(model, sink, progress=None, should_stop=None) -> dict:
    """Run a built model to t_end, streaming results into ``sink``."""
    if isinstance(model, TierModel):
        return run_tier(model.case, sink, progress=progress, should_stop=should_stop)
    return run_sph(model, sink, progress=progress, should_stop=should_stop)


__all__ = ["MemorySink", "Sink", "SolverError", "__version__", "build", "estimate", "restore", "run"]
