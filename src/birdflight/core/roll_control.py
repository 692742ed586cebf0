"""The bank servo of a 3-D flight (``control.lateral = "bank"``; docs/model.md, "Roll control").

The servo holds a commanded roll angle with the differential twist of the wings, the cleanest
roll input of the 3-D tunnel (the most roll for the least yaw and side force, flapping and
gliding alike).  Its gains are derived from the bird, not tuned: the roll inertia I_xx (the
whole bird's, beat mean), the roll-control derivative L_delta and the roll damping L_p, both
measured in the 3-D tunnel at the scenario's initial speed and body angle
(``tunnel.roll_derivatives``).  Roll is then the second-order loop

    I_xx phi'' = L_delta delta + L_p p,   delta = k_phi (phi_c - phi) - k_p p,

so omega_n^2 = L_delta k_phi / I_xx and 2 zeta omega_n = (L_delta k_p - L_p) / I_xx.  k_phi puts
the twist authority at a reference roll error (a larger error saturates it); k_p brings the
damping up to ``DAMPING`` (none when the wing's own damping already gives more).

The finless bird has no weathercock stability (the tunnel's N_beta > 0: it yaws away from a
sideslip) and no yaw-rate damping of its own (N_r > 0), so a roll servo alone lets the nose
wander: the roll rate's adverse yaw starts a yaw rate nothing stops, and the sideslip's
dihedral roll then outgrows the servo (a spiral).  The yaw damper turns the sideslip beta and
the yaw rate r toward zero with the differential sweep s (one wing back, the other forward:
the yaw input that acts gliding and flapping at any effort, its roll left to the servo): with
beta' = r (the path's own turn left out),

    I_yy beta'' = N_beta beta + N_r beta' + N_s s,   s = -k_beta beta - k_r r,

so omega_y^2 = (N_s k_beta - N_beta) / I_yy and 2 zeta omega_y = (N_s k_r - N_r) / I_yy, k_beta
putting the sweep authority at a reference sideslip.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import kernel as K
from . import kernel_sixdof
from .memo import Recent
from .params import DEG, Phase, Scenario

#: Greatest differential twist the servo commands, per wing (rad).  The 3-D tunnel finds the
#: roll moment linear in the twist within it (L_delta the same to 0.6 % from 0.5 to 4 deg,
#: flapping eagle at 20 m/s), and it keeps each section's angle of attack well clear of the
#: stall at cruise body angles.  A design choice, stated in docs/model.md.
TWIST_AUTHORITY = 4.0 * DEG
#: The roll error at which the twist reaches its authority (rad): the steepest bank the turn
#: loop commands is 30 deg from level, so a roll from wings level to it just saturates.
REFERENCE_ROLL = 30.0 * DEG
#: Greatest differential sweep the yaw damper commands, per wing (rad).  A design choice,
#: stated in docs/model.md: the wing's own beat sweeps its secondaries by more than this.
SWEEP_AUTHORITY = 20.0 * DEG
#: The sideslip at which the sweep reaches its authority (rad).
REFERENCE_SIDESLIP = 5.0 * DEG
#: Damping ratio of the closed roll loop: 0.7, the classical second-order design figure
#: (4.6 % overshoot; Franklin, Powell & Emami-Naeini, Feedback Control, Sect. 3.4).
DAMPING = 0.7


@dataclass(frozen=True)
class RollDesign:
    """The bank servo's derived values and its design figures."""

    speed: float  # m/s, the airspeed of the design
    i_xx: float  # kg m^2
    l_twist: float  # N m / rad
    l_p: float  # N m / (rad/s)
    n_twist: float  # N m / rad, the twist's yaw (adverse: the design ignores it)
    k_phi: float  # 1
    k_p: float  # s
    twist_max: float  # rad
    omega: float  # rad/s, natural frequency of the closed loop
    damping: float  # 1, its damping ratio
    i_yy: float  # kg m^2
    n_sweep: float  # N m per rad of differential sweep (left wing back)
    n_beta: float  # N m / rad
    n_r: float  # N m / (rad/s)
    n_p: float  # N m of yaw per rad/s of roll rate
    k_beta: float  # 1/rad
    k_r: float  # s
    k_pr: float  # s, the roll-yaw interconnect
    sweep_max: float  # rad
    omega_yaw: float  # rad/s, the yaw damper's closed loop
    damping_yaw: float  # 1
    beat_ratio: float  # 1, the beating wing's N_s over the held wing's, less 1
    twist_ratio: float  # 1, the beating wing's L_delta over the held wing's, less 1
    twist_weight: float  # 1, the beat weight of level flight at the design speed
    # The beat's roll rocking per rad of sideslip at the design speed, its first three
    # harmonics over the beat clock (a1, b1, a2, b2, a3, b3 in 1/s; ``rocking``); all 0 for
    # a held first phase, which does not rock.
    rocking: tuple[float, ...]
    rocking_amplitudes: tuple[float, ...]  # 1, at ROCKING_EFFORTS, over the full beat's
    rocking_shares: tuple[float, ...]  # 1, taken out at ROCKING_SPEEDS times the speed

    def step(self, n: int = 4001, t_end: float = 4.0) -> tuple[float, float]:
        """Rise time (10 % to 90 %, s) and overshoot (fraction) of the designed linear loop's
        response to a small bank step (the unsaturated second-order system, exact solution)."""
        w, z = self.omega, self.damping
        times = [t_end * i / (n - 1) for i in range(n)]
        if z < 1.0:
            wd = w * math.sqrt(1.0 - z * z)
            ys = [
                1.0 - math.exp(-z * w * t) * (math.cos(wd * t) + z * w / wd * math.sin(wd * t))
                for t in times
            ]
        else:  # two real poles (or a double one, nudged apart)
            d = max(math.sqrt(z * z - 1.0), 1e-9)
            s1, s2 = -w * (z - d), -w * (z + d)
            ys = [1.0 + (s2 * math.exp(s1 * t) - s1 * math.exp(s2 * t)) / (s1 - s2) for t in times]
        t10 = next(t for t, y in zip(times, ys, strict=True) if y >= 0.1)
        t90 = next(t for t, y in zip(times, ys, strict=True) if y >= 0.9)
        return t90 - t10, max(0.0, max(ys) - 1.0)


