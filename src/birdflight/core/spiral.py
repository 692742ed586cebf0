"""Spiral climbs and descents under course control (``control.lateral = "course"``;
docs/model.md, "Flight in three dimensions", "Spirals").

A target higher (or lower) above the one before than the bird can climb (or descend) to on
the straight leg is reached by circling on the way: the plan inserts n full circles into the
ground track before it, so that the height is gained (or lost) along a longer unrolled track.

* **When.** A leg is steeper than the bird sustains when its climb along the unrolled track,
  atan(dy / L), exceeds the full beat's steepest steady climb at the speed energy control's
  plan would fly it at (``energy.needed_speed`` at its foot: at least the cruise speed, at
  most the top of the band), or its descent is steeper than the full brake's steady descent
  at the cruise speed.  Both are the envelope's own steady path angles
  (``envelope.steady_angle``).
* **The circle.** Flown at the cruise speed V with the bank BANK_ROOM below course control's
  bank limit there (``turning.bank_limit``; the room, as a thermal's circle keeps, for the L1
  correction to tighten the turn): R = V^2 / (g tan phi), the radius of the level turn
  (``turning.track_radius``; a climbing or descending turn at that bank is tighter by
  cos(gamma), less than 1 % here).
* **How many turns.** In the circle the wing carries the weight at bank phi, so the steady
  climb and glide are those of the banked trim table (``turning.banked``: the normal force
  counts with cos phi).  A climb may use SLOPE_MARGIN of the full beat's steady climb there,
  and no more than energy control's own grade (``EnergyControl.sustained_slow``, the full
  beat's climb at the floor speed): above that grade the speed plan pays the climb from speed,
  speeds the bird up and the circle no longer fits the bank.  A descent may use SLOPE_MARGIN
  of the glide's (effort 0), not of the brake's: steeper than the glide energy control holds
  the wing and brakes, and the held wing's yaw damper has a third of the beating wing's
  authority (docs/model.md, "Turns"; measured on the descent in "Spirals").  n is the least
  integer that brings the leg's slope within that.
* **Where and which way.** The circle is tangent to the leg's chord at its midpoint (a node of
  the track there: its tangent is the chord), the bird enters it along the chord and, after n
  full turns, leaves it at the same point along the chord toward the target.  It turns to the
  side the next leg turns to; for the last target, or a next leg straight on, to the side the
  leg itself bends to from the heading the track enters it with; if neither, to the right
  (circling's default).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from .energy import EnergyControl, TrimTable
from .params import Scenario
from .turning import (
    BANK_ROOM,
    TRACK_STEP,
    GroundTrack,
    TurnControl,
    bank_limit,
    banked,
    track_radius,
)

#: The share of the banked steady climb (or descent) the spiral's unrolled slope may use: the
#: rest is the effort loop's headroom for the speed loop and the beat's rocking of the path
#: (a design choice, as energy control's margins; measured in docs/model.md, "Spirals").
SLOPE_MARGIN = 0.8


@dataclass(frozen=True)
class Spiral:
    """The circles inserted before target ``leg`` (SI, radians; X, Z in the horizontal)."""

    leg: int
    turns: int
    radius: float  # m
    side: int  # +1: turning right (clockwise seen from above), -1: left
    entry: tuple[float, float]  # the tangent point (X, Z), on the leg's chord
    centre: tuple[float, float]
    speed: float  # m/s, the cruise speed it is planned at
    bank: float  # rad, the bank of its level turn
    straight: float  # rad, the leg's slope along the track without the circles
    slope: float  # rad, ... with them
    allowed: float  # rad, the largest slope within the margin (signed as the leg)
    sustained: float  # rad, the straight steady climb (or descent) at ``plan_speed``
    plan_speed: float  # m/s, the speed energy control's plan would fly the straight leg at
    start: float = 0.0  # m along the track with its circles: where they begin (the tangent point)

    def text(self) -> str:
        """The verdict's words for it."""
        kind = "climb" if self.straight > 0.0 else "descent"
        side = "right" if self.side > 0 else "left"
        turns = "turn" if self.turns == 1 else "turns"
        return (
            f"by spiral: {self.turns} full {turns} to the {side} before it, {self.radius:.0f} m "
            f"in radius at {self.speed:.1f} m/s and {math.degrees(self.bank):.0f} deg of bank, "
            f"make the {abs(math.degrees(self.straight)):.0f} deg {kind} along the track a "
            f"{abs(math.degrees(self.slope)):.1f} deg one (straight, it sustains "
            f"{abs(math.degrees(self.sustained)):.1f} deg at {self.plan_speed:.1f} m/s, its "
            "plan's speed)"
        )


