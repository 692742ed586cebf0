"""The unsteady modified strip theory (docs/model.md, O7) against analytic aerodynamics.

A single section is flown in plunge, in pitch and through a step with the kernel's own section
functions, composed in the kernel's order (three-quarter-chord angle, lag states by
exponential integration at the step's end, loads, and the added mass as the step's change of
the air's impulse), and compared with Theodorsen's lift, Garrick's thrust and power, and
Wagner's indicial lift (exact functions from ``tests/theodorsen.py``).  Whole-bird checks fly
the kernel itself: the steady limit against lifting-line theory, convergence as dt halves.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from birdflight.core import aero as A
from tests.conftest import FLAT
from tests.theodorsen import theodorsen, wagner

RHO, U, CHORD = 1.2, 10.0, 0.3
B = CHORD / 2


def march_section(kin, omega, cycles_settle, cycles, steps=200, **kw):
    """Fly one section through ``kin(t) -> (v_beta, v_chord, chord_angle, pitch_rate)``;
    returns (t, normal, thrust, power) per unit span over the last ``cycles`` cycles."""
    p = dict(
        lift_slope=2 * math.pi, zero_lift=0.0, cd0=0.0, stall=False, cl_max=9.0,
        induced=0.0, eta=1.0, cdcf=1.98, ar=1e9,
    )  # fmt: skip
    p.update(kw)
    a1, b1, a2, b2, a3, b3 = A.lag_coefficients(p["ar"])
    dt = 2 * math.pi / omega / steps
    n = (cycles_settle + cycles) * steps

    def stage(t):
        vb, vc, th, q = kin(t)
        a34, rate, _ = A.three_quarter_chord(math.cos(th), math.sin(th), CHORD, q, vb, vc)
        return vb, vc, th, q, a34, rate

    st = stage(0.0)
    y = [st[4]] * 3  # steady start
    out = np.zeros((n, 4))
    for i in range(n):
        vb, vc, th, q, a34, rate = st
        a_lag = A.lagged_angle(a34, y[0], y[1], y[2], a1, a2, a3)
        nn, mu, _ = A.unsteady_loads(
            RHO, CHORD, vb, vc, math.cos(th), math.sin(th), a_lag, q, p["lift_slope"],
            p["zero_lift"], p["cd0"],
            p["stall"], p["cl_max"], p["induced"], p["eta"], p["cdcf"],
        )  # fmt: skip
        i1 = A.added_mass_impulse(RHO, CHORD, vb, vc, th, q)
        st2 = stage((i + 1) * dt)
        r_mid = 0.5 * (rate + st2[5])
        y = [A.lag_update(y[k], a34, st2[4], bk * r_mid, dt) for k, bk in enumerate((b1, b2, b3))]
        i2 = A.added_mass_impulse(RHO, CHORD, st2[0], st2[1], st2[2], st2[3])
        normal = nn + (i1[1] - i2[1]) / dt
        thrust = mu + (i1[0] - i2[0]) / dt
        out[i] = i * dt, normal, thrust, -(nn * vb)  # power into the air (plunge: v_zeta = 0)
        st = st2
    keep = out[cycles_settle * steps :]
    return keep[:, 0], keep[:, 1], keep[:, 2], keep[:, 3]


def harmonic(t, x, omega):
    """Complex amplitude of x's e^(i omega t) component over whole cycles."""
    return 2 * np.mean(x * np.exp(-1j * omega * t))


def settle_cycles(k):
    """Cycles for the slowest lag (b1 = 0.03 a semichord) to fade: 400 semichords travelled."""
    return int(math.ceil(400 * k / (2 * math.pi))) + 2


KS = [0.05, 0.1, 0.2, 0.4, 0.7, 1.0]


def test_theodorsen_helper_reproduces_his_table():
    # Theodorsen's function as tabulated (e.g. Bisplinghoff, Ashley & Halfman 1955, Table 5-1).
    c = theodorsen(np.array([0.1, 0.5, 1.0]))
    assert c.real == pytest.approx([0.8319, 0.5979, 0.5394], abs=2e-4)
    assert c.imag == pytest.approx([-0.1723, -0.1507, -0.1003], abs=2e-4)
    assert wagner(np.array([0.0]))[0] == pytest.approx(0.5, abs=1e-3)


def test_fitted_lag_beats_jones_and_meets_theodorsen_within_1_5_percent():
    k = np.geomspace(0.01, 3.0, 60)
    exact = theodorsen(k)

    def c_of(amps, rates):
        return 1 - sum(a * 1j * k / (1j * k + b) for a, b in zip(amps, rates, strict=True))

    fit = c_of(A.LAG_A, A.LAG_B)
    jones = c_of((0.165, 0.335), (0.0455, 0.3))
    err_fit = np.abs(fit - exact) / np.abs(exact)
    err_jones = np.abs(jones - exact) / np.abs(exact)
    assert err_fit.max() < 0.015
    assert err_jones.max() > 0.02  # the reason for the fit
    assert sum(A.LAG_A) == pytest.approx(0.5)  # phi(0) = 1/2


