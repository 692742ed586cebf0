"""Matplotlib figures of a flight.  Imported lazily: the core never imports this."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core import kernel as K  # noqa: E402
from ..core.flight import Flight  # noqa: E402
from ..core.landing import touchdown_of  # noqa: E402
from ..core.tunnel import TunnelResult  # noqa: E402
from . import rig as R  # noqa: E402

TARGET_STYLE = {"ms": 10, "mec": "darkgoldenrod", "mew": 1.5}


def draw_targets(ax: plt.Axes, flights: list[Flight], top: bool = False) -> None:
    """The targets of the first flight: filled where every flight reached it, hollow where
    none did, half filled where some did (those that missed it are named beside it).  ``top``:
    in a top view (X, Z), each target at its Z (0 for a target in the vertical plane)."""
    names = [f.scenario.control.model for f in flights]
    for k, (tx, t_y, t_z) in enumerate(flights[0].scenario.target_points):
        ty = t_z if top else t_y
        missed = [
            n
            for n, f in zip(names, flights, strict=True)
            if k < len(f.targets) and not f.targets[k].reached
        ]
        if not missed:
            style = {"mfc": "gold"}
        elif len(missed) == len(flights):
            style = {"mfc": "white"}
        else:
            style = {"mfc": "gold", "fillstyle": "left", "mfcalt": "white"}
        ax.plot(tx, ty, "o", zorder=5, **TARGET_STYLE, **style)  # type: ignore[arg-type]
        ax.annotate(f"P{k + 1}", (tx, ty), textcoords="offset points", xytext=(6, 6))
        if missed and len(flights) > 1:
            ax.annotate(
                f"missed by {', '.join(missed)}",
                (tx, ty),
                textcoords="offset points",
                xytext=(0, -18),
                ha="center",
                fontsize="small",
            )


def target_legend(ax: plt.Axes, **kw: Any) -> None:
    """The legend, with what a filled and a hollow target marker mean."""
    handles, labels = ax.get_legend_handles_labels()
    for face, text in (("gold", "target reached"), ("white", "target missed")):
        (h,) = ax.plot([], [], "o", mfc=face, **TARGET_STYLE)  # type: ignore[arg-type]
        handles.append(h)
        labels.append(text)
    ax.legend(handles, labels, **kw)


def draw_trajectory(
    ax: plt.Axes,
    flight: Flight,
    label: str | None = None,
    color: str = "C0",
    ticks: float = 0.5,
    targets: bool = True,
) -> None:
    """Flight path, the bird's body axis drawn every ``ticks`` seconds, and the targets; a 3-D
    flight's (X, Y) side view (``_draw_side_view_3d``)."""
    if flight.sixdof:
        _draw_side_view_3d(ax, flight, label, color, ticks, targets)
        return
    ax.plot(flight.x, flight.y, color=color, lw=1.6, label=label or flight.scenario.control.model)
    t = flight.t
    step = max(1, int(round(ticks / flight.scenario.simulation.dt)))
    h = flight.scenario.initial.heading
    span = max(np.ptp(flight.x), np.ptp(flight.y), 1.0)
    half = 0.012 * span
    for i in range(0, len(t), step):
        th = flight.body_angle[i]
        dx, dy = h * half * np.cos(th), half * np.sin(th)
        ax.plot(
            [flight.x[i] - dx, flight.x[i] + dx],
            [flight.y[i] - dy, flight.y[i] + dy],
            color="k",
            lw=1.2,
        )
        ax.plot(flight.x[i] + dx, flight.y[i] + dy, "o", color="k", ms=2.0)
    if targets and flight.scenario.targets:
        draw_targets(ax, [flight])


def draw_top_view(
    ax: plt.Axes,
    flight: Flight,
    label: str | None = None,
    color: str = "C0",
    ticks: float = 0.5,
    targets: bool = True,
) -> None:
    """A 3-D flight seen from above: the ground track (X, Z), the body axis projected on the
    ground every ``ticks`` seconds (dot = head), the targets (at Z = 0).  Z grows down the
    page, so the view is from above (X to the right, Y toward the reader) and a bird flying
    toward +X has its right wing toward the bottom."""
    _draw_projected(ax, flight, 2, label, color, ticks, targets)
    if not ax.yaxis_inverted():
        ax.invert_yaxis()


