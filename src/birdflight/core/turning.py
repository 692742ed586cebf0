"""Course control by bank-to-turn: energy control of a 3-D flight (``simulation.dynamics =
"6dof"``, ``control.search = "energy"``, ``control.lateral = "bank"``; docs/model.md, "Turns").

The course is planned twice.  In the horizontal plane, ``GroundTrack``: one smooth curve
through every target's (X, Z), each passed along the bisector of the leg before it and the
leg after it, so the turn at a target is shared between the two legs and begins before it;
where that curve would bend on less than half the bird's turn (``DUBINS_BEND`` of
``track_radius``), the leg is the shortest path of bounded curvature between the same points
and directions instead (Dubins: core/dubins.py), looping where it must.
In the vertical, energy control's own ``CoursePlan``, over the distance flown along that
ground track: the 3-D flight is handed to ``EnergyControl`` as a planar flight along the
unrolled track (``unrolled``), so speed, path angle and effort are those of the plane.

Each control cycle the lateral guidance is L1 (Park, Deyst & How 2004) in the horizontal
plane: the carrot is the point of the ground track L1 m from the bird, eta the angle from the
ground velocity to it, the lateral acceleration a = 2 V^2 sin(eta) / L1, led by the time the
bank servo and the beat take to turn a bank command into that acceleration (``led``), and the
bank that gives it in a level turn phi = atan(a / g), held within the bank limit the wing carries
(``bank_limit``).  The wing's normal force then has to carry the weight at that bank: the
pitch and effort loops are asked for the vertical part of the lift, which is N cos(phi) (their
trim table's normal force times cos phi), so they give 1 / cos(phi) more.  The yaw damper's
authority bounds the turn (``yaw_authority``): while the nose lags the path by more than the
sideslip that saturates the damper the bank falls, and the bank changes no faster than the
authority left over from holding the sideslip covers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from . import dubins
from . import kernel as K
from .energy import EnergyControl, TrimTable
from .params import Scenario
from .roll_control import REFERENCE_ROLL, REFERENCE_SIDESLIP, RollDesign, design

if TYPE_CHECKING:  # spiral.py imports this module: the types only
    from .spiral import Spiral, SpiralCourse

#: Spacing (m) of the ground track's points: a tenth of the smallest turn radius of a bird
#: (about 10 m) keeps its chords within 0.1 % of the arc.
TRACK_STEP = 0.5
#: The ground track runs on this far (m) straight past the last target.
TRACK_RUN_OUT = 5000.0
#: The steepest bank commanded (rad): the roll servo is designed for rolls of up to 30 deg
#: from wings level (its twist saturates at that error: roll_control.REFERENCE_ROLL).
BANK_CAP = REFERENCE_ROLL
#: A planned turn's bank lies this far (rad) below the bank limit at its speed, room for the L1
#: correction to tighten the turn (a design choice; a thermal's circle planned at the limit
#: itself left none: core/circling.py); spirals and the ground track's radius plan with it.
BANK_ROOM = math.radians(5.0)


#: The share of ``track_radius`` below which a leg's Hermite curve counts as too tight for
#: the bird, and is laid as a Dubins path instead (``GroundTrack.through``).  Bends down to
#: about half the radius are flown well: ``eagle_turns``'s first leg bends to 0.57 of it and
#: passes P1 0.9 m off, where a Dubins path would loop 290 m; measured on the random 3-D
#: courses (docs/model.md, "Dubins legs"): re-laid where tighter than 1 and 0.5 of it, the
#: +-120 deg rows work 51.0 / 50.8 % and 49.0 / 42.4 % (seeds 0 / 1), the +-10 deg rows
#: 76.9 / 68.5 % and 79.1 / 65.2 % (the Hermite's own, unchanged).  With ``top_speed``, at
#: 0.81 (the bird's tightest turn at its cruise) the +-120 deg rows 58.8 / 57.6 % against
#: 56.9 / 49.2 %, with the same loop in ``eagle_turns`` ("The turn's top speed"); with the
#: plan within the effort's cap as well, 62.7 % at either (seed 0).
DUBINS_BEND = 0.5
#: L1 of the lateral guidance in units of V tau_path (``TurnControl``): the best of 1.75-2.5
#: on the random 3-D courses with the command's lead (docs/model.md, "Lateral guidance").
L1_PATH_TIMES = 2.0
#: The sweep model's L1 (in V tau_path), flown without the lead: with the lead its random
#: 3-D courses worked half as often (docs/model.md, "The sweep model in 3-D, measured").
SWEEP_L1_PATH_TIMES = 2.5
#: The least share of the held wing's roll authority (its differential twist's L_delta) the
#: beat may leave the bank servo while the bird steers (``TurnControl.effort_cap``).
TWIST_SHARE = 0.5


def _unit(x: float, z: float) -> tuple[float, float]:
    n = math.hypot(x, z)
    return (x / n, z / n) if n > 0.0 else (1.0, 0.0)


def _hermite_curvature(
    a: tuple[float, float], ta: tuple[float, float], b: tuple[float, float],
    tb: tuple[float, float], samples: int = 201,
) -> float:  # fmt: skip
    """The largest curvature (1/m) of ``GroundTrack.through``'s cubic Hermite leg from ``a``
    along ``ta`` to ``b`` along ``tb`` (tangents as long as the chord), |x' z'' - z' x''| /
    |P'|^3 on ``samples`` points of its parameter."""
    chord = math.hypot(b[0] - a[0], b[1] - a[1])
    u = np.linspace(0.0, 1.0, samples)
    d00, d10, d01, d11 = 6 * u**2 - 6 * u, 3 * u**2 - 4 * u + 1, 6 * u - 6 * u**2, 3 * u**2 - 2 * u
    e00, e10, e01, e11 = 12 * u - 6, 6 * u - 4, 6 - 12 * u, 6 * u - 2
    px = [a[0], chord * ta[0], b[0], chord * tb[0]]
    pz = [a[1], chord * ta[1], b[1], chord * tb[1]]
    dx = d00 * px[0] + d10 * px[1] + d01 * px[2] + d11 * px[3]
    dz = d00 * pz[0] + d10 * pz[1] + d01 * pz[2] + d11 * pz[3]
    ex = e00 * px[0] + e10 * px[1] + e01 * px[2] + e11 * px[3]
    ez = e00 * pz[0] + e10 * pz[1] + e01 * pz[2] + e11 * pz[3]
    if (dx[:-1] * dx[1:] + dz[:-1] * dz[1:] <= 0.0).any():
        # The curve turns back on itself (a target straight behind, along the tangent): a cusp,
        # where its curvature has no bound, though along the line the cross product is 0.
        return math.inf
    speed = np.maximum(np.hypot(dx, dz), 1e-12)
    return float(np.max(np.abs(dx * ez - dz * ex) / speed**3))


