"""Validate a file-form scenario, simulate it within bounds, and keep recent flights.

Everything here is synchronous and thread-safe; the server runs ``Service.simulate`` in a
worker thread.  Bounds (``LIMITS``) keep one request from holding the machine:

- the number of steps (duration / dt) and of targets, phases and keyframes;
- the trial steps one control cycle of the targeting search may run (cycle steps times the
  bisection iterations, or horizon steps times the trials of the closest search): the search
  reports progress once per cycle, so this bounds the time between two checks of the deadline;
- the wall time of the simulation: the progress callback raises once the deadline passed.

A ``ScenarioError`` becomes an ``ApiError`` whose problems are the error's structured problems
(``ScenarioError.problems``: the file-form key of each bad value, the value, what is allowed,
the line), so the page can show each message next to its control; nothing is read back out
of the message's text.  At most ``MAX_PROBLEMS`` are sent.  Numbers that are not finite and
strings with control characters are refused before validation, and never written to a file.
"""

from __future__ import annotations

import contextlib
import json
import math
import struct
import threading
import time
import uuid
from collections.abc import Callable
from typing import Any

import numpy as np

from ..core.columns import COLUMNS, columns_of
from ..core.energy import UnflyableError
from ..core.flight import Flight, FlightError, fly
from ..core.memo import Recent
from ..core.params import Scenario
from ..scenario import ScenarioError, ended_at_once, from_dict, to_dict
from .api import (
    ANIMATION_FORMAT,
    ANIMATION_VERSION,
    SERIES_3D,
    SERIES_GAPS,
    ApiError,
    DownloadsOut,
    EnvelopeFiguresOut,
    EnvelopeOut,
    EnvelopeTimingOut,
    FlightOut,
    LegOut,
    Limits,
    PhaseOut,
    Problem,
    SearchOut,
    SeriesOut,
    SummaryOut,
    TargetOut,
    ThermalOut,
    TimingOut,
)

LIMITS = Limits(
    max_steps=20_000,
    max_cycle_trial_steps=1_500_000,
    max_targets=64,
    max_phases=64,
    max_keyframes=2_000,
    max_body_bytes=1_000_000,
    simulation_timeout_s=10.0,
    video_max_frames=1_500,
    video_timeout_s=900.0,
    video_max_bytes=200_000_000,
)
#: Pixels a side of the studio's meadow tile (the video's has 2048 over the same 128 m):
#: 12.5 cm a pixel.  In software GL a frame with it costs what one with the old 128 px
#: checkerboard did (60.5 and 59.1 ms, drawn in turn in one page; 256 px: 59.1 ms).
GROUND_PIXELS = 1024
#: Flights kept for the downloads (the newest first out of the cache is the oldest used).
KEEP_FLIGHTS = 16
KEEP_GLB = 4
#: The series sent to the page hold at most this many samples (every ``stride``-th step).
MAX_SERIES = 6_000
#: Reach regions kept (one per bird, start and control: a drag of a target reuses its region).
KEEP_REGIONS = 16
#: Most points of a leg's planned path sent to the page (the path is a drawing).
MAX_PATH_POINTS = 80
#: Decimals of the series sent to the page (0.1 mm, 1e-4 deg, 1e-4 N: far below what a plot or
#: a readout shows; the downloads carry full precision).
SERIES_DECIMALS = 4


class StudioError(Exception):
    """A request the studio answers with an error; ``status`` is the HTTP status."""

    def __init__(self, error: ApiError, status: int) -> None:
        super().__init__(error.message)
        self.error = error
        self.status = status


#: Kinds of error that are an answer about the scenario (it was read, but is not valid, blew
#: up, ran too long or is larger than the studio simulates): HTTP 200 with ``ok: false``, the
#: answer a page expects while a person designs.  Everything else is a 4xx/5xx status.
ANSWER_KINDS = {"scenario", "flight", "timeout", "limit", "envelope"}


def fail(
    kind: Any, message: str, status: int | None = None, problems: list[Problem] | None = None
) -> StudioError:
    if status is None:
        status = 200 if kind in ANSWER_KINDS else 422
    return StudioError(ApiError(kind=kind, message=message, problems=problems or []), status)


