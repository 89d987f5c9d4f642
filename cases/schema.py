"""The case format: what a run is, validated before any kernel sees it.

A case is a TOML file on disk or the same structure as JSON over HTTP. Every model forbids
unknown keys, and every number carries its allowed range, so a bad case fails with a message
that names the field (``domain.r_max``) and the range it must lie in.

Defaults chosen here are the method's defaults (``docs/method.md``), except where a stage's differ
(``STAGE_DEFAULTS``); where the project measured a choice, the measurement is cited next to it.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from cases.free_field import free_field_errors, remap_errors

Pos = Annotated[float, Field(gt=0.0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class Domain(_Strict):
    """Water domain in the r-z half plane. r runs from the axis (0) to ``r_max``.

    ``size = "auto"`` lets the solver choose the smallest domain in which no wave reflected from
    a boundary reaches any gauge before ``time.t_end`` (and uses the horizontal plane through the
    body as a mirror plane when the scene has one charge or bubble and no gravity); the explicit
    extents are then ignored.
    """

    size: Literal["auto", "explicit"] = "explicit"
    r_max: float = Field(6.0, gt=0.0, le=1.0e3, description="outer radius, m")
    z_min: float = Field(-5.0, ge=-1.0e3, le=1.0e3, description="bottom, m")
    z_max: float = Field(5.0, ge=-1.0e3, le=1.0e3, description="top, m")
    walls: list[Literal["outer", "bottom", "top"]] = Field(
        default_factory=lambda: ["outer", "bottom", "top"]
    )
    sponge: float | None = Field(
        None, ge=0.0, le=1.0e3, description="sponge width next to each wall, m (default 10 dx)"
    )
    sponge_velocity: bool = Field(
        True,
        description="true: the sponge relaxes velocity, density and energy (an acoustic absorber that "
        "also holds the water at rest); false: density and energy only (a pressure-release absorber "
        "that lets a bubble's net outflow into the layer, docs/method.md §7)",
    )
    sponge_far_field: bool = Field(
        False,
        description="pressure-release sponges only (sponge_velocity = false): relax towards the monopole far "
        "field p_inf(z) + A/|x - x_c| of the bubbles instead of p_inf(z), A = rho0 V''(t - r/c)/(4 pi) from "
        "the total gas volume history, low-passed, so that the water beyond the walls is present as inertia "
        "for the bubble's slow motion (solver/step.py, far_field_amplitude)",
    )
    mirror_z: float | None = Field(
        None, ge=-1.0e3, le=1.0e3,
        description="explicit domains: z of a symmetry plane that replaces the bottom boundary (must equal z_min; "
        "with shape = 'sphere', the plane through the bubble's centre)",
    )
    shape: Literal["box", "sphere"] = Field(
        "box",
        description="box: the r_max x [z_min, z_max] box with its walls and sponges; sphere (bubbles only): the "
        "water within ``radius`` of the bubbles' volume centroid, bounded by a layer whose state is the far field "
        "of the bubbles' own volume history (monopoles at the retarded time, solver/farfield.py); walls, sponge "
        "and the box extents are then not used",
    )
    radius: float | None = Field(
        None, gt=0.0, le=1.0e3, description="shape = 'sphere': radius of the far-field boundary around the bubbles' centroid, m"
    )

    @model_validator(mode="after")
    def _extent(self) -> Domain:
        if self.size == "explicit" and self.z_max <= self.z_min:
            raise ValueError(f"domain.z_max ({self.z_max}) must be greater than domain.z_min ({self.z_min})")
        if self.shape == "box" and self.mirror_z is not None and (self.mirror_z != self.z_min or "bottom" in self.walls):
            raise ValueError("domain.mirror_z must equal domain.z_min, and 'bottom' must not be in domain.walls")
        if len(set(self.walls)) != len(self.walls):
            raise ValueError("each wall may appear once in domain.walls")
        if self.sponge_far_field and self.sponge_velocity:
            raise ValueError("domain.sponge_far_field needs a pressure-release sponge (domain.sponge_velocity = false)")
        if (self.shape == "sphere") != (self.radius is not None):
            raise ValueError("domain.radius is given exactly when domain.shape = 'sphere'")
        if self.shape == "sphere" and self.size == "auto":
            raise ValueError("domain.shape = 'sphere' takes its extent from domain.radius, not domain.size = 'auto'")
        # a box field set to other than its default on a sphere (a dumped case carries the defaults)
        box_only = sorted(f for f in BOX_FIELDS
                          if getattr(self, f) != type(self).model_fields[f].get_default(call_default_factory=True))
        if self.shape == "sphere" and box_only:
            raise ValueError(f"domain.{', domain.'.join(box_only)}: box fields, not used by domain.shape = 'sphere' "
                             "(set domain.shape = 'box' for a box)")
        return self


BOX_FIELDS = {"r_max", "z_min", "z_max", "walls", "sponge", "sponge_velocity", "sponge_far_field"}


SPH_MAX_PER_RADIUS = 200.0  # a 2-D lattice beyond this is out of reach of any machine this runs on


class Resolution(_Strict):
    """Initial particle spacing: ``dx`` in metres, or ``particles_per_radius`` across the
    smallest charge or bubble radius. ``h_factor`` = h/dx (docs/method.md §2, default 1.3)."""

    dx: float | None = Field(None, gt=0.0, le=10.0, description="particle spacing, m")
    particles_per_radius: float | None = Field(
        None, ge=1.0, le=5000.0, description="particles (SPH, at most 200) or cells (1-D tier) per smallest charge or bubble radius")
    h_factor: float = Field(1.3, ge=1.0, le=2.5)

    @model_validator(mode="after")
    def _one(self) -> Resolution:
        if self.dx is not None and self.particles_per_radius is not None:
            raise ValueError("give exactly one of resolution.dx or resolution.particles_per_radius")
        return self


DEFAULT_PARTICLES_PER_RADIUS = 10.0  # the spacing of a case that gives none (and no accuracy target)
# Defaults by stage (shock: a charge; bubble: gas bubbles), what the error model's ladders were
# measured with (solver/accuracy.py), docs/method.md §4 and §2: the shock stage's Riemann dissipation
# with its shock sensor and without shifting, the bubble stage's compression-switched viscosity and
# h = 2 dx. A case's own values win, key by key; the field defaults are the method's.
STAGE_DEFAULTS = {
    "shock": {"numerics": {"viscosity": "riemann", "limiter": "van-albada", "shock_mach": 1.0e-3,
                           "viscous_heating": True, "shifting": False}},
    "bubble": {"numerics": {"alpha_switch": True}, "resolution": {"h_factor": 2.0}},
}
# The quantities of the error model (solver/accuracy.py), by stage.
SHOCK_TARGETS = ("peak_pressure", "arrival_time", "decay_time", "impulse")
BUBBLE_TARGETS = ("max_radius_time", "max_radius", "collapse_time", "min_radius")
TARGET_RANGE = (0.001, 1.0)  # 0.1 % to 100 %: no band of the error model is narrower than 0.1 %


def _target(what: str):
    # the range checked by Accuracy._range, whose message says the unit too
    return Field(None, json_schema_extra={"minimum": TARGET_RANGE[0], "maximum": TARGET_RANGE[1]},
                 description=f"largest error of the {what} the case accepts, a fraction ({TARGET_RANGE[0]:g} to "
                             f"{TARGET_RANGE[1]:g}; 0.05 = 5 %)")


class Accuracy(_Strict):
    """What a case needs instead of how to compute it: the largest error of each named quantity,
    as a fraction of it. The project then picks the cheapest model and resolution whose measured
    error band (solver/accuracy.py) lies within every target (service/select.py); the quantities
    are the error model's: shock ones need a charge, bubble ones a bubble."""

    peak_pressure: float | None = _target("shock's peak pressure at the gauges")
    arrival_time: float | None = _target("shock's arrival time")
    decay_time: float | None = _target("shock's decay time theta")
    impulse: float | None = _target("shock's impulse over 5 theta")
    max_radius_time: float | None = _target("time of the bubble's first maximum")
    max_radius: float | None = _target("bubble's first maximum radius")
    collapse_time: float | None = _target("bubble's first collapse time (its period)")
    min_radius: float | None = _target("bubble's radius at its first collapse")

    @field_validator("*")
    @classmethod
    def _range(cls, value: float | None) -> float | None:
        if value is not None and not TARGET_RANGE[0] <= value <= TARGET_RANGE[1]:
            raise ValueError(f"must lie in {TARGET_RANGE[0]:g} to {TARGET_RANGE[1]:g}, a fraction of the quantity "
                             f"(0.05 = 5 %), not {value:g}")
        return value

    def targets(self) -> dict[str, float]:
        """The quantities given, with their fractions."""
        return {k: v for k, v in self.model_dump().items() if v is not None}

    @model_validator(mode="after")
    def _some(self) -> Accuracy:
        if not self.targets():
            raise ValueError(f"give at least one target: {', '.join(SHOCK_TARGETS + BUBBLE_TARGETS)}")
        return self


