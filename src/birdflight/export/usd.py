"""The animated bird as a USD stage (``usd-core``'s ``pxr``): the skinned mesh on its rig (UsdSkel).

Layout of the stage (``write``)::

    /Flight                     Xform, the default prim
      /Flight/Bird              SkelRoot; its time-sampled transform is the flight's motion:
                                the body frame of ``mesh.body_to_world`` (pitched by the body
                                angle about z, half a turn about Y for heading -1, placed so
                                the cg is on the path; in 3-D turned by the attitude
                                quaternion, the cg at (X, Y, Z): ``rig.body_to_world_3d``)
        /Flight/Bird/Skeleton   Skeleton: the joints of ``rig.skeleton`` as paths down the
                                hierarchy ("body/chest/wing_R_shoulder", a dot is not allowed
                                in a path, so it becomes "_"), the rig's own names in
                                ``jointNames``; ``bindTransforms`` the rest pose in the body
                                frame (``rig.rest_pose``), ``restTransforms`` the same pose
                                relative to each parent; bound to the animation
          .../Skeleton/Animation
                                SkelAnimation: every joint's parent-relative translation,
                                rotation and scale at every frame of the chosen frame rate
                                (``rig.pose`` of ``mesh.flight_drive`` resampled at the frames,
                                as the glTF export does)
        /Flight/Bird/Mesh       Mesh in the rest pose, body frame: ``mesh.model``'s vertices,
                                triangles, texture coordinates (``primvars:st``), four joint
                                indices and weights per vertex (``primvars:skel:jointIndices``,
                                ``jointWeights``, elementSize 4), ``skel:geomBindTransform`` the
                                identity, ``extent`` of the skinned points at every frame (also
                                on the SkelRoot), ``displayColor`` per vertex (``mesh.vertex_colours``
                                decoded from sRGB to linear), one ``GeomSubset`` per part
      /Flight/Targets/P1..      Sphere at each target, the video's yellow

Stage metadata: ``upAxis`` Y and ``metersPerUnit`` 1 (the world frame of birdflight: X along
the path, Y up, z toward the right wing when flying toward +X; metres), time codes 0 .. the
last whole frame of the flight at ``timeCodesPerSecond`` = ``framesPerSecond`` = the export's
frame rate (24, 25, 30 or 50, ``gltf.FRAME_RATES``), so time code k is t = k / fps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..core.flight import Flight
from . import mesh, rig

FRAME_RATES = (24, 25, 30, 50)  # the glTF export's (gltf.FRAME_RATES)
DEFAULT_FPS = 50


class UsdMissingError(RuntimeError):
    """usd-core is not installed; the message says how to install it."""


def _pxr() -> tuple[Any, ...]:
    try:
        from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt
    except ImportError as err:
        raise UsdMissingError(
            f"USD export needs the Python package usd-core ({err}): bash scripts/setup.sh full, "
            "or .venv/bin/pip install -e '.[usd]'"
        ) from None
    return Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt


def frame_count(flight: Flight, fps: int) -> int:
    """Last whole frame at or before the flight's end at ``fps`` (the glTF's ``flight`` clip;
    a flight that ended on the ground or its perch ends at its touchdown, ``rig.drawn``)."""
    flight = rig.drawn(flight)
    return int(np.floor(float(flight.t[-1] - flight.t[0]) * fps + 1e-6))


def body_to_world_at(flight: Flight, times: np.ndarray) -> np.ndarray:
    """(n, 4, 4) body-frame-to-world transforms (m, column vectors) at ``times``: the glTF rig
    node's root motion (``mesh.body_to_world_at``) as matrices."""
    rot, trans = mesh.body_to_world_at(flight, times)
    m = np.tile(np.eye(4), (len(times), 1, 1))
    m[:, :3, :3] = rot
    m[:, :3, 3] = trans
    return m


def joint_paths(names: tuple[str, ...], parents: tuple[int, ...]) -> list[str]:
    """UsdSkel joint paths ("body/chest/neck"): each joint's path is its parent's plus its
    name, dots replaced by underscores (a dot would end the prim path)."""
    out: list[str] = []
    for name, p in zip(names, parents, strict=True):
        token = name.replace(".", "_")
        out.append(token if p < 0 else f"{out[p]}/{token}")
    return out


def _srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 sRGB decoding of colours in 0..1."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _matrices(Gf: Any, Vt: Any, m: np.ndarray) -> Any:
    """A Matrix4dArray of (n, 4, 4) column-vector transforms (Gf is row-vector: transposed)."""
    return Vt.Matrix4dArray([Gf.Matrix4d(x.T.tolist()) for x in m])


