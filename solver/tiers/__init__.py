"""Fast model tiers beside the SPH solver, one module per tier over the numerics it stands on:

* ``run``: ``TierModel`` and ``run_tier`` (what ``solver.build`` and ``solver.run`` use for a
  fast-tier case), the result groups that every tier writes, and the empirical tier
  (``model = "empirical"``) over the shock and bubble fits of ``empirical``;
* ``ode``: the ODE tier (``model = "ode"``) over the spherical-bubble equations of ``bubble_ode``;
* ``spherical``: the 1-D tier (``model = "1d"``, one charge in free water) over the Lagrangian
  Godunov scheme of ``lagrangian1d`` (its node solver in ``riemann1d``, its cells' geometry and
  window in ``cells1d``, what it records of each state in ``probes1d``) and the scalars of a
  shock history in ``shock_scalars``;
* ``shock_factor``: the shock factors of naval practice, which every tier reports.

The names below are re-exported for the code that imports them from the package.
"""

from solver.tiers.ode import DEFAULT_EQUATION, scene_of, scene_of_model
from solver.tiers.run import TierModel, ambient_pressure, bubble_names, run_tier, sample_times
from solver.tiers.shock_factor import charge_distances, shock_factors

__all__ = ["DEFAULT_EQUATION", "TierModel", "ambient_pressure", "bubble_names", "charge_distances", "run_tier",
           "sample_times", "scene_of", "scene_of_model", "shock_factors"]
