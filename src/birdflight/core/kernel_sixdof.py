"""The kernel's rigid body in three dimensions (docs/model.md, "Flight in three dimensions").

``rates6`` is ``derivatives`` for a bird with six degrees of freedom: each wing's sections in
3-D with sideslip and body rates, the tail, the body's drag, the inertia tensor and Euler's
equations.  ``simulate_bird6`` advances one bird with Heun's method on the vector states and
its Lie-group form on the attitude quaternion; ``simulate6_parallel`` and ``simulate6_serial``
are its batch runners (``kernel_run.simulate`` picks them when ``P_SIXDOF`` is set).
``evaluate6`` samples held states (the 3-D wind tunnel).

The attitude q turns body vectors into world ones.  The planar state's slots keep their
meaning (``S_DTH`` is the body rate about body z, ``S_TH`` the pitch read from q after each
step); ``layout.SIXDOF`` holds the rest.  The unsteady model (O7) runs per wing: each wing's
N_LAG lag states a station follow after them (right wing, then left; its added mass is planar
only), and both models feather the sections.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit, prange

from .aero import (
    angle_of_attack,
    section_coefficients,
    section_loads,
)
from .atmosphere import density
from .control import MODEL_HANDCRAFTED, MODEL_MOMENT, MODEL_SWEEP, cg_shift, keyframe_eval, pd_servo
from .geometry import ST_FRAC, ST_MASS, ST_WEIGHT, wing_pose_of
from .jit import FASTMATH, borrow, keep
from .kernel_air import air_wind, feathering, unsteady_section
from .kernel_wing import (
    N_POSE,
    PO_CTW,
    PO_DEY,
    PO_KAPPA,
    PO_STW,
    W_BEAT,
    W_CD0,
    W_FLAP,
    W_INERTIA,
    W_PHASE,
    W_STROKE,
    W_TRIG,
    W_XCG,
    W_YCG,
    held_wing,
    own_wing,
    wing_scratch,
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
    N_DIAG,
    N_LAG,
    N_REC,
    N_STATE,
    P_ALPHA0,
    P_AREV,
    P_ASYM,
    P_BANK,
    P_BMEAN,
    P_BMEANP,
    P_BRAKE_DCD,
    P_CDA,
    P_CLMAX,
    P_DA_L,
    P_DA_R,
    P_DB_L,
    P_DB_R,
    P_DT_L,
    P_DT_MAX,
    P_DT_R,
    P_DZ_L,
    P_DZ_MAX,
    P_DZ_R,
    P_E,
    P_EFFORT,
    P_EOMEGA,
    P_F,
    P_G,
    P_G14,
    P_HEADING,
    P_IBH,
    P_IXX,
    P_IXY,
    P_IYY,
    P_K_BETA,
    P_K_PHI,
    P_K_ROLLRATE,
    P_K_ROLLYAW,
    P_K_YAWRATE,
    P_KDM,
    P_KDS,
    P_KIND,
    P_KPM,
    P_KPS,
    P_KQ,
    P_L,
    P_MASS,
    P_MBH,
    P_MODEL,
    P_POLY,
    P_RGAS,
    P_RHO0,
    P_ROCK_A1,
    P_ROCK_A2,
    P_ROCK_A3,
    P_ROCK_B1,
    P_ROCK_B2,
    P_ROCK_B3,
    P_ROCK_E2,
    P_ROCK_E4,
    P_ROCK_E7,
    P_ROCK_S1,
    P_ROCK_S2,
    P_ROCK_V,
    P_ROLL0,
    P_ROLL_LOOP,
    P_ROLL_SCHED,
    P_ROLL_WREF,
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
    P_TAIL_TWIST,
    P_TAIL_X,
    P_TAIL_Y,
    P_UNSTEADY,
    P_XBH,
    P_YAW0,
    P_YAW_SCHED,
    P_YBH,
    P_ZCLO,
    P_ZFF,
    P_ZHI,
    P_ZLIM,
    P_ZLO,
    S3_P,
    S3_QW,
    S3_QX,
    S3_QY,
    S3_QZ,
    S3_R,
    S3_VZ,
    S3_Z,
    S_DEFF,
    S_DTH,
    S_DZC,
    S_EFF,
    S_TH,
    S_VX,
    S_VY,
    S_X,
    S_Y,
    S_ZC,
)

#: Width of a 3-D bird's state: the planar slots, then ``layout.SIXDOF``.
N_STATE6 = S3_R + 1

#: Columns of ``rates6``'s per-section scratch ``lagw`` (2 J, N_LAGW): the unsteady model's
#: three-quarter-chord angle and rate (0, 1), then ``wing_loads``'s section air (2-7).
N_LAGW = 8

#: ``rates6``'s body-frame loads: force x, y, z (N) and moment about x, y, z (N m) about the
#: moment reference, everything the air does (wings, tail, body drag; the moment model's
#: servo is not in it).
F3_FX, F3_FY, F3_FZ, F3_MX, F3_MY, F3_MZ = range(6)
N_F3 = 6

STATUS_OK, STATUS_NONFINITE, STATUS_RUNAWAY, STATUS_TUMBLE = 0, 1, 2, 3
RUNAWAY_SPEED = 150.0  # m/s, as kernel_run
RUNAWAY_RATE = 60.0  # rad/s, as kernel_run


@njit(cache=True, fastmath=FASTMATH, inline="always")
def quat_mul(aw, ax, ay, az, bw, bx, by, bz):
    """The Hamilton product a b of two quaternions."""
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@njit(cache=True, fastmath=FASTMATH, inline="always")
def quat_step(qw, qx, qy, qz, wx, wy, wz, h):
    """q exp(h omega): the attitude q turned by the body-frame rotation vector h omega, made
    unit again (the exponential map of the rotation group)."""
    ax, ay, az = h * wx, h * wy, h * wz
    ang = math.sqrt(ax * ax + ay * ay + az * az)
    c = math.cos(0.5 * ang)
    sn = math.sin(0.5 * ang) / ang if ang > 1e-8 else 0.5 - ang * ang / 48.0  # sin(a/2)/a
    rw, rx, ry, rz = quat_mul(qw, qx, qy, qz, c, ax * sn, ay * sn, az * sn)
    n = 1.0 / math.sqrt(rw * rw + rx * rx + ry * ry + rz * rz)
    return rw * n, rx * n, ry * n, rz * n


@njit(cache=True, fastmath=FASTMATH, inline="always")
def rotation(qw, qx, qy, qz):
    """The rotation matrix of a unit quaternion, body to world, row by row (9 floats)."""
    return (
        1.0 - 2.0 * (qy * qy + qz * qz),
        2.0 * (qx * qy - qw * qz),
        2.0 * (qx * qz + qw * qy),
        2.0 * (qx * qy + qw * qz),
        1.0 - 2.0 * (qx * qx + qz * qz),
        2.0 * (qy * qz - qw * qx),
        2.0 * (qx * qz - qw * qy),
        2.0 * (qy * qz + qw * qx),
        1.0 - 2.0 * (qx * qx + qy * qy),
    )


@njit(cache=True, fastmath=FASTMATH, inline="always")
def euler_angles(qw, qx, qy, qz):
    """(yaw psi, pitch vartheta, roll phi) of R = R_Y(psi) R_Z(vartheta) R_X(phi)."""
    r00, _, _, r10, r11, r12, r20, _, _ = rotation(qw, qx, qy, qz)
    pitch = math.atan2(r10, math.sqrt(r00 * r00 + r20 * r20))
    return math.atan2(-r20, r00), pitch, math.atan2(-r12, r11)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def attitude_of(heading, yaw, pitch, roll):
    """The quaternion of R_h R_Y(yaw) R_Z(pitch) R_X(roll); R_h is the half turn about Y for
    heading -1, built exactly (no cos(pi/2) round-off), else the identity."""
    hw, hy = (0.0, 1.0) if heading < 0.0 else (1.0, 0.0)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    qw, qx, qy, qz = quat_mul(hw, 0.0, hy, 0.0, cy, 0.0, sy, 0.0)
    qw, qx, qy, qz = quat_mul(
        qw, qx, qy, qz, math.cos(0.5 * pitch), 0.0, 0.0, math.sin(0.5 * pitch)
    )
    return quat_mul(qw, qx, qy, qz, math.cos(0.5 * roll), math.sin(0.5 * roll), 0.0, 0.0)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def pose_of(km_p, keys, s, t):
    """The attitude quaternion, the body rates (p, r, q about body x, y, z) and, for the
    hand-crafted model, their keyed rates: the hand-crafted model prescribes the attitude (yaw
    and roll held at their initial values, the pitch keyed), the others integrate it."""
    if int(km_p[P_MODEL]) == MODEL_HANDCRAFTED:
        th, dth, ddth = keyframe_eval(keys, t)
        roll = km_p[P_ROLL0]
        qw, qx, qy, qz = attitude_of(km_p[P_HEADING], km_p[P_YAW0], th, roll)
        sr, cr = math.sin(roll), math.cos(roll)
        # The pitch axis is body z turned back by the roll: omega = dth (0, sin phi, cos phi).
        return qw, qx, qy, qz, 0.0, dth * sr, dth * cr, 0.0, ddth * sr, ddth * cr
    return (
        s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ], s[S3_P], s[S3_R], s[S_DTH], 0.0, 0.0, 0.0,
    )  # fmt: skip


@njit(cache=True, fastmath=FASTMATH, inline="always")
def pose_into(km_p, keys, s, t, kp):
    """``pose_of``'s ten values into ``kp`` (10,): what ``rates6`` reads, so that a caller
    that knows them already (the hand-crafted model's keyed attitude at t, needed by Heun's
    corrector stage and then again by the next step's predictor) computes them once."""
    r = pose_of(km_p, keys, s, t)
    kp[0], kp[1], kp[2], kp[3], kp[4] = r[0], r[1], r[2], r[3], r[4]
    kp[5], kp[6], kp[7], kp[8], kp[9] = r[5], r[6], r[7], r[8], r[9]


@njit(cache=True, fastmath=FASTMATH, inline="always")
def inertia_tensor(km_p, stations, pose, wv):
    """The inertia tensor about the cg in the body frame, (I_xx, I_yy, I_zz, I_xy): the body
    and head's (packed about their own centre of mass) moved to the cg by the parallel-axis
    rule, and every station's mass of both wings at its mid-chord point (pose[:, 17:20]).  The
    mirror wings make I_xz and I_yz zero; I_zz is the planar pitch inertia ``wv[W_INERTIA]``."""
    p = km_p
    xcg, ycg = wv[W_XCG], wv[W_YCG]
    mbh = p[P_MBH]
    dxb, dyb = p[P_XBH] - xcg, p[P_YBH] - ycg
    ixx = p[P_IXX] + mbh * dyb * dyb
    iyy = p[P_IYY] + mbh * dxb * dxb
    ixy = p[P_IXY] - mbh * dxb * dyb
    for j in range(stations.shape[0]):
        m2 = 2.0 * stations[j, ST_MASS]  # both wings
        dx, dy, z = pose[j, 17] - xcg, pose[j, 18] - ycg, pose[j, 19]
        ixx += m2 * (dy * dy + z * z)
        iyy += m2 * (dx * dx + z * z)
        ixy -= m2 * dx * dy
    return ixx, iyy, wv[W_INERTIA], ixy


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wing_loads(
    km_p, stations, ang, pose, sd, times, planar, ubx, uby, ubz, wx, wy, wz, x_ref, ycg, zref,
    geo, cg_, sg_, rho, cd0, airspeed, s, lag0, lagw, lrow, stage, s0, dt,
):  # fmt: skip
    """One wing's loads in the body frame, ``times`` over: force (3), moment about the moment
    reference (3), and the planar sums of Eqs 4-5 and the beat's power.  ``sd`` is +1 for the
    right wing (``pose``), -1 for the left, its mirror (z -> -z).  ``planar``: the lateral
    parts are left out (the mirror wing cancels them).

    Both models feather the sections (O7 item 7, ``kernel_air.feathering``).  The unsteady
    model (O7) reads this wing's lag states from ``s[lag0:]`` (N_LAG a station) and keeps its
    three-quarter-chord angles and rates 2U/c in ``lagw[lrow:lrow + J]``, as
    ``kernel_body.derivatives`` does: at ``stage`` 2 it advances the states of ``s0`` over
    ``dt`` into ``s``.  The chord's nose-up rotation rate is its twist rate and the body's
    rotation about the span axis e, omega . e on the right wing; on the left, the mirror
    image, (-omega_x, -omega_y, omega_z) . e in the right wing's coordinates."""
    p = km_p
    stall = p[P_STALL] > 0.5
    unsteady = p[P_UNSTEADY] > 0.5
    fx = fy = fz = 0.0
    mx = my = mz = 0.0
    thrust = normal = power = 0.0
    uu = ubx * ubx + uby * uby
    n_st = stations.shape[0]
    # Two passes over the stations: the first takes the library calls (Eq. 9's atan2, the
    # feathering's), the second the loads and their sums, which so keep their accumulators
    # in registers instead of saving them around every call.  lagw[lrow + j, 2:8] carries
    # each station's air from the first pass to the second.
    for j in range(n_st):
        u_e = ubx * pose[j, 6] + uby * pose[j, 7]  # the plane freestream along the span
        v_free = math.sqrt(max(uu - u_e * u_e, 0.0))  # V: normal to the span
        rx, ry, rz = pose[j, 0] - x_ref, pose[j, 1] - ycg, sd * pose[j, 2] - zref
        nz_, cz_ = sd * pose[j, 11], sd * pose[j, 14]
        # The section's motion through the plane freestream: the wing's own motion, the body's
        # rotation about the moment reference (O3) and the lateral air (sideslip).
        vx = pose[j, 3] + (wy * rz - wz * ry)
        vy = pose[j, 4] + (wz * rx - wx * rz)
        vz = sd * pose[j, 5] + (wx * ry - wy * rx) - ubz
        v_zeta = vx * pose[j, 12] + vy * pose[j, 13] + vz * cz_  # V_zeta, along the chord
        v_beta = vx * pose[j, 9] + vy * pose[j, 10] + vz * nz_  # V_beta, up positive
        v_chord = v_free + v_zeta
        th_d, q_d = feathering(pose, j, v_zeta, v_chord, ubx, uby, airspeed)  # O7 item 7
        twist_j = pose[j, 15] + th_d
        alpha = 0.0  # Eq. 9: the unsteady sections need only its cosine's sign
        if not unsteady:
            alpha = angle_of_attack(twist_j, geo, v_beta, v_chord)
        k = lrow + j
        lagw[k, 2], lagw[k, 3], lagw[k, 4] = v_zeta, v_beta, v_chord
        lagw[k, 5], lagw[k, 6], lagw[k, 7] = alpha, twist_j, q_d
    for j in range(n_st):
        k = lrow + j
        v_zeta, v_beta, v_chord = lagw[k, 2], lagw[k, 3], lagw[k, 4]
        alpha, twist_j, q_d = lagw[k, 5], lagw[k, 6], lagw[k, 7]
        cb_j, cz_j = pose[j, 10], pose[j, 12]  # Eqs 7, 8: cos beta (n_y), cos zeta (c_x)
        wgt = times * stations[j, ST_WEIGHT]
        rx, ry, rz = pose[j, 0] - x_ref, pose[j, 1] - ycg, sd * pose[j, 2] - zref
        nz_, cz_ = sd * pose[j, 11], sd * pose[j, 14]
        if unsteady:  # O7, as kernel_body.derivatives
            fr = stations[j, ST_FRAC]
            q_c = fr * ang[10] if stations[j, 0] == 0.0 else ang[10] + fr * ang[11]
            q_c += sd * (wx * pose[j, 6] + wy * pose[j, 7]) + wz * pose[j, 8] + q_d
            n_load, mu = unsteady_section(
                p, s, s0, lagw, k, lag0 + N_LAG * j, twist_j + geo, pose[j, 16], q_c,
                v_beta, v_chord, rho, cd0, stall, stage, dt,
            )  # fmt: skip
        else:
            cl, cd = section_coefficients(
                alpha, p[P_SIGMA], p[P_ALPHA0], cd0, stall, p[P_CLMAX], p[P_KIND]
            )
            n_load, mu = section_loads(rho, pose[j, 16], v_beta, v_chord, cl, cd)  # Eqs 7-8
        ft = mu * cz_j * wgt  # Eq. 4: along the flight path
        fn = n_load * cb_j * wgt  # Eq. 5: normal to it
        fxb = ft * cg_ + fn * sg_
        fyb = fn * cg_ - ft * sg_
        fx += fxb
        fy += fyb
        mz += rx * fyb - ry * fxb  # Eq. 6
        if not planar:
            fsd = (n_load * nz_ + mu * cz_) * wgt  # the lateral parts, along body z
            fz += fsd
            mx += ry * fsd - rz * fyb
            my += rz * fxb - rx * fsd
        thrust += ft
        normal += fn
        power -= (n_load * v_beta + mu * v_zeta) * wgt
    return fx, fy, fz, mx, my, mz, thrust, normal, power


@njit(cache=True, fastmath=FASTMATH, inline="always")
def bank_servo(roll, p_rate, bank, k_phi, k_p, dt_max):
    """The bank servo's differential twist (rad, added to the left wing's twist and taken
    from the right's: positive rolls right wing down): proportional to the roll error, less
    the roll rate's share, held within the twist authority (docs/model.md, "Roll control")."""
    err = (bank - roll + math.pi) % (2.0 * math.pi) - math.pi
    return min(max(k_phi * err - k_p * p_rate, -dt_max), dt_max)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def yaw_damper(beta, r_rate, p_rate, k_beta, k_r, k_pr, dz_max):
    """The yaw damper's differential sweep (rad, added to the left wing's sweep and taken
    from the right's: positive yaws the nose left): the sideslip beta and the yaw rate r taken
    off, the roll rate's adverse yaw cancelled (k_pr = N_p / N_s), held within the sweep
    authority (docs/model.md, "Roll control")."""
    return min(max(-k_beta * beta - k_r * r_rate - k_pr * p_rate, -dz_max), dz_max)


#: The flap weights at which the design measures the rocking's amplitude (P_ROCK_E2, E4, E7;
#: ``roll_control.rocking_schedule``), and the speeds, as multiples of the design speed, at
#: which it sets the share taken out (P_ROCK_S1, S2).
ROCKING_EFFORTS = (0.2, 0.4, 0.7)
ROCKING_SPEEDS = (1.25, 1.5)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def beat_rocking_rate(km_p, wv, airspeed, beta):
    """The part of the beat's roll rocking in the sideslip ``beta`` that the yaw damper's
    roll-rate term is not to read, at this instant of the beat (``wv[W_BEAT]``), rad/s: the
    design speed's rocking per rad of sideslip (``roll_control.rocking``, three harmonics)
    times beta, times its amplitude at the flap weight over the full beat's (measured at
    efforts 0.2, 0.4 and 0.7, linear between), times (airspeed / design speed)^2 (the
    sideslip's roll moment grows with the dynamic pressure), times the share taken out at
    this airspeed (``roll_control.rocking_schedule``: 0 at the design speed, linear through
    1.25 and 1.5 times it and on, within 0 and 1); 0 where none was measured (a held first
    phase) (docs/model.md, "The rocking taken out from the wing's own phase")."""
    p = km_p
    v0 = p[P_ROCK_V]
    if v0 <= 0.0 or airspeed <= v0:
        return 0.0
    v1, v2 = ROCKING_SPEEDS
    x = (airspeed / v0 - 1.0) / (v1 - 1.0)  # 0 at the design speed, 1 at v1 times it
    s1, s2 = p[P_ROCK_S1], p[P_ROCK_S2]
    share = s1 * x if x <= 1.0 else s1 + (s2 - s1) * (x - 1.0) * (v1 - 1.0) / (v2 - v1)
    share = min(max(share, 0.0), 1.0)
    if share == 0.0:
        return 0.0
    # The amplitude at the flap weight, linear between the measured knots (0 held, 1 full).
    e1, e2, e3 = ROCKING_EFFORTS
    w = min(max(wv[W_FLAP], 0.0), 1.0)
    if w <= e1:
        amp = p[P_ROCK_E2] * w / e1
    elif w <= e2:
        amp = p[P_ROCK_E2] + (p[P_ROCK_E4] - p[P_ROCK_E2]) * (w - e1) / (e2 - e1)
    elif w <= e3:
        amp = p[P_ROCK_E4] + (p[P_ROCK_E7] - p[P_ROCK_E4]) * (w - e2) / (e3 - e2)
    else:
        amp = p[P_ROCK_E7] + (1.0 - p[P_ROCK_E7]) * (w - e3) / (1.0 - e3)
    ph = 2.0 * math.pi * wv[W_BEAT]
    c1, s1 = math.cos(ph), math.sin(ph)
    c2, s2 = c1 * c1 - s1 * s1, 2.0 * s1 * c1
    c3, s3 = c2 * c1 - s2 * s1, s2 * c1 + c2 * s1
    per_slip = (
        p[P_ROCK_A1] * c1 + p[P_ROCK_B1] * s1 + p[P_ROCK_A2] * c2 + p[P_ROCK_B2] * s2
        + p[P_ROCK_A3] * c3 + p[P_ROCK_B3] * s3
    )  # fmt: skip
    vr = airspeed / v0
    return share * amp * vr * vr * beta * per_slip


@njit(cache=True, fastmath=FASTMATH, inline="always")
def asym_wings(km_p, stations, shoulder, ang, pose_in, wv, pose_r, pose_l, ang_s, dtw_c, dac):
    """Left and right wings that differ (``P_ASYM``): each side's pose from the shared angles
    ``ang`` with its own offsets of dihedral, sweep (both segments) and twist (every section)
    and its beat amplitude (the dihedral's excursion about the beat's mean P_BMEAN scaled by
    the side's factor, in proportion to the flap weight ``wv[W_FLAP]``: exact while the wing beats
    fully or is held, taken from the blended angle during a blend between the two),
    into ``pose_r`` and ``pose_l`` (each in the right wing's coordinates: ``wing_loads``
    mirrors the left), and the mass properties of the whole bird: the cg (x, y, z) and the
    inertia tensor about it (I_xx, I_yy, I_zz, I_xy, I_xz, I_yz).  ``pose_in`` is the shared
    wing's pose: a side's twist is its twist plus the side's offset, whose cos and sin follow
    from the shared twist's (PO_CTW, PO_STW) and the offset's by the angle-sum rules: two
    library calls a side, not two a station."""
    p = km_p
    m = p[P_MASS]
    mbh = p[P_MBH]
    sx, sy, sz = mbh * p[P_XBH], mbh * p[P_YBH], 0.0
    n_st = stations.shape[0]
    for k in range(2):
        sd = 1.0 - 2.0 * k
        pose = pose_r if k == 0 else pose_l
        db = p[P_DB_R] if k == 0 else p[P_DB_L]
        dz = p[P_DZ_R] - dac if k == 0 else p[P_DZ_L] + dac  # dac: the yaw damper's
        dtw = p[P_DT_R] - dtw_c if k == 0 else p[P_DT_L] + dtw_c  # dtw_c: the bank servo's
        da = wv[W_FLAP] * (p[P_DA_R] if k == 0 else p[P_DA_L])
        for q in range(12):
            ang_s[q] = ang[q]
        ang_s[0] += db + da * (ang[0] - p[P_BMEAN])  # Eq. 10's excursions, scaled
        ang_s[1] += db + da * (ang[1] - p[P_BMEANP])
        ang_s[6] += da * ang[6]
        ang_s[7] += da * ang[7]
        ang_s[2] += dz
        ang_s[3] += dz
        o = W_TRIG
        if ang_s[0] == ang[0] and ang_s[1] == ang[1]:  # the shared dihedrals (no offsets)
            sbs, cbs, sbp, cbp = wv[o], wv[o + 1], wv[o + 2], wv[o + 3]
        else:
            sbs, cbs = math.sin(ang_s[0]), math.cos(ang_s[0])
            sbp, cbp = math.sin(ang_s[1]), math.cos(ang_s[1])
        wing_pose_of(ang_s, sbs, cbs, sbp, cbp, stations, shoulder, pose)
        cd, sd_tw = math.cos(dtw), math.sin(dtw)
        for j in range(n_st):
            pose[j, 15] += dtw
            c0, s0 = pose_in[j, PO_CTW], pose_in[j, PO_STW]
            ct, st = c0 * cd - s0 * sd_tw, s0 * cd + c0 * sd_tw  # cos, sin of the twist + dtw
            pose[j, PO_CTW], pose[j, PO_STW] = ct, st
            h = 0.25 * pose[j, 16]  # the mid-chord point, as kernel_wing.wing_body
            pose[j, 17] = pose[j, 0] - h * (pose[j, 12] * ct + pose[j, 9] * st)
            pose[j, 18] = pose[j, 1] - h * (pose[j, 13] * ct + pose[j, 10] * st)
            pose[j, 19] = pose[j, 2] - h * (pose[j, 14] * ct + pose[j, 11] * st)
            mj = stations[j, ST_MASS]
            sx += mj * pose[j, 17]
            sy += mj * pose[j, 18]
            sz += mj * sd * pose[j, 19]
    xcg, ycg, zcg = sx / m, sy / m, sz / m
    dxb, dyb, dzb = p[P_XBH] - xcg, p[P_YBH] - ycg, -zcg
    ixx = p[P_IXX] + mbh * (dyb * dyb + dzb * dzb)
    iyy = p[P_IYY] + mbh * (dxb * dxb + dzb * dzb)
    izz = p[P_IBH] + mbh * (dxb * dxb + dyb * dyb)
    ixy = p[P_IXY] - mbh * dxb * dyb
    ixz = -mbh * dxb * dzb
    iyz = -mbh * dyb * dzb
    for k in range(2):
        sd = 1.0 - 2.0 * k
        pose = pose_r if k == 0 else pose_l
        for j in range(n_st):
            mj = stations[j, ST_MASS]
            dx, dy, dz = pose[j, 17] - xcg, pose[j, 18] - ycg, sd * pose[j, 19] - zcg
            ixx += mj * (dy * dy + dz * dz)
            iyy += mj * (dx * dx + dz * dz)
            izz += mj * (dx * dx + dy * dy)
            ixy -= mj * dx * dy
            ixz -= mj * dx * dz
            iyz -= mj * dy * dz
    return xcg, ycg, zcg, ixx, iyy, izz, ixy, ixz, iyz


@njit(cache=True, fastmath=FASTMATH, inline="always")
def asym_scratch(n_st):
    """``rates6``'s scratch for wings that differ (``P_ASYM`` or the roll loop commanding):
    rows 0..J-1 the right wing's poses, J..2J-1 the left's, row 2J's first 12 entries the
    angles of one side (``asym_wings``).  Allocated once a flight, not at every stage."""
    return np.empty((2 * n_st + 1, N_POSE))


@njit(cache=True, fastmath=FASTMATH, inline="always")
def rates6(
    km_p, stations, shoulder, keys, turb, s, setpoint, effort, t, ang, pose, wv, diag, f3, out,
    lagw, stage, s0, dt, kp, aw,
):  # fmt: skip
    """Rates of the 3-D state ``s`` (N_STATE6,) at time t into ``out``; fills ``diag`` (the
    planar diagnostics, forces resolved in the plane-of-symmetry wind frame) and ``f3``.
    ``kp`` holds ``pose_of(km_p, keys, s, t)`` (``pose_into``): the attitude and body rates;
    ``aw`` (``asym_scratch``) is the scratch of wings that differ (their poses and angles).

    The quaternion's slots of ``out`` are left 0: ``simulate_bird6`` turns the attitude by the
    body rates itself.  ``ang``, ``pose`` and ``wv`` are the right wing's at the same instant
    (``wing``); the left wing is its mirror image.  The unsteady model's lag states (after
    N_STATE6: the right wing's, then the left's) are handled as ``kernel_body.derivatives``
    handles the planar ones, with ``lagw`` (2 J, 2) and ``stage``, ``s0``, ``dt``; with mirror
    wings the left wing's are the right's, copied."""
    p = km_p
    model = int(p[P_MODEL])
    qw, qx, qy, qz, wx, wy, wz = kp[0], kp[1], kp[2], kp[3], kp[4], kp[5], kp[6]
    dwx_k, dwy_k, dwz_k = kp[7], kp[8], kp[9]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(qw, qx, qy, qz)
    # The air's velocity relative to the bird, world and body frames.
    awx, awy, awz = air_wind(km_p, turb, s, t)
    uwx, uwy, uwz = awx - s[S_VX], awy - s[S_VY], awz - s[S3_VZ]
    ubx = r00 * uwx + r10 * uwy + r20 * uwz
    uby = r01 * uwx + r11 * uwy + r21 * uwz
    ubz = r02 * uwx + r12 * uwy + r22 * uwz
    airspeed = math.sqrt(uwx * uwx + uwy * uwy + uwz * uwz)
    u_pl = math.sqrt(ubx * ubx + uby * uby)  # the freestream in the plane of symmetry
    # The body angle of attack (vartheta - nu in the plane) and its cos and sin: the flight
    # path is (cg_, -sg_) in the body frame, its normal (sg_, cg_).
    if u_pl > 1e-9:
        geo = math.atan2(uby, -ubx)
        cg_, sg_ = -ubx / u_pl, uby / u_pl
    else:
        geo, cg_, sg_ = 0.0, 1.0, 0.0
    roll_loop = p[P_ROLL_LOOP] > 0.5
    pose_l = pose
    dtw_c = 0.0
    dac = 0.0
    if roll_loop:  # the bank servo twists the wings apart (its roll: euler_angles's)
        roll = math.atan2(-r12, r11)
        # The twist rolls a beating wing less than a held one (L_delta in proportion to
        # 1 + x w): above the beat weight of cruise the gains grow as its roll falls, so a
        # climb banks as fast as the cruise (roll_control._twist_schedule).
        xs = p[P_ROLL_SCHED]
        fs = max(1.0, (1.0 + p[P_ROLL_WREF] * xs) / (1.0 + wv[W_FLAP] * xs))
        dtw_c = bank_servo(roll, wx, p[P_BANK], fs * p[P_K_PHI], fs * p[P_K_ROLLRATE], p[P_DT_MAX])
        # The yaw damper sweeps one wing back and the other forward: the sideslip (air from
        # the right positive, atan2(-u_z, |u_plane|)) and the yaw rate taken off.
        beta = math.atan2(-ubz, u_pl)
        # Its gains hold for the held wing; a beating wing's sweep yaws it more, so they
        # are scheduled down by the beat weight (docs/model.md, "Roll control").
        sc = 1.0 / (1.0 + wv[W_FLAP] * p[P_YAW_SCHED])
        # Under course control (P_ROLL_LOOP = 2) the bird banks to turn, and its body yaws
        # with the path: the level turn at roll phi turns at g tan(phi) / V about the
        # vertical, r_turn = -g sin(phi) cos(vartheta) / V about body y (docs/model.md,
        # "Turns").  The damper then takes off the yaw rate beyond it: it damps the nose's
        # wandering, not the turn.
        r_turn = 0.0
        if p[P_ROLL_LOOP] > 1.5:
            cos_pitch = math.sqrt(r00 * r00 + r20 * r20)
            r_turn = -p[P_G] * math.sin(roll) * cos_pitch / max(airspeed, 1.0)
        # Its roll-rate term reads the roll rate less a share of the beat's rocking in this
        # sideslip: in step with the beat, that rocking's sweep yaws the bird on average away
        # from the wind, more than the damper holds above the design speed (docs/model.md,
        # "The rocking taken out from the wing's own phase").
        dac = yaw_damper(
            beta,
            wy - r_turn,
            wx - beat_rocking_rate(km_p, wv, airspeed, beta),
            sc * p[P_K_BETA],
            sc * p[P_K_YAWRATE],
            sc * p[P_K_ROLLYAW],
            p[P_DZ_MAX],
        )
    # The loops leave mirror wings mirror when they command nothing (a state in the plane of
    # symmetry, exactly): so a planar flight flown with them keeps the mirror shortcut below
    # and stays in its plane exactly, as without them.
    asym = p[P_ASYM] > 0.5 or dtw_c != 0.0 or dac != 0.0
    pose_in = pose
    if asym:  # the wings differ: each its own pose, the cg off the mid-plane
        n_aw = stations.shape[0]
        pose_r, pose_l, ang_s = aw[:n_aw], aw[n_aw : 2 * n_aw], aw[2 * n_aw, :12]
        xcg, ycg, zcg, ixx, iyy, izz, ixy, ixz, iyz = asym_wings(
            km_p, stations, shoulder, ang, pose_in, wv, pose_r, pose_l, ang_s, dtw_c, dac
        )
        pose = pose_r
        # The feathering's inputs (O7 item 7): the shared wing's heave columns, for both.
        for j in range(stations.shape[0]):
            for c in range(PO_KAPPA, PO_DEY + 1):
                pose_r[j, c] = pose_in[j, c]
                pose_l[j, c] = pose_in[j, c]
    else:
        xcg, ycg, zcg = wv[W_XCG], wv[W_YCG], 0.0
        ixx, iyy, izz, ixy = inertia_tensor(km_p, stations, pose, wv)
        ixz = iyz = 0.0
    x_ref = xcg
    if model == MODEL_SWEEP:  # Eq. 14, as kernel_air.air_frame
        w = 1.0 if p[P_SATT] > 0.5 else wv[W_FLAP]
        x_ref += w * cg_shift(airspeed, p[P_E], p[P_F], p[P_G14], p[P_L])
    rho = density(s[S_Y], p[P_RHO0], p[P_T0], p[P_POLY], p[P_RGAS], p[P_G])
    m = p[P_MASS]
    cd0 = wv[W_CD0]
    if p[P_EFFORT] > 0.5 and s[S_EFF] < 0.0:  # the air brake of energy control
        cd0 += -s[S_EFF] * p[P_BRAKE_DCD]
    # The left wing mirrors the right: with no lateral air and no roll or yaw rate its loads
    # are the right wing's mirrored bit for bit, so the right wing's are counted twice (the
    # same sums, without computing them again) and its lateral parts cancel.
    symmetric = ubz == 0.0 and wx == 0.0 and wy == 0.0 and not asym
    n_st = stations.shape[0]
    lag_r = N_STATE6  # the unsteady model's lag states: the right wing's, then the left's
    lag_l = N_STATE6 + N_LAG * n_st
    fx, fy, fz, mx, my, mz, thrust, normal, power = wing_loads(
        km_p, stations, ang, pose, 1.0, 2.0 if symmetric else 1.0, symmetric, ubx, uby, ubz,
        wx, wy, wz, x_ref, ycg, zcg, geo, cg_, sg_, rho, cd0, airspeed, s, lag_r, lagw, 0,
        stage, s0, dt,
    )  # fmt: skip
    if symmetric and p[P_UNSTEADY] > 0.5:  # the mirror wing's lag is the right wing's
        if stage == 2:
            for q in range(N_LAG * n_st):
                s[lag_l + q] = s[lag_r + q]
        else:
            for j in range(n_st):
                lagw[n_st + j, 0], lagw[n_st + j, 1] = lagw[j, 0], lagw[j, 1]
    if not symmetric:
        fx2, fy2, fz2, mx2, my2, mz2, th2, nm2, pw2 = wing_loads(
            km_p, stations, ang, pose_l, -1.0, 1.0, False, ubx, uby, ubz, wx, wy, wz, x_ref,
            ycg, zcg, geo, cg_, sg_, rho, cd0, airspeed, s, lag_l, lagw, n_st, stage, s0, dt,
        )  # fmt: skip
        fx, fy, fz, mx, my, mz = fx + fx2, fy + fy2, fz + fz2, mx + mx2, my + my2, mz + mz2
        thrust, normal, power = thrust + th2, normal + nm2, power + pw2
    wing_normal, wing_thrust = normal, thrust
    # Body parasite drag (O5) along the whole air velocity.
    kd = 0.5 * rho * airspeed * p[P_CDA]
    fx += kd * ubx
    fy += kd * uby
    fz += kd * ubz
    thrust += kd * (ubx * cg_ - uby * sg_)
    normal += kd * (ubx * sg_ + uby * cg_)
    tail_moment = 0.0
    if p[P_TAIL] > 0.5:
        # The flat horizontal tail (params.Tail): lift in the body's x-y plane from the local
        # air's inclination there (with the pitch-rate term), drag along the local air.
        rtx, rty, rtz = p[P_TAIL_X] - x_ref, p[P_TAIL_Y] - ycg, -zcg
        wxb = ubx - (wy * rtz - wz * rty)
        wyb = uby - (wz * rtx - wx * rtz)
        wzb = ubz - (wx * rty - wy * rtx)
        # A tail twisted by tau about the body axis (right side down positive) has the normal
        # n_t = (0, cos tau, sin tau) and the in-plate lateral s_t = (0, -sin tau, cos tau):
        # its lift tilts sideways, a side force and, behind the cg, a yaw moment.
        ct_, st_ = 1.0, 0.0
        if p[P_TAIL_TWIST] != 0.0:
            ct_, st_ = math.cos(p[P_TAIL_TWIST]), math.sin(p[P_TAIL_TWIST])
        w_n = wyb * ct_ + wzb * st_  # the local air along the plate's normal
        w_s = wzb * ct_ - wyb * st_  # and along its lateral
        u_t = math.sqrt(wxb * wxb + w_n * w_n)
        if u_t > 1e-9:
            a_t = math.atan2(w_n, -wxb) + p[P_TAIL_INC] - p[P_TAIL_DW] * (geo - p[P_ALPHA0])
            a_l = min(max(a_t, -p[P_TAIL_AMAX]), p[P_TAIL_AMAX])
            q_t = 0.5 * rho * u_t * u_t
            lift_t = 2.0 * q_t * p[P_TAIL_K] * a_l  # (pi/4) rho U^2 b^2 alpha (Thomas 1993)
            drag_t = q_t * p[P_TAIL_CDS] + 0.5 * lift_t * a_l
            txb = (lift_t * w_n + drag_t * wxb) / u_t
            tnb = (-lift_t * wxb + drag_t * w_n) / u_t  # along n_t
            tsb = drag_t * w_s / u_t  # the drag's part along the plate's lateral air
            tyb = tnb * ct_ - tsb * st_
            tzb = tnb * st_ + tsb * ct_
            fx += txb
            fy += tyb
            fz += tzb
            thrust += txb * cg_ - tyb * sg_
            normal += txb * sg_ + tyb * cg_
            tail_moment = rtx * tyb - rty * txb
            mx += rty * tzb - rtz * tyb
            my += rtz * txb - rtx * tzb
            mz += tail_moment
    aero_mz = mz
    # Translation: m a = R F + m g, gravity along world -Y at the cg.
    ax = (r00 * fx + r01 * fy + r02 * fz) / m
    ay = (r10 * fx + r11 * fy + r12 * fz) / m - p[P_G]
    az = (r20 * fx + r21 * fy + r22 * fz) / m
    # Rotation: Euler's equations I omega' = M - omega x (I omega) about the cg (gravity has no
    # moment there); the mirror wings leave I_xz = I_yz = 0, so pitch is its own block.
    lx = ixx * wx + ixy * wy + ixz * wz
    ly = ixy * wx + iyy * wy + iyz * wz
    lz = ixz * wx + iyz * wy + izz * wz
    gx = mx - (wy * lz - wz * ly)
    gy = my - (wz * lx - wx * lz)
    gz = mz - (wx * ly - wy * lx)
    det2 = ixx * iyy - ixy * ixy
    if asym:  # the whole tensor: its inverse by cofactors
        c00, c11, c22 = iyy * izz - iyz * iyz, ixx * izz - ixz * ixz, det2
        c01, c02, c12 = ixz * iyz - ixy * izz, ixy * iyz - ixz * iyy, ixy * ixz - ixx * iyz
        det = ixx * c00 + ixy * c01 + ixz * c02
        dwx = (c00 * gx + c01 * gy + c02 * gz) / det
        dwy = (c01 * gx + c11 * gy + c12 * gz) / det
        dwz_free = (c02 * gx + c12 * gy + c22 * gz) / det
    else:  # I_xz = I_yz = 0: pitch is its own block
        dwx = (iyy * gx - ixy * gy) / det2
        dwy = (ixx * gy - ixy * gx) / det2
        dwz_free = gz / izz
    moment = mz
    ddzc = 0.0
    if model == MODEL_HANDCRAFTED:
        dwx, dwy, dwz = dwx_k, dwy_k, dwz_k
    elif model == MODEL_MOMENT:
        th = math.atan2(r10, math.sqrt(r00 * r00 + r20 * r20))  # the pitch vartheta
        dwz = pd_servo(th, wz, setpoint, p[P_KPM], p[P_KDM])  # Eq. 11: the servo sets the pitch
        moment = dwz * izz
        if asym:  # roll and yaw with the servo's pitch acceleration given
            rx_, ry_ = gx - ixz * dwz, gy - iyz * dwz
            dwx = (iyy * rx_ - ixy * ry_) / det2
            dwy = (ixx * ry_ - ixy * rx_) / det2
    else:
        dwz = dwz_free  # Eq. 3 about body z
        if p[P_SATT] > 0.5:  # energy control's attitude loop, as kernel_body.derivatives
            cmd = min(max(p[P_ZFF] + p[P_KQ] * wz, p[P_ZCLO]), p[P_ZHI])
            if geo < p[P_AREV]:
                cmd = p[P_ZHI]
            rr = max(airspeed, 0.5 * p[P_SV0]) / p[P_SV0]
            ddzc = pd_servo(s[S_ZC], s[S_DZC], cmd, p[P_KPS] * rr * rr, p[P_KDS] * rr)
        else:
            ddzc = pd_servo(s[S_ZC], s[S_DZC], setpoint, p[P_KPS], p[P_KDS])  # Eq. 13
    ddeff = 0.0
    if p[P_EFFORT] > 0.5:
        om = p[P_EOMEGA]
        ddeff = pd_servo(s[S_EFF], s[S_DEFF], effort, om * om, 2.0 * om)
    for q in range(out.shape[0]):
        out[q] = 0.0
    out[S_X], out[S_Y], out[S3_Z] = s[S_VX], s[S_VY], s[S3_VZ]
    out[S_VX], out[S_VY], out[S3_VZ] = ax, ay, az
    out[S3_P], out[S3_R], out[S_DTH] = dwx, dwy, dwz
    out[S_ZC], out[S_DZC], out[S_EFF], out[S_DEFF] = s[S_DZC], ddzc, s[S_DEFF], ddeff
    f3[F3_FX], f3[F3_FY], f3[F3_FZ] = fx, fy, fz
    f3[F3_MX], f3[F3_MY], f3[F3_MZ] = mx, my, aero_mz
    diag[D_THRUST], diag[D_NORMAL], diag[D_MOMENT] = thrust, normal, moment
    for i in range(6):
        diag[D_BS + i] = ang[i]
    diag[D_STROKE], diag[D_PHASE] = wv[W_STROKE], wv[W_PHASE]
    if airspeed > 1e-9:  # the climb angle of the air path
        climb = math.atan2(-uwy, math.sqrt(uwx * uwx + uwz * uwz))
    else:
        climb = math.atan2(r10, math.sqrt(r00 * r00 + r20 * r20))
    diag[D_CLIMB], diag[D_AIRSPEED], diag[D_AX], diag[D_AY] = climb, airspeed, ax, ay
    diag[D_DDTH], diag[D_FLAP], diag[D_INERTIA] = dwz, wv[W_FLAP], izz
    diag[D_XCG], diag[D_YCG], diag[D_RHO] = xcg, ycg, rho
    diag[D_AERO_MOMENT], diag[D_TAIL_MOMENT] = aero_mz, tail_moment
    diag[D_POWER] = power
    diag[D_WING_LIFT], diag[D_WING_DRAG] = 0.5 * wing_normal, -0.5 * wing_thrust


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wing_at(
    km_p, beat, stations, phases, shoulder, ang_tab, pose_tab, wv_tab, shared, i, s, t,
    ang, work, twist, pose, wv,
):  # fmt: skip
    """The bird's wing at step ``i``: the shared tables' row, or its own (``own_wing``)."""
    if shared:
        return ang_tab[i], pose_tab[i], wv_tab[i]
    j = min(i, ang_tab.shape[0] - 1)
    own_wing(
        km_p, beat, stations, phases, shoulder, ang_tab[j], pose_tab[j], wv_tab[j], s, t,
        ang, work, twist, pose, wv,
    )  # fmt: skip
    return ang, pose, wv


@njit(cache=True, fastmath=FASTMATH, inline="always")
def set_keyed_attitude(km_p, keys, s, t):
    """The hand-crafted model's attitude and body rates at time t written into ``s``."""
    qw, qx, qy, qz, wx, wy, wz, _, _, _ = pose_of(km_p, keys, s, t)
    s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ] = qw, qx, qy, qz
    s[S3_P], s[S3_R], s[S_DTH] = wx, wy, wz


