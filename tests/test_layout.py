"""The kernel's declarations (core/layout.py): every constant is its table row's index, every
row has an SI unit, and the names the package prints and exports come from the tables."""

from __future__ import annotations

import re

import pytest

from birdflight.core import kernel as K
from birdflight.core import layout as L
from birdflight.core.columns import COLUMNS
from birdflight.core.record import STATE_NAMES, Failure

TABLES = {"S_": L.STATE, "P_": L.PARAMS, "D_": L.DIAGS, "M_": L.MEMORY}
COUNTS = {"S_": L.N_STATE, "P_": L.N_P, "D_": L.N_DIAG, "M_": L.N_AM}
#: The SI units (and "1", a pure number) a slot's unit is built from.
SI = {"m", "s", "kg", "K", "J", "N", "W", "rad", "1"}


@pytest.mark.parametrize("prefix", TABLES)
def test_every_constant_is_its_rows_index(prefix: str) -> None:
    table = TABLES[prefix]
    assert len(table) == COUNTS[prefix]
    for i, slot in enumerate(table):
        assert slot.const.startswith(prefix), slot
        assert getattr(L, slot.const) == i, f"layout.{slot.const} is not row {i}"
        assert getattr(K, slot.const) == i, f"kernel.{slot.const} is not row {i}"


@pytest.mark.parametrize("prefix", TABLES)
def test_no_constant_without_a_row(prefix: str) -> None:
    """No slot constant is declared outside its table (in layout or re-exported by kernel)."""
    rows = {slot.const for slot in TABLES[prefix]}
    assert len(rows) == len(TABLES[prefix]), "a constant is declared twice"
    for mod in (L, K):
        consts = {n for n, v in vars(mod).items() if n.startswith(prefix) and type(v) is int}
        assert consts == rows, f"{mod.__name__}: {sorted(consts ^ rows)}"


def _si(unit: str) -> bool:
    tokens = re.split(r"[ /()]+|\^\d", unit)
    return all(t in SI for t in tokens if t)


@pytest.mark.parametrize("prefix", TABLES)
def test_every_row_has_an_si_unit_and_a_meaning(prefix: str) -> None:
    names = [slot.name for slot in TABLES[prefix]]
    assert len(set(names)) == len(names), "two slots share a name"
    for slot in TABLES[prefix]:
        assert slot.unit and _si(slot.unit), f"{slot.const}: unit {slot.unit!r} is not SI"
        assert slot.name and slot.description, slot


def test_the_unit_check_refuses_degrees() -> None:
    assert _si("kg m^2") and _si("J/(kg K)") and _si("rad/s^2")
    assert not _si("deg") and not _si("deg/s") and not _si("km/h")


def test_state_names_come_from_the_table() -> None:
    """Failure reports name the state as the table does, angles shown in degrees."""
    assert [n for n, _ in STATE_NAMES] == [v.name for v in L.STATE]
    shown = dict(STATE_NAMES)
    assert shown["body angle"] == "deg" and shown["body rate"] == "deg/s"
    assert shown["x"] == "m" and shown["effort"] == "1"
    state = tuple(float(q) for q in range(L.N_STATE))
    f = Failure(1.0, K.STATUS_NONFINITE, 0.9, state, ("vx",))
    shown_state = f.shown_state()
    assert shown_state[L.S_TH] == ("body angle", "deg", pytest.approx(4 * 57.29577951308232))
    assert shown_state[L.S_Y] == ("y", "m", 1.0)


def test_diagnostic_columns_take_the_tables_units() -> None:
    by_name = {c.name: c for c in COLUMNS}
    for name, d in [("thrust", L.D_THRUST), ("moment", L.D_MOMENT), ("power", L.D_POWER)]:
        assert by_name[name].unit == L.DIAGS[d].unit
        assert by_name[name].description == L.DIAGS[d].description
    assert by_name["sweep_primaries_deg"].unit == "deg" and L.DIAGS[L.D_ZP].unit == "rad"


def test_one_batch_loop_compiled_twice() -> None:
    """simulate_serial and simulate_parallel are the same Python loop, compiled once for one
    core and once for all, each under its own name so Numba's cache keeps them apart."""
    serial, parallel = K.simulate_serial, K.simulate_parallel
    assert serial.py_func.__code__ is parallel.py_func.__code__
    assert serial.py_func.__qualname__ != parallel.py_func.__qualname__
    assert parallel.targetoptions.get("parallel") and not serial.targetoptions.get("parallel")


def test_sixdof_slots_follow_the_planar_state() -> None:
    """The 3-D body's slots (layout.SIXDOF) are indices into the whole state, after N_STATE;
    no S3_ constant lacks a row, and each has an SI unit."""
    rows = {slot.const for slot in L.SIXDOF}
    assert {n for n, v in vars(L).items() if n.startswith("S3_") and type(v) is int} == rows
    for i, slot in enumerate(L.SIXDOF):
        assert getattr(L, slot.const) == L.N_STATE + i, slot
        assert getattr(K, slot.const) == L.N_STATE + i, slot
        assert _si(slot.unit) and slot.description, slot
    assert K.N_STATE6 == L.N_STATE + L.N_SIXDOF
