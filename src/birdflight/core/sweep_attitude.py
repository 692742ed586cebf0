"""The sweep model's values derived from the bird (docs/model.md, "Sweep model under energy
control"): L of Eq. 14 when the scenario does not give it, and under energy control the
attitude loop that turns the controller's body-angle set-point into the sweep of the
secondaries.

The loop is a cascade.  Inside, in the kernel every step (``kernel.derivatives``), the sweep
command is

    zeta_cmd = zeta_ff + K_q theta'

within the sweep's stops, followed by a fast servo: the body rate fed to the sweep damps the
body's pitch oscillation (the beat-mean pitch mode of the flapping bird lies near the beat
frequency and is lightly damped, so the beat rocks the body); below the sweep's reversal angle
of attack (``TrimSweeps.alpha_reverse``: the wing pushes down, and sweeping it back pitches the
nose up) the command is the back stop instead.  Outside, once a control cycle
(``AttitudeLoop``), the trim sweep zeta_ff is read from the bird's trim-sweep table at the
commanded angle of attack, speed and effort (feedforward) and corrected by the integral of the
beat-mean body-angle error, which does not wind up while the command rests on a limit; the
set-point it is given moves no faster than ``SweepDesign.setpoint_rate`` (``limit``).  The gains come from the beat-mean pitch model

    I theta'' = M_zeta zeta + M_alpha alpha + M_q theta'

whose derivatives are measured from the flight kernel itself at the bird's cruise: its
beat-mean pitching moment (about the point Eq. 14 shifts the cg to) over sweep, angle of
attack and pitch rate, like the trim table's forces (``energy.trim_table``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import kernel as K
from .energy import EnergyControl, TrimTable, UnflyableError
from .memo import Recent
from .params import Scenario
from .turning import effort_cap, top_speed

#: Samples of one wingbeat for each beat mean (as the trim table).
BEAT_SAMPLES = 24
#: Finite-difference steps of the derivatives: sweep and angle of attack (rad), pitch rate
#: (rad/s).  Central differences; the beat-mean moment is smooth over these.
D_ZETA, D_ALPHA, D_RATE = math.radians(3.0), math.radians(2.0), 0.2
#: The sweep servo's natural frequency over the pitch mode's: three times, so its lag at the
#: pitch mode stays below about 30 deg (standard practice puts an inner loop 3-5 times faster
#: than the loop it serves; docs/model.md).
SERVO_RATIO = 3.0
#: Half-width (rad) of the angles of attack about the trim where the design asks for static
#: stability (``_design``).
STABLE_WINDOW = math.radians(12.0)


class SweepDesignError(UnflyableError):
    """The sweep model's values cannot be derived for this bird; the message says why (an
    ``UnflyableError``: refused before the flight, as energy control refuses a bird)."""


@dataclass(frozen=True)
class SweepDesign:
    """The design point, the measured pitch derivatives and what follows from them (SI)."""

    speed: float  # m/s, the cruise of energy control
    alpha: float  # rad, the angle of attack carrying the weight there
    effort: float  # the level-flight effort under energy control, else 1 (the full beat)
    cg_shift: float  # m, L of Eq. 14 (the scenario's, or derived)
    cg_shift_derived: bool
    trim_sweep: float  # rad, the controlled sweep with zero beat-mean moment at the point
    inertia: float  # kg m^2, beat mean
    m_sweep: float  # N m/rad, dM/dzeta_c
    m_alpha: float  # N m/rad, dM/dalpha
    m_rate: float  # N m s/rad, dM/dq
    omega: float  # rad/s, the open-loop beat-mean pitch mode sqrt(-M_alpha / I)
    damping: float  # the damping ratio the rate feedback gives it
    k_q: float  # s, sweep per body rate
    servo_omega: float  # rad/s, the sweep servo's natural frequency (damping 0.7)
    trim_gain: float  # d alpha_trim / d zeta = -M_zeta / M_alpha (negative)
    integral_time: float  # s, the trim sweep's integral time constant
    setpoint_rate: float  # rad/s, the fastest the loop's body-angle set-point may change
    poles: tuple[complex, ...]  # the inner loop's four poles on the beat-mean model
    limits: tuple[float, float]  # rad, the sweep's stops under energy control


def _packed(scn: Scenario, shift: float | None) -> K.KernelModel:
    """The scenario packed with its own values; with ``shift`` (m) Eq. 14 held at that shift
    at every speed (E = F = L = shift), else the scenario's Eq. 14."""
    km = K.pack_given(scn)
    p = km.p.copy()
    if shift is not None:
        p[K.P_E], p[K.P_F], p[K.P_L] = shift, shift, shift
    p[K.P_EFFORT] = 1.0  # the effort state is read: the design point's effort
    if scn.control.search == "energy":
        p[K.P_SATT] = 1.0  # the shift whatever the effort; the loop's gains do not matter here
        p[K.P_SV0] = 1.0
    p[K.P_EOMEGA] = 3.36 * scn.beat.frequency
    return km._replace(p=p)


