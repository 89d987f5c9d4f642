"""PNG plots of a run's series: one panel per variable, one line per gauge or bubble; for gauge
pressure of a shock case, optionally the empirical free-field curves of docs/references.md."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

# Plot-friendly units: (scale, label) by SI unit.
_SCALES = {"Pa": (1e-6, "MPa"), "s": (1e3, "ms")}


def _scaled(units: str) -> tuple[float, str]:
    return _SCALES.get(units, (1.0, units))


def figure(group: str, ds: xr.Dataset, title: str, case=None) -> plt.Figure:
    """Every variable of ``ds`` against time. With ``case`` (a ``cases.Case`` with charges) the
    gauge panel also shows the Zamyshlyaev-Yakovlev and Cole curves for each gauge."""
    names = list(ds.data_vars)
    ncols = 1 if len(names) < 3 else 2
    nrows = -(-len(names) // ncols) or 1
    fig, axes = plt.subplots(nrows, ncols, figsize=(7 * ncols, 3.2 * nrows + 0.6), squeeze=False)
    tscale, tunit = _scaled("s")
    t = ds["time"].values * tscale
    for ax, name in zip(axes.flat, names):
        var = ds[name]
        scale, unit = _scaled(var.attrs.get("units", ""))
        other = [d for d in var.dims if d != "time"]
        labels = ds[other[0]].values if other else [None]
        for label in labels:
            y = (var.sel({other[0]: label}) if other else var).values * scale
            ax.plot(t, y, lw=1.2, label=str(label) if label is not None else None)
        ax.set_ylabel(f"{name} ({unit})")
        ax.set_title(var.attrs.get("long_name", name), fontsize=9)
        ax.grid(alpha=0.3)
        if other:
            ax.legend(fontsize=8)
    if case is not None and group == "gauges" and case.charges and "pressure" in names:
        _empirical(axes.flat[0], case, ds, tscale)
        if case.model != "1d":
            _one_d(axes.flat[0], case, ds, tscale)
    for ax in axes[-1]:
        ax.set_xlabel(f"time ({tunit})")
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{title}: {group}")
    fig.tight_layout()
    return fig


def _empirical(ax, case, ds: xr.Dataset, tscale: float) -> None:
    """Free-field histories for each gauge (docs/references.md, "Shock wave"): ambient pressure plus
    the Zamyshlyaev-Yakovlev (1973) history p = Pm exp(-t/theta), 0.368 Pm theta/t up to
    5 theta, and the same history with Cole's (1948) Pm and theta; the shock arrives at the
    empirical tier's arrival time (``empirical.arrival_time``: the front runs at the Rice-Walsh
    shock speed of the local peak).
    Several charges add up (acoustic superposition, as in that tier)."""
    from solver.eos import charge_radius
    from solver.tiers import ambient_pressure, charge_distances, empirical

    t = ds["time"].values
    rho_c = case.water.rho0 * case.water.c0
    fits = {
        "Zamyshlyaev-Yakovlev": lambda w, R: empirical.zamyshlyaev_yakovlev(w, R, rho_c),
        "Cole": empirical.cole,
    }
    names = [g.name for g in case.gauges]
    for fit, style in zip(fits, ("--", ":")):
        excess = {name: np.zeros_like(t) for name in names}
        for pair in charge_distances(case):
            mass, R = case.charges[pair["charge"]].mass, pair["distance"]
            if R > charge_radius(mass):
                f = fits[fit](mass, R)
                t_a = empirical.arrival_time(mass, R, case.water.rho0)
                excess[pair["gauge"]] += empirical.zy_history(t - t_a, f["peak_pressure"], f["decay_time"])
        for g in case.gauges:
            p = ambient_pressure(case, np.array([g.z]))[0] + excess[g.name]
            ax.plot(t * tscale, p * 1e-6, style, lw=1.0, label=f"{g.name}: {fit}")
    ax.legend(fontsize=8)


ONE_D_CELLS = 100  # cells per charge radius of the plotted 1-D reference (1 m peak -4 %, arrival 0.1 %)


def _one_d(ax, case, ds: xr.Dataset, tscale: float) -> None:
    """The 1-D spherical tier's free-field history at each gauge (solver/tiers/spherical.py, at
    ONE_D_CELLS cells per radius): the converged solution of the same equations, for a case with
    one charge whose scene (apart from its boundaries) a free field stands for."""
    from cases import CaseError, load_dict
    from solver.tiers import spherical

    data = case.model_dump(mode="json") | {"model": "1d", "domain": {"size": "auto"}, "initial": {},
                                           "resolution": {"particles_per_radius": ONE_D_CELLS}}
    try:
        reference = load_dict(data)
    except CaseError:  # two charges, gravity, ...: no free field of one charge
        return
    hist = spherical.gauge_histories(reference)
    for j, g in enumerate(case.gauges):
        ax.plot(hist.t * tscale, hist.pressure[:, j] * 1e-6, "k-", lw=0.8, alpha=0.7,
                label=f"{g.name}: 1-D tier ({ONE_D_CELLS}/R0)")
    ax.legend(fontsize=8)


# Units of the particle fields of a snapshot (solver/model.py, Particles.arrays).
SNAPSHOT_UNITS = {"r": "m", "z": "m", "ur": "m/s", "uz": "m/s", "rho": "kg/m3", "e": "J/kg", "p": "Pa",
                  "c": "m/s", "m": "kg", "area": "m2", "mat": "1", "bubble": "1"}


def snapshot_figure(time: float, fields: dict[str, np.ndarray], field: str) -> plt.Figure:
    """The particles of a snapshot in the r-z half plane, coloured by ``field``."""
    scale, unit = _scaled(SNAPSHOT_UNITS.get(field, ""))
    r, z = fields["r"], fields["z"]
    fig, ax = plt.subplots(figsize=(6, 6 * max(0.3, min(3.0, np.ptp(z) / max(np.ptp(r), 1e-30)))))
    dots = ax.scatter(r, z, c=fields[field] * scale, s=max(0.2, 4e4 / max(r.size, 1)), cmap="viridis", linewidths=0)
    fig.colorbar(dots, ax=ax, label=f"{field} ({unit})")
    ax.set_aspect("equal")
    ax.set_xlabel("r (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"t = {time * 1e3:.4g} ms, {r.size} particles")
    fig.tight_layout()
    return fig


def png(fig: plt.Figure) -> bytes:
    out = io.BytesIO()
    fig.savefig(out, format="png", dpi=100)
    plt.close(fig)
    return out.getvalue()
