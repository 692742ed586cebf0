"""Quasi-steady blade-element loads of one aerofoil section (Eqs 7-9).

With V + V_zeta the chordwise and V_beta the normal (up-positive) velocity of the air relative
to the section, the lift L = 1/2 rho U^2 c C_L acts normal to the local inflow and the drag
D = 1/2 rho U^2 c C_D along it.  Resolved normal to and along the flight path this gives

    n = 1/2 rho U c [ C_L (V + V_zeta) - C_D V_beta ]          (Eq. 7 before the cos beta)
    mu = 1/2 rho U c [ -C_L V_beta - C_D (V + V_zeta) ]        (Eq. 8 before the cos zeta)

with C_L = sigma (alpha - alpha0) and C_D = Cd0 in the paper's model.  The two documented
additions (O5) act on these coefficients only: a stall cap |C_L| <= C_L,max and the induced drag
C_D += C_L^2 / (pi e AR).  With both off the formulas are exactly Eqs 7 and 8.
"""

from __future__ import annotations

import math

from numba import njit

from .jit import FASTMATH


@njit(cache=True, fastmath=FASTMATH)
def angle_of_attack(twist: float, body_minus_climb: float, v_beta: float, v_chord: float) -> float:
    """Eq. 9 in the project's signs: alpha = theta + (vartheta - nu) - atan(V_beta / (V + V_zeta)).

    ``v_beta`` is positive when the section moves up (the air then meets it from above and the
    angle of attack falls); ``v_chord`` is V + V_zeta.
    """
    return twist + body_minus_climb - math.atan2(v_beta, v_chord)


@njit(cache=True, fastmath=FASTMATH)
def section_coefficients(
    alpha: float,
    lift_slope: float,
    zero_lift: float,
    profile_drag: float,
    stall: bool,
    cl_max: float,
    induced_factor: float,
) -> tuple[float, float]:
    """Lift and drag coefficients of a section; ``induced_factor`` = 1/(pi e AR) or 0."""
    cl = lift_slope * (alpha - zero_lift)
    if stall:
        if cl > cl_max:
            cl = cl_max
        elif cl < -cl_max:
            cl = -cl_max
    return cl, profile_drag + induced_factor * cl * cl


@njit(cache=True, fastmath=FASTMATH)
def section_loads(
    rho: float, chord: float, v_beta: float, v_chord: float, cl: float, cd: float
) -> tuple[float, float]:
    """Normal force n and flight-direction force mu per unit span (N/m), Eqs 7-8."""
    u = math.sqrt(v_beta * v_beta + v_chord * v_chord)  # U
    q = 0.5 * rho * u * chord
    return q * (cl * v_chord - cd * v_beta), q * (-cl * v_beta - cd * v_chord)


# --- Unsteady modified strip theory (docs/model.md, O7) --------------------------------------
#
# Per section, after DeLaurier (1993): the circulatory normal force follows the angle of attack
# at the three-quarter-chord point through a Wagner-type lag; a finite-span downwash tilts the
# force (the induced drag); the leading edge recovers a share of the thin-aerofoil suction; the
# added (non-circulatory) mass of the air acts through its impulse; past stall the attached
# normal force gives way to the cross-flow drag of a flat plate.

#: Wagner's indicial lift in three exponentials, phi(s) = 1 - sum A_i exp(-b_i s) with s the
#: distance travelled in semichords and sum A_i = 1/2 (phi(0) = 1/2 exactly).  Fitted here, by
#: minimax over reduced frequencies k = 0.01-3, to Theodorsen's function: 1.4 % largest error in
#: C(k) and in |C(k)|^2 (R. T. Jones's two-term 1 - 0.165 e^-0.0455s - 0.335 e^-0.3s, NACA
#: Rep. 681, errs 2.3 % in C and 4.1 % in |C|^2 at k = 1; tests/test_unsteady.py measures both).
LAG_A = (0.1051, 0.3062, 0.0887)
LAG_B = (0.0305, 0.1907, 0.6261)


