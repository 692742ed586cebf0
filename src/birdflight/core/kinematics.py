"""Wing-beat kinematics of Sect. 4.1 and the blending of flight phases (open point O6).

Every function returns angles together with their analytic time derivatives, so section
velocities never come from differencing positions.

Flight phases blend with the quintic smootherstep S(u) = 6u^5 - 15u^4 + 10u^3, which has zero
first and second derivatives at both ends.  The beat runs on its own clock whose rate is the
flap weight w(t): while flapping (w = 1) the clock is the wall time, so T = t mod P exactly as in
the paper; while blending into a glide the beat slows and its amplitude fades together, which is
the paper's "rapid slowing down of the beating motion".
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .jit import FASTMATH

TWO_PI = 2.0 * math.pi

# Column layout of the packed phase table (one row a phase).
PH_START, PH_BLEND, PH_FLAP, PH_POSE0, PH_CD0, PH_CLOCK = 0, 1, 2, 3, 9, 10
PH_COLS = 11
# The six pose columns follow PH_POSE0: dihedral s, dihedral p, sweep s, sweep p, twist s, twist p.


@njit(cache=True, fastmath=FASTMATH)
def smootherstep(u: float) -> tuple[float, float, float]:
    """S(u), dS/du and its integral from 0 to u, for u clipped to [0, 1]."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.5 + (u - 1.0)
    u2 = u * u
    u3 = u2 * u
    s = u3 * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u2 * (1.0 - u) * (1.0 - u)
    integral = u2 * u2 * (2.5 + u * (-3.0 + u))
    return s, ds, integral


@njit(cache=True, fastmath=FASTMATH)
def smootherstep_accel(u: float) -> float:
    """d^2 S / du^2 = 60 u (1 - u) (1 - 2u) for u in [0, 1], else 0."""
    if u <= 0.0 or u >= 1.0:
        return 0.0
    return 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)


@njit(cache=True, fastmath=FASTMATH)
def phase_index(phases: np.ndarray, t: float) -> int:
    """Index of the phase whose start is the last one at or before ``t``."""
    k = 0
    for i in range(phases.shape[0]):
        if phases[i, PH_START] <= t:
            k = i
    return k


@njit(cache=True, fastmath=FASTMATH)
def blended(phases: np.ndarray, t: float, col: int, k: int = -1) -> tuple[float, float]:
    """Value and rate of phase-table column ``col`` at time ``t`` (smootherstep blends).

    ``k`` is the current phase index if the caller already knows it.
    """
    if k < 0:
        k = phase_index(phases, t)
    q1 = phases[k, col]
    if k == 0 or phases[k, PH_BLEND] <= 0.0:
        return q1, 0.0
    q0 = phases[k - 1, col]
    blend = phases[k, PH_BLEND]
    s, ds, _ = smootherstep((t - phases[k, PH_START]) / blend)
    return q0 + (q1 - q0) * s, (q1 - q0) * ds / blend


@njit(cache=True, fastmath=FASTMATH)
def blended_accel(phases: np.ndarray, t: float, col: int, k: int) -> float:
    """Second time derivative of ``blended`` (column ``col``, phase ``k``) at time ``t``."""
    if k == 0 or phases[k, PH_BLEND] <= 0.0:
        return 0.0
    blend = phases[k, PH_BLEND]
    dds = smootherstep_accel((t - phases[k, PH_START]) / blend)
    return (phases[k, col] - phases[k - 1, col]) * dds / (blend * blend)


@njit(cache=True, fastmath=FASTMATH)
def beat_clock(phases: np.ndarray, t: float, k: int = -1) -> float:
    """Integral of the flap weight from 0 to t: the time the beat has advanced by."""
    if k < 0:
        k = phase_index(phases, t)
    tau = t - phases[k, PH_START]
    w1 = phases[k, PH_FLAP]
    clock = phases[k, PH_CLOCK]
    blend = phases[k, PH_BLEND]
    if k == 0 or blend <= 0.0:
        return clock + w1 * tau
    w0 = phases[k - 1, PH_FLAP]
    u = tau / blend
    if u >= 1.0:
        return clock + blend * (w0 + (w1 - w0) * 0.5) + w1 * (tau - blend)
    _, _, integral = smootherstep(u)
    return clock + blend * (w0 * u + (w1 - w0) * integral)


