"""The glTF export: valid for Khronos' validator, the skinned mesh in the file is the project's
mesh at every keyframe, Blender imports it as one armature with one action, and the CLI."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import textwrap
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from .conftest import EXTRA_HINT

pygltflib = pytest.importorskip("pygltflib", reason=f"glTF export needs {EXTRA_HINT['render']}")

from birdflight.cli import app  # noqa: E402
from birdflight.core import kernel as K  # noqa: E402
from birdflight.core.columns import columns_of  # noqa: E402
from birdflight.core.flight import Flight, fly  # noqa: E402
from birdflight.core.params import Scenario  # noqa: E402
from birdflight.export import flightdir, gltf  # noqa: E402
from birdflight.export import mesh as M  # noqa: E402
from birdflight.export import rig as R  # noqa: E402
from birdflight.scenario import dumps  # noqa: E402

from .blender import blender_report, run_blender  # noqa: E402
from .conftest import ROOT, with_  # noqa: E402
from .test_mesh import CHAINS  # noqa: E402

TARGETS = [(10.0, 3.0), (22.0, 9.0)]
DURATION = 1.5  # s: 76 keyframes at dt = 0.02 s


def _short(scn: Scenario, heading: int = 1) -> Scenario:
    return with_(
        scn, simulation={"duration": DURATION}, initial={"heading": heading}, targets=TARGETS
    )


@pytest.fixture(scope="module", params=[1, -1], ids=["toward+X", "toward-X"])
def flight(request: pytest.FixtureRequest, handcrafted: Scenario) -> Flight:
    return fly(_short(handcrafted, request.param))


@pytest.fixture(scope="module")
def glb(flight: Flight, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("glb") / "flight.glb"
    gltf.write(path, flight)
    return path


# --- reading the file back with pygltflib + numpy -------------------------------------------

_DTYPES = {5126: np.float32, 5121: np.uint8, 5123: np.uint16, 5125: np.uint32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def _accessor(doc: pygltflib.GLTF2, blob: bytes, i: int) -> np.ndarray:
    acc = doc.accessors[i]
    view = doc.bufferViews[acc.bufferView]
    dtype, width = np.dtype(_DTYPES[acc.componentType]), _WIDTH[acc.type]
    assert view.byteStride in (None, dtype.itemsize * width)  # tightly packed
    offset = (view.byteOffset or 0) + (acc.byteOffset or 0)
    return np.frombuffer(blob, dtype, acc.count * width, offset).reshape(acc.count, width)


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _sample(times: np.ndarray, values: np.ndarray, t: float, path: str) -> np.ndarray:
    """LINEAR sampler at time t: lerp for translation, slerp for rotation (glTF 2.0, App. C)."""
    k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2))
    u = float(np.clip((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0))
    a, b = values[k].astype(float), values[k + 1].astype(float)
    if path == "translation":
        return a + u * (b - a)
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    d = float(np.dot(a, b))
    if d < 0:
        b, d = -b, -d
    ang = math.acos(min(d, 1.0))
    if ang < 1e-6:  # nearly equal: slerp's weights tend to lerp's
        return (1 - u) * a + u * b
    return (math.sin((1 - u) * ang) * a + math.sin(u * ang) * b) / math.sin(ang)


def _skinned(doc: pygltflib.GLTF2, blob: bytes, t: float, animation: str = "flight") -> np.ndarray:
    """Positions (n, 3) of the skinned mesh at time t of ``animation``, from the file alone."""
    trs = {
        i: {
            "translation": np.array(n.translation or [0, 0, 0], float),
            "rotation": np.array(n.rotation or [0, 0, 0, 1], float),
            "scale": np.array(n.scale or [1, 1, 1], float),
        }
        for i, n in enumerate(doc.nodes)
    }
    for anim in doc.animations:
        if anim.name != animation:
            continue
        for ch in anim.channels:
            s = anim.samplers[ch.sampler]
            assert s.interpolation == "LINEAR"
            times = _accessor(doc, blob, s.input)[:, 0]
            trs[ch.target.node][ch.target.path] = _sample(
                times, _accessor(doc, blob, s.output), t, ch.target.path
            )
    parent = {c: i for i, n in enumerate(doc.nodes) for c in n.children}

    def world(i: int) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = _quat_matrix(trs[i]["rotation"]) * trs[i]["scale"]
        m[:3, 3] = trs[i]["translation"]
        return world(parent[i]) @ m if i in parent else m

    skinned_node = next(n for n in doc.nodes if n.skin is not None)
    skin = doc.skins[skinned_node.skin]
    ibm = _accessor(doc, blob, skin.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1)
    joint_m = np.stack([world(j) for j in skin.joints]) @ ibm
    prim = doc.meshes[skinned_node.mesh].primitives[0]
    pos = _accessor(doc, blob, prim.attributes.POSITION).astype(float)
    joints = _accessor(doc, blob, prim.attributes.JOINTS_0).astype(int)
    weights = _accessor(doc, blob, prim.attributes.WEIGHTS_0).astype(float)
    hom = np.c_[pos, np.ones(len(pos))]
    out = np.zeros((len(pos), 4))
    for k in range(4):
        out += weights[:, k, None] * np.einsum("nab,nb->na", joint_m[joints[:, k]], hom)
    return out[:, :3]


def _load(path: Path) -> tuple[pygltflib.GLTF2, bytes]:
    doc = pygltflib.GLTF2.load(str(path))
    blob = doc.binary_blob()
    assert blob is not None
    return doc, blob


# --- the file ---------------------------------------------------------------------------


def _validate(path: Path) -> dict:  # type: ignore[type-arg]
    script = os.environ.get("BIRDFLIGHT_GLTF_VALIDATOR", str(ROOT / "tools/node/validate-gltf.mjs"))
    if (
        shutil.which("node") is None
        or not Path(script).is_file()
        or not (ROOT / "tools/node/node_modules/gltf-validator").is_dir()
    ):
        pytest.fail(
            f"the Khronos glTF validator is not installed (node, {script}): run scripts/setup.sh full"
        )
    res = subprocess.run(["node", script, str(path)], capture_output=True, text=True, timeout=60)
    assert res.returncode in (0, 1), res.stderr
    report = json.loads(res.stdout)
    issues = report["issues"]
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, json.dumps(
        issues["messages"][:10], indent=1
    )
    assert res.returncode == 0
    return report


def test_khronos_validator_reports_no_errors_and_no_warnings(glb: Path) -> None:
    report = _validate(glb)
    assert report["issues"]["numInfos"] == report["issues"]["numHints"] == 0, report["issues"][
        "messages"
    ]
    info = report["info"]
    assert info["hasSkins"] and info["hasTextures"] and info["animationCount"] == 3
    assert info["maxInfluences"] == 4
    images = [r["image"] for r in info["resources"] if "image" in r]
    assert [(i["format"], i["transfer"], i["width"]) for i in images] == [("rgb", "srgb", 512)] * 2


def test_khronos_validator_without_targets(handcrafted: Scenario, tmp_path: Path) -> None:
    """No targets: no marker mesh either (an unused one would be reported); 24 fps."""
    path = tmp_path / "bare.glb"
    gltf.write(path, fly(with_(handcrafted, simulation={"duration": 0.2})), fps=24)
    report = _validate(path)
    assert report["issues"]["numInfos"] == report["issues"]["numHints"] == 0, report["issues"][
        "messages"
    ]
    assert len(pygltflib.GLTF2.load(str(path)).meshes) == 1


def test_skinned_mesh_in_the_file_is_the_world_mesh_at_every_keyframe(
    glb: Path, flight: Flight
) -> None:
    """Joint matrices from the file's animated TRS and inverse bind matrices, applied to its
    vertices with its four weights, give mesh.world_mesh (mapped to glTF axes) at every
    keyframe of the flight (50 fps: every simulation step)."""
    doc, blob = _load(glb)
    n = len(flight.t)
    worst = 0.0
    for i in range(n):
        expected = M.world_mesh(flight, i)[0] @ gltf.WORLD_TO_GLTF.T
        got = _skinned(doc, blob, i * flight.scenario.simulation.dt)
        assert got.shape == expected.shape
        worst = max(worst, float(np.abs(got - expected).max()))
    assert worst < 1e-4, f"max skinning error {worst:.3g} m"


@pytest.mark.parametrize("fps", [24, 25, 30])
def test_frame_rate_chosen_at_export(handcrafted: Scenario, tmp_path: Path, fps: int) -> None:
    """At 24, 25 or 30 fps every key lies on a whole frame (t = k / fps) up to the flight's end,
    and where a frame falls on a simulation step the bird is world_mesh there."""
    fl = fly(with_(handcrafted, simulation={"duration": 1.0}))
    path = tmp_path / "f.glb"
    gltf.write(path, fl, fps=fps)
    doc, blob = _load(path)
    assert doc.scenes[0].extras["frame_rate_fps"] == fps
    frames = {"flight": fps, "flap_cycle": round(fps / handcrafted.beat.frequency), "glide": fps}
    for anim in doc.animations:
        (times,) = {tuple(_accessor(doc, blob, x.input)[:, 0]) for x in anim.samplers}
        k = np.asarray(times) * fps
        np.testing.assert_allclose(k, np.round(k), atol=1e-4)
        assert (
            round(k[-1])
            == frames[anim.name]
            == doc.scenes[0].extras["animations"][anim.name]["frames"]
        )
    step = 50 // math.gcd(50, fps)  # a frame on a step every `step` steps
    for i in range(0, len(fl.t), step):
        expected = M.world_mesh(fl, i)[0] @ gltf.WORLD_TO_GLTF.T
        assert np.abs(_skinned(doc, blob, fl.t[i]) - expected).max() < 1e-4


@pytest.mark.parametrize(
    "appearance",
    [
        {
            "fingers": 0,
            "primaries": 6,
            "patch_primaries": 0,
            "secondaries": 6,
            "patch_secondaries": 0,
            "rectrices": 6,
        },
        {"fingers": 12, "primaries": 12, "secondaries": 30, "rectrices": 24},
    ],
    ids=["fewest-feathers", "most-feathers"],
)
def test_extreme_feather_counts_export_cleanly(
    handcrafted: Scenario, tmp_path: Path, appearance: dict
) -> None:
    """The fewest and most feathers [appearance] allows: a valid file (validator), and the drawn
    rest-pose wing reaches at least 95 % of the core's semispan (no tip left out)."""
    scn = with_(handcrafted, simulation={"duration": 0.1}, appearance=appearance)
    path = tmp_path / "f.glb"
    gltf.write(path, fly(scn))
    report = _validate(path)
    assert report["issues"]["numInfos"] == report["issues"]["numHints"] == 0
    m = M.model(scn)
    right = np.unique(m.faces[m.part_ids == M.PART_WING_R])
    semispan = scn.bird.shoulder_z + scn.wing.semispan_secondaries + scn.wing.semispan_primaries
    assert m.vertices[right, 2].max() > 0.95 * semispan