@njit(cache=True, fastmath=FASTMATH)
def simulate_bird6(
    km_p, beat, stations, phases, keys, turb, shoulder, ang_tab, pose_tab, wv_tab,
    s, setpoint, effort, i0, dt, n_steps, rec, rec_every,
):  # fmt: skip
    """``kernel_run.simulate_bird`` for a bird with six degrees of freedom (``s`` is
    (N_STATE6,)); returns (status, failing step).

    Heun's method on every vector state; on the attitude its Lie-group form: the predictor
    q exp(dt omega_n), the corrector q exp(dt (omega_n + omega_p) / 2), each made unit."""
    n_st = stations.shape[0]
    model = int(km_p[P_MODEL])
    handcrafted = model == MODEL_HANDCRAFTED
    shared = model != MODEL_SWEEP and km_p[P_EFFORT] < 0.5
    n_rows = rec.shape[0]
    ns = s.shape[0]
    # Every array as a view without a reference count (``jit.borrow``, as in
    # ``kernel_run.simulate_bird``): the caller holds the arguments, ``keep`` the scratch.
    km_p, beat, stations, phases = borrow(km_p), borrow(beat), borrow(stations), borrow(phases)
    keys, turb, shoulder = borrow(keys), borrow(turb), borrow(shoulder)
    ang_tab, pose_tab, wv_tab = borrow(ang_tab), borrow(pose_tab), borrow(wv_tab)
    s, rec = borrow(s), borrow(rec)
    scratch = np.zeros(3 * ns + N_F3 + 2 * N_DIAG + 20)
    k1, k2, tmp = (
        borrow(scratch[:ns]),
        borrow(scratch[ns : 2 * ns]),
        borrow(scratch[2 * ns : 3 * ns]),
    )
    o = 3 * ns + N_F3
    f3 = borrow(scratch[3 * ns : o])
    diag, diag2 = borrow(scratch[o : o + N_DIAG]), borrow(scratch[o + N_DIAG : o + 2 * N_DIAG])
    o += 2 * N_DIAG
    kp, kp2 = borrow(scratch[o : o + 10]), borrow(scratch[o + 10 : o + 20])  # pose_into's
    wing_own = wing_scratch(n_st)
    ang, work = borrow(wing_own[0]), borrow(wing_own[1])
    twist, pose, wv = borrow(wing_own[2]), borrow(wing_own[3]), borrow(wing_own[4])
    unsteady = km_p[P_UNSTEADY] > 0.5
    lagw = np.empty((2 * n_st, N_LAGW))
    aw_own = asym_scratch(n_st)
    aw = borrow(aw_own)
    row = 0
    if handcrafted:
        set_keyed_attitude(km_p, keys, s, i0 * dt)
        pose_into(km_p, keys, s, i0 * dt, kp)
    for i in range(n_steps + 1):
        t = (i0 + i) * dt
        t_next = (i0 + i + 1) * dt
        a_, p_, w_ = wing_at(
            km_p, beat, stations, phases, shoulder, ang_tab, pose_tab, wv_tab, shared, i, s, t,
            ang, work, twist, pose, wv,
        )  # fmt: skip
        if not handcrafted:  # (the hand-crafted attitude at t: the last step's kp2)
            pose_into(km_p, keys, s, t, kp)
        rates6(
            km_p, stations, shoulder, keys, turb, s, setpoint, effort, t, a_, p_, w_, diag, f3, k1,
            lagw, 1, s, dt, kp, aw,
        )  # fmt: skip
        if (i % rec_every == 0 or i == n_steps) and row < n_rows:
            if i == n_steps:
                row = n_rows - 1
            rec[row, 0] = t
            for q in range(N_STATE):
                rec[row, 1 + q] = s[q]
            for q in range(N_DIAG):
                rec[row, 1 + N_STATE + q] = diag[q]
            for q in range(N_STATE, ns):
                rec[row, N_REC + q - N_STATE] = s[q]
            row += 1
        if i == n_steps:
            break
        for q in range(ns):
            tmp[q] = s[q] + dt * k1[q]
        if not handcrafted:  # (the hand-crafted attitude is the keys', at every instant)
            tmp[S3_QW], tmp[S3_QX], tmp[S3_QY], tmp[S3_QZ] = quat_step(
                s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ], s[S3_P], s[S3_R], s[S_DTH], dt
            )
        a_, p_, w_ = wing_at(
            km_p, beat, stations, phases, shoulder, ang_tab, pose_tab, wv_tab, shared, i + 1,
            tmp, t_next, ang, work, twist, pose, wv,
        )  # fmt: skip
        pose_into(km_p, keys, tmp, t_next, kp2)
        rates6(
            km_p, stations, shoulder, keys, turb, tmp, setpoint, effort, t_next, a_, p_, w_,
            diag2, f3, k2, lagw, 2, s, dt, kp2, aw,
        )  # fmt: skip
        qw, qx, qy, qz = s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ]
        if not handcrafted:
            hx = 0.5 * (s[S3_P] + tmp[S3_P])
            hy = 0.5 * (s[S3_R] + tmp[S3_R])
            hz = 0.5 * (s[S_DTH] + tmp[S_DTH])
            qw, qx, qy, qz = quat_step(qw, qx, qy, qz, hx, hy, hz, dt)
        for q in range(ns):
            s[q] += 0.5 * dt * (k1[q] + k2[q])
        if unsteady:  # the lag states the corrector advanced (exponential integration)
            for q in range(N_STATE6, ns):
                s[q] = tmp[q]
        s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ] = qw, qx, qy, qz
        if handcrafted:  # the attitude is given, not integrated: the keys' at t_next (kp2)
            s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ] = kp2[0], kp2[1], kp2[2], kp2[3]
            s[S3_P], s[S3_R], s[S_DTH] = kp2[4], kp2[5], kp2[6]
            for q in range(10):
                kp[q] = kp2[q]
        r00, _, _, r10, _, _, r20, _, _ = rotation(s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ])
        s[S_TH] = math.atan2(r10, math.sqrt(r00 * r00 + r20 * r20))  # the pitch
        if km_p[P_ZLIM] > 0.5:  # joint stops of the controlled sweep, as kernel_run
            if s[S_ZC] < km_p[P_ZLO]:
                s[S_ZC] = km_p[P_ZLO]
                s[S_DZC] = max(s[S_DZC], 0.0)
            elif s[S_ZC] > km_p[P_ZHI]:
                s[S_ZC] = km_p[P_ZHI]
                s[S_DZC] = min(s[S_DZC], 0.0)
        if km_p[P_EFFORT] > 0.5:
            if s[S_EFF] < -1.0:
                s[S_EFF] = -1.0
                s[S_DEFF] = max(s[S_DEFF], 0.0)
            elif s[S_EFF] > 1.0:
                s[S_EFF] = 1.0
                s[S_DEFF] = min(s[S_DEFF], 0.0)
        for q in range(ns):
            if not math.isfinite(s[q]):
                return STATUS_NONFINITE, i + 1
        vx, vy, vz = s[S_VX], s[S_VY], s[S3_VZ]
        speed2 = vx * vx + vy * vy + vz * vz
        if (
            speed2 > RUNAWAY_SPEED**2
            or abs(s[S_DTH]) > RUNAWAY_RATE
            or abs(s[S3_P]) > RUNAWAY_RATE
            or abs(s[S3_R]) > RUNAWAY_RATE
            or abs(s[S_DZC]) > RUNAWAY_RATE
        ):
            return STATUS_RUNAWAY, i + 1
        if speed2 > 1.0:
            # Tumbling: the body axis more than 90 deg from the ground path (kernel_run).
            r00, _, _, r10, _, _, r20, _, _ = rotation(s[S3_QW], s[S3_QX], s[S3_QY], s[S3_QZ])
            if r00 * vx + r10 * vy + r20 * vz < 0.0:
                return STATUS_TUMBLE, i + 1
    keep(scratch)
    keep(aw_own)
    keep(wing_own[0])
    keep(wing_own[1])
    keep(wing_own[2])
    keep(wing_own[3])
    keep(wing_own[4])
    return STATUS_OK, 0