def lag_coefficients(aspect_ratio: float) -> tuple[float, float, float, float, float, float]:
    """(A1, b1, A2, b2, A3, b3) of the section lag for a wing of ``aspect_ratio``.

    Jones's aspect-ratio correction in DeLaurier's fit, C(k)' with C1 = 0.5 AR / (2.32 + AR) and
    C2 = 0.181 + 0.772 / AR, is a one-term indicial function 1 - C1 exp(-C2 s) that tends to
    (0.5, 0.181) as AR grows, where the three-term 2-D function above is the better fit to
    Theodorsen's.  Scaling its amplitudes by C1 / 0.5 and its rates by C2 / 0.181 keeps both:
    the 2-D function as AR goes to infinity, and the finite wing's smaller initial deficit (C1)
    and faster recovery (C2)."""
    c1 = 0.5 * aspect_ratio / (2.32 + aspect_ratio)
    c2 = 0.181 + 0.772 / aspect_ratio
    ka, kb = c1 / 0.5, c2 / 0.181
    (a1, a2, a3), (b1, b2, b3) = LAG_A, LAG_B
    return a1 * ka, b1 * kb, a2 * ka, b2 * kb, a3 * ka, b3 * kb


@njit(cache=True, fastmath=FASTMATH)
def three_quarter_chord(
    cos_chord: float, sin_chord: float, chord: float, pitch_rate: float, v_beta: float,
    v_chord: float,
) -> tuple[float, float, float]:  # fmt: skip
    """The angle of attack at the three-quarter-chord point and the rate 2U/c (1/s) at which
    the section travels its semichords.

    The chord's nose-up rotation at ``pitch_rate`` about the quarter chord moves the air's
    normal velocity at three quarters of the chord by c q / 2 (Theodorsen 1935, pivot at
    a = -1/2): the air there meets the chord at alpha_3/4 = atan2(U sin alpha + c q / 2,
    U cos alpha), alpha + c q / (2U) for small angles.  The angle of that velocity, not the
    small-angle sum, keeps alpha_3/4 within 90 deg of the chord while the air runs along it
    from the leading edge: where the local speed U falls near zero (a tip at the upstroke's
    turn) the sum grew to hundreds of degrees, and the lag states with it.  With alpha = the
    chord angle - atan2(V_beta, V_chord) (Eq. 9), U sin alpha and U cos alpha are the inflow's
    components across and along the chord, from the chord angle's cosine and sine, which
    ``unsteady_loads`` takes too: no trigonometry of alpha itself.

    Returns (alpha_3/4, 2U/c, U cos alpha): the third, the inflow along the chord, tells
    reversed flow (``lag_input_along``), so the kernels need not form it again.  With no
    inflow (U < 1e-9) the rate is 0 and alpha_3/4 is Eq. 9's angle."""
    u = math.sqrt(v_beta * v_beta + v_chord * v_chord)
    if u < 1e-9:  # no inflow: Eq. 9's angle, and no travel
        return math.atan2(sin_chord, cos_chord) - math.atan2(v_beta, v_chord), 0.0, 0.0
    across = sin_chord * v_chord - cos_chord * v_beta  # U sin alpha
    along = cos_chord * v_chord + sin_chord * v_beta  # U cos alpha
    return math.atan2(across + 0.5 * chord * pitch_rate, along), 2.0 * u / chord, along


@njit(cache=True, fastmath=FASTMATH)
def lagged_angle(
    a34: float, y1: float, y2: float, y3: float, a1: float, a2: float, a3: float
) -> float:
    """Duhamel's integral of the indicial function 1 - sum A_i e^(-b_i s) in state form: the
    lag states y_i follow alpha_3/4 at the rates b_i 2U/c (``lag_update``), and the lagged angle
    is (1 - sum A_i) alpha_3/4 + sum A_i y_i."""
    return (1.0 - a1 - a2 - a3) * a34 + a1 * y1 + a2 * y2 + a3 * y3


@njit(cache=True, fastmath=FASTMATH)
def lag_update(y: float, a_start: float, a_end: float, rate: float, dt: float) -> float:
    """One step of the lag state dy/dt = rate (alpha - y) with alpha linear over the step.

    Exact for a linear input and a constant rate (exponential integration): stable for every
    step, second-order accurate in the rate's variation.  ``rate`` is b 2U/c (1/s)."""
    h = rate * dt
    if h < 1e-6:  # series of the exact update: no cancellation in (1 - e^-h) / h
        return y + h * (a_start - y) + 0.5 * h * (a_end - a_start)
    e = math.exp(-h)
    return a_end + (y - a_start) * e - (a_end - a_start) * (1.0 - e) / h


