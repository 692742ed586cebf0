"""The kernel's integration and batch running: Heun's method over one bird, a batch of birds.

``simulate_bird`` advances one bird with Heun's method (explicit trapezoidal rule, second
order; docs/model.md) and records its rows; ``simulate_parallel`` and ``simulate_serial`` are
one batch loop compiled twice, and ``simulate`` picks one by the batch's size.  ``evaluate``
and ``march_held`` sample a held state's diagnostics (the wind tunnel, the trim tables);
``initial_state`` and ``settle_lag`` start the unsteady model's lag states steady.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit, prange

from .control import MODEL_HANDCRAFTED, MODEL_SWEEP, keyframe_eval
from .jit import FASTMATH, borrow, keep
from .kernel_air import air_impulse
from .kernel_body import add_added_mass, bird_impulse, bird_rates, derivatives
from .kernel_pack import KernelModel, pack_given
from .kernel_sixdof import initial_state6, settle6, simulate6_parallel, simulate6_serial
from .kernel_wing import angle_table, held_wing, wing, wing_scratch, wing_table
from .layout import (
    D_INERTIA,
    M_ATH,
    M_AX,
    M_AY,
    M_IM,
    M_IX,
    M_IY,
    M_JXX,
    M_JXY,
    M_JYX,
    M_JYY,
    M_VALID,
    N_AM,
    N_DIAG,
    N_LAG,
    N_REC,
    N_STATE,
    P_AMASS,
    P_EFFORT,
    P_HEADING,
    P_MASS,
    P_MODEL,
    P_NEXTRA,
    P_SIXDOF,
    P_UNSTEADY,
    P_ZHI,
    P_ZLIM,
    P_ZLO,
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
from .params import Scenario

STATUS_OK, STATUS_NONFINITE, STATUS_RUNAWAY, STATUS_TUMBLE = 0, 1, 2, 3

#: The body axis more than this far from the flight path means the bird tumbles: the
#: quasi-steady wing model has no meaning there, so the run stops as a blow-up.
TUMBLE_ANGLE = 0.5 * math.pi

#: A body angle below this (rad) with the path within 45 deg of the forward axis is at most
#: 0.75 + pi/4 = 1.54 rad from it (less than TUMBLE_ANGLE with room for rounding): no
#: tumble, ``simulate_bird`` skips the test's atan2.
BODY_CLEAR = 0.75

RUNAWAY_SPEED = 150.0  # m/s: no bird reaches this; a larger speed means the model blew up

RUNAWAY_RATE = 60.0  # rad/s of body or sweep rate

#: The added mass's memory in the state (``layout.MEMORY``) holds the impulse's velocity
#: Jacobian dI/dv, refreshed every this many steps.
JACOBIAN_EVERY = 8


@njit(cache=True, fastmath=FASTMATH)
def simulate_bird(
    km_p,
    beat,
    stations,
    phases,
    keys,
    turb,
    shoulder,
    ang_tab,
    pose_tab,
    wv_tab,
    s,
    setpoint,
    effort,
    i0,
    dt,
    n_steps,
    rec,
    rec_every,
):
    """Advance one bird's state ``s`` (N_STATE,) in place from step ``i0``; returns (status,
    failing step).

    Time is always the step number times ``dt``, never a running sum, so a flight run in pieces
    (for a progress bar, or a control cycle at a time) is bit for bit the flight run at once.

    ``ang_tab``/``pose_tab``/``wv_tab`` come from ``wing_tables``: the whole wing motion, or
    in the sweep model, whose wing depends on the bird's own sweep control, the angle table
    (``angle_table``; ``pose_tab`` then holds each station's twist cos and sin); under energy
    control, where each bird's wing follows its own effort, one unused row.  ``effort`` is the
    commanded flapping effort (energy control only).  ``rec`` is (R, N_REC).
    """
    n_st = stations.shape[0]
    model = int(km_p[P_MODEL])
    handcrafted = model == MODEL_HANDCRAFTED
    shared = model != MODEL_SWEEP and km_p[P_EFFORT] < 0.5
    unsteady = km_p[P_UNSTEADY] > 0.5
    amass = unsteady and km_p[P_AMASS] > 0.5
    n_rows = rec.shape[0]
    ns = s.shape[0]  # N_STATE, then the unsteady model's lag states and N_AM memory
    am = ns - N_AM  # the added mass's memory (M_*)
    # Every array as a view without a reference count (``jit.borrow``): the caller holds the
    # arguments, and ``keep`` after the loop the scratch arrays.
    km_p, beat, stations, phases = borrow(km_p), borrow(beat), borrow(stations), borrow(phases)
    keys, turb, shoulder = borrow(keys), borrow(turb), borrow(shoulder)
    ang_tab, pose_tab, wv_tab = borrow(ang_tab), borrow(pose_tab), borrow(wv_tab)
    s, rec = borrow(s), borrow(rec)
    scratch = np.zeros(2 * N_STATE + 2 * ns + 2 * n_st + 12 + 2 * N_DIAG)
    k1 = borrow(scratch[:N_STATE])
    tmp = borrow(scratch[N_STATE : N_STATE + ns])
    lagw = borrow(scratch[N_STATE + ns : N_STATE + ns + 2 * n_st].reshape((n_st, 2)))
    o = N_STATE + ns + 2 * n_st
    imp1, imp2 = borrow(scratch[o : o + 3]), borrow(scratch[o + 3 : o + 6])
    impx, impy = borrow(scratch[o + 6 : o + 9]), borrow(scratch[o + 9 : o + 12])
    o += 12
    diag, diag2 = borrow(scratch[o : o + N_DIAG]), borrow(scratch[o + N_DIAG : o + 2 * N_DIAG])
    wing_own = wing_scratch(n_st)
    ang, work = borrow(wing_own[0]), borrow(wing_own[1])
    twist, pose, wv = borrow(wing_own[2]), borrow(wing_own[3]), borrow(wing_own[4])
    row = 0
    for i in range(n_steps + 1):
        t = (i0 + i) * dt
        t_next = (i0 + i + 1) * dt
        r = bird_rates(
            km_p, beat, stations, phases, keys, turb, shoulder, ang_tab, pose_tab, wv_tab,
            shared, i, s, setpoint, effort, t, ang, work, twist, pose, wv, diag, lagw, 1, s, dt,
        )  # fmt: skip
        if amass:
            if s[am + M_VALID] > 0.5:  # the impulse the last step ended with
                imp1[0], imp1[1], imp1[2] = s[am + M_IX], s[am + M_IY], s[am + M_IM]
            else:
                bird_impulse(
                    km_p, stations, keys, turb, ang_tab, pose_tab, wv_tab, shared, i, s, t,
                    ang, pose, wv, imp1,
                )  # fmt: skip
        written = -1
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
            written = row
            row += 1
        if i == n_steps:
            break
        # Heun: Euler predictor, then the trapezoidal corrector.  The unsteady model's lag
        # states are advanced by exponential integration in the corrector's call.
        for q in range(N_STATE):
            k1[q] = r[q]
            tmp[q] = s[q] + dt * r[q]
        if unsteady:  # the predictor carries the added mass's acceleration of the last step
            tmp[S_VX] += dt * s[am + M_AX]
            tmp[S_VY] += dt * s[am + M_AY]
            tmp[S_DTH] += dt * s[am + M_ATH]
        r2 = bird_rates(
            km_p, beat, stations, phases, keys, turb, shoulder, ang_tab, pose_tab, wv_tab,
            shared, i + 1, tmp, setpoint, effort, t_next, ang, work, twist, pose, wv, diag2,
            lagw, 2, s, dt,
        )  # fmt: skip
        for q in range(N_STATE):
            s[q] += 0.5 * dt * (k1[q] + r2[q])
        if unsteady:
            for q in range(N_STATE, am):  # the lag states the corrector advanced
                s[q] = tmp[q]
        if amass:
            # The added mass (O7): the bird and the air it carries exchange momentum, so
            # m v + I(v) changes over the step by the other forces only (the corrector's
            # v_c): solve G(v) = m (v - v_c) + I(v) - I_1 = 0 for the step's end velocity v,
            # the impulse evaluated with the end's wing.  The guess v_c + dt a (a: the last
            # step's added-mass acceleration) is O(dt^2) off; one Newton step with dI/dv of at
            # most JACOBIAN_EVERY steps ago leaves O(dt^3), so the method stays second order.
            m = km_p[P_MASS]
            vcx, vcy = s[S_VX], s[S_VY]
            valid = s[am + M_VALID] > 0.5
            s[S_VX] = vcx + dt * s[am + M_AX]
            s[S_VY] = vcy + dt * s[am + M_AY]
            bird_impulse(
                km_p, stations, keys, turb, ang_tab, pose_tab, wv_tab, shared, i + 1, s,
                t_next, ang, pose, wv, imp2,
            )  # fmt: skip
            if not valid or (i0 + i) % JACOBIAN_EVERY == 0:
                dv = 1e-6 * (1.0 + abs(s[S_VX]) + abs(s[S_VY]))
                s[S_VX] += dv
                bird_impulse(
                    km_p, stations, keys, turb, ang_tab, pose_tab, wv_tab, shared, i + 1, s,
                    t_next, ang, pose, wv, impx,
                )  # fmt: skip
                s[S_VX] -= dv
                s[S_VY] += dv
                bird_impulse(
                    km_p, stations, keys, turb, ang_tab, pose_tab, wv_tab, shared, i + 1, s,
                    t_next, ang, pose, wv, impy,
                )  # fmt: skip
                s[S_VY] -= dv
                s[am + M_JXX] = (impx[0] - imp2[0]) / dv
                s[am + M_JYX] = (impx[1] - imp2[1]) / dv
                s[am + M_JXY] = (impy[0] - imp2[0]) / dv
                s[am + M_JYY] = (impy[1] - imp2[1]) / dv
            jxx, jxy = m + s[am + M_JXX], s[am + M_JXY]
            jyx, jyy = s[am + M_JYX], m + s[am + M_JYY]
            gx = m * (s[S_VX] - vcx) + imp2[0] - imp1[0]
            gy = m * (s[S_VY] - vcy) + imp2[1] - imp1[1]
            det = jxx * jyy - jxy * jyx
            dvx = -(jyy * gx - jxy * gy) / det
            dvy = -(-jyx * gx + jxx * gy) / det
            s[S_VX] += dvx
            s[S_VY] += dvy
            # The impulse at the end, to first order in the Newton step (its error is O(dt^4)):
            # the next step starts from it, so m v + I telescopes over the flight.
            s[am + M_IX] = imp2[0] + s[am + M_JXX] * dvx + s[am + M_JXY] * dvy
            s[am + M_IY] = imp2[1] + s[am + M_JYX] * dvx + s[am + M_JYY] * dvy
            s[am + M_IM] = imp2[2]
            s[am + M_AX] = (s[S_VX] - vcx) / dt
            s[am + M_AY] = (s[S_VY] - vcy) / dt
            s[am + M_ATH] = 0.0
            if model == MODEL_SWEEP:  # the pitch: the impulse's moment, to the guess's order
                s[am + M_ATH] = -(imp2[2] - imp1[2]) / (diag[D_INERTIA] * dt)
                s[S_DTH] += dt * s[am + M_ATH]
            s[am + M_VALID] = 1.0
            if written >= 0:
                add_added_mass(
                    rec[written], m * (s[S_VX] - vcx) / dt, m * (s[S_VY] - vcy) / dt,
                    (imp1[2] - imp2[2]) / dt, m, km_p[P_HEADING], model == MODEL_SWEEP,
                )  # fmt: skip
        if handcrafted:  # the body angle is given, not integrated
            s[S_TH], s[S_DTH], _ = keyframe_eval(keys, t_next)
        if km_p[P_ZLIM] > 0.5:  # joint stops of the controlled sweep: a perfectly inelastic stop
            if s[S_ZC] < km_p[P_ZLO]:
                s[S_ZC] = km_p[P_ZLO]
                s[S_DZC] = max(s[S_DZC], 0.0)
            elif s[S_ZC] > km_p[P_ZHI]:
                s[S_ZC] = km_p[P_ZHI]
                s[S_DZC] = min(s[S_DZC], 0.0)
        if km_p[P_EFFORT] > 0.5:  # the effort from full brake (-1) to the full beat (1)
            if s[S_EFF] < -1.0:
                s[S_EFF] = -1.0
                s[S_DEFF] = max(s[S_DEFF], 0.0)
            elif s[S_EFF] > 1.0:
                s[S_EFF] = 1.0
                s[S_DEFF] = min(s[S_DEFF], 0.0)
        for q in range(ns):
            if not math.isfinite(s[q]):
                return STATUS_NONFINITE, i + 1
        speed2 = s[S_VX] * s[S_VX] + s[S_VY] * s[S_VY]
        if (
            speed2 > RUNAWAY_SPEED**2
            or abs(s[S_DTH]) > RUNAWAY_RATE
            or abs(s[S_DZC]) > RUNAWAY_RATE
        ):
            return STATUS_RUNAWAY, i + 1
        if speed2 > 1.0:
            hvx = km_p[P_HEADING] * s[S_VX]
            # The path within 45 deg of the forward axis (|atan2| <= pi/4) and the body within
            # BODY_CLEAR of it leave the two less than 90 deg apart whatever the rounding: the
            # test below could not fire, and its atan2 and modulo are spared.
            if not (hvx > 0.0 and abs(s[S_VY]) <= hvx and abs(s[S_TH]) < BODY_CLEAR):
                off = s[S_TH] - math.atan2(s[S_VY], hvx)
                off = (off + math.pi) % (2.0 * math.pi) - math.pi
                if abs(off) > TUMBLE_ANGLE:
                    return STATUS_TUMBLE, i + 1
    keep(scratch)
    keep(wing_own[0])
    keep(wing_own[1])
    keep(wing_own[2])
    keep(wing_own[3])
    keep(wing_own[4])
    return STATUS_OK, 0


def _batch(
    km_p,
    beat,
    stations,
    phases,
    keys,
    turb,
    shoulder,
    tabs,
    states,
    setpoints,
    efforts,
    i0,
    dt,
    n_steps,
    rec,
    rec_every,
    status,
    fail_step,
):
    """``simulate_bird`` over a batch: ``simulate_parallel`` spreads the birds over the cores,
    ``simulate_serial`` runs them on one (small batches: no thread start-up)."""
    for b in prange(states.shape[0]):
        status[b], fail_step[b] = simulate_bird(
            km_p,
            beat,
            stations,
            phases,
            keys,
            turb,
            shoulder,
            tabs[0],
            tabs[1],
            tabs[2],
            states[b],
            setpoints[b],
            efforts[b],
            i0,
            dt,
            n_steps,
            rec[b],
            rec_every,
        )


def _compiled(f, name, parallel):
    """``f`` compiled by Numba as ``name``, on all cores when ``parallel`` (``prange`` is then
    a parallel loop, else a plain ``range``).  Compiled from a copy of ``f`` with its own name:
    Numba's on-disk cache files a function by its qualified name and line, not by its flags,
    so two dispatchers of ``f`` itself would load each other's machine code."""
    g = types.FunctionType(f.__code__, f.__globals__, name, f.__defaults__, f.__closure__)
    g.__qualname__ = name
    g.__doc__ = f.__doc__
    return njit(cache=True, parallel=parallel)(g)


simulate_parallel = _compiled(_batch, "simulate_parallel", True)
simulate_serial = _compiled(_batch, "simulate_serial", False)


WingTables = tuple[np.ndarray, np.ndarray, np.ndarray]


def wing_tables(km: KernelModel, i0: int, dt: float, n_steps: int) -> WingTables:
    """The shared wing motion over an interval (``wing_table``), or for the sweep model, whose
    wing geometry each bird computes from its own sweep control, the shared angles and twists
    (``angle_table``; the twists' cos and sin take the pose table's place).  Under energy
    control each bird computes its whole wing from its own effort: one row, never read."""
    if km.p[P_EFFORT] > 0.5:
        return angle_table(km.beat, km.phases, km.stations, km.shoulder, i0, dt, 0)
    if int(km.p[P_MODEL]) == MODEL_SWEEP:
        return angle_table(km.beat, km.phases, km.stations, km.shoulder, i0, dt, n_steps)
    return wing_table(km.p, km.beat, km.stations, km.phases, km.shoulder, i0, dt, n_steps)


#: Batches at least this large run on all cores.
PARALLEL_MIN_BIRDS = 16


def simulate(
    km: KernelModel,
    states: np.ndarray,
    setpoints: np.ndarray,
    i0: int,
    dt: float,
    n_steps: int,
    rec: np.ndarray,
    rec_every: int,
    status: np.ndarray,
    fail_step: np.ndarray,
    tabs: WingTables | None = None,
    efforts: np.ndarray | None = None,
) -> None:
    """Advance a batch of birds ``n_steps`` steps of ``dt`` from step ``i0`` (time i0 dt).

    Parameters
    ----------
    states : (n, 8) float array, advanced in place.
    setpoints : (n,) desired body angle (moment model) or secondaries' sweep (sweep model), rad.
    rec : (n, R, N_REC) float array; row i holds time, state and diagnostics after
        ``i * rec_every`` steps (R = n_steps // rec_every + 1), the last row always the end state.
    status, fail_step : (n,) int arrays; a bird whose state stops being finite or runs away
        (speed above RUNAWAY_SPEED, rates above RUNAWAY_RATE) is frozen with its status set
        and the step at which it failed.
    tabs : ``wing_tables(km, i0, dt, n_steps)``, to reuse across runs of the same interval.
    efforts : (n,) commanded flapping effort of each bird (energy control; default 1).
    """
    if tabs is None:
        tabs = wing_tables(km, i0, dt, n_steps)
    if efforts is None:
        efforts = np.ones(states.shape[0])
    if km.p[P_SIXDOF] > 0.5:  # the rigid body in 3-D (core/kernel_sixdof.py)
        run = simulate6_parallel if states.shape[0] >= PARALLEL_MIN_BIRDS else simulate6_serial
    else:
        run = simulate_parallel if states.shape[0] >= PARALLEL_MIN_BIRDS else simulate_serial
    run(
        *km,  # p, beat, stations, phases, keys, turbulence, shoulder: the kernel's order
        tabs,
        states,
        setpoints,
        efforts,
        i0,
        dt,
        n_steps,
        rec,
        rec_every,
        status,
        fail_step,
    )


@njit(cache=True, parallel=True)
def evaluate(km_p, beat, stations, phases, keys, turb, shoulder, states, times, setpoints, out):
    """Diagnostics (forces, moment, angles) of state ``states[b]`` at ``times[b]``, no stepping.

    The wind tunnel uses this: the same bird, held at one speed and attitude, sampled over the
    wingbeat.  ``out`` is (n, N_DIAG).  The flapping effort is the state's under energy control
    (``P_EFFORT``), else 1.  The unsteady model reads each state's lag states as they are and
    leaves out the added mass (a rate): its histories come from ``march_held``.
    """
    n_st = stations.shape[0]
    for b in prange(states.shape[0]):
        lagw = np.empty((n_st, 2))
        ang, work, twist, pose, wv = wing_scratch(n_st)
        s = states[b]
        eff, deff = 1.0, 0.0
        if km_p[P_EFFORT] > 0.5:  # the beat's part of the effort (below 0 it is the brake)
            eff, deff = max(s[S_EFF], 0.0), (s[S_DEFF] if s[S_EFF] > 0.0 else 0.0)
        wing(
            km_p,
            beat,
            stations,
            phases,
            shoulder,
            times[b],
            s[S_ZC],
            s[S_DZC],
            eff,
            deff,
            ang,
            work,
            twist,
            pose,
            wv,
        )
        derivatives(
            km_p, stations, keys, turb, s, setpoints[b], s[S_EFF], times[b], ang, pose, wv, out[b],
            lagw, 1, s, 0.0,
        )  # fmt: skip


@njit(cache=True, fastmath=FASTMATH, inline="always")
def settle_one(km_p, stations, keys, turb, s, setpoint, t, ang, pose, wv, diag, lagw):
    """Set the lag states of ``s`` to the steady values of the wing ``ang``/``pose``/``wv``
    at time t: every station's lagged angle equal to its three-quarter-chord angle."""
    derivatives(
        km_p, stations, keys, turb, s, setpoint, s[S_EFF], t, ang, pose, wv, diag, lagw, 1, s, 0.0
    )
    for j in range(stations.shape[0]):
        for q in range(N_LAG):
            s[N_STATE + N_LAG * j + q] = lagw[j, 0]


@njit(cache=True, fastmath=FASTMATH)
def settle_lag(km_p, beat, stations, phases, keys, turb, shoulder, states, t, setpoints):
    """``settle_one`` for each state of ``states`` (n, N_STATE + N_LAG J) at time t."""
    n_st = stations.shape[0]
    lagw = np.empty((n_st, 2))
    ang, work, twist, pose, wv = wing_scratch(n_st)
    diag = np.empty(N_DIAG)
    for b in range(states.shape[0]):
        s = states[b]
        held_wing(km_p, beat, stations, phases, shoulder, s, t, ang, work, twist, pose, wv)
        settle_one(km_p, stations, keys, turb, s, setpoints[b], t, ang, pose, wv, diag, lagw)


def march_held(
    km_p, beat, stations, phases, keys, turb, shoulder, states, setpoints, dt, n_warm, out
):
    """``march_held_kept`` without keeping the states (a Python call: the batch loop stays
    the one compiled parallel loop)."""
    march_held_kept(
        km_p, beat, stations, phases, keys, turb, shoulder, states, setpoints, dt, n_warm, out,
        np.zeros((0, 0, 0)),
    )  # fmt: skip


@njit(cache=True, parallel=True)
def march_held_kept(
    km_p, beat, stations, phases, keys, turb, shoulder, states, setpoints, dt, n_warm, out, kept
):
    """Diagnostics of each body state ``states[b]`` (N_STATE,) held fixed while the wing beats,
    at times k dt for k = n_warm, ..., n_warm + R - 1 (``out`` is (n, R, N_DIAG); for a beat
    that repeats, n_warm is best a whole number of beats).

    The wind tunnel and the trim table use this.  The quasi-steady loads have no memory, so
    they are ``evaluate``'s at each instant.  The unsteady model's lag states start steady at
    t = 0 and advance as in flight, by exponential integration, over the ``n_warm`` steps that
    let the start fade and the ones recorded; each recorded row's forces include the added mass
    of the step that starts there, as in a flight's record.  When ``kept`` is (n, R, width of
    the state) it receives each recorded row's whole state, lag states included (the tunnel's
    per-station angles, ``kernel.stations_of``)."""
    keep = kept.shape[0] > 0
    n_st = stations.shape[0]
    unsteady = km_p[P_UNSTEADY] > 0.5
    n_rec = out.shape[1]
    n_extra = int(km_p[P_NEXTRA])
    for b in prange(states.shape[0]):
        s = np.zeros(N_STATE + n_extra)
        for q in range(N_STATE):
            s[q] = states[b, q]
        tmp = s.copy()
        lagw = np.empty((n_st, 2))
        imp1 = np.zeros(3)
        imp2 = np.zeros(3)
        ang, work, twist, pose, wv = wing_scratch(n_st)
        diag = np.empty(N_DIAG)
        diag2 = np.empty(N_DIAG)
        row = np.empty(N_REC)
        sp = setpoints[b]
        first = 0 if unsteady else n_warm  # without memory nothing needs to settle
        for k in range(first, n_warm + n_rec):
            t = k * dt if unsteady else (k - n_warm) * dt  # quasi-steady: evaluate's instants
            held_wing(km_p, beat, stations, phases, shoulder, s, t, ang, work, twist, pose, wv)
            if unsteady and k == 0:  # the lag states start steady
                settle_one(km_p, stations, keys, turb, s, sp, t, ang, pose, wv, diag, lagw)
            derivatives(
                km_p, stations, keys, turb, s, sp, s[S_EFF], t, ang, pose, wv, diag, lagw, 1, s, dt
            )
            if keep and k >= n_warm:
                for q in range(N_STATE + n_extra):
                    kept[b, k - n_warm, q] = s[q]
            if not unsteady:
                for q in range(N_DIAG):
                    out[b, k - n_warm, q] = diag[q]
                continue
            air_impulse(km_p, stations, keys, turb, s, t, ang, pose, wv, imp1)
            held_wing(km_p, beat, stations, phases, shoulder, s, t + dt, ang, work, twist, pose, wv)
            derivatives(
                km_p, stations, keys, turb, tmp, sp, s[S_EFF], t + dt, ang, pose, wv, diag2,
                lagw, 2, s, dt,
            )  # fmt: skip
            for q in range(N_STATE, N_STATE + n_extra):
                s[q] = tmp[q]
            if k >= n_warm:  # the held bird: the force is the impulse's change over the step
                air_impulse(km_p, stations, keys, turb, s, t + dt, ang, pose, wv, imp2)
                for q in range(N_DIAG):
                    row[1 + N_STATE + q] = diag[q]
                add_added_mass(
                    row, (imp1[0] - imp2[0]) / dt, (imp1[1] - imp2[1]) / dt,
                    (imp1[2] - imp2[2]) / dt, km_p[P_MASS], km_p[P_HEADING],
                    int(km_p[P_MODEL]) == MODEL_SWEEP,
                )  # fmt: skip
                for q in range(N_DIAG):
                    out[b, k - n_warm, q] = row[1 + N_STATE + q]


def initial_state(scn: Scenario, n: int = 1) -> np.ndarray:
    """(n, state_width) initial states of the scenario; the unsteady model's lag states start
    steady (the wing's angles of attack at t = 0 held for ever before)."""
    ini = scn.initial
    if scn.simulation.dynamics == "6dof":  # the rigid body in 3-D
        body = ini.body_angle
        if scn.control.model == "handcrafted":
            body = scn.control.body_angle[0][1] if len(scn.control.body_angle) else 0.0
        s6 = initial_state6(
            ini.heading, (ini.position[0], ini.position[1], 0.0), ini.speed, ini.climb_angle,
            body, ini.roll_angle, ini.yaw_angle, ini.sideslip_angle,
            scn.beat.sweep_secondaries_init, n,
        )  # fmt: skip
        if scn.aero.model != "unsteady":
            return s6
        km6 = pack_given(scn)  # each wing's lag states, started steady
        s = np.zeros((n, N_STATE + int(km6.p[P_NEXTRA])))
        s[:, : s6.shape[1]] = s6
        settle6(*km6, s, 0.0, np.zeros(n))
        return s
    unsteady = scn.aero.model == "unsteady"
    km = pack_given(scn) if unsteady else None  # its lag states' count
    s = np.zeros((n, N_STATE + (int(km.p[P_NEXTRA]) if km is not None else 0)))
    s[:, S_X], s[:, S_Y] = ini.position
    s[:, S_VX] = ini.heading * ini.speed * math.cos(ini.climb_angle)
    s[:, S_VY] = ini.speed * math.sin(ini.climb_angle)
    s[:, S_TH] = ini.body_angle
    if scn.control.model == "handcrafted":
        s[:, S_TH] = scn.control.body_angle[0][1] if len(scn.control.body_angle) else 0.0
    s[:, S_ZC] = scn.beat.sweep_secondaries_init
    s[:, S_EFF] = 1.0  # the full beat (energy control moves it)
    if km is not None:
        settle_lag(*km, s, 0.0, np.zeros(n))
    return s