@dataclass(frozen=True)
class GroundTrack:
    """The horizontal plan: points (X, Z) every ``TRACK_STEP`` m along the curve, their
    arc length ``s`` from the start, and ``marks``, the arc length at each target."""

    x: np.ndarray
    z: np.ndarray
    s: np.ndarray
    marks: tuple[float, ...]
    #: Per target: whether its leg was laid as a Dubins path (``through``'s ``radius``), which
    #: may loop: such a target is judged along the track, as one with a spiral before it.
    dubins: tuple[bool, ...] = ()

    @classmethod
    def through(
        cls,
        x0: float,
        z0: float,
        track: tuple[float, float],
        points: Sequence[tuple[float, float]],
        radius: float = 0.0,
    ) -> GroundTrack:
        """From (x0, z0) along the unit direction ``track`` through each of ``points`` (X, Z):
        cubic Hermite curves (Farin, Curves and Surfaces for CAGD, Ch. 7) between consecutive
        points, with the tangent at a target the bisector of the chords to it and from it (at
        the last target, the tangent a circular arc from the one before arrives with: the
        tangent before mirrored about the chord) and the tangents as long as the chord.

        ``radius`` (m, 0: none): the turn the track may ask for.  A leg whose Hermite curve
        bends tighter than ``DUBINS_BEND`` of it anywhere is the shortest path between the
        same two points and tangents whose turns are no tighter than ``radius``
        (``dubins.shortest``: arcs of that radius and a straight line, or three arcs), which
        may loop to get there."""
        nodes = [(x0, z0), *[(float(a), float(b)) for a, b in points]]
        tangents = [_unit(*track)]
        for k in range(1, len(nodes)):
            into = _unit(nodes[k][0] - nodes[k - 1][0], nodes[k][1] - nodes[k - 1][1])
            if k + 1 < len(nodes):
                out = _unit(nodes[k + 1][0] - nodes[k][0], nodes[k + 1][1] - nodes[k][1])
                both = (into[0] + out[0], into[1] + out[1])  # (0, 0) where the course turns back
                tangents.append(_unit(*both) if math.hypot(*both) > 1e-12 else into)
            else:  # the last: as a circular arc arrives, the tangent before it mirrored
                t = tangents[-1]  # about the chord (no S-bend to arrive along the chord)
                dot = t[0] * into[0] + t[1] * into[1]
                tangents.append(_unit(2.0 * dot * into[0] - t[0], 2.0 * dot * into[1] - t[1]))
        xs, zs = [np.array([x0])], [np.array([z0])]
        laid: list[bool] = []
        for k in range(len(nodes) - 1):
            (ax, az), (bx, bz) = nodes[k], nodes[k + 1]
            ends = nodes[k], tangents[k], nodes[k + 1], tangents[k + 1]
            laid.append(radius > 0.0 and DUBINS_BEND * radius * _hermite_curvature(*ends) > 1.0)
            if laid[-1]:
                px, pz = dubins.sample(dubins.shortest(*ends, radius), TRACK_STEP)
                px[-1], pz[-1] = bx, bz  # the target itself, not its round-off
                xs.append(px)
                zs.append(pz)
                continue
            chord = math.hypot(bx - ax, bz - az)
            n = max(2, int(math.ceil(chord / TRACK_STEP)))
            u = np.linspace(0.0, 1.0, n + 1)[1:]
            h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
            h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
            (tax, taz), (tbx, tbz) = tangents[k], tangents[k + 1]
            xs.append(h00 * ax + h10 * chord * tax + h01 * bx + h11 * chord * tbx)
            zs.append(h00 * az + h10 * chord * taz + h01 * bz + h11 * chord * tbz)
        end = tangents[-1]
        last = (nodes[-1][0], nodes[-1][1])
        run = np.arange(1, int(TRACK_RUN_OUT / TRACK_STEP) + 1) * TRACK_STEP
        xs.append(last[0] + end[0] * run)
        zs.append(last[1] + end[1] * run)
        x, z = np.concatenate(xs), np.concatenate(zs)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(z)))])
        counts = np.cumsum([1] + [len(a) for a in xs[1:-1]])  # index of each node
        marks = tuple(float(s[i - 1]) for i in counts[1:])
        return cls(x, z, s, marks, tuple(laid))

    def nearest(self, x: float, z: float, lo: float, hi: float) -> float:
        """Arc length of the point of the track nearest to (x, z), among its stretch from
        lo to hi (a window about the last one: a course that crosses itself is not confused),
        projected onto the chord on either side of the nearest of its points."""
        i0 = int(np.searchsorted(self.s, lo))
        i1 = max(int(np.searchsorted(self.s, hi)), i0 + 1)
        d = (self.x[i0:i1] - x) ** 2 + (self.z[i0:i1] - z) ** 2
        i = i0 + int(np.argmin(d))
        best, at = math.inf, float(self.s[i])
        for j in (i - 1, i):
            if j < 0 or j + 1 >= len(self.s):
                continue
            ax, az = self.x[j], self.z[j]
            cx, cz = self.x[j + 1] - ax, self.z[j + 1] - az
            length2 = cx * cx + cz * cz  # 0 where two targets stand one above the other
            u = min(max(((x - ax) * cx + (z - az) * cz) / length2, 0.0), 1.0) if length2 else 0.0
            gap = (ax + u * cx - x) ** 2 + (az + u * cz - z) ** 2
            if gap < best:
                best, at = gap, float(self.s[j] + u * (self.s[j + 1] - self.s[j]))
        return at

    def at(self, s: float) -> tuple[float, float]:
        """The point (X, Z) at arc length ``s``."""
        return float(np.interp(s, self.s, self.x)), float(np.interp(s, self.s, self.z))

    def carrot(self, x: float, z: float, s: float, reach: float) -> tuple[float, float]:
        """The first point of the track past arc length ``s`` that lies ``reach`` m from
        (x, z) (the point at s + reach when the bird is farther than that off the track)."""
        i0 = int(np.searchsorted(self.s, s))
        i1 = int(np.searchsorted(self.s, s + 2.0 * reach + 1.0))
        d = np.hypot(self.x[i0:i1] - x, self.z[i0:i1] - z)
        past = np.flatnonzero(d >= reach)
        if len(past) == 0 or d[0] >= reach:
            return self.at(s + reach)
        j = i0 + int(past[0])
        # Between the points j - 1 (inside the circle) and j (outside): linear in the distance.
        da, db = d[past[0] - 1], d[past[0]]
        u = (reach - da) / (db - da) if db > da else 1.0
        return (
            float(self.x[j - 1] + u * (self.x[j] - self.x[j - 1])),
            float(self.z[j - 1] + u * (self.z[j] - self.z[j - 1])),
        )