@njit(cache=True, fastmath=FASTMATH)
def lag_stage(s, s0, lagw, row, base, a34, rate, b1, b2, b3, stage, dt):
    """One section's three lag states (slots ``base``.. of the state) at a Heun stage of
    both kernels: the predictor (stage 1) reads them from ``s`` and keeps its input angle and
    rate 2U/c in ``lagw[row]``; the corrector (stage 2) advances them from the step's start
    ``s0`` over ``dt`` at the two stages' mean rate (``lag_update``) and writes them to ``s``.
    Returns (y1, y2, y3)."""
    if stage == 2:
        r_mid = 0.5 * (lagw[row, 1] + rate)
        y1 = lag_update(s0[base], lagw[row, 0], a34, b1 * r_mid, dt)
        y2 = lag_update(s0[base + 1], lagw[row, 0], a34, b2 * r_mid, dt)
        y3 = lag_update(s0[base + 2], lagw[row, 0], a34, b3 * r_mid, dt)
        s[base], s[base + 1], s[base + 2] = y1, y2, y3
    else:
        y1, y2, y3 = s[base], s[base + 1], s[base + 2]
        lagw[row, 0], lagw[row, 1] = a34, rate
    return y1, y2, y3


#: The band of angle of attack below 90 deg over which a section's loads turn to those of
#: reversed flow (``unsteady_loads``), and the cosine of its lower end.
REVERSE_BAND = math.radians(10.0)
REVERSE_BLEND_COS = math.sin(REVERSE_BAND)


@njit(cache=True, fastmath=FASTMATH)
def lag_input(alpha: float, a34: float, zero_lift: float) -> float:
    """The angle the lag states follow: the three-quarter-chord angle ``a34`` in forward flow;
    in reversed flow (|alpha| > 90 deg, Eq. 9's angle within 90 deg of +-180) the zero-lift
    angle, since the section carries no attached circulation there: the states relax toward
    none at their own rates, and when the flow turns forward again the circulation builds from
    what is left as Wagner's indicial function says (``unsteady_loads``)."""
    a = abs(alpha)
    if a >= 0.5 * math.pi and a <= 1.5 * math.pi:
        return zero_lift
    return a34


@njit(cache=True, fastmath=FASTMATH)
def lag_input_along(along: float, rate: float, a34: float, zero_lift: float) -> float:
    """``lag_input`` without Eq. 9's angle itself: the flow is reversed where the inflow runs
    from the trailing edge, U cos alpha = ``along`` <= 0 (``three_quarter_chord``'s component
    along the chord; cos alpha <= 0 is |alpha| within [90, 270] deg, ``lag_input``'s test, for
    every angle the kernels meet), which spares the kernels' unsteady sections the atan2 of
    Eq. 9.  With no inflow (``three_quarter_chord``'s ``rate`` 2U/c exactly 0) ``a34`` is
    Eq. 9's angle and ``lag_input`` decides."""
    if rate == 0.0:
        return lag_input(a34, a34, zero_lift)
    if along <= 0.0:
        return zero_lift
    return a34


