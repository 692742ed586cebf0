"""The kernel's wing motion (paper Fig. 7, wing()): the wing's angles, the sections' poses, the
cg and the pitch inertia at an instant.

``wing`` computes them for one instant; ``wing_table`` and ``angle_table`` tabulate what every
bird of a batch shares over an interval; ``sweep_wing``, ``own_wing`` and ``held_wing`` give
one bird's wing when it depends on the bird's own state (its sweep control or its effort).
Their per-instant results go into ``wv`` (the ``W_*`` slots below).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .control import MODEL_SWEEP
from .geometry import ST_MASS, ST_R, ST_SEG, wing_pose_of
from .jit import FASTMATH, borrow, keep
from .kinematics import PH_CD0, blended, phase_index, wing_motion
from .layout import (
    P_EFFORT,
    P_IBH,
    P_MASS,
    P_MBH,
    P_MODEL,
    P_XBH,
    P_YBH,
    S_DEFF,
    S_DZC,
    S_EFF,
    S_ZC,
)

# Per-instant wing quantities shared by all birds of a batch (unless the sweep model makes them
# depend on each bird's state): flap weight, stroke, Cd0, phase, cg, inertia, segment cosines,
# and the sines and cosines of the two dihedrals (sin beta_s, cos beta_s, sin beta_p, cos beta_p
# from W_TRIG on), which the sweep model's birds share; then where the beat is, T / P from 0 at
# the downstroke's start to 1 (``kinematics.wing_motion``; the yaw damper's rocking,
# ``kernel_sixdof.beat_rocking_rate``).
W_FLAP, W_STROKE, W_CD0, W_PHASE, W_XCG, W_YCG, W_INERTIA, W_CBS, W_CBP, W_CZS, W_CZP = range(11)
W_TRIG = 11
W_BEAT = 15

N_WING = 16

#: wing_pose's 17 columns, then the mid-chord point (x, y, z) of each station, then the
#: feathering's inputs (``section_heave``): its share kappa, the heave velocity h, its rate h',
#: the rate of the chordwise velocity V_zeta from the wing's motion, and the span direction's
#: rate (x, y); then the cos and sin of the station's twist, pose[:, 15] (``wing_body``).
N_POSE = 28
PO_KAPPA, PO_HEAVE, PO_DHEAVE, PO_DVZETA, PO_DEX, PO_DEY = 20, 21, 22, 23, 24, 25
PO_CTW, PO_STW = 26, 27

#: The wing angles' array: the six angles and their rates (``kinematics.wing_motion``), then
#: the dihedrals' and sweeps' accelerations (``kinematics.wing_motion``, feathering).
N_ANG = 16

#: The packed beat's feathering shares at the shoulder and at the tip (``kernel_pack``).
B_FEATHER_ROOT, B_FEATHER_TIP = 17, 18


@njit(cache=True, fastmath=FASTMATH)
def feathering_on(beat):
    """Whether the beat feathers the wing (docs/model.md, O7, dynamic twist)."""
    return beat[B_FEATHER_ROOT] != 0.0 or beat[B_FEATHER_TIP] != 0.0


@njit(cache=True, fastmath=FASTMATH)
def section_heave(beat, ang, stations, pose):
    """The feathering's inputs of each station into ``pose[:, 20:26]`` (docs/model.md, O7):
    its share kappa, linear along the wing from the shoulder (``beat[17]``) to the tip
    (``beat[18]``); the heave velocity h (m/s, up positive) of its quarter-chord point from the
    wing's own motion, along the section normal, and its rate h' (m/s^2); the rate of V_zeta,
    the same motion's velocity along the chord; and the rate of the span direction e (x, y).

    With e, n, c a segment's span direction, normal and chord (``geometry.segment_frame``),
    e' . n = cos(zeta) beta' and e' . c = -zeta', so a secondaries' station at r has
    h = r cos(zeta_s) beta_s' and V_zeta = -r zeta_s'.  A primaries' station is carried by the
    wrist at span_s as well: h = span_s H + r cos(zeta_p) beta_p', V_zeta = span_s Q - r zeta_p'
    with e_s' . n_p = H = cos(zeta_s) beta_s' cos(beta_s - beta_p) + sin(zeta_s) zeta_s'
    sin(beta_p - beta_s) and e_s' . c_p = Q = -zeta_s' A + cos(zeta_s) sin(zeta_p) beta_s'
    sin(beta_p - beta_s), A = cos(zeta_s) cos(zeta_p) + sin(zeta_s) sin(zeta_p)
    cos(beta_s - beta_p).  The rates are their time derivatives, with the angles'
    accelerations in ``ang[12:16]`` (``kinematics.wing_motion``).  Without feathering
    the columns keep the zeros ``wing_body`` wrote."""
    n_st = stations.shape[0]
    if not feathering_on(beat):
        return  # wing_body left the columns at zero
    span_s, span_p = 0.0, 0.0
    for j in range(n_st):
        if stations[j, ST_SEG] == 0.0:
            span_s = max(span_s, stations[j, ST_R])
        else:
            span_p = max(span_p, stations[j, ST_R])
    bs, bp, zs, zp = ang[0], ang[1], ang[2], ang[3]
    dbs, dbp, dzs, dzp = ang[6], ang[7], ang[8], ang[9]
    ddbs, ddbp, ddzs, ddzp = ang[12], ang[13], ang[14], ang[15]
    czs, szs, czp, szp = math.cos(zs), math.sin(zs), math.cos(zp), math.sin(zp)
    sbs, cbs, sbp, cbp = math.sin(bs), math.cos(bs), math.sin(bp), math.cos(bp)
    cd, sd = math.cos(bs - bp), math.sin(bp - bs)  # cos(beta_s - beta_p), sin(beta_p - beta_s)
    dcd, dsd = sd * (dbs - dbp), cd * (dbp - dbs)  # their rates
    hs = czs * dbs  # h per unit r, secondaries
    dhs = czs * ddbs - szs * dzs * dbs
    hw = czs * dbs * cd + szs * dzs * sd  # H
    dhw = dhs * cd + czs * dbs * dcd + (czs * dzs * dzs + szs * ddzs) * sd + szs * dzs * dsd
    dhp = czp * ddbp - szp * dzp * dbp  # (h per unit r on the primaries: cos(zeta_p) beta_p')
    am = czs * czp + szs * szp * cd  # A
    dam = (
        -szs * dzs * czp - czs * szp * dzp
        + (czs * dzs * szp + szs * czp * dzp) * cd + szs * szp * dcd
    )  # fmt: skip
    dbq = (
        (-szs * dzs * szp * dbs + czs * czp * dzp * dbs + czs * szp * ddbs) * sd
        + czs * szp * dbs * dsd
    )  # fmt: skip
    dq = -ddzs * am - dzs * dam + dbq  # Q'
    # e' (x, y) of each segment: e = (-sin zeta, cos zeta sin beta, ...).
    dexs, deys = -czs * dzs, czs * cbs * dbs - szs * sbs * dzs
    dexp, deyp = -czp * dzp, czp * cbp * dbp - szp * sbp * dzp
    k0, k1 = beat[B_FEATHER_ROOT], beat[B_FEATHER_TIP]
    for j in range(n_st):
        r = stations[j, ST_R]
        if stations[j, ST_SEG] == 0.0:
            dist = r
            h, dh, dvz, dex, dey = r * hs, r * dhs, -r * ddzs, dexs, deys
        else:
            dist = span_s + r
            h = span_s * hw + r * czp * dbp
            dh = span_s * dhw + r * dhp
            dvz, dex, dey = span_s * dq - r * ddzp, dexp, deyp
        pose[j, PO_KAPPA] = k0 + (k1 - k0) * dist / (span_s + span_p)
        pose[j, PO_HEAVE], pose[j, PO_DHEAVE], pose[j, PO_DVZETA] = h, dh, dvz
        pose[j, PO_DEX], pose[j, PO_DEY] = dex, dey


@njit(cache=True, fastmath=FASTMATH)
def wing(km_p, beat, stations, phases, shoulder, t, zc, dzc, eff, deff, ang, work, twist, pose, wv):
    """wing() of Fig. 7: angles, section poses, cg and pitch inertia at time t.

    Fills ``ang`` (12,), ``pose`` (J, N_POSE) and ``wv`` (N_WING,); ``work`` (12,) and ``twist``
    (J, 2), or (J, 3) to keep the last twists (``twist_trig``), are scratch.  Depends on the
    bird's state only through the sweep control (zc, dzc), which only the sweep model uses,
    and the flapping effort (eff, deff), which only energy control moves from 1.
    """
    sweep_model = int(km_p[P_MODEL]) == MODEL_SWEEP
    feather = feathering_on(beat)
    if feather and (ang.shape[0] < N_ANG or work.shape[0] < N_ANG):
        raise ValueError("the feathering needs ang and work of N_ANG (16) entries")
    wing_angles(beat, phases, t, sweep_model, feather, zc, dzc, eff, deff, ang, work, wv)
    wing_from_angles(km_p, beat, stations, shoulder, ang, twist, pose, wv)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wing_angles(beat, phases, t, sweep_model, feather, zc, dzc, eff, deff, ang, work, wv):
    """wing()'s first half: the angles (with the feathering their accelerations, from one
    preamble) into ``ang``, and the beat's weight, stroke, profile drag and phase into ``wv``."""
    flap, stroke, place = wing_motion(
        t, beat, phases, sweep_model, zc, dzc, eff, deff, ang, work, feather
    )
    cd0, _ = blended(phases, t, PH_CD0)
    wv[W_FLAP], wv[W_STROKE], wv[W_CD0], wv[W_PHASE] = flap, stroke, cd0, phase_index(phases, t)
    wv[W_BEAT] = place


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wing_from_angles(km_p, beat, stations, shoulder, ang, twist, pose, wv):
    """wing()'s second half: what follows from the angles alone, the section poses, cg and
    inertia (``wing_body``) and each section's heave (``section_heave``)."""
    wing_body(km_p, stations, shoulder, ang, pose, wv, twist, True)
    section_heave(beat, ang, stations, pose)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wing_scratch(n_st):
    """The scratch arrays of one bird's wing() for ``n_st`` stations: angles, rates and
    accelerations (N_ANG,), their work space (N_ANG,), the twists' cos and sin and the twist
    they belong to (J, 3; NaN: none yet, ``twist_trig``), the section poses (J, N_POSE) and
    the per-instant wing quantities (N_WING,)."""
    return (
        np.zeros(N_ANG),
        np.zeros(N_ANG),
        np.full((n_st, 3), np.nan),
        np.empty((n_st, N_POSE)),
        np.empty(N_WING),
    )


