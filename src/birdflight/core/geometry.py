"""Wing geometry: section stations along the span and their pose in the body frame.

Body frame (docs/model.md, Conventions): origin at the body centre (where the four body
ellipsoids meet), x forward along the body axis, y up, z to the right wing.  Only the right wing
is computed; the left is its mirror image in z and carries the same loads.

A wing segment with dihedral beta and sweep zeta has
    span direction    e = (-sin z, cos z sin b, cos z cos b)
    wing-plane normal n = (0, cos b, -sin b)
    chord direction   c = (cos z, sin z sin b, sin z cos b)   (forward, normal to the leading edge)
i.e. the lateral axis raised by beta about the body axis, then swept back by zeta in the wing
plane.  The span line is the quarter-chord line, which is also each section's centre of
pressure (O4).  The secondaries start at the shoulder; the primaries start at the wrist, the end
of the secondaries, so they move with them (O3).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from .jit import FASTMATH

if TYPE_CHECKING:
    from .params import Bird

# Columns of the station table (one row a spanwise aerofoil section of one wing).
ST_SEG, ST_R, ST_FRAC, ST_CHORD, ST_WEIGHT, ST_MASS = 0, 1, 2, 3, 4, 5
ST_COLS = 6


def station_table(
    root_chord: float,
    taper_s: float,
    taper_p: float,
    span_s: float,
    span_p: float,
    n_s: int,
    n_p: int,
    wing_mass: float,
) -> np.ndarray:
    """Spanwise stations of one wing: ``n_s`` on the secondaries, ``n_p`` on the primaries, the
    wrist station shared, so ``n_s + n_p - 1`` rows.

    The chord tapers linearly on each segment (root_chord -> taper_s*root_chord at the wrist ->
    taper_p times that at the tip).  ``ST_WEIGHT`` is the trapezoidal-rule span width of each
    station, so sum(weight * f) integrates a per-unit-span load f over the span.  The wing's
    mass is spread like a uniform plate: each station carries mass in proportion to
    chord * weight.
    """
    rows = []
    for j in range(n_s):
        frac = j / (n_s - 1)
        rows.append([0.0, frac * span_s, frac, root_chord * (1 - (1 - taper_s) * frac)])
    c_wrist = root_chord * taper_s
    for j in range(1, n_p):
        frac = j / (n_p - 1)
        rows.append([1.0, frac * span_p, frac, c_wrist * (1 - (1 - taper_p) * frac)])
    tab = np.zeros((len(rows), ST_COLS))
    tab[:, :4] = rows
    hs, hp = span_s / (n_s - 1), span_p / (n_p - 1)
    for j in range(len(rows)):
        if j < n_s - 1:
            w = hs if j > 0 else hs / 2
        elif j == n_s - 1:
            w = hs / 2 + hp / 2
        else:
            w = hp if j < len(rows) - 1 else hp / 2
        tab[j, ST_WEIGHT] = w
    area = tab[:, ST_CHORD] * tab[:, ST_WEIGHT]
    tab[:, ST_MASS] = wing_mass * area / area.sum()
    return tab


@njit(cache=True, fastmath=FASTMATH)
def segment_frame(beta: float, zeta: float, dbeta: float, dzeta: float) -> tuple[float, ...]:
    """Span direction e, its time rate, wing normal n and chord direction c of a segment.

    Returns 12 floats: e (3), de/dt (3), n (3), c (3).
    """
    return segment_frame_of(math.sin(beta), math.cos(beta), zeta, dbeta, dzeta)


@njit(cache=True, fastmath=FASTMATH)
def segment_frame_of(
    sb: float, cb: float, zeta: float, dbeta: float, dzeta: float
) -> tuple[float, ...]:
    """``segment_frame`` given the dihedral's sine ``sb`` and cosine ``cb``."""
    sz, cz = math.sin(zeta), math.cos(zeta)
    ex, ey, ez = -sz, cz * sb, cz * cb
    # de/dt = de/dbeta * dbeta + de/dzeta * dzeta
    dex = -cz * dzeta
    dey = cz * cb * dbeta - sz * sb * dzeta
    dez = -cz * sb * dbeta - sz * cb * dzeta
    return ex, ey, ez, dex, dey, dez, 0.0, cb, -sb, cz, sz * sb, sz * cb


