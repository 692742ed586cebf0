"""The air's own motion: steady wind, frozen von Karman turbulence and thermal updrafts
(docs/model.md, "Wind").

``wind_at`` is the kernel's one wind function: the air's velocity in the world (X forward, Y
up, Z to the right) at a point and an instant.  It reads the steady wind from the parameter
pack and everything else from one table, ``wind_table``, packed from the scenario:

- row 0, the header: number of turbulence modes, number of thermals, the steady wind's Z
  component, the height Y of the ground;
- a row per turbulence mode: world axis (0 X, 1 Y, 2 Z), amplitude, wavevector (kx, ky, kz),
  phase; the component along that axis is amp cos(k . r + phase);
- a row per thermal: its centre (X, Z), the mixing height zi, the convective velocity w*,
  the drift flag and the area of the cell it feeds (0: no environmental sink).

Turbulence is frozen (Taylor): a fixed field of position carried along by the steady wind,
so a bird that comes back to the same air meets the same gust.  Each component is one
component of its own isotropic, divergence-free random Fourier field (Kraichnan 1970,
Phys. Fluids 13: 22-31) with the von Karman energy spectrum; along X that gives the
longitudinal von Karman spectrum for u (X) and the transverse one for v (Z) and w (Y), the
forms of MIL-HDBK-1797.  Scales and intensities are given, or those of MIL-HDBK-1797's
low-altitude model.

The thermal is Allen's (2006, NASA/TM-2006-214382, "Updraft model for development of
autonomous soaring uninhabited air vehicles"): a smoothed rotated-trapezoid updraft, a
downdraft ring in the upper boundary layer and an environmental sink that balance its mass
flux over the cell.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .jit import FASTMATH
from .layout import P_WX, P_WY
from .params import FOOT, Scenario

#: Columns of the wind table.
WIND_COLS = 8
#: Header slots (row 0).
WH_MODES, WH_THERMALS, WH_WZ, WH_GROUND = 0, 1, 2, 3
#: Thermal row slots.
TH_X, TH_Z, TH_ZI, TH_WSTAR, TH_DRIFT, TH_AREA = 0, 1, 2, 3, 4, 5

#: The von Karman spectra's constant a = Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.339: it makes
#: L the integral scale of the longitudinal correlation (von Karman 1948; MIL-HDBK-1797).
VK_A = 1.339


#: Wavenumbers of the modes: log-spaced over [0.02, 200] / L.  Below 0.02/L the energy
#: spectrum holds 3e-9 of the energy; above 200/L, 1.7 % of the longitudinal variance (its
#: spectrum falls as k^-5/3), which the scaling to the requested RMS puts back into the band.
K_LOW, K_HIGH = 0.02, 200.0

#: Allen 2006's shape constants: the smoothed updraft shape w/w_peak = 1 / (1 + (k1 |r/r2 + k3|)^k2)
#: + k4 r/r2 for seven ratios r1/r2 of the trapezoid's inner to outer radius (columns r1/r2,
#: k1, k2, k3, k4).
ALLEN_SHAPES = np.array(
    [
        [0.14, 1.5352, 2.5826, -0.0113, -0.1950],
        [0.25, 1.5265, 3.6054, -0.0176, -0.1265],
        [0.36, 1.4866, 4.8356, -0.0320, -0.0818],
        [0.47, 1.2042, 7.7904, 0.0848, -0.0445],
        [0.58, 0.8816, 13.9720, 0.3404, -0.0216],
        [0.69, 0.7067, 23.9940, 0.5689, -0.0099],
        [0.80, 0.6189, 42.7965, 0.7157, -0.0033],
    ]
)


# --------------------------------------------------------------------------------------------
# Spectra (the analytic forms the generated field is checked against)


def von_karman_longitudinal(k: np.ndarray, sigma: float, length: float) -> np.ndarray:
    """One-sided PSD (m^2/s^2 per rad/m) of the velocity along the separation:
    Phi_u(k) = sigma^2 (2 L / pi) / (1 + (a L k)^2)^(5/6) (MIL-HDBK-1797); its integral over
    k > 0 is sigma^2."""
    x = (VK_A * length * k) ** 2
    return sigma**2 * (2.0 * length / math.pi) / (1.0 + x) ** (5.0 / 6.0)


def von_karman_transverse(k: np.ndarray, sigma: float, length: float) -> np.ndarray:
    """One-sided PSD of a velocity across the separation: Phi_v(k) = sigma^2 (L / pi)
    (1 + 8/3 (a L k)^2) / (1 + (a L k)^2)^(11/6) (MIL-HDBK-1797; isotropy ties it to the
    longitudinal one, Phi_v = (Phi_u - k dPhi_u/dk) / 2)."""
    x = (VK_A * length * k) ** 2
    return sigma**2 * (length / math.pi) * (1.0 + 8.0 / 3.0 * x) / (1.0 + x) ** (11.0 / 6.0)


def von_karman_energy(k: np.ndarray, length: float) -> np.ndarray:
    """The von Karman energy spectrum's shape, E(k) ~ (a L k)^4 / (1 + (a L k)^2)^(17/6)
    (unnormalised: the modes are scaled to the requested RMS)."""
    x = (VK_A * length * k) ** 2
    return x * x / (1.0 + x) ** (17.0 / 6.0)


def low_altitude(height: float, wind_6m: float) -> tuple[tuple[float, float, float], ...]:
    """MIL-HDBK-1797's low-altitude von Karman turbulence at ``height`` (m above the ground,
    10-1000 ft) for the wind ``wind_6m`` at 20 ft (6.1 m): ((sigma_u, sigma_v, sigma_w),
    (L_u, L_v, L_w)) in m/s and m.  sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w /
    (0.177 + 0.000823 h)^0.4, L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (h in ft)."""
    h = height / FOOT
    s = 0.177 + 0.000823 * h
    sw = 0.1 * wind_6m
    su = sw / s**0.4
    lu = height / s**1.2
    return (su, su, sw), (lu, lu, height)


def turbulence_scales(scn: Scenario) -> tuple[tuple[float, float, float], ...] | None:
    """The (sigma, L) of the three components (u along X, v along Z, w along Y), or None
    without turbulence."""
    w = scn.wind
    if w.wind_speed_6m > 0.0:
        height = (
            w.turbulence_height
            if w.turbulence_height is not None
            else scn.initial.position[1] - scn.simulation.ground
        )
        return low_altitude(height, w.wind_speed_6m)
    if w.turbulence_intensity == 0.0:
        return None
    s, ell = w.turbulence_intensity, w.turbulence_length
    return (s, s, s), (ell, ell, ell)


def turbulence_modes(
    sigma: float, length: float, axis: int, modes: int, rng: np.random.Generator
) -> np.ndarray:
    """Rows (axis, amp, kx, ky, kz, phase) of one velocity component: component ``axis`` of
    an isotropic solenoidal field of ``modes`` random Fourier modes (Kraichnan 1970) with the
    von Karman energy spectrum of scale ``length``, scaled to RMS ``sigma``.

    Mode n has a wavenumber |k_n| in the n-th of log-spaced bins (stratified), a direction
    uniform on the sphere and a velocity direction uniform in the plane normal to it (so the
    field is divergence-free), and amplitude sqrt(2 E(k_n) dk_n)."""
    edges = np.geomspace(K_LOW / length, K_HIGH / length, modes + 1)
    k = np.sqrt(edges[:-1] * edges[1:]) * np.exp(
        rng.uniform(-0.5, 0.5, modes) * np.diff(np.log(edges))
    )
    amp = np.sqrt(2.0 * von_karman_energy(k, length) * np.diff(edges))
    # directions uniform on the sphere
    cz = rng.uniform(-1.0, 1.0, modes)
    az = rng.uniform(0.0, 2.0 * np.pi, modes)
    sz = np.sqrt(1.0 - cz * cz)
    khat = np.column_stack([sz * np.cos(az), sz * np.sin(az), cz])
    # two unit vectors normal to khat, and the velocity direction at a random angle between them
    ref = np.where(np.abs(khat[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(khat, ref)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(khat, e1)
    psi = rng.uniform(0.0, 2.0 * np.pi, modes)
    e = e1 * np.cos(psi)[:, None] + e2 * np.sin(psi)[:, None]
    a = amp * e[:, axis]
    a *= sigma / math.sqrt(0.5 * float(np.sum(a * a)))  # RMS sigma: each mode's mean square a^2/2
    rows = np.zeros((modes, WIND_COLS))
    rows[:, 0] = axis
    rows[:, 1] = a
    rows[:, 2:5] = khat * k[:, None]
    rows[:, 5] = rng.uniform(0.0, 2.0 * np.pi, modes)
    return rows


#: The world axis of each turbulence component u, v, w (X forward, Z lateral, Y vertical).
COMPONENT_AXES = (0, 2, 1)


def wind_table(scn: Scenario) -> np.ndarray:
    """The scenario's wind packed for ``wind_at`` (module docstring: the rows)."""
    w = scn.wind
    header = np.zeros((1, WIND_COLS))
    header[0, WH_GROUND] = scn.simulation.ground
    parts = [header]
    scales = turbulence_scales(scn)
    if scales is not None:
        rng = np.random.default_rng(w.seed)
        for c, axis in enumerate(COMPONENT_AXES):
            sigma, length = scales[0][c], scales[1][c]
            if sigma > 0.0:
                parts.append(turbulence_modes(sigma, length, axis, w.turbulence_modes, rng))
    header[0, WH_MODES] = sum(p.shape[0] for p in parts[1:])
    for th in w.thermals:
        row = np.zeros((1, WIND_COLS))
        row[0, TH_X], row[0, TH_Z] = th.position
        row[0, TH_ZI], row[0, TH_WSTAR] = th.mixing_height, th.convective_velocity
        row[0, TH_DRIFT] = float(th.drift)
        row[0, TH_AREA] = th.spacing**2
        parts.append(row)
    header[0, WH_THERMALS] = len(w.thermals)
    return np.ascontiguousarray(np.concatenate(parts))


