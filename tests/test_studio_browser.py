"""The studio in a real browser: Debian's Chromium, headless, driven by Playwright.

The server runs in a thread of this process on a free port of 127.0.0.1; each test opens the
page as a person would and acts through the mouse and the keyboard.  Screenshots go to
out/studio-screenshots/ (kept as artifacts of the test run).
"""

from __future__ import annotations

import io
import json
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from birdflight.cli import app
from birdflight.studio import chromium
from birdflight.studio.server import running

from .conftest import ROOT

pytestmark = pytest.mark.browser
playwright_sync = pytest.importorskip("playwright.sync_api")

CHROMIUM = chromium.EXECUTABLE
ARGS = chromium.ARGS
SHOTS = ROOT / "out/studio-screenshots"
VIEWPORT = {"width": 1600, "height": 1000}


TOKEN = "browser-test-token"


@pytest.fixture(scope="module")
def server(root: Path) -> Iterator[str]:
    with running(root / "scenarios/eagle_moment.toml", roots=[root], token=TOKEN) as url:
        yield url


@pytest.fixture(scope="module")
def context(tmp_path_factory: pytest.TempPathFactory):
    SHOTS.mkdir(parents=True, exist_ok=True)
    profile = tmp_path_factory.mktemp("chromium-profile")
    with playwright_sync.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(profile),
            executable_path=CHROMIUM,
            args=ARGS,
            viewport=VIEWPORT,
            accept_downloads=True,
        )
        yield ctx
        ctx.close()


class Page:
    """A studio tab and the console errors it logged."""

    def __init__(self, page, errors: list[str]) -> None:
        self.page = page
        self.errors = errors

    def hooks(self, expr: str):
        return self.page.evaluate(f"window.__studio.{expr}")

    def flight(self) -> dict:
        return self.page.evaluate("window.__studio.flight")

    def wait_idle(self, flights_before: int | None = None, glb: bool = True) -> None:
        """Until the newest scenario is simulated (and its bird loaded)."""
        cond = "window.__studio.idle()"
        if flights_before is not None:
            cond += f" && window.__studio.flights + window.__studio.errors > {flights_before}"
        if glb:
            cond += " && window.__studio.glbLoaded === (window.__studio.flight || {}).flight_id"
        self.page.wait_for_function(cond, timeout=20_000)

    def count(self) -> int:
        return int(self.page.evaluate("window.__studio.flights + window.__studio.errors"))

    def shot(self, name: str, selector: str | None = None) -> Path:
        path = SHOTS / name
        if selector:
            self.page.locator(selector).screenshot(path=str(path))
        else:
            self.page.screenshot(path=str(path))
        return path

    def view_pixels(self) -> np.ndarray:
        png = self.page.locator("#view").screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

    def drag_target(
        self, selector: str, hook: str, dx: float, dy: float, steps: int, glb: bool = True
    ) -> None:
        """Press on the target the page's ``hook`` (e.g. ``targetScreen(1)``) places in the
        element ``selector``, drag it by (dx, dy) px in ``steps`` moves, release, and wait for
        the flight it starts."""
        box = self.page.locator(selector).bounding_box()
        p = self.hooks(hook)
        x, y = box["x"] + p["x"], box["y"] + p["y"]
        n = self.count()
        self.page.mouse.move(x, y)
        self.page.mouse.down()
        self.page.mouse.move(x + dx, y + dy, steps=steps)
        self.page.mouse.up()
        self.wait_idle(n, glb=glb)

    def open_group(self, group: str) -> None:
        details = self.page.locator(f'details[data-group="{group}"]')
        if details.get_attribute("open") is None:
            details.locator("summary").click()

    def field(self, key: str):
        return self.page.locator(f'.ctl[data-key="{key}"]')


def _open(context, url: str) -> Page:
    page = context.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
    page.goto(f"{url}/?token={TOKEN}")  # the link `birdflight studio` prints
    page.wait_for_function("window.__studio && window.__studio.ready", timeout=30_000)
    tab = Page(page, errors)
    tab.wait_idle()
    tab.hooks("play(false)")
    return tab


@pytest.fixture
def tab(context, server: str) -> Iterator[Page]:
    t = _open(context, server)
    yield t
    assert t.errors == [], t.errors
    t.page.close()


def test_page_loads_with_no_console_errors(tab: Page):
    f = tab.flight()
    assert f["summary"]["scenario"] == "eagle_moment" and f["summary"]["model"] == "moment"
    reports = tab.page.locator("#targets-panel .report")
    assert reports.count() == 4
    assert all("reached" in reports.nth(i).inner_text() for i in range(4))
    assert "cycles" in tab.page.locator("#search-panel").inner_text()
    tab.hooks("setTime(3.0)")
    tab.shot("01_loaded_follow_view.png")


def test_canvas_renders_a_bird(tab: Page):
    """Pixel check: the bird (drawn where its cg projects) differs from the scene without it,
    and its pixels are the exporter's brown plumage, not sky or grass."""
    tab.hooks("setMode('follow')")
    tab.hooks("setTime(2.0)")
    with_bird = tab.view_pixels()
    tab.hooks("setBirdVisible(false)")
    without = tab.view_pixels()
    tab.hooks("setBirdVisible(true)")
    differs = np.abs(with_bird - without).sum(axis=2) > 60
    assert differs.sum() > 1500, f"only {differs.sum()} pixels show the bird"
    ys, xs = np.nonzero(differs)
    bird = tab.hooks("birdScreen()")
    assert abs(np.median(xs) - bird["x"]) < 150 and abs(np.median(ys) - bird["y"]) < 150
    colours = with_bird[differs]
    brown = (colours[:, 0] > colours[:, 2]) & (colours.sum(axis=1) < 500)
    assert brown.mean() > 0.5, "the bird's pixels are not the plumage colours"
    assert with_bird.reshape(-1, 3).std(axis=0).min() > 10  # not a blank canvas
    tab.shot("02_bird_follow_view.png", "#view")
    for mode in ("orbit", "side"):
        tab.hooks(f"setMode('{mode}')")
        tab.shot(f"02_bird_{mode}_view.png", "#view")


