"""The [appearance] section and the textures painted from it: validation, the palette in the
atlas as written (sRGB, nothing linearised), a PNG that decodes to the painted image, normals."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from birdflight.core.params import Scenario
from birdflight.export import appearance as A
from birdflight.scenario import ScenarioError, from_dict, load

from .conftest import SCENARIOS


@pytest.mark.parametrize(
    ("section", "key", "message", "allowed"),
    [
        ({"plumage": "brown"}, "appearance.plumage", "not a colour", "#rrggbb"),
        ({"nape": "#12345"}, "appearance.nape", "not a colour", "#rrggbb"),
        ({"fingers": 11}, "appearance.fingers", "more than the 10 primaries", "at most 10"),
        ({"rectrices": 13}, "appearance.rectrices", "odd", "even"),
        (
            {"patch_secondaries": 20},
            "appearance.patch_secondaries",
            "more than the 14",
            "at most 14",
        ),
        ({"tail_closed_speed": 5.0}, "appearance.tail_closed_speed", "higher speed", "above 9 m/s"),
        (
            {"tail_band_length": 0.5},
            "appearance.tail_band_length",
            "longer than the feather",
            "at most 0.35",
        ),
        ({"primaries": 20}, "appearance.primaries", "", "12"),
        ({"hue": "#000000"}, "appearance.hue", "unknown", ""),
    ],
)
def test_bad_appearance_names_the_key(section: dict, key: str, message: str, allowed: str) -> None:
    with pytest.raises(ScenarioError) as err:
        from_dict({"appearance": section})
    (problem,) = err.value.problems
    assert problem.key == key
    assert message in problem.message and allowed in (problem.allowed or "")


def _median(
    img: np.ndarray, region: str, s: tuple[float, float], t: tuple[float, float]
) -> np.ndarray:
    u0, v0, u1, v1 = A.REGIONS[region]
    size = img.shape[0]
    r0, r1 = int((v0 + (v1 - v0) * t[0]) * size), int((v0 + (v1 - v0) * t[1]) * size)
    c0, c1 = int((u0 + (u1 - u0) * s[0]) * size), int((u0 + (u1 - u0) * s[1]) * size)
    return np.median(img[r0:r1, c0:c1].reshape(-1, 3), axis=0)


def _cell_median(img: np.ndarray, index: int, s: tuple[float, float]) -> np.ndarray:
    u0, v0, u1, v1 = A.feather_cell(index)
    size = img.shape[0]
    c0, c1 = int((u0 + (u1 - u0) * s[0]) * size), int((u0 + (u1 - u0) * s[1]) * size)
    r0, r1 = int((v0 + 0.6 * (v1 - v0)) * size), int((v0 + 0.85 * (v1 - v0)) * size)  # a vane
    return np.median(img[r0:r1, c0:c1].reshape(-1, 3), axis=0)


@pytest.mark.parametrize("name", ["eagle_handcrafted", "pigeon"])
def test_the_atlas_holds_the_scenarios_palette(name: str) -> None:
    """Where a region is one colour of [appearance] the atlas shows that colour as written
    (within the 3.5 % paint noise and the feather relief's shading): the back, the nape, the
    cere; a primary's patch and tip, a secondary, the tail base and terminal band."""
    scn = load(SCENARIOS / f"{name}.toml")
    ap = scn.appearance
    img, _ = A.paint(scn)

    def close(got: np.ndarray, hex_colour: str, tol: float = 0.06) -> None:
        np.testing.assert_allclose(
            got, A.rgb(hex_colour), atol=tol * max(A.rgb(hex_colour).max(), 0.3)
        )

    close(_median(img, "body", (0.4, 0.6), (0.02, 0.12)), ap.plumage, 0.12)
    close(_median(img, "beak", (0.02, 0.15), (0.1, 0.9)), ap.cere)
    n_p, n_s = ap.primaries, ap.secondaries
    close(_cell_median(img, n_p - 1, (0.93, 0.99)), ap.tip_colour, 0.15)
    if ap.patch_primaries:
        close(_cell_median(img, 0, (0.02, 0.2)), ap.patch)
    close(_cell_median(img, n_p + n_s - 1, (0.1, 0.3)), ap.secondaries_colour, 0.15)
    rect = n_p + n_s
    close(_cell_median(img, rect, (0.05, 0.25)), ap.tail_base)
    close(_cell_median(img, rect, (0.9, 0.99)), ap.tail_band, 0.2)


def test_eagle_and_pigeon_differ_where_their_species_do(handcrafted: Scenario) -> None:
    """Golden nape and white tail base for the eagle; blue-grey for the pigeon."""
    eagle, _ = A.paint(handcrafted)
    pigeon, _ = A.paint(load(SCENARIOS / "pigeon.toml"))
    r, g, b = _median(eagle, "head", (0.7, 0.9), (0.0, 0.15))  # hind neck, on top
    assert r > 0.6 and r > g > b + 0.2  # golden
    r, g, b = _median(pigeon, "body", (0.4, 0.6), (0.02, 0.12))
    assert b > r and b > 0.5


def test_png_decodes_to_the_painted_image(handcrafted: Scenario) -> None:
    """The PNG (8-bit RGB, no filter) inflates to the painted image rounded to 8 bits."""
    img, height = A.paint(handcrafted)
    data = A.png(img)
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    w, h = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (w, h, data[24], data[25]) == (A.SIZE, A.SIZE, 8, 2)
    idat = data.index(b"IDAT")
    n = int.from_bytes(data[idat - 4 : idat], "big")
    raw = np.frombuffer(zlib.decompress(data[idat + 4 : idat + 4 + n]), np.uint8).reshape(
        h, 1 + 3 * w
    )
    assert np.all(raw[:, 0] == 0)
    np.testing.assert_array_equal(raw[:, 1:].reshape(h, w, 3), np.rint(img * 255).astype(np.uint8))
    normals = A.normal_map(height) * 2 - 1
    np.testing.assert_allclose(np.linalg.norm(normals, axis=2), 1.0, atol=1e-12)
    assert normals[..., 2].min() > 0.2 and np.abs(normals[..., :2]).max() > 0.3  # relief


def test_vertex_colours_follow_the_palette(handcrafted: Scenario) -> None:
    """Per-vertex colours for renderers without textures: the eagle's body mostly dark brown,
    its beak's base the cere's yellow."""
    from birdflight.export import mesh as M

    m = M.model(handcrafted)
    col = M.vertex_colours(handcrafted).astype(float) / 255
    assert col.shape == (len(m.vertices), 3)
    body = np.unique(m.faces[m.part_ids == M.PART_BODY])
    r, g, b = np.median(col[body], axis=0)
    assert r > g > b and r < 0.3
    beak = np.unique(m.faces[m.part_ids == M.PART_BEAK])
    cere = np.abs(col[beak] - A.rgb(handcrafted.appearance.cere)).max(axis=1) < 0.08
    assert cere.mean() > 0.1  # the beak's first quarter (13 % of its vertices)


def test_the_coverts_are_rows_of_feathers(handcrafted: Scenario) -> None:
    """The wing coverts are painted as overlapping rows of feathers, not a flat panel: across
    the chord, at every place along the span, the relief drops at each row's tip outline (four
    outlines between the five rows; the normal map draws them); along a row the feathers'
    tones differ; and the atlas's coverts region holds that relief and shading (on each
    surface of the wing, its mirror image about the leading edge)."""
    ap = handcrafted.appearance
    n = ap.primaries + ap.secondaries
    chord = np.linspace(0.0, 0.999, 2000)
    for s in np.linspace(0.01, 0.99, 9):
        h, _ = A.covert_rows(np.full_like(chord, s), chord, n)
        assert np.sum(np.diff(h) < -0.2) == len(A.COVERT_ROWS) - 1, s
    span = np.linspace(0.0, 1.0, 4000)
    _, shade = A.covert_rows(span, np.full_like(span, 0.8), n)  # the greater coverts
    assert shade.std() > 0.03
    img, height = A.paint(handcrafted)
    rr, cc, s, t = A._grid(A.REGIONS["coverts"])
    c = np.where(t < 0.5, 1 - 2 * t, 2 * t - 1)
    relief, _ = A.covert_rows(s, c, n)
    np.testing.assert_allclose(height[rr, cc], relief, atol=1e-12)
    col = img[rr, cc].mean(axis=-1)
    top = t < 0.45  # the upper surface, away from the leading edge's dark band
    # the rows show in colour alone (flat light, vertex colours): more than twice the spread
    # the atlas's 3.5 % grain alone gives a flat panel of this colour (measured 0.017 of 0.17)
    assert np.std(col[top]) > 2 * 0.035 * np.mean(col[top])
