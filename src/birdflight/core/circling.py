"""Circling in a thermal on held wings (``control.lateral = "circle"``; docs/model.md,
"Circling").

**The circling polar.** A bird in a steady, coordinated turn at bank phi and airspeed V,
descending at the air-path angle gamma, balances its weight with the aerodynamic force of its
plane of symmetry tilted by phi: along the path T = W sin(gamma); in the vertical plane
N cos(phi) = W cos(gamma); the horizontal part N sin(phi) turns it.  So hypot(T, N cos phi) = W,
gamma = atan2(T, N cos phi) and the sink is -V sin(gamma).  T and N are the held glide wing's
beat means from the kernel (``performance._means``, as the glide polar), so the polar is the
bird's own.  For a wing at a fixed lift coefficient, N = W cos(gamma) / cos(phi) needs
V^2 / cos(phi) and the sink grows as 1 / cos(phi)^1.5 (Pennycuick 2008, Modelling the Flying
Bird, on gliding and soaring; the classical result of gliding turns, e.g. Reichmann 1978,
Cross-Country Soaring): this module solves the force balance instead and checks against that.

**The radius.** The turn's radius at horizontal speed V cos(gamma) is
R = V^2 cos(gamma) / (g tan phi).  The bird circling at R in an updraft w(r) (Allen 2006, at its
height) climbs at w(R) - sink(V, phi).  ``best_circle`` takes the (V, phi) that maximises that,
with three limits: the bank lies ``BANK_ROOM`` below the bank limit at its speed (``bank_floor``:
the speed floor 1.1 v_min(phi), energy control's margin, and the 30 deg the roll servo is
designed for), and the angle of attack is at most ``ALPHA_LATERAL``, where today's lateral loops
still hold the held wing.  A small circle is steep and sinks fast; a wide one is flat but out
where the updraft is weak: the optimum lies between (Pennycuick 2008; Akos, Nagy and Vicsek
2008, PNAS 105: 4139, on how birds and glider pilots circle in thermals).

**The guidance.** L1 (Park, Deyst and How 2004) on the circle about the thermal's axis, which
drifts with the steady wind as the kernel's thermal does: the carrot is where the circle of
radius L1 about the bird crosses the track circle, ahead in the turning sense; the lateral
acceleration is a = 2 V^2 sin(eta) / L1.  On the circle sin(eta) = L1 / (2 R) and a = V^2 / R,
the feed-forward of the steady turn, phi = atan(V^2 / (g R)); off it, the same law's correction
pulls the bird back.  Positions and the velocity are taken relative to the drifting axis (the
velocity less the drift), so in a wind the circle is flown in the moving air.  From outside the
ring (farther than R + L1 from the axis) the carrot is the circle's tangent point.  The bank is
held within ``bank_floor`` at the airspeed flown, and its command changes no faster than the
roll rate whose adverse yaw the yaw damper can take (``ROLL_RATE_SHARE``).

**Speed by pitch.** The wing is held; the pitch servo holds the air-path angle
gamma_c = gamma(V_c, phi) + (e + int(e) dt / T_i) / (g tau_V), e = V - V_c: from
dV/dt = -g sin(gamma) - D / m, a path gamma_c - gamma(V_c) above the trim slows the bird by
g (gamma_c - gamma(V_c)), so the speed error decays with the phugoid's time scale tau_V
(``energy.phugoid_time``); the integral (``SPEED_INTEGRAL``) takes out a steady error.  The
pitch set-point is gamma_c + alpha(V_c, phi) cos(phi), as course control's (``turning``).  The
air-path angle and airspeed are those of the air at the bird, thermal included: the bird feels
its own airflow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernel as K
from .energy import phugoid_time
from .kernel_wind import WH_WZ, allen_updraft, wind_samples
from .params import Scenario, Thermal
from .performance import GLIDE_SAMPLES, _glide_phase, _Held, _held, _means
from .roll_control import design as roll_design
from .turning import BANK_CAP, BANK_ROOM, attitude

#: Banks of the circling polar (rad): wings level to the servo's 30 deg in 1 deg steps.
POLAR_BANKS = np.radians(np.arange(0.0, 30.01, 1.0))
#: Speeds of the circling polar, in stall speeds (energy.stall_speed): the glide polar's step
#: (performance.SPEED_SPAN over N_SPEEDS) from just below the least glide speed to twice the
#: stall speed, past the speeds a bird circles at.
POLAR_SPAN = (0.9, 2.0)
#: Regula-falsi steps on each trim after the grid's bracket.
FALSI_STEPS = 3
#: Angles of attack searched for each trim (rad): the glide polar's span.
ALPHA_GRID = np.radians(np.linspace(-10.0, 35.0, 181))
#: Speed floor above the polar's least speed at a bank (energy control's 1.1, v_protect).
SPEED_MARGIN = 1.1
#: The share of the yaw damper's sweep authority the roll rate's adverse yaw may take.
ROLL_RATE_SHARE = 0.5
#: L1 of the circle's guidance in units of V tau_path: the 3 course control had when the
#: circling was measured with it (course control's own is ``turning.L1_PATH_TIMES``).
CIRCLE_L1_PATH_TIMES = 3.0
#: The highest angle of attack (rad) a circle is planned at: the bank servo and yaw damper
#: (roll_control) hold the held wing's turn at 25 deg up to about it and not far beyond.
#: Measured on the eagle started in the turn (docs/model.md, "Circling"): circles at 14 and
#: 13 m/s (alpha 6.8 and 8.5 deg) steady, at 12 m/s (10.7 deg) the roll swinging 25-41 deg,
#: at 11 m/s (13.5 deg) rolled over at 2.6 s (before the speed integral).  A measured limit of
#: today's lateral loops, not of the bird.
ALPHA_LATERAL = math.radians(9.0)
#: The speed loop's integral time in units of tau_V: the loop tau_V e' = -(e + int(e) / T_i)
#: has the damping ratio sqrt(T_i / tau_V) / 2, 0.7 (roll_control.DAMPING) at T_i = 1.96 tau_V.
#: Without it the circles flew 1.3 m/s above the plan's speed: the pitch servo's damping term
#: takes a share of the body's pitch rate in the turn, and the nose sits lower than set.
SPEED_INTEGRAL = 4.0 * 0.7**2
#: The most path angle (rad) the speed integral may add or take.
SPEED_TRIM = math.radians(6.0)
#: Radii (m) at which the updraft profile is sampled for the radius search.
PROFILE_STEP = 0.5
#: The circle is re-derived when the bird's height has changed by this much (m): r2 grows as
#: h^(1/3), about 0.1 m per metre of height at 300 m.
REPLAN_HEIGHT = 10.0


@dataclass(frozen=True)
class CirclingPolar:
    """Steady coordinated turns on the held glide wing: ``alpha`` and ``path_angle`` (rad)
    over (bank, speed); NaN where the wing cannot carry the weight at that bank."""

    speed: np.ndarray  # (nv,) m/s
    bank: np.ndarray  # (nb,) rad
    alpha: np.ndarray  # (nb, nv) rad
    path_angle: np.ndarray  # (nb, nv) rad, < 0 descending
    weight: float
    #: The least speed at which the held wing carries the turn at each bank (m/s), (nb,):
    #: where the largest hypot(T, N cos phi) over the angles of attack reaches the weight
    #: (linear between the polar's speeds).
    least: np.ndarray

    @property
    def sink(self) -> np.ndarray:
        """-V sin(gamma), m/s (positive down), (nb, nv)."""
        return -self.speed[None, :] * np.sin(self.path_angle)

    def v_min(self) -> np.ndarray:
        """The least speed with a trim at each bank (m/s), (nb,)."""
        return self.least

    def grid(self, banks: np.ndarray, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(alpha, gamma) on a finer grid of ``banks`` x ``speeds`` (linear in bank, then in
        speed over each row's trimmed speeds; NaN below a row's least trimmed speed)."""
        out = []
        for tab in (self.alpha, self.path_angle):
            rows = np.empty((len(banks), len(speeds)))
            for k, b in enumerate(banks):
                i = min(max(int(np.searchsorted(self.bank, b)), 1), len(self.bank) - 1)
                u = (b - self.bank[i - 1]) / (self.bank[i] - self.bank[i - 1])
                row = (1.0 - u) * tab[i - 1] + u * tab[i]
                ok = np.isfinite(row)
                rows[k] = np.interp(speeds, self.speed[ok], row[ok])
                rows[k, speeds < self.speed[ok][0]] = np.nan
            out.append(rows)
        return out[0], out[1]

    def at(self, v: float, bank: float) -> tuple[float, float]:
        """(alpha, gamma) at speed ``v`` and ``bank`` (rad), bilinear on the grid (clamped
        to it; the nearest trimmed speed where the corner is untrimmed)."""
        b = min(max(abs(bank), float(self.bank[0])), float(self.bank[-1]))
        i = min(int(np.searchsorted(self.bank, b)), len(self.bank) - 1)
        i0 = max(i - 1, 0)
        u = 0.0 if i == i0 else (b - self.bank[i0]) / (self.bank[i] - self.bank[i0])
        out = []
        for tab in (self.alpha, self.path_angle):
            row = (1.0 - u) * tab[i0] + u * tab[i]
            ok = np.isfinite(row)
            out.append(float(np.interp(v, self.speed[ok], row[ok])))
        return out[0], out[1]