@njit(cache=True, fastmath=FASTMATH)
def unsteady_loads(
    rho: float,
    chord: float,
    v_beta: float,
    v_chord: float,
    cos_chord: float,
    sin_chord: float,
    alpha_lag: float,
    pitch_rate: float,
    lift_slope: float,
    zero_lift: float,
    profile_drag: float,
    stall: bool,
    cl_max: float,
    induced_factor: float,
    suction: float,
    crossflow: float,
) -> tuple[float, float, float]:
    """Normal force n and flight-direction force mu per unit span (N/m) of a section, and its
    normal-force coefficient, in the frame of Eqs 7-8 (before the cos beta, cos zeta).

    ``cos_chord``, ``sin_chord``: of the chord's angle to the flight-path axis (twist +
    vartheta - nu);
    ``alpha_lag`` the lagged three-quarter-chord angle of attack; ``pitch_rate`` the chord's
    nose-up rotation rate (rad/s).  The section's forces, along its chord normal (N) and its
    chord (T, forward):
        attached:  F = sigma sin(alpha_lag - alpha0),  N = q F cos(alpha_s),
                   T = q (eta F sin(alpha_s) - Cd0),  alpha_s = alpha_lag - alpha_i - c q_c / (4U)
        separated: N = q C_dcf sin(alpha_lag)
    with q = rho U^2 c / 2 and the induced angle alpha_i = C_n,att / (pi e AR)
    (``induced_factor`` C_n,att, C_n,att = sigma (alpha_lag - alpha0)).  The attached force F
    is a flat plate's potential-flow force, 2 pi sin(alpha) normal to the inflow, with the
    wing's slope sigma for 2 pi: with eta = 1 and no lag it lies normal to the downwash-tilted
    inflow, the quasi-steady lift and its induced drag to second order in the angles.  (The
    small-angle forms N = q C_n,att, T = q eta C_n,att alpha_s give a resultant
    sigma alpha sqrt(1 + alpha^2), 45 % too large at the 60 deg a fast beat's tips meet:
    docs/validation.md.)  Past stall (|C_n,att| > C_L,max) the attached share falls smoothly
    to 0 over the next 10 % of C_L,max, and with it the suction.

    Reversed flow (the air meets the chord from behind, |alpha| > 90 deg with alpha Eq. 9's
    angle, chord_angle - atan2(v_beta, v_chord)): no attached circulation and no suction, the
    flat plate's separated normal force N = q C_dcf sin(alpha) at the instantaneous angle
    (Hoerner 1965: a plate's force stands normal to it whichever edge meets the air), and the
    profile drag along the chord toward the leading edge, the way the air runs.  Between
    |alpha| = 90 - REVERSE_BAND and 90 deg the forward-flow loads give way to these smoothly
    (a cubic blend in cos alpha), so the force is continuous as the flow turns round.
    """
    u2 = v_beta * v_beta + v_chord * v_chord
    q = 0.5 * rho * u2 * chord
    cn_att = lift_slope * (alpha_lag - zero_lift)
    att = 1.0
    if stall:
        over = (abs(cn_att) - cl_max) / (0.1 * cl_max)
        if over >= 1.0:
            att = 0.0
        elif over > 0.0:
            att = 1.0 - over * over * (3.0 - 2.0 * over)
    u = math.sqrt(u2)
    a_s = alpha_lag - induced_factor * cn_att
    if u > 1e-9:
        a_s -= 0.25 * chord * pitch_rate / u
    # The attached force stands normal to the inflow at a_s to the chord: cos a_s of it along
    # the chord normal, sin a_s of it (the leading-edge suction) along the chord.
    f_att = lift_slope * math.sin(alpha_lag - zero_lift)
    cn = att * f_att * math.cos(a_s) + (1.0 - att) * crossflow * math.sin(alpha_lag)
    ct = att * suction * f_att * math.sin(a_s) - profile_drag
    c_, s_ = cos_chord, sin_chord
    if u > 1e-9:
        # Reversed flow: cos and sin of Eq. 9's alpha from the chord's angle and the inflow's.
        cos_a = (c_ * v_chord + s_ * v_beta) / u
        x = cos_a / REVERSE_BLEND_COS
        if x < 1.0:
            r = 1.0 if x <= 0.0 else 1.0 - x * x * (3.0 - 2.0 * x)  # the reversed share
            sin_a = (s_ * v_chord - c_ * v_beta) / u
            cn += r * (crossflow * sin_a - cn)
            ct += r * (profile_drag - ct)
    return q * (ct * s_ + cn * c_), q * (ct * c_ - cn * s_), cn


@njit(cache=True, fastmath=FASTMATH)
def added_mass_impulse(
    rho: float, chord: float, v_beta: float, v_chord: float, chord_angle: float, pitch_rate: float
) -> tuple[float, float]:
    """Impulse of the air the section carries with it (added mass), per unit span (N s/m), as
    (flight-direction, normal) components in the frame of Eqs 7-8.

    A flat plate moving normal to itself at v_n carries the impulse rho pi c^2/4 v_n along its
    normal (Lamb 1932, Sect. 71); v_n is taken at mid-chord, c/4 behind the quarter-chord point
    the section's velocity refers to.  The force on the section is minus the impulse's rate."""
    c_, s_ = math.cos(chord_angle), math.sin(chord_angle)
    v_n = -v_chord * s_ + v_beta * c_ - 0.25 * chord * pitch_rate
    imp = 0.25 * math.pi * rho * chord * chord * v_n
    return -imp * s_, imp * c_
