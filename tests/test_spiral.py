"""Spiral climbs and descents under course control (issue 11, item 4; core/spiral.py,
docs/model.md "Spirals"): a target steeper above or below the bird than it sustains is
reached by circling on the way, the circles inserted into the ground track before the
plan."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from birdflight.core import envelope as E
from birdflight.core import kernel as K
from birdflight.core import spiral, turning
from birdflight.core.flight import fly
from birdflight.core.params import Scenario
from birdflight.core.sweep_attitude import energy_control
from birdflight.scenario import load

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

#: A climb of 40 m over 30 m ahead (53 deg) from 23 m, and the same descent from 63 m (the
#: ground is at 0).
CLIMB = (30.0, 63.0, 0.0)
DESCENT = (30.0, 23.0, 0.0)
HIGH = (0.0, 63.0)


def spiralling(
    targets: list,
    duration: float | None = None,
    start: tuple[float, float] | None = None,
    **control: object,
) -> Scenario:
    """``eagle_spiral`` (the moment eagle from its cruise speed at 23 m, toward +X) with
    ``targets`` (from ``start``, X and Y, when given)."""
    d = load(SCENARIOS / "eagle_spiral.toml").model_dump()
    d["targets"] = targets
    if start is not None:
        d["initial"] = {**d["initial"], "position": start}
    if duration is not None:
        d["simulation"] = {**d["simulation"], "duration": duration}
    d["control"] = {**d["control"], **control}
    return Scenario.model_validate(d)


def planar(scn: Scenario) -> Scenario:
    """The same bird and targets in the vertical plane (no course control)."""
    d = scn.model_dump()
    d["simulation"] = {**d["simulation"], "dynamics": "planar"}
    d["control"] = {**d["control"], "lateral": "off"}
    d["targets"] = [list(t[:2]) for t in d["targets"]]
    return Scenario.model_validate(d)


# --- the plan --------------------------------------------------------------------------


def test_a_steep_climb_gets_the_least_number_of_circles() -> None:
    scn = spiralling([CLIMB])
    energy = energy_control(scn)
    course = spiral.plan(scn, energy, E.steady_angle)
    (sp,) = course.spirals
    assert sp is not None
    # The radius: the level turn at the cruise speed, BANK_ROOM below the bank limit there.
    v = energy.cruise
    phi = turning.bank_limit(energy, v) - spiral.BANK_ROOM
    assert sp.bank == pytest.approx(phi) and sp.speed == pytest.approx(v)
    g = scn.atmosphere.gravity
    assert sp.radius == pytest.approx(v * v / (g * math.tan(phi)))
    # The circles: tangent to the chord at its midpoint, every point on the circle.
    track = course.track
    assert sp.entry == pytest.approx((15.0, 0.0))
    assert sp.centre == pytest.approx((15.0, sp.radius))  # to the right (+Z): no next leg
    lap = np.hypot(track.x - sp.centre[0], track.z - sp.centre[1])
    on = np.abs(lap - sp.radius) < 1e-6
    assert on.sum() * turning.TRACK_STEP == pytest.approx(sp.turns * 2 * math.pi * sp.radius, 0.01)
    # The track is still one curve of TRACK_STEP chords, and the target is on it.
    chords = np.hypot(np.diff(track.x), np.diff(track.z))
    assert chords.max() <= turning.TRACK_STEP + 1e-9 and chords.min() > 0.4
    assert track.at(track.marks[0]) == pytest.approx((30.0, 0.0))
    # The slope along the track is within the allowed one, and one turn fewer is not.
    assert abs(sp.slope) <= abs(sp.allowed)
    one_fewer = math.atan2(40.0, track.marks[0] - 2 * math.pi * sp.radius)
    assert one_fewer > sp.allowed
    # The allowed climb: within SLOPE_MARGIN of the banked steady climb, and within energy
    # control's own grade (above which its plan would pay the climb from speed).
    banked = E.steady_angle(turning.banked(energy.table, phi), v, "max")
    assert sp.allowed <= spiral.SLOPE_MARGIN * banked + 1e-12
    assert sp.allowed <= energy.sustained_slow + 1e-12
    # Straight, the leg is steeper than the bird sustains at its plan's speed.
    assert sp.straight > sp.sustained
    assert sp.turns == 2


def test_a_steep_descent_gets_circles_too() -> None:
    scn = spiralling([DESCENT], start=HIGH)
    course = spiral.plan(scn, energy_control(scn), E.steady_angle)
    (sp,) = course.spirals
    assert sp is not None and sp.straight < sp.sustained < 0.0
    assert sp.allowed <= sp.slope < 0.0
    assert sp.turns >= 1


def test_the_circles_turn_toward_the_next_leg() -> None:
    """A next leg turning left (toward -Z when flying toward +X) puts the circles to the left;
    a course without a steep leg keeps GroundTrack.through's track, point for point."""
    scn = spiralling([CLIMB, (130.0, 63.0, -60.0)])
    course = spiral.plan(scn, energy_control(scn), E.steady_angle)
    first, second = course.spirals
    assert first is not None and first.side == -1 and second is None
    assert first.centre[1] == pytest.approx(-first.radius)
    level = load(SCENARIOS / "eagle_turns.toml")
    straight = spiral.plan(level, energy_control(level), E.steady_angle)
    pts = [(p[0], p[2]) for p in level.target_points]
    x0 = level.initial.position[0]
    base = turning.GroundTrack.through(x0, 0.0, (float(level.initial.heading), 0.0), pts)
    assert straight.spirals == (None,) * 4
    assert np.array_equal(straight.track.x, base.x) and np.array_equal(straight.track.z, base.z)
    assert straight.track.marks == base.marks