def _means(km: K.KernelModel, scn: Scenario, rows: Sequence[tuple[float, ...]]) -> np.ndarray:
    """Beat-mean (moment N m, normal force N, inertia kg m^2) of each held state (speed,
    angle of attack, sweep, effort, pitch rate) in level air, at the start's height."""
    n = len(rows)
    st = np.zeros((n, K.N_STATE))
    st[:, K.S_Y] = round(scn.initial.position[1], -2)
    for b, (v, a, z, e, q) in enumerate(rows):
        st[b, K.S_VX] = scn.initial.heading * v
        st[b, K.S_TH] = a  # level freestream: the body angle is the angle of attack
        st[b, K.S_ZC], st[b, K.S_EFF], st[b, K.S_DTH] = z, e, q
    ns = BEAT_SAMPLES
    out = np.zeros((n, ns, K.N_DIAG))
    period = 1.0 / scn.beat.frequency
    K.march_held(*km, st, st[:, K.S_TH].copy(), period / ns, 2 * ns, out)
    return np.stack(
        [out[:, :, c].mean(axis=1) for c in (K.D_MOMENT, K.D_NORMAL, K.D_INERTIA)], axis=1
    )


def pitch_derivatives(
    km: K.KernelModel, scn: Scenario, v: float, alpha: float, zeta: float, effort: float
) -> tuple[float, float, float, float]:
    """Beat-mean dM/dzeta, dM/dalpha (N m/rad), dM/dq (N m s/rad) and the beat-mean pitch
    inertia (kg m^2) of the held bird at speed ``v``, angle of attack ``alpha``, controlled
    sweep ``zeta`` and ``effort`` (central differences)."""
    rows = [
        (v, alpha, zeta + D_ZETA, effort, 0.0),
        (v, alpha, zeta - D_ZETA, effort, 0.0),
        (v, alpha + D_ALPHA, zeta, effort, 0.0),
        (v, alpha - D_ALPHA, zeta, effort, 0.0),
        (v, alpha, zeta, effort, D_RATE),
        (v, alpha, zeta, effort, -D_RATE),
        (v, alpha, zeta, effort, 0.0),
    ]
    r = _means(km, scn, rows)
    m_z = (r[0, 0] - r[1, 0]) / (2 * D_ZETA)
    m_a = (r[2, 0] - r[3, 0]) / (2 * D_ALPHA)
    m_q = (r[4, 0] - r[5, 0]) / (2 * D_RATE)
    return float(m_z), float(m_a), float(m_q), float(r[6, 2])


_DESIGNS: Recent[SweepDesign] = Recent(32)


def _key(scn: Scenario) -> str:
    parts = (scn.bird, scn.wing, scn.aero, scn.beat, scn.atmosphere, scn.phases[0], scn.control)
    h = round(scn.initial.position[1], -2)
    return "|".join(p.model_dump_json() for p in parts) + f"|{h}|{scn.initial.heading}"


def design(scn: Scenario) -> SweepDesign:
    """The sweep model's derived values for this bird (cached per bird, beat, air and control)."""
    return _DESIGNS.get_or_make(_key(scn), lambda: _design(scn))