class Time(_Strict):
    t_end: float = Field(gt=0.0, le=10.0, description="end time, s")
    # The largest CFL number with which the library shock ran (RK4 and the predictor-corrector):
    # both blew up at 1.5 (benchmarks/stability_map.txt).
    cfl: float = Field(0.25, gt=0.0, le=1.0, description="CFL number of the time-step rule (docs/method.md §10); above 1 "
                       "the library shock blows up within its first steps (benchmarks/stability_map.txt)")
    integrator: Literal["auto", "rk4", "pc"] = Field(
        "auto", description="time integrator (docs/method.md §10): rk4, the classical four-stage Runge-Kutta; pc, the "
        "two-stage predictor-corrector, half the right-hand sides; auto, pc for a charge and rk4 for gas bubbles or "
        "a remap (Case.integrator)")
    max_steps: int = Field(10_000_000, ge=1, le=10**9)


class Environment(_Strict):
    depth: float = Field(0.0, ge=0.0, le=1.2e4, description="depth of the scene origin z=0 below the free surface, m")
    gravity: bool = False
    p_atm: float = Field(101_325.0, ge=0.0, le=1.0e7, description="atmospheric pressure, Pa")
    g: float = Field(9.81, ge=0.0, le=100.0, description="gravitational acceleration, m/s^2")


