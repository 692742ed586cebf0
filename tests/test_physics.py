"""Physics of the flight core tested against physics: analytic cases, limits, convergence."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.atmosphere import density
from birdflight.core.flight import FlightError, fly, run_segment
from birdflight.core.geometry import body_mass_properties
from birdflight.core.params import Aero, Phase, Scenario
from birdflight.core.tunnel import tunnel

from .conftest import FLAT, NO_AIR, with_
from .scipy_free_roots import brentq

G = 9.81


def test_ballistic_flight_matches_the_parabola() -> None:
    """Without aerodynamic forces the cg follows x = x0 + u t, y = y0 + v t - g t^2 / 2.
    Heun's method integrates a constant acceleration exactly, so the match is to round-off."""
    scn = Scenario(
        aero=NO_AIR,
        simulation={"duration": 3.0, "dt": 0.02},
        initial={"position": (5.0, 100.0), "speed": 12.0, "climb_angle": math.radians(30)},
    )
    f = fly(scn)
    u, v = 12 * math.cos(math.radians(30)), 12 * math.sin(math.radians(30))
    np.testing.assert_allclose(f.x, 5 + u * f.t, atol=1e-6)
    np.testing.assert_allclose(f.y, 100 + v * f.t - 0.5 * G * f.t**2, atol=1e-6)


def _glide_scenario(body_angle: float, cd0: float, duration: float) -> Scenario:
    return Scenario(
        aero=Aero.paper().model_copy(update={"profile_drag": cd0}),
        phases=[Phase(mode="glide", pose=FLAT)],
        control={"model": "handcrafted", "body_angle": [(0.0, body_angle)]},
        initial={"position": (0.0, 1500.0), "speed": 14.0, "climb_angle": -0.1},
        simulation={"duration": duration, "dt": 0.02},
    )


def test_rigid_wing_settles_into_the_analytic_steady_glide() -> None:
    """A flat, rigid wing at a fixed body angle glides at the angle gamma with
    tan(gamma) = Cd0 / CL, CL = sigma (vartheta + gamma - alpha0), and at the speed where
    1/2 rho V^2 S sqrt(CL^2 + Cd0^2) = W (alpha = vartheta - nu = vartheta + gamma)."""
    theta, cd0 = math.radians(2.0), 0.08
    scn = _glide_scenario(theta, cd0, 150.0)
    f = fly(scn)
    sigma, a0, area = scn.lift_slope, scn.aero.zero_lift_angle, scn.wing.area
    gamma = brentq(lambda g: math.tan(g) - cd0 / (sigma * (theta + g - a0)), 1e-6, 1.2)
    cl = sigma * (theta + gamma - a0)
    last = f.t > f.t[-1] - 10.0
    rho = density(f.y[last].mean(), 1.23, 300.0, 1.235, 287.05, G)
    v_expect = math.sqrt(2 * scn.bird.mass * G / (rho * area * math.hypot(cl, cd0)))
    glide = -np.arctan2(f.vy[last], f.vx[last])
    assert f.speed[last].mean() == pytest.approx(v_expect, rel=3e-3)
    assert glide.mean() == pytest.approx(gamma, rel=3e-3)
    assert np.ptp(f.speed[last]) < 0.02 * v_expect  # settled: the phugoid has died out


def test_halving_dt_converges_at_second_order(handcrafted: Scenario) -> None:
    """Positions over the whole hand-crafted flight: the change from dt to dt/2 is under 0.25 m
    (about 0.1 % of the 200 m flown), and shrinks by about 4 from dt/2 to dt/4 (Heun, 2nd order)."""
    runs = [fly(with_(handcrafted, simulation={"dt": dt})) for dt in (0.02, 0.01, 0.005)]

    def gap(a, b):  # compare at the coarse run's times
        k = round(a.scenario.simulation.dt / b.scenario.simulation.dt)
        return max(np.max(np.abs(a.x - b.x[::k])), np.max(np.abs(a.y - b.y[::k])))

    d1, d2 = gap(runs[0], runs[1]), gap(runs[1], runs[2])
    assert d1 < 0.25, d1
    assert 2.5 < d1 / d2 < 6.0, (d1, d2)


