"""The wing-beat functions of Sect. 4.1 and the phase blends: continuity and analytic rates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.kinematics import beat_angles, beat_clock, wing_motion
from birdflight.core.params import Beat, Phase, Scenario

NAMES = ["dihedral_s", "dihedral_p", "sweep_s", "sweep_p", "twist_s", "twist_p"]


def angles(T: float, beat: np.ndarray) -> np.ndarray:
    out = np.empty(12)
    beat_angles(T, beat, beat[8], out)
    return out


@pytest.fixture(scope="module")
def beat() -> np.ndarray:
    return packing.pack(Scenario()).beat


def boundaries(beat: np.ndarray) -> list[float]:
    P, d, eps = 1 / beat[0], beat[1], beat[16]
    return [eps, d * P - eps, d * P, d * P + eps, P - eps]


def test_values_continuous_at_every_boundary(beat: np.ndarray) -> None:
    P = 1 / beat[0]
    h = 1e-9
    for T in boundaries(beat):
        jump = angles(T + h, beat)[:6] - angles(T - h, beat)[:6]
        assert np.max(np.abs(jump)) < 1e-7, (T, dict(zip(NAMES, jump, strict=True)))
    # across the end of one beat and the start of the next
    assert np.max(np.abs(angles(P - h, beat)[:6] - angles(0.0, beat)[:6])) < 1e-7


def test_rates_continuous_where_the_paper_is_smooth(beat: np.ndarray) -> None:
    """Dihedral and twist rates are continuous at every boundary (their pieces meet with zero
    slope or equal slope); the sweep rates are continuous at the twist boundaries."""
    P, d = 1 / beat[0], beat[1]
    h = 1e-9
    for T in boundaries(beat) + [P]:
        a = angles(T + h if T < P else h, beat)[6:]
        b = angles(T - h, beat)[6:]
        reversal = abs(T - d * P) < 1e-12 or abs(T - P) < 1e-12
        smooth = [0, 1, 4, 5] if reversal else range(6)
        for i in smooth:
            assert abs(a[i] - b[i]) < 1e-5 * max(1.0, abs(a[i])), (T, NAMES[i], a[i], b[i])


def test_sweep_rate_jump_at_stroke_reversal_matches_formula(beat: np.ndarray) -> None:
    """The paper's sweep uses f_d in the downstroke and f_u in the upstroke, so at each reversal
    its rate jumps by 2 pi A (f_u - f_d) cos(phi): documented in docs/model.md."""
    P, d = 1 / beat[0], beat[1]
    f = beat[0]
    fd, fu = f / (2 * d), f / (2 * (1 - d))
    h = 1e-9
    jump = angles(d * P + h, beat)[8] - angles(d * P - h, beat)[8]
    expect = 2 * math.pi * beat[12] * (fu - fd) * math.cos(beat[14])
    assert jump == pytest.approx(expect, rel=1e-6)
    # and back again where the upstroke ends and the next downstroke begins
    assert angles(h, beat)[8] - angles(P - h, beat)[8] == pytest.approx(expect, rel=1e-6)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.0))
def test_rates_match_finite_differences(frac: float) -> None:
    beat = packing.pack(Scenario()).beat
    P = 1 / beat[0]
    T = frac * P
    h = 1e-6
    if any(abs(T - b) < 3 * h for b in [0.0, *boundaries(beat), P]):
        return
    T = min(max(T, 2 * h), P - 2 * h)
    fd = (angles(T + h, beat)[:6] - angles(T - h, beat)[:6]) / (2 * h)
    np.testing.assert_allclose(angles(T, beat)[6:], fd, rtol=1e-5, atol=1e-5)


def test_table1_extremes(beat: np.ndarray) -> None:
    """Top of the stroke at T = 0 (beta_si), bottom at the reversal (beta_si - 2 A)."""
    P, d = 1 / beat[0], beat[1]
    assert angles(0.0, beat)[0] == pytest.approx(math.radians(55))
    assert angles(d * P, beat)[0] == pytest.approx(math.radians(55 - 90))
    assert angles(0.3 * P, beat)[4] == pytest.approx(math.radians(0))  # twist_sd
    assert angles(0.8 * P, beat)[5] == pytest.approx(math.radians(-9))  # twist_pu


def _flight_angles(km: K.KernelModel, t: float) -> np.ndarray:
    out, work = np.empty(12), np.empty(12)
    wing_motion(t, km.beat, km.phases, False, 0.0, 0.0, 1.0, 0.0, out, work, False)
    return out


def test_phase_blends_are_smooth_and_rates_analytic() -> None:
    scn = Scenario(
        phases=[
            Phase(mode="flap"),
            Phase(start=2.0, mode="glide", blend=0.7),
            Phase(start=4.0, mode="land", blend=0.5),
        ]
    )
    km = packing.pack(scn)
    h = 1e-6
    for t in np.linspace(0.01, 5.0, 997):
        fd = (_flight_angles(km, t + h)[:6] - _flight_angles(km, t - h)[:6]) / (2 * h)
        np.testing.assert_allclose(
            _flight_angles(km, t)[6:], fd, rtol=1e-4, atol=2e-4, err_msg=f"t={t}"
        )
    for t in (2.0, 2.7, 4.0, 4.5):  # blend starts and ends: values and rates continuous
        a, b = _flight_angles(km, t - 1e-9), _flight_angles(km, t + 1e-9)
        np.testing.assert_allclose(a, b, atol=1e-5)
    # glide pose reached and held; beat clock stopped
    np.testing.assert_allclose(
        _flight_angles(km, 3.5)[:6], [math.radians(v) for v in (5, 5, 10, 10, 0, 0)], atol=1e-12
    )
    assert beat_clock(km.phases, 3.5) == pytest.approx(beat_clock(km.phases, 3.0))
    assert beat_clock(km.phases, 1.5) == pytest.approx(1.5)


def test_eps_longer_than_stroke_is_rejected() -> None:
    with pytest.raises(ValueError, match="twist_change_time"):
        Beat(twist_change_time=0.2)


@settings(max_examples=60, deadline=None)
@given(
    t=st.floats(0.0, 17.0),
    zc=st.floats(-0.5, 0.8),
    dzc=st.floats(-3.0, 3.0),
)
def test_sweep_model_shared_angle_table_equals_its_own_wing(
    t: float, zc: float, dzc: float
) -> None:
    """The sweep model shares one table of angles and twists per batch and adds each bird's
    control: that must give the same wing (angles, section poses, cg, inertia) as wing() with
    the control, through the flapping, glide and landing phases and their blends."""
    from birdflight.scenario import load

    from .conftest import SCENARIOS

    km = packing.pack(load(SCENARIOS / "eagle_sweep.toml"))
    p, beat, stations, phases, _, _, shoulder = km
    n_st = stations.shape[0]
    ang, pose, wv = np.empty(12), np.empty((n_st, K.N_POSE)), np.empty(K.N_WING)
    K.wing(
        p,
        beat,
        stations,
        phases,
        shoulder,
        t,
        zc,
        dzc,
        1.0,
        0.0,
        ang,
        np.empty(12),
        np.empty((n_st, 2)),
        pose,
        wv,
    )
    # One row at step 1 of a step of t seconds: time 1 * t = t exactly.
    ang_tab, tw_tab, wv_tab = K.angle_table(beat, phases, stations, shoulder, 1, t, 0)
    ang2, pose2, wv2 = np.empty(12), np.empty((n_st, K.N_POSE)), np.empty(K.N_WING)
    K.sweep_wing(p, stations, shoulder, ang_tab[0], tw_tab[0], wv_tab[0], zc, dzc, ang2, pose2, wv2)
    np.testing.assert_allclose(ang2, ang, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pose2, pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(wv2, wv, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["eagle_handcrafted.toml", "eagle_sweep.toml", "pigeon.toml"])
def test_wing_motion_accelerations_are_the_rates_derivatives(name: str) -> None:
    """``wing_motion``'s accelerations against central differences of its own rates, over every
    phase (blends included), feathered, in the sweep model's form and under an effort other
    than 1 (the controls moved linearly with their given rates, so their own accelerations,
    which it leaves out, are zero); away from a stroke reversal, where the beat's acceleration
    jumps.  Without ``accel`` it writes the same angles and rates bit for bit, and no
    accelerations."""
    from birdflight.scenario import load

    from .conftest import SCENARIOS

    scn = load(SCENARIOS / name)
    scn = scn.model_copy(
        update={"beat": scn.beat.model_copy(update={"feathering_root": 0.3, "feathering_tip": 1.0})}
    )
    km = packing.pack(scn)
    t_end = float(km.phases[-1, 0]) + 2.0
    h = 1e-5
    checked = 0
    for sweep_model in (False, True):
        for eff, deff in ((1.0, 0.0), (0.63, -0.4)):
            zc, dzc = 0.07, -0.3
            for t in np.linspace(0.0, t_end, 997):
                a, wa = np.zeros(16), np.zeros(16)
                fa = wing_motion(
                    t, km.beat, km.phases, sweep_model, zc, dzc, eff, deff, a, wa, True
                )
                b, wb = np.zeros(16), np.zeros(16)
                fb = wing_motion(
                    t, km.beat, km.phases, sweep_model, zc, dzc, eff, deff, b, wb, False
                )
                assert fb == fa and np.array_equal(b[:12], a[:12]) and not np.any(b[12:])
                rates = []
                strokes = []
                for s in (-h, h):
                    c, wc = np.zeros(16), np.zeros(16)
                    e, z = eff + deff * s, zc + dzc * s
                    strokes.append(
                        wing_motion(
                            t + s, km.beat, km.phases, sweep_model, z, dzc, e, deff, c, wc, False
                        )[1]
                    )
                    rates.append(c[6:10].copy())
                if strokes[0] != strokes[1] or strokes[0] != fa[1]:
                    continue  # a stroke reversal within h: the acceleration jumps there
                fd = (rates[1] - rates[0]) / (2.0 * h)
                scale = max(1.0, float(np.max(np.abs(a[12:16]))))
                np.testing.assert_allclose(a[12:16], fd, rtol=0, atol=1e-4 * scale, err_msg=f"{t}")
                checked += 1
    assert checked > 0.9 * 2 * 2 * 997


@pytest.mark.parametrize("feather", [(0.0, 0.0), (0.3, 0.8)])
def test_wing_table_rows_are_wing_of_their_instant(feather: tuple[float, float]) -> None:
    """``wing_table`` copies a row whose angles are the last row's and keeps a twist's sincos
    while the twist holds: every row must still be wing() of its instant computed afresh
    (no kept twists), bit for bit, through the beat, the held glide and dive and the blends;
    with and without the feathering (its heave columns are copied too)."""
    from birdflight.scenario import load

    from .conftest import SCENARIOS

    scn = load(SCENARIOS / "eagle_handcrafted.toml")
    root, tip = feather
    scn = scn.model_copy(
        update={
            "beat": scn.beat.model_copy(update={"feathering_root": root, "feathering_tip": tip})
        }
    )
    km = packing.pack(scn)
    p, beat, stations, phases, _, _, shoulder = km
    n_st, dt, n = stations.shape[0], scn.simulation.dt, 650
    ang_tab, pose_tab, wv_tab = K.wing_table(p, beat, stations, phases, shoulder, 0, dt, n)
    held = 0
    for i in range(n + 1):
        ang, pose, wv = np.zeros(K.N_ANG), np.empty((n_st, K.N_POSE)), np.empty(K.N_WING)
        K.wing(
            p, beat, stations, phases, shoulder, i * dt, 0.0, 0.0, 1.0, 0.0, ang,
            np.zeros(K.N_ANG), np.empty((n_st, 2)), pose, wv,
        )  # fmt: skip
        assert ang_tab[i].tobytes() == ang.tobytes()  # bit for bit, zeros' signs too
        assert pose_tab[i].tobytes() == pose.tobytes()
        assert wv_tab[i].tobytes() == wv.tobytes()
        held += i > 0 and np.array_equal(ang_tab[i], ang_tab[i - 1])
    assert held > 100  # the held rows were copied, not only computed
