"""The bird's 3-D shape at any instant: a skinned, feathered, textured surface on the rig of
``export.rig``, built on the same model the core flies.

Parts (``PARTS``; each face carries one):

    body    four quarter-ellipsoids meeting at the body centre (Sect. 8; ``core.geometry``)
    head    an ellipsoid ahead of the breast (the core's head, same centre and semi-axes)
    neck    an ellipsoid bridging the gap between breast and head (drawn only: no mass)
    beak    a hooked cone from the front of the head (drawn only)
    tail    the tail coverts (a short flat loft) and the rectrices fanning behind them
    wing.R  the right wing: the coverts, a cambered loft through the core's spanwise stations
            ending short of the trailing edge, and the flight feathers: secondaries along the
            arm, inner primaries along the hand and the outer primaries as separate fingers
    wing.L  the left wing: the right one mirrored in z
    legs    the two legs and their toes

The closed parts (body, head, neck, beak, the coverts' lofts, legs) are closed surfaces wound
outward once coincident vertices are welded (a texture seam keeps two vertices at one place);
a feather is a single sheet (the glTF material is double-sided).

All coordinates are in the body frame (m): origin at the body centre, x forward along the body
axis, y up, z toward the right wing.  ``world_mesh`` places the bird of one step of a
``Flight`` in the world frame (X horizontal along the path, Y up, z lateral, right wing toward
+z when the bird flies toward +X).

The aerofoil is a NACA 4-digit-style section (Abbott & von Doenhoff 1959, Sect. 6.4) with the
camber line's maximum ``scn.wing.camber`` at 40 % chord and thickness ``scn.wing.thickness``,
with the closed-trailing-edge thickness coefficient (-0.1036).  Each station's quarter-chord
point is the core's station point (its centre of pressure, O4).  The coverts' loft covers the
front ``COVERT_CHORD`` of the chord; the flight feathers leave it along the camber line and
reach the trailing edge and a little beyond (their rounded tips make the trailing edge).

The mesh is built once in the rest pose (``model``) with up to four joint influences per vertex
(weights blended across each joint of the wing chain and of the spine), and every pose is that
rest mesh skinned by linear blend skinning (``skin``): the glTF file, the video and the studio
show the same surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import feet as FEET
from ..core import geometry as G
from ..core import kernel as K
from ..core.flight import Flight
from ..core.params import Scenario
from . import rig as R
from .appearance import MARGIN, REGIONS, feather_cell

PARTS = ("body", "head", "neck", "beak", "tail", "wing.R", "wing.L", "legs")
(
    PART_BODY,
    PART_HEAD,
    PART_NECK,
    PART_BEAK,
    PART_TAIL,
    PART_WING_R,
    PART_WING_L,
    PART_LEGS,
) = range(8)

# Resolution at detail = 1 (multiplied by ``detail``).
AEROFOIL_POINTS = 9  # points per covert-section surface, leading edge and cut included
ELLIPSOID_RINGS = 16  # rings from pole to pole (an even number keeps a ring on x = 0)
ELLIPSOID_AROUND = 24  # points around a ring (a multiple of 4 keeps points on y = 0, z = 0)
DRAWN_RINGS = 8  # rings of the tail coverts, beak and legs
DRAWN_AROUND = 12
FEATHER_POINTS = 8  # samples along a feather (three across: both vanes and the shaft)

CAMBER_POSITION = 0.4  # chord fraction of the maximum camber (the "4" of NACA 4-digit)
COVERT_CHORD = 0.6  # the coverts' loft covers this fraction of the chord from the leading edge
COVERT_CHORD_BELOW = 0.45  # ... on the underside (underwing coverts leave more feather bare)
COVERT_THINNING = 0.8  # the loft's thickness falls by this fraction toward its cut
FEATHER_ROOT = 0.42  # chord fraction (from the leading edge) where flight feathers leave the loft
FEATHER_OVERHANG = 0.1  # flight feathers reach this fraction of the chord past the trailing edge
FEATHER_OVERLAP = 1.5  # feather width over the spacing of neighbouring feathers
SHINGLE = 0.004  # up/down offset between neighbouring feathers, in chords
FINGER_ROOTS = 0.45  # the fingers' roots spread over this outer fraction of the hand
INNER_SHORTENING = 0.3  # the innermost secondaries end this fraction of the chord shorter

# Drawn-only parts, in units of the body's and head's semi-axes (a golden eagle's proportions
# by eye, not measured values).
TAIL_ROOT = 0.6  # tail coverts start this fraction of body.rear behind the body centre
COVERTS_TAIL = 0.2  # tail coverts reach this fraction of the tail length behind the body
TAIL_CUP = 0.06  # the outer rectrices' tips this fraction of the tail length below the centre
TAIL_HALF_WIDTH_ROOT = 0.45  # in body.half_width
TAIL_HALF_THICKNESS_ROOT = 0.3  # in body.top
BEAK_BASE = 0.55  # beak base this fraction of head.length ahead of the head centre
BEAK_LENGTH = 0.95  # in head.length, from the base
BEAK_RADIUS = 0.42  # base radius in head.height
BEAK_DROOP = 0.35  # tip this fraction of the beak length below the beak's axis
NECK_OVERLAP = 0.02  # m the neck reaches into the body and into the head beyond the gap's ends
NECK_RADIUS = 0.8  # in the head's height and width
LEG_RADIUS = 0.3  # feathered leg's radius at the hip, in body.half_width (bare: half of it)
TOE_RADIUS = 0.05  # in leg_length (the toes' length and shape: core.feet, where they touch down)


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


def _signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _outward(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``f`` with its winding reversed if it encloses ``v`` inside-out."""
    return f if _signed_volume(v, f) > 0 else f[:, ::-1].copy()


