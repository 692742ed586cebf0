"""The sweep model under energy control (core/sweep_attitude.py; docs/model.md, "Sweep model
under energy control"): values derived from the bird, the attitude loop in the kernel against
its own design, random courses, and the pigeon switched to the sweep model."""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core import sweep_attitude as SA
from birdflight.core.flight import fly, run_segment
from birdflight.core.params import Scenario
from birdflight.scenario import from_dict

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import user_courses  # noqa: E402


def _eagle(**control: object) -> Scenario:
    """The shipped sweep eagle under energy control, without its L (derived instead)."""
    d = tomllib.loads((ROOT / "scenarios/eagle_sweep.toml").read_text())
    d["control"]["search"] = "energy"
    d["control"].pop("cg_shift_limit")
    d["control"].update(control)
    return from_dict(d)


@pytest.fixture(scope="module")
def eagle() -> Scenario:
    return _eagle()


def test_the_design_comes_from_the_bird(eagle: Scenario) -> None:
    """L trims the beating wing at its initial sweep; the derivatives have the signs the loop
    relies on; the rate loop gives the pitch mode the damping it was designed for, and the
    four poles of the inner loop on the beat-mean model are stable."""
    d = SA.design(eagle)
    assert d.cg_shift_derived and -0.5 < d.cg_shift < 0.5
    assert d.trim_sweep == pytest.approx(eagle.beat.sweep_secondaries_init, abs=1e-6)
    assert d.m_sweep < 0.0 and d.m_alpha < 0.0 and d.m_rate < 0.0
    # Without the servo's lag the closed pitch mode is I s^2 + (2 zeta omega I) s - M_alpha.
    assert -d.m_rate - d.m_sweep * d.k_q == pytest.approx(2 * 0.7 * d.omega * d.inertia)
    assert all(p.real < 0.0 for p in d.poles)
    # The least commanded sweep keeps the normal sign of control, within the stops.
    low = SA.trim_sweeps(eagle, d).command_low
    assert d.limits[0] <= low < d.limits[1]
    # A given L is kept.
    assert SA.design(_eagle(cg_shift_limit=0.05)).cg_shift == 0.05


def _hold(scn: Scenario, rate_gain: float, step: float, seconds: float) -> tuple:
    """Fly the bird at its design point with the attitude loop run as in flight, the set-point
    its trim body angle, stepped by ``step`` rad at 3 s; (times, beat-mean body angle,
    set-point, status) per beat."""
    km = packing.pack(scn)
    km.p[K.P_KQ] *= rate_gain
    dt = scn.simulation.dt
    loop = SA.AttitudeLoop(scn, dt)
    d = loop.d
    st = K.initial_state(scn)
    st[0, K.S_VX] = scn.initial.heading * d.speed
    st[0, K.S_TH] = d.alpha
    st[0, K.S_ZC] = d.trim_sweep
    n = max(1, round(0.25 / (scn.beat.frequency * dt)))
    rows, status = [], 0
    for c in range(int(seconds / (n * dt))):
        sp = d.alpha + (step if c * n * dt >= 3.0 - 1e-9 else 0.0)
        v = math.hypot(st[0, K.S_VX], st[0, K.S_VY])
        gamma = math.atan2(st[0, K.S_VY], scn.initial.heading * st[0, K.S_VX])
        km.p[K.P_ZFF] = loop.command(sp, v, gamma, d.effort, n * dt)
        km.p[K.P_AREV] = loop.reverse
        rec, stat, _ = run_segment(
            km, st, np.array([sp]), c * n, dt, n, efforts=np.array([d.effort])
        )
        if stat[0] != K.STATUS_OK:
            status = int(stat[0])
            break
        r = rec[0]
        st[0] = K.state_of_record(r[-1])
        loop.record(r[:-1, 1 + K.S_TH], sp)
        rows.append(np.column_stack([r[:-1, 0], r[:-1, 1 + K.S_TH], np.full(len(r) - 1, sp)]))
    a = np.concatenate(rows)
    w = round(1.0 / (scn.beat.frequency * dt))
    b = len(a) // w
    t, th, sp = (a[: b * w, i].reshape(b, w).mean(axis=1) for i in range(3))
    return t, th, sp, status


def test_without_the_rate_loop_the_flapping_eagle_tumbles(eagle: Scenario) -> None:
    """The beat-mean pitch mode lies near the beat frequency and is lightly damped: holding the
    trim sweep alone, the beat rocks the eagle over within its first seconds."""
    *_, status = _hold(eagle, 0.0, 0.0, 4.0)
    assert status == K.STATUS_TUMBLE