def write(path: str | Path, flight: Flight, fps: int = DEFAULT_FPS) -> None:
    """Write ``flight`` as a UsdSkel stage to ``path`` (``.usda`` text, ``.usdc`` or ``.usd``
    binary: the format follows the extension), keys at whole frames of ``fps``.

    Raises
    ------
    ValueError
        If ``fps`` is not one of ``FRAME_RATES``.
    UsdMissingError
        If usd-core is not installed.
    """
    if fps not in FRAME_RATES:
        raise ValueError(f"frame rate {fps!r} fps: allowed {', '.join(map(str, FRAME_RATES))} fps")
    Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt = _pxr()
    from . import video

    flight = rig.drawn(flight)  # ends at its touchdown, the feet on the surface

    scn = flight.scenario
    model = mesh.model(scn)
    skel = model.skeleton
    n = frame_count(flight, fps)
    times = np.arange(n + 1) / fps

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(n)
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    top = UsdGeom.Xform.Define(stage, "/Flight")
    stage.SetDefaultPrim(top.GetPrim())
    top.GetPrim().SetDocumentation(
        f"birdflight: {scn.name} ({scn.control.model} model), {flight.duration:.2f} s, "
        f"{n + 1} frames at {fps} fps"
    )

    # The root motion on the SkelRoot.
    root = UsdSkel.Root.Define(stage, "/Flight/Bird")
    op = root.AddTransformOp()
    for k, m in enumerate(body_to_world_at(flight, times)):
        op.Set(Gf.Matrix4d(m.T.tolist()), Usd.TimeCode(k))

    # The skeleton at rest.
    paths = joint_paths(skel.names, skel.parents)
    skeleton = UsdSkel.Skeleton.Define(stage, "/Flight/Bird/Skeleton")
    skeleton.CreateJointsAttr(Vt.TokenArray(paths))
    skeleton.CreateJointNamesAttr(Vt.TokenArray(list(skel.names)))
    skeleton.CreateBindTransformsAttr(_matrices(Gf, Vt, model.rest))
    skeleton.CreateRestTransformsAttr(_matrices(Gf, Vt, rig.local(skel.parents, model.rest)))

    # The animation: the glTF export's joint transforms (rig.pose of the resampled drive).
    drive = mesh.flight_drive(flight).resample(flight.t - flight.t[0], times)
    body = rig.pose(scn, drive)  # (n + 1, J, 4, 4), body frame
    local = rig.local(skel.parents, body)
    anim = UsdSkel.Animation.Define(stage, "/Flight/Bird/Skeleton/Animation")
    anim.CreateJointsAttr(Vt.TokenArray(paths))
    a_t, a_r, a_s = (
        anim.CreateTranslationsAttr(),
        anim.CreateRotationsAttr(),
        anim.CreateScalesAttr(),
    )
    for k in range(n + 1):
        tc = Usd.TimeCode(k)
        trans, rots, scales = UsdSkel.DecomposeTransforms(_matrices(Gf, Vt, local[k]))
        a_t.Set(trans, tc)
        a_r.Set(rots, tc)
        a_s.Set(scales, tc)
    binding = UsdSkel.BindingAPI.Apply(skeleton.GetPrim())
    binding.CreateAnimationSourceRel().SetTargets([anim.GetPath()])

    # The skinned mesh in the bind pose.
    geom = UsdGeom.Mesh.Define(stage, "/Flight/Bird/Mesh")
    faces = np.asarray(model.faces, dtype=np.int64)
    v = np.asarray(model.vertices, dtype=float)
    geom.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(faces)))
    geom.CreateFaceVertexIndicesAttr(Vt.IntArray(faces.ravel().tolist()))
    geom.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    geom.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
    geom.CreateDoubleSidedAttr(True)  # feathers are single sheets
    geom.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(v.astype(np.float32)))
    # The skinned mesh's bounds at every frame (the rest points' extent would clip the raised
    # wings): LBS of the rest mesh to the frame's joints, as mesh.bird_mesh does.  The mesh,
    # the skeleton and the SkelRoot share one space (no transforms between them).
    extent = geom.CreateExtentAttr()
    root_extent = root.CreateExtentAttr()
    for k in range(n + 1):
        skinned = mesh.skin(model, body[k])
        box = Vt.Vec3fArray.FromNumpy(
            np.stack([skinned.min(axis=0), skinned.max(axis=0)]).astype(np.float32)
        )
        extent.Set(box, Usd.TimeCode(k))
        root_extent.Set(box, Usd.TimeCode(k))
    primvars = UsdGeom.PrimvarsAPI(geom)
    st = primvars.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.vertex)
    uv = np.column_stack([model.uv[:, 0], 1.0 - model.uv[:, 1]])  # USD's t runs up the image
    st.Set(Vt.Vec2fArray.FromNumpy(uv.astype(np.float32)))
    srgb = mesh.vertex_colours(scn) / 255.0
    color = geom.CreateDisplayColorPrimvar(UsdGeom.Tokens.vertex)
    color.Set(Vt.Vec3fArray.FromNumpy(_srgb_to_linear(srgb).astype(np.float32)))
    skin = UsdSkel.BindingAPI.Apply(geom.GetPrim())
    skin.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
    skin.CreateJointIndicesPrimvar(False, 4).Set(
        Vt.IntArray(np.asarray(model.joints, dtype=np.int64).ravel().tolist())
    )
    skin.CreateJointWeightsPrimvar(False, 4).Set(
        Vt.FloatArray(np.asarray(model.weights, dtype=np.float32).ravel().tolist())
    )
    skin.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))
    for pid, name in enumerate(mesh.PARTS):
        sel = np.nonzero(np.asarray(model.part_ids) == pid)[0]
        if len(sel):
            UsdGeom.Subset.CreateGeomSubset(
                geom,
                name.replace(".", "_"),
                UsdGeom.Tokens.face,
                Vt.IntArray(sel.tolist()),
                familyName="part",
            )

    span = video.wingspan(flight)
    yellow = _srgb_to_linear(np.array([255.0, 212.0, 0.0]) / 255.0)
    for j, (tx, ty, tz) in enumerate(scn.target_points):
        sphere = UsdGeom.Sphere.Define(stage, f"/Flight/Targets/P{j + 1}")
        sphere.CreateRadiusAttr(video.TARGET_RADIUS * span)
        sphere.AddTranslateOp().Set(Gf.Vec3d(tx, ty, tz))
        sphere.CreateDisplayColorAttr(Vt.Vec3fArray([Gf.Vec3f(*yellow.tolist())]))

    stage.GetRootLayer().Export(str(path))
