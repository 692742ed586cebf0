"""A flight folder: what ``birdflight fly`` writes and ``export``/``render``/``plot`` read.

    scenario.toml    the scenario as run (loads with ``birdflight.scenario.load``)
    flight.npz       the full record (time, state, diagnostics), target index, set-points,
                     and each output column by name (``columns/<name>``, ``core.columns``)
    trajectory.csv   the table for people and spreadsheets
    columns.json     the output columns' names, units, kinds and meanings
    summary.json     figures of the run
    trajectory.png   Fig. 11-style plot

Reading checks that each file is there and consistent, and names the one that is not.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..core import kernel as K
from ..core import packing
from ..core.columns import columns_of
from ..core.flight import ENDS, Failure, Flight, TargetReport
from ..scenario import ScenarioError, dumps, load
from . import plots, tables

#: Prefix of flight.npz's per-column arrays: ``columns/speed``, ``columns/body_deg``, ...
NPZ_COLUMNS = "columns/"


def column_table(flight: Flight) -> dict[str, object]:
    """columns.json: trajectory.csv's and flight.npz's columns (``core.columns.COLUMNS``), in
    order, each with its unit, kind and meaning, and a label column's names by code."""
    return {
        "columns": [{**c.to_dict(flight), "npz": NPZ_COLUMNS + c.name} for c in columns_of(flight)]
    }


class FlightDirError(ValueError):
    """A flight folder that is missing a file or holds a broken one."""


def write(
    flight: Flight, folder: Path, extra: dict[str, object] | None = None
) -> dict[str, object]:
    """Write every file of a flight folder into ``folder`` (a staging folder: see atomic_dir).

    A flight that blew up is written up to its last good step, its failure in summary.json.
    """
    if not np.all(np.isfinite(flight.rec)):  # the kernel keeps only finite rows: a bug if not
        raise ValueError("the flight record holds non-finite values; nothing written")
    (folder / "scenario.toml").write_text(dumps(flight.scenario))
    per_station = K.stations_of(packing.pack(flight.scenario), flight.rec)
    arrays: dict[str, Any] = {
        "rec": flight.rec,
        "target": flight.target,
        "setpoint": flight.setpoint,
        "cpu_seconds": np.array(flight.cpu_seconds),
        "station_alpha": per_station[:, :, 0],
        "station_cl": per_station[:, :, 1],
        "station_re": per_station[:, :, 2],
    }
    arrays.update({NPZ_COLUMNS + c.name: c.values(flight) for c in columns_of(flight)})
    np.savez_compressed(folder / "flight.npz", **arrays)
    tables.write_csv(flight, folder / "trajectory.csv")
    (folder / "columns.json").write_text(json.dumps(column_table(flight), indent=2) + "\n")
    data = tables.summary(flight)
    if extra:
        data.update(extra)
    (folder / "summary.json").write_text(tables.strict_json(data))
    plots.trajectory_png(flight, folder / "trajectory.png")
    return data


def read(folder: str | Path) -> Flight:
    """Load a flight folder back into a ``Flight``."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FlightDirError(
            f"{folder}: not a folder (expected the output folder of `birdflight fly`)"
        )
    for name in ("scenario.toml", "flight.npz", "summary.json"):
        if not (folder / name).is_file():
            raise FlightDirError(
                f"{folder}: missing {name}; this folder holds no complete flight (run `birdflight fly SCENARIO --out {folder}`)"
            )
    try:
        scn = load(folder / "scenario.toml")
    except ScenarioError as err:
        raise FlightDirError(f"{folder / 'scenario.toml'}: {err}") from None
    try:
        with np.load(folder / "flight.npz") as z:
            rec, target, setpoint, cpu = (
                z["rec"],
                z["target"],
                z["setpoint"],
                float(z["cpu_seconds"]),
            )
    except Exception as err:  # zip, pickle or key errors: all mean a broken file
        raise FlightDirError(
            f"{folder / 'flight.npz'}: broken file ({type(err).__name__}: {err})"
        ) from None
    width = K.record_width(packing.pack(scn))  # N_REC, and the unsteady model's lag states
    if rec.ndim != 2 or rec.shape[1] != width or len(target) != len(rec) or len(rec) < 2:
        raise FlightDirError(
            f"{folder / 'flight.npz'}: record has shape {rec.shape}; expected (steps >= 2, {width})"
        )
    if not np.all(np.isfinite(rec)):
        raise FlightDirError(f"{folder / 'flight.npz'}: record holds non-finite values")
    try:
        summary = json.loads((folder / "summary.json").read_text(), parse_constant=_no_nan)
        failure = summary.get("failure")
        failure = None if failure is None else Failure.from_dict(failure)
        end = summary.get("end", {}).get("reason", "duration")
        if end not in ENDS:
            raise ValueError(f"end.reason {end!r} is not one of {', '.join(ENDS)}")
        reports = [
            TargetReport(
                t["index"],
                tuple(t["position_m"]),
                t["reached"],
                t["closest_distance_m"],
                t["closest_time_s"],
                t.get("cause"),
            )
            for t in summary.get("targets", [])
        ]
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise FlightDirError(f"{folder / 'summary.json'}: broken file ({err})") from None
    return Flight(scn, rec, target, setpoint, cpu, reports, summary.get("search", {}), end, failure)


def _no_nan(token: str) -> float:
    raise ValueError(f"{token} is not JSON")