def _draw_side_view_3d(
    ax: plt.Axes,
    flight: Flight,
    label: str | None = None,
    color: str = "C0",
    ticks: float = 0.5,
    targets: bool = True,
) -> None:
    """``draw_trajectory`` of a 3-D flight: the body axis drawn is its projection on the
    X-Y plane (the attitude's body x), so a yawed body's tick shortens."""
    _draw_projected(ax, flight, 1, label, color, ticks, targets)


def _draw_projected(
    ax: plt.Axes,
    flight: Flight,
    axis: int,
    label: str | None,
    color: str,
    ticks: float,
    targets: bool,
) -> None:
    """A 3-D flight's path projected on the plane of world X and world ``axis`` (1: Y, the side
    view; 2: Z, the top view), with the attitude's body x projected on it every ``ticks``
    seconds (dot = head) and the targets."""
    v = flight.y if axis == 1 else flight.z
    ax.plot(flight.x, v, color=color, lw=1.6, label=label or flight.scenario.control.model)
    step = max(1, int(round(ticks / flight.scenario.simulation.dt)))
    half = 0.012 * max(np.ptp(flight.x), np.ptp(flight.y), np.ptp(flight.z), 1.0)
    idx = np.arange(0, len(flight.t), step)
    nose = R.quaternion_matrices(R.attitudes(flight)[idx])[:, :, 0]  # body x in the world
    for i, n in zip(idx, nose, strict=True):
        dx, dv = half * n[0], half * n[axis]
        ax.plot([flight.x[i] - dx, flight.x[i] + dx], [v[i] - dv, v[i] + dv], color="k", lw=1.2)
        ax.plot(flight.x[i] + dx, v[i] + dv, "o", color="k", ms=2.0)
    if targets and flight.scenario.targets:
        draw_targets(ax, [flight], top=axis == 2)


def _padded(v: np.ndarray, share: float = 0.05, least: float = 2.0) -> tuple[float, float]:
    """The range of ``v`` widened on each side by ``share`` of its span, at least ``least`` m."""
    lo, hi = float(np.min(v)), float(np.max(v))
    pad = max(share * (hi - lo), least)
    return lo - pad, hi + pad


def _trajectory_3d_png(flight: Flight, path: str | Path) -> None:
    """trajectory.png of a 3-D flight: the side view (X, Y) above the top view (X, Z), both to
    scale over the same X, each panel as tall as its span needs (within 1 : 4 of the other)."""
    w, h = FIGURE_PIXELS_3D["trajectory.png"]
    z = flight.z
    ys = np.concatenate([flight.y, [t[1] for t in flight.scenario.targets]])
    zs = np.concatenate([z, np.zeros(1), [t[2] for t in flight.scenario.target_points]])
    side_h, top_h = max(float(np.ptp(ys)), 1.0), max(float(np.ptp(zs)), 1.0)
    ratio = float(np.clip(side_h / top_h, 0.25, 4.0))
    fig, (side, top) = plt.subplots(
        2, 1, figsize=(w / 120, h / 120), dpi=120, sharex=True, height_ratios=[ratio, 1.0]
    )
    draw_trajectory(side, flight)
    draw_ground(side, flight)
    draw_top_view(top, flight)
    top.plot(flight.x[0], z[0], "o", color="C0", mfc="white", ms=6, label="start")
    # Both panels to one scale: with a shared X, "datalim" can only move a panel's vertical
    # limits, so X must span enough for the top view's track to fit its box (below; a short X
    # span cut the track of a circuit off).
    xs = np.concatenate([flight.x, [t[0] for t in flight.scenario.target_points]])
    side.set_xlim(*_padded(xs))
    lo, hi = _padded(zs)
    for ax, what in ((side, "Y (m, up)"), (top, "Z (m, to the right of +X)")):
        ax.set_ylabel(what)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    top.set_xlabel("X (m)")
    model = flight.scenario.control.model
    side.set_title(
        f"{flight.scenario.name}: {model} model, {flight.duration:.1f} s in 3-D "
        f"(body axis every 0.5 s, dot = head)\nside view"
    )
    top.set_title("top view (from above)")
    if flight.scenario.targets or touchdown_of(flight.scenario, flight.rec, flight.end):
        target_legend(side, loc="lower left", fontsize="small")
    top.legend(loc="best", fontsize="small")
    fig.tight_layout()
    box = top.get_position()
    need = (hi - lo) * (box.width * w) / (box.height * h)  # the X span at the top's scale
    x0, x1 = side.get_xlim()
    if need > x1 - x0:
        mid = 0.5 * (x0 + x1)
        side.set_xlim(mid - 0.5 * need, mid + 0.5 * need)
    fig.savefig(path, format="png")
    plt.close(fig)