def res_at(h: _Held, v: np.ndarray, alpha: np.ndarray, cos_bank: np.ndarray) -> np.ndarray:
    """hypot(T, N cos phi) of the held bird (N)."""
    t, n, _ = _means(h, v, alpha, np.zeros(1), GLIDE_SAMPLES)
    return np.asarray(np.hypot(t, n * cos_bank))


def circling_polar(
    scn: Scenario, speeds: np.ndarray | None = None, banks: np.ndarray = POLAR_BANKS
) -> CirclingPolar:
    """The circling polar of ``scn``'s bird in its glide pose (module text): for each bank and
    speed the lowest angle of attack above zero lift at which hypot(T, N cos phi) = W
    (bracketed on a 0.25 deg grid, then regula falsi), and the path angle
    atan2(T, N cos phi)."""
    phase, _ = _glide_phase(scn)
    h = _held(scn, phase, energy=False)
    w = h.weight
    if speeds is None:
        from .energy import stall_speed
        from .performance import N_SPEEDS, SPEED_SPAN

        step = (SPEED_SPAN[1] - SPEED_SPAN[0]) / (N_SPEEDS - 1)
        speeds = stall_speed(scn) * np.arange(POLAR_SPAN[0], POLAR_SPAN[1] + 1e-9, step)
    v = np.asarray(speeds, dtype=float)
    cos_b = np.cos(np.asarray(banks, dtype=float))
    th, no, _ = _means(h, v[:, None], ALPHA_GRID[None, :], np.zeros(1), GLIDE_SAMPLES)
    nb, nv = len(cos_b), len(v)
    lo, hi = np.full((nb, nv), np.nan), np.full((nb, nv), np.nan)
    for i in range(nv):
        top = int(np.argmax(no[i]))
        start = int(np.argmin(np.abs(no[i, : top + 1])))  # zero lift (nearest sample)
        for b in range(nb):
            res = np.hypot(th[i], no[i] * cos_b[b])
            up = np.flatnonzero((res[start:top] < w) & (res[start + 1 : top + 1] >= w))
            if up.size:
                j = start + int(up[0])
                lo[b, i], hi[b, i] = ALPHA_GRID[j], ALPHA_GRID[j + 1]
    ok = np.isfinite(lo)
    alpha = np.full((nb, nv), np.nan)
    gamma = np.full((nb, nv), np.nan)
    if ok.any():
        vv = np.broadcast_to(v[None, :], (nb, nv))[ok]
        cc = np.broadcast_to(cos_b[:, None], (nb, nv))[ok]
        a_lo, a_hi = lo[ok], hi[ok]
        f_lo, f_hi = (res_at(h, vv, a, cc) - w for a in (a_lo, a_hi))
        for _ in range(FALSI_STEPS):  # regula falsi on hypot(T, N cos phi) - W in the bracket
            a = a_lo - f_lo * (a_hi - a_lo) / (f_hi - f_lo)
            f = res_at(h, vv, a, cc) - w
            below = f < 0.0
            a_lo, f_lo = np.where(below, a, a_lo), np.where(below, f, f_lo)
            a_hi, f_hi = np.where(below, a_hi, a), np.where(below, f_hi, f)
        a = a_lo - f_lo * (a_hi - a_lo) / (f_hi - f_lo)
        t_o, n_o, _ = _means(h, vv, a, np.zeros(1), GLIDE_SAMPLES)
        alpha[ok] = a
        gamma[ok] = np.arctan2(t_o, n_o * cc)
    least = np.full(nb, np.inf)
    for b in range(nb):
        top = np.hypot(th, no * cos_b[b]).max(axis=1)  # (nv,) the most the wing gives
        up = np.flatnonzero((top[:-1] < w) & (top[1:] >= w))
        if top[0] >= w:
            least[b] = v[0]
        elif up.size:
            i = int(up[0])
            least[b] = v[i] + (w - top[i]) * (v[i + 1] - v[i]) / (top[i + 1] - top[i])
    return CirclingPolar(speed=v, bank=np.asarray(banks, dtype=float), alpha=alpha,
                         path_angle=gamma, weight=w, least=least)  # fmt: skip