def _batch6(
    km_p, beat, stations, phases, keys, turb, shoulder, tabs, states, setpoints, efforts,
    i0, dt, n_steps, rec, rec_every, status, fail_step,
):  # fmt: skip
    """``simulate_bird6`` over a batch (``kernel_run._batch``'s 3-D twin)."""
    for b in prange(states.shape[0]):
        status[b], fail_step[b] = simulate_bird6(
            km_p, beat, stations, phases, keys, turb, shoulder, tabs[0], tabs[1], tabs[2],
            states[b], setpoints[b], efforts[b], i0, dt, n_steps, rec[b], rec_every,
        )  # fmt: skip


def _compiled(f, name, parallel):
    """``f`` compiled as ``name`` (see ``kernel_run._compiled``: one cache entry each)."""
    g = types.FunctionType(f.__code__, f.__globals__, name, f.__defaults__, f.__closure__)
    g.__qualname__ = name
    g.__doc__ = f.__doc__
    return njit(cache=True, parallel=parallel)(g)


simulate6_parallel = _compiled(_batch6, "simulate6_parallel", True)
simulate6_serial = _compiled(_batch6, "simulate6_serial", False)


#: ``evaluate6``'s states a chunk: its scratch is allocated once a chunk.
EVAL_CHUNK = 8


