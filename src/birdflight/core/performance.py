"""Flight performance from the trimmed model: the glide polar and the flapping power curve,
Pennycuick's allometric and power-curve formulas to compare them with, and the tunnel's reduced
frequency and Strouhal number (docs/performance.md).

Every force here comes from the flight kernel's public ``kernel.pack_given`` and
``kernel.march_held`` (cycle means over one wingbeat of a bird held at a fixed speed and
attitude, as in ``core/tunnel.py`` and ``core/energy.py``'s trim table), so the figures follow
whichever aerodynamic model the scenario selects.

Steady glide (wings held in the glide pose): at airspeed V the air-path angle gamma (< 0 when
descending) and the angle of attack alpha = body angle - gamma satisfy, in the flight-path frame
of Eqs 1-2,
    T(V, alpha) = W sin(gamma),   N(V, alpha) = W cos(gamma),
so the resultant hypot(T, N) equals the weight and gamma = atan2(T, N).  The sink rate is
-V sin(gamma), the glide ratio L/D = N / -T = cot(-gamma).

Level flapping flight: the effort e (energy control's amplitude scale, 0 the held pose, 1 the
scenario's full beat) and alpha such that the beat-mean N = W and the beat-mean T = 0; the
mechanical power is the beat-mean aerodynamic power (kernel diagnostic ``D_POWER``) there.
Speeds where no e in [0, 1] gives such a trim are reported as such, never extrapolated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import kernel as K
from .params import Phase, Scenario

#: Samples of one wingbeat for each beat mean (the trim table's 24, core/energy.py, doubled:
#: the power curve is a headline figure, and its means change by < 0.1 % beyond this).
BEAT_SAMPLES = 48
#: Samples of a glide: the held wing's loads do not change in time, but a few samples over a
#: beat period cost little and keep the means right for a model whose loads would.
GLIDE_SAMPLES = 4
#: Angles of attack searched, rad: from well below zero lift to beyond any stall.
ALPHA_LO, ALPHA_HI = math.radians(-10.0), math.radians(35.0)
#: Speeds of the polar and the power curve, as multiples of the stall speed (energy.stall_speed):
#: the trim table's 0.6 to 3.6, on a finer grid.
SPEED_SPAN = (0.6, 3.6)
N_SPEEDS = 91
#: Relative force residual (of the weight) a trim must meet.
TRIM_TOL = 1e-6
#: The glide angle's band for "about the minimum glide angle": within 1 deg of it (the brief's
#: reading of Tucker & Heine 1990's "minimum of 5 deg between 8.0 and 14.7 m/s").
FLAT_BAND = math.radians(1.0)


# --------------------------------------------------------------------------------------------
# Pennycuick's formulas
# --------------------------------------------------------------------------------------------


def pennycuick_frequency(mass: float, span: float, area: float, rho: float, g: float) -> float:
    """Wingbeat frequency (Hz) of Pennycuick 1996 (J. Exp. Biol. 199: 1613), fitted to 47
    species with no coefficient: f = m^(3/8) g^(1/2) b^(-23/24) S^(-1/3) rho^(-3/8).

    ``mass`` kg, ``span`` m, ``area`` m^2 (both wings), ``rho`` kg/m^3, ``g`` m/s^2.
    """
    return (
        mass ** (3.0 / 8.0)
        * math.sqrt(g)
        * span ** (-23.0 / 24.0)
        * area ** (-1.0 / 3.0)
        * rho ** (-3.0 / 8.0)
    )


#: Pennycuick 1989 (Bird Flight Performance: A Practical Calculation Manual, Oxford UP), the
#: constants of his power-curve method.  Induced power factor k (1.2), body frontal area
#: S_b = 0.00813 m^0.666 (m^2, m in kg; from frozen bodies of non-passerines), profile power
#: ratio X1 / AR with X1 = 8.4.  Body drag coefficient: 0.4 in the 1989 manual, 0.1 in
#: Pennycuick 2008 (Modelling the Flying Bird, Academic Press) after the wind-tunnel
#: measurements of Pennycuick, Klaassen, Kvist & Lindstrom 1996.
PENNYCUICK_K = 1.2
PENNYCUICK_SB_COEF, PENNYCUICK_SB_EXP = 0.00813, 0.666
PENNYCUICK_X1 = 8.4
PENNYCUICK_CDB_1989, PENNYCUICK_CDB_2008 = 0.4, 0.1


@dataclass(frozen=True)
class PennycuickCurve:
    """Pennycuick's mechanical power curve P(V) = P_ind + P_par + P_pro of one bird."""

    mass: float  # kg
    span: float  # m
    area: float  # m^2
    rho: float  # kg/m^3
    g: float  # m/s^2
    body_drag_coefficient: float
    body_area: float  # m^2
    k: float = PENNYCUICK_K
    x1: float = PENNYCUICK_X1

    @property
    def weight(self) -> float:
        return self.mass * self.g

    @property
    def aspect_ratio(self) -> float:
        return self.span**2 / self.area

    @property
    def v_mp(self) -> float:
        """Minimum-power speed (m/s): V_mp = 0.807 k^(1/4) (m g)^(1/2) / (rho^(1/2) b^(1/2)
        (S_b C_Db)^(1/4)), the least of P_ind + P_par (the profile power is constant)."""
        a = self.body_area * self.body_drag_coefficient
        return (
            0.807
            * self.k**0.25
            * math.sqrt(self.weight)
            / (math.sqrt(self.rho) * math.sqrt(self.span) * a**0.25)
        )

    @property
    def p_am(self) -> float:
        """Absolute minimum power (W): 1.05 k^(3/4) (m g)^(3/2) (S_b C_Db)^(1/4) /
        (rho^(1/2) b^(3/2)), the least of P_ind + P_par."""
        a = self.body_area * self.body_drag_coefficient
        return (
            1.05
            * self.k**0.75
            * self.weight**1.5
            * a**0.25
            / (math.sqrt(self.rho) * self.span**1.5)
        )

    @property
    def p_pro(self) -> float:
        """Profile power (W), constant over speed: (X1 / AR) P_am."""
        return self.x1 / self.aspect_ratio * self.p_am

    def power(self, v: np.ndarray | float) -> np.ndarray:
        """Mechanical power (W) at airspeed ``v`` (m/s): induced 2 k W^2 / (V pi b^2 rho),
        parasite rho V^3 S_b C_Db / 2, profile P_pro."""
        v = np.asarray(v, dtype=float)
        induced = 2.0 * self.k * self.weight**2 / (v * math.pi * self.span**2 * self.rho)
        parasite = 0.5 * self.rho * v**3 * self.body_area * self.body_drag_coefficient
        return induced + parasite + self.p_pro

    @property
    def v_mr(self) -> float:
        """Maximum-range speed (m/s): the tangent from the origin to P(V), i.e. the least of
        P / V; with P = A/V + B V^3 + C it is the root of 2 B V^4 - C V - 2 A = 0."""
        a = 2.0 * self.k * self.weight**2 / (math.pi * self.span**2 * self.rho)
        b = 0.5 * self.rho * self.body_area * self.body_drag_coefficient
        c = self.p_pro
        lo, hi = self.v_mp, 3.0 * self.v_mp  # f(lo) < 0 (V_mp^4 = A / 3B) and f(hi) > 0
        f = lambda v: 2 * b * v**4 - c * v - 2 * a  # noqa: E731
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
        return 0.5 * (lo + hi)


