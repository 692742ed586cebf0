"""Import a birdflight .glb into Blender and make it ready to animate.

Run inside Blender (``blender --python tools/blender/import_flight.py -- flight.glb``) or with
the bpy module (``.venv-blender/bin/python tools/blender/import_flight.py flight.glb``).

What it does, beyond Blender's own glTF importer:
- sets the scene's frame rate to the file's (``frame_rate_fps`` in the scene's extras) before
  importing, so every key lands on a whole frame, and the scene's range to the flight's frames;
- connects each bone whose head sits on its parent's tail (the chains of the spine, wings and
  tail: the exporter puts every chain child at the end of its parent's bone);
- names the actions after the file's animations (``flight``, ``flap_cycle``, ``glide``), keeps
  them (fake user), marks the loops cyclic with their frame range, and leaves ``flight`` active
  on the armature.

Options: ``--save out.blend`` saves the scene; ``--render out.png [--frame N] [--action NAME]
[--size W H] [--view side|top|bottom|front] [--ground]`` renders one frame with Workbench
(texture colours, flat light) from a camera framing the bird; ``--ground`` puts a slab of
grass-green ground under it at the scenario's ground height (``ground_m`` in the scene's
extras), its top at that height, so that a landing's last frame shows where the feet are.
"""

from __future__ import annotations

import argparse
import json
import struct
import sys

import bpy
from mathutils import Vector


def glb_json(path: str) -> dict:
    """The JSON chunk of a .glb file."""
    with open(path, "rb") as f:
        magic, _version, _length = struct.unpack("<4sII", f.read(12))
        if magic != b"glTF":
            raise SystemExit(f"{path}: not a glTF binary (.glb)")
        size, kind = struct.unpack("<II", f.read(8))
        if kind != 0x4E4F534A:
            raise SystemExit(f"{path}: first chunk is not JSON")
        return json.loads(f.read(size))


def import_flight(path: str) -> tuple[bpy.types.Object, dict]:
    doc = glb_json(path)
    extras = doc["scenes"][doc.get("scene", 0)].get("extras", {})
    fps = int(extras.get("frame_rate_fps", 24))
    animations = extras.get("animations", {})
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = fps, 1.0
    bpy.ops.import_scene.gltf(filepath=path)
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    # Connect the chains: a bone whose head is on its parent's tail.
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    for eb in arm.data.edit_bones:
        if eb.parent is not None and (eb.head - eb.parent.tail).length < 1e-5 * max(
            eb.parent.length, 1e-3
        ):
            eb.use_connect = True
    bpy.ops.object.mode_set(mode="OBJECT")
    # Actions: one per glTF animation, named after it (the importer may add the object's name).
    names = [a.get("name") for a in doc.get("animations", [])]
    for action in list(bpy.data.actions):
        for name in names:
            if name and (
                action.name == name
                or action.name.startswith(name + "_")
                or action.name.startswith(name + ".")
            ):
                action.name = name
        action.use_fake_user = True
        info = animations.get(action.name)
        if info is not None:
            action.use_frame_range = True
            action.frame_start, action.frame_end = 0, int(info["frames"])
            action.use_cyclic = bool(info.get("loop", False))
    flight = bpy.data.actions.get("flight")
    if arm.animation_data is None:
        arm.animation_data_create()
    if flight is not None:
        arm.animation_data.action = flight
        if flight.slots:
            arm.animation_data.action_slot = flight.slots[0]
    scene.frame_start = 0
    scene.frame_end = int(animations.get("flight", {}).get("frames", scene.frame_end))
    return arm, extras