def test_slider_resimulates_and_changes_the_plotted_trajectory(tab: Page):
    before = tab.flight()
    plot_before = np.asarray(Image.open(io.BytesIO(tab.page.locator("#plot-traj").screenshot())))
    tab.open_group("initial")
    field = tab.field("initial.body_angle_deg")
    slider = field.locator("input.slider")
    slider.scroll_into_view_if_needed()
    n = tab.count()
    slider.focus()
    for _ in range(4):  # 4 steps of 0.5 deg: a person's keyboard on a real slider
        tab.page.keyboard.press("ArrowLeft")
    tab.wait_idle(n)
    after = tab.flight()
    assert tab.page.evaluate("window.__studio.errors") == 0
    assert after["flight_id"] != before["flight_id"]
    assert after["series"]["body_deg"][0] == pytest.approx(3.0, abs=1e-4)
    assert field.locator("input.num").input_value() == "3"
    assert after["series"]["y"] != before["series"]["y"]
    plot_after = np.asarray(Image.open(io.BytesIO(tab.page.locator("#plot-traj").screenshot())))
    assert (np.abs(plot_after.astype(int) - plot_before.astype(int)).sum(axis=2) > 50).sum() > 200
    # The hover readout of the plots.
    force = tab.page.locator("#plot-force").bounding_box()
    tab.page.mouse.move(force["x"] + force["width"] * 0.5, force["y"] + force["height"] * 0.6)
    text = tab.page.locator("#hover-force").inner_text()
    assert text.startswith("t ") and "thrust" in text and "N m" in text
    traj = tab.page.locator("#plot-traj").bounding_box()
    tab.page.mouse.move(traj["x"] + traj["width"] * 0.5, traj["y"] + traj["height"] * 0.5)
    assert "nearest path point" in tab.page.locator("#hover-traj").inner_text()
    tab.shot("03_after_slider.png")


def test_dragging_a_target_in_the_side_view_changes_the_report(tab: Page):
    tab.hooks("setMode('side')")
    before = tab.flight()["targets"]
    tab.drag_target("#view", "targetScreen(1)", 10, 12, steps=6)  # P2
    moved = tab.hooks("scenario()")["targets"][1]
    assert moved[0] > -70.0 + 1.0 and moved[1] < 45.0 - 1.0  # right and down: +X, lower Y
    after = tab.flight()
    assert after["scenario"]["targets"][1] == moved
    assert after["targets"][1]["closest_distance_m"] != before[1]["closest_distance_m"]
    row = tab.page.locator('#targets-panel [data-target="1"]')
    assert row.locator("input").nth(1).input_value() == f"{moved[1]:g}"
    assert f"{after['targets'][1]['closest_distance_m']:.3g}" in row.locator(".report").inner_text()
    tab.shot("04_target_dragged_side_view.png")


def test_targets_are_added_and_removed(tab: Page):
    n = tab.count()
    tab.page.locator("#add-target").click()
    tab.wait_idle(n)
    assert len(tab.flight()["targets"]) == 5
    assert tab.page.locator("#targets-panel .target").count() == 5
    assert "P5" in tab.page.locator("#targets-panel").inner_text()
    n = tab.count()
    tab.page.locator('#targets-panel [data-target="4"] button').click()
    tab.wait_idle(n)
    assert len(tab.flight()["targets"]) == 4
    # A double click in the side view adds a target where the person clicked.
    tab.hooks("setMode('side')")
    box = tab.page.locator("#view").bounding_box()
    n = tab.count()
    tab.page.mouse.dblclick(box["x"] + box["width"] * 0.15, box["y"] + box["height"] * 0.3)
    tab.wait_idle(n)
    assert len(tab.hooks("scenario()")["targets"]) == 5
    assert tab.page.locator("#targets-panel .target").count() == 5


def test_play_and_scrub_move_the_bird(tab: Page):
    tab.hooks("setMode('side')")  # the whole path in view: the bird's marker moves across it
    scrub = tab.page.locator("#scrub").bounding_box()
    tab.page.mouse.click(scrub["x"] + scrub["width"] * 0.25, scrub["y"] + scrub["height"] / 2)
    t1 = tab.hooks("time()")
    end = tab.flight()["summary"]["duration_s"]  # the flight ends at its touchdown
    assert 0.15 * end < t1 < 0.35 * end
    pos1 = tab.hooks("birdScreen()")
    readout = tab.page.locator("#readout").inner_text()
    assert f"{t1:.2f} s" in readout and "speed" in readout and "stroke" in readout
    tab.page.mouse.click(scrub["x"] + scrub["width"] * 0.75, scrub["y"] + scrub["height"] / 2)
    t2 = tab.hooks("time()")
    pos2 = tab.hooks("birdScreen()")
    assert t2 > t1 + 4 and abs(pos2["x"] - pos1["x"]) > 50
    tab.page.locator("#step-fwd").click()
    assert tab.hooks("time()") == pytest.approx(t2 + 0.02, abs=1e-6)
    tab.page.mouse.click(scrub["x"] + scrub["width"] * 0.1, scrub["y"] + scrub["height"] / 2)
    t_start = tab.hooks("time()")
    tab.page.locator("#rate").select_option("2")
    wall = time.perf_counter()
    tab.page.locator("#play").click()
    tab.page.wait_for_timeout(800)
    tab.page.locator("#play").click()
    wall = time.perf_counter() - wall
    t3 = tab.hooks("time()")
    assert t_start + 0.8 < t3 <= t_start + 2 * wall + 0.1  # at 2x: twice the wall time at most
    assert "2x" in tab.page.locator("#readout").inner_text()
    tab.hooks("setMode('follow')")
    frame_a = tab.view_pixels()
    tab.page.locator("#play").click()
    tab.page.wait_for_timeout(400)
    tab.page.locator("#play").click()
    frame_b = tab.view_pixels()
    assert (np.abs(frame_a - frame_b).sum(axis=2) > 60).sum() > 500  # the wings moved
    tab.shot("05_scrubbed_and_played.png")


