"""Shortest paths of bounded curvature (core/dubins.py) and the ground track's Dubins legs
(``turning.GroundTrack.through`` with a radius): closed cases, the goal pose reached, the
curvature bound, the path's symmetries, and a sharp random course that now works."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from birdflight.core import dubins, turning


def unit(a: float) -> tuple[float, float]:
    return math.cos(a), math.sin(a)


def radii_of(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The radius of the circle through each three consecutive points (inf on a line)."""
    ax, az, bx, bz, cx, cz = x[:-2], z[:-2], x[1:-1], z[1:-1], x[2:], z[2:]
    cross = (bx - ax) * (cz - az) - (bz - az) * (cx - ax)
    abc = np.hypot(bx - ax, bz - az) * np.hypot(cx - bx, cz - bz) * np.hypot(cx - ax, cz - az)
    with np.errstate(divide="ignore", over="ignore"):  # a line's cross 0, or a denormal
        return abc / (2.0 * np.abs(cross))


def test_a_goal_straight_ahead_is_a_straight_line() -> None:
    p = dubins.shortest((0.0, 0.0), (1.0, 0.0), (50.0, 0.0), (1.0, 0.0), 10.0)
    assert p.length == pytest.approx(50.0, abs=1e-9)
    assert sum(length for kind, length in zip(p.word, p.pieces, strict=True) if kind != "S") < 1e-9


def test_a_u_turn_onto_a_line_two_radii_over_is_a_half_circle() -> None:
    p = dubins.shortest((0.0, 0.0), (1.0, 0.0), (0.0, 20.0), (-1.0, 0.0), 10.0)
    assert p.length == pytest.approx(math.pi * 10.0, rel=1e-9)
    assert p.word[0] == "L"  # toward +Z: counter-clockwise in (X, Z)


def test_a_goal_straight_ahead_at_a_heading_of_round_off_is_no_loop() -> None:
    """Found by hypothesis on a fresh clone: heading 6.2e-19 rad, the goal 2 m ahead; the arcs'
    turns came out as -6.2e-19 mod 2 pi, full circles, and the path 33.4 m long."""
    h = 6.211765927919884e-19
    p = dubins.shortest((0.0, 0.0), unit(h), (2.0, 0.0), unit(h), 5.0)
    assert p.length == pytest.approx(2.0, abs=1e-9)


def test_a_radius_must_be_positive() -> None:
    with pytest.raises(ValueError, match="positive radius"):
        dubins.shortest((0.0, 0.0), (1.0, 0.0), (5.0, 0.0), (1.0, 0.0), 0.0)


poses = st.tuples(st.floats(-200.0, 200.0), st.floats(-200.0, 200.0), st.floats(-math.pi, math.pi))


@settings(max_examples=300, deadline=None)
@given(poses, poses, st.floats(5.0, 80.0))
def test_the_path_reaches_the_goal_pose_within_its_curvature(a, b, radius) -> None:
    p = dubins.shortest(a[:2], unit(a[2]), b[:2], unit(b[2]), radius)
    x, z, th = dubins.end_pose(p)
    assert math.hypot(x - b[0], z - b[1]) < 1e-5 * max(radius, math.dist(a[:2], b[:2]))
    assert abs((th - b[2] + math.pi) % (2 * math.pi) - math.pi) < 1e-6
    assert p.length >= math.dist(a[:2], b[:2]) - 1e-9
    xs, zs = dubins.sample(p, 0.5)
    steps = np.hypot(np.diff(np.r_[a[0], xs]), np.diff(np.r_[a[1], zs]))
    assert steps.max() <= 0.5 + 1e-9
    if len(xs) > 3:  # three points on one arc or line: no circle tighter than the radius
        assert radii_of(xs, zs).min() >= radius * (1.0 - 1e-6)


@settings(max_examples=300, deadline=None)
@given(poses, poses, st.floats(5.0, 80.0))
def test_the_shortest_length_is_the_same_mirrored_and_flown_backwards(a, b, radius) -> None:
    """Two checks of the six closed forms against each other: the mirror image (Z -> -Z, L and
    R swapped) and the path flown backwards (goal to start, headings reversed) are as short."""
    # (within a hair of the start the chord's direction is round-off: no test of the forms)
    assume(math.dist(a[:2], b[:2]) == 0.0 or math.dist(a[:2], b[:2]) > 1e-3)
    p = dubins.shortest(a[:2], unit(a[2]), b[:2], unit(b[2]), radius)
    mirror = dubins.shortest((a[0], -a[1]), unit(-a[2]), (b[0], -b[1]), unit(-b[2]), radius)
    back = dubins.shortest(b[:2], unit(b[2] + math.pi), a[:2], unit(a[2] + math.pi), radius)
    assert mirror.length == pytest.approx(p.length, rel=1e-7, abs=1e-6)
    assert back.length == pytest.approx(p.length, rel=1e-7, abs=1e-6)


