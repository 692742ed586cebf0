"""Wind tunnel: the bird held at a fixed speed and attitude in a steady freestream.

The wing beats as in free flight, but the bird's state does not change, so the force and moment
histories show where lift and thrust come from over a wingbeat.  The loads are those of the
flight kernel (``kernel.march_held``), so the tunnel and free flight cannot disagree.  The
unsteady model's lag states start steady and run ``warmup`` wingbeats before the ones shown.
"""

from __future__ import annotations

import functools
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
    #: (n, J) each station's angle of attack (rad): Eq. 9's, or the unsteady model's lagged
    #: three-quarter-chord angle, the one its stall compares (``kernel.stations_of``)
    station_alpha: np.ndarray | None = None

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
    width = K.state_width(km)
    kept = np.zeros((1, n, width))
    n_warm = warmup * samples_per_cycle
    K.march_held_kept(
        *km,  # p, beat, stations, phases, keys, turbulence, shoulder: the kernel's order
        state,
        np.full(1, body_angle),
        dt,
        n_warm,
        out3,
        kept,
    )
    out = out3[0]
    # The recorded states as a flight's record (time, state, diagnostics, lag states), so the
    # per-station angles are the flight recorder's own.
    rec = np.zeros((n, K.N_REC + width - K.N_STATE))
    unsteady = scn.aero.model == "unsteady"
    rec[:, 0] = t + (n_warm * dt if unsteady else 0.0)  # march_held's instants
    rec[:, 1 : 1 + K.N_STATE] = kept[0, :, : K.N_STATE]
    rec[:, 1 + K.N_STATE : K.N_REC] = out
    rec[:, K.N_REC :] = kept[0, :, K.N_STATE :]
    alpha = K.stations_of(km, rec)[:, :, 0]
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
        station_alpha=alpha,
    )


#: The 3-D tunnel's inputs: (name, unit, value in SI).  Each is applied alone to the symmetric
#: bird; the offsets to the right wing only.
LATERAL_INPUTS: tuple[tuple[str, str, float], ...] = (
    ("sideslip", "deg", 5.0 * math.pi / 180.0),
    ("roll rate p", "rad/s", 0.5),
    ("yaw rate r", "rad/s", 0.5),
    ("dihedral offset, right wing", "deg", 5.0 * math.pi / 180.0),
    ("sweep offset, right wing", "deg", 5.0 * math.pi / 180.0),
    ("twist offset, right wing", "deg", 2.0 * math.pi / 180.0),
    ("beat amplitude, right wing", "x", 1.2),
    ("tail twist (tail on)", "deg", 10.0 * math.pi / 180.0),
)


@dataclass(frozen=True)
class LateralRow:
    """The beat-mean lateral loads of one input (body frame, about the cg): side force along
    body z (right), roll moment about body x (right wing down positive), yaw moment about body
    y (nose left positive), and the pitching moment's change."""

    name: str
    unit: str
    value: float  # SI (rad, rad/s)
    side: float  # N
    roll: float  # N m
    yaw: float  # N m
    pitch: float  # N m, less the symmetric bird's


def _held3(scn: Scenario, asym: dict[str, float]) -> Scenario:
    """``scn`` held in the 3-D tunnel: the first phase for the whole run, the moment model,
    calm air, six degrees of freedom, the quasi-steady loads, the given wing offsets."""
    return Scenario.model_validate(
        {
            **scn.model_dump(),
            "phases": [Phase(start=0.0, mode=scn.phases[0].mode, pose=scn.phases[0].pose)],
            "control": {
                **scn.control.model_dump(),
                "model": "moment",
                "search": "line",
                "lateral": "off",
            },
            "wind": {**scn.wind.model_dump(), "velocity": (0.0, 0.0), "turbulence_intensity": 0.0},
            "simulation": {**scn.simulation.model_dump(), "dynamics": "6dof"},
            "aero": {**scn.aero.model_dump(), "model": "quasi_steady"},
            "asymmetry": asym,
            "targets": [],
            "landing": None,
        }
    )


def _mean_loads(
    scn: Scenario,
    variant: Scenario,
    speed: float,
    body_angle: float,
    samples_per_cycle: int,
    sideslip: float = 0.0,
    p: float = 0.0,
    r: float = 0.0,
) -> np.ndarray:
    """The body-frame loads (``kernel.N_F3``) of ``variant`` held at ``speed``, ``body_angle``
    and ``sideslip`` with the body rates p and r, averaged over one wingbeat."""
    from .kernel_sixdof import initial_state6

    period = 1.0 / scn.beat.frequency
    times = np.arange(samples_per_cycle) * period / samples_per_cycle
    km = K.pack_given(variant)
    s = initial_state6(
        1, (scn.initial.position[0], scn.initial.position[1], 0.0), speed, 0.0, body_angle,
        0.0, 0.0, sideslip, scn.beat.sweep_secondaries_init, samples_per_cycle,
    )  # fmt: skip
    s[:, K.S3_P], s[:, K.S3_R] = p, r
    out = np.zeros((samples_per_cycle, K.N_F3))
    K.evaluate6(*km, s, times, np.full(samples_per_cycle, body_angle), out)
    return out.mean(axis=0)