def trajectory_png(flight: Flight, path: str | Path) -> None:
    """The paper's Fig. 11 style: path, attitude ticks (head = dot) and targets; a 3-D flight
    adds its top view below (``_trajectory_3d_png``)."""
    if flight.sixdof:
        _trajectory_3d_png(flight, path)
        return
    fig, ax = plt.subplots(figsize=(9, 5), dpi=120)
    draw_trajectory(ax, flight)
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    model = flight.scenario.control.model
    ax.set_title(
        f"{flight.scenario.name}: {model} model, {flight.duration:.1f} s "
        f"(body axis every 0.5 s, dot = head)"
    )
    draw_ground(ax, flight)
    if flight.scenario.targets or touchdown_of(flight.scenario, flight.rec, flight.end):
        target_legend(ax, loc="lower left", fontsize="small")
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def draw_ground(ax: plt.Axes, flight: Flight) -> None:
    """The ground (when the flight comes within 5 m of it), the landing point or perch of
    ``[landing]``, and the touchdown: a green triangle for a landing, a red cross for a crash."""
    scn = flight.scenario
    ground = scn.simulation.ground
    if len(flight.y) and flight.y.min() - ground < 5.0:
        ax.axhline(ground, color="saddlebrown", lw=1.0)
    land = scn.landing
    if land is not None and land.point is not None:
        style = "s" if land.perch else "v"
        ax.plot(*land.point, style, color="saddlebrown", ms=7, mfc="none", label="landing point")
    td = touchdown_of(scn, flight.rec, flight.end)
    if td is not None:
        ok = td.landed
        ax.plot(
            *td.position,
            "^" if ok else "X",
            color="green" if ok else "red",
            ms=9,
            label=("landed" if ok else "crashed") + f", {td.speed:.1f} m/s",
        )


