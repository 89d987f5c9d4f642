"""Spherical-bubble equations: Rayleigh-Plesset, Keller-Miksis and Gilmore, for one bubble or
for several bubbles on the axis that feel each other's radiated pressure.

All three equations are written in one form, linear in the wall accelerations A_k = R_k'':

    m_k A_k + s_k sum_{j != k} (R_j^2 A_j + 2 R_j U_j^2) / d_kj = f_k,

where U = R', d_kj the centre distance, and (m, f, s) per equation (``_terms``); the sum is the
pressure radiated by bubble j at bubble k's centre divided by rho (the primary Bjerknes coupling
of docs/references.md, "Two bubbles"). The gas is polytropic, p_B = p_g0 (R0/R)^(3 gamma)
(P-8, docs/method.md §8), the far field is at the hydrostatic pressure of each bubble's centre.

Time integration: a stiff-capable scipy integrator with error control (the collapse of a nearly
empty bubble is stiff), LSODA by default (Adams/BDF with automatic switching), stepped one step
at a time so that a caller can write rows, report progress and stop between steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import BDF, LSODA, Radau
from scipy.optimize import brentq

from solver.eos import TAIT_GAMMA

EQUATIONS = ("rayleigh-plesset", "keller-miksis", "gilmore")

# Integrator and error control: relative tolerance RTOL, absolute tolerance RTOL * ATOL_FRACTION
# of the scales R_ref = largest R0 and U_ref = sqrt(p_ref / rho). Chosen with
# benchmarks/tiers_tolerance.py on bubble-single (Keller-Miksis, 4001 samples): LSODA at rtol 1e-8
# puts R_max, t_max, t_collapse and the collapse pressure within 1.4e-7 of Radau at 1e-11 in
# 345 steps, 0.15-0.27 s; Radau needs rtol 1e-6 (0.4 s) and BDF 1e-9 (1.0 s) for that accuracy.
# 1e-7 is far below the model differences (Gilmore vs Keller-Miksis: 3e-4 in R_max).
METHODS = {"LSODA": LSODA, "Radau": Radau, "BDF": BDF}
METHOD = "LSODA"
RTOL = 1.0e-8
ATOL_FRACTION = 1.0e-2


class OdeFailure(RuntimeError):
    """The integrator could not continue (step size underflow, non-finite state)."""


@dataclass(frozen=True)
class Scene:
    """Bubbles on the axis in an unbounded liquid. Arrays have one entry per bubble.

    ``p_inf``: ambient (hydrostatic) pressure at each centre; ``rho``, ``c``: liquid density and
    sound speed (the Tait constant B = rho c^2 / n of P-7, docs/method.md §8, for Gilmore)."""

    radius: np.ndarray
    pressure: np.ndarray
    gamma: np.ndarray
    z: np.ndarray
    p_inf: np.ndarray
    rho: float
    c: float
    equation: str = "keller-miksis"

    def __post_init__(self):
        if self.equation not in EQUATIONS:
            raise ValueError(f"equation must be one of {', '.join(EQUATIONS)}, not {self.equation!r}")
        for name in ("radius", "pressure", "gamma", "z", "p_inf"):
            object.__setattr__(self, name, np.atleast_1d(np.asarray(getattr(self, name), dtype=float)))
        gap = np.abs(self.z[:, None] - self.z[None, :])
        np.fill_diagonal(gap, np.inf)
        if np.any(gap <= 0.0):
            raise ValueError("bubbles: two bubbles share the same centre")
        object.__setattr__(self, "inverse_distance", 1.0 / gap)

    @property
    def n(self) -> int:
        return self.radius.size

    def gas_pressure(self, R):
        """Polytropic gas, p_B = p_g0 (R0/R)^(3 gamma) (P-8, docs/method.md §8; docs/references.md)."""
        return self.pressure * (self.radius / R) ** (3.0 * self.gamma)


def _terms(scene: Scene, R, U):
    """(m, f, s) of each equation (docs/references.md, "Bubble"; no viscosity, no surface tension):

    * Rayleigh-Plesset R A + 3/2 U^2 = (p_B - p_inf)/rho: m = R, s = 1.
    * Keller-Miksis (1 - U/c) R A + 3/2 (1 - U/(3c)) U^2 = (1 + U/c)(p_B - p_inf)/rho
      + R/(rho c) dp_B/dt: m = (1 - U/c) R, s = 1 + U/c.
    * Gilmore (1 - U/C) R A + 3/2 (1 - U/(3C)) U^2 = (1 + U/C) H + (1 - U/C)(R/C) dH/dt with Tait
      water p + B = (p_inf + B)(rho/rho_inf)^n, B = rho c^2/n: enthalpy at the wall
      H = n/(n-1) (p_inf + B)/rho [((p_B + B)/(p_inf + B))^((n-1)/n) - 1], local sound speed
      C = c ((p_B + B)/(p_inf + B))^((n-1)/(2n)), dH/dt = (dp_B/dt)/rho_wall; s = 1 + U/C.

    In the coupled form the neighbour's radiated pressure adds to p_inf; its retardation d/c
    and its time derivative are neglected (d/c is 17-34 us for the library pairs against a
    1.4 ms expansion), and for Gilmore H is linearised in it (dH/dp_inf = -1/rho_inf)."""
    pB = scene.gas_pressure(R)
    dpB = -3.0 * scene.gamma * pB * U / R
    rho, c = scene.rho, scene.c
    if scene.equation == "rayleigh-plesset":
        return R, (pB - scene.p_inf) / rho - 1.5 * U**2, np.ones_like(R)
    if scene.equation == "keller-miksis":
        m = (1.0 - U / c) * R
        f = (1.0 + U / c) * (pB - scene.p_inf) / rho + R * dpB / (rho * c) - 1.5 * (1.0 - U / (3.0 * c)) * U**2
        return m, f, 1.0 + U / c
    n = TAIT_GAMMA
    B = rho * c**2 / n
    ratio = (pB + B) / (scene.p_inf + B)
    C = c * ratio ** ((n - 1.0) / (2.0 * n))
    H = n / (n - 1.0) * (scene.p_inf + B) / rho * (ratio ** ((n - 1.0) / n) - 1.0)
    dH = dpB / (rho * ratio ** (1.0 / n))
    m = (1.0 - U / C) * R
    f = (1.0 + U / C) * H + (1.0 - U / C) * R / C * dH - 1.5 * (1.0 - U / (3.0 * C)) * U**2
    return m, f, 1.0 + U / C


def accelerations(scene: Scene, R: np.ndarray, U: np.ndarray) -> np.ndarray:
    """Wall accelerations A (shape of R: (..., n_bubbles)) from the coupled linear system of the
    module docstring, solved for all bubbles at once."""
    m, f, s = _terms(scene, R, U)
    K = scene.inverse_distance
    M = s[..., :, None] * K * (R**2)[..., None, :]
    M = M + m[..., :, None] * np.eye(scene.n)
    F = f - s * ((2.0 * R * U**2) @ K.T)
    return np.linalg.solve(M, F[..., None])[..., 0]


def liquid_pressure(scene: Scene, R, U, A, r, z, p_ambient):
    """Pressure in the liquid at points (r, z) (arrays, shape (p,)) for states of shape
    (..., n_bubbles): incompressible potential flow of the sources phi_k = -R_k^2 U_k / |x - x_k|,
    unsteady Bernoulli p = p_ambient + rho sum_k (R_k^2 A_k + 2 R_k U_k^2)/|x - x_k| - rho |u|^2/2
    with u the summed source velocities (at a single bubble's wall this is its Rayleigh-Plesset
    equation). The flow is incompressible, so a change at a bubble is felt everywhere at once, where
    the compressible equations' liquid would delay it by (|x - x_k| - R_k)/c (about 20 us at the
    library cases' gauges, 30 mm off). A point inside a bubble gets its gas pressure (the larger
    where two overlap).
    Shape (..., p)."""
    dr = np.asarray(r, float)[:, None]
    dz = np.asarray(z, float)[:, None] - scene.z[None, :]
    dist = np.hypot(dr, dz)  # (p, n)
    strength = R**2 * U  # (..., n)
    with np.errstate(divide="ignore", invalid="ignore"):  # a point at a centre is inside: replaced below
        phi_t = (R**2 * A + 2.0 * R * U**2)[..., None, :] / dist
        ur = np.sum(strength[..., None, :] * dr / dist**3, axis=-1)
        uz = np.sum(strength[..., None, :] * dz / dist**3, axis=-1)
    p = p_ambient + scene.rho * (np.sum(phi_t, axis=-1) - 0.5 * (ur**2 + uz**2))
    inside = dist < R[..., None, :]
    gas = np.where(inside, scene.gas_pressure(R)[..., None, :], -np.inf).max(axis=-1)
    return np.where(inside.any(axis=-1), gas, p)


def energy(scene: Scene, R, U) -> np.ndarray:
    """Energy of one bubble and its liquid, conserved by the Rayleigh-Plesset equation:
    E = 2 pi rho R^3 U^2 (liquid kinetic) + p_inf V (work against the far field)
      + p_B V / (gamma - 1) (gas internal energy), V = 4/3 pi R^3."""
    V = 4.0 / 3.0 * np.pi * R**3
    return 2.0 * np.pi * scene.rho * R**3 * U**2 + scene.p_inf * V + scene.gas_pressure(R) * V / (scene.gamma - 1.0)


def rayleigh_collapse_time(max_radius: float, rho: float, dp: float) -> float:
    """Rayleigh collapse time of an empty bubble, t_c = 0.915 R_max sqrt(rho / dp)
    (docs/references.md)."""
    return 0.915 * max_radius * np.sqrt(rho / dp)


def energy_balance_pressure(x: float, gamma: float) -> float:
    """p_g0 / p_inf for a bubble starting at rest at R0 = x R_max that just reaches R_max
    (polytropic gas, no losses; docs/references.md):
    p_g0/p_inf = (gamma - 1)(1 - x^3) / (x^3 (1 - x^(3 (gamma - 1))))."""
    return (gamma - 1.0) * (1.0 - x**3) / (x**3 * (1.0 - x ** (3.0 * (gamma - 1.0))))


@dataclass
class Block:
    """Samples of one stretch of integration at the requested times (arrays (n_t, n_bubbles)),
    with the step count and the last step size so far."""

    t: np.ndarray
    R: np.ndarray
    U: np.ndarray
    A: np.ndarray
    steps: int
    dt: float


def _extremum(solver_dense, k: int, n: int, t0: float, t1: float) -> tuple[float, np.ndarray]:
    t = brentq(lambda s: solver_dense(s)[n + k], t0, t1, xtol=1e-15 + 1e-12 * t1)
    return t, solver_dense(t)


def march(scene: Scene, times: np.ndarray, rtol: float = RTOL, rows_per_block: int = 200, method: str = METHOD):
    """Integrate from rest at t = 0 to ``times[-1]``, yielding ``(Block, extrema)`` with the
    samples at ``times`` (increasing, starting at 0) every ``rows_per_block`` rows. ``extrema``
    (one list, growing as the run goes) holds ``(t, bubble, kind, R)`` with kind "max" or "min"
    for every turning point of R, located by root finding on the step's dense output.
    Raises ``OdeFailure`` where the integrator stops."""
    n = scene.n
    y0 = np.concatenate([scene.radius, np.zeros(n)])
    p_ref = max(scene.pressure.max(), scene.p_inf.max())
    scale = np.concatenate([np.full(n, scene.radius.max()), np.full(n, np.sqrt(p_ref / scene.rho))])

    def fun(t, y):
        Y = np.atleast_2d(y.T)
        A = accelerations(scene, Y[:, :n], Y[:, n:])
        out = np.concatenate([Y[:, n:], A], axis=1)
        return out.T if y.ndim == 2 else out[0]

    solver = METHODS[method](fun, 0.0, y0, times[-1], rtol=rtol, atol=rtol * ATOL_FRACTION * scale,
                             vectorized=method != "LSODA")
    extrema = []
    buffer_t, buffer_y = [np.array([0.0])], [y0[None, :]]
    index, steps = 1, 0
    while solver.status == "running":
        y_old, t_old = solver.y.copy(), solver.t
        message = solver.step()
        steps += 1
        if solver.status == "failed" or not np.all(np.isfinite(solver.y)) or np.any(solver.y[:n] <= 0.0):
            raise OdeFailure(
                f"{scene.equation}: integration stopped at t = {solver.t:.6g} s after {steps} steps "
                f"({message or 'non-finite or non-positive radius'})"
            )
        dense = solver.dense_output()
        for k in range(n):
            u0, u1 = y_old[n + k], solver.y[n + k]
            if (u0 > 0.0 >= u1) or (u0 < 0.0 <= u1):
                t_e, y_e = _extremum(dense, k, n, t_old, solver.t)
                extrema.append((t_e, k, "max" if u0 > 0.0 else "min", float(y_e[k])))
        stop = np.searchsorted(times, solver.t, side="right")
        if stop > index:
            buffer_t.append(times[index:stop])
            buffer_y.append(dense(times[index:stop]).T)
            index = stop
        if sum(b.size for b in buffer_t) >= rows_per_block or solver.status == "finished":
            t = np.concatenate(buffer_t)
            Y = np.concatenate(buffer_y)
            R, U = Y[:, :n], Y[:, n:]
            yield Block(t, R, U, accelerations(scene, R, U), steps, solver.step_size), extrema
            buffer_t, buffer_y = [], []


def solve(scene: Scene, times: np.ndarray, rtol: float = RTOL, method: str = METHOD) -> tuple[Block, list]:
    """The whole run at once: one ``Block`` with every sample, and the list of extrema."""
    blocks, extrema = [], []
    for block, extrema in march(scene, times, rtol, method=method):
        blocks.append(block)
    last = blocks[-1]
    return Block(
        np.concatenate([b.t for b in blocks]),
        np.concatenate([b.R for b in blocks]),
        np.concatenate([b.U for b in blocks]),
        np.concatenate([b.A for b in blocks]),
        last.steps,
        last.dt,
    ), extrema