def updraft_profile(th: Thermal, height: float, radii: np.ndarray) -> np.ndarray:
    """Allen 2006's updraft (m/s) at ``radii`` (m) from the thermal's axis at ``height`` m
    above the ground (the kernel's ``allen_updraft``)."""
    area = th.spacing**2
    return np.array(
        [allen_updraft(float(r), height, th.mixing_height, th.convective_velocity, area)
         for r in radii]
    )  # fmt: skip


@dataclass(frozen=True)
class CirclePlan:
    """The best circle at one height: radius (m), airspeed (m/s), bank (rad), the updraft
    there and the sink (m/s), and the climb rate w - sink they give (m/s)."""

    height: float
    radius: float
    speed: float
    bank: float
    updraft: float
    sink: float

    @property
    def climb(self) -> float:
        return self.updraft - self.sink


def best_circle(polar: CirclingPolar, th: Thermal, height: float, g: float) -> CirclePlan:
    """The (V, phi) that maximises w(R) - sink(V, phi), R = V^2 cos(gamma) / (g tan phi), within
    the speed floor and the bank cap (module text): searched on a grid of 0.1 deg and
    0.02 m/s, the polar interpolated onto it."""
    banks = np.radians(
        np.arange(0.1, math.degrees(min(float(polar.bank[-1]), BANK_CAP)) + 1e-9, 0.1)
    )
    speeds = np.arange(float(polar.speed[0]), float(polar.speed[-1]), 0.02)
    alpha, gamma = polar.grid(banks, speeds)
    # Room for the guidance: the bank planned lies BANK_ROOM below the limit at its speed.
    room = np.array([bank_floor(polar, float(x)) for x in speeds]) - BANK_ROOM
    v = speeds[None, :]
    radius = v * v * np.cos(gamma) / (g * np.tan(banks[:, None]))
    ok = np.isfinite(gamma) & (banks[:, None] <= room[None, :]) & (alpha <= ALPHA_LATERAL)
    if not ok.any():
        raise ValueError("the bird cannot circle on its held wing at any bank of the polar")
    rmax = float(np.max(np.where(ok, radius, 0.0)))
    grid = np.arange(0.0, rmax + 2 * PROFILE_STEP, PROFILE_STEP)
    w = np.interp(np.where(ok, radius, 0.0), grid, updraft_profile(th, height, grid))
    sink = -v * np.sin(gamma)
    climb = np.where(ok, w - sink, -np.inf)
    b, i = np.unravel_index(int(np.argmax(climb)), climb.shape)
    return CirclePlan(
        height=height,
        radius=float(radius[b, i]),
        speed=float(speeds[i]),
        bank=float(banks[b]),
        updraft=float(w[b, i]),
        sink=float(sink[b, i]),
    )


