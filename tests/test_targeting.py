"""Steering to targets: the PD servo, the bisection and its fallback, reachability reports."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from birdflight.cli import app
from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.flight import fly, run_segment
from birdflight.core.params import Scenario
from birdflight.core.targeting import SearchStats, Steering, bisect, interpolate, line_distance
from birdflight.scenario import ScenarioError, load, loads

from .conftest import NO_AIR, SCENARIOS, with_


def test_pd_servo_step_matches_second_order_formula() -> None:
    """Moment model body angle after a step in the desired value: x'' = -kp (x - 1) - kd x'.
    Overshoot exp(-zeta pi / sqrt(1 - zeta^2)) and 2 % settling time ~ 4 / (zeta wn), with
    wn = sqrt(kp), zeta = kd / (2 wn) (kp = 15, kd = 1.5: zeta = 0.194, overshoot 53.7 %)."""
    scn = Scenario(
        control={"model": "moment", "search": "line"},  # the paper's servo gains
        initial={"body_angle": 0.0, "speed": 12.0, "position": (0.0, 100.0)},
        simulation={"dt": 0.002, "duration": 8.0},
    )
    km = packing.pack(scn)
    states = K.initial_state(scn)
    step = math.radians(10)
    rec, status, _ = run_segment(km, states, np.array([step]), 0, 0.002, 4000)
    assert status[0] == 0
    x = rec[0, :, 1 + K.S_TH] / step
    t = rec[0, :, 0]
    kp, kd = 15.0, 1.5
    wn = math.sqrt(kp)
    zeta = kd / (2 * wn)
    overshoot = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert x.max() - 1 == pytest.approx(overshoot, rel=2e-3)
    t_peak = math.pi / (wn * math.sqrt(1 - zeta**2))
    assert t[np.argmax(x)] == pytest.approx(t_peak, abs=0.004)
    outside = np.flatnonzero(np.abs(x - 1) > 0.02)
    t_settle = t[outside[-1] + 1]
    # 4/(zeta wn) is the envelope estimate; the last 2 % crossing lies within one half-period of it
    assert abs(t_settle - 4 / (zeta * wn)) < math.pi / (wn * math.sqrt(1 - zeta**2))


def test_bisection_finds_a_known_root_to_tolerance() -> None:
    f = lambda u: math.tan(u) - 0.3  # noqa: E731  root atan(0.3), monotone on the bracket
    root, iters, reason = bisect(f, -1.0, 1.2, f(-1.0), f(1.2), 1e-6, 60)
    assert reason is None
    assert abs(f(root)) <= 1e-6
    assert root == pytest.approx(math.atan(0.3), abs=1e-5)
    assert iters <= 25


def test_bisection_reports_a_bracket_without_root() -> None:
    f = lambda u: u * u + 1.0  # noqa: E731
    root, _, reason = bisect(f, -1.0, 1.0, f(-1.0), f(1.0), 1e-6, 60)
    assert root is None and reason == "no sign change over the bracket"


def test_interpolation_and_line_distance() -> None:
    assert interpolate(0.1, -0.1, 0.2, -0.2, 0.1) == pytest.approx(0.05)
    assert line_distance((0, 0), (10, 0), (5, 2)) == pytest.approx(2.0)
    assert line_distance((0, 0), (10, 0), (5, -2)) == pytest.approx(-2.0)


def line_search(name: str) -> Scenario:
    """A shipped scenario with the paper's line search instead of the one it ships with."""
    return with_(load(SCENARIOS / name), control={"search": "line"})


def test_fallback_is_taken_when_the_bracket_holds_no_root() -> None:
    """A target far above: no body angle in the bracket ends one cycle on the line to it."""
    scn = line_search("eagle_moment.toml")
    km = packing.pack(scn)
    steer = Steering(scn, km)
    stats = SearchStats()
    start = K.initial_state(scn)[0]
    u = steer.choose(start.copy(), 0.0, 50, (start[0] - 5.0, start[1] + 200.0), stats)
    assert stats.fallbacks == 1 and stats.fallback_reasons == {"no sign change over the bracket": 1}
    lo, hi = scn.control.bracket
    assert lo <= u <= hi