# Pa, the vapour pressure of water at 20 C: the default cavitation pressure.
VAPOUR_PRESSURE = 2339.0


class Water(_Strict):
    """Water equation of state (docs/method.md §8). ``auto``: Mie-Grueneisen when the scene has a
    charge (shock stage), Tait when it has gas bubbles (bubble stage)."""

    eos: Literal["auto", "mie-gruneisen", "tait"] = "auto"
    rho0: float = Field(1000.0, ge=500.0, le=2000.0, description="reference density, kg/m^3")
    c0: float = Field(1480.0, ge=100.0, le=5000.0, description="real sound speed, m/s")
    tait_c0: float | None = Field(
        None, ge=1.0, le=5000.0, description="artificial sound speed of Tait water, m/s (default: rule in solver.eos)"
    )
    cavitation_pressure: float | None = Field(
        VAPOUR_PRESSURE, ge=-1.0e9, le=1.0e7,
        description="pressure at which water cavitates, Pa: the water's local mean pressure is held at or above it "
                    f"(one-fluid cavitation model; default {VAPOUR_PRESSURE:g} Pa, the vapour pressure at 20 C); "
                    "null keeps the equation of state's tension, which real water does not carry (docs/method.md §8)")


class Charge(_Strict):
    """A spherical charge on the axis (shock stage, JWL detonation products)."""

    explosive: Literal["TNT"] = "TNT"
    # 1 mg: below it the charge radius underflows (at 5e-324 kg to exactly 0)
    mass: float = Field(ge=1.0e-6, le=1.0e5, description="charge mass, kg (1 mg to 100 t)")
    z: float = Field(0.0, ge=-1.0e3, le=1.0e3, description="centre on the axis, m")