@njit(cache=True, fastmath=FASTMATH, inline="always")
def same_bits(x, y):
    """Whether two floats are the same number bit for bit (a zero's sign too; a NaN is
    never the same): whatever is computed from one is what is computed from the other."""
    return x == y and math.copysign(1.0, x) == math.copysign(1.0, y)


@njit(cache=True, fastmath=FASTMATH)
def twist_trig(pose, out):
    """cos and sin of each station's twist (pose[:, 15]) into ``out`` (J, 2), or (J, 3) with
    the twist they belong to kept in column 2 (``wing_scratch``; NaN at first).

    No library call where it would give what is there: with column 2, a twist the same as
    the last one's bit for bit keeps its cos and sin (the twist ramps of Sect. 4.1 hold each
    stroke's twist between them, and a held pose holds it); a twist of exactly 0 (the
    shoulder's station, ``geometry.wing_pose``: 0 times the secondaries' twist) has
    cos(+-0) = 1 and sin(+-0) = +-0 exactly, the zero's sign kept as the library keeps it."""
    cache = out.shape[1] > 2
    for j in range(pose.shape[0]):
        tw = pose[j, 15]
        if cache:
            if same_bits(tw, out[j, 2]):
                continue
            out[j, 2] = tw
        if tw == 0.0:
            out[j, 0], out[j, 1] = 1.0, tw
        else:
            out[j, 0], out[j, 1] = math.cos(tw), math.sin(tw)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def same_angles(a, b):
    """Whether the wing-angle rows ``a`` and ``b`` (N_ANG,) hold the same numbers bit for
    bit (a zero's sign too; a NaN is never the same), so that everything wing() derives from
    them is the same too."""
    for q in range(a.shape[0]):
        if not same_bits(a[q], b[q]):
            return False
    return True