@njit(cache=True, parallel=True)
def evaluate6(km_p, beat, stations, phases, keys, turb, shoulder, states, times, setpoints, out):
    """The air's body-frame loads (``F3_*``: force, and moment about the moment reference) on
    each held 3-D state ``states[b]`` at ``times[b]``, into ``out`` (n, N_F3): the 3-D wind
    tunnel's sampler.

    The states go in chunks of EVAL_CHUNK (b = c, c + n_chunks, ...), each chunk with its own
    scratch allocated once, not once a state: the wing's, the rates', ``pose_into``'s and
    ``asym_scratch``.  Each state's loads are computed alone, so the chunking does not change
    them.  (The chunk is a fixed size, not one a thread: ``numba.get_num_threads`` in a
    compiled function is a ctypes pointer, which Numba's cache cannot keep.)"""
    n_st = stations.shape[0]
    n = states.shape[0]
    n_chunks = (n + EVAL_CHUNK - 1) // EVAL_CHUNK
    for c in prange(n_chunks):
        ang, work, twist, pose, wv = wing_scratch(n_st)
        rate = np.empty(states.shape[1])
        diag = np.empty(N_DIAG)
        lagw = np.empty((2 * n_st, N_LAGW))
        kp = np.empty(10)
        aw = asym_scratch(n_st)
        for b in range(c, n, n_chunks):
            s = states[b]
            # (under energy control, P_EFFORT, the state's own effort; else the full beat)
            held_wing(
                km_p, beat, stations, phases, shoulder, s, times[b], ang, work, twist, pose, wv
            )
            pose_into(km_p, keys, s, times[b], kp)
            rates6(
                km_p, stations, shoulder, keys, turb, s, setpoints[b], 1.0, times[b], ang, pose,
                wv, diag, out[b], rate, lagw, 1, s, 0.0, kp, aw,
            )  # fmt: skip


