"""The bird's skeleton: joints along the anatomy, their rest pose and their pose at any instant.

Body frame as in ``export.mesh`` (origin at the body centre, x forward, y up, z toward the
right wing).  Every joint's local +y axis points along its bone, toward the joint that carries
on the chain, so a chain child sits on its parent's +y axis at the parent's bone length (in
glTF: the child's translation is (0, L, 0); Blender's importer then puts the parent's tail on
the child's head)::

    body                        body centre -> chest (the rig's root joint; it never moves)
      chest                     -> base of the neck
        neck                    -> head centre
          head                  -> forward along the beak
        wing.R.shoulder         shoulder -> elbow        (the secondaries' frame)
          wing.R.elbow          elbow -> wrist           (twist of the secondaries)
            wing.R.wrist        wrist -> hand            (the primaries' frame)
              wing.R.hand       hand -> base of the fingers
                wing.R.primary.NN   one bone per finger (outer primaries), fanning
        wing.L.*                mirror image
      tail                      tail root -> base of the rectrices
        tail.R.NN, tail.L.NN    one bone per rectrix (NN from the centre outward), fanning
      leg.R                     hip -> ankle
        foot.R                  ankle -> toes
      leg.L, foot.L

The rest pose is the spread-wing pose: wings straight out (no dihedral, sweep or twist),
fingers spread, tail fanned, legs lowered.  The wing joints' frames at an instant come from the
core's wing pose (``core.geometry.wing_pose`` through ``mesh.wing_pose``): shoulder and elbow on
the secondaries' span line, wrist and hand on the primaries', each twisted by the core's linear
twist at its place along the span.  The other joints are driven by a few drawing-only values
(``Drive``): finger spread, tail fan, legs lowered, head pitch.

The body in the world: a 3-D flight's (``simulation.dynamics = "6dof"``) root motion,
``body_to_world_3d``, turns the body by the record's attitude quaternion and puts its cg at
(x, y, z); ``mesh.body_to_world`` keeps the planar pitch-and-heading motion for the others.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..core import feet, packing
from ..core import kernel as K
from ..core.flight import Flight
from ..core.landing import touchdown_of
from ..core.params import MODE_DEFAULTS, Scenario

#: Elbow this fraction of the secondaries' span from the shoulder, hand this fraction of the
#: primaries' span from the wrist: a golden eagle's humerus : ulna and carpometacarpus : digits
#: proportions by eye (the core's wing has no elbow; its secondaries are one straight segment).
ELBOW_AT = 0.45
HAND_AT = 0.25
#: Neck base (fraction of body.front ahead of the centre, of body.top above it).
NECK_BASE = (0.7, 0.45)
#: Tail root: fraction of body.rear behind the centre, of body.top above it.
TAIL_ROOT_AT = (0.7, 0.3)
#: The lowered leg (rest), its hip and its toes are the feet that meet the ground
#: (``core.feet``: the touchdown is where their lowest toe reaches it).  Tucked: swept back
#: along the belly.
LEG_DOWN_DIR = feet.LEG_DOWN_DIR
LEG_TUCKED_DIR = (-1.0, -0.12, 0.0)
#: A flight that ends on the ground or its perch lowers its legs this long (s) before the
#: touchdown, over LEGS_BLEND s (drawing only, by eye: a bird lowers them late in the
#: approach), if no ``land`` phase has lowered them already.
LEGS_LEAD = 2.0
LEGS_BLEND = 0.8
#: Fingers of a closed hand: this fraction of the spread angle between neighbours remains.
FINGERS_CLOSED = 0.12
#: Share of the head's pitch compensation taken by the neck (the rest by the head joint).
NECK_SHARE = 0.4
#: With the legs lowered the tail rises about its root by the body angle above TAIL_FREE, at
#: most TAIL_LIFT_MAX (rad; drawing only, by eye): a bird pitched up to land holds its fanned
#: tail off the ground its feet reach.
TAIL_FREE = 0.0
TAIL_LIFT_MAX = math.radians(40.0)
#: Most head pitch compensation (rad): a bird keeps its gaze level within about this.
HEAD_PITCH_LIMIT = 40 * math.pi / 180

MIRROR = np.diag([1.0, 1.0, -1.0, 1.0])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def bone_frame(direction: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    """Rotation (..., 3, 3) whose columns are the bone's axes: y along ``direction``, z as close
    to ``z_hint`` as is perpendicular to y, x = y x z (right-handed)."""
    y = _unit(np.asarray(direction, dtype=float))
    x = _unit(np.cross(y, np.asarray(z_hint, dtype=float)))
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


def _rot(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotations (..., 3, 3) by ``angle`` about the unit ``axis`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    ang = np.asarray(angle, dtype=float)
    a = np.broadcast_to(a, (*ang.shape, 3))
    c, s = np.cos(ang)[..., None, None], np.sin(ang)[..., None, None]
    x, y, z = a[..., 0], a[..., 1], a[..., 2]
    k = np.zeros((*ang.shape, 3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -z, y, -x
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = z, -y, x
    outer = a[..., :, None] * a[..., None, :]
    return c * np.eye(3) + s * k + (1 - c) * outer


@dataclass(frozen=True)
class Skeleton:
    """Joint names and parents (index of the parent joint, -1 for the root), parents first."""

    names: tuple[str, ...]
    parents: tuple[int, ...]


@dataclass(frozen=True)
class Layout:
    """Where things sit along the bird, body frame (m), derived from the scenario."""

    chest: np.ndarray  # chest joint
    neck_base: np.ndarray
    head: np.ndarray  # head centre
    tail_root: np.ndarray
    tail_base: np.ndarray  # base of the rectrices (end of the tail bone)
    hip: np.ndarray  # right hip
    span_s: float  # secondaries' span
    span_p: float  # primaries' span
    r_elbow: float  # elbow along the secondaries' span
    r_hand: float  # hand along the primaries' span
    r_fingers: float  # finger base along the primaries' span
    coverts_end: float  # the coverts' loft ends this far along the span from the shoulder
    tail_fan: float  # spread of the fanned tail, outer to outer rectrix (rad)
    tail_half_root: float  # half width of the row of rectrix bases (m)
    rectrix_length: float
    finger_angles: np.ndarray  # (fingers,) spread-hand angle of each finger from the span, back +


def layout(scn: Scenario) -> Layout:
    b, w, ap = scn.bird, scn.wing, scn.appearance
    bd = b.body
    hx, hy = b.head_centre
    neck_base = np.array([NECK_BASE[0] * bd.front, NECK_BASE[1] * bd.top, 0.0])
    tail_root = np.array([-TAIL_ROOT_AT[0] * bd.rear, TAIL_ROOT_AT[1] * bd.top, 0.0])
    tail_base = np.array([-bd.rear - b.tail.root_gap, TAIL_ROOT_AT[1] * bd.top * 0.6, 0.0])
    hip = feet.hip(scn)
    # The chest joint ends the body bone: nearer the centre than every other child of the body
    # (tail, legs), so Blender's importer (bone length = nearest child) ends the body bone on it.
    nearest_branch = min(np.linalg.norm(tail_root), np.linalg.norm(hip))
    chest = np.array([min(0.5 * bd.front, 0.9 * nearest_branch), 0.0, 0.0])
    length = b.tail.length
    half_root = 0.35 * bd.half_width
    fan = 2.0 * math.atan(max(0.5 * b.tail.span - half_root, 0.0) / length)
    n_f = ap.fingers
    finger = (np.arange(n_f) - 0.25 * (n_f - 1)) * ap.finger_spread if n_f else np.zeros(0)
    return Layout(
        chest=chest,
        neck_base=neck_base,
        head=np.array([hx, hy, 0.0]),
        tail_root=tail_root,
        tail_base=tail_base,
        hip=hip,
        span_s=w.semispan_secondaries,
        span_p=w.semispan_primaries,
        r_elbow=ELBOW_AT * w.semispan_secondaries,
        r_hand=HAND_AT * w.semispan_primaries,
        r_fingers=ap.finger_base * w.semispan_primaries,
        # past the fingers' roots; with no fingers the coverts and inner primaries make the tip
        coverts_end=w.semispan_secondaries
        + (ap.finger_base + 0.08 if n_f else 0.92) * w.semispan_primaries,
        tail_fan=fan,
        tail_half_root=half_root,
        rectrix_length=length,
        finger_angles=np.asarray(finger, dtype=float),
    )


def _finger_names(scn: Scenario, side: str) -> list[str]:
    n_p, n_f = scn.appearance.primaries, scn.appearance.fingers
    return [f"wing.{side}.primary.{p:02d}" for p in range(n_p, n_p - n_f, -1)]  # outermost first


def _rectrix_names(scn: Scenario) -> list[str]:
    half = scn.appearance.rectrices // 2
    return [f"tail.{s}.{k:02d}" for s in ("R", "L") for k in range(1, half + 1)]


def skeleton(scn: Scenario) -> Skeleton:
    """The joints (see the module docstring), parents before children."""
    names, parents = ["body", "chest", "neck", "head"], [-1, 0, 1, 2]
    for side in ("R", "L"):
        s = len(names)
        names += [f"wing.{side}.shoulder", f"wing.{side}.elbow", f"wing.{side}.wrist"]
        names.append(f"wing.{side}.hand")
        parents += [1, s, s + 1, s + 2]
        fingers = _finger_names(scn, side)
        names += fingers
        parents += [s + 3] * len(fingers)
    t = len(names)
    names.append("tail")
    parents.append(0)
    rect = _rectrix_names(scn)
    names += rect
    parents += [t] * len(rect)
    for side in ("R", "L"):
        names += [f"leg.{side}", f"foot.{side}"]
        parents += [0, len(names) - 2]
    return Skeleton(tuple(names), tuple(parents))


@dataclass(frozen=True)
class Drive:
    """What poses the bird at each of n instants.

    angles (n, 6): the core's wing angles (dihedral s, p, sweep s, p, tip twist s, p; rad).
    fingers (n,): 0 closed hand, 1 fingers spread.  tail (n,): 0 closed, 1 fully fanned.
    legs (n,): 0 tucked, 1 lowered.  head_pitch (n,): head turned nose-up about the body's
    lateral axis relative to the body (rad).  pitch (n,): the body's angle above the horizon
    (rad): the lowered legs swing forward to keep their direction to the horizon
    (``core.feet.swing``) and the tail rises toward it (``TAIL_FREE``) as the body pitches up.
    """

    angles: np.ndarray
    fingers: np.ndarray
    tail: np.ndarray
    legs: np.ndarray
    head_pitch: np.ndarray
    pitch: np.ndarray

    def __len__(self) -> int:
        return len(self.angles)

    def at(self, i: int | np.ndarray) -> Drive:
        idx = np.atleast_1d(i)
        return Drive(
            self.angles[idx],
            self.fingers[idx],
            self.tail[idx],
            self.legs[idx],
            self.head_pitch[idx],
            self.pitch[idx],
        )

    def resample(self, times: np.ndarray, at: np.ndarray) -> Drive:
        """Linear interpolation from instants ``times`` to ``at``."""

        def f(a: np.ndarray) -> np.ndarray:
            if a.ndim == 1:
                return np.interp(at, times, a)
            return np.column_stack([np.interp(at, times, a[:, k]) for k in range(a.shape[1])])

        return Drive(
            f(self.angles),
            f(self.fingers),
            f(self.tail),
            f(self.legs),
            f(self.head_pitch),
            f(self.pitch),
        )


def rest_drive() -> Drive:
    """The rest pose: wings straight out, fingers spread, tail fanned, legs down, head level."""
    one = np.ones(1)
    return Drive(np.zeros((1, 6)), one, one, one, np.zeros(1), np.zeros(1))


def _segment_frames(angles: np.ndarray) -> tuple[np.ndarray, ...]:
    """Span e, normal n, chord c (n, 3) of the secondaries and of the primaries (the formulas of
    ``core.geometry.segment_frame``)."""
    out = []
    for b, z in ((angles[:, 0], angles[:, 2]), (angles[:, 1], angles[:, 3])):
        sb, cb, sz, cz = np.sin(b), np.cos(b), np.sin(z), np.cos(z)
        e = np.stack([-sz, cz * sb, cz * cb], -1)
        n = np.stack([np.zeros_like(b), cb, -sb], -1)
        c = np.stack([cz, sz * sb, sz * cb], -1)
        out += [e, n, c]
    return tuple(out)


def _twisted(e: np.ndarray, n: np.ndarray, c: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Bone frame on a wing segment: y along the span e, x along the twisted chord, z down the
    twisted normal (x = y x z)."""
    ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]
    c_t = c * ct + n * st
    n_t = n * ct - c * st
    return np.stack([c_t, e, -n_t], axis=-1)


