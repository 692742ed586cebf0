"""`birdflight export --usd`: the skinned, animated bird as UsdSkel (export.usd), read back with
pxr: UsdSkel's own skinning of the file gives the project's world mesh."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from birdflight.cli import app
from birdflight.core.flight import Flight, fly
from birdflight.export import flightdir, mesh, rig, video
from birdflight.export import usd as usd_export

pytest.importorskip("pxr", reason="USD export needs usd-core (`bash scripts/setup.sh full`)")
from pxr import Usd, UsdGeom, UsdSkel  # noqa: E402

#: Largest skinning error allowed, as a fraction of the wingspan: float32 points and joint
#: transforms in the file carry about 1e-7 relative error; 1e-5 of a 2.4 m span is 24 um.
TOLERANCE = 1e-5


@pytest.fixture(scope="module")
def flight(handcrafted) -> Flight:  # type: ignore[no-untyped-def]
    """0.4 s of the eagle flying back toward -X (heading -1), past a target."""
    sim = handcrafted.simulation.model_copy(update={"duration": 0.4})
    initial = handcrafted.initial.model_copy(update={"heading": -1})
    scn = handcrafted.model_copy(
        update={"simulation": sim, "initial": initial, "targets": [(-30.0, 21.0)]}
    )
    return fly(scn)


@pytest.fixture(scope="module")
def folder(flight: Flight, tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("usd")
    flightdir.write(flight, folder)
    return folder


@pytest.fixture(scope="module")
def stage(folder: Path) -> Usd.Stage:
    out = folder / "bird.usda"
    res = CliRunner().invoke(app, ["export", str(folder), "--usd", str(out)])
    assert res.exit_code == 0, res.output
    assert not list(folder.glob(".*part*"))
    return Usd.Stage.Open(str(out))


def _skinned_world(stage: Usd.Stage, frame: int) -> np.ndarray:
    """World positions (n, 3) of the mesh at ``frame``, skinned by UsdSkel from the file."""
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetPrimAtPath("/Flight/Bird")), Usd.PrimDefaultPredicate)
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath("/Flight/Bird/Skeleton"))
    query = cache.GetSkelQuery(skel)
    skinning = cache.GetSkinningQuery(stage.GetPrimAtPath("/Flight/Bird/Mesh"))
    assert query and skinning
    points = UsdGeom.Mesh(stage.GetPrimAtPath("/Flight/Bird/Mesh")).GetPointsAttr().Get()
    xforms = query.ComputeSkinningTransforms(Usd.TimeCode(frame))
    assert skinning.ComputeSkinnedPoints(xforms, points, Usd.TimeCode(frame))
    m = np.asarray(skel.ComputeLocalToWorldTransform(Usd.TimeCode(frame)))  # row vectors
    return np.asarray(points, dtype=float) @ m[:3, :3] + m[3, :3]


def _lbs_by_hand(stage: Usd.Stage, frame: int) -> np.ndarray:
    """The same from the file's own numbers: joint matrices composed down the hierarchy from
    the animation's translations and rotations, times the inverse bind transforms, blended
    with the four weights; then the SkelRoot's transform."""
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath("/Flight/Bird/Skeleton"))
    anim = UsdSkel.Animation(stage.GetPrimAtPath("/Flight/Bird/Skeleton/Animation"))
    paths = list(skel.GetJointsAttr().Get())
    tc = Usd.TimeCode(frame)
    tr = np.asarray(anim.GetTranslationsAttr().Get(tc), dtype=float)
    quats = anim.GetRotationsAttr().Get(tc)
    local = np.tile(np.eye(4), (len(paths), 1, 1))
    for j, q in enumerate(quats):
        w, (x, y, z) = q.GetReal(), q.GetImaginary()
        local[j, :3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
        local[j, :3, 3] = tr[j]
    world = np.zeros_like(local)
    for j, p in enumerate(paths):
        parent = p.rsplit("/", 1)[0] if "/" in p else None
        world[j] = local[j] if parent is None else world[paths.index(parent)] @ local[j]
    bind = np.transpose(np.asarray(skel.GetBindTransformsAttr().Get()), (0, 2, 1))
    mats = world @ np.linalg.inv(bind)
    geom = stage.GetPrimAtPath("/Flight/Bird/Mesh")
    binding = UsdSkel.BindingAPI(geom)
    idx = np.asarray(binding.GetJointIndicesPrimvar().Get()).reshape(-1, 4)
    wts = np.asarray(binding.GetJointWeightsPrimvar().Get(), dtype=float).reshape(-1, 4)
    gbind = np.asarray(binding.GetGeomBindTransformAttr().Get()).T
    pts = np.asarray(UsdGeom.Mesh(geom).GetPointsAttr().Get(), dtype=float)
    hom = np.c_[pts, np.ones(len(pts))] @ gbind.T
    out = np.zeros((len(pts), 3))
    for k in range(4):
        out += wts[:, k, None] * np.einsum("nab,nb->na", mats[idx[:, k], :3, :], hom)
    root = np.asarray(
        UsdGeom.Xformable(stage.GetPrimAtPath("/Flight/Bird")).ComputeLocalToWorldTransform(tc)
    )
    return out @ root[:3, :3] + root[3, :3]


def test_stage_is_y_up_in_metres_at_the_export_frame_rate(stage: Usd.Stage, flight: Flight) -> None:
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert stage.GetTimeCodesPerSecond() == 50 == stage.GetFramesPerSecond()
    last = round((flight.t[-1] - flight.t[0]) * 50)
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (0, last)
    assert stage.GetDefaultPrim().GetPath() == "/Flight"
    assert stage.GetPrimAtPath("/Flight/Bird").IsA(UsdSkel.Root)


def test_skeleton_is_the_rig(stage: Usd.Stage, flight: Flight) -> None:
    """Joints (paths down the rig's hierarchy, the rig's names), bind transforms the rest pose,
    rest transforms the same relative to the parents; the mesh and the animation bound."""
    skel_def = rig.skeleton(flight.scenario)
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath("/Flight/Bird/Skeleton"))
    paths = list(skel.GetJointsAttr().Get())
    assert len(paths) == len(skel_def.names) == 43
    assert list(skel.GetJointNamesAttr().Get()) == list(skel_def.names)
    for path, name, parent in zip(paths, skel_def.names, skel_def.parents, strict=True):
        assert path.rsplit("/", 1)[-1] == name.replace(".", "_")
        if parent < 0:
            assert "/" not in path
        else:
            assert path.rsplit("/", 1)[0] == paths[parent]
    assert paths[:3] == ["body", "body/chest", "body/chest/neck"]
    assert "body/chest/wing_R_shoulder/wing_R_elbow" in paths
    rest = rig.rest_pose(flight.scenario)
    bind = np.transpose(np.asarray(skel.GetBindTransformsAttr().Get()), (0, 2, 1))
    np.testing.assert_allclose(bind, rest, atol=1e-12)
    local = np.transpose(np.asarray(skel.GetRestTransformsAttr().Get()), (0, 2, 1))
    np.testing.assert_allclose(local, rig.local(skel_def.parents, rest), atol=1e-12)
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetPrimAtPath("/Flight/Bird")), Usd.PrimDefaultPredicate)
    query = cache.GetSkelQuery(skel)
    assert query and query.GetTopology().Validate()[0]
    assert query.HasBindPose() and query.HasRestPose()
    anim = UsdSkel.BindingAPI(skel.GetPrim()).GetAnimationSourceRel().GetTargets()
    assert anim == ["/Flight/Bird/Skeleton/Animation"]
    geom = stage.GetPrimAtPath("/Flight/Bird/Mesh")
    assert geom.HasAPI(UsdSkel.BindingAPI)
    binding = UsdSkel.BindingAPI(geom)
    assert binding.GetSkeletonRel().GetTargets() == ["/Flight/Bird/Skeleton"]
    for pv in (binding.GetJointIndicesPrimvar(), binding.GetJointWeightsPrimvar()):
        assert pv.GetElementSize() == 4 and pv.GetInterpolation() == UsdGeom.Tokens.vertex
    n = len(UsdGeom.Mesh(geom).GetPointsAttr().Get())
    weights = np.asarray(binding.GetJointWeightsPrimvar().Get()).reshape(n, 4)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, atol=1e-6)
    assert np.asarray(binding.GetJointIndicesPrimvar().Get()).max() < 43