def bank_limit(energy: EnergyControl, v: float) -> float:
    """The steepest bank (rad) of a level turn at airspeed ``v`` that keeps the wing within
    energy control's angle-of-attack limit (``alpha_protect``, its level trim at the floor
    speed ``v_protect``): at a fixed angle of attack the lift grows with V^2 (Anderson,
    Introduction to Flight, Sect. 5.3), so the load factor there is n = (V / v_protect)^2 and
    the bank acos(1 / n); no more than BANK_CAP."""
    n = (v / energy.v_protect) ** 2
    return min(math.acos(1.0 / n), BANK_CAP) if n > 1.0 else 0.0


def track_radius(energy: EnergyControl, g: float) -> float:
    """The turn (m) the ground track plans the bird's sharp legs with (``GroundTrack.through``):
    the level turn at energy control's cruise speed V with the bank ``BANK_ROOM`` below the bank
    limit there, V^2 / (g tan phi), as a spiral's circle is planned (core/spiral.py); 0 (no
    bound) where the bird cannot bank at its cruise."""
    v = float(energy.cruise)
    phi = bank_limit(energy, v) - BANK_ROOM
    return v * v / (g * math.tan(phi)) if phi > 0.0 else 0.0


def top_speed(energy: EnergyControl, g: float) -> float:
    """The top of energy control's speed band (m/s) for a bird that steers along a ground track
    (``control.lateral = "course"``): the fastest airspeed at which it still turns the track's
    radius R (``track_radius``) within its bank limit, the room BANK_ROOM that R leaves used
    up, v^2 = g R tan(bank_limit(v)) (the level turn of ``track_radius``); no more than the
    band's own top, ``v_top``.  Faster, every bend the track was laid with is wider than the
    bird can fly: the plan's speed for the climbs ahead, which the plane's band allows up to
    1.6 times the cruise, is what carried the bird wide of its turns (docs/model.md, "The
    turn's top speed").  For the eagle, whose limit above 14 m/s is BANK_CAP, that is
    V sqrt(tan 30 deg / tan 25 deg) = 1.11 times its cruise V."""
    r = track_radius(energy, g)
    lo, hi = float(energy.cruise), float(energy.v_top)
    if r <= 0.0 or hi <= lo:
        return hi

    def room(v: float) -> float:  # > 0: the turn of radius R is within the limit at v
        return math.tan(bank_limit(energy, v)) - v * v / (g * r)

    if room(hi) >= 0.0:
        return hi
    for _ in range(60):  # room(lo) > 0: at the cruise the turn is BANK_ROOM below the limit
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if room(mid) >= 0.0 else (lo, mid)
    return lo


