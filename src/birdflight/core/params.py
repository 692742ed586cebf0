"""Frozen, validated description of a bird and a flight scenario.

Everything here is SI and radians.  The scenario file layer (``birdflight.scenario``) converts
``*_deg`` keys to radians before these models validate them.  Each field carries its unit in
``json_schema_extra`` so that error messages (and the studio's controls) can show it.

Values the paper (Table 1) does not give are chosen in ``docs/model.md``; the defaults below
follow that document.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

DEG = math.pi / 180.0


def _f(default: float, unit: str, doc: str, **kw: float) -> float:
    """A float field with a unit and a description (kept in the JSON schema)."""
    return Field(default, description=doc, json_schema_extra={"unit": unit}, **kw)  # type: ignore[call-overload]


def _a(default_deg: float, doc: str, **kw: float) -> float:
    """An angle field stored in radians; the scenario file gives it in degrees (``*_deg``)."""
    kw = {k: v * DEG for k, v in kw.items()}
    return Field(default_deg * DEG, description=doc, json_schema_extra={"unit": "rad"}, **kw)  # type: ignore[call-overload]


class Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)


class Atmosphere(Frozen):
    """Polytropic atmosphere (Table 1)."""

    sea_level_temperature: float = _f(300.0, "K", "Sea-level temperature", gt=0)
    sea_level_density: float = _f(1.23, "kg/m^3", "Sea-level air density", gt=0)
    polytropic_exponent: float = _f(1.235, "1", "Polytropic exponent n of p ~ rho^n", gt=1, le=2)
    gas_constant: float = _f(287.05, "J/(kg K)", "Specific gas constant of dry air", gt=0)
    gravity: float = _f(9.81, "m/s^2", "Gravitational acceleration", ge=0)


class Ellipsoid(Frozen):
    """Semi-axes of an ellipsoid: along the body axis, vertical, lateral."""

    length: float = _f(0.06, "m", "Semi-axis along the body axis", gt=0)
    height: float = _f(0.045, "m", "Vertical semi-axis", gt=0)
    width: float = _f(0.045, "m", "Lateral semi-axis", gt=0)


class Body(Frozen):
    """Body from the octants of four ellipsoids that meet at the body centre (Sect. 8).

    The front/rear semi-axes and the top/bottom semi-axes pair up into four ellipsoids; the
    lateral semi-axis is shared so the body is left/right symmetric.
    """

    front: float = _f(0.16, "m", "Semi-axis from the body centre to the breast tip", gt=0)
    rear: float = _f(0.24, "m", "Semi-axis from the body centre to the tail root", gt=0)
    top: float = _f(0.075, "m", "Semi-axis from the body centre to the back", gt=0)
    bottom: float = _f(0.095, "m", "Semi-axis from the body centre to the belly", gt=0)
    half_width: float = _f(0.09, "m", "Lateral semi-axis", gt=0)


class Tail(Frozen):
    """Horizontal tail: an optional addition to the paper's model (its Sect. 6 names the missing
    tail as the reason for the cg shift K of Eq. 14).

    The spread tail is a flat delta of root chord ``length`` whose widest span ``span`` lies at its
    trailing edge.  Slender-lifting-surface theory (Thomas 1993, Phil. Trans. R. Soc. B 340:
    361-380; Jones 1946, NACA Rep. 835) gives its lift from the widest span alone,
    L = (pi/4) rho U^2 b^2 alpha, i.e. a lift slope pi AR / 2 on the planform area, the induced
    drag L alpha / 2, and a centre of lift at the centroid of the area ahead of the widest span,
    2/3 of the root chord behind the apex for a delta.  Evans (2003, Proc. R. Soc. B 270:
    1379-1385) measured birds' tails behaving so for spreads up to about 60 deg and angles of
    attack below about 20 deg; above ``max_angle`` the lift is held at its value there.

    Golden-eagle defaults: tail length 0.32 m, the middle of the species' 0.265-0.38 m
    (Ferguson-Lees & Christie 2001, Raptors of the World; Watson 1997, The Golden Eagle); spread
    60 deg, the widest spread for which Evans (2003) found the theory valid, so
    span = 2 length tan 30 deg = 0.37 m and area = span length / 2 = 0.059 m^2.
    """

    enabled: bool = Field(False, description="Add the tail's lift, drag and pitching moment")
    length: float = _f(0.32, "m", "Root chord of the tail (apex to trailing edge)", gt=0, le=2)
    span: float = _f(0.37, "m", "Widest continuous span of the spread tail", gt=0, le=3)
    root_gap: float = _f(
        0.0, "m", "Tail apex behind the rear tip of the body (body.rear)", ge=0, le=1
    )
    incidence: float = _a(
        0.0, "Tail chord angle to the body axis, trailing edge up negative", ge=-45, le=45
    )
    profile_drag: float = _f(
        0.02,
        "1",
        "Profile drag coefficient on the planform area (feathered flat plate)",
        ge=0,
        le=2,
    )
    max_angle: float = _a(
        20.0, "Angle of attack beyond which the tail's lift stops growing (Evans 2003)", gt=0, le=60
    )
    downwash_gradient: float = _f(
        0.0,
        "1",
        "d(epsilon)/d(alpha) of the wing's downwash at the tail; 0 neglects it",
        ge=0,
        lt=1,
    )

    @property
    def area(self) -> float:
        """Planform area of the delta (m^2)."""
        return 0.5 * self.span * self.length


class Bird(Frozen):
    """Mass and shape of the bird (Table 1 and Sect. 8)."""

    mass: float = _f(8.5, "kg", "Total mass", gt=0)
    wing_mass_fraction: float = _f(0.20, "1", "Mass fraction of ONE wing", ge=0, lt=0.5)
    head_mass_fraction: float = _f(0.05, "1", "Mass fraction of the head", ge=0, lt=1)
    body: Body = Body()
    head: Ellipsoid = Ellipsoid()
    neck: float = _f(0.02, "m", "Gap between the breast tip and the back of the head", ge=0)
    head_rise: float = _f(0.03, "m", "Height of the head centre above the body axis")
    shoulder_x: float = _f(0.06, "m", "Shoulder (wing root) ahead of the body centre")
    shoulder_y: float = _f(0.04, "m", "Shoulder above the body centre")
    shoulder_z: float = _f(
        0.068, "m", "Shoulder out from the body mid-plane (on the body surface)", ge=0
    )
    tail: Tail = Tail()

    @property
    def wing_mass(self) -> float:
        """Mass of one wing (kg)."""
        return self.wing_mass_fraction * self.mass

    @property
    def head_mass(self) -> float:
        """Mass of the head (kg)."""
        return self.head_mass_fraction * self.mass

    @property
    def body_mass(self) -> float:
        """Mass of the body: what the wings and the head leave (kg)."""
        return self.mass - 2 * self.wing_mass - self.head_mass

    @property
    def head_centre(self) -> tuple[float, float]:
        """Centre (x, y) of the head ellipsoid in the body frame (m): ahead of the breast by the
        neck gap and the head's own semi-axis, raised by head_rise."""
        return self.body.front + self.neck + self.head.length, self.head_rise

    @model_validator(mode="after")
    def _fractions(self) -> Bird:
        if 2 * self.wing_mass_fraction + self.head_mass_fraction >= 1.0:
            raise ValueError(
                "2*wing_mass_fraction + head_mass_fraction must be below 1 (the rest is the body)"
            )
        return self