def test_a_body_angle_step_settles_in_the_kernel(eagle: Scenario) -> None:
    """The attitude loop in flight: the beat-mean body angle holds its set-point before the
    step and follows a 6 deg step.  Measured: 2.9 deg RMS before it (the start's transient
    included), 1.6 deg RMS from three integral times and a beat after it on (the design's
    first-order settling leaves a beat-mean wander of +-2-3 deg: docs/model.md)."""
    d = SA.design(eagle)
    t, th, sp, status = _hold(eagle, 1.0, math.radians(6.0), 8.0)
    assert status == K.STATUS_OK
    rms = lambda m: math.degrees(float(np.sqrt(np.mean((th[m] - sp[m]) ** 2))))  # noqa: E731
    assert rms((t > 1.5) & (t < 2.7)) < 3.5
    after = t > 3.0 + 3.0 * d.integral_time + 1.0 / eagle.beat.frequency
    assert rms(after) < 2.0  # a third of the step
    assert abs(math.degrees(float(np.mean(th[after] - sp[after])))) < 1.0


def test_random_courses_at_10_deg_fly(eagle: Scenario) -> None:
    """A small version of benchmarks/user_courses.py for the sweep model under energy control
    (30 of its courses at +-10 deg, the eagle's L derived): no blow-ups, and the share that
    works does not drop below the 30 of 30 measured with the pitch floor and the servo's lead
    past the limit (27 of 30 with the floor alone, 26 before it; 17 of 30 before the attitude
    loop's anti-wind-up, reversal guard and set-point rate limit; the benchmark's 200:
    docs/model.md)."""
    rows = [
        user_courses.fly_course(("sweep", 10.0, i, "energy", [], ["control.cg_shift_limit"]))
        for i in range(30)
    ]
    assert all(r["blew_up"] is None for r in rows)
    assert sum(r["works"] for r in rows) >= 30


def test_random_courses_at_25_deg_fly() -> None:
    """The same at +-25 deg (the first 30 courses; 5 have a target below the ground): the
    envelope, which reads the sweep's pitch floor and flies the controller's own climb test
    and speed floor, sets 8 of the 25 flown apart (7 before the climb test: seed 18, whose P2
    it now sets out of reach, is missed by 24 m when flown), and of the 17 within it at least
    10 work (before the floor: 3 of 25, all within it), with no blow-up and none set apart
    that passes every target.  Measured 11 on the machine of 2026-12-23 and 10 on that of
    2026-12-24 (an AMD EPYC) from the same code: courses 0, 21 and 27 miss one target by
    2.14, 2.04 and 2.06 m there, and the kernel compiled for another CPU (fastmath, its own
    vector width) moves such a flight by more than the few centimetres to the 2 m line."""
    rows = [
        user_courses.fly_course(("sweep", 25.0, i, "energy", [], ["control.cg_shift_limit"]))
        for i in range(30)
    ]
    flown = [r for r in rows if "outside" not in r]
    within = [r for r in flown if "out of reach" not in r["verdicts"]]
    apart = [r for r in flown if "out of reach" in r["verdicts"]]
    assert all(r["blew_up"] is None for r in flown)
    assert len(within) >= 17
    assert sum(r["works"] for r in within) >= 10
    assert not any(all(d <= 2.0 for d in r["misses_m"]) for r in apart)


def test_the_pigeon_switched_to_the_sweep_model_flies_its_course() -> None:
    """scenarios/pigeon.toml with model = "sweep" and nothing else changed: every gain, L and
    the stops from the bird; it passes its three targets within 2 m, with its speed and body
    in bounds up to the last, and then comes down to the ground under the landing guidance
    (measured: at 7.57 m/s, just over the 7.49 m/s its touchdown allows, so a crash by the
    landing's bounds; the moment-model pigeon lands)."""
    d = tomllib.loads((ROOT / "scenarios/pigeon.toml").read_text())
    d["control"]["model"] = "sweep"
    f = fly(from_dict(d))
    assert f.end in ("landed", "ground")
    assert all(r.reached for r in f.targets), [r.closest_distance for r in f.targets]
    course = f.t <= max(r.closest_time for r in f.targets)
    assert 5.0 <= f.speed[course].min() and f.speed[course].max() <= 25.0
    assert np.degrees(np.abs(f.body_angle - f.climb_angle))[course].max() < 60.0