#: Problems an error answer carries at most (a file with thousands of bad values is answered
#: with the first ``MAX_PROBLEMS`` and a count of the rest); and the longest message.
MAX_PROBLEMS = 50
MAX_MESSAGE_CHARS = 8_000


def _text(v: Any) -> str | None:
    return None if v is None else str(v)


def _problem(p: Any) -> Problem:
    """One ``birdflight.scenario.Problem`` as the page shows it, fields kept as they are."""
    key = str(getattr(p, "key", "") or "")
    message = str(getattr(p, "message", "") or "")
    value, allowed, unit = (_text(getattr(p, n, None)) for n in ("value", "allowed", "unit"))
    line, column = getattr(p, "line", None), getattr(p, "column", None)
    shown = message
    if value is not None and value not in message:
        written = f"{value} {unit}" if unit and not value.endswith(unit) else value
        shown = f"{key} = {written}: {message}" if key else f"{written}: {message}"
    if allowed and allowed not in shown:
        shown += f"; allowed: {allowed}"
    if isinstance(line, int) and f"line {line}" not in shown:
        shown += f" (line {line}" + (f", column {column})" if isinstance(column, int) else ")")
    return Problem(
        key=key,
        message=shown,
        value=value,
        allowed=allowed,
        unit=unit,
        line=line if isinstance(line, int) else None,
        column=column if isinstance(column, int) else None,
    )


def capped(found: list[Problem], most: int = MAX_PROBLEMS) -> list[Problem]:
    """The first ``most`` problems, and one more saying how many were left out."""
    if len(found) <= most:
        return found
    rest = len(found) - most
    return [*found[:most], Problem(key="", message=f"... and {rest} more problems")]


def short(message: str, most: int = MAX_MESSAGE_CHARS) -> str:
    """``message`` cut to ``most`` characters at a line, saying how many lines were left out."""
    if len(message) <= most:
        return message
    head = message[:most].rsplit("\n", 1)[0]
    rest = message[len(head) :].count("\n")
    return f"{head}\n... and {rest} more lines"


def problems(err: ScenarioError) -> list[Problem]:
    """The problems of a ``ScenarioError``: its structured ``problems`` (key path, value,
    allowed values, unit, line) as they are, at most ``MAX_PROBLEMS``; an error without them
    is one problem of the whole scenario holding the message."""
    found = getattr(err, "problems", None)
    if isinstance(found, list | tuple) and found:
        out = capped([_problem(p) for p in found])
        omitted = getattr(err, "omitted", 0)
        if isinstance(omitted, int) and omitted > 0 and len(out) <= MAX_PROBLEMS:
            # counted, not listed, by the scenario itself
            out.append(Problem(key="", message=f"... and {omitted} more problems"))
        return out
    return [Problem(key="", message=short(str(err)))]


def scenario_error(err: ScenarioError) -> StudioError:
    return fail("scenario", short(str(err)), problems=problems(err))


def _bad_text(text: str, newlines: bool) -> bool:
    for c in text:
        o = ord(c)
        if (o < 0x20 and not (newlines and c in "\n\t")) or 0x7F <= o < 0xA0 or c in "\u2028\u2029":
            return True
    return False


def check_values(data: Any, where: str = "") -> list[Problem]:
    """Values the studio never takes or writes: a number that is not finite (NaN, infinity),
    and a control character in a string (a newline only in the description)."""
    found: list[Problem] = []
    stack: list[tuple[str, Any]] = [(where, data)]
    while stack and len(found) <= MAX_PROBLEMS:
        key, v = stack.pop()
        if isinstance(v, dict):
            stack.extend((f"{key}.{k}" if key else str(k), x) for k, x in v.items())
        elif isinstance(v, list | tuple):
            stack.extend((f"{key}[{i}]", x) for i, x in enumerate(v))
        elif isinstance(v, float) and not math.isfinite(v):
            found.append(Problem(key=key, message=f"{key} = {v}: a value must be a finite number"))
        elif isinstance(v, str) and _bad_text(v, newlines=key == "description"):
            found.append(
                Problem(
                    key=key,
                    message=f"{key}: holds a control character (a newline, tab, ...); "
                    "write it on one line",
                )
            )
    found.sort(key=lambda p: p.key)
    return capped(found)


