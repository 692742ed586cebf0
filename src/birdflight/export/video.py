"""Headless video of a flight: ``flight.mp4``, ``filmstrip.png`` and optionally ``flight.gif``.

One pyvista ``Plotter`` renders every frame off-screen (VTK's EGL window on Mesa, no display, no
GPU needed); between frames only the bird's vertex positions (from ``export.mesh.world_mesh``),
its shadow, the trail, the camera and the captions change.  Frames go through imageio's ffmpeg
writer (libx264, yuv420p) into a temporary file that is renamed onto ``flight.mp4`` only when
the video is complete, so an interrupted render leaves no partial file.

The scene (choices of the picture, not of the physics; docs/export.md names the sources):

- a camera preset (``CAMERA_PRESETS``): ``follow`` (3/4 view from the bird's right, a little
  ahead), ``side`` (square to the flight plane), ``chase`` (behind and above), ``orbit``
  (circling the bird) and ``observer`` (a person standing on the ground who pans and zooms to
  keep the bird framed).  Every distance is a multiple of the bird's wingspan, so a pigeon
  fills the frame as an eagle does;
- a vertical sky gradient, a sun (a warm directional light) with a sky fill light from above
  and a dim bounce light from the ground;
- a flat ground at Y = 0 (lower if the flight goes below it, ``ground_level``) covered with a
  procedural meadow texture (``ground_texture``): band-limited noise with no regular pattern,
  mip-mapped, so the far ground blurs to its mean colour instead of shimmering;
- the bird's shadow: the bird's mesh projected along the sun's rays onto the ground each frame
  (a planar projected shadow), drawn with the ground's own texture darkened to the light that
  is left in the shade;
- the scenario's targets as yellow spheres sized to the bird, the path flown so far as a trail
  (both can be left out).

World frame (as everywhere in birdflight): X horizontal, Y up, z lateral toward the right wing
when the heading is +1; metres.  A flight in 3-D (``simulation.dynamics = "6dof"``) is drawn
where it flies, turned by its attitude; the moving cameras follow its ground track
(``camera_track``).
"""

from __future__ import annotations

import ctypes
import functools
import math
import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..core import kernel as K
from ..core.flight import Flight
from . import rig as R
from .rig import drawn

#: Default video size in pixels (width, height), and the smallest and largest accepted.
VIDEO_SIZE = (1280, 720)
VIDEO_SIZE_MIN = 64
VIDEO_SIZE_MAX = 3840
#: Constant-rate-factor of libx264 (lower is better; 18-23 is visually near lossless).
VIDEO_CRF = 20
#: libx264 speed/size trade-off.
VIDEO_PRESET = "veryfast"
#: Width of the GIF in pixels and its highest frame rate (frames are dropped to stay below it).
GIF_WIDTH = 400
GIF_MAX_FPS = 10.0
#: Ways of smoothing the edges: ``edges`` blends the pixels on strong edges in the bird's box
#: and along the horizon with their 3 x 3 neighbourhood (``smooth_edges``; about 1 ms a frame),
#: ``fxaa`` runs VTK's FXAA pass over the whole picture (about 65 ms of CPU a frame under
#: Mesa at 1280x720, measured), ``none`` leaves the edges as drawn.
ANTIALIAS = ("edges", "fxaa", "none")
#: Luminance step (0-255) between neighbouring pixels from which ``smooth_edges`` blends.
EDGE_CONTRAST = 20.0
#: Number of frames in the filmstrip, and the middle fraction of each frame it shows.
FILMSTRIP_FRAMES = 10
FILMSTRIP_CROP = 0.7


@dataclass(frozen=True)
class CameraPreset:
    """Where a moving camera sits relative to the bird.

    Attributes
    ----------
    distance : from the camera to the point it aims at, in wingspans.
    elevation : of the camera above the horizontal through that point, rad.
    azimuth : from the bird's right side toward its front, rad (0: square to the flight plane
        on the right, pi/2: straight ahead, -pi/2: straight behind).
    turn_period : for ``orbit``, seconds per turn around the bird (0: no turning).
    """

    distance: float
    elevation: float
    azimuth: float
    turn_period: float = 0.0


#: The moving cameras.  ``follow`` keeps the framing of earlier versions (4.5 m from the
#: 2.38 m eagle, 6 deg up, 25 deg toward the front).
CAMERAS = {
    "follow": CameraPreset(1.9, math.radians(6.0), math.radians(25.0)),
    "side": CameraPreset(2.2, 0.0, 0.0),
    "chase": CameraPreset(2.1, math.radians(14.0), math.radians(-70.0)),
    "orbit": CameraPreset(2.2, math.radians(10.0), math.radians(25.0), turn_period=12.0),
}
#: All camera presets, in the order the CLI lists them.
CAMERA_PRESETS = (*CAMERAS, "observer")
#: Vertical view angle of the moving cameras (rad).
CAMERA_VIEW_ANGLE = math.radians(35.0)
#: Window of the running mean of the bird's height the camera aims at (s, rounded to whole beats).
CAMERA_SMOOTHING = 0.5
#: The observer: eye height above the ground (m, a standing adult), distance from the flight
#: plane (in wingspans, but at least the flight's mean height above the ground so the view is
#: never steeper than about 45 deg), and the height of the frame at the bird in wingspans (the
#: same framing as ``follow``: 2 x 1.9 x tan(17.5 deg) = 1.2).  The zoom stays within the view
#: angles of a 24-3000 mm (full-frame equivalent) zoom, the range of bridge cameras birders
#: film with (Nikon Coolpix P1000).
OBSERVER_EYE_HEIGHT = 1.6
OBSERVER_OFFSET = 12.0
OBSERVER_FRAME_HEIGHT = 1.2
OBSERVER_VIEW_ANGLE_RANGE = (2 * math.atan(12.0 / 3000.0), 2 * math.atan(12.0 / 24.0))

#: The sun: elevation above the horizon and azimuth from the bird's right side toward its
#: front (rad), so it shines from behind the follow camera and the observer.
SUN_ELEVATION = math.radians(50.0)
SUN_AZIMUTH = math.radians(35.0)
#: Light on the ground in the bird's shadow, as a fraction of the sunlit ground's (the sky's
#: diffuse share of the light on a horizontal surface under a clear sky, about 0.15-0.3).
SHADOW_LIGHT = 0.3
#: Height of the shadow above the ground (m), against depth-buffer fighting.
SHADOW_LIFT = 0.02