def pennycuick_curve(
    mass: float,
    span: float,
    area: float,
    rho: float,
    g: float,
    body_drag_coefficient: float = PENNYCUICK_CDB_2008,
) -> PennycuickCurve:
    """Pennycuick's power curve of a bird of ``mass`` kg, ``span`` m and wing ``area`` m^2 with
    his allometric body frontal area."""
    return PennycuickCurve(
        mass=mass,
        span=span,
        area=area,
        rho=rho,
        g=g,
        body_drag_coefficient=body_drag_coefficient,
        body_area=PENNYCUICK_SB_COEF * mass**PENNYCUICK_SB_EXP,
    )


def zero_lift_drag_area(scn: Scenario) -> float:
    """The bird's drag area at zero lift (m^2): the wing's profile drag coefficient on its area,
    the body's drag coefficient on its frontal area (as ``kernel.pack_given`` takes it) and the tail's
    profile drag on its planform, each only when the scenario has it."""
    a, b = scn.aero, scn.bird
    frontal = math.pi * b.body.half_width * 0.5 * (b.body.top + b.body.bottom)
    body = a.body_drag_coefficient * frontal if a.body_drag else 0.0
    tail = b.tail.profile_drag * b.tail.area if b.tail.enabled else 0.0
    return a.profile_drag * scn.wing.area + body + tail


