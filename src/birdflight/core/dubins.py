"""Shortest paths of bounded curvature between two poses in the horizontal plane (Dubins 1957,
"On curves of minimal length with a constraint on average curvature", American Journal of
Mathematics 79; the six words of Shkel & Lumelsky 2001, "Classification of the Dubins set",
Robotics and Autonomous Systems 34).

A pose is a point (X, Z) and a unit direction.  The shortest path from one to another whose
curvature never exceeds 1 / R is made of at most three pieces, each an arc of radius R
turning left (L: counter-clockwise in the (X, Z) axes) or right (R), or a straight line (S):
one of LSL, RSR, LSR, RSL, RLR, LRL.  ``shortest`` tries all six and keeps the shortest that
ends on the goal pose (each candidate is flown out piece by piece and checked, so a word the
closed forms admit in error is dropped, not returned); ``sample`` lays points along it.

Course control's ground track uses it where a leg's Hermite curve bends far tighter than the
bird turns (``turning.GroundTrack.through``).  Pure geometry, SI units, no state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi
#: How far (in units of R, and rad) a candidate may end from the goal pose and still count.
LANDS = 1e-6


def _mod(a: float) -> float:
    """``a`` in [0, 2 pi), a hair below 2 pi taken as 0: a piece's turn of -1e-19 rad (the
    round-off of a goal straight ahead) is no turn, not a full circle."""
    r = a % TWO_PI
    return 0.0 if TWO_PI - r < LANDS else r


@dataclass(frozen=True)
class DubinsPath:
    """Three pieces: ``word`` of "L", "S", "R", their lengths ``pieces`` (m), on radius
    ``radius`` (m), from ``start`` (X, Z) heading ``heading`` (rad, from +X toward +Z)."""

    word: str
    pieces: tuple[float, float, float]
    radius: float
    start: tuple[float, float]
    heading: float

    @property
    def length(self) -> float:
        return float(sum(self.pieces))


def _words(d: float, a: float, b: float) -> dict[str, tuple[float, float, float]]:
    """The six words' normalised piece lengths (radians of arc, or units of R straight) for
    a goal d radii away, the start and goal headings a and b measured from the chord."""
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    out: dict[str, tuple[float, float, float]] = {}
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)
    if p2 >= 0.0:
        th = math.atan2(cb - ca, d + sa - sb)
        out["LSL"] = (_mod(th - a), math.sqrt(p2), _mod(b - th))
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)
    if p2 >= 0.0:
        th = math.atan2(ca - cb, d - sa + sb)
        out["RSR"] = (_mod(a - th), math.sqrt(p2), _mod(th - b))
    p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        th = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out["LSR"] = (_mod(th - a), p, _mod(th - b))
    p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)
    if p2 >= 0.0:
        p = math.sqrt(p2)
        th = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out["RSL"] = (_mod(a - th), p, _mod(b - th))
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0
    if abs(c) <= 1.0:
        p = _mod(TWO_PI - math.acos(c))
        t = _mod(a - math.atan2(ca - cb, d - sa + sb) + 0.5 * p)
        out["RLR"] = (t, p, _mod(a - b - t + p))
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sb - sa)) / 8.0
    if abs(c) <= 1.0:
        p = _mod(TWO_PI - math.acos(c))
        t = _mod(-a + math.atan2(-ca + cb, d + sa - sb) + 0.5 * p)
        out["LRL"] = (t, p, _mod(b - a - t + p))
    return out


_TURN = {"L": 1.0, "S": 0.0, "R": -1.0}


def _piece(
    x: float, z: float, th: float, kind: str, length: float, radius: float
) -> tuple[float, float, float]:
    """The pose after flying ``length`` m of piece ``kind`` from (x, z, th)."""
    k = _TURN[kind]
    if k == 0.0:
        return x + length * math.cos(th), z + length * math.sin(th), th
    dth = k * length / radius
    # An arc about the centre a radius to the turn's side.
    cx, cz = x - k * radius * math.sin(th), z + k * radius * math.cos(th)
    th2 = th + dth
    return cx + k * radius * math.sin(th2), cz - k * radius * math.cos(th2), th2


def _poses(path: DubinsPath) -> list[tuple[float, float, float]]:
    """The poses (X, Z, heading) at the start of each of ``path``'s pieces, and at its end."""
    poses = [(path.start[0], path.start[1], path.heading)]
    for kind, length in zip(path.word, path.pieces, strict=True):
        poses.append(_piece(*poses[-1], kind, length, path.radius))
    return poses


def _gap(a: float, b: float) -> float:
    """The angle (rad, 0 to pi) between headings ``a`` and ``b``."""
    return abs((a - b + math.pi) % TWO_PI - math.pi)


def end_pose(path: DubinsPath) -> tuple[float, float, float]:
    """Where ``path`` ends: (X, Z, heading)."""
    return _poses(path)[-1]


def shortest(
    a: tuple[float, float], ta: tuple[float, float], b: tuple[float, float],
    tb: tuple[float, float], radius: float,
) -> DubinsPath:  # fmt: skip
    """The shortest path of curvature at most 1 / ``radius`` from point ``a`` along the unit
    direction ``ta`` to point ``b`` arriving along ``tb`` (X, Z, m)."""
    if not radius > 0.0:
        raise ValueError(f"a Dubins path needs a positive radius, not {radius!r}")
    dx, dz = b[0] - a[0], b[1] - a[1]
    chord = math.atan2(dz, dx)
    th0, th1 = math.atan2(ta[1], ta[0]), math.atan2(tb[1], tb[0])
    d = math.hypot(dx, dz) / radius
    if d == 0.0 and _gap(th1, th0) <= LANDS:
        # Already there (the chord's direction is undefined, and the closed forms give a
        # full circle): the empty path.
        return DubinsPath("LSL", (0.0, 0.0, 0.0), radius, (float(a[0]), float(a[1])), th0)
    alpha, beta = _mod(th0 - chord), _mod(th1 - chord)
    best: DubinsPath | None = None
    for word, (t, p, q) in _words(d, alpha, beta).items():
        pieces = (t * radius, p * radius, q * radius)
        cand = DubinsPath(word, pieces, radius, (float(a[0]), float(a[1])), th0)
        x, z, th = end_pose(cand)
        off = math.hypot(x - b[0], z - b[1]) / radius
        if (
            off <= LANDS * max(1.0, d)
            and _gap(th, th1) <= LANDS
            # no path is shorter than the chord: a word whose pieces round to nothing lands
            # within LANDS of a goal a hair ahead, and is not a path to it
            and cand.length >= (d - 1e-12 * max(1.0, d)) * radius
            and (best is None or cand.length < best.length)
        ):
            best = cand
    if best is None:  # not reached: the six words cover every pair of poses
        raise ArithmeticError(f"no Dubins word joins {a}, {ta} to {b}, {tb} at R = {radius}")
    return best


def sample(path: DubinsPath, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (X, Z) along ``path`` about every ``step`` m (evenly over its length), the start
    left out, its end in."""
    n = max(2, int(math.ceil(path.length / step)))
    s = np.linspace(0.0, path.length, n + 1)[1:]
    cum = np.concatenate([[0.0], np.cumsum(path.pieces)])
    poses = _poses(path)
    xs, zs = np.empty(n), np.empty(n)
    for i, si in enumerate(s):
        j = min(int(np.searchsorted(cum, si, side="right")) - 1, 2)
        xs[i], zs[i], _ = _piece(*poses[j], path.word[j], float(si - cum[j]), path.radius)
    return xs, zs


__all__ = ["DubinsPath", "end_pose", "sample", "shortest"]