def test_one_cycle_ends_on_the_line_to_a_reachable_target() -> None:
    scn = line_search("eagle_moment.toml")
    km = packing.pack(scn)
    steer = Steering(scn, km)
    stats = SearchStats()
    start = K.initial_state(scn)[0]
    target = (start[0] - 60.0, start[1] + 4.0)  # ahead (heading -X), gently above
    n = round(scn.control.cycle_time / scn.simulation.dt)
    u = steer.choose(start.copy(), 0.0, n, target, stats)
    assert stats.fallbacks == 0
    ends, status = steer.trial_ends(start, 0.0, n, np.array([u]))
    d = line_distance((start[0], start[1]), target, (ends[0, 0], ends[0, 1]))
    assert status[0] == 0 and abs(d) <= scn.control.tolerance


@pytest.fixture(scope="module")
def moment_flight():
    return fly(load(SCENARIOS / "eagle_moment.toml"))


def test_moment_scenario_passes_p1_to_p3_within_2_m(moment_flight) -> None:
    reps = moment_flight.targets
    assert [r.reached for r in reps[:3]] == [True, True, True]
    assert max(r.closest_distance for r in reps[:3]) <= 2.0
    assert 5.0 <= moment_flight.speed.min() and moment_flight.speed.max() <= 25.0


def test_moment_model_pitches_in_oscillations(moment_flight) -> None:
    """The paper's remark: the servo makes the body pitch back and forth while steering."""
    th = moment_flight.body_angle
    rate = np.diff(th)
    sign_changes = np.count_nonzero(np.diff(np.sign(rate[np.abs(rate) > 1e-4])))
    assert sign_changes >= 6
    assert np.degrees(np.ptp(th)) > 20.0


def test_target_straight_above_is_reported_missed_with_a_cause(tmp_path: Path) -> None:
    scn = load(SCENARIOS / "eagle_moment.toml")
    x0, y0 = scn.initial.position
    scn = scn.model_copy(update={"targets": [(x0, y0 + 60.0), (x0 - 80.0, y0 + 2.0)]})
    f = fly(scn)
    first = f.targets[0]
    assert not first.reached
    assert first.cause is not None and "too steep" in first.cause
    # the miss does not end the flight: it flies on into its landing phase, to the ground
    assert f.end in ("landed", "ground") and f.t[-1] > scn.phases[-1].start
    assert f.targets[1].closest_time > first.closest_time  # it went on to the next target


def test_fly_moment_scenario_summary(tmp_path: Path) -> None:
    out = tmp_path / "m"
    res = CliRunner().invoke(app, ["fly", str(SCENARIOS / "eagle_moment.toml"), "--out", str(out)])
    assert res.exit_code == 0, res.output
    s = json.loads((out / "summary.json").read_text())
    assert [t["reached"] for t in s["targets"][:3]] == [True, True, True]
    assert s["search"]["cycles"] >= 12 and "fallbacks" in s["search"]


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("[control]\nmodel = 'moment'\ncycle_time = 0\n", "control.cycle_time = 0"),
        ("[control]\nmodel = 'moment'\nbracket_deg = [10, -10]\n", "bracket must be (low, high)"),
        ("[control]\nmodel = 'moment'\ntarget_radius = -1\n", "control.target_radius = -1"),
        ("[control]\nmodel = 'moment'\nsearch = 'nearest'\n", "control.search = 'nearest'"),
        ("[control]\nmodel = 'moment'\nsearch_trials = 1\n", "control.search_trials = 1"),
        ("[control]\nmodel = 'moment'\nhorizon = 0\n", "control.horizon = 0 s"),
    ],
)
def test_bad_control_settings_fail_at_load_time(text: str, pattern: str) -> None:
    with pytest.raises(ScenarioError, match=pattern.replace("(", r"\(").replace(")", r"\)")):
        loads(text, "bad.toml")