def drag_area_curve(scn: Scenario) -> PennycuickCurve:
    """Pennycuick's curve with the model's own drag: induced factor 1 / e (the model's
    CL^2 / (pi e AR) per section), the whole zero-lift drag area of ``zero_lift_drag_area`` as
    parasite drag (so the wing's profile power grows as V^3, as the model's does) and no
    constant profile power.  It isolates how much of the model's departure from Pennycuick's
    speeds comes from that one choice (docs/performance.md)."""
    atm = scn.atmosphere
    return PennycuickCurve(
        mass=scn.bird.mass,
        span=bird_span(scn),
        area=scn.wing.area,
        rho=atm.sea_level_density,
        g=atm.gravity,
        body_drag_coefficient=1.0,
        body_area=zero_lift_drag_area(scn),
        k=1.0 / scn.aero.span_efficiency if scn.aero.induced_drag else 1.0,
        x1=0.0,
    )


def bird_span(scn: Scenario) -> float:
    """Tip-to-tip span of the scenario's bird, wings straight out (m): the span its aspect
    ratio is taken on (``Scenario.aspect_ratio``)."""
    return math.sqrt(scn.aspect_ratio * scn.wing.area)


def tangent_speed(speeds: np.ndarray, power: np.ndarray) -> tuple[float, float, bool]:
    """The tangent from the origin to a tabulated P(V): the speed of least P / V and the power
    there, refined by a parabola through the three samples around the least; the flag is True
    when the least lies at an end of the table (the tangent point may lie beyond it)."""
    return _least(speeds, power / speeds, power)


def _least(x: np.ndarray, y: np.ndarray, p: np.ndarray) -> tuple[float, float, bool]:
    """The x of least y (parabola through the three samples around it), p interpolated there,
    and whether the least is at an end of the samples."""
    i = int(np.argmin(y))
    if 0 < i < len(x) - 1:
        a, b, _ = np.polyfit(x[i - 1 : i + 2], y[i - 1 : i + 2], 2)
        if a > 0:
            xm = float(min(max(-b / (2 * a), x[i - 1]), x[i + 1]))
            return xm, float(np.interp(xm, x, p)), False
    return float(x[i]), float(p[i]), True


# --------------------------------------------------------------------------------------------
# Cycle means from the kernel
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Held:
    """A scenario packed for holding the bird in a steady freestream."""

    km: K.KernelModel
    period: float
    heading: float
    sweep_init: float
    height: float
    weight: float


def _held(scn: Scenario, phase: Phase, energy: bool) -> _Held:
    """The bird with ``phase`` held for ever, still air, the moment model's servo (the body
    angle is the state's); ``energy`` turns on energy control so the state's effort scales the
    beat."""
    held = scn.model_copy(
        update={
            "phases": [phase],
            "control": scn.control.model_copy(
                update={
                    "model": "moment",
                    "search": "energy" if energy else "line",
                    "body_angle": [(0.0, 0.0)],
                }
            ),
            "wind": scn.wind.calm(),
        }
    )
    return _Held(
        km=K.pack_given(held),  # the moment model: nothing to derive
        period=1.0 / scn.beat.frequency,
        heading=float(scn.initial.heading),
        sweep_init=scn.beat.sweep_secondaries_init,
        height=0.0,  # sea level: the figures are quoted at the scenario's sea-level density
        weight=scn.bird.mass * scn.atmosphere.gravity,
    )


