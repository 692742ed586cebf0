"""`birdflight render`: the headless video, filmstrip and GIF of export.video."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from birdflight.cli import app
from birdflight.core.flight import Flight, fly
from birdflight.export import flightdir

from .conftest import EXTRA_HINT, SCENARIOS  # noqa: E402

pytest.importorskip("pyvista", reason=f"video needs {EXTRA_HINT['render']}")
pytest.importorskip("imageio_ffmpeg", reason=f"video needs {EXTRA_HINT['render']}")
video = pytest.importorskip("birdflight.export.video", reason=f"video needs {EXTRA_HINT['render']}")
FFPROBE = shutil.which("ffprobe")


def _short(scn, duration: float = 1.0, **initial: object) -> Flight:  # type: ignore[no-untyped-def]
    sim = scn.simulation.model_copy(update={"duration": duration})
    update: dict[str, object] = {"simulation": sim}
    if initial:
        update["initial"] = scn.initial.model_copy(update=initial)
    return fly(scn.model_copy(update=update))


@pytest.fixture(scope="module")
def flight(handcrafted) -> Flight:
    return _short(handcrafted)


@pytest.fixture(scope="module")
def pigeon() -> Flight:
    """0.5 s of the pigeon (0.66 m span; the eagle spans 2.38 m), past its three targets' poles."""
    from birdflight.scenario import load

    return _short(load(SCENARIOS / "pigeon.toml"), 0.5)


@pytest.fixture(scope="module")
def low(handcrafted) -> Flight:  # type: ignore[no-untyped-def]
    """0.6 s of the eagle started 2.5 m above the ground, so its shadow is in the picture."""
    return _short(handcrafted, 0.6, position=(0.0, 2.5))


SMALL = (320, 180)


def _luma(img: np.ndarray) -> np.ndarray:
    return img[..., :3].astype(float) @ np.array([0.2126, 0.7152, 0.0722])


