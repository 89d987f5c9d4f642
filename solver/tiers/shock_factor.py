"""Shock factors of naval practice (docs/references.md, "Shock wave"): every result with a charge
and a gauge carries them, whatever the model tier (``shock_factors`` builds the root attribute)."""

from __future__ import annotations

import math


def shock_factor(mass: float, distance: float) -> float:
    """Hull-shock factor SF = sqrt(W) / R in kg^(1/2)/m (docs/references.md), W the TNT mass in kg and
    R the stand-off in m."""
    return math.sqrt(mass) / distance


def keel_shock_factor(sf: float, attack_angle: float) -> float:
    """Keel-shock factor SF (1 + sin alpha) / 2 for an attack angle alpha in radians, the angle
    between the keel plane and the line from the charge to the target (docs/references.md)."""
    return sf * (1.0 + math.sin(attack_angle)) / 2.0


def charge_distances(case) -> list[dict]:
    """Every (gauge, charge) pair of a case with its stand-off R from the charge centre (m)."""
    return [
        {"gauge": g.name, "charge": k, "distance": math.hypot(g.r, g.z - c.z)}
        for g in case.gauges
        for k, c in enumerate(case.charges)
    ]


def shock_factors(case) -> list[dict]:
    """The ``shock_factors`` root attribute: per (gauge, charge) pair the stand-off and SF
    (None for a gauge at the charge centre).

    The keel-shock variant needs an attack angle per gauge, which the case schema does not have
    yet; ``keel_shock_factor`` is ready for it."""
    return [
        {
            **pair,
            "shock_factor": shock_factor(case.charges[pair["charge"]].mass, pair["distance"])
            if pair["distance"] > 0.0
            else None,
        }
        for pair in charge_distances(case)
    ]
