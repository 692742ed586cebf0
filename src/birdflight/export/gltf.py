"""A flight as a Blender-ready glTF 2.0 binary (.glb): the skinned, feathered, textured bird on
its rig, three animations, and the targets as markers.

Axes.  glTF is right-handed with +Y up and an asset's front facing +Z.  The project's world
frame (X horizontal along the flight, Y up, z lateral toward the right wing of a bird flying
toward +X) maps to glTF by a rotation of -90 deg about the vertical::

    x_gltf = -z      y_gltf = Y      z_gltf = X          (WORLD_TO_GLTF, det +1)

so a bird flying toward +X faces glTF +Z, with its right wing toward glTF -X, as glTF asks of an
asset.  Blender's importer turns glTF (x, y, z) into Blender (x, -z, y): there the bird faces
-Y (Blender's front view), up is +Z, its left wing is on +X and its right wing on -X, so
``.L``/``.R`` bones sit where Blender's X-mirror tools expect them.  Unit: metres.

Nodes: ``bird`` (the skinned mesh, at the scene root as glTF asks), ``bird.rig`` (the root of
the skeleton, not itself a joint: Blender's importer makes it the armature object; it carries
the flight's world motion: ``mesh.body_to_world_at``, the cg on the path and the body pitched
by its body angle, or for a flight in 3-D (``simulation.dynamics = "6dof"``) the cg at
(X, Y, Z) and the body turned by the record's attitude quaternion, ``rig.body_to_world_3d``), the joints of ``rig.skeleton`` under it (``body`` first, at rest in
every animation), ``target.P1`` ... (the markers, outside the rig).  Every joint's translation
is its rest translation (a chain child sits at (0, L, 0) of its parent, along the parent's
bone); animations rotate joints and move only the rig node.

Animations (all LINEAR, keys at whole frames of the frame rate chosen at export, 24, 25, 30 or
50 fps; ``frame_rate_fps`` and ``animations`` in the scene's extras):

    flight       the whole flight: rig node moving along the path, wings from the core
    flap_cycle   one wing beat in place, its last key equal to its first (loops); the beat is
                 timed to a whole number of frames, round(fps / frequency), so it plays at
                 that many frames per beat
    glide        the scenario's glide pose held in place for one second (loops)

Material: one, ``plumage``: base colour from the colour atlas (sRGB PNG, ``appearance``), the
feathers' relief from a normal map (PNG), double-sided (feathers are single sheets), not metallic.

Targets (``scn.target_points``, world (X, Y, Z)) are nodes ``target.P1``, ``target.P2``, ...
carrying a small sphere.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib as g

from ..core.flight import Flight
from ..core.params import Scenario
from . import appearance as A
from . import mesh as M
from . import rig as R

WORLD_TO_GLTF = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
TARGET_MARKER_RADIUS = 0.25  # m
ANIMATION_NAME = "flight"
ANIMATIONS = ("flight", "flap_cycle", "glide")
#: The animations of the studio's bird (``build(textures=False)``): the page plays the flight.
VIEWER_ANIMATIONS = ("flight",)
RIG_NAME = "bird.rig"
FRAME_RATES = (24, 25, 30, 50)
DEFAULT_FPS = 50
GLIDE_SECONDS = 1

#: The targets' yellow of the video and the studio (#ffd400, sRGB) as glTF's linear factor.
_TARGET_COLOUR = (1.0, ((212 / 255 + 0.055) / 1.055) ** 2.4, 0.0, 1.0)

_FLOAT, _UBYTE, _USHORT, _UINT = 5126, 5121, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
_LINEAR, _LINEAR_MIPMAP_LINEAR, _CLAMP = 9729, 9987, 33071


def rotation_to_quaternion(rot: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w), the glTF order, of rotation matrices.

    Parameters
    ----------
    rot : (..., 3, 3) proper rotation matrices.

    Returns
    -------
    (..., 4) float; of the two signs the one with w >= 0 unless the largest component is
    another (Shepherd's method, picking the best-conditioned of four formulas).
    """
    r = np.asarray(rot, dtype=float)
    r00, r11, r22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    cand = np.stack(
        [1 + r00 + r11 + r22, 1 + r00 - r11 - r22, 1 - r00 + r11 - r22, 1 - r00 - r11 + r22]
    )
    k = np.argmax(cand, axis=0)
    s = 2.0 * np.sqrt(np.maximum(np.take_along_axis(cand, k[None], 0)[0], 1e-300))
    a, b = r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0]
    c = r[..., 1, 0] - r[..., 0, 1]
    d, e = r[..., 0, 1] + r[..., 1, 0], r[..., 0, 2] + r[..., 2, 0]
    f = r[..., 1, 2] + r[..., 2, 1]
    q = np.select(
        [k[..., None] == i for i in range(4)],
        [
            np.stack([a, b, c, s * s / 4], -1) / s[..., None],
            np.stack([s * s / 4, d, e, a], -1) / s[..., None],
            np.stack([d, s * s / 4, f, b], -1) / s[..., None],
            np.stack([e, f, s * s / 4, c], -1) / s[..., None],
        ],
    )
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def _continuous(q: np.ndarray) -> np.ndarray:
    """Flip signs along axis 0 so consecutive quaternions are in the same hemisphere (the
    shorter slerp between keyframes).

    Key i keeps its sign when its dot product with key i-1 (as already flipped) is >= 0: the
    sign of key i is the running product of the signs of the raw dot products, restarting at
    +1 after an exact 0 (one vectorised pass instead of a loop over the keys)."""
    q = np.array(q, dtype=float)
    if len(q) < 2:
        return q
    d = np.einsum("n...k,n...k->n...", q[1:], q[:-1])
    if np.any(d == 0):  # a restart: the plain loop (never seen with real poses)
        for i in range(1, len(q)):
            flip = np.einsum("...k,...k->...", q[i], q[i - 1]) < 0
            q[i][flip] *= -1
        return q
    sign = np.cumprod(np.where(d < 0, -1.0, 1.0), axis=0)
    q[1:] *= sign[..., None]
    return q


