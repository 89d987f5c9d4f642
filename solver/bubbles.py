"""The gas bodies of a model: what the physics (the far field's volume history, the sponge's
target) and the outputs (the bubble rows) read of each bubble."""

from __future__ import annotations

import numpy as np


def bodies(model) -> dict[str, np.ndarray]:
    """Per gas body and in total (last column): volume V = sum 2 pi r_i V_i = sum m_i / rho_i
    (P-12), maximum and mass-weighted mean gas pressure, volume-weighted centroid z, particle
    count (docs/method.md §11) of the model's particles. Empty bodies give volume 0 and NaN
    pressures/centroid. With a symmetry plane z_m (symmetry factor 2) volume and count are those of
    the whole body and its centroid lies on the plane."""
    parts, z_m, sym = model.parts, model.z_mirror, model.info.get("symmetry_factor", 1.0)
    gas = parts.bubble >= 0
    b = parts.bubble[gas]
    m, rho, p, z = parts.m[gas], parts.rho[gas], parts.p[gas], parts.z[gas]
    k = len(model.bubble_names)
    vol_i = m / rho
    cols = np.concatenate([b, np.full(b.shape[0], k)])  # every particle also counts in the total

    def per(weights):
        return np.bincount(cols, weights=np.concatenate([weights, weights]), minlength=k + 1)

    vol = per(vol_i)
    mass = per(m)
    count = per(np.ones_like(m))
    pmax = np.full(k + 1, np.nan)
    if b.size:
        np.fmax.at(pmax, cols, np.concatenate([p, p]))
    with np.errstate(invalid="ignore", divide="ignore"):
        pmean = per(m * p) / mass
        cz = per(vol_i * z) / vol
    if not np.isnan(z_m):
        cz = np.where(vol > 0.0, z_m, np.nan)
    return {"volume": sym * vol, "pressure_max": pmax, "pressure_mean": pmean, "centroid_z": cz,
            "n_particles": sym * count}
