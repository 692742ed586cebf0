"""The bird's 3-D shape at any instant, built from the same model the core flies.

Every part is a closed, consistently oriented triangle surface (outward normals):

    body    four quarter-ellipsoids meeting at the body centre (Sect. 8; ``core.geometry``)
    head    an ellipsoid ahead of the breast (the core's head, same centre and semi-axes)
    neck    an ellipsoid bridging the gap between breast and head (drawn only: no mass)
    beak    a drooping cone from the front of the head (drawn only: no mass in the core)
    tail    a flat fan behind the body, rounded at its end (drawn only: no mass in the core)
    wing.R  the right wing: a cambered aerofoil at each of the core's spanwise stations, placed
            with that instant's chord, twist, dihedral and sweep (``core.geometry.wing_pose``),
            skinned between stations and closed at root and tip
    wing.L  the left wing: the right one mirrored in z (winding flipped to stay outward)

All coordinates are in the body frame (m): origin at the body centre, x forward along the body
axis, y up, z toward the right wing.  ``world_mesh`` places the bird of one step of a
``Flight`` in the world frame (X horizontal along the path, Y up, z lateral, right wing toward
+z when the bird flies toward +X).

The aerofoil is a NACA 4-digit-style section (Abbott & von Doenhoff 1959, Sect. 6.4) with the
camber line's maximum ``scn.wing.camber`` at 40 % chord and thickness ``scn.wing.thickness``,
with the closed-trailing-edge thickness coefficient (-0.1036).  Each station's quarter-chord
point is the core's station point (its centre of pressure, O4): the leading edge lies a quarter
chord ahead along the twisted chord direction, the trailing edge three quarters behind.

The skeleton used for skinning (``skeleton``, ``joint_transforms``, ``vertex_joints``) has one
joint per wing segment and one per station, so every vertex follows exactly one joint rigidly
and a skinned mesh reproduces ``bird_mesh`` exactly::

    root                                   body frame; body, head, neck, beak, tail follow it
      wing.R.shoulder                      secondaries' frame (dihedral, sweep) at the shoulder
        wing.R.secondary.00 .. .04         a station of the secondaries (twist about the span)
        wing.R.wrist                       primaries' frame at the wrist
          wing.R.primary.01 .. .09         a station of the primaries (twist about the span)
      wing.L.* ...                         the mirror image

(numbers for the default 5 + 10 sections; the wrist station is the last secondary one, shared
with the primaries as in the core).  A joint's frame has its x axis along the twisted chord
(forward), y along the section's up direction and z along the span outward for the right wing;
the left wing's joints are the mirror images conjugated to proper rotations (x forward, y up,
z inboard).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import geometry as G
from ..core import kernel as K
from ..core.flight import Flight
from ..core.params import Scenario

PARTS = ("body", "head", "neck", "beak", "tail", "wing.R", "wing.L")
PART_BODY, PART_HEAD, PART_NECK, PART_BEAK, PART_TAIL, PART_WING_R, PART_WING_L = range(7)

# Resolution at detail = 1 (multiplied by ``detail``).
AEROFOIL_POINTS = 17  # points per aerofoil surface, leading and trailing edge included
ELLIPSOID_RINGS = 24  # rings from pole to pole (an even number keeps a ring on x = 0)
ELLIPSOID_AROUND = 32  # points around a ring (a multiple of 4 keeps points on y = 0, z = 0)
DRAWN_RINGS = 10  # rings of the tail and the beak
DRAWN_AROUND = 16

CAMBER_POSITION = 0.4  # chord fraction of the maximum camber (the "4" of NACA 4-digit)

# Drawn-only parts, in units of the body's and head's semi-axes: the tail reaches 0.8 body.rear
# beyond the body and spreads to 1.5 times the body's width, the beak half a head.length beyond
# the head (a golden eagle's proportions by eye, not measured values).
TAIL_ROOT = 0.6  # tail root this fraction of body.rear behind the body centre (inside the body)
TAIL_HALF_WIDTH_ROOT = 0.45  # in body.half_width
TAIL_HALF_THICKNESS_ROOT = 0.25  # in body.top
TAIL_HALF_THICKNESS_END = 0.06  # in body.top
TAIL_ROUNDING = 0.25  # last fraction of the tail's length rounded off in plan and elevation
BEAK_BASE = 0.55  # beak base this fraction of head.length ahead of the head centre
BEAK_LENGTH = 0.95  # in head.length, from the base
BEAK_RADIUS = 0.42  # base radius in head.height
BEAK_DROOP = 0.35  # tip this fraction of the beak length below the beak's axis
NECK_OVERLAP = 0.02  # m the neck reaches into the body and into the head beyond the gap's ends
NECK_RADIUS = 0.8  # in the head's height and width


def aerofoil(camber: float, thickness: float, n: int = AEROFOIL_POINTS) -> np.ndarray:
    """Closed aerofoil loop in chord units.

    Parameters
    ----------
    camber : maximum camber of the mean line, fraction of the chord (at 40 % chord).
    thickness : maximum thickness, fraction of the chord.
    n : points per surface, leading and trailing edge included (cosine spacing).

    Returns
    -------
    (2n - 2, 2) float array of (x, y): x from the leading edge (0) to the trailing edge (1),
    y up.  Index 0 is the trailing edge, 1 .. n-2 the upper surface toward the leading edge,
    n-1 the leading edge, n .. 2n-3 the lower surface back toward the trailing edge; upper
    point i and lower point 2n-2-i sit either side of the same mean-line point.
    """
    x = 0.5 * (1.0 + np.cos(np.linspace(0.0, math.pi, n)))  # 1 (trailing edge) -> 0
    p = CAMBER_POSITION
    fore = x < p
    yc = np.where(
        fore,
        camber / p**2 * (2 * p * x - x**2),
        camber / (1 - p) ** 2 * ((1 - 2 * p) + 2 * p * x - x**2),
    )
    slope = np.where(fore, 2 * camber / p**2 * (p - x), 2 * camber / (1 - p) ** 2 * (p - x))
    # Half thickness, closed trailing edge (the coefficients sum to zero at x = 1).
    yt = (
        5
        * thickness
        * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    )
    yt[0] = 0.0
    s, c = np.sin(np.arctan(slope)), np.cos(np.arctan(slope))
    upper = np.column_stack([x - yt * s, yc + yt * c])
    lower = np.column_stack([x + yt * s, yc - yt * c])
    return np.concatenate([upper, lower[-2:0:-1]])


def _cap(n: int, offset: int, flip: bool) -> np.ndarray:
    """Triangles closing an aerofoil loop (see ``aerofoil``) across its chord, no new vertices."""
    m = 2 * n - 2

    def low(i: int) -> int:
        return (m - i) % m

    tris = [(0, 1, low(1))]
    for i in range(1, n - 2):
        tris += [(i, i + 1, low(i + 1)), (i, low(i + 1), low(i))]
    tris.append((n - 2, n - 1, low(n - 2)))
    f = np.array(tris, dtype=np.int64) + offset
    return f[:, ::-1] if flip else f


def _signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _outward(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``f`` with its winding reversed if it encloses ``v`` inside-out."""
    return f if _signed_volume(v, f) > 0 else f[:, ::-1].copy()