class Bubble(_Strict):
    """A gas bubble on the axis (bubble stage, polytropic gas P-8)."""

    name: str | None = Field(None, min_length=1, max_length=64)
    # 1 um: a cavitation nucleus; below it the spacing of a resolved bubble underflows
    radius: float = Field(ge=1.0e-6, le=100.0, description="initial radius, m (1 um to 100 m)")
    pressure: float = Field(gt=0.0, le=1.0e10, description="initial gas pressure, Pa")
    density: float = Field(1.0, gt=0.0, le=2000.0, description="initial gas density, kg/m^3")
    gamma: float = Field(1.25, gt=1.0, le=3.0, description="polytropic exponent")
    z: float = Field(0.0, ge=-1.0e3, le=1.0e3, description="centre on the axis, m")


class Gauge(_Strict):
    name: str = Field(min_length=1, max_length=64)
    r: float = Field(ge=0.0, le=1.0e3, description="radial position, m")
    z: float = Field(0.0, ge=-1.0e3, le=1.0e3, description="axial position, m")


class Remap(_Strict):
    """Start the SPH run from the 1-D spherical tier's solution when its shock front reaches
    ``radius`` from the charge (solver/remap.py): the near-charge stage is computed in 1-D at
    ``cells_per_radius``. One charge in free, weightless Mie-Grueneisen water, and every boundary
    of the domain beyond the radius (validated)."""

    radius: float = Field(gt=0.0, le=1.0e3, description="shock radius at which the SPH takes over, m")
    cells_per_radius: float = Field(200.0, ge=10.0, le=5000.0, description="resolution of the 1-D run, cells per charge radius")


class Initial(_Strict):
    remap: Remap | None = None


class Output(_Strict):
    gauge_dt: float = Field(1.0e-6, gt=0.0, le=1.0, description="gauge and bubble sampling interval, s")
    diagnostics_dt: float | None = Field(None, gt=0.0, le=1.0, description="diagnostics interval, s (default 10 gauge_dt)")
    snapshot_times: list[Annotated[float, Field(ge=0.0)]] = Field(default_factory=list)
    checkpoint_every: float = Field(60.0, gt=0.0, le=86_400.0, description="wall seconds between checkpoints")


# Largest relative density change the split gives a daughter against its mother (the limiter of
# the P-10 pressure reconstruction, solver/vas.py); the merge threshold is checked against it.
VAS_DAUGHTER_DENSITY_LIMIT = 0.2


class VAS(_Strict):
    """Volume adaptive scheme (docs/method.md §9, P-10) on every gas phase (bubbles, JWL products).

    A gas particle splits into four when its area V >= alpha_split V0 and merges with its nearest
    same-bubble neighbour when V < alpha_merge V0 (V0 = dx^2). Rule against split/merge cycling
    (the open point of docs/method.md §9): the thresholds bracket the daughters. A daughter's area is
    V_m/4 rho_m/rho_d >= alpha_split V0 / (4 (1 + VAS_DAUGHTER_DENSITY_LIMIT)) = 0.333 V0 with
    the defaults, so alpha_merge must lie below that bound (validated); and a merge is only made
    with a partner for which the merged area stays below alpha_split V0, so a merged particle
    never splits at once. The paper's alpha_merge = 2/3 would put every fresh daughter (about
    0.4 V0) below the merge threshold; the default 0.3 keeps a 10 % margin under the 0.333 bound,
    and the promised band of gas particle areas is [alpha_merge, alpha_split) V0 (checked at birth
    in tests/solver/test_vas.py; over a bubble cycle in tests/solver/test_bubble.py)."""

    enabled: bool = True
    alpha_split: float = Field(1.6, gt=1.0, le=10.0)
    alpha_merge: float = Field(0.3, gt=0.0, lt=1.0)

    @model_validator(mode="after")
    def _bracket(self) -> VAS:
        bound = self.alpha_split / (4.0 * (1.0 + VAS_DAUGHTER_DENSITY_LIMIT))
        if self.alpha_merge >= bound:
            raise ValueError(
                f"numerics.vas.alpha_merge ({self.alpha_merge}) must be below alpha_split / "
                f"{4.0 * (1.0 + VAS_DAUGHTER_DENSITY_LIMIT):g} = {bound:.4g}, the smallest area of a "
                "split daughter in V0, or fresh daughters would merge again at once"
            )
        return self