_DESIGNS: Recent[RollDesign] = Recent(32)


def _key(scn: Scenario) -> str:
    parts = (scn.bird, scn.wing, scn.aero, scn.beat, scn.atmosphere, scn.phases[0])
    ini = scn.initial
    return "|".join(p.model_dump_json() for p in parts) + f"|{ini.speed}|{ini.body_angle}"


def design(scn: Scenario) -> RollDesign:
    """The bank servo's gains for this bird (cached per bird, beat, air and initial state)."""
    return _DESIGNS.get_or_make(_key(scn), lambda: _design(scn))


def _design(scn: Scenario) -> RollDesign:
    from .tunnel import lateral_derivatives

    v = scn.initial.speed
    d = lateral_derivatives(scn, v, scn.initial.body_angle)
    # Energy control can hold the wing still (effort 0) in any phase: the yaw damper is
    # designed on the weaker of the beating and the held wing's sweep derivatives.
    ph = scn.phases[0]
    held = scn.model_copy(update={"phases": [Phase(start=0.0, mode="glide", pose=ph.pose)]})
    dh = d if ph.mode == "glide" else lateral_derivatives(held, v, scn.initial.body_angle)
    dy = dh if dh.n_sweep < d.n_sweep else d
    beat_ratio = d.n_sweep / dh.n_sweep - 1.0 if dy is dh and ph.mode != "glide" else 0.0
    if d.l_twist <= 0.0:
        raise ValueError(
            f"the bank servo needs differential twist to roll the bird: the tunnel measured "
            f"{d.l_twist:.3g} N m per rad at {v:g} m/s"
        )
    k_phi = TWIST_AUTHORITY / REFERENCE_ROLL
    omega = math.sqrt(d.l_twist * k_phi / d.i_xx)  # omega_n^2 = L_delta k_phi / I_xx
    k_p = max(0.0, (2.0 * DAMPING * omega * d.i_xx + d.l_p) / d.l_twist)
    zeta = (d.l_twist * k_p - d.l_p) / (2.0 * omega * d.i_xx)
    k_beta = SWEEP_AUTHORITY / REFERENCE_SIDESLIP
    wy2 = (dy.n_sweep * k_beta - dy.n_beta) / dy.i_yy  # omega_y^2
    if wy2 <= 0.0:
        raise ValueError(
            f"the yaw damper's sweep cannot hold this bird's sideslip: the tunnel measured "
            f"N_s = {dy.n_sweep:.3g} N m per rad against N_beta = {dy.n_beta:.3g} at {v:g} m/s"
        )
    omega_y = math.sqrt(wy2)
    k_r = max(0.0, (2.0 * DAMPING * omega_y * dy.i_yy + dy.n_r) / dy.n_sweep)
    zeta_y = (dy.n_sweep * k_r - dy.n_r) / (2.0 * omega_y * dy.i_yy)
    k_pr = dy.n_p / dy.n_sweep  # the roll rate's adverse yaw, cancelled
    twist_ratio, twist_weight = _twist_schedule(scn, d.l_twist, dh.l_twist)
    rock: tuple[float, ...] = (0.0,) * (2 * ROCKING_HARMONICS)
    amps: tuple[float, ...] = (0.0,) * len(ROCKING_EFFORTS)
    shares: tuple[float, ...] = (0.0,) * len(ROCKING_SPEEDS)
    if ph.mode != "glide":  # a beating first phase rocks (``rocking``)
        full = _rocking_at(scn, v, 1.0)
        rock = rocking(full)
        amps, shares = rocking_schedule(scn, v, k_beta, k_pr, beat_ratio, full)
    return RollDesign(
        v, d.i_xx, d.l_twist, d.l_p, d.n_twist, k_phi, k_p, TWIST_AUTHORITY, omega, zeta,
        dy.i_yy, dy.n_sweep, dy.n_beta, dy.n_r, dy.n_p, k_beta, k_r, k_pr, SWEEP_AUTHORITY,
        omega_y, zeta_y, beat_ratio, twist_ratio, twist_weight, rock, amps, shares,
    )  # fmt: skip


