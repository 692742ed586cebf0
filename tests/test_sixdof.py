"""The rigid body in three dimensions (core/kernel_sixdof.py; docs/model.md, "Flight in three
dimensions"): the planar flights reproduced, the torque-free body, the inertia tensor, mirror
symmetry, and the signs of the sideslip's and the roll rate's loads."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core import packing
from birdflight.core.flight import fly, run_segment
from birdflight.core.geometry import body_inertia, body_mass_properties
from birdflight.core.params import DEG, Phase, Scenario
from birdflight.scenario import load

from .conftest import with_

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
#: The shipped planar scenarios (eagle_turns flies in 3-D: tests/test_turns.py).
SHIPPED = sorted(
    p.stem for p in SCENARIOS.glob("*.toml") if load(p).simulation.dynamics == "planar"
)

#: Reproduction tolerance of the planar flights flown in 3-D.  The 3-D kernel sums the same
#: section loads in another order (body-frame vectors turned by the attitude matrix, not the
#: planar flight-path frame) and reads the pitch from a quaternion, so the two flights differ
#: by round-off, about 1e-16 relative a step, grown over the flight (measured: at most
#: 2.0e-13 m and 1.5e-14 rad, eagle_moment).  1e-9 m (1e-10 rad) leaves that room a thousand
#: times over and is still far below anything the flights resolve (targets' radius 2 m): a
#: change of any load's formula (not its summation order) moves the flights by far more.
REPRO_M = 1e-9
REPRO_RAD = 1e-10
#: Lateral drift allowed over a whole planar flight flown in 3-D (issue 11).
DRIFT = 1e-9


def six(scn: Scenario, **initial: float) -> Scenario:
    """``scn`` with six degrees of freedom (and the given initial values)."""
    return with_(scn, simulation={"dynamics": "6dof"}, initial=initial)


def extra(rec: np.ndarray, slot: int) -> np.ndarray:
    """The record's column of a ``layout.SIXDOF`` slot."""
    return rec[..., K.N_REC + slot - K.N_STATE]