def test_bad_value_shows_its_error_next_to_the_control(tab: Page):
    good = tab.flight()["flight_id"]
    tab.open_group("beat")
    field = tab.field("beat.frequency")
    box = field.locator("input.num")
    box.scroll_into_view_if_needed()
    n = tab.count()
    box.fill("-1")
    box.press("Enter")
    tab.wait_idle(n, glb=False)
    error = field.locator(".error")
    assert "beat.frequency = -1 Hz" in error.inner_text()
    assert "allowed: " in error.inner_text() and error.inner_text().endswith("Hz")
    assert tab.page.locator("#banner").is_visible()
    assert "last good flight" in tab.page.locator("#banner").inner_text()
    assert tab.flight()["flight_id"] == good  # the last good flight stays
    tab.shot("06_bad_value_error.png")
    n = tab.count()
    box.fill("2.4")
    box.press("Enter")
    tab.wait_idle(n)
    assert error.inner_text() == "" and not tab.page.locator("#banner").is_visible()

    # A flight that blows up (FlightError): the message shows, the last good flight stays.
    tab.open_group("initial")
    speed = tab.field("initial.speed").locator("input.num")
    speed.scroll_into_view_if_needed()
    good = tab.flight()["flight_id"]
    n = tab.count()
    speed.fill("0")
    speed.press("Enter")
    tab.wait_idle(n, glb=False)
    banner = tab.page.locator("#banner").inner_text()
    assert "blew up" in banner and "tumbled" in banner
    assert tab.flight()["flight_id"] == good
    tab.shot("07_flight_error.png")


def test_save_then_birdflight_fly_reproduces_the_summary(tab: Page, tmp_path: Path):
    # An edit first, so the saved file is the studio's design, not the file it opened.
    row = tab.page.locator('#targets-panel [data-target="3"] input').nth(1)
    n = tab.count()
    row.fill("38")
    row.press("Enter")
    tab.wait_idle(n)
    shown = tab.flight()
    with tab.page.expect_download() as dl:
        tab.page.locator("#save-toml").click()
    saved = tmp_path / dl.value.suggested_filename
    dl.value.save_as(saved)
    assert saved.name == "eagle_moment.toml"
    out = tmp_path / "flown"
    res = CliRunner().invoke(app, ["fly", str(saved), "--out", str(out)])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert [t["position_m"] for t in summary["targets"]][3] == [-110.0, 38.0]
    assert [t["closest_distance_m"] for t in summary["targets"]] == [
        t["closest_distance_m"] for t in shown["targets"]
    ]
    assert [t["reached"] for t in summary["targets"]] == [t["reached"] for t in shown["targets"]]
    assert summary["search"] == shown["search"]


def test_downloads_and_the_background_video(tab: Page, tmp_path: Path):
    with tab.page.expect_download() as dl:
        tab.page.locator("#dl-glb").click()
    glb = tmp_path / "f.glb"
    dl.value.save_as(glb)
    assert glb.read_bytes()[:4] == b"glTF" and dl.value.suggested_filename == "eagle_moment.glb"
    with tab.page.expect_download() as dl:
        tab.page.locator("#dl-csv").click()
    csv = tmp_path / "f.csv"
    dl.value.save_as(csv)
    assert csv.read_text().startswith("t,x,y,")
    tab.page.locator("#video-fps").select_option("10")
    tab.page.locator("#dl-mp4").click()
    status = tab.page.locator("#video-status")
    status.get_by_text("mp4 running").wait_for(timeout=10_000)
    tab.page.wait_for_function(
        "parseInt((document.querySelector('#video-status').textContent.match(/: (\\d+)\\//) || [0, 0])[1]) > 0",
        timeout=30_000,
    )
    tab.shot("08_video_rendering.png", "#bar")
    status.get_by_role("button", name="cancel").click()
    status.get_by_text("mp4 cancelled").wait_for(timeout=10_000)


def test_open_a_scenario_file_and_load_one_from_disk(tab: Page, root: Path):
    n = tab.count()
    tab.page.locator("#file-select").select_option("scenarios/eagle_handcrafted.toml")
    tab.wait_idle(n)
    assert tab.flight()["summary"]["model"] == "handcrafted"
    assert "eagle_handcrafted" in tab.page.locator("#scenario-name").inner_text()
    assert "Hand-crafted" in tab.page.locator("#search-panel").inner_text()
    tab.shot("09_handcrafted_opened.png")
    n = tab.count()
    tab.page.locator("#file-upload").set_input_files(str(root / "scenarios/eagle_sweep.toml"))
    tab.wait_idle(n)
    assert tab.flight()["summary"]["model"] == "sweep"
    assert tab.page.locator('.ctl[data-key="control.model"] select').input_value() == "sweep"