# --------------------------------------------------------------------------------------------
# Allen's thermal


@njit(cache=True, fastmath=FASTMATH)
def allen_radii(h, zi):
    """Allen 2006, the updraft's size: the outer radius r2 of the updraft (the mean-updraft radius,
    at least 10 m) and its inner radius r1 at height h in a mixing layer of depth zi:
    r2 = 0.102 (h/zi)^(1/3) (1 - 0.25 h/zi) zi; r1/r2 = 0.0011 r2 + 0.14 below 600 m, else 0.8.
    Returns (r_bar, r2, r1/r2)."""
    zz = h / zi
    rbar = 0.102 * zz ** (1.0 / 3.0) * (1.0 - 0.25 * zz) * zi
    r2 = max(rbar, 10.0)
    ratio = 0.0011 * r2 + 0.14 if r2 < 600.0 else 0.8
    return rbar, r2, ratio


@njit(cache=True, fastmath=FASTMATH)
def allen_mean_updraft(h, zi, wstar):
    """Allen 2006 (after Lenschow & Stephens 1980): the mean updraft inside r2,
    w_bar = w* (h/zi)^(1/3) (1 - 1.1 h/zi)."""
    zz = h / zi
    return wstar * zz ** (1.0 / 3.0) * (1.0 - 1.1 * zz)