def test_dt_halving_moment_model_converges() -> None:
    scn = load(SCENARIOS / "eagle_moment.toml")
    a = fly(with_(scn, simulation={"duration": 4.0}))
    b = fly(with_(scn, simulation={"duration": 4.0, "dt": 0.01}))
    assert max(np.max(np.abs(a.x - b.x[::2])), np.max(np.abs(a.y - b.y[::2]))) < 1.0


def test_path_limit_keeps_the_servo_from_turning_the_bird_across_its_path() -> None:
    """Without the shipped 35 deg path limit the moment eagle tumbles (the bisection drives the
    servo to the ends of its +-45 deg bracket; measured: at 9.1 s, after P4); with it the whole sequence
    is flown, and each new set-point lies within the limit of the path angle at its cycle's
    start."""
    from birdflight.core.flight import FlightError

    scn = load(SCENARIOS / "eagle_moment.toml")
    limit = scn.control.path_limit
    assert limit is not None
    try:  # a tumble during the course raises; one after it ends the flight early
        loose = fly(with_(scn, control={"path_limit": None}))
    except FlightError as err:
        loose = err.flight
    assert loose.failure is not None and "tumbled" in loose.failure.message
    assert loose.duration < scn.simulation.duration - 1.0
    f = fly(scn)
    assert f.end in ("landed", "ground") and f.t[-1] > scn.phases[-1].start  # to the ground
    climb = f.climb_angle
    for i in np.flatnonzero(np.diff(f.setpoint) != 0) + 1:
        assert abs(f.setpoint[i] - climb[i]) <= limit + 1e-9


def test_next_target_is_taken_the_moment_one_is_reached(moment_flight) -> None:
    """The steering switches to the next target at the first step within the radius, not at
    the end of the control cycle."""
    f = moment_flight
    r = f.scenario.control.target_radius
    for k, (tx, ty) in enumerate(f.scenario.targets[:3]):
        rows = np.flatnonzero(f.target == k)
        d = np.hypot(f.x[rows] - tx, f.y[rows] - ty)
        assert np.all(d > r)  # steered to k until ...
        after = rows[-1] + 1  # ... the row where the bird is within the radius
        assert math.hypot(f.x[after] - tx, f.y[after] - ty) <= r
        assert f.target[after] == (k + 1 if k + 1 < len(f.scenario.targets) else -1)


def _polyline_closest(x: np.ndarray, y: np.ndarray, t: np.ndarray, target) -> tuple[float, float]:
    """Closest approach of the straight segments between successive records to ``target``,
    and its (interpolated) time: geometry of the path, independent of how the flight code
    picks its reported row."""
    px, py = target
    ax, ay, bx, by = x[:-1], y[:-1], x[1:], y[1:]
    dx, dy = bx - ax, by - ay
    seg2 = dx * dx + dy * dy
    u = np.clip(((px - ax) * dx + (py - ay) * dy) / np.where(seg2 > 0, seg2, 1.0), 0.0, 1.0)
    d = np.hypot(ax + u * dx - px, ay + u * dy - py)
    i = int(np.argmin(d))
    return float(d[i]), float(t[i] + u[i] * (t[i + 1] - t[i]))


@pytest.mark.parametrize("fixture", ["moment_flight", "sweep_flight"])
def test_reported_closest_approach_is_that_of_the_whole_flight(
    fixture: str, request: pytest.FixtureRequest
) -> None:
    """Each target's reported closest approach (a recorded row) against the closest point of
    the path drawn straight between rows: never below it, and above it by no more than
    half a step's chord allows (d_row^2 <= d_path^2 + (step / 2)^2); its time within one step.
    A report taken only from the rows steered to the target (the bird closes in further after
    the switch) or from the wrong row fails this.  A reached target lies inside the radius."""
    f = request.getfixturevalue(fixture)
    step = float(np.max(np.hypot(np.diff(f.x), np.diff(f.y))))
    dt = f.scenario.simulation.dt
    for r in f.targets:
        d_path, t_path = _polyline_closest(f.x, f.y, f.t, r.position)
        assert d_path <= r.closest_distance + 1e-12
        assert r.closest_distance**2 <= d_path**2 + (step / 2) ** 2 + 1e-12, (r, d_path)
        assert abs(r.closest_time - t_path) <= dt + 1e-12
        if r.reached:
            assert r.closest_distance <= f.scenario.control.target_radius