def _refuse_values(data: Any) -> None:
    found = check_values(data)
    if found:
        raise fail("scenario", "; ".join(p.message for p in found[:5]), problems=found)


def load_text(text: str, source: str) -> dict[str, Any]:
    """A scenario file's text -> the validated scenario in file form; raises ``StudioError``."""
    from ..scenario import loads

    try:
        scn = loads(text, source)
    except ScenarioError as err:
        raise scenario_error(err) from None
    except RecursionError:
        raise fail("scenario", f"{source}: arrays or tables nested too deeply", 400) from None
    data = to_dict(scn)
    _refuse_values(data)
    return data


def validate(data: Any, limits: Limits = LIMITS, source: str = "studio") -> Scenario:
    """``scenario.from_dict`` plus the studio's size limits; raises ``StudioError``."""
    if not isinstance(data, dict):
        raise fail("request", "the scenario must be a table (a JSON object)")
    _refuse_values(data)
    try:
        scn = from_dict(data, source)
    except ScenarioError as err:
        raise scenario_error(err) from None
    check_limits(scn, limits)
    # Exactly the scenario a file saved from the studio loads as: degrees -> radians can move
    # an angle by one ulp, and ``loads(dumps(s)) == from_dict(to_dict(s))`` (TOML keeps floats
    # exactly), so the studio flies what ``birdflight fly`` of the saved file flies.
    return from_dict(to_dict(scn), source)


def check_limits(scn: Scenario, limits: Limits = LIMITS) -> None:
    sim, c = scn.simulation, scn.control
    steps = int(round(sim.duration / sim.dt))
    found: list[Problem] = []
    if steps > limits.max_steps:
        msg = (
            f"duration / dt = {sim.duration:g} s / {sim.dt:g} s = {steps} steps; the studio "
            f"simulates at most {limits.max_steps} steps (shorten the duration or raise dt)"
        )
        found += [
            Problem(key="simulation.duration", message=msg),
            Problem(key="simulation.dt", message=msg),
        ]
    if c.model != "handcrafted" and c.search != "energy":  # energy control runs no trials
        cycle = max(1, int(round(c.cycle_time / sim.dt)))
        if c.search == "closest":
            horizon = max(cycle, int(round(c.horizon / sim.dt)))
            trial = horizon * c.search_trials
            how = f"{horizon} steps of horizon x {c.search_trials} trials"
            keys = ["control.horizon", "control.search_trials"]
        else:
            trial = cycle * (c.max_iterations + 4)
            how = f"{cycle} steps x ({c.max_iterations} + 4) trials"
            keys = ["control.cycle_time", "control.max_iterations"]
        if trial > limits.max_cycle_trial_steps:
            msg = (
                f"one control cycle may run {how} = {trial} steps; the studio allows "
                f"{limits.max_cycle_trial_steps} (shorten {keys[0].split('.')[1]}, lower "
                f"{keys[1].split('.')[1]} or raise dt)"
            )
            found += [Problem(key=k, message=msg) for k in keys]
    for key, n, most in (
        ("targets", len(scn.targets), limits.max_targets),
        ("phases", len(scn.phases), limits.max_phases),
        ("control.body_angle_deg", len(c.body_angle), limits.max_keyframes),
    ):
        if n > most:
            found.append(
                Problem(key=key, message=f"{key}: {n} entries; the studio takes at most {most}")
            )
    if found:
        raise fail("limit", "; ".join(dict.fromkeys(p.message for p in found)), problems=found)


class _Deadline(Exception):
    pass


def _rounded(a: np.ndarray, decimals: int = SERIES_DECIMALS) -> list[float]:
    out: list[float] = np.round(np.asarray(a, dtype=float), decimals).tolist()
    return out