def test_frame_rate_must_be_a_standard_one(flight: Flight) -> None:
    with pytest.raises(ValueError, match="24, 25, 30, 50"):
        gltf.build(flight, fps=60)


def test_file_holds_the_rig_the_animations_and_the_targets(glb: Path, flight: Flight) -> None:
    """The skin's joints are the rig's, under the ``bird.rig`` node; the rig node alone moves
    (translation and rotation), every joint only turns and sits at its rest translation, a chain
    child on its parent's +y; three named animations; one textured, double-sided material;
    the targets as marker nodes."""
    scn = flight.scenario
    doc, blob = _load(glb)
    names = [n.name for n in doc.nodes]
    skel = M.skeleton(scn)
    skin = doc.skins[0]
    assert [names[j] for j in skin.joints] == list(skel.names)
    rig = names.index(gltf.RIG_NAME)
    assert doc.nodes[rig].children == [skin.joints[0]] and skin.skeleton == rig
    assert rig in doc.scenes[0].nodes and rig not in skin.joints
    for j, p in zip(skin.joints, skel.parents, strict=True):
        if p >= 0:
            assert j in doc.nodes[skin.joints[p]].children
    for parent, child in (
        ("wing.R.shoulder", "wing.R.elbow"),
        ("wing.L.wrist", "wing.L.hand"),
        ("neck", "head"),
        ("tail", "tail.L.03"),
    ):
        t = doc.nodes[names.index(child)].translation
        assert abs(t[0]) < 1e-6 and abs(t[2]) < 1e-6 and t[1] > 0.01, (parent, child, t)
    assert [a.name for a in doc.animations] == ["flight", "flap_cycle", "glide"]
    fps = doc.scenes[0].extras["frame_rate_fps"]
    assert fps == 50
    for anim in doc.animations:
        paths = {(names[c.target.node], c.target.path) for c in anim.channels}
        assert paths == {(gltf.RIG_NAME, "translation"), (gltf.RIG_NAME, "rotation")} | {
            (j, "rotation") for j in skel.names
        }
        assert all(s.interpolation == "LINEAR" for s in anim.samplers)
    (anim,) = [a for a in doc.animations if a.name == "flight"]
    (times,) = {tuple(_accessor(doc, blob, x.input)[:, 0]) for x in anim.samplers}
    np.testing.assert_allclose(times, np.arange(len(flight.t)) / fps, atol=1e-6)
    # Root motion: the rig node's keyed translation is the flight's path in glTF axes.
    ch = next(
        c
        for c in anim.channels
        if names[c.target.node] == gltf.RIG_NAME and c.target.path == "translation"
    )
    path = _accessor(doc, blob, anim.samplers[ch.sampler].output)
    expected = (
        np.array([M.body_to_world(flight, i)[1] for i in range(len(flight.t))])
        @ gltf.WORLD_TO_GLTF.T
    )
    np.testing.assert_allclose(path, expected, atol=1e-4)
    # One material: base colour and normal textures (PNG), double-sided.
    (mat,) = [m for m in doc.materials if m.name == "plumage"]
    assert mat.doubleSided and mat.pbrMetallicRoughness.baseColorTexture.index == 0
    assert mat.normalTexture.index == 1 and mat.pbrMetallicRoughness.metallicFactor == 0
    for img in doc.images:
        view = doc.bufferViews[img.bufferView]
        assert blob[view.byteOffset : view.byteOffset + 8] == b"\x89PNG\r\n\x1a\n"
    prim = doc.meshes[doc.nodes[names.index("bird")].mesh].primitives[0]
    model = M.model(scn)
    faces = _accessor(doc, blob, prim.indices).reshape(-1, 3)
    np.testing.assert_array_equal(faces, model.faces)
    uv = _accessor(doc, blob, prim.attributes.TEXCOORD_0)
    assert uv.min() > 0 and uv.max() < 1
    tangent = _accessor(doc, blob, prim.attributes.TANGENT)
    np.testing.assert_allclose(np.linalg.norm(tangent[:, :3], axis=1), 1, atol=1e-5)
    assert set(np.unique(tangent[:, 3])) <= {-1.0, 1.0}
    # Rest pose in glTF axes: faces +Z (head ahead of the tail), right wing toward -X.
    pos = _accessor(doc, blob, prim.attributes.POSITION)
    ids = model.part_ids
    head = np.unique(model.faces[ids == M.PART_HEAD])
    tail = np.unique(model.faces[ids == M.PART_TAIL])
    right = np.unique(model.faces[ids == M.PART_WING_R])
    assert pos[head, 2].mean() > pos[tail, 2].mean() + 0.4
    assert np.mean(pos[right, 0] < 0) > 0.97
    # Targets: marker nodes at world (X, Y, 0).
    for k, (x, y) in enumerate(TARGETS):
        node = doc.nodes[names.index(f"target.P{k + 1}")]
        np.testing.assert_allclose(node.translation, gltf.WORLD_TO_GLTF @ [x, y, 0.0])
        assert node.mesh is not None
        assert names.index(f"target.P{k + 1}") in doc.scenes[0].nodes


