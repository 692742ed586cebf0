"""Running a scenario: ``fly``, and the names of the flight record it returns (``record``).

``fly(scenario)`` is the paper's main loop (Fig. 5): for the hand-crafted model one pass of the
kernel; for the moment and sweep models a search for the desired value every control cycle
(``targeting``) followed by the cycle run for real.  The ``Flight`` it returns holds arrays over
time and the per-target report; exporters take it from there.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from . import kernel as K
from . import packing
from .landing import end_of
from .params import Scenario
from .record import (
    ENDS,
    STATE_NAMES,
    Failure,
    Flight,
    FlightError,
    TargetReport,
    clip_at_floor,
    failure_of,
    finite_rows,
    floor_of,
    floor_row,
    run_segment,
    warm_up,
)
from .targeting import fly_targeted, target_distance

#: What this module gives its users besides ``fly``: the record's types and helpers live in
#: ``record`` (shared with ``targeting``, which this module imports: not the other way).
__all__ = [
    "ENDS",
    "STATE_NAMES",
    "Failure",
    "Flight",
    "FlightError",
    "Progress",
    "TargetReport",
    "clip_at_floor",
    "failure_of",
    "finite_rows",
    "floor_of",
    "floor_row",
    "fly",
    "passive_reports",
    "run_segment",
    "warm_up",
]

Progress = Callable[[float], None]


def fly(scn: Scenario, progress: Progress | None = None, chunk: float = 1.0) -> Flight:
    """Simulate the scenario.

    ``progress`` is called with the simulated time done so far, every ``chunk`` seconds of
    simulated time; without it the whole flight is one kernel call.
    """
    if scn.control.model != "handcrafted":
        return fly_targeted(scn, progress)
    km = packing.pack(scn)
    warm_up(km)
    dt = scn.simulation.dt
    n_total = int(round(scn.simulation.duration / dt))
    states = K.initial_state(scn)
    setp = np.zeros(1)
    parts = []
    cpu = 0.0
    done = 0
    end = "duration"
    failure: Failure | None = None
    per_chunk = n_total if progress is None else max(1, int(round(chunk / dt)))
    while done < n_total:
        n = min(per_chunk, n_total - done)
        c0 = time.process_time()
        rec, status, fail = run_segment(km, states, setp, done, dt, n)
        cpu += time.process_time() - c0
        rows = rec[0] if done + n >= n_total else rec[0, :-1]
        if status[0] != K.STATUS_OK:
            rows = rec[0, : fail[0]]  # the states before the one that failed
            failure = failure_of(int(status[0]), int(fail[0]), states[0], rows, dt, done)
            rows = finite_rows(rows)
        rows, landed = clip_at_floor(scn, rows)
        parts.append(rows)
        done += n
        if progress is not None:
            progress(done * dt)
        if landed:  # the floor came first: the flight ended there
            end, failure = floor_of(scn)[1], None
            break
        if failure is not None:
            end = "blow-up"
            break
    allrec = np.concatenate(parts) if parts else np.zeros((0, K.record_width(km)))
    if end == "ground":  # a landing or a crash, by the touchdown's speed, sink and attitude
        end = end_of(scn, allrec[-2:], end)
    steps = allrec.shape[0]
    flight = Flight(
        scn,
        allrec,
        -np.ones(steps, dtype=np.int64),
        np.zeros(steps),
        cpu,
        passive_reports(scn, allrec),
        end=end,
        failure=failure,
    )
    if failure is not None:
        raise FlightError(failure, flight)
    return flight


def passive_reports(scn: Scenario, rec: np.ndarray) -> list[TargetReport]:
    """Closest approach to each target of a flight that does not steer (hand-crafted model)."""
    out = []
    three = scn.simulation.dynamics == "6dof"
    for k, (given, point) in enumerate(zip(scn.targets, scn.target_points, strict=True)):
        at = tuple(float(v) for v in given)
        if len(rec) == 0:  # nothing was flown
            out.append(TargetReport(k, at, False, math.inf, 0.0, "nothing was flown"))
            continue
        d = target_distance(rec, point, three)
        i = int(np.argmin(d))
        reached = bool(d[i] <= scn.control.target_radius)
        cause = None if reached else "the hand-crafted model does not steer toward targets"
        out.append(TargetReport(k, at, reached, float(d[i]), float(rec[i, 0]), cause))
    return out