def test_two_tabs_at_once(context, server: str):
    a = _open(context, server)
    b = _open(context, server)
    try:
        b.open_group("initial")
        n_a, n_b = a.count(), b.count()
        box = b.field("simulation.duration").locator("input.num")
        b.open_group("simulation")
        box.fill("8")
        box.press("Enter")
        a_box = a.field("control.target_radius").locator("input.num")
        a_box.fill("3")
        a_box.press("Enter")
        a.wait_idle(n_a)
        b.wait_idle(n_b)
        assert b.flight()["summary"]["duration_s"] == pytest.approx(8.0)
        # a's flight runs to its touchdown, long past b's 8 s
        assert a.flight()["summary"]["duration_s"] > 12.0
        assert a.flight()["target_radius_m"] == 3.0 and b.flight()["target_radius_m"] == 2.0
        assert a.errors == [] and b.errors == []
    finally:
        a.page.close()
        b.page.close()


def test_the_token_leaves_the_address_bar_and_a_page_without_it_is_refused(context, server: str):
    tab = _open(context, server)
    try:
        assert "token" not in tab.page.url
        tab.page.reload()  # the cookie carries it now
        tab.page.wait_for_function("window.__studio && window.__studio.ready", timeout=30_000)
        assert tab.page.evaluate("window.__studio.errors") == 0
    finally:
        tab.page.close()
    context.clear_cookies()  # a browser that never had the link
    page = context.new_page()
    try:
        r = page.goto(server + "/")
        assert r is not None and r.status == 403 and "token" in page.inner_text("body")
    finally:
        page.close()


def test_undo_redo_and_reset(tab: Page):
    start = tab.hooks("scenario()")
    assert tab.page.locator("#undo").is_disabled() and tab.page.locator("#reset").is_disabled()
    # A parameter edit ...
    tab.open_group("beat")
    box = tab.field("beat.frequency").locator("input.num")
    n = tab.count()
    box.fill("2.2")
    box.press("Enter")
    tab.wait_idle(n)
    # ... and a target moved (typed: one step, like a drag).
    row = tab.page.locator('#targets-panel [data-target="3"] input').nth(1)
    n = tab.count()
    row.fill("37")
    row.press("Enter")
    tab.wait_idle(n)
    edited = tab.hooks("scenario()")
    assert edited["beat"]["frequency"] == 2.2 and edited["targets"][3][1] == 37
    n = tab.count()
    tab.page.locator("#undo").click()  # the target back
    tab.wait_idle(n)
    s = tab.hooks("scenario()")
    assert s["targets"][3] == start["targets"][3] and s["beat"]["frequency"] == 2.2
    assert row.input_value() == f"{start['targets'][3][1]:g}"
    assert tab.flight()["scenario"]["targets"][3] == start["targets"][3]  # re-simulated
    tab.page.locator(".brand").click()  # focus off the text boxes: the keys are the page's
    n = tab.count()
    tab.page.keyboard.press("Control+z")  # the frequency back
    tab.wait_idle(n)
    assert tab.hooks("scenario()") == start
    assert box.input_value() == f"{start['beat']['frequency']:g}"
    assert tab.page.locator("#undo").is_disabled()
    n = tab.count()
    tab.page.keyboard.press("Control+Shift+z")
    tab.page.keyboard.press("Control+Shift+z")
    tab.wait_idle(n)
    assert tab.hooks("scenario()") == edited and tab.page.locator("#redo").is_disabled()
    # Reset: the file as loaded, itself undoable.
    n = tab.count()
    tab.page.locator("#reset").click()
    tab.wait_idle(n)
    assert tab.hooks("scenario()") == start and tab.page.locator("#reset").is_disabled()
    tab.page.locator("#undo").click()
    tab.wait_idle()
    assert tab.hooks("scenario()") == edited
    tab.shot("10_undo_redo_reset.png", "#bar")


def test_a_dragged_target_is_one_undo_step(tab: Page):
    tab.hooks("setMode('side')")
    start = tab.hooks("scenario()")["targets"]
    tab.drag_target("#view", "targetScreen(1)", 20, 15, steps=10)
    assert tab.hooks("scenario()")["targets"][1] != start[1]
    tab.page.locator("#undo").click()
    tab.wait_idle()
    assert tab.hooks("scenario()")["targets"] == start
    assert tab.page.locator("#undo").is_disabled()


def test_a_slow_drag_is_one_undo_step_too(tab: Page):
    """A drag that pauses longer than the store's coalescing window (COALESCE_MS, 1 s) with
    the button held is still one undo step: the gesture, not the clock, makes the step (on a
    loaded machine a drag's moves came more than 1 s apart, and undo went back only part of it)."""
    tab.hooks("setMode('side')")
    start = tab.hooks("scenario()")["targets"]
    box = tab.page.locator("#view").bounding_box()
    p = tab.hooks("targetScreen(1)")
    x, y = box["x"] + p["x"], box["y"] + p["y"]
    n = tab.count()
    tab.page.mouse.move(x, y)
    tab.page.mouse.down()
    tab.page.mouse.move(x + 10, y + 8, steps=4)
    tab.page.wait_for_timeout(1500)
    tab.page.mouse.move(x + 20, y + 15, steps=4)
    tab.page.mouse.up()
    tab.wait_idle(n)
    assert tab.hooks("scenario()")["targets"][1] != start[1]
    tab.page.locator("#undo").click()
    tab.wait_idle()
    assert tab.hooks("scenario()")["targets"] == start
    assert tab.page.locator("#undo").is_disabled()


def _shown(tab: Page, key: str) -> bool:
    return tab.field(key).is_visible()


