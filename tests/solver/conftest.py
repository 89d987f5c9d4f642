"""Shared set-ups of the solver tests, as fixtures."""

import numpy as np
import pytest

import cases
import solver


def _water_model(overrides: dict, base: str = "shock-tnt-8.3kg"):
    """Model of the library case ``base`` with ``overrides``, every particle turned into water at
    the ambient (or hydrostatic) state: a quiet box in which a test sets up its own field."""
    case = cases.load(base, overrides)
    model = solver.build(case)
    P = model.parts
    P.mat[:] = 0
    P.bubble[:] = -1
    from solver import eos

    g = model.gravity
    p = model.p_ref - case.water.rho0 * g * P.z
    P.y[4] = np.array([eos.density(model.mat_kind[0], model.mat_par[0], q, 0.0) for q in p])
    P.y[5] = 0.0
    P.y[2:4] = 0.0
    P.m[:] = 2.0 * np.pi * P.rho * P.r * model.dx**2
    model.info["symmetry_factor"] = 1.0 if np.isnan(model.z_mirror) else 2.0
    return model


@pytest.fixture(scope="session")
def water_model():
    """``water_model(overrides, base="shock-tnt-8.3kg")``: a quiet water-only model of a library
    case (``_water_model``), for the tests that set up their own field in it."""
    return _water_model