#: Least ground speed (m/s) from which a 3-D flight's moving cameras follow its ground track;
#: slower (hovering, a stall) they follow the nose (``track_directions``).
TRACK_LEAST_SPEED = 0.5
#: Least height of a moving camera above the drawn ground (wingspans): near the ground (a
#: landing) the point it aims at rises so that its eye stays this high, and the camera never
#: looks at the ground from below it.
CAMERA_GROUND_CLEARANCE = 0.25
#: Ground below the lowest point of the flight (m) when the flight goes below Y = 0.
GROUND_CLEARANCE = 3.0
#: How far below simulation.ground the last step of a flight that met it may lie (m): one
#: step at a crash's sink rate, far less than GROUND_CLEARANCE.
TOUCH_DEPTH = 0.5
#: Size of one tile of the ground texture (m), its pixels a side, half-extent of the ground (m).
GROUND_TILE = 128.0
GROUND_TEXTURE_PIXELS = 2048
GROUND_EXTENT = 1500.0
#: Haze over the far ground: clear within HAZE_CLEAR of the middle of the path (m), then
#: thickening with distance over HAZE_DISTANCE (m) toward HAZE_OPACITY; HAZE_LIFT (m) above
#: the ground.  A clear day's visibility is 20-40 km (Koschmieder: contrast falls to 2 % at
#: 3.9 extinction lengths), far more than the 1.5 km of ground drawn, so the haze is
#: compressed into the ground that is there: a look, not a measurement.
HAZE_CLEAR = 150.0
HAZE_DISTANCE = 600.0
HAZE_OPACITY = 0.85
HAZE_LIFT = 0.05
#: Radius of the target spheres in wingspans (0.4 m for the 2.38 m eagle).
TARGET_RADIUS = 0.17

SKY_TOP, SKY_HORIZON = "#3f7fc8", "#d3e5f2"
TRAIL_COLOR = "#e8452c"
TARGET_COLOR = "#ffd400"
TARGET_POLE_COLOR = "#9b8a2a"
CAPTION_COLOR = "#ffffff"

Progress = Callable[[int, int], None]


class RenderError(RuntimeError):
    """Rendering cannot run here; the message names what to install."""


@dataclass(frozen=True)
class RenderStats:
    """What ``render`` wrote and how fast.

    Attributes
    ----------
    video : path of flight.mp4.
    filmstrip : path of filmstrip.png.
    gif : path of flight.gif, or None.
    frames : frames written to the video.
    fps : frame rate of the video, 1/s.
    seconds : wall time of the render loop (rendering, read-back and encoding), s.
    setup_seconds : wall time to build the scene and open the encoder, s.
    """

    video: Path
    filmstrip: Path
    gif: Path | None
    frames: int
    fps: float
    seconds: float
    setup_seconds: float

    @property
    def frames_per_second(self) -> float:
        """Render speed, frames per wall-clock second."""
        return self.frames / self.seconds if self.seconds > 0 else math.inf


# --- pure helpers (no rendering; tested on their own) -------------------------------------------


def parse_size(text: str) -> tuple[int, int]:
    """``"WIDTHxHEIGHT"`` (pixels, e.g. ``"1920x1080"``) as (width, height).

    Raises ``ValueError`` naming the accepted form unless both are even integers from
    ``VIDEO_SIZE_MIN`` to ``VIDEO_SIZE_MAX`` (H.264 in yuv420p needs even sizes).
    """
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if m is None:
        raise ValueError(
            f"--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 1280x720 or 1920x1080"
        )
    size = int(m.group(1)), int(m.group(2))
    check_size(size)
    return size


def check_size(size: tuple[int, int]) -> None:
    """Raise ``ValueError`` unless ``size`` is a valid (width, height) of the video."""
    w, h = size
    for name, v in (("width", w), ("height", h)):
        if not (VIDEO_SIZE_MIN <= v <= VIDEO_SIZE_MAX) or v % 2:
            raise ValueError(
                f"--size {w}x{h}: the {name} {v} must be an even number of pixels from "
                f"{VIDEO_SIZE_MIN} to {VIDEO_SIZE_MAX}"
            )


def check_camera(camera: str) -> None:
    """Raise ``ValueError`` listing the presets unless ``camera`` is one of them."""
    if camera not in CAMERA_PRESETS:
        raise ValueError(
            f"--camera {camera!r}: unknown camera preset; choose one of "
            + ", ".join(CAMERA_PRESETS)
        )


def check_antialias(antialias: str) -> None:
    """Raise ``ValueError`` listing the choices unless ``antialias`` is one of ``ANTIALIAS``."""
    if antialias not in ANTIALIAS:
        raise ValueError(
            f"--antialias {antialias!r}: unknown; choose one of " + ", ".join(ANTIALIAS)
        )


def smooth_edges(img: np.ndarray, boxes: list[tuple[int, int, int, int]]) -> None:
    """Anti-alias ``img`` ((h, w, 3) uint8, in place) inside ``boxes`` (row0, row1, col0, col1).

    Within each box, a pixel whose luminance differs from one of its four neighbours by more
    than ``EDGE_CONTRAST`` takes the 3 x 3 tent-filtered (1 2 1) colour around it: the stairs
    of a drawn edge blend into a ramp, and flat or gently shaded areas stay as they are.
    """
    h, w = img.shape[:2]
    for r0, r1, c0, c1 in boxes:
        r0, r1, c0, c1 = max(r0, 1), min(r1, h - 1), max(c0, 1), min(c1, w - 1)
        if r1 <= r0 or c1 <= c0:
            continue
        pad = img[r0 - 1 : r1 + 1, c0 - 1 : c1 + 1].astype(np.float32)
        lum = pad @ np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
        mid = lum[1:-1, 1:-1]
        step = np.maximum.reduce(
            [
                np.abs(mid - lum[:-2, 1:-1]),
                np.abs(mid - lum[2:, 1:-1]),
                np.abs(mid - lum[1:-1, :-2]),
                np.abs(mid - lum[1:-1, 2:]),
            ]
        )
        edge = step > EDGE_CONTRAST
        if not np.any(edge):
            continue
        rows = pad[:-2] + 2.0 * pad[1:-1] + pad[2:]  # (1 2 1) down, then across
        tent = (rows[:, :-2] + 2.0 * rows[:, 1:-1] + rows[:, 2:]) / 16.0
        region = img[r0:r1, c0:c1]
        region[edge] = np.rint(tent[edge]).astype(np.uint8)


def frame_steps(flight: Flight, fps: float | None = None) -> tuple[np.ndarray, float]:
    """Flight steps shown by each video frame, and the video's frame rate.

    By default every step is a frame and the video runs at 1/dt frames per second, i.e. in
    real time.  With ``fps`` given, frames are taken at times k/fps (nearest step), so the video
    still runs in real time.

    Parameters
    ----------
    flight : the flight.
    fps : frame rate, 1/s, or None for 1/dt.

    Returns
    -------
    steps : (frames,) int step indices into the flight's arrays.
    fps : the frame rate, 1/s.
    """
    dt = flight.scenario.simulation.dt
    n = len(flight.t)
    if fps is None:
        return np.arange(n), 1.0 / dt
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps = {fps}: must be a positive number of frames per second")
    frames = int(math.floor(flight.duration * fps + 1e-9)) + 1
    steps = np.rint(np.arange(frames) / fps / dt).astype(np.int64)
    return np.clip(steps, 0, n - 1), float(fps)