#: Courses of benchmarks/user_courses.py (their seed at +-25 and +-10 deg, targets as drawn)
#: on which the eagle tumbled before the attitude loop's anti-wind-up, reversal guard and
#: set-point rate limit (docs/model.md, "Sweep model under energy control"): 65 and 15 with the
#: integral wound to its bound (nose-up at 21 m/s, and at 3 m/s), 71 and 74 nose-down into the
#: sweep's reversal at 21 m/s, 172 the +-10 deg blow-up.
TUMBLED = {
    "25-65": [[-45.05, 1.66], [-80.86, 17.12], [-108.94, 28.28]],
    "25-15": [[-55.03, 9.68], [-85.92, 17.88], [-124.23, 18.62], [-157.12, 26.01]],
    "25-71": [[-44.13, 24.1], [-80.86, 35.54], [-109.82, 29.75]],
    "25-74": [[-44.49, 21.74], [-84.75, 37.21], [-127.61, 46.83], [-158.17, 46.07]],
    "10-172": [[-53.14, 16.61], [-84.65, 19.46], [-113.8, 23.06], [-155.85, 19.55]],
}


@pytest.mark.parametrize("course", sorted(TUMBLED))
def test_the_formerly_tumbling_courses_fly_without_a_blow_up(course: str) -> None:
    """Each course flies to its end without a blow-up (fly raises FlightError on one), and
    the set-point it flies never changes faster than the design's set-point rate (energy
    control's steps reached 25 deg in a quarter beat on 25-65)."""
    d = tomllib.loads((ROOT / "scenarios/eagle_sweep.toml").read_text())
    d["control"]["search"] = "energy"
    d["control"].pop("cg_shift_limit")
    d["targets"] = TUMBLED[course]
    scn = from_dict(d)
    f = fly(scn)
    assert f.end != "blow-up"
    assert np.degrees(np.abs(f.body_angle - f.climb_angle)).max() < 90.0
    rate = SA.design(scn).setpoint_rate
    starts = np.flatnonzero(np.diff(f.setpoint) != 0.0) + 1  # the rows where it changes
    assert len(starts) > 10
    t = np.concatenate([[f.t[0]], f.t[starts]])
    sp = np.concatenate([[f.setpoint[0]], f.setpoint[starts]])
    assert (np.abs(np.diff(sp)) <= rate * np.diff(t) + 1e-9).all()


def test_the_sweep_reverses_below_the_reversal_angle(eagle: Scenario) -> None:
    """The table's reversal angle is where the sweep's moment changes sign: 3 deg below it,
    sweeping from the command range's front end to the back stop turns the nose up, 3 deg
    above it down (measured again from the kernel, at two speeds and three efforts)."""
    d = SA.design(eagle)
    tab = SA.trim_sweeps(eagle, d)
    km = SA._packed(eagle, None)
    km.p[K.P_L] = d.cg_shift
    lo, hi = tab.command_low, d.limits[1]
    for v in (d.speed, 1.5 * d.speed):
        for e in (0.0, 0.4, 1.0):
            a = tab.alpha_reverse(v, e)
            assert math.radians(-30.0) < a < 0.0  # a push-over beyond zero lift
            da = math.radians(3.0)
            rows = [(v, a + s, z, e, 0.0) for s in (-da, da) for z in (lo, hi)]
            m = SA._means(km, eagle, rows)[:, 0]
            assert m[1] > m[0], (v, e, math.degrees(a))  # below: back is nose-up
            assert m[3] < m[2], (v, e, math.degrees(a))  # above: back is nose-down


def test_the_integral_does_not_wind_up_on_a_limit(eagle: Scenario) -> None:
    """With the body held far below its set-point the integral drives the sweep forward (nose
    up) to the command range's front end and stops growing there; when the error turns it
    unwinds at once."""
    d = SA.design(eagle)
    dt = eagle.simulation.dt
    loop = SA.AttitudeLoop(eagle, dt)
    sp = d.alpha
    out = []
    for _ in range(40):
        out.append((loop.command(sp, d.speed, 0.0, d.effort, 0.1), loop.integral))
        loop.record(np.full(loop.window, sp - math.radians(10.0)), sp)  # body 10 deg too low
    low = loop.table.command_low
    at_limit = [i for i, (z, _) in enumerate(out) if z == low]
    assert at_limit, "the integral never brought the sweep to its limit"
    held = [integ for _, integ in out[at_limit[0] + 1 :]]
    # One cycle's step may carry the command past the limit; no further one.
    assert max(held) - min(held) < 1e-12
    loop.record(np.full(loop.window, sp + math.radians(10.0)), sp)  # 10 deg too high
    before = loop.integral
    loop.command(sp, d.speed, 0.0, d.effort, 0.1)
    assert loop.integral > before
    assert loop.command(sp, d.speed, 0.0, d.effort, 0.1) > low