def effort_cap(scn: Scenario) -> float:
    """The most effort (beat weight) while the bird steers along a course: the twist rolls the
    beating wing 1 + x w times as hard as the held one (x = L_beat / L_held - 1, w the beat
    weight: the bank servo's gain schedule, ``roll_control._twist_schedule``); the cap is the
    weight where that falls to TWIST_SHARE.  At the full beat the path stopped following the
    bank: the beating wing's side force per sideslip is many times the held wing's, and the
    damper leaves the climb 7-10 deg of it (docs/model.md, "Turns", "A cap on the effort in a
    turn").  A weight chosen from the twist's share, not a cure of that.  1 (no cap) where
    the schedule is off."""
    x = design(scn).twist_ratio
    return (TWIST_SHARE - 1.0) / x if x < TWIST_SHARE - 1.0 else 1.0


def banked(tab: TrimTable, bank: float) -> TrimTable:
    """The trim table of the vertical plane at roll ``bank``: the wing's normal force counts
    with its vertical part, N cos(bank); thrust and power are the same."""
    c = math.cos(bank)
    return replace(tab, normal=tab.normal * c, normal_swing=tab.normal_swing * c)


def attitude(state: np.ndarray) -> tuple[float, float, float]:
    """(yaw, pitch, roll) of a 3-D state (rad; ``kernel.euler_angles``)."""
    q = state[K.S3_QW], state[K.S3_QX], state[K.S3_QY], state[K.S3_QZ]
    return K.euler_angles(*q)