def _tube(
    start: np.ndarray, rings: np.ndarray, end: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed surface: pole ``start`` (3,), ``rings`` (K, n, 3) in order, pole ``end`` (3,).

    Vertices are [start, rings row by row, end]; faces are fans at the poles and two triangles
    per quad between rings, wound outward.  Also returns each vertex's (s, v): s from 0 at
    ``start`` to 1 at ``end``, v = (1 - cos w) / 2 of its angle w around the ring (0 on top,
    1 below, the same both sides: no texture seam).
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
    w = 2 * np.pi * np.arange(n) / n
    s = np.concatenate([[0.0], np.repeat((np.arange(k) + 1) / (k + 1), n), [1.0]])
    vv = np.concatenate([[0.5], np.tile(0.5 * (1 - np.cos(w)), k), [0.5]])
    return v, _outward(v, f), np.column_stack([s, vv])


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
    v, f, _ = _octant_ellipsoid_uv(centre, front, rear, top, bottom, half_width, rings, around)
    return v, f


def _octant_ellipsoid_uv(
    centre: tuple[float, float, float],
    front: float,
    rear: float,
    top: float,
    bottom: float,
    half_width: float,
    rings: int,
    around: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    v, f, sv = _tube(c + [front, 0, 0], c + pts, c + [-rear, 0, 0])
    # s along the body from the x of each vertex (front pole 0, rear pole 1)
    sv[:, 0] = np.where(v[:, 0] >= c[0], front - (v[:, 0] - c[0]), front + (c[0] - v[:, 0]))
    sv[:, 0] /= front + rear
    return v, f, sv


def _loft(
    axis: np.ndarray, half_height: np.ndarray, half_width: np.ndarray, around: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed surface through elliptic sections normal to x at the points ``axis`` (K, 3), with
    semi-axes ``half_height``, ``half_width`` (K,); the first and last points are the poles."""
    w = 2 * np.pi * np.arange(around) / around
    rings = np.repeat(axis[1:-1, None, :], around, axis=1)
    rings[..., 1] += half_height[1:-1, None] * np.cos(w)
    rings[..., 2] += half_width[1:-1, None] * np.sin(w)
    return _tube(axis[0], rings, axis[-1])


def _tube_along(
    points: np.ndarray, radius: np.ndarray, side: np.ndarray, around: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed tube through circles of ``radius`` (K,) about the polyline ``points`` (K, 3); the
    first and last points are the poles; ``side`` (3,) is the direction of angle 90 deg."""
    d = np.gradient(points, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    a = np.cross(side, d)  # angle 0: "up" relative to the tube
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(d, a)
    w = 2 * np.pi * np.arange(around) / around
    rings = points[1:-1, None, :] + radius[1:-1, None, None] * (
        np.cos(w)[None, :, None] * a[1:-1, None, :] + np.sin(w)[None, :, None] * b[1:-1, None, :]
    )
    return _tube(points[0], rings, points[-1])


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


def head_centre(scn: Scenario) -> tuple[float, float, float]:
    """Centre of the head ellipsoid in the body frame (m), where the core places it."""
    return (*scn.bird.head_centre, 0.0)


def _smooth(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3 - 2 * u)


def _camber_y(x: np.ndarray, camber: float) -> np.ndarray:
    """Mean line of the section (chord units) at chord fractions ``x``; straight past 1."""
    p = CAMBER_POSITION
    xc = np.clip(x, 0.0, 1.0)
    y = np.where(
        xc < p,
        camber / p**2 * (2 * p * xc - xc**2),
        camber / (1 - p) ** 2 * ((1 - 2 * p) + 2 * p * xc - xc**2),
    )
    return y + np.where(x > 1, -2 * camber / (1 - p) * (x - 1), 0.0)


def covert_section(camber: float, thickness: float, n: int = AEROFOIL_POINTS) -> np.ndarray:
    """The coverts' section: the aerofoil (``aerofoil``) from its leading edge to
    ``COVERT_CHORD``, thinned toward that cut.

    Returns
    -------
    (2n, 3) float: x from the leading edge and y up (chord units), and the texture's v; the
    lower surface ends at ``COVERT_CHORD_BELOW``, where the underwing coverts end.  Index
    0 .. n-1 run along the upper surface from the cut to the leading edge, n .. 2n-2 along the
    lower surface back to the cut, and 2n-1 repeats point 0 (the seam of the texture, which
    runs 0 at the upper cut, 0.5 at the leading edge, 1 at the lower cut).
    """
    xs = 0.5 * (1 - np.cos(np.linspace(0.0, math.pi, n))) * COVERT_CHORD
    p = CAMBER_POSITION
    yc = _camber_y(xs, camber)
    slope = np.where(xs < p, 2 * camber / p**2 * (p - xs), 2 * camber / (1 - p) ** 2 * (p - xs))
    yt = (
        5
        * thickness
        * (0.2969 * np.sqrt(xs) - 0.1260 * xs - 0.3516 * xs**2 + 0.2843 * xs**3 - 0.1036 * xs**4)
    )
    yt *= 1 - COVERT_THINNING * _smooth((xs - 0.25) / (COVERT_CHORD - 0.25))
    s, c = np.sin(np.arctan(slope)), np.cos(np.arctan(slope))
    upper = np.column_stack([xs - yt * s, yc + yt * c, 0.5 * (1 - xs / COVERT_CHORD)])
    xl = xs * (COVERT_CHORD_BELOW / COVERT_CHORD)
    ycl = _camber_y(xl, camber)
    sl = np.where(xl < p, 2 * camber / p**2 * (p - xl), 2 * camber / (1 - p) ** 2 * (p - xl))
    ytl = (
        5
        * thickness
        * (0.2969 * np.sqrt(xl) - 0.1260 * xl - 0.3516 * xl**2 + 0.2843 * xl**3 - 0.1036 * xl**4)
    )
    ytl *= 1 - COVERT_THINNING * _smooth((xl - 0.2) / (COVERT_CHORD_BELOW - 0.2))
    s, c = np.sin(np.arctan(sl)), np.cos(np.arctan(sl))
    lower = np.column_stack([xl + ytl * s, ycl - ytl * c, 0.5 + 0.5 * xs / COVERT_CHORD])
    dup = upper[-1].copy()
    dup[2] = 1.0
    return np.concatenate([upper[::-1], lower[1:], dup[None]])


@dataclass
class _Parts:
    """Accumulates vertices (rest pose), faces, part ids, texture coordinates and weights."""

    n_joints: int

    def __post_init__(self) -> None:
        self.v: list[np.ndarray] = []
        self.f: list[np.ndarray] = []
        self.ids: list[np.ndarray] = []
        self.uv: list[np.ndarray] = []
        self.w: list[np.ndarray] = []
        self.names: list[str] = []
        self.n = 0

    def add(
        self, v: np.ndarray, f: np.ndarray, uv: np.ndarray, w: np.ndarray, part: int, name: str
    ) -> None:
        assert len(v) == len(uv) == len(w) and w.shape[1] == self.n_joints
        self.names.append(name)
        self.v.append(v)
        self.f.append(f + self.n)
        self.ids.append(np.full(len(f), part, dtype=np.int64))
        self.uv.append(uv)
        self.w.append(w)
        self.n += len(v)


def _region(name: str, su: np.ndarray, sv: np.ndarray) -> np.ndarray:
    """Atlas coordinates of (s, t) in 0..1 over the region ``name``, kept MARGIN inside it so
    filtering never reaches the next region."""
    u0, v0, u1, v1 = REGIONS[name]
    u0, v0, u1, v1 = u0 + MARGIN, v0 + MARGIN, u1 - MARGIN, v1 - MARGIN
    return np.column_stack([u0 + (u1 - u0) * np.clip(su, 0, 1), v0 + (v1 - v0) * np.clip(sv, 0, 1)])


def _cell(index: int, su: np.ndarray, sv: np.ndarray) -> np.ndarray:
    u0, v0, u1, v1 = feather_cell(index)
    return np.column_stack([u0 + (u1 - u0) * su, v0 + (v1 - v0) * sv])


def _sheet(
    root: np.ndarray,
    along: np.ndarray,
    up: np.ndarray,
    length: float,
    width: float,
    emargination: float = 0.0,
    curl: float = 0.0,
    tip: float = 0.35,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A feather: a single sheet from ``root`` along the unit ``along`` in the plane normal to
    the unit ``up``, ``width`` wide at its widest, narrowing by ``emargination`` on its outer
    half, its tip rounded (to ``tip`` of its width at the very end) and raised by ``curl`` times
    its length.

    Returns vertices (3 FEATHER_POINTS, 3), faces wound with normals toward ``up``, and each
    vertex's (s along from the base, t across from one vane's edge to the other's).
    """
    n = FEATHER_POINTS
    s = np.sin(0.5 * np.pi * np.linspace(0.0, 1.0, n)) ** 1.5  # denser toward the tip
    prof = 0.75 + 0.25 * _smooth(s / 0.2)
    prof *= 1 - emargination * _smooth((s - 0.35) / 0.2)
    prof *= np.sqrt(np.clip(1 - ((s - 0.85) / 0.15).clip(0) ** 2, 0.0, 1)) * (1 - tip) + tip
    side = np.cross(up, along)
    side /= np.linalg.norm(side)
    t = np.array([-1.0, 0.0, 1.0])
    pts = (
        root
        + (s * length)[:, None, None] * along
        + (0.5 * width * prof)[:, None, None] * t[None, :, None] * side
        + (curl * length * s**2)[:, None, None] * up
        + (0.02 * width * (t == 0))[None, :, None] * up  # the shaft a little proud
    )
    idx = np.arange(3 * n).reshape(n, 3)
    f = []
    for a in range(n - 1):
        for b in range(2):
            p, q, r, u = idx[a, b], idx[a, b + 1], idx[a + 1, b + 1], idx[a + 1, b]
            f += [(p, q, r), (p, r, u)]
    faces = np.array(f, dtype=np.int64)
    v = pts.reshape(-1, 3)
    nrm = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    if float((nrm @ up).sum()) < 0:
        faces = faces[:, ::-1].copy()
    st = np.column_stack([np.repeat(s, 3), np.tile((t + 1) / 2, n)])
    return v, faces, st


#: Half width of the skin's blend across a wing joint, in the shorter of its two bones.
BLEND = 0.4


def joints_at(lay: R.Layout) -> np.ndarray:
    """Span distances from the shoulder of the elbow, wrist and hand (straight rest wing)."""
    return np.array([lay.r_elbow, lay.span_s, lay.span_s + lay.r_hand])


def blend_half(lay: R.Layout) -> np.ndarray:
    """Half width of the blend at the elbow, wrist and hand (m)."""
    ends = np.array(
        [0.0, lay.r_elbow, lay.span_s, lay.span_s + lay.r_hand, lay.span_s + lay.r_fingers]
    )
    seg = np.diff(ends)
    return BLEND * np.minimum(seg[:-1], seg[1:])


def chain_weights(scn: Scenario, r: np.ndarray) -> np.ndarray:
    """Weights (len(r), 4) of shoulder, elbow, wrist and hand for points at span distance ``r``
    from the shoulder along the straight rest wing: each bone owns the span from its joint to
    the next, blended smoothly over ``BLEND`` of the shorter neighbouring bone either side of
    each joint (so a bent joint stretches the skin over a span instead of folding it)."""
    lay = R.layout(scn)
    past = np.ones((len(r), 4))
    for k, (j, d) in enumerate(zip(joints_at(lay), blend_half(lay), strict=True), start=1):
        past[:, k] = _smooth((r - (j - d)) / (2 * d))
    w = past.copy()
    w[:, :3] -= past[:, 1:]
    return w


@dataclass(frozen=True)
class Model:
    """The bird in the rest pose with everything skinning needs.

    vertices (n, 3) body frame (m); faces (m, 3); part_ids (m,) into ``PARTS``; uv (n, 2)
    texture coordinates (glTF convention: v down from the image's top); joints (n, 4) and
    weights (n, 4) the four strongest influences (weights sum to 1); skeleton; rest (J, 4, 4)
    body-frame joint transforms of the rest pose.
    """

    vertices: np.ndarray
    faces: np.ndarray
    part_ids: np.ndarray
    uv: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    skeleton: R.Skeleton
    rest: np.ndarray
    pieces: tuple[str, ...]  # name of each piece (a part's surface or one feather)
    piece_ids: np.ndarray  # (m,) index into ``pieces`` of each face


def _ring_wing(scn: Scenario, names: tuple[str, ...], parts: _Parts) -> None:
    """The right wing in the rest pose (straight out along +z, no twist)."""
    w, ap = scn.wing, scn.appearance
    lay = R.layout(scn)
    n_j = len(names)
    st, shoulder = K.wing_stations(scn.bird, w)
    r_tot = np.where(st[:, G.ST_SEG] == 0.0, st[:, G.ST_R], lay.span_s + st[:, G.ST_R])
    chord_at = lambda r: np.interp(r, r_tot, st[:, G.ST_CHORD])  # noqa: E731
    chain = [names.index(f"wing.R.{k}") for k in ("shoulder", "elbow", "wrist", "hand")]

    def dense(rs: np.ndarray) -> np.ndarray:
        out = np.zeros((len(rs), n_j))
        out[:, chain] = chain_weights(scn, rs)
        return out

    def at(x_c: np.ndarray, y_c: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Rest-pose points at chord fraction x_c (from the leading edge), height y_c (chords)
        and span distance r from the shoulder."""
        c = chord_at(r)
        return np.column_stack(
            [shoulder[0] + (0.25 - x_c) * c, shoulder[1] + y_c * c, shoulder[2] + r]
        )

    # The coverts: one ring per core station out to the end of the hand's loft.
    r_end = lay.coverts_end
    # ... and rings across each joint's blend zone, so that a bent joint bends the skin
    # smoothly over several rings instead of folding it at one.
    extra = [
        j + d * u
        for j, d in zip(joints_at(lay), blend_half(lay), strict=True)
        for u in (-1.0, -0.5, 0.0, 0.5, 1.0)
    ]
    rings_r = np.union1d(r_tot[r_tot < r_end - 1e-9], extra)
    rings_r = np.append(rings_r[np.diff(np.append(rings_r, r_end)) > 1e-3 * r_end], r_end)
    sec = covert_section(w.camber, w.thickness)
    m = len(sec)
    v = np.concatenate([at(sec[:, 0], sec[:, 1], np.full(m, r)) for r in rings_r])
    uv = np.concatenate([_region("coverts", np.full(m, r / r_end), sec[:, 2]) for r in rings_r])
    idx = np.arange(len(rings_r) * m).reshape(len(rings_r), m)
    sides = []
    for k in range(len(rings_r) - 1):
        a, b, c, d = idx[k, :-1], idx[k, 1:], idx[k + 1, 1:], idx[k + 1, :-1]
        sides += [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
    side = np.concatenate(sides)
    n = (m) // 2  # points per surface (leading edge and cut included)

    def cap(ring: int) -> np.ndarray:
        top = lambda i: idx[ring, n - 1 - i]  # noqa: E731
        bot = lambda i: idx[ring, n - 1 + i]  # noqa: E731
        tris = [(top(0), top(1), bot(1))]
        for i in range(1, n - 1):
            tris += [(top(i), top(i + 1), bot(i + 1)), (top(i), bot(i + 1), bot(i))]
        return np.array(tris, dtype=np.int64)

    def facing(f: np.ndarray, direction: np.ndarray) -> np.ndarray:
        nrm = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]).sum(0)
        return f if nrm @ direction > 0 else f[:, ::-1].copy()

    mid_top = side[n // 2]  # a face of the upper surface at mid-chord, first ring gap
    nrm = np.cross(v[mid_top[1]] - v[mid_top[0]], v[mid_top[2]] - v[mid_top[0]])
    if nrm[1] < 0:
        side = side[:, ::-1].copy()
    faces = np.concatenate(
        [
            side,
            facing(cap(0), np.array([0, 0, -1.0])),
            facing(cap(len(rings_r) - 1), np.array([0, 0, 1.0])),
        ]
    )
    parts.add(v, faces, uv, dense(v[:, 2] - shoulder[2]), PART_WING_R, "coverts.R")

    up = np.array([0.0, 1.0, 0.0])

    def flight_feather(
        r: float, angle: float, index: int, k: int, over: float, feather: str
    ) -> None:
        """A secondary or inner primary rooted at span r, pointing back and turned out by
        ``angle``; ``over``: fraction of the chord past the trailing edge it reaches."""
        c = chord_at(r)
        along = np.array([-math.cos(angle), 0.0, math.sin(angle)])
        length = (1.0 - FEATHER_ROOT + over) * c / math.cos(angle)
        root = at(np.array([FEATHER_ROOT]), np.zeros(1), np.array([r]))[0]
        fv, ff, fst = _sheet(root, along, up, length, width_of[index], 0.0, 0.0)
        # Along the camber line (the loft's mean line) with neighbours shingled.
        x_c = FEATHER_ROOT + (root[0] - fv[:, 0]) / c
        fv[:, 1] += (_camber_y(x_c, w.camber) + SHINGLE * (1 if k % 2 else -1)) * c
        parts.add(
            fv,
            ff,
            _cell(index, fst[:, 0], fst[:, 1]),
            np.repeat(dense(np.array([r])), len(fv), 0),
            PART_WING_R,
            feather,
        )

    n_s, n_p, n_f = ap.secondaries, ap.primaries, ap.fingers
    spacing_s = lay.span_s / n_s
    width_of: dict[int, float] = {}
    for j in range(1, n_s + 1):  # S1 at the wrist, inward
        r = lay.span_s * (1 - (j - 0.5) / n_s)
        width_of[n_p + j - 1] = FEATHER_OVERLAP * spacing_s
        # The innermost secondaries (tertials) are shorter: the trailing edge curves forward
        # to the body, the outline of an eagle's wing, and the tail shows behind it.
        inner_short = INNER_SHORTENING * float(_smooth(np.array((j / n_s - 0.65) / 0.35)))
        flight_feather(
            r,
            math.radians(6.0) * r / lay.span_s,
            n_p + j - 1,
            j,
            FEATHER_OVERHANG - inner_short,
            f"secondary.R.{j:02d}",
        )
    # The fingers' roots spread along the outer FINGER_ROOTS of the hand, the inner primaries'
    # along the rest of it from the wrist.
    n_in = n_p - n_f
    inner = lay.r_fingers * (1 - FINGER_ROOTS) if n_f else lay.coverts_end - lay.span_s
    for j in range(1, n_in + 1):  # P1 at the wrist, outward along the hand
        r = lay.span_s + inner * (j - 0.5) / n_in
        ang = math.radians(10.0 + 30.0 * j / n_in)
        # wide enough to close the fan: the root spacing plus the splay at mid-length
        splay = 0.5 * (1 - FEATHER_ROOT) * chord_at(r) * math.radians(30.0 / n_in)
        width_of[j - 1] = FEATHER_OVERLAP * (inner / n_in + splay)
        flight_feather(r, ang, j - 1, j + n_s, 1.5 * FEATHER_OVERHANG, f"primary.R.{j:02d}")

    # Fingers: rooted across the chord at the finger base, each on its own bone.
    r_f = lay.span_s + lay.r_fingers
    c_f = chord_at(r_f)
    base = np.array([shoulder[0], shoulder[1], shoulder[2] + r_f])
    reach = lay.span_p - lay.r_fingers
    for k, name in enumerate(R._finger_names(scn, "R")):
        q = k / max(n_f - 1, 1)
        a_root = 0.1 + 0.35 * q  # chord fraction of the root, outermost at the leading edge
        inward = FINGER_ROOTS * lay.r_fingers * q + 0.06 * lay.span_p  # root inside the hand
        ang = lay.finger_angles[k]
        along = np.array([-math.sin(ang), 0.0, math.cos(ang)])
        cos = max(math.cos(ang), 0.6)
        length = reach * (1.02 - 0.7 * (q - 0.3) ** 2) / cos + inward / cos
        c_root = chord_at(r_f - inward)
        root = base + np.array(
            [
                (0.25 - a_root) * c_root,
                _camber_y(np.array([a_root]), w.camber)[0] * c_root,
                -inward,
            ]
        )
        width = FEATHER_OVERLAP * 0.8 * c_f / n_f
        fv, ff, fst = _sheet(root, along, up, length, width, ap.emargination, 0.06, 0.15)
        fv[:, 1] += SHINGLE * c_f * (1 if k % 2 else -1)
        wt = np.zeros((len(fv), n_j))
        wt[:, names.index(name)] = 1.0
        p_index = n_p - 1 - k  # P10 is cell 9
        parts.add(
            fv,
            ff,
            _cell(p_index, fst[:, 0], fst[:, 1]),
            wt,
            PART_WING_R,
            f"primary.R.{p_index + 1:02d}",
        )


def _tail(scn: Scenario, names: tuple[str, ...], parts: _Parts, detail: int) -> None:
    b, ap = scn.bird, scn.appearance
    bd = b.body
    lay = R.layout(scn)
    n_j = len(names)
    tail_j, body_j = names.index("tail"), names.index("body")
    # Coverts: a flat loft from inside the body over the rectrices' bases.
    k = DRAWN_RINGS * detail + 2
    s = np.linspace(0.0, 1.0, k)
    x0 = -TAIL_ROOT * bd.rear
    x1 = lay.tail_base[0] - COVERTS_TAIL * lay.rectrix_length
    y0, y1 = lay.tail_root[1] * 0.6, lay.tail_base[1]
    rounding = np.sqrt(1.0 - np.clip((s - 0.7) / 0.3, 0, 1) ** 2)
    half_w = TAIL_HALF_WIDTH_ROOT * bd.half_width * (1 + 0.3 * s) * rounding
    half_h = bd.top * TAIL_HALF_THICKNESS_ROOT * (1 - 0.75 * s) * rounding
    axis = np.column_stack([x0 + (x1 - x0) * s, y0 + (y1 - y0) * s, np.zeros(k)])
    v, f, sv = _loft(axis, half_h, half_w, DRAWN_AROUND * detail)
    wt = np.zeros((len(v), n_j))
    a = _smooth((x0 - v[:, 0]) / (0.5 * (x0 - x1)))
    wt[:, tail_j], wt[:, body_j] = a, 1 - a
    parts.add(v, f, _region("tail_coverts", sv[:, 0], sv[:, 1]), wt, PART_TAIL, "tail_coverts")
    # Rectrices on their bones, the rest pose fanned.
    rest = R.rest_pose(scn)
    half = ap.rectrices // 2
    length = lay.rectrix_length
    width = max(
        FEATHER_OVERLAP * lay.tail_fan / (ap.rectrices - 1) * length,
        FEATHER_OVERLAP * 2 * lay.tail_half_root / ap.rectrices,
    )
    for side in ("R", "L"):
        sign = 1 if side == "R" else -1
        for kk in range(1, half + 1):
            j = names.index(f"tail.{side}.{kk:02d}")
            rot = rest[j, :3, :3]
            frac = (kk - 0.5) / (half - 0.5) if half > 1 else 1.0
            root = lay.tail_base + np.array([0.0, 0.0, sign * lay.tail_half_root * frac])
            root = root - 0.1 * length * rot[:, 1]
            fv, ff, fst = _sheet(root, rot[:, 1], rot[:, 2], length, width)
            # Outer feathers under the inner ones, their tips a little lower: the spread tail
            # is gently cupped (a wedge from the side, not an edge-on sheet).
            fv += rot[:, 2] * (-0.004 * length * kk - TAIL_CUP * length * frac * fst[:, :1] ** 2)
            wt = np.zeros((len(fv), n_j))
            wt[:, j] = 1.0
            cell = ap.primaries + ap.secondaries + kk - 1
            parts.add(
                fv, ff, _cell(cell, fst[:, 0], fst[:, 1]), wt, PART_TAIL, f"rectrix.{side}.{kk:02d}"
            )


def _legs(scn: Scenario, names: tuple[str, ...], parts: _Parts, detail: int) -> None:
    ap = scn.appearance
    rest = R.rest_pose(scn)
    n_j = len(names)
    lj, fj = names.index("leg.R"), names.index("foot.R")
    hip, ankle = rest[lj, :3, 3], rest[fj, :3, 3]
    k = DRAWN_RINGS * detail + 2
    s = np.linspace(0.0, 1.0, k)
    r0 = LEG_RADIUS * scn.bird.body.half_width * (1.0 if ap.feathered_legs else 0.5)
    pts = hip + s[:, None] * (ankle - hip)
    radius = r0 * (1 - 0.55 * s) * np.sqrt(np.clip(1 - ((s - 0.85) / 0.15).clip(0) ** 2, 0.1, 1))
    radius[0] = radius[-1] = 0.0
    side = np.array([0.0, 0.0, 1.0])
    v, f, sv = _tube_along(pts, radius, side, DRAWN_AROUND * detail)
    wt = np.zeros((len(v), n_j))
    wt[:, lj] = 1.0
    parts.add(v, f, _region("legs", 0.6 * sv[:, 0], sv[:, 1]), wt, PART_LEGS, "leg.R")
    foot = rest[fj, :3, :3]
    toe_len, toe_r = FEET.TOE_LENGTH * ap.leg_length, TOE_RADIUS * ap.leg_length
    for ang, length in FEET.TOES:
        # The toe's direction in the foot bone's frame (x out, y forward, z up when lowered):
        # the tips are core.feet.toe_tips in the rest pose, where the flight touches down.
        t_dir = FEET.toe_direction(ang)
        d = t_dir[0] * foot[:, 1] + t_dir[2] * foot[:, 0] + t_dir[1] * foot[:, 2]
        tk = 6
        ts = np.linspace(0.0, 1.0, tk)
        pts = (
            ankle
            + (ts * toe_len * length)[:, None] * d
            - (FEET.TOE_CURL * toe_len * ts**2 * length)[:, None] * foot[:, 2]
        )
        rad = toe_r * (1 - 0.7 * ts)
        rad[0] = rad[-1] = 0.0
        tv, tf, tsv = _tube_along(pts, rad, foot[:, 0], 6)
        twt = np.zeros((len(tv), n_j))
        twt[:, fj] = 1.0
        parts.add(
            tv, tf, _region("legs", 0.6 + 0.4 * tsv[:, 0], tsv[:, 1]), twt, PART_LEGS, "toe.R"
        )


def _mirror_name(name: str) -> str:
    """The joint of the other side: ``wing.R.elbow`` <-> ``wing.L.elbow``, ``leg.R`` <-> ``leg.L``."""
    for a, b in ((".R.", ".L."), (".L.", ".R.")):
        if a in name:
            return name.replace(a, b)
    for a, b in ((".R", ".L"), (".L", ".R")):
        if name.endswith(a):
            return name[: -len(a)] + b
    return name


def _mirror(parts: _Parts, start: int, names: tuple[str, ...], part: int) -> None:
    """Append the mirror image (z -> -z, windings flipped, R joints -> L) of the pieces added
    since piece number ``start``."""
    perm = np.array([names.index(_mirror_name(n)) for n in names])
    for i in range(start, len(parts.v)):
        v = parts.v[i] * np.array([1.0, 1.0, -1.0])
        f = parts.f[i] - sum(len(x) for x in parts.v[:i])
        w = np.zeros_like(parts.w[i])
        w[:, perm] = parts.w[i]
        parts.add(v, f[:, ::-1].copy(), parts.uv[i].copy(), w, part, _mirror_name(parts.names[i]))


def _build(scn: Scenario, detail: int) -> Model:
    b = scn.bird
    bd, hd = b.body, b.head
    lay = R.layout(scn)
    skel = R.skeleton(scn)
    names = skel.names
    n_j = len(names)
    parts = _Parts(n_j)
    J = {n: i for i, n in enumerate(names)}
    rings, around = ELLIPSOID_RINGS * detail, ELLIPSOID_AROUND * detail

    # Body: the body joint, the chest joint forward, the tail joint toward the rear.
    v, f, sv = _octant_ellipsoid_uv(
        (0.0, 0.0, 0.0), bd.front, bd.rear, bd.top, bd.bottom, bd.half_width, rings, around
    )
    wt = np.zeros((len(v), n_j))
    chest = _smooth((v[:, 0] - 0.2 * lay.chest[0]) / (bd.front * 0.6))
    tail = 0.5 * _smooth((-v[:, 0] - 0.55 * bd.rear) / (0.45 * bd.rear))
    wt[:, J["chest"]], wt[:, J["tail"]] = chest, tail
    wt[:, J["body"]] = 1 - chest - tail
    parts.add(v, f, _region("body", sv[:, 0], sv[:, 1]), wt, PART_BODY, "body")

    # Head and neck share a texture region: s from the front of the head to the neck's base.
    hc = np.array(head_centre(scn))
    x_front, x_back = hc[0] + hd.length, lay.neck_base[0]

    def head_s(x: np.ndarray) -> np.ndarray:
        return (x_front - x) / (x_front - x_back)

    v, f, sv = _octant_ellipsoid_uv(
        tuple(hc), hd.length, hd.length, hd.height, hd.height, hd.width, rings, around
    )
    wt = np.zeros((len(v), n_j))
    wt[:, J["head"]] = 1.0
    parts.add(v, f, _region("head", head_s(v[:, 0]), sv[:, 1]), wt, PART_HEAD, "head")

    half = 0.5 * (hc[0] - bd.front) + NECK_OVERLAP
    ry, rz = NECK_RADIUS * hd.height, NECK_RADIUS * hd.width
    centre = (0.5 * (hc[0] + bd.front), 0.5 * hc[1], 0.0)
    v, f, sv = _octant_ellipsoid_uv(centre, half, half, ry, ry, rz, rings // 2, around // 2)
    wt = np.zeros((len(v), n_j))
    a1 = _smooth((v[:, 0] - lay.neck_base[0]) / (0.5 * (hc[0] - lay.neck_base[0])))
    a2 = _smooth((v[:, 0] - (hc[0] - hd.length)) / hd.length)
    wt[:, J["chest"]], wt[:, J["neck"]], wt[:, J["head"]] = 1 - a1, a1 - a1 * a2, a1 * a2
    parts.add(v, f, _region("head", head_s(v[:, 0]), sv[:, 1]), wt, PART_NECK, "neck")

    k = DRAWN_RINGS * detail + 2
    s = np.linspace(0.0, 1.0, k)
    x0 = hc[0] + BEAK_BASE * hd.length
    length = BEAK_LENGTH * hd.length
    radius = BEAK_RADIUS * hd.height * (1.0 - s)
    axis = np.column_stack([x0 + length * s, b.head_rise - BEAK_DROOP * length * s**2, np.zeros(k)])
    v, f, sv = _loft(axis, radius, radius * 0.8, DRAWN_AROUND * detail)
    wt = np.zeros((len(v), n_j))
    wt[:, J["head"]] = 1.0
    parts.add(v, f, _region("beak", sv[:, 0], sv[:, 1]), wt, PART_BEAK, "beak")

    _tail(scn, names, parts, detail)
    start = len(parts.v)
    _ring_wing(scn, names, parts)
    _mirror(parts, start, names, PART_WING_L)
    start = len(parts.v)
    _legs(scn, names, parts, detail)
    _mirror(parts, start, names, PART_LEGS)

    w = np.concatenate(parts.w)
    order = np.argsort(-w, axis=1)[:, :4]
    w4 = np.take_along_axis(w, order, axis=1)
    w4 = np.clip(w4, 0.0, None)
    w4 /= w4.sum(axis=1, keepdims=True)
    joints4 = np.where(w4 > 0, order, 0)
    return Model(
        vertices=np.concatenate(parts.v),
        faces=np.concatenate(parts.f),
        part_ids=np.concatenate(parts.ids),
        uv=np.concatenate(parts.uv),
        joints=joints4.astype(np.int64),
        weights=w4,
        skeleton=skel,
        rest=R.rest_pose(scn),
        pieces=tuple(parts.names),
        piece_ids=np.concatenate([np.full(len(f), k) for k, f in enumerate(parts.f)]),
    )


_CACHE: dict[tuple[int, int], tuple[Scenario, Model]] = {}


def model(scn: Scenario, detail: int = 1) -> Model:
    """The rest-pose bird of ``scn`` (built once per scenario object and detail)."""
    key = (id(scn), detail)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is scn:
        return hit[1]
    if len(_CACHE) > 8:
        _CACHE.clear()
    m = _build(scn, detail)
    _CACHE[key] = (scn, m)
    return m


def skin(m: Model, joints_body: np.ndarray) -> np.ndarray:
    """Linear blend skinning of the rest mesh to the body-frame joint transforms
    ``joints_body`` (J, 4, 4): vertices (n, 3), body frame (m)."""
    mats = joints_body @ np.linalg.inv(m.rest)  # (J, 4, 4)
    hom = np.c_[m.vertices, np.ones(len(m.vertices))]
    out = np.zeros((len(hom), 3))
    for k in range(4):
        out += m.weights[:, k, None] * np.einsum("nab,nb->na", mats[m.joints[:, k], :3, :], hom)
    return out


def skeleton(scn: Scenario) -> R.Skeleton:
    """The joints of ``scn``'s bird (``rig.skeleton``)."""
    return R.skeleton(scn)


def drive_with(angles: np.ndarray) -> R.Drive:
    """The rest drive with the wings at ``angles`` (6,)."""
    d = R.rest_drive()
    return R.Drive(
        np.asarray(angles, dtype=float)[None], d.fingers, d.tail, d.legs, d.head_pitch, d.pitch
    )


def bird_mesh(
    scn: Scenario, angles: np.ndarray, detail: int = 1, drive: R.Drive | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The whole bird in the body frame with the wings at ``angles``.

    Parameters
    ----------
    scn : the scenario (bird, wing planform and aerofoil, appearance).
    angles : (6,) dihedral s, dihedral p, sweep s, sweep p, tip twist s, tip twist p (rad).
    detail : resolution multiplier of the body, head, neck, beak, tail coverts and legs.
    drive : one instant's full drive (``rig.Drive``); default the rest pose with ``angles``.

    Returns
    -------
    vertices : (n, 3) float, body frame (m).
    faces : (m, 3) int.
    part_ids : (m,) int, index into ``PARTS`` of each face.

    The vertex order and the faces depend only on ``scn`` and ``detail``, never on the pose.
    """
    m = model(scn, detail)
    d = drive if drive is not None else drive_with(angles)
    return skin(m, R.pose(scn, d)[0]), m.faces, m.part_ids


def joint_transforms(scn: Scenario, angles: np.ndarray) -> np.ndarray:
    """(n_joints, 4, 4) body-frame joint transforms with the wings at ``angles`` and the rest
    of the rig at rest."""
    return R.pose(scn, drive_with(angles))[0]


# --- a flight in the world ---------------------------------------------------------------


def flight_angles(flight: Flight) -> np.ndarray:
    """(steps, 6) wing angles of every recorded step (rad), the order of ``bird_mesh``."""
    return np.column_stack([flight.diag(K.D_BS + k) for k in range(6)])


_DRIVES: dict[int, tuple[Flight, R.Drive]] = {}


def flight_drive(flight: Flight) -> R.Drive:
    """``rig.flight_drive`` of ``flight``, computed once per flight object."""
    hit = _DRIVES.get(id(flight))
    if hit is not None and hit[0] is flight:
        return hit[1]
    if len(_DRIVES) > 8:
        _DRIVES.clear()
    d = R.flight_drive(flight)
    _DRIVES[id(flight)] = (flight, d)
    return d


def body_to_world(flight: Flight, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (3, 3) and translation (3,) (m) taking body-frame points of step ``i`` to the
    world frame: p_world = R p_body + t.

    The cg, at (D_XCG, D_YCG, 0) in the body frame, is at (x, y, 0) in the world; the body is
    pitched by the body angle about z and, for heading -1, turned 180 deg about the vertical
    (x -> -x, z -> -z).  A 3-D flight's body is turned by its attitude quaternion and its cg
    is at (x, y, z) (``rig.body_to_world_3d``).
    """
    if flight.sixdof:
        rot3, t3 = R.body_to_world_3d(flight, np.array([flight.t[i] - flight.t[0]]))
        return rot3[0], t3[0]
    h = float(flight.scenario.initial.heading)
    th = float(flight.body_angle[i])
    c, s = math.cos(th), math.sin(th)
    rot = np.diag([h, 1.0, h]) @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    cg_body = np.array([flight.diag(K.D_XCG)[i], flight.diag(K.D_YCG)[i], 0.0])
    cg_world = np.array([flight.x[i], flight.y[i], 0.0])
    return rot, cg_world - rot @ cg_body


def body_to_world_at(flight: Flight, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``body_to_world`` at ``times`` (s from the start), the flight's record linearly
    interpolated between steps: rotations (n, 3, 3), translations (n, 3).  The root motion the
    glTF rig node and the USD SkelRoot carry (in 3-D ``rig.body_to_world_3d``)."""
    if flight.sixdof:
        return R.body_to_world_3d(flight, np.asarray(times, dtype=float))
    t_rec = flight.t - flight.t[0]

    def f(a: np.ndarray) -> np.ndarray:
        return np.interp(times, t_rec, np.asarray(a, dtype=float))

    h = float(flight.scenario.initial.heading)
    th = f(flight.body_angle)
    c, s = np.cos(th), np.sin(th)
    n = len(times)
    rot = np.zeros((n, 3, 3))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1.0
    rot = np.diag([h, 1.0, h]) @ rot
    cg_body = np.column_stack([f(flight.diag(K.D_XCG)), f(flight.diag(K.D_YCG)), np.zeros(n)])
    cg_world = np.column_stack([f(flight.x), f(flight.y), np.zeros(n)])
    return rot, cg_world - np.einsum("nab,nb->na", rot, cg_body)


def world_mesh(
    flight: Flight, i: int, detail: int = 1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``bird_mesh`` at step ``i`` of ``flight``, placed in the world frame.

    Returns
    -------
    vertices (n, 3) float in the world frame (m), faces (m, 3) int, part_ids (m,) int.
    """
    scn = flight.scenario
    v, f, ids = bird_mesh(scn, np.zeros(6), detail, drive=flight_drive(flight).at(i))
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


def vertex_tangents(
    vertices: np.ndarray, normals: np.ndarray, uv: np.ndarray, faces: np.ndarray
) -> np.ndarray:
    """Unit tangents (n, 4) along increasing u, orthogonal to the normals, with the bitangent's
    handedness in w (+1 or -1) so that bitangent = w (normal x tangent) points up the texture
    (against v): per-triangle tangents from the texture coordinates (Lengyel 2001), summed."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    ta, tb, tc = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    e1, e2 = b - a, c - a
    d1, d2 = tb - ta, tc - ta
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    r = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0, 1, det), 0.0)[:, None]
    sdir = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r  # d position / du
    tdir = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r  # d position / dv
    t_sum, b_sum = np.zeros_like(vertices), np.zeros_like(vertices)
    for k in range(3):
        np.add.at(t_sum, faces[:, k], sdir)
        np.add.at(b_sum, faces[:, k], tdir)
    t = t_sum - normals * np.einsum("ij,ij->i", normals, t_sum)[:, None]
    bad = np.linalg.norm(t, axis=1) < 1e-12
    if bad.any():  # no texture gradient here: any direction perpendicular to the normal
        helper = np.where(np.abs(normals[bad, 0:1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        t[bad] = np.cross(normals[bad], helper)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    # v grows down the image, so "up the texture" is -d/dv.
    w = np.where(np.einsum("ij,ij->i", np.cross(normals, t), -b_sum) < 0, -1.0, 1.0)
    return np.column_stack([t, w])


def vertex_colours(scn: Scenario, detail: int = 1) -> np.ndarray:
    """sRGB colour (n, 3) uint8 of every vertex of ``bird_mesh``, sampled from the scenario's
    colour atlas (``appearance.paint``) at the vertex's texture coordinates: the glTF file's
    palette, for renderers that colour vertices instead of texturing."""
    from .appearance import paint

    m = model(scn, detail)
    img, _ = paint(scn)
    size = img.shape[0]
    col = np.clip((m.uv[:, 0] * size).astype(int), 0, size - 1)
    row = np.clip((m.uv[:, 1] * size).astype(int), 0, size - 1)
    return np.rint(img[row, col] * 255).astype(np.uint8)