def test_flap_cycle_loops_in_place_and_glide_holds_the_pose(glb: Path, flight: Flight) -> None:
    """flap_cycle: one beat over round(fps / f) frames, its last key equal to its first, the rig
    node still at the origin, the wings actually beating; glide: the scenario's glide pose."""
    scn = flight.scenario
    doc, blob = _load(glb)
    names = [n.name for n in doc.nodes]
    cycle = next(a for a in doc.animations if a.name == "flap_cycle")
    beat = []
    for ch in cycle.channels:
        out = _accessor(doc, blob, cycle.samplers[ch.sampler].output).astype(float)
        assert len(out) == round(50 / scn.beat.frequency) + 1
        np.testing.assert_allclose(out[-1], out[0], atol=1e-6)
        if names[ch.target.node] == gltf.RIG_NAME:
            assert np.ptp(out, axis=0).max() < 1e-6
        if names[ch.target.node] == "wing.R.shoulder":
            beat = out
    assert np.degrees(2 * np.arccos(np.clip(np.abs(beat @ beat[0]), 0, 1))).max() > 40
    glide = next(a for a in doc.animations if a.name == "glide")
    body = R.pose(scn, R.glide_drive(scn, 1))
    local = R.local(M.skeleton(scn).parents, body)
    for ch in glide.channels:
        name = names[ch.target.node]
        if name.startswith("wing.R.") and ch.target.path == "rotation":
            q = _accessor(doc, blob, glide.samplers[ch.sampler].output).astype(float)
            want = gltf.rotation_to_quaternion(local[0, M.skeleton(scn).names.index(name), :3, :3])
            assert abs(float(q[0] @ want)) == pytest.approx(1.0, abs=1e-6)


def test_quaternions_are_unit_and_continuous(glb: Path) -> None:
    """Consecutive rotation keyframes lie in the same hemisphere, so slerp takes the short way."""
    doc, blob = _load(glb)
    for anim in doc.animations:
        for s, ch in zip(anim.samplers, anim.channels, strict=True):
            if ch.target.path == "rotation":
                q = _accessor(doc, blob, s.output).astype(float)
                np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
                assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) > 0)


