"""The kernel's section aerodynamics: the air each aerofoil section meets (paper Eqs 7-9) and
the impulse of the air the wings carry with them (docs/model.md, O7, added mass).

``air_frame`` gives the body's attitude and the freestream at an instant (the moment
reference of Eq. 14 in the sweep model); ``section_air`` the air at one station;
``chord_rate`` its chord's rotation rate; ``feathering`` the dynamic twist of its chord;
``unsteady_section`` a section's loads under the unsteady model (both kernels' Heun stages);
``air_impulse`` the added mass's impulse.
"""

from __future__ import annotations

import math

from numba import njit

from .aero import (
    added_mass_impulse,
    lag_input_along,
    lag_stage,
    lagged_angle,
    three_quarter_chord,
    unsteady_loads,
)
from .atmosphere import density
from .control import MODEL_HANDCRAFTED, MODEL_SWEEP, cg_shift, keyframe_eval
from .geometry import ST_FRAC, ST_WEIGHT
from .jit import FASTMATH
from .kernel_wind import wind_at
from .kernel_wing import (
    PO_DEX,
    PO_DEY,
    PO_DHEAVE,
    PO_DVZETA,
    PO_HEAVE,
    PO_KAPPA,
    W_CBP,
    W_CBS,
    W_CZP,
    W_CZS,
    W_FLAP,
    W_XCG,
    W_YCG,
)
from .layout import (
    P_ALPHA0,
    P_AMASS,
    P_CDCF,
    P_CLMAX,
    P_E,
    P_ETA,
    P_F,
    P_G,
    P_G14,
    P_HEADING,
    P_KIND,
    P_L,
    P_LA1,
    P_LA2,
    P_LA3,
    P_LB1,
    P_LB2,
    P_LB3,
    P_MODEL,
    P_POLY,
    P_RGAS,
    P_RHO0,
    P_SATT,
    P_SIGMA,
    P_SIXDOF,
    P_T0,
    S3_Z,
    S_DTH,
    S_TH,
    S_VX,
    S_VY,
    S_X,
    S_Y,
)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def air_wind(km_p, turb, s, t):
    """The air's world velocity (wx, wy, wz) at the bird's cg at time t
    (``kernel_wind.wind_at``): in the plane at Z = 0, in 3-D at the bird's own Z."""
    z = s[S3_Z] if km_p[P_SIXDOF] > 0.5 else 0.0
    return wind_at(km_p, turb, s[S_X], s[S_Y], z, t)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def air_frame(km_p, keys, turb, s, t, wv):
    """The body's attitude and the air it meets at time t (``turb``: the wind table of
    ``kernel_wind.wind_table``): (theta, theta rate, the keyed pitch
    acceleration, the freestream u_f and u_y in the forward frame x_f = h X, airspeed, the
    air-relative path angle nu, and the moment reference x_ref (the cg, or in the sweep model
    the point Eq. 14 shifts it to))."""
    p = km_p
    model = int(p[P_MODEL])
    h = p[P_HEADING]
    th, dth = s[S_TH], s[S_DTH]
    ddth_key = 0.0
    if model == MODEL_HANDCRAFTED:
        th, dth, ddth_key = keyframe_eval(keys, t)
    # Freestream: the air's velocity relative to the bird, in the forward frame (x_f = h X).
    wx, wy, _ = air_wind(km_p, turb, s, t)
    uf = h * (wx - s[S_VX])
    uy = wy - s[S_VY]
    airspeed = math.sqrt(uf * uf + uy * uy)
    climb = math.atan2(-uy, -uf) if airspeed > 1e-9 else th  # nu of the air-relative path
    x_ref = wv[W_XCG]
    if model == MODEL_SWEEP:
        # Eq. 14, scaled by the flap weight: the shift trims the beating wing; a held wing
        # (glide, dive, landing) trims about the cg itself (docs/model.md, "Sweep model").
        # Under energy control's attitude loop the shift stays whatever the effort: it is the
        # moment reference the loop was designed about (core/sweep_attitude.py).
        w = 1.0 if p[P_SATT] > 0.5 else wv[W_FLAP]
        x_ref += w * cg_shift(airspeed, p[P_E], p[P_F], p[P_G14], p[P_L])
    return th, dth, ddth_key, uf, uy, airspeed, climb, x_ref


