"""The bird's flight envelope, and whether a course lies inside it (docs/model.md, "Flight
envelope").

Everything here is read off the bird's trim table (``energy.trim_table``: beat-mean thrust,
normal force and power over speed, angle of attack and flapping effort, from the flight kernel
itself), in the flight-path frame of Eqs 1-2 with the beat averaged out:

    m V' = T - W sin(gamma),        m V gamma' = N - W cos(gamma).

* **Steady path angles.**  With V' = 0 and gamma' = 0 the bird holds its speed on a straight
  path where T(V, W cos gamma) = W sin gamma; the thrust depends on gamma through the normal
  force it must give, so the equation is solved as it stands (bisection), not with cos = 1.
  With the largest thrust of any effort this is the steepest sustained climb, with the glide
  pose (effort 0) the glide angle, with the full brake (effort -1) the steepest descent that
  does not gain speed.
* **Pull-up and push-over radius.**  With gamma' = V / R, R = m V^2 / (N_max - W cos gamma)
  from the largest beat-mean normal force of the table at that speed, and
  m V^2 / (W cos gamma - N_min) from the smallest; turning the path by delta takes R |delta|.
* **Courses.**  Each leg is planned as the energy controller would fly it: straight on for the
  loop's own delay, the tightest arc toward the target, then straight to it (a Dubins path in
  the vertical plane).  Along that path the speed follows the controller's speed loop (thrust
  asked to bring the speed to the cruise speed over the phugoid time sqrt(2) V / g, within
  what the efforts give).  A climb steeper than the sustained one spends speed (a zoom climb)
  down to the controller's floor speed, 1.1 x the least level speed; a descent steeper than the
  braked one gains speed up to the controller's top speed.  A leg is out of reach when the
  speed would leave that band, when the target lies inside the tightest turn, behind the bird,
  or beyond the end of the flight.

This is a model of what the controller can do, not a flight: it assumes the first phase's
flapping bird throughout, still air, and the turn radius at the speed the leg starts with.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .energy import (
    PLAN_MARGIN,
    CoursePlan,
    EnergyControl,
    TrimTable,
    climb_paid,
    needed_speed,
    phugoid_time,
    speed_priority,
)
from .memo import Recent
from .params import Scenario
from .sweep_attitude import energy_control

if TYPE_CHECKING:  # spiral.py is imported where it is used (it needs energy's tables)
    from .spiral import SpiralCourse

#: Largest step of the path integration along a leg, m (a tenth of the eagle's tightest turn
#: radius; halving it changes no verdict of the tests).
STEP = 0.5
#: Grid of the steady path-angle search, rad: 5 deg apart, then bisection in the bracket.
_ANGLES = np.radians(np.arange(-90.0, 90.1, 5.0))


def _deg(a: float) -> float:
    return math.degrees(a)


def _steady_thrust(tab: TrimTable, v: float, normal: float, effort: str) -> float:
    """Beat-mean thrust at ``v`` carrying ``normal``: the largest of the efforts that can give
    that normal force (``"max"``), the glide pose's (``"glide"``) or the full brake's
    (``"brake"``); NaN when the effort(s) cannot give it."""
    _, t_e, _ = tab.forces(v, normal)
    _, no, _ = tab._at_speed(v)
    ok = (no.max(axis=0) >= normal) & (no.min(axis=0) <= normal)
    if effort == "max":
        return float(t_e[ok].max()) if ok.any() else math.nan
    k = int(np.argmin(tab.efforts)) if effort == "brake" else int(np.argmin(abs(tab.efforts)))
    return float(t_e[k]) if ok[k] else math.nan


def steady_angle(tab: TrimTable, v: float, effort: str) -> float:
    """Path angle (rad) of steady, straight flight at ``v`` (m/s) with ``effort`` ("max",
    "glide", "brake"; see ``_steady_thrust``): the root of T(V, W cos g) = W sin g where the
    thrust falls short of the weight's pull on steeper paths.  +-pi/2 when even a vertical path
    holds or loses speed; NaN when no path angle is steady at this speed (the wing cannot carry
    the normal force)."""
    w = tab.weight

    def excess(g: float) -> float:
        return _steady_thrust(tab, v, w * math.cos(g), effort) - w * math.sin(g)

    f = np.array([excess(float(g)) for g in _ANGLES])
    if math.isfinite(f[-1]) and f[-1] >= 0.0:
        return math.pi / 2
    for i in range(len(_ANGLES) - 2, -1, -1):  # the steepest crossing from + to -
        if math.isfinite(f[i]) and math.isfinite(f[i + 1]) and f[i] > 0.0 >= f[i + 1]:
            lo, hi = float(_ANGLES[i]), float(_ANGLES[i + 1])
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if excess(mid) > 0.0 else (lo, mid)
            return 0.5 * (lo + hi)
    if math.isfinite(f[0]) and f[0] <= 0.0:
        return -math.pi / 2
    return math.nan


def normal_range(tab: TrimTable, v: float) -> tuple[float, float]:
    """Smallest and largest beat-mean normal force (N) of the table at ``v``: the least and the
    greatest angle of attack of the table, any effort."""
    _, no, _ = tab._at_speed(v)
    floor = tab.floor_at(v)
    if floor is None:
        return float(no.min()), float(no.max())
    # The sweep model: the least normal force its pitch control holds, at each effort's floor.
    least = min(float(np.interp(a, tab.alphas, no[:, k])) for k, a in enumerate(floor))
    return least, float(no.max())


def pull_up_radius(tab: TrimTable, v: float, gamma: float = 0.0) -> float:
    """Tightest radius (m) of a pull-up at ``v`` on a path at ``gamma``: m V^2 / (N_max - W cos
    gamma); inf when the wing cannot even carry the weight's share."""
    excess = normal_range(tab, v)[1] - tab.weight * math.cos(gamma)
    return tab.mass * v * v / excess if excess > 0.0 else math.inf