@pytest.mark.parametrize("k", KS)
def test_plunge_lift_and_thrust_match_theodorsen_and_garrick(k):
    omega = k * U / B
    h0 = 0.03 * B / k  # plunge velocity amplitude 0.03 U: small angles, linear theory
    t, normal, thrust, power = march_section(
        lambda t: (h0 * omega * math.cos(omega * t), U, 0.0, 0.0), omega, settle_cycles(k), 2
    )
    c = theodorsen(k)
    # h = h0 sin(omega t) = Im(h0 e^(i omega t)): complex amplitude -i h0 for the e^(i w t) part.
    h_hat = -1j * h0
    lift_th = (
        math.pi * RHO * B**2 * omega**2 * h_hat - 2j * math.pi * RHO * U * B * omega * c * h_hat
    )
    lift = harmonic(t, normal, omega)
    assert abs(lift - lift_th) / abs(lift_th) < 0.03
    thrust_garrick = math.pi * RHO * B * omega**2 * h0**2 * abs(c) ** 2  # Garrick 1936
    assert thrust.mean() == pytest.approx(thrust_garrick, rel=0.03)
    power_garrick = math.pi * RHO * B * omega**2 * h0**2 * U * c.real
    assert power.mean() == pytest.approx(power_garrick, rel=0.03)
    # The energy balance: what the wing puts into the air is the thrust's power and the wake's
    # kinetic energy, pi rho b w^2 h0^2 U (F - F^2 - G^2) in Garrick's theory; it closes to 1 %
    # of the power put in (measured 0.1-0.6 %).
    wake = power.mean() - thrust.mean() * U
    assert abs(wake - (power_garrick - thrust_garrick * U)) < 0.01 * power_garrick


@pytest.mark.parametrize("k", KS)
def test_pitch_about_quarter_chord_lift_matches_theodorsen(k):
    omega = k * U / B
    th0 = math.radians(1.0)
    t, normal, _, _ = march_section(
        lambda t: (0.0, U, th0 * math.sin(omega * t), th0 * omega * math.cos(omega * t)),
        omega,
        settle_cycles(k),
        2,
    )
    c = theodorsen(k)
    a_hat = -1j * th0
    iw = 1j * omega
    lift_th = math.pi * RHO * B**2 * (U * iw + 0.5 * B * iw**2) * a_hat + (
        2 * math.pi * RHO * U * B * c * (U + B * iw) * a_hat
    )
    lift = harmonic(t, normal, omega)
    assert abs(lift - lift_th) / abs(lift_th) < 0.03


def test_step_response_follows_wagner():
    a0 = 0.01
    a1, b1, a2, b2, a3, b3 = A.lag_coefficients(1e9)
    s = np.linspace(0.0, 60.0, 601)
    dt_s = s[1] - s[0]
    y = np.zeros(3)
    phi = []
    for _ in s:
        phi.append(A.lagged_angle(a0, y[0], y[1], y[2], a1, a2, a3) / a0)
        y = np.array([A.lag_update(y[q], a0, a0, b, dt_s) for q, b in enumerate((b1, b2, b3))])
    exact = wagner(s)
    assert np.max(np.abs(np.array(phi) - exact)) < 0.015


def test_lag_update_is_second_order_and_stable_at_any_step():
    # dy/dt = r (alpha(t) - y) with alpha = sin t and r varying: halving dt quarters the error.
    def run(n, rate_scale=1.0):
        dt = 10.0 / n
        y = 0.0
        for i in range(n):
            t0, t1 = i * dt, (i + 1) * dt
            r = rate_scale * 0.5 * ((2 + math.cos(t0)) + (2 + math.cos(t1)))
            y = A.lag_update(y, math.sin(t0), math.sin(t1), r, dt)
        return y

    ref = run(64000)
    errs = [abs(run(n) - ref) for n in (100, 200, 400, 800)]
    ratios = [errs[i] / errs[i + 1] for i in range(3)]
    assert all(3.3 < r < 4.7 for r in ratios), ratios
    # A rate far beyond 2/dt (where explicit Euler or Heun blow up) stays bounded.
    assert abs(run(10, rate_scale=1e4)) <= 1.0 + 1e-9


def test_quasi_steady_limit_without_lag_is_the_papers_section():
    # With the lag switched off (A_i = 0), full suction and no pitch rate, the attached
    # resultant lies normal to the inflow: lift sigma (alpha - alpha0), drag Cd0 along the flow.
    vb, vc, twist = 1.3, 9.0, math.radians(6.0)
    alpha = A.angle_of_attack(twist, 0.0, vb, vc)
    sigma, a0, cd0 = 4.5, math.radians(-4.0), 0.02
    n_u, mu_u, _ = A.unsteady_loads(
        RHO, CHORD, vb, vc, math.cos(twist), math.sin(twist), alpha, 0.0, sigma, a0, cd0, False,
        9.0, 0.0, 1.0, 1.98,
    )  # fmt: skip
    cl, cd = A.section_coefficients(alpha, sigma, a0, cd0, False, 9.0, 0.0)
    n_q, mu_q = A.section_loads(RHO, CHORD, vb, vc, cl, cd)
    # Equal to second order in the angles (the suction is the small-angle C_n alpha).
    assert n_u == pytest.approx(n_q, rel=0.02)
    assert mu_u == pytest.approx(mu_q, rel=0.06, abs=0.02 * abs(n_q))