# --- the verdicts ----------------------------------------------------------------------


def test_the_envelope_calls_the_target_reachable_by_spiral_but_not_in_the_plane() -> None:
    scn = spiralling([CLIMB])
    (leg,) = E.course_3d(scn)
    assert leg.verdict == "reachable", leg.cause
    assert leg.cause is not None and "by spiral: 2 full turns to the right" in leg.cause
    assert "in planar flight out of reach" in leg.cause
    notes: list[str] = []
    assert E.check_course(scn, notes) == []
    assert len(notes) == 1 and "within reach by spiral" in notes[0]
    # The planar flight is refused as before: out of reach, and a warning before the flight.
    flat = planar(scn)
    (leg,) = E.course(flat)
    assert leg.verdict == "out of reach"
    (warning,) = E.check_course(flat)
    assert "P1 (30, 63) m" in warning and "spiral" not in warning


def test_the_reach_figure_unrolls_the_course_along_the_track_with_its_circles(tmp_path) -> None:
    """``birdflight reach`` under course control: the circles' stretch of the unrolled view
    lies on the circle, inside the leg, and is as long as the turns; the figure is written."""
    from typer.testing import CliRunner

    from birdflight.cli import app
    from birdflight.export.plots import _spiral_spans

    scn = spiralling([CLIMB])
    course = spiral.plan(scn, energy_control(scn), E.steady_angle)
    ((s0, s1),) = _spiral_spans(course)
    (sp,) = course.spirals
    assert sp is not None
    assert 0.0 < s0 < s1 < course.track.marks[0]
    assert s1 - s0 == pytest.approx(sp.turns * 2 * math.pi * sp.radius)
    t = course.track
    inside = (t.s > s0 + 1.0) & (t.s < s1 - 1.0)
    lap = np.hypot(t.x[inside] - sp.centre[0], t.z[inside] - sp.centre[1])
    assert np.allclose(lap, sp.radius, atol=1e-6)
    # Off that stretch (but for its ends) the track is not on the circle.
    before = t.s < s0 - 1.0
    assert np.all(
        np.abs(np.hypot(t.x[before] - sp.centre[0], t.z[before] - sp.centre[1]) - sp.radius) > 1e-3
    )
    res = CliRunner().invoke(
        app, ["reach", str(SCENARIOS / "eagle_spiral.toml"), "--out", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    assert "by spiral: 2 full turns to the right" in res.stdout
    assert (tmp_path / "reach.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- the flights -----------------------------------------------------------------------


def sideslip(f) -> np.ndarray:
    """The sideslip (rad, air from the right positive) of each record row (calm air)."""
    q = [f.sixdof_slot(s) for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    out = np.empty(len(f.t))
    for i, row in enumerate(zip(*q, strict=True)):
        r = np.array(K.rotation(*row)).reshape(3, 3)
        u = r.T @ -np.array([f.vx[i], f.vy[i], f.vz[i]])
        out[i] = math.atan2(-u[2], math.hypot(u[0], u[1]))
    return out


def rolls(f) -> np.ndarray:
    q = [f.sixdof_slot(s) for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    return np.array([K.euler_angles(*row)[2] for row in zip(*q, strict=True)])


@pytest.fixture(scope="module")
def flights():
    """The climb (``eagle_spiral`` itself) and the descent."""
    return {
        "climb": fly(load(SCENARIOS / "eagle_spiral.toml")),
        "descent": fly(spiralling([DESCENT], start=HIGH)),
    }


@pytest.mark.parametrize("case", ["climb", "descent"])
def test_the_spiral_reaches_the_target_within_2_m(flights, case: str) -> None:
    f = flights[case]
    (t,) = f.targets
    assert t.reached and t.closest_distance <= 2.0, t
    # ... by circling: the bird went round the circle's centre, not straight up.
    scn = f.scenario
    (sp,) = spiral.plan(scn, energy_control(scn), E.steady_angle).spirals
    assert sp is not None
    gone = np.unwrap(np.arctan2(f.z - sp.centre[1], f.x - sp.centre[0]))
    assert abs(gone.max() - gone.min()) > 2 * math.pi * (sp.turns - 0.5)


@pytest.mark.parametrize("case", ["climb", "descent"])
def test_the_spiral_is_coordinated_and_within_the_bank_limit(flights, case: str) -> None:
    """After the roll-in (3 s) the sideslip stays small and the roll within the bank limit
    (30 deg) and the servo's overshoot (5 deg, as test_turns)."""
    f = flights[case]
    late = f.t > 3.0
    assert np.abs(sideslip(f)[late]).max() < math.radians(SIDESLIP[case])
    phi = rolls(f)
    assert np.abs(phi).max() <= turning.BANK_CAP + math.radians(5.0)
    assert np.abs(phi[late]).mean() > math.radians(15.0)  # it did bank into the circles


#: Sideslip bounds (deg) after the roll-in: measured 3.0 deg climbing, 5.5 descending
#: (docs/model.md, "Measured (spirals)").
SIDESLIP = {"climb": 5.0, "descent": 7.0}


def test_a_target_passed_along_the_track_is_not_called_too_steep() -> None:
    """``spiral.progress`` past a target's mark on the track: 10 m past it and 0.5 m above it
    the bird has passed it, it does not see it 90 deg below (the run was held at 0 and any
    height gap read as vertical); 29.5 m below it, straight under it, it does."""
    from types import SimpleNamespace

    g = turning.GroundTrack.through(0.0, 0.0, (1.0, 0.0), [(50.0, 0.0), (90.0, 0.0)])
    turn = SimpleNamespace(airspeed=lambda state: 14.0, track=g, s=59.0)
    state = np.zeros(K.N_STATE + 20)
    state[K.S_X], state[K.S_Y], state[K.S3_Z] = 60.0, 0.5, 0.0
    give_up = math.radians(60.0)
    past, steep = spiral.progress(turn, state, 0, 0.0, 0.0, 2.0, give_up)
    assert past == pytest.approx(10.0) and not steep
    assert spiral.progress(turn, state, 0, 30.0, 0.0, 2.0, give_up)[1]
    # Short of the mark, the elevation decides as before: 20 m on and 5 m up is 14 deg.
    state[K.S_X] = 30.0
    turn.s = 29.0
    assert spiral.progress(turn, state, 0, 5.5, 0.0, 2.0, give_up) == (pytest.approx(-20.0), False)
    assert spiral.progress(turn, state, 0, 60.0, 0.0, 2.0, give_up)[1]


@pytest.mark.parametrize(
    ("targets", "misses"),
    [([[0.0, 43.0, 0.0]], 1), ([[80.0, 23.0, 30.0], [80.0, 43.0, 30.0]], 2)],
    ids=["above the start", "above the target before"],
)
def test_a_target_straight_above_is_circled_up_to(targets: list, misses: int) -> None:
    """A target with no run across the ground before it (20 m straight above the start, or
    above the target before): its leg is all circle, at least one of the 47 m the bird
    circles on.  Above the start the spiral's circles did it, but the target's mark lay at
    their start, not their end, so the plan read a 90 deg climb and the bird flew on below it;
    above a target the leg of no length is a Dubins loop (a cusp, as a target behind)."""
    import tomllib

    from birdflight.scenario import from_dict

    data = tomllib.loads((SCENARIOS / "eagle_spiral.toml").read_text())
    data["targets"] = targets
    scn = from_dict(data)
    course = spiral.plan(scn, energy_control(scn), E.steady_angle)
    marks = (0.0, *course.track.marks)
    assert marks[-1] - marks[-2] > 0.9 * 2.0 * math.pi * 47.0  # a circle at least
    sp = course.spirals[-1]
    if sp is not None:
        assert math.degrees(sp.slope) < 10.0  # along the circles, not straight up
    else:
        assert course.track.dubins[-1]
    f = fly(scn)
    assert len(f.targets) == misses
    assert all(t.reached and t.closest_distance <= 2.0 for t in f.targets), f.targets