def push_over_radius(tab: TrimTable, v: float, gamma: float = 0.0) -> float:
    """Tightest radius (m) of a push-over at ``v`` on a path at ``gamma``: m V^2 / (W cos gamma
    - N_min); inf when the least normal force still exceeds the weight's share."""
    excess = tab.weight * math.cos(gamma) - normal_range(tab, v)[0]
    return tab.mass * v * v / excess if excess > 0.0 else math.inf


def turn_distance(tab: TrimTable, v: float, gamma: float, delta: float) -> float:
    """Path length (m) needed to change the path angle from ``gamma`` by ``delta`` (rad) at
    ``v``: R |delta| with the pull-up (delta > 0) or push-over radius at the mean angle."""
    mid = gamma + 0.5 * delta
    r = pull_up_radius(tab, v, mid) if delta > 0 else push_over_radius(tab, v, mid)
    return r * abs(delta)


@dataclass(frozen=True)
class Envelope:
    """The bird's envelope over the trim table's speeds (arrays (n,), SI and radians; NaN
    where the bird cannot fly steadily at that speed that way), and its key speeds (m/s)."""

    speeds: np.ndarray  # m/s
    climb: np.ndarray  # rad, steepest sustained climb (largest thrust of any effort)
    glide: np.ndarray  # rad, steady path angle in the glide pose (effort 0), negative down
    braked: np.ndarray  # rad, steepest descent that holds speed, full brake (effort -1)
    level_effort: np.ndarray  # 1, effort of level, steady flight
    level_power: np.ndarray  # W, beat-mean aerodynamic power of level flight
    level_alpha: np.ndarray  # rad, angle of attack of level flight
    pull_up: np.ndarray  # m, pull-up radius from level flight
    push_over: np.ndarray  # m, push-over radius from level flight
    min_level_speed: float
    max_level_speed: float  # the table's top speed when level flight holds all the way up
    level_open_ended: bool  # level flight still holds at the table's top speed
    min_power_speed: float
    best_climb: float  # rad, the steepest sustained climb within the band (floor to top speed)
    best_climb_speed: float
    best_brake: float  # rad, the steepest braked descent within the band (most negative)
    best_brake_speed: float
    best_glide: float  # rad, the shallowest glide at any speed
    best_glide_speed: float
    floor_speed: float  # the controller's floor (1.1 x min level speed)
    cruise_speed: float
    top_speed: float
    delay: float  # s, the controller's own delay before a path change takes effect
    weight: float
    mass: float
    gravity: float
    table: TrimTable = field(repr=False)
    #: The energy controller whose path and speed plan the courses copy (``_pursue``).
    control: EnergyControl = field(repr=False, default=None)  # type: ignore[assignment]

    def at(self, name: str, v: float) -> float:
        """Envelope quantity ``name`` (a field of (n,) arrays) at speed ``v``, linear in
        speed."""
        return float(np.interp(v, self.speeds, getattr(self, name)))


def _best(speeds: np.ndarray, angles: np.ndarray, sign: float) -> tuple[float, float]:
    """(angle, speed) where sign * angle is largest, refined by a parabola through the three
    table speeds around it."""
    vals = sign * angles
    if not np.isfinite(vals).any():
        return math.nan, math.nan
    i = int(np.nanargmax(vals))
    if 0 < i < len(speeds) - 1 and np.isfinite(vals[i - 1 : i + 2]).all():
        a, b, c = np.polyfit(speeds[i - 1 : i + 2], vals[i - 1 : i + 2], 2)
        if a < 0:
            v = float(min(max(-b / (2 * a), speeds[i - 1]), speeds[i + 1]))
            best = sign * float(a * v * v + b * v + c)
            return min(max(best, -math.pi / 2), math.pi / 2), v
    return float(angles[i]), float(speeds[i])


def _best_within(
    speeds: np.ndarray, angles: np.ndarray, sign: float, lo: float, hi: float
) -> tuple[float, float]:
    """``_best`` held to the speeds from ``lo`` to ``hi``, the controller's band: the table's
    best where its speed lies within, else the best of the table's speeds within and the
    band's two ends (linear in speed)."""
    best = _best(speeds, angles, sign)
    v = best[1]
    if not math.isfinite(v) or lo <= v <= hi:
        return best
    inside = speeds[(speeds > lo) & (speeds < hi)]
    vs = np.concatenate([[lo], inside, [hi]])
    vals = sign * np.interp(vs, speeds, angles)
    if not np.isfinite(vals).any():
        return math.nan, math.nan
    i = int(np.nanargmax(vals))
    return sign * float(vals[i]), float(vs[i])


_ENVELOPES: Recent[Envelope] = Recent(32)


def envelope(scn: Scenario) -> Envelope:
    """The envelope of the scenario's bird (built once per trim table and controller speeds)."""
    ctrl = energy_control(scn)
    tab = ctrl.table  # the sweep model's: within its pitch authority (energy.TrimTable)
    floor = float(ctrl.v_protect)
    cruise, top = float(ctrl.cruise), float(ctrl.v_top)
    # The loop's own delays (the servo's lag and half a control cycle): half the path time
    # constant.
    delay = 0.5 * ctrl.tau_path
    key = hash((id(tab), floor, cruise, top, delay))
    kept = _ENVELOPES.get(key)
    if kept is not None and kept.table is tab:
        return kept
    sp = tab.speeds
    climb = np.array([steady_angle(tab, float(v), "max") for v in sp])
    glide = np.array([steady_angle(tab, float(v), "glide") for v in sp])
    braked = np.array([steady_angle(tab, float(v), "brake") for v in sp])
    lev = [tab.level(float(v)) for v in sp]
    nan3 = (math.nan, math.nan, math.nan)
    level = np.array([x if x is not None else nan3 for x in lev])
    ok = [float(v) for v, x in zip(sp, lev, strict=True) if x is not None]
    v_min = tab.min_level_speed()
    # The steepest climb and braked descent within the speeds the controller flies: a bird
    # that steers a course tops out at its turn's top speed (turning.top_speed), 16.2 m/s for
    # the eagle, below the 19.2 m/s of its steepest climb at any speed.
    bc, bcv = _best_within(sp, climb, 1.0, floor, top)
    bb, bbv = _best_within(sp, braked, -1.0, floor, top)
    bg, bgv = _best(sp, glide, 1.0)
    env = Envelope(
        speeds=sp.copy(),
        climb=climb,
        glide=glide,
        braked=braked,
        level_effort=level[:, 1],
        level_power=level[:, 2],
        level_alpha=level[:, 0],
        pull_up=np.array([pull_up_radius(tab, float(v)) for v in sp]),
        push_over=np.array([push_over_radius(tab, float(v)) for v in sp]),
        min_level_speed=v_min,
        max_level_speed=max(ok),
        level_open_ended=lev[-1] is not None,
        min_power_speed=tab.min_power_speed(),
        best_climb=bc,
        best_climb_speed=bcv,
        best_brake=bb,
        best_brake_speed=bbv,
        best_glide=bg,
        best_glide_speed=bgv,
        floor_speed=floor,
        cruise_speed=cruise,
        top_speed=top,
        delay=delay,
        weight=tab.weight,
        mass=tab.mass,
        gravity=scn.atmosphere.gravity,
        table=tab,
        control=ctrl,
    )
    _ENVELOPES.put(key, env)
    return env


