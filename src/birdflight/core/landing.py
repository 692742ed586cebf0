"""Landing: the approach, the flare and the touchdown (docs/model.md, "Landing").

Once the landing begins (the first ``land`` phase has started, or the last target is dealt
with when the scenario has a ``[landing]`` table) the guidance flies the bird:

1. **Approach.**  Under energy control, down a straight glide slope at 1.23 times the stall
   speed of the pose that lands (the wing's V_s, or the least speed that pose holds the bird
   up at if higher; 1.23 V_SR is an aircraft's reference landing speed, 14 CFR 25.125), the
   slope half the steepest descent the landing configuration holds at that speed, pursuing
   a point on it 1.5 s of flight ahead.  The forces come from the trim table of the pose in
   force (a ``land`` phase has its own: its pose and profile drag, ``table_at``).  For a given point the slope ends the flare's float
   before it.  A bird that cannot beat (the moment or sweep model in a ``land`` pose) flies
   its speed, 1.3 V_s, not a path, and lands where that glide takes it.
2. **Flare**, from the height the pull-out needs: the commanded sink rate is proportional to
   the height above a hold-off height, plus 0.5 m/s, so the time to contact stays constant
   (the exponential flare of automatic landing, a form of the tau strategy: pigeons braking
   for a perch hold the rate of change of tau constant, Lee et al. 1993, J. Exp. Biol. 180:
   85-104).
3. **Hold-off**: level and braking, the body pitching up as the speed falls, until the wing
   no longer carries the bird and it settles.  Toward a given point or perch the speed falls
   at the constant deceleration (tau-dot = -0.5 in Lee's terms) that brings it to what the
   wing barely holds by the point.  Birds touch down far slower, about 1 m/s in zebra
   finches and diamond doves (Provini et al. 2014, J. Exp. Biol. 217: 2659-2666), by beating
   near the hover, which this quasi-steady beat-mean model cannot do.
4. **Touchdown**: the flight ends where the lowest toe of the lowered feet (``core.feet``)
   reaches the ground or comes to its perch's height within ``perch_radius`` of it; the
   guidance flies the cg to the surface plus the feet's clearance below it.  It is ``landed`` when the touchdown is no
   faster than ``landing.max_speed``, sinks no faster than ``landing.max_sink_rate`` and has
   the body at least ``min_body_angle`` above the horizon; otherwise a crash (``ground``, or
   ``perch crash``), and ``Touchdown`` says which bound was broken.

Pure physics, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernel as K
from .energy import EnergyControl, TrimTable, phugoid_time, stall_speed, trim_table
from .feet import clearance, feet_heights
from .params import Landing, Scenario

#: Aircraft reference landing speed over stall speed (14 CFR 25.125: V_REF >= 1.23 V_SR).
APPROACH_FACTOR = 1.23
#: The same for a bird that cannot beat while landing (the moment model without energy
#: control, in its land pose): it swoops in faster so its flare has lift to spare.  Chosen by
#: trial on the moment eagle with the land pose's own table (factors 1.15, 1.23, 1.3, 1.4, 1.6:
#: touchdown 9.45, 9.81, 9.96, 10.64, 11.91 m/s, sinking 3.03, 2.45, 2.16, 2.13, 2.69 m/s, body
#: -0.5, 5.3, 7.6, 5.0, -2.1 deg; none below its stall speed of 9.25 m/s, see docs/model.md).
GLIDE_APPROACH_FACTOR = 1.3
#: The hold-off brakes toward this share of the stall speed, below what the wing holds, so
#: the bird settles (the speed loop's target; toward a given point the braking is planned).
TOUCHDOWN_FACTOR = 0.8
#: The touchdown speed aimed for over a given point, over the least speed the braked wing
#: holds the bird up at: a little below it, so the bird settles there rather than before it
#: (chosen by trial on the pigeon: 1.0 touched down 1.7 m short at 7.6 m/s, above its stall
#: speed of 7.5 m/s; 0.8 of the stall speed, 4.4 m short at 7.2 m/s).
HOLD_SHARE = 0.9
#: Share of the steepest braked descent the approach slope uses (a margin either way).
SLOPE_SHARE = 0.5
#: The aim point lies this many seconds of flight ahead along the glide slope.
LOOKAHEAD_TIME = 1.5
#: Sink rate (m/s) the flare aims for at touchdown: a third of the crash limit's default.
TOUCHDOWN_SINK = 1.0
#: Sink rate (m/s) at which the exponential flare reaches the hold-off height: half the
#: touchdown sink aimed for.
FLARE_END_SINK = 0.5 * TOUCHDOWN_SINK
#: Over a perch the bird holds off this many times higher (it must not sink below the perch
#: before it is over it).  Chosen by trial on eight perches 40-150 m past the pigeon's course,
#: 2-20 m up: at 1.0 it met 1 of 8, at 2.0 and 3.0 all 8 (about 1.3 and 0.5 m short).
PERCH_HOLD = 2.0
#: The flare's time constant is at least this many times the path loop's (``_lag_floor``).
#: Chosen by trial on the eagle under energy control landing at points 190-240 m past its
#: last target (0 to 2.25: touchdown at 9.4-9.5 m/s, above its stall speed of 9.25 m/s;
#: 2.5: 9.33; 2.75: 9.15; 3: 9.00 m/s); the pigeon's flare is higher anyway (unchanged).
FLARE_LAG_FACTOR = 3.0
#: Margin on the height the flare needs (as for the ground floor of energy control).
FLARE_MARGIN = 1.5


@dataclass(frozen=True)
class Touchdown:
    """How the bird met the ground or its perch: where, and whether it was a landing."""

    time: float
    position: tuple[float, float]
    speed: float
    sink_rate: float
    body_angle: float
    on: str  # "ground" or "perch"
    landed: bool
    why: str  # plain words: what made it a landing, or what made it a crash

    def to_dict(self) -> dict[str, object]:
        return {
            "time_s": round(self.time, 4),
            "position_m": [round(self.position[0], 4), round(self.position[1], 4)],
            "speed_mps": round(self.speed, 4),
            "sink_rate_mps": round(self.sink_rate, 4),
            "body_angle_deg": round(math.degrees(self.body_angle), 3),
            "on": self.on,
            "landed": self.landed,
            "what": self.why,
        }


def spec(scn: Scenario) -> Landing:
    """The scenario's landing table, or the defaults (a landing on the ground ahead)."""
    return scn.landing if scn.landing is not None else Landing()