@njit(cache=True, fastmath=FASTMATH)
def settle6(km_p, beat, stations, phases, keys, turb, shoulder, states, t, setpoints):
    """The unsteady model's lag states of each 3-D state ``states[b]`` set steady at time t
    (``kernel_run.settle_lag``'s twin): each wing's lagged angles equal to its
    three-quarter-chord angles of that instant."""
    n_st = stations.shape[0]
    lagw = np.empty((2 * n_st, N_LAGW))
    ang, work, twist, pose, wv = wing_scratch(n_st)
    diag = np.empty(N_DIAG)
    f3 = np.empty(N_F3)
    kp = np.empty(10)
    aw = asym_scratch(n_st)
    for b in range(states.shape[0]):
        s = states[b]
        rate = np.empty(s.shape[0])
        held_wing(km_p, beat, stations, phases, shoulder, s, t, ang, work, twist, pose, wv)
        pose_into(km_p, keys, s, t, kp)
        rates6(
            km_p, stations, shoulder, keys, turb, s, setpoints[b], s[S_EFF], t, ang, pose, wv,
            diag, f3, rate, lagw, 1, s, 0.0, kp, aw,
        )  # fmt: skip
        for j in range(2 * n_st):
            for q in range(N_LAG):
                s[N_STATE6 + N_LAG * j + q] = lagw[j, 0]