# --- courses -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Leg:
    """One leg of a course, from the previous target (or the start) to target ``index``.

    Positions are world (X, Y) in m, angles rad (path angles measured in the direction of
    flight, positive up), speeds m/s, times s from the flight's start."""

    index: int
    start: tuple[float, float]
    target: tuple[float, float]
    #: "reachable": the controller's schedule (``_pursue``) passes it; "marginal": within the
    #: envelope (another speed on arrival, the tightest turns) but the controller's schedule
    #: misses it; "out of reach": outside the envelope at any speed of the band.
    verdict: str
    cause: str | None  # why not, in the user's terms
    line_angle: float  # the straight line from the leg's start to the target
    path_angle: float  # the straight part of the planned path, after the turn
    turn: float  # path-angle change at the leg's start (signed, positive up)
    turn_radius: float  # m
    distance: float  # m, along the planned path
    speed_start: float
    speed_end: float  # the speed at the target (or where the leg failed)
    time_end: float
    path: np.ndarray = field(repr=False)  # (k, 2) world X, Y of the planned path

    @property
    def reachable(self) -> bool:
        """Within reach as the controller flies (the verdict "reachable")."""
        return self.verdict == "reachable"


def _plan(
    env: Envelope, v0: float, g0: float, rx: float, ry: float
) -> tuple[list[tuple[float, float, float]], float, float] | str:
    """The planned path to (rx, ry) (along-track, up; from the leg's start) as segments
    (length m, start path angle rad, curvature 1/m), the straight part's angle and the turn
    radius; or the reason there is none ("behind", "turn:<radius>")."""
    tab = env.table
    d_lag = v0 * env.delay
    ux, uy = math.cos(g0), math.sin(g0)
    # Already on the line (within a metre of it, ahead): straight on.
    along = rx * ux + ry * uy
    if along > 0.0 and abs(rx * uy - ry * ux) < 1.0:
        return [(math.hypot(rx, ry), g0, 0.0)], g0, math.inf
    ax, ay = d_lag * ux, d_lag * uy
    px, py = rx - ax, ry - ay
    side = 1.0 if ux * py - uy * px > 0.0 else -1.0  # +1: the path turns up
    chord = math.atan2(ry, rx)
    radius = math.inf
    mid = chord
    for _ in range(2):  # the radius at the mean path angle of the turn
        radius = pull_up_radius(tab, v0, mid) if side > 0 else push_over_radius(tab, v0, mid)
        if not math.isfinite(radius):
            return f"turn:{radius}"
        cx, cy = ax - side * radius * uy, ay + side * radius * ux
        dx, dy = rx - cx, ry - cy
        d = math.hypot(dx, dy)
        if d < radius:
            return f"turn:{radius}"
        tangent = math.sqrt(max(d * d - radius * radius, 0.0))
        bearing = math.atan2(dy, dx)
        theta = bearing - side * math.atan2(tangent, radius)
        g_line = theta + side * math.pi / 2
        sweep = (side * (g_line - g0)) % (2 * math.pi)
        g_line = g0 + side * sweep
        mid = 0.5 * (g0 + g_line)
    if sweep > math.pi or abs(g_line) > math.pi / 2:
        return "behind"
    segs = [(d_lag, g0, 0.0), (radius * sweep, g0, side / radius), (tangent, g_line, 0.0)]
    return [s for s in segs if s[0] > 0.0], g_line, radius


@dataclass(frozen=True)
class _Run:
    """One speed schedule flown along one planned leg (see ``_run``)."""

    fail: str | None  # None, "behind", "turn", "slow", "fast", "time"
    speed0: float  # m/s at the leg's start
    speed: float  # m/s at the end (or where it failed)
    time: float  # s from the flight's start
    path_angle: float  # rad, of the straight part
    turn: float  # rad
    radius: float  # m
    distance: float  # m flown
    height: float  # m climbed (negative: descended) when it ended
    path: np.ndarray  # (k, 2) along-track, up from the leg's start
    closest: float = math.nan  # m, the controller's schedule: closest pass of the target


