"""What the CLI prints: estimates, progress, a run's status line, its gauges' peaks."""

from __future__ import annotations


def estimate_lines(name: str, model: str, e: dict) -> list[str]:
    """An estimate (``service.checks.assess``) in words: the pick of an accuracy target, size,
    steps, wall time, error band."""
    from solver import accuracy

    from service.select import text

    picked = text(e["selection"], notes=False) if e.get("selection") else []  # the band's own lines have them
    model = e["selection"]["model"] if picked else model
    size = f"{e['n_particles']:,} particles, " if e["n_particles"] else ""
    line = f"{name} ({model}): {size}{e['memory_bytes'] / 2**30:.3g} GiB, {e['values']:,.0f} result values"
    if e["steps"] is not None:
        line += f", {e['steps']:,} steps"
    if e["wall_s"] is None:
        line += ", wall time not estimated" + (" (the kernels are not compiled on this machine yet; the first run "
                                               "compiles them, about a minute)" if e["steps"] is not None else "")
    else:
        line += f", expected wall time {duration(e['wall_s'])}"
        if e["particle_steps_per_s"]:
            line += f" (at {e['particle_steps_per_s']:,.0f} particle-steps/s, measured on this machine now)"
    return picked + [line] + accuracy.text(e["error"])


def progress_words(t: float, info: dict, eta: float | None) -> str:
    """``ETA 0:40, t = 0.00021 s, step 120, 4400 particles`` (no particles for a fast tier; the
    phase instead while there is no progress yet)."""
    if info.get("phase"):
        return str(info["phase"])
    words = [f"ETA {duration(eta)}"] if eta is not None else []
    words += [f"t = {t:.4g} s", f"step {info.get('step', '?')}"]
    if info.get("n_particles"):
        words.append(f"{info['n_particles']} particles")
    return ", ".join(words)


def duration(seconds: float) -> str:
    """``m:ss``, or ``h:mm:ss`` from an hour."""
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}" if seconds >= 3600 else f"{seconds // 60}:{seconds % 60:02d}"


def peaks_table(gauges) -> str:
    """Per gauge: peak pressure and its time."""
    import numpy as np

    lines = [f"{'gauge':>12} {'r (m)':>8} {'z (m)':>8} {'peak (MPa)':>11} {'at t (ms)':>10}"]
    p = gauges["pressure"]
    for g in gauges["gauge"].values:
        col = p.sel(gauge=g).values
        if col.size == 0 or np.all(np.isnan(col)):
            peak, when = float("nan"), float("nan")
        else:
            i = int(np.nanargmax(col))
            peak, when = col[i], float(gauges["time"].values[i])
        lines.append(f"{g!s:>12} {float(gauges['r'].sel(gauge=g)):>8.3g} {float(gauges['z'].sel(gauge=g)):>8.3g} "
                     f"{peak * 1e-6:>11.4g} {when * 1e3:>10.4g}")
    return "\n".join(lines)


def status_line(job: dict) -> str:
    """One line of a run (its API JSON): id, name, state, per cent, progress, message."""
    p = job["progress"]
    line = f"{job['id']}  {job['name']:<24} {job['state']:<10} {p['percent']:>3d}%"
    if job["status"] == "running":
        line += f"  {duration(p['wall_time'])} elapsed, " + progress_words(p["t"], p["info"], p["eta"])
    return line + (f"  {job['message']}" if job.get("message") else "")