@pytest.mark.parametrize("model", ["handcrafted", "moment"])
def test_closest_approach_matches_a_flight_in_vacuum_in_closed_form(model: str) -> None:
    """Without aerodynamic forces the steering moves only the body angle, and the cg follows the parabola
    x = x0 + u t, y = y0 + v t - g t^2 / 2 (Heun integrates it exactly).  Targets are placed
    beside it at chosen distances; each reported closest approach and its time are those of
    the closed form sampled at the steps t_k = k dt, reached exactly when that is within the
    radius, and no closer than the continuous parabola comes."""
    g, speed, climb, dt = 9.81, 20.0, math.radians(10.0), 0.02
    u, v = speed * math.cos(climb), speed * math.sin(climb)
    x0, y0 = 5.0, 100.0

    def path(t):
        return x0 + u * t, y0 + v * t - 0.5 * g * t * t

    def beside(t: float, off: float) -> tuple[float, float]:  # ``off`` metres left of the path
        px, py = path(t)
        vy = v - g * t
        n = math.hypot(u, vy)
        return (px - off * vy / n, py + off * u / n)

    targets = [beside(0.5, 1.2), beside(1.2, 3.5), beside(1.7, -0.6)]
    control = {"model": model, "target_radius": 1.5, "search": "line"}  # no air: no trim
    scn = Scenario(
        aero=NO_AIR,
        simulation={"duration": 2.0, "dt": dt},
        initial={"position": (x0, y0), "speed": speed, "climb_angle": climb},
        control=control,
        targets=targets,
    )
    f = fly(scn)
    assert f.duration == pytest.approx(2.0)
    tk = np.arange(101) * dt
    xk, yk = path(tk)
    np.testing.assert_allclose(f.t, tk, atol=1e-12)
    dense = np.linspace(0.0, 2.0, 200_001)
    xd, yd = path(dense)
    expect_reached = [True, False, True]
    for r, (tx, ty), reached in zip(f.targets, targets, expect_reached, strict=True):
        d = np.hypot(xk - tx, yk - ty)
        i = int(np.argmin(d))
        assert r.closest_distance == pytest.approx(d[i], abs=1e-6)
        assert r.closest_time == pytest.approx(tk[i], abs=1e-9)
        assert r.closest_distance >= np.hypot(xd - tx, yd - ty).min() - 1e-6
        assert r.reached == (d[i] <= 1.5) == reached
    assert 3.3 < f.targets[1].closest_distance < 3.6  # placed 3.5 m off the path


def closest_search(name: str, trials: int = 7) -> Scenario:
    """A shipped scenario with the closest search over its whole bracket."""
    control = {"search": "closest", "search_trials": trials, "path_limit": None}
    return with_(load(SCENARIOS / name), control=control)


@pytest.mark.parametrize("name", ["eagle_moment.toml", "eagle_sweep.toml"])
def test_closest_search_takes_the_trial_that_passes_closest(name: str) -> None:
    """Cross-check of the batch search: every trial value flown on its own over the horizon;
    the search's choice is the one whose path came closest to the target."""
    from birdflight.core.targeting import HORIZON_MARGIN

    scn = closest_search(name)
    km = packing.pack(scn)
    steer = Steering(scn, km)
    start = K.initial_state(scn)[0]
    target = (start[0] - 30.0, start[1] + 6.0)
    n = round(scn.control.cycle_time / scn.simulation.dt)
    u = steer.choose(start.copy(), 0.0, n, target, stats := SearchStats(method="closest"))
    assert stats.trial_runs == 7 and stats.fallbacks == 0
    seconds = HORIZON_MARGIN * math.hypot(30.0, 6.0) / math.hypot(start[2], start[3])
    m = round(min(max(seconds, scn.control.cycle_time), scn.control.horizon) / scn.simulation.dt)
    dist = []
    for v in np.linspace(*scn.control.bracket, 7):
        rec, status, _ = run_segment(km, start[None, :].copy(), np.array([v]), 0, 0.02, m)
        assert status[0] == K.STATUS_OK
        dist.append(np.hypot(rec[0, 1:, 1] - target[0], rec[0, 1:, 2] - target[1]).min())
    best = int(np.argmin(dist))
    assert u == pytest.approx(np.linspace(*scn.control.bracket, 7)[best], abs=1e-12)
    assert max(dist) - min(dist) > 0.5  # the trial values do differ: a real choice was made