def _run(
    env: Envelope,
    duration: float,
    rx: float,
    ry: float,
    v0: float,
    g0: float,
    t0: float,
    v_aim: float,
    first: bool,
    stop_at_end: bool = False,
    step: float = STEP,
    floor_height: float = -math.inf,
) -> _Run:
    """Fly the planned path to (rx, ry) (along-track, up, m) from speed ``v0`` and path angle
    ``g0``, the thrust asked to bring the speed to ``v_aim`` over the phugoid time sqrt(2) V / g
    (the controller's speed loop) within what the efforts give.  The ``first`` leg starts from
    the bird's initial state (a delay, the tightest arc, then straight on); a later one is the
    straight line from the previous target, its corner judged apart (``_corner``)."""
    tab, w, m, g = env.table, env.weight, env.mass, env.gravity
    line = math.atan2(ry, rx)
    plan: tuple[list[tuple[float, float, float]], float, float] | str
    if first:
        plan = _plan(env, v0, g0, rx, ry)
    else:
        plan = ([(math.hypot(rx, ry), line, 0.0)], line, math.inf)
    if rx <= 0.0:
        plan = "behind"
    if isinstance(plan, str):
        kind = "turn" if plan.startswith("turn") else "behind"
        r = float(plan.split(":")[1]) if kind == "turn" else math.inf
        return _Run(kind, v0, v0, t0, line, line - g0, r, 0.0, 0.0, np.zeros((1, 2)))
    segs, g_line, radius = plan
    floor = min(env.floor_speed, v0) - 0.05
    top = max(env.top_speed, v0) + 0.05
    v, t, x, y, s_total = v0, t0, 0.0, 0.0, 0.0
    pts = [(x, y)]
    fail: str | None = None
    for length, g_start, kappa in segs:
        n = max(int(math.ceil(length / step)), 1)
        ds = length / n
        for k in range(n):
            gam = g_start + kappa * (k + 0.5) * ds
            t_lo, t_hi = tab.thrust_range(v, w * math.cos(gam) + m * v * v * kappa)
            want = m * (v_aim - v) / phugoid_time(v, g) + w * math.sin(gam)
            thrust = min(max(want, t_lo), t_hi)
            v_new = math.sqrt(max(v * v + 2.0 * ds * (thrust - w * math.sin(gam)) / m, 0.0))
            t += ds / max(0.5 * (v + v_new), 1e-6)
            v = v_new
            x += ds * math.cos(gam)
            y += ds * math.sin(gam)
            s_total += ds
            pts.append((x, y))
            fail = "slow" if v < floor else "fast" if v > top else None
            if y < floor_height:
                fail = "ground"
            if stop_at_end and t > duration:
                fail = "time"
            if fail:
                break
        if fail:
            break
    if fail is None and t > duration:
        fail = "time"
    return _Run(fail, v0, v, t, g_line, g_line - g0, radius, s_total, y, np.array(pts))


def _pursue(
    env: Envelope,
    duration: float,
    rx: float,
    ry: float,
    v0: float,
    g0: float,
    t0: float,
    radius: float,
    first: bool,
    floor_height: float,
    after: tuple[float, float] | None = None,
    beyond: Sequence[tuple[float, float]] = (),
) -> _Run:
    """The controller's own schedule to (rx, ry) (along-track, up, m; ``after`` and ``beyond``
    the next target and the rest in the same frame): the path of ``CoursePlan`` followed by the
    L1 law of ``EnergyControl.choose``, its turn no faster than the tightest pull-up or
    push-over allows, within the speed priority's limits (widened, as there, for a climb the
    speed pays for, by the controller's own test ``climb_paid``) and above the ground; the
    thrust asked to bring the speed to the planned speed (``needed_speed``, at least the
    cruise speed); straight on for the loop's delay on the ``first`` leg.  Fails ("miss") when
    it passes farther than ``radius`` from the target, ("slow") when its speed falls below the
    controller's floor speed (or the start's speed, if that is lower), as ``_run`` does;
    ``height`` is the height (m, from the leg's start) where it came closest."""
    tab, w, m, g = env.table, env.weight, env.mass, env.gravity
    ctrl = env.control
    v, gam, t, x, y, s_total = v0, g0, t0, 0.0, 0.0, 0.0
    delay = v0 * env.delay if first else 0.0
    rest = [(rx, ry), *([after] if after is not None else []), *beyond]
    # The course plan from here (``CoursePlan``): its carrot looks past the target.
    path = CoursePlan.through(0.0, 0.0, 1, g0, rest, 4.0 * max(v0 * ctrl.tau_path, 1.0))
    plan = path.legs[0]
    pts = [(x, y)]
    best = (math.hypot(rx, ry), 0.0)
    fail: str | None = None
    limit = 4.0 * math.hypot(rx, ry) + 50.0
    # The sweep model (its table holds the pitch floor): the controller's own climb test and
    # speed floor, as ``_run`` holds it (a start below it may stay there).  The moment model
    # keeps the test its verdicts were checked against flights with (docs/model.md, "Flight
    # envelope"): the kinetic energy above the floor and the beat's steady climb at the
    # cruise, down to half the floor speed.
    faithful = tab.alpha_floor is not None
    slow = min(env.floor_speed, v0) - 0.05 if faithful else 0.5 * env.floor_speed
    climb_gain = math.sin(ctrl.sustained[1])
    while s_total < limit:
        dx, dy = rx - x, ry - y
        if dx * math.cos(gam) + dy * math.sin(gam) < 0.0:  # the target is behind: passed
            break
        normal = w * math.cos(gam)
        g_lo, g_hi = speed_priority(tab, v, gam, env.floor_speed, env.top_speed, g)
        reach = max(v * ctrl.tau_path, 1.0)
        sc, yc = path.carrot(x, y, reach)
        # A climb the speed pays for, by the controller's own test (``EnergyControl.choose``):
        # asked when the plan or the carrot lies steeper than speed priority allows, and
        # granted when the full beat's work at the speeds on the way (``climb_paid``) keeps
        # the speed above the floor to the target.
        ahead = max(plan.steepest(x), math.atan2(yc - y, sc - x))
        if faithful and dy > 0.0 and ahead + ctrl.rocking > g_hi:
            steep = climb_paid(tab, plan, x, y, v, gam, env.floor_speed, g)
            if steep is not None:
                g_hi = max(g_hi, min(steep + ctrl.rocking, 0.5 * math.pi))
        beat = math.hypot(dx, dy) * climb_gain
        if not faithful and dy > 0.0:
            if v * v - env.floor_speed**2 >= 2.0 * g * (PLAN_MARGIN * dy - beat):
                g_hi = max(g_hi, min(plan.steepest(x) + ctrl.rocking, 0.5 * math.pi))
        rate = 2.0 * v * math.sin(math.atan2(yc - y, sc - x) - gam) / reach
        rate = min(max(rate, (g_lo - gam) / ctrl.tau_path), (g_hi - gam) / ctrl.tau_path)
        ds = STEP
        g_before = gam
        if s_total >= delay:
            up = ds / pull_up_radius(tab, v, gam)
            down = ds / push_over_radius(tab, v, gam)
            gam += min(max(rate * ds / max(v, 1.0), -down), up)
        kappa = (gam - g_before) / ds
        t_lo, t_hi = tab.thrust_range(v, normal + m * v * v * kappa)
        need = needed_speed([(x, y), *rest], env.floor_speed, g, ctrl.sustained_slow)
        v_aim = min(max(env.cruise_speed, need), env.top_speed)
        want = m * (v_aim - v) / phugoid_time(v, g) + w * math.sin(gam)
        thrust = min(max(want, t_lo), t_hi)
        v_new = math.sqrt(max(v * v + 2.0 * ds * (thrust - w * math.sin(gam)) / m, 0.0))
        t += ds / max(0.5 * (v + v_new), 1e-6)
        v = v_new
        x += ds * math.cos(gam)
        y += ds * math.sin(gam)
        s_total += ds
        pts.append((x, y))
        d = math.hypot(rx - x, ry - y)
        if d < best[0]:
            best = (d, y)
        if d <= 0.25 * ds:
            break
        if y < floor_height:
            fail = "ground"
            break
        if v < slow or abs(gam) > 0.5 * math.pi:
            fail = "slow"
            break
    if fail is None and best[0] > radius:
        fail = "miss"
    if fail is None and t > duration:
        fail = "time"
    return _Run(fail, v0, v, t, gam, gam - g0, math.nan, s_total, best[1], np.array(pts), best[0])