def _means(
    h: _Held,
    speed: np.ndarray,
    alpha: np.ndarray,
    effort: np.ndarray,
    samples: int,
    climb: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Beat means of thrust, normal force (N) and aerodynamic power (W) of the bird at
    ``speed`` (m/s), angle of attack ``alpha`` (rad) and ``effort``, arrays of one shape;
    the freestream along ``climb`` (rad, default level), the body at climb + alpha."""
    shape = np.broadcast(speed, alpha, effort).shape
    v, a, e = (np.broadcast_to(x, shape).ravel() for x in (speed, alpha, effort))
    c = np.zeros_like(v) if climb is None else np.broadcast_to(climb, shape).ravel()
    n = v.size
    states = np.zeros((n, K.N_STATE))
    states[:, K.S_Y] = h.height
    states[:, K.S_VX] = h.heading * v * np.cos(c)
    states[:, K.S_VY] = v * np.sin(c)
    states[:, K.S_TH] = c + a
    states[:, K.S_ZC] = h.sweep_init
    states[:, K.S_EFF] = e
    out = np.zeros((n, samples, K.N_DIAG))
    # The beat at ``samples`` instants, the unsteady model's lag states settled over two beats
    # first (kernel.march_held; the quasi-steady loads need no settling).
    K.march_held(*h.km, states, states[:, K.S_TH].copy(), h.period / samples, 2 * samples, out)
    mean = lambda col: out[:, :, col].mean(axis=1).reshape(shape)  # noqa: E731
    return mean(K.D_THRUST), mean(K.D_NORMAL), mean(K.D_POWER)


def _speeds(scn: Scenario) -> np.ndarray:
    from .energy import stall_speed

    v_s = stall_speed(scn)
    return np.linspace(SPEED_SPAN[0] * v_s, SPEED_SPAN[1] * v_s, N_SPEEDS)


def _glide_phase(scn: Scenario) -> tuple[Phase, str]:
    """The pose the bird glides in: the scenario's first glide phase, else its first flap
    phase's held pose (what the wing holds when it does not beat), with that phase's profile
    drag; and a phrase saying which."""
    source = next(
        ((ph, f"the pose of phase {i + 1} (glide)") for i, ph in enumerate(scn.phases)
         if ph.mode == "glide"),
        (_flap_phase(scn), "the beat's held pose (no glide phase)"),
    )  # fmt: skip
    ph, what = source
    held = Phase(
        start=0.0,
        mode="glide",
        blend=0.0,
        pose=ph.resolved_pose(),
        profile_drag=ph.resolved_profile_drag(scn.aero.profile_drag),
    )
    return held, what


def _flap_phase(scn: Scenario) -> Phase:
    """The first flap phase (the beat and its held pose), else a default flap phase."""
    for ph in scn.phases:
        if ph.mode == "flap":
            return Phase(
                start=0.0,
                mode="flap",
                blend=0.0,
                pose=ph.resolved_pose(),
                profile_drag=ph.resolved_profile_drag(scn.aero.profile_drag),
            )
    return Phase(start=0.0, mode="flap", blend=0.0)


# --------------------------------------------------------------------------------------------
# Glide polar
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GlidePolar:
    """Steady glides over airspeed; NaN where the held wing cannot carry the weight."""

    speed: np.ndarray  # (n,) m/s
    alpha: np.ndarray  # (n,) rad, body angle - path angle
    path_angle: np.ndarray  # (n,) rad, gamma (< 0 descending)
    thrust: np.ndarray  # (n,) N, beat-mean thrust at the trim (= W sin gamma)
    normal: np.ndarray  # (n,) N (= W cos gamma)
    weight: float  # N
    pose: str  # which pose the bird glides in
    #: Largest |T - W sin(gamma)|, |N - W cos(gamma)| over the polar, re-evaluated with the
    #: freestream along the glide path itself, relative to the weight.
    residual: float

    @property
    def ok(self) -> np.ndarray:
        return np.isfinite(self.path_angle)

    @property
    def body_angle(self) -> np.ndarray:
        return self.path_angle + self.alpha

    @property
    def sink(self) -> np.ndarray:
        """Sink rate -V sin(gamma), m/s (positive down)."""
        return -self.speed * np.sin(self.path_angle)

    @property
    def glide_ratio(self) -> np.ndarray:
        """L/D = N / -T (= cot(-gamma))."""
        return self.normal / -self.thrust

    def best_glide(self) -> tuple[float, float, bool]:
        """(best L/D, its speed m/s, whether it lies at an end of the polar)."""
        ok = self.ok
        v, r = self.speed[ok], self.glide_ratio[ok]
        x, y, edge = _least(v, -r, r)
        return y, x, edge

    def min_sink(self) -> tuple[float, float, bool]:
        """(least sink rate m/s, its speed m/s, whether it lies at an end of the polar)."""
        ok = self.ok
        v, s = self.speed[ok], self.sink[ok]
        x, y, edge = _least(v, s, s)
        return y, x, edge

    def flat_range(self, band: float = FLAT_BAND) -> tuple[float, float]:
        """Speeds (m/s) between which the glide angle is within ``band`` (rad) of its least
        (linear interpolation between the polar's samples)."""
        ok = self.ok
        v, ang = self.speed[ok], -self.path_angle[ok]
        i = int(np.argmin(ang))
        limit = ang[i] + band
        lo = i
        while lo > 0 and ang[lo - 1] <= limit:
            lo -= 1
        hi = i
        while hi < len(v) - 1 and ang[hi + 1] <= limit:
            hi += 1
        v_lo = float(v[lo])
        if lo > 0:
            v_lo = float(np.interp(limit, [ang[lo], ang[lo - 1]], [v[lo], v[lo - 1]]))
        v_hi = float(v[hi])
        if hi < len(v) - 1:
            v_hi = float(np.interp(limit, [ang[hi], ang[hi + 1]], [v[hi], v[hi + 1]]))
        return v_lo, v_hi


def glide_polar(scn: Scenario, speeds: np.ndarray | None = None) -> GlidePolar:
    """The steady glide at each of ``speeds`` (m/s; default 0.6 to 3.6 stall speeds): the
    lowest angle of attack above zero lift, up to the highest-lift one, at which the resultant
    of the held wing's force equals the weight (bisection), and the path angle it gives."""
    phase, pose = _glide_phase(scn)
    h = _held(scn, phase, energy=False)
    v = _speeds(scn) if speeds is None else np.asarray(speeds, dtype=float)
    w = h.weight
    grid = np.linspace(ALPHA_LO, ALPHA_HI, 181)
    th, no, _ = _means(h, v[:, None], grid[None, :], np.zeros(1), GLIDE_SAMPLES)
    res = np.hypot(th, no)
    nv = len(v)
    lo, hi = np.full(nv, np.nan), np.full(nv, np.nan)
    for i in range(nv):
        top = int(np.argmax(no[i]))
        start = int(np.argmin(np.abs(no[i, : top + 1])))  # zero lift (nearest sample)
        up = np.flatnonzero((res[i, start:top] < w) & (res[i, start + 1 : top + 1] >= w))
        if up.size:
            j = start + int(up[0])
            lo[i], hi[i] = grid[j], grid[j + 1]
    ok = np.isfinite(lo)
    alpha = np.full(nv, np.nan)
    if ok.any():
        a_lo, a_hi, vv = lo[ok], hi[ok], v[ok]
        for _ in range(40):  # bisection on hypot(T, N) - W, rising over each bracket
            mid = 0.5 * (a_lo + a_hi)
            t_m, n_m, _ = _means(h, vv, mid, np.zeros(1), GLIDE_SAMPLES)
            above = np.hypot(t_m, n_m) >= w
            a_hi = np.where(above, mid, a_hi)
            a_lo = np.where(above, a_lo, mid)
        alpha[ok] = 0.5 * (a_lo + a_hi)
    thrust, normal = np.full(nv, np.nan), np.full(nv, np.nan)
    gamma = np.full(nv, np.nan)
    residual = 0.0
    if ok.any():
        t_o, n_o, _ = _means(h, v[ok], alpha[ok], np.zeros(1), GLIDE_SAMPLES)
        g = np.arctan2(t_o, n_o)
        # The check: fly the glide itself (freestream along gamma, body at gamma + alpha).
        t_c, n_c, _ = _means(h, v[ok], alpha[ok], np.zeros(1), GLIDE_SAMPLES, climb=g)
        residual = float(
            max(np.abs(t_c - w * np.sin(g)).max(), np.abs(n_c - w * np.cos(g)).max()) / w
        )
        thrust[ok], normal[ok], gamma[ok] = t_c, n_c, g
    return GlidePolar(
        speed=v,
        alpha=alpha,
        path_angle=gamma,
        thrust=thrust,
        normal=normal,
        weight=w,
        pose=pose,
        residual=residual,
    )


def best_force_ratio(scn: Scenario, speed: float) -> float:
    """The largest N / -T of the held glide wing at ``speed`` over the angle of attack, with
    no balance of forces asked: the wing-and-body polar's own best L/D, a cross-check of the
    glide polar's (the model's forces scale with V^2, so it is the same at any speed)."""
    phase, _ = _glide_phase(scn)
    h = _held(scn, phase, energy=False)
    grid = np.linspace(math.radians(-4.0), ALPHA_HI, 1000)
    th, no, _ = _means(h, np.full(1, speed), grid, np.zeros(1), GLIDE_SAMPLES)
    drag = -th
    ratio = np.where(drag > 0, no / np.where(drag > 0, drag, 1.0), -np.inf)
    return float(ratio.max())


# --------------------------------------------------------------------------------------------
# Power curve
# --------------------------------------------------------------------------------------------

TRIM, NO_LIFT, NO_THRUST, NOT_CONVERGED = "trim", "no lift", "no thrust", "not converged"


@dataclass(frozen=True)
class PowerCurve:
    """Level flapping flight over airspeed: the trim (alpha, effort) and the beat-mean
    mechanical power; NaN and a status other than ``"trim"`` where none exists."""

    speed: np.ndarray  # (n,) m/s
    alpha: np.ndarray  # (n,) rad (= body angle in level flight)
    effort: np.ndarray  # (n,) 0-1
    power: np.ndarray  # (n,) W
    status: tuple[str, ...]  # (n,) TRIM, NO_LIFT (the full beat's lift cannot carry the
    # weight), NO_THRUST (the full beat cannot overcome the drag), NOT_CONVERGED
    weight: float
    residual: float  # largest |N - W|, |T| over the trims / W

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == TRIM for s in self.status], dtype=bool)

    def trim_range(self) -> tuple[float, float] | None:
        """Least and greatest trimmed speed (m/s), None when none."""
        ok = self.ok
        if not ok.any():
            return None
        return float(self.speed[ok].min()), float(self.speed[ok].max())

    def _runs(self) -> tuple[np.ndarray, np.ndarray]:
        """The longest run of consecutive trimmed speeds (the curve the speeds are read from)."""
        ok = self.ok
        best, cur, start = (0, 0), 0, 0
        for i, flag in enumerate(ok):
            if flag:
                if cur == 0:
                    start = i
                cur += 1
                if cur > best[1] - best[0]:
                    best = (start, i + 1)
            else:
                cur = 0
        return self.speed[best[0] : best[1]], self.power[best[0] : best[1]]

    def min_power(self) -> tuple[float, float, bool] | None:
        """(V_mp m/s, its power W, whether it lies at an end of the trimmed range)."""
        v, p = self._runs()
        if len(v) == 0:
            return None
        return _least(v, p, p)

    def max_range(self) -> tuple[float, float, bool] | None:
        """(V_mr m/s, its power W, whether it lies at an end): the tangent from the origin."""
        v, p = self._runs()
        if len(v) == 0:
            return None
        return tangent_speed(v, p)