def test_flapping_without_twist_or_drag_gives_positive_mean_thrust() -> None:
    scn = Scenario(
        aero=Aero.paper().model_copy(update={"profile_drag": 0.0}),
        beat={
            "twist_secondaries_down": 0,
            "twist_secondaries_up": 0,
            "twist_primaries_down": 0,
            "twist_primaries_up": 0,
        },
    )
    res = tunnel(scn, speed=10.0, body_angle=0.0, cycles=3)
    assert res.means()["thrust_N"] > 1.0
    # and with the wing held still the same bird has no thrust at all (no drag, no beat)
    still = tunnel(scn.model_copy(update={"phases": [Phase(mode="glide")]}), 10.0, 0.0)
    assert abs(still.means()["thrust_N"]) < 1e-9


def test_eagle_rises_on_the_downstroke_and_sinks_on_the_upstroke(handcrafted: Scenario) -> None:
    f = fly(handcrafted)
    flapping = f.diag(K.D_FLAP) > 0.99
    ay, stroke = f.diag(K.D_AY), f.diag(K.D_STROKE)
    down = ay[flapping & (stroke == 1)].mean()
    up = ay[flapping & (stroke == 2)].mean()
    assert down > 0 > up, (down, up)


def test_kernel_agrees_with_jit_disabled() -> None:
    code = (
        "import numpy as np, sys;"
        "from birdflight.scenario import load;"
        "from birdflight.core.flight import fly;"
        "s = load(sys.argv[1]);"
        "s = s.model_copy(update={'simulation': s.simulation.model_copy(update={'duration': 0.6})});"
        "np.save(sys.argv[2], fly(s).rec)"
    )
    from .conftest import SCENARIOS

    out = {}
    for jit in ("0", "1"):
        path = f"/tmp/birdflight-jit{jit}-{os.getpid()}.npy"
        env = {**os.environ, "NUMBA_DISABLE_JIT": jit}
        subprocess.run(
            [sys.executable, "-c", code, str(SCENARIOS / "eagle_handcrafted.toml"), path],
            check=True,
            env=env,
        )
        out[jit] = np.load(path)
        os.unlink(path)
    np.testing.assert_allclose(out["0"], out["1"], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", ["eagle_handcrafted.toml", "eagle_sweep.toml"])
@pytest.mark.parametrize("n", [3, K.PARALLEL_MIN_BIRDS + 2])
def test_batch_of_birds_equals_birds_run_one_by_one(name: str, n: int) -> None:
    """Bit for bit, serial and parallel batches alike; in the sweep model each bird has its
    own set-point and so its own wing."""
    from birdflight.scenario import load

    from .conftest import SCENARIOS

    scn = load(SCENARIOS / name)
    km = packing.pack(scn)
    states = K.initial_state(scn, n)
    states[:, K.S_VX] = scn.initial.heading * np.linspace(9.0, 13.0, n)
    setpoints = np.linspace(0.0, 0.5, n)
    batch = states.copy()
    rec_b, _, _ = run_segment(km, batch, setpoints, 0, 0.02, 100)
    for i in range(n):
        one = states[i : i + 1].copy()
        rec_1, _, _ = run_segment(km, one, setpoints[i : i + 1], 0, 0.02, 100)
        np.testing.assert_array_equal(rec_1[0], rec_b[i])


def test_a_step_index_given_as_a_float_is_passed_on_as_an_int() -> None:
    """``run_segment``'s i0 reaches the compiled kernel as an int whatever its Python type, so
    a caller's 0.0 does not make Numba compile the whole kernel a second time; a fraction of a
    step is refused."""
    from birdflight.scenario import load

    from .conftest import SCENARIOS

    scn = load(SCENARIOS / "eagle_handcrafted.toml")
    km = packing.pack(scn)
    rec_f, _, _ = run_segment(km, K.initial_state(scn), np.zeros(1), np.float64(3.0), 0.02, 5)
    rec_i, _, _ = run_segment(km, K.initial_state(scn), np.zeros(1), 3, 0.02, 5)
    np.testing.assert_array_equal(rec_f, rec_i)
    from numba import types

    for sig in K.simulate_serial.signatures:
        assert sig[11] == types.int64, sig  # i0, after the kernel's 7 packs and 4 arrays
    with pytest.raises(ValueError, match="i0 must be a step index"):
        run_segment(km, K.initial_state(scn), np.zeros(1), 2.5, 0.02, 5)


def test_body_mass_properties_match_monte_carlo() -> None:
    """Centre of mass and pitch inertia of the four body quarter-ellipsoids plus the head, two
    ways: the closed form used by the core, and Monte-Carlo integration of uniform density."""
    rng = np.random.default_rng(1)
    front, rear, top, bottom, width = 0.16, 0.24, 0.075, 0.095, 0.09
    hl, hh, hx, hy = 0.06, 0.045, 0.24, 0.03
    mb, mh = 4.7, 0.4
    n = 2_000_000
    p = rng.uniform(-1, 1, (n, 3))
    p = p[np.sum(p**2, axis=1) <= 1]
    body = p * [1, 1, width]
    body[:, 0] *= np.where(body[:, 0] > 0, front, rear)
    body[:, 1] *= np.where(body[:, 1] > 0, top, bottom)
    # Non-uniform scaling of a uniform ball: weight each point by its quarter's volume density.
    wq = np.where(p[:, 0] > 0, front, rear) * np.where(p[:, 1] > 0, top, bottom)
    head = p * [hl, hh, hh] + [hx, hy, 0]
    wb = mb * wq / wq.sum()
    wh = np.full(len(head), mh / len(head))
    pts = np.vstack([body, head])
    w = np.concatenate([wb, wh])
    xc, yc = np.average(pts[:, 0], weights=w), np.average(pts[:, 1], weights=w)
    inertia = np.sum(w * ((pts[:, 0] - xc) ** 2 + (pts[:, 1] - yc) ** 2))
    x, y, i = body_mass_properties(front, rear, top, bottom, hl, hh, hx, hy, mb, mh)
    assert x == pytest.approx(xc, abs=5e-4)
    assert y == pytest.approx(yc, abs=5e-4)
    assert i == pytest.approx(inertia, rel=5e-3)


def test_atmosphere_is_hydrostatic_and_polytropic() -> None:
    """p = p0 (rho/rho0)^n with p0 = rho0 R T0, and dp/dh = -rho g."""
    rho0, t0, n, r = 1.23, 300.0, 1.235, 287.05
    assert density(0.0, rho0, t0, n, r, G) == pytest.approx(rho0)
    p0 = rho0 * r * t0
    for h in (0.0, 500.0, 3000.0):
        dh = 0.5
        p = lambda z: p0 * (density(z, rho0, t0, n, r, G) / rho0) ** n  # noqa: E731
        dpdh = (p(h + dh) - p(h - dh)) / (2 * dh)
        assert dpdh == pytest.approx(-density(h, rho0, t0, n, r, G) * G, rel=1e-6)


def test_blow_up_names_time_and_state() -> None:
    """A far too light bird with the eagle's wings is flung to runaway speeds."""
    scn = Scenario(bird={"mass": 0.05}, simulation={"duration": 5.0})
    with pytest.raises(
        FlightError, match=r"blew up at t = [0-9.]+ s: .*x = .* m, y = .* vx = .* body angle"
    ):
        fly(scn)


def _probe(scn: Scenario, states: np.ndarray, times: np.ndarray | None = None) -> np.ndarray:
    """The kernel's diagnostics (forces, moments) at each of ``states`` (n, N_STATE), no stepping."""
    km = packing.pack(scn)
    n = len(states)
    out = np.zeros((n, K.N_DIAG))
    t = np.zeros(n) if times is None else times
    K.evaluate(*km, states.copy(), t, np.zeros(n), out)  # the kernel's argument order
    return out


def _level(v: float, body_angle: float, rate: float = 0.0) -> np.ndarray:
    st = np.zeros((1, K.N_STATE))
    st[0, K.S_VX], st[0, K.S_TH], st[0, K.S_DTH] = v, body_angle, rate
    return st


def _held_flat(aero: Aero) -> Scenario:
    """A flat rigid wing held still, the body turned by the moment servo (so the state's body
    angle is the one the forces see)."""
    return Scenario(aero=aero, phases=[Phase(mode="glide", pose=FLAT)], control={"model": "moment"})


@pytest.mark.parametrize("deg", [2.0, 6.0, 25.0])
def test_paper_aero_is_linear_lift_and_profile_drag_only(deg: float) -> None:
    """With Aero.paper() a flat, rigid wing in level flight at body angle vartheta has every
    section at alpha = vartheta, so (Eqs 7-8 with V_beta = 0) the normal force is
    q S sigma (vartheta - alpha0) and the thrust -q S Cd0: their ratio is -Cd0 / (sigma (vartheta -
    alpha0)), at any angle (no stall).  The default additions change exactly what each adds:
    induced drag q S C_L^2 / (pi e AR), body drag q C_D A_front, and above C_L,max the lift is
    capped (25 deg: C_L = 2.4 on the linear slope)."""
    v, th = 15.0, math.radians(deg)
    paper = _held_flat(Aero.paper())
    default = _held_flat(Aero())
    p, d = _probe(paper, _level(v, th))[0], _probe(default, _level(v, th))[0]
    a, area = paper.aero, paper.wing.area
    sigma, cd0, q = paper.lift_slope, a.profile_drag, 0.5 * 1.23 * v * v
    cl = sigma * (th - a.zero_lift_angle)
    assert p[K.D_NORMAL] == pytest.approx(q * area * cl, rel=1e-9)
    assert p[K.D_THRUST] == pytest.approx(-q * area * cd0, rel=1e-9)
    assert p[K.D_THRUST] / p[K.D_NORMAL] == pytest.approx(-cd0 / cl, rel=1e-9)
    # the defaults, by hand from the scenario's own numbers
    da = default.aero
    cl_d = min(cl, da.max_lift_coefficient)
    body = default.bird.body
    front = math.pi * body.half_width * (body.top + body.bottom) / 2  # the frontal ellipse
    induced = q * area * cl_d**2 / (math.pi * da.span_efficiency * default.aspect_ratio)
    drag_body = q * da.body_drag_coefficient * front
    assert d[K.D_NORMAL] == pytest.approx(q * area * cl_d, rel=1e-9)
    assert d[K.D_THRUST] == pytest.approx(-q * area * cd0 - induced - drag_body, rel=1e-9)
    assert (cl > da.max_lift_coefficient) == (deg == 25.0)


#: Tail dimensions nothing like the default ones (which a tail-off bird must ignore).
ODD_TAIL = {
    "length": 1.5,
    "span": 2.5,
    "root_gap": 0.7,
    "incidence": math.radians(30),
    "profile_drag": 1.5,
    "max_angle": math.radians(5),
    "downwash_gradient": 0.5,
}


def _sweep_bird(tail: dict, phases: list[Phase] | None = None) -> Scenario:
    return Scenario(
        bird={"tail": tail},
        phases=phases or [Phase(mode="flap")],
        control={"model": "sweep", "search": "closest", "cg_shift_limit": 0.2},
        simulation={"duration": 1.5},
        initial={"speed": 15.0, "position": (0.0, 100.0)},
    )


def test_tail_switched_off_leaves_every_force_and_the_flight_bit_for_bit() -> None:
    """The tail is an addition, off by default.  Off, its dimensions must not matter: a bird
    with an absurd tail switched off has exactly the forces, moments and flight of the default
    bird (no tail), at states spread over a wingbeat with pitch rates and sweep controls."""
    assert not Scenario().bird.tail.enabled
    plain = _sweep_bird({})
    odd = _sweep_bird({**ODD_TAIL, "enabled": False})
    rng = np.random.default_rng(7)
    n = 24
    st = np.zeros((n, K.N_STATE))
    st[:, K.S_VX] = rng.uniform(8.0, 22.0, n)
    st[:, K.S_VY] = rng.uniform(-3.0, 3.0, n)
    st[:, K.S_TH] = rng.uniform(-0.3, 0.4, n)
    st[:, K.S_DTH] = rng.uniform(-1.0, 1.0, n)
    st[:, K.S_ZC] = rng.uniform(0.0, 0.5, n)
    times = rng.uniform(0.0, 1.0, n)
    np.testing.assert_array_equal(_probe(odd, st, times), _probe(plain, st, times))
    np.testing.assert_array_equal(fly(odd).rec, fly(plain).rec)


def test_tail_switched_on_adds_its_lift_and_a_nose_down_moment() -> None:
    """Switched on, at a positive angle of attack (level flight, body 5 deg up, no pitch rate)
    the tail adds exactly its slender-wing lift (pi/4) rho V^2 b^2 alpha to the normal force,
    its profile and induced drag to the thrust, and a nose-down moment of that lift times its
    arm behind the cg: for the golden-eagle tail at 15 m/s about 2.6 N of lift on a 0.43 m arm,
    1.1 N m nose down, not a rounding-level change.  Nothing else changes.  (Wing held in the glide,
    so the moment is taken about the cg itself, Eq. 14's shift being scaled by the flap weight.)"""
    v, th = 15.0, math.radians(5.0)
    glide = [Phase(mode="glide")]
    off = _probe(_sweep_bird({}, glide), _level(v, th))[0]
    scn = _sweep_bird({"enabled": True}, glide)
    on = _probe(scn, _level(v, th))[0]
    tail = scn.bird.tail
    q = 0.5 * 1.23 * v * v
    lift = q * (math.pi / 2) * tail.span**2 * th
    drag = q * tail.profile_drag * tail.area + lift * th / 2
    assert on[K.D_NORMAL] - off[K.D_NORMAL] == pytest.approx(lift, rel=1e-6)
    assert on[K.D_THRUST] - off[K.D_THRUST] == pytest.approx(-drag, rel=1e-6)
    # centre of lift 2/3 of the tail's root chord behind its apex, behind the body's rear tip
    arm = scn.bird.body.rear + tail.root_gap + 2 * tail.length / 3 + on[K.D_XCG]
    moment = on[K.D_MOMENT] - off[K.D_MOMENT]
    assert moment == pytest.approx(on[K.D_TAIL_MOMENT], rel=1e-12)
    assert moment < -0.5  # nose down, and physically sized (1.1 N m here)
    # lift times the arm, to within the arm's small vertical offset turned by the body angle
    assert moment == pytest.approx(-lift * arm * math.cos(th), rel=2e-2)
    assert off[K.D_TAIL_MOMENT] == 0.0
    for i in (K.D_XCG, K.D_YCG, K.D_INERTIA, K.D_AIRSPEED, K.D_CLIMB):
        assert on[i] == off[i]


def test_steady_wind_shifts_the_ground_path_not_the_airspeed() -> None:
    """In a steady horizontal wind the glide relative to the air is unchanged: the same
    airspeed and air-relative glide angle, the ground velocity shifted by the wind."""
    theta, cd0 = math.radians(2.0), 0.08
    calm = fly(_glide_scenario(theta, cd0, 150.0))
    base = _glide_scenario(theta, cd0, 150.0)
    windy = fly(Scenario.model_validate({**base.model_dump(), "wind": {"velocity": (-4.0, 0.0)}}))
    last = calm.t > calm.t[-1] - 10.0
    air_calm = calm.diag(K.D_AIRSPEED)[last].mean()
    air_windy = windy.diag(K.D_AIRSPEED)[last].mean()
    assert air_windy == pytest.approx(air_calm, rel=2e-3)
    assert windy.diag(K.D_CLIMB)[last].mean() == pytest.approx(
        calm.diag(K.D_CLIMB)[last].mean(), abs=2e-3
    )
    assert (windy.vx[last].mean() - calm.vx[last].mean()) == pytest.approx(-4.0, abs=0.05)


def test_turbulence_has_the_requested_rms() -> None:
    scn = Scenario(
        wind={
            "turbulence_intensity": 1.5,
            "turbulence_length": 30.0,
            "turbulence_modes": 64,
            "seed": 3,
        }
    )
    km = K.pack_given(scn)
    # frozen turbulence sampled through the kernel's wind function along 20 km of X (the old
    # test's 2000 s at the initial 10 m/s)
    x = np.linspace(0.0, 20_000.0, 400_001)
    n = len(x)
    out = np.zeros((n, 3))
    K.wind_samples(km.p, km.turbulence, x, np.full(n, 20.0), np.zeros(n), np.zeros(n), out)
    u = out[:, 0]
    assert np.sqrt(np.mean(u**2)) == pytest.approx(1.5, rel=0.05)
    # and it really reaches the bird: the same flight differs with and without it
    calm = fly(Scenario(simulation={"duration": 2.0}))
    gusty = fly(Scenario(simulation={"duration": 2.0}, wind={"turbulence_intensity": 1.5}))
    assert np.max(np.abs(calm.y - gusty.y)) > 0.01


def _tail_probe(v: float, body_angle: float, rates: np.ndarray) -> tuple[Scenario, np.ndarray]:
    """The tail's pitching moment of a gliding bird with a flat, rigid wing held at
    ``body_angle`` on a level path, at the pitch ``rates``; moment taken about the true cg
    (L = 0), tail profile drag off so only its lift acts."""
    scn = Scenario(
        bird={"tail": {"enabled": True, "profile_drag": 0.0}},
        phases=[Phase(mode="glide", pose=FLAT)],
        control={"model": "sweep", "search": "closest", "cg_shift_limit": 0.0},
    )
    km = packing.pack(scn)
    n = len(rates)
    st = np.zeros((n, K.N_STATE))
    st[:, K.S_VX] = v
    st[:, K.S_TH] = body_angle
    st[:, K.S_DTH] = rates
    st[:, K.S_ZC] = 0.0
    out = np.zeros((n, K.N_DIAG))
    K.evaluate(
        *km,  # p, beat, stations, phases, keys, turbulence, shoulder: the kernel's order
        st,
        np.zeros(n),
        np.zeros(n),
        out,
    )
    return scn, out


def test_tail_pitch_damping_and_stiffness_match_slender_wing_theory() -> None:
    """Finite differences of the kernel's tail moment against the analytic derivatives of a
    tail with lift (pi/4) rho V^2 b^2 alpha_t, alpha_t = (vartheta - nu) - q l_t / V at an arm
    l_t (negative: behind the cg): M_q = -1/2 rho V S_t a_t l_t^2 and
    M_alpha = 1/2 rho V^2 S_t a_t l_t, with S_t a_t = pi b^2 / 2 (Thomas 1993)."""
    v, dq = 15.0, 1e-3
    scn, out = _tail_probe(v, 0.0, np.array([-dq, dq]))
    tail = scn.bird.tail
    arm = -(scn.bird.body.rear + tail.root_gap + 2 * tail.length / 3) - out[0, K.D_XCG]
    sa = math.pi * tail.span**2 / 2
    m_q = (out[1, K.D_TAIL_MOMENT] - out[0, K.D_TAIL_MOMENT]) / (2 * dq)
    assert m_q == pytest.approx(-0.5 * 1.23 * v * sa * arm**2, rel=2e-3)
    da = 1e-3
    _, up = _tail_probe(v, da, np.zeros(1))
    _, dn = _tail_probe(v, -da, np.zeros(1))
    m_a = (up[0, K.D_TAIL_MOMENT] - dn[0, K.D_TAIL_MOMENT]) / (2 * da)
    # The body angle also turns the arm's vertical offset (the cg lies slightly above the tail
    # line), which changes the moment by well under 1 %.
    assert m_a == pytest.approx(0.5 * 1.23 * v * v * sa * arm, rel=1e-2)
    assert m_q < 0 and m_a < 0  # damping and static stability


def test_sweep_joint_stops_hold_the_controlled_sweep() -> None:
    """With stops at [0, 30] deg the controlled sweep never leaves them even when the PD servo
    (lightly damped, Eq. 13) is driven to a setpoint far outside."""
    lo, hi = 0.0, math.radians(30)
    scn = Scenario(
        control={
            "model": "sweep",
            "search": "closest",
            "cg_shift_limit": 0.1,
            "sweep_limits": (lo, hi),
        },
        bird={"tail": {"enabled": True}},
        initial={"speed": 16.0, "position": (0.0, 100.0)},
        phases=[Phase(mode="glide")],
    )
    km = packing.pack(scn)
    st = K.initial_state(scn)
    rec, status, _ = run_segment(km, st, np.array([math.radians(80)]), 0, 0.02, 100)
    zc = rec[0, :, 1 + K.S_ZC]
    assert zc.max() <= hi + 1e-12 and zc.min() >= lo - 1e-12
    assert zc.max() == pytest.approx(hi)  # it did reach the stop


def test_min_altitude_ends_the_flight_at_the_first_step_below_it(handcrafted: Scenario) -> None:
    scn = with_(handcrafted, simulation={"min_altitude": 16.0})
    f = fly(scn)
    assert f.y[-1] < 16.0 and np.all(f.y[:-1] >= 16.0)
    assert f.duration < handcrafted.simulation.duration
    with_progress = fly(scn, progress=lambda _t: None)  # chunked runs end at the same step
    np.testing.assert_allclose(with_progress.rec, f.rec, rtol=1e-9, atol=1e-9)


def test_handcrafted_flight_reports_closest_approach_to_its_targets(handcrafted: Scenario) -> None:
    f0 = fly(handcrafted)
    on_path = (float(f0.x[300]), float(f0.y[300]) + 1.0)  # 1 m above the path at t = 6 s
    off_path = (50.0, 80.0)
    f = fly(handcrafted.model_copy(update={"targets": [on_path, off_path]}))
    near, far = f.targets
    assert (
        near.reached and near.closest_distance <= 1.0 + 1e-9 and abs(near.closest_time - 6.0) < 0.5
    )
    assert not far.reached and far.cause is not None
    # the distances themselves against the closed form: test_targeting, flight in vacuum
