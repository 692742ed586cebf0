"""Targets in three dimensions (X ahead, Y up, Z to the right; issue 11): the file format, the
refusal of a target off the plane in a planar flight, and the 3-D distances, "passed" test and
reports of a 3-D flight."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from birdflight.core import targeting
from birdflight.core.flight import fly
from birdflight.core.params import Scenario
from birdflight.export import flightdir
from birdflight.scenario import ScenarioError, load, loads

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def eagle3d(targets: list, duration: float = 4.0, **control: object) -> Scenario:
    """The moment eagle in 3-D under energy control, flapping, with the bank servo on."""
    d = load(SCENARIOS / "eagle_moment.toml").model_dump()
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
