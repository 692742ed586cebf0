"""Targets in three dimensions (X ahead, Y up, Z to the right; issue 11): the file format, the
refusal of a target off the plane in a planar flight, and the 3-D distances, "passed" test and
reports of a 3-D flight."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core import targeting, turning
from birdflight.core.energy import EnergyControl
from birdflight.core.flight import fly
from birdflight.core.params import Scenario
from birdflight.core.roll_control import design
from birdflight.export import flightdir
from birdflight.scenario import ScenarioError, load, loads

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def eagle3d(
    targets: list, duration: float = 4.0, speed: float | None = None, **control: object
) -> Scenario:
    """The moment eagle in 3-D under energy control, flapping, with the bank servo on (from
    ``speed`` m/s when given)."""
    d = load(SCENARIOS / "eagle_moment.toml").model_dump()
    if speed is not None:
        d["initial"] = {**d["initial"], "speed": speed}
    d["simulation"] = {**d["simulation"], "dynamics": "6dof", "duration": duration}
    d["control"] = {**d["control"], "search": "energy", "lateral": "bank", **control}
    d["phases"] = [{"start": 0.0, "mode": "flap"}]
    d["landing"] = None
    d["targets"] = targets
    return Scenario.model_validate(d)


def test_a_target_may_have_three_coordinates() -> None:
    text = 'targets = [[10.0, 20.0], [30.0, 25.0, 0.0]]\n[simulation]\ndynamics = "6dof"\n'
    scn = loads(text)
    assert scn.targets == [(10.0, 20.0), (30.0, 25.0, 0.0)]
    assert scn.target_points == [(10.0, 20.0, 0.0), (30.0, 25.0, 0.0)]
    scn = loads('targets = [[10.0, 20.0, -7.5]]\n[simulation]\ndynamics = "6dof"\n')
    assert scn.target_points == [(10.0, 20.0, -7.5)]


def test_a_planar_flight_refuses_a_target_off_its_plane(tmp_path: Path) -> None:
    path = tmp_path / "side.toml"
    path.write_text("targets = [[10.0, 20.0], [40.0, 22.0, 12.5]]\n")
    with pytest.raises(ScenarioError) as err:
        load(path)
    text = str(err.value)
    assert str(path) in text and "targets[1]" in text and "12.5" in text
    assert "planar" in text and '"6dof"' in text
    # On the plane (Z = 0) it is allowed, and flies as the two-element target.
    path.write_text("targets = [[10.0, 20.0], [40.0, 22.0, 0.0]]\n")
    assert load(path).target_points[1] == (40.0, 22.0, 0.0)


@pytest.mark.parametrize("bad", ["[[1.0]]", "[[1.0, 2.0, 3.0, 4.0]]"])
def test_a_target_has_two_or_three_coordinates(bad: str) -> None:
    with pytest.raises(ScenarioError, match=r"targets\[0\]"):
        loads(f'targets = {bad}\n[simulation]\ndynamics = "6dof"\n')


def test_leg_directions_run_from_target_to_target() -> None:
    scn = eagle3d([(-60.0, 23.0, 0.0), (-60.0, 23.0, 40.0), (-60.0, 60.0, 40.0)])
    dirs = targeting.leg_directions(scn)
    x0 = scn.initial.position[0]
    assert dirs[0] == pytest.approx((-1.0, 0.0)) and -60.0 < x0
    assert dirs[1] == pytest.approx((0.0, 1.0))
    assert dirs[2] == pytest.approx((-1.0, 0.0))  # straight above: the initial heading


@pytest.fixture(scope="module")
def offset_flight():
    """The eagle flying straight (bank 0) past a target 8 m to the side of its path (Z = +8
    m, flying toward -X: on its left), then toward one in its plane."""
    return fly(eagle3d([(-60.0, 23.0, 8.0), (-100.0, 23.0)], duration=6.0))


def test_a_3d_flight_measures_its_targets_in_3d(offset_flight) -> None:
    f = offset_flight
    assert np.abs(f.z).max() < 0.5  # the bird kept to its plane: the target is 8 m aside
    first = f.targets[0]
    d = np.sqrt((f.x + 60.0) ** 2 + (f.y - 23.0) ** 2 + (f.z - 8.0) ** 2)
    assert first.closest_distance == pytest.approx(float(d.min()), abs=1e-3)
    assert first.closest_distance > 7.0  # the planar distance would be under 1 m
    planar = np.hypot(f.x + 60.0, f.y - 23.0)
    assert planar.min() < 1.0
    assert not first.reached and first.cause is not None and first.cause.startswith("passed")
    assert "right of it" in first.cause  # flying toward -X, +Z lies on the bird's left
    assert first.position == (-60.0, 23.0, 8.0)
    # The target was given up where the bird passed it along its leg, not at the closest
    # point only: the next target was taken there.
    k = int(np.flatnonzero(f.target == 1)[0])
    assert f.x[k] < -60.0 - f.scenario.control.target_radius + 0.5


def test_a_hand_crafted_3d_flight_reports_its_targets_in_3d() -> None:
    """The hand-crafted model does not steer, but its closest approaches are measured in space
    as well: eagle_turns with its [control] left out (a case the fuzz test found, where the
    report took each target as (X, Y) and a three-element target stopped the flight)."""
    d = load(SCENARIOS / "eagle_turns.toml").model_dump()
    d["control"] = {}
    d["simulation"] = {**d["simulation"], "duration": 6.0}
    f = fly(Scenario.model_validate(d))
    assert f.scenario.control.model == "handcrafted"
    for rep, point in zip(f.targets, f.scenario.target_points, strict=True):
        gap = np.sqrt((f.x - point[0]) ** 2 + (f.y - point[1]) ** 2 + (f.z - point[2]) ** 2)
        assert rep.closest_distance == pytest.approx(float(gap.min()), abs=1e-9)
        assert rep.position == point
    assert f.targets[1].closest_distance > 100.0  # 140 m to the side: not the planar 10 m


def test_the_3d_reports_round_trip_through_the_summary(offset_flight, tmp_path: Path) -> None:
    flightdir.write(offset_flight, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["targets"][0]["position_m"] == [-60.0, 23.0, 8.0]
    assert summary["targets"][1]["position_m"] == [-100.0, 23.0]
    back = flightdir.read(tmp_path)
    assert back.targets[0].position == (-60.0, 23.0, 8.0)
    assert back.scenario.targets == offset_flight.scenario.targets


def test_two_and_three_element_targets_on_the_plane_fly_the_same() -> None:
    a = fly(eagle3d([(-60.0, 25.0)], duration=1.5))
    b = fly(eagle3d([(-60.0, 25.0, 0.0)], duration=1.5))
    assert np.array_equal(a.rec, b.rec)
    assert math.isclose(a.targets[0].closest_distance, b.targets[0].closest_distance)


# --- Course control by bank-to-turn (control.lateral = "course") ---------------------------

#: Largest sideslip (rad) in the turn toward a target 60 m ahead and 40 m aside: measured
#: 6.87 deg (in the roll-in; 4.83 deg on the course with a 90 deg turn; 7.06 and 4.89 deg
#: without the twist's gain schedule and the effort's floor).
SIDESLIP = math.radians(8.0)


def sideslip(f) -> np.ndarray:
    """The sideslip (rad, air from the right positive) of each record row of a 3-D flight."""
    q = [f.sixdof_slot(s) for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    out = np.empty(len(f.t))
    for i, row in enumerate(zip(*q, strict=True)):
        r = np.array(K.rotation(*row)).reshape(3, 3)
        u = r.T @ -np.array([f.vx[i], f.vy[i], f.vz[i]])  # the air in the body frame (calm)
        out[i] = math.atan2(-u[2], math.hypot(u[0], u[1]))
    return out


def rolls(f) -> np.ndarray:
    q = [f.sixdof_slot(s) for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    return np.array([K.euler_angles(*row)[2] for row in zip(*q, strict=True)])


def turner(targets: list, duration: float) -> Scenario:
    """The eagle under course control, started at its cruise speed (energy control's own)."""
    scn = eagle3d(targets, duration=duration, lateral="course")
    cruise = EnergyControl(scn).cruise
    return eagle3d(targets, duration=duration, speed=cruise, lateral="course")


@pytest.fixture(scope="module")
def side_flights():
    """A target 60 m ahead (toward -X) and 40 m to the right (-Z), and its mirror image."""
    return {side: fly(turner([(-40.0, 23.0, -40.0 * side)], duration=6.5)) for side in (1, -1)}


@pytest.mark.parametrize("side", [1, -1])
def test_a_target_to_the_side_is_passed_within_2_m(side_flights, side: int) -> None:
    f = side_flights[side]
    t = f.targets[0]
    assert t.reached and t.closest_distance <= 2.0, t
    phi = side * rolls(f)
    # It banked into the turn (right wing down, positive, for a target on the right) up to
    # about the limit: measured 30.4 deg, the servo's overshoot within 5 deg of it.
    assert phi.max() > math.radians(20.0)
    assert phi.max() <= turning.BANK_CAP + math.radians(5.0)
    # ... and went where it was told: to the side of the target, not straight on.
    assert (-side * f.z).max() > 38.0


def test_the_left_turn_is_the_right_turn_mirrored(side_flights) -> None:
    a, b = side_flights[1], side_flights[-1]
    n = min(len(a.t), len(b.t))
    assert np.abs(a.z[:n] + b.z[:n]).max() < 0.05
    assert np.abs(a.x[:n] - b.x[:n]).max() < 0.05 and np.abs(a.y[:n] - b.y[:n]).max() < 0.05


def test_the_turn_is_coordinated(side_flights) -> None:
    """The yaw damper follows the turn's own yaw rate: the sideslip stays within SIDESLIP."""
    beta = sideslip(side_flights[1])
    assert np.abs(beta).max() < SIDESLIP


def test_a_course_with_a_90_deg_turn_passes_both_targets() -> None:
    """100 m straight on, then 100 m to the right: the track turns 45 deg before the corner
    and 45 deg after it.  Measured: 0.81 and 0.63 m (0.80 and 0.65 m without the twist's gain
    schedule and the effort's floor)."""
    f = fly(turner([(-80.0, 23.0, 0.0), (-80.0, 23.0, -100.0)], duration=15.0))
    assert [t.reached for t in f.targets] == [True, True], f.targets
    assert max(t.closest_distance for t in f.targets) <= 2.0
    assert np.abs(sideslip(f)).max() < SIDESLIP
    # Halfway along the second leg it flew along -Z: its ground track had turned 90 deg.
    track = f.ground_track
    k = int(np.flatnonzero(f.z < -50.0)[0])
    turned = math.degrees(abs(track[k] - track[0]))
    assert 70.0 < turned < 110.0, turned


def test_a_planar_course_flown_in_3d_under_course_control_is_the_planar_flight() -> None:
    """The hawk's shipped course (all in its plane) in 6dof with course control: the ground
    track is the line of the plane, no bank is ever asked, and the flight is the planar one
    (measured to 4e-14 m); every target passed within 2 m."""
    base = load(SCENARIOS / "harris_hawk.toml")
    d = base.model_dump()
    d["simulation"] = {**d["simulation"], "dynamics": "6dof"}
    d["control"] = {**d["control"], "lateral": "course"}
    a, b = fly(base), fly(Scenario.model_validate(d))
    assert all(t.reached and t.closest_distance <= 2.0 for t in b.targets), b.targets
    assert np.abs(b.z).max() == 0.0
    assert len(a.t) == len(b.t)
    assert np.abs(a.x - b.x).max() < 1e-9 and np.abs(a.y - b.y).max() < 1e-9


def test_course_control_needs_energy_control_and_3d() -> None:
    with pytest.raises(ScenarioError, match="control.lateral"):
        loads('[simulation]\ndynamics = "6dof"\n[control]\nlateral = "course"\nsearch = "line"\n')
    with pytest.raises(ScenarioError, match="control.lateral"):
        loads('[control]\nlateral = "course"\nsearch = "energy"\n')


def test_the_ground_track_passes_every_target_along_the_bisector() -> None:
    g = turning.GroundTrack.through(0.0, 0.0, (1.0, 0.0), [(100.0, 0.0), (100.0, 100.0)])
    for (px, pz), s in zip([(100.0, 0.0), (100.0, 100.0)], g.marks, strict=True):
        assert g.at(s) == pytest.approx((px, pz), abs=1e-9)
    # At the corner the track heads 45 deg between the legs.
    a, b = g.at(g.marks[0] - 0.5), g.at(g.marks[0] + 0.5)
    assert math.degrees(math.atan2(b[1] - a[1], b[0] - a[0])) == pytest.approx(45.0, abs=1.0)


def test_a_target_straight_above_the_last_leaves_the_track_a_point_it_can_be_near() -> None:
    """Two targets one above the other are the same point of the ground track: the leg
    between them has no length, and the bird's nearest track point is found about it without
    a division by that zero length (which gave NaN and a warning)."""
    g = turning.GroundTrack.through(0.0, 0.0, (1.0, 0.0), [(50.0, 0.0), (50.0, 0.0), (90.0, 0.0)])
    assert g.marks[0] == g.marks[1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for x in (10.0, 49.0, 50.0, 51.0, 80.0):
            s = g.nearest(x, 0.3, 0.0, 200.0)
            assert s == pytest.approx(x, abs=1e-9)


def test_the_bank_limit_comes_from_the_wing() -> None:
    """Wings level at energy control's floor speed (its angle-of-attack limit carries only the
    weight there); the load factor (V / v_protect)^2 above it, up to the cap."""
    e = EnergyControl(eagle3d([(-60.0, 23.0, 0.0)], lateral="course"))
    assert turning.bank_limit(e, e.v_protect) == 0.0
    v = 1.05 * e.v_protect
    assert turning.bank_limit(e, v) == pytest.approx(math.acos(1 / 1.05**2))
    assert turning.bank_limit(e, 2.0 * e.v_protect) == turning.BANK_CAP


def test_eagle_turns_flies_its_square() -> None:
    """scenarios/eagle_turns.toml: four right turns of 90 deg on a 140 m square, every corner
    passed within 2 m (measured 0.88, 0.52, 0.54 and 0.18 m with the command's lead; 1.94,
    0.39, 0.50 and 0.16 m before it; 1.09, 0.57, 0.79 and 0.11 m with L1 = 3 V tau_path),
    banked right into each turn,
    at its height and speed."""
    f = fly(load(SCENARIOS / "eagle_turns.toml"))
    assert [t.reached for t in f.targets] == [True] * 4, f.targets
    phi = rolls(f)
    assert phi.max() > math.radians(20.0) and phi.min() > -math.radians(20.0)
    # Around the square: from Z = 0 out to the far side and back.
    assert f.z.min() < -140.0 and f.x.min() < -30.0 and f.x.max() > 110.0
    assert np.ptp(f.y) < 3.0 and 14.0 < f.speed.min() and f.speed.max() < 16.0
    assert np.abs(sideslip(f)).max() < SIDESLIP


def user_courses() -> Any:
    """``benchmarks/user_courses.py`` as a module: its ``fly_course`` flies one course."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "user_courses.py"
    spec = importlib.util.spec_from_file_location("user_courses", path)
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    return bench


def test_level_3d_courses_with_45_deg_turns_work() -> None:
    """A small version of ``benchmarks/user_courses.py --dims 3 --angles 0 --turn 45`` (100
    courses measured 96 % working): its first 12 courses, measured 11 of 12 (12 of 12 before the
    yaw-authority limits of TurnControl; course 2 now passes its first target 2.2 m off), at least
    11."""
    bench = user_courses()
    rows = [bench.fly_course(("moment", 0.0, s, "energy", [], [], 3, 45.0)) for s in range(12)]
    assert all(len(r["targets"][0]) == 3 for r in rows)
    assert sum(r["works"] for r in rows) >= 11, [r["misses_m"] for r in rows]


def test_climbing_3d_courses_with_45_deg_turns_work() -> None:
    """A small version of ``benchmarks/user_courses.py --dims 3 --angles 10 --turn 45`` (100
    courses measured 93.4 % working): its first 16 courses, one of them with a target below
    the ground (not flown), measured 15 of 15 working.  Before energy control planned within
    the effort's cap and below the turn's top speed 14 of 15 did: course 10 dived to 20.7 m/s
    for the climbs ahead and passed P1 6.5 m inside (docs/model.md, "The turn's top speed")."""
    bench = user_courses()
    rows = [bench.fly_course(("moment", 10.0, s, "energy", [], [], 3, 45.0)) for s in range(16)]
    flown = [r for r in rows if "works" in r]
    assert len(flown) == 15
    assert sum(r["works"] for r in flown) >= 15, [(r["seed"], r["misses_m"]) for r in flown]


def test_the_yaw_dampers_authority_grows_with_the_beat_and_the_dynamic_pressure() -> None:
    """``turning.yaw_authority``: the held wing's sweep yaw N_s s_max, times 1 + w (beat ratio)
    at beat weight w, times (V / V_design)^2; the sideslip it holds against N_beta does not
    depend on the speed; the bank rate is all of it over N_p + I_yy g / V, less the share that
    holding the sideslip flown takes."""
    scn = turner([(-40.0, 23.0, -40.0)], duration=1.0)
    from birdflight.core.roll_control import design

    d = design(scn)
    v0 = d.speed
    held = turning.yaw_authority(scn, v0, -0.5)
    assert held == turning.yaw_authority(scn, v0, 0.0)  # braking: the wing is held
    assert held.moment == pytest.approx(d.n_sweep * d.sweep_max)
    assert held.hold == pytest.approx(d.n_sweep * d.sweep_max / d.n_beta)
    g = scn.atmosphere.gravity
    assert held.bank_rate == pytest.approx(held.moment / (d.n_p + d.i_yy * g / v0))
    assert held.roll_rate(0.0) == held.bank_rate
    assert held.roll_rate(-0.5 * held.hold) == pytest.approx(0.5 * held.bank_rate)
    assert held.roll_rate(0.25 * held.hold) == pytest.approx(0.75 * held.bank_rate)
    assert held.roll_rate(held.hold) == 0.0 == held.roll_rate(-2.0 * held.hold)
    full = turning.yaw_authority(scn, v0, 1.0)
    assert full.moment == pytest.approx(held.moment * (1.0 + d.beat_ratio))
    assert full.bank_rate > held.bank_rate
    fast = turning.yaw_authority(scn, 2.0 * v0, 0.0)
    assert fast.moment == pytest.approx(4.0 * held.moment)
    assert fast.hold == pytest.approx(held.hold)


def test_a_braked_descent_in_a_turn_keeps_its_sideslip_and_does_not_tumble() -> None:
    """``benchmarks/user_courses.py --dims 3 --angles 10 --turn 45``, course 4: descending
    into its first turn energy control brakes and the wing is held, where the sweep holds
    16 deg of sideslip.  Without the authority limits it built 40 deg of sideslip and tumbled
    at 12.4 s; with them the sideslip stayed within 11.8 deg (measured; 9.3 deg on
    2026-12-24, 8.9 deg with the effort's cap in a turn, 9.6 deg with the command's lead), no
    blow-up."""
    bench = user_courses()
    r = bench.fly_course(("moment", 10.0, 4, "energy", [], [], 3, 45.0))
    assert r["blew_up"] is None, r["blew_up"]
    hold = math.degrees(turning.yaw_authority(turner([(-40.0, 23.0, 0.0)], 1.0), 14.6, 0.0).hold)
    assert abs(r["lateral"]["sideslip_max_deg"]) < 0.8 * hold, r["lateral"]


def test_the_sideslip_sets_a_floor_under_the_effort(monkeypatch) -> None:
    """``benchmarks/user_courses.py --dims 3 --angles 10 --turn 45``, course 25: without the
    effort's floor (``TurnControl.yaw_floor``) the held wing's sweep lets the sideslip build
    on a braked leg until the bird rolls over (measured: 81 deg of sideslip, 161 deg of
    roll, a blow-up).  With it the beat's stronger sweep holds the sideslip within 9.4 deg and
    the roll within 34 deg (measured), and the last target is passed 0.16 m off.  (Course 17
    showed this until energy control planned within the effort's cap in a turn, course 18
    until the top speed of a steering bird (``turning.top_speed``), courses 84 and 17 before
    the effort's cap and the shorter L1; course 17 now holds 40 deg of roll without the
    floor, at 27 deg of sideslip.)"""
    bench = user_courses()
    job = ("moment", 10.0, 25, "energy", [], [], 3, 45.0)
    r = bench.fly_course(job)
    hold = math.degrees(turning.yaw_authority(turner([(-40.0, 23.0, 0.0)], 1.0), 14.6, 0.0).hold)
    assert r["blew_up"] is None, r["blew_up"]
    assert abs(r["lateral"]["sideslip_max_deg"]) < 0.8 * hold, r["lateral"]
    assert abs(r["lateral"]["roll_max_deg"]) < 60.0, r["lateral"]
    assert r["misses_m"][-1] < 2.0
    monkeypatch.setattr(turning.TurnControl, "yaw_floor", lambda self, beta: -1.0)
    off = bench.fly_course(job)
    assert abs(off["lateral"]["sideslip_max_deg"]) > hold
    assert abs(off["lateral"]["roll_max_deg"]) > 90.0, off["lateral"]


def test_the_effort_is_capped_where_the_beat_weakens_the_roll(monkeypatch) -> None:
    """Course 57 of the +-45 deg / +-10 deg row climbs at the full beat (6.8 deg over 98 m)
    through a turn.  Uncapped, the path does not follow the bank: the bird rolls to 44 deg
    at 27 deg of sideslip and passes P1 11.0 m aside (measured).  With the effort capped where
    the twist's roll authority falls to half the held wing's (``TurnControl.effort_cap``: 0.81
    for the eagle) all four targets are passed within 1.1 m (measured 0.88, 0.40, 0.10 and
    0.13 m; 1.10, 0.46, 0.04 and 0.05 m with the plan within the cap).  (Course 24 showed this
    until the top speed of a steering bird, ``turning.top_speed``: uncapped it passed P1 and P2
    11.8 and 28.8 m wide; it now flies within 0.5 m either way.)"""
    bench = user_courses()
    job = ("moment", 10.0, 57, "energy", [], [], 3, 45.0)
    scn = turner([(-40.0, 23.0, 0.0)], 1.0)
    cap = turning.TurnControl(scn, EnergyControl(scn)).effort_cap
    x = design(scn).twist_ratio
    assert 1.0 + x * cap == pytest.approx(turning.TWIST_SHARE)
    assert 0.5 < cap < 1.0
    r = bench.fly_course(job)
    assert r["works"], r["misses_m"]
    monkeypatch.setattr(turning, "TWIST_SHARE", 0.0)  # no cap: (0 - 1) / x > 1
    off = bench.fly_course(job)
    assert max(off["misses_m"]) > 5.0, off["misses_m"]


def test_a_climbing_course_at_the_full_beat_no_longer_runs_wide() -> None:
    """Course 1 of the benchmark's +-45 deg / +-10 deg row (seed 1): energy control beats
    fully for the climb ahead, the bird speeds up to 22 m/s and, with the yaw damper's
    roll-rate term reading the beat's rocking, the sideslip stood at 15 deg and the turns ran
    wide: 21.2, 74.6 and 168.7 m off (docs/model.md, "Why a climb makes the turns miss").
    With the share of the rocking that the damper does not read above the design speed
    ("The rocking taken out from the wing's own phase") it passes 7.8, 3.9 and 1.5 m off
    (7.45, 4.17 and 1.54 m with the twist's gain schedule and the effort's floor; 2.50, 1.07
    and 0.98 m with the effort's cap in a turn; 2.04, 0.16 and 0.52 m with L1 = 2.5 V
    tau_path; 1.01, 0.17 and 0.25 m with the command's lead)."""
    targets = [[-65.85, 24.81, 17.29], [-111.55, 25.47, 64.4], [-136.59, 38.74, 155.18]]
    f = fly(eagle3d(targets, duration=24.5, speed=14.586, lateral="course"))
    misses = [t.closest_distance for t in f.targets]
    assert max(misses) < 10.0, misses
    assert misses[-1] <= 2.0, misses


def test_the_lead_is_the_servos_ramp_lag_and_half_a_beat_on_the_asks_rate_over_a_beat() -> None:
    """``TurnControl.led``: tau_lead = 2 zeta / omega_n of the bank servo + 1 / (2 f), times
    the change of L1's ask over the last beat's cycles; the ask itself until a beat has
    passed, and a steady ask is not changed."""
    scn = turner([(-40.0, 23.0, -40.0)], duration=1.0)
    tc = turning.TurnControl(scn, EnergyControl(scn))
    d = tc.servo
    f = scn.beat.frequency
    assert tc.lead == pytest.approx(2.0 * d.damping / d.omega + 0.5 / f)
    assert 0.3 < tc.lead < 1.0  # s: 0.35 s of servo and 0.21 s of beat for the eagle
    dt = 0.25 / f  # energy control's cycle, a quarter beat
    asks = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    led = [tc.led(a, dt) for a in asks]
    assert led[:4] == asks[:4]  # less than a beat of asks
    rate = 4.0 / (4 * dt)  # 1 m/s^2 a cycle, over the beat's four cycles
    assert led[4] == pytest.approx(4.0 + tc.lead * rate)
    assert led[5] == pytest.approx(5.0 + tc.lead * rate)
    assert led[6] == pytest.approx(5.0 + tc.lead * 3.0 / (4 * dt))
    assert led[-1] == pytest.approx(5.0)  # a beat of the same ask: no lead


def test_the_lead_passes_the_s_bend_into_the_first_corner(monkeypatch) -> None:
    """Course 23 of the +-45 deg / +-10 deg row: the track bends right off the start and left
    into P1, which needs 28 deg of bank.  Without the lead the path's turn lagged the bank
    through the reversal and P1 was passed 2.2 m outside the turn (2.8 m with L1 = 2.5 V
    tau_path); with it every target within 1 m (measured 0.72, 0.88, 0.29, 0.16 m;
    docs/model.md, "Lateral guidance")."""
    bench = user_courses()
    job = ("moment", 10.0, 23, "energy", [], [], 3, 45.0)
    r = bench.fly_course(job)
    assert r["works"], r["misses_m"]
    assert max(r["misses_m"]) < 1.5, r["misses_m"]
    monkeypatch.setattr(turning.TurnControl, "led", lambda self, a, dt: a)
    off = bench.fly_course(job)
    assert off["misses_m"][0] > 2.0 * r["misses_m"][0], (off["misses_m"], r["misses_m"])


def test_a_circuit_that_closes_on_its_start_reaches_its_last_target_at_the_end() -> None:
    """``eagle_turns`` shrunk to a square of 60 m sides whose last corner is the start: a
    target counts from the moment it is current, so P4 is reached after P3 (measured 0.45 m at
    36.4 s), not at t = 0 where the bird stands on it; the sharp corners are Dubins legs."""
    d = load(SCENARIOS / "eagle_turns.toml").model_dump()
    d["targets"] = [
        [-10.0, 23.0, 0.0],
        [-10.0, 23.0, -60.0],
        [50.0, 23.0, -60.0],
        [50.0, 23.0, 0.0],
    ]
    d["simulation"] = {**d["simulation"], "duration": 40.0}
    f = fly(Scenario.model_validate(d))
    times = [t.closest_time for t in f.targets]
    assert all(t.reached for t in f.targets), f.targets
    assert times == sorted(times) and times[0] > 0.0, times
    assert max(t.closest_distance for t in f.targets) < 2.0


def test_a_target_straight_behind_is_flown_to() -> None:
    """``eagle_spiral``'s bird (the moment eagle under course control, flying toward +X) with
    its one target 60 m straight behind it: it loops round and passes it (it used to fly
    straight on for the whole flight, the track a cusp read as straight)."""
    import tomllib

    from birdflight.scenario import from_dict

    data = tomllib.loads((SCENARIOS / "eagle_spiral.toml").read_text())
    data["targets"] = [[-60.0, 23.0, 0.0]]
    data["simulation"]["duration"] = 30.0
    f = fly(from_dict(data))
    (p1,) = f.targets
    assert p1.reached and p1.closest_distance <= 2.0, p1
    assert f.x.max() < 60.0  # it turned round
