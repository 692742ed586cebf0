"""The studio with a flight in 3-D, in a real browser (Debian's Chromium, headless, driven by
Playwright, as tests/test_studio_browser.py): the 3-D view's trail leaves the plane with the
flight, the top view draws its ground track and moves a target's X and Z when it is dragged,
and a planar scenario's top view says why it has no lateral drag.  Screenshots go to out/studio-screenshots/ (3d_*.png)."""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from birdflight.scenario import dumps, from_dict, load, to_dict
from birdflight.studio.server import running

from .test_studio_browser import TOKEN, Page, _open, context  # noqa: F401 (a fixture)

pytestmark = pytest.mark.browser
pytest.importorskip("playwright.sync_api")

#: The moment scenario flown in 3-D with its nose 10 deg right of the heading: the bird drifts
#: about 50 m off the plane (toward -Z, flying toward -X) while it passes P1-P4.
NAME_3D = "eagle_moment_3d.toml"


@pytest.fixture(scope="module")
def server(root: Path) -> Iterator[str]:
    data = to_dict(load(root / "scenarios/eagle_moment.toml"))
    data["name"] = "eagle_moment_3d"
    data["simulation"]["dynamics"] = "6dof"
    data["initial"]["yaw_angle_deg"] = -10.0
    (root / "scenarios" / NAME_3D).write_text(dumps(from_dict(data)))
    with running(root / "scenarios" / NAME_3D, roots=[root], token=TOKEN) as url:
        yield url


@pytest.fixture
def tab(context, server: str) -> Iterator[Page]:  # noqa: F811 (context: the fixture)
    t = _open(context, server)
    yield t
    assert t.errors == [], t.errors
    t.page.close()


def _pixels(tab: Page, selector: str) -> np.ndarray:
    png = tab.page.locator(selector).screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _path_rows(img: np.ndarray) -> np.ndarray:
    """Rows of a plot holding pixels of the path's colour (#2a4d7a)."""
    near = np.abs(img - np.array([0x2A, 0x4D, 0x7A])).sum(axis=2) < 60
    return np.flatnonzero(near.any(axis=1))


def test_the_trail_and_the_top_view_follow_the_flight_in_3d(tab: Page):
    f = tab.flight()
    s = f["series"]
    assert f["scenario"]["simulation"]["dynamics"] == "6dof"
    assert min(s["z"]) < -20.0
    # The 3-D view's trail is the flight's (X, Y, Z) in glTF axes: x = -Z, y = Y, z = X.
    trail = np.array(tab.hooks("trail()")).reshape(-1, 3)
    assert len(trail) == len(s["t"])
    np.testing.assert_allclose(trail[:, 0], -np.array(s["z"]), atol=1e-9)
    np.testing.assert_allclose(trail[:, 1], s["y"], atol=1e-9)
    np.testing.assert_allclose(trail[:, 2], s["x"], atol=1e-9)
    # The bird drawn at its cg (the readout names its Z) in the follow view...
    tab.hooks("setTime(12.0)")
    assert "Z " in tab.page.locator("#readout").inner_text()
    tab.shot("3d_01_follow_view.png")
    tab.hooks("setMode('orbit')")
    tab.shot("3d_02_orbit_view.png")
    tab.hooks("setMode('side')")
    tab.shot("3d_03_side_view.png")
    # ...and the top view: the ground track leaves the row of Z = 0.  Its ~55 m of Z over
    # ~310 m of X, drawn to one scale in a plot ~170 px wide, span ~27 rows of pixels (a
    # planar flight's track and start dot: 6, the last test).
    assert tab.page.locator("#plot-top").is_visible()
    rows = _path_rows(_pixels(tab, "#plot-top"))
    assert rows.size and np.ptp(rows) > 15, rows
    tab.shot("3d_04_plots.png", "#plots")