@njit(cache=True, fastmath=FASTMATH)
def wing_body(km_p, stations, shoulder, ang, pose, wv, twist, own_twist):
    """The part of wing() that follows from the angles ``ang``: section poses, cg and pitch
    inertia (fills ``pose`` and ``wv`` from W_XCG on).  ``twist`` (J, 2) holds the cos and sin
    of each station's twist, and ``wv[W_TRIG:]`` the dihedrals' sines and cosines: computed
    here when ``own_twist``, else given (the sweep model's shared table: neither depends on
    the sweep control)."""
    p = km_p
    o = W_TRIG
    if own_twist:
        wv[o], wv[o + 1] = math.sin(ang[0]), math.cos(ang[0])
        wv[o + 2], wv[o + 3] = math.sin(ang[1]), math.cos(ang[1])
    wing_pose_of(ang, wv[o], wv[o + 1], wv[o + 2], wv[o + 3], stations, shoulder, pose)
    for j in range(stations.shape[0]):  # no feathering unless section_heave fills them
        for q in range(PO_KAPPA, PO_DEY + 1):
            pose[j, q] = 0.0
    if own_twist:
        twist_trig(pose, twist)
    # Centre of gravity and pitch inertia (body frame) with the wings where they are now.
    m = p[P_MASS]
    xcg = p[P_MBH] * p[P_XBH]
    ycg = p[P_MBH] * p[P_YBH]
    n_st = stations.shape[0]
    # Each station's mass sits at its mid-chord point: a quarter chord behind the quarter-chord
    # point along the twisted chord c cos(theta) + n sin(theta).  Kept in pose[:, 17:20] (z for
    # the inertia tensor in 3-D, core/kernel_sixdof.py).
    for j in range(n_st):
        mj = 2.0 * stations[j, ST_MASS]
        ct, st = twist[j, 0], twist[j, 1]
        pose[j, PO_CTW], pose[j, PO_STW] = ct, st
        xm = pose[j, 0] - 0.25 * pose[j, 16] * (pose[j, 12] * ct + pose[j, 9] * st)
        ym = pose[j, 1] - 0.25 * pose[j, 16] * (pose[j, 13] * ct + pose[j, 10] * st)
        pose[j, 17], pose[j, 18] = xm, ym
        pose[j, 19] = pose[j, 2] - 0.25 * pose[j, 16] * (pose[j, 14] * ct + pose[j, 11] * st)
        xcg += mj * xm
        ycg += mj * ym
    xcg /= m
    ycg /= m
    inertia = p[P_IBH] + p[P_MBH] * ((p[P_XBH] - xcg) ** 2 + (p[P_YBH] - ycg) ** 2)
    for j in range(n_st):
        mj = 2.0 * stations[j, ST_MASS]
        inertia += mj * ((pose[j, 17] - xcg) ** 2 + (pose[j, 18] - ycg) ** 2)
    wv[W_XCG], wv[W_YCG], wv[W_INERTIA] = xcg, ycg, inertia
    # The segments' cos beta and cos zeta (Eqs 7, 8): wing_pose's frames hold them already, the
    # normal's y and the chord's x (``geometry.segment_frame``), the same cosines of the same
    # angles; a primaries' station is the last.  (Four cosines less an instant: in the sweep
    # model each bird's wing is computed twice a step.)
    wv[W_CBS], wv[W_CBP] = pose[0, 10], pose[n_st - 1, 10]
    wv[W_CZS], wv[W_CZP] = pose[0, 12], pose[n_st - 1, 12]