def _twist_schedule(scn: Scenario, l_beat: float, l_held: float) -> tuple[float, float]:
    """The bank servo's gain schedule (docs/model.md, "Roll control"): the twist's roll
    L_delta(w) = L_held (1 + x w) at beat weight w, with x = L_beat / L_held - 1 from the
    tunnel, and the weight w_ref of level flight at the design speed, where energy control
    cruises.  Above w_ref the kernel scales the gains by L_delta(w_ref) / L_delta(w), so a
    climb at the full beat banks as fast as the cruise does.  (0, 1) when nothing moves the
    weight (a held first phase, or no energy control: the bird beats at 1 throughout), and
    for the sweep model, whose 3-D flights the faster bank made worse (docs/model.md)."""
    ph = scn.phases[0]
    c = scn.control
    if ph.mode == "glide" or c.search != "energy" or c.model != "moment" or l_held <= 0.0:
        return 0.0, 1.0
    from .energy import trim_table

    level = trim_table(scn).level(scn.initial.speed)
    if level is None:  # no level flight at the design speed: no cruise weight to hold
        return 0.0, 1.0
    return l_beat / l_held - 1.0, level[1]


def complete(scn: Scenario, km: K.KernelModel) -> None:
    """Switch on the bank servo in a ``km`` packed by ``kernel.pack_given`` with its derived
    gains and the scenario's bank command; ``packing.pack`` calls it."""
    d = design(scn)
    # 2: course control or circling, whose yaw damper follows the turn's own yaw rate
    # (kernel_sixdof).
    km.p[K.P_ROLL_LOOP] = 2.0 if scn.control.lateral in ("course", "circle") else 1.0
    km.p[K.P_BANK] = scn.control.bank_angle
    km.p[K.P_K_PHI], km.p[K.P_K_ROLLRATE], km.p[K.P_DT_MAX] = d.k_phi, d.k_p, d.twist_max
    km.p[K.P_K_BETA], km.p[K.P_K_YAWRATE], km.p[K.P_DZ_MAX] = d.k_beta, d.k_r, d.sweep_max
    km.p[K.P_K_ROLLYAW], km.p[K.P_YAW_SCHED] = d.k_pr, d.beat_ratio
    km.p[K.P_ROCK_V] = d.speed if any(d.rocking) else 0.0
    km.p[K.P_ROCK_A1 : K.P_ROCK_B3 + 1] = d.rocking
    km.p[K.P_ROCK_E2], km.p[K.P_ROCK_E4], km.p[K.P_ROCK_E7] = d.rocking_amplitudes
    km.p[K.P_ROCK_S1], km.p[K.P_ROCK_S2] = d.rocking_shares
    km.p[K.P_ROLL_SCHED], km.p[K.P_ROLL_WREF] = d.twist_ratio, d.twist_weight