def _design(scn: Scenario) -> SweepDesign:
    c = scn.control
    energy = c.search == "energy"
    try:
        ec = EnergyControl(scn)
    except UnflyableError as err:
        raise SweepDesignError(
            f"the sweep model's cg shift and gains come from the bird's cruise, and {err}"
        ) from None
    tab = ec.table
    v = ec.cruise
    if energy:
        level = tab.level(v)
        assert level is not None  # EnergyControl checked that the cruise holds level flight
        alpha, effort = level[0], level[1]
    else:  # the closest and line searches beat the full beat throughout
        alpha, effort = float(tab.forces(v, tab.weight)[0][-1]), 1.0
    z0 = scn.beat.sweep_secondaries_init
    if c.cg_shift_limit is None:
        # L: the shift that trims the beating wing at its own initial sweep (the moment is
        # affine in the reference point: two evaluations give its zero).
        test = 0.1 * scn.wing.semispan_secondaries
        m0, m1 = (
            _means(_packed(scn, k), scn, [(v, alpha, z0, effort, 0.0)])[0, 0] for k in (0.0, test)
        )
        if m1 == m0:
            raise SweepDesignError("the beat-mean moment does not change with the cg shift")
        shift = -m0 * test / (m1 - m0)
        if not -2.0 <= shift <= 2.0:
            raise SweepDesignError(
                f"the cg shift that trims this bird at its initial sweep would be {shift:.3g} m, "
                "outside -2 to 2 m; give control.cg_shift_limit"
            )
        derived = True
    else:
        shift, derived = c.cg_shift_limit, False
    km = _packed(scn, None)
    km.p[K.P_L] = shift
    lo, hi = c.sweep_limits if c.sweep_limits is not None else default_limits(scn)
    # The trim sweep at the design point: the zero of the beat-mean moment over the stops.
    grid = np.linspace(lo, hi, 11)
    mg = _means(km, scn, [(v, alpha, z, effort, 0.0) for z in grid])[:, 0]
    trim = z0
    for i in range(len(grid) - 1):
        if mg[i] == 0.0 or mg[i] * mg[i + 1] < 0.0:
            trim = float(grid[i] - mg[i] * (grid[i + 1] - grid[i]) / (mg[i + 1] - mg[i]))
            break
    m_z, m_a, m_q, inertia = pitch_derivatives(km, scn, v, alpha, trim, effort)
    if m_z >= 0.0:
        raise SweepDesignError(
            f"sweeping the secondaries back does not pitch this bird nose-down at its cruise "
            f"({v:.3g} m/s): dM/dzeta = {m_z:.3g} N m/rad, so the sweep cannot steer its body"
        )
    if m_a >= 0.0:
        raise SweepDesignError(
            f"this bird's beat-mean pitch is statically unstable at its cruise ({v:.3g} m/s): "
            f"dM/dalpha = {m_a:.3g} N m/rad; the sweep model needs a tail ([bird.tail]) or a "
            "larger cg shift (control.cg_shift_limit)"
        )
    # Static stability where the flight takes the body: the beat rocks it by up to about
    # STABLE_WINDOW about its trim (measured: +-5-15 deg on the eagle), at any effort.
    rows = [
        (v, alpha + da, trim, e, 0.0)
        for da in (-STABLE_WINDOW, STABLE_WINDOW)
        for e in (0.0, effort, 1.0)
        for da in (da - D_ALPHA, da + D_ALPHA)
    ]
    mm = _means(km, scn, rows)[:, 0].reshape(-1, 2)
    slopes = (mm[:, 1] - mm[:, 0]) / (2 * D_ALPHA)
    if (slopes >= 0.0).any():
        worst = float(slopes.max())
        raise SweepDesignError(
            f"this bird's beat-mean pitch is statically unstable within "
            f"{math.degrees(STABLE_WINDOW):.0f} deg of its trim angle of attack at its cruise "
            f"({v:.3g} m/s; dM/dalpha up to {worst:.3g} N m/rad): the beat would rock it over; "
            "the sweep model needs a tail there ([bird.tail] enabled = true) or another cg "
            "shift (control.cg_shift_limit)"
        )
    omega = math.sqrt(-m_a / inertia)  # the beat-mean pitch mode, open loop
    zeta = K.SERVO_DAMPING
    # Rate feedback: the closed loop I s^2 + (-M_q - M_zeta K_q) s - M_alpha has damping zeta.
    k_q = (2.0 * zeta * omega * inertia + m_q) / -m_z
    omega_f = SERVO_RATIO * omega
    poly = np.polymul([inertia, -m_q, -m_a], [1.0, 2.0 * zeta * omega_f, omega_f**2])
    poly[-2] -= m_z * omega_f**2 * k_q
    poles = tuple(complex(r) for r in np.roots(poly))
    if max(p.real for p in poles) >= 0.0:
        raise SweepDesignError(
            f"no stable rate loop for this bird (dM/dzeta {m_z:.3g}, dM/dalpha {m_a:.3g} N m/rad, "
            f"dM/dq {m_q:.3g} N m s/rad, I {inertia:.3g} kg m^2)"
        )
    period = 1.0 / scn.beat.frequency
    delay = 0.5 * period + 0.125 * period  # the beat mean's half beat and half a cycle
    integral_time = 6.0 * delay / math.pi
    return SweepDesign(
        speed=v,
        alpha=alpha,
        effort=effort,
        cg_shift=float(shift),
        cg_shift_derived=derived,
        trim_sweep=trim,
        inertia=inertia,
        m_sweep=float(m_z),
        m_alpha=float(m_a),
        m_rate=float(m_q),
        omega=omega,
        damping=zeta,
        k_q=float(k_q),
        servo_omega=omega_f,
        trim_gain=float(-m_z / m_a),
        integral_time=integral_time,
        # A type-1 loop follows a ramp of rate r one integral time behind (error r tau_I); the
        # set-point moves no faster than keeps that error within STABLE_WINDOW, the angle
        # about the trim within which the design demands static stability.
        setpoint_rate=STABLE_WINDOW / integral_time,
        poles=poles,
        limits=(float(lo), float(hi)),
    )