def test_animation_has_a_sample_per_frame(stage: Usd.Stage, flight: Flight) -> None:
    anim = UsdSkel.Animation(stage.GetPrimAtPath("/Flight/Bird/Skeleton/Animation"))
    frames = round((flight.t[-1] - flight.t[0]) * 50) + 1
    for attr in (anim.GetTranslationsAttr(), anim.GetRotationsAttr(), anim.GetScalesAttr()):
        assert attr.GetNumTimeSamples() == frames
        assert attr.GetTimeSamples() == list(range(frames))
    root = UsdGeom.Xformable(stage.GetPrimAtPath("/Flight/Bird"))
    assert root.GetOrderedXformOps()[0].GetAttr().GetNumTimeSamples() == frames
    assert list(anim.GetJointsAttr().Get()) == list(
        UsdSkel.Skeleton(stage.GetPrimAtPath("/Flight/Bird/Skeleton")).GetJointsAttr().Get()
    )


def test_skinned_points_are_the_world_mesh(stage: Usd.Stage, flight: Flight) -> None:
    """UsdSkel's skinning of the file, placed by the SkelRoot's transform, is
    mesh.world_mesh of the step at several frames (50 fps: frame k is step k), and so is a
    linear blend skinning done by hand from the file's numbers; the wings move between them,
    and the stage's bounds (the time-sampled extents) hold the skinned bird."""
    span = video.wingspan(flight)
    seen = []
    for k in (0, 7, len(flight.t) - 1):
        want = np.asarray(mesh.world_mesh(flight, k)[0])
        got = _skinned_world(stage, k)
        assert got.shape == want.shape
        err = np.abs(got - want).max()
        assert err < TOLERANCE * span, f"frame {k}: UsdSkel skinning off by {err:.3g} m"
        err = np.abs(_lbs_by_hand(stage, k) - want).max()
        assert err < TOLERANCE * span, f"frame {k}: hand skinning off by {err:.3g} m"
        seen.append(got)
        box = UsdGeom.BBoxCache(Usd.TimeCode(k), [UsdGeom.Tokens.default_])
        r = box.ComputeWorldBound(stage.GetPrimAtPath("/Flight/Bird")).ComputeAlignedRange()
        lo, hi = np.asarray(r.GetMin()), np.asarray(r.GetMax())
        assert np.all(got >= lo - 1e-5) and np.all(got <= hi + 1e-5), f"frame {k}: outside"
    assert np.max(np.abs(seen[1] - seen[0])) > 0.05  # the bird moves and the wings beat