def test_the_pitch_floor_leaves_the_damper_its_share(eagle: Scenario) -> None:
    """At each effort's floor the trim sweep plus DAMPER_SHARE of the damper's swing meets the
    back stop (measured again from the kernel at three speeds and the beating efforts), and the
    floor rises with the effort: the beat pitches the nose up, so the more effort, the less the
    sweep can push the nose down."""
    d = SA.design(eagle)
    ts = SA.trim_sweeps(eagle, d)
    tab = SA.held_table(eagle)
    assert tab.alpha_floor is not None
    km = SA._packed(eagle, None)
    km.p[K.P_L] = d.cg_shift
    hi = d.limits[1]
    beating = tab.efforts > 0.0
    for v in (0.9 * d.speed, d.speed, 1.3 * d.speed):
        floor = tab.floor_at(v)
        assert floor is not None
        assert (np.diff(floor[beating]) > 0.0).all(), np.degrees(floor)
        for e, a in zip(tab.efforts[beating], floor[beating], strict=True):
            alpha = float(np.interp(e, tab.efforts, tab.forces(v, tab.weight)[0]))
            z_level = ts.at(v, alpha, float(e))
            need = SA.DAMPER_SHARE * SA.damper_swing(km, eagle, d, [(v, alpha, z_level, e)])[0]
            # the floor is interpolated on the trim table's speeds: within a degree of sweep
            assert ts.at(v, float(a), float(e)) + need == pytest.approx(hi, abs=math.radians(1.5))


def test_energy_control_asks_only_for_what_the_sweep_holds(eagle: Scenario) -> None:
    """Every (angle of attack, effort) the sweep model's table gives energy control lies at or
    above that effort's floor, for normal forces from a push-over to a pull-up and thrusts from
    the brake to more than the beat gives; and the full beat's thrust at speed is less than the
    unlimited table's (the thrust the plan and the envelope count on)."""
    from birdflight.core.energy import trim_table

    tab = SA.energy_control(eagle).table
    raw = trim_table(eagle)
    assert tab.alpha_floor is not None and raw.alpha_floor is None
    w = tab.weight
    for v in (12.0, 14.0, 17.0, 20.0, 23.0):
        floor = tab.floor_at(v)
        assert floor is not None
        for normal in (0.2 * w, 0.6 * w, w, 1.5 * w):
            for thrust in (-40.0, -5.0, 0.0, 5.0, 10.0, 30.0):
                alpha, effort, _ = tab.solve(v, normal, thrust)
                least = float(np.interp(effort, tab.efforts, floor))
                assert alpha >= least - 1e-9, (v, normal, thrust, math.degrees(alpha))
    assert tab.thrust_range(20.0, w)[1] < raw.thrust_range(20.0, w)[1]
    assert tab.thrust_range(20.0, w)[0] == pytest.approx(raw.thrust_range(20.0, w)[0])


#: Courses of benchmarks/user_courses.py at +-25 deg whose first leg, a climb, the eagle passed
#: 11.2, 8.0 and 7.5 m above before the pitch floor (seeds 30, 3 and 9: the body ran 14-30 deg
#: above its set-point at full effort, docs/model.md "Effort and pitch authority").
RAN_AWAY = {
    "25-30": [[-56.6, 36.14], [-82.11, 37.91], [-119.32, 49.03], [-154.07, 37.13]],
    "25-3": [[-46.51, 36.78], [-84.21, 30.81], [-110.78, 37.85], [-140.68, 27.91]],
    "25-9": [[-50.54, 34.22], [-80.63, 34.67], [-112.92, 43.9], [-138.49, 38.15]],
}


@pytest.mark.parametrize("course", sorted(RAN_AWAY))
def test_a_first_climb_no_longer_runs_away_upward(course: str) -> None:
    """With the pitch floor the eagle passes P1 within 2 m (measured 0.7, 0.4 and 0.4 m), its
    speed above 5 m/s and its body within 60 deg of its path up to there."""
    d = tomllib.loads((ROOT / "scenarios/eagle_sweep.toml").read_text())
    d["control"]["search"] = "energy"
    d["control"].pop("cg_shift_limit")
    d["targets"] = RAN_AWAY[course]
    f = fly(from_dict(d))
    p1 = f.targets[0]
    assert p1.closest_distance <= 2.0
    upto = f.t <= p1.closest_time
    assert f.speed[upto].min() >= 5.0
    assert np.degrees(np.abs(f.body_angle - f.climb_angle))[upto].max() < 60.0
