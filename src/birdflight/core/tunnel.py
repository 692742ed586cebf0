"""Wind tunnel: the bird held at a fixed speed and attitude in a steady freestream.

The wing beats as in free flight, but the bird's state does not change, so the force and moment
histories show where lift and thrust come from over a wingbeat.  The loads are those of the
flight kernel (``kernel.march_held``), so the tunnel and free flight cannot disagree.  The
unsteady model's lag states start steady and run ``warmup`` wingbeats before the ones shown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernel as K
from .params import Phase, Scenario


@dataclass(frozen=True)
class TunnelResult:
    """Force and moment histories over ``cycles`` wingbeats, and their cycle means."""

    t: np.ndarray  # (n,) s
    thrust: np.ndarray  # (n,) N, along the freestream direction (negative: drag)
    normal: np.ndarray  # (n,) N, normal to it
    moment: (
        np.ndarray
    )  # (n,) N m, aerodynamic pitching moment about the cg (Eq. 6, no Eq. 14 shift)
    stroke: np.ndarray  # (n,) 0 none, 1 down, 2 up
    angles: np.ndarray  # (n, 6) dihedral s/p, sweep s/p, twist s/p, rad
    speed: float
    body_angle: float
    period: float

    def means(self) -> dict[str, float]:
        """Means over whole cycles (the samples cover whole periods, endpoint excluded)."""
        return {
            "thrust_N": float(self.thrust.mean()),
            "normal_N": float(self.normal.mean()),
            "moment_Nm": float(self.moment.mean()),
            "thrust_downstroke_N": float(self.thrust[self.stroke == 1].mean())
            if (self.stroke == 1).any()
            else 0.0,
            "thrust_upstroke_N": float(self.thrust[self.stroke == 2].mean())
            if (self.stroke == 2).any()
            else 0.0,
            "normal_downstroke_N": float(self.normal[self.stroke == 1].mean())
            if (self.stroke == 1).any()
            else 0.0,
            "normal_upstroke_N": float(self.normal[self.stroke == 2].mean())
            if (self.stroke == 2).any()
            else 0.0,
        }


def tunnel(
    scn: Scenario,
    speed: float,
    body_angle: float,
    cycles: int = 3,
    samples_per_cycle: int = 200,
    climb_angle: float = 0.0,
    warmup: int = 3,
) -> TunnelResult:
    """Hold the scenario's bird at ``speed`` (m/s), ``body_angle`` and ``climb_angle`` (rad)
    with the wing beating (the first phase of the scenario held for the whole run)."""
    if speed <= 0 or not math.isfinite(speed):
        raise ValueError(f"tunnel speed must be a positive number of m/s, got {speed}")
    if cycles < 1:
        raise ValueError(f"cycles must be at least 1, got {cycles}")
    held = scn.model_copy(
        update={
            "phases": [Phase(start=0.0, mode=scn.phases[0].mode, pose=scn.phases[0].pose)],
            "control": scn.control.model_copy(
                update={"model": "moment", "body_angle": [(0.0, 0.0)]}
            ),
            "wind": scn.wind.calm(),
        }
    )
    km = K.pack_given(held)  # the moment model: nothing to derive
    period = 1.0 / scn.beat.frequency
    n = cycles * samples_per_cycle
    dt = period / samples_per_cycle
    t = np.arange(n) * dt
    state = np.zeros((1, K.N_STATE))
    h = scn.initial.heading
    state[:, K.S_X], state[:, K.S_Y] = scn.initial.position
    state[:, K.S_VX] = h * speed * math.cos(climb_angle)
    state[:, K.S_VY] = speed * math.sin(climb_angle)
    state[:, K.S_TH] = body_angle
    state[:, K.S_ZC] = scn.beat.sweep_secondaries_init
    state[:, K.S_EFF] = 1.0  # the full beat, whatever the control
    out3 = np.zeros((1, n, K.N_DIAG))
    K.march_held(
        *km,  # p, beat, stations, phases, keys, turbulence, shoulder: the kernel's order
        state,
        np.full(1, body_angle),
        dt,
        warmup * samples_per_cycle,
        out3,
    )
    out = out3[0]
    return TunnelResult(
        t=t,
        thrust=out[:, K.D_THRUST],
        normal=out[:, K.D_NORMAL],
        moment=out[:, K.D_AERO_MOMENT],
        stroke=out[:, K.D_STROKE].astype(int),
        angles=out[:, K.D_BS : K.D_BS + 6].copy(),
        speed=speed,
        body_angle=body_angle,
        period=period,
    )