def test_separated_flow_past_stall_is_the_flat_plates_normal_force():
    alpha = math.radians(40.0)
    n, mu, cn = A.unsteady_loads(
        RHO, CHORD, 0.0, U, math.cos(alpha), math.sin(alpha), alpha, 0.0, 2 * math.pi, 0.0, 0.0,
        True, 1.2, 0.0, 1.0, 1.98,
    )  # fmt: skip
    assert cn == pytest.approx(1.98 * math.sin(alpha))
    # Normal to the plate: its resultant has no chordwise part (no suction when separated).
    q = 0.5 * RHO * U**2 * CHORD
    assert n == pytest.approx(q * cn * math.cos(alpha))
    assert mu == pytest.approx(-q * cn * math.sin(alpha))


def _loads(alpha, alpha_lag, stall=True, cd0=0.02):
    """A section's (n, mu, q) at Eq. 9 angle ``alpha``, the flight path along the chord
    direction of zero angle: the air meets the chord at ``alpha`` (the inflow from behind
    past 90 deg), lagged angle ``alpha_lag``."""
    vb, vc = -U * math.sin(alpha), U * math.cos(alpha)  # chord angle 0: alpha = -atan2(vb, vc)
    n, mu, _ = A.unsteady_loads(
        RHO, CHORD, vb, vc, 1.0, 0.0, alpha_lag, 0.0, 4.75, math.radians(-4.0), cd0, stall, 1.2,
        0.05, 1.0, 1.98,
    )  # fmt: skip
    return n, mu, 0.5 * RHO * U**2 * CHORD


@pytest.mark.parametrize("stall", [True, False])
@pytest.mark.parametrize("deg", [95.0, 120.0, 179.0, -100.0, -150.0])
def test_reversed_flow_is_the_flat_plates_separated_force(stall, deg):
    # The air meets the chord from behind: whatever the lag states and the stall switch, no
    # circulation and no suction, C_dcf sin(alpha) normal to the chord and the profile drag
    # along it toward the leading edge (the way the air runs).
    alpha = math.radians(deg)
    n, mu, q = _loads(alpha, alpha_lag=math.radians(8.0), stall=stall)
    assert n == pytest.approx(q * 1.98 * math.sin(alpha), rel=1e-12)  # chord angle 0: n = N
    assert mu == pytest.approx(q * 0.02, rel=1e-12)  # T forward along the chord
    # The lag states' input there is the zero-lift angle: no circulation to follow.
    assert A.lag_input(alpha, 0.3, -0.07) == -0.07
    assert A.lag_input(math.radians(89.0), 0.3, -0.07) == 0.3


def test_lag_input_from_the_inflow_along_the_chord_is_lag_input():
    # The kernels tell reversed flow from U cos alpha (the inflow along the chord) instead of
    # Eq. 9's angle: the same decision at every chord angle and inflow direction but within
    # round-off of exactly 90 deg, where the two may round to either side.
    rng = np.random.default_rng(7)
    decided = 0
    for _ in range(20000):
        chord_angle = rng.uniform(-2.0, 2.0)  # twist + vartheta - nu
        speed = 10.0 ** rng.uniform(-3.0, 1.5)
        phi = rng.uniform(-math.pi, math.pi)
        vb, vc = speed * math.sin(phi), speed * math.cos(phi)
        alpha = chord_angle - math.atan2(vb, vc)  # Eq. 9
        c_, s_ = math.cos(chord_angle), math.sin(chord_angle)
        along = c_ * vc + s_ * vb
        if abs(abs(alpha) - 0.5 * math.pi) < 1e-12 or abs(abs(alpha) - 1.5 * math.pi) < 1e-12:
            continue
        u = math.hypot(vb, vc)
        assert A.lag_input_along(along, u, 0.3, -0.07) == A.lag_input(alpha, 0.3, -0.07)
        decided += 1
    assert decided > 19900
    # No inflow: the angle handed in (Eq. 9's, from three_quarter_chord) decides, as before.
    assert A.lag_input_along(0.0, 0.0, math.radians(120.0), -0.07) == -0.07
    assert A.lag_input_along(0.0, 0.0, math.radians(30.0), -0.07) == math.radians(30.0)


def test_reversed_flow_turns_on_continuously():
    # Across the 90 deg switch (and the blend below it) the loads change by no more than
    # their slope allows: no jump between angles 1.7e-5 rad apart, steady lag (alpha_lag = alpha).
    grid = np.radians(np.linspace(70.0, 110.0, 40001))
    step = grid[1] - grid[0]
    for sign in (1.0, -1.0):
        loads = np.array([_loads(sign * a, sign * a)[:2] for a in grid])
        jumps = np.abs(np.diff(loads, axis=0)).max(axis=0)
        q = 0.5 * RHO * U**2 * CHORD
        # The blend's slope is bounded by 1.5/sin(10 deg) times the branches' difference
        # (<= 2.1 q): each sample step may move the loads by at most ~18 q step.
        assert jumps.max() < 20.0 * q * step, jumps
        # Past 90 deg it is the separated force exactly; below 80 deg the forward flow's.
        i90 = np.searchsorted(grid, math.radians(90.0) + 1e-9)
        n90, mu90 = loads[i90]
        assert n90 == pytest.approx(q * 1.98 * math.sin(sign * grid[i90]), rel=1e-9)
        assert mu90 == pytest.approx(q * 0.02, rel=1e-9)
    # Below the band: stalled forward flow, the profile drag toward the trailing edge.
    a79 = math.radians(79.0)
    n79, mu79, q = _loads(a79, a79)
    assert n79 == pytest.approx(q * 1.98 * math.sin(a79), rel=1e-12)
    assert mu79 == pytest.approx(-q * 0.02, rel=1e-12)