def max_speed(scn: Scenario) -> float:
    """Fastest touchdown that is a landing (m/s): the given one, else the stall speed."""
    land = spec(scn)
    return land.max_speed if land.max_speed is not None else stall_speed(scn)


def perch_radius(scn: Scenario) -> float:
    land = spec(scn)
    return land.perch_radius if land.perch_radius is not None else scn.control.target_radius


def land_start(scn: Scenario) -> float | None:
    """Time the first ``land`` phase begins (None: no land phase)."""
    return next((p.start for p in scn.phases if p.mode == "land"), None)


def judge(scn: Scenario, prev: np.ndarray, row: np.ndarray, surface: float, on: str) -> Touchdown:
    """The touchdown between record rows ``prev`` (its feet above ``surface``) and ``row`` (at
    or below it), interpolated to the instant the lowest toe (``feet.feet_heights``) crossed
    the surface height."""
    y0, y1 = feet_heights(scn, np.stack([prev, row]))
    u = 1.0 if y0 == y1 else min(max((y0 - surface) / (y0 - y1), 0.0), 1.0)
    at = (1 - u) * prev + u * row
    h = scn.initial.heading
    vx, vy = at[1 + K.S_VX], at[1 + K.S_VY]
    speed = math.hypot(vx, vy)
    sink = -vy
    body = float(at[1 + K.S_TH])
    land = spec(scn)
    top = max_speed(scn)
    broken = []
    if speed > top:
        broken.append(f"speed {speed:.2f} m/s > {top:.2f} m/s")
    if sink > land.max_sink_rate:
        broken.append(f"sink rate {sink:.2f} m/s > {land.max_sink_rate:.2f} m/s")
    if body < land.min_body_angle:
        broken.append(
            f"body angle {math.degrees(body):.1f} deg < {math.degrees(land.min_body_angle):.1f} deg"
        )
    path = math.degrees(math.atan2(vy, h * vx))
    what = (
        f"{speed:.2f} m/s, sinking {sink:.2f} m/s, path {path:.1f} deg, body "
        f"{math.degrees(body):.1f} deg"
    )
    why = f"landed on the {on}: {what}" if not broken else f"crashed: {', '.join(broken)} ({what})"
    return Touchdown(
        time=float(at[0]),
        position=(float(at[1 + K.S_X]), float(surface)),
        speed=speed,
        sink_rate=sink,
        body_angle=body,
        on=on,
        landed=not broken,
        why=why,
    )


