"""The output columns, declared once (core.columns), and everything derived from them: the CSV,
columns.json, flight.npz's named arrays and the studio's SeriesOut."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, get_args

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core.columns import BY_NAME, COLUMNS, SIXDOF_COLUMNS, STROKES
from birdflight.core.flight import Flight, fly
from birdflight.export import flightdir, tables
from birdflight.scenario import load
from birdflight.studio import service
from birdflight.studio.api import SERIES_3D, SeriesOut

from .conftest import SCENARIOS

SHIPPED = sorted(p.stem for p in SCENARIOS.glob("*.toml"))
#: The planar ones: the old writer knew no 3-D columns.
PLANAR = [n for n in SHIPPED if load(SCENARIOS / f"{n}.toml").simulation.dynamics == "planar"]


@pytest.fixture(scope="module")
def flights() -> dict[str, Flight]:
    return {name: fly(load(SCENARIOS / f"{name}.toml")) for name in SHIPPED}


# --- the implementations before the declaration, kept as references --------------------------

OLD_CSV_COLUMNS = [
    "t",
    "x",
    "y",
    "vx",
    "vy",
    "speed",
    "climb_deg",
    "body_deg",
    "thrust",
    "normal",
    "moment",
    "wing_lift",
    "wing_drag",
    "power",
    "dihedral_secondaries_deg",
    "sweep_secondaries_deg",
    "twist_secondaries_deg",
    "dihedral_primaries_deg",
    "sweep_primaries_deg",
    "twist_primaries_deg",
    "stroke",
    "phase",
    "target",
]


def old_write_csv(flight: Flight, path: Path) -> None:
    """export.tables.write_csv as it was before core.columns (commit c1cc837)."""
    deg = np.degrees
    cols = [
        flight.t,
        flight.x,
        flight.y,
        flight.vx,
        flight.vy,
        flight.speed,
        deg(flight.climb_angle),
        deg(flight.body_angle),
        flight.diag(K.D_THRUST),
        flight.diag(K.D_NORMAL),
        flight.diag(K.D_MOMENT),
        flight.diag(K.D_WING_LIFT),
        flight.diag(K.D_WING_DRAG),
        flight.diag(K.D_POWER),
        deg(flight.diag(K.D_BS)),
        deg(flight.diag(K.D_ZS)),
        deg(flight.diag(K.D_TS)),
        deg(flight.diag(K.D_BP)),
        deg(flight.diag(K.D_ZP)),
        deg(flight.diag(K.D_TP)),
    ]
    stroke = flight.diag(K.D_STROKE).astype(int)
    phase = flight.diag(K.D_PHASE).astype(int)
    modes = [p.mode for p in flight.scenario.phases]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(OLD_CSV_COLUMNS)
        for i in range(len(flight.t)):
            row: list[Any] = [f"{c[i]:.6g}" for c in cols]
            row += [("none", "down", "up")[stroke[i]], modes[phase[i]], int(flight.target[i])]
            w.writerow(row)


def old_series(flight: Flight, stride: int) -> dict[str, list[Any]]:
    """studio.service.series as it was before core.columns (commit c1cc837), as a dict."""
    deg = np.degrees
    s = slice(None, None, stride)
    r = service._rounded

    def d(i: int) -> np.ndarray:
        return flight.diag(i)[s]

    return dict(
        t=r(flight.t[s], 8),
        x=r(flight.x[s]),
        y=r(flight.y[s]),
        speed=r(flight.speed[s]),
        climb_deg=r(deg(flight.climb_angle[s])),
        body_deg=r(deg(flight.body_angle[s])),
        thrust=r(d(K.D_THRUST)),
        normal=r(d(K.D_NORMAL)),
        moment=r(d(K.D_MOMENT)),
        dihedral_secondaries_deg=r(deg(d(K.D_BS))),
        dihedral_primaries_deg=r(deg(d(K.D_BP))),
        sweep_secondaries_deg=r(deg(d(K.D_ZS))),
        sweep_primaries_deg=r(deg(d(K.D_ZP))),
        twist_secondaries_deg=r(deg(d(K.D_TS))),
        twist_primaries_deg=r(deg(d(K.D_TP))),
        stroke=d(K.D_STROKE).astype(int).tolist(),
        phase=d(K.D_PHASE).astype(int).tolist(),
        target=flight.target[s].astype(int).tolist(),
    )


# --- the declaration ----------------------------------------------------------------------


def test_declaration_is_consistent():
    names = [c.name for c in COLUMNS]
    assert len(set(names)) == len(names)
    assert BY_NAME.keys() == set(names)
    for c in COLUMNS:
        angle = c.kind == "angle"
        assert c.name.endswith("_deg") == angle, c.name  # degrees only in an angle's column
        assert (c.unit == "deg") == angle, c.name
        assert (c.labels is not None) == (c.kind == "label"), c.name
        assert (c.unit == "") == (c.kind in ("integer", "label")), c.name
        assert c.description and c.description[0].isupper(), c.name


def test_angle_columns_are_degrees_of_the_radian_record(flights: dict[str, Flight]):
    f = flights["eagle_moment"]
    assert np.array_equal(BY_NAME["body_deg"].compute(f), f.rec[:, 1 + K.S_TH])  # radians
    assert np.array_equal(BY_NAME["body_deg"].values(f), np.degrees(f.rec[:, 1 + K.S_TH]))
    sweep = BY_NAME["sweep_secondaries_deg"].values(f)
    assert np.array_equal(sweep, np.degrees(f.diag(K.D_ZS)))
    assert 1.0 < np.ptp(sweep) < 180.0  # a beat's range in degrees, not radians
    assert BY_NAME["stroke"].values(f).dtype == np.int64
    assert BY_NAME["stroke"].labels is not None
    assert BY_NAME["stroke"].labels(f) == STROKES


# --- trajectory.csv -----------------------------------------------------------------------


@pytest.mark.parametrize("name", PLANAR)
def test_csv_is_byte_identical_to_the_old_writer(
    name: str, flights: dict[str, Flight], tmp_path: Path
):
    f = flights[name]
    old, new = tmp_path / "old.csv", tmp_path / "new.csv"
    old_write_csv(f, old)
    tables.write_csv(f, new)
    assert len(old.read_bytes().splitlines()) == len(f.t) + 1  # the reference wrote every row
    assert new.read_bytes() == old.read_bytes()
    assert tables.CSV_COLUMNS == OLD_CSV_COLUMNS


# --- the studio ---------------------------------------------------------------------------


def test_series_model_is_the_studio_columns():
    fields = SeriesOut.model_fields
    studio = [c for c in COLUMNS if c.studio]
    # The studio's columns, then those of a flight in 3-D the page draws (null if planar).
    assert list(fields) == [c.name for c in studio] + list(SERIES_3D)
    sixdof = {c.name: c for c in SIXDOF_COLUMNS}
    for name in SERIES_3D:
        assert not fields[name].is_required() and fields[name].default is None, name
        assert (fields[name].description or "").startswith(sixdof[name].description), name
        assert f"[{sixdof[name].unit}]" in (fields[name].description or ""), name
    assert {"vx", "vy", "wing_lift", "wing_drag", "power"}.isdisjoint(fields)  # CSV only
    for c in studio:
        (item,) = get_args(fields[c.name].annotation)
        assert item is (int if c.kind in ("integer", "label") else float), c.name
        desc = fields[c.name].description or ""
        assert desc.startswith(c.description), c.name
        assert desc.endswith(f"[{c.unit}]") == bool(c.unit), c.name
    assert fields["body_deg"].description.endswith("[deg]")  # type: ignore[union-attr]
    assert fields["moment"].description.endswith("[N m]")  # type: ignore[union-attr]


@pytest.mark.parametrize("stride", [1, 7])
def test_series_equals_the_old_builder(stride: int, flights: dict[str, Flight]):
    f = flights["eagle_moment"]
    new = service.series(f, stride).model_dump()
    old = old_series(f, stride)
    lateral = {k: new.pop(k) for k in SERIES_3D}
    assert lateral == dict.fromkeys(SERIES_3D)  # a planar flight sends none
    assert new.keys() == old.keys()
    for k in old:
        assert new[k] == old[k], k
    assert len(new["t"]) == len(range(0, len(f.t), stride))


# --- the flight folder --------------------------------------------------------------------


def test_flight_folder_carries_the_columns(flights: dict[str, Flight], tmp_path: Path):
    f = flights["eagle_handcrafted"]
    flightdir.write(f, tmp_path)
    table = json.loads((tmp_path / "columns.json").read_text())["columns"]
    assert [c["name"] for c in table] == tables.CSV_COLUMNS
    assert [(c["unit"], c["kind"], c["description"]) for c in table] == [
        (c.unit, c.kind, c.description) for c in COLUMNS
    ]
    by = {c["name"]: c for c in table}
    assert by["phase"]["labels"] == [p.mode for p in f.scenario.phases]
    assert by["stroke"]["labels"] == ["none", "down", "up"]
    assert "labels" not in by["speed"]
    rows = list(csv.reader((tmp_path / "trajectory.csv").open()))
    with np.load(tmp_path / "flight.npz") as z:
        keys = set(z.files)
        # The raw record and its companions are still there, beside the named columns.
        assert {"rec", "target", "setpoint", "cpu_seconds", "station_alpha"} <= keys
        assert np.array_equal(z["rec"], f.rec)
        for c in table:
            v = z[c["npz"]]
            assert v.shape == (len(f.t),), c["name"]
            assert np.array_equal(v, BY_NAME[c["name"]].values(f)), c["name"]
        # The CSV's cells are the npz's numbers, rounded to 6 digits, and the labels' names.
        j = tables.CSV_COLUMNS.index("climb_deg")
        assert [float(r[j]) for r in rows[1:]] == pytest.approx(z["columns/climb_deg"], rel=1e-5)
        k = tables.CSV_COLUMNS.index("phase")
        assert [r[k] for r in rows[1:]] == [by["phase"]["labels"][i] for i in z["columns/phase"]]
    back = flightdir.read(tmp_path)
    assert np.array_equal(back.rec, f.rec)


def test_docs_table_is_the_declaration():
    """docs/export.md's table of the columns lists each one as core.columns declares it."""
    text = (Path(__file__).parents[1] / "docs" / "export.md").read_text()
    start = text.index("| column | unit | kind | meaning |")
    rows = [r for r in text[start:].split("\n\n")[0].splitlines()[2:]]
    assert rows == [f"| {c.name} | {c.unit or '-'} | {c.kind} | {c.description} |" for c in COLUMNS]