def landing_png(flight: Flight, path: str | Path, seconds: float = 4.0) -> None:
    """The last ``seconds`` before the touchdown: the path to scale with the body axis every
    0.1 s, and speed, sink rate and body angle over time with the touchdown bounds."""
    scn = flight.scenario
    td = touchdown_of(scn, flight.rec, flight.end)
    if td is None:
        raise ValueError("the flight ended without meeting the ground or its perch")
    from ..core.landing import max_speed

    last = flight.t >= flight.t[-1] - seconds
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), dpi=110, height_ratios=[1.1, 1])
    ax = axes[0]
    x, y, th = flight.x[last], flight.y[last], flight.body_angle[last]
    ax.plot(x, y, color="C0", lw=1.6, label="path")
    h = scn.initial.heading
    half = 0.25 * max(float(np.ptp(y)), 1.0) * 0.3
    step = max(1, int(round(0.1 / scn.simulation.dt)))
    for i in range(0, len(x), step):
        dx, dy = h * half * np.cos(th[i]), half * np.sin(th[i])
        ax.plot([x[i] - dx, x[i] + dx], [y[i] - dy, y[i] + dy], color="k", lw=1.0)
        ax.plot(x[i] + dx, y[i] + dy, "o", color="k", ms=1.8)
    draw_ground(ax, flight)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    ax.set_title(f"{scn.name}: {td.why}", fontsize=9)
    b = axes[1]
    t = flight.t[last]
    b.plot(t, flight.speed[last], color="C0", label="speed (m/s)")
    b.plot(t, -flight.vy[last], color="C1", label="sink rate (m/s)")
    b.plot(t, np.degrees(th) / 10.0, color="C2", label="body angle (deg / 10)")
    land = scn.landing
    b.axhline(max_speed(scn), color="C0", ls=":", lw=1, label="speed bound")
    b.axhline(land.max_sink_rate if land else 3.05, color="C1", ls=":", lw=1, label="sink bound")
    b.axhline(0.0, color="k", lw=0.6)
    b.set_xlabel("t (s)")
    b.grid(alpha=0.3)
    b.legend(loc="upper left", fontsize="small", ncols=2)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def tunnel_png(res: TunnelResult, path: str | Path, name: str = "") -> None:
    """Thrust, normal force and moment over the sampled wingbeats, downstrokes shaded."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), dpi=110, sharex=True)
    for ax, y, lab in zip(
        axes,
        (res.thrust, res.normal, res.moment),
        ("thrust (N)", "normal force (N)", "moment (N m)"),
        strict=True,
    ):
        ax.plot(res.t, y, color="C0")
        ax.axhline(y.mean(), color="C3", ls="--", lw=1, label=f"mean {y.mean():.2f}")
        _shade_strokes(ax, res.t, res.stroke)
        ax.set_ylabel(lab)
        ax.legend(loc="upper right")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    axes[0].set_title(
        f"wind tunnel {name}: {res.speed:g} m/s, body angle {np.degrees(res.body_angle):.1f} deg (downstrokes shaded)"
    )
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def _shade_strokes(ax: plt.Axes, t: np.ndarray, stroke: np.ndarray) -> None:
    down = stroke == 1
    edges = np.flatnonzero(np.diff(down.astype(int)))
    starts = [0] if down[0] else []
    bounds = list(starts) + list(edges + 1)
    if down[0]:
        bounds = [0] + list(edges + 1)
    else:
        bounds = list(edges + 1)
    for a, b in zip(bounds[0::2], bounds[1::2] + [len(t) - 1], strict=False):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color="0.85", zorder=0)


# --- figures of a flight folder (`birdflight plot`) --------------------------------------------

#: Pixel size (width, height) of each figure ``write_all`` draws, next to its file name.
FIGURE_PIXELS = {
    "trajectory.png": (1080, 600),
    "wing_angles.png": (1200, 900),
    "forces.png": (1200, 900),
    "motion.png": (1200, 900),
}
#: The figures that differ for a flight in 3-D (``rig.is_3d``): trajectory.png stacks the top
#: view under the side view, motion.png adds a row of roll, yaw and ground track.
FIGURE_PIXELS_3D = {**FIGURE_PIXELS, "trajectory.png": (1080, 1080), "motion.png": (1200, 1150)}
_DPI = 100
_DOWN_COLOR, _UP_COLOR = "#cfe3f7", "#f9dcc4"
_STROKE_LABELS = {1: ("downstroke", _DOWN_COLOR), 2: ("upstroke", _UP_COLOR)}


def _figure(name: str, rows: int, three_d: bool = False) -> tuple[plt.Figure, np.ndarray]:
    w, h = (FIGURE_PIXELS_3D if three_d else FIGURE_PIXELS)[name]
    fig, axes = plt.subplots(rows, 1, figsize=(w / _DPI, h / _DPI), dpi=_DPI, sharex=True)
    return fig, np.atleast_1d(axes)


def _runs(values: np.ndarray) -> list[tuple[int, int, int]]:
    """Runs of equal values as (first index, last index, value)."""
    v = np.asarray(values).astype(int)
    cuts = np.flatnonzero(np.diff(v)) + 1
    starts = np.concatenate(([0], cuts))
    ends = np.concatenate((cuts - 1, [len(v) - 1]))
    return [(int(a), int(b), int(v[a])) for a, b in zip(starts, ends, strict=True)]


def shade_strokes(ax: plt.Axes, t: np.ndarray, stroke: np.ndarray) -> None:
    """Shade down- and upstrokes behind a time series.

    Parameters
    ----------
    ax : axes to draw in.
    t : (n,) sample times, s, evenly spaced.
    stroke : (n,) the stroke diagnostic ``K.D_STROKE`` at those times (0 none, 1 down, 2 up).
        Each sample stands for the half time step either side of it, so a boundary between a
        downstroke and an upstroke sample is drawn midway between them.
    """
    half = 0.5 * (t[1] - t[0]) if len(t) > 1 else 0.0
    labelled: set[int] = set()
    for a, b, s in _runs(stroke):
        if s not in _STROKE_LABELS:
            continue
        label, color = _STROKE_LABELS[s]
        ax.axvspan(
            t[a] - half,
            t[b] + half,
            color=color,
            zorder=0,
            lw=0,
            label=None if s in labelled else label,
        )
        labelled.add(s)


def _mark_phases(axes: np.ndarray, flight: Flight) -> None:
    """Dashed lines where the flight phase changes, each phase's mode written at the top."""
    t = flight.t
    phases = flight.scenario.phases
    for a, b, k in _runs(flight.diag(K.D_PHASE)):
        for ax in axes:
            if a > 0:
                ax.axvline(t[a], color="0.45", ls="--", lw=0.8, zorder=1)
        mode = phases[k].mode if 0 <= k < len(phases) else f"phase {k}"
        axes[0].text(
            0.5 * (t[a] + t[b]),
            1.01,
            mode,
            transform=axes[0].get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=9,
            color="0.3",
        )


