"""Landing (core/landing.py): the approach, the flare, the touchdown and its judgement."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core.feet import clearance, feet_below, feet_heights, reach
from birdflight.core.flight import fly
from birdflight.core.landing import max_speed, touchdown_of
from birdflight.core.params import Scenario
from birdflight.scenario import ScenarioError, load, loads

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def with_(scn: Scenario, **update: object) -> Scenario:
    d = scn.model_dump()
    for key, value in update.items():
        d[key] = (
            {**d[key], **value}
            if isinstance(value, dict) and isinstance(d.get(key), dict)
            else value
        )
    return Scenario.model_validate(d)


@pytest.fixture(scope="module")
def pigeon() -> Scenario:
    return load(SCENARIOS / "pigeon.toml")


@pytest.fixture(scope="module")
def pigeon_flight(pigeon: Scenario):  # type: ignore[no-untyped-def]
    return fly(pigeon)


def _check_landed(f) -> None:  # type: ignore[no-untyped-def]
    scn = f.scenario
    td = touchdown_of(scn, f.rec, f.end)
    assert f.end == "landed", td.why if td else f.end
    assert td is not None and td.landed
    assert td.speed <= max_speed(scn)
    assert td.sink_rate <= scn.landing.max_sink_rate if scn.landing else 3.05
    assert td.body_angle >= 0.0
    # the flight never passes below the ground: only the last row is at or below it, and it
    # is the feet (core.feet) that meet it, the cg standing above them
    assert (f.y[:-1] > scn.simulation.ground).all()
    low, surface = feet_heights(scn, f.rec), td.position[1]  # the ground's or the perch's
    assert (low[:-1] > surface).all() and low[-1] <= surface and f.y[-1] > surface


def test_the_shipped_pigeon_lands_after_its_course(pigeon_flight) -> None:  # type: ignore[no-untyped-def]
    """The pigeon passes its three targets, then lands ahead: no faster than its stall speed
    (7.49 m/s), sinking gently, body pitched up (measured 7.12 m/s, 0.79 m/s, 36.7 deg)."""
    f = pigeon_flight
    assert all(t.reached for t in f.targets)
    _check_landed(f)
    td = touchdown_of(f.scenario, f.rec, f.end)
    assert td is not None and td.sink_rate < 1.5 and td.speed < 7.3 and td.body_angle > 0.3
    assert f.t[-1] < f.scenario.simulation.duration - 1.0  # the touchdown ended it


def test_the_summary_records_the_touchdown(pigeon_flight) -> None:  # type: ignore[no-untyped-def]
    from birdflight.export.tables import summary

    s = summary(pigeon_flight)
    assert s["end"]["reason"] == "landed"
    td = s["touchdown"]
    assert td["landed"] and td["on"] == "ground" and 0 < td["speed_mps"] < 7.49
    assert td["body_angle_deg"] > 0 and "landed on the ground" in td["what"]


@pytest.mark.parametrize("dx", [110.0, 130.0, 160.0])
def test_landing_at_given_points_on_the_ground(pigeon: Scenario, dx: float) -> None:
    """Landing points on the ground beyond the last target at 95 m: the bird touches down
    within the bounds, within 5 m of the point (measured: 3.3-3.4 m short)."""
    x = pigeon.targets[-1][0] + dx
    f = fly(with_(pigeon, landing={"point": (x, 0.0)}))
    _check_landed(f)
    td = touchdown_of(f.scenario, f.rec, f.end)
    assert td is not None and abs(td.position[0] - x) < 5.0, td.position


def test_random_landing_points_and_perches(pigeon: Scenario) -> None:
    """Six landing points drawn at random (seeded) 110-220 m past the last target, half of
    them perches 1-15 m up: every one is a landing there, within the bounds, the ground never
    passed through."""
    rng = np.random.default_rng(9)
    x_last = pigeon.targets[-1][0]
    for k in range(6):
        x = x_last + float(rng.uniform(110.0, 220.0))
        perch = k % 2 == 1
        y = float(rng.uniform(1.0, 15.0)) if perch else 0.0
        scn = with_(
            pigeon, landing={"point": (x, y), "perch": perch}, simulation={"duration": 45.0}
        )
        f = fly(scn)
        _check_landed(f)
        td = touchdown_of(f.scenario, f.rec, f.end)
        assert td is not None and td.on == ("perch" if perch else "ground")
        assert abs(td.position[0] - x) < (2.0 if perch else 5.0), (x, y, td.position)


def test_a_perch_landing(pigeon: Scenario) -> None:
    """A perch 5 m up, 60 m past the last target: the pigeon comes down onto it."""
    px = pigeon.targets[-1][0] + 60.0
    f = fly(with_(pigeon, landing={"point": (px, 5.0), "perch": True}))
    td = touchdown_of(f.scenario, f.rec, f.end)
    assert td is not None and td.on == "perch", (f.end, td)
    assert abs(f.x[-1] - px) <= 2.0 and abs(f.y[-1] - 5.0) < 0.5
    assert f.end == "landed", td.why


def test_a_dive_into_the_ground_is_a_crash_and_says_why() -> None:
    """A hand-crafted glide pitched down into the ground: the end is ``ground`` (a crash), and
    the touchdown names the bounds broken."""
    scn = Scenario(
        simulation={"duration": 20.0, "ground": 12.0},
        initial={"position": (0.0, 20.0), "speed": 14.0, "climb_angle": math.radians(-20)},
        control={"body_angle": [(0.0, math.radians(-20.0))]},
        phases=[{"mode": "glide"}],
    )
    f = fly(scn)
    td = touchdown_of(scn, f.rec, f.end)
    assert f.end == "ground" and td is not None and not td.landed
    # nothing flown beneath the ground: the feet (core.feet) meet it at the last row
    low = feet_heights(scn, f.rec)
    assert (f.y[:-1] >= 12.0).all() and (low[:-1] >= 12.0).all() and low[-1] < 12.0
    assert "crashed" in td.why and "body angle" in td.why and "speed" in td.why
    assert td.speed > max_speed(scn)


def test_the_shipped_eagles_touch_down_and_keep_their_course() -> None:
    """The moment eagle (the paper's line search) still passes P1-P3 within 2 m and its flight
    ends at the ground in its landing phase, not 40 m up as before; it is judged by the same
    bounds (measured: 10.11 m/s against its stall speed of 9.25 m/s, sinking 2.19 m/s, body
    7.3 deg: a crash, see docs/model.md, "Landing")."""
    scn = load(SCENARIOS / "eagle_moment.toml")
    f = fly(scn)
    assert all(t.closest_distance <= 2.0 for t in f.targets[:3])
    assert f.end in ("landed", "ground") and abs(f.y[-1]) < 0.5
    assert f.t[-1] > scn.phases[-1].start and f.t[-1] < scn.simulation.duration
    td = touchdown_of(scn, f.rec, f.end)
    assert td is not None and td.sink_rate < 3.05 and td.body_angle > 0


@pytest.fixture(scope="module")
def eagle_energy() -> Scenario:
    """The moment eagle's course under energy control, as a user's course flies it."""
    scn = load(SCENARIOS / "eagle_moment.toml")
    return with_(scn, control={"search": "energy"}, simulation={"duration": 45.0})


def _table_value(tab, v: float, alpha: float, effort: float, which: int) -> float:  # type: ignore[no-untyped-def]
    """Thrust (which = 0) or normal force (1) of the trim table, linear in alpha and effort."""
    at = tab._at_speed(v)[which]
    col = [float(np.interp(alpha, tab.alphas, at[:, k])) for k in range(len(tab.efforts))]
    return float(np.interp(effort, tab.efforts, col))


def test_in_the_land_phase_energy_control_inverts_the_land_pose_table(
    eagle_energy: Scenario,
) -> None:
    """The land phase's beat-mean thrust is what the table of the land pose (40 deg dihedral,
    Cd0 0.40) says, within 2 N, at the flown speed, angle of attack and effort; the first
    phase's table, which the landing inverted before, is off by more than 20 N (measured:
    -31.4 N flown, -31.0 N from the land pose's table, +1.7 N from the flapping pose's)."""
    from birdflight.core.energy import trim_table
    from birdflight.core.landing import Lander

    scn = eagle_energy
    f = fly(scn)
    land = scn.phases[2]
    lt, ft = trim_table(scn, land), trim_table(scn)
    assert Lander(scn, None).table is lt  # the glider holds the same pose
    n = int(round(1.0 / (scn.beat.frequency * scn.simulation.dt)))  # steps of one beat
    alpha = f.body_angle - f.climb_angle
    worst_old = 0.0
    for t0 in (13.0, 15.0, 17.0, 19.0):
        i = int(np.searchsorted(f.t, t0))
        sl = slice(i, i + n)
        v, a = float(f.speed[sl].mean()), float(alpha[sl].mean())
        e = float(f.rec[sl, 1 + K.S_EFF].mean())
        got = float(f.diag(K.D_THRUST)[sl].mean())
        assert abs(got - _table_value(lt, v, a, e, 0)) < 2.0, (t0, got)
        worst_old = max(worst_old, abs(got - _table_value(ft, v, a, e, 0)))
    assert worst_old > 20.0


@pytest.mark.parametrize("x", [None, -300.0, -350.0])
def test_the_eagle_under_energy_control_lands(eagle_energy: Scenario, x: float | None) -> None:
    """The eagle's course under energy control in its flapping pose (no land phase), then a
    landing ahead or at a point 190-240 m past P4: a landing within the bounds (measured:
    ahead 8.77 m/s, sinking 2.12 m/s, body 30.9 deg; at the points 9.01-9.04 m/s, 1.36-1.37 m/s,
    25-26 deg, 12.5-12.7 m short of the point: the flare of this slow path loop carries it less far than
    planned)."""
    landing: dict[str, object] = {} if x is None else {"point": (x, 0.0)}
    scn = with_(eagle_energy, phases=[{"start": 0.0, "mode": "flap"}], landing=landing)
    f = fly(scn)
    assert all(t.closest_distance <= 2.0 for t in f.targets[:2])
    _check_landed(f)
    td = touchdown_of(scn, f.rec, f.end)
    assert td is not None and td.speed < 9.15 and td.body_angle > math.radians(15.0)
    if x is not None:  # short of the point (the bird flies toward -X), by less than 15 m
        assert 0.0 < td.position[0] - x < 15.0, td.position


def test_an_eagle_that_misses_its_perch_lands_on_the_ground_beyond(
    eagle_energy: Scenario,
) -> None:
    """The eagle does not yet reach a perch (10 m up, 180 m past P4): it comes down to the
    perch's height some 13 m short of it, flies on beneath it and lands on the ground ahead
    within the bounds instead (measured 45 m past, 8.80 m/s, sinking 2.16 m/s), never crashing
    into the perch nor flying through the ground."""
    scn = with_(
        eagle_energy,
        phases=[{"start": 0.0, "mode": "flap"}],
        landing={"point": (-290.0, 10.0), "perch": True},
    )
    f = fly(scn)
    _check_landed(f)
    td = touchdown_of(scn, f.rec, f.end)
    assert td is not None and td.on == "ground" and td.position[0] < -290.0


M = '[control]\nmodel = "moment"\n'  # energy control, the moment model's default search


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        (M + "[landing]\npoint = [50.0, 3.0]\n", "landing.point[1]", "must lie on the ground"),
        (M + "[landing]\npoint = [50.0, 0.0]\nperch = true\n", "landing.point[1]", "perch at"),
        (
            '[control]\nmodel = "moment"\nsearch = "line"\n[landing]\npoint = [50.0, 0.0]\n',
            "landing.point",
            "needs energy control",
        ),
        ("[landing]\nperch = true\n", "landing.perch", "needs the perch"),
        ("[landing]\nmax_sink_rate = -1.0\n", "landing.max_sink_rate", "m/s"),
        ("[landing]\nglide_slope_deg = 60.0\n", "landing.glide_slope_deg", "45"),
        ("[landing]\nperch = 1\n", "landing.perch", ""),
        ("[landing]\nwhere = 3\n", "landing.where", ""),
    ],
)
def test_bad_landing_input_is_refused_with_a_clear_message(text: str, key: str, words: str) -> None:
    with pytest.raises(ScenarioError) as err:
        loads(text, "land.toml")
    p = err.value.problems[0]
    assert p.key == key, str(err.value)
    assert words in str(err.value)
    assert "land.toml" in str(err.value)


def test_touchdown_is_interpolated_to_the_surface() -> None:
    """The touchdown values are those where the lowest toe crosses the surface height, between
    the last row with the feet above it and the first with them at or below it."""
    scn = Scenario()
    prev = np.zeros(K.N_REC)
    row = np.zeros(K.N_REC)
    prev[0], row[0] = 1.0, 1.1
    # the cg this high above the feet at the rows' body angles (cg at the body centre here)
    prev[1 + K.S_Y], row[1 + K.S_Y] = 0.2 + clearance(scn, 0.2), -0.2 + clearance(scn, 0.4)
    prev[1 + K.S_VX], row[1 + K.S_VX] = 6.0, 4.0
    prev[1 + K.S_VY], row[1 + K.S_VY] = -1.0, -1.0
    prev[1 + K.S_TH], row[1 + K.S_TH] = 0.2, 0.4
    rec = np.stack([prev, row])
    td = touchdown_of(scn, rec, "ground")
    assert td is not None
    assert td.time == pytest.approx(1.05) and td.speed == pytest.approx(math.hypot(5.0, 1.0))
    assert td.sink_rate == pytest.approx(1.0) and td.body_angle == pytest.approx(0.3)
    assert td.landed  # 5.1 m/s is below the default eagle's stall speed


def test_the_feet_touch_down_not_the_cg(pigeon_flight) -> None:  # type: ignore[no-untyped-def]
    """The touchdown is where the lowest toe of the lowered feet meets the ground: at that
    instant the cg stands the feet's clearance at the touchdown's body angle above it (the
    pigeon's 6.3 cm at 37 deg: core.feet), not on it."""
    f = pigeon_flight
    scn = f.scenario
    td = touchdown_of(scn, f.rec, f.end)
    assert td is not None and td.landed
    u = (td.time - f.t[-2]) / (f.t[-1] - f.t[-2])
    y_cg = (1 - u) * f.y[-2] + u * f.y[-1]
    lift = clearance(scn, td.body_angle)
    assert 0.03 < lift < 0.08
    # the cg's offset from the body centre is the difference (a few mm)
    assert abs(y_cg - scn.simulation.ground - lift) < 0.01


def test_the_quick_floor_test_is_the_feet_heights_test(pigeon_flight) -> None:  # type: ignore[no-untyped-def]
    """feet_below skips the rows whose cg is too high for any toe to reach the surface; at
    every surface height, from under the whole flight to above it, it is the full test of
    every row, and no toe lies farther than ``reach`` below the body centre."""
    f = pigeon_flight
    scn = f.scenario
    full = feet_heights(scn, f.rec)
    cg_off = np.hypot(f.rec[:, 1 + K.N_STATE + K.D_XCG], f.rec[:, 1 + K.N_STATE + K.D_YCG])
    assert np.all(f.y - full <= reach(scn) + cg_off)
    assert np.max(f.y - full) > 0.5 * reach(scn)  # the bound is not loose by far
    for surface in np.linspace(full.min() - 0.1, f.y.max() + 0.1, 41):
        np.testing.assert_array_equal(feet_below(scn, f.rec, surface), full < surface)


def test_a_perch_is_met_by_the_feet(pigeon: Scenario) -> None:
    """On a perch as on the ground the feet meet it: the perch's row is the first with the
    lowest toe at or below the perch's height."""
    px = pigeon.targets[-1][0] + 60.0
    f = fly(with_(pigeon, landing={"point": (px, 5.0), "perch": True}))
    td = touchdown_of(f.scenario, f.rec, f.end)
    assert td is not None and td.on == "perch" and f.end == "landed", (f.end, td)
    low = feet_heights(f.scenario, f.rec)
    assert low[-2] > 5.0 >= low[-1] and f.y[-1] > 5.0