def test_closest_search_recovers_a_value_whose_path_hits_the_target() -> None:
    """A target placed on the path of one trial value, within the horizon: that value is
    chosen, and no other."""
    scn = closest_search("eagle_moment.toml")
    km = packing.pack(scn)
    start = K.initial_state(scn)[0]
    values = np.linspace(*scn.control.bracket, 7)
    rec, _, _ = run_segment(km, start[None, :].copy(), values[5:6], 0, 0.02, 40)
    target = (float(rec[0, 40, 1]), float(rec[0, 40, 2]))  # where value 5 is after 0.8 s
    u = Steering(scn, km).choose(start.copy(), 0.0, 50, target, SearchStats(method="closest"))
    assert u == pytest.approx(values[5], abs=1e-12)


@pytest.fixture(scope="module")
def sweep_flight():
    return fly(load(SCENARIOS / "eagle_sweep.toml"))


def test_sweep_scenario_passes_p1_to_p3_within_2_m(sweep_flight) -> None:
    f = sweep_flight
    # the whole course, then its landing phase to the ground (core.landing)
    assert f.end in ("landed", "ground") and f.t[-1] > f.scenario.phases[-1].start
    assert [r.reached for r in f.targets[:3]] == [True, True, True]
    assert max(r.closest_distance for r in f.targets[:3]) <= 2.0
    assert 5.0 <= f.speed.min() and f.speed.max() <= 25.0
    assert f.search["method"] == "closest"


def test_the_chosen_trial_is_the_cycle_flown(sweep_flight, monkeypatch) -> None:
    """The closest search hands the flight its chosen trial's rows instead of the flight
    running the cycle again: the flight is the one that runs every cycle, bit for bit, and
    every cycle of the course is taken from its trial."""
    taken = []
    chosen_rows = Steering.chosen_rows

    def counting(self, *args):
        rows = chosen_rows(self, *args)
        taken.append(rows is not None)
        return rows

    monkeypatch.setattr(Steering, "chosen_rows", counting)
    reused = fly(sweep_flight.scenario)
    assert np.array_equal(reused.rec, sweep_flight.rec)
    assert taken and all(taken)
    monkeypatch.setattr(Steering, "chosen_rows", lambda self, *args: None)
    rerun = fly(sweep_flight.scenario)
    assert np.array_equal(rerun.rec, sweep_flight.rec)


def test_sweep_steering_is_visible_in_the_wing(sweep_flight) -> None:
    """The controlled sweep of the secondaries swings through tens of degrees while the bird
    steers through P1-P3, forward for the climb and back again, as the search picks at least
    three different set-points; it stays within its joint stops."""
    f = sweep_flight
    steering = f.target >= 0
    zc = f.rec[steering, 1 + K.S_ZC]
    assert np.degrees(np.ptp(zc)) > 20.0
    low = int(np.argmin(zc))
    assert np.degrees(zc[low:].max() - zc[low]) > 10.0  # forward for the climb, then back
    assert len(np.unique(f.setpoint[steering])) >= 3
    lo, hi = f.scenario.control.sweep_limits or (-np.inf, np.inf)
    assert np.all((zc >= lo - 1e-12) & (zc <= hi + 1e-12))


