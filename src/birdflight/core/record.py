"""The flight record and the kernel runs that produce it: what every way of flying shares.

``Flight`` holds a flight's record (one row a time step) and its reports; ``run_segment``
advances a batch of birds through the kernel; ``floor_row`` and ``clip_at_floor`` find where a
flight meets the ground or its perch; ``Failure`` and ``FlightError`` say how a run blew up.
``flight.fly`` (the hand-crafted model) and ``targeting.fly_targeted`` (the moment and sweep
models) both build on this module, which imports neither: the dependency goes one way.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import kernel as K
from .feet import feet_below
from .landing import perch_row
from .params import Scenario

#: Why a flight ends, as ``Flight.end`` gives it.
ENDS = {
    "duration": "the scenario's duration was flown",
    "floor": "the bird sank below simulation.min_altitude",
    "ground": "the bird crashed into the ground (simulation.ground): not a landing (summary touchdown says why)",
    "landed": "the bird landed: touched down slowly, sinking gently, body pitched up (summary touchdown)",
    "perch crash": "the bird hit its perch too fast, sinking too fast or nose down (summary touchdown)",
    "last target": "after_last_target = stop: the last target was dealt with",
    "missed target": "on_miss = stop: a target was missed",
    "blow-up": "the simulation blew up",
}


#: The units an angle's state variables are shown in (failure reports): degrees for radians.
_SHOWN = {"rad": "deg", "rad/s": "deg/s"}
#: State variable names and units as reports show them, in the kernel's order (``K.STATE``).
STATE_NAMES = tuple((v.name, _SHOWN.get(v.unit, v.unit)) for v in K.STATE)
#: The state variables shown in degrees.
_ANGULAR = tuple(q for q, v in enumerate(K.STATE) if v.unit in _SHOWN)

#: The kind of each failure status, as summary.json names it.
_KINDS = {K.STATUS_NONFINITE: "non-finite", K.STATUS_RUNAWAY: "runaway", K.STATUS_TUMBLE: "tumble"}

_WHAT = {
    K.STATUS_NONFINITE: "the state stopped being finite",
    K.STATUS_RUNAWAY: "the state ran away (speed or rates beyond any bird)",
    K.STATUS_TUMBLE: "the bird tumbled (body axis more than 90 deg off the flight path)",
}


@dataclass(frozen=True)
class Failure:
    """Where and how a simulation blew up.

    ``time`` is the step whose state failed the kernel's check; ``last_state`` the state one step
    earlier, the last one kept in the flight (finite by construction); ``bad`` the variables that
    failed (non-finite, or beyond the runaway limits), ``after_course`` whether every target had
    been dealt with already (the course was flown; only the flight after it was lost).
    """

    time: float
    status: int
    last_time: float
    last_state: tuple[float, ...]
    bad: tuple[str, ...]
    after_course: bool = False

    @property
    def what(self) -> str:
        return _WHAT[self.status]

    def shown_state(self) -> list[tuple[str, str, float]]:
        """The last good state as (name, unit, value), angles in degrees."""
        return [
            (name, unit, math.degrees(v) if q in _ANGULAR else v)
            for q, ((name, unit), v) in enumerate(zip(STATE_NAMES, self.last_state, strict=True))
        ]

    @property
    def message(self) -> str:
        state = ", ".join(f"{name} = {v:.4g} {unit}" for name, unit, v in self.shown_state())
        bad = f" ({', '.join(self.bad)})" if self.bad else ""
        return (
            f"simulation blew up at t = {self.time:.3f} s: {self.what}{bad}; "
            f"last good state at t = {self.last_time:.3f} s: {state}"
        )

    def to_dict(self) -> dict[str, object]:
        return {
            "time_s": round(self.time, 6),
            "kind": _KINDS[self.status],
            "what": self.what,
            "variables": list(self.bad),
            "last_good_time_s": round(self.last_time, 6),
            "last_good_state": {f"{name} ({unit})": v for name, unit, v in self.shown_state()},
            "after_course": self.after_course,
            "message": self.message,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Failure:
        """The inverse of ``to_dict`` (a flight folder's summary.json)."""
        kinds = {kind: status for status, kind in _KINDS.items()}
        values = list(d["last_good_state"].values())
        if len(values) != K.N_STATE:
            raise ValueError(f"last_good_state has {len(values)} values, not {K.N_STATE}")
        state = tuple(
            math.radians(float(v)) if q in _ANGULAR else float(v) for q, v in enumerate(values)
        )
        return cls(
            time=float(d["time_s"]),
            status=kinds[d["kind"]],
            last_time=float(d["last_good_time_s"]),
            last_state=state,
            bad=tuple(str(v) for v in d["variables"]),
            after_course=bool(d["after_course"]),
        )


def failure_of(
    status: int, fail_step: int, bad_state: np.ndarray, good_rows: np.ndarray, dt: float, i0: int
) -> Failure:
    """The ``Failure`` of a kernel run that stopped with ``status`` at ``fail_step`` (counted from
    step ``i0``): ``bad_state`` is the state that failed, ``good_rows`` the records before it."""
    last = good_rows[-1]
    bad: list[str] = []
    if status == K.STATUS_NONFINITE:
        bad = [STATE_NAMES[q][0] for q in range(K.N_STATE) if not math.isfinite(bad_state[q])]
    elif status == K.STATUS_RUNAWAY:
        speed = math.hypot(bad_state[K.S_VX], bad_state[K.S_VY])
        if speed > K.RUNAWAY_SPEED:
            bad.append(f"speed {speed:.4g} m/s > {K.RUNAWAY_SPEED:g} m/s")
        for q in (K.S_DTH, K.S_DZC):
            if abs(bad_state[q]) > K.RUNAWAY_RATE:
                bad.append(
                    f"{STATE_NAMES[q][0]} {math.degrees(bad_state[q]):.4g} deg/s, beyond "
                    f"{math.degrees(K.RUNAWAY_RATE):.0f} deg/s"
                )
    return Failure(
        time=(i0 + fail_step) * dt,
        status=int(status),
        last_time=float(last[0]),
        last_state=tuple(float(v) for v in last[1 : 1 + K.N_STATE]),
        bad=tuple(bad),
    )


def finite_rows(rows: np.ndarray) -> np.ndarray:
    """The leading record rows that hold finite numbers only.  Before a failed step the state
    is finite, but its forces need not be (a NaN born in the forces is what makes the next
    state fail), and no output may hold a non-finite number."""
    bad = ~np.isfinite(rows).all(axis=1)
    return rows[: int(np.argmax(bad))] if bad.any() else rows


class FlightError(RuntimeError):
    """The simulation blew up during the flight; the message names the time and the state.

    ``flight`` is the flight up to the last good step (its ``failure`` set), ``failure`` the
    details, so that a caller can still write, plot or render what was flown.
    """

    def __init__(self, failure: Failure, flight: Flight) -> None:
        super().__init__(failure.message)
        self.failure, self.flight = failure, flight


@dataclass(frozen=True)
class TargetReport:
    index: int
    position: tuple[float, ...]  # (X, Y) or (X, Y, Z), as the scenario gives it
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

    ``rec`` is (steps, ``kernel.record_width``): time, the N_STATE state variables and the
    kernel diagnostics (columns named in ``kernel``), then the unsteady model's lag states;
    ``target`` the index of the target being steered to at each step (-1
    none); ``setpoint`` the desired value in force at each step (rad).  ``end`` says why the
    flight ended (``ENDS``); ``failure`` how it blew up, when it did.
    """

    scenario: Scenario
    rec: np.ndarray
    target: np.ndarray
    setpoint: np.ndarray
    cpu_seconds: float
    targets: list[TargetReport] = field(default_factory=list)
    search: dict[str, object] = field(default_factory=dict)
    end: str = "duration"
    failure: Failure | None = None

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
    def sixdof(self) -> bool:
        """Flown with six degrees of freedom (``simulation.dynamics = "6dof"``)."""
        return self.scenario.simulation.dynamics == "6dof"

    def sixdof_slot(self, slot: int) -> np.ndarray:
        """The record's column of a ``layout.SIXDOF`` slot (kept after the diagnostics) of a
        3-D flight."""
        if not self.sixdof:
            raise ValueError(f"{self.scenario.name}: a planar flight has no 3-D state")
        return self.rec[:, K.N_REC + slot - K.N_STATE]

    @property
    def z(self) -> np.ndarray:
        """World Z of the cg (m): zero for a planar flight."""
        return self.sixdof_slot(K.S3_Z) if self.sixdof else np.zeros(len(self.t))

    @property
    def vz(self) -> np.ndarray:
        """Ground velocity along world Z (m/s): zero for a planar flight."""
        return self.sixdof_slot(K.S3_VZ) if self.sixdof else np.zeros(len(self.t))

    @property
    def speed(self) -> np.ndarray:
        """Ground speed (m/s), the length of (vx, vy, vz)."""
        if self.sixdof:
            return np.sqrt(self.vx**2 + self.vy**2 + self.vz**2)
        return np.hypot(self.vx, self.vy)

    @property
    def climb_angle(self) -> np.ndarray:
        """Climb angle of the ground path (rad): in the plane measured toward the heading, in
        3-D above the horizontal, atan2(vy, |(vx, vz)|)."""
        if self.sixdof:
            return np.arctan2(self.vy, np.hypot(self.vx, self.vz))
        h = self.scenario.initial.heading
        return np.arctan2(self.vy, h * self.vx)

    @property
    def ground_track(self) -> np.ndarray:
        """Direction of the ground velocity in the horizontal plane (rad), from +X about the
        vertical, toward -Z positive (the sense of the yaw), made continuous (no jump at
        +-180 deg); NaN where the bird does not move over the ground."""
        ang = np.arctan2(-self.vz, self.vx)
        moving = np.hypot(self.vx, self.vz) > 1e-6
        out = np.full(len(ang), np.nan)
        if moving.any():
            out[moving] = np.unwrap(ang[moving])
        return out

    @property
    def body_angle(self) -> np.ndarray:
        return self.rec[:, 1 + K.S_TH]

    def diag(self, i: int) -> np.ndarray:
        return self.rec[:, 1 + K.N_STATE + i]

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def run_segment(
    km: K.KernelModel,
    states: np.ndarray,
    setpoints: np.ndarray,
    i0: int,
    dt: float,
    n_steps: int,
    rec_every: int = 1,
    tabs: K.WingTables | None = None,
    efforts: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Advance a batch ``n_steps`` from step ``i0`` (time i0 dt); returns (records, status,
    fail_step).

    ``states`` is advanced in place.  Records are (n, rows, ``kernel.record_width``); with ``rec_every`` = 1 the
    rows before ``fail_step`` of a bird that failed hold its good states.  ``tabs`` are the wing
    tables of the interval (``kernel.wing_tables``) when several runs share it; ``efforts``
    the commanded flapping effort of each bird under energy control (default 1).
    """
    # A whole step index, always passed on as an int: Numba compiles the whole kernel once for
    # each argument type it meets, so an i0 of 0.0 (where 0 was meant) cost a second compile
    # of both batch runners and the wing tables (about 3 minutes of the test suite).
    step = int(i0)
    if step != i0 or step < 0:
        raise ValueError(f"run_segment: i0 must be a step index (a whole number >= 0), got {i0!r}")
    i0 = step
    n = states.shape[0]
    rows = n_steps // rec_every + 1
    rec = np.zeros((n, rows, K.record_width(km)))
    status = np.zeros(n, dtype=np.int64)
    fail = np.zeros(n, dtype=np.int64)
    K.simulate(km, states, setpoints, i0, dt, n_steps, rec, rec_every, status, fail, tabs, efforts)
    return rec, status, fail


def floor_of(scn: Scenario) -> tuple[float, str]:
    """The height below which the flight ends and the end's reason (``ENDS``): the higher of
    ``simulation.min_altitude`` and ``simulation.ground``."""
    sim = scn.simulation
    if sim.min_altitude is not None and sim.min_altitude > sim.ground:
        return sim.min_altitude, "floor"
    return sim.ground, "ground"


def floor_row(scn: Scenario, rows: np.ndarray) -> int | None:
    """Index of the first record row below the floor (``floor_of``: the cg below
    ``simulation.min_altitude``, or the lowest toe of the lowered feet below
    ``simulation.ground``, ``feet.feet_heights``) or on the perch of ``scn.landing``
    (``landing.perch_row``); None if none is."""
    sim = scn.simulation
    low = feet_below(scn, rows, sim.ground)
    if sim.min_altitude is not None:
        low |= rows[:, 1 + K.S_Y] < sim.min_altitude
    below = np.flatnonzero(low)
    i = int(below[0]) if len(below) else None
    p = perch_row(scn, rows)
    return p if p is not None and (i is None or p < i) else i


def clip_at_floor(scn: Scenario, rows: np.ndarray) -> tuple[np.ndarray, bool]:
    """The rows up to and including the first below the floor (``floor_of``), and whether the
    floor was reached (the flight ends there)."""
    i = floor_row(scn, rows)
    return (rows, False) if i is None else (rows[: i + 1], True)


def warm_up(km: K.KernelModel) -> float:
    """Compile (or load from Numba's cache) the kernel before anything is timed; returns the
    seconds it took, which ``bench`` reports apart from the simulation's own CPU time."""
    c0 = time.perf_counter()
    run_segment(km, K.initial_state_from(km), np.zeros(1), 0, 1e-3, 1)
    return time.perf_counter() - c0


def _compile_flight(dynamics: str) -> None:
    """One bird and a parallel batch through ``run_segment``, the unsteady model's lag states
    settled (``initial_state``), the per-station diagnostics of a record (``stations_of``)."""
    unsteady = {"model": "unsteady", "added_mass": dynamics == "planar"}
    scn = Scenario(simulation={"dynamics": dynamics}, aero=unsteady)
    km = K.pack_given(scn)
    for n in (1, K.PARALLEL_MIN_BIRDS):
        rec, _, _ = run_segment(km, K.initial_state(scn, n), np.zeros(n), 0, 1e-3, 1)
    if dynamics == "planar":
        K.stations_of(km, rec[0])


def _compile_held(dynamics: str) -> None:
    """The held bird: ``march_held_kept`` (tunnel, trim tables) in the plane, ``evaluate``
    and ``evaluate6`` (the 3-D tunnel's loads, the roll servo's design)."""
    scn = Scenario(simulation={"dynamics": dynamics})
    km = K.pack_given(scn)
    states = K.initial_state(scn, 1)
    times, setpoints = np.zeros(1), np.zeros(1)
    if dynamics == "planar":
        K.march_held(*km, states, setpoints, 1e-3, 1, np.zeros((1, 1, K.N_DIAG)))
        K.evaluate(*km, states, times, setpoints, np.zeros((1, K.N_DIAG)))
    else:
        K.evaluate6(*km, states, times, setpoints, np.zeros((1, K.N_F3)))


#: The parts of the kernel that ``compile_part`` compiles, each one to two minutes of Numba's
#: work on a cold cache, so that separate processes can compile them side by side (the
#: costliest first: ``birdflight compile`` hands them out in this order).
COMPILE_PARTS = {
    "held": lambda: _compile_held("planar"),
    "flight": lambda: _compile_flight("planar"),
    "flight-3d": lambda: _compile_flight("6dof"),
    "held-3d": lambda: _compile_held("6dof"),
}


def compiled_for(scn: Scenario) -> bool:
    """Whether Numba's on-disk cache holds the batch runner a flight of ``scn`` steps with
    (its index file), so that the flight starts without compiling its kernel first."""
    from .jit import in_cache

    three_d = scn.simulation.dynamics == "6dof"
    return in_cache("kernel_sixdof.simulate6_serial" if three_d else "kernel_run.simulate_serial")


def compile_part(name: str) -> float:
    """Compile (or load from Numba's on-disk cache) the kernel functions of ``COMPILE_PARTS
    [name]`` by running each once on a tiny input of the types every flight passes; returns
    the seconds it took.  Later processes then load them from the cache."""
    c0 = time.perf_counter()
    COMPILE_PARTS[name]()
    return time.perf_counter() - c0