def series(flight: Flight, stride: int) -> SeriesOut:
    """The studio's columns (``core.columns.COLUMNS``) every ``stride``-th step, rounded to
    ``SERIES_DECIMALS`` (time to 8: exact multiples of dt); of a flight in 3-D also the
    columns of ``api.SERIES_3D`` (a planar flight's are left null: its Z is 0 throughout)."""
    s = slice(None, None, stride)
    out: dict[str, list[float] | list[int] | list[float | None]] = {}
    for c in COLUMNS:
        if c.studio:
            v = c.values(flight)[s]
            out[c.name] = (
                v.tolist() if c.whole else _rounded(v, 8 if c.name == "t" else SERIES_DECIMALS)
            )
    if flight.sixdof:
        extra = {c.name: c for c in columns_of(flight)}
        for name in SERIES_3D:
            v = extra[name].values(flight)[s]
            rounded = _rounded(v)
            if name in SERIES_GAPS:  # nan (no direction) is sent as null, never as a number
                out[name] = [None if not math.isfinite(x) else x for x in rounded]
            else:
                out[name] = rounded
    return SeriesOut(**out)


def thermals(flight: Flight, stride: int) -> list[ThermalOut]:
    """The scenario's thermals at the series' samples (``core.kernel_wind.thermal_cores``)."""
    from ..core.kernel_wind import thermal_cores

    s = slice(None, None, stride)
    cores = thermal_cores(flight.scenario, flight.t[s], flight.y[s])
    return [
        ThermalOut(
            index=i,
            axis_x_m=_rounded(x),
            axis_z_m=_rounded(z),
            core_radius_m=[None if not math.isfinite(r) else r for r in _rounded(r2)],
        )
        for i, (x, z, r2) in enumerate(cores)
    ]


def _animation_bin(flight: Flight, fid: str) -> bytes:
    """``api.ANIMATION_FORMAT`` of the flight: the keys of its .glb's ``flight`` animation."""
    from ..export import gltf
    from ..export import rig as R

    tr = gltf.flight_tracks(flight)
    header = json.dumps(
        {
            "frames": len(tr.times),
            "fps": gltf.DEFAULT_FPS,
            "rig": gltf.RIG_NAME,
            "joints": list(R.skeleton(flight.scenario).names),
            "geometry_key": gltf.geometry_key(flight.scenario),
            "flight_id": fid,
        }
    ).encode()
    header += b" " * (-len(header) % 4)
    return b"".join(
        [
            ANIMATION_FORMAT,
            struct.pack("<II", ANIMATION_VERSION, len(header)),
            header,
            tr.times.astype("<f4").tobytes(),
            tr.translation.astype("<f4").tobytes(),
            tr.rotation.astype("<f4").tobytes(),
            np.ascontiguousarray(tr.joints.transpose(1, 0, 2)).astype("<f4").tobytes(),
        ]
    )