def test_the_paper_line_search_does_not_steer_the_sweep_eagle() -> None:
    """Why the sweep scenario uses the closest search: with the paper's one-cycle line search,
    from the same start, the bird misses P2 and P3 by metres (docs/model.md, "Targeting").  The
    flight is cut to 8 s, before that bird tumbles in its glide."""
    f = fly(with_(line_search("eagle_sweep.toml"), simulation={"duration": 8.0}))
    assert f.duration == pytest.approx(8.0)
    assert not f.targets[1].reached and not f.targets[2].reached
    assert min(f.targets[1].closest_distance, f.targets[2].closest_distance) > 4.0


def test_the_floor_ends_a_targeted_flight_before_a_target_below_it() -> None:
    """A target beneath simulation.min_altitude: the flight ends at the first step below the
    floor, the target is not reached, and nothing after the floor is kept or counted."""
    scn = load(SCENARIOS / "eagle_moment.toml")
    x0, y0 = scn.initial.position
    scn = with_(scn, simulation={"min_altitude": y0 - 8.0})
    scn = scn.model_copy(update={"targets": [(x0 - 40.0, y0 - 20.0)]})
    f = fly(scn)
    assert f.y[-1] < y0 - 8.0 and np.all(f.y[:-1] >= y0 - 8.0)
    assert f.duration < scn.simulation.duration
    rep = f.targets[0]
    assert not rep.reached
    # nothing after the floor counts: the closest approach is that of the path kept
    d_path, _ = _polyline_closest(f.x, f.y, f.t, rep.position)
    assert (
        d_path
        <= rep.closest_distance
        <= d_path + 0.5 * float(np.max(np.hypot(np.diff(f.x), np.diff(f.y))))
    )
    assert d_path > scn.control.target_radius


_NUM = r"(-?[\d.]+)"


def _check_cause(f, report) -> None:
    """Each number a miss cause quotes is the flight record's own (issue 9: no cause may
    contradict the flight)."""
    import re

    cause = report.cause
    h = f.scenario.initial.heading
    tx, ty = report.position
    path = np.degrees(f.climb_angle)
    if m := re.match(
        rf"passed {_NUM} m (above|below) it at {_NUM} m/s, its path angle there {_NUM} deg", cause
    ):
        d, side, v, g = float(m[1]), m[2], float(m[3]), float(m[4])
        gap = np.hypot(f.x - tx, f.y - ty)
        match = (
            (np.abs(gap - d) <= 0.051)
            & ((f.y > ty) == (side == "above"))
            & (np.abs(f.speed - v) <= 0.051)
            & (np.abs(path - g) <= 0.51)
        )
        assert match.any(), cause
    elif m := re.match(
        rf"too steep: .* it lay {_NUM} deg .* ranged only from {_NUM} to {_NUM} deg", cause
    ):
        e, lo, hi = (float(x) for x in m.groups())
        assert e > hi + 14.5 or e < lo - 14.5, cause
        assert path.min() <= lo + 0.5 and hi - 0.5 <= path.max(), cause
    elif m := re.match(
        rf"too close for the turn: {_NUM} m from it the target lay {_NUM} deg .* = {_NUM} deg",
        cause,
    ):
        d, seen, limit = (float(x) for x in m.groups())
        assert abs(seen) > limit - 0.5, cause
        gap = np.hypot(f.x - tx, f.y - ty)
        elevation = np.degrees(np.arctan2(ty - f.y, np.abs(h * (tx - f.x))))
        assert np.any((np.abs(gap - d) <= 0.051) & (np.abs(elevation - seen) <= 0.51)), cause
    elif m := re.match(
        rf"too steep: .* it lay {_NUM} deg .* beyond control.give_up_elevation = {_NUM} deg", cause
    ):
        assert abs(float(m[1])) > float(m[2]) - 0.5, cause
    else:
        assert cause.startswith("the flight ended before") or cause.startswith("passed:"), cause