def default_limits(scn: Scenario) -> tuple[float, float]:
    """The sweep's stops when the scenario gives none: the range the beat itself sweeps the
    secondaries through, zeta_si -+ A_zeta_s (rad)."""
    z0, a = scn.beat.sweep_secondaries_init, scn.beat.sweep_amplitude_secondaries
    return z0 - a, z0 + a


def complete(scn: Scenario, km: K.KernelModel) -> None:
    """Fill in the sweep model's derived values in a ``km`` packed with the scenario's own
    (``kernel.pack_given``); ``packing.pack`` calls it."""
    c = scn.control
    energy = c.search == "energy"
    if c.cg_shift_limit is not None and not energy:
        return  # the paper's sweep model with the scenario's own values: nothing to derive
    d = design(scn)
    km.p[K.P_L] = d.cg_shift
    if energy:
        km.p[K.P_SATT] = 1.0
        km.p[K.P_KPS] = d.servo_omega**2
        km.p[K.P_KDS] = 2.0 * d.damping * d.servo_omega
        km.p[K.P_KQ] = d.k_q
        km.p[K.P_SV0] = d.speed
        km.p[K.P_ZCLO] = trim_sweeps(scn, d).command_low
        km.p[K.P_AREV] = -0.5 * math.pi  # no reversal guard until the loop's first command
        km.p[K.P_ZFF] = d.trim_sweep
        km.p[K.P_ZLIM] = 1.0
        km.p[K.P_ZLO], km.p[K.P_ZHI] = d.limits


#: Grid of the trim-sweep table: speeds as multiples of the cruise, angles of attack (rad),
#: efforts (those of the trim table) and controlled sweeps (fractions of the stops' range).
TRIM_SPEEDS = np.array([0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.9])
TRIM_ALPHAS = np.radians(np.arange(-12.0, 42.1, 4.0))
TRIM_SWEEPS = np.linspace(0.0, 1.0, 11)
#: Angles of attack (rad) below the table's where the sweep's reversal is sought.
REVERSE_ALPHAS = np.radians(np.arange(-32.0, -12.0, 4.0))


def _interpolate(table: np.ndarray, axes: Sequence[tuple[np.ndarray, float]]) -> float:
    """Multilinear interpolation of ``table`` at one point, its leading axes in order, each
    given as (grid, value) and clamped to the grid."""
    out = table
    for grid, x in axes:
        x = min(max(x, grid[0]), grid[-1])
        i = min(max(int(np.searchsorted(grid, x)) - 1, 0), len(grid) - 2)
        u = (x - grid[i]) / (grid[i + 1] - grid[i])
        out = (1 - u) * out[i] + u * out[i + 1]
    return float(out)