def test_only_the_chosen_models_controls_show(tab: Page):
    tab.open_group("control")
    model = tab.field("control.model").locator("select")
    # The moment model (the file loaded): its gains and path limit, the search settings.
    assert _shown(tab, "control.moment_kp") and _shown(tab, "control.path_limit_deg")
    assert _shown(tab, "control.cycle_time") and _shown(tab, "control.bracket_deg")
    for key in ("control.sweep_kp", "control.cg_shift_e", "control.sweep_limits_deg"):
        assert not _shown(tab, key), key
    assert not _shown(tab, "control.body_angle_deg")
    # Plain labels, the paper's symbol as a hint.
    label = tab.field("control.moment_kp").locator(".ctl-label")
    assert label.inner_text().startswith("Proportional gain")
    assert label.locator(".symbol").inner_text() == "k_p/I"
    assert "k_p/I" in (label.get_attribute("title") or "")
    tab.shot("11_moment_controls.png", "#controls")
    assert not _shown(tab, "control.cruise_speed")  # energy control's only
    n = tab.count()
    tab.field("control.search").locator("select").select_option("energy")
    tab.wait_idle(n, glb=False)
    assert _shown(tab, "control.cruise_speed") and _shown(tab, "control.moment_kp")
    for key in ("control.cycle_time", "control.bracket_deg", "control.max_iterations"):
        assert not _shown(tab, key), key
    n = tab.count()
    tab.field("control.search").locator("select").select_option("line")
    tab.wait_idle(n, glb=False)
    n = tab.count()
    model.select_option("sweep")
    tab.wait_idle(n, glb=False)
    for key in ("control.sweep_kp", "control.cg_shift_e", "control.cg_shift_limit"):
        assert _shown(tab, key), key
    assert _shown(tab, "control.sweep_limits_deg") and _shown(tab, "control.max_iterations")
    assert not _shown(tab, "control.moment_kp") and not _shown(tab, "control.path_limit_deg")
    n = tab.count()
    model.select_option("handcrafted")
    tab.wait_idle(n, glb=False)
    assert _shown(tab, "control.body_angle_deg")
    for key in ("control.moment_kp", "control.sweep_kp", "control.cycle_time", "control.search"):
        assert not _shown(tab, key), key
    assert _shown(tab, "control.target_radius")  # every model reports the targets
    tab.shot("12_handcrafted_controls.png", "#controls")
    tab.page.locator("#undo").click()
    tab.page.locator("#undo").click()
    tab.wait_idle()
    assert _shown(tab, "control.moment_kp")


def test_save_says_why_it_failed_and_asks_before_replacing(tab: Page, root: Path):
    path = tab.page.locator("#save-path")
    path.fill("../outside.toml")
    tab.page.locator("#save-folder").click()
    banner = tab.page.locator("#banner")
    banner.wait_for(state="visible")
    assert banner.inner_text() == (
        f"Not saved: cannot save outside the scenario folder {root}: ../outside.toml"
    )
    assert not (root.parent / "outside.toml").exists()
    tab.shot("13_save_error.png")
    target = root / "asked.toml"
    target.write_text("# keep me\n")
    asked: list[str] = []

    def answer(dialog, accept: bool) -> None:
        asked.append(dialog.message)
        dialog.accept() if accept else dialog.dismiss()

    path.fill("asked.toml")
    tab.page.once("dialog", lambda d: answer(d, False))
    tab.page.locator("#save-folder").click()
    tab.page.locator("#status").get_by_text("not saved").wait_for()
    assert asked == ["asked.toml exists. Replace it with this scenario?"]
    assert target.read_text() == "# keep me\n"
    tab.page.once("dialog", lambda d: answer(d, True))
    tab.page.locator("#save-folder").click()
    tab.page.locator("#status").get_by_text("saved asked.toml").wait_for()
    assert len(asked) == 2 and "eagle_moment" in target.read_text()
    # The refused save (403) and the two answers "it exists" (409) are all the console shows.
    assert len(tab.errors) == 3 and all(("403" in e or "409" in e) for e in tab.errors)
    tab.errors.clear()


def _world_to_screen(tab: Page):
    """Side view: world (X, Y) m -> page pixels, from where P1 and P2 are drawn."""
    box = tab.page.locator("#view").bounding_box()
    targets = tab.hooks("scenario()")["targets"]
    p1, p2 = tab.hooks("targetScreen(0)"), tab.hooks("targetScreen(1)")
    k = (p2["x"] - p1["x"]) / (targets[1][0] - targets[0][0])  # px per m (X grows rightwards)

    def at(x: float, y: float) -> tuple[float, float]:
        return box["x"] + p1["x"] + (x - targets[0][0]) * k, box["y"] + p1["y"] - (
            y - targets[0][1]
        ) * k

    return at