def lateral_tunnel(
    scn: Scenario, speed: float, body_angle: float, samples_per_cycle: int = 100
) -> list[LateralRow]:
    """The bird in 3-D held at ``speed`` and ``body_angle`` (level freestream, the first
    phase held, the wing beating): for each of ``LATERAL_INPUTS`` alone, the side force, roll
    and yaw moments averaged over one wingbeat (``kernel.evaluate6``, the flight's loads)."""
    if speed <= 0 or not math.isfinite(speed):
        raise ValueError(f"tunnel speed must be a positive number of m/s, got {speed}")

    def mean_loads(variant: Scenario, sideslip: float, p: float, r: float) -> np.ndarray:
        return _mean_loads(scn, variant, speed, body_angle, samples_per_cycle, sideslip, p, r)

    held = functools.partial(_held3, scn)
    base = mean_loads(held({}), 0.0, 0.0, 0.0)
    rows = []
    for name, unit, value in LATERAL_INPUTS:
        slip = value if name == "sideslip" else 0.0
        p = value if name == "roll rate p" else 0.0
        r = value if name == "yaw rate r" else 0.0
        key = {
            "dihedral": "dihedral_right",
            "sweep": "sweep_right",
            "twist": "twist_right",
            "beat": "beat_amplitude_right",
        }
        asym = {key[w]: value for w in key if name.startswith(w)}
        variant = held(asym)
        if name.startswith("tail twist"):
            tail = {**variant.bird.tail.model_dump(), "enabled": True, "twist": value}
            bird = {**variant.bird.model_dump(), "tail": tail}
            variant = Scenario.model_validate({**variant.model_dump(), "bird": bird})
        f = mean_loads(variant, slip, p, r)
        rows.append(
            LateralRow(
                name,
                unit,
                value,
                float(f[K.F3_FZ]),
                float(f[K.F3_MX]),
                float(f[K.F3_MY]),
                float(f[K.F3_MZ] - base[K.F3_MZ]),
            )  # fmt: skip
        )
    return rows


@dataclass(frozen=True)
class LateralDerivatives:
    """The beat-mean lateral derivatives of a bird held in the 3-D tunnel (central differences
    about the symmetric bird, roll right wing down and yaw nose left positive), and its
    beat-mean roll and yaw inertias."""

    l_twist: float  # N m of roll per rad of differential twist (left wing up, right down)
    n_twist: float  # N m of yaw per rad of differential twist
    l_p: float  # N m per rad/s of roll rate (negative: damping)
    n_p: float  # N m of yaw per rad/s of roll rate
    l_beat: float  # N m of roll per unit of differential beat factor (right larger)
    n_beat: float  # N m of yaw per unit of differential beat factor
    l_sweep: float  # N m of roll per rad of differential sweep (left wing back, right forward)
    n_sweep: float  # N m of yaw per rad of differential sweep
    n_beta: float  # N m of yaw per rad of sideslip (air from the right)
    l_beta: float  # N m of roll per rad of sideslip (the dihedral effect)
    n_r: float  # N m of yaw per rad/s of yaw rate
    i_xx: float  # kg m^2, the whole bird's roll inertia about its cg, beat mean
    i_yy: float  # kg m^2, its yaw inertia


def lateral_derivatives(
    scn: Scenario,
    speed: float,
    body_angle: float,
    twist: float = 1.0 * math.pi / 180.0,
    rate: float = 0.2,
    beat: float = 0.05,
    sideslip: float = 2.0 * math.pi / 180.0,
    samples_per_cycle: int = 100,
) -> LateralDerivatives:
    """The lateral control and damping derivatives of ``scn``'s bird at ``speed`` and
    ``body_angle`` (level freestream, its first phase held): the beat-mean loads of a
    differential twist +-``twist``, roll and yaw rates +-``rate``, a differential beat factor
    +-``beat``, a differential sweep +-``twist`` and a sideslip +-``sideslip``, by central
    differences."""
    if speed <= 0 or not math.isfinite(speed):
        raise ValueError(f"tunnel speed must be a positive number of m/s, got {speed}")

    def loads(
        asym: dict[str, float], slip: float = 0.0, p: float = 0.0, r: float = 0.0
    ) -> np.ndarray:
        variant = _held3(scn, asym)
        return _mean_loads(scn, variant, speed, body_angle, samples_per_cycle, slip, p, r)

    def twisted(d: float) -> dict[str, float]:
        return {"twist_left": d, "twist_right": -d}

    def swept(d: float) -> dict[str, float]:
        return {"sweep_left": d, "sweep_right": -d}

    def beaten(d: float) -> dict[str, float]:
        return {"beat_amplitude_right": 1.0 + d, "beat_amplitude_left": 1.0 - d}

    d_t = (loads(twisted(twist)) - loads(twisted(-twist))) / (2.0 * twist)
    d_p = (loads({}, p=rate) - loads({}, p=-rate)) / (2.0 * rate)
    d_r = (loads({}, r=rate) - loads({}, r=-rate)) / (2.0 * rate)
    d_a = (loads(beaten(beat)) - loads(beaten(-beat))) / (2.0 * beat)
    d_s = (loads(swept(twist)) - loads(swept(-twist))) / (2.0 * twist)
    d_b = (loads({}, slip=sideslip) - loads({}, slip=-sideslip)) / (2.0 * sideslip)
    km = K.pack_given(_held3(scn, {}))
    period = 1.0 / scn.beat.frequency
    _, pose, wv = K.wing_table(
        km.p, km.beat, km.stations, km.phases, km.shoulder, 0, period / samples_per_cycle,
        samples_per_cycle - 1,
    )  # fmt: skip
    tensors = np.array(
        [K.inertia_tensor(km.p, km.stations, pose[i], wv[i]) for i in range(pose.shape[0])]
    )
    mx, my = K.F3_MX, K.F3_MY
    return LateralDerivatives(
        float(d_t[mx]), float(d_t[my]), float(d_p[mx]), float(d_p[my]), float(d_a[mx]),
        float(d_a[my]), float(d_s[mx]), float(d_s[my]), float(d_b[my]), float(d_b[mx]), float(d_r[my]),
        float(tensors[:, 0].mean()), float(tensors[:, 1].mean()),
    )  # fmt: skip
