"""The Pareto fronts of docs/validation.md: rows of ``{"wall": s, "err": {key: {quantity: e}}}``,
the rows that no other row beats in both wall time and |error|, and their figures."""

from __future__ import annotations

import math

import numpy as np


def pct(x: float) -> str:
    return "—" if not np.isfinite(x) else f"{100.0 * x:+.1f}"


def front(rows: list[dict], key: str, quantity: str) -> list[dict]:
    """The rows that no other row beats in both wall time and |error| (ascending wall time)."""
    pts = [r for r in rows if np.isfinite(r["err"][key][quantity])]
    pts.sort(key=lambda r: (r["wall"], abs(r["err"][key][quantity])))
    out, best = [], math.inf
    for r in pts:
        e = abs(r["err"][key][quantity])
        if e < best:
            out.append(r)
            best = e
    return out


def point(r: dict, key: str, quantity: str) -> tuple[float, float]:
    """(wall s, |error| %) of a row on the log-log axes, floored so that zeros show."""
    return max(r["wall"], 1e-4), max(abs(r["err"][key][quantity]) * 100, 1e-2)


def draw_front(ax, rows: list[dict], key: str, quantity: str, title: str) -> None:
    """The front of one panel as a dashed line, with the panel's title, axis label and grid."""
    xy = [point(r, key, quantity) for r in front(rows, key, quantity)]
    ax.loglog([x for x, _ in xy], [y for _, y in xy], "k--", lw=1.0, label="Pareto front")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("wall time (s)")
    ax.grid(alpha=0.3, which="both")


def save(fig, axes, ylabel: str, path, right: float) -> None:
    """The shared legend right of the panels (``right``: the panels' share of the width), saved."""
    axes[0].set_ylabel(ylabel)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="center right")
    fig.tight_layout(rect=(0.0, 0.0, right, 1.0))
    fig.savefig(path, dpi=90)