@pytest.mark.parametrize("fps", [25, 30])
def test_frame_rate_chosen_at_export(
    folder: Path, flight: Flight, tmp_path: Path, fps: int
) -> None:
    """--fps sets the time codes per second and the samples; where a frame falls on a step
    (every 2 steps at 25 fps, every 5 at 30) the bird is the world mesh of that step."""
    out = tmp_path / "bird.usdc"
    res = CliRunner().invoke(app, ["export", str(folder), "--usd", str(out), "--fps", str(fps)])
    assert res.exit_code == 0, res.output
    st = Usd.Stage.Open(str(out))
    assert st.GetTimeCodesPerSecond() == fps == st.GetFramesPerSecond()
    last = math.floor((flight.t[-1] - flight.t[0]) * fps + 1e-6)
    assert st.GetEndTimeCode() == last
    anim = UsdSkel.Animation(st.GetPrimAtPath("/Flight/Bird/Skeleton/Animation"))
    assert anim.GetRotationsAttr().GetNumTimeSamples() == last + 1
    dt = flight.scenario.simulation.dt
    step = round(1 / (dt * math.gcd(round(1 / dt), fps)))  # steps between frames on a step
    checked = 0
    for i in range(0, len(flight.t), step):
        frame = round(i * dt * fps)
        want = np.asarray(mesh.world_mesh(flight, i)[0])
        assert np.abs(_skinned_world(st, frame) - want).max() < TOLERANCE * video.wingspan(flight)
        checked += 1
    assert checked >= 3