@njit(cache=True, fastmath=FASTMATH)
def wing_pose(ang: np.ndarray, stations: np.ndarray, shoulder: np.ndarray, out: np.ndarray) -> None:
    """Pose of every station of the right wing in the body frame.

    Parameters
    ----------
    ang : (12,) wing angles and rates from ``kinematics.wing_motion`` (rad, rad/s).
    stations : (J, ST_COLS) station table.
    shoulder : (3,) shoulder position in the body frame (m).
    out : (J, >= 17) filled per station with: quarter-chord point (3, m), its velocity from the
        wing motion (3, m/s), span direction e (3), wing normal n (3), chord direction c (3),
        twist theta (rad), chord (m).
    """
    sbs, cbs = math.sin(ang[0]), math.cos(ang[0])
    sbp, cbp = math.sin(ang[1]), math.cos(ang[1])
    wing_pose_of(ang, sbs, cbs, sbp, cbp, stations, shoulder, out)


@njit(cache=True, fastmath=FASTMATH)
def wing_pose_of(
    ang: np.ndarray,
    sbs: float,
    cbs: float,
    sbp: float,
    cbp: float,
    stations: np.ndarray,
    shoulder: np.ndarray,
    out: np.ndarray,
) -> None:
    """``wing_pose`` given the sines and cosines of the two dihedrals, ang[0] and ang[1] (the
    sweep model's birds share them: only their sweeps are their own)."""
    fs = segment_frame_of(sbs, cbs, ang[2], ang[6], ang[8])
    fp = segment_frame_of(sbp, cbp, ang[3], ang[7], ang[9])
    span_s = 0.0
    for j in range(stations.shape[0]):
        if stations[j, ST_SEG] == 0.0:
            span_s = max(span_s, stations[j, ST_R])
    wx = shoulder[0] + span_s * fs[0]
    wy = shoulder[1] + span_s * fs[1]
    wz = shoulder[2] + span_s * fs[2]
    for j in range(stations.shape[0]):
        r = stations[j, ST_R]
        frac = stations[j, ST_FRAC]
        if stations[j, ST_SEG] == 0.0:
            f = fs
            out[j, 0] = shoulder[0] + r * f[0]
            out[j, 1] = shoulder[1] + r * f[1]
            out[j, 2] = shoulder[2] + r * f[2]
            out[j, 3] = r * f[3]
            out[j, 4] = r * f[4]
            out[j, 5] = r * f[5]
            out[j, 15] = frac * ang[4]
        else:
            f = fp
            out[j, 0] = wx + r * f[0]
            out[j, 1] = wy + r * f[1]
            out[j, 2] = wz + r * f[2]
            out[j, 3] = span_s * fs[3] + r * f[3]
            out[j, 4] = span_s * fs[4] + r * f[4]
            out[j, 5] = span_s * fs[5] + r * f[5]
            out[j, 15] = ang[4] + frac * ang[5]
        for k in range(3):
            out[j, 6 + k] = f[k]
            out[j, 9 + k] = f[6 + k]
            out[j, 12 + k] = f[9 + k]
        out[j, 16] = stations[j, ST_CHORD]


def body_mass_properties(
    body_front: float,
    body_rear: float,
    body_top: float,
    body_bottom: float,
    head_length: float,
    head_height: float,
    head_x: float,
    head_y: float,
    body_mass: float,
    head_mass: float,
) -> tuple[float, float, float]:
    """Centre of mass (x, y) and pitch moment of inertia about it of body + head.

    The body is four quarter-ellipsoids (front/rear x top/bottom octant pairs, Sect. 8), each of
    uniform density, so each carries mass in proportion to its volume (pi a b c / 3; the common
    lateral semi-axis cancels).  A quarter-ellipsoid's centroid lies 3a/8 and 3b/8 from the
    centre along its two semi-axes, and its moment of inertia about the centre's z axis is
    m (a^2 + b^2) / 5, the same per unit mass as the whole ellipsoid.  The head is an ellipsoid
    centred at (head_x, head_y).
    """
    quarters = []
    for a, sx in ((body_front, 1.0), (body_rear, -1.0)):
        for b, sy in ((body_top, 1.0), (body_bottom, -1.0)):
            quarters.append((a * b, sx * 3 * a / 8, sy * 3 * b / 8, (a * a + b * b) / 5))
    vol = sum(q[0] for q in quarters)
    m_tot = body_mass + head_mass
    xs = sum(body_mass * q[0] / vol * q[1] for q in quarters) + head_mass * head_x
    ys = sum(body_mass * q[0] / vol * q[2] for q in quarters) + head_mass * head_y
    x_c, y_c = xs / m_tot, ys / m_tot
    inertia = sum(body_mass * q[0] / vol * q[3] for q in quarters)  # about the body centre
    inertia += head_mass * ((head_length**2 + head_height**2) / 5 + head_x**2 + head_y**2)
    inertia -= m_tot * (x_c**2 + y_c**2)  # parallel-axis shift to the body+head centre of mass
    return x_c, y_c, inertia