def power_curve(scn: Scenario, speeds: np.ndarray | None = None) -> PowerCurve:
    """Level flapping trims at each of ``speeds`` (m/s; default 0.6 to 3.6 stall speeds).

    A grid over angle of attack and effort gives each speed's first guess (for each effort,
    the angle on the rising branch of the beat-mean normal force where it equals the weight;
    then the effort where the thrust there crosses zero), and Newton's method on both
    unknowns, with the kernel's forces, refines it to ``TRIM_TOL``."""
    h = _held(scn, _flap_phase(scn), energy=True)
    v = _speeds(scn) if speeds is None else np.asarray(speeds, dtype=float)
    w = h.weight
    nv = len(v)
    alphas = np.radians(np.arange(-10.0, 35.1, 1.0))
    efforts = np.linspace(0.0, 1.0, 11)
    th, no, _ = _means(
        h, v[:, None, None], alphas[None, :, None], efforts[None, None, :], BEAT_SAMPLES // 2
    )
    status = [NO_LIFT] * nv
    a0, e0 = np.full(nv, np.nan), np.full(nv, np.nan)
    for i in range(nv):
        a_col, t_col = np.full(len(efforts), np.nan), np.full(len(efforts), np.nan)
        for k in range(len(efforts)):
            n_k = no[i, :, k]
            top = int(np.argmax(n_k))
            up = np.flatnonzero((n_k[:top] < w) & (n_k[1 : top + 1] >= w))
            if up.size:
                j = int(up[-1])
                u = (w - n_k[j]) / (n_k[j + 1] - n_k[j])
                a_col[k] = alphas[j] + u * (alphas[j + 1] - alphas[j])
                t_col[k] = th[i, j, k] + u * (th[i, j + 1, k] - th[i, j, k])
        if not np.isfinite(a_col[-1]):
            continue  # the full beat cannot carry the weight
        status[i] = NO_THRUST
        if t_col[-1] < 0.0:
            continue
        fin = np.isfinite(t_col)
        cross = np.flatnonzero(fin[:-1] & fin[1:] & (t_col[:-1] < 0) & (t_col[1:] >= 0))
        if cross.size:
            k = int(cross[-1])
            u = -t_col[k] / (t_col[k + 1] - t_col[k])
            e0[i] = efforts[k] + u * (efforts[k + 1] - efforts[k])
            a0[i] = a_col[k] + u * (a_col[k + 1] - a_col[k])
        else:  # thrust >= 0 at every effort that carries the weight: start from the least
            k = int(np.flatnonzero(fin)[0])
            e0[i], a0[i] = efforts[k], a_col[k]
        status[i] = NOT_CONVERGED
    alpha, effort = a0.copy(), e0.copy()
    live = np.isfinite(alpha)
    da, de = 1e-5, 1e-5
    for _ in range(12):
        idx = np.flatnonzero(live)
        if idx.size == 0:
            break
        va, aa, ea = v[idx], alpha[idx], effort[idx]
        t0, n0, _ = _means(h, va, aa, ea, BEAT_SAMPLES)
        ta, na, _ = _means(h, va, aa + da, ea, BEAT_SAMPLES)
        te, ne, _ = _means(h, va, aa, ea + de, BEAT_SAMPLES)
        r1, r2 = n0 - w, t0
        j11, j12 = (na - n0) / da, (ne - n0) / de
        j21, j22 = (ta - t0) / da, (te - t0) / de
        det = j11 * j22 - j12 * j21
        with np.errstate(divide="ignore", invalid="ignore"):
            step_a = (j22 * r1 - j12 * r2) / det
            step_e = (-j21 * r1 + j11 * r2) / det
        alpha[idx] = aa - step_a
        effort[idx] = ea - step_e
        bad = ~np.isfinite(alpha[idx]) | ~np.isfinite(effort[idx])
        live[idx[bad]] = False
    power = np.full(nv, np.nan)
    residual = 0.0
    idx = np.flatnonzero(np.isfinite(alpha) & np.isfinite(effort))
    if idx.size:
        t_f, n_f, p_f = _means(h, v[idx], alpha[idx], effort[idx], BEAT_SAMPLES)
        err = np.maximum(np.abs(n_f - w), np.abs(t_f)) / w
        inside = (effort[idx] >= -1e-9) & (effort[idx] <= 1.0 + 1e-9)
        inside &= (alpha[idx] >= ALPHA_LO) & (alpha[idx] <= ALPHA_HI)
        for m, i in enumerate(idx.tolist()):
            if err[m] <= TRIM_TOL and inside[m]:
                status[i] = TRIM
                power[i] = p_f[m]
            elif not inside[m] and effort[i] > 1.0:
                status[i] = NO_THRUST
            else:
                status[i] = NOT_CONVERGED
        good = np.array([status[i] == TRIM for i in idx])
        if good.any():
            residual = float(err[good].max())
    bad = np.array([s != TRIM for s in status])
    alpha[bad], effort[bad] = np.nan, np.nan
    return PowerCurve(
        speed=v,
        alpha=alpha,
        effort=effort,
        power=power,
        status=tuple(status),
        weight=w,
        residual=residual,
    )