def _tube(start: np.ndarray, rings: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A closed surface: pole ``start`` (3,), ``rings`` (K, n, 3) in order, pole ``end`` (3,).

    Vertices are [start, rings row by row, end]; faces are fans at the poles and two triangles
    per quad between rings, wound outward.
    """
    k, n = rings.shape[:2]
    v = np.concatenate([start[None], rings.reshape(-1, 3), end[None]])
    idx = 1 + np.arange(k * n).reshape(k, n)
    nxt = np.roll(idx, -1, axis=1)
    last = len(v) - 1
    faces = [np.column_stack([np.zeros(n, dtype=np.int64), nxt[0], idx[0]])]
    for r in range(k - 1):
        a, b, c, d = idx[r], nxt[r], nxt[r + 1], idx[r + 1]
        faces += [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
    faces.append(np.column_stack([np.full(n, last), idx[-1], nxt[-1]]))
    f = np.concatenate(faces).astype(np.int64)
    return v, _outward(v, f)


def octant_ellipsoid(
    centre: tuple[float, float, float],
    front: float,
    rear: float,
    top: float,
    bottom: float,
    half_width: float,
    rings: int = ELLIPSOID_RINGS,
    around: int = ELLIPSOID_AROUND,
) -> tuple[np.ndarray, np.ndarray]:
    """Closed surface made of the octants of four ellipsoids that meet at ``centre``.

    Parameters
    ----------
    centre : (3,) where the octants meet (m).
    front, rear : semi-axes along +x and -x (m).
    top, bottom : semi-axes along +y and -y (m).
    half_width : semi-axis along z, both sides (m).
    rings, around : rings from the front pole to the rear pole, points per ring.  With
        ``rings`` even and ``around`` a multiple of 4 every triangle lies in one octant.

    Returns
    -------
    vertices (n, 3) float (m), faces (m, 3) int.
    """
    u = np.pi * np.arange(1, rings) / rings
    w = 2 * np.pi * np.arange(around) / around
    cu, su = np.cos(u)[:, None], np.sin(u)[:, None]
    cw, sw = np.cos(w)[None, :], np.sin(w)[None, :]
    x = np.broadcast_to(cu, (rings - 1, around))
    y = su * cw
    z = su * sw
    pts = np.stack(
        [np.where(x >= 0, front, rear) * x, np.where(y >= 0, top, bottom) * y, half_width * z],
        axis=-1,
    )
    c = np.asarray(centre, dtype=float)
    return _tube(c + [front, 0, 0], c + pts, c + [-rear, 0, 0])


def _loft(
    axis: np.ndarray, half_height: np.ndarray, half_width: np.ndarray, around: int
) -> tuple[np.ndarray, np.ndarray]:
    """Closed surface through elliptic sections normal to x at the points ``axis`` (K, 3), with
    semi-axes ``half_height``, ``half_width`` (K,); the first and last points are the poles."""
    w = 2 * np.pi * np.arange(around) / around
    rings = np.repeat(axis[1:-1, None, :], around, axis=1)
    rings[..., 1] += half_height[1:-1, None] * np.cos(w)
    rings[..., 2] += half_width[1:-1, None] * np.sin(w)
    return _tube(axis[0], rings, axis[-1])


def tail(scn: Scenario, detail: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The drawn tail: a flat fan widening backward from inside the body's rear to the tail of
    ``scn.bird.tail`` (its trailing edge and widest span), its end rounded in plan and
    elevation.  The same size whether or not the tail's aerodynamics are switched on.  Body
    frame, m."""
    b, tl = scn.bird.body, scn.bird.tail
    k = DRAWN_RINGS * detail + 2
    s = np.linspace(0.0, 1.0, k)
    x0 = -TAIL_ROOT * b.rear
    length = b.rear + tl.root_gap + tl.length + x0
    u = np.clip((s - (1 - TAIL_ROUNDING)) / TAIL_ROUNDING, 0.0, 1.0)
    rounding = np.sqrt(1.0 - u**2)
    half_w_root = TAIL_HALF_WIDTH_ROOT * b.half_width
    half_w = half_w_root + (0.5 * tl.span - half_w_root) * s
    half_h = b.top * (
        TAIL_HALF_THICKNESS_ROOT + (TAIL_HALF_THICKNESS_END - TAIL_HALF_THICKNESS_ROOT) * s
    )
    axis = np.column_stack([x0 - length * s, np.zeros(k), np.zeros(k)])
    return _loft(axis, half_h * rounding, half_w * rounding, DRAWN_AROUND * detail)


def beak(scn: Scenario, detail: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The drawn beak: a cone from inside the front of the head, its tip drooping.  Body frame, m."""
    b = scn.bird
    head = b.head
    k = DRAWN_RINGS * detail + 2
    s = np.linspace(0.0, 1.0, k)
    x0 = b.body.front + b.neck + head.length + BEAK_BASE * head.length
    length = BEAK_LENGTH * head.length
    radius = BEAK_RADIUS * head.height * (1.0 - s)
    axis = np.column_stack([x0 + length * s, b.head_rise - BEAK_DROOP * length * s**2, np.zeros(k)])
    return _loft(axis, radius, radius, DRAWN_AROUND * detail)


def neck(scn: Scenario, detail: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The drawn neck: an ellipsoid from inside the breast to inside the head.  Body frame, m."""
    b = scn.bird
    hx, hy, _ = head_centre(scn)
    half = 0.5 * (hx - b.body.front) + NECK_OVERLAP
    ry, rz = NECK_RADIUS * b.head.height, NECK_RADIUS * b.head.width
    rings, around = ELLIPSOID_RINGS * detail // 2, ELLIPSOID_AROUND * detail // 2
    centre = (0.5 * (hx + b.body.front), 0.5 * hy, 0.0)
    return octant_ellipsoid(centre, half, half, ry, ry, rz, rings, around)


def head_centre(scn: Scenario) -> tuple[float, float, float]:
    """Centre of the head ellipsoid in the body frame (m), where the core places it."""
    return (*scn.bird.head_centre, 0.0)


@dataclass(frozen=True)
class WingPose:
    """Pose of the right wing in the body frame.

    ``origin`` (J, 3) are the stations' quarter-chord points (m) and ``frame`` (J, 3, 3) their
    axes as columns: twisted chord direction (forward), section up direction, span direction.
    ``shoulder``, ``wrist`` (3,) and ``frame_secondaries``, ``frame_primaries`` (3, 3) are the
    untwisted segment frames at the segment roots.  ``chord`` (J,) in m.
    """

    origin: np.ndarray
    frame: np.ndarray
    chord: np.ndarray
    shoulder: np.ndarray
    frame_secondaries: np.ndarray
    wrist: np.ndarray
    frame_primaries: np.ndarray


def wing_pose(scn: Scenario, angles: np.ndarray) -> WingPose:
    """Right-wing pose from the six wing angles, through the core's ``geometry.wing_pose``.

    Parameters
    ----------
    scn : the scenario (planform, sections, shoulder).
    angles : (6,) dihedral s, dihedral p, sweep s, sweep p, tip twist s, tip twist p (rad), the
        order of the flight record's diagnostics ``D_BS .. D_TP``.
    """
    st, shoulder = K.wing_stations(scn.bird, scn.wing)
    ang = np.zeros(12)
    ang[:6] = angles
    out = np.empty((st.shape[0], K.N_POSE))
    G.wing_pose(ang, st, shoulder, out)
    e, n, c, theta = out[:, 6:9], out[:, 9:12], out[:, 12:15], out[:, 15:16]
    c_t = c * np.cos(theta) + n * np.sin(theta)
    n_t = n * np.cos(theta) - c * np.sin(theta)
    frame = np.stack([c_t, n_t, e], axis=-1)
    seg = st[:, G.ST_SEG]
    wrist = int(np.flatnonzero(seg == 0.0)[-1])
    p0 = int(np.flatnonzero(seg == 1.0)[0])
    return WingPose(
        origin=out[:, 0:3].copy(),
        frame=frame,
        chord=out[:, 16].copy(),
        shoulder=shoulder.copy(),
        frame_secondaries=np.stack([c[0], n[0], e[0]], axis=-1),
        wrist=out[wrist, 0:3].copy(),
        frame_primaries=np.stack([c[p0], n[p0], e[p0]], axis=-1),
    )


def _wing(scn: Scenario, angles: np.ndarray, detail: int) -> tuple[np.ndarray, np.ndarray]:
    """Right wing: one aerofoil loop per station, skin between them, caps at root and tip."""
    n = AEROFOIL_POINTS * detail - (detail - 1)
    loop = aerofoil(scn.wing.camber, scn.wing.thickness, n)
    pose = wing_pose(scn, angles)
    # Section coordinates in chords: forward of the quarter-chord point, up, along the span.
    local = np.column_stack([0.25 - loop[:, 0], loop[:, 1], np.zeros(len(loop))])
    rings = pose.origin[:, None, :] + np.einsum(
        "jab,jkb->jka", pose.frame, local[None] * pose.chord[:, None, None]
    )
    j, m = rings.shape[:2]
    v = rings.reshape(-1, 3)
    idx = np.arange(j * m).reshape(j, m)
    nxt = np.roll(idx, -1, axis=1)
    faces = []
    for r in range(j - 1):
        a, b, c, d = idx[r], nxt[r], nxt[r + 1], idx[r + 1]
        faces += [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
    skin = np.concatenate(faces)
    # The skin runs around each loop in index order; the root cap must run against it there and
    # the tip cap with it, then the whole is turned outward if it came out inside-out.
    root, tip = _cap(n, 0, True), _cap(n, (j - 1) * m, False)
    f = np.concatenate([skin, root, tip]).astype(np.int64)
    if _signed_volume(v, f) < 0:
        f = f[:, ::-1].copy()
    return v, f


MIRROR_Z = np.diag([1.0, 1.0, -1.0])


def bird_mesh(
    scn: Scenario, angles: np.ndarray, detail: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The whole bird in the body frame with the wings at ``angles``.

    Parameters
    ----------
    scn : the scenario (bird, wing planform and aerofoil).
    angles : (6,) dihedral s, dihedral p, sweep s, sweep p, tip twist s, tip twist p (rad).
    detail : resolution multiplier (1 is enough for animation; higher for convergence tests).

    Returns
    -------
    vertices : (n, 3) float, body frame (m).
    faces : (m, 3) int, outward-wound triangles.
    part_ids : (m,) int, index into ``PARTS`` of each face.

    The vertex order and the faces depend only on ``scn`` and ``detail``, never on ``angles``,
    so meshes of different instants correspond vertex by vertex.
    """
    b = scn.bird
    bd, hd = b.body, b.head
    rings, around = ELLIPSOID_RINGS * detail, ELLIPSOID_AROUND * detail
    wing_r = _wing(scn, np.asarray(angles, dtype=float), detail)
    wing_l = (wing_r[0] @ MIRROR_Z, wing_r[1][:, ::-1].copy())
    parts = [
        octant_ellipsoid(
            (0.0, 0.0, 0.0), bd.front, bd.rear, bd.top, bd.bottom, bd.half_width, rings, around
        ),
        octant_ellipsoid(
            head_centre(scn), hd.length, hd.length, hd.height, hd.height, hd.width, rings, around
        ),
        neck(scn, detail),
        beak(scn, detail),
        tail(scn, detail),
        wing_r,
        wing_l,
    ]
    verts, faces, ids = [], [], []
    offset = 0
    for pid, (v, f) in enumerate(parts):
        verts.append(v)
        faces.append(f + offset)
        ids.append(np.full(len(f), pid, dtype=np.int64))
        offset += len(v)
    return np.concatenate(verts), np.concatenate(faces), np.concatenate(ids)


def part_vertex_counts(scn: Scenario, detail: int = 1) -> tuple[int, ...]:
    """Number of vertices of each part of ``bird_mesh``, in the order of ``PARTS``."""
    rings, around = ELLIPSOID_RINGS * detail, ELLIPSOID_AROUND * detail
    ellipsoid = (rings - 1) * around + 2
    neck_ = (rings // 2 - 1) * (around // 2) + 2
    drawn = DRAWN_RINGS * detail * DRAWN_AROUND * detail + 2
    n = AEROFOIL_POINTS * detail - (detail - 1)
    wing = K.wing_stations(scn.bird, scn.wing)[0].shape[0] * (2 * n - 2)
    return (ellipsoid, ellipsoid, neck_, drawn, drawn, wing, wing)


# --- skeleton --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Skeleton:
    """Joint names and parents (index of the parent joint, -1 for the root), parents first."""

    names: tuple[str, ...]
    parents: tuple[int, ...]


def skeleton(scn: Scenario) -> Skeleton:
    """The joints of ``scn``'s bird: root, then per side shoulder, secondaries' stations, wrist,
    primaries' stations (see the module docstring)."""
    n_s, n_p = scn.wing.sections_secondaries, scn.wing.sections_primaries
    names, parents = ["root"], [-1]
    for side in ("R", "L"):
        shoulder = len(names)
        names.append(f"wing.{side}.shoulder")
        parents.append(0)
        for j in range(n_s):
            names.append(f"wing.{side}.secondary.{j:02d}")
            parents.append(shoulder)
        wrist = len(names)
        names.append(f"wing.{side}.wrist")
        parents.append(shoulder)
        for j in range(1, n_p):
            names.append(f"wing.{side}.primary.{j:02d}")
            parents.append(wrist)
    return Skeleton(tuple(names), tuple(parents))


def _rigid(rot: np.ndarray, origin: np.ndarray) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, origin
    return m


def joint_transforms(scn: Scenario, angles: np.ndarray) -> np.ndarray:
    """Body-frame transforms of every joint of ``skeleton(scn)`` with the wings at ``angles``.

    Parameters
    ----------
    scn : the scenario.
    angles : (6,) wing angles as in ``bird_mesh`` (rad).

    Returns
    -------
    (n_joints, 4, 4) float: each maps joint-local coordinates to body-frame coordinates (m);
    the root's is the identity.
    """
    p = wing_pose(scn, np.asarray(angles, dtype=float))
    n_s = scn.wing.sections_secondaries
    right = [_rigid(p.frame_secondaries, p.shoulder)]
    right += [_rigid(p.frame[j], p.origin[j]) for j in range(n_s)]
    right.append(_rigid(p.frame_primaries, p.wrist))
    right += [_rigid(p.frame[j], p.origin[j]) for j in range(n_s, len(p.origin))]
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    left = [mirror @ t @ mirror for t in right]  # mirror image, still a proper rotation
    return np.stack([np.eye(4), *right, *left])


def vertex_joints(scn: Scenario, detail: int = 1) -> np.ndarray:
    """Index into ``skeleton(scn).names`` of the joint each vertex of ``bird_mesh`` follows.

    Body, head, neck, beak and tail follow the root; each wing vertex follows the joint of its
    station, rigidly (weight 1), which reproduces ``bird_mesh`` at any angles.

    Returns
    -------
    (n,) int.
    """
    counts = part_vertex_counts(scn, detail)
    n_st = K.wing_stations(scn.bird, scn.wing)[0].shape[0]
    n_s = scn.wing.sections_secondaries
    per_ring = counts[PART_WING_R] // n_st
    names = skeleton(scn).names
    out = [np.zeros(sum(counts[:PART_WING_R]), dtype=np.int64)]
    for side in ("R", "L"):
        joints = [names.index(f"wing.{side}.secondary.{j:02d}") for j in range(n_s)]
        joints += [names.index(f"wing.{side}.primary.{j:02d}") for j in range(1, n_st - n_s + 1)]
        out.append(np.repeat(np.array(joints, dtype=np.int64), per_ring))
    return np.concatenate(out)


# --- a flight in the world ---------------------------------------------------------------


def flight_angles(flight: Flight) -> np.ndarray:
    """(steps, 6) wing angles of every recorded step (rad), the order of ``bird_mesh``."""
    return np.column_stack([flight.diag(K.D_BS + k) for k in range(6)])


def body_to_world(flight: Flight, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (3, 3) and translation (3,) (m) taking body-frame points of step ``i`` to the
    world frame: p_world = R p_body + t.

    The cg, at (D_XCG, D_YCG, 0) in the body frame, is at (x, y, 0) in the world; the body is
    pitched by the body angle about z and, for heading -1, turned 180 deg about the vertical
    (x -> -x, z -> -z).
    """
    h = float(flight.scenario.initial.heading)
    th = float(flight.body_angle[i])
    c, s = math.cos(th), math.sin(th)
    rot = np.diag([h, 1.0, h]) @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    cg_body = np.array([flight.diag(K.D_XCG)[i], flight.diag(K.D_YCG)[i], 0.0])
    cg_world = np.array([flight.x[i], flight.y[i], 0.0])
    return rot, cg_world - rot @ cg_body


def world_mesh(
    flight: Flight, i: int, detail: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``bird_mesh`` at step ``i`` of ``flight``, placed in the world frame.

    Returns
    -------
    vertices (n, 3) float in the world frame (m), faces (m, 3) int, part_ids (m,) int.
    """
    v, f, ids = bird_mesh(flight.scenario, flight_angles(flight)[i], detail)
    rot, t = body_to_world(flight, i)
    return v @ rot.T + t, f, ids


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit area-weighted vertex normals (n, 3) of an outward-wound triangle mesh."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    fn = np.cross(b - a, c - a)
    vn = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(vn, faces[:, k], fn)
    return vn / np.linalg.norm(vn, axis=1, keepdims=True)