def _rigid(rot: np.ndarray, pos: np.ndarray) -> np.ndarray:
    m = np.zeros((*rot.shape[:-2], 4, 4))
    m[..., :3, :3], m[..., :3, 3], m[..., 3, 3] = rot, pos, 1.0
    return m


def pose(scn: Scenario, drive: Drive) -> np.ndarray:
    """Body-frame transforms (n, n_joints, 4, 4) of every joint of ``skeleton(scn)`` at each
    instant of ``drive``: joint-local coordinates to body-frame coordinates (m)."""
    lay = layout(scn)
    skel = skeleton(scn)
    names = skel.names
    n = len(drive)
    out = np.zeros((n, len(names), 4, 4))
    up, fwd = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    lateral = np.array([0.0, 0.0, 1.0])

    def put(name: str, rot: np.ndarray, pos: np.ndarray) -> None:
        out[:, names.index(name)] = _rigid(
            np.broadcast_to(rot, (n, 3, 3)), np.broadcast_to(pos, (n, 3))
        )

    put("body", bone_frame(fwd, up), np.zeros(3))
    put("chest", bone_frame(lay.neck_base - lay.chest, up), lay.chest)
    # Head held steady: the neck and head turn about the lateral axis by the head pitch.
    neck_rest = bone_frame(lay.head - lay.neck_base, up)
    head_rest = bone_frame(fwd, up)
    r_neck = _rot(lateral, NECK_SHARE * drive.head_pitch)
    r_head = _rot(lateral, drive.head_pitch)
    out[:, names.index("neck")] = _rigid(r_neck @ neck_rest, np.broadcast_to(lay.neck_base, (n, 3)))
    head_pos = lay.neck_base + np.einsum("nab,b->na", r_neck, lay.head - lay.neck_base)
    out[:, names.index("head")] = _rigid(r_head @ head_rest, head_pos)

    # Wings from the core's pose.
    es, ns, cs, ep, np_, cp = _segment_frames(drive.angles)
    th_s, th_p = drive.angles[:, 4], drive.angles[:, 5]
    _, shoulder = K.wing_stations(scn.bird, scn.wing)
    wrist = shoulder + lay.span_s * es
    right = {
        "shoulder": (_twisted(es, ns, cs, 0 * th_s), np.broadcast_to(shoulder, (n, 3))),
        "elbow": (
            _twisted(es, ns, cs, th_s * lay.r_elbow / lay.span_s),
            shoulder + lay.r_elbow * es,
        ),
        "wrist": (_twisted(ep, np_, cp, th_s), wrist),
        "hand": (
            _twisted(ep, np_, cp, th_s + th_p * lay.r_hand / lay.span_p),
            wrist + lay.r_hand * ep,
        ),
    }
    hand_rot = right["hand"][0]
    base = wrist + lay.r_fingers * ep
    spread = FINGERS_CLOSED + (1 - FINGERS_CLOSED) * drive.fingers
    fingers = []
    for k, name in enumerate(_finger_names(scn, "R")):
        # Turned back (toward -x_bone, the trailing edge) about the bone's z (the wing normal).
        ang = lay.finger_angles[k] * spread
        turn = _rot(np.array([0.0, 0.0, 1.0]), ang)
        fingers.append((name, hand_rot @ turn, base))
    for side in ("R", "L"):
        for key, (rot, pos) in right.items():
            m = _rigid(rot, pos)
            out[:, names.index(f"wing.{side}.{key}")] = m if side == "R" else MIRROR @ m @ MIRROR
        for name, rot, pos in fingers:
            m = _rigid(rot, pos)
            j = names.index(name if side == "R" else name.replace("wing.R.", "wing.L."))
            out[:, j] = m if side == "R" else MIRROR @ m @ MIRROR

    # Tail and rectrices: the fan opens about the tail bone's z (the tail's up direction).
    # With the legs lowered and the body pitched up, the tail rises about its root toward the
    # horizon (it clears the ground the feet touch).
    lift = drive.legs * np.clip(drive.pitch - TAIL_FREE, 0.0, TAIL_LIFT_MAX)
    r_lift = _rot(lateral, -lift)
    tail_rot = r_lift @ bone_frame(lay.tail_base - lay.tail_root, up)
    tail_base = lay.tail_root + np.einsum("nab,b->na", r_lift, lay.tail_base - lay.tail_root)
    out[:, names.index("tail")] = _rigid(tail_rot, np.broadcast_to(lay.tail_root, (n, 3)))
    ap = scn.appearance
    half = ap.rectrices // 2
    closed = ap.tail_closed
    fan = closed + (lay.tail_fan - closed) * drive.tail  # outer to outer (n,)
    for k in range(1, half + 1):
        frac = (k - 0.5) / (half - 0.5) if half > 1 else 1.0  # centre pair ~0, outer pair 1
        ang = 0.5 * fan * frac
        # Right rectrices turn toward +z: about the tail bone's local z (up), a positive angle
        # takes the backward-pointing bone toward +z (its local x is -z).
        r = tail_rot @ _rot(np.array([0.0, 0.0, 1.0]), ang)
        m = _rigid(r, tail_base)
        out[:, names.index(f"tail.R.{k:02d}")] = m
        out[:, names.index(f"tail.L.{k:02d}")] = MIRROR @ m @ MIRROR

    # Legs: lowered (rest) or tucked back along the belly.
    legs = drive.legs[:, None]
    d = _unit((1 - legs) * _unit(np.array(LEG_TUCKED_DIR)) + legs * _unit(np.array(LEG_DOWN_DIR)))
    # Lowered, the legs swing forward as the body pitches up (core.feet.swing: the feet the
    # flight touches down on).
    r_swing = _rot(lateral, -drive.legs * feet.swing(drive.pitch))
    leg_rot = r_swing @ bone_frame(d, np.broadcast_to(fwd, (n, 3)))
    ankle = lay.hip + np.einsum(
        "nab,nb->na", r_swing, scn.appearance.leg_length * feet.ANKLE_AT * d
    )
    # Toes forward when lowered, pointing back (folded) when tucked.
    toe_dir = _unit((1 - legs) * _unit(np.array([-1.0, 0.2, 0.0])) + legs * fwd)
    foot_rot = r_swing @ bone_frame(toe_dir, np.broadcast_to(up, (n, 3)))
    for side in ("R", "L"):
        ml = _rigid(leg_rot, np.broadcast_to(lay.hip, (n, 3)))
        mf = _rigid(foot_rot, ankle)
        if side == "L":
            ml, mf = MIRROR @ ml @ MIRROR, MIRROR @ mf @ MIRROR
        out[:, names.index(f"leg.{side}")] = ml
        out[:, names.index(f"foot.{side}")] = mf
    return out