# --- The whole bird, through the kernel -----------------------------------------------------


def _smooth_eagle(model: str, dt: float, duration: float = 2.0):
    """The hand-crafted eagle with a smooth beat (pure cosine, one twist), body angle held at
    12 deg, stall off: every force is a smooth function of time and state."""
    from birdflight.core.params import Phase
    from birdflight.scenario import load

    from .conftest import ROOT

    base = load(ROOT / "scenarios" / "eagle_handcrafted.toml")
    bt = base.beat.model_copy(
        update={
            "downstroke_fraction": 0.5,
            "twist_secondaries_up": base.beat.twist_secondaries_down,
            "twist_primaries_up": base.beat.twist_primaries_down,
        }
    )
    return base.model_copy(
        update={
            "aero": base.aero.model_copy(update={"model": model, "stall": False}),
            "beat": bt,
            "phases": [Phase(start=0.0, mode="flap")],
            "control": base.control.model_copy(update={"body_angle": [(0.0, math.radians(12))]}),
            "simulation": base.simulation.model_copy(
                update={"dt": dt, "duration": duration, "min_altitude": -1e4}
            ),
            "initial": base.initial.model_copy(update={"position": (0.0, 200.0)}),
        }
    )


def test_unsteady_flight_converges_at_second_order_as_dt_halves():
    from birdflight.core.flight import fly

    dts = [1e-2, 5e-3, 2.5e-3, 1.25e-3]
    ref = fly(_smooth_eagle("unsteady", 1.5625e-4)).rec[-1, 1:3]
    errs = [np.hypot(*(fly(_smooth_eagle("unsteady", d)).rec[-1, 1:3] - ref)) for d in dts]
    ratios = [errs[i] / errs[i + 1] for i in range(len(errs) - 1)]
    # Heun's method is second order: each halving divides the error by about 4 (measured
    # 3.6, 3.8, 4.2); a first-order term (e.g. an added mass left out of the predictor) gives 2.
    assert all(r > 3.0 for r in ratios), (errs, ratios)
    assert errs[-1] < 2e-4  # m, after 2 s and 37 m of flight


def test_unsteady_flight_run_in_pieces_is_the_flight_run_at_once():
    from birdflight.core.flight import fly

    scn = _smooth_eagle("unsteady", 2e-3, duration=1.0)
    whole = fly(scn).rec
    pieces = fly(scn, progress=lambda t: None, chunk=0.37).rec
    assert whole.shape == pieces.shape
    assert np.array_equal(whole, pieces)


def test_unsteady_tunnel_differs_from_quasi_steady_only_through_the_added_effects():
    # With the lag, the suction deficit and the added mass all switched off (sum A_i = 0 is not
    # a scenario option, so the section loads are compared through the tunnel with the quasi-
    # steady model at a steady glide, where there is no lag, no added mass and no pitch rate).
    from birdflight.core.params import Phase
    from birdflight.core.tunnel import tunnel

    qs = _smooth_eagle("quasi_steady", 1e-3)
    qs = qs.model_copy(
        update={
            "phases": [Phase(start=0.0, mode="glide")],
            "aero": qs.aero.model_copy(update={"induced_drag": False}),
        }
    )
    us = qs.model_copy(update={"aero": qs.aero.model_copy(update={"model": "unsteady"})})
    a = tunnel(qs, 12.0, math.radians(4.0), cycles=1, samples_per_cycle=20).means()
    b = tunnel(us, 12.0, math.radians(4.0), cycles=1, samples_per_cycle=20).means()
    assert b["normal_N"] == pytest.approx(a["normal_N"], rel=0.01)
    assert b["thrust_N"] == pytest.approx(a["thrust_N"], rel=0.05)


def _glauert(chord_at, semi: float, n_terms: int = 40) -> tuple[float, float, float]:
    """Prandtl's lifting line by Glauert's method for a symmetric planform (section slope 2 pi):
    (lift slope per radian on the planform's area, span efficiency e, aspect ratio)."""
    th = np.arange(1, n_terms + 1) * math.pi / (2 * n_terms + 1)
    odd = 2 * np.arange(n_terms) + 1
    c = chord_at(semi * np.cos(th))
    span = 2 * semi
    sin_nt = np.sin(np.outer(th, odd))
    m = sin_nt * (4 * span / (2 * math.pi * c))[:, None] + sin_nt * odd / np.sin(th)[:, None]
    a = np.linalg.solve(m, np.ones(n_terms))
    yy = np.linspace(0.0, semi, 4001)
    area = 2 * np.trapezoid(chord_at(yy), yy)
    ar = span**2 / area
    return math.pi * ar * a[0], 1.0 / (1.0 + np.sum(odd[1:] * (a[1:] / a[0]) ** 2)), ar


def _steady_coefficients(scn, alpha: float) -> tuple[float, float]:
    """C_L and drag coefficient of the unsteady model's wing in a steady glide at ``alpha``."""
    from birdflight.core.tunnel import tunnel

    speed = 12.0
    r = tunnel(scn, speed, alpha, cycles=1, samples_per_cycle=8).means()
    q_s = 0.5 * scn.atmosphere.sea_level_density * speed**2 * scn.wing.area  # start at y = 0
    return r["normal_N"] / q_s, -r["thrust_N"] / q_s