def _ground(scn: Scenario) -> float:
    """Height of the scenario's ground (m), -inf in open air."""
    ground = getattr(scn.simulation, "ground", None)
    return -math.inf if ground is None else float(ground)


def _corner(
    env: Envelope,
    speeds: tuple[float, ...],
    g_in: float,
    g_out: float,
    len_in: float,
    len_out: float,
) -> float | None:
    """The turn at a target between a leg at path angle ``g_in`` (length ``len_in`` m) and the
    next at ``g_out``: the bird passes the target half way through the turn, so half the turn's
    path, R |delta| / 2 at the tightest radius of the speeds it can have there, must fit into
    half of each leg.  Returns None when it fits, else the radius (m)."""
    delta = g_out - g_in
    if abs(delta) < 1e-9:
        return None
    mid = 0.5 * (g_in + g_out)
    tab = env.table
    radius = min(
        pull_up_radius(tab, v, mid) if delta > 0 else push_over_radius(tab, v, mid) for v in speeds
    )
    return None if 0.5 * radius * abs(delta) <= 0.5 * min(len_in, len_out) else radius


def _leg(
    env: Envelope,
    scn: Scenario,
    index: int,
    start: tuple[float, float],
    speeds: tuple[float, float, float],
    angles: tuple[float, float],
    t0: float,
    prev_length: float,
) -> tuple[Leg, tuple[float, float, float], tuple[float, float], float]:
    """Judge one leg from ``speeds`` (m/s: the least the bird can arrive with, the one the
    controller's schedule arrives with, the greatest) and ``angles`` (rad: the path angle of
    the planned path and the controller schedule's).  Three schedules are flown in the model:
    the controller's (``_pursue``), the fastest (aiming at the top speed, from the greatest)
    and the slowest (aiming at the floor speed, from the least) along the planned path
    (``_plan``, ``_corner``).  Returns the leg and the speeds, angles and time the next leg
    starts with."""
    h = scn.initial.heading
    target = (float(scn.targets[index][0]), float(scn.targets[index][1]))
    rx, ry = h * (target[0] - start[0]) + 0.0, target[1] - start[1]  # + 0.0: never -0.0
    dist = math.hypot(rx, ry)
    line = math.atan2(ry, rx)
    where = "the start" if index == 0 else f"P{index}"
    v_lo, v_cr, v_hi = speeds
    g0, g_cr = angles
    dur = scn.simulation.duration
    first = index == 0
    ground = _ground(scn) - start[1]

    def fly(v0: float, aim: float) -> _Run:
        return _run(env, dur, rx, ry, v0, g0, t0, aim, first, floor_height=ground)

    fast, slow = fly(v_hi, env.top_speed), fly(v_lo, env.floor_speed)
    # A target behind is judged so (``_run``), not by the turn onto the line back to it.
    tight = None if first or rx < 0.0 else _corner(env, speeds, g0, line, prev_length, dist)
    if tight is not None:
        fast = slow = _Run("turn", v_lo, v_lo, t0, line, line - g0, tight, 0.0, 0.0, fast.path)
    radius = scn.control.target_radius
    # The next targets in this leg's frame, for the controller's plan.
    rel = [(h * (float(t[0]) - start[0]), float(t[1]) - start[1]) for t in scn.targets[index + 1 :]]
    nxt = rel[0] if rel else None
    cruise = _pursue(env, dur, rx, ry, v_cr, g_cr, t0, radius, first, ground, nxt, rel[1:])
    if scn.control.search != "energy":
        # No speed control (the paper's searches): the speed the bird will have is not the
        # model's to say, so any schedule of the band that works is the verdict.
        cruise = next((r for r in (fast, slow) if r.fail is None), cruise)
    ok = [r for r in (cruise, fast, slow) if r.fail is None]
    cause: str | None = None
    if cruise.fail is None:
        verdict, shown = "reachable", cruise
    elif ok:
        verdict, shown = "marginal", cruise
        other = fast if fast.fail is None else slow
        cause = (
            "is within this bird's envelope, but not as its controller flies: "
            + _controller_text(env, cruise, where, index, dist, rx, ry, line, g_cr, scn)
            + f"; arriving at {other.speed0:.1f} m/s instead, along the tightest turns, it "
            "would make it"
        )
    else:
        verdict = "out of reach"
        shown = fast if line >= 0.0 else slow
        if shown.fail in ("turn", "behind"):
            shown = fast if fast.fail not in ("turn", "behind") else slow
        cause = _cause(env, scn, shown, where, dist, rx, ry, line, g0, fast, slow)
    path = np.array([(start[0] + h * px, start[1] + py) for px, py in shown.path])
    # The next leg's speeds: what each schedule arrived with; a schedule that ran out of its
    # band arrives at the band's edge.
    edge = {"slow": env.floor_speed, "fast": env.top_speed}

    def arrived(run: _Run, before: float) -> float:
        return run.speed if run.fail is None else edge.get(run.fail or "", before)

    lo, cr, hi = arrived(slow, v_lo), arrived(cruise, v_cr), arrived(fast, v_hi)
    for run in ok:
        lo, hi = min(lo, run.speed), max(hi, run.speed)
    lo, hi = min(lo, cr, hi), max(lo, cr, hi)
    leg = Leg(
        index=index,
        start=start,
        target=target,
        verdict=verdict,
        cause=cause,
        line_angle=line,
        path_angle=shown.path_angle,
        turn=shown.turn,
        turn_radius=shown.radius,
        distance=shown.distance if shown.fail is None else dist,
        speed_start=shown.speed0,
        speed_end=shown.speed,
        time_end=shown.time if shown.fail is None else min(r.time for r in (fast, slow)),
        path=path if len(path) > 1 else np.array([start, target]),
    )
    env_run = next((r for r in (fast, slow) if r.fail is None), None)
    g_next = env_run.path_angle if first and env_run is not None else line
    return leg, (lo, cr, hi), (g_next, cruise.path_angle), leg.time_end