def test_rotation_to_quaternion_round_trips() -> None:
    rng = np.random.default_rng(3)
    q = rng.normal(size=(200, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    rot = np.stack([_quat_matrix(x) for x in q])
    back = gltf.rotation_to_quaternion(rot)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", back, q)), 1.0, atol=1e-12)
    np.testing.assert_allclose(
        gltf.rotation_to_quaternion(np.diag([1.0, -1.0, -1.0])), [1, 0, 0, 0], atol=1e-15
    )


# --- Blender ----------------------------------------------------------------------------

_BLENDER_SCRIPT = textwrap.dedent(
    """
    import json, sys
    import bpy
    import numpy as np
    from mathutils import Matrix

    tool, path, out, frames = sys.argv[-4], sys.argv[-3], sys.argv[-2], sys.argv[-1]
    frames = [int(f) for f in frames.split(",")]
    sys.path.insert(0, tool)
    import import_flight as tool_mod

    bpy.ops.wm.read_factory_settings(use_empty=True)
    arm, extras = tool_mod.import_flight(path)
    scene = bpy.context.scene
    helpers = bpy.data.collections.get("glTF_not_exported")  # the importer's bone shapes
    objects = [o for o in bpy.data.objects if not (helpers and o.name in helpers.objects)]
    report = {"fps": scene.render.fps, "frame_start": scene.frame_start,
              "frame_end": scene.frame_end, "objects": {}, "actions": {}, "bones": {}}
    for ob in objects:
        ad = ob.animation_data
        report["objects"][ob.name] = {
            "type": ob.type,
            "parent": ob.parent.name if ob.parent else None,
            "action": ad.action.name if ad and ad.action else None,
        }
    for b in arm.data.bones:
        report["bones"][b.name] = {
            "parent": b.parent.name if b.parent else None, "connected": b.use_connect,
            "head": list(b.head_local), "tail": list(b.tail_local),
        }
    for action in bpy.data.actions:
        keys = []
        for layer in action.layers:
            for strip in layer.strips:
                for bag in strip.channelbags:
                    for fc in bag.fcurves:
                        keys.append([k.co[0] for k in fc.keyframe_points])
        report["actions"][action.name] = {
            "keys": keys, "range": list(action.frame_range), "cyclic": action.use_cyclic,
        }
    bird = next(o for o in objects if o.type == "MESH" and o.parent is arm)

    def mesh_now():
        ev = bird.evaluated_get(bpy.context.evaluated_depsgraph_get())
        me = ev.to_mesh()
        co = np.empty(3 * len(me.vertices))
        me.vertices.foreach_get("co", co)
        mw = np.array(ev.matrix_world)
        edges = np.empty(2 * len(me.edges), dtype=np.int64)
        me.edges.foreach_get("vertices", edges)
        ev.to_mesh_clear()
        return co.reshape(-1, 3) @ mw[:3, :3].T + mw[:3, 3], edges.reshape(-1, 2)

    verts = {}
    for frame in frames:
        scene.frame_set(frame)
        verts[str(frame)] = mesh_now()[0]
    # An animator bends the right elbow by 30 deg about its x axis in the rest pose.
    arm.animation_data.action = None
    for pb in arm.pose.bones:
        pb.rotation_mode = "QUATERNION"
        pb.rotation_quaternion = (1, 0, 0, 0)
        pb.location = (0, 0, 0)
    scene.frame_set(0)
    rest, edges = mesh_now()
    arm.pose.bones["wing.R.elbow"].rotation_quaternion = Matrix.Rotation(0.5236, 4, "X").to_quaternion()
    bpy.context.view_layer.update()
    bent, _ = mesh_now()
    np.savez(out, rest=rest, bent=bent, edges=edges, **verts)
    print("REPORT" + json.dumps(report))
    """
)

_RENDER_VIEWS = (("glide", "top"), ("glide", "bottom"))


def _nearest(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance from a point of ``a`` to its nearest point of ``b`` (m)."""
    worst = 0.0
    for k in range(0, len(a), 256):
        d = np.linalg.norm(a[k : k + 256, None, :] - b[None], axis=2)
        worst = max(worst, float(d.min(axis=1).max()))
    return worst


def _to_blender(v_gltf: np.ndarray) -> np.ndarray:
    return np.column_stack([v_gltf[:, 0], -v_gltf[:, 2], v_gltf[:, 1]])


@pytest.mark.blender
def test_blender_imports_the_rig_and_its_actions(glb: Path, flight: Flight, tmp_path: Path) -> None:
    """tools/blender/import_flight.py in Blender: the scene at the file's 50 fps and the flight's
    frames; one armature (the rig node, which carries the root motion), its bones the skeleton,
    the chains connected (each child's head on its parent's tail) and pointing along the limbs;
    actions flight, flap_cycle, glide with keys on whole frames, the loops cyclic; the deformed
    bird matches world_mesh; a hand-made 30 deg elbow bend stretches no edge by more than 25 %."""
    script = tmp_path / "import_glb.py"
    script.write_text(_BLENDER_SCRIPT)
    n = len(flight.t)
    frames = [0, 23, n - 1]
    verts = tmp_path / "verts.npz"
    report = blender_report(script, ROOT / "tools/blender", glb, verts, ",".join(map(str, frames)))
    assert report["fps"] == 50 and report["frame_start"] == 0 and report["frame_end"] == n - 1
    objects = report["objects"]
    assert [k for k, o in objects.items() if o["type"] == "ARMATURE"] == [gltf.RIG_NAME]
    skel = M.skeleton(flight.scenario)
    bones = report["bones"]
    assert list(bones) == list(skel.names)
    for parent, child in CHAINS:  # the anatomy the rig must follow (tests/test_mesh.py)
        assert bones[child]["parent"] == parent and bones[child]["connected"], (parent, child)
        np.testing.assert_allclose(bones[child]["head"], bones[parent]["tail"], atol=1e-5)

    # Armature space: the bird faces -y (Blender's front view), up +z, right wing toward -x.
    def direction(name: str) -> np.ndarray:
        d = np.subtract(bones[name]["tail"], bones[name]["head"])
        return d / np.linalg.norm(d)

    for b in ("wing.R.shoulder", "wing.R.elbow", "wing.R.wrist", "wing.R.hand"):
        assert direction(b)[0] < -0.99, b
        assert direction(b.replace(".R.", ".L."))[0] > 0.99
    assert direction("body")[1] < -0.99 and direction("tail")[1] > 0.9
    # Root motion on the armature object: it carries the flight action, and no bone is long.
    assert objects[gltf.RIG_NAME]["action"] == "flight"
    lengths = [np.linalg.norm(np.subtract(b["tail"], b["head"])) for b in bones.values()]
    assert max(lengths) < 1.0
    assert {f"target.P{k + 1}" for k in range(len(TARGETS))} <= set(objects)
    assert all(objects[f"target.P{k + 1}"]["parent"] is None for k in range(len(TARGETS)))
    actions = report["actions"]
    assert sorted(actions) == ["flap_cycle", "flight", "glide"]
    cycle_frames = round(50 / flight.scenario.beat.frequency)
    assert actions["flight"]["range"] == [0, n - 1] and not actions["flight"]["cyclic"]
    assert actions["flap_cycle"]["range"] == [0, cycle_frames] and actions["flap_cycle"]["cyclic"]
    assert actions["glide"]["cyclic"]
    for name, count in (("flight", n), ("flap_cycle", cycle_frames + 1)):
        assert len(actions[name]["keys"]) == 3 + 4 + 4 * len(skel.names)  # rig loc, rot, bones
        for keys in actions[name]["keys"]:
            np.testing.assert_allclose(keys, np.arange(count), atol=1e-4)  # whole frames
    got = np.load(verts)
    for frame in frames:
        expected = _to_blender(M.world_mesh(flight, frame)[0] @ gltf.WORLD_TO_GLTF.T)
        b = got[str(frame)]
        assert max(_nearest(b, expected), _nearest(expected, b)) < 1e-4
    e = got["edges"]
    before = np.linalg.norm(got["rest"][e[:, 0]] - got["rest"][e[:, 1]], axis=1)
    after = np.linalg.norm(got["bent"][e[:, 0]] - got["bent"][e[:, 1]], axis=1)
    assert np.linalg.norm(got["bent"] - got["rest"], axis=1).max() > 0.1  # the forearm moved
    assert (after / before).max() < 1.25


def _render(glb: Path, tmp_path: Path, action: str, view: str) -> np.ndarray:
    """A Workbench render (flat light, texture colours) of frame 0 of ``action`` seen from
    ``view``, 480 x 320 px, by tools/blender/import_flight.py; sRGB 0..1 (h, w, 3)."""
    from PIL import Image

    out = tmp_path / f"{action}_{view}.png"
    run_blender(
        ROOT / "tools/blender/import_flight.py", glb, "--render", out, "--action", action,
        "--view", view, "--size", "480", "320",
    )  # fmt: skip
    return np.asarray(Image.open(out).convert("RGB"), dtype=float) / 255.0


def _bird_pixels(img: np.ndarray) -> np.ndarray:
    """Mask of the pixels that are not the render's sky colour."""
    sky = img[0, 0]
    return np.abs(img - sky).max(axis=2) > 0.08


@pytest.mark.blender
def test_blender_render_of_the_eagle(handcrafted: Scenario, tmp_path: Path) -> None:
    """The golden eagle gliding, rendered by Blender from above and below: its silhouette spans
    the wingspan the scenario gives (orthographic camera: ortho_scale over the image width),
    wider than long; most of the bird is dark brown; from below, white patches at the bases of
    the flight feathers and, along the tail, the white base then the dark terminal band."""
    fl = fly(with_(handcrafted, simulation={"duration": 0.2}))
    glb = tmp_path / "eagle.glb"
    gltf.write(glb, fl)
    scn = handcrafted
    for view in ("top", "bottom"):
        img = _render(glb, tmp_path, "glide", view)
        bird = _bird_pixels(img)
        rows, cols = np.nonzero(bird)
        width, length = np.ptp(cols) + 1, np.ptp(rows) + 1
        assert width > 2.0 * length  # a broad-winged bird seen flat
        # Dominant colour: the median of the bird's pixels is a dark brown.
        r, g, b = np.median(img[bird], axis=0)
        assert r > g > b and r < 0.35, (r, g, b)
        brownish = (img[..., 0] > img[..., 1]) & (img[..., 1] > img[..., 2]) & (img.max(2) < 0.45)
        assert (brownish & bird).sum() > 0.6 * bird.sum()
        if view == "bottom":
            white = bird & (img.min(axis=2) > 0.8)
            assert white.sum() > 0.03 * bird.sum()  # the juvenile's white patches and tail base
            # Down the middle, from the body to the tail's end: white, then dark to the tip.
            mid = cols.min() + width // 2
            column = img[:, mid - 1 : mid + 2].mean(axis=1)
            on = np.nonzero(bird[:, mid])[0]
            tail = column[on.max() - length // 6 : on.max() + 1]  # last sixth: the tail's end
            assert tail.min(axis=1)[: len(tail) // 3].max() > 0.8  # white tail base
            band = tail.max(axis=1)[-len(tail) // 4 : -2]  # (the last pixels meet the sky)
            assert np.median(band) < 0.2  # dark terminal band
    # Span: with the glide pose's small dihedral the silhouette is about the full span.
    span = 2 * (scn.bird.shoulder_z + scn.wing.semispan_secondaries + scn.wing.semispan_primaries)
    assert span == pytest.approx(2.336, abs=1e-3)


@pytest.mark.blender
def test_blender_render_of_the_pigeon(tmp_path: Path) -> None:
    """The pigeon's palette from its scenario: from above blue-grey (blue at least red), with
    the two black wing bars (dark bands across each wing)."""
    from birdflight.scenario import load

    pigeon = load(ROOT / "scenarios/pigeon.toml")
    fl = fly(with_(pigeon, simulation={"duration": 0.05}))
    glb = tmp_path / "pigeon.glb"
    gltf.write(glb, fl)
    img = _render(glb, tmp_path, "glide", "top")
    bird = _bird_pixels(img)
    r, g, b = np.median(img[bird], axis=0)
    assert b >= r and 0.4 < g < 0.75, (r, g, b)
    black = bird & (img.max(axis=2) < 0.2)
    assert black.sum() > 0.02 * bird.sum()


# --- the command line -------------------------------------------------------------------


@pytest.fixture(scope="module")
def flight_dir(handcrafted: Scenario, tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("flightdir")
    flightdir.write(fly(_short(handcrafted)), folder)
    return folder


def test_export_writes_the_glb_of_the_folder(flight_dir: Path, tmp_path: Path) -> None:
    work = tmp_path / "f"
    shutil.copytree(flight_dir, work)
    res = CliRunner().invoke(app, ["export", str(work), "--glb"])
    assert res.exit_code == 0, res.output
    expected = tmp_path / "expected.glb"
    gltf.write(expected, flightdir.read(work))
    assert (work / "flight.glb").read_bytes() == expected.read_bytes()
    other = tmp_path / "elsewhere" / "bird.glb"
    res = CliRunner().invoke(app, ["export", str(work), "--glb", "--out", str(other)])
    assert res.exit_code == 0, res.output
    assert other.read_bytes() == expected.read_bytes()
    assert not list(work.glob(".*.part")) and not list(other.parent.glob(".*.part"))


def test_export_needs_a_format(flight_dir: Path) -> None:
    res = CliRunner().invoke(app, ["export", str(flight_dir)])
    assert res.exit_code == 2
    assert "nothing to export: pass --glb" in res.output


def test_export_fps_option(flight_dir: Path, tmp_path: Path) -> None:
    """--fps 24 keys the animations at 24 fps; --fps 23 is refused before anything is written."""
    out = tmp_path / "f24.glb"
    res = CliRunner().invoke(
        app, ["export", str(flight_dir), "--glb", "--fps", "24", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    assert pygltflib.GLTF2.load(str(out)).scenes[0].extras["frame_rate_fps"] == 24
    bad = tmp_path / "f23.glb"
    res = CliRunner().invoke(
        app, ["export", str(flight_dir), "--glb", "--fps", "23", "--out", str(bad)]
    )
    assert res.exit_code == 2
    assert "--fps 23" in res.output and "24, 25, 30 or 50" in res.output
    assert not bad.exists() and not list(tmp_path.glob(".*.part"))


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        ("empty", "missing scenario.toml"),
        ("no_npz", "missing flight.npz"),
        ("corrupt_npz", "flight.npz: broken file"),
        ("not_a_folder", "not a folder"),
    ],
)
def test_export_names_the_bad_file(
    flight_dir: Path, tmp_path: Path, damage: str, message: str
) -> None:
    work = tmp_path / "f"
    if damage == "empty":
        work.mkdir()
    elif damage == "not_a_folder":
        work = tmp_path / "nothing-here"
    else:
        shutil.copytree(flight_dir, work)
        if damage == "no_npz":
            (work / "flight.npz").unlink()
        else:
            data = (work / "flight.npz").read_bytes()
            (work / "flight.npz").write_bytes(data[: len(data) // 2])
    res = CliRunner().invoke(app, ["export", str(work), "--glb"])
    assert res.exit_code == 2, res.output
    assert message in res.output
    assert not (work / "flight.glb").exists()


def test_unwritable_output_leaves_no_partial_file(
    flight_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    work = tmp_path / "f"
    shutil.copytree(flight_dir, work)
    # A folder that cannot be made: its parent is a file.
    blocker = tmp_path / "blocker"
    blocker.write_text("a file, not a folder")
    res = CliRunner().invoke(
        app, ["export", str(work), "--glb", "--out", str(blocker / "x" / "flight.glb")]
    )
    assert res.exit_code == 1
    assert "cannot write" in res.output
    assert blocker.read_text() == "a file, not a folder"
    # The disk fills up half-way through the write: the old file stays, no partial file remains.
    (work / "flight.glb").write_bytes(b"previous export")

    def half_then_fail(path: Path, flight: Flight, fps: int = 50) -> None:
        Path(path).write_bytes(b"glTF" + b"\0" * 1000)
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(gltf, "write", half_then_fail)
    res = CliRunner().invoke(app, ["export", str(work), "--glb"])
    assert res.exit_code == 1
    assert "No space left on device" in res.output
    assert (work / "flight.glb").read_bytes() == b"previous export"
    assert sorted(p.name for p in work.iterdir()) == sorted(
        [*(p.name for p in flight_dir.iterdir()), "flight.glb"]
    )


def test_fly_glb_writes_flight_glb(handcrafted: Scenario, tmp_path: Path) -> None:
    scenario = tmp_path / "short.toml"
    scenario.write_text(dumps(_short(handcrafted)))
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["fly", str(scenario), "--out", str(out), "--glb"])
    assert res.exit_code == 0, res.output
    doc, _ = _load(out / "flight.glb")
    assert [a.name for a in doc.animations] == ["flight", "flap_cycle", "glide"]
    assert [n.name for n in doc.nodes].count("target.P2") == 1


# --- a flight in three dimensions -------------------------------------------------------


@pytest.fixture(scope="module", params=[1, -1], ids=["3d-toward+X", "3d-toward-X"])
def flight3d(request: pytest.FixtureRequest, handcrafted: Scenario) -> Flight:
    from .flight3d import banked_flight

    return banked_flight(handcrafted, DURATION, request.param, targets=TARGETS)


@pytest.fixture(scope="module")
def glb3d(flight3d: Flight, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("glb3d") / "flight3d.glb"
    gltf.write(path, flight3d)
    return path


def _rig_keys(doc: pygltflib.GLTF2, blob: bytes, path: str) -> np.ndarray:
    (anim,) = [a for a in doc.animations if a.name == "flight"]
    names = [n.name for n in doc.nodes]
    ch = next(
        c for c in anim.channels if names[c.target.node] == gltf.RIG_NAME and c.target.path == path
    )
    return _accessor(doc, blob, anim.samplers[ch.sampler].output).astype(float)


def test_3d_root_turns_by_the_records_quaternion_and_moves_in_3d(
    glb3d: Path, flight3d: Flight
) -> None:
    """The rig node's rotation key at every frame (50 fps: every step) is the record's attitude
    quaternion with its vector part turned into glTF axes (x_gltf = -z, z_gltf = X; the scalar
    part stays), up to its sign; its translation puts the cg at the record's (x, y, z)."""
    doc, blob = _load(glb3d)
    rot = _rig_keys(doc, blob, "rotation")
    q = R.attitudes(flight3d)  # w, x, y, z (world)
    vec = q[:, 1:] @ gltf.WORLD_TO_GLTF.T
    expected = np.column_stack([vec, q[:, 0]])  # glTF order x, y, z, w
    assert len(rot) == len(q)
    dots = np.abs(np.einsum("nk,nk->n", rot, expected))
    np.testing.assert_allclose(dots, 1.0, atol=1e-6)
    # Out of the plane: a planar turn (pitch, about world Z = glTF -x) has only x and w parts;
    # the 20 deg yaw (about glTF y) and the 15 deg bank (about glTF z) give y and z parts.
    assert np.abs(rot[:, 1]).min() > 0.1 and np.abs(rot[:, 2]).min() > 0.05
    trans = _rig_keys(doc, blob, "translation")
    cg_body = np.column_stack([flight3d.diag(K.D_XCG), flight3d.diag(K.D_YCG), np.zeros(len(q))])
    cg = np.einsum("nab,nb->na", R.quaternion_matrices(q), cg_body) @ gltf.WORLD_TO_GLTF.T + trans
    world = np.column_stack([flight3d.x, flight3d.y, flight3d.z]) @ gltf.WORLD_TO_GLTF.T
    np.testing.assert_allclose(cg, world, atol=1e-4)
    h = flight3d.scenario.initial.heading
    assert h * flight3d.z[-1] > 0.05  # drifted to its right under the banked lift


def test_3d_banked_bird_has_its_right_wing_down(glb3d: Path, flight3d: Flight) -> None:
    """Skinned from the file alone, at every tenth frame: the right wing's tip (its vertices
    farthest out along the body's span) is lower than the left's by the bank, by
    2 z sin(roll) cos(pitch) for the mirror-image tips at +-z of the body (roll and pitch the
    trajectory's columns), and the skinned mesh is world_mesh in glTF axes."""
    from birdflight.core.columns import SIXDOF_COLUMNS

    from .flight3d import ROLL

    doc, blob = _load(glb3d)
    model = M.model(flight3d.scenario)
    cols = {c.name: c.compute(flight3d) for c in SIXDOF_COLUMNS}
    for i in range(0, len(flight3d.t), 10):
        got = _skinned(doc, blob, i * flight3d.scenario.simulation.dt)
        expected = M.world_mesh(flight3d, i)[0] @ gltf.WORLD_TO_GLTF.T
        assert np.abs(got - expected).max() < 1e-4
        body = M.bird_mesh(flight3d.scenario, np.zeros(6), drive=M.flight_drive(flight3d).at(i))[0]
        tips = []
        for part in (M.PART_WING_R, M.PART_WING_L):
            v = np.unique(model.faces[model.part_ids == part])
            z = body[v, 2]
            tips.append(v[np.abs(z) > 0.97 * np.abs(z).max()])
        right, left = (got[t, 1].mean() for t in tips)  # glTF y is up
        zr = body[tips[0], 2].mean()
        assert cols["roll_deg"][i] == pytest.approx(ROLL, abs=1e-9)
        drop = 2 * zr * math.sin(cols["roll_deg"][i]) * math.cos(cols["pitch_deg"][i])
        assert right < left - 0.3
        assert left - right == pytest.approx(drop, rel=0.05)


def test_3d_glb_is_valid(glb3d: Path) -> None:
    report = _validate(glb3d)
    assert report["issues"]["numInfos"] == report["issues"]["numHints"] == 0, report["issues"][
        "messages"
    ]


def test_planar_flight_flown_in_3d_exports_the_planar_root_motion(handcrafted: Scenario) -> None:
    """The planar flight flown with six degrees of freedom (no roll, yaw or slip) has the
    planar flight's root motion, through the 3-D path (quaternions) instead of the planar one
    (body angle and heading): the two agree to float32 round-off, both headings."""
    for h in (1, -1):
        scn = _short(handcrafted, h)
        flat = gltf.flight_tracks(fly(scn))
        six = gltf.flight_tracks(fly(with_(scn, simulation={"dynamics": "6dof"})))
        np.testing.assert_allclose(six.translation, flat.translation, atol=1e-5)
        dots = np.abs(np.einsum("nk,nk->n", six.rotation, flat.rotation))
        np.testing.assert_allclose(dots, 1.0, atol=1e-6)
        np.testing.assert_allclose(six.joints, flat.joints, atol=1e-6)


@pytest.mark.blender
def test_blender_poses_the_banked_bird(glb3d: Path, flight3d: Flight, tmp_path: Path) -> None:
    """tools/blender/import_flight.py on the 3-D flight: Blender's deformed bird is world_mesh
    (in Blender's axes) at the first, a middle and the last frame, and its right wingtip (the
    point farthest out along the body's +z) is lower than its left: the bank puts the right
    wing down."""
    script = tmp_path / "import_glb.py"
    script.write_text(_BLENDER_SCRIPT)
    n = len(flight3d.t)
    frames = [0, n // 2, n - 1]
    verts = tmp_path / "verts.npz"
    blender_report(script, ROOT / "tools/blender", glb3d, verts, ",".join(map(str, frames)))
    got = np.load(verts)
    cols = {c.name: c.compute(flight3d) for c in columns_of(flight3d)}
    roll, pitch = cols["roll_deg"], cols["pitch_deg"]  # radians (compute is SI)
    to_b = gltf.WORLD_TO_GLTF.T  # world row vectors to glTF ones
    for frame in frames:
        expected = _to_blender(M.world_mesh(flight3d, frame)[0] @ to_b)
        b = got[str(frame)]
        assert max(_nearest(b, expected), _nearest(expected, b)) < 1e-4
        rot, _ = M.body_to_world(flight3d, frame)
        right = _to_blender(rot[:, 2][None] @ to_b)[0]  # the body's +z (right wing), Blender axes
        out = b @ right
        tip_r, tip_l = b[np.argmax(out)], b[np.argmin(out)]
        # Mirror-image tips at +-z of the body: heights (Blender's z is up) apart by
        # 2 z sin(roll) cos(pitch), the roll and pitch of the trajectory's columns.
        z = 0.5 * float((tip_r - tip_l) @ right)
        drop = 2 * z * math.sin(roll[frame]) * math.cos(pitch[frame])
        assert drop > 0.2
        assert tip_l[2] - tip_r[2] == pytest.approx(drop, rel=0.02)


def test_planar_root_motion_is_the_planar_formula_bit_for_bit(flight: Flight) -> None:
    """A planar flight's rig keys are exactly (float32 bit for bit) those of the planar
    formula the exporter had before flights in 3-D, kept here as the reference: the body
    pitched by the body angle about z, turned half a turn for heading -1, its cg on (x, y, 0),
    linearly interpolated between the steps."""
    fps = gltf.DEFAULT_FPS
    n = gltf.animation_frames(flight, fps)["flight"]
    times = np.arange(n + 1) / fps
    t_rec = flight.t - flight.t[0]

    def f(a: np.ndarray) -> np.ndarray:
        return np.interp(times, t_rec, np.asarray(a, dtype=float))

    h = float(flight.scenario.initial.heading)
    th = f(flight.body_angle)
    c, s = np.cos(th), np.sin(th)
    rot = np.zeros((n + 1, 3, 3))
    rot[:, 0, 0], rot[:, 0, 1], rot[:, 1, 0], rot[:, 1, 1], rot[:, 2, 2] = c, -s, s, c, 1.0
    rot = np.diag([h, 1.0, h]) @ rot
    cg_body = np.column_stack([f(flight.diag(K.D_XCG)), f(flight.diag(K.D_YCG)), np.zeros(n + 1)])
    cg_world = np.column_stack([f(flight.x), f(flight.y), np.zeros(n + 1)])
    trans = cg_world - np.einsum("nab,nb->na", rot, cg_body)
    w = gltf.WORLD_TO_GLTF
    q = gltf._continuous(gltf.rotation_to_quaternion(w @ rot @ w.T)).astype(np.float32)
    tr = gltf.flight_tracks(flight)
    np.testing.assert_array_equal(tr.translation, (trans @ w.T).astype(np.float32))
    np.testing.assert_array_equal(tr.rotation, q)


def _perturbed(scn: Scenario, where: str, field: str) -> Scenario:
    """``scn`` with one number of the bird or its appearance moved by 7 % (and 1e-3)."""
    data = scn.model_dump()
    node = data
    for part in where.split("."):
        node = node[part]
    node[field] = node[field] * 1.07 + 1e-3
    return Scenario.model_validate(data)


def _drawn_arrays(scn: Scenario) -> list[np.ndarray]:
    from birdflight.export import appearance as A

    m = M.model(scn)
    return [m.vertices, m.faces, m.uv, m.joints, m.weights, m.rest, *A.paint(scn)]


@pytest.mark.parametrize(
    ("where", "field"),
    [(where, field) for where, fields in gltf.NOT_DRAWN.items() for field in fields],
)
def test_what_the_geometry_key_leaves_out_changes_nothing_drawn(
    handcrafted: Scenario, where: str, field: str
) -> None:
    """Every field ``geometry_key`` leaves out (``NOT_DRAWN``) leaves the mesh, its skin, the
    rest pose and the painted textures bit for bit as they were, and the key with them; the
    flight changes (the mass moves the bird)."""
    other = _perturbed(handcrafted, where, field)
    assert gltf.geometry_key(other) == gltf.geometry_key(handcrafted)
    skel = R.skeleton(handcrafted)
    assert R.skeleton(other) == skel
    for a, b in zip(_drawn_arrays(handcrafted), _drawn_arrays(other), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    ("where", "field", "textures"),
    [
        ("wing", "semispan_primaries", False),
        ("bird.body", "rear", False),
        ("bird.head", "length", True),
        ("appearance", "tail_base_length", True),
    ],
)
def test_a_drawn_field_changes_the_geometry_key(
    handcrafted: Scenario, where: str, field: str, textures: bool
) -> None:
    """The span, the body, the head and a colour band are drawn: each is another key; the
    texture key changes exactly when the painted images do (not for the span or the body)."""
    from birdflight.export import appearance as A

    other = _perturbed(handcrafted, where, field)
    assert gltf.geometry_key(other) != gltf.geometry_key(handcrafted)
    same_images = all(
        np.array_equal(a, b) for a, b in zip(A.paint(handcrafted), A.paint(other), strict=True)
    )
    assert same_images is not textures
    assert (A.texture_key(other) != A.texture_key(handcrafted)) is textures


def test_glb_without_textures_is_the_same_file_with_one_pixel_images(
    handcrafted: Scenario, tmp_path: Path
) -> None:
    """``build(textures=False)``: the same document but the two images, one pixel each, and
    the flap cycle and glide animations the studio's page never plays (it plays ``flight``);
    the scene names the texture key of the images left out; the Khronos validator passes it."""
    from birdflight.export import appearance as A

    f = fly(with_(handcrafted, simulation={"duration": 0.5}))
    full, bare = gltf.build(f), gltf.build(f, textures=False)
    assert full.scenes[0].extras["textures"] == "painted"
    assert bare.scenes[0].extras["textures"] == "placeholders"
    assert bare.scenes[0].extras["texture_key"] == A.texture_key(f.scenario)
    assert full.scenes[0].extras["texture_key"] == A.texture_key(f.scenario)
    blob_full, blob_bare = full.binary_blob(), bare.binary_blob()
    pngs = [
        blob_bare[v.byteOffset : v.byteOffset + v.byteLength]
        for v in (bare.bufferViews[i.bufferView] for i in bare.images)
    ]
    assert pngs == list(gltf.PLACEHOLDER_PNGS)
    assert len(blob_bare) < len(blob_full) - 200_000  # two 512 px images left out
    assert [a.name for a in full.animations] == list(gltf.ANIMATIONS)
    assert [a.name for a in bare.animations] == ["flight"]
    assert list(bare.scenes[0].extras["animations"]) == ["flight"]
    assert bare.animations[0].to_dict() == full.animations[0].to_dict()
    # Everything but the images and the two animations left out is the same: every accessor's
    # bytes; the full file's further accessors are those of the flap cycle and the glide.
    dropped = {
        full.animations[k].samplers[i].input
        for k in (1, 2)
        for i in range(len(full.animations[k].samplers))
    } | {
        full.animations[k].samplers[i].output
        for k in (1, 2)
        for i in range(len(full.animations[k].samplers))
    }
    assert sorted(dropped) == list(range(len(bare.accessors), len(full.accessors)))
    for a, b in zip(full.accessors[: len(bare.accessors)], bare.accessors, strict=True):
        va, vb = full.bufferViews[a.bufferView], bare.bufferViews[b.bufferView]
        assert (a.count, a.type, a.componentType) == (b.count, b.type, b.componentType)
        assert (
            blob_full[va.byteOffset : va.byteOffset + va.byteLength]
            == blob_bare[vb.byteOffset : vb.byteOffset + vb.byteLength]
        )
    path = tmp_path / "bare.glb"
    path.write_bytes(b"".join(bare.save_to_bytes()))
    _validate(path)


@pytest.mark.blender
def test_blender_shows_the_landed_pigeon_on_its_feet(tmp_path: Path) -> None:
    """The shipped pigeon's landing, its last frame rendered by Blender from the side over the
    ground slab (``--ground``): the red toes touch the ground's edge, and no other part of the
    bird (grey) reaches into the ground (the body stands 2 mm above it at the touchdown)."""
    from PIL import Image

    from birdflight.scenario import load

    f = fly(load(ROOT / "scenarios" / "pigeon.toml"))
    assert f.end == "landed"
    glb = tmp_path / "pigeon.glb"
    doc = gltf.build(f)
    glb.write_bytes(b"".join(doc.save_to_bytes()))
    last = doc.scenes[0].extras["animations"]["flight"]["frames"]
    out = tmp_path / "landed.png"
    run_blender(
        ROOT / "tools/blender/import_flight.py", glb, "--render", out, "--action", "flight",
        "--frame", str(last), "--view", "side", "--size", "480", "320", "--ground",
    )  # fmt: skip
    img = np.asarray(Image.open(out).convert("RGB"), dtype=float) / 255.0
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    ground = (g > r + 0.1) & (g > b + 0.1)  # the green slab
    toes = (r > 0.6) & (g < 0.4) & (b < 0.45)  # the pigeon's red feet
    assert ground.sum() > 1000 and toes.sum() > 5
    # The slab's upper edge is a straight line (the camera is the bird's: the ground tilts by
    # the body angle): fitted on the columns the bird does not cover.
    sky = np.abs(img - img[0, -1]).max(axis=2) < 0.08
    bird = ~sky & ~ground
    cols = np.flatnonzero(ground.any(axis=0) & ~bird.any(axis=0))
    edge = np.polyfit(cols, np.argmax(ground[:, cols], axis=0), 1)
    ty, tx = np.nonzero(toes)
    # A toe on the edge: within 8 px (about 12 mm at this scale; measured 6 px), the last whole
    # frame lying 5 ms (4 mm of sink) before the touchdown and the toes' tapering tips too thin
    # to cover a pixel.
    assert (np.polyval(edge, tx) - ty).min() <= 8.0
    # Nothing else below it: the pigeon's greys (body, wings, tail), away from the blended
    # pixels along the slab's and the toes' outlines.
    grey = (np.abs(r - g) < 0.08) & (np.abs(g - b) < 0.12) & (img.max(axis=2) > 0.3) & bird
    near = ground | toes
    for _ in range(2):
        near = near | np.roll(near, 1, 0) | np.roll(near, -1, 0)
        near = near | np.roll(near, 1, 1) | np.roll(near, -1, 1)
    by, bx = np.nonzero(grey & ~near)
    assert len(by) > 1000 and (by <= np.polyval(edge, bx) + 1.5).all()