def rest_pose(scn: Scenario) -> np.ndarray:
    """(n_joints, 4, 4) body-frame joint transforms of the rest (bind) pose."""
    return pose(scn, rest_drive())[0]


def local(parents: tuple[int, ...], body: np.ndarray) -> np.ndarray:
    """Parent-relative transforms (..., n_joints, 4, 4) from body-frame ones (the root's own);
    the transforms are rigid, so a parent's inverse is its transpose."""
    out = body.copy()
    p = np.array([max(q, 0) for q in parents])
    child = np.array([q >= 0 for q in parents])
    par = body[..., p, :, :]
    rot_t = np.swapaxes(par[..., :3, :3], -1, -2)
    rel = body[..., :3, 3] - par[..., :3, 3]
    loc_r = rot_t @ body[..., :, :3, :3]
    loc_t = np.einsum("...jab,...jb->...ja", rot_t, rel)
    new = np.zeros_like(body)
    new[..., :3, :3], new[..., :3, 3], new[..., 3, 3] = loc_r, loc_t, 1.0
    return np.where(child[:, None, None], new, out)


# --- what drives the rig through a flight -------------------------------------------------


def _smooth(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10 + u * (-15 + 6 * u))


def mode_weight(scn: Scenario, t: np.ndarray, mode: str) -> np.ndarray:
    """How much the bird is in phase ``mode`` at times ``t`` (0..1), blended like the core blends
    the phases (smootherstep over each phase's blend time)."""
    w = np.zeros_like(t, dtype=float)
    prev = 0.0
    for ph in scn.phases:
        target = 1.0 if ph.mode == mode else 0.0
        u = (t - ph.start) / ph.blend if ph.blend > 0 else (t >= ph.start).astype(float)
        s = _smooth(u)
        w = np.where(t >= ph.start, prev + (target - prev) * s, w)
        prev = target
    return w