ALPHA = 0.02  # the delta-SPH viscosity's alpha (docs/method.md §4)


class Numerics(_Strict):
    """Switches and constants of the delta+-SPH scheme (docs/method.md §3-5). The field defaults are the
    method's; a case takes its stage's (``STAGE_DEFAULTS``) for the keys it does not give."""

    delta: float = Field(0.1, ge=0.0, le=1.0, description="density diffusion coefficient")
    viscosity: Literal["delta", "monaghan", "riemann"] = Field(
        "delta",
        description="pair dissipation: delta-SPH density diffusion (delta) with the delta-SPH or Monaghan "
        "viscosity (alpha, beta), or the dissipative part of the pair's linearised Riemann state in both the "
        "momentum and the continuity equation (riemann; delta and alpha are then unused), solver/rates.py",
    )
    alpha: float = Field(ALPHA, ge=0.0, le=5.0, description="artificial viscosity alpha")
    alpha_switch: bool = Field(
        False,
        description="delta and monaghan only: each pair's alpha is alpha_min + (alpha - alpha_min) xi, xi = D^2 / "
        "(D^2 + |S|^2) of the velocity divergence D and traceless strain rate S (1 in pure compression, 0 in a flow "
        "without compression such as the water around a pulsating bubble; solver/gradients.py)",
    )
    alpha_min: float = Field(
        ALPHA / 4.0, ge=0.0, le=5.0, description="the alpha where the switch is 0 (alpha_switch only); default alpha / 4"
    )
    beta: float = Field(0.0, ge=0.0, le=10.0, description="Monaghan beta (monaghan form only)")
    limiter: Literal["van-albada", "minmod", "none", "first-order"] = Field(
        "van-albada",
        description="riemann only: limiter of the reconstruction of density and normal velocity to the pair "
        "midpoint (none: the unlimited delta+ gradient correction; first-order: no reconstruction)",
    )
    shock_mach: float = Field(
        1.0e-3, gt=0.0, le=1.0,
        description="riemann only: shock sensor; a pair that compresses faster than shock_mach times the sound "
        "speed, (u_i - u_j).e > shock_mach c, takes the first-order density jump (solver/rates.py)",
    )
    viscous_heating: bool = False
    background_pressure: float | None = Field(
        None, ge=0.0, le=1.0e10,
        description="p_b of the water's pressure gradient (solver/rates.py), Pa; default the ambient "
        "pressure at z = 0",
    )
    shifting: bool = True
    vas: VAS = Field(default_factory=VAS)

    @model_validator(mode="before")
    @classmethod
    def _alpha_min(cls, data):
        """alpha_min defaults to alpha / 4: the floor measured stable with alpha = 0.02 (0 blew up in a
        bubble's rebound, docs/method.md §4), kept in proportion when a case sets its own alpha."""
        alpha = data.get("alpha") if isinstance(data, dict) else None
        if isinstance(alpha, (int, float)) and not isinstance(alpha, bool) and "alpha_min" not in data:
            data = data | {"alpha_min": alpha / 4.0}
        return data

    @field_validator("alpha_min")
    @classmethod
    def _below_alpha(cls, value: float, info) -> float:
        alpha = info.data.get("alpha")
        if alpha is not None and value > alpha:
            raise ValueError(f"must not exceed numerics.alpha ({alpha}): it is the floor of the switched alpha")
        return value