def test_parts_colours_and_targets(stage: Usd.Stage, flight: Flight) -> None:
    geom = UsdGeom.Mesh(stage.GetPrimAtPath("/Flight/Bird/Mesh"))
    subsets = UsdGeom.Subset.GetGeomSubsets(geom, UsdGeom.Tokens.face, "part")
    assert sorted(s.GetPrim().GetName() for s in subsets) == sorted(
        p.replace(".", "_") for p in mesh.PARTS
    )
    n_faces = len(geom.GetFaceVertexCountsAttr().Get())
    assert sum(len(s.GetIndicesAttr().Get()) for s in subsets) == n_faces
    n = len(geom.GetPointsAttr().Get())
    color = np.asarray(UsdGeom.PrimvarsAPI(geom).GetPrimvar("displayColor").Get())
    assert color.shape == (n, 3)
    srgb = mesh.vertex_colours(flight.scenario) / 255.0
    np.testing.assert_allclose(color, usd_export._srgb_to_linear(srgb), atol=1e-6)
    assert np.all(color >= 0) and np.all(color <= 1)
    st = np.asarray(UsdGeom.PrimvarsAPI(geom).GetPrimvar("st").Get())
    assert st.shape == (n, 2)
    sphere = UsdGeom.Sphere(stage.GetPrimAtPath("/Flight/Targets/P1"))
    assert sphere.GetRadiusAttr().Get() == pytest.approx(0.17 * 2.38)
    m = np.asarray(sphere.ComputeLocalToWorldTransform(Usd.TimeCode.Default()))
    np.testing.assert_allclose(m[3, :3], [-30.0, 21.0, 0.0])


def test_frame_rates_are_the_gltf_exports() -> None:
    gltf = pytest.importorskip("birdflight.export.gltf")
    assert usd_export.FRAME_RATES == gltf.FRAME_RATES


def test_bad_frame_rate_refused(flight: Flight, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="allowed 24, 25, 30, 50"):
        usd_export.write(tmp_path / "x.usda", flight, fps=60)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("name", ["bird.usdz", "bird.glb", "bird"])
def test_bad_suffix_refused(folder: Path, tmp_path: Path, name: str) -> None:
    res = CliRunner().invoke(app, ["export", str(folder), "--usd", str(tmp_path / name)])
    assert res.exit_code == 2
    assert "must end in .usda, .usdc or .usd" in res.output
    assert not list(tmp_path.iterdir())