def _controller_text(
    env: Envelope,
    run: _Run,
    where: str,
    index: int,
    dist: float,
    rx: float,
    ry: float,
    line: float,
    g0: float,
    scn: Scenario,
) -> str:
    """What goes wrong when the controller's schedule (``_pursue``) flies the leg."""
    head = (
        f"from {where} at {run.speed0:.1f} m/s (cruise {env.cruise_speed:.1f} m/s, speed "
        f"priority between {env.floor_speed:.1f} and {env.top_speed:.1f} m/s)"
    )
    if run.fail == "miss":
        off = ry - run.height
        side = "below" if off > 0 else "above"
        return f"{head} it passes {run.closest:.0f} m from P{index + 1}, {side} it"
    return f"{head} it " + _cause(env, scn, run, where, dist, rx, ry, line, g0, run, run)


def _cause(
    env: Envelope,
    scn: Scenario,
    run: _Run,
    where: str,
    dist: float,
    rx: float,
    ry: float,
    line: float,
    g0: float,
    fast: _Run,
    slow: _Run,
) -> str:
    """Why a leg is out of reach, in the user's terms (``run``: the schedule that tells)."""
    g = env.gravity
    horiz = abs(rx)
    if fast.fail == "behind" and slow.fail == "behind":
        side = "+X" if scn.initial.heading > 0 else "-X"
        return (
            f"lies behind the bird's direction of flight from {where} (it flies toward {side}): "
            "a planar course does not turn back"
        )
    if run.fail == "turn" or run.fail == "behind":
        up = "up" if line > g0 else "down"
        kind = "pull-up" if line > g0 else "push-over"
        radii = [r.radius for r in (fast, slow) if r.fail == "turn"]
        r = min(radii) if radii else math.inf
        if not math.isfinite(r):
            return (
                f"needs its path to turn {abs(_deg(line - g0)):.0f} deg {up} at {where}, and "
                f"at the speeds it can have there this bird cannot {kind} at all"
            )
        if where == "the start":
            return (
                f"needs its path to turn {abs(_deg(line - g0)):.0f} deg {up} within {dist:.0f} m"
                f" of the start; this bird's tightest {kind} there has a radius of {r:.0f} m "
                "(the target lies inside that turn)"
            )
        need = r * abs(line - g0)
        return (
            f"needs its path to turn {abs(_deg(line - g0)):.0f} deg {up} at {where} (from "
            f"{_deg(g0):.0f} to {_deg(line):.0f} deg); this bird's tightest {kind} there has a "
            f"radius of {r:.0f} m, so the turn takes {need:.0f} m of path, half of it on each "
            f"side of {where}, more than half of the leg before or of this {dist:.0f} m leg"
        )
    left = ry - run.height
    if run.fail == "ground":
        return (
            f"lies {dist:.0f} m from {where}, but on its way there (straight on for the loop's "
            f"delay, then its tightest turn) this bird would reach the ground at "
            f"{_ground(scn):g} m"
        )
    if run.fail == "slow":
        v_start = run.speed0
        floor = min(env.floor_speed, v_start)
        kinetic = max(v_start * v_start - floor * floor, 0.0) / (2.0 * g)
        here = env.at("climb", v_start)
        there = (
            f", {_deg(here):.0f} deg at {v_start:.0f} m/s"
            if abs(v_start - env.best_climb_speed) > 1.0 and math.isfinite(here)
            else ""
        )
        return (
            f"needs a {_deg(line):.0f} deg climb ({ry:.0f} m up over {horiz:.0f} m from "
            f"{where}); this bird sustains at most {_deg(env.best_climb):.0f} deg (at "
            f"{env.best_climb_speed:.0f} m/s{there}) and its speed, at most {v_start:.0f} m/s "
            f"there and no less than {floor:.1f} m/s, buys at most {kinetic:.0f} m more: it "
            f"would be {max(left, 0.0):.0f} m short of the height"
        )
    if run.fail == "fast":
        v_start = run.speed0
        top = max(env.top_speed, v_start)
        kinetic = max(top * top - v_start * v_start, 0.0) / (2.0 * g)
        return (
            f"needs a {abs(_deg(line)):.0f} deg descent ({-ry:.0f} m down over {horiz:.0f} m "
            f"from {where}); braking, this bird descends at most "
            f"{abs(_deg(env.best_brake)):.0f} deg without gaining speed (at "
            f"{env.best_brake_speed:.0f} m/s) and may speed up from {v_start:.0f} m/s to at "
            f"most {top:.1f} m/s, which takes up {kinetic:.0f} m more: it would be "
            f"{max(-left, 0.0):.0f} m too high"
        )
    t_run = run.time
    return (
        f"lies {dist:.0f} m from {where}; even at its fastest the bird gets there only after "
        f"about {t_run:.1f} s, past the flight's end at {scn.simulation.duration:g} s"
    )


