"""Blow-ups, compiled: caught, named, and the flight up to them kept; runs that are the same
however they are run (in pieces, in one call, on one thread or two)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numba
import numpy as np
import pytest
from typer.testing import CliRunner

from birdflight.cli import app
from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.flight import FlightError, finite_rows, fly, run_segment
from birdflight.core.params import Scenario
from birdflight.export import flightdir
from birdflight.scenario import load

from .conftest import SCENARIOS, with_

#: A far too light bird on the eagle's wings is flung to runaway speeds within a second.
LIGHT = "[bird]\nmass = 0.05\n[simulation]\nduration = 5.0\n"


def _strict(text: str) -> object:
    """json.loads that refuses NaN and infinities, as RFC 8259 does."""

    def refuse(token: str) -> float:
        raise ValueError(f"{token} in JSON")

    return json.loads(text, parse_constant=refuse)


def test_the_kernel_is_compiled_here() -> None:
    """Every guard test below means the compiled kernel, not the Python fallback."""
    assert os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0")
    scn = Scenario(simulation={"duration": 0.1})
    run_segment(packing.pack(scn), K.initial_state(scn), np.zeros(1), 0, 0.02, 2)
    assert K.simulate_serial.signatures, "simulate_serial did not compile"


@pytest.mark.parametrize("var", [K.S_X, K.S_VX, K.S_TH, K.S_DZC])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_state_is_caught_by_the_compiled_kernel(var: int, bad: float) -> None:
    """fastmath's "no NaN / no infinity" flags would let LLVM delete the isfinite guard; the
    kernel is compiled without them, so a non-finite state stops the bird at its first step.
    (The moment model integrates the body angle; the hand-crafted one overwrites it.)"""
    scn = Scenario(simulation={"duration": 1.0}, control={"model": "moment"})
    km = packing.pack(scn)
    states = K.initial_state(scn)
    states[0, var] = bad
    rec, status, fail = run_segment(km, states, np.zeros(1), 0, 0.02, 20)
    assert status[0] == K.STATUS_NONFINITE
    assert fail[0] == 1


def test_a_blow_up_keeps_the_flight_up_to_its_last_good_step() -> None:
    scn = Scenario(bird={"mass": 0.05}, simulation={"duration": 5.0})
    with pytest.raises(FlightError, match=r"blew up at t = [0-9.]+ s: .*last good state") as e:
        fly(scn)
    flight, failure = e.value.flight, e.value.failure
    assert flight.failure is failure and flight.end == "blow-up"
    assert np.all(np.isfinite(flight.rec))
    assert len(flight.t) >= 2
    assert flight.t[-1] == pytest.approx(failure.last_time)
    assert failure.time == pytest.approx(failure.last_time + scn.simulation.dt)
    assert failure.last_state == pytest.approx(tuple(flight.rec[-1, 1 : 1 + K.N_STATE]))
    # The same flight without the blow-up's tail: the kept rows are the rows a shorter run flies.
    short = fly(with_(scn, simulation={"duration": round(failure.last_time, 6)}))
    assert np.array_equal(short.rec, flight.rec)


def test_a_blow_up_writes_the_flight_so_far_and_exits_1(tmp_path: Path) -> None:
    bad = tmp_path / "light.toml"
    bad.write_text(LIGHT)
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["fly", str(bad), "--out", str(out)])
    assert res.exit_code == 1
    assert "blew up at t =" in res.output and str(out) in res.output
    summary = _strict((out / "summary.json").read_text())
    assert isinstance(summary, dict)
    assert summary["end"]["reason"] == "blow-up"
    failure = summary["failure"]
    assert failure["kind"] in ("runaway", "non-finite", "tumble")
    assert failure["last_good_time_s"] < failure["time_s"] <= 5.0
    csv = (out / "trajectory.csv").read_text().lower()
    assert "nan" not in csv and "inf" not in csv
    # The folder is a flight folder like any other: it reads back, failure and all, and plots.
    back = flightdir.read(out)
    assert back.failure is not None and back.failure.time == pytest.approx(failure["time_s"])
    res = CliRunner().invoke(app, ["plot", str(out)])
    assert res.exit_code == 0, res.output


def test_a_blow_up_after_the_last_target_costs_nothing_already_flown() -> None:
    """The moment eagle without its path limit tumbles after P4 (measured: at 9.1 s).  The
    flight is returned, not raised, and ends there, each target as the flight left it."""
    scn = load(SCENARIOS / "eagle_moment.toml")
    loose = fly(with_(scn, control={"path_limit": None}))
    assert loose.failure is not None and loose.failure.after_course
    assert loose.end == "blow-up"
    assert all(t.cause is None or "blew up" not in t.cause for t in loose.targets)
    assert loose.targets[-1].reached
    assert np.all(np.isfinite(loose.rec))
    assert loose.t[-1] == pytest.approx(loose.failure.last_time)


def _blowing_up_at(t_fail: float, monkeypatch: pytest.MonkeyPatch) -> None:
    """Make the first real control cycle (one bird, every step recorded) that spans ``t_fail``
    report a tumble at that step, as if the bird had blown up there."""
    from birdflight.core import targeting

    real = targeting.run_segment
    fired: list[int] = []

    def run(km, states, setpoints, i0, dt, n_steps, rec_every=1, tabs=None, efforts=None):  # type: ignore[no-untyped-def]
        rec, status, fail = real(km, states, setpoints, i0, dt, n_steps, rec_every, tabs, efforts)
        j = int(round(t_fail / dt)) - i0
        if not fired and states.shape[0] == 1 and rec_every == 1 and 0 < j <= n_steps:
            fired.append(i0)
            status[0], fail[0] = K.STATUS_TUMBLE, j
        return rec, status, fail

    monkeypatch.setattr(targeting, "run_segment", run)


def test_a_blow_up_in_the_discarded_part_of_a_cycle_costs_nothing(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A cycle is flown to its end and cut at the step the target is reached; a blow-up after
    that step, in the part thrown away, is never flown: the flight is the flight without it."""
    scn = load(SCENARIOS / "eagle_moment.toml")
    ref = fly(scn)
    p1 = scn.targets[0]
    d = np.hypot(ref.x - p1[0], ref.y - p1[1])
    t_reach = float(ref.t[np.flatnonzero(d <= scn.control.target_radius)[0]])
    cycle_end = (math.floor(t_reach / scn.control.cycle_time) + 1) * scn.control.cycle_time
    t_fail = min(t_reach + 0.1, cycle_end)
    assert t_fail > t_reach + scn.simulation.dt / 2
    _blowing_up_at(t_fail, monkeypatch)
    f = fly(scn)
    assert f.failure is None
    assert np.array_equal(f.rec, ref.rec)