def sideslip(state: np.ndarray, wind: tuple[float, float]) -> float:
    """The sideslip of a 3-D state (rad, air from the right positive: atan2(-u_z, |u_plane|)
    of the body's air, as the yaw damper measures it in the kernel)."""
    from .kernel_sixdof import rotation

    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(
        state[K.S3_QW], state[K.S3_QX], state[K.S3_QY], state[K.S3_QZ]
    )
    ux, uy, uz = wind[0] - state[K.S_VX], wind[1] - state[K.S_VY], -state[K.S3_VZ]
    ubx = r00 * ux + r10 * uy + r20 * uz
    uby = r01 * ux + r11 * uy + r21 * uz
    ubz = r02 * ux + r12 * uy + r22 * uz
    return math.atan2(-ubz, math.hypot(ubx, uby))


@dataclass(frozen=True)
class YawAuthority:
    """What the yaw damper's differential sweep can do at one airspeed and beat weight
    (docs/model.md, "Turns", "The yaw damper's authority"): every moment derivative of the
    3-D tunnel grows with the dynamic pressure, V^2, the rate derivatives with V (Etkin &
    Reid, Dynamics of Flight, Ch. 5: their coefficients are taken per p b / 2V), from the
    design's values at its speed."""

    moment: float  # N m, the sweep authority's yaw, N_s s_max
    hold: (
        float  # rad, the sideslip it holds against the weathercock instability, N_s s_max / N_beta
    )
    bank_rate: float  # rad/s, the steepest roll rate whose adverse yaw and turn it covers whole
    saturates: float  # rad, the sideslip at which the damper's sweep reaches its authority

    def roll_rate(self, beta: float) -> float:
        """The steepest change of the bank command (rad/s) at sideslip ``beta``: the rate the
        authority left over from holding that sideslip covers, ``bank_rate`` (1 - |beta| /
        hold): the whole rate at zero sideslip, none at the sideslip the sweep holds."""
        return self.bank_rate * max(0.0, 1.0 - abs(beta) / self.hold)