class Wing(Frozen):
    """Planform of one wing: secondaries (elbow to wrist) and primaries (wrist to tip)."""

    mean_chord: float = _f(0.4, "m", "Area-weighted mean chord of the whole wing", gt=0)
    taper_secondaries: float = _f(0.9, "1", "Wrist chord / root chord", gt=0, le=1)
    taper_primaries: float = _f(0.3, "1", "Tip chord / wrist chord", gt=0, le=1)
    semispan_secondaries: float = _f(0.4, "m", "Span of the secondaries", gt=0)
    semispan_primaries: float = _f(0.7, "m", "Span of the primaries", gt=0)
    sections_secondaries: int = Field(
        5,
        ge=2,
        le=64,
        description="Aerofoil sections on the secondaries",
        json_schema_extra={"unit": "1"},
    )
    sections_primaries: int = Field(
        10,
        ge=2,
        le=64,
        description="Aerofoil sections on the primaries (first one shared with the secondaries)",
        json_schema_extra={"unit": "1"},
    )
    camber: float = _f(0.04, "1", "Maximum camber of the drawn aerofoil / chord", ge=0, le=0.15)
    thickness: float = _f(
        0.08, "1", "Maximum thickness of the drawn aerofoil / chord", gt=0, le=0.3
    )

    @property
    def root_chord(self) -> float:
        """Chord at the root of the secondaries that gives ``mean_chord`` over the whole span."""
        ls, lp = self.taper_secondaries, self.taper_primaries
        ws, wp = self.semispan_secondaries, self.semispan_primaries
        return self.mean_chord * (ws + wp) / (ws * (1 + ls) / 2 + wp * ls * (1 + lp) / 2)

    @property
    def area(self) -> float:
        """Area of both wings."""
        return 2 * self.mean_chord * (self.semispan_secondaries + self.semispan_primaries)