def test_a_target_dragged_out_of_reach_says_so_at_once(tab: Page):
    """The envelope in the side view; a target dragged where the bird cannot climb shows its
    verdict and cause beside it while the pointer is still down, in red."""
    tab.hooks("setMode('side')")
    tab.page.wait_for_function("window.__studio.envelope !== null", timeout=20_000)
    env = tab.hooks("envelope")
    assert len(env["region"]) > 10 and all(leg["verdict"] == "reachable" for leg in env["legs"])
    assert tab.page.locator("#verdicts .verdict-label:visible").count() == 0
    tab.shot("20_envelope_side_view.png", "#view")
    at = _world_to_screen(tab)
    # P2 from (-70, 45) to 10 m past P1 and 60 m above it: a 80 deg climb.
    x0, y0 = at(-70.0, 45.0)
    x1, y1 = at(-55.0, 90.0)
    # From here: the drag's own times (the verdicts' and, beside them, the flights').
    tab.page.evaluate(
        "window.__studio.envelopeMs.length = 0; window.__studio.roundTripMs.length = 0"
    )
    tab.page.mouse.move(x0, y0)
    tab.page.mouse.down()
    tab.page.mouse.move(x1, y1, steps=8)
    label = tab.page.locator('#verdicts .verdict-label[data-target="1"]')
    label.wait_for(state="visible", timeout=5_000)  # the pointer is still down
    text = label.inner_text()
    assert text.startswith("P2 out of reach") and "needs a" in text and "deg climb" in text, text
    assert "sustains at most" in text
    tab.shot("21_target_out_of_reach_while_dragging.png", "#view")
    tab.page.mouse.up()
    tab.wait_idle()
    leg = tab.hooks("envelope")["legs"][1]
    moved = tab.hooks("scenario()")["targets"][1]
    assert leg["verdict"] == "out of reach" and leg["target_m"] == moved
    # Beside its target, and the target drawn in the verdict's red.
    p = tab.hooks("targetScreen(1)")
    lb = label.bounding_box()
    box = tab.page.locator("#view").bounding_box()
    assert (
        abs(lb["y"] - box["y"] - p["y"]) < 40
        and min(abs(lb["x"] - box["x"] - p["x"]), abs(lb["x"] + lb["width"] - box["x"] - p["x"]))
        < 40
    )
    px = tab.view_pixels()[int(p["y"]), int(p["x"])]
    assert px[0] > 150 and px[1] < 90 and px[2] < 90, px
    row = tab.page.locator('#targets-panel [data-target="1"] .ahead')
    assert row.get_attribute("data-verdict") == "out of reach" and "needs a" in row.inner_text()
    tab.shot("22_target_out_of_reach_page.png")
    # Drag-to-message latency, the page's own clock (each envelope answered for the scenario
    # as it then stood).
    ms, flights = tab.hooks("envelopeMs"), tab.hooks("roundTripMs")
    assert ms and np.median(ms) < 1000, ms
    print(
        f"drag -> verdict shown: median {np.median(ms):.0f} ms, max {max(ms):.0f} ms, n {len(ms)};"
        f" drag -> flight drawn: median {np.median(flights):.0f} ms, n {len(flights)}"
    )
    # Dragged back, the message goes.
    tab.page.locator("#undo").click()
    tab.page.wait_for_function(
        "window.__studio.envelope && window.__studio.envelope.legs[1].verdict === 'reachable'"
        " && JSON.stringify(window.__studio.envelope.targets) === JSON.stringify(window.__studio.scenario().targets)",
        timeout=10_000,
    )
    assert not label.is_visible()


def test_switching_the_model_switches_the_search_and_says_so(tab: Page):
    """moment -> sweep: the search follows to the sweep model's default (the file's line
    search was not chosen here), the search control shows it, and the answer is a flight or,
    while the sweep model cannot fly this scenario (this eagle has no tail, and its beat-mean
    pitch is unstable without one: refused before the flight), a message saying so; never a
    crash.  A search the person chose stays."""
    tab.open_group("control")
    defaults = tab.page.evaluate("fetch('/api/controls').then((r) => r.json())")["default_search"]
    search = tab.field("control.search")
    assert search.locator("select").input_value() == "line"  # eagle_moment.toml says so
    n = tab.count()
    tab.field("control.model").locator("select").select_option("sweep")
    tab.wait_idle(n, glb=False)
    assert tab.hooks("scenario()")["control"]["search"] == defaults["sweep"] == "energy"
    assert search.locator("select").input_value() == "energy"
    assert "switched from line to energy" in search.locator(".note").inner_text()
    assert search.locator(".chip").inner_text() == "default energy"  # the model's own
    if tab.hooks("lastError") is None:
        assert tab.flight()["summary"]["model"] == "sweep"
    else:
        banner = tab.page.locator("#banner")
        assert banner.is_visible()
        text = banner.inner_text()
        assert text.startswith("Switched to the sweep model (search: energy)"), text
        assert "needs a tail" in text, text
    tab.shot("23_switched_to_sweep.png")
    search.scroll_into_view_if_needed()
    tab.shot("24_search_follows_the_model.png", '.ctl[data-key="control.search"]')
    # Back to moment: its own default (energy control), and it flies.
    n = tab.count()
    tab.field("control.model").locator("select").select_option("moment")
    tab.wait_idle(n, glb=False)
    assert search.locator("select").input_value() == defaults["moment"] == "energy"
    assert tab.hooks("lastError") is None and tab.flight()["summary"]["model"] == "moment"
    assert not tab.page.locator("#banner").is_visible()
    # A search chosen by the person is kept across a switch, and the note says so.
    n = tab.count()
    search.locator("select").select_option("closest")
    tab.wait_idle(n, glb=False)
    n = tab.count()
    tab.field("control.model").locator("select").select_option("handcrafted")
    tab.wait_idle(n, glb=False)
    n = tab.count()
    tab.field("control.model").locator("select").select_option("moment")
    tab.wait_idle(n, glb=False)
    assert tab.hooks("scenario()")["control"]["search"] == "closest"
    assert "kept closest" in search.locator(".note").inner_text()


# --- the bird after an edit: its animation alone, or a new .glb ---------------------------------


def _fetched(tab: Page, part: str) -> int:
    """How many requests the page made for URLs containing ``part`` (resource timing)."""
    return int(
        tab.page.evaluate(
            f"performance.getEntriesByType('resource').filter(e => e.name.includes({part!r})).length"
        )
    )


def _edit_target(tab: Page, index: int, y: float) -> None:
    box = tab.page.locator(f'[data-target="{index}"] input[aria-label="targets[{index}][1]"]')
    box.fill(f"{y:g}")
    box.press("Enter")


JOINTS = ("bird.rig", "head", "wing.R.hand", "wing.L.primary.10", "tail.R.06", "foot.L")


