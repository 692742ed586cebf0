"""The wind (core/kernel_wind.py): frozen von Karman turbulence against MIL-HDBK-1797's
spectra, Allen 2006's thermal against its own formulas and mass balance, and an eagle gliding
through a thermal against the updraft it met."""

from __future__ import annotations

import math

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.flight import fly
from birdflight.core.kernel_wind import (
    allen_updraft,
    low_altitude,
    thermal_cores,
    turbulence_modes,
    von_karman_longitudinal,
    von_karman_transverse,
)
from birdflight.core.params import Aero, Phase, Scenario
from birdflight.scenario import ScenarioError, loads

from .conftest import FLAT


def _samples(scn: Scenario, x: np.ndarray, y: float = 20.0, t: float = 0.0) -> np.ndarray:
    """The air's velocity (n, 3) along a line of X at height y, through ``wind_at``."""
    km = K.pack_given(scn)
    n = len(x)
    out = np.zeros((n, 3))
    K.wind_samples(km.p, km.turbulence, x, np.full(n, y), np.zeros(n), np.full(n, t), out)
    return out


def _band(f, a: float, b: float, *args: float) -> float:
    k = np.linspace(a, b, 400)
    return float(np.trapezoid(f(k, *args), k))


# --------------------------------------------------------------------------------------------
# Turbulence


def test_turbulence_rms_of_each_component_through_wind_at() -> None:
    """Each of u (X), w (Y), v (Z), sampled through the kernel's wind function over 200 km
    (6700 L), has the requested RMS."""
    scn = Scenario(
        wind={
            "turbulence_intensity": 1.5,
            "turbulence_length": 30.0,
            "turbulence_modes": 64,
            "seed": 3,
        }
    )
    u = _samples(scn, np.linspace(0.0, 2e5, 400_001))
    np.testing.assert_allclose(np.sqrt(np.mean(u**2, axis=0)), 1.5, rtol=0.05)