@dataclass(frozen=True)
class BeatRocking:
    """The beat's roll rocking in a sideslip and the beat-mean yaw it rectifies, per rad of
    sideslip, at one airspeed and the full beat (``beat_rocking``)."""

    speed: float  # m/s
    rocking: float  # rad/s rms of roll rate per rad of sideslip
    sweep: float  # rad rms of the damper's roll-rate term's sweep per rad of sideslip
    n_beta: float  # N m/rad, the bird's beat-mean N_beta
    stiffness: float  # N m/rad, the damper's beat-mean N_s k_beta (scheduled to the beat)
    own: float  # N m/rad, mean(N_p(t) p(t)): the rocking's own adverse yaw (< 0: restoring)
    term: float  # N m/rad, mean(N_s(t) s(t)) of the roll-rate term's sweep (> 0: diverging)

    @property
    def net(self) -> float:
        """The sideslip's beat-mean yaw stiffness, rectified parts in (N m/rad; > 0: it
        diverges)."""
        return self.n_beta - self.stiffness + self.own + self.term


#: Samples a wingbeat of ``beat_rocking``'s periodic solution.
ROCKING_SAMPLES = 100


def beat_rocking(scn: Scenario, speed: float, k_pr_share: float = 1.0) -> BeatRocking:
    """The beat's roll rocking in a sideslip and the yaw it rectifies, for ``scn``'s bird held
    in the 3-D tunnel at ``speed``, its body angle and first phase (the beating wing), with
    the yaw damper's gains as designed (``design``), scheduled to the full beat, its
    roll-rate term times ``k_pr_share`` (docs/model.md, "Why the full beat lets the sideslip
    stand").

    Over a wingbeat the sideslip's roll moment L_beta(t) swings far about its mean, so in a
    sideslip beta the bird rocks in roll: the periodic solution of I_xx p' = L_p p +
    (L_beta(t) - mean) beta (Fourier series; L_p and I_xx beat means).  The rocking's adverse
    yaw averages to mean(N_p(t) p(t)); the damper's sweep s(t) = -k_pr p(t), in step with the
    beat, to mean(N_s(t) s(t)), the sweep's yaw N_s(t) swinging with the beat too.  A
    quasi-linear estimate: the sweep's own periodic roll and the authority's clamp are left
    out."""
    d = design(scn)
    return _beat_rocking(scn, speed, d.k_beta, d.k_pr, d.beat_ratio, k_pr_share)


