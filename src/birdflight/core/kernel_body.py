"""The kernel's body dynamics (paper Fig. 6, aerod() and position()): the state's rates.

``derivatives`` sums the sections' loads over both wings (Eqs 4-9), adds the body's drag and
the tail, and gives the rates of the state (Eqs 1-3, the servos of Eqs 11 and 13, the effort's
actuator); ``bird_rates`` and ``bird_impulse`` pick a bird's wing (the shared table or its own)
for it; ``add_added_mass`` adds the added mass's force to a record row.
"""

from __future__ import annotations

import math

from numba import njit

from .aero import (
    angle_of_attack,
    section_coefficients,
    section_loads,
)
from .atmosphere import density
from .control import MODEL_HANDCRAFTED, MODEL_MOMENT, pd_servo
from .geometry import ST_WEIGHT
from .jit import FASTMATH
from .kernel_air import (
    air_frame,
    air_impulse,
    chord_rate,
    feathering,
    section_air,
    unsteady_section,
)
from .kernel_wing import (
    W_CBP,
    W_CBS,
    W_CD0,
    W_CZP,
    W_CZS,
    W_FLAP,
    W_INERTIA,
    W_PHASE,
    W_STROKE,
    W_XCG,
    W_YCG,
    own_wing,
)
from .layout import (
    D_AERO_MOMENT,
    D_AIRSPEED,
    D_AX,
    D_AY,
    D_BS,
    D_CLIMB,
    D_DDTH,
    D_FLAP,
    D_INERTIA,
    D_MOMENT,
    D_NORMAL,
    D_PHASE,
    D_POWER,
    D_RHO,
    D_STROKE,
    D_TAIL_MOMENT,
    D_THRUST,
    D_WING_DRAG,
    D_WING_LIFT,
    D_XCG,
    D_YCG,
    N_LAG,
    N_STATE,
    P_ALPHA0,
    P_AREV,
    P_BRAKE_DCD,
    P_CDA,
    P_CLMAX,
    P_EFFORT,
    P_EOMEGA,
    P_G,
    P_HEADING,
    P_KDM,
    P_KDS,
    P_KIND,
    P_KPM,
    P_KPS,
    P_KQ,
    P_MASS,
    P_MODEL,
    P_POLY,
    P_RGAS,
    P_RHO0,
    P_SATT,
    P_SIGMA,
    P_STALL,
    P_SV0,
    P_T0,
    P_TAIL,
    P_TAIL_AMAX,
    P_TAIL_CDS,
    P_TAIL_DW,
    P_TAIL_INC,
    P_TAIL_K,
    P_TAIL_X,
    P_TAIL_Y,
    P_UNSTEADY,
    P_ZCLO,
    P_ZFF,
    P_ZHI,
    S_DEFF,
    S_DZC,
    S_EFF,
    S_VX,
    S_VY,
    S_Y,
    S_ZC,
)


