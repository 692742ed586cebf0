"""The bird's textures, painted in code from ``scn.appearance``: a colour atlas (sRGB) and a
tangent-space normal map of the feathers' relief, both PNG.

The atlas is one image shared by every part; ``mesh`` gives each vertex texture coordinates
inside its part's region (``REGIONS``) or its feather's cell (``feather_cell``):

    body, head (head and neck), beak, legs, tail_coverts   s along the part (0 at its front or
                                                           base), t around it (0 on top, 1 below)
    coverts                                                s along the span (shoulder 0), t over
                                                           the upper surface from the coverts' cut
                                                           (0) to the leading edge (0.5) and back
                                                           under the wing to the cut (1)
    feather cells                                          s along the feather (base 0), t across
                                                           (0.5 on the shaft): P1..Pn, S1..Sn,
                                                           then the rectrices from the centre out

Texture coordinates follow glTF: u to the right, v down from the top row of the image.
Colours in the file are sRGB (the glTF base-colour texture is sRGB by definition); nothing is
converted.  The noise is seeded, so the same scenario paints the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import struct
import zlib
from dataclasses import dataclass

import numpy as np

from ..core.memo import Recent
from ..core.params import Appearance, Scenario

SIZE = 512  # atlas width and height (px)
REGIONS: dict[str, tuple[float, float, float, float]] = {  # (u0, v0, u1, v1)
    "body": (0.0, 0.0, 0.5, 0.25),
    "head": (0.5, 0.0, 1.0, 0.25),
    "beak": (0.0, 0.25, 0.25, 0.3125),
    "legs": (0.25, 0.25, 0.5, 0.3125),
    "tail_coverts": (0.5, 0.25, 1.0, 0.3125),
    "coverts": (0.0, 0.3125, 1.0, 0.5),
}
FEATHER_AREA = (0.0, 0.5, 1.0, 1.0)
FEATHER_COLUMNS, FEATHER_ROWS = 8, 9  # up to 72 cells: 12 primaries + 30 secondaries + 12 pairs
MARGIN = 3.0 / SIZE  # cells keep this far inside their painted rectangle (no bleeding)
NORMAL_STRENGTH = 2.5  # slope scale of the relief (height in px units per px)
SOFT = 0.35  # relief of the small contour feathers relative to the flight feathers' shafts


def feather_cell(index: int) -> tuple[float, float, float, float]:
    """(u0, v0, u1, v1) of feather cell ``index`` (P1 = 0 ...), inside its painted rectangle."""
    if not 0 <= index < FEATHER_COLUMNS * FEATHER_ROWS:
        raise ValueError(
            f"feather cell {index} outside the atlas's {FEATHER_COLUMNS * FEATHER_ROWS}"
        )
    u0, v0, u1, v1 = FEATHER_AREA
    w, h = (u1 - u0) / FEATHER_COLUMNS, (v1 - v0) / FEATHER_ROWS
    c, r = index % FEATHER_COLUMNS, index // FEATHER_COLUMNS
    return (
        u0 + c * w + MARGIN,
        v0 + r * h + MARGIN,
        u0 + (c + 1) * w - MARGIN,
        v0 + (r + 1) * h - MARGIN,
    )


def rgb(hex_colour: str) -> np.ndarray:
    """sRGB in 0..1 of ``#rrggbb``."""
    h = hex_colour.lstrip("#")
    return np.array([int(h[i : i + 2], 16) for i in (0, 2, 4)], dtype=float) / 255.0


def _smooth(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3 - 2 * u)


def _step(x: np.ndarray, edge: float, soft: float) -> np.ndarray:
    """0 below ``edge``, 1 above, over a ramp ``soft`` wide."""
    return _smooth((x - edge) / soft + 0.5)