def euler(rec: np.ndarray) -> np.ndarray:
    """(n, 3) yaw, pitch, roll of the record's attitudes."""
    q = [extra(rec, k) for k in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    return np.array([K.euler_angles(*row) for row in zip(*q, strict=True)])


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_flights_stay_in_their_plane_and_reproduce(name: str) -> None:
    scn = load(SCENARIOS / f"{name}.toml")
    flat = fly(scn).rec
    rec = fly(six(scn)).rec
    assert rec.shape[0] == flat.shape[0]
    for slot in (K.S_X, K.S_Y):
        assert np.max(np.abs(rec[:, 1 + slot] - flat[:, 1 + slot])) < REPRO_M, slot
    assert np.max(np.abs(rec[:, 1 + K.S_TH] - flat[:, 1 + K.S_TH])) < REPRO_RAD
    ang = euler(rec)
    heading_yaw = 0.0 if scn.initial.heading > 0 else math.pi
    yaw = (ang[:, 0] - heading_yaw + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(extra(rec, K.S3_Z))) < DRIFT
    assert np.max(np.abs(yaw)) < DRIFT
    assert np.max(np.abs(ang[:, 2])) < DRIFT
    assert np.max(np.abs(ang[:, 1] - flat[:, 1 + K.S_TH])) < REPRO_RAD


def _glide(**initial: float) -> Scenario:
    """The eagle gliding (held glide pose) in the sweep model, in 3-D."""
    scn = load(SCENARIOS / "eagle_sweep.toml")
    scn = with_(scn, control={"search": "line"})
    scn = Scenario.model_validate(
        {**scn.model_dump(), "phases": [Phase(mode="glide").model_dump()], "targets": []}
    )
    return six(scn, **initial)


def _run(scn: Scenario, states: np.ndarray, dt: float, n: int, km=None, setpoint=None):
    km = km if km is not None else packing.pack(scn)
    sp = np.full(states.shape[0], scn.beat.sweep_secondaries_init if setpoint is None else setpoint)
    rec, status, _ = run_segment(km, states, sp, 0, dt, n)
    assert np.all(status == K.STATUS_OK)
    return rec


def _torque_free(dt: float, t_end: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The gliding eagle with no air and no gravity, spun about all three body axes: its
    records at t_end and the kernel model."""
    scn = _glide()
    km = packing.pack(scn)
    km.p[K.P_RHO0] = 0.0  # no air: no aerodynamic force or moment
    km.p[K.P_G] = 0.0
    s = K.initial_state(scn)
    s[0, K.S_VX] = 0.0  # at rest: a spinning body is no tumbling flight
    s[0, K.S3_P], s[0, K.S3_R], s[0, K.S_DTH] = 1.3, -0.7, 2.1
    rec = _run(scn, s, dt, int(round(t_end / dt)), km)
    return rec[0], km


def _momentum(rec_row: np.ndarray, km) -> tuple[np.ndarray, float]:
    """World angular momentum and rotational kinetic energy of a record row's state."""
    st, pose, wv = km.stations, np.empty((km.stations.shape[0], K.N_POSE)), np.empty(K.N_WING)
    ang, work, twist = np.empty(12), np.empty(12), np.empty((st.shape[0], 2))
    s = K.state_of_record(rec_row)
    K.wing(km.p, km.beat, st, km.phases, km.shoulder, rec_row[0], s[K.S_ZC], s[K.S_DZC], 1.0,
           0.0, ang, work, twist, pose, wv)  # fmt: skip
    ixx, iyy, izz, ixy = K.inertia_tensor(km.p, st, pose, wv)
    tensor = np.array([[ixx, ixy, 0.0], [ixy, iyy, 0.0], [0.0, 0.0, izz]])
    w = np.array([s[K.S3_P], s[K.S3_R], s[K.S_DTH]])
    r = np.array(K.rotation(s[K.S3_QW], s[K.S3_QX], s[K.S3_QY], s[K.S3_QZ])).reshape(3, 3)
    return r @ tensor @ w, 0.5 * w @ tensor @ w


def test_torque_free_body_conserves_momentum_and_energy_to_second_order() -> None:
    """No air, no gravity, a held wing: the angular momentum (world frame) and the kinetic
    energy are constant, the quaternion unit; the attitude's error falls as dt^2."""
    ref, km = _torque_free(0.0005)
    l0, e0 = _momentum(ref[0], km)
    assert abs(ref[0, 1 + K.S_DZC]) == 0.0  # the wing is held: its pose and inertia constant
    for row in ref[:: len(ref) // 8]:
        q = [row[K.N_REC + k - K.N_STATE] for k in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
        assert abs(np.linalg.norm(q) - 1.0) < 1e-14
        lw, e = _momentum(row, km)
        assert np.linalg.norm(lw - l0) < 1e-5 * np.linalg.norm(l0)
        assert abs(e - e0) < 1e-5 * e0
    errs = []
    dts = (0.008, 0.004, 0.002)
    for dt in dts:
        rec, _ = _torque_free(dt)
        q = np.array([extra(rec[-1], k) for k in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)])
        q_ref = np.array([extra(ref[-1], k) for k in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)])
        errs.append(min(np.linalg.norm(q - q_ref), np.linalg.norm(q + q_ref)))
        l_end, e_end = _momentum(rec[-1], km)
        assert np.linalg.norm(l_end - l0) < 0.05 * np.linalg.norm(l0)
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(1.8 < o < 2.3 for o in orders), (errs, orders)


def test_an_ellipsoid_has_its_analytic_tensor() -> None:
    """Four equal quarter-ellipsoids make one ellipsoid: I = m (b^2 + c^2) / 5 etc., I_xy 0."""
    a, b, c, m = 0.2, 0.08, 0.06, 3.0
    ixx, iyy, izz, ixy = body_inertia(a, a, b, b, c, 0.05, 0.04, 0.03, 0.0, 0.0, m, 0.0)
    assert ixx == pytest.approx(m * (b * b + c * c) / 5, rel=1e-12)
    assert iyy == pytest.approx(m * (a * a + c * c) / 5, rel=1e-12)
    assert izz == pytest.approx(m * (a * a + b * b) / 5, rel=1e-12)
    assert abs(ixy) < 1e-15


def test_body_tensor_matches_monte_carlo_about_the_centre_of_mass() -> None:
    """The body and head's tensor (parallel-axis rule from the body centre to the centre of
    mass) against a Monte Carlo integral of the same solid taken about the centre of mass."""
    fr, re, top, bot, hw, hl, hh, hwd, hx, hy = (
        0.16,
        0.24,
        0.075,
        0.095,
        0.09,
        0.06,
        0.045,
        0.045,
        0.28,
        0.03,
    )
    mb, mh = 4.675, 0.425
    ixx, iyy, izz, ixy = body_inertia(fr, re, top, bot, hw, hl, hh, hwd, hx, hy, mb, mh)
    xc, yc, izz_planar = body_mass_properties(fr, re, top, bot, hl, hh, hx, hy, mb, mh)
    assert izz == pytest.approx(izz_planar, rel=1e-12)  # the planar pitch inertia
    rng = np.random.default_rng(7)
    n = 2_000_000
    u = rng.uniform(-1, 1, (n, 3))
    inside = np.sum(u * u, axis=1) < 1
    u = u[inside]
    # Body: each octant pair scaled by its own semi-axes (uniform density: mass per volume).
    x = np.where(u[:, 0] > 0, fr, re) * u[:, 0]
    y = np.where(u[:, 1] > 0, top, bot) * u[:, 1]
    z = hw * u[:, 2]
    vol = np.where(u[:, 0] > 0, fr, re) * np.where(u[:, 1] > 0, top, bot)
    w_body = vol / vol.sum() * mb
    hxp, hyp, hzp = hx + hl * u[:, 0], hy + hh * u[:, 1], hwd * u[:, 2]
    w_head = np.full(len(u), mh / len(u))
    px, py, pz = np.concatenate([x, hxp]), np.concatenate([y, hyp]), np.concatenate([z, hzp])
    wt = np.concatenate([w_body, w_head])
    assert np.sum(wt * px) / wt.sum() == pytest.approx(xc, abs=2e-4)
    dx, dy = px - xc, py - yc
    mc = {
        "ixx": np.sum(wt * (dy * dy + pz * pz)),
        "iyy": np.sum(wt * (dx * dx + pz * pz)),
        "izz": np.sum(wt * (dx * dx + dy * dy)),
        "ixy": -np.sum(wt * dx * dy),
    }
    assert ixx == pytest.approx(mc["ixx"], rel=3e-3)
    assert iyy == pytest.approx(mc["iyy"], rel=3e-3)
    assert izz == pytest.approx(mc["izz"], rel=3e-3)
    assert ixy == pytest.approx(mc["ixy"], rel=2e-2)
    assert abs(ixy) > 1e-3 * izz  # front and rear, top and bottom differ: a real product


def test_an_offset_wing_mass_makes_a_product_of_inertia() -> None:
    """The kernel's tensor with a wing station's mass offset in x and y from the cg: its
    I_xy is -2 m dx dy (both wings) on top of the body's, its I_xx and I_yy take 2 m z^2."""
    km = packing.pack(_glide())
    st = np.zeros((1, km.stations.shape[1]))
    st[0, 5] = 0.3  # ST_MASS of one wing's station
    pose = np.zeros((1, K.N_POSE))
    pose[0, 17:20] = 0.1, 0.05, 0.4
    wv = np.zeros(K.N_WING)
    wv[K.W_XCG], wv[K.W_YCG], wv[K.W_INERTIA] = 0.0, 0.0, 1.0
    p = km.p.copy()
    p[K.P_MBH] = 0.0  # the body and head's own tensor only
    ixx, iyy, _, ixy = K.inertia_tensor(p, st, pose, wv)
    assert ixy - p[K.P_IXY] == pytest.approx(-2 * 0.3 * 0.1 * 0.05, rel=1e-12)
    assert ixx - p[K.P_IXX] == pytest.approx(2 * 0.3 * (0.05**2 + 0.4**2), rel=1e-12)
    assert iyy - p[K.P_IYY] == pytest.approx(2 * 0.3 * (0.1**2 + 0.4**2), rel=1e-12)


@pytest.mark.parametrize("name", ["eagle_moment", "eagle_sweep"])
def test_rolled_starts_fly_mirror_images(name: str) -> None:
    """Roll +phi and -phi: the flights are mirror images (z, roll and yaw change sign)."""
    scn = load(SCENARIOS / f"{name}.toml")
    a = six(scn, roll_angle=8 * DEG, sideslip_angle=2 * DEG)
    b = six(scn, roll_angle=-8 * DEG, sideslip_angle=-2 * DEG)
    sp = (
        scn.initial.body_angle if scn.control.model == "moment" else scn.beat.sweep_secondaries_init
    )
    ra = _run(a, K.initial_state(a), scn.simulation.dt, 100, setpoint=sp)[0]
    rb = _run(b, K.initial_state(b), scn.simulation.dt, 100, setpoint=sp)[0]
    za, zb = extra(ra, K.S3_Z), extra(rb, K.S3_Z)
    assert np.max(np.abs(za)) > 0.05  # it does leave the plane
    scale = np.max(np.abs(za))
    assert np.max(np.abs(za + zb)) < 1e-9 * scale
    for slot in (K.S_X, K.S_Y, K.S_TH):
        assert np.max(np.abs(ra[:, 1 + slot] - rb[:, 1 + slot])) < 1e-9
    ea, eb = euler(ra), euler(rb)
    yaw0 = 0.0 if scn.initial.heading > 0 else math.pi
    ya = (ea[:, 0] - yaw0 + math.pi) % (2 * math.pi) - math.pi
    yb = (eb[:, 0] - yaw0 + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(ya + yb)) < 1e-9
    assert np.max(np.abs(ea[:, 2] + eb[:, 2])) < 1e-9
    assert np.max(np.abs(ea[:, 2])) > 1e-2


def _loads(scn: Scenario, states: np.ndarray) -> np.ndarray:
    km = packing.pack(scn)
    out = np.zeros((states.shape[0], K.N_F3))
    n = states.shape[0]
    K.evaluate6(*km, states, np.zeros(n), np.full(n, scn.beat.sweep_secondaries_init), out)
    return out


def test_sideslip_makes_an_opposing_side_force_and_the_dihedral_roll() -> None:
    """Gliding with the glide pose's 5 deg dihedral: a sideslip to the right (air from the
    right) pushes the bird left (side force against the slip) and, as the windward wing
    meets the air at a larger angle, rolls it away from the slip (right wing up: roll
    moment negative).  Without sideslip both are zero."""
    betas = np.array([-6.0, -3.0, 0.0, 3.0, 6.0]) * DEG
    states = np.vstack(
        [K.initial_state(_glide(body_angle=4 * DEG, sideslip_angle=b)) for b in betas]
    )
    f = _loads(_glide(), states)
    side, roll = f[:, K.F3_FZ], f[:, K.F3_MX]
    assert side[2] == 0.0 and roll[2] == 0.0
    assert np.all(side[3:] < 0) and np.all(side[:2] > 0)
    assert np.all(roll[3:] < 0) and np.all(roll[:2] > 0)
    assert side[4] < side[3] and roll[4] < roll[3]  # growing with the slip


def test_a_roll_rate_is_damped() -> None:
    """A roll rate p > 0 (right wing going down) raises the right wing's angle of attack and
    lowers the left's: the roll moment opposes p, and grows with it."""
    s = K.initial_state(_glide(body_angle=4 * DEG))
    states = np.repeat(s, 5, axis=0)
    states[:, K.S3_P] = [-1.0, -0.5, 0.0, 0.5, 1.0]
    roll = _loads(_glide(), states)[:, K.F3_MX]
    assert roll[2] == 0.0
    assert np.all(roll[3:] < 0) and np.all(roll[:2] > 0)
    assert roll[4] < roll[3]


def test_the_symmetric_shortcut_is_the_two_wing_sum() -> None:
    """A symmetric state counts the right wing twice; a roll rate of 1e-200 rad/s (no change
    to any load at double precision) takes the two-wing path: the same loads, no side force."""
    s = K.initial_state(_glide(body_angle=4 * DEG))
    states = np.repeat(s, 2, axis=0)
    states[1, K.S3_P] = 1e-200
    f = _loads(_glide(), states)
    np.testing.assert_allclose(f[1, :3], f[0, :3], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(f[1, K.F3_MZ], f[0, K.F3_MZ], rtol=1e-13)
    assert abs(f[1, K.F3_FZ]) < 1e-12 and abs(f[1, K.F3_MX]) < 1e-12


def test_lateral_starts_need_six_degrees_of_freedom() -> None:
    with pytest.raises(ValueError, match="roll"):
        Scenario(initial={"roll_angle": 0.1})
    with pytest.raises(ValueError, match="planar only"):
        Scenario(simulation={"dynamics": "6dof"}, aero={"model": "unsteady"})


def test_outputs_carry_the_3d_columns_only_in_3d(tmp_path: Path) -> None:
    """trajectory.csv of a 3-D flight has z, vz, roll, pitch, yaw and p, q, r after the planar
    columns; the keyed bird holds its 5 deg roll and drifts right under its banked lift.  A
    planar flight's columns are the planar ones only."""
    import csv

    from birdflight.core.columns import COLUMNS, columns_of
    from birdflight.export.tables import write_csv

    scn = with_(load(SCENARIOS / "eagle_handcrafted.toml"), simulation={"duration": 2.0})
    flat = fly(scn)
    assert columns_of(flat) == COLUMNS
    flight = fly(six(scn, roll_angle=5 * DEG))
    write_csv(flight, tmp_path / "t.csv")
    rows = list(csv.reader(open(tmp_path / "t.csv")))
    names = [c.name for c in COLUMNS]
    assert rows[0] == [
        *names, "z", "vz", "roll_deg", "pitch_deg", "yaw_deg", "heading_deg", "p", "q", "r"
    ]  # fmt: skip
    last = dict(zip(rows[0], rows[-1], strict=True))
    assert float(last["roll_deg"]) == pytest.approx(5.0, abs=1e-9)
    assert float(last["pitch_deg"]) == pytest.approx(float(last["body_deg"]), abs=1e-6)
    assert float(last["z"]) > 0.1
    from birdflight.export.tables import summary

    assert summary(flight)["final_z_m"] == pytest.approx(float(last["z"]), rel=1e-5)
    assert "final_z_m" not in summary(flat)
    # The ground track turns right (toward +Z, negative in the yaw's sense) as it drifts, and
    # the speed and climb count the sideways velocity.
    vx, vy, vz = (float(last[k]) for k in ("vx", "vy", "vz"))
    assert float(last["heading_deg"]) == pytest.approx(math.degrees(math.atan2(-vz, vx)), abs=1e-4)
    assert float(last["heading_deg"]) < -0.1
    assert float(last["speed"]) == pytest.approx(math.sqrt(vx**2 + vy**2 + vz**2), rel=1e-5)
    assert float(last["climb_deg"]) == pytest.approx(
        math.degrees(math.atan2(vy, math.hypot(vx, vz))), abs=1e-4
    )


def _asym(**offsets: float) -> Scenario:
    return Scenario.model_validate({**_glide().model_dump(), "asymmetry": offsets})


def test_one_sided_offsets_mirror_between_the_wings() -> None:
    """An offset on the right wing and the same on the left give mirror-image loads: side
    force, roll and yaw change sign, the rest stays the same, to round-off."""
    s = K.initial_state(_glide(body_angle=4 * DEG))
    for key in ("dihedral", "sweep", "twist"):
        right = _loads(_asym(**{f"{key}_right": 3 * DEG}), s)[0]
        left = _loads(_asym(**{f"{key}_left": 3 * DEG}), s)[0]
        scale = np.max(np.abs(right))
        for k in (K.F3_FZ, K.F3_MX, K.F3_MY):
            assert right[k] == pytest.approx(-left[k], abs=1e-12 * scale), (key, k)
            assert abs(right[k]) > 1e-3, (key, k)  # the offset does make a lateral load
        for k in (K.F3_FX, K.F3_FY, K.F3_MZ):
            assert right[k] == pytest.approx(left[k], abs=1e-12 * scale), (key, k)


def test_the_two_sided_path_is_the_mirror_path_when_the_wings_agree() -> None:
    """Offsets of 1e-200 rad take the path where each wing has its own pose, cg and full
    inertia tensor; the loads are the mirror path's, with no lateral part."""
    s = K.initial_state(_glide(body_angle=4 * DEG))
    mirror = _loads(_glide(), s)[0]
    both = _loads(_asym(twist_right=1e-200, twist_left=1e-200), s)[0]
    np.testing.assert_allclose(both[[0, 1, 5]], mirror[[0, 1, 5]], rtol=1e-12)
    assert np.all(np.abs(both[[2, 3, 4]]) < 1e-12)


def test_lateral_tunnel_signs() -> None:
    """The 3-D tunnel (gliding eagle, 15 m/s): a sideslip's side force opposes it and its roll
    is the dihedral effect's; a roll rate is damped; more twist on the right wing lifts it
    (roll negative); more dihedral on the right tilts its lift inward (side force left)."""
    from birdflight.core.tunnel import lateral_tunnel

    scn = load(SCENARIOS / "eagle_sweep.toml")
    scn = scn.model_copy(update={"phases": [Phase(mode="glide")]})
    rows = {r.name: r for r in lateral_tunnel(scn, 15.0, 4 * DEG)}
    assert rows["sideslip"].side < 0 and rows["sideslip"].roll < 0
    assert rows["roll rate p"].roll < 0
    assert rows["twist offset, right wing"].roll < 0
    assert rows["dihedral offset, right wing"].side < 0


def test_a_larger_beat_on_one_wing_mirrors_and_rolls() -> None:
    """The flapping eagle (eagle_moment's beat) with a 1.2 times larger beat on the right wing
    and the same on the left: mirror-image loads at each instant of the beat.  Over the beat
    the right wing's larger stroke rolls the bird; held (gliding) the factor does nothing."""
    from birdflight.core.tunnel import lateral_tunnel

    scn = six(load(SCENARIOS / "eagle_moment.toml"))
    flap = Scenario.model_validate(
        {**scn.model_dump(), "phases": [Phase(mode="flap").model_dump()]}
    )
    s = np.repeat(K.initial_state(flap), 7, axis=0)
    times = np.linspace(0.0, 1.0 / flap.beat.frequency, 7, endpoint=False)
    km = {}
    out = {}
    for side in ("right", "left"):
        v = Scenario.model_validate(
            {**flap.model_dump(), "asymmetry": {f"beat_amplitude_{side}": 1.2}}
        )
        km[side] = packing.pack(v)
        out[side] = np.zeros((7, K.N_F3))
        K.evaluate6(*km[side], s, times, np.zeros(7), out[side])
    scale = np.max(np.abs(out["right"]))
    for k in (K.F3_FZ, K.F3_MX, K.F3_MY):
        np.testing.assert_allclose(out["right"][:, k], -out["left"][:, k], atol=1e-12 * scale)
        assert np.max(np.abs(out["right"][:, k])) > 1e-2
    for k in (K.F3_FX, K.F3_FY, K.F3_MZ):
        np.testing.assert_allclose(out["right"][:, k], out["left"][:, k], atol=1e-12 * scale)
    glide = Scenario.model_validate(
        {**scn.model_dump(), "phases": [Phase(mode="glide").model_dump()]}
    )
    rows = {r.name: r for r in lateral_tunnel(glide, 15.0, 4 * DEG)}
    assert rows["beat amplitude, right wing"].roll == 0.0
    rows = {r.name: r for r in lateral_tunnel(flap, 15.0, 4 * DEG)}
    assert abs(rows["beat amplitude, right wing"].roll) > 0.1


def test_a_twisted_tail_pushes_its_side_and_yaws_the_nose_away() -> None:
    """eagle_sweep's tail turned 10 deg right side down: its lift tilts right, so a side force
    to the right and, the tail being behind the cg, the nose yaws left; -10 deg mirrors it."""
    base = _glide(body_angle=4 * DEG)
    s = K.initial_state(base)
    loads = {}
    for tw in (10.0, -10.0):
        tail = {**base.bird.tail.model_dump(), "twist": tw * DEG}
        v = Scenario.model_validate(
            {**base.model_dump(), "bird": {**base.bird.model_dump(), "tail": tail}}
        )
        loads[tw] = _loads(v, s)[0]
    assert base.bird.tail.enabled
    assert loads[10.0][K.F3_FZ] > 0.05 and loads[10.0][K.F3_MY] > 0.0
    scale = np.max(np.abs(loads[10.0]))
    for k in (K.F3_FZ, K.F3_MX, K.F3_MY):
        assert loads[10.0][k] == pytest.approx(-loads[-10.0][k], abs=1e-12 * scale)
    with pytest.raises(ValueError, match="twist"):
        Scenario(bird={"tail": {"twist": 0.1}})