# derivatives() and the per-bird wing are inlined into simulate_bird at Numba's level
# (inline="always"): left to LLVM, these calls of a dozen array arguments each stayed calls,
# and 1,000 bird-steps took 1.54 ms (hand-crafted) and 2.41 ms (sweep) instead of 1.21 and
# 1.74 ms, measured side by side; the price is about 8 s more of one-off compilation.
@njit(cache=True, fastmath=FASTMATH, inline="always")
def derivatives(
    km_p, stations, keys, turb, s, setpoint, effort, t, ang, pose, wv, diag,
    lagw, stage, s0, dt,
):  # fmt: skip
    """Rates of the state variables of one bird at time t; fills ``diag`` (N_DIAG,).

    ``ang``, ``pose`` and ``wv`` come from ``wing`` at the same instant.  aerod(): Eqs 4-9
    summed over both wings; position(): Eqs 1-3.  ``effort`` is the commanded flapping effort
    of energy control (docs/model.md, "Energy control"), ignored without it.

    The unsteady model (``P_UNSTEADY``) reads each station's N_LAG lag states from
    ``s[N_STATE:]``.  At ``stage`` 1 (the start of a step) it keeps each station's
    three-quarter-chord angle and 2U/c in ``lagw`` (J, 2); at stage 2 (the step's end, Heun's
    corrector) it advances the lag states of ``s0`` (the step's start) over ``dt`` to this
    instant and writes them into ``s``.  The added mass is the caller's (``air_impulse``).
    """
    p = km_p
    model = int(p[P_MODEL])
    h = p[P_HEADING]
    th, dth, ddth_key, uf, uy, airspeed, climb, x_ref = air_frame(km_p, keys, turb, s, t, wv)
    rho = density(s[S_Y], p[P_RHO0], p[P_T0], p[P_POLY], p[P_RGAS], p[P_G])
    m = p[P_MASS]
    xcg, ycg, inertia, cd0 = wv[W_XCG], wv[W_YCG], wv[W_INERTIA], wv[W_CD0]
    if p[P_EFFORT] > 0.5 and s[S_EFF] < 0.0:  # the air brake of energy control
        cd0 += -s[S_EFF] * p[P_BRAKE_DCD]
    # aerod(): Eqs 4-9.
    cth, sth = math.cos(th), math.sin(th)
    ubx = uf * cth + uy * sth  # freestream in the body frame
    uby = -uf * sth + uy * cth
    geo = th - climb  # body angle of attack vartheta - nu (O1)
    cg_, sg_ = math.cos(geo), math.sin(geo)
    stall = p[P_STALL] > 0.5
    unsteady = p[P_UNSTEADY] > 0.5
    thrust = 0.0
    normal = 0.0
    moment = 0.0
    power = 0.0
    for j in range(stations.shape[0]):
        px, py = pose[j, 0], pose[j, 1]
        v_zeta, v_beta, v_chord = section_air(pose, j, dth, x_ref, ycg, ubx, uby)
        # The beat's dynamic twist (O7, feathering) and its rate.
        th_d, q_d = feathering(pose, j, v_zeta, v_chord, ubx, uby, airspeed)
        twist_j = pose[j, 15] + th_d
        if stations[j, 0] == 0.0:
            cb_j, cz_j = wv[W_CBS], wv[W_CZS]  # Eqs 7, 8: cos beta, cos zeta
        else:
            cb_j, cz_j = wv[W_CBP], wv[W_CZP]
        wgt = 2.0 * stations[j, ST_WEIGHT]  # both wings, trapezoidal span width
        dxb, dyb = px - x_ref, py - ycg
        dxf = dxb * cg_ - dyb * sg_  # cp relative to the cg in the flight-path frame
        dyf = dxb * sg_ + dyb * cg_
        if unsteady:  # O7
            q_c = chord_rate(stations, j, ang, pose, dth) + q_d
            n_load, mu = unsteady_section(
                p, s, s0, lagw, j, N_STATE + N_LAG * j, twist_j + geo, pose[j, 16], q_c, v_beta,
                v_chord, rho, cd0, stall, stage, dt,
            )  # fmt: skip
        else:
            alpha = angle_of_attack(twist_j, geo, v_beta, v_chord)  # Eq. 9
            cl, cd = section_coefficients(
                alpha, p[P_SIGMA], p[P_ALPHA0], cd0, stall, p[P_CLMAX], p[P_KIND]
            )
            n_load, mu = section_loads(rho, pose[j, 16], v_beta, v_chord, cl, cd)
        nzj, muzj = n_load * cb_j, mu * cz_j
        thrust += muzj * wgt  # Eq. 4
        normal += nzj * wgt  # Eq. 5
        # Aerodynamic power of the beat: the work the wing does on the air, -F . u, with u the
        # section's own velocity normal to it and along its chord.
        power -= (n_load * v_beta + mu * v_zeta) * wgt
        moment += (nzj * dxf - muzj * dyf) * wgt  # Eq. 6, nose-up positive
    wing_normal, wing_thrust = normal, thrust  # both wings: the sums of Eqs 4-5
    thrust -= 0.5 * rho * airspeed * airspeed * p[P_CDA]  # body parasite drag (O5)
    tail_moment = 0.0
    if p[P_TAIL] > 0.5:
        # Horizontal tail (an addition; params.Tail).  The air meets its centre of lift with the
        # freestream less the point's velocity from the pitch rate about the moment reference,
        # so its angle of attack carries the pitch-rate term q l_t / V (pitch damping).
        tx, ty = p[P_TAIL_X], p[P_TAIL_Y]
        wxb = ubx + dth * (ty - ycg)
        wyb = uby - dth * (tx - x_ref)
        u_t = math.sqrt(wxb * wxb + wyb * wyb)
        if u_t > 1e-9:
            # Downwash: epsilon = (d eps / d alpha) (vartheta - nu - alpha0), linear in the
            # body angle of attack (Perkins & Hage 1949, Ch. 5); 0 by default (neglected).
            a_t = math.atan2(wyb, -wxb) + p[P_TAIL_INC] - p[P_TAIL_DW] * (geo - p[P_ALPHA0])
            a_l = min(max(a_t, -p[P_TAIL_AMAX]), p[P_TAIL_AMAX])  # lift held beyond Evans's range
            q_t = 0.5 * rho * u_t * u_t
            lift_t = 2.0 * q_t * p[P_TAIL_K] * a_l  # (pi/4) rho U^2 b^2 alpha (Thomas 1993)
            drag_t = q_t * p[P_TAIL_CDS] + 0.5 * lift_t * a_l  # profile + induced L alpha / 2
            # Lift normal to the local air velocity, drag along it (body frame).
            fxb = (lift_t * wyb + drag_t * wxb) / u_t
            fyb = (-lift_t * wxb + drag_t * wyb) / u_t
            thrust += fxb * cg_ - fyb * sg_  # into the flight-path frame of Eqs 1-2
            normal += fxb * sg_ + fyb * cg_
            tail_moment = (tx - x_ref) * fyb - (ty - ycg) * fxb
            moment += tail_moment
    aero_moment = moment  # Eq. 6 (with the tail if it is on), whichever model turns the body
    # position(): Eqs 1-3.
    cn, sn = math.cos(climb), math.sin(climb)
    af = (thrust * cn - normal * sn) / m  # Eq. 1 (forward frame)
    ay = (thrust * sn + normal * cn) / m - p[P_G]  # Eq. 2: the one place gravity is applied
    ax = h * af
    ddzc = 0.0
    if model == MODEL_HANDCRAFTED:
        ddth = ddth_key
    elif model == MODEL_MOMENT:
        ddth = pd_servo(th, dth, setpoint, p[P_KPM], p[P_KDM])  # Eq. 11
        moment = ddth * inertia
    else:
        ddth = moment / inertia  # Eq. 3
        if p[P_SATT] > 0.5:
            # Energy control's attitude loop (docs/model.md, "Sweep model under energy
            # control"): the set-point is a body angle, turned into the trim sweep P_ZFF each
            # control cycle (sweep_attitude.AttitudeLoop); the sweep command is that plus K_q
            # times the body rate, from the least sweep with the normal sign of control
            # (P_ZCLO) to the back stop, and a fast servo (P_KPS, P_KDS) follows it, so the
            # sweep damps the body's pitch oscillation.
            cmd = min(max(p[P_ZFF] + p[P_KQ] * dth, p[P_ZCLO]), p[P_ZHI])
            if th - climb < p[P_AREV]:
                # Below the angle of attack where the wing's lift turns into a down-load the
                # sweep's moment reverses (sweeping back moves the down-load aft: nose-up), so
                # the loop's command would pitch the nose further down: the back stop instead,
                # the sweep that pitches the nose up there (TrimSweeps.alpha_reverse).
                cmd = p[P_ZHI]
            # The pitch mode's frequency grows with the airspeed (its stiffness with V^2), and
            # the servo's with it, so it stays three times as fast.
            r = max(airspeed, 0.5 * p[P_SV0]) / p[P_SV0]
            ddzc = pd_servo(s[S_ZC], s[S_DZC], cmd, p[P_KPS] * r * r, p[P_KDS] * r)
        else:
            ddzc = pd_servo(s[S_ZC], s[S_DZC], setpoint, p[P_KPS], p[P_KDS])  # Eq. 13
    ddeff = 0.0
    if p[P_EFFORT] > 0.5:
        # The effort follows its command as a critically damped second-order actuator, so the
        # wing angles and their rates stay continuous when the command steps each cycle.
        om = p[P_EOMEGA]
        ddeff = pd_servo(s[S_EFF], s[S_DEFF], effort, om * om, 2.0 * om)
    diag[D_THRUST], diag[D_NORMAL], diag[D_MOMENT] = thrust, normal, moment
    for i in range(6):
        diag[D_BS + i] = ang[i]
    diag[D_STROKE], diag[D_PHASE] = wv[W_STROKE], wv[W_PHASE]
    diag[D_CLIMB], diag[D_AIRSPEED], diag[D_AX], diag[D_AY] = climb, airspeed, ax, ay
    diag[D_DDTH], diag[D_FLAP], diag[D_INERTIA] = ddth, wv[W_FLAP], inertia
    diag[D_XCG], diag[D_YCG], diag[D_RHO] = xcg, ycg, rho
    diag[D_AERO_MOMENT], diag[D_TAIL_MOMENT] = aero_moment, tail_moment
    diag[D_POWER] = power
    # One wing's lift (normal to the flight path) and drag (along it, rearward), N.
    diag[D_WING_LIFT], diag[D_WING_DRAG] = 0.5 * wing_normal, -0.5 * wing_thrust
    return s[S_VX], s[S_VY], ax, ay, dth, ddth, s[S_DZC], ddzc, s[S_DEFF], ddeff