@njit(cache=True, fastmath=FASTMATH)
def allen_peak(wbar, r2, r1):
    """Allen 2006, the peak updraft of the rotated trapezoid (flat at w_peak to r1,
    falling linearly to 0 at r2) whose mean over the disc r < r2 is w_bar:
    w_peak = 3 w_bar (r2^3 - r2^2 r1) / (r2^3 - r1^3)."""
    return 3.0 * wbar * (r2**3 - r2 * r2 * r1) / (r2**3 - r1**3)


@njit(cache=True, fastmath=FASTMATH)
def allen_updraft(r, h, zi, wstar, area):
    """Allen 2006's vertical velocity (m/s, up positive) at distance r from the thermal's
    axis and height h above the ground, in a mixing layer zi deep with convective velocity w*;
    ``area`` is the cell the thermal feeds (m^2; 0 for no environmental sink).

    The smoothed trapezoid (``ALLEN_SHAPES``) up to zi; the downdraft ring (pi/6) sin(pi r/r2)
    w_bar between r1 and 2 r2, weighted 2.5 (h/zi - 0.5) from h/zi = 0.5 to 0.9;
    the environmental sink w_e = -A_t w_bar (1 - s_wd) / (A - A_t), A_t = pi r_bar^2, which
    closes the cell's mass balance; outside r1 the updraft is stretched so it meets
    the sink, w = w2 (1 - w_e / w_peak) + w_e.  Zero at and below the ground and at
    and above zi."""
    if h <= 0.0 or h >= zi:
        return 0.0
    zz = h / zi
    rbar, r2, ratio = allen_radii(h, zi)
    r1 = ratio * r2
    wbar = allen_mean_updraft(h, zi, wstar)
    wpk = allen_peak(wbar, r2, r1)
    # the shape of the nearest tabulated ratio r1/r2 (Allen picks by the midpoints)
    row = ALLEN_SHAPES.shape[0] - 1
    for i in range(ALLEN_SHAPES.shape[0] - 1):
        if ratio < 0.5 * (ALLEN_SHAPES[i, 0] + ALLEN_SHAPES[i + 1, 0]):
            row = i
            break
    k1, k2, k3, k4 = (
        ALLEN_SHAPES[row, 1],
        ALLEN_SHAPES[row, 2],
        ALLEN_SHAPES[row, 3],
        ALLEN_SHAPES[row, 4],
    )
    rr = r / r2
    ws = max(1.0 / (1.0 + (k1 * abs(rr + k3)) ** k2) + k4 * rr, 0.0)
    swd = 2.5 * (zz - 0.5) if 0.5 < zz <= 0.9 else 0.0
    wd = 0.0
    if r > r1 and rr < 2.0:
        wd = min(swd * (math.pi / 6.0) * math.sin(math.pi * rr), 0.0)
    w2 = ws * wpk + wd * wbar
    we = 0.0
    if area > 0.0:
        at = math.pi * rbar * rbar
        we = min(-at * wbar * (1.0 - swd) / (area - at), 0.0)
    if r > r1:
        return w2 * (1.0 - we / wpk) + we
    return w2


