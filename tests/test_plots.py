"""`birdflight plot` and the figures of export.plots."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from typer.testing import CliRunner

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from PIL import Image  # noqa: E402

from birdflight.cli import app  # noqa: E402
from birdflight.core import kernel as K  # noqa: E402
from birdflight.core.flight import Flight, fly  # noqa: E402
from birdflight.export import flightdir, plots  # noqa: E402

FIGURES = ("trajectory.png", "wing_angles.png", "forces.png", "motion.png")


@pytest.fixture(scope="module")
def flight(handcrafted) -> Flight:
    """The hand-crafted take-off, cut to 2 s: about five wingbeats, all at full amplitude."""
    sim = handcrafted.simulation.model_copy(update={"duration": 2.0})
    return fly(handcrafted.model_copy(update={"simulation": sim}))


@pytest.fixture(scope="module")
def flight_dir(flight: Flight, tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("flight")
    flightdir.write(flight, folder)
    return folder


def test_plot_writes_four_pngs_of_the_stated_size(flight_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "figs"
    res = CliRunner().invoke(app, ["plot", str(flight_dir), "--out", str(out)])
    assert res.exit_code == 0, res.output
    for name in FIGURES:
        path = out / name
        assert path.stat().st_size > 10_000, name  # a figure, not an empty canvas
        with Image.open(path) as im:
            assert im.format == "PNG"
            assert im.size == plots.FIGURE_PIXELS[name], name
    assert sorted(p.name for p in out.iterdir()) == sorted(FIGURES)  # no temporary files left


def test_plot_defaults_to_the_flight_folder(flight_dir: Path) -> None:
    res = CliRunner().invoke(app, ["plot", str(flight_dir)])
    assert res.exit_code == 0, res.output
    assert all((flight_dir / name).is_file() for name in FIGURES)


def test_plot_of_a_folder_without_a_flight_exits_2_naming_the_file(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["plot", str(tmp_path)])
    assert res.exit_code == 2
    assert "missing scenario.toml" in res.output


def test_plot_of_a_broken_record_exits_2_naming_flight_npz(
    flight_dir: Path, tmp_path: Path
) -> None:
    for name in ("scenario.toml", "summary.json"):
        (tmp_path / name).write_bytes((flight_dir / name).read_bytes())
    (tmp_path / "flight.npz").write_bytes(b"not a zip file")
    res = CliRunner().invoke(app, ["plot", str(tmp_path)])
    assert res.exit_code == 2
    assert "flight.npz" in res.output and "broken" in res.output


def test_two_beats_runs_from_one_downstroke_start_to_the_third(flight: Flight) -> None:
    sel, caption = plots.two_beats(flight)
    stroke = flight.diag(K.D_STROKE)
    down = stroke == 1
    starts = np.flatnonzero(down & ~np.concatenate(([False], down[:-1])))
    assert sel.start in starts and sel.stop - 1 in starts
    assert np.count_nonzero((starts >= sel.start) & (starts < sel.stop)) == 3
    period = 1.0 / flight.scenario.beat.frequency
    dt = flight.scenario.simulation.dt
    span = flight.t[sel.stop - 1] - flight.t[sel.start]
    assert abs(span - 2 * period) <= dt  # beat starts fall on the sampling grid within dt
    assert "two wingbeats" in caption


def test_two_beats_falls_back_to_the_whole_flight_without_a_beat(flight: Flight) -> None:
    rec = flight.rec.copy()
    rec[:, 1 + K.N_STATE + K.D_STROKE] = 0.0  # a glide: no stroke at all
    gliding = dataclasses.replace(flight, rec=rec)
    sel, caption = plots.two_beats(gliding)
    assert (sel.start, sel.stop) == (0, len(flight.t))
    assert "whole flight" in caption


def test_shade_strokes_draws_each_stroke_to_the_midpoints_between_samples() -> None:
    t = np.arange(7) * 0.02
    stroke = np.array([1, 1, 2, 2, 2, 0, 1])
    fig, ax = plt.subplots()
    plots.shade_strokes(ax, t, stroke)
    extents = np.array([(p.get_x(), p.get_x() + p.get_width()) for p in ax.patches])
    plt.close(fig)
    # down 0-1, up 2-4, (none at 5), down 6; each sample covers +-dt/2
    np.testing.assert_allclose(extents, [(-0.01, 0.03), (0.03, 0.09), (0.11, 0.13)], atol=1e-12)


# --- a flight in three dimensions -------------------------------------------------------


@pytest.fixture(scope="module")
def flight3d(handcrafted) -> Flight:  # type: ignore[no-untyped-def]
    """The banked, yawed eagle in 3-D (tests/flight3d.py), 3 s, past two targets."""
    from .flight3d import banked_flight

    return banked_flight(handcrafted, 3.0, targets=[(20.0, 22.0), (35.0, 18.0)])


def test_plot_of_a_3d_flight_folder_has_the_top_view(flight3d: Flight, tmp_path: Path) -> None:
    """`birdflight plot` of a 3-D flight's folder (read back from flight.npz): trajectory.png
    and motion.png at their 3-D sizes, the others at the planar ones."""
    folder = tmp_path / "f3d"
    folder.mkdir()
    flightdir.write(flight3d, folder)
    out = tmp_path / "figs"
    res = CliRunner().invoke(app, ["plot", str(folder), "--out", str(out)])
    assert res.exit_code == 0, res.output
    for name in FIGURES:
        with Image.open(out / name) as im:
            assert im.size == plots.FIGURE_PIXELS_3D[name], name
    assert plots.FIGURE_PIXELS_3D["trajectory.png"] != plots.FIGURE_PIXELS["trajectory.png"]


def test_top_view_draws_the_ground_track_seen_from_above(flight3d: Flight) -> None:
    """The top view's path is (X, Z) of the record, Z growing down the page (seen from
    above, the right of a bird flying toward +X is down); the targets sit at Z = 0; the body
    axis ticks point along the nose's ground projection: yawed 20 deg to the right of +X."""

    fig, ax = plt.subplots()
    plots.draw_top_view(ax, flight3d)
    path = ax.lines[0]
    np.testing.assert_array_equal(path.get_xdata(), flight3d.x)
    np.testing.assert_array_equal(path.get_ydata(), flight3d.z)
    assert flight3d.z[-1] > 5.0  # it drifted well to its right
    assert ax.yaxis_inverted()
    tick = ax.lines[1]
    (x0, x1), (z0, z1) = tick.get_xdata(), tick.get_ydata()
    assert np.degrees(np.arctan2(z1 - z0, x1 - x0)) == pytest.approx(20.0, abs=1e-6)
    targets = [ln for ln in ax.lines if ln.get_marker() == "o" and ln.get_markersize() == 10]
    assert [(float(ln.get_xdata()[0]), float(ln.get_ydata()[0])) for ln in targets] == [
        (20.0, 0.0),
        (35.0, 0.0),
    ]
    plt.close(fig)