@dataclass(frozen=True)
class TrimSweeps:
    """The controlled sweep that zeroes the beat-mean pitching moment over (speed, angle of
    attack, effort), from the kernel (``march_held``); where no sweep within the stops trims
    the bird, the stop nearer to it."""

    speeds: np.ndarray
    alphas: np.ndarray
    efforts: np.ndarray
    sweep: np.ndarray  # (nv, na, ne) rad
    #: The least sweep (rad) from which on, up to the back stop, sweeping further back turns
    #: the nose down in every cell of the table: below it the sweep can lose its authority or
    #: reverse, so the attitude loop commands no less.
    command_low: float
    #: (nv, ne) rad: the reversal angle of attack at each speed and effort: below it, sweeping
    #: from the command range's front end to the back stop turns the nose up (the sweep's
    #: moment has changed sign with the wing's lift); -pi/2 where even the least angle sought
    #: (REVERSE_ALPHAS) is not reversed.
    alpha_rev: np.ndarray

    def alpha_reverse(self, v: float, effort: float) -> float:
        """The reversal angle of attack (rad) at airspeed ``v`` and ``effort`` (bilinear,
        clamped to the grid)."""
        return _interpolate(self.alpha_rev, ((self.speeds, v), (self.efforts, effort)))

    def at(self, v: float, alpha: float, effort: float) -> float:
        """Trilinear interpolation, clamped to the grid."""
        axes = ((self.speeds, v), (self.alphas, alpha), (self.efforts, effort))
        return _interpolate(self.sweep, axes)


