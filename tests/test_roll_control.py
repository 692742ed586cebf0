"""The bank servo and yaw damper of a 3-D flight (core/roll_control.py; docs/model.md, "Roll
control"): gains derived from the bird, a rolled start back to wings level in its plane, and
the bank command's step response against the design's figures."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from birdflight.core import kernel as K
from birdflight.core import roll_control
from birdflight.core.flight import fly
from birdflight.core.memo import Recent
from birdflight.core.params import DEG, Scenario
from birdflight.scenario import load

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

#: A rolled start is wings level (|roll| < 1 deg, and stays so) within this time (s): five of
#: the design's roll time constants 1 / (zeta omega_n) = 0.25 s.  Measured: 0.22, 0.38, 0.94
#: and 0.38 s from 6, 10, 15 and -10 deg (0.44, 0.48, 0.94, 0.48 s before the twist's gain
#: schedule).
LEVEL_TIME = 1.25
#: ... and stays within this distance (m) of its starting vertical plane over 6 s (about
#: 100 m): the roll turns the bird before it levels, a heading of 0.6-1.6 deg that no loop
#: takes back (heading control is the next step).  Measured: 1.09, 1.83, 2.78 and 1.83 m.
PLANE_DRIFT = 3.5


def eagle(roll: float = 0.0, bank: float = 0.0, duration: float = 6.0) -> Scenario:
    """The moment eagle in 3-D under energy control, flapping toward a level target 150 m
    ahead, with the bank servo on."""
    d = load(SCENARIOS / "eagle_moment.toml").model_dump()
    d["simulation"] = {**d["simulation"], "dynamics": "6dof", "duration": duration}
    d["initial"] = {**d["initial"], "roll_angle": roll}
    d["control"] = {**d["control"], "search": "energy", "lateral": "bank", "bank_angle": bank}
    d["phases"] = [{"start": 0.0, "mode": "flap"}]
    d["landing"] = None
    d["targets"] = [(-130.0, 23.0)]
    return Scenario.model_validate(d)


def extra(rec: np.ndarray, slot: int) -> np.ndarray:
    return rec[:, K.N_REC + slot - K.N_STATE]


def rolls(rec: np.ndarray) -> np.ndarray:
    q = [extra(rec, k) for k in (K.S3_QW, K.S3_QX, K.S3_QY, K.S3_QZ)]
    return np.array([K.euler_angles(*row)[2] for row in zip(*q, strict=True)])


def test_the_gains_come_from_the_bird() -> None:
    """The design's loops have the stated natural frequency and damping, from the tunnel's
    derivatives (measured at the initial speed: faster air, more twist authority)."""
    d = roll_control.design(eagle())
    assert d.l_twist > 0 and d.l_p < 0 and d.i_xx > 0
    assert d.omega == pytest.approx(math.sqrt(d.l_twist * d.k_phi / d.i_xx))
    assert d.damping == pytest.approx(roll_control.DAMPING)
    assert (d.l_twist * d.k_p - d.l_p) / d.i_xx == pytest.approx(2 * d.damping * d.omega)
    assert d.omega_yaw == pytest.approx(math.sqrt((d.n_sweep * d.k_beta - d.n_beta) / d.i_yy))
    assert d.damping_yaw == pytest.approx(roll_control.DAMPING)
    fast = eagle().model_dump()
    fast["initial"] = {**fast["initial"], "speed": 25.0}
    assert roll_control.design(Scenario.model_validate(fast)).omega > d.omega


@pytest.mark.parametrize("roll_deg", [6.0, 10.0, 15.0, -10.0])
def test_a_rolled_start_returns_to_wings_level_in_its_plane(roll_deg: float) -> None:
    rec = fly(eagle(roll=roll_deg * DEG)).rec
    t, phi = rec[:, 0], rolls(rec)
    level = t >= LEVEL_TIME
    assert np.max(np.abs(phi[level])) < 1.0 * DEG, math.degrees(np.max(np.abs(phi[level])))
    assert np.max(np.abs(extra(rec, K.S3_Z))) < PLANE_DRIFT


def test_without_the_servo_the_rolled_start_does_not_level() -> None:
    """The same start with no lateral control: the roll does not settle (the test above
    could fail)."""
    d = eagle(roll=10 * DEG).model_dump()
    d["control"] = {**d["control"], "lateral": "off"}
    rec = fly(Scenario.model_validate(d)).rec
    assert np.max(np.abs(rolls(rec)[rec[:, 0] >= LEVEL_TIME])) > 5 * DEG


def test_bank_step_response_meets_the_design() -> None:
    """A 10 deg bank commanded from wings level: rise time (10 % to 90 %) and overshoot
    against the designed linear loop's (roll_control.RollDesign.step: 0.37 s, 4.6 %).  The
    flown loop is slower and overshoots more (measured: 0.44 s, 7.2 %, then a slow swing of
    0.85-1.07 times the command as the turn builds; 0.56 s, 8.8 % and 0.84-1.09 before the
    twist's gain schedule): the design leaves out the sideslip's
    dihedral roll and the yaw damper's sweep, which rolls the bird too."""
    scn = eagle(bank=10 * DEG, duration=3.0)
    rise_d, over_d = roll_control.design(scn).step()
    rec = fly(scn).rec
    t, phi = rec[:, 0], rolls(rec) / (10 * DEG)
    t10 = t[np.argmax(phi >= 0.1)]
    t90 = t[np.argmax(phi >= 0.9)]
    rise, over = t90 - t10, max(0.0, phi.max() - 1.0)
    assert rise_d < rise < 2.0 * rise_d
    assert over < over_d + 0.1
    assert abs(phi[t >= 1.0] - 1.0).max() < 0.2  # held within 2 deg of the command


def test_the_servo_banks_a_full_beat_climb_as_fast_as_the_cruise(monkeypatch) -> None:
    """The twist rolls the beating wing less than the held one (tunnel, eagle at 20 m/s:
    L_delta 0.43 times the held wing's at the full beat), so the design schedules the gains
    up above the beat weight of cruise (roll_control._twist_schedule).  A 15 deg bank
    commanded in a climb toward a target 37 m up, 130 m ahead (effort at the full beat):
    with the schedule the roll reaches 90 % of the command within twice the design's rise
    time (measured: 0.32 s; first beat's mean roll 9.1 deg); without it, never in 3 s
    (measured: at most 69 %; first beat's mean 6.0 deg).  Neither holds the bank past the
    first second of this climb (beat-mean roll -6 and -14 deg by 3 s: docs/model.md)."""
    d = eagle(bank=15 * DEG, duration=3.0).model_dump()
    d["targets"] = [(-130.0, 60.0)]
    scn = Scenario.model_validate(d)
    des = roll_control.design(scn)
    assert -0.8 < des.twist_ratio < -0.3  # the beat halves the twist's roll, about
    assert 0.2 < des.twist_weight < 0.6  # the cruise beats at part effort
    rise_d, _ = des.step()

    def reached(scn: Scenario) -> tuple[float, float]:
        """The time roll first reaches 90 % of the command, and the first beat's mean roll
        over the command."""
        rec = fly(scn).rec
        t, phi = rec[:, 0], rolls(rec) / (15 * DEG)
        first = phi[t <= 1.0 / scn.beat.frequency].mean()
        return (float(t[np.argmax(phi >= 0.9)]) if phi.max() >= 0.9 else math.inf), first

    t90, first = reached(scn)
    assert t90 < 2.0 * rise_d, t90
    monkeypatch.setattr(roll_control, "_twist_schedule", lambda scn, beat, held: (0.0, 1.0))
    monkeypatch.setattr(roll_control, "_DESIGNS", Recent(32))  # no cached design
    t90_off, first_off = reached(scn)
    assert t90_off == math.inf
    assert first_off < first - 0.1, (first_off, first)


def test_a_shipped_course_flown_in_3d_with_a_roll_upset_still_passes_its_targets() -> None:
    """harris_hawk (sweep model, energy control) in 3-D, started rolled 2 deg: with the bank
    servo it levels and passes its three targets (in X, Y) close to its plane; without it the
    roll grows and the last target is missed (measured: 29 m)."""
    d = load(SCENARIOS / "harris_hawk.toml").model_dump()
    d["simulation"] = {**d["simulation"], "dynamics": "6dof"}
    d["initial"] = {**d["initial"], "roll_angle": 2 * DEG}
    d["control"] = {**d["control"], "lateral": "bank"}
    flight = fly(Scenario.model_validate(d))
    rec = flight.rec
    assert all(r.reached for r in flight.targets)
    assert np.max(np.abs(extra(rec, K.S3_Z))) < PLANE_DRIFT
    assert np.max(np.abs(rolls(rec)[rec[:, 0] >= 2.0])) < 1.0 * DEG
    d["control"] = {**d["control"], "lateral": "off"}
    assert not all(r.reached for r in fly(Scenario.model_validate(d)).targets)


def test_the_beats_rocking_rectifies_the_roll_rate_terms_sweep_into_a_diverging_yaw() -> None:
    """The moment eagle, designed at its cruise speed 14.6 m/s, at the full beat
    (roll_control.beat_rocking; docs/model.md, "Why the full beat lets the sideslip stand"):
    the sideslip's beat-mean yaw stiffness, the rectified parts in, is restoring at 14.6 m/s
    and diverging at 22 m/s (as the straight full-beat flights diverge past about 21 m/s),
    and the damper's roll-rate term is what turns it: without it, restoring at 22 m/s too.
    Measured: -10.4 and +18.3 N m/rad; -44.5 without the term.  The rocking grows with V^2 (54
    and 126 deg/s per 10 deg of sideslip)."""
    d = eagle(duration=1.0).model_dump()
    d["initial"] = {**d["initial"], "speed": 14.6}
    scn = Scenario.model_validate(d)
    slow, fast = roll_control.beat_rocking(scn, 14.6), roll_control.beat_rocking(scn, 22.0)
    assert slow.own < 0.0 < slow.term  # the rocking's own yaw restores, the term's diverges
    assert slow.net < 0.0 < fast.net
    assert roll_control.beat_rocking(scn, 22.0, k_pr_share=0.0).net < 0.0
    assert fast.rocking / slow.rocking == pytest.approx((22.0 / 14.6) ** 2, rel=0.25)