# --------------------------------------------------------------------------------------------
# All of it
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Performance:
    """The glide polar, the power curve and the literature's formulas for one scenario."""

    name: str
    glide: GlidePolar
    power: PowerCurve
    pennycuick: PennycuickCurve  # with the 2008 body drag coefficient
    pennycuick_1989: PennycuickCurve  # with the 1989 one
    drag_area: PennycuickCurve  # Pennycuick's formulas with the model's own drag
    frequency: float  # Hz, the scenario's
    frequency_pennycuick: float  # Hz, Pennycuick 1996
    span: float  # m
    area: float  # m^2
    rho: float
    extra: dict = field(default_factory=dict)

    def headline(self) -> dict[str, float | bool | str | None]:
        """The figures the CLI prints and docs/performance.md tabulates (SI, radians)."""
        ld, v_ld, ld_edge = self.glide.best_glide()
        sink, v_sink, sink_edge = self.glide.min_sink()
        v_lo, v_hi = self.glide.flat_range()
        ok = self.glide.ok
        out: dict[str, float | bool | str | None] = {
            "glide_pose": self.glide.pose,
            "best_glide_ratio": ld,
            "best_glide_speed_mps": v_ld,
            "best_glide_at_edge": ld_edge,
            "min_glide_angle_rad": float(np.min(-self.glide.path_angle[ok])),
            "min_sink_mps": sink,
            "min_sink_speed_mps": v_sink,
            "min_sink_at_edge": sink_edge,
            "flat_glide_from_mps": v_lo,
            "flat_glide_to_mps": v_hi,
            "least_glide_speed_mps": float(self.glide.speed[ok].min()),
            "glide_residual": self.glide.residual,
        }
        rng = self.power.trim_range()
        mp, mr = self.power.min_power(), self.power.max_range()
        out.update(
            {
                "level_from_mps": rng[0] if rng else None,
                "level_to_mps": rng[1] if rng else None,
                "v_mp_mps": mp[0] if mp else None,
                "p_mp_W": mp[1] if mp else None,
                "v_mp_at_edge": mp[2] if mp else None,
                "v_mr_mps": mr[0] if mr else None,
                "p_mr_W": mr[1] if mr else None,
                "v_mr_at_edge": mr[2] if mr else None,
                "trim_residual": self.power.residual,
                "pennycuick_v_mp_mps": self.pennycuick.v_mp,
                "pennycuick_v_mr_mps": self.pennycuick.v_mr,
                "pennycuick_p_mp_W": float(self.pennycuick.power(self.pennycuick.v_mp)),
                "pennycuick_1989_v_mp_mps": self.pennycuick_1989.v_mp,
                "pennycuick_1989_v_mr_mps": self.pennycuick_1989.v_mr,
                "drag_area_m2": self.drag_area.body_area,
                "drag_area_v_mp_mps": self.drag_area.v_mp,
                "drag_area_v_mr_mps": self.drag_area.v_mr,
                "frequency_Hz": self.frequency,
                "pennycuick_frequency_Hz": self.frequency_pennycuick,
            }
        )
        return out


