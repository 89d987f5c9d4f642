"""Kernel moments and the corrected operators (docs/method.md §2, P-3), with the axis mirrors and the
wall particles of the solver in place."""

import numpy as np
import pytest

from solver import ghosts, gradients, rates
from solver.kernel import f, w
from solver.step import Stepper

# the water box at dx = 1 cm whose lattice, axis mirrors and walls the operators are checked on
BOX = {
    "domain.r_max": 0.3,
    "domain.z_min": -0.3,
    "domain.z_max": 0.3,
    "resolution.dx": 0.01,
    "time.t_end": 1e-4,
    "gauges.0.r": 0.1,
}


def lattice_moments(hf):
    """Lattice sums around a particle of a unit square lattice: sum W V, sum grad W V, and the
    first moment sum x_j dW/dx_j V (gradient with respect to x_j)."""
    k = np.arange(-8, 9)
    x, z = (a.ravel() for a in np.meshgrid(k * 1.0, k * 1.0))
    r = np.hypot(x, z)
    wv = np.array([w(q, hf) for q in r])
    fv = np.array([f(q, hf) for q in r])
    grad_i = -fv * x  # d W_ij / d x_i with i at the origin: F (x_i - x_j)
    return wv.sum(), grad_i.sum(), np.sum(x * (-grad_i)), np.sum(z * (fv * z))


def test_kernel_moments_converge_on_a_lattice():
    """sum W V -> 1, sum grad W V = 0 (exactly, by symmetry), sum x dW/dx V -> -1 as h/dx grows.
    The lattice quadrature error of the Wendland C2 kernel is 1.0 % / 2.6 % at the default
    h/dx = 1.3 and falls below 0.13 % / 0.08 % at h/dx = 2 (this convergence study is the test)."""
    errs = []
    for hf in (1.3, 1.5, 2.0, 2.5):
        s0, s1, m_x, m_z = lattice_moments(hf)
        assert abs(s1) < 1e-14
        assert m_x == pytest.approx(m_z, rel=1e-12)  # isotropic
        errs.append((abs(s0 - 1.0), abs(m_x + 1.0)))
    assert all(a[0] > b[0] and a[1] > b[1] for a, b in zip(errs, errs[1:]))
    assert errs[0][0] < 0.02 and errs[0][1] < 0.03
    assert errs[2][0] < 2e-3 and errs[2][1] < 1e-3


def _stage(water_model, overrides=None):
    model = water_model({**BOX, **(overrides or {})})
    st = Stepper(model)
    s = st.stage(model.parts.y)
    return model, st, s


def test_renormalisation_is_isotropic_on_the_lattice_and_corrects_the_first_moment(water_model):
    """Inside the lattice L = -I / m with m the lattice first moment (L = I up to the kernel's
    quadrature error); next to the axis (with mirrors) and next to walls L differs from I/m, and
    L M = I holds by construction wherever the matrix was invertible."""
    model, st, s = _stage(water_model)
    g, nfb = gradients.renormalise(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, model.h, False, False)
    l00, l01 = g[gradients.L00], g[gradients.L01]
    l11 = g[gradients.L11]
    assert nfb == 0
    hf = model.h / model.dx
    _, _, m_x, _ = lattice_moments(hf)
    P = model.parts
    r_max, z_min, z_max = model.box
    reach = 2.0 * model.h
    bulk = (P.r > reach) & (P.r < r_max - reach) & (P.z > z_min + reach) & (P.z < z_max - reach)
    assert bulk.sum() > 100
    np.testing.assert_allclose(l00[: s.n][bulk], -1.0 / m_x, rtol=1e-10)
    np.testing.assert_allclose(l11[: s.n][bulk], -1.0 / m_x, rtol=1e-10)
    np.testing.assert_allclose(l01[: s.n][bulk], 0.0, atol=1e-10)


def test_corrected_divergence_exact_for_linear_velocity_near_axis_and_walls(water_model):
    """With u = (a r, b z + c) -- odd u_r is what the axis mirrors carry -- and the same field on
    the wall particles, <div u> + u_r / r = 2a + b exactly (P-2 hoop term + P-3 operator), for every
    particle, those next to the axis and to the walls included: drho/dt = -rho (2a + b) with a
    uniform density (no delta-term contribution)."""
    model, st, s = _stage(water_model, {"numerics.delta": 0.0, "numerics.alpha": 0.0})
    a, b, c = 3.0, -1.5, 0.7
    P = model.parts
    y = P.y.copy()
    y[4] = 1000.0
    y[2] = a * y[0]
    y[3] = b * y[1] + c
    s = st.stage(y)
    walls = s.kind == ghosts.WALL
    s.ext[ghosts.VX, walls] = a * s.ext[ghosts.X, walls]
    s.ext[ghosts.VZ, walls] = b * s.ext[ghosts.Z, walls] + c
    s.ext[ghosts.RHO, walls] = 1000.0
    g, _ = gradients.renormalise(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, model.h, False, False)
    gradients.ghost_copy(s.n, s.kind, s.src, s.sr, s.sz, g, st.l_wall)
    k = rates.rates(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, g, model.h, st.params._replace(p_b=0.0),
                    np.zeros(s.n, np.bool_))
    np.testing.assert_allclose(k[4] / y[4], -(2 * a + b), rtol=1e-9)
    near_axis = y[0] < 2 * model.h
    near_wall = (y[0] > model.box[0] - 2 * model.h) | (y[1] > model.box[2] - 2 * model.h) | (y[1] < model.box[1] + 2 * model.h)
    assert near_axis.sum() > 50 and near_wall.sum() > 100