@njit(cache=True, fastmath=FASTMATH)
def wing_table(km_p, beat, stations, phases, shoulder, i0, dt, n_steps):
    """wing() at steps i0, i0 + 1, ..., i0 + n_steps (time (i0 + i) dt), for models whose wing motion does not depend
    on the bird's state (all but the sweep model); shared by every bird of a batch."""
    n_t = n_steps + 1
    n_st = stations.shape[0]
    ang_tab = np.zeros((n_t, N_ANG))
    pose_tab = np.empty((n_t, n_st, N_POSE))  # wing() writes every column
    wv_tab = np.zeros((n_t, N_WING))
    scratch = np.zeros(N_ANG + 3 * n_st)
    scratch[N_ANG:] = np.nan  # the twists' (J, 3): none kept yet (``twist_trig``)
    # Views without reference counts (``jit.borrow``): the calls below bind each array anew,
    # an atomic increment and decrement each; the tables and ``scratch`` outlive the loop.
    km_p, beat, stations, phases = borrow(km_p), borrow(beat), borrow(stations), borrow(phases)
    shoulder = borrow(shoulder)
    ang_b, pose_b, wv_b = borrow(ang_tab), borrow(pose_tab), borrow(wv_tab)
    work = borrow(scratch[:N_ANG])
    twist = borrow(scratch[N_ANG:].reshape((n_st, 3)))
    sweep_model = int(km_p[P_MODEL]) == MODEL_SWEEP
    feather = feathering_on(beat)
    for i in range(n_t):
        # wing() of the instant in its two halves: the angles (wing_angles), then what
        # follows from them alone (wing_from_angles).  Where a row's angles are the last
        # row's bit for bit (a held pose: glide, dive, the landing approach) so are its
        # poses, cg, inertia and cosines: they are copied, not computed again.
        ang_i, pose_i, wv_i = ang_b[i], pose_b[i], wv_b[i]
        wing_angles(
            beat, phases, (i0 + i) * dt, sweep_model, feather, 0.0, 0.0, 1.0, 0.0, ang_i, work,
            wv_i,
        )  # fmt: skip
        if i > 0 and same_angles(ang_b[i - 1], ang_i):
            pose_prev, wv_prev = pose_b[i - 1], wv_b[i - 1]
            for j in range(n_st):
                for q in range(N_POSE):
                    pose_i[j, q] = pose_prev[j, q]
            for q in range(W_XCG, W_BEAT):  # (the beat's place is wing_angles')
                wv_i[q] = wv_prev[q]
        else:
            wing_from_angles(km_p, beat, stations, shoulder, ang_i, twist, pose_i, wv_i)
    keep(scratch)
    return ang_tab, pose_tab, wv_tab