@njit(cache=True, fastmath=FASTMATH, inline="always")
def section_air(pose, j, dth, x_ref, ycg, ubx, uby):
    """The air at station j: (V_zeta, V_beta, V + V_zeta) of Eqs 7-9.

    The section's velocity is the wing's motion plus the body's pitch rate about the cg (O3);
    in the sweep model about the shifted cg of Eq. 14, the point the moment is taken about.
    V is the freestream's component normal to the leading edge (span direction e); its
    inclination to the chord enters through vartheta - nu in Eq. 9."""
    vx = pose[j, 3] - dth * (pose[j, 1] - ycg)
    vy = pose[j, 4] + dth * (pose[j, 0] - x_ref)
    vz = pose[j, 5]
    u_e = ubx * pose[j, 6] + uby * pose[j, 7]
    v_free = math.sqrt(max(ubx * ubx + uby * uby - u_e * u_e, 0.0))
    v_zeta = vx * pose[j, 12] + vy * pose[j, 13] + vz * pose[j, 14]  # V_zeta, along the chord
    v_beta = vx * pose[j, 9] + vy * pose[j, 10] + vz * pose[j, 11]  # V_beta, up positive
    return v_zeta, v_beta, v_free + v_zeta


@njit(cache=True, fastmath=FASTMATH, inline="always")
def chord_rate(stations, j, ang, pose, dth):
    """The chord's nose-up rotation rate at station j (O7): its twist rate, and the body's
    pitch rate about the span axis."""
    fr = stations[j, ST_FRAC]
    q_c = fr * ang[10] if stations[j, 0] == 0.0 else ang[10] + fr * ang[11]
    return q_c + dth * pose[j, 8]


#: The feathering's floor on the chordwise air speed, as a share of the airspeed (O7).
FEATHER_FLOOR = 0.25


@njit(cache=True, fastmath=FASTMATH, inline="always")
def feathering(pose, j, v_zeta, v_chord, ubx, uby, airspeed):
    """The dynamic twist (feathering) of station j's chord and its rate (docs/model.md, O7):
    theta_d = kappa atan(h / (V + V_zeta)), kappa the beat's share at the station, h the
    section's heave velocity from the wing's beat (up positive, ``kernel_wing.section_heave``)
    and V + V_zeta the air's speed along its chord (``section_air``).  A section moving down
    (h < 0) pitches nose down by kappa times the angle its plunge adds to Eq. 9 (pronation),
    moving up nose up (supination); kappa = 1 holds it at its geometric incidence.  Where the
    chordwise air speed falls below FEATHER_FLOOR times the airspeed (the paper's primaries
    sweep forward nearly as fast as the air in the upstroke at 10-15 m/s), the floor takes its
    place.  The rate is kappa (u h' - h u') / (u^2 + h^2) with u' the rate of V (the freestream
    normal to the span, as the span turns) and of V_zeta from the wing's motion; the body's own
    rates (airspeed, pitch) are left out, the wing's motion being computed before the state's
    rates.  (0, 0) without feathering: the paper's beat."""
    kap = pose[j, PO_KAPPA]
    if kap == 0.0 or airspeed < 1e-9:
        return 0.0, 0.0
    h = pose[j, PO_HEAVE]
    u_min = FEATHER_FLOOR * airspeed
    if v_chord > u_min:
        u = v_chord
        v_free = v_chord - v_zeta
        du = pose[j, PO_DVZETA]
        if v_free > 1e-9:  # V = sqrt(|u_b|^2 - (u_b . e)^2): V' = -(u_b . e)(u_b . e') / V
            u_e = ubx * pose[j, 6] + uby * pose[j, 7]
            du -= u_e * (ubx * pose[j, PO_DEX] + uby * pose[j, PO_DEY]) / v_free
    else:
        u, du = u_min, 0.0
    th_d = kap * math.atan2(h, u)
    return th_d, kap * (u * pose[j, PO_DHEAVE] - h * du) / (u * u + h * h)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def unsteady_section(
    p, s, s0, lagw, row, base, chord_angle, chord, q_c, v_beta, v_chord, rho, cd0, stall,
    stage, dt,
):  # fmt: skip
    """One section's normal force and flight-direction force per unit span (n, mu) under the
    unsteady model (O7) at a Heun stage of either kernel: the three-quarter-chord angle
    (reversed flow: the zero-lift angle), its lag states (slots ``base``.. of the state, their
    stage's input in ``lagw[row]``: ``aero.lag_stage``), the lagged angle and the loads
    (``aero.unsteady_loads``).  ``chord_angle`` is the chord's angle to the flight path,
    ``q_c`` its rotation rate.  Eq. 9's angle itself is not needed: its cosine's sign tells
    reversed flow (``aero.lag_input_along``)."""
    c_ca, s_ca = math.cos(chord_angle), math.sin(chord_angle)
    a34, rate, along = three_quarter_chord(c_ca, s_ca, chord, q_c, v_beta, v_chord)
    a34 = lag_input_along(along, rate, a34, p[P_ALPHA0])  # reversed flow: no circulation
    y1, y2, y3 = lag_stage(
        s, s0, lagw, row, base, a34, rate, p[P_LB1], p[P_LB2], p[P_LB3], stage, dt
    )
    a_lag = lagged_angle(a34, y1, y2, y3, p[P_LA1], p[P_LA2], p[P_LA3])
    n_load, mu, _ = unsteady_loads(
        rho, chord, v_beta, v_chord, c_ca, s_ca, a_lag, q_c, p[P_SIGMA], p[P_ALPHA0], cd0,
        stall, p[P_CLMAX], p[P_KIND], p[P_ETA], p[P_CDCF],
    )  # fmt: skip
    return n_load, mu