def ground_level(flight: Flight) -> float:
    """Height Y of the drawn ground (m).

    World Y = 0 is the ground (the scenarios start the bird from a perch above it), unless the
    flight goes lower: then the ground is drawn ``GROUND_CLEARANCE`` below the lowest point.
    A flight that ended on the ground or its perch (``core.landing``) has it where the
    scenario puts it, ``simulation.ground`` (its last step lies at most ``TOUCH_DEPTH`` below).
    """
    ground, low = flight.scenario.simulation.ground, float(np.min(flight.y))
    if flight.end in ("landed", "ground", "perch crash") and low >= ground - TOUCH_DEPTH:
        return ground
    return min(0.0, low - GROUND_CLEARANCE)


def wingspan(flight: Flight) -> float:
    """Tip-to-tip span of the bird with its wings spread (m): the body's width plus both
    wings' secondaries and primaries (the core's planform)."""
    scn = flight.scenario
    return 2.0 * (
        scn.bird.body.half_width + scn.wing.semispan_secondaries + scn.wing.semispan_primaries
    )


def sun_direction(heading: float) -> np.ndarray:
    """Unit vector from the ground toward the sun (world frame) for a flight of ``heading``."""
    el, az = SUN_ELEVATION, SUN_AZIMUTH
    return np.array(
        [heading * math.sin(az) * math.cos(el), math.sin(el), heading * math.cos(az) * math.cos(el)]
    )


def project_to_ground(points: np.ndarray, sun: np.ndarray, ground: float) -> np.ndarray:
    """``points`` (n, 3) moved along the sun's rays ``sun`` (unit, toward the sun) onto the
    plane Y = ``ground`` (m): where their shadows fall."""
    s = (points[:, 1] - ground) / sun[1]
    out = points - s[:, None] * sun[None, :]
    out[:, 1] = ground
    return out