def bank_floor(polar: CirclingPolar, v: float) -> float:
    """The steepest bank (rad) of the polar whose speed floor (1.1 v_min at that bank) lies at
    or below airspeed ``v``: the held wing's form of ``turning.bank_limit`` (at a fixed angle
    of attack the lift grows with V^2), no more than ``turning.BANK_CAP``; 0 below the
    wings-level floor."""
    floor = SPEED_MARGIN * polar.v_min()
    fine = floor <= v
    if not fine[0]:
        return 0.0
    k = int(np.flatnonzero(fine)[-1])
    if k + 1 >= len(floor) or not np.isfinite(floor[k + 1]):
        return min(float(polar.bank[k]), BANK_CAP)
    u = (v - floor[k]) / (floor[k + 1] - floor[k])  # linear between the two banks
    return min(float(polar.bank[k] + u * (polar.bank[k + 1] - polar.bank[k])), BANK_CAP)


def circle_carrot(
    x: float, z: float, cx: float, cz: float, radius: float, reach: float, turn: int
) -> tuple[float, float]:
    """The L1 carrot on the circle of ``radius`` about (cx, cz) for a bird at (x, z): where the
    circle of radius ``reach`` about the bird crosses it, the crossing ahead in the turning
    sense (``turn`` +1 right, -1 left); the tangent point from outside the ring; the point of the
    circle ``reach`` on from the bird's bearing from inside it."""
    dx, dz = x - cx, z - cz
    d = math.hypot(dx, dz)
    bearing = math.atan2(dz, dx)
    # The bearing atan2(dZ, dX) turns from X toward Z, the way a bird flying toward +X turns
    # when it turns right (toward +Z): a right turn goes round the centre with it rising.
    sense = float(turn)
    if d > radius + reach:  # outside: the tangent point on the turning side
        off = math.acos(radius / d)
        a = bearing + sense * off
    elif d < max(radius - reach, 1e-9):  # inside the ring: ahead along the circle
        a = bearing + sense * reach / radius
    else:  # the law of cosines for the angle at the centre between bird and carrot
        c = (d * d + radius * radius - reach * reach) / (2.0 * d * radius)
        a = bearing + sense * math.acos(min(max(c, -1.0), 1.0))
    return cx + radius * math.cos(a), cz + radius * math.sin(a)