def test_turbulence_spectra_are_von_karman_longitudinal_and_transverse() -> None:
    """The power along X of each component, over 1000 seeds' modes, in 8 log bands from 0.1/L
    to 10/L, against MIL-HDBK-1797's one-sided PSDs: u the longitudinal form, v and w the
    transverse one.  Each band within 20 %, their mean within 8 % (the modes' RMS scaling
    lifts the level by the 1.7-3.5 % of variance beyond 200/L).  Swapping the forms misses by
    more than 40 % in some band (the transverse has half the longitudinal's power at low k and
    4/3 of it at high k)."""
    sigma, ell = 1.5, 30.0
    edges = np.geomspace(0.1 / ell, 10.0 / ell, 9)
    power = np.zeros((3, 8))
    seeds = 1000
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        for axis in range(3):
            rows = turbulence_modes(sigma, ell, axis, 64, rng)
            # a mode amp cos(k . r + phase) puts amp^2 / 2 at |kx| along X
            power[axis] += np.histogram(np.abs(rows[:, 2]), edges, weights=0.5 * rows[:, 1] ** 2)[0]
    power /= seeds
    lon = np.array(
        [
            _band(von_karman_longitudinal, a, b, sigma, ell)
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
    )
    tra = np.array(
        [
            _band(von_karman_transverse, a, b, sigma, ell)
            for a, b in zip(edges[:-1], edges[1:], strict=True)
        ]
    )
    for axis, right, wrong in ((0, lon, tra), (1, tra, lon), (2, tra, lon)):
        ratio = power[axis] / right
        np.testing.assert_allclose(ratio, 1.0, atol=0.20, err_msg=f"axis {axis}")
        assert abs(np.mean(ratio) - 1.0) < 0.08, (axis, ratio)
        assert np.max(np.abs(power[axis] / wrong - 1.0)) > 0.40, (axis, power[axis] / wrong)


def test_wind_at_sums_the_table_modes() -> None:
    """``wind_at`` at scattered points and times in a steady wind is the steady wind plus the
    table's modes, amp cos(k . (r - W t) + phase) on each mode's axis, written out here with
    numpy: the kernel evaluates the field whose spectrum the test above checks."""
    scn = Scenario(
        wind={
            "turbulence_intensity": 1.0,
            "turbulence_length": 30.0,
            "seed": 5,
            "velocity": (3.0, -0.5),
        }
    )
    km = K.pack_given(scn)
    rng = np.random.default_rng(0)
    n = 500
    pts, ts = rng.uniform(-500.0, 500.0, (n, 3)), rng.uniform(0.0, 100.0, n)
    out = np.zeros((n, 3))
    K.wind_samples(km.p, km.turbulence, pts[:, 0], pts[:, 1], pts[:, 2], ts, out)
    rows = km.turbulence[1 : 1 + int(km.turbulence[0, 0])]
    moved = pts - np.outer(ts, [3.0, -0.5, 0.0])
    want = np.tile([3.0, -0.5, 0.0], (n, 1))
    for axis in range(3):
        m = rows[rows[:, 0] == axis]
        want[:, axis] += np.cos(moved @ m[:, 2:5].T + m[:, 5]) @ m[:, 1]
    np.testing.assert_allclose(out, want, atol=1e-9)
    assert sorted(set(rows[:, 0])) == [0.0, 1.0, 2.0]


def test_turbulence_is_reproducible_by_seed_and_frozen() -> None:
    """The same seed gives the same air, another seed other air; the field is frozen in the
    air mass: with no steady wind a point meets the same gust at any time, and in a steady
    wind the gust at x + W t at time t is the gust at x at 0."""
    base = {"turbulence_intensity": 1.0, "turbulence_length": 20.0}
    x = np.linspace(0.0, 500.0, 501)
    a = _samples(Scenario(wind={**base, "seed": 7}), x)
    np.testing.assert_array_equal(a, _samples(Scenario(wind={**base, "seed": 7}), x))
    assert np.max(np.abs(a - _samples(Scenario(wind={**base, "seed": 8}), x))) > 0.5
    np.testing.assert_allclose(a, _samples(Scenario(wind={**base, "seed": 7}), x, t=37.0))
    windy = Scenario(wind={**base, "seed": 7, "velocity": (5.0, 0.0)})
    later = _samples(windy, x + 5.0 * 12.0, t=12.0)
    np.testing.assert_allclose(later - [5.0, 0.0, 0.0], a, atol=1e-9)


def test_low_altitude_model_of_mil_hdbk_1797() -> None:
    """sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4, L_w = h,
    L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (h in ft) at 100 ft and at 1000 ft, where the
    divisor is 1 and the turbulence isotropic; and the flight's field has those RMS on its
    axes (u along X, v along Z, w along Y)."""
    h = 100 * 0.3048
    (su, sv, sw), (lu, lv, lw) = low_altitude(h, 10.0)
    assert sw == pytest.approx(1.0)
    assert su == sv == pytest.approx(1.0 / 0.2593**0.4, rel=1e-4)  # 1.716
    assert lw == pytest.approx(h)
    assert lu == lv == pytest.approx(h / 0.2593**1.2, rel=1e-4)  # 5.05 h
    (su, _, sw), (lu, _, lw) = low_altitude(1000 * 0.3048, 10.0)
    assert su == pytest.approx(sw, rel=1e-3) and lu == pytest.approx(lw, rel=2e-3)
    scn = Scenario(
        initial={"position": (0.0, h)},
        wind={"wind_speed_6m": 10.0, "turbulence_modes": 128, "seed": 2},
    )
    u = _samples(scn, np.linspace(0.0, 3e5, 600_001), y=h)
    rms = np.sqrt(np.mean(u**2, axis=0))
    np.testing.assert_allclose(rms, [1.716, 1.0, 1.716], rtol=0.05)


@pytest.mark.parametrize(
    ("text", "patterns"),
    [
        (
            "[wind]\nwind_speed_6m = 8.0\nturbulence_intensity = 1.0\n",
            ["turbulence_intensity", "wind_speed_6m"],
        ),
        ("[wind]\nturbulence_height = 50.0\n", ["turbulence_height", "wind_speed_6m"]),
        (
            "[initial]\nposition = [0.0, 400.0]\n[wind]\nwind_speed_6m = 8.0\n",
            ["turbulence_height", "10-1000 ft"],
        ),
        (
            "[[wind.thermals]]\nmixing_height = 1500.0\nspacing = 300.0\n",
            ["spacing", "downdraft ring"],
        ),
        ("[[wind.thermals]]\nconvective_velocity = 0.0\n", ["convective_velocity", "m/s"]),
    ],
)
def test_bad_wind_names_the_key(text: str, patterns: list[str]) -> None:
    with pytest.raises(ScenarioError) as info:
        loads(text)
    msg = str(info.value)
    for p in patterns:
        assert p in msg, (p, msg)


# --------------------------------------------------------------------------------------------
# Allen's thermal

ZI, WSTAR = 1500.0, 2.0


@pytest.mark.parametrize("h", [150.0, 300.0, 750.0, 1200.0])
def test_thermal_peak_and_radius_follow_allen(h: float) -> None:
    """At the axis the updraft is Allen's peak w_peak = 3 w_bar (r2^3 - r2^2 r1) / (r2^3 -
    r1^3), with w_bar = w* (h/zi)^(1/3) (1 - 1.1 h/zi), r2 = 0.102 (h/zi)^(1/3) (1 - 0.25
    h/zi) zi and r1 = (0.0011 r2 + 0.14) r2 (formulas written out here); the smoothed profile
    falls to half of it within 3 % of the trapezoid's half point (r1 + r2) / 2."""
    zz = h / ZI
    r2 = 0.102 * zz ** (1 / 3) * (1 - 0.25 * zz) * ZI
    r1 = (0.0011 * r2 + 0.14) * r2
    wbar = WSTAR * zz ** (1 / 3) * (1 - 1.1 * zz)
    peak = 3 * wbar * (r2**3 - r2**2 * r1) / (r2**3 - r1**3)
    assert allen_updraft(0.0, h, ZI, WSTAR, 0.0) == pytest.approx(peak, rel=1e-3)
    r = np.linspace(0.0, 2.0 * r2, 20_001)
    w = np.array([allen_updraft(x, h, ZI, WSTAR, 0.0) for x in r])
    half = r[np.argmax(w < 0.5 * w[0])]
    assert half == pytest.approx(0.5 * (r1 + r2), rel=0.03)


@pytest.mark.parametrize("h", [150.0, 450.0, 750.0, 900.0, 1050.0, 1200.0, 1350.0])
def test_thermal_mass_flux_balances_over_its_cell(h: float) -> None:
    """Over the cell the thermal feeds (2 km square, as a disc of equal area) the updraft,
    its downdraft ring and the environmental sink carry no net flux: within 6 % of the
    updraft's own flux pi r2^2 w_bar (the smoothed shape carries 0.98-1.04 of the
    trapezoid's).  Without the sink the same sum is the whole updraft at low heights."""
    area = 2000.0**2
    r = np.linspace(0.0, math.sqrt(area / math.pi), 40_001)
    zz = h / ZI
    r2 = 0.102 * zz ** (1 / 3) * (1 - 0.25 * zz) * ZI
    up = math.pi * r2**2 * WSTAR * zz ** (1 / 3) * (1 - 1.1 * zz)

    def net(cell: float) -> float:
        w = np.array([allen_updraft(x, h, ZI, WSTAR, cell) for x in r])
        return float(np.trapezoid(w * 2.0 * np.pi * r, r))

    assert abs(net(area)) < 0.06 * up
    if zz < 0.5:  # no downdraft ring yet: the sink alone balances the updraft
        assert net(0.0) > 0.9 * up


def test_thermal_drifts_with_the_wind() -> None:
    """A drifting thermal's updraft at t is the one at t = 0 moved downwind by W t; a fixed
    one stays where it was."""
    th = {"position": (200.0, 0.0), "mixing_height": ZI, "convective_velocity": WSTAR}
    x = np.linspace(0.0, 400.0, 401)
    for drift in (True, False):
        scn = Scenario(wind={"velocity": (4.0, 0.0), "thermals": [{**th, "drift": drift}]})
        w0 = _samples(scn, x, y=300.0)[:, 1]
        shift = 4.0 * 25.0 if drift else 0.0
        np.testing.assert_allclose(_samples(scn, x + shift, y=300.0, t=25.0)[:, 1], w0, atol=1e-12)
        assert w0.max() > 2.0


def test_thermal_cores_are_where_wind_at_puts_the_updraft() -> None:
    """``thermal_cores`` (what the studio draws) against the kernel's own wind: at each instant
    the updraft is strongest on the returned axis (a drifting one and a fixed one), and the
    returned r2 is where the updraft has fallen to its edge: above 2 % of the axis's value
    at 0.6 r2, and below it at 1.4 r2. Outside the mixing layer there is no core (nan)."""
    th = {"position": (200.0, 30.0), "mixing_height": ZI, "convective_velocity": WSTAR}
    t = np.array([0.0, 20.0, 40.0])
    y = np.array([300.0, 600.0, ZI + 50.0])
    for drift in (True, False):
        scn = Scenario(wind={"velocity": (3.0, 0.0), "thermals": [{**th, "drift": drift}]})
        ((ax, az, r2),) = thermal_cores(scn, t, y)
        assert math.isnan(r2[2]) and np.all(np.isfinite(r2[:2]))
        km = K.pack_given(scn)
        for k in range(2):
            n = 41
            ring = np.linspace(-20.0, 20.0, n)
            for along_x in (True, False):
                xs = ax[k] + (ring if along_x else 0.0 * ring)
                zs = az[k] + (0.0 * ring if along_x else ring)
                out = np.zeros((n, 3))
                K.wind_samples(km.p, km.turbulence, xs, np.full(n, y[k]), zs, np.full(n, t[k]), out)
                assert int(np.argmax(out[:, 1])) == n // 2, (drift, k, along_x)
            w = np.zeros((3, 3))
            rs = np.array([0.0, 0.6, 1.4]) * r2[k]
            K.wind_samples(
                km.p,
                km.turbulence,
                ax[k] + rs,
                np.full(3, y[k]),
                np.full(3, az[k]),
                np.full(3, t[k]),
                w,
            )
            assert w[1, 1] > 0.02 * w[0, 1] > w[2, 1], (drift, k, w[:, 1])


def _glide(thermals: list[dict[str, object]]) -> Scenario:
    """The eagle on a flat, rigid wing held at 2 deg, gliding from 300 m."""
    return Scenario(
        aero=Aero.paper().model_copy(update={"profile_drag": 0.08}),
        phases=[Phase(mode="glide", pose=FLAT)],
        control={"model": "handcrafted", "body_angle": [(0.0, math.radians(2.0))]},
        initial={"position": (0.0, 300.0), "speed": 14.0, "climb_angle": -0.1},
        simulation={"duration": 50.0, "dt": 0.02},
        wind={"thermals": thermals},
    )


def test_eagle_gliding_through_a_thermal_sinks_less_by_the_updraft_it_met() -> None:
    """The eagle glides 400 m into still air and across a thermal (zi 1.5 km, w* 2 m/s) and
    out again.  Its height over the still-air glide, once out and settled, is the updraft it
    met integrated over its time in it (from the flight: within 1 %), and that integral is
    Allen's profile crossed at the bird's ground speed (from the model alone: within 3 %).
    Across the core it sinks at its still-air rate less the updraft there."""
    th = [{"position": (400.0, 0.0), "mixing_height": ZI, "convective_velocity": WSTAR}]
    calm, hot = fly(_glide([])), fly(_glide(th))
    km = packing.pack(_glide(th))
    n = len(hot.t)
    air = np.zeros((n, 3))
    K.wind_samples(km.p, km.turbulence, hot.x, hot.y, np.zeros(n), hot.t, air)
    w = air[:, 1]
    met = float(np.trapezoid(w, hot.t))
    gain = hot.y[-1] - calm.y[-1]
    assert met > 10.0  # it did cross the thermal (16.6 m measured)
    assert gain == pytest.approx(met, rel=0.01)
    inside = w > 0.0
    speed = float(np.mean(hot.vx[inside]))
    height = float(np.mean(hot.y[inside]))
    r = np.linspace(-250.0, 250.0, 5001)
    crossing = np.trapezoid([allen_updraft(abs(x), height, ZI, WSTAR, 0.0) for x in r], r)
    assert met == pytest.approx(crossing / speed, rel=0.03)
    sink = np.polyfit(calm.t[-500:], calm.y[-500:], 1)[0]  # still-air sink, m/s (negative)
    core = np.abs(hot.x - 400.0) < 5.0
    assert np.mean(hot.vy[core]) == pytest.approx(sink + np.mean(w[core]), abs=0.15)