def test_a_gentle_course_keeps_its_hermite_track_point_for_point() -> None:
    pts = [(-80.0, 5.0), (-160.0, -20.0), (-240.0, 0.0)]
    plain = turning.GroundTrack.through(0.0, 0.0, (-1.0, 0.0), pts)
    bound = turning.GroundTrack.through(0.0, 0.0, (-1.0, 0.0), pts, 46.5)
    assert bound.dubins == (False, False, False)
    np.testing.assert_array_equal(bound.x, plain.x)
    np.testing.assert_array_equal(bound.z, plain.z)


def test_a_corner_too_sharp_for_the_bird_is_laid_no_tighter_than_its_radius() -> None:
    """A 150 deg corner 30 m on: the Hermite curve bends on a few metres there; the bird's
    46.5 m turn (the eagle's ``track_radius``) cannot follow it, and the leg into the corner and
    the one out of it are laid as Dubins paths that pass every target."""
    radius = 46.5
    pts = [(30.0, 0.0), (5.0, 15.0), (-60.0, 20.0)]
    plain = turning.GroundTrack.through(0.0, 0.0, (1.0, 0.0), pts)
    g = turning.GroundTrack.through(0.0, 0.0, (1.0, 0.0), pts, radius)
    assert g.dubins[:2] == (True, True)
    for (px, pz), s in zip(pts, g.marks, strict=True):
        assert g.at(s) == pytest.approx((px, pz), abs=1e-9)
    end = int(np.searchsorted(g.s, g.marks[1]))
    assert radii_of(g.x[1:end], g.z[1:end]).min() >= radius * (1.0 - 1e-3)
    end0 = int(np.searchsorted(plain.s, plain.marks[1]))
    assert radii_of(plain.x[1:end0], plain.z[1:end0]).min() < 0.5 * radius
    assert g.marks[1] > plain.marks[1]


@pytest.mark.parametrize(
    "pts",
    [[(-60.0, 0.0)], [(100.0, 0.0), (0.0, 0.0)]],
    ids=["straight behind", "straight back"],
)
def test_a_target_straight_behind_is_laid_as_a_loop(pts: list) -> None:
    """A target straight behind the bird, or a course that turns straight back: the Hermite
    leg runs along the line and back on itself (a cusp, curvature unbounded, though its cross
    product is 0 all along, so it was read as straight and the bird flew on for ever).  It is
    laid as a Dubins path on the bird's radius instead, and passes the target."""
    radius = 38.0
    g = turning.GroundTrack.through(0.0, 0.0, (1.0, 0.0), pts, radius)
    assert g.dubins[-1]
    for (px, pz), s in zip(pts, g.marks, strict=True):
        assert g.at(s) == pytest.approx((px, pz), abs=1e-9)
    end = int(np.searchsorted(g.s, g.marks[-1]))
    assert radii_of(g.x[1:end], g.z[1:end]).min() >= radius * (1.0 - 1e-3)
    assert np.abs(g.z[:end]).max() > radius  # it turns round, not along the line


def test_a_sharp_random_course_is_flown_on_its_dubins_legs(monkeypatch) -> None:
    """``benchmarks/user_courses.py --dims 3 --angles 25 --turn 120``, course 59: P1 13.6 m
    below the start, 74 m away and 40 deg off its heading.  The Hermite curve of the first leg
    bends on 21.5 m where the eagle turns on 46.5 m; flown on it, the bird passes P1 13.2 m off.
    Laid as a Dubins path (a loop: 365 m of track to P1, judged along it) 0.16, 0.68 and
    0.17 m (measured).  (Course 6 showed this until energy control planned within the effort's
    cap: its 18 m climb to P1 is now a climbing circle, flown within 1.6 m on either track.)"""
    from tests.test_turns import user_courses

    bench = user_courses()
    job = ("moment", 25.0, 59, "energy", [], [], 3, 120.0)
    r = bench.fly_course(job)
    assert r["blew_up"] is None, r["blew_up"]
    assert max(r["misses_m"]) <= 2.0, r["misses_m"]
    monkeypatch.setattr(turning, "DUBINS_BEND", 0.0)  # every leg its Hermite curve
    off = bench.fly_course(job)
    assert max(off["misses_m"]) > 10.0, off["misses_m"]