def _flat_glider(span_efficiency: float = 1.0):
    from birdflight.core.params import Phase

    scn = _smooth_eagle("unsteady", 1e-3)
    return scn.model_copy(
        update={
            "phases": [Phase(start=0.0, mode="glide", pose=FLAT, profile_drag=0.0)],
            "aero": scn.aero.model_copy(
                update={
                    "zero_lift_angle": 0.0,
                    "profile_drag": 0.0,
                    "body_drag": False,
                    "span_efficiency": span_efficiency,
                }  # fmt: skip
            ),
            "initial": scn.initial.model_copy(update={"position": (0.0, 0.0)}),
        }
    )


def test_steady_limit_is_lifting_line_lift_and_induced_drag():
    scn = _flat_glider()
    alpha = math.radians(4.0)
    cl, cd = _steady_coefficients(scn, alpha)
    # The strip model's lift slope is the elliptic wing's 2 pi AR / (AR + 2), its induced drag
    # C_L^2 / (pi e AR) from the downwash-tilted suction: both composed correctly.
    ar = scn.aspect_ratio
    assert cl / alpha == pytest.approx(2 * math.pi * ar / (ar + 2), rel=0.01)
    assert cd == pytest.approx(cl**2 / (math.pi * ar), rel=0.03)
    # Glauert's lifting line for the eagle's own planform (the body's width filled with the
    # root chord) carries 5.5 % more lift than the model, whose wing ends at the shoulder (the
    # body's width carries none); the planform's span efficiency is 0.99 (the default e = 0.8
    # of [aero] is Oswald's, with more than the planform in it).
    from birdflight.core import kernel as K
    from birdflight.core.geometry import ST_CHORD, ST_R, ST_SEG

    st, sh = K.wing_stations(scn.bird, scn.wing)
    y = np.where(
        st[:, ST_SEG] == 0, sh[2] + st[:, ST_R], sh[2] + scn.wing.semispan_secondaries + st[:, ST_R]
    )
    c = st[:, ST_CHORD]
    chord_at = lambda yy: np.interp(np.abs(yy), np.r_[0.0, y], np.r_[c[0], c])  # noqa: E731
    slope_ll, e_ll, ar_ll = _glauert(chord_at, float(y.max()))
    yy = np.linspace(0.0, float(y.max()), 4001)
    lift_ll = slope_ll * 2 * np.trapezoid(chord_at(yy), yy)  # per q and radian
    lift_model = cl / alpha * scn.wing.area
    assert lift_model / lift_ll == pytest.approx(0.945, abs=0.02)
    assert e_ll == pytest.approx(0.99, abs=0.01)
    # An elliptic planform of the same aspect ratio: Glauert's method gives exactly the slope
    # the model uses and e = 1.
    semi = 1.0
    ell = lambda yy: 8 * semi / (math.pi * ar) * np.sqrt(np.clip(1 - (yy / semi) ** 2, 0, 1))  # noqa: E731
    slope_e, e_e, ar_e = _glauert(ell, semi)
    assert ar_e == pytest.approx(ar, rel=1e-3)
    assert slope_e == pytest.approx(2 * math.pi * ar / (ar + 2), rel=2e-3)
    assert e_e == pytest.approx(1.0, abs=1e-3)


def test_induced_drag_follows_the_span_efficiency():
    alpha = math.radians(4.0)
    cl1, cd1 = _steady_coefficients(_flat_glider(1.0), alpha)
    cl8, cd8 = _steady_coefficients(_flat_glider(0.8), alpha)
    assert cl8 == pytest.approx(cl1, rel=1e-3)  # the suction's small normal part
    assert cd8 / cd1 == pytest.approx(1 / 0.8, rel=0.03)


@pytest.mark.parametrize("model", ["quasi_steady", "unsteady"])
def test_station_diagnostics_of_a_steady_flat_glide(model):
    """A flat wing at rest in a level stream: every station meets the air at the body angle,
    with the lift coefficient of its slope and the Reynolds number rho U c / mu."""
    from birdflight.core import kernel as K
    from birdflight.core import packing
    from birdflight.core.geometry import ST_CHORD

    scn = _flat_glider()
    scn = scn.model_copy(
        update={
            "aero": scn.aero.model_copy(update={"model": model, "zero_lift_angle": -0.05}),
            "control": scn.control.model_copy(update={"body_angle": [(0.0, 0.06)]}),
            "initial": scn.initial.model_copy(update={"speed": 14.0}),
        }
    )
    km = packing.pack(scn)
    state = K.initial_state(scn)[0]
    rec = np.zeros((1, K.record_width(km)))
    rec[0, 1 : 1 + K.N_STATE] = state[: K.N_STATE]
    rec[0, K.N_REC :] = state[K.N_STATE :]
    st = K.stations_of(km, rec)[0]
    assert st[:, 0] == pytest.approx(np.full(len(st), 0.06), abs=1e-9)
    assert st[:, 1] == pytest.approx(np.full(len(st), scn.lift_slope * 0.11), rel=0.01)
    temp = scn.atmosphere.sea_level_temperature  # 300 K (the paper's Table 1)
    mu = 1.458e-6 * temp**1.5 / (temp + 110.4)  # Sutherland: 1.846e-5 Pa s at 300 K
    chord = K.wing_stations(scn.bird, scn.wing)[0][:, ST_CHORD]
    re = scn.atmosphere.sea_level_density * 14.0 * chord / mu
    assert st[:, 2] == pytest.approx(re, rel=1e-6)