def _beat_rocking(
    scn: Scenario, speed: float, k_beta: float, k_pr: float, beat_ratio: float, share: float
) -> BeatRocking:
    """``beat_rocking`` with the damper's gains given (the design's own, while it is made)."""
    sc = 1.0 / (1.0 + beat_ratio)
    loads = _beat_loads(scn, speed)
    sw = 1.0 * DEG
    d_b, d_p = _slip_and_rate(loads)
    n_s = (
        loads({"sweep_left": sw, "sweep_right": -sw})
        - loads({"sweep_left": -sw, "sweep_right": sw})
    )[:, K.F3_MY] / (2.0 * sw)
    p_t = _rocking_rate(scn, d_b[:, K.F3_MX], float(d_p[:, K.F3_MX].mean()))
    s_t = -share * sc * k_pr * p_t
    return BeatRocking(
        speed,
        float(np.sqrt(np.mean(p_t**2))),
        float(np.sqrt(np.mean(s_t**2))),
        float(d_b[:, K.F3_MY].mean()),
        float(n_s.mean()) * sc * k_beta,
        float(np.mean(d_p[:, K.F3_MY] * p_t)),
        float(np.mean(n_s * s_t)),
    )


#: Harmonics of the beat kept in the rocking the yaw damper takes off (``rocking``).
ROCKING_HARMONICS = 3


def _beat_loads(scn: Scenario, speed: float, effort: float = 1.0) -> Callable[..., np.ndarray]:
    """The body-frame loads (``kernel.N_F3``) of ``scn``'s bird held in the 3-D tunnel at
    ``speed``, its body angle and first phase, at ROCKING_SAMPLES instants over one wingbeat,
    beating at ``effort`` (energy control's share of the full beat): a function of the wing
    offsets ``asym``, the sideslip and the roll rate."""
    from .kernel_sixdof import initial_state6
    from .tunnel import _held3

    n = ROCKING_SAMPLES
    body = scn.initial.body_angle
    times = np.arange(n) / (n * scn.beat.frequency)

    def loads(asym: dict[str, float], slip: float = 0.0, p: float = 0.0) -> np.ndarray:
        km = K.pack_given(_held3(scn, asym))
        if effort != 1.0:
            km.p[K.P_EFFORT] = 1.0  # the held wing beats at the state's effort
        st = initial_state6(
            1, (scn.initial.position[0], scn.initial.position[1], 0.0), speed, 0.0, body,
            0.0, 0.0, slip, scn.beat.sweep_secondaries_init, n,
        )  # fmt: skip
        st[:, K.S3_P] = p
        st[:, K.S_EFF] = effort
        out = np.zeros((n, K.N_F3))
        K.evaluate6(*km, st, times, np.full(n, body), out)
        return out

    return loads