def _beat_mean(flight: Flight, y: np.ndarray) -> np.ndarray | None:
    """Centred running mean of ``y`` over one wingbeat period (None if the period is < 3 steps)."""
    n = int(round(1.0 / (flight.scenario.beat.frequency * flight.scenario.simulation.dt)))
    if n < 3 or n >= len(y):
        return None
    kernel = np.ones(n) / n
    pad = np.pad(y, (n // 2, n - 1 - n // 2), mode="edge")
    return np.convolve(pad, kernel, mode="valid")


def two_beats(flight: Flight) -> tuple[slice, str]:
    """The samples of two whole wingbeats, for ``wing_angles_png``, and a caption.

    The first two beats whose three downstroke starts all lie where the bird flaps at full
    amplitude (flap weight ``K.D_FLAP`` = 1); failing that, the first two beats of any
    amplitude; failing that (no beat at all), the whole flight.
    """
    stroke = flight.diag(K.D_STROKE)
    down = stroke == 1
    starts = np.flatnonzero(down & ~np.concatenate(([False], down[:-1])))
    flap = flight.diag(K.D_FLAP)
    for full in (True, False):
        for i in range(len(starts) - 2):
            a, b = starts[i], starts[i + 2]
            if not full or np.all(flap[a:b] > 0.999):
                t0, t1 = flight.t[a], flight.t[b]
                return slice(a, b + 1), f"two wingbeats, t = {t0:.2f}-{t1:.2f} s"
    return slice(0, len(flight.t)), "whole flight (fewer than two wingbeats in it)"


def wing_angles_png(flight: Flight, path: str | Path) -> None:
    """Dihedral, sweep and tip twist of secondaries and primaries over two wingbeats (deg),
    down- and upstrokes shaded: the beat of Sect. 4.1 as the simulation sampled it."""
    sel, caption = two_beats(flight)
    t = flight.t[sel]
    stroke = flight.diag(K.D_STROKE)[sel]
    fig, axes = _figure("wing_angles.png", 3)
    rows = (
        ("dihedral β (deg)", K.D_BS, K.D_BP),
        ("sweep ζ (deg)", K.D_ZS, K.D_ZP),
        ("tip twist Θ (deg)", K.D_TS, K.D_TP),
    )
    for ax, (label, d_s, d_p) in zip(axes, rows, strict=True):
        shade_strokes(ax, t, stroke)
        ax.plot(t, np.degrees(flight.diag(d_s)[sel]), ".-", color="C0", ms=3, label="secondaries")
        ax.plot(t, np.degrees(flight.diag(d_p)[sel]), ".-", color="C3", ms=3, label="primaries")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", ncols=4, fontsize=9)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(t[0], t[-1])
    scn = flight.scenario
    axes[0].set_title(
        f"{scn.name}: wing angles over {caption} (f = {scn.beat.frequency:g} Hz, "
        f"one dot a time step of {scn.simulation.dt:g} s)"
    )
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def _moment_label(model: str) -> str:
    return {
        "handcrafted": "aerodynamic moment, Eq. 6 (N m)\n(not applied: body angle keyframed)",
        "moment": "servo moment I·ϑ̈, Eq. 11 (N m)",
        "sweep": "aerodynamic moment, Eq. 6 (N m)",
    }.get(model, "pitching moment (N m)")


def forces_png(flight: Flight, path: str | Path) -> None:
    """Thrust, normal force and pitching moment over the flight (every step, and the running
    mean over one wingbeat), the weight drawn on the normal-force axes, phases marked."""
    scn = flight.scenario
    fig, axes = _figure("forces.png", 3)
    rows = (
        ("thrust T (N)", flight.diag(K.D_THRUST)),
        ("normal force N (N)", flight.diag(K.D_NORMAL)),
        (_moment_label(scn.control.model), flight.diag(K.D_MOMENT)),
    )
    for ax, (label, y) in zip(axes, rows, strict=True):
        ax.plot(flight.t, y, color="C0", lw=0.7, alpha=0.8, label="every step")
        mean = _beat_mean(flight, y)
        if mean is not None:
            ax.plot(flight.t, mean, color="C3", lw=1.8, label="mean over one beat")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    weight = scn.bird.mass * scn.atmosphere.gravity
    axes[1].axhline(weight, color="C2", ls=":", lw=1.5, label=f"weight {weight:.1f} N")
    axes[0].legend(loc="upper right", fontsize=9)
    axes[1].legend(loc="upper right", fontsize=9)
    _finish_over_time(fig, axes, flight, "forces on the bird", path)


def _finish_over_time(
    fig: plt.Figure, axes: np.ndarray, flight: Flight, what: str, path: str | Path
) -> None:
    """Phases marked, the time axis over the whole flight, a title; write the PNG and close."""
    _mark_phases(axes, flight)
    axes[-1].set_xlabel("t (s)")
    axes[-1].set_xlim(flight.t[0], flight.t[-1])
    scn = flight.scenario
    fig.suptitle(f"{scn.name}: {what} ({scn.control.model} model)")
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def motion_png(flight: Flight, path: str | Path) -> None:
    """Speed (m/s), climb angle ν and body angle ϑ (deg) over the flight, phases marked; the
    body-angle keyframes (hand-crafted model) or the desired body angle (moment model) drawn
    with the body angle."""
    scn = flight.scenario
    three_d = flight.sixdof
    fig, axes = _figure("motion.png", 4 if three_d else 3, three_d)
    speed = flight.speed
    axes[0].plot(flight.t, speed, color="C0", label="ground speed")
    airspeed = flight.diag(K.D_AIRSPEED)
    if np.max(np.abs(airspeed - speed)) > 0.01:  # only when wind makes them differ
        axes[0].plot(flight.t, airspeed, color="C1", ls="--", lw=1, label="airspeed")
    axes[0].set_ylabel("speed (m/s)")
    axes[1].plot(flight.t, np.degrees(flight.climb_angle), color="C0")
    axes[1].set_ylabel("climb angle ν (deg)")
    axes[2].plot(flight.t, np.degrees(flight.body_angle), color="C0", label="body angle")
    if scn.control.model == "handcrafted" and scn.control.body_angle:
        keys = np.array(scn.control.body_angle, dtype=float)
        axes[2].plot(keys[:, 0], np.degrees(keys[:, 1]), "o", color="C3", ms=4, label="keyframes")
    elif scn.control.model == "moment":
        axes[2].plot(
            flight.t, np.degrees(flight.setpoint), color="C3", ls="--", lw=1, label="desired ϑᴰ"
        )
    axes[2].set_ylabel("body angle ϑ (deg)")
    if three_d:
        _draw_lateral(axes[3], flight)
    for ax in axes:
        ax.axhline(0.0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=9)
    axes[2].legend(loc="best", fontsize=9)
    _finish_over_time(fig, axes, flight, "speed and attitude", path)


def _draw_lateral(ax: plt.Axes, flight: Flight) -> None:
    """Roll φ, yaw ψ and the ground track χ (deg) of a 3-D flight; yaw and track continuous,
    the first of each within (-180, 180]."""
    from ..core.columns import SIXDOF_COLUMNS

    cols = {c.name: c.compute(flight) for c in SIXDOF_COLUMNS}
    ax.plot(flight.t, np.degrees(cols["roll_deg"]), color="C0", label="roll φ (right wing down +)")
    ax.plot(
        flight.t, np.degrees(np.unwrap(cols["yaw_deg"])), color="C1", label="yaw ψ (nose left +)"
    )
    ax.plot(flight.t, np.degrees(flight.ground_track), color="C2", ls="--", lw=1,
            label="ground track χ (left +)")  # fmt: skip
    ax.set_ylabel("roll, yaw, track (deg)")
    ax.legend(loc="best", fontsize=9)


def write_all(flight: Flight, out: str | Path) -> list[Path]:
    """Write trajectory.png, wing_angles.png, forces.png and motion.png into ``out``, and
    landing.png when the flight ended on the ground or its perch.

    Each file is written under a temporary name and renamed when complete
    (``atomic.atomic_path``), so an interrupted run leaves no partial image.  Returns the paths.
    """
    from .atomic import atomic_path

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    writers = {
        "trajectory.png": trajectory_png,
        "wing_angles.png": wing_angles_png,
        "forces.png": forces_png,
        "motion.png": motion_png,
    }
    if touchdown_of(flight.scenario, flight.rec, flight.end) is not None:
        writers["landing.png"] = landing_png
    written = []
    for name, draw in writers.items():
        with atomic_path(out / name) as tmp:
            draw(flight, tmp)
        written.append(out / name)
    return written


#: How ``birdflight reach`` marks a target of each verdict: marker style, text colour, legend.
VERDICT_LOOKS: dict[str, tuple[dict[str, Any], str, str]] = {
    "reachable": ({"mfc": "gold", "mec": "darkgoldenrod"}, "k", "in reach"),
    "marginal": (
        {"mfc": "gold", "mec": "C1", "fillstyle": "left", "mfcalt": "white"},
        "C1",
        "in the envelope, missed as the controller flies",
    ),
    "out of reach": ({"mfc": "white", "mec": "C3"}, "C3", "out of reach"),
}


def envelope_png(
    env: Any,
    legs: list[Any],
    region: np.ndarray,
    scn: Any,
    path: str | Path,
    course: Any | None = None,
) -> None:
    """``birdflight reach``: the bird's steady path angles against speed (sustained climb,
    glide, braked descent, its key speeds marked) beside a side view of the course (the region
    reachable from the start, each leg's planned path, the targets marked reachable or not).

    ``env`` an ``envelope.Envelope``, ``legs`` the ``envelope.course`` legs, ``region`` the
    (k, 2) ``envelope.reach_region`` polygon (X, Y m), ``scn`` the scenario.  Under course
    control ``legs`` are ``envelope.course_3d``'s and ``course`` the ``spiral.SpiralCourse``
    they were judged on: the side view is then the course unrolled along that ground track
    (the distance along it across, as energy control sees it), and a top view of the track,
    its circles included, is drawn beside it."""
    if course is not None:
        fig, (ax, side, top) = plt.subplots(
            1, 3, figsize=(19, 5.8), dpi=110, gridspec_kw={"width_ratios": [1, 1.2, 1.1]}
        )
    else:
        fig, (ax, side) = plt.subplots(
            1, 2, figsize=(14, 5.8), dpi=110, gridspec_kw={"width_ratios": [1, 1.35]}
        )
    v = env.speeds
    deg = np.degrees
    ax.fill_between(
        v, deg(env.braked), deg(env.climb), color="C2", alpha=0.12, label="steady flight"
    )
    ax.plot(v, deg(env.climb), color="C3", lw=2, label="steepest sustained climb (full beat)")
    ax.plot(v, deg(env.glide), color="C0", lw=2, label="glide (wings held, effort 0)")
    ax.plot(v, deg(env.braked), color="C4", lw=2, label="steepest braked descent (effort -1)")
    ax.axhline(0.0, color="k", lw=0.8)
    curves = ax.legend(loc="lower left", fontsize="small")
    marks = (
        (env.min_level_speed, "least level speed", "-"),
        (env.min_power_speed, "least-power speed", "--"),
        (env.floor_speed, "floor speed (1.1 x least level)", ":"),
        (env.cruise_speed, "cruise speed", "-."),
        (env.top_speed, "top speed (1.6 x cruise)", (0, (5, 1, 1, 1, 1, 1))),
    )
    lines = [
        ax.axvline(speed, color="0.35", ls=style, lw=1.1, label=f"{text} {speed:.1f} m/s")
        for speed, text, style in marks
    ]
    ax.legend(handles=lines, loc="upper right", fontsize="small", framealpha=0.9)
    ax.add_artist(curves)
    ax.set_xlabel("airspeed (m/s)")
    ax.set_ylabel("path angle (deg, up positive)")
    ax.set_ylim(-92, 60)
    ax.set_xlim(v[0], v[-1])
    ax.grid(alpha=0.3)
    ax.set_title("steady path angles against speed (model)")

    x0, y0 = (float(c) for c in scn.initial.position)
    h = float(scn.initial.heading)
    if course is not None:  # the unrolled plane's world X, x0 + h s, drawn as s
        start = (0.0, y0)
        points = [(course.track.marks[leg.index], leg.target[1]) for leg in legs]
        across = lambda X: h * (np.asarray(X) - x0)  # noqa: E731
    else:
        start = (x0, y0)
        points = [leg.target for leg in legs]
        across = np.asarray
    side.fill(across(region[:, 0]), region[:, 1], color="C2", alpha=0.15, lw=0)
    side.plot([], [], "s", color="C2", alpha=0.3, ms=10, label="reachable from the start")
    for leg in legs:
        side.plot(across(leg.path[:, 0]), leg.path[:, 1], color="0.35", lw=1.2)
    side.plot([], [], color="0.35", lw=1.2, label="planned path (model)")
    if course is not None and any(sp is not None for sp in course.spirals):
        for span in _spiral_spans(course):
            side.axvspan(*span, color="C0", alpha=0.08, lw=0)
        side.plot([], [], "s", color="C0", alpha=0.2, ms=10, label="circling (spiral)")
    side.plot(*start, ">" if course is not None or h > 0 else "<", color="k", ms=9, label="start")
    for leg, point in zip(legs, points, strict=True):
        style, color, _ = VERDICT_LOOKS[leg.verdict]
        side.plot(*point, "o", ms=10, mew=1.8, zorder=5, **style)
        text = f"P{leg.index + 1}" + ("" if leg.reachable else f" {leg.verdict}")
        side.annotate(text, point, textcoords="offset points", xytext=(6, 6), color=color)
    for verdict, (style, _, label) in VERDICT_LOOKS.items():
        if verdict == "reachable" or any(leg.verdict == verdict for leg in legs):
            side.plot([], [], "o", ms=10, mew=1.8, label=label, **style)
    pts = np.array([start, *points])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = np.maximum(0.25 * (hi - lo), 20.0)
    side.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    side.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    ground = getattr(scn.simulation, "ground", None)
    if ground is not None:
        side.axhline(ground, color="saddlebrown", lw=2, label=f"ground {ground:g} m")
        side.set_ylim(min(side.get_ylim()[0], ground - 5.0), side.get_ylim()[1])
    side.set_ylabel("Y (m)")
    side.grid(alpha=0.3)
    if course is not None:  # unrolled: long and low, so not to scale; legend below it
        side.set_xlabel("distance along the ground track (m; not to scale with Y)")
        side.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize="small")
    else:
        side.set_aspect("equal", adjustable="box")
        side.set_xlabel("X (m)")
        side.legend(loc="best", fontsize="small")
    if course is not None:
        _course_top_view(top, course, legs, scn)
    side.set_title(
        f"{scn.name}: the course against the envelope"
        + ("\n(unrolled along the ground track)" if course is not None else "")
    )
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)