def finger_spread(flap: np.ndarray, dbeta: np.ndarray, scn: Scenario) -> np.ndarray:
    """Fingers spread in a glide (flap weight 0), half spread on the downstroke and closed while
    the wing rises (``dbeta`` > 0: dihedral of the secondaries increasing)."""
    bt = scn.beat
    rate = max(bt.flap_amplitude_secondaries * 2 * math.pi * bt.frequency, 1e-9)
    up = _smooth(dbeta / (0.1 * rate))
    return (1 - flap) + flap * 0.55 * (1 - up)


def tail_fan(scn: Scenario, airspeed: np.ndarray) -> np.ndarray:
    ap = scn.appearance
    return _smooth(
        (ap.tail_closed_speed - airspeed) / (ap.tail_closed_speed - ap.tail_spread_speed)
    )


def flight_drive(flight: Flight) -> Drive:
    """The drive at every recorded step of ``flight`` (a ``core.flight.Flight``)."""
    scn = flight.scenario
    t = flight.t
    angles = np.column_stack([flight.diag(K.D_BS + k) for k in range(6)])
    flap = np.clip(flight.diag(K.D_FLAP), 0.0, 1.0)
    dbeta = np.gradient(angles[:, 0], t) if len(t) > 1 else np.zeros(len(t))
    dive = mode_weight(scn, t, "dive")
    land = mode_weight(scn, t, "land")
    fingers = finger_spread(flap, dbeta, scn) * (1 - dive)
    tail = np.maximum(tail_fan(scn, flight.diag(K.D_AIRSPEED)), land) * (1 - dive)
    head = np.clip(flight.climb_angle - flight.body_angle, -HEAD_PITCH_LIMIT, HEAD_PITCH_LIMIT)
    legs = legs_lowered(flight, land)
    return Drive(angles, fingers, tail, legs, head, flight.body_angle.copy())