class Aero(Frozen):
    """Quasi-steady blade-element coefficients and the documented drag additions."""

    lift_slope: float | None = Field(
        None,
        gt=0,
        le=2 * math.pi,
        description="Three-dimensional lift-curve slope sigma; None = lifting-line value 2 pi AR/(AR+2)",
        json_schema_extra={"unit": "1/rad"},
    )
    zero_lift_angle: float = _a(
        -4.0, "Zero-lift angle alpha0 of the cambered section", ge=-20, le=5
    )
    profile_drag: float = _f(0.02, "1", "Profile drag coefficient Cd0 in cruise", ge=0, le=2)
    stall: bool = Field(
        True, description="Cap the section lift coefficient at +-max_lift_coefficient"
    )
    max_lift_coefficient: float = _f(
        1.8, "1", "Largest section lift coefficient when stall is on", gt=0, le=3
    )
    induced_drag: bool = Field(True, description="Add the induced drag CL^2/(pi e AR) per section")
    span_efficiency: float = _f(0.8, "1", "Oswald span efficiency e", gt=0, le=1)
    body_drag: bool = Field(True, description="Add the parasite drag of the body")
    body_drag_coefficient: float = _f(
        0.2, "1", "Body drag coefficient on its frontal area", ge=0, le=2
    )

    @classmethod
    def paper(cls) -> Aero:
        """The paper's aerodynamic model: linear lift, profile drag only."""
        return cls(stall=False, induced_drag=False, body_drag=False)


class Beat(Frozen):
    """Wing-beat parameters of Sect. 4.1 (Table 1 eagle by default)."""

    frequency: float = _f(2.4, "Hz", "Overall beat frequency f", gt=0, le=50)
    downstroke_fraction: float = _f(
        0.6, "1", "Fraction of the period spent in the downstroke", gt=0.05, lt=0.95
    )
    twist_secondaries_down: float = _a(
        0.0, "Tip twist of the secondaries, downstroke", ge=-60, le=60
    )
    twist_secondaries_up: float = _a(-3.0, "Tip twist of the secondaries, upstroke", ge=-60, le=60)
    twist_primaries_down: float = _a(6.0, "Tip twist of the primaries, downstroke", ge=-60, le=60)
    twist_primaries_up: float = _a(-9.0, "Tip twist of the primaries, upstroke", ge=-60, le=60)
    dihedral_secondaries_init: float = _a(
        55.0, "Initial dihedral beta_si of the secondaries", ge=-90, le=90
    )
    dihedral_primaries_init: float = _a(
        0.0, "Initial dihedral beta_pi of the primaries", ge=-90, le=90
    )
    sweep_secondaries_init: float = _a(
        20.0, "Initial sweep zeta_si of the secondaries", ge=-80, le=80
    )
    sweep_primaries_init: float = _a(0.0, "Initial sweep zeta_pi of the primaries", ge=-80, le=80)
    flap_amplitude_secondaries: float = _a(45.0, "Flap amplitude A_beta_s", ge=0, le=90)
    flap_amplitude_primaries: float = _a(40.0, "Flap amplitude A_beta_p", ge=0, le=90)
    sweep_amplitude_secondaries: float = _a(20.0, "Sweep amplitude A_zeta_s", ge=0, le=80)
    sweep_amplitude_primaries: float = _a(30.0, "Sweep amplitude A_zeta_p", ge=0, le=80)
    flap_lag_phase: float = _a(
        0.0, "Flap/lead-lag phase difference phi of the secondaries", ge=-360, le=360
    )
    lag_phase_primaries: float = _a(
        10.0, "Lead-lag phase difference phi_sp of the primaries", ge=-360, le=360
    )
    twist_change_time: float = _f(0.05, "s", "Half the time taken to change the twist, eps_P", gt=0)

    @model_validator(mode="after")
    def _eps(self) -> Beat:
        period = 1.0 / self.frequency
        shortest = min(self.downstroke_fraction, 1 - self.downstroke_fraction) * period
        if 2 * self.twist_change_time > shortest:
            raise ValueError(
                f"twist_change_time = {self.twist_change_time} s must be at most half of the "
                f"shorter stroke ({shortest / 2:.4g} s at {self.frequency} Hz)"
            )
        return self


