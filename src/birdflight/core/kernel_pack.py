"""The kernel's first stage: a scenario packed into the arrays its compiled functions read.

``pack_given`` fills the parameter pack (``layout.PARAMS``: one slot a scalar, with its unit),
the beat, the station table, the phases, the body-angle keyframes, the wind table (steady wind aside) and
the shoulder (``KernelModel``, in the order the kernel's functions take them).  The sweep
model's values the scenario leaves to the bird come later, from ``packing.pack``.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from .aero import lag_coefficients
from .control import MODEL_IDS, keyframe_table
from .geometry import bird_body_inertia, bird_body_mass_properties, station_table
from .kernel_wind import wind_table
from .kinematics import PH_CD0, PH_CLOCK, PH_COLS, PH_FLAP, PH_POSE0
from .layout import (
    N_AM,
    N_LAG,
    N_P,
    N_REC,
    N_SIXDOF,
    N_STATE,
    P_ALPHA0,
    P_AMASS,
    P_ASYM,
    P_BMEAN,
    P_BMEANP,
    P_BRAKE_DCD,
    P_CDA,
    P_CDCF,
    P_CLMAX,
    P_DA_L,
    P_DA_R,
    P_DB_L,
    P_DB_R,
    P_DT_L,
    P_DT_R,
    P_DZ_L,
    P_DZ_R,
    P_E,
    P_EFFORT,
    P_EOMEGA,
    P_ETA,
    P_F,
    P_G,
    P_G14,
    P_HEADING,
    P_IBH,
    P_IXX,
    P_IXY,
    P_IYY,
    P_KDM,
    P_KDS,
    P_KIND,
    P_KPM,
    P_KPS,
    P_L,
    P_LA1,
    P_LA2,
    P_LA3,
    P_LB3,
    P_MASS,
    P_MBH,
    P_MODEL,
    P_NEXTRA,
    P_POLY,
    P_RGAS,
    P_RHO0,
    P_ROLL0,
    P_SIGMA,
    P_SIXDOF,
    P_STALL,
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
    P_WX,
    P_WY,
    P_XBH,
    P_YAW0,
    P_YBH,
    P_ZHI,
    P_ZLIM,
    P_ZLO,
    S3_QW,
    S3_QY,
    S_EFF,
    S_VX,
)
from .params import MODE_DEFAULTS, Bird, Scenario, Wing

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
    beat: np.ndarray  # (19,) beat parameters
    stations: np.ndarray  # (J, ST_COLS)
    phases: np.ndarray  # (K, PH_COLS)
    keys: np.ndarray  # (Q, 3) body-angle keyframes
    turbulence: np.ndarray  # (1 + modes + thermals, WIND_COLS): kernel_wind.wind_table
    shoulder: np.ndarray  # (3,)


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
    if scn.simulation.dynamics == "6dof":
        # The rigid body in 3-D (docs/model.md, "Flight in three dimensions"): its further
        # state after the planar slots, the body and head's inertia tensor, and the attitude
        # the hand-crafted model holds.
        p[P_SIXDOF], p[P_NEXTRA] = 1.0, float(N_SIXDOF)
        if a.model == "unsteady":  # each wing's lag states after the 3-D slots; no added mass
            p[P_NEXTRA] += 2 * N_LAG * stations.shape[0]
            p[P_AMASS] = 0.0
        p[P_IXX], p[P_IYY], _, p[P_IXY] = bird_body_inertia(b)
        p[P_ROLL0], p[P_YAW0] = scn.initial.roll_angle, scn.initial.yaw_angle
        p[P_TAIL_TWIST] = tl.twist
        asy = scn.asymmetry
        if asy.any:
            p[P_ASYM] = 1.0
            p[P_DB_R], p[P_DB_L] = asy.dihedral_right, asy.dihedral_left
            p[P_DZ_R], p[P_DZ_L] = asy.sweep_right, asy.sweep_left
            p[P_DT_R], p[P_DT_L] = asy.twist_right, asy.twist_left
            p[P_DA_R], p[P_DA_L] = asy.beat_amplitude_right - 1.0, asy.beat_amplitude_left - 1.0
        if asy.any or c.lateral != "off":  # (the yaw damper scales the beat too)
            # Eq. 10: the secondaries' dihedral swings from beta_si to beta_si - 2 A_s, its
            # mean beta_si - A_s; the primaries' follows it, offset by beta_pi (and folds
            # further in the upstroke): their excursion is about that mean plus beta_pi.
            p[P_BMEAN] = bt.dihedral_secondaries_init - bt.flap_amplitude_secondaries
            p[P_BMEANP] = p[P_BMEAN] + bt.dihedral_primaries_init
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
            bt.feathering_root,  # kernel_wing.B_FEATHER_ROOT
            bt.feathering_tip,  # kernel_wing.B_FEATHER_TIP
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
    return KernelModel(p, beat, stations, phases, keys, wind_table(scn), shoulder)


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


def initial_state_from(km: KernelModel) -> np.ndarray:
    """A (1, state_width) state of level flight at 10 m/s, for warming up the JIT."""
    s = np.zeros((1, state_width(km)))
    s[0, S_VX] = 10.0 * km.p[P_HEADING]
    s[0, S_EFF] = 1.0
    if km.p[P_SIXDOF] > 0.5:  # the unit attitude of the heading (a half turn about Y for -1)
        s[0, S3_QW if km.p[P_HEADING] > 0 else S3_QY] = 1.0
    return s