class UnflyableBirdError(ValueError):
    """The bird neither glides nor holds level flight at any speed searched."""


_CACHE: dict[str, Performance] = {}


def _key(scn: Scenario) -> str:
    parts = (scn.bird, scn.wing, scn.aero, scn.beat, scn.atmosphere, *scn.phases)
    return "|".join(p.model_dump_json() for p in parts) + f"|{scn.initial.heading}"


def performance(scn: Scenario) -> Performance:
    """Glide polar, power curve and Pennycuick's figures of the scenario's bird (cached per
    bird, wing, aerodynamics, beat, air and phases)."""
    key = _key(scn)
    if key in _CACHE:
        return _CACHE[key]
    glide = glide_polar(scn)
    if not glide.ok.any():
        raise UnflyableBirdError(
            f"the held wing cannot carry the weight of {glide.weight:.3g} N at any speed from "
            f"{glide.speed[0]:.3g} to {glide.speed[-1]:.3g} m/s, so the bird has no steady "
            "glide; enlarge the wing or lighten bird.mass"
        )
    curve = power_curve(scn)
    if not curve.ok.any():
        counts = {s: curve.status.count(s) for s in (NO_LIFT, NO_THRUST, NOT_CONVERGED)}
        why = ", ".join(f"{n} speeds {s}" for s, n in counts.items() if n)
        raise UnflyableBirdError(
            f"the bird holds level flapping flight at no speed from {curve.speed[0]:.3g} to "
            f"{curve.speed[-1]:.3g} m/s with the full beat ({why}: 'no lift' means the beat "
            f"cannot carry the weight of {curve.weight:.3g} N, 'no thrust' that it cannot "
            "overcome the drag); beat harder or faster, enlarge the wing or lighten bird.mass"
        )
    atm = scn.atmosphere
    rho, g = atm.sea_level_density, atm.gravity
    span, area = bird_span(scn), scn.wing.area
    m = scn.bird.mass
    perf = Performance(
        name=scn.name,
        glide=glide,
        power=curve,
        pennycuick=pennycuick_curve(m, span, area, rho, g, PENNYCUICK_CDB_2008),
        pennycuick_1989=pennycuick_curve(m, span, area, rho, g, PENNYCUICK_CDB_1989),
        drag_area=drag_area_curve(scn),
        frequency=scn.beat.frequency,
        frequency_pennycuick=pennycuick_frequency(m, span, area, rho, g),
        span=span,
        area=area,
        rho=rho,
    )
    if len(_CACHE) >= 8:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = perf
    return perf