@dataclass(frozen=True)
class SpiralCourse:
    """The ground track with its circles, the circles of each target (None: none), and the
    track without them (``GroundTrack.through`` the targets)."""

    track: GroundTrack
    spirals: tuple[Spiral | None, ...]
    straight: GroundTrack


@dataclass(frozen=True)
class _Limits:
    speed: float
    bank: float
    radius: float
    descent: float  # straight steady braked descent at the speed (rad, < 0)
    climb_allowed: float
    descent_allowed: float


#: ``envelope.steady_angle``, handed in (the envelope imports this module).
Steady = Callable[[TrimTable, float, str], float]


def _limits(energy: EnergyControl, g: float, steady_angle: Steady) -> _Limits | None:
    """The spiral's speed, bank, radius and slopes (module text); None when the bird cannot
    bank at its cruise speed."""
    v = float(energy.cruise)
    phi = bank_limit(energy, v) - BANK_ROOM
    if phi <= 0.0:
        return None
    tab = energy.table
    descent = steady_angle(tab, v, "brake")
    turn = banked(tab, phi)
    climb_b = steady_angle(turn, v, "max")
    glide_b = steady_angle(turn, v, "glide")
    if not all(math.isfinite(a) for a in (descent, climb_b, glide_b)):
        return None
    return _Limits(
        speed=v,
        bank=phi,
        radius=track_radius(energy, g),
        descent=descent,
        climb_allowed=min(SLOPE_MARGIN * climb_b, energy.sustained_slow),
        descent_allowed=SLOPE_MARGIN * min(glide_b, 0.0),
    )


def _climb_limit(
    energy: EnergyControl, run: float, dy: float, g: float, steady_angle: Steady
) -> tuple[float, float]:
    """(speed m/s, steady climb rad) of a straight climb of ``dy`` over ``run`` m: the speed
    energy control's plan asks for at its foot (``energy.needed_speed``, at least the cruise
    speed, at most the top of its band) and the full beat's steady climb there."""
    from .energy import needed_speed

    need = needed_speed([(0.0, 0.0), (run, dy)], energy.v_protect, g, energy.sustained_slow)
    v = min(max(float(energy.cruise), need), float(energy.v_top))
    return v, steady_angle(energy.table, v, "max")


def _unit(x: float, z: float) -> tuple[float, float]:
    n = math.hypot(x, z)
    return (x / n, z / n) if n > 0.0 else (1.0, 0.0)


def _cross(a: tuple[float, float], b: tuple[float, float]) -> float:
    """> 0: b turns to the right of a (toward +Z from +X)."""
    return a[0] * b[1] - a[1] * b[0]


def _side(nodes: Sequence[tuple[float, float]], k: int, entering: tuple[float, float]) -> int:
    """Which way the circles before node k + 1 turn (module text): +1 right, -1 left."""
    a, b = nodes[k], nodes[k + 1]
    chord = _unit(b[0] - a[0], b[1] - a[1])
    if k + 2 < len(nodes):
        c = nodes[k + 2]
        turn = _cross(chord, _unit(c[0] - b[0], c[1] - b[1]))
        if abs(turn) > 1e-9:
            return 1 if turn > 0.0 else -1
    bend = _cross(entering, chord)
    if abs(bend) > 1e-9:
        return 1 if bend > 0.0 else -1
    return 1