@njit(cache=True, fastmath=FASTMATH, inline="always")
def bird_rates(
    km_p, beat, stations, phases, keys, turb, shoulder, ang_tab, pose_tab, wv_tab,
    shared, i, s, setpoint, effort, t, ang, work, twist, pose, wv, diag, lagw, stage, s0, dt,
):  # fmt: skip
    """The rates of state ``s`` at step ``i`` of the tables (time ``t``): from the shared wing
    table row when ``shared``, else from the bird's own wing (``own_wing``, scratch ``ang``,
    ``work``, ``twist``, ``pose``, ``wv``); fills ``diag`` (``derivatives`` for the rest)."""
    if shared:
        return derivatives(
            km_p, stations, keys, turb, s, setpoint, effort, t, ang_tab[i], pose_tab[i],
            wv_tab[i], diag, lagw, stage, s0, dt,
        )  # fmt: skip
    j = min(i, ang_tab.shape[0] - 1)  # under energy control the table has one unused row
    own_wing(
        km_p, beat, stations, phases, shoulder, ang_tab[j], pose_tab[j], wv_tab[j], s, t,
        ang, work, twist, pose, wv,
    )  # fmt: skip
    return derivatives(
        km_p, stations, keys, turb, s, setpoint, effort, t, ang, pose, wv, diag,
        lagw, stage, s0, dt,
    )  # fmt: skip