def yaw_authority(
    scn: Scenario, v: float, effort: float, d: RollDesign | None = None
) -> YawAuthority:
    """The yaw damper's authority at airspeed ``v`` and effort ``effort`` (``YawAuthority``).
    Its sweep derivative is the held wing's times 1 + w (N_s,beat / N_s,held - 1) at the beat
    weight w (the effort, 0 while energy control brakes or the phase holds the wing), as the
    kernel schedules its gains.  The roll rate p costs N_p p of it (the adverse yaw the damper
    cancels) and the turn's own yaw rate, g sin(phi) / V, costs I_yy g cos(phi) phi' / V to
    follow: the bank may change no faster than the authority covers (``YawAuthority.roll_rate``:
    what is left of it after holding the sideslip flown)."""
    d = design(scn) if d is None else d
    flapping = scn.phases[0].mode == "flap"
    w = min(max(effort, 0.0), 1.0) if flapping else 0.0
    q = (v / d.speed) ** 2  # dynamic pressure over the design's
    moment = d.n_sweep * (1.0 + w * d.beat_ratio) * d.sweep_max * q
    hold = moment / (d.n_beta * q) if d.n_beta > 0.0 else math.inf
    g = scn.atmosphere.gravity
    cost = abs(d.n_p) * (v / d.speed) + d.i_yy * g / max(v, 1.0)
    # The damper's sideslip gain puts its authority at REFERENCE_SIDESLIP on the held wing;
    # the kernel divides it by 1 + w (beat ratio), so the beating wing saturates later.
    saturates = REFERENCE_SIDESLIP * (1.0 + w * d.beat_ratio)
    return YawAuthority(moment, hold, moment / cost, saturates)


