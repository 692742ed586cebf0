"""The flight envelope (core/envelope.py) against the wind tunnel and the kernel, and the
reachability verdicts of courses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from birdflight.core import envelope as E
from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.energy import trim_table
from birdflight.core.params import Phase, Scenario
from birdflight.core.tunnel import tunnel
from birdflight.scenario import load

from .conftest import SCENARIOS, with_


@pytest.fixture(scope="module")
def eagle() -> Scenario:
    return load(SCENARIOS / "eagle_moment.toml")


@pytest.fixture(scope="module")
def env(eagle: Scenario) -> E.Envelope:
    return E.envelope(eagle)


def held_means(scn: Scenario, v: float, gamma: float, body: float, effort: float) -> tuple:
    """Beat-mean thrust and normal force (N) of the bird held at speed ``v``, path angle
    ``gamma`` and body angle ``body`` (rad) with flapping ``effort``, sampled 240 times over one
    beat straight from the kernel (the trim table samples 24 times, on a level path)."""
    held = with_(
        scn,
        control={"model": "moment", "search": "energy", "body_angle": [(0.0, 0.0)]},
        wind={"velocity": (0.0, 0.0), "turbulence_intensity": 0.0},
    ).model_copy(update={"phases": [Phase(start=0.0, mode="flap", pose=scn.phases[0].pose)]})
    km = packing.pack(held)
    n = 240
    t = np.arange(n) / (n * scn.beat.frequency)
    s = np.zeros((n, K.N_STATE))
    s[:, K.S_Y] = scn.initial.position[1]
    s[:, K.S_VX] = scn.initial.heading * v * math.cos(gamma)
    s[:, K.S_VY] = v * math.sin(gamma)
    s[:, K.S_TH] = body
    s[:, K.S_ZC] = scn.beat.sweep_secondaries_init
    s[:, K.S_EFF] = effort
    out = np.zeros((n, K.N_DIAG))
    K.evaluate(*km, s, t, np.full(n, body), out)
    return float(out[:, K.D_THRUST].mean()), float(out[:, K.D_NORMAL].mean())


@pytest.mark.parametrize("v", [15.0, 20.0, 26.0])
def test_sustained_climb_balances_the_weight_in_the_tunnel(eagle, env, v) -> None:
    """At the predicted steepest climb, the full beat (the tunnel of the shipped scenario, which
    always beats fully) gives thrust W sin(gamma) and normal force W cos(gamma) within 1.5 % of W
    (the table's cos(gamma) = 1 shortcut would be 2 % off at 12 deg)."""
    tab = env.table
    gamma = env.at("climb", v)
    assert 0.1 < gamma < 0.25  # 6-14 deg: a real climb, well inside the table
    alpha, _, _ = tab.forces(v, tab.weight * math.cos(gamma))
    means = tunnel(eagle, v, gamma + float(alpha[-1]), 2, climb_angle=gamma).means()
    w = tab.weight
    assert means["thrust_N"] == pytest.approx(w * math.sin(gamma), abs=0.015 * w)
    assert means["normal_N"] == pytest.approx(w * math.cos(gamma), abs=0.015 * w)


@pytest.mark.parametrize("v", [13.0, 16.0, 24.0])
def test_glide_angle_is_atan_drag_over_lift_in_the_tunnel(eagle, env, v) -> None:
    """The glide pose (effort 0; in the tunnel, a glide phase with the flapping phase's pose)
    at the predicted glide angle: the angle equals -atan(D / L) of the tunnel's means within
    0.3 deg, and the lift carries the weight's share within 1.5 %."""
    tab = env.table
    gamma = env.at("glide", v)
    assert -0.2 < gamma < -0.05
    alpha, _, _ = tab.forces(v, tab.weight * math.cos(gamma))
    k0 = int(np.flatnonzero(tab.efforts == 0.0)[0])
    pose = eagle.phases[0].pose
    gliding = eagle.model_copy(update={"phases": [Phase(start=0.0, mode="glide", pose=pose)]})
    means = tunnel(gliding, v, gamma + float(alpha[k0]), 2, climb_angle=gamma).means()
    drag, lift = -means["thrust_N"], means["normal_N"]
    assert -math.atan(drag / lift) == pytest.approx(gamma, abs=math.radians(0.3))
    assert lift == pytest.approx(tab.weight * math.cos(gamma), rel=0.015)


def test_braked_descent_holds_its_speed(eagle, env) -> None:
    """With the full brake (effort -1) on the predicted steepest speed-holding descent at
    15 m/s, the kernel's forces leave the speed steady: thrust + W sin|gamma| within 1.5 %
    of W."""
    tab, v = env.table, 15.0
    gamma = env.at("braked", v)
    assert math.radians(-60) < gamma < math.radians(-20)
    alpha, _, _ = tab.forces(v, tab.weight * math.cos(gamma))
    thrust, normal = held_means(eagle, v, gamma, gamma + float(alpha[0]), -1.0)
    w = tab.weight
    assert thrust - w * math.sin(gamma) == pytest.approx(0.0, abs=0.015 * w)
    assert normal == pytest.approx(w * math.cos(gamma), abs=0.015 * w)


@pytest.mark.parametrize("v", [14.0, 20.0])
def test_pull_up_radius_is_m_v2_over_the_spare_normal_force(eagle, env, v) -> None:
    """R = m V^2 / (N_max - W cos gamma) with N_max measured in the kernel at the table's top
    angle of attack (glide pose, where the normal force peaks): within 3 %; the push-over radius
    likewise with N at the least angle of attack."""
    tab = env.table
    m, w = tab.mass, tab.weight
    top, low = float(tab.alphas[-1]), float(tab.alphas[0])
    _, n_max = held_means(eagle, v, 0.0, top, 0.0)
    assert E.pull_up_radius(tab, v) == pytest.approx(m * v * v / (n_max - w), rel=0.03)
    gamma = math.radians(20)
    _, n_max = held_means(eagle, v, gamma, gamma + top, 0.0)
    assert E.pull_up_radius(tab, v, gamma) == pytest.approx(
        m * v * v / (n_max - w * math.cos(gamma)), rel=0.03
    )
    n_min = min(held_means(eagle, v, 0.0, low, e)[1] for e in (0.0, 1.0))
    assert E.push_over_radius(tab, v) == pytest.approx(m * v * v / (w - n_min), rel=0.03)
    # Turning by 30 deg takes R * 30 deg of path.
    delta = math.radians(30)
    assert E.turn_distance(tab, v, 0.0, delta) == pytest.approx(
        E.pull_up_radius(tab, v, delta / 2) * delta
    )


def test_key_speeds_are_ordered_and_level_flight_holds_between(env) -> None:
    """Least level speed < floor < cruise < top; level flight holds from the least level speed
    up; the best climb lies where level flight holds, the glide pose never climbs."""
    assert env.min_level_speed < env.floor_speed < env.cruise_speed < env.top_speed
    assert env.floor_speed == pytest.approx(1.1 * env.min_level_speed)
    tab = env.table
    assert tab.level(env.min_level_speed - 0.2) is None
    for v in np.linspace(env.min_level_speed + 0.1, env.max_level_speed, 7):
        assert tab.level(float(v)) is not None
    assert env.min_level_speed < env.best_climb_speed < env.max_level_speed
    assert np.nanmax(env.glide) < 0.0
    finite = np.isfinite(env.climb) & np.isfinite(env.braked)
    assert (env.braked[finite] < env.glide[finite]).all()
    assert (env.glide[finite] < env.climb[finite]).all()


def test_the_best_climb_is_quoted_within_the_speeds_the_bird_flies(env) -> None:
    """A bird that steers a course (``eagle_turns``) tops out at its turn's top speed, 16.2 m/s,
    below the 19.2 m/s where its climb at any speed is steepest (8.8 deg): the envelope quotes
    the climb at that top, the steepest it flies, and no more; the planar eagle's steepest
    climb lies inside its band and stays the table's own."""
    turns = E.envelope(load(SCENARIOS / "eagle_turns.toml"))
    anywhere = E._best(turns.speeds, turns.climb, 1.0)
    assert anywhere[1] > turns.top_speed  # the case the band's end is for
    assert turns.best_climb_speed == pytest.approx(turns.top_speed)
    assert turns.best_climb == pytest.approx(turns.at("climb", turns.top_speed))
    assert turns.best_climb < anywhere[0]
    assert env.floor_speed < env.best_climb_speed < env.top_speed
    assert (env.best_climb, env.best_climb_speed) == E._best(env.speeds, env.climb, 1.0)
    for e in (turns, env):
        band = (e.speeds >= e.floor_speed) & (e.speeds <= e.top_speed)
        assert e.best_climb >= np.nanmax(e.climb[band]) - 1e-12
        assert e.best_brake <= np.nanmin(e.braked[band]) + 1e-12


def with_course(scn: Scenario, targets: list, **initial: float) -> Scenario:
    return with_(scn, initial=initial).model_copy(update={"targets": targets})


def test_the_shipped_course_is_within_the_envelope(eagle) -> None:
    assert E.check_course(eagle) == []


def test_level_target_ahead_is_reachable(eagle) -> None:
    x, y = eagle.initial.position
    scn = with_course(eagle, [(x - 50.0, y)])
    (leg,) = E.course(scn)
    assert leg.reachable and leg.cause is None
    assert 0.0 < leg.time_end < scn.simulation.duration


def test_steep_climb_is_out_of_reach_and_the_cause_names_the_angle(eagle, env) -> None:
    """76 deg up over 25 m from 20 m/s: far beyond the sustained 12 deg plus what the speed buys
    (about 12 m); the cause names the climb, the bird's best angle and the height it lacks."""
    x, y = eagle.initial.position
    (leg,) = E.course(with_course(eagle, [(x - 25.0, y + 100.0)]))
    assert not leg.reachable
    assert leg.cause is not None
    assert "needs a 76 deg climb (100 m up over 25 m from the start)" in leg.cause
    assert f"sustains at most {math.degrees(env.best_climb):.0f} deg" in leg.cause
    assert "short of the height" in leg.cause
    assert E.check_course(with_course(eagle, [(x - 25.0, y + 100.0)]))[0].startswith("target P1")


def test_zoom_climb_reaches_what_the_speed_buys(eagle, env) -> None:
    """Over 30 m from 20 m/s the bird climbs the sustained share (about 12 deg) plus the height
    its speed buys down to the floor speed (V0^2 - V_floor^2) / 2g: a little less is reachable,
    a little more is not."""
    x, y = eagle.initial.position
    run = 30.0
    v0 = 20.0
    kinetic = (v0 * v0 - env.floor_speed**2) / (2 * env.gravity)
    # The sustained share, generously bounded by the best climb angle over the whole path.
    sustained = math.tan(env.best_climb) * run * 1.2
    far = with_course(eagle, [(x - run, y + kinetic + sustained + 6.0)], speed=v0)
    assert not E.course(far)[0].reachable
    near = with_course(eagle, [(x - run, y + 0.5 * kinetic)], speed=v0)
    assert E.course(near)[0].reachable


def test_target_behind_and_target_after_the_end_are_named(eagle) -> None:
    x, y = eagle.initial.position
    behind = with_course(eagle, [(x + 30.0, y)])
    assert "behind" in (E.course(behind)[0].cause or "")
    late = with_course(eagle, [(x - 600.0, y)])
    end = f"past the flight's end at {late.simulation.duration:g} s"  # 25 s since the landing
    assert end in (E.course(late)[0].cause or "")


def test_sharp_corner_close_to_the_next_target_is_a_turn_cause(eagle) -> None:
    """Level to 70 deg up with the next target 6 m away: the pull-up of radius about 11 m
    needs far more than the 3 m on each side of the corner."""
    x, y = eagle.initial.position
    scn = with_course(eagle, [(x - 40.0, y), (x - 42.0, y + 5.6)])
    legs = E.course(scn)
    assert legs[0].reachable
    assert not legs[1].reachable
    assert "needs its path to turn 70 deg up at P1" in (legs[1].cause or "")


def test_envelope_is_built_once_per_bird(eagle) -> None:
    assert E.envelope(eagle) is E.envelope(eagle)
    assert trim_table(eagle) is E.envelope(eagle).table


def test_reach_command_prints_the_envelope_and_the_verdicts(tmp_path) -> None:
    from typer.testing import CliRunner

    from birdflight.cli import app

    runner = CliRunner()
    res = runner.invoke(
        app, ["reach", str(SCENARIOS / "eagle_moment.toml"), "--out", str(tmp_path)]
    )
    assert res.exit_code == 0, res.output
    assert "flight envelope" in res.stdout
    assert "steepest sustained climb" in res.stdout
    assert res.stdout.count("within reach") == 4
    png = tmp_path / "reach.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = runner.invoke(app, ["reach", str(tmp_path / "missing.toml")])
    assert bad.exit_code == 2
    assert "no such scenario file" in bad.output


def test_a_path_through_the_ground_is_out_of_reach(eagle) -> None:
    """Diving at 80 deg from 12 m up, the delay and the tightest pull-up (radius about 12 m)
    take the bird below the ground at 0 m before it can level out toward a target 1 m up."""
    from birdflight.core.params import Simulation

    if "ground" not in Simulation.model_fields:
        pytest.skip("this tree has no ground")
    x, _ = eagle.initial.position
    scn = with_(
        eagle,
        simulation={"ground": 0.0},
        initial={"position": (x, 12.0), "climb_angle": math.radians(-80.0), "speed": 20.0},
    ).model_copy(update={"targets": [(x - 60.0, 1.0)]})
    (leg,) = E.course(scn)
    assert not leg.reachable
    assert "would reach the ground at 0 m" in (leg.cause or "")
    high = with_(scn, initial={"position": (x, 40.0)}).model_copy(
        update={"targets": [(x - 60.0, 1.0)]}
    )
    assert E.course(high)[0].reachable


def test_a_climb_the_controller_cannot_zoom_is_marginal(eagle) -> None:
    """A course of the benchmark (seed 24 at +-25 deg): P3 lies 24 deg up, 25 m past P2.  The
    controller's plan comes to P2 at 16.8 m/s and passes 3 m below P3 (the flight: 3.2 m);
    arriving at 17.1 m/s, along the tightest turns, it could make it: "marginal", and the
    cause says how the controller's flight misses it.  (The shipped P1-P4 course's P2, which
    was marginal under the proportional navigation of before, is now passed at 1.1 m.)"""
    targets = [(-26.86, 36.26), (-55.85, 43.9), (-81.23, 55.3), (-111.71, 50.02)]
    scn = with_(eagle, control={"search": "energy"}, targets=targets)
    legs = E.course(scn)
    assert [leg.verdict for leg in legs] == ["reachable", "reachable", "marginal", "reachable"]
    cause = legs[2].cause or ""
    assert "not as its controller flies" in cause
    assert "it passes" in cause and "below it" in cause
    assert E.check_course(scn) == [f"target P3 (-81.23, 55.3) m {cause}"]


# --- courses in 3-D (course control) ------------------------------------------------------


@pytest.fixture(scope="module")
def turns() -> Scenario:
    return load(SCENARIOS / "eagle_turns.toml")


def test_the_tightest_turn_is_v2_over_g_tan_of_the_bank_limit(turns) -> None:
    """R = V^2 / (g tan phi_max): none at the floor speed, then falling to its least just
    above it (where the bank limit reaches 30 deg) and growing with V^2 beyond."""
    from birdflight.core.turning import bank_limit

    env = E.envelope(turns)
    g = env.gravity
    assert E.turn_radius(env, env.floor_speed) == math.inf
    for v in (14.6, 20.0):
        phi = bank_limit(env.control, v)
        assert E.turn_radius(env, v) == pytest.approx(v * v / (g * math.tan(phi)))
    r_min, v_min = E.tightest_turn(env)
    assert env.floor_speed < v_min < 20.0
    assert r_min <= E.turn_radius(env, 14.6) < E.turn_radius(env, 20.0)


def test_a_3d_target_inside_the_tightest_turn_is_out_of_reach(turns) -> None:
    """From the start, 20 m ahead and 20 m aside: inside the tightest level turn's circle on
    its side (radius about 34 m), so out of reach, with the radius in the cause; 60 m ahead
    and 40 m aside lies outside it and is within reach (the turn test flies it 0.16 m off)."""
    x, y = turns.initial.position
    h = turns.initial.heading
    env = E.envelope(turns)
    r_min, _ = E.tightest_turn(env)
    for side in (1.0, -1.0):
        near = turns.model_copy(update={"targets": [(x + h * 20.0, y, 20.0 * side)]})
        (leg,) = E.course_3d(near, env)
        assert leg.verdict == "out of reach", leg
        assert f"{r_min:.0f} m in radius" in leg.cause
        far = turns.model_copy(update={"targets": [(x + h * 60.0, y, 40.0 * side)]})
        (leg,) = E.course_3d(far, env)
        assert leg.verdict != "out of reach", leg.cause
    warnings = E.check_course(near)
    assert len(warnings) == 1 and "P1" in warnings[0] and "inside" in warnings[0]


def test_a_3d_climb_is_judged_along_the_ground_track(turns) -> None:
    """A climb too steep for the planar envelope over the ground track's length is out of reach
    straight, as in the plane: 40 m up over a 60 m leg that turns 30 deg.  Course control plans
    it by spiral (core/spiral.py, tests/test_spiral.py); the straight leg's verdict is quoted
    in the cause.  The track into the circle, to a node at the chord's midpoint along the
    chord, would bend on 15 m after the start as a Hermite curve, under half the bird's 46.5 m
    turn: it is laid as a Dubins path, which loops there, and the course, 644 m along the
    track, takes longer than the scenario's 38 s even at the fastest speed at which the bird
    still turns the track's radius (``turning.top_speed``, 16.2 m/s): out of reach.  Given
    42 s it is marginal: there at that speed, not at the cruise speed the controller flies."""
    x, y = turns.initial.position
    h = turns.initial.heading
    leg_x, leg_z = 60.0 * math.cos(math.radians(30.0)), 60.0 * math.sin(math.radians(30.0))
    scn = turns.model_copy(update={"targets": [(x + h * leg_x, y + 40.0, leg_z)]})
    (leg,) = E.course_3d(scn)
    assert "in planar flight out of reach" in leg.cause and "climb" in leg.cause, leg
    assert "by spiral: 1 full turn" in leg.cause, leg
    assert leg.verdict == "out of reach" and "even at its fastest" in leg.cause, leg
    assert "past the flight's end at 38 s" in leg.cause, leg
    longer = scn.model_copy(
        update={"simulation": scn.simulation.model_copy(update={"duration": 42.0})}
    )
    (leg,) = E.course_3d(longer)
    assert leg.verdict == "marginal" and "past the flight's end at 42 s" in leg.cause, leg
    from birdflight.core.spiral import plan
    from birdflight.core.sweep_attitude import energy_control

    track = plan(scn, energy_control(scn), E.steady_angle).track
    assert track.dubins == (True,) and 600.0 < track.marks[0] < 700.0
    level = turns.model_copy(update={"targets": [(x + h * leg_x, y, leg_z)]})
    (leg,) = E.course_3d(level)
    assert leg.verdict != "out of reach", leg.cause


def test_a_target_off_the_plane_without_course_control_is_warned_of() -> None:
    """A 3-D flight that does not steer sideways (``lateral`` off or bank) flies its vertical
    plane: each target off it is named before the flight, with the key that would fly to it."""
    import tomllib

    from birdflight.scenario import from_dict

    data = tomllib.loads((SCENARIOS / "eagle_turns.toml").read_text())
    for lateral in ("off", "bank"):
        data["control"]["lateral"] = lateral
        warnings = E.check_course(from_dict(data))
        off = [w for w in warnings if "off the vertical plane" in w]
        assert [w.split(" m lies")[0] for w in off] == [
            "target P2 (-30, 23, -140)",
            "target P3 (110, 23, -140)",
        ], warnings
        assert f'control.lateral = "{lateral}"' in off[0] and "140 m off" in off[0]
    data["control"]["lateral"] = "course"
    assert not [w for w in E.check_course(from_dict(data)) if "off the vertical plane" in w]
