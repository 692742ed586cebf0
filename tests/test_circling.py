"""Circling a thermal on held wings (core/circling.py; docs/model.md, "Circling")."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from birdflight import scenario as S
from birdflight.core import circling as C
from birdflight.core import kernel as K
from birdflight.core.flight import fly
from birdflight.core.kernel_wind import allen_radii, wind_samples
from birdflight.core.packing import pack
from birdflight.core.performance import glide_polar
from birdflight.core.turning import BANK_CAP

SCENARIO = Path(__file__).parent.parent / "scenarios" / "eagle_thermal.toml"

#: The climb rate measured over the 30 s from 10 s to 40 s (m/s; docs/model.md "Circling").
CLIMB_TOLERANCE = 0.1


@pytest.fixture(scope="module")
def scn() -> S.Scenario:
    return S.load(SCENARIO)


@pytest.fixture(scope="module")
def polar(scn: S.Scenario) -> C.CirclingPolar:
    return C.circling_polar(scn)


def test_wings_level_the_circling_polar_is_the_glide_polar(scn, polar) -> None:
    g = glide_polar(scn, polar.speed)
    ok = np.isfinite(g.path_angle)
    assert ok.sum() > 10
    assert np.allclose(polar.path_angle[0][ok], g.path_angle[ok], atol=1e-9, rtol=0.0)


def test_the_sink_grows_as_cos_to_the_minus_1_5_at_the_same_lift_coefficient(polar) -> None:
    """The least sink at each bank over the least sink wings level: the force balance against
    the classical 1 / cos(phi)^1.5 (measured 1.238 against 1.241 at 30 deg)."""
    level = float(np.nanmin(polar.sink[0]))
    for k in (10, 20, 30):
        i = int(np.argmin(np.abs(polar.bank - math.radians(k))))
        ratio = float(np.nanmin(polar.sink[i])) / level
        assert ratio == pytest.approx(1.0 / math.cos(polar.bank[i]) ** 1.5, rel=0.01)


def test_the_best_circle_climbs_faster_than_its_neighbours(scn, polar) -> None:
    th = scn.wind.thermals[0]
    g = scn.atmosphere.gravity
    plan = C.best_circle(polar, th, 300.0, g)
    assert 0.0 < plan.bank <= BANK_CAP - C.BANK_ROOM + 1e-9
    assert plan.radius < allen_radii(300.0, th.mixing_height)[1]  # inside the updraft's r2
    assert plan.climb > 0.0
    for dv in (-0.5, 0.5):
        for db in (-2.0, 2.0):
            v, b = plan.speed + dv, plan.bank + math.radians(db)
            alpha, gamma = polar.at(v, b)
            fine = b <= C.bank_floor(polar, v) - C.BANK_ROOM and alpha <= C.ALPHA_LATERAL
            if not fine:
                continue
            r = v * v * math.cos(gamma) / (g * math.tan(b))
            w = float(C.updraft_profile(th, 300.0, np.array([r]))[0])
            assert w + v * math.sin(gamma) < plan.climb + 1e-3


def test_on_the_circle_the_l1_law_is_the_steady_turn() -> None:
    """A bird on the circle flying along it: the carrot's lateral acceleration is V^2 / R."""
    cx, cz, radius, reach, v = 10.0, -5.0, 30.0, 20.0, 12.0
    for turn in (1, -1):
        for bearing in np.linspace(-3.0, 3.0, 7):
            x, z = cx + radius * math.cos(bearing), cz + radius * math.sin(bearing)
            # along the circle in the turning sense (bearing rising for a right turn)
            dx, dz = -math.sin(bearing) * turn, math.cos(bearing) * turn
            px, pz = C.circle_carrot(x, z, cx, cz, radius, reach, turn)
            ex, ez = px - x, pz - z
            assert math.hypot(ex, ez) == pytest.approx(reach, rel=1e-9)
            sin_eta = (ex * -dz + ez * dx) / reach
            assert 2.0 * v * v * sin_eta / reach == pytest.approx(turn * v * v / radius, rel=1e-9)


def test_from_outside_the_ring_the_carrot_is_the_tangent_point() -> None:
    px, pz = C.circle_carrot(-100.0, 0.0, 0.0, 30.0, 30.0, 20.0, 1)
    assert math.hypot(px, pz - 30.0) == pytest.approx(30.0)
    # the chord from the bird to it is normal to the radius there
    assert (px - -100.0) * px + (pz - 0.0) * (pz - 30.0) == pytest.approx(0.0, abs=1e-9)
    assert pz < 30.0  # the near side for a right turn of a bird coming from -X


@pytest.fixture(scope="module")
def circling(scn):
    return fly(scn)