@njit(cache=True, fastmath=FASTMATH)
def angle_table(beat, phases, stations, shoulder, i0, dt, n_steps):
    """The sweep model's shared part of wing() at steps i0, i0 + 1, ...: the wing angles and rates
    with the sweep control at 0; the cos and sin of each station's twist (J, 2); and the flap
    weight, stroke, Cd0 and phase (``wv`` columns W_FLAP to W_PHASE), then the sines and
    cosines of the two dihedrals (from W_TRIG on) and the beat's place (W_BEAT).  The angles
    are affine in the control: a bird's zeta_s and zeta_p are the table's plus zc, their rates
    the table's plus dzc (``kinematics.wing_motion``); the dihedrals and the twist do not
    depend on it."""
    n_t = n_steps + 1
    n_st = stations.shape[0]
    ang_tab = np.zeros((n_t, N_ANG))
    tw_tab = np.zeros((n_t, n_st, 2))
    wv_tab = np.zeros((n_t, N_WING))
    scratch = np.zeros(N_ANG + n_st * N_POSE)
    # Views without reference counts, as in ``wing_table``.
    beat, phases, stations, shoulder = (
        borrow(beat),
        borrow(phases),
        borrow(stations),
        borrow(shoulder),
    )
    ang_b, tw_b, wv_b = borrow(ang_tab), borrow(tw_tab), borrow(wv_tab)
    work = borrow(scratch[:N_ANG])
    pose = borrow(scratch[N_ANG:].reshape((n_st, N_POSE)))
    feather = feathering_on(beat)
    for i in range(n_t):
        t = (i0 + i) * dt
        ang_i = ang_b[i]
        # (with the feathering the accelerations too, with zc = 0: a bird's w' zc' term is
        # left out)
        flap, stroke, place = wing_motion(
            t, beat, phases, True, 0.0, 0.0, 1.0, 0.0, ang_i, work, feather
        )
        sbs, cbs = math.sin(ang_i[0]), math.cos(ang_i[0])
        sbp, cbp = math.sin(ang_i[1]), math.cos(ang_i[1])
        wing_pose_of(ang_i, sbs, cbs, sbp, cbp, stations, shoulder, pose)
        twist_trig(pose, tw_b[i])
        cd0, _ = blended(phases, t, PH_CD0)
        wv_b[i, W_FLAP], wv_b[i, W_STROKE] = flap, stroke
        wv_b[i, W_CD0], wv_b[i, W_PHASE] = cd0, phase_index(phases, t)
        wv_b[i, W_TRIG], wv_b[i, W_TRIG + 1] = sbs, cbs
        wv_b[i, W_TRIG + 2], wv_b[i, W_TRIG + 3] = sbp, cbp
        wv_b[i, W_BEAT] = place
    keep(scratch)
    return ang_tab, tw_tab, wv_tab