def thermal_cores(
    scn: Scenario, t: np.ndarray, y: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Where each of the scenario's thermals is for a bird at height ``y`` (world Y, m) at times
    ``t`` (s): per thermal the axis (X, Z) at each instant, moved with the steady wind when it
    drifts (as ``wind_at`` moves it), and its outer updraft radius r2 at the bird's height
    (``allen_radii``; nan where the bird is outside the mixing layer, which has no updraft).
    For drawing the thermal beside a flight."""
    t = np.asarray(t, dtype=float)
    h = np.asarray(y, dtype=float) - scn.simulation.ground
    out = []
    for th in scn.wind.thermals:
        vx = scn.wind.velocity[0] if th.drift else 0.0  # the table's Z wind is 0 (a 2-D wind)
        x = th.position[0] + vx * t
        z = np.full_like(t, th.position[1])
        r2 = np.full_like(t, np.nan)
        for i, hi in enumerate(h):
            if 0.0 < hi < th.mixing_height:
                r2[i] = allen_radii(float(hi), th.mixing_height)[1]
        out.append((x, z, r2))
    return out


# --------------------------------------------------------------------------------------------
# The wind function


@njit(cache=True, fastmath=FASTMATH, inline="always")
def wind_at(km_p, tab, x, y, z, t):
    """The air's velocity (wx, wy, wz) in the world at point (x, y, z) and time t: the steady
    wind, the frozen turbulence it carries (evaluated at the point moved back with the steady
    wind: Taylor's hypothesis) and the thermals' updrafts."""
    wx, wy, wz = km_p[P_WX], km_p[P_WY], tab[0, WH_WZ]
    n_modes, n_th = int(tab[0, WH_MODES]), int(tab[0, WH_THERMALS])
    xa, ya, za = x - wx * t, y - wy * t, z - wz * t
    ux, uy, uz = wx, wy, wz
    for k in range(1, 1 + n_modes):
        v = tab[k, 1] * math.cos(tab[k, 2] * xa + tab[k, 3] * ya + tab[k, 4] * za + tab[k, 5])
        axis = int(tab[k, 0])
        if axis == 0:
            ux += v
        elif axis == 1:
            uy += v
        else:
            uz += v
    h = y - tab[0, WH_GROUND]
    for i in range(1 + n_modes, 1 + n_modes + n_th):
        drift = tab[i, TH_DRIFT]
        dx = x - (tab[i, TH_X] + drift * wx * t)
        dz = z - (tab[i, TH_Z] + drift * wz * t)
        r = math.sqrt(dx * dx + dz * dz)
        uy += allen_updraft(r, h, tab[i, TH_ZI], tab[i, TH_WSTAR], tab[i, TH_AREA])
    return ux, uy, uz


@njit(cache=True, fastmath=FASTMATH)
def wind_samples(km_p, tab, xs, ys, zs, ts, out):
    """``wind_at`` at many points (a helper for tests and plots): into ``out`` (n, 3)."""
    for i in range(xs.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = wind_at(km_p, tab, xs[i], ys[i], zs[i], ts[i])
