"""trajectory.csv and summary.json: the flight as a table and its figures."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..core.columns import COLUMNS, STROKES, columns_of
from ..core.flight import ENDS, Flight
from ..core.landing import touchdown_of
from ..core.tunnel import TunnelResult

#: trajectory.csv's header: the names of ``core.columns.COLUMNS``, in order.
CSV_COLUMNS = [c.name for c in COLUMNS]


def write_csv(flight: Flight, path: str | Path) -> None:
    """One row a time step, the columns of ``core.columns.COLUMNS``: numbers in 6 significant
    digits (angles in degrees, forces in N, moment in N m, power in W), a label column's code in
    words (stroke down/up/none, the phase's mode), an integer column as an integer."""
    cells: list[list[str]] = []
    columns = columns_of(flight)  # in 3-D the further columns come after the planar ones
    for c in columns:
        v = c.values(flight)
        if c.labels is not None:
            names = c.labels(flight)
            cells.append([names[k] for k in v])
        elif c.kind == "integer":
            cells.append([str(int(k)) for k in v])
        else:
            cells.append([f"{x:.6g}" for x in v])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([c.name for c in columns])
        w.writerows(zip(*cells, strict=True))


def summary(flight: Flight) -> dict[str, Any]:
    scn = flight.scenario
    d = flight.duration
    speed = flight.speed
    out = {
        "scenario": scn.name,
        "model": scn.control.model,
        "duration_s": round(d, 6),
        "steps": int(len(flight.t)),
        "dt_s": scn.simulation.dt,
        "cpu_seconds": flight.cpu_seconds,
        "cpu_per_simulated_second": flight.cpu_seconds / d if d > 0 else None,
        "speed_min_mps": float(speed.min()),
        "speed_max_mps": float(speed.max()),
        "altitude_min_m": float(flight.y.min()),
        "altitude_max_m": float(flight.y.max()),
        "final_position_m": [float(flight.x[-1]), float(flight.y[-1])],
        "targets": [t.to_dict() for t in flight.targets],
        "search": flight.search,
        "end": {"reason": flight.end, "what": ENDS[flight.end]},
        "touchdown": None
        if (td := touchdown_of(scn, flight.rec, flight.end)) is None
        else td.to_dict(),
        "failure": None if flight.failure is None else flight.failure.to_dict(),
    }
    if flight.sixdof:  # the end's world Z (final_position_m keeps the plane's X, Y)
        out["final_z_m"] = float(flight.z[-1])
    return out


def strict_json(data: Any) -> str:
    """``data`` as strict JSON (RFC 8259: no NaN or infinity), indented.

    A non-finite number anywhere in ``data`` is a bug upstream, so it raises ValueError naming
    the key instead of being written in a form that JSON parsers refuse.
    """

    def check(v: Any, where: str) -> None:
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"non-finite number {v} at {where} in the summary")
        if isinstance(v, dict):
            for k, x in v.items():
                check(x, f"{where}.{k}")
        elif isinstance(v, list | tuple):
            for i, x in enumerate(v):
                check(x, f"{where}[{i}]")

    check(data, "summary")
    return json.dumps(data, indent=2, allow_nan=False) + "\n"


def tunnel_csv(res: TunnelResult, path: str | Path) -> None:
    """Wind-tunnel histories: time, stroke, thrust, normal force, moment, wing angles (deg)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "t",
                "stroke",
                "thrust",
                "normal",
                "moment",
                "dihedral_secondaries_deg",
                "dihedral_primaries_deg",
                "sweep_secondaries_deg",
                "sweep_primaries_deg",
                "twist_secondaries_deg",
                "twist_primaries_deg",
            ]
        )
        ang = np.degrees(res.angles)
        for i in range(len(res.t)):
            w.writerow(
                [
                    f"{res.t[i]:.6g}",
                    STROKES[res.stroke[i]],
                    f"{res.thrust[i]:.6g}",
                    f"{res.normal[i]:.6g}",
                    f"{res.moment[i]:.6g}",
                    *(f"{a:.6g}" for a in ang[i]),
                ]
            )