def initial_state6(
    heading: float,
    position: tuple[float, float, float],
    speed: float,
    climb: float,
    body_angle: float,
    roll: float,
    yaw: float,
    sideslip: float,
    sweep: float,
    n: int = 1,
) -> np.ndarray:
    """(n, N_STATE6) initial 3-D states.  The velocity's direction is the climb angle above
    the horizontal, turned from the heading by the yaw less the sideslip (a sideslip beta > 0
    carries the bird to the right of its nose: the air meets it from the right)."""
    s = np.zeros((n, N_STATE6))
    s[:, S_X], s[:, S_Y], s[:, S3_Z] = position
    # The velocity: heading h along X, turned about Y by (yaw - sideslip) (nose left positive).
    psi_v = yaw - sideslip
    vh = speed * math.cos(climb)
    s[:, S_VX] = heading * vh * math.cos(psi_v)
    s[:, S_VY] = speed * math.sin(climb)
    s[:, S3_VZ] = -heading * vh * math.sin(psi_v)
    q = attitude_of(float(heading), yaw, body_angle, roll)
    s[:, S3_QW], s[:, S3_QX], s[:, S3_QY], s[:, S3_QZ] = q
    s[:, S_TH] = euler_angles(*q)[1]
    s[:, S_ZC] = sweep
    s[:, S_EFF] = 1.0
    return s


__all__ = [
    "F3_FX",
    "F3_FY",
    "F3_FZ",
    "F3_MX",
    "F3_MY",
    "F3_MZ",
    "N_F3",
    "N_STATE6",
    "asym_scratch",
    "attitude_of",
    "bank_servo",
    "euler_angles",
    "evaluate6",
    "inertia_tensor",
    "initial_state6",
    "pose_into",
    "quat_mul",
    "quat_step",
    "rates6",
    "rotation",
    "settle6",
    "simulate6_parallel",
    "simulate6_serial",
    "simulate_bird6",
    "yaw_damper",
    "beat_rocking_rate",
    "ROCKING_EFFORTS",
    "ROCKING_SPEEDS",
]