def _mix(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    return a * (1 - t[..., None]) + b * t[..., None]


def _grid(rect: tuple[float, float, float, float]) -> tuple[slice, slice, np.ndarray, np.ndarray]:
    """Pixel rows/columns of ``rect`` and the (s, t) of each pixel (0..1 over the rect)."""
    u0, v0, u1, v1 = rect
    c0, c1 = int(round(u0 * SIZE)), int(round(u1 * SIZE))
    r0, r1 = int(round(v0 * SIZE)), int(round(v1 * SIZE))
    s = ((np.arange(c0, c1) + 0.5) / SIZE - u0) / (u1 - u0)
    t = ((np.arange(r0, r1) + 0.5) / SIZE - v0) / (v1 - v0)
    ss, tt = np.meshgrid(s, t)
    return slice(r0, r1), slice(c0, c1), ss, tt


def _scales(s: np.ndarray, t: np.ndarray, n_s: float, n_t: float) -> np.ndarray:
    """Height of overlapping rows of small feathers (0..1), each row's tips toward +s."""
    row = np.floor(t * n_t)
    fs = (s * n_s + 0.5 * (row % 2)) % 1.0
    ft = (t * n_t) % 1.0
    return np.clip(1 - ((ft - 0.5) * 2) ** 2, 0, 1) ** 0.5 * (0.35 + 0.65 * fs)


#: The coverts' rows across each surface of the wing, from the leading edge back to the
#: coverts' cut: (the row's tips as a fraction of that band, feathers in the row for each
#: flight feather).  Marginal (two rows), lesser, median and greater coverts, the greater
#: ones one over each flight feather (Proctor & Lynch 1993, Manual of Ornithology); the row
#: widths are by eye from photographs of an eagle's upper wing.
COVERT_ROWS = ((0.12, 3.0), (0.24, 3.0), (0.42, 2.0), (0.66, 1.5), (1.0, 1.0))
#: Depth of a covert's rounded tip, in its row's width.
COVERT_TIP = 0.45


def covert_rows(s: np.ndarray, chord: np.ndarray, flight_feathers: int) -> tuple[np.ndarray, ...]:
    """Relief height (0..1) and brightness factor of the coverts' feathers at span fraction
    ``s`` (0 shoulder, 1 the coverts' end) and ``chord`` (0 leading edge, 1 the cut).

    Each row (``COVERT_ROWS``) lies over the one behind it, its feathers pointing back with
    rounded tips (every other row staggered by half a feather): a feather rises toward its
    tip, where it lies on the next row, and drops at the tip's outline, so that the normal map
    draws each outline; a shaft runs down its middle.  The feather's base, under the tips of
    the row ahead, is shaded, its tip a little paler, and each feather's tone varies a little
    (seeded by its place), so that the rows read as feathers in colour alone (a renderer
    without the normal map, the video's vertex colours)."""
    height = np.zeros_like(s)
    shade = np.ones_like(s)
    todo = np.ones(s.shape, dtype=bool)
    start = 0.0
    for k, (edge, per) in enumerate(COVERT_ROWS):
        width = edge - start
        n = max(1.0, per * flight_feathers)
        pos = s * n + 0.5 * (k % 2)
        b = 2.0 * (pos % 1.0) - 1.0  # across the feather, -1..1
        tip = edge - COVERT_TIP * width * b * b
        last = k == len(COVERT_ROWS) - 1
        here = todo & ((chord < tip) | last)
        base = start - COVERT_TIP * width  # hidden under the row ahead
        u = np.clip((chord - base) / np.maximum(tip - base, 1e-6), 0.0, 1.0)
        shaft = np.exp(-((b / 0.1) ** 2)) * (1 - 0.5 * u)
        h = 0.25 + 0.55 * u**0.8 + 0.2 * shaft
        ident = np.floor(pos) + 97.0 * k
        tone = 1.0 + 0.08 * (2.0 * ((np.sin(ident * 12.9898) * 43758.5453) % 1.0) - 1.0)
        sh = tone * (0.68 + 0.32 * _smooth(u / 0.5)) * (1 + 0.2 * _step(u, 0.9, 0.08))
        height = np.where(here, h, height)
        shade = np.where(here, sh, shade)
        todo &= ~here
        start = edge
    return height, shade


@dataclass(frozen=True)
class PaintInputs:
    """All that ``paint`` reads of a scenario: the appearance, the head's length, the length
    from the neck's base to the tip of the head (along the body axis, m) and, with two wing
    bars, the arm's share of the coverts' span.  The textures' cache and ``texture_key`` are
    keyed on these, so an edit of the mass or of the span leaves the textures as they are."""

    appearance: Appearance
    head_length: float
    head_span: float
    arm_share: float | None

    @classmethod
    def of(cls, scn: Scenario) -> PaintInputs:
        from . import rig as R

        lay = R.layout(scn)
        hd = scn.bird.head
        return cls(
            appearance=scn.appearance,
            head_length=hd.length,
            head_span=float(lay.head[0] + hd.length - lay.neck_base[0]),
            arm_share=(
                scn.wing.semispan_secondaries / lay.coverts_end
                if scn.appearance.wing_bars >= 2
                else None
            ),
        )

    def key(self) -> str:
        text = json.dumps(
            [
                self.appearance.model_dump(mode="json"),
                self.head_length,
                self.head_span,
                self.arm_share,
            ]
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def texture_key(scn: Scenario) -> str:
    """What the textures of ``scn``'s bird are painted from (``PaintInputs``), hashed: equal
    keys, the same PNG bytes."""
    return PaintInputs.of(scn).key()


def paint(scn: Scenario | PaintInputs) -> tuple[np.ndarray, np.ndarray]:
    """The colour atlas (SIZE, SIZE, 3) sRGB 0..1 and the relief's height (SIZE, SIZE) 0..1."""
    inp = scn if isinstance(scn, PaintInputs) else PaintInputs.of(scn)
    ap = inp.appearance
    rng = np.random.default_rng(12)
    img = np.zeros((SIZE, SIZE, 3))
    height = np.zeros((SIZE, SIZE))
    noise = rng.normal(0.0, 1.0, (SIZE, SIZE))
    plumage, under = rgb(ap.plumage), rgb(ap.underparts)

    # Body: upper parts above, underparts below; the nape's colour reaches onto the upper back
    # behind the neck, the neck's onto the breast.
    rr, cc, s, t = _grid(REGIONS["body"])
    col = _mix(plumage, under, _step(t, 0.55, 0.3))
    col = _mix(col, rgb(ap.nape), (1 - _step(s, 0.12, 0.1)) * (1 - _step(t, 0.3, 0.2)) * 0.6)
    col = _mix(col, rgb(ap.neck), (1 - _step(s, 0.1, 0.08)) * _step(t, 0.4, 0.2) * 0.7)
    img[rr, cc], height[rr, cc] = col, SOFT * _scales(s, t, 16, 12)

    # Head and neck: crown and face, golden nape and hind neck, neck sides (iridescent if the
    # neck has a sheen colour), the eye.
    rr, cc, s, t = _grid(REGIONS["head"])
    length, span = inp.head_length, inp.head_span
    col = np.broadcast_to(rgb(ap.head), s.shape + (3,)).copy()
    neck_part = _step(s, (length * 1.2) / span, 0.15)
    sheen = 0.5 + 0.5 * np.sin(2 * np.pi * (2.5 * s + 1.5 * t))
    neck_col = _mix(np.broadcast_to(rgb(ap.neck), col.shape), rgb(ap.neck_sheen), sheen)
    col = _mix(col, neck_col, neck_part)
    nape = _step(s, (length * 1.5) / span, 0.12) * (1 - _step(t, 0.45, 0.15))
    col = _mix(col, rgb(ap.nape), nape)
    s_eye = (length * 0.45) / span
    d_eye = np.hypot((s - s_eye) * span / (0.16 * length), (t - 0.47) / 0.07)
    col = _mix(col, rgb(ap.eye), 1 - _step(d_eye, 1.0, 0.25))
    col = _mix(col, np.zeros(3), 1 - _step(d_eye, 0.45, 0.2))
    img[rr, cc], height[rr, cc] = col, SOFT * _scales(s, t, 22, 14) * (1 - (d_eye < 1.2))

    rr, cc, s, t = _grid(REGIONS["beak"])
    col = _mix(np.broadcast_to(rgb(ap.cere), s.shape + (3,)), rgb(ap.beak), _step(s, 0.25, 0.06))
    col = col * (1 - 0.35 * _step(s, 0.8, 0.2)[..., None])
    img[rr, cc], height[rr, cc] = col, 0.2 * s

    rr, cc, s, t = _grid(REGIONS["legs"])
    leg = plumage if ap.feathered_legs else rgb(ap.feet)
    col = _mix(np.broadcast_to(leg, s.shape + (3,)), rgb(ap.feet), _step(s, 0.58, 0.04))
    col = _mix(col, np.array([0.08, 0.07, 0.06]), _step(s, 0.93, 0.04))  # claws
    img[rr, cc] = col
    height[rr, cc] = np.where(s < 0.58, _scales(s, t, 10, 8), 0.3 * np.sin(40 * s) ** 2)

    rr, cc, s, t = _grid(REGIONS["tail_coverts"])
    img[rr, cc] = _mix(plumage, under, _step(t, 0.55, 0.3))
    height[rr, cc] = SOFT * _scales(s, t, 8, 10)

    # Wing coverts: rows of overlapping feathers, upper and lower surface (``covert_rows``);
    # pigeon-style second bar across the greater coverts of the arm.
    rr, cc, s, t = _grid(REGIONS["coverts"])
    chord = np.where(t < 0.5, 1 - 2 * t, 2 * t - 1)  # 0 at the leading edge, 1 at the cut
    col = _mix(np.broadcast_to(plumage, s.shape + (3,)), under, _step(t, 0.5, 0.01))
    relief, shade = covert_rows(s, chord, ap.primaries + ap.secondaries)
    col = col * shade[..., None]
    col = col * (1 - 0.18 * (1 - _step(chord, 0.12, 0.1)))[..., None]  # dark leading edge
    if ap.wing_bars >= 2 and inp.arm_share is not None:
        arm = inp.arm_share
        bar = (1 - _step(np.abs(chord - 0.85), 0.08, 0.03)) * (1 - _step(s, 0.85 * arm, 0.05))
        bar *= (t < 0.5) * _step(s, 0.12, 0.05)
        col = _mix(col, rgb(ap.wing_bar_colour), bar)
    img[rr, cc] = col
    height[rr, cc] = relief

    # Flight feathers and rectrices.
    n_p, n_s, half = ap.primaries, ap.secondaries, ap.rectrices // 2
    for i in range(n_p + n_s + half):
        u0, v0, u1, v1 = feather_cell(i)
        rr, cc, s, t = _grid((u0 - MARGIN, v0 - MARGIN, u1 + MARGIN, v1 + MARGIN))
        s = np.clip((s * (u1 - u0 + 2 * MARGIN) - MARGIN) / (u1 - u0), 0, 1)
        t = np.clip((t * (v1 - v0 + 2 * MARGIN) - MARGIN) / (v1 - v0), 0, 1)
        if i < n_p:  # P(i+1)
            base = np.broadcast_to(rgb(ap.primaries_colour), s.shape + (3,))
            col = _mix(base, rgb(ap.tip_colour), _step(s, 0.75, 0.15))
            if i < ap.patch_primaries:
                col = _mix(col, rgb(ap.patch), 1 - _step(s, ap.patch_length, 0.12))
        elif i < n_p + n_s:  # S(j)
            j = i - n_p + 1
            base = np.broadcast_to(rgb(ap.secondaries_colour), s.shape + (3,))
            col = base * (0.94 + 0.06 * np.sin(2 * np.pi * 5 * s))[..., None]  # faint barring
            if j <= ap.patch_secondaries:
                col = _mix(col, rgb(ap.patch), 1 - _step(s, ap.patch_length, 0.12))
            if ap.wing_bars >= 1 and j > 0.3 * n_s:
                bar = 1 - _step(np.abs(s - 0.7), 0.09, 0.04)
                col = _mix(col, rgb(ap.wing_bar_colour), bar)
        else:  # rectrix pair
            base = np.broadcast_to(rgb(ap.tail_colour), s.shape + (3,))
            col = _mix(base, rgb(ap.tail_base), 1 - _step(s, ap.tail_base_length, 0.06))
            col = _mix(col, rgb(ap.tail_band), _step(s, 1 - ap.tail_band_length, 0.05))
        shaft = np.exp(-(((t - 0.5) / 0.05) ** 2))
        edge = _step(np.abs(t - 0.5), 0.42, 0.1)
        col = col * (1 - 0.1 * edge)[..., None] + 0.03 * shaft[..., None]
        barbs = 0.5 + 0.5 * np.sin(2 * np.pi * (s * 30 + np.abs(t - 0.5) * 8))
        img[rr, cc] = col
        height[rr, cc] = 0.9 * shaft + 0.25 * barbs * (1 - shaft) - 0.3 * edge

    img *= (1 + 0.035 * noise)[..., None]
    return np.clip(img, 0.0, 1.0), np.clip(height, 0.0, 1.0)


def normal_map(height: np.ndarray) -> np.ndarray:
    """Tangent-space normals (SIZE, SIZE, 3) in 0..1 from a height field: +x along u (right),
    +y up the image (against v), +z out of the surface (glTF's convention)."""
    gy, gx = np.gradient(height)
    n = np.stack([-NORMAL_STRENGTH * gx, NORMAL_STRENGTH * gy, np.ones_like(height)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return 0.5 * (n + 1)


def png(image: np.ndarray) -> bytes:
    """An 8-bit RGB PNG (zlib, no filter) of ``image`` (H, W, 3) in 0..1."""
    a = np.clip(np.rint(image * 255), 0, 255).astype(np.uint8)
    h, w = a.shape[:2]
    raw = np.concatenate([np.zeros((h, 1), np.uint8), a.reshape(h, w * 3)], axis=1).tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )


def textures(scn: Scenario) -> tuple[bytes, bytes]:
    """PNG bytes of the colour atlas and of the normal map of ``scn``'s bird.

    They depend only on what ``paint`` reads (``PaintInputs``: the appearance and two lengths
    of the head), so they are painted and encoded once for each (the last 16 kept): an edit of
    the beat, the course, the control, the mass or the wing's planform in the studio rebuilds
    the .glb without them (painting and encoding were 100 of the 240 ms of building the moment
    flight's .glb)."""
    inp = PaintInputs.of(scn)

    def make() -> tuple[bytes, bytes]:
        colour, height = paint(inp)
        return png(colour), png(normal_map(height))

    return _TEXTURES.get_or_make(inp.key(), make)


_TEXTURES: Recent[tuple[bytes, bytes]] = Recent(16)