def _spiral_spans(course: Any) -> list[tuple[float, float]]:
    """The stretches (s0, s1) of ``course``'s ground track (m along it) its circles take: from
    where they begin (``Spiral.start``, the tangent point) for ``turns`` full circles."""
    return [
        (sp.start, sp.start + sp.turns * 2.0 * np.pi * sp.radius)
        for sp in course.spirals
        if sp is not None
    ]


def _course_top_view(ax: plt.Axes, course: Any, legs: list[Any], scn: Any) -> None:
    """``birdflight reach`` under course control: the ground track seen from above (X across,
    Z down the page, as in trajectory.png's top view) up to the last target, its circles
    labelled, the targets marked by their verdict."""
    t = course.track
    keep = t.s <= max(t.marks, default=0.0) + 10.0
    ax.plot(t.x[keep], t.z[keep], color="0.35", lw=1.2, label="ground track (planned)")
    x0 = float(scn.initial.position[0])
    ax.plot(x0, 0.0, ">" if scn.initial.heading > 0 else "<", color="k", ms=9, label="start")
    pts = scn.target_points
    for leg in legs:
        style, color, _ = VERDICT_LOOKS[leg.verdict]
        x, _, z = pts[leg.index]
        ax.plot(x, z, "o", ms=10, mew=1.8, zorder=5, **style)
        ax.annotate(
            f"P{leg.index + 1}", (x, z), textcoords="offset points", xytext=(6, 6), color=color
        )
    for verdict, (style, _, label) in VERDICT_LOOKS.items():
        if any(leg.verdict == verdict for leg in legs):
            ax.plot([], [], "o", ms=10, mew=1.8, label=label, **style)
    for sp in course.spirals:
        if sp is not None:
            ax.annotate(
                f"{sp.turns} x {'right' if sp.side > 0 else 'left'}, R {sp.radius:.0f} m\n"
                f"before P{sp.leg + 1}",
                sp.centre,
                ha="center",
                va="center",
                fontsize="small",
                color="navy",
            )
    ax.set_aspect("equal", adjustable="datalim")
    if not ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Z (m, to the right of +X)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize="small")
    ax.set_title("top view (from above): the track course control flies")