def body_inertia(
    body_front: float,
    body_rear: float,
    body_top: float,
    body_bottom: float,
    body_half_width: float,
    head_length: float,
    head_height: float,
    head_width: float,
    head_x: float,
    head_y: float,
    body_mass: float,
    head_mass: float,
) -> tuple[float, float, float, float]:
    """Inertia tensor of body + head about their centre of mass, in the body frame:
    (I_xx, I_yy, I_zz, I_xy); I_xz = I_yz = 0 by left-right symmetry.

    Each quarter-ellipsoid (semi-axes a along x, b along y, the shared lateral c) carries
    m (b^2 + c^2) / 5, m (a^2 + c^2) / 5 and m (a^2 + b^2) / 5 about the body centre's axes,
    as a whole ellipsoid does per unit mass, and its x-y product integral x y dm is
    +-m a b 2 / (5 pi) (over the quarter of the unit ball x, y > 0 the mean of x y is
    (1/5)(1/2)(4/3) / (pi/3)).  The head is a whole ellipsoid at (head_x, head_y).  The
    parallel-axis rule moves the sum to the centre of mass; I_xy = -integral x y dm.
    """
    c = body_half_width
    quarters = []
    for a, sx in ((body_front, 1.0), (body_rear, -1.0)):
        for b, sy in ((body_top, 1.0), (body_bottom, -1.0)):
            quarters.append((a * b, a, b, sx, sy))
    vol = sum(q[0] for q in quarters)
    ixx = iyy = izz = pxy = 0.0  # about the body centre; pxy = integral x y dm
    for v, a, b, sx, sy in quarters:
        m = body_mass * v / vol
        ixx += m * (b * b + c * c) / 5
        iyy += m * (a * a + c * c) / 5
        izz += m * (a * a + b * b) / 5
        pxy += sx * sy * m * a * b * 2 / (5 * math.pi)
    hl, hh, hw = head_length, head_height, head_width
    ixx += head_mass * ((hh * hh + hw * hw) / 5 + head_y**2)
    iyy += head_mass * ((hl * hl + hw * hw) / 5 + head_x**2)
    izz += head_mass * ((hl * hl + hh * hh) / 5 + head_x**2 + head_y**2)
    pxy += head_mass * head_x * head_y
    x_c, y_c, _ = body_mass_properties(
        body_front, body_rear, body_top, body_bottom, head_length, head_height,
        head_x, head_y, body_mass, head_mass,
    )  # fmt: skip
    m_tot = body_mass + head_mass
    ixx -= m_tot * y_c * y_c
    iyy -= m_tot * x_c * x_c
    izz -= m_tot * (x_c * x_c + y_c * y_c)
    pxy -= m_tot * x_c * y_c
    return ixx, iyy, izz, -pxy


def bird_body_inertia(b: Bird) -> tuple[float, float, float, float]:
    """``body_inertia`` of a bird's body and head."""
    hx, hy = b.head_centre
    return body_inertia(
        b.body.front, b.body.rear, b.body.top, b.body.bottom, b.body.half_width,
        b.head.length, b.head.height, b.head.width, hx, hy, b.body_mass, b.head_mass,
    )  # fmt: skip


def bird_body_mass_properties(b: Bird) -> tuple[float, float, float]:
    """``body_mass_properties`` of a bird's body and head, with its mass split and its head
    where the bird places it."""
    hx, hy = b.head_centre
    return body_mass_properties(
        b.body.front,
        b.body.rear,
        b.body.top,
        b.body.bottom,
        b.head.length,
        b.head.height,
        hx,
        hy,
        b.body_mass,
        b.head_mass,
    )