def _bird_mask(scene, i: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The bird's pixels at step ``i``: where the picture changes when the bird is hidden."""
    scene.pose(i)
    with_bird = scene.picture(overlays=False).astype(int)
    scene.bird_actor.SetVisibility(False)
    without = scene.picture(overlays=False).astype(int)
    scene.bird_actor.SetVisibility(True)
    return np.abs(with_bird - without).sum(axis=2) > 30


@pytest.fixture(scope="module")
def rendered(flight: Flight, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """A 1 s flight folder rendered once by the CLI with --gif (about 5 s on two cores)."""
    folder = tmp_path_factory.mktemp("render")
    flightdir.write(flight, folder)
    res = CliRunner().invoke(app, ["render", str(folder), "--gif"])
    assert res.exit_code == 0, res.output
    return folder, res.output


def _probe(path: Path) -> dict:  # type: ignore[type-arg]
    assert FFPROBE is not None
    out = subprocess.run(
        [
            FFPROBE, "-v", "error", "-count_frames", "-select_streams", "v:0",
            "-show_entries", "stream=codec_name,width,height,pix_fmt,r_frame_rate,nb_read_frames",
            "-of", "json", str(path),
        ],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    return json.loads(out.stdout)["streams"][0]


def _frames(path: Path, wanted: set[int]) -> dict[int, np.ndarray]:
    import imageio.v3 as iio

    got = {}
    for i, frame in enumerate(iio.imiter(path)):
        if i in wanted:
            got[i] = frame
        if len(got) == len(wanted):
            break
    return got


@pytest.mark.skipif(FFPROBE is None, reason="needs ffprobe (apt ffmpeg)")
def test_video_is_h264_720p_one_frame_a_step_at_1_over_dt(
    rendered: tuple[Path, str], flight: Flight
) -> None:
    folder, output = rendered
    s = _probe(folder / "flight.mp4")
    assert s["codec_name"] == "h264"
    assert (s["width"], s["height"]) == (1280, 720)
    assert s["pix_fmt"] == "yuv420p"
    assert int(s["nb_read_frames"]) == len(flight.t) == 51
    num, den = (int(v) for v in s["r_frame_rate"].split("/"))
    assert num / den == pytest.approx(1.0 / flight.scenario.simulation.dt)  # 50 fps
    assert "frames/s" in output


def test_frames_show_sky_ground_and_a_flapping_bird(rendered: tuple[Path, str]) -> None:
    folder, _ = rendered
    frames = _frames(folder / "flight.mp4", {0, 10})
    a, b = (frames[k].astype(int) for k in (0, 10))
    r, g, bl = a[..., 0], a[..., 1], a[..., 2]
    # Sky above (blue wins) and meadow below (blue is the weakest: greens and dry grass),
    # away from the captions.
    assert np.mean(bl[60:120, 300:1000] > r[60:120, 300:1000] + 40) > 0.95
    assert np.mean(bl[600:680, 300:1000] < np.minimum(r, g)[600:680, 300:1000] - 10) > 0.95
    # The bird, kept near the middle by the camera, is dark brown: red well above green, which
    # is above blue; the meadow's greens and dry grass have red at most a little above green
    # (the trail's bright red is excluded by r < 190).
    mid = (slice(200, 520), slice(400, 880))
    brown = (r > g + 12) & (g > bl) & (r > 25) & (r < 190)
    assert np.count_nonzero(brown[mid]) > 5000  # about 20 000 in the frames looked at
    assert np.count_nonzero(brown) - np.count_nonzero(brown[mid]) < np.count_nonzero(brown[mid])
    # The wings beat: 0.2 s later (half a beat) the middle of the picture has changed.
    changed = np.abs(a[mid] - b[mid]).sum(axis=2) > 60
    assert np.count_nonzero(changed) > 3000


def test_filmstrip_and_gif_are_written(rendered: tuple[Path, str], flight: Flight) -> None:
    from PIL import Image

    folder, _ = rendered
    with Image.open(folder / "filmstrip.png") as im:
        assert im.format == "PNG" and im.size[0] == 2000 and im.size[1] > 400
    with Image.open(folder / "flight.gif") as im:
        assert im.size == (video.GIF_WIDTH, 224)
        every = math.ceil(1.0 / flight.scenario.simulation.dt / video.GIF_MAX_FPS)
        assert im.n_frames == math.ceil(len(flight.t) / every)  # 51 steps, every 5th: 11
        assert im.info["duration"] == pytest.approx(1000 * every * flight.scenario.simulation.dt)
    assert not list(folder.glob(".*part*"))  # no temporary file left behind


def test_interrupted_render_leaves_no_partial_video(
    flight: Flight, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    show = video.FlightScene.show
    calls = []

    def interrupted(self, i):  # type: ignore[no-untyped-def]
        calls.append(i)
        if len(calls) == 5:
            raise KeyboardInterrupt
        return show(self, i)

    monkeypatch.setattr(video.FlightScene, "show", interrupted)
    with pytest.raises(KeyboardInterrupt):
        video.render(flight, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_render_of_a_bad_folder_exits_2_naming_the_file(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["render", str(tmp_path)])
    assert res.exit_code == 2
    assert "missing scenario.toml" in res.output
    res = CliRunner().invoke(app, ["render", str(tmp_path / "nowhere")])
    assert res.exit_code == 2
    assert "not a folder" in res.output


def test_missing_ffmpeg_names_imageio_ffmpeg(monkeypatch: pytest.MonkeyPatch) -> None:
    import imageio_ffmpeg

    def no_ffmpeg() -> str:
        raise RuntimeError("No ffmpeg exe could be found.")

    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", no_ffmpeg)
    with pytest.raises(video.RenderError, match="install the Python package imageio-ffmpeg"):
        video.check_backends()


def test_missing_egl_names_libegl1(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_lib(name: str) -> None:
        raise OSError(f"{name}: cannot open shared object file")

    monkeypatch.setenv("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    monkeypatch.setattr(video.ctypes, "CDLL", no_lib)
    with pytest.raises(video.RenderError, match="apt packages libegl1"):
        video.check_backends()


def test_render_cli_reports_a_missing_backend_with_exit_1(
    rendered: tuple[Path, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    folder, _ = rendered

    def missing() -> None:
        raise video.RenderError("no EGL library; install the apt packages libegl1")

    monkeypatch.setattr(video, "check_backends", missing)
    res = CliRunner().invoke(app, ["render", str(folder)])
    assert res.exit_code == 1
    assert "libegl1" in res.output


def test_frame_steps_keep_real_time(flight: Flight) -> None:
    steps, fps = video.frame_steps(flight)
    assert fps == pytest.approx(50.0) and list(steps) == list(range(len(flight.t)))
    steps, fps = video.frame_steps(flight, 25.0)
    assert fps == 25.0 and list(steps) == list(range(0, len(flight.t), 2))  # 26 frames, 1 s
    with pytest.raises(ValueError, match="fps = 0"):
        video.frame_steps(flight, 0.0)


def test_camera_aims_at_the_bird_from_its_right_side(handcrafted, flight: Flight) -> None:
    track = video.camera_track(flight)
    np.testing.assert_array_equal(track.focus[:, 0], flight.x)
    assert np.all(np.abs(track.focus[:, 1] - flight.y) < 0.5)  # smoothed height near the bird
    dist = np.linalg.norm(track.eye - track.focus, axis=1)
    np.testing.assert_allclose(dist, 4.5, atol=0.03)  # 1.9 spans of 2.38 m: the old 4.5 m
    assert np.all(track.eye[:, 2] > 0) and np.all(track.eye[:, 0] > track.focus[:, 0])
    back = _short(handcrafted, 0.2, heading=-1)  # flying toward -X: right wing toward -z
    track = video.camera_track(back)
    assert np.all(track.eye[:, 2] < 0) and np.all(track.eye[:, 0] < track.focus[:, 0])


@pytest.mark.parametrize("camera", ["follow", "side", "chase", "orbit"])
def test_moving_cameras_keep_their_distance_in_wingspans(
    camera: str, flight: Flight, pigeon: Flight
) -> None:
    preset = video.CAMERAS[camera]
    for f in (flight, pigeon):
        track = video.camera_track(f, camera)
        dist = np.linalg.norm(track.eye - track.focus, axis=1)
        np.testing.assert_allclose(dist, preset.distance * video.wingspan(f), rtol=1e-12)
        rise = (track.eye[:, 1] - track.focus[:, 1]) / dist
        np.testing.assert_allclose(rise, np.sin(preset.elevation), atol=1e-12)
    assert video.wingspan(flight) == pytest.approx(2.38)
    assert video.wingspan(pigeon) == pytest.approx(0.66)
    track = video.camera_track(flight, camera)
    turn = np.unwrap(np.arctan2(track.eye[:, 0] - track.focus[:, 0], track.eye[:, 2]))
    expected = 2 * np.pi * flight.duration / preset.turn_period if preset.turn_period else 0.0
    assert turn[-1] - turn[0] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("camera", ["follow", "side", "chase", "orbit"])
def test_moving_cameras_stay_above_the_ground_through_a_landing(camera: str) -> None:
    """The pigeon lands on the ground: the side camera (level with the bird) looked at it
    from below the ground plane at the touchdown before the aim point was raised."""
    from birdflight.scenario import load

    f = fly(load(SCENARIOS / "pigeon.toml"))
    assert f.end == "landed"
    track = video.camera_track(f, camera)
    span, ground = video.wingspan(f), video.ground_level(f)
    assert track.eye[:, 1].min() >= ground + video.CAMERA_GROUND_CLEARANCE * span - 1e-9
    high = f.y > ground + 3 * span  # far from the ground the camera aims at the bird as before
    assert np.all(np.abs(track.focus[high, 1] - f.y[high]) < 0.5)
    dist = np.linalg.norm(track.eye - track.focus, axis=1)
    np.testing.assert_allclose(dist, video.CAMERAS[camera].distance * span, rtol=1e-12)


def test_observer_stands_on_the_ground_and_zooms_on_the_bird(flight: Flight) -> None:
    track = video.camera_track(flight, "observer")
    assert np.all(track.eye == track.eye[0])  # standing still
    assert track.eye[0, 1] == pytest.approx(video.ground_level(flight) + video.OBSERVER_EYE_HEIGHT)
    assert track.eye[0, 2] > 0  # on the bird's right
    dist = np.linalg.norm(track.eye - track.focus, axis=1)
    height = 2 * dist * np.tan(track.view_angle / 2)  # of the frame at the bird
    lo, hi = video.OBSERVER_VIEW_ANGLE_RANGE
    inside = (track.view_angle > lo) & (track.view_angle < hi)
    assert np.all(inside)
    np.testing.assert_allclose(height, video.OBSERVER_FRAME_HEIGHT * 2.38, rtol=1e-9)


def test_unknown_camera_lists_the_presets() -> None:
    with pytest.raises(ValueError, match="follow, side, chase, orbit, observer"):
        video.check_camera("drone")


@pytest.mark.parametrize(
    ("text", "size"), [("1920x1080", (1920, 1080)), (" 640 X 360 ", (640, 360))]
)
def test_parse_size(text: str, size: tuple[int, int]) -> None:
    assert video.parse_size(text) == size


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("1920by1080", "expected WIDTHxHEIGHT"),
        ("1920x", "expected WIDTHxHEIGHT"),
        ("1921x1080", "width 1921 must be an even number"),
        ("1280x8", "height 8 must be an even number of pixels from 64 to 3840"),
        ("8000x4000", "width 8000"),
    ],
)
def test_bad_size_says_what_is_accepted(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        video.parse_size(text)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--camera", "drone"], "choose one of follow, side, chase, orbit, observer"),
        (["--size", "big"], "expected WIDTHxHEIGHT"),
        (["--size", "1281x720"], "must be an even number"),
    ],
)
def test_bad_render_options_exit_2_and_write_nothing(
    flight: Flight, tmp_path: Path, args: list[str], message: str
) -> None:
    flightdir.write(flight, tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    res = CliRunner().invoke(app, ["render", str(tmp_path), *args])
    assert res.exit_code == 2, res.output
    assert message in " ".join(res.output.split())
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no video, no part file


@pytest.mark.parametrize("camera", video.CAMERA_PRESETS)
def test_every_camera_preset_frames_the_eagle_and_the_pigeon_alike(
    camera: str, flight: Flight, pigeon: Flight
) -> None:
    """The bird covers a similar share of the picture whatever its size: its pixels (found by
    hiding it) over four frames, the pigeon's against the eagle's, within a factor 1.6.  Both
    are in frame and not a speck (0.3 % of the picture or more; about 2 % measured)."""
    shares = {}
    for name, f in (("eagle", flight), ("pigeon", pigeon)):
        scene = video.FlightScene(f, SMALL, camera)
        try:
            steps = np.linspace(0, len(f.t) - 1, 4).astype(int)
            masks = [_bird_mask(scene, int(i)) for i in steps]
        finally:
            scene.close()
        share = float(np.mean([m.mean() for m in masks]))
        assert min(m.mean() for m in masks) > 0.003, (name, camera)
        shares[name] = share
    assert 1 / 1.6 < shares["pigeon"] / shares["eagle"] < 1.6, shares


def test_ground_does_not_shimmer_as_the_camera_moves(flight: Flight) -> None:
    """The far ground (60 rows below the horizon: 190 m to the ground's edge), bird, shadow and
    haze hidden, changes little from frame to frame as the camera travels 0.22 m a frame (less than
    a pixel of parallax there), and carries little energy at the highest spatial frequencies
    (beyond 0.35 cycles a pixel).  A checkerboard of 2.56 m squares fails each bound: unfiltered
    it flickers, and mip-mapped like the old ground it keeps its moire."""
    import pyvista as pv

    scene = video.FlightScene(flight, (640, 360), "follow", trail=False, antialias="none")

    def measures() -> tuple[float, float]:
        frames = []
        for i in range(10, 16):
            scene.pose(i)
            frames.append(_luma(scene.picture(overlays=False)))
        sky = np.mean(frames[0][:, 200:440], axis=1)
        horizon = int(np.argmax(np.abs(np.diff(sky))))  # the ground's far edge
        band = [f[horizon + 6 : horizon + 66, :] for f in frames]
        flicker = float(
            np.mean([np.mean(np.abs(b - a)) for a, b in zip(band, band[1:], strict=False)])
        )
        spec = np.abs(np.fft.fft2(band[0] - band[0].mean())) ** 2
        fy = np.fft.fftfreq(band[0].shape[0])[:, None]
        fx = np.fft.fftfreq(band[0].shape[1])[None, :]
        top = float(spec[np.hypot(fx, fy) > 0.35].sum() / spec.sum())
        return flicker, top

    def checker(mipmap: bool) -> pv.Texture:
        squares = np.kron(np.indices((50, 50)).sum(axis=0) % 2, np.ones((8, 8)))  # 50 a tile
        tex = pv.Texture((60 + 80 * squares[..., None] * np.ones(3)).astype(np.uint8))
        tex.repeat, tex.interpolate, tex.mipmap = True, mipmap, mipmap
        tex.SetMaximumAnisotropicFiltering(1.0)
        return tex

    try:
        scene.bird_actor.SetVisibility(False)
        scene.shadow.SetVisibility(False)
        scene.haze.SetVisibility(False)  # the texture itself, not the haze that veils it
        flicker, top = measures()  # measured 0.25 grey levels a frame and 0.019
        scene.ground_actor.texture = checker(mipmap=False)
        raw_flicker, _ = measures()  # measured 8.5
        scene.ground_actor.texture = checker(mipmap=True)
        _, mip_top = measures()  # measured 0.34
    finally:
        scene.close()
    assert flicker < 1.0 and top < 0.05, (flicker, top)
    assert raw_flicker > 1.0 and mip_top > 0.05, (raw_flicker, mip_top)


def test_the_shadow_darkens_the_ground_under_the_bird(low: Flight) -> None:
    """With the eagle 2.5 m up, the ground where the sun's rays through the bird meet it is
    darker than with the shadow hidden, by about SHADOW_LIGHT, over a patch the size of the
    bird's outline; the patch is centred on the bird's cg projected along the rays."""
    scene = video.FlightScene(low, (640, 360), "orbit", trail=False)
    try:
        i = 20
        scene.pose(i)
        lit = _luma(scene.picture(overlays=False))
        scene.shadow.SetVisibility(False)
        plain = _luma(scene.picture(overlays=False))
        cg = np.array([[low.x[i], low.y[i], 0.0]])
        where = scene.to_pixels(video.project_to_ground(cg, scene.sun, scene.ground))[0]
    finally:
        scene.close()
    dark = lit < 0.8 * plain
    assert np.count_nonzero(dark) > 800  # about 2 900 pixels
    ratio = float(np.median(lit[dark] / plain[dark]))
    assert ratio == pytest.approx(video.SHADOW_LIGHT, abs=0.08)
    rows, cols = np.nonzero(dark)
    assert abs(cols.mean() - where[0]) < 40 and abs(rows.mean() - where[1]) < 40
    # Away from the shadow nothing changed.
    assert np.mean(np.abs(lit - plain)[~dark]) < 0.5


def test_no_trail_and_no_targets_leave_them_out(flight: Flight, tmp_path: Path) -> None:
    """The eagle with a yellow target just behind and above it at the end, and its red trail;
    with --no-trail --no-targets the video's last frame has neither colour, and the same frame
    drawn with them has both."""
    import dataclasses

    x, y = float(flight.x[-1]), float(flight.y[-1])
    scn = flight.scenario.model_copy(update={"targets": [(x - 1.5, y + 0.8)]})
    flight = dataclasses.replace(flight, scenario=scn)
    scene = video.FlightScene(flight, SMALL, "side")
    try:
        scene.pose(len(flight.t) - 1)
        img = scene.picture(overlays=False).astype(int)
        col, row = np.rint(scene.to_pixels(np.array([[x - 1.5, y + 0.8, 0.0]]))[0]).astype(int)
    finally:
        scene.close()
    near = (slice(max(row - 25, 0), row + 25), slice(max(col - 25, 0), col + 25))

    def yellow(a: np.ndarray) -> int:  # near the target only: the bird's cere is yellow too
        a = a[near]
        return int(np.count_nonzero((a[..., 0] > 180) & (a[..., 1] > 150) & (a[..., 2] < 90)))

    def red(a: np.ndarray) -> int:
        return int(np.count_nonzero((a[..., 0] > 170) & (a[..., 1] < 110) & (a[..., 2] < 90)))

    assert yellow(img) > 20 and red(img) > 20, (yellow(img), red(img))
    flightdir.write(flight, tmp_path)
    res = CliRunner().invoke(
        app,
        ["render", str(tmp_path), "--camera", "side", "--size", "320x180", "--fps", "8",
         "--no-trail", "--no-targets"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    frames = _frames(tmp_path / "flight.mp4", {8})  # 1 s at 8 fps: frames 0-8
    last = frames[8].astype(int)
    assert yellow(last) == 0 and red(last) == 0, (yellow(last), red(last))


@pytest.mark.skipif(FFPROBE is None, reason="needs ffprobe (apt ffmpeg)")
def test_size_1920x1080_on_request(flight: Flight, tmp_path: Path) -> None:
    flightdir.write(flight, tmp_path)
    res = CliRunner().invoke(
        app, ["render", str(tmp_path), "--size", "1920x1080", "--fps", "2", "--camera", "chase"]
    )
    assert res.exit_code == 0, res.output
    s = _probe(tmp_path / "flight.mp4")
    assert (s["width"], s["height"], int(s["nb_read_frames"])) == (1920, 1080, 3)


def test_video_bird_wears_the_gltf_palette(flight: Flight) -> None:
    """The video textures the bird with the scenario's [appearance] atlas, the glTF file's;
    sampled at the vertices (``mesh.vertex_colours``) it is
    a juvenile golden eagle, dark brown overall with light patches (white wing patches and tail
    base), and no bald eagle's white head."""
    from birdflight.export import mesh

    v, f, ids = mesh.world_mesh(flight, 0)
    scene_rgb = mesh.vertex_colours(flight.scenario)
    assert scene_rgb.shape == (len(v), 3)
    parts = video.vertex_parts(ids, np.asarray(f), len(v))
    lum = scene_rgb.astype(float) @ np.array([0.2126, 0.7152, 0.0722])

    def part(name: str) -> np.ndarray:
        return lum[parts == mesh.PARTS.index(name)]

    assert np.median(part("body")) < 90  # dark brown
    wing = part("wing.R")
    assert np.median(wing) < 90 and np.mean(wing > 170) > 0.02  # the white patches
    tail = part("tail")
    assert np.mean(tail > 170) > 0.1 and np.mean(tail < 80) > 0.1  # white base, dark band
    assert np.mean(part("head") > 200) < 0.05  # not a white head


def test_smooth_keeps_a_linear_trend_and_damps_the_beat() -> None:
    t = np.arange(200) * 0.02
    line = 3.0 * t + 1.0
    np.testing.assert_allclose(video.smooth(line, 51), line, atol=1e-12)  # ends included
    beat = np.sin(2 * np.pi * 2.0 * t)  # 25 samples a period; the window spans two
    assert np.max(np.abs(video.smooth(beat, 51)[30:-30])) < 0.03


def test_ground_is_y0_unless_the_flight_goes_lower(flight: Flight) -> None:
    assert video.ground_level(flight) == 0.0  # the hand-crafted bird starts on a 20 m perch
    low = _short(flight.scenario, 0.2, position=(0.0, -4.0))
    assert video.ground_level(low) == pytest.approx(np.min(low.y) - video.GROUND_CLEARANCE)


def test_smooth_edges_blends_stairs_and_leaves_flat_areas() -> None:
    """A hard diagonal edge (a staircase of pixels) gets in-between values along it inside
    the box, stays hard outside the box, and flat or gently shaded areas are not touched."""
    n = 64
    r, c = np.indices((n, n))
    img = np.where((r > c)[..., None], 200, 40).astype(np.uint8).repeat(3, axis=2)
    img[:, :8] = np.linspace(100, 110, n).astype(np.uint8)[:, None, None]  # gentle ramp
    before = img.copy()
    video.smooth_edges(img, [(0, 40, 0, n)])
    inside = img[10:38, 10:]
    assert np.count_nonzero((inside[..., 0] > 45) & (inside[..., 0] < 195)) > 40
    np.testing.assert_array_equal(img[41:], before[41:])  # outside the box
    np.testing.assert_array_equal(img[:, :6], before[:, :6])  # a ramp: no step above 20
    flat = (np.abs(r - c) > 2)[:40, 9:]
    np.testing.assert_array_equal(img[:40, 9:][flat], before[:40, 9:][flat])


# --- a flight in three dimensions -------------------------------------------------------


@pytest.fixture(scope="module")
def flight3d(handcrafted) -> Flight:  # type: ignore[no-untyped-def]
    """The banked, yawed eagle in 3-D (tests/flight3d.py), 2 s: it drifts to its right and its
    ground track swings from 20 deg right of +X toward 30 deg."""
    from .flight3d import banked_flight

    return banked_flight(handcrafted, 2.0, targets=[(20.0, 22.0)])


def _course(f: Flight) -> tuple[np.ndarray, np.ndarray]:
    """The smoothed ground track's forward and right unit vectors (n, 3), recomputed here from
    the record: (vx, 0, vz) over the camera's window, and forward x up."""

    period = 1.0 / f.scenario.beat.frequency
    window = max(1, round(video.CAMERA_SMOOTHING / period)) * period
    w = int(round(window / f.scenario.simulation.dt))
    v = np.stack([video.smooth(f.vx, w), 0 * f.vx, video.smooth(f.vz, w)], axis=1)
    fwd = v / np.linalg.norm(v, axis=1, keepdims=True)
    return fwd, np.cross(fwd, [0.0, 1.0, 0.0])


@pytest.mark.parametrize("camera", ["follow", "side", "chase", "orbit"])
def test_moving_cameras_follow_the_3d_course(camera: str, flight3d: Flight) -> None:
    """In 3-D a moving camera aims at the bird's (x, smoothed y, z) and sits at its preset's
    azimuth from the bird's ground track (chase behind along it, side square to its right),
    not from world X; its distance and elevation are the planar ones."""

    preset = video.CAMERAS[camera]
    track = video.camera_track(flight3d, camera)
    np.testing.assert_array_equal(track.focus[:, 0], flight3d.x)
    np.testing.assert_array_equal(track.focus[:, 2], flight3d.z)
    assert flight3d.z[-1] > 5.0
    rel = track.eye - track.focus
    dist = np.linalg.norm(rel, axis=1)
    np.testing.assert_allclose(dist, preset.distance * video.wingspan(flight3d), rtol=1e-12)
    np.testing.assert_allclose(rel[:, 1] / dist, np.sin(preset.elevation), atol=1e-12)
    fwd, right = _course(flight3d)
    az = preset.azimuth + 2 * np.pi * (flight3d.t - flight3d.t[0]) / (preset.turn_period or np.inf)
    flat = rel / (dist * np.cos(preset.elevation))[:, None]
    np.testing.assert_allclose(np.einsum("nk,nk->n", flat, fwd), np.sin(az), atol=1e-9)
    np.testing.assert_allclose(np.einsum("nk,nk->n", flat, right), np.cos(az), atol=1e-9)
    swing = np.degrees(np.arctan2(fwd[-1, 2], fwd[-1, 0]) - np.arctan2(fwd[0, 2], fwd[0, 0]))
    assert swing > 3.0  # the course turned, and the camera with it


def test_observer_of_a_3d_flight_stands_to_the_right_of_its_course(flight3d: Flight) -> None:

    track = video.camera_track(flight3d, "observer")
    assert np.all(track.eye == track.eye[0])
    assert track.eye[0, 1] == pytest.approx(
        video.ground_level(flight3d) + video.OBSERVER_EYE_HEIGHT
    )
    z = flight3d.z
    mid = np.array([0.5 * (flight3d.x.min() + flight3d.x.max()), 0.5 * (z.min() + z.max())])
    course = np.array([flight3d.x[-1] - flight3d.x[0], z[-1] - z[0]])
    right = np.array([-course[1], course[0]]) / np.linalg.norm(course)  # forward x up
    off = track.eye[0, [0, 2]] - mid
    assert off @ right > 0.9 * np.linalg.norm(off) and np.linalg.norm(off) > 20.0
    dist = np.linalg.norm(track.eye - track.focus, axis=1)
    height = 2 * dist * np.tan(track.view_angle / 2)
    np.testing.assert_allclose(height, video.OBSERVER_FRAME_HEIGHT * 2.38, rtol=1e-9)


def test_chase_picture_of_the_banked_bird_has_its_right_wing_down(flight3d: Flight) -> None:
    """Rendered by the chase camera (behind the bird): the bird is in the picture, its right
    wingtip (farthest out along the body's +z, world_mesh) is on the right of its left one
    and lower in the picture; the caption gives the bank."""
    from birdflight.export import mesh as M

    scene = video.FlightScene(flight3d, SMALL, "chase")
    try:
        for i in np.linspace(0, len(flight3d.t) - 1, 4).astype(int):
            mask = _bird_mask(scene, int(i))
            assert mask.mean() > 0.003
            v = np.asarray(M.world_mesh(flight3d, int(i))[0])
            rot, _ = M.body_to_world(flight3d, int(i))
            out = v @ rot[:, 2]
            (cr, rr), (cl, rl) = scene.to_pixels(v[[np.argmax(out), np.argmin(out)]])
            assert cr > cl + 20 and rr > rl + 3, (i, cr, cl, rr, rl)
            assert "bank +15.0 deg" in scene.info.GetInput()
    finally:
        scene.close()


def test_the_video_textures_the_bird_with_the_atlas(flight: Flight) -> None:
    """The bird wears the atlas as a texture on the mesh's texture coordinates (VTK's t runs
    up the image, glTF's v down): the texture's image is the painted atlas, the coordinates
    are (u, 1 - v), and at the vertices the texture gives the vertex colours' palette, so the
    coverts' rows and the feathers' shafts show between vertices where vertex colours could
    not."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    from birdflight.export import appearance as A
    from birdflight.export import mesh

    scene = video.FlightScene(flight, (320, 180), "follow", trail=False, antialias="none")
    try:
        tex = scene.bird_actor.texture
        assert tex is not None
        data = tex.GetInput()
        w, h, _ = data.GetDimensions()
        stored = vtk_to_numpy(data.GetPointData().GetScalars()).reshape(h, w, -1)[..., :3]
        atlas = np.rint(A.paint(flight.scenario)[0] * 255).astype(np.uint8)
        np.testing.assert_array_equal(stored[::-1], atlas)  # VTK's first row is the bottom
        uv = mesh.model(flight.scenario).uv
        tc = np.asarray(scene.bird.active_texture_coordinates)
        np.testing.assert_allclose(tc, np.column_stack([uv[:, 0], 1 - uv[:, 1]]))
        # what the texture holds at each vertex (nearest texel, so a neighbour of the vertex
        # colours' texel at times: the atlas's grain) is the vertex colour; the image upside
        # down is not
        col = np.clip((tc[:, 0] * w).astype(int), 0, w - 1)
        row = np.clip((tc[:, 1] * h).astype(int), 0, h - 1)
        vc = mesh.vertex_colours(flight.scenario).astype(float)
        assert np.abs(stored[row, col] - vc).mean() < 3.0
        assert np.abs(stored[h - 1 - row, col] - vc).mean() > 20.0
    finally:
        scene.close()
