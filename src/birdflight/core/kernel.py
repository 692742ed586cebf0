"""The compiled, batch-first forward dynamics (paper Figs 6-7: wing(), aerod(), position()).

One kernel serves one bird and many: every function takes a batch of states (n, 8) and the
shared, packed model.  Run with ``NUMBA_DISABLE_JIT=1`` for a pure-Python debug run of the same
code.

State of one bird (world frame X forward/back, Y up; SI, radians):
    x, y, vx, vy, body_angle, body_rate, sweep_control, sweep_control_rate, effort, effort_rate
(the effort, 0 to 1, scales the beat's amplitude about the held pose; only energy control
moves it from 1).

Integrator: Heun's method (explicit trapezoidal rule, second order; docs/model.md).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .aero import (
    added_mass_impulse,
    angle_of_attack,
    lag_coefficients,
    lag_update,
    lagged_angle,
    section_coefficients,
    section_loads,
    three_quarter_chord,
    unsteady_loads,
)
from .atmosphere import density
from .control import (
    MODEL_HANDCRAFTED,
    MODEL_IDS,
    MODEL_MOMENT,
    MODEL_SWEEP,
    cg_shift,
    keyframe_eval,
    keyframe_table,
    pd_servo,
)
from .geometry import (
    ST_FRAC,
    ST_MASS,
    ST_WEIGHT,
    bird_body_mass_properties,
    station_table,
    wing_pose,
)
from .jit import FASTMATH
from .kinematics import (
    PH_CD0,
    PH_CLOCK,
    PH_COLS,
    PH_FLAP,
    PH_POSE0,
    blended,
    phase_index,
    wing_angles,
)
from .layout import N_DIAG, N_REC, N_STATE
from .params import MODE_DEFAULTS, Bird, Scenario, Wing

S_X, S_Y, S_VX, S_VY, S_TH, S_DTH, S_ZC, S_DZC, S_EFF, S_DEFF = range(N_STATE)

# Packed scalar parameters.
(
    P_RHO0,
    P_T0,
    P_POLY,
    P_RGAS,
    P_G,
    P_MASS,
    P_MBH,
    P_XBH,
    P_YBH,
    P_IBH,
    P_SIGMA,
    P_ALPHA0,
    P_STALL,
    P_CLMAX,
    P_KIND,
    P_CDA,
    P_MODEL,
    P_KPM,
    P_KDM,
    P_KPS,
    P_KDS,
    P_E,
    P_F,
    P_G14,
    P_L,
    P_HEADING,
    P_WX,
    P_WY,
    P_TAIL,
    P_TAIL_X,
    P_TAIL_Y,
    P_TAIL_K,
    P_TAIL_CDS,
    P_TAIL_AMAX,
    P_TAIL_INC,
    P_TAIL_DW,
    P_ZLIM,
    P_ZLO,
    P_ZHI,
    P_EFFORT,
    P_EOMEGA,
    P_BRAKE_DCD,
    P_UNSTEADY,
    P_NEXTRA,
    P_LA1,
    P_LB1,
    P_LA2,
    P_LB2,
    P_LA3,
    P_LB3,
    P_ETA,
    P_CDCF,
    P_AMASS,
    P_SATT,
    P_ZFF,
    P_KQ,
    P_SV0,
    P_ZCLO,
    P_AREV,
) = range(59)
N_P = 59
#: Lag states of the unsteady model per station (one wing: the other mirrors it in the plane).
N_LAG = 3
#: After them, the unsteady model's added mass keeps a memory of the last step (offsets
#: below): its acceleration (X, Y, pitch) for Heun's predictor of the next step, the
#: impulse's velocity Jacobian dI/dv (refreshed every JACOBIAN_EVERY steps), the air's impulse
#: at the step's end (the next step's start), and whether they hold values yet.  Kept in the
#: state, so a flight run in pieces is bit for bit the flight run at once.
M_AX, M_AY, M_ATH, M_JXX, M_JXY, M_JYX, M_JYY, M_IX, M_IY, M_IM, M_VALID = range(11)
N_AM = 11
JACOBIAN_EVERY = 8

# Diagnostics recorded with each state.
(
    D_THRUST,
    D_NORMAL,
    D_MOMENT,
    D_BS,
    D_BP,
    D_ZS,
    D_ZP,
    D_TS,
    D_TP,
    D_STROKE,
    D_PHASE,
    D_CLIMB,
    D_AIRSPEED,
    D_AX,
    D_AY,
    D_DDTH,
    D_FLAP,
    D_INERTIA,
    D_XCG,
    D_YCG,
    D_RHO,
    D_AERO_MOMENT,
    D_TAIL_MOMENT,
    D_POWER,
    D_WING_LIFT,
    D_WING_DRAG,
) = range(N_DIAG)

STATUS_OK, STATUS_NONFINITE, STATUS_RUNAWAY, STATUS_TUMBLE = 0, 1, 2, 3
#: The body axis more than this far from the flight path means the bird tumbles: the
#: quasi-steady wing model has no meaning there, so the run stops as a blow-up.
TUMBLE_ANGLE = 0.5 * math.pi
RUNAWAY_SPEED = 150.0  # m/s: no bird reaches this; a larger speed means the model blew up
RUNAWAY_RATE = 60.0  # rad/s of body or sweep rate
#: Damping ratio of the servos under energy control: the usual choice for a quick response
#: with about 5 % overshoot (Franklin, Powell & Emami-Naeini, Feedback Control, Sect. 3.4).
SERVO_DAMPING = 0.7


def energy_servo_omega(frequency: float) -> float:
    """Natural frequency (rad/s) of the servos under energy control: a quarter of the beat's
    angular frequency 2 pi f (docs/model.md, "Energy control")."""
    return 0.5 * math.pi * frequency


class KernelModel(NamedTuple):
    """A scenario packed into the arrays the kernel reads, in the order its functions take them
    (``simulate_serial(*km, ...)``)."""

    p: np.ndarray  # (N_P,) scalars
    beat: np.ndarray  # (17,) beat parameters
    stations: np.ndarray  # (J, ST_COLS)
    phases: np.ndarray  # (K, PH_COLS)
    keys: np.ndarray  # (Q, 3) body-angle keyframes
    turbulence: np.ndarray  # (M, 5) amp_x, amp_y, omega, phase_x, phase_y
    shoulder: np.ndarray  # (3,)


def turbulence_table(scn: Scenario) -> np.ndarray:
    """Sum-of-sines gusts with a von Karman longitudinal spectrum (MIL-F-8785C form).

    Frozen turbulence swept past at the initial speed V gives frequencies omega = k V for
    wavenumbers k spaced logarithmically over [0.05/L, 50/L]; amplitudes follow
    Phi(k) ~ L / (1 + (1.339 L k)^2)^(5/6) and are scaled so each component has RMS sigma.
    """
    w = scn.wind
    m = w.turbulence_modes
    if w.turbulence_intensity == 0.0:
        return np.zeros((1, 5))
    length = w.turbulence_length
    k = np.geomspace(0.05 / length, 50.0 / length, m)
    dk = np.gradient(k)
    phi = length / (1.0 + (1.339 * length * k) ** 2) ** (5.0 / 6.0)
    amp = np.sqrt(phi * dk)
    amp *= w.turbulence_intensity * np.sqrt(2.0) / np.sqrt(np.sum(amp**2))
    rng = np.random.default_rng(w.seed)
    speed = max(scn.initial.speed, 1.0)
    return np.column_stack([amp, amp, k * speed, rng.uniform(0, 2 * np.pi, (2, m)).T])


@functools.lru_cache(maxsize=32)
def wing_stations(b: Bird, w: Wing) -> tuple[np.ndarray, np.ndarray]:
    """Station table and shoulder position of a bird's wing (cached: models are frozen).

    The arrays are shared between calls; treat them as read-only.
    """
    stations = station_table(
        w.root_chord,
        w.taper_secondaries,
        w.taper_primaries,
        w.semispan_secondaries,
        w.semispan_primaries,
        w.sections_secondaries,
        w.sections_primaries,
        b.wing_mass,
    )
    stations.setflags(write=False)
    shoulder = np.array([b.shoulder_x, b.shoulder_y, b.shoulder_z])
    shoulder.setflags(write=False)
    return stations, shoulder


def pack_given(scn: Scenario) -> KernelModel:
    """Pack a validated scenario's own values into kernel arrays (the bridge from params to
    kernel).  The sweep model's values the scenario leaves to the bird (L of Eq. 14 absent: 0
    here) are derived above the kernel, by ``packing.pack``; for every other model the two are
    the same."""
    b, w, a, bt, c = scn.bird, scn.wing, scn.aero, scn.beat, scn.control
    m = b.mass
    xbh, ybh, ibh = bird_body_mass_properties(b)
    stations, shoulder = wing_stations(b, w)
    frontal = math.pi * b.body.half_width * 0.5 * (b.body.top + b.body.bottom)
    p = np.zeros(N_P)
    atm = scn.atmosphere
    p[P_RHO0], p[P_T0], p[P_POLY], p[P_RGAS], p[P_G] = (
        atm.sea_level_density,
        atm.sea_level_temperature,
        atm.polytropic_exponent,
        atm.gas_constant,
        atm.gravity,
    )
    p[P_MASS], p[P_MBH], p[P_XBH], p[P_YBH], p[P_IBH] = m, b.body_mass + b.head_mass, xbh, ybh, ibh
    p[P_SIGMA], p[P_ALPHA0] = scn.lift_slope, a.zero_lift_angle
    p[P_STALL], p[P_CLMAX] = float(a.stall), a.max_lift_coefficient
    p[P_KIND] = 1.0 / (math.pi * a.span_efficiency * scn.aspect_ratio) if a.induced_drag else 0.0
    p[P_CDA] = a.body_drag_coefficient * frontal if a.body_drag else 0.0
    p[P_MODEL] = MODEL_IDS[c.model]
    p[P_KPM], p[P_KDM], p[P_KPS], p[P_KDS] = c.moment_kp, c.moment_kd, c.sweep_kp, c.sweep_kd
    p[P_E], p[P_F], p[P_G14] = c.cg_shift_e, c.cg_shift_f, c.cg_shift_g
    p[P_L] = c.cg_shift_limit if c.cg_shift_limit is not None else 0.0
    p[P_HEADING] = scn.initial.heading
    p[P_WX], p[P_WY] = scn.wind.velocity
    tl = b.tail
    # Tail (an addition, off by default): centre of lift 2/3 of the root chord behind the apex
    # (Thomas 1993, delta planform), on the body axis; lift (pi/4) rho U^2 b^2 alpha.
    p[P_TAIL] = float(tl.enabled)
    p[P_TAIL_X] = -(b.body.rear + tl.root_gap + 2.0 * tl.length / 3.0)
    p[P_TAIL_Y] = 0.0
    p[P_TAIL_K] = 0.25 * math.pi * tl.span**2
    p[P_TAIL_CDS] = tl.profile_drag * tl.area
    p[P_TAIL_AMAX], p[P_TAIL_INC], p[P_TAIL_DW] = tl.max_angle, tl.incidence, tl.downwash_gradient
    if c.sweep_limits is not None:
        p[P_ZLIM], p[P_ZLO], p[P_ZHI] = 1.0, c.sweep_limits[0], c.sweep_limits[1]
    if a.model == "unsteady":
        # N_LAG lag states per station, kept in the state after its N_STATE body variables
        # (docs/model.md, O7).
        p[P_UNSTEADY], p[P_NEXTRA] = 1.0, float(N_LAG * stations.shape[0] + N_AM)
        p[P_LA1 : P_LB3 + 1] = lag_coefficients(scn.aspect_ratio)
        if not a.circulation_lag:  # the lag states still run; the lagged angle is alpha_3/4
            p[P_LA1], p[P_LA2], p[P_LA3] = 0.0, 0.0, 0.0
        p[P_ETA], p[P_CDCF] = a.suction_efficiency, a.crossflow_drag
        p[P_AMASS] = float(a.added_mass)
    if c.search == "energy":
        # Energy control moves the flapping effort; its actuator rises from 10 % to 90 % of a
        # step in one wingbeat (critically damped: rise time 3.36 / omega).
        p[P_EFFORT], p[P_EOMEGA] = 1.0, 3.36 * bt.frequency
        # A negative effort is an air brake: legs lowered and tail spread, the profile drag
        # rising to the landing pose's at effort -1 (docs/model.md, O6).
        land_cd0 = MODE_DEFAULTS["land"][1]
        p[P_BRAKE_DCD] = max((land_cd0 or a.profile_drag) - a.profile_drag, 0.0)
        # Its servos come from the bird too (docs/model.md, "Energy control"): natural
        # frequency a quarter of the wingbeat's, damping ratio 0.7 (the paper's eagle servo,
        # 15 s^-2, has 3.9 rad/s = 0.26 of 2 pi f, but a damping ratio of 0.19).
        om = energy_servo_omega(bt.frequency)
        p[P_KPM], p[P_KDM] = om * om, 2.0 * SERVO_DAMPING * om
        p[P_KPS], p[P_KDS] = om * om, 2.0 * SERVO_DAMPING * om
    beat = np.array(
        [
            bt.frequency,
            bt.downstroke_fraction,
            bt.twist_secondaries_down,
            bt.twist_secondaries_up,
            bt.twist_primaries_down,
            bt.twist_primaries_up,
            bt.dihedral_secondaries_init,
            bt.dihedral_primaries_init,
            bt.sweep_secondaries_init,
            bt.sweep_primaries_init,
            bt.flap_amplitude_secondaries,
            bt.flap_amplitude_primaries,
            bt.sweep_amplitude_secondaries,
            bt.sweep_amplitude_primaries,
            bt.flap_lag_phase,
            bt.lag_phase_primaries,
            bt.twist_change_time,
        ]
    )
    phases = np.zeros((len(scn.phases), PH_COLS))
    clock = 0.0
    for i, ph in enumerate(scn.phases):
        pose = ph.resolved_pose()
        flap = 1.0 if ph.mode == "flap" else 0.0
        if i > 0:  # beat clock at this phase's start: integral of the flap weight so far
            prev = phases[i - 1]
            span = ph.start - prev[0]
            w_before = phases[i - 2, PH_FLAP] if i > 1 else prev[PH_FLAP]
            blend = prev[1] if i > 1 else 0.0
            clock += blend * 0.5 * (w_before + prev[PH_FLAP]) + prev[PH_FLAP] * (span - blend)
        phases[i, :PH_POSE0] = (ph.start, ph.blend, flap)
        phases[i, PH_POSE0:PH_CD0] = (
            pose.dihedral_secondaries,
            pose.dihedral_primaries,
            pose.sweep_secondaries,
            pose.sweep_primaries,
            pose.twist_secondaries,
            pose.twist_primaries,
        )
        phases[i, PH_CD0] = ph.resolved_profile_drag(a.profile_drag)
        phases[i, PH_CLOCK] = clock
    phases[0, 1] = 0.0  # nothing to blend from at t = 0
    if c.search == "energy":
        # Under energy control the bird itself decides how hard to beat (the effort): the
        # phases keep their held pose and drag, but their flap weight is 1 throughout, and
        # the beat clock is the wall time.
        phases[:, PH_FLAP] = 1.0
        phases[:, PH_CLOCK] = phases[:, 0]
    keys = keyframe_table(c.body_angle)
    return KernelModel(p, beat, stations, phases, keys, turbulence_table(scn), shoulder)


def state_width(km: KernelModel) -> int:
    """Length of one bird's state: N_STATE, then the unsteady model's N_LAG lag states a
    station and its N_AM added-mass accelerations."""
    return N_STATE + int(km.p[P_NEXTRA])


def record_width(km: KernelModel) -> int:
    """Length of a record row: time, N_STATE, N_DIAG, then the unsteady model's further state
    (``state_width``)."""
    return N_REC + int(km.p[P_NEXTRA])


def state_of_record(row: np.ndarray) -> np.ndarray:
    """The whole state (body variables and lag states) kept in a record row."""
    return np.concatenate([row[1 : 1 + N_STATE], row[N_REC:]])


def initial_state(scn: Scenario, n: int = 1) -> np.ndarray:
    """(n, state_width) initial states of the scenario; the unsteady model's lag states start
    steady (the wing's angles of attack at t = 0 held for ever before)."""
    ini = scn.initial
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


# Per-instant wing quantities shared by all birds of a batch (unless the sweep model makes them
# depend on each bird's state): flap weight, stroke, Cd0, phase, cg, inertia, segment cosines.
W_FLAP, W_STROKE, W_CD0, W_PHASE, W_XCG, W_YCG, W_INERTIA, W_CBS, W_CBP, W_CZS, W_CZP = range(11)
N_WING = 11
N_POSE = 19  # wing_pose's 17 columns, then the mid-chord point (x, y) of each station


def initial_state_from(km: KernelModel) -> np.ndarray:
    """A (1, state_width) state of level flight at 10 m/s, for warming up the JIT."""
    s = np.zeros((1, state_width(km)))
    s[0, S_VX] = 10.0 * km.p[P_HEADING]
    s[0, S_EFF] = 1.0
    return s


@njit(cache=True, fastmath=FASTMATH)
def wing(km_p, beat, stations, phases, shoulder, t, zc, dzc, eff, deff, ang, work, twist, pose, wv):
    """wing() of Fig. 7: angles, section poses, cg and pitch inertia at time t.

    Fills ``ang`` (12,), ``pose`` (J, N_POSE) and ``wv`` (N_WING,); ``work`` (12,) and ``twist``
    (J, 2) are scratch.  Depends on the bird's state only through the sweep control (zc, dzc),
    which only the sweep model uses, and the flapping effort (eff, deff), which only energy
    control moves from 1.
    """
    flap, stroke = wing_angles(
        t, beat, phases, int(km_p[P_MODEL]) == MODEL_SWEEP, zc, dzc, eff, deff, ang, work
    )
    cd0, _ = blended(phases, t, PH_CD0)
    wv[W_FLAP], wv[W_STROKE], wv[W_CD0], wv[W_PHASE] = flap, stroke, cd0, phase_index(phases, t)
    wing_body(km_p, stations, shoulder, ang, pose, wv, twist, True)


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wing_scratch(n_st):
    """The scratch arrays of one bird's wing() for ``n_st`` stations: angles and rates (12,),
    their work space (12,), the twists' cos and sin (J, 2), the section poses (J, N_POSE) and
    the per-instant wing quantities (N_WING,)."""
    return (
        np.empty(12),
        np.empty(12),
        np.empty((n_st, 2)),
        np.empty((n_st, N_POSE)),
        np.empty(N_WING),
    )


@njit(cache=True, fastmath=FASTMATH)
def twist_trig(pose, out):
    """cos and sin of each station's twist (pose[:, 15]) into ``out`` (J, 2)."""
    for j in range(pose.shape[0]):
        out[j, 0], out[j, 1] = math.cos(pose[j, 15]), math.sin(pose[j, 15])


@njit(cache=True, fastmath=FASTMATH)
def wing_body(km_p, stations, shoulder, ang, pose, wv, twist, own_twist):
    """The part of wing() that follows from the angles ``ang``: section poses, cg and pitch
    inertia (fills ``pose`` and ``wv`` from W_XCG on).  ``twist`` (J, 2) holds the cos and sin
    of each station's twist: computed here when ``own_twist``, else given (the sweep model's
    shared table: the twist does not depend on the sweep control)."""
    p = km_p
    wing_pose(ang, stations, shoulder, pose)
    if own_twist:
        twist_trig(pose, twist)
    # Centre of gravity and pitch inertia (body frame) with the wings where they are now.
    m = p[P_MASS]
    xcg = p[P_MBH] * p[P_XBH]
    ycg = p[P_MBH] * p[P_YBH]
    n_st = stations.shape[0]
    # Each station's mass sits at its mid-chord point: a quarter chord behind the quarter-chord
    # point along the twisted chord c cos(theta) + n sin(theta).  Kept in pose[:, 17:19].
    for j in range(n_st):
        mj = 2.0 * stations[j, ST_MASS]
        ct, st = twist[j, 0], twist[j, 1]
        xm = pose[j, 0] - 0.25 * pose[j, 16] * (pose[j, 12] * ct + pose[j, 9] * st)
        ym = pose[j, 1] - 0.25 * pose[j, 16] * (pose[j, 13] * ct + pose[j, 10] * st)
        pose[j, 17], pose[j, 18] = xm, ym
        xcg += mj * xm
        ycg += mj * ym
    xcg /= m
    ycg /= m
    inertia = p[P_IBH] + p[P_MBH] * ((p[P_XBH] - xcg) ** 2 + (p[P_YBH] - ycg) ** 2)
    for j in range(n_st):
        mj = 2.0 * stations[j, ST_MASS]
        inertia += mj * ((pose[j, 17] - xcg) ** 2 + (pose[j, 18] - ycg) ** 2)
    wv[W_XCG], wv[W_YCG], wv[W_INERTIA] = xcg, ycg, inertia
    wv[W_CBS], wv[W_CBP] = math.cos(ang[0]), math.cos(ang[1])
    wv[W_CZS], wv[W_CZP] = math.cos(ang[2]), math.cos(ang[3])


@njit(cache=True, fastmath=FASTMATH, inline="always")
def air_frame(km_p, keys, turb, s, t, wv):
    """The body's attitude and the air it meets at time t: (theta, theta rate, the keyed pitch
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
    wx, wy = p[P_WX], p[P_WY]
    for k in range(turb.shape[0]):
        if turb[k, 0] != 0.0:
            wx += turb[k, 0] * math.cos(turb[k, 2] * t + turb[k, 3])
            wy += turb[k, 1] * math.cos(turb[k, 2] * t + turb[k, 4])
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


@njit(cache=True, fastmath=FASTMATH, inline="always")
def air_impulse(km_p, stations, keys, turb, s, t, ang, pose, wv, imp):
    """The impulse of the air the wings carry with them (O7, added mass) for state ``s`` with
    the wing ``ang``/``pose``/``wv`` at time t: world X and Y (N s), and its pitching moment
    about the cg (N m s), into ``imp`` (3,).  The force on the bird is minus its rate."""
    p = km_p
    if p[P_AMASS] < 0.5:  # switched off ([aero] added_mass = false)
        imp[0], imp[1], imp[2] = 0.0, 0.0, 0.0
        return
    th, dth, _, uf, uy, _, climb, x_ref = air_frame(km_p, keys, turb, s, t, wv)
    rho = density(s[S_Y], p[P_RHO0], p[P_T0], p[P_POLY], p[P_RGAS], p[P_G])
    ycg = wv[W_YCG]
    cth, sth = math.cos(th), math.sin(th)
    ubx = uf * cth + uy * sth
    uby = -uf * sth + uy * cth
    geo = th - climb
    cg_, sg_ = math.cos(geo), math.sin(geo)
    imp_t, imp_n, imp_m = 0.0, 0.0, 0.0
    for j in range(stations.shape[0]):
        _, v_beta, v_chord = section_air(pose, j, dth, x_ref, ycg, ubx, uby)
        q_c = chord_rate(stations, j, ang, pose, dth)
        i_mu, i_n = added_mass_impulse(rho, pose[j, 16], v_beta, v_chord, pose[j, 15] + geo, q_c)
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
    a1, a2, a3 = p[P_LA1], p[P_LA2], p[P_LA3]
    thrust = 0.0
    normal = 0.0
    moment = 0.0
    power = 0.0
    for j in range(stations.shape[0]):
        px, py = pose[j, 0], pose[j, 1]
        v_zeta, v_beta, v_chord = section_air(pose, j, dth, x_ref, ycg, ubx, uby)
        alpha = angle_of_attack(pose[j, 15], geo, v_beta, v_chord)  # Eq. 9
        if stations[j, 0] == 0.0:
            cb_j, cz_j = wv[W_CBS], wv[W_CZS]  # Eqs 7, 8: cos beta, cos zeta
        else:
            cb_j, cz_j = wv[W_CBP], wv[W_CZP]
        wgt = 2.0 * stations[j, ST_WEIGHT]  # both wings, trapezoidal span width
        dxb, dyb = px - x_ref, py - ycg
        dxf = dxb * cg_ - dyb * sg_  # cp relative to the cg in the flight-path frame
        dyf = dxb * sg_ + dyb * cg_
        if unsteady:  # O7
            chord = pose[j, 16]
            q_c = chord_rate(stations, j, ang, pose, dth)
            a34, rate = three_quarter_chord(alpha, chord, q_c, v_beta, v_chord)
            base = N_STATE + N_LAG * j
            if stage == 2:
                r_mid = 0.5 * (lagw[j, 1] + rate)
                y1 = lag_update(s0[base], lagw[j, 0], a34, p[P_LB1] * r_mid, dt)
                y2 = lag_update(s0[base + 1], lagw[j, 0], a34, p[P_LB2] * r_mid, dt)
                y3 = lag_update(s0[base + 2], lagw[j, 0], a34, p[P_LB3] * r_mid, dt)
                s[base], s[base + 1], s[base + 2] = y1, y2, y3
            else:
                y1, y2, y3 = s[base], s[base + 1], s[base + 2]
                lagw[j, 0], lagw[j, 1] = a34, rate
            a_lag = lagged_angle(a34, y1, y2, y3, a1, a2, a3)
            chord_angle = pose[j, 15] + geo
            n_load, mu, _ = unsteady_loads(
                rho, chord, v_beta, v_chord, chord_angle, a_lag, q_c, p[P_SIGMA],
                p[P_ALPHA0], cd0, stall, p[P_CLMAX], p[P_KIND], p[P_ETA], p[P_CDCF],
            )  # fmt: skip
        else:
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


@njit(cache=True, fastmath=FASTMATH)
def wing_table(km_p, beat, stations, phases, shoulder, i0, dt, n_steps):
    """wing() at steps i0, i0 + 1, ..., i0 + n_steps (time (i0 + i) dt), for models whose wing motion does not depend
    on the bird's state (all but the sweep model); shared by every bird of a batch."""
    n_t = n_steps + 1
    n_st = stations.shape[0]
    ang_tab = np.zeros((n_t, 12))
    pose_tab = np.zeros((n_t, n_st, N_POSE))
    wv_tab = np.zeros((n_t, N_WING))
    work = np.empty(12)
    twist = np.empty((n_st, 2))
    for i in range(n_t):
        wing(
            km_p,
            beat,
            stations,
            phases,
            shoulder,
            (i0 + i) * dt,
            0.0,
            0.0,
            1.0,
            0.0,
            ang_tab[i],
            work,
            twist,
            pose_tab[i],
            wv_tab[i],
        )
    return ang_tab, pose_tab, wv_tab


@njit(cache=True, fastmath=FASTMATH)
def angle_table(beat, phases, stations, shoulder, i0, dt, n_steps):
    """The sweep model's shared part of wing() at steps i0, i0 + 1, ...: the wing angles and rates
    with the sweep control at 0; the cos and sin of each station's twist (J, 2); and the flap
    weight, stroke, Cd0 and phase (``wv`` columns W_FLAP to W_PHASE).  The angles are affine in
    the control: a bird's zeta_s and zeta_p are the table's plus zc, their rates the table's
    plus dzc (``kinematics.wing_angles``); the twist does not depend on it."""
    n_t = n_steps + 1
    n_st = stations.shape[0]
    ang_tab = np.zeros((n_t, 12))
    tw_tab = np.zeros((n_t, n_st, 2))
    wv_tab = np.zeros((n_t, N_WING))
    work = np.empty(12)
    pose = np.empty((n_st, N_POSE))
    for i in range(n_t):
        t = (i0 + i) * dt
        flap, stroke = wing_angles(t, beat, phases, True, 0.0, 0.0, 1.0, 0.0, ang_tab[i], work)
        wing_pose(ang_tab[i], stations, shoulder, pose)
        twist_trig(pose, tw_tab[i])
        cd0, _ = blended(phases, t, PH_CD0)
        wv_tab[i, W_FLAP], wv_tab[i, W_STROKE] = flap, stroke
        wv_tab[i, W_CD0], wv_tab[i, W_PHASE] = cd0, phase_index(phases, t)
    return ang_tab, tw_tab, wv_tab


@njit(cache=True, fastmath=FASTMATH, inline="always")
def sweep_wing(km_p, stations, shoulder, ang_row, tw_row, wv_row, zc, dzc, ang, pose, wv):
    """wing() of one bird of the sweep model from the shared ``angle_table`` rows."""
    for q in range(12):
        ang[q] = ang_row[q]
    ang[2] += zc
    ang[3] += zc
    ang[8] += dzc
    ang[9] += dzc
    for q in range(W_XCG):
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
    k1 = np.empty(N_STATE)
    tmp = np.empty(ns)
    lagw = np.empty((n_st, 2))
    imp1 = np.zeros(3)
    imp2 = np.zeros(3)
    impx = np.zeros(3)
    impy = np.zeros(3)
    ang, work, twist, pose, wv = wing_scratch(n_st)
    diag = np.empty(N_DIAG)
    diag2 = np.empty(N_DIAG)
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
            off = s[S_TH] - math.atan2(s[S_VY], km_p[P_HEADING] * s[S_VX])
            off = (off + math.pi) % (2.0 * math.pi) - math.pi
            if abs(off) > TUMBLE_ANGLE:
                return STATUS_TUMBLE, i + 1
    return STATUS_OK, 0


@njit(cache=True, parallel=True)
def simulate_parallel(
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
    """``simulate_bird`` over a batch, the birds spread over the cores."""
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


@njit(cache=True)
def simulate_serial(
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
    """``simulate_bird`` over a batch on one core (small batches: no thread start-up)."""
    for b in range(states.shape[0]):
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
def held_wing(km_p, beat, stations, phases, shoulder, s, t, ang, work, twist, pose, wv):
    """wing() of a held state ``s`` at time t (the effort's beat part under energy control)."""
    eff, deff = 1.0, 0.0
    if km_p[P_EFFORT] > 0.5:
        eff, deff = max(s[S_EFF], 0.0), (s[S_DEFF] if s[S_EFF] > 0.0 else 0.0)
    wing(
        km_p, beat, stations, phases, shoulder, t, s[S_ZC], s[S_DZC], eff, deff,
        ang, work, twist, pose, wv,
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


@njit(cache=True, parallel=True)
def march_held(
    km_p, beat, stations, phases, keys, turb, shoulder, states, setpoints, dt, n_warm, out
):
    """Diagnostics of each body state ``states[b]`` (N_STATE,) held fixed while the wing beats,
    at times k dt for k = n_warm, ..., n_warm + R - 1 (``out`` is (n, R, N_DIAG); for a beat
    that repeats, n_warm is best a whole number of beats).

    The wind tunnel and the trim table use this.  The quasi-steady loads have no memory, so
    they are ``evaluate``'s at each instant.  The unsteady model's lag states start steady at
    t = 0 and advance as in flight, by exponential integration, over the ``n_warm`` steps that
    let the start fade and the ones recorded; each recorded row's forces include the added mass
    of the step that starts there, as in a flight's record."""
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


#: Sutherland's law for the air's dynamic viscosity, mu = C T^1.5 / (T + S) (White, Viscous
#: Fluid Flow, 3rd ed., Eq. 1-36: C = 1.458e-6 kg/(m s K^0.5), S = 110.4 K).
SUTHERLAND_C, SUTHERLAND_S = 1.458e-6, 110.4


@njit(cache=True, parallel=True)
def station_diagnostics(km_p, beat, stations, phases, keys, turb, shoulder, rec, out):
    """Each station's angle of attack (rad), lift coefficient and Reynolds number at each row
    of a flight record ``rec`` (R, record_width), into ``out`` (R, J, 3).

    The angle is Eq. 9's, or the unsteady model's lagged three-quarter-chord angle; the lift
    coefficient is the section's force normal to its inflow over 1/2 rho U^2 c; the Reynolds
    number rho U c / mu with Sutherland's viscosity at the polytropic atmosphere's temperature.
    The wing is recomputed from each row's state, so the numbers are the flight's own."""
    p = km_p
    n_st = stations.shape[0]
    unsteady = p[P_UNSTEADY] > 0.5
    n_extra = int(p[P_NEXTRA])
    for b in prange(rec.shape[0]):
        s = np.zeros(N_STATE + n_extra)
        for q in range(N_STATE):
            s[q] = rec[b, 1 + q]
        for q in range(n_extra):
            s[N_STATE + q] = rec[b, N_REC + q]
        t = rec[b, 0]
        ang, work, twist, pose, wv = wing_scratch(n_st)
        held_wing(km_p, beat, stations, phases, shoulder, s, t, ang, work, twist, pose, wv)
        th, dth, _, uf, uy, _, climb, x_ref = air_frame(km_p, keys, turb, s, t, wv)
        rho = density(s[S_Y], p[P_RHO0], p[P_T0], p[P_POLY], p[P_RGAS], p[P_G])
        base = 1.0 - (p[P_POLY] - 1.0) / p[P_POLY] * p[P_G] * s[S_Y] / (p[P_RGAS] * p[P_T0])
        temp = p[P_T0] * max(base, 1e-3)
        mu_air = SUTHERLAND_C * temp**1.5 / (temp + SUTHERLAND_S)
        cth, sth = math.cos(th), math.sin(th)
        ubx = uf * cth + uy * sth
        uby = -uf * sth + uy * cth
        geo = th - climb
        cd0 = wv[W_CD0]
        for j in range(n_st):
            _, v_beta, v_chord = section_air(pose, j, dth, x_ref, wv[W_YCG], ubx, uby)
            alpha = angle_of_attack(pose[j, 15], geo, v_beta, v_chord)
            u = math.sqrt(v_beta * v_beta + v_chord * v_chord)
            chord = pose[j, 16]
            if unsteady:
                q_c = chord_rate(stations, j, ang, pose, dth)
                a34, _ = three_quarter_chord(alpha, chord, q_c, v_beta, v_chord)
                k = N_STATE + N_LAG * j
                a_lag = lagged_angle(a34, s[k], s[k + 1], s[k + 2], p[P_LA1], p[P_LA2], p[P_LA3])
                n_load, mu, _ = unsteady_loads(
                    rho, chord, v_beta, v_chord, pose[j, 15] + geo, a_lag, q_c, p[P_SIGMA],
                    p[P_ALPHA0], cd0, p[P_STALL] > 0.5, p[P_CLMAX], p[P_KIND], p[P_ETA],
                    p[P_CDCF],
                )  # fmt: skip
                q = 0.5 * rho * u * u * chord
                cl = 0.0
                if q > 0.0:  # the force normal to the inflow (v_chord, v_beta)
                    cl = (n_load * v_chord - mu * v_beta) / (u * q)
                out[b, j, 0] = a_lag
            else:
                cl, _ = section_coefficients(
                    alpha, p[P_SIGMA], p[P_ALPHA0], cd0, p[P_STALL] > 0.5, p[P_CLMAX], 0.0
                )
                out[b, j, 0] = alpha
            out[b, j, 1] = cl
            out[b, j, 2] = rho * u * chord / mu_air


def stations_of(km: KernelModel, rec: np.ndarray) -> np.ndarray:
    """``station_diagnostics`` of a flight record: (R, J, 3) angle of attack (rad), lift
    coefficient, Reynolds number."""
    out = np.zeros((rec.shape[0], km.stations.shape[0], 3))
    station_diagnostics(*km, np.ascontiguousarray(rec), out)
    return out
