"""Energy control (control.search = "energy"): the effort actuator, the trim table against the
kernel it comes from, and the closed loop against its own design figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.energy import EnergyControl, LegPlan, climb_paid, trim_table
from birdflight.core.envelope import course
from birdflight.core.feet import feet_heights
from birdflight.core.flight import fly, run_segment
from birdflight.core.params import Scenario
from birdflight.core.tunnel import tunnel
from birdflight.scenario import ScenarioError, load, loads

from .conftest import SCENARIOS, random_course, with_


@pytest.fixture(scope="module")
def eagle() -> Scenario:
    """The moment eagle under energy control, its shipped course and phases removed (the
    shipped landing phase at 11 s has the landing pose's drag)."""
    scn = load(SCENARIOS / "eagle_moment.toml")
    return with_(scn, control={"search": "energy"}, targets=[], phases=[{"mode": "flap"}])


def test_effort_one_is_the_paper_wing_bit_for_bit() -> None:
    """Under energy control each bird computes its own wing from its effort; at effort 1 that
    is the shared wing of the paper's model exactly, so the same flight comes out (the servo
    gains of energy control are set to the paper's here so only the wing path differs)."""
    scn = load(SCENARIOS / "eagle_moment.toml")
    paper = packing.pack(scn)
    own = packing.pack(with_(scn, control={"search": "energy"}))
    own.p[K.P_KPM], own.p[K.P_KDM] = paper.p[K.P_KPM], paper.p[K.P_KDM]
    own.p[K.P_EOMEGA] = 0.0  # an effort held at 1 exactly
    runs = []
    for km in (paper, own):
        st = K.initial_state(scn)
        rec, status, _ = run_segment(km, st, np.array([0.2]), 0, scn.simulation.dt, 200)
        assert status[0] == K.STATUS_OK
        runs.append(rec[0])
    np.testing.assert_array_equal(runs[0], runs[1])


def test_the_effort_actuator_rises_in_one_wingbeat(eagle: Scenario) -> None:
    """A step of the commanded effort from 1 to 0.2: critically damped, so no overshoot, and
    10 % to 90 % of the step within one wingbeat (rise time 3.36 / omega, omega = 3.36 f)."""
    km = packing.pack(eagle)
    dt = 0.002
    st = K.initial_state(eagle)
    steps = int(round(2.0 / (eagle.beat.frequency * dt)))
    rec, status, _ = run_segment(km, st, np.array([0.1]), 0, dt, steps, efforts=np.array([0.2]))
    assert status[0] == K.STATUS_OK
    e = rec[0, :, 1 + K.S_EFF]
    t = rec[0, :, 0]
    t10 = t[np.flatnonzero(e <= 1 - 0.1 * 0.8)[0]]
    t90 = t[np.flatnonzero(e <= 1 - 0.9 * 0.8)[0]]
    period = 1 / eagle.beat.frequency
    assert t90 - t10 == pytest.approx(period, rel=0.03)
    assert e.min() >= 0.2 - 1e-6  # no overshoot
    assert e[-1] == pytest.approx(0.2, abs=0.01)


def test_the_trim_table_is_the_tunnel_averaged_over_a_beat(eagle: Scenario) -> None:
    """Two ways to one number: the table's beat means at a grid point against the wind
    tunnel's cycle means of the same bird (full beat, level freestream)."""
    tab = trim_table(eagle)
    i, j = 8, 10  # a speed and an angle of attack of the grid
    v, a = float(tab.speeds[i]), float(tab.alphas[j])
    m = tunnel(eagle, v, a, cycles=2, samples_per_cycle=240).means()
    assert tab.thrust[i, j, -1] == pytest.approx(m["thrust_N"], abs=0.02 * tab.weight)
    assert tab.normal[i, j, -1] == pytest.approx(m["normal_N"], abs=0.02 * tab.weight)


def test_the_power_curve_has_its_least_at_the_minimum_power_speed(eagle: Scenario) -> None:
    tab = trim_table(eagle)
    v_mp = tab.min_power_speed()
    v_min = tab.min_level_speed()
    assert v_min <= v_mp < tab.speeds[-1]
    p_mp = tab.level(v_mp)
    assert p_mp is not None
    for v in (v_mp + 2.0, v_mp + 5.0):
        lv = tab.level(v)
        assert lv is not None and lv[2] > p_mp[2]  # the power grows above it
    assert tab.level(0.9 * v_min) is None  # below the least level speed the beat cannot


def _level_course(scn: Scenario, speed: float, cruise: float, climb_deg: float = 0.0):
    """A flight toward a far target along a straight line from the start."""
    x0, y0 = scn.initial.position
    h = scn.initial.heading
    far = 400.0
    target = (x0 + h * far, y0 + far * math.tan(math.radians(climb_deg)))
    return with_(
        scn,
        initial={"speed": speed, "body_angle": math.radians(3.0)},
        control={"cruise_speed": cruise, "after_last_target": "level"},
        targets=[target],
        simulation={"duration": 20.0},
    )


def test_speed_step_response(eagle: Scenario) -> None:
    """Start at 14 m/s, cruise at 18 m/s on a level line: the speed loop's time constant is
    sqrt(2) V / g (1.6-2.6 s here), so within 8 s the speed is within 5 % of the cruise and
    stays there; it never overshoots by more than 10 %; the height stays within 3 m."""
    f = fly(_level_course(eagle, 14.0, 18.0))
    airspeed = f.diag(K.D_AIRSPEED)
    late = f.t >= 8.0
    assert np.all(np.abs(airspeed[late] - 18.0) <= 0.05 * 18.0)
    assert airspeed.max() <= 1.10 * 18.0
    assert np.ptp(f.y) <= 3.0


def test_climb_response(eagle: Scenario) -> None:
    """A target 5 deg above the horizon, far away: the path settles on the line of sight
    (beat-mean path angle within 1 deg of 5 deg after 6 s), the speed stays near the cruise and
    the beat works harder than in level flight."""
    cruise = EnergyControl(eagle).cruise
    level = fly(_level_course(eagle, cruise, cruise, 0.0))
    climb = fly(_level_course(eagle, cruise, cruise, 5.0))
    late = climb.t >= 6.0
    rows = int(round(1 / (eagle.beat.frequency * eagle.simulation.dt)))
    path = np.degrees(np.convolve(climb.climb_angle[late], np.ones(rows) / rows, "valid"))
    assert np.all(np.abs(path - 5.0) <= 1.0)
    assert np.all(np.abs(climb.speed[late] - cruise) <= 0.1 * cruise)
    eff = lambda f: f.rec[f.t >= 6.0, 1 + K.S_EFF].mean()  # noqa: E731
    assert eff(climb) > eff(level) + 0.1


def test_default_cruise_is_the_birds_own(eagle: Scenario) -> None:
    """Without cruise_speed the bird holds its minimum-power speed, raised to 1.25 x its least
    level speed when that is higher (the margin an approach speed keeps)."""
    ec = EnergyControl(eagle)
    tab = ec.table
    assert ec.cruise == pytest.approx(
        max(tab.min_power_speed(), 1.25 * tab.min_level_speed()), rel=1e-12
    )


def test_energy_control_is_the_default_of_both_steering_models() -> None:
    """The sweep model flies energy control too (tests/test_sweep_energy.py), and by default:
    on the benchmark it beats the closest search (docs/model.md)."""
    for model in ("moment", "sweep"):
        assert loads(f'[control]\nmodel = "{model}"\n', "x.toml").control.search == "energy"


def _works(f) -> bool:
    """Every target within 2 m, the speed in 5-25 m/s, the body within 60 deg of the path, no
    blow-up (``fly`` raises on one)."""
    off = np.degrees(np.abs(f.body_angle - f.climb_angle)).max()
    return bool(
        all(t.closest_distance <= 2.0 for t in f.targets)
        and 5.0 <= f.speed.min()
        and f.speed.max() <= 25.0
        and off <= 60.0
    )


def test_a_climb_is_paid_by_the_speed_and_the_beat_within_their_energy(eagle: Scenario) -> None:
    """``climb_paid`` on straight 30 deg legs from 20 m/s: the tallest climb it lets the bird
    fly lies above what the kinetic energy above the floor speed buys alone, (V^2 - V_f^2) /
    2 g (the beat works on the way), and below that plus the path's length times the sine of
    the steepest climb the full beat sustains at any speed (the beat's best); a climb within
    the beat's steady climb at the cruise speed is always paid, and its steepest angle is the
    leg's own."""
    ctrl = EnergyControl(eagle)
    tab, g, v, floor = ctrl.table, eagle.atmosphere.gravity, 20.0, ctrl.v_protect
    slope = math.radians(30.0)

    def paid(rise: float) -> float | None:
        run = rise / math.tan(slope)
        leg = LegPlan(0.0, 0.0, 1, run, rise, math.tan(slope), math.tan(slope), 1.0)
        return climb_paid(tab, leg, 0.0, 0.0, v, slope, floor, g)

    lo, hi = 1.0, 60.0
    assert paid(lo) is not None and paid(hi) is None
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if paid(mid) is not None else (lo, mid)
    kinetic = (v * v - floor * floor) / (2.0 * g)
    best = max(tab.thrust_range(float(u), tab.weight)[1] for u in tab.speeds) / tab.weight
    assert kinetic < lo < kinetic + lo / math.sin(slope) * best, (lo, kinetic)
    shallow = 0.8 * ctrl.sustained[1]
    leg = LegPlan(
        0.0, 0.0, 1, 100.0, 100.0 * math.tan(shallow), math.tan(shallow), math.tan(shallow), 1.0
    )
    got = climb_paid(tab, leg, 0.0, 0.0, ctrl.cruise, shallow, floor, g)
    assert got is not None and abs(got - shallow) < 1e-9


def test_random_courses_at_10_deg_work() -> None:
    """A small version of benchmarks/user_courses.py (200 courses measured 100 % working at
    +-10 deg): of 24 courses with legs within +-10 deg at least 23 must work."""
    base = load(SCENARIOS / "eagle_moment.toml")
    base = with_(base, control={"search": "energy"})
    works = sum(_works(fly(with_(base, targets=random_course(base, s, 10.0)))) for s in range(24))
    assert works >= 23


def test_random_courses_at_25_deg_work() -> None:
    """The same at +-25 deg, courses with a target below the ground or out of the envelope set
    apart as the benchmark does (200 courses measured 97.2 % of the rest working, 94.4 % before
    the climb test of ``climb_paid``, 69.7 % before the course plan; on these 40 seeds 30 of the 30 flown work, measured, 20 before, and at
    least 28 must)."""
    base = load(SCENARIOS / "eagle_moment.toml")
    base = with_(base, control={"search": "energy"})
    flown = works = 0
    for seed in range(40):
        targets = random_course(base, 1000 + seed, 25.0)
        if min(y for _, y in targets) < base.simulation.ground:
            continue
        scn = with_(base, targets=targets)
        if any(leg.verdict == "out of reach" for leg in course(scn)):
            continue
        flown += 1
        works += _works(fly(scn))
    assert flown == 30
    assert works >= 28, (works, flown)


def test_no_target_or_start_below_the_ground() -> None:
    with pytest.raises(ScenarioError) as err:
        loads("targets = [[30.0, 5.0], [60.0, -2.0]]\n[simulation]\nground = 0.0\n", "g.toml")
    (p,) = err.value.problems
    assert p.key == "targets[1][1]" and "below the ground" in p.message
    with pytest.raises(ScenarioError) as err:
        loads("[initial]\nposition = [0.0, -1.0]\n", "g.toml")
    assert err.value.problems[0].key == "initial.position[1]"


def test_a_flight_ends_where_it_reaches_the_ground() -> None:
    """A hand-crafted glide with the body pitched down sinks into the ground at 12 m: the
    flight ends at the first step with its feet (core.feet) below it, the end says so, nothing
    flies on beneath it."""
    scn = Scenario(
        simulation={"duration": 20.0, "ground": 12.0},
        initial={"position": (0.0, 20.0), "speed": 14.0, "climb_angle": math.radians(-20)},
        control={"body_angle": [(0.0, math.radians(-20.0))]},
        phases=[{"mode": "glide"}],
    )
    f = fly(scn)
    assert f.end == "ground"
    low = feet_heights(scn, f.rec)
    assert low[-1] < 12.0 <= low[-2] and f.y[-2] >= 12.0
    assert f.t[-1] < 19.0


def test_energy_control_dives_to_a_target_near_the_ground_and_pulls_out(eagle: Scenario) -> None:
    """A target 5 m above the ground, down a 20 deg line of sight from 21.5 m up: the bird
    passes it and levels off above the ground instead of flying into it (without the ground
    limit it dove at 44 deg and struck the ground, measured)."""
    x0, y0 = eagle.initial.position
    h = eagle.initial.heading
    target = (x0 + h * 50.0, 5.0)
    f = fly(with_(eagle, targets=[target], simulation={"duration": 12.0, "ground": 0.0}))
    assert f.targets[0].closest_distance <= 2.0
    assert f.end == "duration" and f.y.min() >= 0.0