def _slip_and_rate(loads: Callable[..., np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The loads' derivatives over the beat (``_beat_loads``) per rad of sideslip and per
    rad/s of roll rate, by central differences of 2 deg and 0.2 rad/s."""
    b, rate = 2.0 * DEG, 0.2
    d_b = (loads({}, slip=b) - loads({}, slip=-b)) / (2.0 * b)
    d_p = (loads({}, p=rate) - loads({}, p=-rate)) / (2.0 * rate)
    return d_b, d_p


def _rocking_rate(scn: Scenario, l_beta: np.ndarray, l_p: float) -> np.ndarray:
    """The periodic roll rate (rad/s per rad of sideslip) of I_xx p' = L_p p + (L_beta(t) -
    its mean) beta over one wingbeat (Fourier series), ``l_beta`` sampled at ROCKING_SAMPLES
    instants of it, I_xx the beat mean of the bird's roll inertia."""
    from .tunnel import _held3

    n = l_beta.size
    km = K.pack_given(_held3(scn, {}))
    _, pose, wv = K.wing_table(
        km.p, km.beat, km.stations, km.phases, km.shoulder, 0, 1.0 / (n * scn.beat.frequency),
        n - 1,
    )  # fmt: skip
    i_xx = float(
        np.mean([K.inertia_tensor(km.p, km.stations, pose[i], wv[i])[0] for i in range(n)])
    )
    spec = np.fft.rfft(l_beta - l_beta.mean())
    omega = 2.0 * math.pi * scn.beat.frequency * np.arange(spec.size)
    resp = np.zeros_like(spec)
    resp[1:] = spec[1:] / (1j * omega[1:] * i_xx - l_p)
    return np.fft.irfft(resp, n=n)


def rocking(p_t: np.ndarray) -> tuple[float, ...]:
    """The beat's roll rocking in a sideslip, per rad of it (``_rocking_at``, the periodic roll
    rate of ``beat_rocking`` sampled over one beat from the downstroke's start): its first
    ROCKING_HARMONICS harmonics over the beat clock, (a1, b1, a2, b2, ...) with
    p(T) = sum a_k cos(2 pi k T / P) + b_k sin(2 pi k T / P) (docs/model.md, "The rocking
    taken out from the wing's own phase").

    The yaw damper's roll-rate term is there to cancel the adverse yaw of the roll rate the
    bank servo commands; the beat's rocking is not that, and its sweep in step with the beat
    rectifies into a yaw away from the wind.  The kernel takes a share of this rocking
    (``rocking_schedule``), scaled to the sideslip, the flap weight and (airspeed / speed)^2,
    off the roll rate the term reads (``kernel_sixdof.beat_rocking_rate``)."""
    phase = 2.0 * math.pi * np.arange(p_t.size) / p_t.size
    out: list[float] = []
    for k in range(1, ROCKING_HARMONICS + 1):
        out += [2.0 * float(np.mean(p_t * np.cos(k * phase)))]
        out += [2.0 * float(np.mean(p_t * np.sin(k * phase)))]
    return tuple(out)


def _rocking_at(scn: Scenario, speed: float, effort: float) -> np.ndarray:
    """The beat's periodic roll rate per rad of sideslip at ``speed`` and ``effort``
    (``_rocking_rate`` over ROCKING_SAMPLES instants of a wingbeat)."""
    d_b, d_p = _slip_and_rate(_beat_loads(scn, speed, effort))
    return _rocking_rate(scn, d_b[:, K.F3_MX], float(d_p[:, K.F3_MX].mean()))


#: The efforts at which the rocking's amplitude is measured against the full beat's
#: (``rocking_schedule``), and the speeds, as multiples of the design speed, at which the
#: share of it taken out is set: the kernel's knots, which interpolate them.
ROCKING_EFFORTS = kernel_sixdof.ROCKING_EFFORTS
ROCKING_SPEEDS = kernel_sixdof.ROCKING_SPEEDS


def rocking_schedule(
    scn: Scenario,
    speed: float,
    k_beta: float,
    k_pr: float,
    beat_ratio: float,
    full: np.ndarray,
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """How much of the rocking the yaw damper's roll-rate term is not to read: the rocking's
    rms amplitude at each of ROCKING_EFFORTS over the full beat's (``full``: ``_rocking_at``
    the design speed and the full beat; the damper scales that waveform by it, interpolated
    in the flap weight), and at each of ROCKING_SPEEDS times the design ``speed`` the share
    taken out.

    The share holds the sideslip's net beat-mean yaw stiffness (``BeatRocking.net``) at the
    design speed's value: with the share sigma taken out, the rectified term is (1 - sigma)
    of its whole, so sigma = (net(V) - net(V_design)) / term(V), within 0 and 1.  At the
    design speed none is taken out, and the damper is the one designed (there the rocking's
    reply helps the turns: docs/model.md, "The rocking taken out from the wing's own
    phase"); above it, as much as the rectified yaw has grown."""
    rms = float(np.sqrt(np.mean(full**2)))
    amps = tuple(
        float(np.sqrt(np.mean(_rocking_at(scn, speed, e) ** 2))) / rms for e in ROCKING_EFFORTS
    )
    net0 = _beat_rocking(scn, speed, k_beta, k_pr, beat_ratio, 1.0).net
    shares = []
    for f in ROCKING_SPEEDS:
        r = _beat_rocking(scn, f * speed, k_beta, k_pr, beat_ratio, 1.0)
        shares.append(min(max((r.net - net0) / r.term, 0.0), 1.0) if r.term > 0.0 else 0.0)
    return amps, tuple(shares)