def test_an_edit_that_keeps_the_bird_animates_it_without_a_glb(tab: Page):
    """A moved target changes the flight, not the bird: the page fetches only the flight's
    animation.bin, keeps the loaded rig, and the bird flies the new path; the clip it builds
    puts every joint where the .glb's own clip does (within 1e-4 m)."""
    tab.page.evaluate("performance.setResourceTimingBufferSize(10000)")
    before = tab.flight()
    glbs, anims = _fetched(tab, "flight.glb"), _fetched(tab, "animation.bin")
    x, y = tab.hooks("scenario()")["targets"][3]
    n = tab.count()
    _edit_target(tab, 3, y + 3.0)
    tab.wait_idle(n)
    after = tab.flight()
    assert after["flight_id"] != before["flight_id"]
    assert after["geometry_key"] == before["geometry_key"]
    assert tab.hooks("birdLoads")[-1]["path"] == "animation"
    assert tab.hooks("birdLoads")[-1]["flight"] == after["flight_id"]
    assert _fetched(tab, "flight.glb") == glbs and _fetched(tab, "animation.bin") == anims + 1
    # The bird flies the new path: at the step where the two paths are farthest apart its rig
    # is at the new flight's cg (the rig node is the cg less the body-frame cg offset, cm).
    s0, s1 = before["series"], after["series"]
    m = min(len(s0["t"]), len(s1["t"]))
    gap = np.hypot(np.subtract(s1["x"][:m], s0["x"][:m]), np.subtract(s1["y"][:m], s0["y"][:m]))
    k = int(np.argmax(gap))
    assert gap[k] > 1.0
    t = s1["t"][k]
    rig = np.array(tab.hooks(f"nodeWorld('bird.rig', {t})"))
    assert np.hypot(rig[2] - s1["x"][k], rig[1] - s1["y"][k]) < 0.3
    assert np.hypot(rig[2] - s0["x"][k], rig[1] - s0["y"][k]) > gap[k] - 0.3
    # The same joints from the .glb of the same flight.
    times = [0.0, 1.234, t, 0.5 * after["summary"]["duration_s"] + 0.011]
    mine = [[tab.hooks(f"nodeWorld('{j}', {tt})") for j in JOINTS] for tt in times]
    tab.hooks(f"setTime({t})")
    tab.shot("20_bird_after_animation_update.png", "#view")
    tab.hooks("setBirdUpdate('glb')")
    tab.page.evaluate("window.__studio.reloadBird()")
    tab.hooks("setBirdUpdate('auto')")
    assert tab.hooks("birdLoads")[-1]["path"] == "glb"
    assert _fetched(tab, "flight.glb") == glbs + 1
    theirs = [[tab.hooks(f"nodeWorld('{j}', {tt})") for j in JOINTS] for tt in times]
    diff = np.abs(np.array(mine, dtype=float) - np.array(theirs, dtype=float))
    assert diff.max() < 1e-4, diff.max()
    print("max joint difference, client clip vs glb clip:", diff.max(), "m")
    spread = np.ptp(np.array(theirs, dtype=float)[2], axis=0)  # the joints are apart (not 0)
    assert spread.max() > 0.5
    tab.hooks(f"setTime({t})")
    tab.shot("21_same_flight_from_its_glb.png", "#view")


def _direct(flight: dict) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The bird of a flight's scenario as ``export.gltf.build`` makes it here, away from the
    studio: its mesh's POSITION accessor and its two images sampled as ``birdInfo`` samples."""
    import pygltflib

    from birdflight.core.flight import fly
    from birdflight.export import gltf
    from birdflight.scenario import from_dict

    scn = from_dict(flight["scenario"], "test")
    short = scn.model_copy(
        update={"simulation": scn.simulation.model_copy(update={"duration": 0.2})}
    )
    doc = pygltflib.GLTF2.load_from_bytes(b"".join(gltf.build(fly(short)).save_to_bytes()))
    blob = doc.binary_blob()
    acc = doc.accessors[doc.meshes[0].primitives[0].attributes.POSITION]
    view = doc.bufferViews[acc.bufferView]
    positions = np.frombuffer(blob, "<f4", acc.count * 3, view.byteOffset or 0)
    images = {}
    for slot, image in zip(("map", "normalMap"), doc.images, strict=True):
        v = doc.bufferViews[image.bufferView]
        png = blob[v.byteOffset : v.byteOffset + v.byteLength]
        pixels = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
        images[slot] = pixels[::BIRD_STEP, ::BIRD_STEP].reshape(-1)
    return positions, images


BIRD_STEP = 8  # birdInfo's sampling of the textures (every 8th pixel of 512)


def _assert_bird_is(tab: Page, flight: dict) -> dict:
    """The bird the page draws is the flight's own: its mesh's rest positions are the .glb's
    built directly (bit for bit, float32) and its textures are that .glb's images (within one
    level of 255: the browser's PNG decoder)."""
    info = tab.hooks(f"birdInfo({BIRD_STEP})")
    positions, images = _direct(flight)
    np.testing.assert_array_equal(np.asarray(info["positions"], dtype=np.float32), positions)
    assert info["textureKey"] == flight["texture_key"]
    for slot, want in images.items():
        got = np.asarray(info["pixels"][slot], dtype=int)
        assert got.shape == want.shape, slot
        assert np.abs(got - want.astype(int)).max() <= 1, slot
    return info