@njit(cache=True, fastmath=FASTMATH)
def twist_tip(
    T: float, P: float, d: float, eps: float, down: float, up: float
) -> tuple[float, float]:
    """Tip twist Theta(T) and dTheta/dT over one beat (Sect. 4.1, six pieces).

    ``d`` is the downstroke fraction (3/5 in the paper) and ``eps`` is eps_P.
    """
    m = 0.5 * (down + up)
    h = 0.5 * (down - up)
    k = math.pi / (2.0 * eps)
    td = d * P
    if T <= eps:
        g = k * T
    elif T <= td - eps:
        return down, 0.0
    elif T <= td:
        g = k * (T - (td - eps)) + 0.5 * math.pi
    elif T <= td + eps:
        g = k * (T - td) + math.pi
    elif T <= P - eps:
        return up, 0.0
    else:
        g = k * (T - (P - eps)) + 1.5 * math.pi
    return m + h * math.sin(g), h * k * math.cos(g)


@njit(cache=True, fastmath=FASTMATH)
def beat_angles(T: float, beat: np.ndarray, sweep_init: float, out: np.ndarray) -> None:
    """Eq. 10 and its upstroke counterpart: the six wing angles and their dT-rates.

    Parameters
    ----------
    T : float
        Time within the beat, 0 <= T < P (s).
    beat : (19,) float array
        Packed beat parameters (see ``kernel.pack_given``), radians and seconds.
    sweep_init : float
        Initial sweep of the secondaries zeta_si (rad); the sweep model's control variable.

    out : (12,) float array
        Filled with beta_s, beta_p, zeta_s, zeta_p, theta_s, theta_p (rad), then their rates
        d/dT (rad/s), in that order.
    """
    f = beat[0]
    d = beat[1]
    P = 1.0 / f
    bsi, bpi, zpi = beat[6], beat[7], beat[9]
    abs_, abp, azs, azp = beat[10], beat[11], beat[12], beat[13]
    phi, phisp, eps = beat[14], beat[15], beat[16]
    td = d * P
    if T <= td:
        wd = TWO_PI * f / (2.0 * d)  # 2 pi f_d, f_d = 5f/6 for d = 3/5
        a = wd * T
        bs = bsi - abs_ + abs_ * math.cos(a)
        dbs = -abs_ * wd * math.sin(a)
        zs = sweep_init - azs * math.sin(a + phi)
        dzs = -azs * wd * math.cos(a + phi)
        bp = bs + bpi
        dbp = dbs
        zp = zs + zpi - azp * math.sin(a + phi + phisp)
        dzp = dzs - azp * wd * math.cos(a + phi + phisp)
    else:
        wu = TWO_PI * f / (2.0 * (1.0 - d))  # 2 pi f_u, f_u = 5f/4 for d = 3/5
        a = wu * (T - td)
        bs = bsi - abs_ + abs_ * math.cos(a + math.pi)
        dbs = -abs_ * wu * math.sin(a + math.pi)
        zs = sweep_init - azs * math.sin(a + phi + math.pi)
        dzs = -azs * wu * math.cos(a + phi + math.pi)
        bp = bs + bpi - abp + abp * math.cos(2.0 * a)
        dbp = dbs - 2.0 * abp * wu * math.sin(2.0 * a)
        zp = zs + zpi - azp * math.sin(a + phi + phisp + math.pi)
        dzp = dzs - azp * wu * math.cos(a + phi + phisp + math.pi)
    ts, dts = twist_tip(T, P, d, eps, beat[2], beat[3])
    tp, dtp = twist_tip(T, P, d, eps, beat[4], beat[5])
    out[0], out[1], out[2], out[3], out[4], out[5] = bs, bp, zs, zp, ts, tp
    out[6], out[7], out[8], out[9], out[10], out[11] = dbs, dbp, dzs, dzp, dts, dtp


@njit(cache=True, fastmath=FASTMATH)
def beat_accelerations(T: float, beat: np.ndarray, out: np.ndarray) -> None:
    """Second dT-derivatives of beta_s, beta_p, zeta_s, zeta_p of ``beat_angles`` (rad/s^2)
    into ``out`` (4,), each stroke's own (at the reversal, T = t_d, the downstroke's).

    Only the feathering (``section_heave``) uses them: the heave acceleration of a section."""
    f = beat[0]
    d = beat[1]
    P = 1.0 / f
    abs_, abp, azs, azp = beat[10], beat[11], beat[12], beat[13]
    phi, phisp = beat[14], beat[15]
    if T <= d * P:
        w = TWO_PI * f / (2.0 * d)
        a = w * T
        ddbs = -abs_ * w * w * math.cos(a)
        ddzs = azs * w * w * math.sin(a + phi)
        out[0], out[1], out[2] = ddbs, ddbs, ddzs
        out[3] = ddzs + azp * w * w * math.sin(a + phi + phisp)
    else:
        w = TWO_PI * f / (2.0 * (1.0 - d))
        a = w * (T - d * P)
        ddbs = -abs_ * w * w * math.cos(a + math.pi)
        ddzs = azs * w * w * math.sin(a + phi + math.pi)
        out[0], out[2] = ddbs, ddzs
        out[1] = ddbs - 4.0 * abp * w * w * math.cos(2.0 * a)
        out[3] = ddzs + azp * w * w * math.sin(a + phi + phisp + math.pi)