@njit(cache=True, fastmath=FASTMATH, inline="always")
def air_impulse(km_p, stations, keys, turb, s, t, ang, pose, wv, imp):
    """The impulse of the air the wings carry with them (O7, added mass) for state ``s`` with
    the wing ``ang``/``pose``/``wv`` at time t: world X and Y (N s), and its pitching moment
    about the cg (N m s), into ``imp`` (3,).  The force on the bird is minus its rate."""
    p = km_p
    if p[P_AMASS] < 0.5:  # switched off ([aero] added_mass = false)
        imp[0], imp[1], imp[2] = 0.0, 0.0, 0.0
        return
    th, dth, _, uf, uy, airspeed, climb, x_ref = air_frame(km_p, keys, turb, s, t, wv)
    rho = density(s[S_Y], p[P_RHO0], p[P_T0], p[P_POLY], p[P_RGAS], p[P_G])
    ycg = wv[W_YCG]
    cth, sth = math.cos(th), math.sin(th)
    ubx = uf * cth + uy * sth
    uby = -uf * sth + uy * cth
    geo = th - climb
    cg_, sg_ = math.cos(geo), math.sin(geo)
    imp_t, imp_n, imp_m = 0.0, 0.0, 0.0
    for j in range(stations.shape[0]):
        v_zeta, v_beta, v_chord = section_air(pose, j, dth, x_ref, ycg, ubx, uby)
        th_d, q_d = feathering(pose, j, v_zeta, v_chord, ubx, uby, airspeed)
        q_c = chord_rate(stations, j, ang, pose, dth) + q_d
        i_mu, i_n = added_mass_impulse(
            rho, pose[j, 16], v_beta, v_chord, pose[j, 15] + th_d + geo, q_c
        )
        wgt = 2.0 * stations[j, ST_WEIGHT]
        if stations[j, 0] == 0.0:
            i_mu *= wv[W_CZS] * wgt
            i_n *= wv[W_CBS] * wgt
        else:
            i_mu *= wv[W_CZP] * wgt
            i_n *= wv[W_CBP] * wgt
        dxb, dyb = pose[j, 0] - x_ref, pose[j, 1] - ycg
        imp_t += i_mu
        imp_n += i_n
        imp_m += i_n * (dxb * cg_ - dyb * sg_) - i_mu * (dxb * sg_ + dyb * cg_)
    cn, sn = math.cos(climb), math.sin(climb)
    imp[0] = p[P_HEADING] * (imp_t * cn - imp_n * sn)
    imp[1] = imp_t * sn + imp_n * cn
    imp[2] = imp_m