class Pose(Frozen):
    """Wing angles held when the wing does not beat (glide, dive, landing)."""

    dihedral_secondaries: float = _a(5.0, "Dihedral of the secondaries", ge=-90, le=90)
    dihedral_primaries: float = _a(5.0, "Dihedral of the primaries", ge=-90, le=90)
    sweep_secondaries: float = _a(10.0, "Sweep of the secondaries", ge=-80, le=80)
    sweep_primaries: float = _a(10.0, "Sweep of the primaries", ge=-80, le=80)
    twist_secondaries: float = _a(0.0, "Tip twist of the secondaries", ge=-60, le=60)
    twist_primaries: float = _a(0.0, "Tip twist of the primaries", ge=-60, le=60)


PhaseMode = Literal["flap", "glide", "dive", "land"]

#: Default held pose and profile drag of each non-flapping mode (docs/model.md, O6).
MODE_DEFAULTS: dict[str, tuple[Pose, float | None]] = {
    "flap": (Pose(), None),
    "glide": (Pose(), None),
    "dive": (
        Pose(
            dihedral_secondaries=5 * DEG,
            dihedral_primaries=-5 * DEG,
            sweep_secondaries=45 * DEG,
            sweep_primaries=55 * DEG,
            twist_secondaries=-2 * DEG,
            twist_primaries=-4 * DEG,
        ),
        None,
    ),
    "land": (
        Pose(
            dihedral_secondaries=40 * DEG,
            dihedral_primaries=15 * DEG,
            sweep_secondaries=0.0,
            sweep_primaries=-5 * DEG,
            twist_secondaries=4 * DEG,
            twist_primaries=6 * DEG,
        ),
        0.40,
    ),
}


class Phase(Frozen):
    """One flight phase, starting at ``start`` and reached smoothly over ``blend`` seconds."""

    start: float = _f(0.0, "s", "Time the phase begins", ge=0)
    mode: PhaseMode = "flap"
    blend: float = _f(0.6, "s", "Duration of the smooth transition into this phase", ge=0)
    pose: Pose | None = Field(None, description="Held wing pose; default depends on the mode")
    profile_drag: float | None = Field(
        None,
        ge=0,
        le=2,
        description="Cd0 in this phase; default: cruise value (land: 0.40)",
        json_schema_extra={"unit": "1"},
    )

    def resolved_pose(self) -> Pose:
        return self.pose if self.pose is not None else MODE_DEFAULTS[self.mode][0]

    def resolved_profile_drag(self, cruise: float) -> float:
        if self.profile_drag is not None:
            return self.profile_drag
        default = MODE_DEFAULTS[self.mode][1]
        return cruise if default is None else default