@njit(cache=True, fastmath=FASTMATH)
def wing_motion(
    t: float,
    beat: np.ndarray,
    phases: np.ndarray,
    sweep_model: bool,
    zc: float,
    dzc: float,
    eff: float,
    deff: float,
    out: np.ndarray,
    work: np.ndarray,
    accel: bool,
) -> tuple[float, int, float]:
    """Wing angles and their time rates at time ``t``, with flight phases blended in, and
    (``accel``: the feathering, whose rate is their only user) the dihedrals' and sweeps'
    second time derivatives.

    angle = w B(T) + (1 - w) G(t), where B is the beat of Sect. 4.1, G the held pose of the
    current phase and w = w_p e: the phases' flap weight w_p times the flapping effort e (1 but
    under energy control; ``eff``, ``deff`` = e and de/dt).  The beat's clock runs at the rate
    w_p, so the effort changes the amplitude about the held pose, never the beat frequency
    (birds hold their wingbeat frequency nearly constant over their speed range: Tobalske &
    Dial 1996).  The rate follows by the product and chain rules, and with dT/dt = w_p
        angle'' = w'' (B - G) + 2 w' (w_p B' - G') + w (w_p' B' + w_p^2 B'') + (1 - w) G''
    with w = w_p e, w'' = w_p'' e + 2 w_p' e'.  The controls' own accelerations (the effort's
    e'' and, in the sweep model, zc'') are left out: they are the servos' outputs, not known
    when the wing is computed.
    In the sweep model the secondaries' sweep (zeta_si while flapping, zeta_s otherwise) is the
    controller state ``zc``; the primaries keep their sweep relative to the secondaries.

    Fills ``out`` with the angles and their rates (order of ``beat_angles``) and, with
    ``accel``, the accelerations in ``out[12:16]``; ``out`` and the scratch ``work`` are (16,)
    with ``accel``, else (12,).  Returns the flap weight w, the stroke (0 none, 1 down, 2 up)
    and where the beat is, T / P (0 at the downstroke's start, below 1).
    """
    P = 1.0 / beat[0]
    k = phase_index(phases, t)
    wp, dwp = blended(phases, t, PH_FLAP, k)
    w, dw = wp * eff, dwp * eff + wp * deff
    clock = beat_clock(phases, t, k)
    T = clock - P * math.floor(clock / P)
    zsi = zc if sweep_model else beat[8]
    b = work
    beat_angles(T, beat, zsi, b)
    ddwp = 0.0
    ddw = 0.0
    if accel:
        ddwp = blended_accel(phases, t, PH_FLAP, k)
        ddw = ddwp * eff + 2.0 * dwp * deff
        beat_accelerations(T, beat, work[12:16])
    for i in range(6):
        g, dg = blended(phases, t, PH_POSE0 + i, k)
        ddg = 0.0
        if accel and i < 4:
            ddg = blended_accel(phases, t, PH_POSE0 + i, k)
        if sweep_model and i == 2:
            g, dg, ddg = zc, dzc, 0.0
        elif sweep_model and i == 3:
            g0, dg0 = blended(phases, t, PH_POSE0 + 2, k)
            g, dg = g - g0 + zc, dg - dg0 + dzc
            if accel:
                ddg = ddg - blended_accel(phases, t, PH_POSE0 + 2, k)
        out[i] = w * b[i] + (1.0 - w) * g
        # dT/dt = w_p, so d/dt B(T(t)) = w_p B'(T).
        out[6 + i] = dw * (b[i] - g) + w * wp * b[6 + i] + (1.0 - w) * dg
        if accel and i < 4:
            db, ddb = b[6 + i], b[12 + i]
            out[12 + i] = (
                ddw * (b[i] - g) + 2.0 * dw * (wp * db - dg) + w * (dwp * db + wp * wp * ddb)
                + (1.0 - w) * ddg
            )  # fmt: skip
            if sweep_model and i >= 2:
                # B's zeta_s and zeta_p contain zc: the rate's w zc' term adds w' zc'.
                out[12 + i] += 2.0 * dw * dzc
    if sweep_model:
        # B's zeta_s and zeta_p contain zc; its rate enters through w * dzc.
        out[8] += w * dzc
        out[9] += w * dzc
    stroke = 0
    if w > 0.5:
        stroke = 1 if T <= beat[1] * P else 2
    return w, stroke, T / P