@pytest.mark.parametrize("model", ["quasi_steady", "unsteady"])
def test_wing_lift_and_drag_are_half_the_wings_forces(model):
    from birdflight.core import kernel as K
    from birdflight.core import packing

    scn = _smooth_eagle(model, 1e-3)
    scn = scn.model_copy(
        update={"aero": scn.aero.model_copy(update={"body_drag": False}), "bird": scn.bird}
    )
    assert not scn.bird.tail.enabled
    km = packing.pack(scn)
    assert km.p[K.P_TAIL] == 0.0
    # Without body drag and tail, the bird's forces are the two wings'.
    out = np.zeros((1, 40, K.N_DIAG))
    held = np.zeros((1, K.N_STATE))
    held[0, K.S_VX], held[0, K.S_TH], held[0, K.S_EFF] = 12.0, 0.1, 1.0
    held[0, K.S_Y] = scn.initial.position[1]
    held[0, K.S_ZC] = scn.beat.sweep_secondaries_init
    K.march_held(*km, held, np.full(1, 0.1), 1.0 / scn.beat.frequency / 40, 120, out)
    assert 2 * out[0, :, K.D_WING_LIFT] == pytest.approx(out[0, :, K.D_NORMAL], rel=1e-9, abs=1e-9)
    assert -2 * out[0, :, K.D_WING_DRAG] == pytest.approx(out[0, :, K.D_THRUST], rel=1e-9, abs=1e-9)
    assert np.ptp(out[0, :, K.D_WING_LIFT]) > 10.0  # the beat's lift swings: not a constant


# --- The dynamic twist (feathering) of the beat -----------------------------------------------


def _feathered(path: str, model: str, root: float, tip: float, **beat):
    from birdflight.scenario import load

    from .conftest import ROOT

    scn = load(ROOT / "scenarios" / path)
    return scn.model_copy(
        update={
            "aero": scn.aero.model_copy(update={"model": model}),
            "beat": scn.beat.model_copy(
                update={"feathering_root": root, "feathering_tip": tip, **beat}
            ),
        }
    )


def _wing_at(km, t):
    from birdflight.core import kernel as K

    ang, work, twist, pose, wv = K.wing_scratch(km.stations.shape[0])
    K.wing(
        km.p, km.beat, km.stations, km.phases, km.shoulder, t, km.beat[8], 0.0, 1.0, 0.0,
        ang, work, twist, pose, wv,
    )  # fmt: skip
    return ang, pose, wv


@pytest.mark.parametrize("path", ["eagle_handcrafted.toml", "pigeon.toml"])
def test_feathering_kinematics_are_the_wings_own_rates(path):
    """The heave h and the rates section_heave writes are the pose's own: h = (section
    velocity) . n exactly, and h', V_zeta' and e' the central differences of the pose's h,
    V_zeta = velocity . c and e, over the beat and through the phase blends."""
    from birdflight.core import kernel as K

    scn = _feathered(path, "quasi_steady", 0.3, 0.9)
    km = K.pack_given(scn)

    def kin(t):
        _, pose, _ = _wing_at(km, t)
        vel = pose[:, 3:6]
        return pose, (vel * pose[:, 9:12]).sum(1), (vel * pose[:, 12:15]).sum(1), pose[:, 6:8]

    P = 1.0 / scn.beat.frequency
    starts = [ph.start for ph in scn.phases[1:]]
    times = list(np.linspace(0.013, 2 * P - 0.011, 41))  # (not at a reversal: h' jumps there)
    for s in starts:  # through each blend
        times += list(np.linspace(s + 1e-3, s + 0.9, 13))
    d = 1e-6
    assert len(times) > 41 or path == "pigeon.toml"  # the eagle's blends are gone through
    for t in times:
        pose, h, _, _ = kin(t)
        _, hm, vzm, em = kin(t - d)
        _, hp, vzp, ep = kin(t + d)
        assert pose[:, K.PO_HEAVE] == pytest.approx(h, abs=1e-12)
        scale = 1.0 + np.abs(pose[:, K.PO_DHEAVE]).max()
        assert pose[:, K.PO_DHEAVE] == pytest.approx((hp - hm) / (2 * d), abs=1e-6 * scale)
        scale = 1.0 + np.abs(pose[:, K.PO_DVZETA]).max()
        assert pose[:, K.PO_DVZETA] == pytest.approx((vzp - vzm) / (2 * d), abs=1e-6 * scale)
        de = (ep - em) / (2 * d)
        assert pose[:, K.PO_DEX : K.PO_DEY + 1] == pytest.approx(de, abs=1e-6 * (1 + abs(de).max()))
    # The share runs linearly along the wing from the shoulder's to the tip's.
    _, pose, _ = _wing_at(km, 0.1)
    assert pose[0, K.PO_KAPPA] == pytest.approx(0.3)
    assert pose[-1, K.PO_KAPPA] == pytest.approx(0.9)
    assert np.all(np.diff(pose[:, K.PO_KAPPA]) > 0)


