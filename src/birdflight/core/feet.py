"""The lowered feet: the points of the bird that meet the ground or the perch.

A landing bird swings its legs down and forward and meets the surface with its toes, not with
its body: the flight's touchdown (``core.landing``, ``core.record.floor_row``) is where the
lowest toe tip of the lowered legs reaches the surface.  These are the drawn legs of
``export.rig`` and ``export.mesh`` (they take their numbers from here), so the drawn feet
touch the grass at the recorded touchdown.

Body frame as in ``core.geometry`` (origin at the body centre, x forward, y up, z to the right
wing).  The leg is drawn, not flown: its numbers are a golden eagle's proportions by eye
(docs/export.md, "Legs"), scaled by ``appearance.leg_length`` and the body's semi-axes.

Pure geometry, no I/O.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernel as K
from .memo import Recent
from .params import Scenario

#: Hip: fraction of body.rear behind the centre, of body.bottom below it, of half_width out.
HIP_AT = (0.15, 0.55, 0.4)
#: Lowered leg, hip to ankle: down and a little forward and out.
LEG_DOWN_DIR = (0.3, -1.0, 0.05)
#: Hip to ankle, in appearance.leg_length (the rest of it is the toes' reach).
ANKLE_AT = 0.6
#: Toe length, in appearance.leg_length.
TOE_LENGTH = 0.3
#: The toe's centre line curls down by this fraction of its length at the tip (the talon).
TOE_CURL = 0.6
#: The front toes point down by this fraction of their length as well as forward.
TOE_DOWN = 0.25
#: The lowered legs keep their direction to the horizon as the body pitches up, up to this
#: body angle (rad): a landing bird swings its legs forward to reach the ground under it
#: (drawn by eye; a bird meets the ground feet first, Provini et al. 2014, J. Exp. Biol. 217:
#: 2659-2666).
LEG_SWING_MAX = math.radians(60.0)
#: The toes of a foot: (angle from forward about the vertical toward the bird's outside, rad;
#: length over TOE_LENGTH).  Three forward, the hallux back (an eagle's anisodactyl foot).
TOES = ((-0.45, 0.9), (0.0, 1.0), (0.45, 0.9), (math.pi, 0.7))


def hip(scn: Scenario) -> np.ndarray:
    """The right hip (3,), body frame (m)."""
    bd = scn.bird.body
    return np.array([-HIP_AT[0] * bd.rear, -HIP_AT[1] * bd.bottom, HIP_AT[2] * bd.half_width])


def lowered_ankle(scn: Scenario) -> np.ndarray:
    """The right ankle (3,) of the lowered leg, body frame (m)."""
    d = np.asarray(LEG_DOWN_DIR, dtype=float)
    return hip(scn) + ANKLE_AT * scn.appearance.leg_length * d / np.linalg.norm(d)


def toe_direction(angle: float) -> np.ndarray:
    """Unit direction (3,) from the ankle of a lowered right foot's toe at ``angle`` (``TOES``):
    forward turned out by the angle, the front toes also pointing down by ``TOE_DOWN``."""
    d = np.array([math.cos(angle), 0.0, math.sin(angle)])
    if angle != math.pi:
        d[1] -= TOE_DOWN
    return d / np.linalg.norm(d)


def swing(body_angle: np.ndarray | float) -> np.ndarray:
    """How far (rad) the lowered legs turn forward about the lateral axis, in the body frame,
    at ``body_angle`` (rad, nose up): the body angle itself from level up to LEG_SWING_MAX, so
    the legs keep the direction they have under a level body."""
    return np.clip(np.asarray(body_angle, dtype=float), 0.0, LEG_SWING_MAX)


def _turn(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """``v`` (..., 3) turned by -``angle`` (...) about the body's lateral axis z: a leg
    swung forward by ``angle`` keeps its direction to the horizon as the body pitches up."""
    c, s = np.cos(angle)[..., None], np.sin(angle)[..., None]
    x, y, z = v[..., 0:1], v[..., 1:2], v[..., 2:3]
    return np.concatenate(np.broadcast_arrays(x * c + y * s, -x * s + y * c, z), axis=-1)


def _unswung_tips(scn: Scenario) -> np.ndarray:
    """(4, 3) the right foot's toe tips before the swing, body frame (m): ankle + L d -
    TOE_CURL L y, L the toe's length, d its direction.  They depend on the body's semi-axes
    and the leg's length only, so they are computed once for each (``_TIPS``): the floor test
    asks for them at every control cycle of every trial flight."""

    def make() -> np.ndarray:
        ankle = lowered_ankle(scn)
        rows = []
        for angle, share in TOES:
            length = TOE_LENGTH * scn.appearance.leg_length * share
            rows.append(ankle + length * toe_direction(angle) - TOE_CURL * length * np.eye(3)[1])
        tips = np.array(rows)
        tips.flags.writeable = False
        return tips

    return _TIPS.get_or_make(_leg_key(scn), make)


def _leg_key(scn: Scenario) -> tuple[float, ...]:
    """What the lowered legs' geometry depends on: the body's semi-axes and the leg length."""
    bd = scn.bird.body
    return (bd.rear, bd.bottom, bd.half_width, scn.appearance.leg_length)


#: The unswung toe tips, and their reach, of the birds flown lately.
_TIPS: Recent[np.ndarray] = Recent(32)
_REACH: Recent[float] = Recent(32)


def toe_tips(scn: Scenario, body_angle: float = 0.0) -> np.ndarray:
    """(8, 3) the toe tips of both lowered feet, body frame (m), the legs swung for
    ``body_angle`` (``swing``): right foot first, then its mirror image in z."""
    h = hip(scn)
    right = h + _turn(_unswung_tips(scn) - h, swing(body_angle))
    return np.concatenate([right, right * np.array([1.0, 1.0, -1.0])])


def reach(scn: Scenario) -> float:
    """The farthest (m) any toe tip of the lowered feet lies from the body centre, whatever
    the swing and the attitude (the swing turns each tip about its hip): no toe is lower than
    the body centre by more than this."""
    h = hip(scn)
    return _REACH.get_or_make(
        _leg_key(scn),
        lambda: float(np.linalg.norm(h) + np.linalg.norm(_unswung_tips(scn) - h, axis=1).max()),
    )


def _vertical_rows(rows: np.ndarray, sixdof: bool) -> np.ndarray:
    """(n, 3) the world vertical's components in the body frame of each record row: the second
    row of the body-to-world rotation (the pitch about z of a planar flight, whose heading
    turn leaves heights alone; the attitude quaternion's matrix, ``kernel_sixdof.rotation``,
    in 3-D)."""
    if not sixdof:
        th = rows[:, 1 + K.S_TH]
        return np.column_stack([np.sin(th), np.cos(th), np.zeros(len(th))])
    col = K.N_REC - K.N_STATE
    w, x, y, z = (rows[:, col + s] for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ))
    return np.column_stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)])


def feet_heights(scn: Scenario, rows: np.ndarray) -> np.ndarray:
    """(n,) world height Y (m) of the lowest toe tip of the lowered feet at each record row:
    the cg's Y plus the lowest tip's height above it, the tips (``toe_tips`` at the row's body
    angle) taken relative to the cg (recorded in the body frame, D_XCG and D_YCG) and turned
    by the row's attitude."""
    if len(rows) == 0:
        return np.zeros(0)
    up = _vertical_rows(rows, scn.simulation.dynamics == "6dof")
    cg = np.column_stack(
        [
            rows[:, 1 + K.N_STATE + K.D_XCG],
            rows[:, 1 + K.N_STATE + K.D_YCG],
            np.zeros(len(rows)),
        ]
    )
    level = toe_tips(scn)  # (8, 3) under a level body
    sides = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, -1.0]])  # right hip, left hip
    hips = np.repeat(hip(scn) * sides, len(TOES), axis=0)  # (8, 3): each tip's hip
    legs = _turn(level[None] - hips[None], swing(rows[:, 1 + K.S_TH])[:, None])  # (n, 8, 3)
    rel = hips[None] + legs - cg[:, None, :]
    return rows[:, 1 + K.S_Y] + np.einsum("nkb,nb->nk", rel, up).min(axis=1)


def feet_below(scn: Scenario, rows: np.ndarray, surface: float) -> np.ndarray:
    """(n,) whether the lowest toe tip is below ``surface`` (m) at each record row: the same
    answer as ``feet_heights(scn, rows) < surface``, with the toes computed only on the rows
    whose cg is within ``reach`` (plus the cg's offset from the body centre) of the surface,
    where they can be below it."""
    cg_off = np.hypot(rows[:, 1 + K.N_STATE + K.D_XCG], rows[:, 1 + K.N_STATE + K.D_YCG])
    near = rows[:, 1 + K.S_Y] - reach(scn) - cg_off < surface
    out = np.zeros(len(rows), dtype=bool)
    if near.any():
        out[near] = feet_heights(scn, rows[near]) < surface
    return out


def clearance(scn: Scenario, body_angle: float) -> float:
    """Height (m) of the body centre above the lowest toe tip of the lowered feet with the
    body pitched ``body_angle`` nose-up (rad): how high the cg is when the feet touch, less
    the cg's small offset from the body centre.  The landing guidance's surface offset."""
    up = np.array([math.sin(body_angle), math.cos(body_angle), 0.0])
    return float(-(toe_tips(scn, body_angle) @ up).min())