class TurnControl:
    """Energy control of a 3-D flight along a ground track, with bank-to-turn (module text).

    ``choose`` returns the pitch set-point, the effort and the bank command for the next
    cycle; ``unrolled`` holds the targets in the vertical plane it hands energy control."""

    def __init__(
        self, scn: Scenario, energy: EnergyControl, course: SpiralCourse | None = None
    ) -> None:
        """``course``: the ground track to fly with the circles of its spirals, as
        ``spiral.plan`` lays it (course control's set-up hands it in); without it the track
        through the targets, ``GroundTrack.through``, with no circles."""
        self.scn, self.energy = scn, energy
        self.h = scn.initial.heading
        pts = scn.target_points
        x0 = float(scn.initial.position[0])
        if course is None:
            track = GroundTrack.through(
                x0,
                0.0,
                (float(self.h), 0.0),
                [(p[0], p[2]) for p in pts],
                track_radius(energy, scn.atmosphere.gravity),
            )
            spirals: tuple[Spiral | None, ...] = (None,) * len(pts)
        else:
            track, spirals = course.track, course.spirals
        self.track = track
        #: The circles before each target (None: none; core/spiral.py).
        self.spirals = spirals
        self.x0 = x0
        # The targets in the unrolled vertical plane: X = x0 + h s at each target's mark.
        self.unrolled = [
            (x0 + self.h * s, float(p[1])) for s, p in zip(self.track.marks, pts, strict=True)
        ]
        self.s = 0.0  # arc length of the bird's nearest track point
        # L1 of the lateral loop: V times L1_PATH_TIMES of the vertical loop's path time
        # constant, beyond the vertical loop's reach (docs/model.md, "Lateral guidance").
        sweep = scn.control.model == "sweep"
        self.l1_time = (SWEEP_L1_PATH_TIMES if sweep else L1_PATH_TIMES) * energy.tau_path
        self.bank = 0.0
        self.limit = 0.0
        self.servo = design(scn)  # the bank servo's and yaw damper's derivatives and gains
        # The lead of the lateral acceleration asked (docs/model.md, "Lateral guidance"): the
        # bank servo follows a ramp 2 zeta / omega_n behind its command, and the beat-mean
        # force of the banked wing follows the bank about half a beat later: 0.56 s for the
        # eagle, where the path's turn was measured 0.52-0.74 s behind the bank command on six
        # of seven courses.  L1 asks that much earlier: the lead adds the time times the rate
        # of its ask, taken over one beat (the beat's rocking of the path cancels over its own
        # period).  Not for the sweep model, whose sweep couples pitch into roll.
        self.lead = (
            0.0 if sweep else 2.0 * self.servo.damping / self.servo.omega + 0.5 / scn.beat.frequency
        )
        #: The lateral accelerations (m/s^2) L1 asked in the cycles of the last beat.
        self.asked_history: list[float] = []
        self.effort_cap = effort_cap(scn)
        # The vertical loops plan with ``energy``'s table, which for a course is already cut at
        # the cap (``sweep_attitude.energy_control``, as the spiral plan and the envelope are).
        self.table = energy.table
        #: Per cycle: (X, arc length s, bank limit, bank command, eta, L1, sideslip, the bank
        #: L1 asked), SI and radians.
        self.log: list[tuple[float, ...]] = []

    def yaw_floor(self, beta: float) -> float:
        """The least effort at sideslip ``beta`` (docs/model.md, "Turns"): the held wing's
        sweep yaws the finless bird 1 + (beat ratio) times less than the full beat's, and a
        braked wing let a sideslip past the damper's authority build to a roll-over.  Past the
        held wing's saturating sideslip the beat weight rises to the one whose damper
        saturates at ``beta``, up to the full beat; -1 (no floor) below it or while the
        phase holds the wing."""
        ratio = self.servo.beat_ratio
        if ratio <= 0.0 or self.scn.phases[0].mode != "flap":
            return -1.0
        # yaw_authority's saturating sideslip, REFERENCE_SIDESLIP (1 + w ratio), at beta
        w = (abs(beta) / REFERENCE_SIDESLIP - 1.0) / ratio
        return min(w, 1.0) if w > 0.0 else -1.0

    def led(self, a: float, dt: float) -> float:
        """The lateral acceleration ``a`` that L1 asks this cycle of ``dt`` s, led by
        ``lead``: a + lead times its change over the last beat's cycles (``a`` itself until a
        beat has passed)."""
        n = max(1, round(1.0 / (self.scn.beat.frequency * dt)))  # cycles a beat
        hist = self.asked_history
        hist.append(a)
        del hist[: -n - 1]
        if len(hist) <= n:
            return a
        return a + self.lead * (a - hist[0]) / (n * dt)

    def airspeed(self, state: np.ndarray) -> float:
        wx, wy = self.scn.wind.velocity
        return math.sqrt(
            (state[K.S_VX] - wx) ** 2 + (state[K.S_VY] - wy) ** 2 + state[K.S3_VZ] ** 2
        )

    def locate(self, state: np.ndarray, dt: float) -> float:
        """The bird's arc length along the track (its nearest point within a window ahead of
        the last one: at most twice what it can fly in ``dt`` on, a little back)."""
        v = self.airspeed(state) + 1.0
        self.s = self.track.nearest(
            float(state[K.S_X]), float(state[K.S3_Z]), self.s - 2.0, self.s + 2.0 * v * dt + 2.0
        )
        return self.s

    def unroll(self, state: np.ndarray) -> np.ndarray:
        """The planar state energy control sees: at X = x0 + h s, moving along the track at
        the horizontal ground speed."""
        flat = state.copy()
        flat[K.S_X] = self.x0 + self.h * self.s
        wx, _ = self.scn.wind.velocity
        flat[K.S_VX] = wx + self.h * math.hypot(state[K.S_VX] - wx, state[K.S3_VZ])
        return flat

    def choose(
        self,
        state: np.ndarray,
        aim: tuple[float, float],
        ahead: Sequence[tuple[float, float]],
        dt: float,
    ) -> tuple[float, float, float]:
        """(pitch set-point, effort, bank command) for the next cycle from the 3-D ``state``;
        ``aim`` and ``ahead`` in the unrolled plane (``unrolled``, or the level line after the
        course)."""
        e = self.energy
        self.locate(state, dt)
        flat = self.unroll(state)
        _, _, roll = attitude(state)
        v = self.airspeed(state)
        # The vertical loops at the bird's bank: they ask for the vertical part of the lift.
        e.table = banked(self.table, max(min(roll, 0.5 * math.pi - 0.1), -0.5 * math.pi + 0.1))
        try:
            body, effort = e.choose(flat, aim, ahead)
        finally:
            e.table = self.table
        gamma = e.measure(flat)[1]
        # The set-point is a pitch: at bank phi the angle of attack tilts with the lift, so the
        # nose rises above the path by alpha cos(phi) (for small sideslip and alpha).
        pitch = body + (body - gamma) * (math.cos(roll) - 1.0)  # exactly ``body`` wings level
        # Lateral guidance: L1 in the horizontal plane.
        x, z = float(state[K.S_X]), float(state[K.S3_Z])
        gx, gz = float(state[K.S_VX]), float(state[K.S3_VZ])
        vh = math.hypot(gx, gz)
        g = self.scn.atmosphere.gravity
        reach = max(vh * self.l1_time, 2.0)
        dx, dz = _unit(gx, gz)
        cx, cz = self.track.carrot(x, z, self.s, reach)
        ex, ez = cx - x, cz - z
        sin_eta = (ex * -dz + ez * dx) / max(math.hypot(ex, ez), 1e-9)  # > 0: carrot right
        cos_eta = (ex * dx + ez * dz) / max(math.hypot(ex, ez), 1e-9)
        eta = math.atan2(sin_eta, cos_eta)
        a = self.led(2.0 * vh * vh * math.sin(eta) / reach, dt)
        self.limit = bank_limit(e, v)
        asked = min(max(math.atan(a / g), -self.limit), self.limit)
        # The yaw damper's authority bounds the turn (docs/model.md, "Turns").  While the
        # nose lags the path (the sideslip on the bank's side: air from the right in a right
        # turn) by more than the sideslip at which the damper's sweep saturates, the bank falls
        # with it, to wings level at half the sideslip the sweep holds: the path then turns no
        # faster than the nose follows.  And the bank changes no faster than the damper covers
        # the roll rate's adverse yaw and the turn's yaw rate with the authority that holding
        # the sideslip leaves it (docs/model.md, "Turns": "Bank rate").
        beta = sideslip(state, self.scn.wind.velocity)
        effort = max(min(effort, self.effort_cap), self.yaw_floor(beta))
        auth = yaw_authority(self.scn, v, effort, self.servo)
        lag = beta if asked >= 0.0 else -beta
        if lag > auth.saturates:
            span = max(0.5 * auth.hold - auth.saturates, 1e-6)
            asked *= max(0.0, 1.0 - (lag - auth.saturates) / span)
        step = auth.roll_rate(beta) * dt
        self.bank = min(max(asked, self.bank - step), self.bank + step)
        self.log.append(
            (float(state[K.S_X]), self.s, self.limit, self.bank, eta, reach, beta, asked)
        )
        return pitch, effort, self.bank


__all__ = [
    "BANK_ROOM",
    "DUBINS_BEND",
    "GroundTrack",
    "TurnControl",
    "YawAuthority",
    "bank_limit",
    "banked",
    "effort_cap",
    "sideslip",
    "top_speed",
    "track_radius",
    "yaw_authority",
]