def _incidence_gap(kappa: float, speed: float = 20.0, body_deg: float = 5.0):
    """Eq. 9's angle of every station in the tunnel, less its geometric incidence (twist plus
    body angle), with the feathering share ``kappa`` all along the wing (rad, (n, J))."""
    from birdflight.core import kernel as K
    from birdflight.core.tunnel import tunnel

    # No sweep beat: the chordwise air speed stays far above the feathering's floor.
    scn = _feathered(
        "eagle_handcrafted.toml", "quasi_steady", kappa, kappa,
        sweep_amplitude_secondaries=0.0, sweep_amplitude_primaries=0.0,
    )  # fmt: skip
    body = math.radians(body_deg)
    r = tunnel(scn, speed, body, cycles=1, samples_per_cycle=60)
    km = K.pack_given(scn)
    twist = np.array([_wing_at(km, t)[1][:, 15] for t in r.t])
    return r.station_alpha - (twist + body)


def test_full_feathering_holds_each_section_at_its_geometric_incidence():
    """kappa = 1: each section pitches by its whole plunge angle, so its angle of attack is
    its twist plus the body angle at every instant; kappa = 0 leaves the plunge's angle (tens
    of degrees at the tip); in between the gap is (1 - kappa) times it."""
    full = _incidence_gap(1.0)
    none = _incidence_gap(0.0)
    half = _incidence_gap(0.5)
    assert np.abs(full).max() < 1e-12
    assert np.abs(none).max() > math.radians(20.0)
    assert half == pytest.approx(0.5 * none, abs=1e-12)


def test_feathering_rate_is_the_twists_time_derivative():
    """In the tunnel (airspeed and attitude held) the rate ``feathering`` returns, which the
    three-quarter-chord angle and the added mass use, is d theta_d / dt."""
    from birdflight.core import kernel as K

    scn = _feathered("eagle_handcrafted.toml", "unsteady", 0.33, 1.0)
    km = K.pack_given(scn)
    speed, body = 15.0, math.radians(5.0)
    ubx, uby = -speed * math.cos(body), speed * math.sin(body)

    def theta(t):
        _, pose, wv = _wing_at(km, t)
        out = []
        for j in range(km.stations.shape[0]):
            vz, _, vc = K.section_air(pose, j, 0.0, wv[K.W_XCG], wv[K.W_YCG], ubx, uby)
            th, q = K.feathering(pose, j, vz, vc, ubx, uby, speed)
            out.append((th, q, vc))
        return np.array(out)

    d = 1e-6
    checked = 0
    for t in np.linspace(0.011, 1.0 / scn.beat.frequency, 37):
        now, lo, hi = theta(t), theta(t - d), theta(t + d)
        floor = K.FEATHER_FLOOR * speed
        free = (np.minimum(lo[:, 2], hi[:, 2]) > floor + 0.05) & (np.abs(now[:, 0]) > 0)
        fd = (hi[free, 0] - lo[free, 0]) / (2 * d)
        assert now[free, 1] == pytest.approx(fd, rel=1e-5, abs=1e-5)
        checked += int(free.sum())
    assert checked > 300


@pytest.mark.parametrize("model", ["quasi_steady", "unsteady"])
def test_vanishing_feathering_is_the_papers_flight_bit_for_bit(model):
    """With a share of 1e-300 the feathering's whole machinery runs (the accelerations, the
    heave, the twist and its rate) and changes no number of the flight: kappa = 0 is the
    paper's beat, and switching the feathering on touches nothing else."""
    from birdflight.core.flight import fly

    def flight(tip):
        scn = _feathered("eagle_handcrafted.toml", model, 0.0, tip)
        sim = scn.simulation.model_copy(update={"duration": 6.0})
        return fly(scn.model_copy(update={"simulation": sim})).rec

    ref = flight(0.0)
    assert np.array_equal(flight(1e-300), ref)
    assert not np.array_equal(flight(0.5), ref)  # a real share does change it


def test_feathering_in_3d_is_refused_only_with_unequal_wings():
    # In 3-D both wings feather by the shared beat's heave (kernel_sixdof): with mirror wings
    # it flies (the 3-D tests below), with [asymmetry] offsets it is refused.
    scn = _feathered("eagle_handcrafted.toml", "quasi_steady", 0.0, 0.0)
    data = scn.model_dump()
    data["simulation"]["dynamics"] = "6dof"
    data["beat"]["feathering_tip"] = 0.5
    type(scn).model_validate(data)
    data["asymmetry"]["twist_right"] = 0.01
    with pytest.raises(ValueError, match="feathering_tip: the dynamic twist"):
        type(scn).model_validate(data)


def test_lag_states_stay_within_the_chords_quarter_plane_through_reversed_flow():
    # The feathered eagle at 10 m/s: its tips meet the air from behind in the upstroke and
    # their local speed passes near zero at the turn.  The lagged angle follows the
    # three-quarter-chord angle of forward flow (within 90 deg of the chord) or relaxes toward
    # the zero-lift angle in reversed flow, so it never leaves +-90 deg (before: 705 deg).
    from birdflight.core.tunnel import tunnel
    from birdflight.scenario import load

    from .conftest import ROOT

    scn = load(ROOT / "scenarios" / "eagle_handcrafted.toml")
    scn = scn.model_copy(
        update={
            "aero": scn.aero.model_copy(update={"model": "unsteady"}),
            "beat": scn.beat.model_copy(update={"feathering_root": 0.33, "feathering_tip": 1.0}),
        }
    )
    res = tunnel(scn, 10.0, math.radians(5.0), cycles=2, warmup=2)
    assert res.station_alpha is not None
    assert np.abs(res.station_alpha).max() <= 0.5 * math.pi