def course(scn: Scenario, env: Envelope | None = None, memo: dict | None = None) -> list[Leg]:
    """Every target's leg of the scenario's course, judged against the bird's envelope.

    A leg starts where the last one ended: at the previous target (even one out of reach, as
    if it had been reached), with the range of speeds the model can arrive there with.
    ``memo``: a dict the caller keeps for one scenario but its targets (the studio, while a
    target is dragged); a leg whose start, speeds and target are unchanged comes from it."""
    env = envelope(scn) if env is None else env
    start = (float(scn.initial.position[0]), float(scn.initial.position[1]))
    v = float(scn.initial.speed)
    gam = float(scn.initial.climb_angle)
    speeds, angles, t = (v, v, v), (gam, gam), 0.0
    legs: list[Leg] = []
    for k in range(len(scn.targets)):
        prev = float(np.hypot(*(np.array(start) - legs[-1].start))) if legs else math.inf
        key = (k, start, speeds, angles, t, prev, tuple(scn.targets[k]))
        done = memo.get(key) if memo is not None else None
        if done is None:
            done = _leg(env, scn, k, start, speeds, angles, t, prev)
            if memo is not None:
                if len(memo) >= 1024:
                    memo.clear()
                memo[key] = done
        leg, speeds, angles, t = done
        legs.append(leg)
        start = leg.target
    return legs


def reach_region(scn: Scenario, env: Envelope | None = None, rays: int = 35) -> np.ndarray:
    """The points the bird can reach from its start, as a (k, 2) world polygon (X, Y m): along
    straight lines from the start at path angles -85 to 85 deg (after the turn onto them), how
    far the fastest or the slowest schedule keeps the line within the speed band and within
    the flight's duration (2 m steps: a drawing, not a verdict)."""
    env = envelope(scn) if env is None else env
    h = scn.initial.heading
    x0, y0 = (float(c) for c in scn.initial.position)
    v0, g0 = float(scn.initial.speed), float(scn.initial.climb_angle)
    far = env.top_speed * scn.simulation.duration
    ground = _ground(scn) - y0
    pts = [(x0, y0)]
    for ang in np.radians(np.linspace(-85.0, 85.0, rays)):
        rx, ry = far * math.cos(ang), far * math.sin(ang)
        ends = []
        for aim in (env.top_speed, env.floor_speed):
            run = _run(
                env, scn.simulation.duration, rx, ry, v0, g0, 0.0, aim, True, True, 2.0, ground
            )
            if run.fail not in ("turn", "behind") and len(run.path) > 1:
                ends.append(run.path[-1])
        if ends:
            px, py = max(ends, key=lambda p: float(np.hypot(*p)))
            pts.append((x0 + h * px, y0 + py))
    pts.append((x0, y0))
    return np.array(pts)


def check_course(scn: Scenario, notes: list[str] | None = None) -> list[str]:
    """Warnings, in the user's terms, for the targets of ``scn`` the controller cannot be
    expected to reach: outside the bird's envelope, or inside it only with speed the
    controller's cruise schedule does not bring (empty when every target is within reach).
    Under course control the course is judged in 3-D (``course_3d``); a target within reach
    there by a spiral (core/spiral.py) is no warning, but is said so in ``notes`` when given."""
    out = []
    three = scn.control.lateral == "course"
    lateral = scn.control.lateral
    if scn.simulation.dynamics == "6dof" and lateral in ("off", "bank"):
        for i, (x, y, z) in enumerate(scn.target_points):
            if z != 0.0:  # judged in 3-D, but nothing turns the bird toward it
                out.append(
                    f"target P{i + 1} ({x:g}, {y:g}, {z:g}) m lies {abs(z):g} m off the "
                    f'vertical plane the bird flies in, and control.lateral = "{lateral}" '
                    'does not steer it sideways; allowed: control.lateral = "course" to fly '
                    "to it"
                )
    for leg in course_3d(scn) if three else course(scn):
        if leg.reachable and leg.cause and notes is not None:
            at = ", ".join(f"{c:g}" for c in scn.target_points[leg.index])
            notes.append(f"target P{leg.index + 1} ({at}) m is within reach {leg.cause}")
        if not leg.reachable:
            where = ", ".join(f"{c:g}" for c in scn.target_points[leg.index]) if three else None
            x, y = leg.target
            out.append(f"target P{leg.index + 1} ({where or f'{x:g}, {y:g}'}) m {leg.cause}")
    return out


# --- courses in 3-D (course control) ------------------------------------------------------


def turn_radius(env: Envelope, v: float) -> float:
    """The bird's tightest level turn (m) at airspeed ``v``: R = V^2 / (g tan phi) at the
    steepest bank course control flies there (``turning.bank_limit``: the wing within energy
    control's angle-of-attack limit, at most the roll servo's 30 deg); inf where it cannot
    bank at all (at or below the floor speed)."""
    from .turning import bank_limit

    phi = bank_limit(env.control, v)
    return v * v / (env.gravity * math.tan(phi)) if phi > 0.0 else math.inf


def tightest_turn(env: Envelope) -> tuple[float, float]:
    """(radius m, speed m/s) of the bird's tightest level turn over the controller's speed band
    (floor to top speed): the speeds of the trim table within the band and a fine grid."""
    grid = np.linspace(env.floor_speed, env.top_speed, 401)
    radii = [turn_radius(env, float(v)) for v in grid]
    i = int(np.argmin(radii))
    return float(radii[i]), float(grid[i])