def test_a_mass_edit_flies_the_bird_held_with_the_new_flight(tab: Page):
    """The mass is not drawn: a heavier bird keeps the geometry key, so the page fetches the new
    flight's animation.bin only; the bird it draws is the one a .glb of the new scenario holds."""
    tab.page.evaluate("performance.setResourceTimingBufferSize(10000)")
    before = tab.flight()
    glbs, birds = _fetched(tab, "flight.glb"), _fetched(tab, "bird.glb")
    tab.open_group("bird")
    box = tab.field("bird.mass").locator("input.num")
    box.scroll_into_view_if_needed()
    mass = float(box.input_value())
    n = tab.count()
    box.fill(f"{mass * 1.1:g}")
    box.press("Enter")
    tab.wait_idle(n)
    after = tab.flight()
    assert after["scenario"]["bird"]["mass"] == pytest.approx(mass * 1.1)
    assert after["summary"] != before["summary"]
    assert after["geometry_key"] == before["geometry_key"]
    load = tab.hooks("birdLoads")[-1]
    assert load["flight"] == after["flight_id"] and load["path"] == "animation"
    assert _fetched(tab, "flight.glb") == glbs and _fetched(tab, "bird.glb") == birds
    _assert_bird_is(tab, after)


def test_an_edit_of_the_bird_loads_its_new_glb(tab: Page):
    """A longer hand (wing.semispan_primaries) is another mesh and skeleton: a new .glb, without
    its images (the page keeps the textures of the same texture key, decoded and on the GPU);
    the bird drawn is the new scenario's, its textures its own. A new colour is new images."""
    tab.page.evaluate("performance.setResourceTimingBufferSize(10000)")
    before = tab.flight()
    old = tab.hooks(f"birdInfo({BIRD_STEP})")
    birds = _fetched(tab, "bird.glb")
    glbs, anims = _fetched(tab, "flight.glb"), _fetched(tab, "animation.bin")
    tab.open_group("wing")
    box = tab.field("wing.semispan_primaries").locator("input.num")
    box.scroll_into_view_if_needed()
    value = float(box.input_value())
    n = tab.count()
    box.fill(f"{value + 0.03:g}")
    box.press("Enter")
    tab.wait_idle(n)
    after = tab.flight()
    assert after["scenario"]["wing"]["semispan_primaries"] == pytest.approx(value + 0.03)
    assert after["geometry_key"] != before["geometry_key"]
    assert tab.hooks("birdLoads")[-1]["path"] == "glb"
    assert tab.hooks("birdLoads")[-1]["textures"] == "held"
    assert after["texture_key"] == before["texture_key"]
    assert _fetched(tab, "bird.glb") == birds + 1  # the new .glb, once, without its images
    assert _fetched(tab, "flight.glb") == glbs and _fetched(tab, "animation.bin") == anims
    info = _assert_bird_is(tab, after)
    assert len(info["positions"]) != len(old["positions"]) or info["positions"] != old["positions"]
    tab.shot("22_bird_after_a_span_edit.png", "#view")
    # Another plumage colour: other images, fetched with the .glb (none kept from before).
    tab.open_group("appearance")
    colour = tab.field("appearance.plumage").locator("input").first
    colour.scroll_into_view_if_needed()
    n = tab.count()
    colour.fill("#8a6a3a")
    colour.press("Enter")
    tab.wait_idle(n)
    paler = tab.flight()
    assert paler["scenario"]["appearance"]["plumage"] == "#8a6a3a"
    assert paler["texture_key"] != after["texture_key"]
    assert tab.hooks("birdLoads")[-1]["textures"] == "fetched"
    assert _fetched(tab, "flight.glb") == glbs + 1
    new = _assert_bird_is(tab, paler)
    assert new["pixels"]["map"] != info["pixels"]["map"]


def test_the_ground_is_the_meadow_and_the_bird_casts_its_shadow(tab: Page):
    """The ground wears the video's meadow (/api/ground.png) and the bird, flown low and seen
    from above, casts the sun's shadow on it: ground pixels that keep their hue at 0.3 of their
    light (SHADE) where the bird, hidden, leaves them lit. The shadow map is drawn only while
    its patch of ground is in view (not for the eagle 23 m up seen from follow)."""
    tab.page.wait_for_function("window.__studio.groundLoaded()", timeout=20_000)
    frames = "new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)))"
    tab.hooks("setTime(0.3)")
    tab.page.evaluate(frames)
    assert not tab.hooks("shadowDrawn()")  # 23 m up, from follow: its shadow is out of view
    n = tab.count()
    tab.page.evaluate(
        """() => { const b = document.querySelector('input[aria-label="initial.position[1]"]');
                   b.value = '2.5'; b.dispatchEvent(new Event('change', { bubbles: true })); }"""
    )
    tab.wait_idle(n)
    assert tab.flight()["series"]["y"][0] == pytest.approx(2.5)
    tab.hooks("setMode('orbit')")
    tab.hooks("setTime(0.3)")
    box = tab.page.locator("#view").bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    tab.page.mouse.move(cx, cy)  # turn the orbit camera to look down on the bird
    tab.page.mouse.down()
    tab.page.mouse.move(cx + 60, cy + 160, steps=8)
    tab.page.mouse.up()
    tab.page.evaluate(frames)
    assert tab.hooks("shadowDrawn()")
    tab.shot("23_meadow_and_the_birds_shadow.png", "#view")
    lit_and_shade = tab.view_pixels().astype(float)
    tab.hooks("setBirdVisible(false)")
    tab.page.evaluate(frames)
    lit = tab.view_pixels().astype(float)
    tab.hooks("setBirdVisible(true)")
    assert lit.mean(axis=(0, 1))[1] > lit.mean(axis=(0, 1))[0]  # green grass
    ratio = lit_and_shade / np.maximum(lit, 1.0)
    shaded = (
        (np.abs(ratio.mean(axis=2) - 0.3) < 0.08)
        & (np.ptp(ratio, axis=2) < 0.12)  # the same hue: ground, not the brown bird
        & (lit.min(axis=2) > 30)
    )
    print("shaded pixels:", int(shaded.sum()), "of", shaded.size)
    assert shaded.sum() > 1500
