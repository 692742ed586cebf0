"""The flight's output columns, declared once: name, unit, meaning and how to get them.

Every per-step series a flight is exported as comes from ``COLUMNS``: trajectory.csv's header
and rows (``export.tables.write_csv``), the column table of a flight folder (columns.json) and
the named arrays of flight.npz (``export.flightdir``), and the studio's ``SeriesOut``
(``studio.api``), the columns marked ``studio``.

A column's ``compute`` takes the ``Flight`` and gives SI values, angles in radians (the
record's own units); ``values`` turns an angle column into degrees, the one place the
output's degrees are made.  An angle column's name ends in ``_deg``, and only an angle
column's does.  A ``label`` column holds a small integer per step, the index into its
``labels`` (the stroke's name, the phase's mode), which the CSV writes in words.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from . import kernel as K
from .record import Flight

#: What a column holds: a real number in ``unit``; an angle (radians in the record, degrees
#: out); an integer count or index; an index into ``labels``.
ColumnKind = Literal["real", "angle", "integer", "label"]

#: The names of the kernel's stroke codes (``kinematics``: 0 not beating, 1 down, 2 up).
STROKES = ("none", "down", "up")


@dataclass(frozen=True)
class Column:
    """One output column: ``compute(flight)`` is its array over the steps, in SI units and
    radians; ``unit`` the unit of ``values`` (degrees for an angle; "" for an index)."""

    name: str
    unit: str
    description: str
    kind: ColumnKind
    compute: Callable[[Flight], np.ndarray]
    #: The names of a label column's codes, given the flight (its phases' modes differ).
    labels: Callable[[Flight], tuple[str, ...]] | None = None
    #: Sent to the studio's page (``studio.api.SeriesOut``).
    studio: bool = True

    def values(self, flight: Flight) -> np.ndarray:
        """The column in its output unit: degrees for an angle, integers for an index."""
        v = self.compute(flight)
        if self.kind == "angle":
            return np.degrees(v)
        if self.kind in ("integer", "label"):
            return v.astype(np.int64)
        return v

    def to_dict(self, flight: Flight) -> dict[str, object]:
        """The column's name, unit, kind and meaning; a label column's names by code."""
        d: dict[str, object] = {
            "name": self.name,
            "unit": self.unit,
            "kind": self.kind,
            "description": self.description,
        }
        if self.labels is not None:
            d["labels"] = list(self.labels(flight))
        return d


def _diag(i: int) -> Callable[[Flight], np.ndarray]:
    def get(flight: Flight) -> np.ndarray:
        return flight.diag(i)

    return get


def _modes(flight: Flight) -> tuple[str, ...]:
    return tuple(p.mode for p in flight.scenario.phases)


def _wing(d: int, what: str, part: str, name: str) -> Column:
    return Column(
        f"{what}_{part}_deg",
        "deg",
        f"{name} of the {part} (the other wing mirrors it)",
        "angle",
        _diag(d),
    )


#: The columns, in trajectory.csv's order.
COLUMNS: tuple[Column, ...] = (
    Column("t", "s", "Time since the start", "real", lambda f: f.t),
    Column("x", "m", "Position of the cg, world X (horizontal)", "real", lambda f: f.x),
    Column("y", "m", "Position of the cg, world Y (up)", "real", lambda f: f.y),
    Column("vx", "m/s", "Ground velocity, world X", "real", lambda f: f.vx, studio=False),
    Column("vy", "m/s", "Ground velocity, world Y", "real", lambda f: f.vy, studio=False),
    Column("speed", "m/s", "Ground speed", "real", lambda f: f.speed),
    Column(
        "climb_deg",
        "deg",
        "Climb angle of the ground path, toward the heading",
        "angle",
        lambda f: f.climb_angle,
    ),
    Column(
        "body_deg", "deg", "Body angle (pitch) from the horizontal", "angle", lambda f: f.body_angle
    ),
    Column(
        "thrust", "N", "Aerodynamic force along the flight path (Eq. 1)", "real", _diag(K.D_THRUST)
    ),
    Column(
        "normal",
        "N",
        "Aerodynamic force normal to the flight path (Eq. 2)",
        "real",
        _diag(K.D_NORMAL),
    ),
    Column(
        "moment",
        "N m",
        "Pitching moment about the cg, nose up (Eq. 6; the moment model: its servo's, Eq. 11)",
        "real",
        _diag(K.D_MOMENT),
    ),
    Column(
        "wing_lift",
        "N",
        "One wing's force normal to the flight path",
        "real",
        _diag(K.D_WING_LIFT),
        studio=False,
    ),
    Column(
        "wing_drag",
        "N",
        "One wing's force against the flight path",
        "real",
        _diag(K.D_WING_DRAG),
        studio=False,
    ),
    Column(
        "power",
        "W",
        "The beat's mechanical power: the work the wings do on the air",
        "real",
        _diag(K.D_POWER),
        studio=False,
    ),
    _wing(K.D_BS, "dihedral", "secondaries", "Dihedral"),
    _wing(K.D_ZS, "sweep", "secondaries", "Sweep"),
    _wing(K.D_TS, "twist", "secondaries", "Twist"),
    _wing(K.D_BP, "dihedral", "primaries", "Dihedral"),
    _wing(K.D_ZP, "sweep", "primaries", "Sweep"),
    _wing(K.D_TP, "twist", "primaries", "Twist"),
    Column(
        "stroke",
        "",
        "Stroke of the beat: 0 none (not beating), 1 downstroke, 2 upstroke (the CSV writes "
        "none, down, up)",
        "label",
        _diag(K.D_STROKE),
        labels=lambda f: STROKES,
    ),
    Column(
        "phase",
        "",
        "Index into phases (the CSV writes the phase's mode)",
        "label",
        _diag(K.D_PHASE),
        labels=_modes,
    ),
    Column("target", "", "Target steered to (-1: none)", "integer", lambda f: f.target),
)

#: The columns by name.
BY_NAME = {c.name: c for c in COLUMNS}
