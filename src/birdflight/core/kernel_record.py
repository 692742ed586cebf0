"""The kernel's per-station record: each section's angle of attack, lift coefficient and
Reynolds number along a flight, recomputed from its record (``stations_of``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .aero import (
    angle_of_attack,
    lag_input_along,
    lagged_angle,
    section_coefficients,
    three_quarter_chord,
    unsteady_loads,
)
from .atmosphere import density
from .kernel_air import air_frame, chord_rate, feathering, section_air
from .kernel_pack import KernelModel
from .kernel_wing import W_CD0, W_YCG, held_wing, wing_scratch
from .layout import (
    N_LAG,
    N_REC,
    N_SIXDOF,
    N_STATE,
    P_ALPHA0,
    P_CDCF,
    P_CLMAX,
    P_ETA,
    P_G,
    P_KIND,
    P_LA1,
    P_LA2,
    P_LA3,
    P_NEXTRA,
    P_POLY,
    P_RGAS,
    P_RHO0,
    P_SIGMA,
    P_SIXDOF,
    P_STALL,
    P_T0,
    P_UNSTEADY,
    S_Y,
)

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
    lag0 = N_STATE + (N_SIXDOF if p[P_SIXDOF] > 0.5 else 0)  # the lag states' first slot
    for b in prange(rec.shape[0]):
        s = np.zeros(N_STATE + n_extra)
        for q in range(N_STATE):
            s[q] = rec[b, 1 + q]
        for q in range(n_extra):
            s[N_STATE + q] = rec[b, N_REC + q]
        t = rec[b, 0]
        ang, work, twist, pose, wv = wing_scratch(n_st)
        held_wing(km_p, beat, stations, phases, shoulder, s, t, ang, work, twist, pose, wv)
        th, dth, _, uf, uy, airspeed, climb, x_ref = air_frame(km_p, keys, turb, s, t, wv)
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
            v_zeta, v_beta, v_chord = section_air(pose, j, dth, x_ref, wv[W_YCG], ubx, uby)
            th_d, q_d = feathering(pose, j, v_zeta, v_chord, ubx, uby, airspeed)
            alpha = angle_of_attack(pose[j, 15] + th_d, geo, v_beta, v_chord)
            u = math.sqrt(v_beta * v_beta + v_chord * v_chord)
            chord = pose[j, 16]
            if unsteady:
                q_c = chord_rate(stations, j, ang, pose, dth) + q_d
                ca = pose[j, 15] + th_d + geo
                c_ca, s_ca = math.cos(ca), math.sin(ca)
                a34, rate, along = three_quarter_chord(c_ca, s_ca, chord, q_c, v_beta, v_chord)
                a34 = lag_input_along(along, rate, a34, p[P_ALPHA0])  # as unsteady_section
                k = lag0 + N_LAG * j  # the right wing's (the 3-D left wing's follow)
                a_lag = lagged_angle(a34, s[k], s[k + 1], s[k + 2], p[P_LA1], p[P_LA2], p[P_LA3])
                n_load, mu, _ = unsteady_loads(
                    rho, chord, v_beta, v_chord, c_ca, s_ca, a_lag, q_c, p[P_SIGMA],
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
