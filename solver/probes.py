"""What the users read (docs/method.md §11): gauge pressures and diagnostics; the bubble histories
are the gas bodies of ``solver.bubbles``."""

from __future__ import annotations

import numpy as np
from numba import njit

from solver.eos import LIQUID
from solver.ghosts import P, V, WALL, X, Z
from solver.kernel import w
from solver.neighbours import cell_of


@njit(cache=True)
def gauge_pressure(gr, gz, ext, ph, kind, h, start, order, x0, z0, size, nx, nz):
    """Shepard-normalised kernel interpolation of the water pressure at the gauges,
    p(g) = sum_j p_j W_gj V_j / sum_j W_gj V_j over water particles (real and mirror) within 2h
    (docs/method.md §11); NaN where a gauge has no water neighbour. The candidates are those of the 3x3
    block of the step's cells ``start, order`` (solver.step.Stage: built where the particles
    were when the neighbour lists were, of side 2h), so no cell list is built per sample."""
    x, y, pe, va = ext[X], ext[Z], ext[P], ext[V]
    out = np.empty(gr.shape[0])
    for g in range(gr.shape[0]):
        ix, iz = cell_of(gr[g], gz[g], x0, z0, size, nx, nz)
        num = 0.0
        den = 0.0
        for cz in range(max(iz - 1, 0), min(iz + 2, nz)):
            for cx in range(max(ix - 1, 0), min(ix + 2, nx)):
                c = cz * nx + cx
                for s in range(start[c], start[c + 1]):
                    j = order[s]
                    if kind[j] == WALL or ph[j] != LIQUID:
                        continue
                    wv = w(np.sqrt((gr[g] - x[j]) ** 2 + (gz[g] - y[j]) ** 2), h) * va[j]
                    num += pe[j] * wv
                    den += wv
        out[g] = num / den if den > 0.0 else np.nan
    return out


def diagnostics_row(model, dt: float) -> dict[str, float]:
    """Totals of the real particles (docs/method.md §11): mass, energy (kinetic + internal), counts;
    mass and energy of the whole scene when a symmetry plane halves it."""
    P = model.parts
    c = model.counters
    sym = model.info.get("symmetry_factor", 1.0)
    return {
        "mass": sym * float(P.m.sum()),
        "energy": sym * float(np.sum(P.m * (0.5 * (P.ur**2 + P.uz**2) + P.e))),
        "n_particles": float(P.n),
        "dt": float(dt),
        "n_split": float(c["n_split"]),
        "n_merge": float(c["n_merge"]),
        "n_axis_reflections": float(c["n_axis_reflections"]),
        "n_l_fallback": float(c["n_l_fallback"]),
        "step": float(model.step),
    }


def first_cycle(t: np.ndarray, R: np.ndarray, top: float = 0.02) -> dict[str, float]:
    """The first maximum and the first minimum after it of a radius history R(t): R_max, R_min and
    their times. R_max and R_min are the sampled extremes; t_max is the vertex of the
    least-squares parabola through the samples within ``top`` (2 %) of R_max around it: the top
    is flat, so the sample of the largest R can lie anywhere within it, where the vertex follows
    the whole top. t_min is the sample
    time (the minimum is sharp). NaN for what the history does not reach."""
    out = {"t_max": np.nan, "R_max": np.nan, "t_min": np.nan, "R_min": np.nan}
    if t.size < 3:
        return out
    k = int(np.argmax(R))
    lo, hi = k, k
    while lo > 0 and R[lo - 1] >= (1.0 - top) * R[k]:
        lo -= 1
    while hi < R.size - 1 and R[hi + 1] >= (1.0 - top) * R[k]:
        hi += 1
    if hi == R.size - 1:  # still rising or flat at the end: no maximum yet
        return out
    out["R_max"] = float(R[k])
    a, b, _ = np.polyfit(t[lo:hi + 1] - t[k], R[lo:hi + 1], 2) if hi - lo >= 2 else (0.0, 0.0, 0.0)
    out["t_max"] = float(t[k] - b / (2.0 * a)) if a < 0.0 else float(t[k])
    after = np.arange(hi + 1, R.size)
    kc = after[int(np.argmin(R[after]))]
    if kc < R.size - 1:
        out.update(t_min=float(t[kc]), R_min=float(R[kc]))
    return out