def test_a_blow_up_during_the_course_raises_with_the_flight_so_far(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    scn = load(SCENARIOS / "eagle_moment.toml")
    ref = fly(scn)
    _blowing_up_at(1.0, monkeypatch)
    with pytest.raises(FlightError, match="tumbled") as e:
        fly(scn)
    f = e.value.flight
    assert e.value.failure.time == pytest.approx(1.0) and not e.value.failure.after_course
    assert f.t[-1] == pytest.approx(1.0 - scn.simulation.dt)
    assert np.array_equal(f.rec, ref.rec[: len(f.rec)])
    assert all(not t.reached and "blew up at t = 1.00 s" in (t.cause or "") for t in f.targets)


def test_a_blow_up_after_the_course_ends_the_flight_there(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    scn = load(SCENARIOS / "eagle_moment.toml")
    ref = fly(scn)
    t_last = max(t.closest_time for t in ref.targets)
    t_fail = round(t_last + 2.0, 2)
    _blowing_up_at(t_fail, monkeypatch)
    f = fly(scn)  # not raised: every target was dealt with before
    assert f.failure is not None and f.failure.after_course and f.end == "blow-up"
    assert f.t[-1] == pytest.approx(t_fail - scn.simulation.dt)
    assert np.array_equal(f.rec, ref.rec[: len(f.rec)])
    assert [t.reached for t in f.targets] == [t.reached for t in ref.targets]


def test_summary_json_is_strict_json_for_every_shipped_scenario(tmp_path: Path) -> None:
    for name in ("eagle_handcrafted", "eagle_moment"):
        out = tmp_path / name
        res = CliRunner().invoke(app, ["fly", str(SCENARIOS / f"{name}.toml"), "--out", str(out)])
        assert res.exit_code == 0, res.output
        data = _strict((out / "summary.json").read_text())
        assert isinstance(data, dict) and data["failure"] is None
        assert data["end"]["reason"] in ("duration", "floor", "last target", "landed", "ground")
        # a flight that met the ground says how (core/landing.py)
        assert (data["touchdown"] is not None) == (data["end"]["reason"] in ("landed", "ground"))


def test_a_name_with_rich_markup_is_printed_not_parsed(tmp_path: Path) -> None:
    scn = tmp_path / "markup.toml"
    scn.write_text('name = "a[/]b [bold]c"\n[simulation]\nduration = 0.5\n')
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["fly", str(scn), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "a[/]b [bold]c" in res.output


@pytest.mark.parametrize("chunk", [0.02, 0.37, 1.0, 4.9])
def test_a_flight_run_in_pieces_is_the_flight_run_at_once(chunk: float) -> None:
    """The progress bar makes fly() call the kernel in chunks; the kernel counts time in steps
    (t = i dt), so every chunk size gives the same flight bit for bit, keyframe and phase
    boundaries included."""
    scn = load(SCENARIOS / "eagle_handcrafted.toml")
    whole = fly(scn)
    seen: list[float] = []
    parts = fly(scn, progress=seen.append, chunk=chunk)
    assert seen and seen[-1] == pytest.approx(whole.t[-1], abs=scn.simulation.dt)
    assert np.array_equal(whole.rec, parts.rec)


def test_the_thread_count_does_not_change_a_batch() -> None:
    """A batch large enough for the parallel path gives the same records on one thread and on
    every core."""
    scn = load(SCENARIOS / "eagle_sweep.toml")
    km = packing.pack(scn)
    n = 2 * K.PARALLEL_MIN_BIRDS
    start = K.initial_state(scn, n)
    start[:, K.S_VX] *= np.linspace(0.9, 1.1, n)
    setp = np.linspace(-0.3, 0.3, n)
    runs = []
    before = numba.get_num_threads()
    try:
        for threads in (1, numba.config.NUMBA_NUM_THREADS):
            numba.set_num_threads(threads)
            rec, status, _ = run_segment(km, start.copy(), setp, 0, scn.simulation.dt, 100)
            runs.append((rec, status))
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(runs[0][0], runs[1][0])
    assert np.array_equal(runs[0][1], runs[1][1])


@pytest.mark.parametrize("param", ["P_RHO0", "P_WX", "P_G"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_non_finite_force_inside_the_kernel_is_caught(param: str, bad: float) -> None:
    """A NaN or infinity born inside the compiled force model (air density, wind, gravity
    made non-finite behind the validation's back) must still stop the bird, named."""
    scn = Scenario(simulation={"duration": 1.0}, control={"model": "moment", "search": "line"})
    km = packing.pack(scn)
    km.p[getattr(K, param)] = bad
    states = K.initial_state(scn)
    rec, status, fail = run_segment(km, states, np.zeros(1), 0, 0.02, 20)
    assert status[0] in (K.STATUS_NONFINITE, K.STATUS_RUNAWAY)
    assert np.all(np.isfinite(rec[0, : fail[0], : 1 + K.N_STATE]))  # the states before it
    kept = finite_rows(rec[0, : fail[0]])  # what a flight keeps: forces finite too
    assert np.all(np.isfinite(kept)) and len(kept) < fail[0] + 1


def test_a_flight_whose_forces_are_never_finite_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Forces non-finite from the very first step: nothing finite to keep, so fly names the
    blow-up, writes nothing and exits 1."""
    real = packing.pack

    def pack(scn):  # type: ignore[no-untyped-def]
        km = real(scn)
        km.p[K.P_RHO0] = math.nan
        return km

    monkeypatch.setattr(packing, "pack", pack)
    bad = tmp_path / "s.toml"
    bad.write_text("[simulation]\nduration = 1.0\n")
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["fly", str(bad), "--out", str(out)])
    assert res.exit_code == 1, res.output
    assert "blew up" in res.output and "nothing was written" in res.output
    assert not out.exists()