def test_corrected_density_gradient_exact_for_linear_fields(water_model):
    """<grad rho> = L sum (rho_j - rho_i) grad W V is exact for rho = rho0 + c z next to the axis
    (mirrors copy rho, which is even in r) and for rho = rho0 + b r + c z away from the axis."""
    model, st, s = _stage(water_model)
    P = model.parts
    for b, c, where in ((0.0, 40.0, P.r < 2 * model.h), (25.0, 40.0, P.r > 2 * model.h)):
        y = P.y.copy()
        y[4] = 1000.0 + b * y[0] + c * y[1]
        s = st.stage(y)
        g, _ = gradients.renormalise(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, model.h, False, False)
        gx, gz = g[gradients.DRR], g[gradients.DRZ]
        # walls are excluded from the delta-term gradient, so judge particles whose support is
        # free of walls
        r_max, z_min, z_max = model.box
        free = where & (y[0] < r_max - 2 * model.h) & (y[1] > z_min + 2 * model.h) & (y[1] < z_max - 2 * model.h)
        assert free.sum() > 30
        np.testing.assert_allclose(gx[: s.n][free], b, atol=1e-8 * 1000)
        np.testing.assert_allclose(gz[: s.n][free], c, rtol=1e-9)


def test_compression_switch_tells_compression_from_incompressible_straining(water_model):
    """xi = D^2/(D^2 + |S|^2) from the corrected velocity gradient: 1 for a uniform compression
    u = -a x, 0.6 for a plane wave u_z = a z (D = a, |S|^2 = 2a^2/3), and near 0 for the sink
    flow u = -Q x/|x|^3 of a collapsing bubble centred at the origin (D = 0, |S| = sqrt(6) Q/|x|^3)
    on the lattice of the box's interior, away from the sink and the walls. The sink's bound: the
    corrected gradient is exact for a linear field, so its error relative to |S| is of order
    (h/|x|)^2, 0.017 at |x| >= 10 dx (h = 1.3 dx), and D/|S| < 0.05 leaves room for the constant."""
    model, st, s = _stage(water_model)
    P = model.parts
    r_max, z_min, z_max = model.box
    interior = (P.r < r_max - 2 * model.h) & (P.z > z_min + 2 * model.h) & (P.z < z_max - 2 * model.h)
    dist = np.hypot(P.r, P.z)
    fields = {
        "compression": (lambda r, z: (-2.0 * r, -2.0 * z), interior, 1.0, 1e-9),
        "plane wave": (lambda r, z: (0.0 * r, 2.0 * z), interior, 0.6, 1e-9),
        "sink": (lambda r, z: (-r / np.hypot(r, z) ** 3, -z / np.hypot(r, z) ** 3),
                 interior & (dist > 10 * model.dx), 0.0, 0.05**2),
    }
    for name, (u, where, expected, tol) in fields.items():
        y = P.y.copy()
        y[2], y[3] = u(y[0], y[1])
        s = st.stage(y)
        g, _ = gradients.renormalise(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, model.h, True, False)
        gradients.compression_switch(s.n, s.ext, g, st.params.r_axis)
        assert where.sum() > 100, name
        np.testing.assert_allclose(g[gradients.XI, : s.n][where], expected, atol=tol, err_msg=name)


def test_switched_viscosity_scales_alpha_by_the_switch(water_model):
    """With numerics.alpha_switch the pair's alpha is alpha_min + (alpha - alpha_min)(xi_i + xi_j)/2.
    In a uniaxial flow u_z = A (z - z0)^2 (curved, so that the viscosity acts) xi is 0.6 at every
    particle, the axis mirrors' copies included, so two supports away from the walls the rates
    are those of the constant alpha_min + 0.6 (alpha - alpha_min)."""
    model, st, s = _stage(water_model, {"numerics.viscosity": "delta", "numerics.alpha": 0.05})
    P = model.parts
    y = P.y.copy()
    y[3] = 40.0 * (y[1] - 0.1234) ** 2
    s = st.stage(y)
    g, _ = gradients.renormalise(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, model.h, True, False)
    gradients.compression_switch(s.n, s.ext, g, st.params.r_axis)
    gradients.ghost_copy(s.n, s.kind, s.src, s.sr, s.sz, g, st.l_wall)
    quiet = np.zeros(s.n, np.bool_)

    def rates_with(**prm):
        return rates.rates(s.n, s.ext, s.ph, s.kind, s.ptr, s.nbr, g, model.h, st.params._replace(**prm), quiet)

    switched = rates_with(switch=True, alpha_min=0.01)
    constant = rates_with(alpha=0.01 + 0.6 * (0.05 - 0.01))
    r_max, z_min, z_max = model.box
    # (the neighbours' xi too: two supports from the walls, next to which xi is not 0.6)
    free = (P.r < r_max - 4 * model.h) & (P.z > z_min + 4 * model.h) & (P.z < z_max - 4 * model.h)
    assert free.sum() > 100 and (P.r[free] < 2 * model.h).sum() > 10  # next to the axis too
    visc = constant[3, free] - rates_with(alpha=0.0)[3, free]
    assert np.abs(visc).min() > 0.1 * np.abs(visc).max() > 0.0  # the viscosity acts at every one
    np.testing.assert_allclose(switched[3, free], constant[3, free], rtol=1e-9, atol=1e-9 * np.abs(visc).max())