@njit(cache=True, fastmath=FASTMATH, inline="always")
def bird_impulse(
    km_p, stations, keys, turb, ang_tab, pose_tab, wv_tab, shared, i, s, t, ang, pose, wv, imp
):
    """``air_impulse`` of state ``s`` with the wing of step ``i`` of the shared tables, or the
    bird's own wing last computed into ``ang``/``pose``/``wv``."""
    if shared:
        air_impulse(km_p, stations, keys, turb, s, t, ang_tab[i], pose_tab[i], wv_tab[i], imp)
    else:
        air_impulse(km_p, stations, keys, turb, s, t, ang, pose, wv, imp)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def add_added_mass(row, fx, fy, mz, mass, heading, sweep):
    """Add to a record ``row`` (N_REC,) the added-mass force (fx, fy world; N) and moment mz
    (N m) of the step that starts there."""
    d = 1 + N_STATE
    cn, sn = math.cos(row[d + D_CLIMB]), math.sin(row[d + D_CLIMB])
    ff = heading * fx  # the forward frame x_f = h X
    ft, fn = ff * cn + fy * sn, -ff * sn + fy * cn  # along and normal to the flight path
    row[d + D_THRUST] += ft
    row[d + D_NORMAL] += fn
    row[d + D_WING_LIFT] += 0.5 * fn  # the added mass is the wings'
    row[d + D_WING_DRAG] -= 0.5 * ft
    row[d + D_AX] += fx / mass
    row[d + D_AY] += fy / mass
    row[d + D_AERO_MOMENT] += mz
    if sweep:
        row[d + D_MOMENT] += mz
        row[d + D_DDTH] += mz / row[d + D_INERTIA]