class Wind(Frozen):
    """Steady wind plus a sum-of-sines turbulence with a von Karman-like spectrum."""

    velocity: tuple[float, float] = Field(
        (0.0, 0.0), description="Steady wind (X, Y)", json_schema_extra={"unit": "m/s"}
    )
    turbulence_intensity: float = _f(0.0, "m/s", "RMS of each turbulent component", ge=0, le=20)
    turbulence_length: float = _f(30.0, "m", "Turbulence length scale", gt=0)
    turbulence_modes: int = Field(
        24,
        ge=1,
        le=256,
        description="Sinusoids in the turbulence sum",
        json_schema_extra={"unit": "1"},
    )
    seed: int = Field(0, ge=0, description="Random seed of the turbulence phases")


class Initial(Frozen):
    """State of the bird at t = 0."""

    position: tuple[float, float] = Field(
        (0.0, 0.0), description="(X, Y) of the centre of gravity", json_schema_extra={"unit": "m"}
    )
    speed: float = _f(10.0, "m/s", "Flight speed", ge=0, le=100)
    climb_angle: float = _a(0.0, "Climb angle nu", ge=-90, le=90)
    body_angle: float = _a(0.0, "Body angle vartheta", ge=-90, le=90)
    heading: Literal[1, -1] = Field(1, description="+1: flies toward +X; -1: toward -X")


Keyframe = Annotated[tuple[float, float], Field(description="(time s, body angle rad)")]


class Control(Frozen):
    """How the body angle is found: hand-crafted, moment model or sweep model."""

    model: Literal["handcrafted", "moment", "sweep"] = "handcrafted"
    body_angle: list[Keyframe] = Field(
        json_schema_extra={"unit": "rad"},
        default_factory=lambda: [(0.0, 0.0)],
        description="Hand-crafted body angle keyframes (t, angle), cubic Hermite in between",
    )
    moment_kp: float = _f(15.0, "1/s^2", "Moment model proportional gain kp/I", gt=0)
    moment_kd: float = _f(1.5, "1/s", "Moment model derivative gain kd/I", ge=0)
    sweep_kp: float = _f(1.5, "1/s^2", "Sweep model proportional gain", gt=0)
    sweep_kd: float = _f(0.15, "1/s", "Sweep model derivative gain", ge=0)
    cg_shift_e: float = _f(0.20, "m", "E of Eq. 14")
    cg_shift_f: float = _f(0.39, "m", "F of Eq. 14")
    cg_shift_g: float = _f(9.00, "m/s", "G of Eq. 14", gt=0)
    cg_shift_limit: float | None = Field(
        None,
        description="L of Eq. 14 (required by the sweep model)",
        json_schema_extra={"unit": "m"},
    )
    sweep_limits: tuple[float, float] | None = Field(
        None,
        description="Joint stops (low, high) of the controlled sweep of the secondaries; None: no stops",
        json_schema_extra={"unit": "rad"},
    )
    cycle_time: float = _f(
        0.5, "s", "Interval between re-choices of the desired value", gt=0, le=10
    )
    search: Literal["line", "closest"] = Field(
        "line",
        description="How each cycle's desired value is chosen: bisection so the cycle ends on the line to the target (line, the paper's), or the trial value whose path over the horizon passes closest to the target (closest)",
    )
    search_trials: int = Field(
        10,
        ge=2,
        le=64,
        description="Closest search: trial values spread evenly over the bracket, run as one batch",
        json_schema_extra={"unit": "1"},
    )
    horizon: float = _f(
        2.0,
        "s",
        "Closest search: longest look-ahead of a trial run (at least one cycle)",
        gt=0,
        le=10,
    )
    tolerance: float = _f(0.05, "m", "Bisection tolerance on the distance to the line", gt=0)
    max_iterations: int = Field(
        30, ge=1, le=200, description="Bisection iteration limit", json_schema_extra={"unit": "1"}
    )
    bracket: tuple[float, float] = Field(
        (-30 * DEG, 30 * DEG),
        description="Range of the desired value: the bisection bracket (line search), the span of the trial values (closest search)",
        json_schema_extra={"unit": "rad"},
    )
    fallback_trial: float = _a(
        10.0, "Trial values +-this for the linear-interpolation fallback", gt=0, le=60
    )
    target_radius: float = _f(2.0, "m", "A target counts as passed within this distance", ge=0)
    after_last_target: Literal["level", "hold", "stop"] = Field(
        "level",
        description="After the last target: steer level at the altitude reached (level), hold free_setpoint (hold), or end the flight (stop)",
    )
    path_limit: float | None = Field(
        None,
        gt=0,
        le=math.pi / 2,
        description="Moment model: keep the desired body angle within this angle of the climb angle at each cycle's start (None: only the bracket)",
        json_schema_extra={"unit": "rad"},
    )
    give_up_elevation: float = _a(
        60.0,
        "A target seen more than this far above (or below) the horizon is given up as too steep",
        gt=0,
        le=90,
    )
    on_miss: Literal["next", "stop"] = Field(
        "next", description="After a missed target: steer to the next one, or end the flight"
    )
    free_setpoint: float | None = Field(
        None,
        description="Desired value for after_last_target = hold (None: the initial body angle, or the initial sweep in the sweep model)",
        json_schema_extra={"unit": "rad"},
    )

    @model_validator(mode="after")
    def _check(self) -> Control:
        if self.bracket[0] >= self.bracket[1]:
            raise ValueError(f"bracket must be (low, high) with low < high, got {self.bracket}")
        times = [k[0] for k in self.body_angle]
        if not self.body_angle:
            raise ValueError("body_angle needs at least one keyframe")
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError("body_angle keyframe times must increase strictly")
        if self.sweep_limits is not None and not self.sweep_limits[0] < self.sweep_limits[1]:
            raise ValueError(
                f"sweep_limits must be (low, high) with low < high, got {self.sweep_limits}"
            )
        if self.model == "sweep" and self.cg_shift_limit is None:
            raise ValueError("the sweep model needs cg_shift_limit (L of Eq. 14)")
        return self