class CircleControl:
    """Circling a thermal on held wings (module text): ``choose`` returns the pitch set-point,
    the effort (0: the wing held) and the bank command for the next cycle."""

    def __init__(self, scn: Scenario, km: K.KernelModel) -> None:
        self.scn, self.km = scn, km
        c = scn.control
        self.thermal = scn.wind.thermals[c.circle_thermal]
        self.turn = 1 if c.circle_direction == "right" else -1
        self.g = scn.atmosphere.gravity
        self.ground = scn.simulation.ground
        self.polar = circling_polar(scn)
        self.plan = best_circle(
            self.polar, self.thermal, float(scn.initial.position[1]) - self.ground, self.g
        )
        # The path loop: the moment servo's lag and a quarter-beat cycle, as energy control's
        # tau_path; L1 = 3 V tau_path (CIRCLE_L1_PATH_TIMES).
        period = 1.0 / scn.beat.frequency
        lag = 2.0 * K.SERVO_DAMPING / K.energy_servo_omega(scn.beat.frequency)
        self.tau_path = 2.0 * (lag + 0.125 * period)
        self.l1_time = CIRCLE_L1_PATH_TIMES * self.tau_path
        # The bank command's rate: the roll rate p whose adverse yaw N_p p takes half of the
        # yaw damper's sweep authority on the held wing (roll_control's tunnel derivatives at
        # the initial speed).  A faster roll saturated the damper: the sideslip's yaw outgrew
        # it and the bird rolled over (docs/model.md, "Circling").
        d = roll_design(scn)
        self.roll_rate = ROLL_RATE_SHARE * d.n_sweep * d.sweep_max / max(abs(d.n_p), 1e-9)
        self.bank = 0.0
        self.limit = 0.0
        self.speed_sum = 0.0  # the speed error's integral (m)
        self._out = np.zeros((1, 3))
        #: Per cycle: (t, centre X, centre Z, distance from it, radius, bank limit, bank
        #: command, airspeed, air-path angle), SI and radians.
        self.log: list[tuple[float, ...]] = []

    def drift(self) -> tuple[float, float]:
        """The thermal axis's velocity (X, Z), m/s: the steady wind's, or none (kernel_wind)."""
        if not self.thermal.drift:
            return 0.0, 0.0
        return float(self.km.p[K.P_WX]), float(self.km.turbulence[0, WH_WZ])

    def centre(self, t: float) -> tuple[float, float]:
        """The thermal's axis (X, Z) at time t."""
        x0, z0 = self.thermal.position
        vx, vz = self.drift()
        return float(x0 + vx * t), float(z0 + vz * t)

    def air(self, state: np.ndarray, t: float) -> tuple[float, float, float, float]:
        """The bird's air velocity (X, Y, Z) in the air at its position (thermal included)
        and its airspeed."""
        xs = np.array([state[K.S_X]])
        ys = np.array([state[K.S_Y]])
        zs = np.array([state[K.S3_Z]])
        wind_samples(self.km.p, self.km.turbulence, xs, ys, zs, np.array([t]), self._out)
        ux = float(state[K.S_VX] - self._out[0, 0])
        uy = float(state[K.S_VY] - self._out[0, 1])
        uz = float(state[K.S3_VZ] - self._out[0, 2])
        return ux, uy, uz, math.sqrt(ux * ux + uy * uy + uz * uz)

    def choose(self, state: np.ndarray, t: float, dt: float) -> tuple[float, float, float]:
        """(pitch set-point, effort, bank command) for the cycle of ``dt`` s starting at
        ``t``."""
        height = float(state[K.S_Y]) - self.ground
        if abs(height - self.plan.height) > REPLAN_HEIGHT:
            self.plan = best_circle(self.polar, self.thermal, height, self.g)
        plan = self.plan
        ux, uy, uz, v = self.air(state, t)
        gamma = math.atan2(uy, math.hypot(ux, uz))
        # Lateral: L1 on the circle about the drifting centre.
        x, z = float(state[K.S_X]), float(state[K.S3_Z])
        cx, cz = self.centre(t)
        # The velocity relative to the drifting axis: the circle is flown about it.
        drift_x, drift_z = self.drift()
        gx, gz = float(state[K.S_VX]) - drift_x, float(state[K.S3_VZ]) - drift_z
        vh = math.hypot(gx, gz)
        reach = min(max(vh * self.l1_time, 2.0), 1.9 * plan.radius)
        px, pz = circle_carrot(x, z, cx, cz, plan.radius, reach, self.turn)
        ex, ez = px - x, pz - z
        dx, dz = gx / max(vh, 1e-9), gz / max(vh, 1e-9)
        norm = max(math.hypot(ex, ez), 1e-9)
        sin_eta = (ex * -dz + ez * dx) / norm  # > 0: carrot to the right
        cos_eta = (ex * dx + ez * dz) / norm
        eta = math.atan2(sin_eta, cos_eta)
        a = 2.0 * vh * vh * math.sin(eta) / norm  # norm = L1 but toward a tangent point
        self.limit = bank_floor(self.polar, v)
        want = min(max(math.atan(a / self.g), -self.limit), self.limit)
        step = self.roll_rate * dt  # the roll rate the yaw damper can follow
        self.bank = min(max(want, self.bank - step), self.bank + step)
        # Longitudinal: the path angle that returns the airspeed to the plan's, at the trim of
        # the bank flown.
        _, _, roll = attitude(state)
        alpha_c, gamma_c = self.polar.at(plan.speed, roll)
        tau_v = phugoid_time(plan.speed, self.g)
        err = v - plan.speed
        gain = 1.0 / (self.g * tau_v)
        # The integral's share held within SPEED_TRIM of path angle (no wind-up).
        cap = SPEED_TRIM / gain
        self.speed_sum = min(
            max(self.speed_sum + err * dt, -cap * SPEED_INTEGRAL * tau_v),
            cap * SPEED_INTEGRAL * tau_v,
        )
        gamma_set = gamma_c + gain * (err + self.speed_sum / (SPEED_INTEGRAL * tau_v))
        pitch = gamma_set + alpha_c * math.cos(roll)
        self.log.append(
            (t, cx, cz, math.hypot(x - cx, z - cz), plan.radius, self.limit, self.bank, v, gamma)
        )
        return pitch, 0.0, self.bank


__all__ = [
    "CircleControl",
    "CirclePlan",
    "CirclingPolar",
    "bank_floor",
    "best_circle",
    "circle_carrot",
    "circling_polar",
    "updraft_profile",
]