def render(
    arm: bpy.types.Object,
    out: str,
    frame: int,
    size: tuple[int, int],
    view: str,
    action: str | None,
    ground: float | None = None,
) -> None:
    scene = bpy.context.scene
    if action:
        act = bpy.data.actions[action]
        arm.animation_data.action = act
        if act.slots:
            arm.animation_data.action_slot = act.slots[0]
    scene.frame_set(frame)
    bird = next(o for o in bpy.data.objects if o.type == "MESH" and o.parent is arm)
    dg = bpy.context.evaluated_depsgraph_get()
    ev = bird.evaluated_get(dg)
    me = ev.to_mesh()
    pts = [ev.matrix_world @ v.co for v in me.vertices]
    ev.to_mesh_clear()
    lo = Vector((min(p.x for p in pts), min(p.y for p in pts), min(p.z for p in pts)))
    hi = Vector((max(p.x for p in pts), max(p.y for p in pts), max(p.z for p in pts)))
    centre, extent = (lo + hi) / 2, max((hi - lo).length, 1e-3)
    # The bird's own axes: in armature space it faces -Y (Blender's front view), up +Z.
    m = arm.matrix_world.to_3x3()
    fwd, up = (m @ Vector((0, -1, 0))).normalized(), (m @ Vector((0, 0, 1))).normalized()
    right = fwd.cross(up)
    dirs = {
        "top": up,
        "bottom": -up,
        "side": right,
        "front": fwd,
        "three_quarter": (up * 0.8 + right * 0.5 + fwd * 0.6).normalized(),
    }
    d = dirs[view]
    if ground is not None:
        # A slab of ground under the bird, its top at the ground's height (glTF Y is Blender
        # Z): seen edge-on from the side it is a band whose top edge is the ground.
        bpy.ops.mesh.primitive_cube_add(size=1.0)
        slab = bpy.context.active_object
        slab.name = "ground"
        side = 20.0 * extent
        slab.scale = (side, side, 0.1 * extent)
        slab.location = (centre.x, centre.y, ground - 0.05 * extent)
        mat = bpy.data.materials.new("ground")
        mat.diffuse_color = (0.25, 0.42, 0.18, 1.0)
        slab.data.materials.append(mat)
        slab.color = mat.diffuse_color
    cam_data = bpy.data.cameras.new("render.camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = extent * 1.05
    cam = bpy.data.objects.new("render.camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = centre + d * extent * 3
    roll_up = fwd if view in ("top", "bottom") else up
    z = d.normalized()
    y = (roll_up - z * roll_up.dot(z)).normalized()
    x = y.cross(z)
    from mathutils import Matrix

    cam.matrix_world = Matrix(
        [
            [x[0], y[0], z[0], cam.location[0]],
            [x[1], y[1], z[1], cam.location[1]],
            [x[2], y[2], z[2], cam.location[2]],
            [0, 0, 0, 1],
        ]
    )
    scene.camera = cam
    scene.render.engine = "BLENDER_WORKBENCH"
    shading = scene.display.shading
    shading.light = "FLAT"
    shading.color_type = "TEXTURE"
    shading.show_backface_culling = False
    scene.display_settings.display_device = "sRGB"
    scene.view_settings.view_transform = "Standard"
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    world = scene.world or bpy.data.worlds.new("World")
    scene.world = world
    world.color = (0.55, 0.7, 0.85)
    scene.render.filepath = out
    scene.render.image_settings.file_format = "PNG"
    bpy.ops.render.render(write_still=True)


def main(argv: list[str]) -> None:
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    else:
        argv = argv[1:]
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("glb")
    p.add_argument("--save")
    p.add_argument("--render")
    p.add_argument("--frame", type=int, default=0)
    p.add_argument("--action")
    p.add_argument("--size", type=int, nargs=2, default=(480, 320))
    p.add_argument(
        "--view", default="top", choices=["top", "bottom", "side", "front", "three_quarter"]
    )
    p.add_argument("--factory", action="store_true", help="start from an empty scene")
    p.add_argument(
        "--ground", action="store_true", help="render a slab of ground at the scenario's height"
    )
    a = p.parse_args(argv)
    if a.factory or bpy.app.background:
        bpy.ops.wm.read_factory_settings(use_empty=True)
    arm, extras = import_flight(a.glb)
    print(
        "IMPORTED "
        + json.dumps(
            {
                "armature": arm.name,
                "fps": bpy.context.scene.render.fps,
                "frame_end": bpy.context.scene.frame_end,
                "actions": sorted(x.name for x in bpy.data.actions),
            }
        )
    )
    if a.render:
        ground = float(extras.get("ground_m", 0.0)) if a.ground else None
        render(arm, a.render, a.frame, tuple(a.size), a.view, a.action, ground)
    if a.save:
        bpy.ops.wm.save_as_mainfile(filepath=a.save)


if __name__ == "__main__":
    main(sys.argv)