def _series(scn: S.Scenario, f):
    """Per row: distance from the drifting axis, roll, sideslip in the air at the bird, airspeed."""
    km = pack(scn)
    th = scn.wind.thermals[0]
    wx = scn.wind.velocity[0]
    d = np.hypot(f.x - (th.position[0] + wx * f.t), f.z - th.position[1])
    q = [f.sixdof_slot(s) for s in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    air = np.zeros((len(f.t), 3))
    wind_samples(km.p, km.turbulence, f.x, f.y, f.z, f.t, air)
    roll = np.empty(len(f.t))
    beta = np.empty(len(f.t))
    for i, row in enumerate(zip(*q, strict=True)):
        roll[i] = K.euler_angles(*row)[2]
        r = np.array(K.rotation(*row)).reshape(3, 3)
        u = r.T @ (air[i] - np.array([f.vx[i], f.vy[i], f.vz[i]]))
        beta[i] = math.atan2(-u[2], math.hypot(u[0], u[1]))
    speed = np.linalg.norm(np.column_stack([f.vx, f.vy, f.vz]) - air, axis=1)
    return d, roll, beta, speed


def test_eagle_thermal_circles_up_at_the_rate_its_polar_predicts(scn, polar, circling) -> None:
    f = circling
    assert f.end == "duration" and f.failure is None
    d, roll, beta, speed = _series(scn, f)
    span = (f.t >= 10.0) & (f.t <= 40.0)
    t, y = f.t[span], f.y[span]
    climb = float(np.polyfit(t, y, 1)[0])  # m/s, the least-squares rate over 30 s
    plan = C.best_circle(polar, scn.wind.thermals[0], float(y.mean()), scn.atmosphere.gravity)
    assert climb > 0.25
    assert climb == pytest.approx(plan.climb, abs=CLIMB_TOLERANCE)
    # The second way: the polar and Allen's profile at the flown mean speed, bank and radius.
    th = scn.wind.thermals[0]
    r, v, b = float(d[span].mean()), float(speed[span].mean()), float(roll[span].mean())
    _, gamma = polar.at(v, b)
    w = float(C.updraft_profile(th, float(y.mean()) - scn.simulation.ground, np.array([r]))[0])
    assert climb == pytest.approx(w + v * math.sin(gamma), abs=CLIMB_TOLERANCE)


def test_eagle_thermal_stays_banked_in_the_core_without_rolling_over(scn, circling) -> None:
    f = circling
    d, roll, beta, _ = _series(scn, f)
    th = scn.wind.thermals[0]
    r2 = allen_radii(300.0, th.mixing_height)[1]
    assert np.abs(roll).max() < math.radians(40.0)  # measured 39.4 deg, in the roll-in at 2 s
    after = f.t >= 5.0
    assert roll[after].min() > math.radians(15.0)  # right wing down throughout: 18.5-35.6 deg
    assert d.max() < 0.5 * r2  # 33.4-36.0 m from the axis, r2 = 85 m
    assert np.abs(beta[after]).max() < math.radians(10.0)  # measured 6.1 deg (11.6 before 5 s)


def test_circling_is_validated_at_load(tmp_path: Path) -> None:
    text = SCENARIO.read_text()
    bad = text.replace("circle_thermal = 0", "circle_thermal = 1")
    with pytest.raises(ValueError, match="no thermal 1"):
        S.loads(bad)
    bad = text.replace('mode = "glide"', 'mode = "flap"')
    with pytest.raises(ValueError, match="held wings"):
        S.loads(bad)
    bad = text.replace('model = "moment"', 'model = "sweep"')
    with pytest.raises(ValueError, match="pitch servo"):
        S.loads(bad)
    bad = text.replace(
        'name = "eagle_thermal"', 'name = "eagle_thermal"\ntargets = [[100.0, 300.0]]'
    )
    with pytest.raises(ValueError, match="not targets"):
        S.loads(bad)


def test_the_left_circle_is_the_right_circle_mirrored(scn, circling) -> None:
    """circle_direction = "left", the thermal and the roll mirrored: the same flight with Z and
    roll of opposite sign (measured to round-off)."""
    text = SCENARIO.read_text()
    text = text.replace('circle_direction = "right"', 'circle_direction = "left"')
    text = text.replace("roll_angle_deg = 25.0", "roll_angle_deg = -25.0")
    text = text.replace("position = [0.0, 36.0]", "position = [0.0, -36.0]")
    left = S.loads(text)
    assert left.control.circle_direction == "left"
    g = fly(left)
    f = circling
    assert len(g.t) == len(f.t)
    assert np.abs(g.y - f.y).max() < 1e-6
    assert np.abs(g.z + f.z).max() < 1e-6
    assert np.abs(f.z).max() > 60.0