@njit(cache=True, fastmath=FASTMATH, inline="always")
def sweep_wing(km_p, stations, shoulder, ang_row, tw_row, wv_row, zc, dzc, ang, pose, wv):
    """wing() of one bird of the sweep model from the shared ``angle_table`` rows (the
    feathering's heave is the caller's, ``own_wing``)."""
    for q in range(min(ang.shape[0], ang_row.shape[0])):  # (12 without the accelerations)
        ang[q] = ang_row[q]
    ang[2] += zc
    ang[3] += zc
    ang[8] += dzc
    ang[9] += dzc
    for q in range(W_XCG):
        wv[q] = wv_row[q]
    for q in range(W_TRIG, N_WING):  # the dihedrals' sines and cosines, the beat's place
        wv[q] = wv_row[q]
    wing_body(km_p, stations, shoulder, ang, pose, wv, tw_row, False)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def own_wing(
    km_p,
    beat,
    stations,
    phases,
    shoulder,
    ang_row,
    tw_row,
    wv_row,
    s,
    t,
    ang,
    work,
    twist,
    pose,
    wv,
):
    """The wing of a bird whose wing depends on its own state: under energy control wing()
    with the bird's effort; else (sweep model) the shared angle-table row with its sweep control."""
    if km_p[P_EFFORT] > 0.5:
        wing(
            km_p,
            beat,
            stations,
            phases,
            shoulder,
            t,
            s[S_ZC],
            s[S_DZC],
            max(s[S_EFF], 0.0),
            s[S_DEFF] if s[S_EFF] > 0.0 else 0.0,
            ang,
            work,
            twist,
            pose,
            wv,
        )
    else:
        sweep_wing(
            km_p, stations, shoulder, ang_row, tw_row, wv_row, s[S_ZC], s[S_DZC], ang, pose, wv
        )
        section_heave(beat, ang, stations, pose)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def held_wing(km_p, beat, stations, phases, shoulder, s, t, ang, work, twist, pose, wv):
    """wing() of a held state ``s`` at time t (the effort's beat part under energy control)."""
    eff, deff = 1.0, 0.0
    if km_p[P_EFFORT] > 0.5:
        eff, deff = max(s[S_EFF], 0.0), (s[S_DEFF] if s[S_EFF] > 0.0 else 0.0)
    wing(
        km_p, beat, stations, phases, shoulder, t, s[S_ZC], s[S_DZC], eff, deff,
        ang, work, twist, pose, wv,
    )  # fmt: skip
