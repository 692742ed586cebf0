"""Running a scenario and the result object that holds the flight.

``fly(scenario)`` is the paper's main loop (Fig. 5): for the hand-crafted model one pass of the
kernel; for the moment and sweep models a search for the desired value every control cycle
(``targeting``) followed by the cycle run for real.  The ``Flight`` it returns holds arrays over
time and the per-target report; exporters take it from there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import kernel as K
from .params import Scenario

Progress = Callable[[float], None]


class FlightError(RuntimeError):
    """The simulation blew up; the message names the time and the state."""


@dataclass(frozen=True)
class TargetReport:
    index: int
    position: tuple[float, float]
    reached: bool
    closest_distance: float
    closest_time: float
    cause: str | None = None

    def to_dict(self) -> dict[str, object]:
        return {
            "index": self.index,
            "position_m": list(self.position),
            "reached": self.reached,
            "closest_distance_m": round(self.closest_distance, 4),
            "closest_time_s": round(self.closest_time, 4),
            "cause": self.cause,
        }


@dataclass(frozen=True)
class Flight:
    """A simulated flight: one row per time step.

    ``rec`` is (steps, N_REC): time, the 8 state variables and the kernel diagnostics (columns
    named in ``kernel``); ``target`` the index of the target being steered to at each step (-1
    none); ``setpoint`` the desired value in force at each step (rad).
    """

    scenario: Scenario
    rec: np.ndarray
    target: np.ndarray
    setpoint: np.ndarray
    cpu_seconds: float
    targets: list[TargetReport] = field(default_factory=list)
    search: dict[str, object] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return self.rec[:, 0]

    @property
    def x(self) -> np.ndarray:
        return self.rec[:, 1 + K.S_X]

    @property
    def y(self) -> np.ndarray:
        return self.rec[:, 1 + K.S_Y]

    @property
    def vx(self) -> np.ndarray:
        return self.rec[:, 1 + K.S_VX]

    @property
    def vy(self) -> np.ndarray:
        return self.rec[:, 1 + K.S_VY]

    @property
    def speed(self) -> np.ndarray:
        return np.hypot(self.vx, self.vy)

    @property
    def climb_angle(self) -> np.ndarray:
        """Climb angle of the ground path, rad, measured toward the heading."""
        h = self.scenario.initial.heading
        return np.arctan2(self.vy, h * self.vx)

    @property
    def body_angle(self) -> np.ndarray:
        return self.rec[:, 1 + K.S_TH]

    def diag(self, i: int) -> np.ndarray:
        return self.rec[:, 1 + K.N_STATE + i]

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def _check(
    status: np.ndarray, fail_step: np.ndarray, states: np.ndarray, t0: float, dt: float
) -> None:
    if status[0] != K.STATUS_OK:
        s = states[0]
        what = {
            K.STATUS_NONFINITE: "the state stopped being finite",
            K.STATUS_RUNAWAY: "the state ran away (speed or rates beyond any bird)",
            K.STATUS_TUMBLE: "the bird tumbled (body axis more than 90 deg off the flight path)",
        }[int(status[0])]
        t = t0 + fail_step[0] * dt
        raise FlightError(
            f"simulation blew up at t = {t:.3f} s: {what} (x = {s[0]:.4g} m, y = {s[1]:.4g} m, "
            f"vx = {s[2]:.4g} m/s, vy = {s[3]:.4g} m/s, body angle = {math.degrees(s[4]):.4g} deg, "
            f"body rate = {math.degrees(s[5]):.4g} deg/s, sweep control = {math.degrees(s[6]):.4g} deg)"
        )


def run_segment(
    km: K.KernelModel,
    states: np.ndarray,
    setpoints: np.ndarray,
    t0: float,
    dt: float,
    n_steps: int,
    rec_every: int = 1,
    tabs: K.WingTables | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Advance a batch ``n_steps`` from ``t0``; returns (records, status, fail_step).

    ``states`` is advanced in place.  Records are (n, rows, N_REC).  ``tabs`` are the wing
    tables of the interval (``kernel.wing_tables``) when several runs share it.
    """
    n = states.shape[0]
    rows = n_steps // rec_every + 1
    rec = np.zeros((n, rows, K.N_REC))
    status = np.zeros(n, dtype=np.int64)
    fail = np.zeros(n, dtype=np.int64)
    K.simulate(km, states, setpoints, t0, dt, n_steps, rec, rec_every, status, fail, tabs)
    return rec, status, fail


def fly(scn: Scenario, progress: Progress | None = None, chunk: float = 1.0) -> Flight:
    """Simulate the scenario.

    ``progress`` is called with the simulated time done so far, every ``chunk`` seconds of
    simulated time; without it the whole flight is one kernel call.
    """
    if scn.control.model != "handcrafted":
        from .targeting import fly_targeted

        return fly_targeted(scn, progress)
    import time

    km = K.pack(scn)
    warm_up(km)
    dt = scn.simulation.dt
    n_total = int(round(scn.simulation.duration / dt))
    states = K.initial_state(scn)
    setp = np.zeros(1)
    parts = []
    cpu = 0.0
    done = 0
    per_chunk = n_total if progress is None else max(1, int(round(chunk / dt)))
    while done < n_total:
        n = min(per_chunk, n_total - done)
        t0 = done * dt
        c0 = time.process_time()
        rec, status, fail = run_segment(km, states, setp, t0, dt, n)
        cpu += time.process_time() - c0
        _check(status, fail, states, t0, dt)
        rows, landed = clip_at_floor(scn, rec[0] if done + n >= n_total else rec[0, :-1])
        parts.append(rows)
        done += n
        if progress is not None:
            progress(done * dt)
        if landed:
            break
    allrec = np.concatenate(parts)
    steps = allrec.shape[0]
    return Flight(
        scn,
        allrec,
        -np.ones(steps, dtype=np.int64),
        np.zeros(steps),
        cpu,
        passive_reports(scn, allrec),
    )


def passive_reports(scn: Scenario, rec: np.ndarray) -> list[TargetReport]:
    """Closest approach to each target of a flight that does not steer (hand-crafted model)."""
    out = []
    for k, (tx, ty) in enumerate(scn.targets):
        d = np.hypot(rec[:, 1 + K.S_X] - tx, rec[:, 1 + K.S_Y] - ty)
        i = int(np.argmin(d))
        reached = bool(d[i] <= scn.control.target_radius)
        cause = None if reached else "the hand-crafted model does not steer toward targets"
        out.append(TargetReport(k, (tx, ty), reached, float(d[i]), float(rec[i, 0]), cause))
    return out


def floor_row(scn: Scenario, rows: np.ndarray) -> int | None:
    """Index of the first record row below ``simulation.min_altitude``; None if none is."""
    floor = scn.simulation.min_altitude
    if floor is None:
        return None
    below = np.flatnonzero(rows[:, 1 + K.S_Y] < floor)
    return int(below[0]) if len(below) else None


def clip_at_floor(scn: Scenario, rows: np.ndarray) -> tuple[np.ndarray, bool]:
    """The rows up to and including the first below ``simulation.min_altitude``, and whether
    the floor was reached (the flight ends there)."""
    i = floor_row(scn, rows)
    return (rows, False) if i is None else (rows[: i + 1], True)


def warm_up(km: K.KernelModel) -> float:
    """Compile (or load from Numba's cache) the kernel before anything is timed; returns the
    seconds it took, which ``bench`` reports apart from the simulation's own CPU time."""
    import time

    c0 = time.perf_counter()
    run_segment(km, K.initial_state_from(km), np.zeros(1), 0.0, 1e-3, 1)
    return time.perf_counter() - c0