def drawn(flight: Flight) -> Flight:
    """``flight`` as it is drawn: one that ended on the ground or its perch ends at the instant
    its lowest toe touched it (``core.landing.touchdown_of``), its last record row (the first
    one step past the surface) replaced by the row interpolated to that instant, so that the
    drawn feet stand on the surface at the end; any other flight as it is."""
    td = touchdown_of(flight.scenario, flight.rec, flight.end)
    if td is None:
        return flight
    t0, t1 = float(flight.t[-2]), float(flight.t[-1])
    u = 1.0 if t1 == t0 else min(max((td.time - t0) / (t1 - t0), 0.0), 1.0)
    rec = flight.rec.copy()
    rec[-1] = (1 - u) * flight.rec[-2] + u * flight.rec[-1]
    if flight.sixdof:  # the blended attitude quaternion, normalised
        col = K.N_REC - K.N_STATE
        q = rec[-1, [col + s for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]]
        rec[-1, [col + s for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]] = q / np.linalg.norm(q)
    return dataclasses.replace(flight, rec=rec)


def legs_lowered(flight: Flight, land: np.ndarray) -> np.ndarray:
    """How far the legs are lowered at each step (0 tucked, 1 lowered): as the ``land`` phase
    weight ``land``, and in the last LEGS_LEAD s before a touchdown on the ground or the perch
    (the feet meet it: ``core.feet``) whatever the phase."""
    if touchdown_of(flight.scenario, flight.rec, flight.end) is None or len(flight.t) == 0:
        return land
    t = flight.t
    ramp = _smooth((t - (t[-1] - LEGS_LEAD)) / LEGS_BLEND)
    return np.maximum(land, ramp)