def _track_radius(track, lo: float, hi: float) -> tuple[float, float]:
    """(smallest radius of curvature m, arc length where it lies) of the ground track between
    arc lengths lo and hi, from the curvature of its points (central differences)."""
    i0 = max(int(np.searchsorted(track.s, lo)), 1)
    i1 = min(int(np.searchsorted(track.s, hi)), len(track.s) - 2)
    if i1 <= i0:
        return math.inf, lo
    x, z, s = track.x[i0 - 1 : i1 + 2], track.z[i0 - 1 : i1 + 2], track.s[i0 - 1 : i1 + 2]
    # The turn of the chord from one point to the next, over the arc length between them.
    heading = np.unwrap(np.arctan2(np.diff(z), np.diff(x)))
    ds = 0.5 * (np.diff(s)[1:] + np.diff(s)[:-1])
    kappa = np.abs(np.diff(heading)) / np.maximum(ds, 1e-9)
    j = int(np.argmax(kappa))
    return (1.0 / kappa[j] if kappa[j] > 0.0 else math.inf), float(s[j + 1])


def course_3d(
    scn: Scenario, env: Envelope | None = None, spiralled: SpiralCourse | None = None
) -> list[Leg]:
    """Every target's leg of a course flown under course control (``control.lateral =
    "course"``), judged in both planes (docs/model.md, "Flight envelope", "In 3-D").

    Vertical: ``course`` on the course unrolled along the ground track that course control
    flies (``turning.GroundTrack``), each target at X0 + h s of its arc length s, as energy
    control itself sees it.  Horizontal, from the tightest level turn the bank limit gives
    at any speed of the band (``tightest_turn``): a target inside that turn's circle on its
    side of the heading the track passes the target before with (at the start: the initial
    heading) is out of reach, as a target inside the tightest pull-up is in the vertical
    plane (a Dubins turn that does not loop); a target within reach whose stretch of the
    track curves tighter than the bird turns at the speeds the vertical plan flies it with is
    marginal.  The legs' targets are the (X, Y) of the targets, their paths in the unrolled
    plane."""
    from dataclasses import replace

    from .spiral import plan as spiral_plan

    env = envelope(scn) if env is None else env
    h = scn.initial.heading
    x0 = float(scn.initial.position[0])
    pts = scn.target_points
    # The track course control flies: with the circles of a spiral before a target steeper
    # than the bird sustains (core/spiral.py), which then is judged along them (``spiralled``,
    # when the caller has laid it already: ``spiral.plan(scn, env.control, steady_angle)``).
    if spiralled is None:
        spiralled = spiral_plan(scn, env.control, steady_angle)
    track = spiralled.track

    def unrolled(marks: Sequence[float]) -> Scenario:
        at = [[x0 + h * s, float(p[1])] for s, p in zip(marks, pts, strict=True)]
        return scn.model_copy(update={"targets": at})

    legs = course(unrolled(track.marks), env)
    # ... and without the circles, as a planar flight would have to: each spiral's verdict
    # says how the straight leg fares.
    planar = None
    if any(sp is not None for sp in spiralled.spirals):
        planar = course(unrolled(spiralled.straight.marks), env)
    r_min, v_min = tightest_turn(env)
    out = []
    nodes = [(x0, 0.0), *[(float(p[0]), float(p[2])) for p in pts]]
    marks = (0.0, *track.marks)
    for k, leg in enumerate(legs):
        verdict, cause = leg.verdict, leg.cause
        where = "the start" if k == 0 else f"P{k}"
        # The heading the track passes the leg's start with: its chord just after it.
        ax, az = track.at(marks[k])
        bx, bz = track.at(marks[k] + 1.0)
        tx, tz = bx - ax, bz - az
        n = math.hypot(tx, tz)
        tx, tz = tx / n, tz / n
        dx, dz = nodes[k + 1][0] - nodes[k][0], nodes[k + 1][1] - nodes[k][1]
        side = 1.0 if tx * dz - tz * dx > 0.0 else -1.0  # +1: the target lies toward +Z
        # The centre of the tightest turn toward the target's side, and the target's
        # distance from it.
        cx, cz = -side * tz * r_min, side * tx * r_min
        inside = math.hypot(dx - cx, dz - cz) < r_min
        bend = math.degrees(math.atan2(abs(tx * dz - tz * dx), tx * dx + tz * dz))
        if inside and verdict != "out of reach":
            verdict = "out of reach"
            cause = (
                f"lies {math.hypot(dx, dz):.0f} m from {where} across the ground and "
                f"{bend:.0f} deg off the heading the course passes {where} with: inside this "
                f"bird's tightest level turn, {r_min:.0f} m in radius (at {v_min:.1f} m/s and "
                f"the bank limit there)"
            )
        elif verdict == "reachable":
            rho, at = _track_radius(track, marks[k], marks[k + 1])
            v = max(leg.speed_start, leg.speed_end)
            r_v = turn_radius(env, v)
            if rho < r_v:
                verdict = "marginal"
                cause = (
                    f"the course's track curves on a {rho:.0f} m radius {at - marks[k]:.0f} m "
                    f"after {where}, tighter than the {r_v:.0f} m this bird turns at "
                    f"{v:.1f} m/s, its speed there as energy control flies"
                )
        sp = spiralled.spirals[k]
        if sp is not None and planar is not None:
            straight = planar[k]
            alone = f"{straight.verdict}: {straight.cause}" if straight.cause else straight.verdict
            if verdict == "reachable":
                cause = f"{sp.text()}; in planar flight {alone}"
            else:
                cause = f"{cause} (planned {sp.text()}; in planar flight {alone})"
        target = (float(pts[k][0]), float(pts[k][1]))
        out.append(replace(leg, target=target, verdict=verdict, cause=cause))
    return out