def trim_sweeps(scn: Scenario, d: SweepDesign) -> TrimSweeps:
    """The bird's trim-sweep table about the design's moment reference (cached with it)."""
    from .energy import EFFORTS

    key = _key(scn)
    if key in _TRIMS:
        return _TRIMS[key]
    km = _packed(scn, None)
    km.p[K.P_L] = d.cg_shift
    lo, hi = d.limits
    speeds = TRIM_SPEEDS * d.speed
    sweeps = lo + TRIM_SWEEPS * (hi - lo)
    grid = np.stack(np.meshgrid(speeds, TRIM_ALPHAS, EFFORTS, sweeps, indexing="ij"), axis=-1)
    flat = grid.reshape(-1, 4)
    rows = [(v, a, z, e, 0.0) for v, a, e, z in flat]
    means = _means(km, scn, rows)
    m = means[:, 0].reshape(grid.shape[:-1])  # (nv, na, ne, nz)
    normal = means[:, 1].reshape(grid.shape[:-1])
    out = np.empty(m.shape[:-1])
    for idx in np.ndindex(out.shape):
        mz = m[idx]
        z = sweeps[0] if mz[0] < 0.0 else sweeps[-1]  # nose-down everywhere: the front stop
        for i in range(len(sweeps) - 1):
            if mz[i] >= 0.0 > mz[i + 1]:  # the first stable crossing from the front
                z = sweeps[i] + mz[i] * (sweeps[i + 1] - sweeps[i]) / (mz[i] - mz[i + 1])
                break
        out[idx] = z
    # Below the least angle of attack it trims, the bird wants the sweep further back, never
    # forward: the trim sweep is made non-increasing in the angle of attack (the largest of it
    # and the trims at every larger angle), so the feedforward never turns the nose up when
    # the body is to come down.
    out = np.maximum.accumulate(out[:, ::-1, :], axis=1)[:, ::-1, :]
    # Where the wing carries at least half the weight (a push-over to half a g, no less),
    # sweeping back moves its lift aft: the sign of control the loop relies on.
    lifting = normal >= 0.5 * scn.bird.mass * scn.atmosphere.gravity
    lifting = lifting[..., 1:] & lifting[..., :-1]
    falls: np.ndarray = np.asarray(((np.diff(m, axis=-1) < 0.0) | ~lifting).all(axis=(0, 1, 2)))
    first = len(falls)
    while first > 0 and falls[first - 1]:
        first -= 1
    if first == len(falls):
        raise SweepDesignError(
            f"the sweep cannot steer this bird: even just below its back stop "
            f"({math.degrees(hi):.3g} deg) sweeping further back does not turn its nose down at "
            "every speed, angle of attack and effort where its wing carries half its weight; "
            "try another cg shift (control.cg_shift_limit) or other sweep stops "
            "(control.sweep_limits_deg)"
        )
    command_low = float(sweeps[first])
    out = np.maximum(out, command_low)
    # The reversal angle: where the wing's lift falls to zero and below, sweeping it back moves
    # less lift, then a down-load, aft, so the sweep's moment weakens and changes sign (the
    # eagle at 20 m/s, half effort: sweeping from 5 to 40 deg turns the nose down by 16 N m at
    # alpha 0 and up by 20 N m at -20 deg).  From the least angle up, the first zero of
    # M(back stop) - M(front end of the command range), linear between the grid's angles.
    # The table's angles do not reach the reversal at high effort: REVERSE_ALPHAS below them,
    # at the two sweeps only.
    ends = (sweeps[first], sweeps[-1])
    extra = [
        (v, a, z, e, 0.0) for v in speeds for a in REVERSE_ALPHAS for e in EFFORTS for z in ends
    ]
    mx = _means(km, scn, extra)[:, 0].reshape(len(speeds), len(REVERSE_ALPHAS), len(EFFORTS), 2)
    alphas = np.concatenate([REVERSE_ALPHAS, TRIM_ALPHAS])
    # (nv, na, ne): < 0 the normal sign, > 0 reversed
    gain = np.concatenate([mx[..., 1] - mx[..., 0], m[..., -1] - m[..., first]], axis=1)
    alpha_rev = np.full((len(speeds), len(EFFORTS)), -0.5 * math.pi)
    for iv, ie in np.ndindex(alpha_rev.shape):
        g = gain[iv, :, ie]
        if g[0] <= 0.0:
            continue
        for ia in range(len(g) - 1):
            if g[ia] > 0.0 >= g[ia + 1]:
                a0, a1 = alphas[ia], alphas[ia + 1]
                alpha_rev[iv, ie] = a0 + g[ia] * (a1 - a0) / (g[ia] - g[ia + 1])
                break
    if len(_TRIMS) >= 32:
        _TRIMS.pop(next(iter(_TRIMS)))
    _TRIMS[key] = TrimSweeps(
        speeds, TRIM_ALPHAS.copy(), EFFORTS.copy(), out, command_low, alpha_rev
    )
    return _TRIMS[key]


_TRIMS: dict[str, TrimSweeps] = {}


class AttitudeLoop:
    """The outer part of the cascade: the trim sweep zeta_ff each control cycle: the table's
    trim sweep for the commanded angle of attack (the body-angle set-point less the path
    angle), speed and effort (feedforward), plus the integral of the beat-mean body-angle
    error (time constant ``SweepDesign.integral_time``), within the stops."""

    def __init__(self, scn: Scenario, dt: float) -> None:
        self.d = d = design(scn)
        self.table = trim_sweeps(scn, d)
        self.integral = 0.0
        self.window = max(1, int(round(1.0 / (scn.beat.frequency * dt))))  # one beat of steps
        self.theta: list[float] = []
        self.setpoint: list[float] = []
        #: The reversal angle of attack (rad) at the last command's speed and effort, for the
        #: kernel's guard (P_AREV).
        self.reverse = -0.5 * math.pi
        self._last: tuple[float, float] | None = None  # (time s, set-point rad) last applied

    def limit(self, setpoint: float, t: float) -> float:
        """The body-angle set-point (rad) the loop flies from time ``t`` (s) on: ``setpoint``,
        moved from the last one applied no faster than ``SweepDesign.setpoint_rate``."""
        if self._last is not None:
            t0, last = self._last
            step = self.d.setpoint_rate * max(t - t0, 0.0)
            setpoint = min(max(setpoint, last - step), last + step)
        self._last = (t, setpoint)
        return setpoint

    def record(self, theta: np.ndarray, setpoint: float) -> None:
        """The body angles (rad) of the steps just flown under ``setpoint``."""
        self.theta.extend(float(x) for x in theta)
        self.setpoint.extend([setpoint] * len(theta))
        del self.theta[: -self.window], self.setpoint[: -self.window]

    def command(
        self, setpoint: float, speed: float, gamma: float, effort: float, cycle: float
    ) -> float:
        """The trim sweep (rad) for the next ``cycle`` s under body-angle ``setpoint`` (rad),
        at airspeed ``speed``, air-path angle ``gamma`` and commanded ``effort``."""
        d = self.d
        lo, hi = d.limits
        self.reverse = self.table.alpha_reverse(speed, effort)
        ff = self.table.at(speed, setpoint - gamma, effort)
        low = self.table.command_low
        if len(self.theta) == self.window:
            err = float(np.mean(self.setpoint) - np.mean(self.theta))
            step = cycle / d.integral_time * err / d.trim_gain
            # Anti-wind-up by conditional integration (Astrom & Hagglund, "Advanced PID
            # Control", Sect. 3.5): while the command rests on a limit, the integral does not
            # grow further into it (it only unwinds), so when the body comes round the sweep
            # leaves the limit at once instead of after the stored error has run down.
            total = ff + self.integral
            if not ((total <= low and step < 0.0) or (total >= hi and step > 0.0)):
                self.integral += step
            self.integral = min(max(self.integral, lo - hi), hi - lo)
        return min(max(ff + self.integral, low), hi)


