"""The state of a run: particles as a structure of arrays, and the model that owns them.

Particle arrays have exactly ``n`` entries; adding or removing particles (the volume adaptive
scheme, docs/method.md §9) replaces the arrays through ``Particles.take`` / ``Particles.concat``, so
every kernel sees plain contiguous arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

STATE_ROWS = ("r", "z", "ur", "uz", "rho", "e")  # the integrated state, one row each


@dataclass
class Particles:
    """Real fluid particles (rings), docs/method.md §1. ``y`` holds the integrated state, one
    contiguous row per field (``STATE_ROWS``); ``m`` the ring mass, ``p`` and ``c`` the pressure
    and sound speed of the last EOS refresh, ``mat`` the index into the model's material table,
    ``bubble`` the gas body a particle belongs to (-1 for water)."""

    y: np.ndarray  # (6, n) float64
    m: np.ndarray
    p: np.ndarray
    c: np.ndarray
    mat: np.ndarray  # int64
    bubble: np.ndarray  # int64

    r = property(lambda self: self.y[0])
    z = property(lambda self: self.y[1])
    ur = property(lambda self: self.y[2])
    uz = property(lambda self: self.y[3])
    rho = property(lambda self: self.y[4])
    e = property(lambda self: self.y[5])

    def __post_init__(self):
        """Every array C-contiguous, whoever built it: a strided row of ``y`` (from ``y[:, keep]``)
        is another array type to Numba, and each kernel would compile a second signature for it."""
        for k in ("y", "m", "p", "c", "mat", "bubble"):
            setattr(self, k, np.ascontiguousarray(getattr(self, k)))

    @property
    def n(self) -> int:
        return self.y.shape[1]

    @property
    def area(self) -> np.ndarray:
        """Cross-section area V = m / (2 pi r rho) (P-9)."""
        return self.m / (2.0 * np.pi * self.r * self.rho)

    def take(self, idx: np.ndarray) -> Particles:
        """The particles ``idx`` (a permutation or a selection), as new contiguous arrays."""
        return Particles(y=self.y[:, idx], **{k: getattr(self, k)[idx] for k in ("m", "p", "c", "mat", "bubble")})

    def arrays(self) -> dict[str, np.ndarray]:
        """Every field by name (state rows included): snapshots and checkpoints."""
        out = {name: self.y[k] for k, name in enumerate(STATE_ROWS)}
        out.update(m=self.m, p=self.p, c=self.c, mat=self.mat, bubble=self.bubble)
        return out

    @classmethod
    def from_arrays(cls, d: dict[str, np.ndarray]) -> Particles:
        return cls(
            y=np.stack([np.asarray(d[k], np.float64) for k in STATE_ROWS]),
            m=np.asarray(d["m"], np.float64),
            p=np.asarray(d["p"], np.float64),
            c=np.asarray(d["c"], np.float64),
            mat=np.asarray(d["mat"], np.int64),
            bubble=np.asarray(d["bubble"], np.int64),
        )


@dataclass
class Model:
    """Everything ``solver.run`` needs: the validated case, the particles, the fixed wall
    particles, the materials and the switches the scene asked for (built by ``solver.build``)."""

    case: Any
    parts: Particles
    dx: float
    h: float
    mat_kind: np.ndarray  # (n_mat,) int64, solver.eos kinds
    mat_par: np.ndarray  # (n_mat, NPAR) float64
    cavitation: np.ndarray  # (n_mat,) p_cav of each water material, -inf elsewhere (solver/cavitation.py)
    wall_r: np.ndarray
    wall_z: np.ndarray
    wall_mat: np.ndarray  # material whose inverse EOS gives the wall density
    grid_box: tuple[float, float, float, float]  # r0, z0, r1, z1 of the cell grid
    z_mirror: float  # z of the mirror plane, NaN when there is none
    box: tuple[float, float, float, float]  # fluid domain r_max, z_min, z_max (r from 0)
    sponge: dict  # {"width": m, "walls": [...], "sigma_max": 1/s}
    gravity: float  # g in m/s^2 along -z (0 when the scene has no gravity)
    p_ref: float  # ambient pressure at z = 0 (p_atm + rho g depth)
    gauges: dict  # {"name": [...], "r": array, "z": array}
    bubble_names: list[str]
    t: float = 0.0
    step: int = 0
    # recent gas volumes per bubble, v (n_samples, n_bubbles), of the far field (solver/farfield.py)
    far_field: dict = field(default_factory=lambda: {"t": np.zeros(0), "v": np.zeros((0, 0))})
    # spherical domain (cases.schema.Domain.shape): {"radius": R_d, "z_c": centre}; None for a box
    sphere: dict | None = None
    counters: dict = field(
        default_factory=lambda: {"n_split": 0, "n_merge": 0, "n_axis_reflections": 0, "n_l_fallback": 0}
    )
    info: dict = field(default_factory=dict)  # derived facts of the build (domain choice, masses)
    cursor: dict = field(default_factory=dict)  # output sampling state of solver.run (checkpointed)
    prelude: dict | None = None  # rows before the model's start time (solver.remap: the 1-D tier's)
    resumed: bool = False
