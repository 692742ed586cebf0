"""Steering to targets (paper Figs 3-5): bisection on the desired value, with a fallback.

Every control cycle the desired value u (the body angle vartheta^D in the moment model, the
secondaries' sweep zeta_si^D in the sweep model) is chosen so that the bird, simulated forward
one cycle from the stored start state, ends on the line from its start position to the target.
The objective is the signed distance of the end point from that line (positive: left of the
line when looking from the start toward the target, which is above it for a bird flying
toward the target).  Bisection needs the objective to change sign over the bracket; when it
does not, when a trial run blows up, or when the iteration limit is hit before the tolerance,
the paper's linear interpolation between two trial values +-u_trial is used instead.

The trial runs use the flight kernel itself; the two ends of the bracket run as one batch.

``control.search = "closest"`` replaces the one-cycle line objective with a receding horizon
(docs/model.md, "Targeting"): a batch of trial values spread over the bracket, each held for up
to ``control.horizon`` seconds, and the value whose path comes closest to the target is taken
for the next cycle.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import kernel as K
from . import packing
from .landing import TOUCHDOWN_ENDS
from .params import Control, Scenario
from .record import (
    Failure,
    Flight,
    FlightError,
    TargetReport,
    failure_of,
    finite_rows,
    floor_of,
    floor_row,
    run_segment,
    warm_up,
)

#: With no target left, "level" flight steers toward a point this far ahead at a fixed altitude.
LEVEL_LOOKAHEAD = 60.0  # m: about four seconds of flight, far enough not to force a sharp turn
#: The "closest" search's trial runs last this many times the straight-line time to the target
#: (the path curves and the bird slows when it climbs), within [cycle_time, control.horizon].
HORIZON_MARGIN = 1.2
#: Longest control cycle while landing (s): the flare lasts about a second (core.landing).
LAND_CYCLE = 0.25


@dataclass
class SearchStats:
    method: str = "line"
    cycles: int = 0
    iterations: list[int] = field(default_factory=list)
    fallbacks: int = 0
    fallback_reasons: dict[str, int] = field(default_factory=dict)
    trial_runs: int = 0

    def to_dict(self) -> dict[str, object]:
        it = np.array(self.iterations) if self.iterations else np.zeros(1)
        return {
            "method": self.method,
            "cycles": self.cycles,
            "searched_cycles": len(self.iterations),
            "iterations_mean": float(it.mean()),
            "iterations_max": int(it.max()),
            "fallbacks": self.fallbacks,
            "fallback_reasons": self.fallback_reasons,
            "trial_runs": self.trial_runs,
        }


def line_distance(
    start: tuple[float, float], target: tuple[float, float], point: tuple[float, float]
) -> float:
    """Signed distance (m) of ``point`` from the line through ``start`` and ``target``.

    Positive when the point lies to the left of the direction start -> target.
    """
    dx, dy = target[0] - start[0], target[1] - start[1]
    norm = math.hypot(dx, dy)
    if norm == 0.0:
        return math.hypot(point[0] - start[0], point[1] - start[1])
    return (dx * (point[1] - start[1]) - dy * (point[0] - start[0])) / norm


def bisect(
    f: Callable[[float], float | None],
    lo: float,
    hi: float,
    f_lo: float,
    f_hi: float,
    tol: float,
    max_iter: int,
) -> tuple[float | None, int, str | None]:
    """Bisection for f(u) = 0 on [lo, hi] given f at both ends (Atkinson 1985, Sect. 2.1).

    Stops when |f| <= tol.  ``f`` returns None when its run blew up.  Returns (root or None,
    iterations, reason for failure or None).
    """
    if f_lo * f_hi > 0:
        return None, 0, "no sign change over the bracket"
    if abs(f_lo) <= tol:
        return lo, 0, None
    if abs(f_hi) <= tol:
        return hi, 0, None
    for it in range(1, max_iter + 1):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if fm is None:
            return None, it, "a trial run blew up"
        if abs(fm) <= tol:
            return mid, it, None
        if (fm < 0) == (f_lo < 0):
            lo, f_lo = mid, fm
        else:
            hi, f_hi = mid, fm
    return None, max_iter, "iteration limit reached"


def interpolate(u1: float, u2: float, nu1: float, nu2: float, nu_desired: float) -> float:
    """Fig. 4: the control for the desired mean path angle, linear between two trials."""
    if nu2 == nu1:
        return 0.5 * (u1 + u2)
    return u1 + (u2 - u1) * (nu_desired - nu1) / (nu2 - nu1)


class Steering:
    """Runs trial cycles of one scenario from a stored start state."""

    def __init__(self, scn: Scenario, km: K.KernelModel) -> None:
        self.scn, self.km = scn, km
        self.dt = scn.simulation.dt
        self.h = scn.initial.heading
        self._tabs_key: tuple[int, int] | None = None
        self._tabs: K.WingTables = K.wing_tables(km, 0, self.dt, 1)
        # The closest search's chosen trial: (step, value, start state, its record rows).
        self._chosen: tuple[int, float, np.ndarray, np.ndarray] | None = None

    def trial_ends(
        self, start: np.ndarray, i0: int, n: int, values: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """End (x, y) of one cycle for each trial value, as one batch; and each one's status."""
        states = np.repeat(start[None, :], len(values), axis=0)
        _, status, _ = run_segment(
            self.km,
            states,
            values.astype(float),
            i0,
            self.dt,
            n,
            rec_every=n,
            tabs=self.tables(i0, n),
        )
        return states[:, :2].copy(), status

    def tables(self, i0: int, n: int) -> K.WingTables:
        """The wing tables of steps i0 to i0 + n, computed once for all the runs that start at
        step i0 (a longer table computed before serves a shorter interval as its first rows).
        Under energy control each bird computes its own wing and never reads a table, so the
        one made at the start serves every interval."""
        if self.km.p[K.P_EFFORT] > 0.5:
            return self._tabs
        key = self._tabs_key
        if key is None or key[0] != i0 or key[1] < n:
            self._tabs_key, self._tabs = (i0, n), K.wing_tables(self.km, i0, self.dt, n)
            return self._tabs
        ang, pose, wv = self._tabs
        return ang[: n + 1], pose[: n + 1], wv[: n + 1]

    def bracket(self, start: np.ndarray) -> tuple[float, float]:
        """The bracket of desired values for a cycle starting from ``start``."""
        c = self.scn.control
        lo, hi = c.bracket
        if c.path_limit is not None and c.model == "moment":
            # Never ask the body to point further from the path than the limit: beyond it the
            # wing stalls and the servo's overshoot can turn the bird across its own path.
            nu0 = math.atan2(start[K.S_VY], self.h * start[K.S_VX])
            lo, hi = max(lo, nu0 - c.path_limit), min(hi, nu0 + c.path_limit)
            if lo >= hi:  # the path lies outside the bracket: hold the nearest bracket end
                lo = hi = min(max(nu0, c.bracket[0]), c.bracket[1])
        return lo, hi

    def choose(
        self, start: np.ndarray, i0: int, n: int, target: tuple[float, float], stats: SearchStats
    ) -> float:
        """The desired value for the cycle of ``n`` steps from ``start`` at step ``i0``."""
        if self.scn.control.search == "closest":
            return self.choose_closest(start, i0, n, target, stats)
        return self.choose_line(start, i0, n, target, stats)

    def choose_closest(
        self, start: np.ndarray, i0: int, n: int, target: tuple[float, float], stats: SearchStats
    ) -> float:
        """Receding horizon: of ``search_trials`` values spread evenly over the bracket, each
        held from ``start`` over the horizon, the one whose path passes closest to the target."""
        c = self.scn.control
        lo, hi = self.bracket(start)
        values = np.linspace(lo, hi, c.search_trials) if hi > lo else np.array([lo])
        dist = math.hypot(target[0] - start[K.S_X], target[1] - start[K.S_Y])
        speed = max(math.hypot(start[K.S_VX], start[K.S_VY]), 1.0)
        seconds = min(max(HORIZON_MARGIN * dist / speed, n * self.dt), max(c.horizon, n * self.dt))
        m = max(n, int(round(seconds / self.dt)))
        states = np.repeat(start[None, :], len(values), axis=0)
        rec, status, _ = run_segment(
            self.km, states, values, i0, self.dt, m, tabs=self.tables(i0, m)
        )
        stats.trial_runs += len(values)
        stats.iterations.append(1)
        ahead = rec[:, 1:]  # the start row is the same for every trial
        d = np.hypot(ahead[:, :, 1 + K.S_X] - target[0], ahead[:, :, 1 + K.S_Y] - target[1]).min(
            axis=1
        )
        d[status != K.STATUS_OK] = np.inf
        if not np.isfinite(d).any():
            stats.fallbacks += 1
            why = "every trial run blew up"
            stats.fallback_reasons[why] = stats.fallback_reasons.get(why, 0) + 1
            return float(values[len(values) // 2])
        best = int(np.argmin(d))
        self._chosen = (i0, float(values[best]), start.copy(), rec[best])
        return float(values[best])

    def chosen_rows(
        self, start: np.ndarray, i0: int, n: int, value: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The cycle of ``n`` steps from ``start`` at step ``i0`` with ``value``, as
        ``run_segment`` returns it, taken from the closest search's chosen trial when that
        trial flew this very cycle; else None.  The same state, value, step, wing tables and
        kernel give the same rows bit for bit, so the flight need not run the cycle again (one
        run in the search's 11).  Not under the unsteady model: there a run's last row lacks
        the added mass of the step after it, which a trial's row n has."""
        chosen, self._chosen = self._chosen, None
        if chosen is None or self.km.p[K.P_UNSTEADY] > 0.5:
            return None
        step, v, s0, rows = chosen
        if step != i0 or v != value or n >= len(rows) or not np.array_equal(s0, start):
            return None
        ok = np.zeros(1, dtype=np.int64)
        return rows[None, : n + 1].copy(), ok, ok.copy()

    def choose_line(
        self, start: np.ndarray, i0: int, n: int, target: tuple[float, float], stats: SearchStats
    ) -> float:
        """The paper's search: bisection so the cycle ends on the line start -> target, else
        the linear interpolation of Fig. 4."""
        c = self.scn.control
        s0 = (float(start[K.S_X]), float(start[K.S_Y]))

        def objective(ends: np.ndarray, status: np.ndarray) -> list[float | None]:
            return [
                line_distance(s0, target, (e[0], e[1])) if st == K.STATUS_OK else None
                for e, st in zip(ends, status, strict=True)
            ]

        lo, hi = self.bracket(start)
        ends, status = self.trial_ends(start, i0, n, np.array([lo, hi]))
        stats.trial_runs += 2
        f_lo, f_hi = objective(ends, status)

        def f(u: float) -> float | None:
            stats.trial_runs += 1
            e, s = self.trial_ends(start, i0, n, np.array([u]))
            return objective(e, s)[0]

        reason: str | None
        if f_lo is None or f_hi is None:
            root, iters, reason = None, 0, "a trial run blew up"
        else:
            root, iters, reason = bisect(f, lo, hi, f_lo, f_hi, c.tolerance, c.max_iterations)
        stats.iterations.append(iters)
        if root is not None:
            return root
        # Fig. 4: linear interpolation between the trial values +u and -u.
        stats.fallbacks += 1
        why = reason or "unknown"
        stats.fallback_reasons[why] = stats.fallback_reasons.get(why, 0) + 1
        u1, u2 = c.fallback_trial, -c.fallback_trial
        ends, status = self.trial_ends(start, i0, n, np.array([u1, u2]))
        stats.trial_runs += 2
        nu = [math.atan2(e[1] - s0[1], self.h * (e[0] - s0[0])) for e in ends]
        nu_d = math.atan2(target[1] - s0[1], self.h * (target[0] - s0[0]))
        u = interpolate(u1, u2, nu[0], nu[1], nu_d)
        if not all(st == K.STATUS_OK for st in status) or not math.isfinite(u):
            u = 0.5 * (u1 + u2)
        return min(max(u, lo), hi)  # never outside the bracket the user allowed


def _steep_cause(
    steep: bool, elevation: float, dist: float, limit: float, worst: float, best: float
) -> str | None:
    """The cause of a miss when the target was too steep (deg, m): given up beyond
    ``give_up_elevation`` (``steep``), or lying more than 15 deg outside the range of path
    angles the flight flew; None otherwise."""
    if steep:
        return (
            f"too steep: from where the bird took this target it lay {elevation:.0f} deg above "
            f"the horizon ({dist:.0f} m away), beyond control.give_up_elevation = {limit:.0f} deg"
        )
    if elevation > best + 15 or elevation < worst - 15:
        return (
            f"too steep: from where the bird took this target it lay {elevation:.0f} deg above the horizon "
            f"({dist:.0f} m away), while the path angle of this flight ranged only from {worst:.0f} to {best:.0f} deg"
        )
    return None


#: A miss cause when the flight ended with the target current, or before it was.
ENDED_BEFORE = "the flight ended before the bird got there"
ENDED_UNSTEERED = "the flight ended before the bird steered to it"


def _ending(scn: Scenario, end: str, t_end: float) -> str:
    """How the flight ended (``Flight.end``), as a miss cause quotes it."""
    at = f"at {t_end:.2f} s"
    return {
        "duration": f"its {scn.simulation.duration:g} s (simulation.duration) ran out",
        "floor": f"the bird sank below simulation.min_altitude {at}",
        "ground": f"the bird hit the ground {at}",
        "landed": f"the bird landed {at}",
        "perch crash": f"the bird hit its perch {at}",
        "missed target": f'control.on_miss = "stop" ended it {at}',
        "last target": f'control.after_last_target = "stop" ended it {at}',
    }.get(end, f"it ended {at} ({end})")


def _miss_cause(
    scn: Scenario,
    rec: np.ndarray,
    chosen: np.ndarray,
    target: tuple[float, float],
    passed: bool,
    steep: bool = False,
) -> str:
    """Plain-words reason a target was not reached, from the flight up to the miss.

    ``chosen`` is the record row where the target became the current one; ``passed`` says the
    bird flew past it, ``steep`` that it was given up as too steep.
    """
    h = scn.initial.heading
    s = chosen
    dx, dy = h * (target[0] - s[1 + K.S_X]), target[1] - s[1 + K.S_Y]
    dist = math.hypot(dx, dy)
    if dx < 0:
        return f"passed: the target was already {abs(dx):.0f} m behind the bird when it became the current one"
    elevation = math.degrees(math.atan2(dy, dx))
    climb = np.degrees(np.arctan2(rec[:, 1 + K.S_VY], h * rec[:, 1 + K.S_VX]))
    best = float(climb.max())
    worst = float(climb.min())
    path_now = math.degrees(math.atan2(s[1 + K.S_VY], h * s[1 + K.S_VX]))
    limit = math.degrees(scn.control.give_up_elevation)
    if steep and abs(elevation) <= limit:  # it became too steep close in: say where from
        e = rec[-1]
        gx, gy = h * (target[0] - e[1 + K.S_X]), target[1] - e[1 + K.S_Y]
        seen = math.degrees(math.atan2(gy, abs(gx)))
        path_then = math.degrees(math.atan2(e[1 + K.S_VY], h * e[1 + K.S_VX]))
        return (
            f"too close for the turn: {math.hypot(gx, gy):.1f} m from it the target lay "
            f"{seen:.0f} deg above the horizon, beyond control.give_up_elevation = {limit:.0f} "
            f"deg, so it was given up; the bird's path angle there was {path_then:.0f} deg"
        )
    too_steep = _steep_cause(steep, elevation, dist, limit, worst, best)
    if too_steep is not None:
        return too_steep
    if passed:
        # What the record says of the pass: where the bird came closest, and how it flew there.
        after = rec[rec[:, 0] >= s[0]]
        gap = np.hypot(after[:, 1 + K.S_X] - target[0], after[:, 1 + K.S_Y] - target[1])
        c = after[int(np.argmin(gap))]
        side = "above" if c[1 + K.S_Y] > target[1] else "below"
        speed = math.hypot(c[1 + K.S_VX], c[1 + K.S_VY])
        path_c = math.degrees(math.atan2(c[1 + K.S_VY], h * c[1 + K.S_VX]))
        return (
            f"passed {float(gap.min()):.1f} m {side} it at {speed:.1f} m/s, its path angle there "
            f"{path_c:.0f} deg; from where the bird took it, it lay {elevation:.0f} deg above "
            f"the horizon {dist:.0f} m away, with the path at {path_now:.0f} deg"
        )
    return ENDED_BEFORE


def _first_event(
    rec: np.ndarray, target: tuple[float, float], heading: int, radius: float
) -> int | None:
    """The first record row after the start where the bird is within ``radius`` of the target
    or more than ``radius`` past it along the heading; None when neither happens."""
    x, y = rec[1:, 1 + K.S_X], rec[1:, 1 + K.S_Y]
    hit = (np.hypot(x - target[0], y - target[1]) <= radius) | (heading * (x - target[0]) > radius)
    i = np.flatnonzero(hit)
    return int(i[0]) + 1 if len(i) else None


#: Record column of world Z (a 3-D flight's ``layout.SIXDOF`` slots follow the diagnostics).
Z_COL = K.N_REC + K.S3_Z - K.N_STATE


def leg_directions(scn: Scenario) -> list[tuple[float, float]]:
    """For each target of a 3-D flight, the horizontal unit vector (X, Z) of its leg: from the
    target before it (the start for the first) to it.  A target straight above or below the
    one before (less than its radius off horizontally) takes the initial heading, +-X."""
    pts = scn.target_points
    h = float(scn.initial.heading)
    prev = (float(scn.initial.position[0]), 0.0)
    out = []
    for x, _, z in pts:
        dx, dz = x - prev[0], z - prev[1]
        run = math.hypot(dx, dz)
        out.append((dx / run, dz / run) if run > scn.control.target_radius else (h, 0.0))
        prev = (x, z)
    return out


def _distance_3d(rec: np.ndarray, point: tuple[float, float, float]) -> np.ndarray:
    """Distance (m) of each record row of a 3-D flight from ``point`` (X, Y, Z)."""
    return np.sqrt(
        (rec[:, 1 + K.S_X] - point[0]) ** 2
        + (rec[:, 1 + K.S_Y] - point[1]) ** 2
        + (rec[:, Z_COL] - point[2]) ** 2
    )


def target_distance(rec: np.ndarray, point: tuple[float, float, float], three: bool) -> np.ndarray:
    """Distance (m) of each record row from a target ``point`` (X, Y, Z): in space for a 3-D
    flight (``three``), in the vertical plane (X, Y) for a planar one."""
    if three:
        return _distance_3d(rec, point)
    return np.hypot(rec[:, 1 + K.S_X] - point[0], rec[:, 1 + K.S_Y] - point[1])


def _beyond(
    x: np.ndarray | float,
    z: np.ndarray | float,
    point: tuple[float, float, float],
    along: tuple[float, float],
) -> np.ndarray | float:
    """How far (m) a 3-D flight's position lies past ``point`` along its leg's horizontal
    direction ``along`` (negative: short of it)."""
    return (x - point[0]) * along[0] + (z - point[2]) * along[1]


def _first_event_3d(
    rec: np.ndarray,
    point: tuple[float, float, float],
    along: tuple[float, float] | None,
    radius: float,
) -> int | None:
    """``_first_event`` of a 3-D flight: within ``radius`` of the target in 3-D, or more than
    ``radius`` past it along its leg's horizontal direction (``along`` None: a leg with a
    spiral, passed only along the track: ``spiral.progress``)."""
    r = rec[1:]
    hit = _distance_3d(r, point) <= radius
    if along is not None:
        hit = hit | (_beyond(r[:, 1 + K.S_X], r[:, Z_COL], point, along) > radius)
    i = np.flatnonzero(hit)
    return int(i[0]) + 1 if len(i) else None


def _too_steep(state: np.ndarray, target: tuple[float, float], heading: int, c: Control) -> bool:
    """The target lies more than ``give_up_elevation`` above or below the horizon as seen from
    the bird, and not within a few target radii (close by, any direction is a near miss)."""
    dx = heading * (target[0] - state[K.S_X])
    dy = target[1] - state[K.S_Y]
    far = math.hypot(dx, dy) > max(4.0 * c.target_radius, 4.0)
    return far and abs(math.atan2(dy, abs(dx))) > c.give_up_elevation


def _too_steep_3d(state: np.ndarray, point: tuple[float, float, float], c: Control) -> bool:
    """``_too_steep`` of a 3-D flight: the elevation over the horizontal distance to the
    target."""
    run = math.hypot(point[0] - state[K.S_X], point[2] - state[K.S3_Z])
    dy = point[1] - state[K.S_Y]
    far = math.hypot(run, dy) > max(4.0 * c.target_radius, 4.0)
    return far and abs(math.atan2(dy, run)) > c.give_up_elevation


def _miss_cause_3d(
    scn: Scenario,
    rec: np.ndarray,
    chosen: np.ndarray,
    point: tuple[float, float, float],
    along: tuple[float, float],
    passed: bool,
    steep: bool = False,
) -> str:
    """``_miss_cause`` of a 3-D flight: distances in 3-D, elevations over the horizontal
    distance, "behind" along the leg's horizontal direction ``along``."""
    s = chosen
    x, y, z = s[1 + K.S_X], s[1 + K.S_Y], s[Z_COL]
    ahead = -float(_beyond(x, z, point, along))
    run = math.hypot(point[0] - x, point[2] - z)
    dy = point[1] - y
    dist = math.hypot(run, dy)
    if ahead < 0:
        return (
            f"passed: the target was already {abs(ahead):.0f} m behind the bird along its leg "
            "when it became the current one"
        )
    elevation = math.degrees(math.atan2(dy, run))
    ground = np.hypot(rec[:, 1 + K.S_VX], rec[:, Z_COL + K.S3_VZ - K.S3_Z])
    climb = np.degrees(np.arctan2(rec[:, 1 + K.S_VY], ground))
    best, worst = float(climb.max()), float(climb.min())
    limit = math.degrees(scn.control.give_up_elevation)
    too_steep = _steep_cause(steep, elevation, dist, limit, worst, best)
    if too_steep is not None:
        return too_steep
    if passed:
        after = rec[rec[:, 0] >= s[0]]
        gap = _distance_3d(after, point)
        c = after[int(np.argmin(gap))]
        off = float(_side(c[1 + K.S_X], c[Z_COL], point, along))
        side = "above" if c[1 + K.S_Y] > point[1] else "below"
        lateral = "right" if off > 0 else "left"
        speed = math.sqrt(
            c[1 + K.S_VX] ** 2 + c[1 + K.S_VY] ** 2 + c[Z_COL + K.S3_VZ - K.S3_Z] ** 2
        )
        return (
            f"passed {float(gap.min()):.1f} m from it ({abs(c[1 + K.S_Y] - point[1]):.1f} m "
            f"{side}, {abs(off):.1f} m to the {lateral} of it) at {speed:.1f} m/s; from where the bird "
            f"took it, it lay {elevation:.0f} deg above the horizon {dist:.0f} m away"
        )
    return ENDED_BEFORE


def _side(
    x: float, z: float, point: tuple[float, float, float], along: tuple[float, float]
) -> float:
    """How far (m) a position lies to the right (+Z side when flying toward +X) of the leg's
    horizontal direction ``along`` through ``point``."""
    return (z - point[2]) * along[0] - (x - point[0]) * along[1]


def fly_targeted(scn: Scenario, progress: Callable[[float], None] | None = None) -> Flight:
    """The paper's main loop (Fig. 5) for the moment and sweep models."""
    km = packing.pack(scn)
    warm_up(km)
    c = scn.control
    dt = scn.simulation.dt
    n_total = int(round(scn.simulation.duration / dt))
    n_cycle = max(1, int(round(c.cycle_time / dt)))
    if c.search == "energy":  # feedback, not a search: four choices a wingbeat cost nothing
        n_cycle = max(1, int(round(0.25 / (scn.beat.frequency * dt))))
    steer = Steering(scn, km)
    energy = None
    circle = None
    if c.lateral == "circle":  # circling a thermal on held wings: its own speed loop
        from .circling import CircleControl

        circle = CircleControl(scn, km)
    elif c.search == "energy":
        from .sweep_attitude import energy_control

        energy = energy_control(scn)
    turn = None
    if energy is not None and c.lateral == "course":
        from .envelope import steady_angle
        from .spiral import plan as spiral_plan
        from .spiral import progress as spiral_progress
        from .turning import TurnControl

        # Bank-to-turn along a course in 3-D, on the ground track with the circles of a
        # spiral before any target too steep to reach straight.
        turn = TurnControl(scn, energy, spiral_plan(scn, energy, steady_angle))
    lander = None
    if scn.landing is not None or any(p.mode == "land" for p in scn.phases):
        from .landing import Lander

        lander = Lander(scn, energy)
    # While landing, a cycle lasts no longer than LAND_CYCLE (the flare takes about a second).
    n_land = max(1, min(n_cycle, int(round(LAND_CYCLE / dt))))
    attitude = None
    if c.search == "energy" and c.model == "sweep":
        from .sweep_attitude import AttitudeLoop

        attitude = AttitudeLoop(scn, dt)
        if energy is not None:
            # The body follows its set-point through the attitude loop, a type-1 loop that
            # follows a ramp one integral time behind: energy control's lead for the servo and
            # its path time constant take that lag instead of the moment servo's.
            energy.servo_lag = attitude.d.integral_time
            energy.tau_path = 2.0 * (energy.servo_lag + 0.125 / scn.beat.frequency)
            # The half-beat look-ahead of the path guidance is the moment model's: measured on
            # the sweep model it lowered the +-25 deg courses that work from 17.0 % to 11.3 %
            # (docs/model.md, "The course plan").  The servo's lead on top of the angle-of-attack
            # limit is kept: before the pitch floor it tumbled a course after its last target;
            # with the floor (the limit is the least angle the sweep holds) it flies 0
            # blow-ups on the benchmark's 400 courses and lets the body lead the path's turn
            # ("Effort and pitch authority").
            energy.lead_time = 0.0
    effort = 1.0
    state = K.initial_state(scn)
    free = c.free_setpoint
    if free is None:
        # Under energy control the set-point is a body angle in either model (the sweep
        # model's attitude loop turns it into the sweep: core/sweep_attitude.py).
        body = c.model == "moment" or c.search == "energy"
        free = scn.initial.body_angle if body else scn.beat.sweep_secondaries_init
    setpoint = free
    level_y: float | None = None  # altitude held after the last target (after_last_target = level)
    level_x = 0.0  # where energy control's path to the level line meets it
    # The controllers steer in the vertical plane (X, Y); a 3-D flight judges each target in
    # 3-D (distance, and "passed" along its leg's horizontal direction).
    targets = [(float(t[0]), float(t[1])) for t in scn.targets]
    three = scn.simulation.dynamics == "6dof"
    points = scn.target_points
    legs = leg_directions(scn) if three else []
    k = 0  # current target
    taken_at: np.ndarray | None = None
    best = [(math.inf, 0.0) for _ in targets]  # from the cycle each target became current on
    anywhere = [(math.inf, 0.0) for _ in targets]  # over the whole flight
    reports: list[TargetReport | None] = [None] * len(targets)
    stats = SearchStats(method=c.search)
    parts: list[np.ndarray] = []
    tgt_parts: list[np.ndarray] = []
    sp_parts: list[np.ndarray] = []
    done = 0
    h = scn.initial.heading
    end_reason = "duration"
    failure: Failure | None = None
    c0 = time.process_time()  # the whole loop: searches, controller and bookkeeping
    while done < n_total:
        n = min(n_cycle, n_total - done)
        # A target with a spiral before it is judged along the track (core/spiral.py), and
        # so is one whose leg the track lays as a Dubins path, which may loop
        # (``turning.GroundTrack.through``).
        along_track = (
            turn is not None
            and k < len(targets)
            and (turn.spirals[k] is not None or turn.track.dubins[k])
        )
        if along_track:
            assert turn is not None
            steep = spiral_progress(
                turn, state[0], k, targets[k][1], 0.0, c.target_radius, c.give_up_elevation
            )[1]
        else:
            steep = k < len(targets) and (
                _too_steep_3d(state[0], points[k], c)
                if three
                else _too_steep(state[0], targets[k], h, c)
            )
        aim: tuple[float, float] | None = None
        if k < len(targets) and not steep:
            aim = targets[k] if turn is None else turn.unrolled[k]
        elif k >= len(targets) and (c.after_last_target == "level" or energy is not None):
            if level_y is None:
                level_y = float(state[0, K.S_Y])
                x_now = float(state[0, K.S_X]) if turn is None else turn.x0 + h * turn.s
                level_x = x_now + h * LEVEL_LOOKAHEAD
            # Energy control plans one path to a point on the level line and follows it (and
            # the line) on; the searches aim at a point that keeps ahead of the bird.
            x_aim = level_x if energy is not None else float(state[0, K.S_X]) + h * LEVEL_LOOKAHEAD
            aim = (x_aim, level_y)
        elif k >= len(targets):
            setpoint = free
        if circle is not None:
            setpoint, effort, bank = circle.choose(state[0], done * dt, n * dt)
            km.p[K.P_BANK] = bank
        elif lander is not None and lander.engaged(done * dt, k >= len(targets)):
            if energy is not None:
                n = min(n, n_land)
                setpoint, effort = lander.choose_energy(state[0], done * dt)
                if turn is not None:  # the landing flies wings level
                    km.p[K.P_BANK] = 0.0
            else:
                n = min(n, n_land)
                if c.model == "moment":  # the body angle set directly (core.landing), ...
                    lo, hi = steer.bracket(state[0])  # ... within the bracket and path limit
                    setpoint = min(max(lander.body_setpoint(state[0]), lo), hi)
                else:  # the sweep model: its search steers to the guidance's aim point
                    setpoint = steer.choose(state[0].copy(), done, n, lander.aim(state[0]), stats)
        elif aim is not None and turn is not None:
            ahead = turn.unrolled[k + 1 :] if k < len(targets) else []
            setpoint, effort, bank = turn.choose(state[0], aim, ahead, n * dt)
            km.p[K.P_BANK] = bank
        elif aim is not None and energy is not None:
            ahead = targets[k + 1 :] if k < len(targets) else []
            setpoint, effort = energy.choose(state[0], aim, ahead)
        elif aim is not None:
            setpoint = steer.choose(state[0].copy(), done, n, aim, stats)
        if attitude is not None and energy is not None:
            # The attitude loop's set-point is rate-limited (SweepDesign.setpoint_rate): the
            # flight records the one flown.
            setpoint = attitude.limit(setpoint, done * dt)
            v_air, gamma_air = energy.measure(state[0])
            km.p[K.P_ZFF] = attitude.command(setpoint, v_air, gamma_air, effort, n * dt)
            km.p[K.P_AREV] = attitude.reverse
        stats.cycles += 1
        ran = steer.chosen_rows(state[0], done, n, setpoint)
        if ran is None:
            ran = run_segment(
                km,
                state,
                np.array([setpoint]),
                done,
                dt,
                n,
                tabs=steer.tables(done, n),
                efforts=np.array([effort]),
            )
        rec, status, fail = ran
        r0 = rec[0]
        blown: Failure | None = None
        if status[0] != K.STATUS_OK:  # keep the good rows; the failure counts only if reached
            r0 = r0[: fail[0]]
            blown = failure_of(int(status[0]), int(fail[0]), state[0], r0, dt, done)
            r0 = finite_rows(r0)
            if len(r0) == 0:  # the forces at the cycle's first step are already non-finite
                failure = dataclasses.replace(blown, after_course=k >= len(targets))
                end_reason = "blow-up"
                break
        last = len(r0) - 1
        # The cycle ends early at the floor of simulation.min_altitude (the flight ends there),
        # or when the current target is reached or passed: the next target is taken that very
        # step, not at the end of the cycle (at 20 m/s a 1 s cycle would carry the bird 20 m on
        # toward the old target first).  The next cycle starts from that state.  A blow-up
        # later in the cycle than either is never reached, so it costs nothing.
        floor = floor_row(scn, r0)
        end = last if floor is None else floor
        event = None
        if k < len(targets) and three:
            along = None if along_track else legs[k]
            event = _first_event_3d(r0[: end + 1], points[k], along, c.target_radius)
        elif k < len(targets):
            event = _first_event(r0[: end + 1], targets[k], h, c.target_radius)
        if event is not None:
            end = event
        landed = floor is not None and floor <= end
        if blown is not None and (end < last or event is not None or landed):
            blown = None
        course_over = k >= len(targets)
        r0, n = r0[: end + 1], end
        state[0] = K.state_of_record(r0[end])
        final_cycle = landed or blown is not None or done + n >= n_total
        rows = r0 if final_cycle else r0[:-1]
        if attitude is not None:
            attitude.record(r0[:n, 1 + K.S_TH], setpoint)
        if taken_at is None:
            taken_at = rows[0]
        parts.append(rows)
        tgt_parts.append(np.full(len(rows), k if k < len(targets) else -1))
        sp_parts.append(np.full(len(rows), setpoint))
        # Distances to every target (the closest approach of each is reported): a target
        # counts from the cycle it becomes current on, not before, so a course that closes on
        # its start (a circuit) does not find its last target reached at t = 0; one the
        # flight never steered to is reported with its closest approach over the flight.
        for j, point in enumerate(points):
            d = target_distance(r0, point, three)
            i = int(np.argmin(d))
            near = (float(d[i]), float(r0[i, 0]))
            if j <= k and near[0] < best[j][0]:
                best[j] = near
            if near[0] < anywhere[j][0]:
                anywhere[j] = near
        done += n
        if progress is not None:
            progress(done * dt)
        stop = False
        if k < len(targets):
            tx, ty = targets[k]
            reached = best[k][0] <= c.target_radius
            if along_track:
                assert turn is not None
                beyond, steep = spiral_progress(
                    turn, state[0], k, ty, n * dt, c.target_radius, c.give_up_elevation
                )
                passed = beyond > c.target_radius
                steep = not reached and steep
            elif three:
                beyond = float(_beyond(state[0, K.S_X], state[0, K.S3_Z], points[k], legs[k]))
                passed = beyond > c.target_radius
                steep = not reached and _too_steep_3d(state[0], points[k], c)
            else:
                ahead = h * (tx - state[0, K.S_X])
                passed = ahead < -c.target_radius
                steep = not reached and _too_steep(state[0], targets[k], h, c)
            if reached or passed or steep or done >= n_total:
                # The record up to the state judged here: the cycle's last row starts the next
                # cycle's part, and a cause quotes the state it was decided in.
                whole = np.concatenate(parts if final_cycle else [*parts, r0[-1:]])
                cause = None
                if not reached and three:
                    cause = _miss_cause_3d(scn, whole, taken_at, points[k], legs[k], passed, steep)
                elif not reached:
                    cause = _miss_cause(scn, whole, taken_at, targets[k], passed, steep)
                reports[k] = TargetReport(k, scn.targets[k], reached, best[k][0], best[k][1], cause)
                k += 1
                taken_at = None
                if not reached and c.on_miss == "stop":
                    stop, end_reason = True, "missed target"
                if k == len(targets) and c.after_last_target == "stop":
                    stop, end_reason = True, "last target"
        if landed:  # the floor (simulation.min_altitude, the ground or the perch) ends it
            end_reason = floor_of(scn)[1]
            if end_reason == "ground":  # a landing or a crash (core.landing)
                from .landing import end_of

                end_reason = end_of(scn, np.concatenate(parts)[-2:], "ground")
            break
        if blown is not None:
            failure = dataclasses.replace(blown, after_course=course_over)
            end_reason = "blow-up"
            break
        if stop:
            parts[-1] = r0
            tgt_parts[-1] = np.full(len(r0), k - 1)
            sp_parts[-1] = np.full(len(r0), setpoint)
            break
    cpu = time.process_time() - c0
    final: list[TargetReport] = []
    end_row = parts[-1][-1:] if parts else None
    for j, r in enumerate(reports):
        # Reached or missed is decided while the target is current; the closest approach and
        # its time are those of the flight from the moment it became current on (the bird goes
        # on closing in after the switch); for one never current, of the whole flight.
        reached = r is not None and r.reached
        # (The floor ends the flight with target k current and not yet judged.)
        current = j == k and (end_reason == "floor" or end_reason in TOUCHDOWN_ENDS)
        cause = r.cause if r is not None else (ENDED_BEFORE if current else ENDED_UNSTEERED)
        if r is None and failure is not None:
            cause = f"the simulation blew up at t = {failure.time:.2f} s before the bird got there"
        elif cause in (ENDED_BEFORE, ENDED_UNSTEERED) and end_row is not None:
            far = float(target_distance(end_row, points[j], three)[0])
            cause = (
                f"{cause}: {_ending(scn, end_reason, float(end_row[0, 0]))}, {far:.0f} m from it"
            )
        near = best[j] if math.isfinite(best[j][0]) else anywhere[j]
        final.append(TargetReport(j, scn.targets[j], reached, near[0], near[1], cause))
    allrec = np.concatenate(parts) if parts else np.zeros((0, K.record_width(km)))
    flight = Flight(
        scn,
        allrec,
        np.concatenate(tgt_parts) if tgt_parts else np.zeros(0, dtype=np.int64),
        np.concatenate(sp_parts) if sp_parts else np.zeros(0),
        cpu,
        final,
        stats.to_dict(),
        end=end_reason,
        failure=failure,
    )
    if failure is not None and not failure.after_course:
        raise FlightError(failure, flight)
    return flight


__all__ = ["bisect", "fly_targeted", "interpolate", "leg_directions", "line_distance"]