# --- In three dimensions (kernel_sixdof: each wing's lag states, the feathering) ------------


def _moment_eagle_3d_ready(dynamics: str = "planar", **initial: float):
    """The moment eagle, unsteady and feathered (0.33-1.0), without the added mass (planar
    only), 2 s."""
    from birdflight.scenario import load

    from .conftest import ROOT, with_

    base = load(ROOT / "scenarios" / "eagle_moment.toml")
    return with_(
        base,
        aero={"model": "unsteady", "added_mass": False},
        beat={"feathering_root": 0.33, "feathering_tip": 1.0},
        simulation={"duration": 2.0, "dynamics": dynamics},
        initial=initial,
    )


def test_unsteady_feathered_flight_in_3d_stays_in_its_plane_and_reproduces_the_planar():
    # The same sections summed in another order (the 3-D kernel's body-frame vectors): the
    # flights differ by round-off only (measured 7e-15 m, 5e-16 rad), so tests/test_sixdof.py's
    # reproduction bounds apply; a wrong chord rate, lag slot or mirror copy moves them by mm.
    from birdflight.core import kernel as K
    from birdflight.core.flight import fly

    from .conftest import with_
    from .test_sixdof import DRIFT, REPRO_M, REPRO_RAD, euler, extra

    scn = _moment_eagle_3d_ready()
    flat = fly(scn).rec
    rec = fly(with_(scn, simulation={"dynamics": "6dof"})).rec
    assert rec.shape[0] == flat.shape[0]
    for slot in (K.S_X, K.S_Y, K.S_VX, K.S_VY):
        assert np.max(np.abs(rec[:, 1 + slot] - flat[:, 1 + slot])) < REPRO_M, slot
    assert np.max(np.abs(rec[:, 1 + K.S_TH] - flat[:, 1 + K.S_TH])) < REPRO_RAD
    assert np.max(np.abs(extra(rec, K.S3_Z))) < DRIFT
    assert np.max(np.abs(euler(rec)[:, 2])) < DRIFT  # no roll
    # Each wing's lag states are the planar flight's (right, then left: the same).
    n_lag = K.N_LAG * packing_stations(scn)
    lag3 = rec[:, K.N_REC + K.N_SIXDOF :]
    lag2 = flat[:, K.N_REC : K.N_REC + n_lag]
    assert np.max(np.abs(lag3[:, :n_lag] - lag2)) < REPRO_RAD
    assert np.max(np.abs(lag3[:, n_lag:] - lag2)) < REPRO_RAD


def packing_stations(scn) -> int:
    from birdflight.core import packing

    return int(packing.pack(scn).stations.shape[0])


def test_unsteady_rolled_starts_fly_mirror_images_with_each_wings_own_lag():
    # Rolled 6 deg right and left: the wings differ (the banked body sideslips), each with its
    # own lag states; the two flights are mirror images (Z and the left/right states swap).
    from birdflight.core import kernel as K
    from birdflight.core.flight import fly

    from .test_sixdof import REPRO_M, extra

    right = fly(_moment_eagle_3d_ready("6dof", roll_angle=0.1))
    left = fly(_moment_eagle_3d_ready("6dof", roll_angle=-0.1))
    zr, zl = extra(right.rec, K.S3_Z), extra(left.rec, K.S3_Z)
    assert np.max(np.abs(zr)) > 0.05  # it does turn away from its plane
    assert np.max(np.abs(zr + zl)) < REPRO_M
    for slot in (K.S_X, K.S_Y):
        assert np.max(np.abs(right.rec[:, 1 + slot] - left.rec[:, 1 + slot])) < REPRO_M
    n_lag = K.N_LAG * packing_stations(right.scenario)
    lr = right.rec[:, K.N_REC + K.N_SIXDOF :]
    ll = left.rec[:, K.N_REC + K.N_SIXDOF :]
    assert np.max(np.abs(lr[:, :n_lag] - lr[:, n_lag:])) > 1e-4  # the wings' lags differ
    assert np.max(np.abs(lr[:, :n_lag] - ll[:, n_lag:])) < 1e-9  # and mirror
    assert np.max(np.abs(lr[:, n_lag:] - ll[:, :n_lag])) < 1e-9


def test_three_d_refuses_the_added_mass_and_feathering_with_unequal_wings():
    from birdflight.core.params import Scenario

    with pytest.raises(ValueError, match="added mass"):
        Scenario(simulation={"dynamics": "6dof"}, aero={"model": "unsteady"})
    Scenario(simulation={"dynamics": "6dof"}, aero={"model": "unsteady", "added_mass": False})
    Scenario(simulation={"dynamics": "6dof"}, beat={"feathering_tip": 1.0})
    with pytest.raises(ValueError, match="asymmetry"):
        Scenario(
            simulation={"dynamics": "6dof"},
            beat={"feathering_tip": 1.0},
            asymmetry={"twist_right": 0.01},
        )