class Service:
    """Simulations and the flights they made, shared by every browser tab."""

    def __init__(self, limits: Limits = LIMITS) -> None:
        self.limits = limits
        self.flights: Recent[Flight] = Recent(KEEP_FLIGHTS)
        self._glb: Recent[bytes] = Recent(KEEP_GLB)
        self._glb_untextured: Recent[bytes] = Recent(KEEP_GLB)
        self._animations: Recent[bytes] = Recent(KEEP_GLB)
        self._regions: Recent[list[tuple[float, float]]] = Recent(KEEP_REGIONS)
        self._legs: Recent[dict[Any, Any]] = Recent(
            KEEP_REGIONS
        )  # legs already judged, per scenario but its targets
        self._legs_lock = threading.Lock()
        self._build_locks: dict[str, threading.Lock] = {}
        self._ground: bytes | None = None
        self._ground_lock = threading.Lock()
        self._lock = threading.Lock()

    def warm_up(self, scn: Scenario | None = None) -> float:
        """Load the compiled kernel (Numba's cache) before the first request; seconds taken."""
        t0 = time.perf_counter()
        base = scn if scn is not None else Scenario()
        short = base.model_copy(
            update={"simulation": base.simulation.model_copy(update={"duration": 0.2})}
        )
        try:
            fly(Scenario.model_validate(short.model_dump()))
        except (FlightError, ValueError):
            fly(Scenario.model_validate({"simulation": {"duration": 0.2}}))
        return time.perf_counter() - t0

    def warm_envelope(self, scn: Scenario | None) -> None:
        """Build the start scenario's trim table and envelope (``core.envelope``) ahead of the
        page's first /api/envelope (a bird without an envelope is left to that request), then
        the ground's meadow (``ground_png``), which the page asks for once, at its start."""
        from ..core import envelope as E

        with contextlib.suppress(Exception):
            E.envelope(scn if scn is not None else Scenario())
        self.ground_png()

    def simulate(self, data: Any) -> FlightOut:
        """Validate and fly a file-form scenario; raises ``StudioError``."""
        t0 = time.perf_counter()
        scn = validate(data, self.limits)
        t1 = time.perf_counter()
        deadline = t1 + self.limits.simulation_timeout_s

        def check(_done: float) -> None:
            if time.perf_counter() > deadline:
                raise _Deadline

        try:
            flight = fly(scn, progress=check)
        except FlightError as err:
            raise fail("flight", f"the simulation failed: {err}") from None
        except UnflyableError as err:  # energy control: the bird holds no level flight
            raise fail(
                "scenario",
                str(err),
                problems=[Problem(key="control.search", message=str(err))],
            ) from None
        except _Deadline:
            raise fail(
                "timeout",
                f"the simulation took longer than {self.limits.simulation_timeout_s:g} s and was "
                "stopped (shorten the duration, raise dt or lower max_iterations)",
                problems=[
                    Problem(key="simulation.duration", message="simulation stopped: too long")
                ],
            ) from None
        if len(flight.t) < 2:  # the start is one the first step cannot leave, as the CLI says
            msg = ended_at_once(scn, flight.end)
            raise fail("scenario", msg, problems=[Problem(key="initial.position[1]", message=msg)])
        t2 = time.perf_counter()
        fid = uuid.uuid4().hex[:16]
        self.flights.put(fid, flight)
        return self._result(fid, flight, scn, t0, t1, t2)

    def envelope(self, data: Any) -> EnvelopeOut:
        """The bird's envelope, its reach region and each leg's verdict (``core.envelope``),
        without flying; raises ``StudioError``.

        The trim table and the envelope are cached by the core (per bird, wing, beat, air and
        controller speeds); the region, which does not depend on the targets, is cached here
        by everything else of the scenario, and so are the legs already judged: a target being
        dragged costs its own leg and those after it."""
        from ..core import envelope as E

        t0 = time.perf_counter()
        scn = validate(data, self.limits)
        try:
            env = E.envelope(scn)
        except ValueError as err:  # UnflyableError included: the bird holds no level flight
            raise fail("envelope", f"no flight envelope for this bird: {err}") from None
        t1 = time.perf_counter()
        file_form = to_dict(scn)
        key_data = {
            k: v for k, v in file_form.items() if k not in ("targets", "name", "description")
        }
        key = uuid.uuid5(uuid.NAMESPACE_OID, json.dumps(key_data, sort_keys=True)).hex[:16]
        memo = self._legs.get(key)
        if memo is None:
            memo = {}
            self._legs.put(key, memo)
        try:
            # Under course control the course is judged in 3-D, along the ground track the
            # bird turns on (the planar verdict called eagle_turns' third corner "behind the
            # bird" while the flight passed it 0.8 m off).
            three = scn.control.lateral == "course"
            with self._legs_lock:  # one course at a time fills a memo
                legs = E.course_3d(scn, env) if three else E.course(scn, env, memo)
            t2 = time.perf_counter()
            region = self._regions.get(key)
            cached = region is not None
            pts = E.reach_region(scn, env) if region is None else None
        except ArithmeticError as err:  # the envelope's model outside its range (e.g. at rest)
            raise fail(
                "envelope",
                "the flight envelope cannot judge this scenario's course: its model failed "
                f"({type(err).__name__}: {err}); the flight is simulated as usual",
            ) from None
        if pts is not None:
            region = [
                (round(float(x), 2), round(float(y), 2))
                for x, y in pts
                if np.isfinite([x, y]).all()
            ]
            self._regions.put(key, region)
        t3 = time.perf_counter()

        def deg(a: float) -> float:
            return round(math.degrees(a), 2) if math.isfinite(a) else 0.0

        def path(p: np.ndarray) -> list[tuple[float, float]]:
            p = np.asarray(p, dtype=float)
            p = p[np.isfinite(p).all(axis=1)] if p.ndim == 2 else np.zeros((0, 2))
            if len(p) > MAX_PATH_POINTS:
                p = p[np.unique(np.linspace(0, len(p) - 1, MAX_PATH_POINTS).round().astype(int))]
            return [(round(float(x), 2), round(float(y), 2)) for x, y in p]

        def finite(v: float) -> float:
            return round(float(v), 3) if math.isfinite(v) else 0.0

        out = EnvelopeOut(
            region=region,
            region_key=key,
            legs=[
                LegOut(
                    index=leg.index,
                    target_m=leg.target,
                    verdict=leg.verdict,
                    cause=leg.cause,
                    line_angle_deg=deg(leg.line_angle),
                    speed_start_mps=finite(leg.speed_start),
                    speed_end_mps=finite(leg.speed_end),
                    # A 3-D leg's path lies in the plane unrolled along the ground track,
                    # not in the side view's: it is not drawn.
                    path=[] if three else path(leg.path),
                )
                for leg in legs
            ],
            figures=EnvelopeFiguresOut(
                min_level_speed_mps=finite(env.min_level_speed),
                floor_speed_mps=finite(env.floor_speed),
                cruise_speed_mps=finite(env.cruise_speed),
                top_speed_mps=finite(env.top_speed),
                best_climb_deg=deg(env.best_climb),
                best_climb_speed_mps=finite(env.best_climb_speed),
                best_brake_deg=deg(env.best_brake),
                best_glide_deg=deg(env.best_glide),
            ),
            targets=[(float(t[0]), float(t[1])) for t in scn.targets],
            timing=EnvelopeTimingOut(
                envelope_ms=round((t1 - t0) * 1e3, 3),  # with the validation
                course_ms=round((t2 - t1) * 1e3, 3),
                region_ms=0.0 if cached else round((t3 - t2) * 1e3, 3),
                server_ms=0.0,
            ),
        )
        out.timing.server_ms = round((time.perf_counter() - t0) * 1e3, 3)
        return out

    def _result(
        self, fid: str, flight: Flight, scn: Scenario, t0: float, t1: float, t2: float
    ) -> FlightOut:
        from ..export import tables
        from ..export.appearance import texture_key
        from ..export.gltf import geometry_key
        from ..export.video import ground_level

        data = tables.summary(flight)
        steps = len(flight.t)
        stride = max(1, -(-steps // MAX_SERIES))
        search = SearchOut.model_validate(flight.search) if flight.search else None
        out = FlightOut(
            flight_id=fid,
            scenario=to_dict(scn),
            summary=SummaryOut.model_validate({k: data[k] for k in SummaryOut.model_fields}),
            targets=[TargetOut.model_validate(t.to_dict()) for t in flight.targets],
            search=search,
            series=series(flight, stride),
            thermals=thermals(flight, stride),
            stride=stride,
            phases=[PhaseOut(start=p.start, mode=p.mode, blend=p.blend) for p in scn.phases],
            beat_frequency_hz=scn.beat.frequency,
            weight_n=scn.bird.mass * scn.atmosphere.gravity,
            target_radius_m=scn.control.target_radius,
            heading=scn.initial.heading,
            ground_y_m=ground_level(flight),
            geometry_key=geometry_key(scn),
            texture_key=texture_key(scn),
            timing=TimingOut(validate_ms=0.0, simulate_ms=0.0, server_ms=0.0),
            downloads=DownloadsOut(
                glb=f"/api/flights/{fid}/flight.glb",
                glb_untextured=f"/api/flights/{fid}/bird.glb",
                animation=f"/api/flights/{fid}/animation.bin",
                csv=f"/api/flights/{fid}/trajectory.csv",
                video=f"/api/flights/{fid}/video",
            ),
        )
        out.timing = TimingOut(
            validate_ms=round((t1 - t0) * 1e3, 3),
            simulate_ms=round((t2 - t1) * 1e3, 3),
            server_ms=round((time.perf_counter() - t0) * 1e3, 3),
        )
        return out

    def flight(self, fid: str) -> Flight:
        flight = self.flights.get(fid)
        if flight is None:
            raise fail(
                "not_found",
                f"no flight {fid!r} (the studio keeps the last {KEEP_FLIGHTS}; simulate again)",
                status=404,
            )
        return flight

    def _once(
        self, cache: Recent[bytes], kind: str, fid: str, build: Callable[[Flight], bytes]
    ) -> bytes:
        """``build(flight)`` of flight ``fid``, kept in ``cache``: two requests at once (two
        tabs) build it once."""
        flight = self.flight(fid)
        with self._lock:
            lock = self._build_locks.setdefault(f"{kind}/{fid}", threading.Lock())
        with lock:
            cached = cache.get(fid)
            if cached is not None:
                return cached
            try:
                data = build(flight)
            except Exception as err:  # an exporter bug must not take the server down
                raise fail(
                    "export", f"{kind} export failed: {type(err).__name__}: {err}", 500
                ) from None
            cache.put(fid, data)
        with self._lock:
            self._build_locks.pop(f"{kind}/{fid}", None)
        return data

    def glb(self, fid: str) -> bytes:
        """The flight as a skinned, animated glTF binary (``export.gltf``), built once."""
        from ..export import gltf

        return self._once(self._glb, "glTF", fid, lambda f: b"".join(gltf.build(f).save_to_bytes()))

    def glb_untextured(self, fid: str) -> bytes:
        """The flight's .glb with one-pixel images for its textures (``gltf.build(textures=
        False)``): for a page that holds the textures of the flight's ``texture_key``, which
        then neither downloads nor decodes nor uploads them again."""
        from ..export import gltf

        return self._once(
            self._glb_untextured,
            "glTF (untextured)",
            fid,
            lambda f: b"".join(gltf.build(f, textures=False).save_to_bytes()),
        )

    def animation(self, fid: str) -> bytes:
        """The .glb's ``flight`` animation alone (``api.ANIMATION_FORMAT``): the same keys,
        without the mesh, skeleton and textures the page already holds."""
        return self._once(self._animations, "animation", fid, lambda f: _animation_bin(f, fid))

    def ground_png(self) -> bytes:
        """The meadow the studio's ground wears: one tile of the video's ground texture
        (``export.video.ground_texture``, ``GROUND_TILE`` metres a side) at ``GROUND_PIXELS``
        pixels, as PNG; made once."""
        with self._ground_lock:
            if self._ground is None:
                from ..export import appearance
                from ..export.video import ground_texture

                self._ground = appearance.png(ground_texture(GROUND_PIXELS) / 255.0)
            return self._ground

    def csv(self, fid: str) -> bytes:
        """``export.tables.write_csv`` of the flight."""
        import tempfile
        from pathlib import Path

        from ..export import tables

        flight = self.flight(fid)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "trajectory.csv"
            tables.write_csv(flight, path)
            return path.read_bytes()


def toml_text(data: Any) -> tuple[Scenario, str]:
    """The scenario validated as a file would be and written as TOML (``scenario.dumps``);
    the studio's simulation limits do not apply to what is saved."""
    from ..scenario import dumps

    if not isinstance(data, dict):
        raise fail("request", "the scenario must be a table (a JSON object)")
    _refuse_values(data)
    try:
        scn = from_dict(data, "studio")
    except ScenarioError as err:
        raise scenario_error(err) from None
    _refuse_values(to_dict(scn))  # nothing the file would not load back
    return scn, dumps(scn)