def perch_row(scn: Scenario, rows: np.ndarray) -> int | None:
    """Index of the first record row where the bird meets its perch: its lowest toe at the
    perch's height or across it from the row before, within ``perch_radius`` of it."""
    land = scn.landing
    if land is None or not land.perch or land.point is None or len(rows) < 2:
        return None
    px, py = land.point
    y, x = feet_heights(scn, rows), rows[:, 1 + K.S_X]
    # The perch's height crossed from above or below (a bird may swoop up onto it).
    crossed = (y[1:] - py) * (y[:-1] - py) <= 0.0
    hit = crossed & (y[:-1] != py) & (np.abs(x[1:] - px) <= perch_radius(scn))
    i = np.flatnonzero(hit)
    return int(i[0]) + 1 if len(i) else None


#: The ends (``Flight.end``) of a flight that met the ground or its perch.
TOUCHDOWN_ENDS = ("landed", "ground", "perch crash")


def touchdown_of(scn: Scenario, rec: np.ndarray, end: str) -> Touchdown | None:
    """The touchdown of a flight that ended on the ground or its perch (``end``), from its
    last two record rows; None for any other end."""
    if end not in TOUCHDOWN_ENDS or len(rec) < 2:
        return None
    land = scn.landing
    on, surface = "ground", scn.simulation.ground
    if land is not None and land.perch and land.point is not None:
        if perch_row(scn, rec[-2:]) == 1:
            on, surface = "perch", land.point[1]
    return judge(scn, rec[-2], rec[-1], surface, on)


def end_of(scn: Scenario, rec: np.ndarray, end: str) -> str:
    """The end reason of a flight that met the ground or its perch: ``landed`` when the
    touchdown is within the bounds, else ``ground`` or ``perch crash``."""
    td = touchdown_of(scn, rec, end)
    if td is None:
        return end
    if td.landed:
        return "landed"
    return "perch crash" if td.on == "perch" else "ground"