class _Writer:
    """Accumulates the binary buffer, its views and accessors."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list[g.BufferView] = []
        self.accessors: list[g.Accessor] = []

    def add(
        self, data: np.ndarray, component: int, target: int | None = None, bounds: bool = False
    ) -> int:
        arr = np.ascontiguousarray(data)
        width = 1 if arr.ndim == 1 else int(np.prod(arr.shape[1:]))
        self.blob.extend(b"\0" * (-len(self.blob) % 4))
        self.views.append(
            g.BufferView(buffer=0, byteOffset=len(self.blob), byteLength=arr.nbytes, target=target)
        )
        self.blob.extend(arr.tobytes())
        flat = arr.reshape(len(arr), width)
        acc = g.Accessor(
            bufferView=len(self.views) - 1,
            componentType=component,
            count=len(arr),
            type=_TYPES[width],
        )
        if bounds:
            acc.min = [float(v) for v in flat.min(axis=0)]
            acc.max = [float(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _add_bytes(w: _Writer, data: bytes) -> int:
    """A buffer view holding ``data`` (an image); returns its index."""
    w.blob.extend(b"\0" * (-len(w.blob) % 4))
    w.views.append(g.BufferView(buffer=0, byteOffset=len(w.blob), byteLength=len(data)))
    w.blob.extend(data)
    return len(w.views) - 1


def _material(name: str, colour: tuple[float, ...], emissive: bool = False) -> g.Material:
    return g.Material(
        name=name,
        pbrMetallicRoughness=g.PbrMetallicRoughness(
            baseColorFactor=list(colour), metallicFactor=0.0, roughnessFactor=0.85
        ),
        emissiveFactor=[0.6 * c for c in colour[:3]] if emissive else None,
    )


def _marker(w: _Writer, material: int) -> g.Mesh:
    """The target marker: a small sphere."""
    r = TARGET_MARKER_RADIUS
    sv, sf = M.octant_ellipsoid((0.0, 0.0, 0.0), r, r, r, r, r, rings=8, around=12)
    sphere = g.Primitive(
        attributes=g.Attributes(
            POSITION=w.add(sv.astype(np.float32), _FLOAT, _ARRAY_BUFFER, bounds=True),
            NORMAL=w.add(M.vertex_normals(sv, sf).astype(np.float32), _FLOAT, _ARRAY_BUFFER),
        ),
        indices=w.add(sf.reshape(-1).astype(np.uint16), _USHORT, _ELEMENT_ARRAY_BUFFER),
        material=material,
    )
    return g.Mesh(name="target", primitives=[sphere])


def _frames(seconds: float, fps: int) -> int:
    """Last whole frame at or before ``seconds``."""
    return int(math.floor(seconds * fps + 1e-6))


def animation_frames(flight: Flight, fps: int) -> dict[str, int]:
    """Frame count (last key's frame) of each animation at ``fps``."""
    scn = flight.scenario
    return {
        "flight": _frames(float(R.drawn(flight).t[-1] - flight.t[0]), fps),
        "flap_cycle": max(2, round(fps / scn.beat.frequency)),
        "glide": GLIDE_SECONDS * fps,
    }


def _flight_clip(flight: Flight, fps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The whole flight resampled at the frames of ``fps``: key times (s), rig-node transforms
    (n, 4, 4) in glTF axes, joints' body-frame transforms (n, J, 4, 4).  A flight that ended on
    the ground or its perch ends at its touchdown, the feet on the surface (``rig.drawn``)."""
    flight = R.drawn(flight)
    n = animation_frames(flight, fps)["flight"]
    times = np.arange(n + 1) / fps
    drive = M.flight_drive(flight).resample(flight.t - flight.t[0], times)
    rot, t = M.body_to_world_at(flight, times)
    rig = np.tile(np.eye(4), (n + 1, 1, 1))
    rig[:, :3, :3] = WORLD_TO_GLTF @ rot @ WORLD_TO_GLTF.T  # the body's turn, in glTF axes
    rig[:, :3, 3] = t @ WORLD_TO_GLTF.T
    return times, rig, R.pose(flight.scenario, drive)


def _clips(
    flight: Flight, fps: int, kept: tuple[str, ...] = ANIMATIONS
) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """Per animation of ``kept`` (in ``ANIMATIONS`` order): name, key times (s), rig-node
    transforms (n, 4, 4) in glTF axes, joints' body-frame transforms (n, J, 4, 4)."""
    scn = flight.scenario
    frames = animation_frames(flight, fps)
    out = [("flight", *_flight_clip(flight, fps))] if "flight" in kept else []
    # In place: the rig node at rest (the bird at the origin facing glTF +Z).
    still = np.eye(4)
    for name, make in (
        ("flap_cycle", lambda: R.flap_cycle_drive(scn, frames["flap_cycle"])),
        ("glide", lambda: R.glide_drive(scn, 1)),
    ):
        if name not in kept:
            continue
        drive = make()
        k = len(drive)
        times = np.arange(k) / fps if name == "flap_cycle" else np.array([0.0, GLIDE_SECONDS])
        out.append((name, times, np.tile(still, (k, 1, 1)), R.pose(scn, drive)))
    return out


@dataclass(frozen=True)
class Tracks:
    """One animation's keys as the .glb stores them (float32, glTF axes): the rig node's
    translation (n, 3) and rotation (n, 4, quaternions x y z w), each joint's parent-relative
    rotation (n, J, 4, joints in ``rig.skeleton`` order), at ``times`` (n,) s."""

    times: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    joints: np.ndarray


def _tracks(
    parents: tuple[int, ...],
    rest_local: np.ndarray,
    times: np.ndarray,
    rig: np.ndarray,
    body: np.ndarray,
    name: str,
) -> Tracks:
    local = _gltf_local(parents, body)
    drift = np.abs(local[:, :, :3, 3] - rest_local[None, :, :3, 3]).max()
    if drift > 1e-6:  # the rig's design: joints only turn (a bug if not)
        raise RuntimeError(f"{name}: a joint's translation moves by {drift:.3g} m")
    f32 = np.float32
    return Tracks(
        times=times.astype(f32),
        translation=rig[:, :3, 3].astype(f32),
        rotation=_continuous(rotation_to_quaternion(rig[:, :3, :3])).astype(f32),
        joints=_continuous(rotation_to_quaternion(local[:, :, :3, :3])).astype(f32),
    )


def flight_tracks(flight: Flight, fps: int = DEFAULT_FPS) -> Tracks:
    """The keys of the .glb's ``flight`` animation (``build`` writes these same arrays): what
    the studio animates a loaded bird with when only the flight changed."""
    if fps not in FRAME_RATES:
        raise ValueError(f"frame rate {fps!r} fps: allowed {', '.join(map(str, FRAME_RATES))} fps")
    scn = flight.scenario
    skel = R.skeleton(scn)
    rest_local = _gltf_local(skel.parents, R.rest_pose(scn))
    return _tracks(skel.parents, rest_local, *_flight_clip(flight, fps), "flight")


#: Fields of the bird and its appearance that nothing drawn reads: the masses, the tail's
#: aerodynamics and the speeds at which the tail spreads (they move the flight and its
#: animation, which ``flight_tracks`` carries, not the mesh, skeleton, rest pose, skin or
#: textures; tests/test_gltf.py perturbs each and compares the model and textures bit for bit).
NOT_DRAWN: dict[str, tuple[str, ...]] = {
    "bird": ("mass", "wing_mass_fraction", "head_mass_fraction"),
    "bird.tail": ("incidence", "profile_drag", "max_angle", "downwash_gradient"),
    "appearance": ("tail_spread_speed", "tail_closed_speed"),
}


def drawn(scn: Scenario) -> dict[str, Any]:
    """The bird, its wing and its appearance (the models' fields, SI) without ``NOT_DRAWN``:
    what a .glb's mesh, skeleton, rest pose, skin and textures are built from."""
    data: dict[str, Any] = {
        name: getattr(scn, name).model_dump(mode="json") for name in ("bird", "wing", "appearance")
    }
    for where, fields in NOT_DRAWN.items():
        node = data
        for part in where.split("."):
            node = node[part]
        for f in fields:
            node.pop(f)
    return data


def geometry_key(scn: Scenario) -> str:
    """What a .glb's mesh, skeleton, rest pose, skin and textures depend on (``drawn``: the
    bird, its wing and its appearance but the masses and the tail's aerodynamics;
    ``mesh.model``, ``rig.skeleton``, ``rig.rest_pose``, ``appearance.textures``), hashed: two
    flights with one key differ only in their animations and target markers.  A mass edit
    keeps the key: the studio re-animates the bird it holds."""
    text = json.dumps(drawn(scn), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _gltf_local(parents: tuple[int, ...], body: np.ndarray) -> np.ndarray:
    """Parent-relative joint transforms (..., J, 4, 4) of body-frame ones, the root joint's
    relative to the rig node (glTF axes)."""
    local = R.local(parents, body)
    axes = np.eye(4)
    axes[:3, :3] = WORLD_TO_GLTF
    local[..., 0, :, :] = axes @ local[..., 0, :, :]
    return local


#: The two images of a .glb built without its textures (``build(textures=False)``): one pixel
#: each, a mid grey and the flat normal (0, 0, 1).
PLACEHOLDER_PNGS = (
    A.png(np.full((1, 1, 3), 0.5)),
    A.png(np.array([[[0.5, 0.5, 1.0]]])),
)


def build(flight: Flight, fps: int = DEFAULT_FPS, textures: bool = True) -> g.GLTF2:
    """The glTF document of ``flight`` (binary blob attached), keys at whole frames of ``fps``
    (one of ``FRAME_RATES``); ``write`` saves it.

    ``textures=False``: the studio's bird (``bird.glb``), the same document with one-pixel
    images (``PLACEHOLDER_PNGS``) in place of the colour atlas and the normal map, for a viewer
    that holds the textures of the same ``appearance.texture_key`` (the studio, after an edit
    of the bird's shape alone); the scene's extras name the key (``texture_key``) either way.
    It carries the ``flight`` animation alone, the one that viewer plays (``VIEWER_ANIMATIONS``):
    the flap cycle and the glide are for animators, in the textured file."""
    if fps not in FRAME_RATES:
        raise ValueError(f"frame rate {fps!r} fps: allowed {', '.join(map(str, FRAME_RATES))} fps")
    scn = flight.scenario
    model = M.model(scn)
    skel = model.skeleton
    n_joints = len(skel.names)
    w = _Writer()

    # Textures: colour atlas (sRGB) and normal map.
    colour_png, normal_png = A.textures(scn) if textures else PLACEHOLDER_PNGS
    images = [
        g.Image(name="plumage", mimeType="image/png", bufferView=_add_bytes(w, colour_png)),
        g.Image(name="plumage.normal", mimeType="image/png", bufferView=_add_bytes(w, normal_png)),
    ]
    samplers_tex = [
        g.Sampler(magFilter=_LINEAR, minFilter=_LINEAR_MIPMAP_LINEAR, wrapS=_CLAMP, wrapT=_CLAMP)
    ]
    texture_list = [g.Texture(sampler=0, source=0), g.Texture(sampler=0, source=1)]
    plumage = g.Material(
        name="plumage",
        pbrMetallicRoughness=g.PbrMetallicRoughness(
            baseColorTexture=g.TextureInfo(index=0),
            metallicFactor=0.0,
            roughnessFactor=0.8,
        ),
        normalTexture=g.NormalMaterialTexture(index=1, scale=1.0),
        doubleSided=True,
    )

    # Skinned bird in the bind (rest) pose, glTF axes.
    v_body, faces = model.vertices, model.faces
    normals = M.vertex_normals(v_body, faces)
    tangents = M.vertex_tangents(v_body, normals, model.uv, faces)
    tangents[:, :3] = tangents[:, :3] @ WORLD_TO_GLTF.T  # a rotation keeps the handedness
    bind_root = np.eye(4)
    bind_root[:3, :3] = WORLD_TO_GLTF
    inverse_bind = np.linalg.inv(bind_root @ model.rest)
    attributes = g.Attributes(
        POSITION=w.add(
            (v_body @ WORLD_TO_GLTF.T).astype(np.float32), _FLOAT, _ARRAY_BUFFER, bounds=True
        ),
        NORMAL=w.add((normals @ WORLD_TO_GLTF.T).astype(np.float32), _FLOAT, _ARRAY_BUFFER),
        TANGENT=w.add(tangents.astype(np.float32), _FLOAT, _ARRAY_BUFFER),
        TEXCOORD_0=w.add(model.uv.astype(np.float32), _FLOAT, _ARRAY_BUFFER),
        JOINTS_0=w.add(model.joints.astype(np.uint8), _UBYTE, _ARRAY_BUFFER),
        WEIGHTS_0=w.add(model.weights.astype(np.float32), _FLOAT, _ARRAY_BUFFER),
    )
    index_type, index_component = (
        (np.uint16, _USHORT) if len(v_body) < 65535 else (np.uint32, _UINT)
    )
    primitive = g.Primitive(
        attributes=attributes,
        indices=w.add(faces.reshape(-1).astype(index_type), index_component, _ELEMENT_ARRAY_BUFFER),
        material=0,
    )
    ibm = w.add(np.transpose(inverse_bind, (0, 2, 1)).astype(np.float32), _FLOAT)  # column-major

    # Nodes: 0 the skinned mesh, 1 the rig (the skeleton's root node, moved by the flight), then
    # the joints (parents first), then the markers.
    # The rig node is the identity at rest (Blender's importer reads the inverse bind matrices
    # as armature space); the body-to-glTF axes turn is the root joint's.
    first_joint = 2
    rest_local = _gltf_local(skel.parents, model.rest)
    nodes = [
        g.Node(name="bird", mesh=0, skin=0),
        g.Node(name=RIG_NAME, children=[first_joint]),
    ]
    for j, name in enumerate(skel.names):
        nodes.append(
            g.Node(
                name=name,
                translation=[float(x) for x in rest_local[j, :3, 3]],
                rotation=[float(x) for x in rotation_to_quaternion(rest_local[j, :3, :3])],
                children=[first_joint + c for c, p in enumerate(skel.parents) if p == j],
            )
        )
    meshes = [g.Mesh(name="bird", primitives=[primitive])]
    materials = [plumage]
    if scn.targets:  # only then: an unused mesh would be reported by the validator
        meshes.append(_marker(w, len(materials)))
        materials.append(_material("target", _TARGET_COLOUR, emissive=True))
    markers = []
    for k, (x, y, z) in enumerate(scn.target_points):
        markers.append(len(nodes))
        pos = WORLD_TO_GLTF @ np.array([x, y, z])
        nodes.append(g.Node(name=f"target.P{k + 1}", mesh=1, translation=[float(c) for c in pos]))

    animations = []
    kept = ANIMATIONS if textures else VIEWER_ANIMATIONS
    for name, times, rig, body in _clips(flight, fps, kept):
        tr = _tracks(skel.parents, rest_local, times, rig, body, name)
        t_acc = w.add(tr.times, _FLOAT, bounds=True)
        samplers, channels = [], []
        tracks = [
            (1, "translation", tr.translation),
            (1, "rotation", tr.rotation),
            *((first_joint + j, "rotation", tr.joints[:, j]) for j in range(n_joints)),
        ]
        for node, path, values in tracks:
            samplers.append(
                g.AnimationSampler(
                    input=t_acc,
                    output=w.add(values, _FLOAT),
                    interpolation="LINEAR",
                )
            )
            channels.append(
                g.AnimationChannel(
                    sampler=len(samplers) - 1,
                    target=g.AnimationChannelTarget(node=node, path=path),
                )
            )
        animations.append(g.Animation(name=name, samplers=samplers, channels=channels))

    frames = animation_frames(flight, fps)
    doc = g.GLTF2(
        asset=g.Asset(version="2.0", generator="birdflight"),
        scene=0,
        scenes=[
            g.Scene(
                name=scn.name,
                nodes=[0, 1, *markers],
                extras={
                    "scenario": scn.name,
                    "frame_rate_fps": fps,
                    "animations": {
                        k: v
                        for k, v in {
                            "flight": {"frames": frames["flight"], "loop": False},
                            "flap_cycle": {
                                "frames": frames["flap_cycle"],
                                "loop": True,
                                "beat_frequency_hz": scn.beat.frequency,
                                "played_frequency_hz": fps / frames["flap_cycle"],
                            },
                            "glide": {"frames": frames["glide"], "loop": True},
                        }.items()
                        if k in kept
                    },
                    "axes": "x_gltf = -z_world, y_gltf = Y_world (up), z_gltf = X_world; metres",
                    "texture_key": A.texture_key(scn),
                    "ground_m": scn.simulation.ground,
                    "textures": "painted" if textures else "placeholders",
                },
            )
        ],
        nodes=nodes,
        meshes=meshes,
        skins=[
            g.Skin(
                name="bird.skeleton",
                joints=list(range(first_joint, first_joint + n_joints)),
                inverseBindMatrices=ibm,
                skeleton=1,
            )
        ],
        animations=animations,
        materials=materials,
        textures=texture_list,
        images=images,
        samplers=samplers_tex,
        accessors=w.accessors,
        bufferViews=w.views,
        buffers=[g.Buffer(byteLength=len(w.blob))],
    )
    doc.set_binary_blob(bytes(w.blob))
    return doc


def write(path: str | Path, flight: Flight, fps: int = DEFAULT_FPS) -> None:
    """Write ``flight`` as a glTF 2.0 binary to ``path`` (any name: the format does not depend on
    the suffix, so a temporary ``.part`` file of ``atomic_path`` works)."""
    Path(path).write_bytes(b"".join(build(flight, fps).save_to_bytes()))