def flap_cycle_drive(scn: Scenario, frames: int) -> Drive:
    """One wing beat of the scenario's flapping (the core's ``beat_angles``, no phase blending),
    sampled at ``frames`` + 1 instants from phase 0 to phase 1 (the last equals the first)."""
    from ..core.kinematics import beat_angles

    km = packing.pack(scn)
    period = 1.0 / scn.beat.frequency
    angles = np.zeros((frames + 1, 6))
    rates = np.zeros(frames + 1)
    out = np.zeros(12)
    for k in range(frames + 1):
        beat_angles((k % frames) / frames * period, km.beat, km.beat[8], out)
        angles[k], rates[k] = out[:6], out[6]
    one = np.ones(frames + 1)
    cruise = tail_fan(scn, np.full(frames + 1, scn.initial.speed))
    return Drive(angles, finger_spread(one, rates, scn), cruise, 0 * one, 0 * one, 0 * one)


def glide_pose(scn: Scenario) -> np.ndarray:
    """The six held wing angles of the scenario's first glide phase (the default glide pose if
    it has none)."""
    pose_ = next(
        (p.resolved_pose() for p in scn.phases if p.mode == "glide"), MODE_DEFAULTS["glide"][0]
    )
    return np.array(
        [
            pose_.dihedral_secondaries,
            pose_.dihedral_primaries,
            pose_.sweep_secondaries,
            pose_.sweep_primaries,
            pose_.twist_secondaries,
            pose_.twist_primaries,
        ]
    )