def plan(scn: Scenario, energy: EnergyControl, steady: Steady) -> SpiralCourse:
    """The ground track course control flies (``turning.GroundTrack.through`` the targets),
    with the circles of every leg steeper than the bird sustains (module text).  Without such
    a leg the track is ``GroundTrack.through``'s own, unchanged."""
    h = float(scn.initial.heading)
    x0 = float(scn.initial.position[0])
    y0 = float(scn.initial.position[1])
    pts = scn.target_points
    flat = [(float(p[0]), float(p[2])) for p in pts]
    radius = track_radius(energy, scn.atmosphere.gravity)
    base = GroundTrack.through(x0, 0.0, (h, 0.0), flat, radius)
    none: tuple[Spiral | None, ...] = (None,) * len(pts)
    if not pts:
        return SpiralCourse(base, none, base)
    lim = _limits(energy, scn.atmosphere.gravity, steady)
    if lim is None:
        return SpiralCourse(base, none, base)
    heights = [y0, *[float(p[1]) for p in pts]]
    marks = (0.0, *base.marks)
    steep, trigger = [], {}
    for k in range(len(pts)):
        run, dy = marks[k + 1] - marks[k], heights[k + 1] - heights[k]
        angle = math.atan2(dy, run)
        if dy > 0.0:
            v_plan, limit = _climb_limit(energy, run, dy, scn.atmosphere.gravity, steady)
            if angle > limit:
                steep.append(k)
                trigger[k] = (v_plan, limit)
        elif angle < lim.descent:
            steep.append(k)
            trigger[k] = (lim.speed, lim.descent)
    if not steep:
        return SpiralCourse(base, none, base)
    # The track again with a node at the middle of each steep leg's chord (the circle's
    # tangent point); each leg's length along it without the circles.
    nodes = [(x0, 0.0), *flat]
    ext: list[tuple[float, float]] = []
    for k, p in enumerate(flat):
        if k in steep:
            a = nodes[k]
            ext.append((0.5 * (a[0] + p[0]), 0.5 * (a[1] + p[1])))
        ext.append(p)
    track = GroundTrack.through(x0, 0.0, (h, 0.0), ext, radius)
    ext_marks = (0.0, *track.marks)
    index = [int(np.searchsorted(track.s, m)) for m in ext_marks]  # the nodes' points
    pieces: list[tuple[int, np.ndarray, np.ndarray]] = []  # (after point i, circle X, Z)
    spirals: list[Spiral | None] = list(none)
    j = 0  # the node of ``ext`` before the current target's
    for k in range(len(pts)):
        if k not in steep:
            j += 1
            continue
        i_t = index[j + 1]  # the tangent point's
        length = ext_marks[j + 2] - ext_marks[j]
        dy = heights[k + 1] - heights[k]
        allowed = lim.climb_allowed if dy > 0.0 else lim.descent_allowed
        need = abs(dy) / math.tan(abs(allowed)) - length
        circle = 2.0 * math.pi * lim.radius
        turns = max(1, int(math.ceil(need / circle)))
        # The track's direction at the tangent point: the chord's (a node on the chord).
        a, b = nodes[k], nodes[k + 1]
        d = _unit(b[0] - a[0], b[1] - a[1])
        # The heading the track enters the leg with: its first chord from the leg's start.
        i_a = index[j]
        enter = _unit(
            float(track.x[i_a + 1] - track.x[i_a]), float(track.z[i_a + 1] - track.z[i_a])
        )
        side = _side(nodes, k, enter)
        # The unit normal toward the centre: the right of d is (-d_z, d_x).
        nx, nz = -side * d[1], side * d[0]
        tx, tz = float(track.x[i_t]), float(track.z[i_t])
        cx, cz = tx + lim.radius * nx, tz + lim.radius * nz
        m = max(int(math.ceil(turns * circle / TRACK_STEP)), 8)
        u = np.arange(1, m + 1) * (2.0 * math.pi * turns / m)
        px = cx - lim.radius * nx * np.cos(u) + lim.radius * d[0] * np.sin(u)
        pz = cz - lim.radius * nz * np.cos(u) + lim.radius * d[1] * np.sin(u)
        pieces.append((i_t, px, pz))
        spirals[k] = Spiral(
            leg=k,
            turns=turns,
            radius=lim.radius,
            side=side,
            entry=(tx, tz),
            centre=(cx, cz),
            speed=lim.speed,
            bank=lim.bank,
            straight=math.atan2(dy, length),
            slope=math.atan2(dy, length + turns * circle),
            allowed=allowed,
            sustained=trigger[k][1],
            plan_speed=trigger[k][0],
        )
        j += 2
    # Splice the circles in after their tangent points.
    xs, zs, start = [], [], 0
    firsts, spliced_in = [], 0  # each tangent point's index on the spliced track
    for i_t, px, pz in pieces:
        firsts.append(i_t + spliced_in)
        spliced_in += len(px)
        xs += [track.x[start : i_t + 1], px]
        zs += [track.z[start : i_t + 1], pz]
        start = i_t + 1
    xs.append(track.x[start:])
    zs.append(track.z[start:])
    x, z = np.concatenate(xs), np.concatenate(zs)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(z)))])
    # Each target's point, shifted by the circles spliced in before it.
    # A target's leg is a Dubins path where either of its pieces on ``ext`` is one.
    out_marks, laid = [], []
    j = 0
    for k in range(len(pts)):
        step = 2 if k in steep else 1
        laid.append(any(track.dubins[j : j + step]))
        j += step
        # (<=: a target straight above its tangent point lies at the end of its circles)
        i = index[j] + sum(len(px) for i_t, px, _ in pieces if i_t <= index[j])
        out_marks.append(float(s[i]))
    # The slopes along the track as spliced (its chords are a little shorter than the arcs),
    # and where on it each spiral's circles begin: its tangent point, shifted likewise.
    done = (0.0, *out_marks)
    circles = iter(firsts)  # the pieces are in the order of their legs
    for k, sp in enumerate(spirals):
        if sp is not None:
            dy = heights[k + 1] - heights[k]
            at = float(s[next(circles)])
            spirals[k] = replace(sp, slope=math.atan2(dy, done[k + 1] - done[k]), start=at)
    spliced = replace(track, x=x, z=z, s=s, marks=tuple(out_marks), dubins=tuple(laid))
    return SpiralCourse(spliced, tuple(spirals), base)