class Simulation(Frozen):
    dt: float = _f(0.02, "s", "Time step", gt=0, le=0.1)
    duration: float = _f(13.0, "s", "Duration of the flight", gt=0, le=600)
    min_altitude: float | None = Field(
        None, description="Stop when the bird sinks below this Y", json_schema_extra={"unit": "m"}
    )


class Scenario(Frozen):
    """A whole run: the bird, its wing and beat, the air, the control, phases and targets."""

    name: str = "unnamed"
    description: str = ""
    simulation: Simulation = Simulation()
    atmosphere: Atmosphere = Atmosphere()
    bird: Bird = Bird()
    wing: Wing = Wing()
    aero: Aero = Aero()
    beat: Beat = Beat()
    initial: Initial = Initial()
    wind: Wind = Wind()
    control: Control = Control()
    phases: list[Phase] = Field(default_factory=lambda: [Phase()])
    targets: list[tuple[float, float]] = Field(
        default_factory=list, description="Targets (X, Y) in m"
    )

    @model_validator(mode="after")
    def _phases(self) -> Scenario:
        if not self.phases:
            raise ValueError("phases needs at least one entry")
        if self.phases[0].start != 0.0:
            raise ValueError("the first phase must start at 0 s")
        for a, b in zip(self.phases, self.phases[1:], strict=False):
            if b.start < a.start + a.blend:
                raise ValueError(
                    f"phase '{b.mode}' starts at {b.start} s, before the blend into '{a.mode}' "
                    f"ends ({a.start + a.blend} s)"
                )
        return self

    @property
    def lift_slope(self) -> float:
        """sigma: given, or the lifting-line slope 2 pi AR / (AR + 2) (Anderson 2017, Eq. 5.69)."""
        if self.aero.lift_slope is not None:
            return self.aero.lift_slope
        ar = self.aspect_ratio
        return 2 * math.pi * ar / (ar + 2)

    @property
    def aspect_ratio(self) -> float:
        w = self.wing
        span = 2 * (self.bird.shoulder_z + w.semispan_secondaries + w.semispan_primaries)
        return span**2 / w.area