def test_dragging_a_target_in_the_top_view_moves_it_and_reflies(tab: Page):
    before = tab.flight()
    target = [float(v) for v in tab.hooks("scenario()")["targets"][1]]  # P2
    # Right: +X; down: +Z (seen from above).
    tab.drag_target("#plot-top", "topTargetScreen(1)", 12, 10, steps=6, glb=False)
    moved = tab.hooks("scenario()")["targets"][1]
    assert moved[0] > target[0] + 1.0  # X moved right
    assert moved[1] == target[1]  # the top view leaves the height alone
    after = tab.flight()
    assert after["flight_id"] != before["flight_id"]  # flown again
    assert after["scenario"]["targets"][1] == moved
    assert after["targets"][1]["closest_distance_m"] != before["targets"][1]["closest_distance_m"]
    # The drag wrote the target's Z (a target [X, Y] is at Z = 0): down the page is +Z.
    assert len(moved) == 3 and moved[2] > (target[2] if len(target) > 2 else 0.0) + 1.0
    assert after["targets"][1]["position_m"] == moved
    row = tab.page.locator('#targets-panel [data-target="1"]')
    assert row.locator("input").nth(2).input_value() == f"{moved[2]:g}"
    tab.shot("3d_05_after_top_drag.png")
    tab.shot("3d_06_plots_after_top_drag.png", "#plots")


def test_a_planar_scenarios_top_view_has_no_lateral_drag(tab: Page):
    n = tab.count()
    tab.page.locator("#file-select").select_option("scenarios/eagle_moment.toml")
    tab.wait_idle(n)
    assert tab.flight()["series"]["z"] is None
    tab.page.mouse.move(0, 0)  # off the plot: its caption says why
    assert "3-D needs simulation.dynamics = 6dof" in tab.page.locator("#hover-top").inner_text()
    # Its track is the row of Z = 0: the rows of the 1.6 px line and the start's dot (3 px
    # radius, the path's colour) only.
    rows = _path_rows(_pixels(tab, "#plot-top"))
    assert rows.size and np.ptp(rows) <= 7, rows
    tab.drag_target("#plot-top", "topTargetScreen(0)", 12, 25, steps=6, glb=False)
    moved = tab.hooks("scenario()")["targets"][0]
    assert len(moved) == 2 and moved[0] > -45.0 + 1.0 and moved[1] == 30.0
    tab.shot("3d_07_planar_top_view.png", "#plots")


def test_the_readout_gives_the_track_as_a_direction(tab: Page):
    """eagle_turns turns right four times: its heading series runs on continuously past -180
    deg (so that plots do not jump), and the readout brings it back into (-180, 180]."""
    n = tab.count()
    tab.page.locator("#file-select").select_option("scenarios/eagle_turns.toml")
    tab.wait_idle(n)
    s = tab.flight()["series"]
    tab.hooks("setTime(30.0)")
    i = int(np.argmin(np.abs(np.array(s["t"]) - float(tab.hooks("time()")))))
    heading = float(s["heading_deg"][i])
    assert heading < -360.0  # past the third corner: three right turns and a bit
    text = tab.page.locator('#readout [data-item="track"]').inner_text()
    shown = float(text.split()[-1].rstrip("\u00b0"))
    assert -180.0 < shown <= 180.0
    assert abs((heading - shown + 180.0) % 360.0 - 180.0) < 0.06, (heading, shown)


def test_a_thermal_stands_as_a_column_of_its_updraft(tab: Page):
    """eagle_thermal circles a drifting thermal: the 3-D view draws its updraft as a column of
    Allen's r2 at the bird's height about the axis at the timeline's instant, from the ground
    up past the bird, so that a camera at the bird's height sees it (the ring alone is seen
    edge-on there)."""
    n = tab.count()
    tab.page.locator("#file-select").select_option("scenarios/eagle_thermal.toml")
    tab.wait_idle(n)
    f = tab.flight()
    (th,) = f["thermals"]
    tab.hooks("setMode('side')")
    tab.hooks("setTime(20.0)")
    i = int(np.argmin(np.abs(np.array(f["series"]["t"]) - float(tab.hooks("time()")))))
    (col,) = tab.hooks("thermalColumns()")
    assert col["visible"]
    assert col["x"] == pytest.approx(th["axis_x_m"][i], abs=1e-3)
    assert col["z"] == pytest.approx(th["axis_z_m"][i], abs=1e-3)
    assert col["radius"] == pytest.approx(th["core_radius_m"][i], rel=1e-5)
    assert col["bottom"] == pytest.approx(f["ground_y_m"], abs=1e-3)
    assert col["top"] > f["series"]["y"][i] > col["bottom"]
    tab.shot("3d_thermal_side.png")