def glide_drive(scn: Scenario, frames: int) -> Drive:
    """The glide held for ``frames`` + 1 instants: fingers spread, tail half fanned, legs up."""
    one = np.ones(frames + 1)
    return Drive(
        np.tile(glide_pose(scn), (frames + 1, 1)), one, 0.5 * one, 0 * one, 0 * one, 0 * one
    )


# --- the body in the world, in three dimensions ----------------------------------------------


def attitudes(flight: Flight) -> np.ndarray:
    """(steps, 4) the record's attitude quaternions (w, x, y, z), body to world, of a 3-D
    flight."""
    return np.column_stack([flight.sixdof_slot(s) for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)])


def quaternion_matrices(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of unit quaternions (..., 4) in the order (w, x, y, z):
    the matrix R(q) with R(q) b = q b q*, the formula of ``core.kernel_sixdof.rotation``."""
    w, x, y, z = (q[..., k] for k in range(4))
    rows = (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def attitudes_at(flight: Flight, times: np.ndarray) -> np.ndarray:
    """(n, 4) attitude quaternions (w, x, y, z) of a 3-D flight at ``times`` (s from the
    start): between two recorded steps the normalised linear blend of their quaternions (the
    second's sign taken in the first's hemisphere), which is the record's quaternion at a
    recorded step and within O(angle^3) of the slerp between (the record's steps turn the body
    by a few hundredths of a radian)."""
    q = attitudes(flight)
    t_rec = flight.t - flight.t[0]
    times = np.asarray(times, dtype=float)
    if len(t_rec) == 1:
        return np.tile(q[0], (len(times), 1))
    i = np.clip(np.searchsorted(t_rec, times, side="right") - 1, 0, len(t_rec) - 2)
    u = np.clip((times - t_rec[i]) / (t_rec[i + 1] - t_rec[i]), 0.0, 1.0)[:, None]
    a, b = q[i], q[i + 1]
    b = np.where(np.einsum("nk,nk->n", a, b)[:, None] < 0, -b, b)
    out = np.where(u == 0.0, a, np.where(u == 1.0, b, (1 - u) * a + u * b))
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def body_to_world_3d(flight: Flight, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (n, 3, 3) and translations (n, 3) (m) taking body-frame points of a 3-D flight
    to the world frame at ``times`` (s from the start): p_world = R p_body + t, R the attitude
    (``attitudes_at``), t placing the cg, at (D_XCG, D_YCG, 0) in the body frame, on the path
    (X, Y, Z linearly interpolated between steps)."""
    t_rec = flight.t - flight.t[0]

    def f(a: np.ndarray) -> np.ndarray:
        return np.interp(times, t_rec, np.asarray(a, dtype=float))

    rot = quaternion_matrices(attitudes_at(flight, times))
    n = len(times)
    cg_body = np.column_stack([f(flight.diag(K.D_XCG)), f(flight.diag(K.D_YCG)), np.zeros(n)])
    cg_world = np.column_stack([f(flight.x), f(flight.y), f(flight.z)])
    return rot, cg_world - np.einsum("nab,nb->na", rot, cg_body)