@pytest.mark.parametrize("model", ["moment", "sweep"])
def test_miss_causes_agree_with_the_record(model: str) -> None:
    """Random +-25 deg courses (the benchmark's draw): every miss cause's numbers are found in
    the flight's own record.  Before, 157 of the sweep model's 286 "too steep" causes quoted an
    angle inside the flight's own range.  24 courses, not 12: with the course plan the moment
    model misses on only 2 of the first 12, too few to check; a "too close for the turn" cause
    of course 2028 quoted the row before the one it was decided in (59 deg for a 60 deg limit)."""
    from .conftest import random_course

    base = load(SCENARIOS / f"eagle_{model}.toml")
    if model == "moment":
        base = with_(base, control={"search": "energy"})
    checked = 0
    for seed in range(24):
        targets = random_course(base, 2000 + seed, 25.0)
        if min(y for _, y in targets) < base.simulation.ground:
            continue
        f = fly(with_(base, targets=targets))
        for t in f.targets:
            if t.cause:
                _check_cause(f, t)
                checked += 1
    assert checked >= 4


def _turns_planar(targets: list, **sim: object) -> Scenario:
    """``eagle_turns`` (the moment eagle under energy control, flying toward -X) in the
    vertical plane, with ``targets`` and the given ``[simulation]`` keys."""
    import tomllib

    from birdflight.scenario import from_dict

    data = tomllib.loads((SCENARIOS / "eagle_turns.toml").read_text())
    data["simulation"].update(dynamics="planar", **sim)
    data["control"]["lateral"] = "off"
    data["targets"] = targets
    return from_dict(data)


def test_a_target_given_twice_is_passed_once_whichever_way_the_bird_flies() -> None:
    """Two targets at the same point: the leg between them has no direction.  Flying toward
    -X its run came out -0.0 and its direction 180 deg, so the plan arrived at the first one
    diving at 90 deg and the eagle flew into the ground from 23 m in 4 s; now it passes both
    at once, as it always did flying toward +X."""
    scn = _turns_planar([[-30.0, 23.0], [-30.0, 23.0], [-100.0, 23.0]], duration=12.0)
    f = fly(scn)
    assert f.end == "duration"
    assert [t.reached for t in f.targets] == [True, True, True], f.targets
    assert f.y.min() > 20.0
    from birdflight.core.energy import LegPlan

    for h in (1, -1):  # the plan arrives along the chord, the same flown either way
        leg = LegPlan.toward(
            50.0, 23.0, h, 0.0, (50.0 - h * 80.0, 23.0), (50.0 - h * 80.0, 23.0), 30.0
        )
        assert leg.end_slope == 0.0
        up = LegPlan.toward(
            50.0, 23.0, h, 0.0, (50.0 - h * 80.0, 23.0), (50.0 - h * 80.0, 40.0), 30.0
        )
        assert math.degrees(math.atan(up.end_slope)) == pytest.approx(45.0)


def test_a_miss_at_the_end_of_the_flight_says_how_it_ended_and_how_far_off() -> None:
    """A flight too short for its course: the current target's cause and the next one's say
    that the duration ran out and how far from each the bird was then (its last record row)."""
    scn = _turns_planar([[-30.0, 23.0], [-100.0, 23.0]], duration=2.0)
    f = fly(scn)
    p1, p2 = f.targets
    assert not p1.reached and not p2.reached
    last = (f.x[-1], f.y[-1])
    for t, verb in ((p1, "got there"), (p2, "steered to it")):
        far = math.hypot(last[0] - t.position[0], last[1] - t.position[1])
        assert t.cause == (
            f"the flight ended before the bird {verb}: its 2 s (simulation.duration) ran out, "
            f"{far:.0f} m from it"
        )
    # A floor the course dives through ends the flight with P1 current, not yet judged.
    low = _turns_planar([[-30.0, 10.0], [-100.0, 10.0]], duration=12.0, min_altitude=15.0)
    f = fly(low)
    assert f.end == "floor"
    p1, p2 = f.targets
    assert p1.cause is not None and p1.cause.startswith(
        "the flight ended before the bird got there: the bird sank below "
        f"simulation.min_altitude at {f.t[-1]:.2f} s, "
    )
    assert p2.cause is not None and p2.cause.startswith(
        "the flight ended before the bird steered to it: the bird sank below"
    )