class Lander:
    """Landing guidance for one flight (see the module text).  ``engaged`` says whether the
    landing has begun; ``choose_energy`` gives the body-angle set-point and effort under energy
    control, ``body_setpoint`` the moment model's set-point without it, ``aim`` the point the
    sweep model's search steers to."""

    def __init__(self, scn: Scenario, energy: EnergyControl | None = None) -> None:
        self.scn = scn
        self.spec = spec(scn)
        self.energy = energy
        self.h = scn.initial.heading
        self.g = scn.atmosphere.gravity
        self.ground = scn.simulation.ground
        self.v_stall = stall_speed(scn)
        # The trim table of the pose in force: under energy control the bird beats about the
        # held pose of its phase, with that phase's profile drag (a ``land`` phase: 40 deg
        # dihedral and Cd0 0.40, not the first phase's flapping pose and cruise drag), so each
        # phase has its own table (``table_at``).  A glider holds the land pose.
        self._tables: dict[int, TrimTable] = {}
        self._phase = -1
        land = next((i for i, p in enumerate(scn.phases) if p.mode == "land"), None)
        self._land_held = land is not None
        if energy is not None:  # the first phase's table until the bird flies into the next
            self._adopt(energy.table, self._phase_table(0 if land is None else land))
            self._phase = 0
        else:
            self._phase = 0 if land is None else land
            self._adopt(self._phase_table(self._phase), self._phase_table(self._phase))
        period = 1.0 / scn.beat.frequency
        if energy is not None:
            self.tau_path = energy.tau_path
            self.servo_lag = energy.servo_lag
        else:  # the paper's servo: its own natural frequency and damping set the lag
            om = math.sqrt(scn.control.moment_kp)
            zeta = scn.control.moment_kd / (2.0 * om)
            self.servo_lag = 2.0 * zeta / om
            # A lightly damped servo (the paper's has zeta = 0.19) takes longer than its ramp
            # lag to turn the body: at least 1 / omega, the time scale of its step response.
            self.tau_path = 2.0 * (max(self.servo_lag, 1.0 / om) + 0.125 * period)
        self.point: tuple[float, float] | None = self.spec.point
        self.given = self.point is not None  # False once the bird lands ahead instead
        self.surface = self.point[1] if self.point is not None else self.ground
        self.begun = False
        self.flaring = False
        self.tau_flare = 1.0
        self.v_rate: float | None = None  # the flare's speed change toward a given point
        # Hold-off height: what the touchdown sink rate loses in one wingbeat.
        self.hold_off = TOUCHDOWN_SINK / scn.beat.frequency

    def _phase_table(self, k: int) -> TrimTable:
        """The trim table of phase ``k``'s held pose and profile drag (cached)."""
        if k not in self._tables:
            if self.energy is not None and k == 0:
                self._tables[k] = self.energy.table
            else:
                self._tables[k] = trim_table(self.scn, self.scn.phases[k])
        return self._tables[k]

    def _adopt(self, table: TrimTable, held: TrimTable) -> None:
        """Take ``table`` as the forces the guidance inverts, and derive from it the speeds,
        the glide slope and the flare's angle of attack; ``held`` is the table of the pose
        the bird lands in (its slope and least held speed, fixed once the landing begins)."""
        self.table = table
        tab = held
        self.v_hold = self._least_held_speed(tab)
        # The approach speed is a factor over the stall speed of the pose that lands (V_SR is
        # the stall speed in the landing configuration, 14 CFR 25.125): the wing's, or the
        # least speed the landing pose holds the bird at, whichever is higher (the eagle's
        # land pose, 40 deg dihedral and Cd0 0.40, holds it from 10.1 m/s, its wing from 9.25).
        glider = self.energy is None
        factor = GLIDE_APPROACH_FACTOR if glider else APPROACH_FACTOR
        self.v_app = factor * (self.v_stall if glider else max(self.v_stall, self.v_hold))
        self.v_td = (
            self.spec.touchdown_speed
            if self.spec.touchdown_speed is not None
            else HOLD_SHARE * self.v_hold
        )
        # The flare's speed loop brakes toward this, below what the wing holds, so the bird
        # settles (over a given point it brakes to v_td there instead).
        self.v_brake = min(self.v_td, TOUCHDOWN_FACTOR * self.v_stall)
        lo = self._column(tab)
        # The slope: a share of the steepest descent in the landing configuration, the
        # landing pose's drag: the full brake of a beating pose (the brake raises the profile
        # drag to the landing pose's), the pose itself held when the table is a land phase's
        # (its brake would double that drag).
        cfg = lo if not self._land_held else int(np.flatnonzero(tab.efforts == 0.0)[0])
        t_lo = float(tab.forces(self.v_app, tab.weight)[1][cfg])
        braked = math.asin(min(max(-t_lo / tab.weight, 0.0), 1.0))
        share = SLOPE_SHARE if self.energy is not None else 1.0
        self.slope = self.spec.glide_slope if self.spec.glide_slope is not None else share * braked
        self.slope = max(self.slope, math.radians(1.0))
        # Angle of attack of the wing's largest beat-mean normal force held in its pose.
        _, no, _ = tab._at_speed(self.v_app)
        self.alpha_flare = float(tab.alphas[int(np.argmax(no[:, lo]))])

    def _column(self, tab: TrimTable) -> int:
        """The effort column of the least thrust the bird can give: the full brake under
        energy control; a glider's pose held with its own drag (effort 0 of its table)."""
        return 0 if self.energy is not None else int(np.flatnonzero(tab.efforts == 0.0)[0])

    def table_at(self, t: float) -> TrimTable:
        """The trim table of the phase in force at time ``t`` (a phase counts from the middle
        of its blend), switched to as the bird flies into it."""
        if self.energy is None:
            return self.table
        starts = [p.start + 0.5 * p.blend for p in self.scn.phases]
        k = max((i for i, s0 in enumerate(starts) if t >= s0 - 1e-9), default=0)
        if k != self._phase:
            self._phase = k
            self.table = self._phase_table(k)
        return self.table

    def _least_held_speed(self, tab: TrimTable) -> float:
        """The least speed at which the wing, at its largest beat-mean normal force with the
        brake on (a glider: its pose held), still carries the weight (m/s; the normal force
        grows as V^2 between the table's speeds)."""
        n_max = tab.normal[:, :, self._column(tab)].max(axis=1)  # over the angles of attack
        k = int(np.argmax(n_max >= tab.weight))
        if n_max[k] < tab.weight:
            return float(tab.speeds[-1])
        return float(tab.speeds[k] * math.sqrt(tab.weight / n_max[k]))

    # -- when ----------------------------------------------------------------------------
    def engaged(self, t: float, course_done: bool) -> bool:
        """Whether the landing guidance flies the bird from time ``t`` on (it stays on once
        begun); ``course_done``: every target has been dealt with."""
        if not self.begun:
            start = land_start(self.scn)
            given = self.scn.landing is not None and course_done
            self.begun = given or (start is not None and t >= start - 1e-9)
        return self.begun

    # -- where ---------------------------------------------------------------------------
    def _resolve(self, state: np.ndarray) -> tuple[float, float]:
        """The landing point: the given one, else (and once a perch is missed) the point on
        the ground where the glide slope from the bird meets it."""
        x, y = float(state[K.S_X]), float(state[K.S_Y])
        past = self.point is not None and self.h * (x - self.point[0]) > perch_radius(self.scn)
        if self.given and past and (self.spec.perch or not self.flaring):
            # Flown past it (a perch, or a ground point before the flare began): land on the
            # ground ahead instead.  A flare that runs past a ground point is a long landing.
            self.point = None
            self.given = False
            self.flaring = False
        if self.point is None:
            run = max(y - self._feet_clear(state) - self.ground, 0.0) / math.tan(self.slope)
            self.point = (x + self.h * run, self.ground)
            self.surface = self.ground
        return self.point

    def _feet_clear(self, state: np.ndarray) -> float:
        """Height of the cg above its lowered feet at the state's body angle (m): the flare
        brings the feet, not the cg, down to the surface (``feet.clearance``)."""
        return clearance(self.scn, float(state[K.S_TH]))

    def _flare_height(self, v: float, gamma: float) -> float:
        """Height above the surface from which the pull-out to the touchdown sink is still
        flown: the arc of the least pull-up radius plus the loop's delay spent on the slope."""
        tab = self.table
        _, no, _ = tab._at_speed(v)
        # The largest normal force: with the full beat under energy control, else the pose's.
        n_max = (
            float(no.max()) if self.energy is not None else float(no[:, self._column(tab)].max())
        )
        spare = max(n_max - tab.weight * math.cos(gamma), 0.05 * tab.weight)
        radius = tab.mass * v * v / spare
        g = abs(min(gamma, 0.0))
        return FLARE_MARGIN * (radius * (1.0 - math.cos(g)) + v * self.tau_path * math.sin(g))

    def _lag_floor(self, h_flare: float, sink: float) -> float:
        """The flare height, raised so that the exponential flare's time constant is at least
        FLARE_LAG_FACTOR times the path loop's own: a slow path loop (the eagle's, 0.62 s
        against the pigeon's 0.31 s) would else lag the exponential and meet the surface still
        on the slope."""
        lag = self.hold_off + max(sink - FLARE_END_SINK, 0.0) * FLARE_LAG_FACTOR * self.tau_path
        return max(h_flare, lag)

    def float_distance(self) -> float:
        """How far beyond the glide slope's foot the flare carries the bird (m): the exponential
        flare, tau ln(sink / v_end) at the approach speed, then the hold-off,
        braking from the approach to the touchdown speed with the full brake, less the run of
        the slope below the flare height."""
        tab, v = self.table, self.v_app
        h_f = self._flare_height(v, -self.slope)
        tau = max(h_f - self.hold_off, 0.1) / max(v * math.sin(self.slope) - FLARE_END_SINK, 0.3)
        t_lo = float(tab.forces(v, tab.weight)[1][self._column(tab)])
        brake = max(-t_lo / tab.mass, 0.1)
        sink = v * math.sin(self.slope)
        # The braking is flown during the exponential flare (``_guide``): the longer of the two.
        run = max(
            tau * v * math.log(max(sink / FLARE_END_SINK, 1.0)),
            max(v * v - self.v_td**2, 0.0) / (2.0 * brake),
        )
        return max(run - h_f / math.tan(self.slope), 0.0)

    def _guide(self, state: np.ndarray, v: float, gamma: float) -> tuple[float, float]:
        """(path angle command rad, speed command m/s) of the approach or the flare."""
        px, py = self._resolve(state)
        x, y = float(state[K.S_X]), float(state[K.S_Y])
        height = y - self._feet_clear(state) - self.surface  # of the feet
        dist = self.h * (px - x)  # ahead of the bird, m
        sink = -v * math.sin(gamma)
        if self.energy is not None:  # the flare height of the approach path, fixed
            h_flare = self._flare_height(self.v_app, -self.slope)
        else:  # a glider's path is its own: the pull-out from where it is
            h_flare = self._flare_height(v, gamma)
        h_flare = self._lag_floor(h_flare, sink)
        if not self.flaring and height <= h_flare and dist < 4 * height + 30:
            self.flaring = True
            self.tau_flare = max(height - self.hold_off, 0.1) / max(sink - FLARE_END_SINK, 0.3)
        if self.flaring:
            # Down to the hold-off height, then level while the speed bleeds away: the bird
            # settles onto the surface once its wing no longer carries it.
            # The exponential aims h_0 = tau v_end below the hold-off height, so it gets there
            # in finite time, sinking at v_end (not ever more slowly).
            gap = height - self.hold_off * (PERCH_HOLD if self.given and self.spec.perch else 1.0)
            sink_cmd = (gap / self.tau_flare + FLARE_END_SINK) if gap > 0.0 else 0.0
            self.v_rate = None
            if self.given and self.spec.perch:
                # A perch: hold the hold-off height above it until the settle's own run
                # before it, then settle onto it; brake so the speed has fallen to what the
                # wing barely holds by then (tau-dot = -0.5, Lee et al. 1993).
                settle = max(v, 1.0) * PERCH_HOLD * self.hold_off / TOUCHDOWN_SINK
                if dist <= settle:
                    sink_cmd = max(sink_cmd, TOUCHDOWN_SINK)
                gap_x = max(dist - settle, 0.5)
                self.v_rate = -max(v * v - self.v_hold**2, 0.0) / (2.0 * gap_x)
            elif self.given and dist > 0.0:  # ... but no later than over the point itself
                t_go = dist / max(v * math.cos(gamma), 1.0)
                sink_cmd = max(sink_cmd, max(height, 0.0) / t_go)
                # Brake at the constant deceleration that reaches the touchdown speed at the
                # point: the tau strategy's tau-dot = -0.5 (Lee et al. 1993) on the speed
                # above the touchdown speed.
                # No later than where the flare reaches the hold-off height: the exponential
                # gap' = -(gap / tau + v_end) gets there after tau ln(1 + gap / (tau v_end))
                # (a draggy land pose that cannot float to the point settles short of it,
                # slowly, rather than at its approach speed).
                t_hold = self.tau_flare * math.log1p(
                    max(gap, 0.0) / (self.tau_flare * FLARE_END_SINK)
                )
                reach = max(v * math.cos(gamma) * t_hold, 0.5)
                self.v_rate = -max(v * v - self.v_td**2, 0.0) / (2.0 * max(min(dist, reach), 0.5))
            gamma_cmd = -math.asin(min(sink_cmd / max(v, 1.0), 1.0))
            return gamma_cmd, self.v_brake
        if self.energy is None:
            # Without a beat to spend, a glider chooses its speed, not its path: the path
            # whose braked drag gives the speed change toward the approach speed over the
            # phugoid time (V' = T/m - g sin gamma); it lands where that glide takes it.
            tab = self.table
            t_lo = float(tab.forces(v, tab.weight * math.cos(gamma))[1][self._column(tab)])
            v_rate = (self.v_app - v) / phugoid_time(v, self.g)
            s = (t_lo / tab.mass - v_rate) / self.g
            return math.asin(min(max(s, -1.0), 1.0)), self.v_app
        # Approach: a point on the glide slope LOOKAHEAD_TIME of flight ahead; the slope
        # meets the surface the flare's float before the landing point (``float_distance``).
        ahead = max(v, 1.0) * LOOKAHEAD_TIME * math.cos(self.slope)
        ax = dist - (self.float_distance() if self.given else 0.0) - ahead
        ay = py + max(ax, 0.0) * math.tan(self.slope)
        los = math.atan2(ay - y, ahead)
        return max(los, -1.5 * self.slope - 0.1), self.v_app

    def aim(self, state: np.ndarray) -> tuple[float, float]:
        """The point the searches steer to: on the approach path, or on the flare's."""
        v = math.hypot(state[K.S_VX], state[K.S_VY])
        gamma = math.atan2(state[K.S_VY], self.h * state[K.S_VX])
        gamma_cmd, _ = self._guide(state, v, gamma)
        reach = max(v, 1.0) * LOOKAHEAD_TIME
        return (
            float(state[K.S_X]) + self.h * reach * math.cos(gamma_cmd),
            float(state[K.S_Y]) + reach * math.sin(gamma_cmd),
        )

    # -- how -----------------------------------------------------------------------------
    def choose_energy(self, state: np.ndarray, t: float | None = None) -> tuple[float, float]:
        """(body-angle set-point rad, effort) under energy control: the path and speed
        commands of ``_guide`` through the trim table of the phase in force at time ``t``
        (``table_at``; None: the table in use), as ``EnergyControl.choose`` does."""
        assert self.energy is not None
        ec = self.energy
        tab = self.table if t is None else self.table_at(t)
        m, w = tab.mass, tab.weight
        v, gamma = ec.measure(state)
        gamma_cmd, v_cmd = self._guide(state, v, gamma)
        gamma_rate = (gamma_cmd - gamma) / self.tau_path
        tau_v = phugoid_time(v, self.g)
        if self.flaring:
            tau_v = min(tau_v, self.tau_flare)
        v_rate = (v_cmd - v) / tau_v
        if self.flaring and self.v_rate is not None:
            v_rate = self.v_rate
        thrust = m * v_rate + w * math.sin(gamma)
        normal = w * math.cos(gamma) + m * v * gamma_rate
        alpha, effort, _ = tab.solve(v, normal, thrust)
        # No higher than the angle of attack of the largest normal force at this effort (the
        # lower of its two table columns'): past it the wing loses lift.  In the flapping pose
        # that is the table's top at every effort; in the land pose the held wing's lift
        # peaks at 18 deg, the full beat's at 42 deg.
        _, no, _ = tab._at_speed(v)
        k = int(np.clip(np.searchsorted(tab.efforts, effort), 1, len(tab.efforts) - 1))
        peaks = tab.alphas[np.argmax(no[:, k - 1 : k + 1], axis=0)]
        hi_a = float(peaks.min())
        alpha = min(max(alpha + self.servo_lag * gamma_rate, float(tab.alphas[0])), hi_a)
        return gamma + alpha, effort

    def body_setpoint(self, state: np.ndarray) -> float:
        """The moment model's body-angle set-point without energy control (the wings beat or
        hold their pose as the phases say): the angle of attack that gives the normal force
        of the commanded turn, from the trim table of the land pose held with its drag, up to
        that of the wing's largest lift."""
        v = math.hypot(state[K.S_VX], state[K.S_VY])
        gamma = math.atan2(state[K.S_VY], self.h * state[K.S_VX])
        gamma_cmd, _ = self._guide(state, v, gamma)
        tab = self.table
        gamma_rate = (gamma_cmd - gamma) / self.tau_path
        normal = tab.weight * math.cos(gamma) + tab.mass * v * gamma_rate
        alpha = float(tab.forces(v, normal)[0][self._column(tab)])
        alpha = min(
            max(alpha + self.servo_lag * gamma_rate, float(tab.alphas[0])), self.alpha_flare
        )
        return gamma + alpha