# --------------------------------------------------------------------------------------------
# Tunnel: reduced frequency and Strouhal number
# --------------------------------------------------------------------------------------------


def reduced_frequency(scn: Scenario, speed: float) -> float:
    """k = pi f c_mean / U: the beat's angular frequency times the half mean chord over the
    freestream speed (the half-chord reduced frequency of Theodorsen 1935)."""
    return math.pi * scn.beat.frequency * scn.wing.mean_chord / speed


def tip_excursion(scn: Scenario, angles: np.ndarray, body_angle: float, climb: float) -> float:
    """Peak-to-peak excursion (m) of the wing tip normal to the freestream over the sampled
    beat.  ``angles`` (n, 6) are dihedral s/p, sweep s/p, twist s/p (rad, as the tunnel
    records them); the tip's height above the shoulder in the body frame follows from the span
    directions of core/geometry.py (e_y = cos(zeta) sin(beta), e_x = -sin(zeta))."""
    w = scn.wing
    bs, bp, zs, zp = angles[:, 0], angles[:, 1], angles[:, 2], angles[:, 3]
    ws, wp = w.semispan_secondaries, w.semispan_primaries
    x = -(ws * np.sin(zs) + wp * np.sin(zp))
    y = ws * np.cos(zs) * np.sin(bs) + wp * np.cos(zp) * np.sin(bp)
    geo = body_angle - climb  # body axis vs the freestream
    normal = x * math.sin(geo) + y * math.cos(geo)
    return float(normal.max() - normal.min())


def strouhal(scn: Scenario, speed: float, excursion: float) -> float:
    """St = f A / U with A the peak-to-peak tip excursion (m) normal to the freestream."""
    return scn.beat.frequency * excursion / speed