def test_3d_motion_uses_the_3d_speed_and_climb(flight3d: Flight) -> None:
    """A 3-D flight's ground speed counts vz and its climb angle is above the horizontal: in
    still air the ground speed is the airspeed (the record's), which the planar (X, Y) speed
    is not once the bird drifts sideways."""

    air = flight3d.diag(K.D_AIRSPEED)
    np.testing.assert_allclose(flight3d.speed, air, rtol=1e-9)
    assert np.max(np.abs(np.hypot(flight3d.vx, flight3d.vy) - air)) > 0.5  # the (X, Y) speed
    vh = np.hypot(flight3d.vx, flight3d.vz)
    np.testing.assert_allclose(np.tan(flight3d.climb_angle), flight3d.vy / vh, rtol=1e-9)


def test_3d_side_view_draws_the_nose_projected(flight3d: Flight) -> None:
    """The side view of the yawed bird draws its body axis projected on the X-Y plane: the
    tick's slope is tan(pitch) / cos(yaw), steeper than the pitch itself."""
    from birdflight.core.columns import SIXDOF_COLUMNS

    cols = {c.name: c.compute(flight3d) for c in SIXDOF_COLUMNS}
    fig, ax = plt.subplots()
    plots.draw_trajectory(ax, flight3d)
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), flight3d.y)
    (x0, x1), (y0, y1) = ax.lines[1].get_xdata(), ax.lines[1].get_ydata()
    pitch, yaw = cols["pitch_deg"][0], cols["yaw_deg"][0]
    assert (y1 - y0) / (x1 - x0) == pytest.approx(np.tan(pitch) / np.cos(yaw), rel=1e-9)
    assert abs(np.tan(pitch) / np.cos(yaw) - np.tan(pitch)) > 0.01
    plt.close(fig)


def test_3d_trajectory_png_shows_the_whole_track_of_a_circuit(
    root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """eagle_turns flies a loop about as wide as it is long (about 190 m of Z over 190 m of
    X): both panels keep one scale, and neither cuts the track or a target off (with a
    shared X a panel's aspect could only be met by shrinking its vertical limits, and the top
    view lost 16 m of its track)."""
    from birdflight.scenario import load

    flight = fly(load(root / "scenarios/eagle_turns.toml"))
    figures: list[plt.Figure] = []
    monkeypatch.setattr(plots.plt, "close", figures.append)
    plots.trajectory_png(flight, tmp_path / "trajectory.png")
    (fig,) = figures
    side, top = fig.axes
    fig.canvas.draw()  # applies the aspect, as savefig did
    pts = np.array(flight.scenario.target_points)
    for ax, v, t in ((side, flight.y, pts[:, 1]), (top, flight.z, pts[:, 2])):
        (x0, x1), (lo, hi) = ax.get_xlim(), sorted(ax.get_ylim())
        assert x0 <= min(flight.x.min(), pts[:, 0].min())
        assert x1 >= max(flight.x.max(), pts[:, 0].max())
        assert lo <= min(v.min(), t.min()) and hi >= max(v.max(), t.max()), (lo, hi)
    assert np.ptp(flight.z) > 150.0  # a circuit, not a straight line
    for ax in (side, top):  # one metre is as long across as up the page
        bb = ax.get_window_extent()
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert abs(bb.width / (x1 - x0)) == pytest.approx(abs(bb.height / (y1 - y0)), rel=1e-3)
    monkeypatch.undo()
    plt.close(fig)
