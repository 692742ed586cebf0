"""Frozen, validated description of a bird and a flight scenario.

Everything here is SI and radians.  The scenario file layer (``birdflight.scenario``) converts
``*_deg`` keys to radians before these models validate them.  Each field carries its unit in
``json_schema_extra`` so that error messages (and the studio's controls) can show it.

Values the paper (Table 1) does not give are chosen in ``docs/model.md``; the defaults below
follow that document.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, NamedTuple

from pydantic import (
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    StringConstraints,
    model_validator,
)

from .layout import N_REC

DEG = math.pi / 180.0

#: A number in a scenario: finite, and given as a number (an int is fine; a bool or a string
#: such as ``"20"`` is refused instead of being converted).
Finite = Annotated[float, Strict(), AllowInfNan(False)]
#: A whole number given as one (not ``true``, not ``3.0``, not ``"3"``).
Whole = Annotated[int, Strict()]
#: ``true`` or ``false`` only (not ``1``, not ``"yes"``).
Flag = Annotated[bool, Strict()]

#: Longest flight: 2,000,000 steps (26 min at the shipped 0.02 s, 200 s at 1e-4 s); its record
#: of layout.N_REC float64 per step then takes 560 MB.
MAX_STEPS = 2_000_000
#: Fewest time steps per wing-beat period: below about 10 the stroke reversals and the twist
#: changes (eps_P) fall between steps and the forces alias.
MIN_STEPS_PER_BEAT = 10
#: Most targets: the paper's course has 4; a thousand is far beyond any course and keeps the
#: per-cycle search and the reports bounded.
MAX_TARGETS = 1000
#: Coordinates (positions, targets, min_altitude) within 100 km of the origin: no flight in
#: 600 s at 100 m/s leaves a 60 km box, and the numbers stay far from float round-off.
COORD = 1e5
#: One foot in m; the heights of MIL-HDBK-1797's low-altitude turbulence, 10 ft to 1000 ft.
FOOT = 0.3048
LOW_ALTITUDE_MIN, LOW_ALTITUDE_MAX = 10.0 * FOOT, 1000.0 * FOOT


def _bounds(kw: dict[str, float]) -> None:
    """Every number in a scenario has a physical range: a lower and an upper bound."""
    if not ({"ge", "gt"} & kw.keys() and {"le", "lt"} & kw.keys()):
        raise TypeError(f"a scenario number needs both bounds, got {sorted(kw)}")


def _f(default: float | None, unit: str, doc: str, **kw: float) -> Any:
    """A float field with a unit, a description and both bounds (kept in the JSON schema)."""
    _bounds(kw)
    return Field(default, description=doc, json_schema_extra={"unit": unit}, **kw)  # type: ignore[call-overload]


def _a(default_deg: float | None, doc: str, **kw: float) -> Any:
    """An angle field stored in radians; the scenario file gives it in degrees (``*_deg``)."""
    _bounds(kw)
    kw = {k: v * DEG for k, v in kw.items()}
    default = None if default_deg is None else default_deg * DEG
    return Field(default, description=doc, json_schema_extra={"unit": "rad"}, **kw)  # type: ignore[call-overload]


def _item(unit: str | None = None, **kw: float) -> Any:
    """Bounds (and a unit, if it differs from the field's) of one item of a tuple field."""
    _bounds(kw)
    return Field(json_schema_extra={"unit": unit} if unit else None, **kw)  # type: ignore[call-overload]


#: One coordinate (X or Y) in m.
Coord = Annotated[Finite, _item(ge=-COORD, le=COORD)]
#: A target: [X, Y] in the vertical plane, or [X, Y, Z] in 3-D (Z to the right), in m.
Target = Annotated[tuple[Coord, ...], Field(min_length=2, max_length=3)]
#: One angle in rad within +-90 deg.
Angle90 = Annotated[Finite, _item(ge=-90 * DEG, le=90 * DEG)]
#: One sweep angle in rad within +-80 deg (the range of every sweep field).
Sweep80 = Annotated[Finite, _item(ge=-80 * DEG, le=80 * DEG)]
#: One wind component: 100 m/s is above the strongest gust measured at the surface (113 m/s,
#: Barrow Island 1996, in a cyclone no bird flies in).
WindComponent = Annotated[Finite, _item(ge=-100, le=100)]


def _not_bool(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("a boolean is not a number; give 1 or -1")
    return value


class Rule(NamedTuple):
    """A check across fields, naming the field it concerns (``loc`` relative to the model that
    checks it), what is wrong in plain words and what is allowed (in SI units)."""

    loc: tuple[int | str, ...]
    message: str
    allowed: str | None = None
    value: Any = None  # the value at ``loc`` (SI, radians), shown when the file does not give it


class RuleError(ValueError):
    """One or more broken ``Rule``s of a model; the scenario layer turns each into a problem."""

    def __init__(self, rules: list[Rule]) -> None:
        super().__init__("; ".join(f"{'.'.join(map(str, r.loc))}: {r.message}" for r in rules))
        self.rules = rules


def _raise(rules: list[Rule]) -> None:
    if rules:
        raise RuleError(rules)


def _g(v: float) -> str:
    """A number as a person writes it: 0.02, 13, 1e-05."""
    return f"{v:.6g}"


class Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)


class Atmosphere(Frozen):
    """Polytropic atmosphere (Table 1)."""

    sea_level_temperature: Finite = _f(
        300.0,
        "K",
        "Sea-level temperature (150-350 K: colder than any air measured, 184 K, and hotter than any, 330 K)",
        ge=150,
        le=350,
    )
    sea_level_density: Finite = _f(
        1.23,
        "kg/m^3",
        "Sea-level air density (0.1-3: from air at 16 km to over twice sea level)",
        ge=0.1,
        le=3,
    )
    polytropic_exponent: Finite = _f(1.235, "1", "Polytropic exponent n of p ~ rho^n", gt=1, le=2)
    gas_constant: Finite = _f(
        287.05,
        "J/(kg K)",
        "Specific gas constant of dry air (100-1000: brackets every gas mixture birds fly in)",
        ge=100,
        le=1000,
    )
    gravity: Finite = _f(
        9.81, "m/s^2", "Gravitational acceleration (up to 30: Jupiter has 24.8)", ge=0, le=30
    )


class Ellipsoid(Frozen):
    """Semi-axes of an ellipsoid: along the body axis, vertical, lateral."""

    length: Finite = _f(
        0.06,
        "m",
        "Semi-axis along the body axis (1 m: a head far larger than any bird's)",
        gt=0,
        le=1,
    )
    height: Finite = _f(0.045, "m", "Vertical semi-axis", gt=0, le=1)
    width: Finite = _f(0.045, "m", "Lateral semi-axis", gt=0, le=1)


class Body(Frozen):
    """Body from the octants of four ellipsoids that meet at the body centre (Sect. 8).

    The front/rear semi-axes and the top/bottom semi-axes pair up into four ellipsoids; the
    lateral semi-axis is shared so the body is left/right symmetric.
    """

    front: Finite = _f(
        0.16,
        "m",
        "Semi-axis from the body centre to the breast tip (2 m: twice any bird's body)",
        gt=0,
        le=2,
    )
    rear: Finite = _f(0.24, "m", "Semi-axis from the body centre to the tail root", gt=0, le=2)
    top: Finite = _f(0.075, "m", "Semi-axis from the body centre to the back", gt=0, le=2)
    bottom: Finite = _f(0.095, "m", "Semi-axis from the body centre to the belly", gt=0, le=2)
    half_width: Finite = _f(0.09, "m", "Lateral semi-axis", gt=0, le=2)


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

    enabled: Flag = Field(False, description="Add the tail's lift, drag and pitching moment")
    length: Finite = _f(0.32, "m", "Root chord of the tail (apex to trailing edge)", gt=0, le=2)
    span: Finite = _f(0.37, "m", "Widest continuous span of the spread tail", gt=0, le=3)
    root_gap: Finite = _f(
        0.0, "m", "Tail apex behind the rear tip of the body (body.rear)", ge=0, le=1
    )
    incidence: Finite = _a(
        0.0, "Tail chord angle to the body axis, trailing edge up negative", ge=-45, le=45
    )
    profile_drag: Finite = _f(
        0.02,
        "1",
        "Profile drag coefficient on the planform area (feathered flat plate)",
        ge=0,
        le=2,
    )
    max_angle: Finite = _a(
        20.0, "Angle of attack beyond which the tail's lift stops growing (Evans 2003)", gt=0, le=60
    )
    downwash_gradient: Finite = _f(
        0.0,
        "1",
        "d(epsilon)/d(alpha) of the wing's downwash at the tail; 0 neglects it",
        ge=0,
        lt=1,
    )
    twist: Finite = _a(
        0.0,
        'Tail turned about the body axis, right side down positive: its lift tilts sideways (needs simulation.dynamics = "6dof")',
        ge=-45,
        le=45,
    )

    @property
    def area(self) -> float:
        """Planform area of the delta (m^2)."""
        return 0.5 * self.span * self.length


class Bird(Frozen):
    """Mass and shape of the bird (Table 1 and Sect. 8)."""

    mass: Finite = _f(
        8.5,
        "kg",
        "Total mass (0.001-100 kg: a bee hummingbird has 2 g, the largest flying bird known, Argentavis, about 70 kg)",
        ge=0.001,
        le=100,
    )
    wing_mass_fraction: Finite = _f(0.20, "1", "Mass fraction of ONE wing", ge=0, lt=0.5)
    head_mass_fraction: Finite = _f(0.05, "1", "Mass fraction of the head", ge=0, lt=1)
    body: Body = Body()
    head: Ellipsoid = Ellipsoid()
    neck: Finite = _f(0.02, "m", "Gap between the breast tip and the back of the head", ge=0, le=2)
    head_rise: Finite = _f(0.03, "m", "Height of the head centre above the body axis", ge=-2, le=2)
    shoulder_x: Finite = _f(0.06, "m", "Shoulder (wing root) ahead of the body centre", ge=-2, le=2)
    shoulder_y: Finite = _f(0.04, "m", "Shoulder above the body centre", ge=-2, le=2)
    shoulder_z: Finite = _f(
        0.068, "m", "Shoulder out from the body mid-plane (on the body surface)", ge=0, le=2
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
        total = 2 * self.wing_mass_fraction + self.head_mass_fraction
        if total >= 1.0:
            rule = Rule(
                ("wing_mass_fraction",),
                f"the two wings and the head take {_g(total)} of the mass, leaving none for the body",
                f"2 wing_mass_fraction + head_mass_fraction below 1 (here at most "
                f"{_g((1 - self.head_mass_fraction) / 2)})",
                self.wing_mass_fraction,
            )
            _raise([rule])
        return self


class Wing(Frozen):
    """Planform of one wing: secondaries (elbow to wrist) and primaries (wrist to tip)."""

    mean_chord: Finite = _f(
        0.4,
        "m",
        "Area-weighted mean chord of the whole wing (2 m: four times an albatross's)",
        gt=0,
        le=2,
    )
    taper_secondaries: Finite = _f(0.9, "1", "Wrist chord / root chord", gt=0, le=1)
    taper_primaries: Finite = _f(0.3, "1", "Tip chord / wrist chord", gt=0, le=1)
    semispan_secondaries: Finite = _f(
        0.4,
        "m",
        "Span of the secondaries (5 m: a wandering albatross's whole semispan is 1.7 m)",
        gt=0,
        le=5,
    )
    semispan_primaries: Finite = _f(0.7, "m", "Span of the primaries", gt=0, le=5)
    sections_secondaries: Whole = Field(
        5,
        ge=2,
        le=64,
        description="Aerofoil sections on the secondaries",
        json_schema_extra={"unit": "1"},
    )
    sections_primaries: Whole = Field(
        10,
        ge=2,
        le=64,
        description="Aerofoil sections on the primaries (first one shared with the secondaries)",
        json_schema_extra={"unit": "1"},
    )
    camber: Finite = _f(0.04, "1", "Maximum camber of the drawn aerofoil / chord", ge=0, le=0.15)
    thickness: Finite = _f(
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
    """Blade-element coefficients, the documented drag additions, and the choice between the
    paper's quasi-steady section loads and the unsteady modified strip theory (O7)."""

    model: Literal["quasi_steady", "unsteady"] = Field(
        "quasi_steady",
        description=(
            "Section loads: the paper's quasi-steady blade elements, or unsteady modified strip"
            " theory (lagged circulation, leading-edge suction, added mass, separated flow)"
        ),
    )
    circulation_lag: Flag = Field(
        True,
        description="Unsteady model: the circulation lags the angle of attack (Wagner, Theodorsen)",
    )
    added_mass: Flag = Field(
        True, description="Unsteady model: the air's added mass (non-circulatory force)"
    )
    suction_efficiency: Finite = _f(
        1.0,
        "1",
        "Unsteady model: share of the thin-aerofoil leading-edge suction the section recovers",
        ge=0,
        le=1,
    )
    crossflow_drag: Finite = _f(
        1.98,
        "1",
        "Unsteady model: normal-force coefficient of the separated section at 90 deg (flat plate)",
        ge=0,
        le=3,
    )
    lift_slope: Finite | None = Field(
        None,
        gt=0,
        le=2 * math.pi,
        description="Three-dimensional lift-curve slope sigma; None = lifting-line value 2 pi AR/(AR+2)",
        json_schema_extra={"unit": "1/rad"},
    )
    zero_lift_angle: Finite = _a(
        -4.0, "Zero-lift angle alpha0 of the cambered section", ge=-20, le=5
    )
    profile_drag: Finite = _f(0.02, "1", "Profile drag coefficient Cd0 in cruise", ge=0, le=2)
    stall: Flag = Field(
        True, description="Cap the section lift coefficient at +-max_lift_coefficient"
    )
    max_lift_coefficient: Finite = _f(
        1.8, "1", "Largest section lift coefficient when stall is on", gt=0, le=3
    )
    induced_drag: Flag = Field(True, description="Add the induced drag CL^2/(pi e AR) per section")
    span_efficiency: Finite = _f(0.8, "1", "Oswald span efficiency e", gt=0, le=1)
    body_drag: Flag = Field(True, description="Add the parasite drag of the body")
    body_drag_coefficient: Finite = _f(
        0.2, "1", "Body drag coefficient on its frontal area", ge=0, le=2
    )

    @classmethod
    def paper(cls) -> Aero:
        """The paper's aerodynamic model: linear lift, profile drag only."""
        return cls(stall=False, induced_drag=False, body_drag=False)


class Beat(Frozen):
    """Wing-beat parameters of Sect. 4.1 (Table 1 eagle by default)."""

    frequency: Finite = _f(
        2.4,
        "Hz",
        "Overall beat frequency f (0.1-100 Hz: condors beat at about 1 Hz, hummingbirds up to 80 Hz)",
        ge=0.1,
        le=100,
    )
    downstroke_fraction: Finite = _f(
        0.6, "1", "Fraction of the period spent in the downstroke", gt=0.05, lt=0.95
    )
    twist_secondaries_down: Finite = _a(
        0.0, "Tip twist of the secondaries, downstroke", ge=-60, le=60
    )
    twist_secondaries_up: Finite = _a(-3.0, "Tip twist of the secondaries, upstroke", ge=-60, le=60)
    twist_primaries_down: Finite = _a(6.0, "Tip twist of the primaries, downstroke", ge=-60, le=60)
    twist_primaries_up: Finite = _a(-9.0, "Tip twist of the primaries, upstroke", ge=-60, le=60)
    dihedral_secondaries_init: Finite = _a(
        55.0, "Initial dihedral beta_si of the secondaries", ge=-90, le=90
    )
    dihedral_primaries_init: Finite = _a(
        0.0, "Initial dihedral beta_pi of the primaries", ge=-90, le=90
    )
    sweep_secondaries_init: Finite = _a(
        20.0, "Initial sweep zeta_si of the secondaries", ge=-80, le=80
    )
    sweep_primaries_init: Finite = _a(0.0, "Initial sweep zeta_pi of the primaries", ge=-80, le=80)
    flap_amplitude_secondaries: Finite = _a(45.0, "Flap amplitude A_beta_s", ge=0, le=90)
    flap_amplitude_primaries: Finite = _a(40.0, "Flap amplitude A_beta_p", ge=0, le=90)
    sweep_amplitude_secondaries: Finite = _a(20.0, "Sweep amplitude A_zeta_s", ge=0, le=80)
    sweep_amplitude_primaries: Finite = _a(30.0, "Sweep amplitude A_zeta_p", ge=0, le=80)
    flap_lag_phase: Finite = _a(
        0.0, "Flap/lead-lag phase difference phi of the secondaries", ge=-360, le=360
    )
    lag_phase_primaries: Finite = _a(
        10.0, "Lead-lag phase difference phi_sp of the primaries", ge=-360, le=360
    )
    twist_change_time: Finite = _f(
        0.05,
        "s",
        "Half the time taken to change the twist, eps_P; at most half the shorter stroke",
        gt=0,
        le=5,
    )
    feathering_root: Finite = _f(
        0.0,
        "1",
        "Dynamic twist (feathering, an addition: docs/model.md O7): the share kappa of its"
        " own plunge angle a section pitches away, at the shoulder (0: the paper's beat)",
        ge=0,
        le=1,
    )
    feathering_tip: Finite = _f(
        0.0,
        "1",
        "Dynamic twist: share kappa at the wing tip, linear along the wing from the shoulder's",
        ge=0,
        le=1,
    )

    @model_validator(mode="after")
    def _eps(self) -> Beat:
        period = 1.0 / self.frequency
        shortest = min(self.downstroke_fraction, 1 - self.downstroke_fraction) * period
        if 2 * self.twist_change_time > shortest:
            rule = Rule(
                ("twist_change_time",),
                f"more than half of the shorter stroke ({_g(shortest)} s at {_g(self.frequency)} Hz "
                f"with downstroke_fraction {_g(self.downstroke_fraction)})",
                f"at most {_g(shortest / 2)} s",
                self.twist_change_time,
            )
            _raise([rule])
        return self


class Pose(Frozen):
    """Wing angles held when the wing does not beat (glide, dive, landing)."""

    dihedral_secondaries: Finite = _a(5.0, "Dihedral of the secondaries", ge=-90, le=90)
    dihedral_primaries: Finite = _a(5.0, "Dihedral of the primaries", ge=-90, le=90)
    sweep_secondaries: Finite = _a(10.0, "Sweep of the secondaries", ge=-80, le=80)
    sweep_primaries: Finite = _a(10.0, "Sweep of the primaries", ge=-80, le=80)
    twist_secondaries: Finite = _a(0.0, "Tip twist of the secondaries", ge=-60, le=60)
    twist_primaries: Finite = _a(0.0, "Tip twist of the primaries", ge=-60, le=60)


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

    start: Finite = _f(
        0.0, "s", "Time the phase begins (up to the longest duration, 600 s)", ge=0, le=600
    )
    mode: PhaseMode = Field(
        "flap",
        description="flap: the wings beat (Sect. 4.1); glide, dive, land: the wings hold the pose",
    )
    blend: Finite = _f(0.6, "s", "Duration of the smooth transition into this phase", ge=0, le=600)
    pose: Pose | None = Field(None, description="Held wing pose; default depends on the mode")
    profile_drag: Finite | None = Field(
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


class Thermal(Frozen):
    """A thermal updraft after Allen 2006 (NASA/TM-2006-214382): the updraft, its downdraft ring
    and the environmental sink of a convective boundary layer (docs/model.md, "Wind")."""

    position: tuple[Coord, Coord] = Field(
        (0.0, 0.0),
        description="(X, Z) of the thermal's axis at t = 0; each within +-100 km of the origin (Z = 0: in the plane of today's flight)",
        json_schema_extra={"unit": "m"},
    )
    mixing_height: Finite = _f(
        1500.0,
        "m",
        "Depth zi of the convective boundary layer above the ground (100 m-5 km: a daytime mixed layer is typically 1-2 km deep, 4-5 km over deserts at most; Stull 1988)",
        ge=100,
        le=5000,
    )
    convective_velocity: Finite = _f(
        2.0,
        "m/s",
        "Convective velocity scale w* (Deardorff 1970); up to 10 m/s, several times the usual 1-2 m/s (Stull 1988)",
        gt=0,
        le=10,
    )
    drift: Flag = Field(
        True, description="true: the thermal drifts with the steady wind; false: it stays put"
    )
    spacing: Finite = _f(
        0.0,
        "m",
        "Side of the square cell the thermal feeds, whose mass balance gives the environmental sink between thermals (0: no sink); at least 0.271 mixing_height, so the cell holds the downdraft ring",
        ge=0,
        le=1e5,
    )

    @model_validator(mode="after")
    def _check(self) -> Thermal:
        # the widest downdraft ring (2 r2 at h = zi, r2 = 0.0765 zi) fits in the cell's area
        least = 2.0 * math.sqrt(math.pi) * 0.0765 * self.mixing_height
        if 0.0 < self.spacing < least:
            _raise(
                [
                    Rule(
                        ("spacing",),
                        f"a cell {_g(self.spacing)} m wide is smaller than the thermal's "
                        f"downdraft ring (2 r2 = {_g(0.153 * self.mixing_height)} m across at "
                        "the top of the mixing layer)",
                        f"0, or at least {_g(least)} m",
                        self.spacing,
                    )
                ]
            )
        return self


class Wind(Frozen):
    """Steady wind, frozen von Karman turbulence (MIL-HDBK-1797) and thermals (Allen 2006).

    Turbulence is given either directly (``turbulence_intensity`` and ``turbulence_length``,
    the same for all three components) or by MIL-HDBK-1797's low-altitude model from the wind
    at 6 m (``wind_speed_6m``), not both."""

    velocity: tuple[WindComponent, WindComponent] = Field(
        (0.0, 0.0),
        description="Steady wind (X, Y); each within +-100 m/s, above any gust measured",
        json_schema_extra={"unit": "m/s"},
    )
    turbulence_intensity: Finite = _f(
        0.0, "m/s", "RMS of each turbulent component (u, v, w)", ge=0, le=20
    )
    turbulence_length: Finite = _f(
        30.0,
        "m",
        "Turbulence length scale L of each component: the von Karman spectra's integral scale (10 km: beyond the atmospheric boundary layer)",
        gt=0,
        le=1e4,
    )
    wind_speed_6m: Finite = _f(
        0.0,
        "m/s",
        "Wind at 6 m (20 ft) for MIL-HDBK-1797's low-altitude turbulence (sigma_w = 0.1 of it; scales from the height); 0: off. Up to 50 m/s, beyond a hurricane's surface wind",
        ge=0,
        le=50,
    )
    turbulence_height: Finite | None = _f(
        None,
        "m",
        "Height above the ground at which the low-altitude model's scales and intensities are taken (3.05-305 m: its range, 10-1000 ft); none: the initial height",
        ge=LOW_ALTITUDE_MIN,
        le=LOW_ALTITUDE_MAX,
    )
    turbulence_modes: Whole = Field(
        24,
        ge=1,
        le=256,
        description="Random Fourier modes of each turbulent component",
        json_schema_extra={"unit": "1"},
    )
    seed: Whole = Field(
        0,
        ge=0,
        le=2**63 - 1,
        description="Random seed of the turbulence (a TOML integer: up to 2^63 - 1)",
        json_schema_extra={"unit": "1"},
    )
    thermals: list[Thermal] = Field(
        default_factory=list,
        max_length=100,
        description="Thermal updrafts ([[wind.thermals]]; at most 100)",
    )

    @model_validator(mode="after")
    def _check(self) -> Wind:
        rules = []
        if self.wind_speed_6m > 0.0:
            for key in ("turbulence_intensity", "turbulence_length"):
                if key in self.model_fields_set:
                    rules.append(
                        Rule(
                            (key,),
                            "given together with wind_speed_6m, which sets the turbulence "
                            "from MIL-HDBK-1797's low-altitude model",
                            f"one of {key} and wind_speed_6m",
                            getattr(self, key),
                        )
                    )
        elif self.turbulence_height is not None:
            rules.append(
                Rule(
                    ("turbulence_height",),
                    "only the low-altitude model (wind_speed_6m > 0) uses it",
                    "none, or wind_speed_6m above 0",
                    self.turbulence_height,
                )
            )
        _raise(rules)
        return self

    def calm(self) -> Wind:
        """Still air: no steady wind, no turbulence, no thermals (the trim searches)."""
        return self.model_copy(
            update={
                "velocity": (0.0, 0.0),
                "turbulence_intensity": 0.0,
                "wind_speed_6m": 0.0,
                "turbulence_height": None,
                "thermals": [],
            }
        )


class Initial(Frozen):
    """State of the bird at t = 0."""

    position: tuple[Coord, Coord] = Field(
        (0.0, 20.0),
        description="(X, Y) of the centre of gravity; each within +-100 km of the origin; by default 20 m above the ground at 0 m (the height of the paper's perch)",
        json_schema_extra={"unit": "m"},
    )
    speed: Finite = _f(10.0, "m/s", "Flight speed", ge=0, le=100)
    climb_angle: Finite = _a(0.0, "Climb angle nu", ge=-90, le=90)
    body_angle: Finite = _a(0.0, "Body angle vartheta", ge=-90, le=90)
    roll_angle: Finite = _a(
        0.0,
        'Roll phi, right wing down positive (needs simulation.dynamics = "6dof")',
        ge=-90,
        le=90,
    )
    yaw_angle: Finite = _a(
        0.0,
        'Yaw psi from the heading, nose left positive (needs simulation.dynamics = "6dof")',
        ge=-180,
        le=180,
    )
    sideslip_angle: Finite = _a(
        0.0,
        'Sideslip beta, the flight path to the right of the nose positive (needs simulation.dynamics = "6dof")',
        ge=-45,
        le=45,
    )
    heading: Annotated[Literal[1, -1], BeforeValidator(_not_bool)] = Field(
        1, description="+1: flies toward +X; -1: toward -X"
    )


Keyframe = Annotated[
    tuple[
        Annotated[Finite, _item("s", ge=0, le=600)],
        Annotated[Finite, _item("rad", ge=-90 * DEG, le=90 * DEG)],
    ],
    Field(description="(time s, body angle rad)"),
]


class Control(Frozen):
    """How the body angle is found: hand-crafted, moment model or sweep model."""

    model: Literal["handcrafted", "moment", "sweep"] = Field(
        "handcrafted",
        description="handcrafted: body angle from keyframes; moment: a PD servo on the body angle (Sect. 5); sweep: a PD servo on the sweep of the secondaries (Sect. 6)",
    )
    body_angle: list[Keyframe] = Field(
        json_schema_extra={"unit": "rad"},
        default_factory=lambda: [(0.0, 0.0)],
        min_length=1,
        max_length=10_000,
        description="Hand-crafted body angle: one angle, or keyframes [t s, angle deg] (t from 0 to 600 s, angle within +-90 deg, times increasing; at most 10,000), cubic Hermite in between",
    )
    moment_kp: Finite = _f(
        15.0, "1/s^2", "Moment model proportional gain kp/I (1e4: a 100 Hz servo)", gt=0, le=1e4
    )
    moment_kd: Finite = _f(1.5, "1/s", "Moment model derivative gain kd/I", ge=0, le=1e3)
    sweep_kp: Finite = _f(1.5, "1/s^2", "Sweep model proportional gain", gt=0, le=1e4)
    sweep_kd: Finite = _f(0.15, "1/s", "Sweep model derivative gain", ge=0, le=1e3)
    cg_shift_e: Finite = _f(
        0.20, "m", "E of Eq. 14 (+-2 m: a shift beyond the bird's length)", ge=-2, le=2
    )
    cg_shift_f: Finite = _f(0.39, "m", "F of Eq. 14", ge=-2, le=2)
    cg_shift_g: Finite = _f(
        9.00, "m/s", "G of Eq. 14 (0.1-100 m/s: the flight speeds)", ge=0.1, le=100
    )
    cg_shift_limit: Finite | None = _f(
        None,
        "m",
        "L of Eq. 14 (None: derived from the bird, docs/model.md, Sweep model under energy control)",
        ge=-2,
        le=2,
    )
    sweep_limits: tuple[Sweep80, Sweep80] | None = Field(
        None,
        description="Joint stops [low, high] of the controlled sweep of the secondaries, each within +-80 deg, low below high; None: no stops",
        json_schema_extra={"unit": "rad"},
    )
    cycle_time: Finite = _f(
        0.5, "s", "Interval between re-choices of the desired value", gt=0, le=10
    )
    search: Literal["line", "closest", "energy"] = Field(
        "line",
        description="How each cycle's desired value is chosen: bisection so the cycle ends on the line to the target (line, the paper's), the trial value whose path over the horizon passes closest to the target (closest), or energy control of speed and path together, with the flapping effort as a second control (energy; docs/model.md, Energy control).  Default: energy for the moment and sweep models, line (unused) for the hand-crafted one",
    )
    lateral: Literal["off", "bank", "course", "circle"] = Field(
        "off",
        description='3-D flights (simulation.dynamics = "6dof"), moment or sweep model: bank: a roll servo on the differential twist of the wings holds bank_angle, its gains derived from the bird (docs/model.md, "Roll control"); course: the same servo, its bank chosen each cycle to turn the bird along a course through the targets in 3-D (needs search = "energy"; docs/model.md, "Turns"); circle: the same servo circling the thermal circle_thermal on held wings at the radius of best climb, speed held by pitch (moment model, glide phases; docs/model.md, "Circling"); off: no lateral control',
    )
    circle_thermal: Whole = Field(
        0,
        ge=0,
        le=1000,
        description="lateral = circle: which of wind.thermals the bird circles (0: the first)",
        json_schema_extra={"unit": "1"},
    )
    circle_direction: Literal["left", "right"] = Field(
        "right", description="lateral = circle: the turning sense (right: right wing down)"
    )
    bank_angle: Finite = _a(
        0.0,
        "Roll angle the bank servo holds (lateral = bank), right wing down positive",
        ge=-60,
        le=60,
    )
    cruise_speed: Finite | None = _f(
        None,
        "m/s",
        "Energy control: the airspeed held between and after targets (None: the bird's own minimum-power speed, computed from the model)",
        ge=1,
        le=60,
    )
    search_trials: Whole = Field(
        10,
        ge=2,
        le=64,
        description="Closest search: trial values spread evenly over the bracket, run as one batch",
        json_schema_extra={"unit": "1"},
    )
    horizon: Finite = _f(
        2.0,
        "s",
        "Closest search: longest look-ahead of a trial run (at least one cycle)",
        gt=0,
        le=10,
    )
    tolerance: Finite = _f(
        0.05, "m", "Bisection tolerance on the distance to the line", gt=0, le=100
    )
    max_iterations: Whole = Field(
        30, ge=1, le=200, description="Bisection iteration limit", json_schema_extra={"unit": "1"}
    )
    bracket: tuple[Angle90, Angle90] = Field(
        (-30 * DEG, 30 * DEG),
        description="Range [low, high] of the desired value, each within +-90 deg, low below high: the bisection bracket (line search), the span of the trial values (closest search)",
        json_schema_extra={"unit": "rad"},
    )
    fallback_trial: Finite = _a(
        10.0, "Trial values +-this for the linear-interpolation fallback", gt=0, le=60
    )
    target_radius: Finite = _f(
        2.0, "m", "A target counts as passed within this distance", ge=0, le=1000
    )
    after_last_target: Literal["level", "hold", "stop"] = Field(
        "level",
        description="After the last target: steer level at the altitude reached (level), hold free_setpoint (hold), or end the flight (stop)",
    )
    path_limit: Finite | None = Field(
        None,
        gt=0,
        le=math.pi / 2,
        description="Moment model: keep the desired body angle within this angle of the climb angle at each cycle's start (None: only the bracket)",
        json_schema_extra={"unit": "rad"},
    )
    give_up_elevation: Finite = _a(
        60.0,
        "A target seen more than this far above (or below) the horizon is given up as too steep",
        gt=0,
        le=90,
    )
    on_miss: Literal["next", "stop"] = Field(
        "next", description="After a missed target: steer to the next one, or end the flight"
    )
    free_setpoint: Finite | None = _a(
        None,
        "Desired value for after_last_target = hold (None: the initial body angle, or the initial sweep in the sweep model)",
        ge=-90,
        le=90,
    )

    @model_validator(mode="before")
    @classmethod
    def _default_search(cls, data: Any) -> Any:
        """The search that flies a user's course best with each model (docs/model.md, Energy
        control): the paper's line search stays one key away, ``search = "line"``."""
        if isinstance(data, dict) and "search" not in data:
            model = data.get("model")  # validated after this: here it may be anything
            best = (
                {"moment": "energy", "sweep": "energy"}.get(model, "line")
                if isinstance(model, str)
                else "line"
            )
            data = {**data, "search": best}
        return data

    @model_validator(mode="after")
    def _check(self) -> Control:
        rules = []
        if self.bracket[0] >= self.bracket[1]:
            rules.append(
                Rule(
                    ("bracket",),
                    "bracket must be (low, high): its low end is not below its high end",
                    "[low, high] with low < high",
                )
            )
        times = [k[0] for k in self.body_angle]
        for i in range(1, len(times)):
            if times[i] <= times[i - 1]:
                rules.append(
                    Rule(
                        ("body_angle", i, 0),
                        f"keyframe times must increase: this one is not after the one before ({_g(times[i - 1])} s)",
                        f"more than {_g(times[i - 1])} s",
                        times[i],
                    )
                )
                break
        if self.sweep_limits is not None and not self.sweep_limits[0] < self.sweep_limits[1]:
            rules.append(
                Rule(
                    ("sweep_limits",),
                    "sweep_limits must be (low, high): its low end is not below its high end",
                    "[low, high] with low < high",
                )
            )
        _raise(rules)
        return self


class Simulation(Frozen):
    """Time step, duration and the floor of the flight.

    The number of steps, duration / dt, is at most 2,000,000 so the record fits in memory
    (layout.N_REC float64 per step: 560 MB at the bound); the duration is at least one step.
    """

    dt: Finite = _f(
        0.02,
        "s",
        "Time step (at least 1e-4 s; at least 10 steps per wing beat, at most 2,000,000 steps)",
        ge=1e-4,
        le=0.1,
    )
    duration: Finite = _f(
        13.0, "s", "Duration of the flight (at least dt; 600 s: ten minutes)", gt=0, le=600
    )
    min_altitude: Finite | None = _f(
        None,
        "m",
        "Stop when the bird sinks below this Y (below the initial height)",
        ge=-COORD,
        le=COORD,
    )
    ground: Finite = _f(
        0.0,
        "m",
        "Height Y of the flat ground: no flight passes through it (the flight ends where the bird reaches it), no start or target lies below it; for open air put it far below, e.g. -1e5",
        ge=-COORD,
        le=COORD,
    )

    dynamics: Literal["planar", "6dof"] = Field(
        "planar",
        description='"planar": the paper\'s body in the vertical plane; "6dof": a rigid body in 3-D (docs/model.md, "Flight in three dimensions")',
    )

    @property
    def steps(self) -> int:
        """Number of time steps the flight takes (as ``core.flight`` counts them)."""
        return int(round(self.duration / self.dt))

    @model_validator(mode="after")
    def _bounded(self) -> Simulation:
        rules = []
        steps = self.steps
        if self.duration < self.dt:
            rules.append(
                Rule(
                    ("duration",),
                    f"shorter than one time step (dt = {_g(self.dt)} s): the flight would end "
                    "at its first step",
                    f"at least dt = {_g(self.dt)} s",
                    self.duration,
                )
            )
        elif steps > MAX_STEPS:
            row = N_REC * 8
            rules.append(
                Rule(
                    ("dt",),
                    f"duration / dt = {_g(self.duration)} s / {_g(self.dt)} s = {steps:,} steps; "
                    f"their record ({N_REC} float64 a step) would take {_bytes(steps * row)}; "
                    f"at most {MAX_STEPS:,} steps ({_bytes(MAX_STEPS * row)}) are allowed",
                    f"at least {_round_up(self.duration / MAX_STEPS)} s for a {_g(self.duration)} s "
                    "flight, or a shorter duration",
                    self.dt,
                )
            )
        _raise(rules)
        return self


class Asymmetry(Frozen):
    """Left and right wings made to differ (needs ``simulation.dynamics = "6dof"``): offsets
    added to each side's dihedral and sweep (both segments) and to every section's twist,
    held over the whole flight (open-loop control inputs; docs/model.md, "Flight in three
    dimensions")."""

    dihedral_right: Finite = _a(0.0, "Dihedral offset of the right wing", ge=-30, le=30)
    dihedral_left: Finite = _a(0.0, "Dihedral offset of the left wing", ge=-30, le=30)
    sweep_right: Finite = _a(0.0, "Sweep offset of the right wing (back positive)", ge=-30, le=30)
    sweep_left: Finite = _a(0.0, "Sweep offset of the left wing (back positive)", ge=-30, le=30)
    twist_right: Finite = _a(
        0.0, "Twist offset of every section of the right wing (leading edge up)", ge=-15, le=15
    )
    twist_left: Finite = _a(
        0.0, "Twist offset of every section of the left wing (leading edge up)", ge=-15, le=15
    )
    beat_amplitude_right: Finite = _f(
        1.0,
        "1",
        "Factor on the right wing's dihedral excursion about the beat's mean while it beats",
        ge=0,
        le=2,
    )
    beat_amplitude_left: Finite = _f(
        1.0,
        "1",
        "Factor on the left wing's dihedral excursion about the beat's mean while it beats",
        ge=0,
        le=2,
    )

    @property
    def any(self) -> bool:
        """Some offset is not 0 or some factor not 1: the wings differ."""
        amps = ("beat_amplitude_right", "beat_amplitude_left")
        return any(v != (1.0 if k in amps else 0.0) for k, v in self.model_dump().items())


class Landing(Frozen):
    """Where the flight ends: on the ground or on a perch (docs/model.md, "Landing").

    With this table the bird lands after its last target; without it, it lands once a
    ``land`` phase begins (on the ground ahead).  A touchdown no faster than ``max_speed``,
    sinking no faster than ``max_sink_rate``, with the body at least ``min_body_angle`` above
    the horizon ends the flight as ``landed``; any other arrival at the ground is a crash.
    """

    point: tuple[Coord, Coord] | None = Field(
        None,
        description="(X, Y) of the touchdown in m: on the ground (Y = simulation.ground) or, with perch = true, a perch above it; none: on the ground ahead, where the approach path from the bird meets it",
        json_schema_extra={"unit": "m"},
    )
    perch: Flag = Field(
        False,
        description="true: point is a perch above the ground (a branch, a ledge), met when the bird comes down to its height within perch_radius of it; false: point is on the ground",
    )
    perch_radius: Finite | None = _f(
        None,
        "m",
        "Horizontal reach of a perch (none: control.target_radius, the reach of a target)",
        gt=0,
        le=100,
    )
    glide_slope: Finite | None = _a(
        None,
        "Approach path below the horizon (none: half the steepest descent the bird holds at its approach speed in the landing configuration, braked or in its land pose, docs/model.md)",
        gt=0,
        le=45,
    )
    touchdown_speed: Finite | None = _f(
        None,
        "m/s",
        "Speed the hold-off brakes to over a given point or perch (none: 0.9 of the least speed at which the bird's braked wing holds it up, from its trim table)",
        gt=0,
        le=60,
    )
    max_speed: Finite | None = _f(
        None,
        "m/s",
        "Fastest touchdown that is a landing, not a crash (none: the bird's stall speed)",
        gt=0,
        le=100,
    )
    max_sink_rate: Finite = _f(
        3.05,
        "m/s",
        "Fastest sink at touchdown that is a landing (3.05 m/s: the landing-gear limit of 14 CFR 25.473)",
        gt=0,
        le=50,
    )
    min_body_angle: Finite = _a(
        0.0,
        "Least body angle (above the horizon) at touchdown that is a landing: the body pitched up",
        ge=-90,
        le=90,
    )

    @model_validator(mode="after")
    def _check(self) -> Landing:
        rules = []
        if self.perch and self.point is None:
            rules.append(
                Rule(
                    ("perch",),
                    "a perch landing needs the perch: landing.point is missing",
                    "point = [X, Y] with Y above simulation.ground, or perch = false",
                    self.perch,
                )
            )
        _raise(rules)
        return self


def _bytes(n: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.3g} {unit}" if unit != "bytes" else f"{int(n)} bytes"
        n /= 1000
    raise AssertionError  # pragma: no cover


def _round_down(x: float) -> str:
    """``x`` to three significant digits, rounded toward zero (a bound that still holds)."""
    e = math.floor(math.log10(x)) - 2
    return _g(math.floor(x / 10**e) * 10**e)


def _round_up(x: float) -> str:
    """``x`` to three significant digits, rounded away from zero (a bound that still holds)."""
    e = math.floor(math.log10(x)) - 2
    return _g(math.ceil(x / 10**e) * 10**e)


Name = Annotated[
    str,
    Strict(),
    StringConstraints(max_length=200, pattern=r"^[^\x00-\x1f\x7f]*$"),
]
Description = Annotated[
    str,
    Strict(),
    StringConstraints(max_length=5000, pattern=r"^[^\x00-\x08\x0b-\x1f\x7f]*$"),
]


#: A colour as written in a scenario: sRGB hex ``#rrggbb`` (the sRGB of a colour picker).
Colour = Annotated[str, Strict(), StringConstraints(pattern=r"^#[0-9a-fA-F]{6}$")]


def _c(default: str, doc: str) -> Any:
    """A colour field: sRGB ``#rrggbb``."""
    return Field(default, description=f"{doc} (sRGB #rrggbb)", json_schema_extra={"unit": "sRGB"})


def _n(default: int, doc: str, lo: int, hi: int) -> Any:
    """A whole-number field with both bounds."""
    return Field(default, ge=lo, le=hi, description=doc, json_schema_extra={"unit": "1"})


class Appearance(Frozen):
    """How the bird is drawn (glTF export: feathers, colours, legs); it does not change the flight.

    Defaults: a juvenile golden eagle (Aquila chrysaetos), the paper's bird.  Feather counts
    follow the Accipitridae (10 primaries, 12 rectrices); the palette is the juvenile's dark
    brown with a golden nape, white bases to the inner primaries and outer secondaries and a
    white tail with a broad dark terminal band (docs/export.md, "The bird", names the sources).
    """

    primaries: Whole = _n(10, "Primary feathers per wing (P1 at the wrist to the outermost)", 6, 12)
    fingers: Whole = _n(
        7, "Outer primaries drawn separated at the tip ('fingers'); 0 for a closed tip", 0, 12
    )
    secondaries: Whole = _n(14, "Secondary feathers per wing", 6, 30)
    rectrices: Whole = _n(12, "Tail feathers", 6, 24)
    finger_spread: Finite = _a(
        7.0, "Angle between neighbouring fingers when spread (glide)", ge=0, le=20
    )
    finger_base: Finite = _f(
        0.5, "1", "Primaries' span fraction where the fingers leave the hand", ge=0.2, le=0.8
    )
    tail_closed: Finite = _a(
        14.0, "Spread of the closed tail, outer rectrix to outer rectrix", ge=0, le=90
    )
    tail_spread_speed: Finite = _f(
        9.0, "m/s", "Airspeed at or below which the tail is fully fanned", ge=0, le=100
    )
    tail_closed_speed: Finite = _f(
        14.0, "m/s", "Airspeed at or above which the tail is closed", ge=0, le=100
    )
    leg_length: Finite = _f(
        0.14, "m", "Length of the drawn leg from the belly feathers to the toes", gt=0, le=1
    )
    emargination: Finite = _f(
        0.45, "1", "Width lost by the fingers' outer halves (notched primaries)", ge=0, le=0.8
    )
    feathered_legs: Flag = Field(True, description="Legs feathered down to the toes")
    plumage: Colour = _c("#3a2616", "Body and wing coverts")
    underparts: Colour = _c("#2e1d11", "Belly and underwing coverts")
    head: Colour = _c("#3f2a18", "Crown and face")
    nape: Colour = _c("#c8923f", "Nape and hind neck")
    neck: Colour = _c("#3a2616", "Sides and front of the neck")
    neck_sheen: Colour = _c("#3a2616", "Second colour of an iridescent neck (same as neck: none)")
    secondaries_colour: Colour = _c("#2a1b10", "Secondary feathers")
    primaries_colour: Colour = _c("#1f140c", "Primary feathers")
    patch: Colour = _c("#efebe1", "Wing patch at the bases of flight feathers")
    patch_primaries: Whole = _n(6, "Inner primaries with a patch-coloured base (from P1)", 0, 12)
    patch_secondaries: Whole = _n(
        6, "Outer secondaries with a patch-coloured base (from the wrist)", 0, 30
    )
    patch_length: Finite = _f(
        0.33, "1", "Length of the patch along each feather, from its base", ge=0, le=1
    )
    wing_bars: Whole = _n(
        0, "Dark bars across the wing: 1 on the secondaries, 2 also on the coverts", 0, 2
    )
    wing_bar_colour: Colour = _c("#1b1b1f", "Wing bars")
    tail_base: Colour = _c("#efebe1", "Base of the tail feathers")
    tail_base_length: Finite = _f(
        0.65, "1", "Length of the base colour along each tail feather", ge=0, le=1
    )
    tail_colour: Colour = _c("#2a1b10", "Tail feathers between base and band")
    tail_band: Colour = _c("#17100a", "Terminal band of the tail")
    tail_band_length: Finite = _f(
        0.3, "1", "Length of the terminal band along each tail feather", ge=0, le=1
    )
    tip_colour: Colour = _c("#1a110a", "Tips of the primaries")
    beak: Colour = _c("#2e2a28", "Beak")
    cere: Colour = _c("#e3b52e", "Cere (base of the beak)")
    feet: Colour = _c("#e3b52e", "Toes and bare legs")
    eye: Colour = _c("#3b2410", "Iris")

    @model_validator(mode="after")
    def _check(self) -> Appearance:
        rules = []
        for key, n in (("fingers", self.fingers), ("patch_primaries", self.patch_primaries)):
            if n > self.primaries:
                rules.append(
                    Rule(
                        (key,),
                        f"{n} is more than the {self.primaries} primaries",
                        f"at most {self.primaries} (appearance.primaries)",
                        n,
                    )
                )
        if self.patch_secondaries > self.secondaries:
            rules.append(
                Rule(
                    ("patch_secondaries",),
                    f"{self.patch_secondaries} is more than the {self.secondaries} secondaries",
                    f"at most {self.secondaries} (appearance.secondaries)",
                    self.patch_secondaries,
                )
            )
        if self.rectrices % 2:
            rules.append(
                Rule(
                    ("rectrices",),
                    f"{self.rectrices} is odd: tail feathers come in pairs",
                    "an even number from 6 to 24",
                    self.rectrices,
                )
            )
        if self.tail_closed_speed <= self.tail_spread_speed:
            rules.append(
                Rule(
                    ("tail_closed_speed",),
                    "the tail must close at a higher speed than it is fully fanned at "
                    f"(tail_spread_speed = {_g(self.tail_spread_speed)} m/s)",
                    f"above {_g(self.tail_spread_speed)} m/s",
                    self.tail_closed_speed,
                )
            )
        if self.tail_base_length + self.tail_band_length > 1.0:
            rules.append(
                Rule(
                    ("tail_band_length",),
                    "the tail's base and terminal band together are longer than the feather "
                    f"(tail_base_length = {_g(self.tail_base_length)})",
                    f"at most {_g(1.0 - self.tail_base_length)}",
                    self.tail_band_length,
                )
            )
        _raise(rules)
        return self


class Scenario(Frozen):
    """A whole run: the bird, its wing and beat, the air, the control, phases and targets."""

    name: Name = Field(
        "unnamed",
        description="Name of the run: one line of at most 200 characters, no control characters",
    )
    description: Description = Field(
        "",
        description="Free text: at most 5000 characters; line breaks and tabs allowed, no other control characters",
    )
    simulation: Simulation = Simulation()
    atmosphere: Atmosphere = Atmosphere()
    bird: Bird = Bird()
    wing: Wing = Wing()
    aero: Aero = Aero()
    beat: Beat = Beat()
    initial: Initial = Initial()
    wind: Wind = Wind()
    control: Control = Control()
    phases: list[Phase] = Field(
        default_factory=lambda: [Phase()],
        min_length=1,
        max_length=100,
        description="Flight phases in time order (1 to 100; the first starts at 0 s)",
    )
    targets: list[Target] = Field(
        default_factory=list,
        max_length=MAX_TARGETS,
        description="Targets [X, Y] (the vertical plane, Z = 0) or [X, Y, Z] (Z to the right; "
        "3-D flights only) in m, each within +-100 km of the origin; at most 1000",
        json_schema_extra={"unit": "m"},
    )
    landing: Landing | None = Field(
        None,
        description="Where the flight ends (none: it flies on, or lands ahead once a land phase begins)",
    )
    appearance: Appearance = Appearance()
    asymmetry: Asymmetry = Asymmetry()

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        rules = []
        if self.phases[0].start != 0.0:
            rules.append(
                Rule(
                    ("phases", 0, "start"),
                    "the first phase must start at 0 s",
                    "0 s",
                    self.phases[0].start,
                )
            )
        for i in range(1, len(self.phases)):
            a, b = self.phases[i - 1], self.phases[i]
            if b.start < a.start + a.blend:
                rules.append(
                    Rule(
                        ("phases", i, "start"),
                        f"phase '{b.mode}' starts before the blend into the phase before it "
                        f"('{a.mode}', from {_g(a.start)} s) ends at {_g(a.start + a.blend)} s",
                        f"at least {_g(a.start + a.blend)} s",
                        b.start,
                    )
                )
                break
        sim, beat = self.simulation, self.beat
        per_beat = 1.0 / (beat.frequency * sim.dt)
        if per_beat < MIN_STEPS_PER_BEAT:
            rules.append(
                Rule(
                    ("simulation", "dt"),
                    f"dt = {_g(sim.dt)} s gives {per_beat:.3g} steps per {_g(beat.frequency)} Hz "
                    f"beat; at least {MIN_STEPS_PER_BEAT} are needed",
                    f"at most {_round_down(1.0 / (MIN_STEPS_PER_BEAT * beat.frequency))} s",
                    sim.dt,
                )
            )
        c = self.control
        if c.model != "handcrafted" and c.search == "closest":
            # every cycle records each trial over the look-ahead: as bounded as the flight
            per_trial = int(round(max(c.horizon, c.cycle_time) / sim.dt))
            if c.search_trials * per_trial > MAX_STEPS:
                most = MAX_STEPS // per_trial
                rules.append(
                    Rule(
                        ("control", "search_trials"),
                        f"{c.search_trials} trials of {per_trial:,} steps each (the longer of "
                        f"horizon and cycle_time over dt = {_g(sim.dt)} s) make "
                        f"{c.search_trials * per_trial:,} recorded steps a cycle; at most "
                        f"{MAX_STEPS:,} are allowed",
                        f"at most {most}"
                        if most >= 2
                        else "a larger simulation.dt, or a "
                        "shorter control.horizon and control.cycle_time",
                        c.search_trials,
                    )
                )
        w = self.wind
        if w.wind_speed_6m > 0.0 and w.turbulence_height is None:
            h0 = self.initial.position[1] - sim.ground
            if not LOW_ALTITUDE_MIN <= h0 <= LOW_ALTITUDE_MAX:
                rules.append(
                    Rule(
                        ("wind", "turbulence_height"),
                        f"not given, and the initial height above the ground ({_g(h0)} m) is "
                        "outside MIL-HDBK-1797's low-altitude model (10-1000 ft)",
                        f"{_g(LOW_ALTITUDE_MIN)}-{_g(LOW_ALTITUDE_MAX)} m",
                        None,
                    )
                )
        y0 = self.initial.position[1]
        if y0 <= sim.ground:
            rules.append(
                Rule(
                    ("initial", "position", 1),
                    f"at or below the ground (simulation.ground = {_g(sim.ground)} m): "
                    "the bird starts in the air",
                    f"above {_g(sim.ground)} m",
                    y0,
                )
            )
        for i, t in enumerate(self.targets):
            ty = t[1]
            if sim.dynamics == "planar" and len(t) == 3 and t[2] != 0.0:
                rules.append(
                    Rule(
                        ("targets", i),
                        f"Z = {_g(t[2])} m lies off the vertical plane, which a planar flight "
                        "never leaves",
                        '[X, Y] or [X, Y, 0], or simulation.dynamics = "6dof" for a target '
                        "to the side",
                        list(t),
                    )
                )
            if ty < sim.ground:
                rules.append(
                    Rule(
                        ("targets", i, 1),
                        f"below the ground (simulation.ground = {_g(sim.ground)} m): no "
                        "flight can reach it",
                        f"at least {_g(sim.ground)} m",
                        ty,
                    )
                )
        land = self.landing
        if land is not None and land.point is not None and c.search != "energy":
            rules.append(
                Rule(
                    ("landing", "point"),
                    "a landing point needs energy control: without the beat as a second "
                    f"control the bird (here control.model = {c.model!r}, search = "
                    f"{c.search!r}) cannot choose where its glide ends",
                    'control.model = "moment" with control.search = "energy", or no point '
                    "(land on the ground ahead)",
                )
            )
        elif land is not None and land.point is not None:
            ly = land.point[1]
            if land.perch and ly <= sim.ground:
                rules.append(
                    Rule(
                        ("landing", "point", 1),
                        f"a perch at or below the ground (simulation.ground = {_g(sim.ground)} m)",
                        f"above {_g(sim.ground)} m, or perch = false for a point on the ground",
                        ly,
                    )
                )
            elif not land.perch and ly != sim.ground:
                rules.append(
                    Rule(
                        ("landing", "point", 1),
                        f"a ground landing point must lie on the ground (simulation.ground = "
                        f"{_g(sim.ground)} m)",
                        f"{_g(sim.ground)} m, or perch = true for a point above the ground",
                        ly,
                    )
                )
        ini = self.initial
        if sim.dynamics == "planar" and self.bird.tail.twist != 0.0:
            rules.append(
                Rule(
                    ("bird", "tail", "twist"),
                    "a planar flight's tail is level: a twisted tail's lift leaves the plane",
                    '0, or simulation.dynamics = "6dof"',
                    self.bird.tail.twist,
                )
            )
        if self.control.lateral == "course" and self.control.search != "energy":
            rules.append(
                Rule(
                    ("control", "lateral"),
                    "course control turns the bird by its bank within energy control, which "
                    f"plans the course; here control.search = {self.control.search!r}",
                    '"bank" or "off", or control.search = "energy"',
                    self.control.lateral,
                )
            )
        if self.control.lateral == "circle":
            rules.extend(self._circle_rules())
        if self.control.lateral != "off" and (
            sim.dynamics == "planar" or self.control.model == "handcrafted"
        ):
            rules.append(
                Rule(
                    ("control", "lateral"),
                    "the bank servo rolls a free rigid body in 3-D: a planar flight has no roll "
                    "and the hand-crafted model's attitude is given",
                    '"off", or simulation.dynamics = "6dof" with the moment or sweep model',
                    self.control.lateral,
                )
            )
        if sim.dynamics == "planar" and self.asymmetry.any:
            rules.append(
                Rule(
                    ("asymmetry",),
                    "a planar flight has mirror wings: left and right cannot differ",
                    'no offsets, or simulation.dynamics = "6dof"',
                )
            )
        if sim.dynamics == "planar":
            for key in ("roll_angle", "yaw_angle", "sideslip_angle"):
                if getattr(ini, key) != 0.0:
                    rules.append(
                        Rule(
                            ("initial", key),
                            "a planar flight has no roll, yaw or sideslip",
                            '0, or simulation.dynamics = "6dof"',
                            getattr(ini, key),
                        )
                    )
        elif self.aero.model == "unsteady" and self.aero.added_mass:
            rules.append(
                Rule(
                    ("aero", "added_mass"),
                    "the unsteady model's added mass (O7 item 5) is planar only: its impulse "
                    "and the momentum exchange are not written for a body in 3-D (its lag "
                    "states, suction and separated flow are, per wing)",
                    'false in 3-D, or simulation.dynamics = "planar"',
                    self.aero.added_mass,
                )
            )
        if sim.dynamics == "6dof" and self.asymmetry.any:
            for key in ("feathering_root", "feathering_tip"):
                if getattr(self.beat, key) != 0.0:
                    rules.append(
                        Rule(
                            ("beat", key),
                            "the dynamic twist (O7 item 7) feathers both wings by the shared "
                            "beat's heave: with [asymmetry] offsets the wings beat differently",
                            "0, or no [asymmetry] offsets",
                            getattr(self.beat, key),
                        )
                    )
        if sim.min_altitude is not None and sim.min_altitude >= y0:
            rules.append(
                Rule(
                    ("simulation", "min_altitude"),
                    f"at or above the initial height (initial.position Y = {_g(y0)} m): the "
                    "flight would end at its first step",
                    f"below {_g(y0)} m",
                    sim.min_altitude,
                )
            )
        _raise(rules)
        return self

    def _circle_rules(self) -> list[Rule]:
        """What circling a thermal needs (core/circling.py): a thermal to circle, the moment
        model's pitch servo, and held wings (glide phases) whose polar it plans with."""
        c = self.control
        rules: list[Rule] = []
        n = len(self.wind.thermals)
        if c.circle_thermal >= n:
            rules.append(
                Rule(
                    ("control", "circle_thermal"),
                    f"there is no thermal {c.circle_thermal} to circle: wind.thermals lists {n}",
                    f"0 to {n - 1}, with [[wind.thermals]]" if n else "a [[wind.thermals]] entry",
                    c.circle_thermal,
                )
            )
        if c.model != "moment":
            rules.append(
                Rule(
                    ("control", "model"),
                    "circling holds the speed by the pitch servo of the moment model",
                    '"moment"',
                    c.model,
                )
            )
        for i, ph in enumerate(self.phases):
            if ph.mode != "glide":
                rules.append(
                    Rule(
                        ("phases", i, "mode"),
                        "circling flies on held wings: its circle is planned from the glide "
                        "pose's polar",
                        '"glide"',
                        ph.mode,
                    )
                )
        if self.targets:
            rules.append(
                Rule(
                    ("targets",),
                    "a circling bird follows its thermal, not targets",
                    "no targets",
                    [list(t) for t in self.targets],
                )
            )
        return rules

    @property
    def target_points(self) -> list[tuple[float, float, float]]:
        """Every target as (X, Y, Z) in m: a two-element target lies in the plane Z = 0."""
        return [
            (float(t[0]), float(t[1]), float(t[2]) if len(t) == 3 else 0.0) for t in self.targets
        ]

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