#: The share of the pitch damper's swing toward the back stop the trim sweep leaves room for
#: (``pitch_floor``).  A sinusoid clipped at half its amplitude keeps its mean within 11 % of
#: the amplitude (the clipped cap, (2 cos 30 deg - 2 pi / 6) / (2 pi) = 0.109 of it), so the
#: beat-mean sweep the attitude loop commands is still flown; the damper loses only the tips
#: of its nose-down swings.  A project choice, from that figure.
DAMPER_SHARE = 0.5
#: Harmonics of the beat whose moment the damper answers (``damper_swing``): the first two
#: carry the beat-mean model's rocking (the eagle: 2-18 and 4-13 N m at 11-23 m/s, the third
#: under a third of the first).
SWING_HARMONICS = 2


def damper_swing(
    km: K.KernelModel, scn: Scenario, d: SweepDesign, rows: Sequence[tuple[float, ...]]
) -> np.ndarray:
    """The pitch damper's sweep swing (rad, half peak-to-peak bound) at each held state
    (speed, angle of attack, sweep, effort): K_q times the body rate the beat's pitching moment
    drives on the closed inner loop.  The beat's moment about the shifted cg, harmonic h of
    amplitude M_h at the beat's angular frequency omega, drives I theta'' + c theta' + k theta
    = M_h sin(h omega t) with k = -M_alpha, c = -M_q - M_zeta K_q (the derivatives of the
    design point scaled to the speed: M_alpha and M_zeta as V^2, M_q as V), so the body rate
    swings by h omega M_h / |k - I (h omega)^2 + j h omega c| (Den Hartog, *Mechanical
    Vibrations*, the forced damped oscillator); the harmonics' swings are summed (their peaks
    may meet)."""
    n = len(rows)
    st = np.zeros((n, K.N_STATE))
    st[:, K.S_Y] = round(scn.initial.position[1], -2)
    for b, (v, a, z, e) in enumerate(rows):
        st[b, K.S_VX] = scn.initial.heading * v
        st[b, K.S_TH] = a
        st[b, K.S_ZC], st[b, K.S_EFF] = z, e
    ns = BEAT_SAMPLES
    out = np.zeros((n, ns, K.N_DIAG))
    K.march_held(*km, st, st[:, K.S_TH].copy(), 1.0 / (scn.beat.frequency * ns), 2 * ns, out)
    spectrum = np.abs(np.fft.rfft(out[:, :, K.D_MOMENT], axis=1)) * 2.0 / ns
    inertia = out[:, :, K.D_INERTIA].mean(axis=1)
    omega = 2.0 * math.pi * scn.beat.frequency
    swing = np.zeros(n)
    for b, (v, *_) in enumerate(rows):
        r = v / d.speed
        k = -d.m_alpha * r * r
        c = -d.m_rate * r - d.m_sweep * r * r * d.k_q
        for h in range(1, SWING_HARMONICS + 1):
            w = h * omega
            swing[b] += d.k_q * w * spectrum[b, h] / abs(complex(k - inertia[b] * w * w, w * c))
    return swing