def progress(
    turn: TurnControl,
    state: np.ndarray,
    k: int,
    height: float,
    dt: float,
    radius: float,
    give_up: float,
) -> tuple[float, bool]:
    """How a target with a spiral before it (or a leg laid as a Dubins path, which may loop:
    ``turning.GroundTrack.through``) is judged in flight: along the unrolled track, as
    the planar flight judges its targets (``targeting``), not by the straight line to it, which
    the circles cross and swing past.  Returns how far (m) the bird lies past target ``k``
    along the track (negative: short of it) and whether it sees the target at ``height`` (m)
    more than ``give_up`` (rad) above or below the horizon along the track (farther than a
    few target ``radius`` from it).  ``dt``: the time (s) since ``turn`` last placed the bird
    on the track (its window ahead, as ``TurnControl.locate``'s)."""
    from . import kernel as K

    v = turn.airspeed(state) + 1.0
    s = turn.track.nearest(
        float(state[K.S_X]), float(state[K.S3_Z]), turn.s - 2.0, turn.s + 2.0 * v * dt + 2.0
    )
    run = turn.track.marks[k] - s
    dy = height - float(state[K.S_Y])
    near = max(4.0 * radius, 4.0)
    if run <= 0.0:  # at or past its mark along the track: the target is above or below it
        return -run, abs(dy) > near
    return -run, math.hypot(run, dy) > near and abs(math.atan2(dy, run)) > give_up


__all__ = ["SLOPE_MARGIN", "Spiral", "SpiralCourse", "plan", "progress"]
