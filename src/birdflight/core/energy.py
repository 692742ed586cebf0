"""Energy control: the bird's airspeed and path together, with the flapping effort as a second
control beside the body angle (``control.search = "energy"``; docs/model.md, "Energy control").

The design is total-energy control (Lambregts 1983, AIAA 83-2239) on beat-mean forces: the
effort sets the rate of the bird's total energy, the body angle how it is split between height
and speed.  Each control cycle (a quarter of a wingbeat):

1. **Measure** the airspeed V and the air-path angle gamma of the current state.
2. **Guide**: proportional navigation toward the last target (Zarchan, Tactical and Strategic
   Missile Guidance, Ch. 2), gamma' = N V sin(lambda - gamma) / R with lambda the line of sight,
   R the range and N = 3; toward any other, trajectory shaping that arrives along the bisector
   of the line of sight and the next leg; plus a pursuit term.
3. **Limit** the path by speed priority (``speed_priority``) and by the ground.
4. **Ask** for the beat-mean forces that give this turn and the speed change toward the cruise
   speed, in the flight-path frame of Eqs 1-2:
       T = m V'_cmd + W sin(gamma),   N = W cos(gamma) + m V gamma'_cmd,
   with V'_cmd = (V_cruise - V) / tau_V (``phugoid_time``).
5. **Invert the bird's trim table** (``TrimTable``: beat-mean thrust and normal force over
   speed, angle of attack and effort, from the flight kernel itself) for the angle of attack and
   effort that give them.  The body angle set-point is gamma + alpha plus a lead for the servo;
   the effort is held within -1 (the full air brake) and 1 (the scenario's full beat), through
   0, the glide pose.

Every gain is a property of the bird, not a number tuned for one eagle: tau_V comes from the
phugoid, the servo and path time constants from the beat frequency, the force-to-angle
inversion from the bird's own table.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from . import kernel as K
from .memo import Recent
from .params import Phase, Scenario

#: Proportional-navigation constant: 3 to 5 is the usual range; 3 needs the least manoeuvre
#: for a stationary target (Zarchan, Ch. 2).
NAV_CONSTANT = 3.0
#: The lag of a beat-mean force behind the wing's angle of attack, in wingbeats: the mean
#: over one period of a signal delays it by half the period.  The path guidance looks ahead by
#: it (``EnergyControl.choose``).
BEAT_LAG = 0.5
#: Samples of one wingbeat for each beat mean of the trim table.
BEAT_SAMPLES = 24
#: Angles of attack (body angle minus air-path angle) of the trim table, rad.
ALPHAS = np.radians(np.arange(-12.0, 42.1, 2.0))
#: Factor on the height of each climb in the energy plan (``EnergyControl.needed_speed``): the
#: flown path is longer than the straight legs, and the pull-ups into and out of a climb cost
#: induced drag, so the plan carries a fifth more kinetic energy into a climb than its height.
PLAN_MARGIN = 1.2
#: Efforts of the trim table: -1 is the full air brake, 0 holds the glide pose, 1 is the
#: scenario's beat.
EFFORTS = np.array([-1.0, -0.5, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0])


@njit(cache=True)
def _invert(th, no, pw, alphas, normal, alpha, thrust, power):
    """``TrimTable.forces`` for one speed: per effort column k of the (na, ne) tables, the
    angle of attack on the rising branch of the normal force (up to its peak) where it equals
    ``normal`` (the nearer end when it never does), and the thrust and power there."""
    na, ne = no.shape
    for k in range(ne):
        top = 0
        for j in range(na):
            if no[j, k] > no[top, k]:
                top = j
        j, u = 0, 0.0
        if normal >= no[top, k]:
            j = top
        elif normal > no[0, k]:
            j = 0
            while no[j + 1, k] < normal:
                j += 1
            u = (normal - no[j, k]) / (no[j + 1, k] - no[j, k])
        jj = min(j + 1, na - 1)
        alpha[k] = (1 - u) * alphas[j] + u * alphas[jj]
        thrust[k] = (1 - u) * th[j, k] + u * th[jj, k]
        power[k] = (1 - u) * pw[j, k] + u * pw[jj, k]


@dataclass(frozen=True)
class TrimTable:
    """Beat-mean forces of the bird held in the air: thrust, normal force and power over
    (speed, angle of attack, effort), in N and W; the weight ``weight`` N and ``mass`` kg."""

    speeds: np.ndarray
    alphas: np.ndarray
    efforts: np.ndarray
    thrust: np.ndarray  # (nv, na, ne)
    normal: np.ndarray
    power: np.ndarray
    #: Half the peak-to-peak swing of the normal force within the beat, N (nv, na, ne).
    normal_swing: np.ndarray
    weight: float
    mass: float
    #: (nv, ne) rad or None: the least angle of attack at each speed and effort at which the
    #: bird's pitch control holds it (the sweep model's: ``sweep_attitude.pitch_floor``).  Where
    #: it is given, ``forces`` and everything built on it see only the efforts that can carry
    #: the asked normal force at or above it (``_held``).
    alpha_floor: np.ndarray | None = None
    #: The last speed asked of ``_at_speed`` and its answer, as one tuple in a one-item list
    #: (a control cycle asks several times at one speed; the studio's threads share a table,
    #: and reading or replacing the tuple is one step for each of them).
    _memo: list = field(
        default_factory=lambda: [(None, None)], init=False, repr=False, compare=False
    )

    def _at_speed(self, v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The (na, ne) thrust, normal force and power at speed ``v``, linear in speed."""
        last_v, last = self._memo[0]
        if last_v == v:
            return last
        sp = self.speeds
        x = min(max(v, sp[0]), sp[-1])
        i = min(int(np.searchsorted(sp, x)) - 1, len(sp) - 2)
        i = max(i, 0)
        u = (x - sp[i]) / (sp[i + 1] - sp[i])
        mix = lambda a: (1 - u) * a[i] + u * a[i + 1]  # noqa: E731
        out = mix(self.thrust), mix(self.normal), mix(self.power)
        self._memo[0] = (v, out)
        return out

    def floor_at(self, v: float) -> np.ndarray | None:
        """The (ne,) least angles of attack (rad) the pitch control holds at speed ``v``
        (``alpha_floor``, linear in speed), or None."""
        if self.alpha_floor is None:
            return None
        sp = self.speeds
        x = min(max(v, sp[0]), sp[-1])
        i = max(min(int(np.searchsorted(sp, x)) - 1, len(sp) - 2), 0)
        u = (x - sp[i]) / (sp[i + 1] - sp[i])
        return np.asarray((1 - u) * self.alpha_floor[i] + u * self.alpha_floor[i + 1])

    def held(
        self, v: float, normal: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``forces`` with the effort of each column: (alpha, thrust, power, effort), each
        (ne,).  Without ``alpha_floor`` the efforts are the table's.  With it, the efforts whose
        angle of attack for ``normal`` lies below their floor are out of the pitch control's
        reach: each such column is replaced by the edge of the efforts that reach it (the
        effort where angle and floor meet, linear between columns), so the efforts run up to
        that edge and no further.  When no effort reaches it, every column is the effort that
        comes nearest, its angle raised to its floor (the wing then gives more than
        ``normal``)."""
        th, no, pw = self._at_speed(v)
        ne = len(self.efforts)
        alpha, thrust, power = np.empty(ne), np.empty(ne), np.empty(ne)
        _invert(th, no, pw, self.alphas, normal, alpha, thrust, power)
        effort = self.efforts.copy()
        floor = self.floor_at(v)
        if floor is None:
            return alpha, thrust, power, effort
        gap = alpha - floor  # >= 0: the pitch control holds this effort at this normal force
        best = int(np.argmax(gap))
        if gap[best] < 0.0:
            a = float(floor[best])
            t = float(np.interp(a, self.alphas, th[:, best]))
            q = float(np.interp(a, self.alphas, pw[:, best]))
            e = float(effort[best])
            return np.full(ne, a), np.full(ne, t), np.full(ne, q), np.full(ne, e)
        lo, hi = best, best
        while lo > 0 and gap[lo - 1] >= 0.0:
            lo -= 1
        while hi < ne - 1 and gap[hi + 1] >= 0.0:
            hi += 1
        cols = (alpha, thrust, power, effort)
        for inner, outer, rng in ((hi, hi + 1, range(hi + 1, ne)), (lo, lo - 1, range(lo))):
            if 0 <= outer < ne:
                u = gap[inner] / (gap[inner] - gap[outer])
                edge = [(1 - u) * c[inner] + u * c[outer] for c in cols]
                for k in rng:
                    for c, x in zip(cols, edge, strict=True):
                        c[k] = x
        return alpha, thrust, power, effort

    def forces(self, v: float, normal: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For each effort of the table: the angle of attack that gives the beat-mean normal
        force ``normal`` at speed ``v`` (the highest-lift angle when none does), and the thrust
        and power there.  Returns (alpha, thrust, power), each (ne,); with ``alpha_floor``,
        those of ``held``."""
        alpha, thrust, power, _ = self.held(v, normal)
        return alpha, thrust, power

    def solve(self, v: float, normal: float, thrust: float) -> tuple[float, float, float]:
        """The angle of attack and effort that give beat-mean ``normal`` and ``thrust`` (N) at
        speed ``v``, the effort held within the table's (-1 to 1); returns (alpha, effort,
        thrust left over: what the effort could not give, positive when more was asked than the
        beat gives)."""
        alpha, t_e, _, e = self.held(v, normal)
        if thrust <= t_e[0]:
            return float(alpha[0]), float(e[0]), float(thrust - t_e[0])
        if thrust >= t_e[-1]:
            return float(alpha[-1]), float(e[-1]), float(thrust - t_e[-1])
        k = int(np.flatnonzero(t_e >= thrust)[0]) - 1
        u = (thrust - t_e[k]) / (t_e[k + 1] - t_e[k])
        return (
            float((1 - u) * alpha[k] + u * alpha[k + 1]),
            float(e[k] + u * (e[k + 1] - e[k])),
            0.0,
        )

    def level(self, v: float) -> tuple[float, float, float] | None:
        """Level, steady flight at ``v``: (alpha, effort, beat-mean power W), None when the full
        beat cannot hold it (or the lift cannot carry the weight)."""
        alpha, t_e, p_e, eff = self.held(v, self.weight)
        _, no, _ = self._at_speed(v)
        if no.max(axis=0)[-1] < self.weight or t_e[-1] < 0.0:
            return None
        if t_e[0] >= 0.0:  # braking still leaves a net forward force: never in level flight
            return float(alpha[0]), float(eff[0]), float(p_e[0])
        k = int(np.flatnonzero(t_e >= 0.0)[0]) - 1
        u = -t_e[k] / (t_e[k + 1] - t_e[k])
        e = eff[k] + u * (eff[k + 1] - eff[k])
        return (
            float((1 - u) * alpha[k] + u * alpha[k + 1]),
            float(e),
            float((1 - u) * p_e[k] + u * p_e[k + 1]),
        )

    def min_level_speed(self) -> float:
        """The least speed at which the full beat holds level flight (bisection on the table)."""
        ok = [float(v) for v in self.speeds if self.level(float(v)) is not None]
        if not ok:
            raise ValueError("this bird cannot hold level flight at any speed of its table")
        hi = ok[0]
        i = int(np.searchsorted(self.speeds, hi))
        if i == 0:
            return hi
        lo = float(self.speeds[i - 1])
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if self.level(mid) is not None else (mid, hi)
        return hi

    def capped(self, top: float) -> TrimTable:
        """The table of the efforts up to ``top`` (within the table's): the columns above it
        left out and one at ``top`` itself, linear between the columns on either side, so its
        full beat is ``top``.  The table itself when ``top`` is its last effort or more."""
        ef = self.efforts
        if top >= float(ef[-1]):
            return self
        top = max(top, float(ef[0]))
        k = max(int(np.searchsorted(ef, top)) - 1, 0)  # ef[k] <= top < ef[k + 1]
        u = (top - float(ef[k])) / (float(ef[k + 1]) - float(ef[k]))

        def cut(a: np.ndarray) -> np.ndarray:
            if u == 0.0:  # top is a column of the table: end there
                return a[..., : k + 1].copy()
            edge = (1.0 - u) * a[..., k] + u * a[..., k + 1]
            return np.concatenate([a[..., : k + 1], edge[..., None]], axis=-1)

        floor = None if self.alpha_floor is None else cut(self.alpha_floor)
        return replace(
            self,
            efforts=cut(ef),
            thrust=cut(self.thrust),
            normal=cut(self.normal),
            power=cut(self.power),
            normal_swing=cut(self.normal_swing),
            alpha_floor=floor,
        )

    def thrust_range(self, v: float, normal: float) -> tuple[float, float]:
        """Beat-mean thrust with the full brake and with the full beat, at ``v`` carrying the
        normal force ``normal`` (N)."""
        _, t_e, _ = self.forces(v, normal)
        return float(t_e.min()), float(t_e.max())

    def min_power_speed(self) -> float:
        """The speed of least beat-mean power in level flight (a parabola through the three
        table speeds around the least)."""
        rows = [(v, lv[2]) for v in self.speeds if (lv := self.level(float(v))) is not None]
        if not rows:
            raise ValueError("this bird cannot hold level flight at any speed of its table")
        v, p = np.array(rows).T
        i = int(np.argmin(p))
        if 0 < i < len(v) - 1:
            a, b, _ = np.polyfit(v[i - 1 : i + 2], p[i - 1 : i + 2], 2)
            if a > 0:
                return float(min(max(-b / (2 * a), v[i - 1]), v[i + 1]))
        return float(v[i])


def phugoid_time(v: float, g: float) -> float:
    """tau_V = sqrt(2) V / g, the speed loop's time constant: the phugoid's time scale
    (Lanchester; its angular frequency is sqrt(2) g / V)."""
    return math.sqrt(2.0) * max(v, 1.0) / g


def speed_priority(
    tab: TrimTable, v: float, gamma: float, floor: float, top: float, g: float
) -> tuple[float, float]:
    """The path angles (low, high; rad) within which the bird's speed still heads back into
    [floor, top] (Lambregts 1983's speed priority): a climb no steeper than the full beat holds
    while the speed recovers toward ``floor`` over the phugoid time, a dive no steeper than the
    full brake holds while it falls toward ``top``.  Above ``floor`` this permits a zoom climb
    on the bird's speed, below ``top`` a dive that gains it."""
    w, m = tab.weight, tab.mass
    t_lo, t_hi = tab.thrust_range(v, w * math.cos(gamma))
    tau_v = phugoid_time(v, g)
    s_hi = (t_hi - m * (floor - v) / tau_v) / w
    s_lo = (t_lo - m * (top - v) / tau_v) / w
    return math.asin(min(max(s_lo, -1.0), 1.0)), math.asin(min(max(s_hi, -1.0), 1.0))


def stall_speed(scn: Scenario) -> float:
    """Speed at which the wing at its largest lift coefficient carries the weight (m/s)."""
    w = scn.bird.mass * scn.atmosphere.gravity
    cl = scn.aero.max_lift_coefficient if scn.aero.stall else 1.6
    return math.sqrt(2 * w / (scn.atmosphere.sea_level_density * scn.wing.area * cl))


def _table_key(scn: Scenario, phase: Phase | None = None) -> str:
    parts = (scn.bird, scn.wing, scn.aero, scn.beat, scn.atmosphere, scn.phases[0])
    key = "|".join(p.model_dump_json() for p in parts) + f"|{_table_height(scn)}"
    return key if phase is None else key + "|held " + _held_phase(scn, phase).model_dump_json()


def _held_phase(scn: Scenario, phase: Phase) -> Phase:
    """The table's one phase for a table of ``phase``: its pose and profile drag resolved (a
    ``land`` phase's default pose and Cd0 of 0.40), beaten about with the effort."""
    return Phase(
        start=0.0,
        mode="flap",
        pose=phase.resolved_pose(),
        profile_drag=phase.resolved_profile_drag(scn.aero.profile_drag),
    )


def _table_height(scn: Scenario) -> float:
    """The height the table is computed at: the start's, to the nearest 100 m (the air's
    density changes by about 1 % over 100 m), so moving the start does not rebuild it."""
    return float(round(scn.initial.position[1], -2))


def _trim_table(scn: Scenario, phase: Phase | None = None) -> TrimTable:
    one = Phase(start=0.0, mode="flap", pose=scn.phases[0].pose)
    held = scn.model_copy(
        update={
            "phases": [one if phase is None else _held_phase(scn, phase)],
            "control": scn.control.model_copy(
                update={"model": "moment", "search": "energy", "body_angle": [(0.0, 0.0)]}
            ),
            "wind": scn.wind.calm(),  # still air: no wind, turbulence or thermals
        }
    )
    km = K.pack_given(held)  # the moment model: nothing to derive
    v_s = stall_speed(scn)
    speeds = np.linspace(0.6 * v_s, 3.6 * v_s, 22)
    nv, na, ne, ns = len(speeds), len(ALPHAS), len(EFFORTS), BEAT_SAMPLES
    period = 1.0 / scn.beat.frequency
    v, a, e = np.meshgrid(speeds, ALPHAS, EFFORTS, indexing="ij")
    n = v.size
    states = np.zeros((n, K.N_STATE))
    h = scn.initial.heading
    states[:, K.S_Y] = _table_height(scn)
    states[:, K.S_VX] = h * v.ravel()
    states[:, K.S_TH] = a.ravel()  # level freestream: the body angle is the angle of attack
    states[:, K.S_ZC] = scn.beat.sweep_secondaries_init
    states[:, K.S_EFF] = e.ravel()
    out = np.zeros((n, ns, K.N_DIAG))
    # The beat sampled at ns instants (the unsteady model's lag states settled over two beats
    # first; the quasi-steady loads need no settling: kernel.march_held).
    K.march_held(*km, states, a.ravel().copy(), period / ns, 2 * ns, out)
    shape = (nv, na, ne)
    mean = lambda col: out[:, :, col].mean(axis=1).reshape(shape)  # noqa: E731
    return TrimTable(
        speeds=speeds,
        alphas=ALPHAS.copy(),
        efforts=EFFORTS.copy(),
        thrust=mean(K.D_THRUST),
        normal=mean(K.D_NORMAL),
        power=mean(K.D_POWER),
        normal_swing=0.5 * np.ptp(out[:, :, K.D_NORMAL], axis=1).reshape(shape),
        weight=scn.bird.mass * scn.atmosphere.gravity,
        mass=scn.bird.mass,
    )


_TABLES: Recent[TrimTable] = Recent(32)


def trim_table(scn: Scenario, phase: Phase | None = None) -> TrimTable:
    """The bird's trim table (computed once per bird, wing, beat and air; the last 32 kept):
    beating about the first phase's pose with the cruise profile drag, or, given ``phase``,
    about that phase's pose with its profile drag (the landing's table of the ``land`` pose;
    effort 0 is then the pose held with its drag, and the brake adds to that drag as it does
    in flight)."""
    return _TABLES.get_or_make(_table_key(scn, phase), lambda: _trim_table(scn, phase))


@dataclass(frozen=True)
class LegPlan:
    """The path planned for one leg in the vertical plane: y(s) over the along-track distance
    s from the point where the leg was taken.  The chord from there to the target (``span`` m
    on, ``rise`` m up), plus two cubic blends of length ``blend`` at most: one that leaves the
    bird's position along its path angle (slope ``start_slope``), one that reaches the target
    with the slope ``end_slope``; straight on along that slope past it.  A leg no longer than
    ``blend`` is the cubic Hermite curve between the two ends (docs/model.md, "Energy
    control")."""

    x0: float  # m, where the leg was taken
    y0: float
    heading: int
    span: float  # m along track to the target (> 0)
    rise: float  # m up to the target
    start_slope: float  # dy/ds at s = 0
    end_slope: float  # dy/ds at the target
    blend: float  # m, the longest a blend may be

    @classmethod
    def toward(
        cls,
        x0: float,
        y0: float,
        heading: int,
        gamma: float,
        aim: tuple[float, float],
        after: tuple[float, float] | None,
        blend: float,
    ) -> LegPlan:
        """The leg from (x0, y0) at path angle ``gamma`` to ``aim``, arriving along the
        bisector of the chord and the next leg toward ``after`` (trajectory shaping: the turn
        at the target is shared by the two legs), or along the chord at the last target."""
        span = max(heading * (aim[0] - x0), 1.0)
        rise = aim[1] - y0
        chord = math.atan2(rise, span)
        end = chord
        if after is not None and after != aim:  # a next target at the same point: no bend
            # + 0.0: a next target at the same X lies straight above or below whichever way
            # the bird flies (flying toward -X the run was -0.0, and its atan2 180 deg)
            run = heading * (after[0] - aim[0]) + 0.0
            nxt = math.atan2(after[1] - aim[1], run)
            end = chord + 0.5 * math.atan2(math.sin(nxt - chord), math.cos(nxt - chord))
        return cls(x0, y0, heading, span, rise, math.tan(gamma), math.tan(end), blend)

    def height(self, s: float) -> float:
        """y (m) at along-track distance ``s`` (m): the chord c s plus the blends
        (m0 - c) D phi(s / D) and (m1 - c) D psi((s - S + D) / D), with the Hermite slope
        bases phi(u) = u (1 - u)^2 and psi(u) = u^2 (u - 1) on 0 <= u <= 1 and D the blend
        length (at most the span S); straight lines before and after the leg."""
        big_s, m0, m1 = self.span, self.start_slope, self.end_slope
        if s <= 0.0:
            return self.y0 + m0 * s
        if s >= big_s:
            return self.y0 + self.rise + m1 * (s - big_s)
        c = self.rise / big_s
        d = min(self.blend, big_s)
        y = self.y0 + c * s
        u = s / d
        if u < 1.0:
            y += (m0 - c) * d * u * (1.0 - u) ** 2
        u = (s - big_s + d) / d
        if u > 0.0:
            y += (m1 - c) * d * u * u * (u - 1.0)
        return y

    def along(self, x: float) -> float:
        """Along-track distance (m) of the world X ``x``."""
        return self.heading * (x - self.x0)

    def steepest(self, s: float) -> float:
        """The steepest climb angle (rad) of the planned path from ``s`` to the target."""
        if s >= self.span:
            return math.atan(self.end_slope)
        step = (self.span - s) / 6.0
        ys = [self.height(s + k * step) for k in range(7)]
        return math.atan(max(b - a for a, b in zip(ys, ys[1:], strict=False)) / step)

    def carrot(self, s: float, y: float, reach: float) -> tuple[float, float]:
        """The point of the path ahead of the bird at (s, y) and ``reach`` m from it
        (``carrot``)."""
        return carrot(self.height, s, y, reach)


@dataclass(frozen=True)
class CoursePlan:
    """The path planned for the whole course at once: one ``LegPlan`` a target, the first
    from the bird's position and path angle where the course was taken, each next one from the
    target before it along the slope the last one reached it with, so the path is smooth
    (continuous in height and slope) through every target.  The along-track distance s is
    counted from the first leg's start (docs/model.md, "Energy control", "The course plan")."""

    legs: tuple[LegPlan, ...]

    @classmethod
    def through(
        cls,
        x0: float,
        y0: float,
        heading: int,
        gamma: float,
        targets: Sequence[tuple[float, float]],
        blend: float,
    ) -> CoursePlan:
        """The course from (x0, y0) at path angle ``gamma`` through ``targets``: each leg
        arrives along the bisector of its chord and the next (``LegPlan.toward``) and the
        next leaves along that slope."""
        legs: list[LegPlan] = []
        x, y, g = x0, y0, gamma
        for k, aim in enumerate(targets):
            after = targets[k + 1] if k + 1 < len(targets) else None
            leg = LegPlan.toward(x, y, heading, g, aim, after, blend)
            legs.append(leg)
            x, y, g = float(aim[0]), float(aim[1]), math.atan(leg.end_slope)
        return cls(tuple(legs))

    def along(self, x: float) -> float:
        """Along-track distance (m) of the world X ``x`` from the course's start."""
        return self.legs[0].along(x)

    def leg_at(self, s: float) -> LegPlan:
        """The leg that holds the along-track distance ``s``: the first whose target lies
        beyond it (the last leg past the last target)."""
        x = self.legs[0].x0 + self.legs[0].heading * s
        for leg in self.legs:
            if leg.along(x) < leg.span:
                return leg
        return self.legs[-1]

    def height(self, s: float) -> float:
        """y (m) at along-track distance ``s`` (m) from the course's start."""
        leg = self.leg_at(s)
        return leg.height(leg.along(self.legs[0].x0 + self.legs[0].heading * s))

    def carrot(self, s: float, y: float, reach: float) -> tuple[float, float]:
        """The point of the course ahead of the bird at (s, y) and ``reach`` m from it: past
        the current target it lies on the next leg, so the bird begins the turn at a target
        before it gets there (``carrot``)."""
        return carrot(self.height, s, y, reach)


def carrot(
    height: Callable[[float], float], s: float, y: float, reach: float
) -> tuple[float, float]:
    """The point of the path ``height`` (along-track, up; m) ahead of the bird at (s, y) and
    ``reach`` m from it: the root of |point - bird| = reach in [s, s + reach] by the Illinois
    variant of regula falsi, to a thousandth of ``reach`` (the bird closer than ``reach`` to
    the path; farther off, the path's point at s + reach)."""

    def gap(q: float) -> float:
        return math.hypot(q - s, height(q) - y) - reach

    a, b = s, s + reach
    fa, fb = gap(a), gap(b)
    if fa >= 0.0 or fb <= 0.0:
        return b, height(b)
    side = 0
    for _ in range(20):
        c = b - fb * (b - a) / (fb - fa)
        fc = gap(c)
        if abs(fc) <= 1e-3 * reach:
            return c, height(c)
        if fc > 0.0:  # the root lies in [a, c]
            b, fb = c, fc
            if side == 1:
                fa *= 0.5
            side = 1
        else:
            a, fa = c, fc
            if side == -1:
                fb *= 0.5
            side = -1
    return b, height(b)


def needed_speed(
    points: Sequence[tuple[float, float]], floor: float, g: float, sustained: float
) -> float:
    """The least airspeed (m/s) at ``points[0]`` from which the straight legs through the rest
    of ``points`` (X, Y; m) can be flown without the speed falling below ``floor``, passed
    backward from the last point (docs/model.md, "Energy planning"):

    * a climb steeper than ``sustained`` (rad: the full beat's steady climb at the floor
      speed) is paid from the kinetic energy at its foot, with the margin PLAN_MARGIN:
      V_start^2 = V_end^2 + 2 g PLAN_MARGIN dh;
    * a shallower climb is held by the beat, and neither needs nor gives speed;
    * a descent gives back its height, V_start^2 = V_end^2 + 2 g dh.

    The beat's own climb is not counted on a steep leg: the pull-up into it, the higher angle
    of attack and the falling speed spend the beat's spare thrust (counting the steady climb at
    the floor speed made 62 % of the +-25 deg benchmark courses work instead of 70 %)."""
    v2 = floor * floor
    grade = math.tan(sustained)
    for (x0, y0), (x1, y1) in zip(points[-2::-1], points[:0:-1], strict=True):
        dh = y1 - y0
        run = abs(x1 - x0)
        if dh > grade * run:
            v2 += 2.0 * g * PLAN_MARGIN * dh
        elif dh < 0.0:
            v2 += 2.0 * g * dh
        v2 = max(v2, floor * floor)
    return math.sqrt(v2)


#: Segments of the planned path over which ``climb_paid`` integrates the energy equation.
CLIMB_SEGMENTS = 6


def climb_paid(
    tab: TrimTable,
    leg: LegPlan,
    s: float,
    y: float,
    v: float,
    gamma: float,
    floor: float,
    g: float,
) -> float | None:
    """The steepest path angle (rad) of the climb from the bird at along-track ``s`` (m) and
    height ``y`` (m), at airspeed ``v`` (m/s) and path angle ``gamma`` (rad), to the target of
    the planned ``leg`` when the full beat can fly it without the speed falling below
    ``floor``, else None (docs/model.md, "Energy control").

    The climb is the plan with the bird's offset from it shrinking linearly to nothing at the
    target.  Along it the beat-mean energy equation of Eqs 1-2, m V dV/ds = T - W sin(gamma),
    i.e. V^2 grows by 2 (T ds - W dy) / m over a step of path ds that rises dy, is integrated
    over CLIMB_SEGMENTS pieces: T is the full beat's beat-mean thrust at the speed there,
    carrying the normal force the piece asks, N = W cos(gamma) + m V^2 kappa (kappa the turn of
    the path over the piece), so the pull-up's induced drag, the length of the curved path and
    the beat's work at the speeds it has on the way are all in it."""
    span = leg.span - s
    if span <= 0.0:
        return None
    w, m = tab.weight, tab.mass
    step = span / CLIMB_SEGMENTS
    off = y - leg.height(s)
    v2, last, y0, steepest = v * v, gamma, y, -0.5 * math.pi
    for k in range(1, CLIMB_SEGMENTS + 1):
        y1 = leg.height(s + k * step) + off * (1.0 - k / CLIMB_SEGMENTS)
        dy = y1 - y0
        ds = math.hypot(step, dy)
        gam = math.atan2(dy, step)
        normal = w * math.cos(gam) + m * v2 * (gam - last) / ds
        thrust = tab.thrust_range(math.sqrt(v2), normal)[1]
        v2 += 2.0 * (thrust * ds - w * dy) / m
        if v2 < floor * floor:
            return None
        last, y0, steepest = gam, y1, max(steepest, gam)
    return steepest


class UnflyableError(ValueError):
    """A scenario that energy control cannot fly: the bird holds no level flight, or the cruise
    speed asked for is below the least it can hold.  The message says why in numbers."""


class EnergyControl:
    """Chooses each cycle's body-angle set-point and flapping effort (see the module text)."""

    def __init__(self, scn: Scenario, table: TrimTable | None = None) -> None:
        """``table``: the trim table to plan and invert with, else the bird's own
        (``trim_table``); the sweep model's comes with its pitch floor
        (``sweep_attitude.energy_control``), so every plan, limit and inversion below asks
        only for what the sweep can hold."""
        self.scn = scn
        self.table = trim_table(scn) if table is None else table
        c = scn.control
        tab = self.table
        # Speeds (docs/model.md, "Energy control"): below the least level speed the beat cannot
        # hold the bird up; like an aircraft's approach speed of 1.23-1.3 times its stall speed
        # (14 CFR 25.125), the cruise keeps a margin of 1.25 above it, and speed priority keeps
        # the bird above 1.1 of it; the top of the band is 1.6 times the cruise.
        try:
            self.v_min = tab.min_level_speed()
        except ValueError:
            lift = float(tab.normal[:, :, -1].max())
            thrust = max(tab.forces(float(v), tab.weight)[1][-1] for v in tab.speeds)
            raise UnflyableError(
                f"this bird cannot hold level flight at any speed from {tab.speeds[0]:.3g} to "
                f"{tab.speeds[-1]:.3g} m/s: its full beat gives at most {lift:.3g} N of lift and "
                f"{thrust:.3g} N of thrust carrying its weight of {tab.weight:.3g} N; lighten "
                "bird.mass, enlarge the wing, beat harder or faster, or steer with "
                'control.search = "line"'
            ) from None
        self.v_protect = 1.1 * self.v_min
        default = max(tab.min_power_speed(), 1.25 * self.v_min)
        if c.cruise_speed is not None and c.cruise_speed < self.v_protect:
            raise UnflyableError(
                f"control.cruise_speed = {c.cruise_speed:g} m/s is below what this bird holds: "
                f"its least level speed is {self.v_min:.3g} m/s, and energy control keeps 1.1 "
                f"times that, {self.v_protect:.3g} m/s"
            )
        self.cruise = c.cruise_speed if c.cruise_speed is not None else default
        self.v_top = 1.6 * self.cruise
        # The steepest steady descent (full brake) and climb (full beat) at the cruise speed.
        t_lo, t_hi = tab.thrust_range(self.cruise, tab.weight)
        self.sustained = tuple(math.asin(min(max(t / tab.weight, -1.0), 1.0)) for t in (t_lo, t_hi))
        # ... and the full beat's steady climb at the floor speed, where a steep climb ends.
        top = tab.thrust_range(self.v_protect, tab.weight)[1]
        self.sustained_slow = math.asin(min(max(top / tab.weight, -1.0), 1.0))
        # Angle-of-attack protection: below v_protect the wing flies no higher than its level
        # trim at v_protect, so a slow bird sinks and gains speed instead of stalling.
        level = tab.level(self.v_protect)
        level_cruise = tab.level(self.cruise) or (float(tab.alphas[0]), 1.0, 0.0)
        self.alpha_protect = level[0] if level is not None else float(tab.alphas[-1])
        self.g = scn.atmosphere.gravity
        self.h = scn.initial.heading
        self.ground = scn.simulation.ground
        period = 1.0 / scn.beat.frequency
        self.servo_lag = 2.0 * K.SERVO_DAMPING / K.energy_servo_omega(scn.beat.frequency)
        # The path turns toward the line of sight with a time constant of twice the loop's own
        # delays: the servo's lag and half a control cycle (a quarter beat).
        self.tau_path = 2.0 * (self.servo_lag + 0.125 * period)
        # Headroom of the path loop above the planned path in a climb paid from the speed: the
        # path angle's own rocking within the full beat at the cruise speed, the normal force's
        # swing over m V omega (omega the beat's angular frequency).
        i = int(np.clip(np.searchsorted(tab.speeds, self.cruise), 0, len(tab.speeds) - 1))
        j = int(np.clip(np.searchsorted(tab.alphas, level_cruise[0]), 0, len(tab.alphas) - 1))
        swing = float(tab.normal_swing[i, j, -1])
        self.rocking = swing / (tab.mass * self.cruise * 2.0 * math.pi * scn.beat.frequency)
        self._aim: tuple[float, float] | None = None
        #: How far ahead (s) the path guidance looks from: half a beat (``BEAT_LAG``).
        self.lead_time = BEAT_LAG / scn.beat.frequency
        #: Whether the servo's lead goes on top of the angle-of-attack limit (``choose``).
        self.lead_past_limit = True
        self._course: CoursePlan | None = None
        self._nodes: list[tuple[float, float]] = []

    def _ground_floor(self, v: float, gamma: float, height: float) -> float:
        """The steepest descent (rad, <= 0) from which the bird can still level off above the
        ground ``height`` m below it (see ``choose``)."""
        tab = self.table
        _, no, _ = tab._at_speed(v)
        n_max = float(no[:, -1].max())

        def needed(g: float) -> float:
            spare = n_max - tab.weight * math.cos(g)
            if spare <= 0.0:
                return math.inf
            radius = tab.mass * v * v / spare
            return 1.2 * (radius * (1.0 - math.cos(g)) + v * self.tau_path * abs(math.sin(g)))

        if needed(-0.5 * math.pi) <= height:
            return -0.5 * math.pi
        if height <= 0.0:
            return 0.0
        lo, hi = -0.5 * math.pi, 0.0  # needed() grows as the dive steepens
        for _ in range(16):  # to 2.4e-5 rad
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if needed(mid) > height else (lo, mid)
        return hi  # the steepest angle still allowed

    def measure(self, state: np.ndarray) -> tuple[float, float]:
        """Airspeed and air-path angle of ``state`` in the steady wind (the instantaneous ones:
        a beat mean would lag half a beat, and the path angle rocks little with the beat)."""
        wx, wy = self.scn.wind.velocity
        ux, uy = state[K.S_VX] - wx, state[K.S_VY] - wy
        return math.hypot(ux, uy), math.atan2(uy, self.h * ux)

    def plan(
        self, state: np.ndarray, aim: tuple[float, float], ahead: Sequence[tuple[float, float]]
    ) -> tuple[LegPlan, CoursePlan]:
        """The planned leg to ``aim`` and the path the bird follows (``carrot``).  When a
        target of the course is taken, the rest of the course is planned from the bird's state
        then: one path through ``aim`` and every target ``ahead`` (``CoursePlan``), kept while
        the aim stays, so the guidance sees past the target onto the next leg.  An aim off the
        course (the level line after it) gets a leg of its own (``LegPlan.toward``)."""
        if not self._nodes:
            self._nodes = [(float(px), float(py)) for px, py in [aim, *ahead]]
        if self._course is None or self._aim != aim:
            key = (float(aim[0]), float(aim[1]))
            if key in self._nodes:
                self._course = self._lay(state, [aim, *ahead])
            else:
                self._course = self._lay(state, [aim], ahead[0] if ahead else None)
            self._aim = aim
        course = self._course
        return course.legs[0], course

    def _lay(
        self,
        state: np.ndarray,
        targets: Sequence[tuple[float, float]],
        after: tuple[float, float] | None = None,
    ) -> CoursePlan:
        """The path from ``state`` through ``targets`` (arriving at the last along the bisector
        toward ``after``, when given)."""
        v, gamma = self.measure(state)
        x, y = float(state[K.S_X]), float(state[K.S_Y])
        # Blends as long as the path loop takes to settle: 4 / (zeta omega) = 4 L1 / V
        # of time for L1 guidance (zeta = 1/sqrt 2, omega = sqrt 2 V / L1), so 4 L1 of path.
        blend = 4.0 * max(v * self.tau_path, 1.0)
        if after is not None:
            leg = LegPlan.toward(x, y, self.h, gamma, targets[0], after, blend)
            return CoursePlan((leg,))
        return CoursePlan.through(x, y, self.h, gamma, targets, blend)

    def choose(
        self,
        state: np.ndarray,
        aim: tuple[float, float],
        ahead: Sequence[tuple[float, float]] = (),
    ) -> tuple[float, float]:
        """(body-angle set-point rad, effort) for the next cycle, from the current ``state``,
        the point to fly to and the targets after it (empty: ``aim`` is the last)."""
        tab, g, m = self.table, self.g, self.table.mass
        v, gamma = self.measure(state)
        x, y = float(state[K.S_X]), float(state[K.S_Y])
        leg, path = self.plan(state, aim, ahead)
        # Path following: L1 guidance (Park, Deyst & How 2004) toward the point of the planned
        # path ``reach`` ahead, gamma' = 2 V sin(eta) / L1 with eta the angle from the path
        # to it.  L1 = V tau_path: the loop's natural frequency sqrt(2) V / L1 stays below
        # the inverse of its own delays; the curvature of the plan is followed without error.
        reach = max(v * self.tau_path, 1.0)
        # The guidance looks from where the bird will be half a wingbeat on, straight along
        # its path: the beat-mean force follows the angle of attack as a moving mean over one
        # beat, half a beat behind, a delay the servo's lead and L1's own anticipation do not
        # cover (docs/model.md, "The course plan").
        lead = v * self.lead_time
        xp = x + self.h * lead * math.cos(gamma)
        yp = y + lead * math.sin(gamma)
        sp = path.along(xp)
        sc, yc = path.carrot(sp, yp, reach)
        eta = math.atan2(yc - yp, sc - sp) - gamma
        s = leg.along(x)
        gamma_rate = 2.0 * v * math.sin(eta) / reach
        g_lo, g_hi = speed_priority(tab, v, gamma, self.v_protect, self.v_top, g)
        # The ground: never dive steeper than the bird can still pull out of above it.  From
        # a path angle gamma < 0 the pull-out costs R (1 - cos gamma) of height, with the
        # pull-up radius R = m V^2 / (N_max - W cos gamma) at this speed, after the loop's own
        # delay tau_path spent still diving (V tau_path sin|gamma|); a margin of 1.2 on both.
        g_lo = max(g_lo, self._ground_floor(v, gamma, y - self.ground))
        # A climb the speed pays for: while the bird's kinetic energy above the floor speed,
        # with the full beat's work on the way, covers the climb to the target along the plan
        # (from the bird, below or above it, back onto it: ``climb_paid``), it may fly that
        # climb however steep, with the beat's rocking as headroom.  Asked only when the plan
        # or the carrot lies steeper than speed priority allows.
        ahead_angle = max(leg.steepest(s), math.atan2(yc - yp, sc - sp))
        if aim[1] > y and ahead_angle + self.rocking > g_hi:
            steep = climb_paid(tab, leg, s, y, v, gamma, self.v_protect, g)
            if steep is not None:
                g_hi = max(g_hi, min(steep + self.rocking, 0.5 * math.pi))
        gamma_rate = min(gamma_rate, (g_hi - gamma) / self.tau_path)
        gamma_rate = max(gamma_rate, (g_lo - gamma) / self.tau_path)
        # The speed asked for: the cruise speed, or more where a climb ahead needs it.
        need = needed_speed([(x, y), aim, *ahead], self.v_protect, g, self.sustained_slow)
        v_rate = (min(max(self.cruise, need), self.v_top) - v) / phugoid_time(v, g)
        thrust = m * v_rate + tab.weight * math.sin(gamma)
        normal = tab.weight * math.cos(gamma) + m * v * gamma_rate
        alpha, effort, _ = tab.solve(v, normal, thrust)
        # The turn the wing can give: the angle of attack within the table's (up to the peak
        # of the normal force, and the level trim at v_protect when slower), then a lead for the
        # servo (a PD servo follows a ramp 2 zeta / omega behind) on top, so the wing flies at
        # the limit rather than a servo lag short of it while the path turns its fastest.  The
        # lead is for the turn the wing can give at that effort, gamma' = (N - W cos gamma) /
        # (m V) with N from the table's lowest to its highest normal force: more would only
        # overshoot once the path stops turning.
        _, no, _ = tab._at_speed(v)
        lo_a, hi_a = float(tab.alphas[0]), float(tab.alphas[int(np.argmax(no[:, -1]))])
        if v < self.v_protect:
            hi_a = min(hi_a, self.alpha_protect)
        k = int(np.argmin(np.abs(tab.efforts - effort)))
        least = float(no[0, k])
        floor = tab.floor_at(v)
        if floor is not None:  # the least angle the pitch control holds at this effort
            lo_a = max(lo_a, min(float(np.interp(effort, tab.efforts, floor)), hi_a))
            least = float(np.interp(lo_a, tab.alphas, no[:, k]))
        w_n = tab.weight * math.cos(gamma)
        rate = min(
            max(gamma_rate, (least - w_n) / (m * v)),
            (float(no[:, k].max()) - w_n) / (m * v),
        )
        if self.lead_past_limit:
            alpha = min(max(alpha, lo_a), hi_a) + self.servo_lag * rate
        else:  # the lead within the limit (the sweep model: see fly_targeted)
            alpha = min(max(alpha + self.servo_lag * gamma_rate, lo_a), hi_a)
        return gamma + alpha, effort