def test_failed_export_leaves_the_old_file_and_no_partial_one(
    folder: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The stage goes to a temporary file renamed only when complete: an error while writing
    keeps the previous file as it was and leaves nothing else behind."""
    out = tmp_path / "bird.usdc"
    out.write_bytes(b"previous")

    def broken(path: Path, *args: object, **kwargs: object) -> None:
        Path(path).write_bytes(b"half a stage")
        raise OSError("disk full")

    monkeypatch.setattr(usd_export, "write", broken)
    res = CliRunner().invoke(app, ["export", str(folder), "--usd", str(out)])
    assert res.exit_code == 1
    assert "cannot write" in res.output and "disk full" in res.output
    assert out.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bird.usdc"]


def test_export_without_a_format_names_both(folder: Path) -> None:
    res = CliRunner().invoke(app, ["export", str(folder)])
    assert res.exit_code == 2
    assert "pass --glb or --usd" in res.output


def _validate(stage: Usd.Stage) -> list[str]:
    """Messages of every validator usd-core registers (stage metadata, UsdSkel binding, geom
    subsets, shading, ...)."""
    from pxr import UsdValidation

    reg = UsdValidation.ValidationRegistry()
    validators = [reg.GetOrLoadValidatorByName(m.name) for m in reg.GetAllValidatorMetadata()]
    assert len(validators) >= 20
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    return [f"{e.GetName()}: {e.GetMessage()}" for e in errors]


def test_usd_validators_report_nothing(stage: Usd.Stage) -> None:
    assert _validate(stage) == []
    assert stage.GetPrimAtPath("/Flight/Bird/Mesh").GetAppliedSchemas() == ["SkelBindingAPI"]


def test_usd_validators_catch_a_skinned_mesh_without_its_binding(
    folder: Path, tmp_path: Path
) -> None:
    """The control: a copy of the file with the mesh's UsdSkel.BindingAPI removed is reported."""
    copy = tmp_path / "unbound.usda"
    copy.write_bytes((folder / "bird.usda").read_bytes())
    st = Usd.Stage.Open(str(copy))
    st.GetPrimAtPath("/Flight/Bird/Mesh").RemoveAPI(UsdSkel.BindingAPI)
    assert any(e.startswith("MissingSkelBindingAPI") for e in _validate(st))


_BLENDER_SCRIPT = """
import json, sys
import numpy as np
import bpy

usd, out, frames = sys.argv[1], sys.argv[2], [int(f) for f in sys.argv[3].split(",")]
bpy.ops.wm.read_factory_settings(use_empty=True)
assert bpy.ops.wm.usd_import(filepath=usd) == {"FINISHED"}
scene = bpy.context.scene
arm = [o for o in bpy.data.objects if o.type == "ARMATURE"]
bird = [o for o in bpy.data.objects if o.type == "MESH" and o.name == "Mesh"]
verts = {}
for f in frames:
    scene.frame_set(f)
    ev = bird[0].evaluated_get(bpy.context.evaluated_depsgraph_get())
    m = np.array(ev.matrix_world)
    co = np.array([v.co for v in ev.data.vertices])
    verts[str(f)] = co @ m[:3, :3].T + m[:3, 3]
np.savez(out, **verts)
print("REPORT" + json.dumps({
    "armatures": len(arm),
    "bones": [b.name for b in arm[0].data.bones],
    "modifiers": [(x.type, x.object.name) for x in bird[0].modifiers],
    "frame_end": scene.frame_end,
}))
"""


@pytest.mark.blender
def test_blender_imports_the_skinned_bird(
    stage: Usd.Stage, folder: Path, flight: Flight, tmp_path: Path
) -> None:
    """Blender's own USD importer makes one armature of the rig's joints and deforms the mesh
    with it; its deformed bird is world_mesh (Blender is z-up: (x, y, z) -> (x, -z, y))."""
    from .blender import blender_report

    script = tmp_path / "import_usd.py"
    script.write_text(_BLENDER_SCRIPT)
    frames = [0, 7, len(flight.t) - 1]
    out = tmp_path / "verts.npz"
    report = blender_report(script, folder / "bird.usda", out, ",".join(map(str, frames)))
    assert report["armatures"] == 1
    names = rig.skeleton(flight.scenario).names
    assert report["bones"] == [n.replace(".", "_") for n in names]
    assert [m[0] for m in report["modifiers"]] == ["ARMATURE"]
    assert report["frame_end"] == len(flight.t) - 1
    got = np.load(out)
    for k in frames:
        w = np.asarray(mesh.world_mesh(flight, k)[0])
        want = np.column_stack([w[:, 0], -w[:, 2], w[:, 1]])
        err = np.abs(got[str(k)] - want).max()
        assert err < TOLERANCE * video.wingspan(flight), f"frame {k}: off by {err:.3g} m"


def test_same_motion_as_the_gltf_export_between_steps(flight: Flight, tmp_path: Path) -> None:
    """At 24 fps (frames between the simulation's steps) the USD's root transform and joint
    rotations at every frame are the glTF's ``flight`` animation keys (axes mapped)."""
    pytest.importorskip("pygltflib", reason="the glTF export needs the render extra")
    from birdflight.export import gltf

    out = tmp_path / "bird.usdc"
    usd_export.write(out, flight, fps=24)
    doc = gltf.build(flight, fps=24)
    blob = doc.binary_blob()

    def values(index: int) -> np.ndarray:
        acc = doc.accessors[index]
        view = doc.bufferViews[acc.bufferView]
        width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
        raw = blob[view.byteOffset : view.byteOffset + view.byteLength]
        return np.frombuffer(raw, dtype=np.float32).reshape(acc.count, width)

    anim = next(a for a in doc.animations if a.name == "flight")
    names = [n.name for n in doc.nodes]
    track = {
        (names[c.target.node], c.target.path): values(anim.samplers[c.sampler].output)
        for c in anim.channels
    }
    st = Usd.Stage.Open(str(out))
    frames = int(st.GetEndTimeCode()) + 1
    assert len(track[(gltf.RIG_NAME, "translation")]) == frames
    root = UsdGeom.Xformable(st.GetPrimAtPath("/Flight/Bird"))
    skel_anim = UsdSkel.Animation(st.GetPrimAtPath("/Flight/Bird/Skeleton/Animation"))
    w2g = gltf.WORLD_TO_GLTF
    skel = rig.skeleton(flight.scenario)
    for k in range(frames):
        m = np.asarray(root.ComputeLocalToWorldTransform(Usd.TimeCode(k))).T  # column vectors
        np.testing.assert_allclose(
            w2g @ m[:3, 3], track[(gltf.RIG_NAME, "translation")][k], atol=1e-4
        )
        q_gltf = gltf.rotation_to_quaternion(w2g @ m[:3, :3] @ w2g.T)
        q_file = track[(gltf.RIG_NAME, "rotation")][k]
        assert abs(abs(float(np.dot(q_gltf, q_file))) - 1) < 1e-6
        rots = skel_anim.GetRotationsAttr().Get(Usd.TimeCode(k))
        for j, name in enumerate(skel.names[1:], start=1):  # the root joint holds glTF's axes
            q = rots[j]
            q_usd = np.array([*q.GetImaginary(), q.GetReal()])
            assert abs(abs(float(np.dot(q_usd, track[(name, "rotation")][k]))) - 1) < 1e-6, name


def test_3d_flight_turns_and_moves_in_3d(handcrafted, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """A banked, yawed 3-D flight written and read back: the SkelRoot's rotation at each
    frame is the record's attitude quaternion (as a matrix), its cg on the record's (x, y, z);
    UsdSkel's skinning is world_mesh there; the right wingtip (farthest out along the body's
    +z) lies lower than the left."""
    from birdflight.core import kernel as K

    from .flight3d import banked_flight

    fl = banked_flight(handcrafted, 0.4, targets=[(30.0, 21.0)])
    out = tmp_path / "bird3d.usda"
    usd_export.write(out, fl)
    stage = Usd.Stage.Open(str(out))
    root = UsdGeom.Xformable(stage.GetPrimAtPath("/Flight/Bird"))
    q = rig.attitudes(fl)
    span = video.wingspan(fl)
    for k in (0, 9, len(fl.t) - 1):
        m = np.asarray(root.ComputeLocalToWorldTransform(Usd.TimeCode(k))).T  # column vectors
        rot = rig.quaternion_matrices(q[k])
        np.testing.assert_allclose(m[:3, :3], rot, atol=1e-12)
        cg = m[:3, :3] @ [fl.diag(K.D_XCG)[k], fl.diag(K.D_YCG)[k], 0.0] + m[:3, 3]
        np.testing.assert_allclose(cg, [fl.x[k], fl.y[k], fl.z[k]], atol=1e-9)
        got = _skinned_world(stage, k)
        assert np.abs(got - np.asarray(mesh.world_mesh(fl, k)[0])).max() < TOLERANCE * span
        out_r = got @ rot[:, 2]
        assert got[np.argmax(out_r), 1] < got[np.argmin(out_r), 1] - 0.2
    assert fl.z[-1] > 0.1  # drifted to its right under the banked lift
    assert abs(q[:, 2]).min() > 0.1  # yawed: turned about the vertical, out of the plane


@pytest.mark.blender
def test_blender_imports_the_banked_3d_bird(handcrafted, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """Blender's USD importer on the banked 3-D flight: its deformed bird is world_mesh at
    three frames (the root's 3-D turn read as the file gives it), right wingtip the lower."""
    from .blender import blender_report
    from .flight3d import banked_flight

    fl = banked_flight(handcrafted, 0.4)
    stage_path = tmp_path / "bird3d.usda"
    usd_export.write(stage_path, fl)
    script = tmp_path / "import_usd.py"
    script.write_text(_BLENDER_SCRIPT)
    frames = [0, 9, len(fl.t) - 1]
    out = tmp_path / "verts.npz"
    report = blender_report(script, stage_path, out, ",".join(map(str, frames)))
    assert report["armatures"] == 1
    got = np.load(out)
    for k in frames:
        w = np.asarray(mesh.world_mesh(fl, k)[0])
        want = np.column_stack([w[:, 0], -w[:, 2], w[:, 1]])
        b = got[str(k)]
        err = np.abs(b - want).max()
        assert err < TOLERANCE * video.wingspan(fl), f"frame {k}: off by {err:.3g} m"
        rot, _ = mesh.body_to_world(fl, k)
        right = np.array([rot[0, 2], -rot[2, 2], rot[1, 2]])  # body +z in Blender's axes
        out_r = b @ right
        assert b[np.argmax(out_r), 2] < b[np.argmin(out_r), 2] - 0.2  # Blender's z is up