def pitch_floor(scn: Scenario, tab: TrimTable) -> np.ndarray:
    """(nv, ne) rad over the trim table's speeds and efforts: the least angle of attack at
    which the sweep holds the bird with room for its damper (docs/model.md, "Effort and pitch
    authority").  The trim sweep falls as the angle of attack grows (``TrimSweeps``); the
    floor is the angle where the trim sweep plus DAMPER_SHARE of the damper's swing
    (``damper_swing``, at the angle that carries the weight at that speed and effort) meets
    the back stop, linear between the trim-sweep table's angles; the table's least angle when
    it never does, its greatest when even that one leaves too little room."""
    d = design(scn)
    ts = trim_sweeps(scn, d)
    km = _packed(scn, None)
    km.p[K.P_L] = d.cg_shift
    hi = d.limits[1]
    speeds, efforts = tab.speeds, tab.efforts
    rows = []
    for v in speeds:
        alpha = tab.forces(float(v), tab.weight)[0]
        for e, a in zip(efforts, alpha, strict=True):
            rows.append((float(v), float(a), ts.at(float(v), float(a), float(e)), float(e)))
    need = DAMPER_SHARE * damper_swing(km, scn, d, rows).reshape(len(speeds), len(efforts))
    fine = np.linspace(ts.alphas[0], ts.alphas[-1], 8 * (len(ts.alphas) - 1) + 1)
    floor = np.empty((len(speeds), len(efforts)))
    for iv, v in enumerate(speeds):
        for ie, e in enumerate(efforts):
            room = hi - need[iv, ie] - np.array([ts.at(float(v), a, float(e)) for a in fine])
            # The trim is non-increasing: the last angle short of room (none at the back stop
            # itself, where the table holds the stop when no sweep trims the bird; 1e-9 rad
            # for the rounding of the interpolation between speeds, which read 40 deg there as
            # a hair less and put the floor at the table's least angle: measured at 14.8 m/s).
            ok = np.flatnonzero(room <= 1e-9)
            if len(ok) == 0:
                floor[iv, ie] = fine[0]
            elif ok[-1] == len(fine) - 1:
                floor[iv, ie] = fine[-1]
            else:
                j = int(ok[-1])
                u = room[j] / (room[j] - room[j + 1])
                floor[iv, ie] = fine[j] + u * (fine[j + 1] - fine[j])
    return floor


_HELD: Recent[TrimTable] = Recent(32)


def energy_control(scn: Scenario) -> EnergyControl:
    """Energy control of the scenario as targeting and the envelope use it: for the sweep
    model under energy control with ``held_table`` (the sweep's pitch floor), else with the
    bird's own trim table.  A bird steering along a ground track (``control.lateral =
    "course"``) plans with the efforts it is allowed while it steers (the table up to
    ``turning.effort_cap``; its speeds, the floor and the cruise, stay those of the whole
    table) and keeps below the speed at which it still turns the track's radius
    (``turning.top_speed``): docs/model.md, "The turn's top speed" and "The plan within the
    effort's cap"."""
    c = scn.control
    if c.model == "sweep" and c.search == "energy":
        ctrl = EnergyControl(scn, held_table(scn))
    else:
        ctrl = EnergyControl(scn)
    if c.lateral == "course":
        ctrl.table = ctrl.table.capped(effort_cap(scn))
        ctrl.v_top = top_speed(ctrl, scn.atmosphere.gravity)
    return ctrl


def held_table(scn: Scenario) -> TrimTable:
    """The bird's trim table (``energy.trim_table``) with the sweep's pitch floor
    (``TrimTable.alpha_floor``): what energy control of the sweep model plans and inverts
    with (cached per bird, beat, air and control)."""
    from dataclasses import replace

    from .energy import trim_table

    def make() -> TrimTable:
        tab = trim_table(scn)
        return replace(tab, alpha_floor=pitch_floor(scn, tab))

    return _HELD.get_or_make(_key(scn), make)
