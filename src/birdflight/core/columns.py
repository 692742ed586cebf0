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

    @property
    def whole(self) -> bool:
        """Its values are integers (an index or a label's code), not measurements."""
        return self.kind in ("integer", "label")

    def values(self, flight: Flight) -> np.ndarray:
        """The column in its output unit: degrees for an angle, integers for an index."""
        v = self.compute(flight)
        if self.kind == "angle":
            return np.degrees(v)
        if self.whole:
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


def _real(name: str, d: int, studio: bool = True) -> Column:
    """A column of the kernel's diagnostic ``d``: its unit and meaning from ``K.DIAGS``."""
    slot = K.DIAGS[d]
    return Column(name, slot.unit, slot.description, "real", _diag(d), studio=studio)


def _wing(d: int, what: str, part: str) -> Column:
    """A wing angle's column, from its diagnostic ``d`` (``K.DIAGS``: radians, shown in
    degrees)."""
    slot = K.DIAGS[d]
    if slot.unit != "rad":
        raise ValueError(f"{slot.const} is not an angle: {slot.unit}")
    return Column(
        f"{what}_{part}_deg",
        "deg",
        f"{slot.description} (the other wing mirrors it)",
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
    _real("thrust", K.D_THRUST),
    _real("normal", K.D_NORMAL),
    _real("moment", K.D_MOMENT),
    _real("wing_lift", K.D_WING_LIFT, studio=False),
    _real("wing_drag", K.D_WING_DRAG, studio=False),
    _real("power", K.D_POWER, studio=False),
    _wing(K.D_BS, "dihedral", "secondaries"),
    _wing(K.D_ZS, "sweep", "secondaries"),
    _wing(K.D_TS, "twist", "secondaries"),
    _wing(K.D_BP, "dihedral", "primaries"),
    _wing(K.D_ZP, "sweep", "primaries"),
    _wing(K.D_TP, "twist", "primaries"),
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


def _extra(slot: int) -> Callable[[Flight], np.ndarray]:
    """A ``layout.SIXDOF`` slot's column of the record (kept after the diagnostics)."""

    def get(flight: Flight) -> np.ndarray:
        return flight.sixdof_slot(slot)

    return get


def _euler(k: int) -> Callable[[Flight], np.ndarray]:
    """Yaw (0), pitch (1) or roll (2) of the record's attitude quaternions (R = R_Y(yaw)
    R_Z(pitch) R_X(roll), docs/model.md, "Flight in three dimensions")."""

    def get(flight: Flight) -> np.ndarray:
        q = [_extra(slot)(flight) for slot in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
        return np.array([K.euler_angles(*row)[k] for row in zip(*q, strict=True)])

    return get


def _slot(name: str, slot: int) -> Column:
    """A column of a ``layout.SIXDOF`` slot: unit and meaning from its row."""
    row = K.SIXDOF[slot - K.N_STATE]
    return Column(name, row.unit, row.description, "real", _extra(slot), studio=False)


#: The further columns of a flight in 3-D (``simulation.dynamics = "6dof"``), after
#: ``COLUMNS``: a planar flight's outputs have none of them.
SIXDOF_COLUMNS: tuple[Column, ...] = (
    _slot("z", K.S3_Z),
    _slot("vz", K.S3_VZ),
    Column("roll_deg", "deg", "Roll, right wing down positive", "angle", _euler(2), studio=False),
    Column(
        "pitch_deg",
        "deg",
        "Pitch of the body axis above the horizontal",
        "angle",
        _euler(1),
        studio=False,
    ),  # fmt: skip
    Column(
        "yaw_deg",
        "deg",
        "Yaw of the nose from world +X about the vertical, nose left (toward -Z) positive",
        "angle",
        _euler(0),
        studio=False,
    ),
    Column(
        "heading_deg",
        "deg",
        "Ground track: direction of the ground velocity from world +X about the vertical, "
        "toward -Z positive like the yaw, continuous through +-180 deg (nan where the bird is at rest over the ground)",
        "angle",
        lambda f: f.ground_track,
        studio=False,
    ),
    _slot("p", K.S3_P),
    Column(
        "q",
        "rad/s",
        "Body rate about body z (pitch rate, nose up)",
        "real",
        lambda f: f.rec[:, 1 + K.S_DTH],
        studio=False,
    ),  # fmt: skip
    _slot("r", K.S3_R),
)


def columns_of(flight: Flight) -> tuple[Column, ...]:
    """The output columns of ``flight``: ``COLUMNS``, and in 3-D ``SIXDOF_COLUMNS`` after them."""
    if flight.sixdof:
        return COLUMNS + SIXDOF_COLUMNS
    return COLUMNS