def smooth(y: np.ndarray, window: int) -> np.ndarray:
    """Centred running mean of ``y`` over ``window`` samples (made odd).

    The ends are padded by point reflection (2 y0 - y[k]), which keeps a linear trend
    unbiased up to the first and last sample.
    """
    w = int(window) | 1
    if w <= 1 or len(y) < 2:
        return np.asarray(y, dtype=float).copy()
    half = min(w // 2, len(y) - 1)
    w = 2 * half + 1
    head = 2 * y[0] - y[1 : half + 1][::-1]
    tail = 2 * y[-1] - y[-half - 1 : -1][::-1]
    return np.convolve(np.concatenate([head, y, tail]), np.ones(w) / w, mode="valid")


class CameraTrack(NamedTuple):
    """Camera of every step: the point aimed at, the camera's position (both (steps, 3), m,
    world frame) and its vertical view angle ((steps,), rad)."""

    focus: np.ndarray
    eye: np.ndarray
    view_angle: np.ndarray


def camera_track(flight: Flight, camera: str = "follow") -> CameraTrack:
    """Where the camera ``camera`` (one of ``CAMERA_PRESETS``) is and looks at every step.

    Every camera aims at the bird's X and at its height Y smoothed (``smooth``) over the whole
    number of wingbeats nearest ``CAMERA_SMOOTHING`` seconds (at least one), so the bird stays
    centred while its rise and fall within a beat shows.  A moving camera sits its preset's
    distance (in wingspans, ``wingspan``) from that point at its elevation and azimuth (the
    bird's right side is +z for heading +1 and -z for heading -1; a 3-D flight's camera aims
    at its Z too and measures the azimuth from its ground track, ``track_directions``, and
    the observer stands to the right of the mean course); ``orbit`` turns its azimuth
    by a full turn every ``turn_period``.  Near the ground the aim point rises so that the eye
    stays ``CAMERA_GROUND_CLEARANCE`` wingspans above it.  The ``observer`` stands still on the ground beside
    the middle of the path, on the bird's right, and zooms so that the frame's height at the
    bird is ``OBSERVER_FRAME_HEIGHT`` wingspans (within ``OBSERVER_VIEW_ANGLE_RANGE``).
    """
    check_camera(camera)
    scn = flight.scenario
    dt = scn.simulation.dt
    h = scn.initial.heading
    span = wingspan(flight)
    period = 1.0 / scn.beat.frequency
    window = max(1, round(CAMERA_SMOOTHING / period)) * period  # whole beats: cancels the beat
    samples = int(round(window / dt))
    y = smooth(flight.y, samples)
    n = len(y)
    three_d = flight.sixdof
    z = flight.z
    focus = np.stack([flight.x, y, z if three_d else np.zeros_like(y)], axis=1)
    # The bird's forward and right directions over the ground ((n, 3), unit, horizontal): the
    # heading's +-X in the plane; in 3-D the ground track's (``track_directions``).
    if three_d:
        fwd = track_directions(flight, samples)
    else:
        fwd = np.tile([float(h), 0.0, 0.0], (n, 1))
    right = np.stack([-fwd[:, 2], np.zeros(n), fwd[:, 0]], axis=1)  # fwd x Y
    if camera == "observer":
        ground = ground_level(flight)
        side = max(OBSERVER_OFFSET * span, float(np.mean(flight.y)) - ground)
        x_mid = 0.5 * (float(np.min(flight.x)) + float(np.max(flight.x)))
        if three_d:  # beside the middle of the ground track, to the right of its mean course
            z_mid = 0.5 * (float(np.min(z)) + float(np.max(z)))
            course = np.mean(right, axis=0)
            course = course / max(float(np.linalg.norm(course)), 1e-12)
            eye = np.tile([x_mid + side * course[0], ground + OBSERVER_EYE_HEIGHT,
                           z_mid + side * course[2]], (n, 1))  # fmt: skip
        else:
            eye = np.tile([x_mid, ground + OBSERVER_EYE_HEIGHT, h * side], (n, 1))
        dist = np.linalg.norm(focus - eye, axis=1)
        lo, hi = OBSERVER_VIEW_ANGLE_RANGE
        angle = np.clip(2.0 * np.arctan(0.5 * OBSERVER_FRAME_HEIGHT * span / dist), lo, hi)
        return CameraTrack(focus, eye, angle)
    preset = CAMERAS[camera]
    az = np.full(n, preset.azimuth)
    if preset.turn_period > 0:
        az = az + 2.0 * math.pi * (np.asarray(flight.t) - float(flight.t[0])) / preset.turn_period
    el = preset.elevation
    if three_d:
        up = np.array([0.0, 1.0, 0.0])
        direction = (
            (np.sin(az) * math.cos(el))[:, None] * fwd
            + math.sin(el) * up
            + (np.cos(az) * math.cos(el))[:, None] * right
        )
    else:  # the same for fwd = (h, 0, 0), right = (0, 0, h), written as before (bit for bit)
        direction = np.stack(
            [
                h * np.sin(az) * math.cos(el),
                np.full(n, math.sin(el)),
                h * np.cos(az) * math.cos(el),
            ],
            axis=1,
        )
    lowest = (
        ground_level(flight)
        + CAMERA_GROUND_CLEARANCE * span
        - preset.distance * span * direction[:, 1]
    )
    focus[:, 1] = np.maximum(focus[:, 1], lowest)  # the eye above the ground
    eye = focus + preset.distance * span * direction
    return CameraTrack(focus, eye, np.full(n, CAMERA_VIEW_ANGLE))


def track_directions(flight: Flight, window: int) -> np.ndarray:
    """Unit horizontal directions (steps, 3) of a 3-D flight's ground track: its ground
    velocity's (vx, 0, vz) smoothed over ``window`` samples (``smooth``: a beat's sway of
    the track cancels), so the moving cameras swing round with the bird's course and not with
    each beat.  Where the bird barely moves over the ground (under ``TRACK_LEAST_SPEED``) the
    nose's horizontal direction stands in, and if the nose points straight up or down the
    direction before it."""
    vx = smooth(np.asarray(flight.vx, dtype=float), window)
    vz = smooth(np.asarray(flight.vz, dtype=float), window)
    nose = R.quaternion_matrices(R.attitudes(flight))[:, :, 0]
    out = np.stack([vx, np.zeros_like(vx), vz], axis=1)
    slow = np.hypot(vx, vz) < TRACK_LEAST_SPEED
    out[slow] = nose[slow] * [1.0, 0.0, 1.0]
    length = np.linalg.norm(out, axis=1)
    last = np.array([float(flight.scenario.initial.heading), 0.0, 0.0])
    for i in range(len(out)):  # a vertical nose while hovering: keep the last direction
        if length[i] > 1e-9:
            last = out[i] / length[i]
        out[i] = last
    return out


def filmstrip_frames(n_frames: int, count: int = FILMSTRIP_FRAMES) -> np.ndarray:
    """Indices of ``count`` video frames evenly spread from the first to the last."""
    count = max(1, min(count, n_frames))
    return np.unique(np.rint(np.linspace(0, n_frames - 1, count)).astype(np.int64))


def info_lines(flight: Flight, ground: float) -> list[str]:
    """The line of figures under the picture at every step: speed, height above the drawn
    ``ground``, climb and body angles; a 3-D flight's speed and climb count vz and its bank
    (roll, right wing down positive) follows."""
    speed, climb = flight.speed, np.degrees(flight.climb_angle)
    body = np.degrees(flight.body_angle)
    lines = [
        f"speed {speed[i]:5.1f} m/s   height {flight.y[i] - ground:5.1f} m   "
        f"climb {climb[i]:+5.1f} deg   body {body[i]:+5.1f} deg"
        for i in range(len(flight.t))
    ]
    if flight.sixdof:
        from ..core.columns import SIXDOF_COLUMNS

        roll = next(c for c in SIXDOF_COLUMNS if c.name == "roll_deg").values(flight)
        lines = [f"{a}   bank {b:+5.1f} deg" for a, b in zip(lines, roll, strict=True)]
    return lines


def caption(flight: Flight, i: int) -> str:
    """One line naming the time, phase and stroke of step ``i``."""
    phases = flight.scenario.phases
    k = int(flight.diag(K.D_PHASE)[i])
    mode = phases[k].mode if 0 <= k < len(phases) else f"phase {k}"
    stroke = {1: "downstroke", 2: "upstroke"}.get(int(flight.diag(K.D_STROKE)[i]))
    return f"t = {flight.t[i]:.2f} s  {mode}" + (f" ({stroke})" if stroke else "")


def _bandpass_noise(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    """Periodic (n, n) noise with a 1/f amplitude spectrum between ``lo`` and ``hi`` cycles per
    tile, zero mean, unit standard deviation.  Periodic, so the tiles join without a seam."""
    f = np.fft.fftfreq(n) * n
    fr = np.hypot(f[:, None], f[None, : n // 2 + 1])
    spectrum = np.fft.rfft2(rng.standard_normal((n, n)))
    spectrum *= ((fr >= lo) & (fr < hi)) / np.maximum(fr, 1.0)
    x = np.fft.irfft2(spectrum, s=(n, n))
    return (x - x.mean()) / x.std()


@functools.lru_cache(maxsize=2)
def ground_texture(n: int = GROUND_TEXTURE_PIXELS, seed: int = 12) -> np.ndarray:
    """The meadow: one (n, n, 3) uint8 tile of ``GROUND_TILE`` metres, repeating seamlessly.

    Made of noise in three bands of scale (``_bandpass_noise``): patches of 16-128 m mix a
    green and a drier, yellower grass; clumps of 2-16 m and tufts below 2 m vary the
    brightness.  Noise has no regular pattern to beat against the pixel grid (a checkerboard
    does), and its finest band carries little contrast, so the mip-mapped far ground settles
    to its mean colour instead of shimmering.  The base green is the "foliage" patch of the
    ColorChecker chart (sRGB 87, 108, 67).
    """
    rng = np.random.default_rng(seed)
    cycles = GROUND_TILE  # cycles per tile of a 1 m wave
    patches = _bandpass_noise(rng, n, cycles / 128.0, cycles / 16.0)
    detail = 0.7 * _bandpass_noise(rng, n, cycles / 16.0, cycles / 2.0)
    detail += 0.5 * _bandpass_noise(rng, n, cycles / 2.0, n / 2.0)
    green = np.array([87.0, 108.0, 67.0])
    dry = np.array([128.0, 124.0, 78.0])
    mix = 1.0 / (1.0 + np.exp(-2.5 * (patches - 0.8)))  # mostly green, some dry patches
    rgb = green + mix[..., None] * (dry - green)
    rgb *= (1.0 + 0.07 * patches + 0.09 * detail)[..., None]
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8)


# --- environment checks -------------------------------------------------------------------------


def check_backends() -> None:
    """Raise ``RenderError`` naming the package to install if ffmpeg, pyvista or EGL is missing.

    Also makes VTK use its EGL off-screen window unless ``VTK_DEFAULT_OPENGL_WINDOW`` already
    names another (what ``scripts/env.sh`` sets), so that no X display is needed.
    """
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as err:
        raise RenderError(
            f"no ffmpeg for writing the video ({err}); install the Python package imageio-ffmpeg "
            "(pip install imageio-ffmpeg, or pip install -e '.[render]')"
        ) from None
    window = os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    if window == "vtkEGLRenderWindow":
        try:
            ctypes.CDLL("libEGL.so.1")
        except OSError as err:
            raise RenderError(
                f"no EGL library for off-screen rendering ({err}); install the apt packages "
                "libegl1 and libegl-mesa0 (apt-get install libegl1 libegl-mesa0)"
            ) from None
    try:
        import imageio  # noqa: F401
        import pyvista  # noqa: F401
    except ImportError as err:
        raise RenderError(
            f"a rendering package is missing ({err}); pip install pyvista imageio "
            "(or pip install -e '.[render]')"
        ) from None


# --- the bird's parts ---------------------------------------------------------------------------


def vertex_parts(part_ids: np.ndarray, faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """Index into ``export.mesh.PARTS`` of every vertex, from part ids given per vertex or per
    face (a vertex of a face takes that face's part; the parts share no vertices)."""
    ids = np.asarray(part_ids).astype(np.int64)
    if len(ids) == n_vertices:
        return ids
    if len(ids) == len(faces):
        out = np.full(n_vertices, -1, dtype=np.int64)
        for k in range(3):
            out[faces[:, k]] = ids
        return out
    raise RenderError(
        f"export.mesh.world_mesh returned {len(ids)} part ids for {n_vertices} vertices and "
        f"{len(faces)} faces; expected one a face or one a vertex"
    )


# --- the scene ----------------------------------------------------------------------------------


def _texture(pv: Any) -> Any:
    tex = pv.Texture(ground_texture())
    tex.repeat = True
    tex.interpolate = True
    tex.mipmap = True
    # Plain trilinear filtering.  VTK's default 4x anisotropic filtering keeps the far ground
    # sharper but costs Mesa's software rasteriser about 5x the frame time (measured 290 ms
    # against 56 ms a frame at 1280x720); the blur it leaves toward the horizon reads as haze.
    tex.SetMaximumAnisotropicFiltering(1.0)
    return tex


def _haze_ring(pv: Any, x_mid: float, ground: float, z_mid: float = 0.0) -> Any:
    """The haze over the far ground: an annulus at ``ground`` + ``HAZE_LIFT`` around
    (``x_mid``, ``z_mid``) from ``HAZE_CLEAR`` to ``GROUND_EXTENT``, RGBA per vertex (the horizon's
    colour, opacity rising as 1 - exp(-d / HAZE_DISTANCE) beyond ``HAZE_CLEAR``)."""
    from matplotlib.colors import to_rgb

    radii = np.geomspace(HAZE_CLEAR, GROUND_EXTENT * math.sqrt(2.0), 24)
    around = 96
    ang = np.linspace(0.0, 2.0 * math.pi, around, endpoint=False)
    rr, aa = np.meshgrid(radii, ang, indexing="ij")
    pts = np.column_stack(
        [x_mid + (rr * np.cos(aa)).ravel(), np.full(rr.size, ground + HAZE_LIFT),
         z_mid + (rr * np.sin(aa)).ravel()]
    )  # fmt: skip
    quads = []
    for i in range(len(radii) - 1):
        for j in range(around):
            a, b = i * around + j, i * around + (j + 1) % around
            quads.append([4, a, a + around, b + around, b])  # counter-clockwise from above
    ring = pv.PolyData(pts, np.array(quads, dtype=np.int64).ravel())
    alpha = HAZE_OPACITY * (1.0 - np.exp(-(rr.ravel() - HAZE_CLEAR) / HAZE_DISTANCE))
    rgb = np.tile(np.array(to_rgb(SKY_HORIZON)) * 255.0, (rr.size, 1))
    ring.point_data["rgba"] = np.column_stack([rgb, 255.0 * alpha]).astype(np.uint8)
    return ring


def _text(p: Any, corner: str, size: int) -> Any:
    """A plain text actor in a corner of the picture (cheaper to change each frame than
    pyvista's corner annotation, which fits its font size on every render)."""
    import vtk
    from matplotlib.colors import to_rgb

    actor = vtk.vtkTextActor()
    prop = actor.GetTextProperty()
    prop.SetFontSize(size)
    prop.SetColor(*to_rgb(CAPTION_COLOR))
    prop.ShadowOn()
    prop.SetFontFamilyToArial()
    right, top = corner.endswith("right"), corner.startswith("upper")
    prop.SetJustificationToRight() if right else prop.SetJustificationToLeft()
    prop.SetVerticalJustificationToTop() if top else prop.SetVerticalJustificationToBottom()
    coord = actor.GetPositionCoordinate()
    coord.SetCoordinateSystemToNormalizedViewport()
    coord.SetValue(0.99 if right else 0.01, 0.985 if top else 0.015)
    p.renderer.AddViewProp(actor)
    return actor


class FlightScene:
    """The plotter, its actors and the per-frame update for one flight.

    Parameters
    ----------
    flight : the flight to show.
    size : (width, height) of the picture, pixels.
    camera : one of ``CAMERA_PRESETS``.
    trail : draw the path flown so far.
    targets : draw the scenario's targets.
    shadow : draw the bird's shadow on the ground.
    antialias : how edges are smoothed, one of ``ANTIALIAS`` (see there).
    """

    def __init__(
        self,
        flight: Flight,
        size: tuple[int, int] = VIDEO_SIZE,
        camera: str = "follow",
        trail: bool = True,
        targets: bool = True,
        shadow: bool = True,
        antialias: str = "edges",
    ) -> None:
        check_camera(camera)
        check_antialias(antialias)
        check_size(size)
        check_backends()
        import pyvista as pv
        from matplotlib.colors import to_rgb

        from .appearance import paint
        from .mesh import model as bird_model
        from .mesh import vertex_normals, world_mesh

        flight = drawn(flight)  # a touchdown's last frame: the feet on the surface
        self.flight = flight
        self._world_mesh = world_mesh
        self._normals = vertex_normals
        self.track = camera_track(flight, camera)
        self.ground = ground_level(flight)
        self.span = wingspan(flight)
        self.sun = sun_direction(float(flight.scenario.initial.heading))
        p = pv.Plotter(off_screen=True, window_size=list(size), lighting="none")
        self.plotter = p
        # Anti-aliasing (ANTIALIAS): MSAA costs Mesa's software rasteriser every sample of the
        # full-screen sky and ground; FXAA is set on the VTK renderer directly (pyvista's
        # enable_anti_aliasing("fxaa") swaps in SSAA under EGL); "edges" is done on the picture.
        p.disable_anti_aliasing()
        p.renderer.SetUseFXAA(antialias == "fxaa")
        self.antialias = antialias
        ren = p.renderer  # sky: VTK's vertical gradient background, horizon colour at the bottom
        ren.SetBackground(*to_rgb(SKY_HORIZON))
        ren.SetBackground2(*to_rgb(SKY_TOP))
        ren.GradientBackgroundOn()
        # The haze is the only translucent actor and lies flat on the ground, so plain alpha
        # blending draws it right; VTK's default order-independent translucency costs Mesa
        # about 15 ms a frame more at 1280x720 (measured).
        ren.SetUseOIT(False)
        # Sunlight (warm, from the sun), skylight (blue, from above) and light bounced off the
        # meadow (dim, from below); the bird is the only lit actor.
        for direction, color, intensity in (
            (self.sun, (1.0, 0.95, 0.86), 1.0),
            (np.array([0.0, 1.0, 0.0]), (0.72, 0.82, 1.0), 0.45),
            (np.array([0.0, -1.0, 0.0]), (0.78, 0.76, 0.66), 0.3),
        ):
            light = pv.Light(
                position=tuple(direction), focal_point=(0.0, 0.0, 0.0), color=color,
                intensity=intensity, light_type="scene light",
            )  # fmt: skip
            light.positional = False
            p.add_light(light)

        # Ground: one large quad, texture coordinates in tiles of GROUND_TILE metres.
        x_mid = 0.5 * (float(np.min(flight.x)) + float(np.max(flight.x)))
        z_all = flight.z
        z_mid = 0.5 * (float(np.min(z_all)) + float(np.max(z_all)))  # 0 for a planar flight
        e = GROUND_EXTENT
        corners = np.array(
            [[x_mid - e, z_mid - e], [x_mid + e, z_mid - e], [x_mid + e, z_mid + e],
             [x_mid - e, z_mid + e]], dtype=float
        )  # fmt: skip
        plane = pv.PolyData(
            np.column_stack([corners[:, 0], np.full(4, self.ground), corners[:, 1]]),
            np.array([4, 0, 3, 2, 1]),  # counter-clockwise seen from above
        )
        plane.active_texture_coordinates = corners / GROUND_TILE
        tex = _texture(pv)
        # The ground's far edge, for smoothing the horizon: points along its four sides.
        u = np.linspace(0.0, 1.0, 65)[:, None]
        rim = [a + u * (b - a) for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True)]
        rim_xz = np.concatenate(rim)
        self._ground_rim = np.column_stack(
            [rim_xz[:, 0], np.full(len(rim_xz), self.ground), rim_xz[:, 1]]
        )
        # Unlit: a flat plane under a sun is lit evenly anyway (the texture's colours are those
        # of sunlit grass), and skipping the lights saves Mesa time.
        self.ground_actor = p.add_mesh(plane, texture=tex, lighting=False)

        # Haze: a flat ring just above the ground, clear within HAZE_CLEAR of the middle of the
        # path and thickening outward to HAZE_OPACITY of the horizon's colour at the ground's
        # edge, so the far ground fades into the sky as it does through air.
        self.haze = p.add_mesh(_haze_ring(pv, x_mid, self.ground, z_mid), scalars="rgba", rgba=True,
                               lighting=False)  # fmt: skip

        v, f, ids = world_mesh(flight, 0)
        v = np.asarray(v, dtype=float)
        self._faces = np.asarray(f, dtype=np.int64)
        self._n_vertices = len(v)
        cells = np.hstack([np.full((len(f), 1), 3), self._faces]).astype(np.int64).ravel()

        # Shadow: the bird's mesh flattened onto the ground along the sun's rays, showing the
        # ground's texture at SHADOW_LIGHT of its brightness.  Opaque, so where parts overlap in
        # the shadow it is no darker; culled faces are those turned away from the sun (after the
        # projection they wind clockwise seen from above), which halves the drawing.
        self.shadow: Any = None
        if shadow:
            self.shadow_mesh = pv.PolyData(project_to_ground(v, self.sun, self.ground), cells)
            self.shadow_mesh.active_texture_coordinates = np.zeros((len(v), 2))
            self.shadow = p.add_mesh(
                self.shadow_mesh,
                texture=tex,
                color=(SHADOW_LIGHT,) * 3,
                lighting=False,
                culling="back",
            )

        self._target_actors = []
        self._target_points: np.ndarray | None = None
        if targets and flight.scenario.targets:
            t = np.array(flight.scenario.target_points, dtype=float)
            r = TARGET_RADIUS * self.span
            self._target_points = np.concatenate(
                [np.column_stack([t[:, 0] + dx, t[:, 1] + dy, t[:, 2] + dz])
                 for dx in (-r, r) for dy in (-r, r) for dz in (-r, r)]
            )  # fmt: skip
        if targets:
            radius = TARGET_RADIUS * self.span
            for tx, ty, tz in flight.scenario.target_points:
                sphere = pv.Sphere(radius=radius, center=(tx, ty, tz))
                self._target_actors.append(
                    p.add_mesh(sphere, color=TARGET_COLOR, smooth_shading=True, specular=0.3)
                )
                pole = pv.Line((tx, ty - radius, tz), (tx, self.ground, tz))
                self._target_actors.append(
                    p.add_mesh(pole, color=TARGET_POLE_COLOR, line_width=2, lighting=False)
                )

        # Trail: the whole path as one polyline; points not yet flown sit on the bird.
        self.path = np.stack([flight.x, flight.y, flight.z], axis=1)
        self.trail: Any = None
        if trail:
            self.trail = pv.lines_from_points(self.path.copy())
            self.trail_actor = p.add_mesh(
                self.trail, color=TRAIL_COLOR, line_width=3, lighting=False
            )

        # The bird.
        self.bird = pv.PolyData(v.copy(), cells)
        self.parts = vertex_parts(ids, self._faces, len(v))
        # The glTF file's palette: the scenario's [appearance] atlas, as a texture on the
        # mesh's texture coordinates (glTF's v runs down the image, VTK's up), so the
        # feathers' rows, shafts and bars show between the vertices too.
        self.bird.point_data["Normals"] = vertex_normals(v, self._faces)
        self.bird.point_data.active_normals_name = "Normals"
        uv = bird_model(flight.scenario).uv
        self.bird.active_texture_coordinates = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])
        # pyvista stores the image's top row at VTK's t = 1: the atlas goes in as painted.
        atlas = pv.Texture(np.rint(paint(flight.scenario)[0] * 255).astype(np.uint8))
        atlas.interpolate = True
        atlas.mipmap = True
        self.bird_actor = p.add_mesh(
            self.bird,
            texture=atlas,
            smooth_shading=False,  # normals are ours and updated each frame
            ambient=0.25,
            diffuse=0.9,
            specular=0.08,
            specular_power=12,
        )

        self._info = info_lines(flight, self.ground)
        self.label = _text(p, "upper_left", max(10, size[1] // 40))
        self.info = _text(p, "lower_left", max(8, size[1] // 52))
        title = _text(p, "upper_right", max(8, size[1] // 52))
        title.SetInput(f"{flight.scenario.name} ({flight.scenario.control.model} model)")
        self._overlays = (self.label, self.info, title)
        self._pixels: Any = None
        cam = p.camera
        cam.up = (0.0, 1.0, 0.0)
        p.show(auto_close=False, interactive=False)
        if p.ren_win is None or not p.ren_win.SupportsOpenGL():
            raise RenderError(
                "VTK could not open an OpenGL context; install the apt packages libegl1 and "
                "libegl-mesa0 (Mesa's software renderer) and set "
                "VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow (source scripts/env.sh)"
            )

    def pose(self, i: int) -> None:
        """Pose the scene at flight step ``i`` (bird, shadow, trail, camera, captions)."""
        flight = self.flight
        v, _, _ = self._world_mesh(flight, i)
        v = np.asarray(v, dtype=float)
        if len(v) != self._n_vertices:
            raise RenderError(
                f"export.mesh.world_mesh returned {len(v)} vertices at step {i} but "
                f"{self._n_vertices} at step 0; the video needs a fixed topology"
            )
        np.asarray(self.bird.points)[:] = v
        np.asarray(self.bird.point_data["Normals"])[:] = self._normals(v, self._faces)
        self.bird.GetPoints().Modified()
        self.bird.GetPointData().GetNormals().Modified()
        self.bird.Modified()

        if self.shadow is not None:
            flat = project_to_ground(v, self.sun, self.ground + SHADOW_LIFT)
            np.asarray(self.shadow_mesh.points)[:] = flat
            tc = self.shadow_mesh.GetPointData().GetTCoords()
            tcoords = np.asarray(self.shadow_mesh.active_texture_coordinates)
            tcoords[:] = flat[:, [0, 2]] / GROUND_TILE
            self.shadow_mesh.GetPoints().Modified()
            tc.Modified()
            self.shadow_mesh.Modified()

        if self.trail is not None:
            pts = np.asarray(self.trail.points)  # a view: writes go to the VTK array
            pts[: i + 1] = self.path[: i + 1]
            pts[i + 1 :] = self.path[i]
            self.trail.GetPoints().Modified()
            self.trail.Modified()

        self.label.SetInput(caption(flight, i))
        self.info.SetInput(self._info[i])
        cam = self.plotter.camera
        focus, eye = self.track.focus[i], self.track.eye[i]
        cam.focal_point = tuple(focus)
        cam.position = tuple(eye)
        cam.up = (0.0, 1.0, 0.0)
        cam.view_angle = math.degrees(float(self.track.view_angle[i]))
        dist = float(np.linalg.norm(eye - focus))
        cam.clipping_range = (max(0.02, 0.05 * dist), 4.0 * GROUND_EXTENT)

    def show(self, i: int) -> np.ndarray:
        """Pose the scene at flight step ``i`` and return the picture, (height, width, 3) uint8."""
        self.pose(i)
        return self.picture()

    def picture(self, overlays: bool = True) -> np.ndarray:
        """Render the scene as posed now, with or without the text overlays."""
        for actor in self._overlays:
            actor.SetVisibility(overlays)
        self.plotter.render()
        import vtk
        from vtkmodules.util.numpy_support import vtk_to_numpy

        win: Any = self.plotter.ren_win
        w, h = win.GetSize()
        if self._pixels is None:
            self._pixels = vtk.vtkUnsignedCharArray()
        win.GetPixelData(0, 0, w - 1, h - 1, 0, self._pixels, 0)  # the back buffer, just drawn
        img = np.ascontiguousarray(vtk_to_numpy(self._pixels).reshape(h, w, 3)[::-1])
        if self.antialias == "edges":
            smooth_edges(img, self._edge_boxes(w, h))
        return img

    def _edge_boxes(self, w: int, h: int) -> list[tuple[int, int, int, int]]:
        """Where the picture has drawn edges to smooth: the box around the bird (and its
        shadow, and the targets) and the band of rows the ground's far edge crosses."""
        boxes = []
        pts = [np.asarray(self.bird.points)]
        if self.shadow is not None:
            pts.append(np.asarray(self.shadow_mesh.points))
        if self._target_points is not None:
            pts.append(self._target_points)
        for p in pts:
            px, front = self._project(p)
            px = px[front]
            if len(px):
                c0, r0 = np.floor(px.min(axis=0)).astype(int) - 2
                c1, r1 = np.ceil(px.max(axis=0)).astype(int) + 3
                boxes.append((int(r0), int(r1), int(c0), int(c1)))
        px, front = self._project(self._ground_rim)
        px = px[front & (px[:, 0] >= 0) & (px[:, 0] < w)]
        if len(px):
            boxes.append((int(px[:, 1].min()) - 3, int(px[:, 1].max()) + 4, 0, w))
        return boxes

    def _project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Picture coordinates (column, row from the top; (n, 2)) of world points (n, 3) for
        the camera as posed now, and which of them are in front of the camera."""
        win: Any = self.plotter.ren_win
        w, h = win.GetSize()
        cam = self.plotter.camera
        m = cam.GetCompositeProjectionTransformMatrix(w / h, -1.0, 1.0)
        mat = np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])
        hom = np.column_stack([points, np.ones(len(points))]) @ mat.T
        front = hom[:, 3] > 1e-9
        ndc = hom[:, :2] / np.where(front, hom[:, 3], 1.0)[:, None]
        px = np.column_stack([(ndc[:, 0] + 1.0) * 0.5 * w, (1.0 - ndc[:, 1]) * 0.5 * h])
        return px, front

    def to_pixels(self, points: np.ndarray) -> np.ndarray:
        """Picture coordinates (column, row from the top; (n, 2) float) of world points (n, 3),
        for the camera as posed now."""
        import vtk

        ren = self.plotter.renderer
        win: Any = self.plotter.ren_win
        _, h = win.GetSize()
        coord = vtk.vtkCoordinate()
        coord.SetCoordinateSystemToWorld()
        out = np.empty((len(points), 2))
        for k, pt in enumerate(np.asarray(points, dtype=float)):
            coord.SetValue(*pt)
            x, y = coord.GetComputedDoubleDisplayValue(ren)
            out[k] = x, h - 1 - y
        return out

    def close(self) -> None:
        self.plotter.close()


# --- writers ------------------------------------------------------------------------------------


def filmstrip_png(
    images: list[np.ndarray], labels: list[str], path: str | Path, title: str = ""
) -> None:
    """A grid of frames (5 a row), each labelled, like the paper's Figs 8-10.

    Parameters
    ----------
    images : frames, each (height, width, 3) uint8.
    labels : one caption per frame.
    path : the PNG to write.
    title : heading over the grid.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(5, len(images))
    rows = math.ceil(len(images) / cols)
    h, w = images[0].shape[:2]
    tile_w = 4.0  # inches at 100 dpi: 400 px a tile
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(cols * tile_w, rows * tile_w * h / w + 0.35 * rows + 0.5),
        dpi=100,
        squeeze=False,
    )
    for ax in axes.ravel():
        ax.axis("off")
    for ax, img, lab in zip(axes.ravel(), images, labels, strict=False):
        ax.imshow(img, interpolation="antialiased")
        ax.set_title(lab, fontsize=10)
    if title:
        fig.suptitle(title, fontsize=12)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def _centre_crop(img: np.ndarray, fraction: float) -> np.ndarray:
    """The middle ``fraction`` of ``img`` in both directions (the camera keeps the bird there)."""
    h, w = img.shape[:2]
    ch, cw = int(round(h * fraction)), int(round(w * fraction))
    top, left = (h - ch) // 2, (w - cw) // 2
    return img[top : top + ch, left : left + cw]


def _downscale(img: np.ndarray, width: int) -> np.ndarray:
    from PIL import Image

    h, w = img.shape[:2]
    height = int(round(h * width / w / 2)) * 2
    return np.asarray(Image.fromarray(img).resize((width, height), Image.Resampling.LANCZOS))


def gif_write(frames: list[np.ndarray], path: str | Path, frame_ms: float) -> None:
    """An endlessly looping GIF of ``frames`` ((height, width, 3) uint8 each).

    One 255-colour palette (Pillow's fast octree) made from eight frames spread over the
    clip serves every frame, undithered: the small white patches and the yellow cere keep
    their colours (a per-frame median cut gives them away to the greens and blues), and an
    unchanging palette lets the GIF compress better.
    """
    from PIL import Image

    ims = [Image.fromarray(f) for f in frames]
    sample = ims[:: max(1, len(ims) // 8)][:8]
    montage = Image.fromarray(np.concatenate([np.asarray(im) for im in sample], axis=0))
    palette = montage.quantize(colors=255, method=Image.Quantize.FASTOCTREE)
    pal = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in ims]
    pal[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=pal[1:],
        duration=int(round(frame_ms)),
        loop=0,
        optimize=True,
    )


def render(
    flight: Flight,
    folder: str | Path,
    fps: float | None = None,
    gif: bool = False,
    progress: Progress | None = None,
    *,
    camera: str = "follow",
    size: tuple[int, int] = VIDEO_SIZE,
    trail: bool = True,
    targets: bool = True,
    shadow: bool = True,
    antialias: str = "edges",
) -> RenderStats:
    """Write ``flight.mp4`` and ``filmstrip.png`` (and ``flight.gif``) into ``folder``.

    Parameters
    ----------
    flight : the flight.
    folder : output folder (normally the flight folder).
    fps : video frame rate, 1/s; default 1/dt (every step a frame). The video runs in real time.
    gif : also write a downscaled GIF of at most ``GIF_MAX_FPS`` frames per second.
    progress : called as ``progress(frames_done, frames_total)`` after each frame.
    camera : camera preset, one of ``CAMERA_PRESETS``.
    size : (width, height) of the video, pixels (even, ``VIDEO_SIZE_MIN`` to ``VIDEO_SIZE_MAX``).
    trail, targets, shadow : draw the path flown so far, the targets, the bird's shadow.
    antialias : how edges are smoothed, one of ``ANTIALIAS``.

    Raises
    ------
    ValueError
        If ``camera``, ``size`` or ``fps`` is not allowed (before anything is written).
    RenderError
        If ffmpeg, pyvista or EGL is missing (the message names the package to install).
    """
    check_camera(camera)
    check_size(size)
    check_antialias(antialias)
    check_backends()
    import imageio.v2 as iio

    from .atomic import atomic_path

    folder = Path(folder)
    flight = drawn(flight)  # ends at its touchdown, the feet on the surface
    steps, rate = frame_steps(flight, fps)
    strip_at = set(filmstrip_frames(len(steps)).tolist())
    gif_every = max(1, math.ceil(rate / GIF_MAX_FPS - 1e-9))
    t_setup = time.perf_counter()
    scene = FlightScene(
        flight, size, camera, trail=trail, targets=targets, shadow=shadow, antialias=antialias
    )
    strip: list[np.ndarray] = []
    strip_labels: list[str] = []
    gif_frames: list[np.ndarray] = []
    video = folder / "flight.mp4"
    try:
        with atomic_path(video) as tmp:
            writer = iio.get_writer(
                tmp,
                format="FFMPEG",
                mode="I",
                fps=rate,
                codec="libx264",
                pixelformat="yuv420p",
                quality=None,
                macro_block_size=2,  # sizes are even; 16 would rescale 1080 to 1088
                output_params=["-f", "mp4"],
                ffmpeg_params=[
                    "-crf",
                    str(VIDEO_CRF),
                    "-preset",
                    VIDEO_PRESET,
                    "-movflags",
                    "+faststart",
                ],
                ffmpeg_log_level="error",
            )
            setup = time.perf_counter() - t_setup
            t0 = time.perf_counter()
            with writer:
                for k, i in enumerate(steps):
                    img = scene.show(int(i))
                    writer.append_data(img)
                    if k in strip_at:  # the same view without the captions, closer
                        strip.append(_centre_crop(scene.picture(overlays=False), FILMSTRIP_CROP))
                        strip_labels.append(caption(flight, int(i)))
                    if gif and k % gif_every == 0:
                        gif_frames.append(_downscale(img, GIF_WIDTH))
                    if progress is not None:
                        progress(k + 1, len(steps))
            seconds = time.perf_counter() - t0
    finally:
        scene.close()
    strip_path = folder / "filmstrip.png"
    scn = flight.scenario
    with atomic_path(strip_path) as tmp:
        filmstrip_png(
            strip,
            strip_labels,
            tmp,
            f"{scn.name} ({scn.control.model} model): {len(strip)} frames of {flight.duration:.1f} s",
        )
    gif_path = None
    if gif:
        gif_path = folder / "flight.gif"
        with atomic_path(gif_path) as tmp:
            gif_write(gif_frames, tmp, 1000.0 * gif_every / rate)
    return RenderStats(video, strip_path, gif_path, len(steps), rate, seconds, setup)