class Case(_Strict):
    name: str = Field(min_length=1, max_length=128, pattern=r"^[A-Za-z0-9._-]+$")
    description: str = ""
    model: Literal["sph", "ode", "empirical", "1d", "auto"] = Field(
        "sph",
        description="sph: the axisymmetric particle model; empirical: shock fits; ode: spherical-bubble equations; "
        "1d: one charge in free water by a 1-D spherical Lagrangian Godunov scheme (solver/tiers/spherical.py; "
        "resolution in cells per charge radius; scenes it cannot stand for are refused, cases/free_field.py); "
        "auto (the default with an accuracy target): picked with the resolution by the target",
    )
    accuracy: Accuracy | None = Field(
        None, description="what the case needs instead of a model and resolution: the largest error of each quantity "
        "(a fraction); the cheapest model and resolution that meet it are picked, and the results' attributes say "
        "which and why (service/select.py). A case with a target gives no model, resolution.dx, "
        "resolution.particles_per_radius or initial.remap of its own",
    )
    domain: Domain = Field(default_factory=Domain)
    resolution: Resolution = Field(default_factory=lambda: Resolution(particles_per_radius=DEFAULT_PARTICLES_PER_RADIUS))
    time: Time
    environment: Environment = Field(default_factory=Environment)
    water: Water = Field(default_factory=Water)
    numerics: Numerics = Field(default_factory=Numerics)
    initial: Initial = Field(default_factory=Initial)
    charges: list[Charge] = Field(default_factory=list, max_length=8)
    bubbles: list[Bubble] = Field(default_factory=list, max_length=8)
    gauges: list[Gauge] = Field(default_factory=list, max_length=256)
    output: Output = Field(default_factory=Output)

    @model_validator(mode="before")
    @classmethod
    def _defaults(cls, data):
        """Defaults that depend on the scene. With an accuracy target the model and spacing are the
        target's to pick: model defaults to 'auto' and the resolution to no spacing. The numerics
        (and h/dx) a case does not give take its stage's (STAGE_DEFAULTS), key by key."""
        if not isinstance(data, dict):
            return data
        if data.get("accuracy") is not None:
            data = {"model": "auto", "resolution": {}} | data
        charges, bubbles = bool(data.get("charges")), bool(data.get("bubbles"))
        if charges == bubbles:  # no stage, or two: refused by _scene
            return data
        data = dict(data)
        data.setdefault("resolution", {"particles_per_radius": DEFAULT_PARTICLES_PER_RADIUS})  # the field's default
        for section, defaults in STAGE_DEFAULTS["shock" if charges else "bubble"].items():
            given = data.get(section, {})
            if isinstance(given, BaseModel):
                given = given.model_dump(exclude_unset=True)
            if isinstance(given, dict):  # anything else is the field validation's to refuse
                data[section] = defaults | given
        return data

    @model_validator(mode="after")
    def _scene(self) -> Case:
        if not self.charges and not self.bubbles:
            raise ValueError("give at least one entry in charges or bubbles")
        if self.charges and self.bubbles:
            raise ValueError("charges (shock stage) and bubbles (bubble stage) cannot be mixed in one case")
        p_cav = self.water.cavitation_pressure
        if p_cav is not None and p_cav >= self.environment.p_atm:
            raise ValueError(f"water.cavitation_pressure: {p_cav:g} Pa must lie below environment.p_atm "
                             f"({self.environment.p_atm:g} Pa), or the water at rest would cavitate; set it lower, "
                             f"or null to keep the water's tension (the default is {VAPOUR_PRESSURE:g} Pa)")
        self._target()
        names = [g.name for g in self.gauges]
        if len(set(names)) != len(names):
            raise ValueError("gauge names must be unique")
        ppr = self.resolution.particles_per_radius
        if self.model == "sph" and ppr is not None and ppr > SPH_MAX_PER_RADIUS:
            raise ValueError(f"resolution.particles_per_radius: at most {SPH_MAX_PER_RADIUS:g} for the SPH model "
                             f"(got {ppr:g}); the 1-D tier (model = '1d') takes up to 5000 cells per radius")
        if self.model == "empirical" and not self.charges:
            raise ValueError("model: 'empirical' needs a charge (the fits are for TNT); use 'ode' for gas bubbles")
        if self.model == "ode" and not self.bubbles:
            raise ValueError("model: 'ode' needs gas bubbles; use 'empirical' for a charge")
        if self.model == "1d" and (errors := free_field_errors(self)):
            raise ValueError("\n".join(errors))
        if self.initial.remap is not None and (errors := remap_errors(self)):
            raise ValueError("\n".join(errors))
        if self.domain.shape == "sphere":
            self._sphere()
        elif self.domain.size == "explicit":
            for i, g in enumerate(self.gauges):
                if g.r > self.domain.r_max or not (self.domain.z_min <= g.z <= self.domain.z_max):
                    raise ValueError(
                        f"gauges.{i}: ({g.r}, {g.z}) lies outside the domain "
                        f"r in [0, {self.domain.r_max}], z in [{self.domain.z_min}, {self.domain.z_max}]"
                    )
        return self

    def _target(self) -> None:
        """An accuracy target and an explicit model, spacing or remap are exclusive (either could
        be meant); without a target, exactly one spacing."""
        r = self.resolution
        if self.accuracy is None:
            if self.model == "auto":
                raise ValueError("model: 'auto' is picked by an accuracy target; give accuracy, or another model")
            if r.dx is None and r.particles_per_radius is None:
                raise ValueError("resolution: give exactly one of resolution.dx or resolution.particles_per_radius "
                                 "(or an accuracy target, which picks it)")
            return
        own = [f"model = '{self.model}'"] if self.model != "auto" else []
        own += [f"resolution.{k}" for k in ("dx", "particles_per_radius") if getattr(r, k) is not None]
        own += ["initial.remap"] if self.initial.remap is not None else []
        if own:
            raise ValueError(f"accuracy: a target picks the model and resolution; this case also sets {', '.join(own)} "
                             "(leave out one or the other)")
        wrong = [(q, "bubble", "bubbles") for q in self.accuracy.targets() if q in BUBBLE_TARGETS and not self.bubbles]
        wrong += [(q, "shock", "charges") for q in self.accuracy.targets() if q in SHOCK_TARGETS and not self.charges]
        if wrong:
            raise ValueError("\n".join(f"accuracy.{q}: a {stage} quantity; this case has no {what}"
                                        for q, stage, what in wrong))

    def integrator(self) -> str:
        """The time integrator the case runs with: ``time.integrator``, or for ``auto`` the
        predictor-corrector for a charge, whose shock ladder it gives with the errors of RK4 within
        the gauges' spread at half the right-hand sides, and RK4 for gas bubbles, where the
        predictor-corrector has the smaller stability margin (it blew up in a cycle's rebound that
        RK4 ran through), and for a remap, measured with RK4 only (benchmarks/integrator.txt,
        docs/method.md §10)."""
        if self.time.integrator != "auto":
            return self.time.integrator
        return "pc" if self.charges and self.initial.remap is None else "rk4"

    def sphere_centre(self) -> float:
        """z of the centre of a spherical domain: the volume centroid sum R^3 z / sum R^3 of the
        initial bubbles (the point the far field's monopoles are summed around)."""
        return sum(b.radius**3 * b.z for b in self.bubbles) / sum(b.radius**3 for b in self.bubbles)

    def _sphere(self) -> None:
        d = self.domain
        if self.charges:
            raise ValueError("domain.shape = 'sphere' is for bubbles: the far field of a volume history does not "
                             "describe a shock front")
        z_c = self.sphere_centre()
        for i, b in enumerate(self.bubbles):
            if abs(b.z - z_c) + b.radius >= 0.5 * d.radius:
                raise ValueError(f"bubbles.{i}: reaches within half of domain.radius ({d.radius} m) of the sphere's "
                                 f"centre z = {z_c:.6g} m; the far-field boundary must lie well outside the bubbles")
            if d.mirror_z is not None and b.z != d.mirror_z:
                raise ValueError(f"bubbles.{i}: with domain.mirror_z every bubble must be centred on the plane "
                                 f"(z = {d.mirror_z})")
        if d.mirror_z is not None and self.environment.gravity:
            raise ValueError("domain.mirror_z: a scene with gravity is not symmetric about a horizontal plane")
        for i, g in enumerate(self.gauges):
            if (g.r**2 + (g.z - z_c) ** 2) ** 0.5 >= d.radius:
                raise ValueError(f"gauges.{i}: ({g.r}, {g.z}) lies outside the sphere of domain.radius = {d.radius} m "
                                 f"around z = {z_c:.6g} m")
