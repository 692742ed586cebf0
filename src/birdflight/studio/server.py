"""The studio's HTTP server: a small Starlette app under uvicorn, bound to 127.0.0.1 only.

Every request body is read with a size limit and a time limit, parsed as strict JSON (no NaN,
no infinity, not nested deeper than ``MAX_NESTING``) and validated by its ``api`` model, in a
worker thread; every answer is an ``api`` model too, and every failure an ``ErrorResponse``
(never a traceback, never a silently ignored value).  Simulations run in worker threads (at
most ``WORKERS`` at once, at most ``MAX_WAITING`` waiting), and so do the parsing of scenario
files and of request bodies (at most ``PARSERS`` at once), so neither a slow simulation nor a
large file stops the page from being served; the server holds no per-tab state, so any number
of tabs work at once.  ``running`` starts the server in a thread for tests and benchmarks.

Who may talk to it (``_Guard``), as Jupyter does it:

- the Host header must be 127.0.0.1 or localhost (DNS rebinding), a body must be JSON (no
  cross-site form posts);
- a token drawn at launch (``secrets.token_urlsafe``, or ``BIRDFLIGHT_STUDIO_TOKEN``) must come
  with every API call: in the ``X-Birdflight-Token`` header, or in the cookie the page gets
  when it is opened with ``/?token=...`` (the URL the command prints; ``SameSite=Strict``,
  ``HttpOnly``, one cookie per port);
- every POST must carry the studio's own ``Origin`` (``http://127.0.0.1:PORT``);
- every answer forbids framing (``X-Frame-Options: DENY``, ``frame-ancestors 'none'``) and
  content sniffing, and sends no referrer (the token is in the first URL);
- a request whose head or body is not complete within ``HEAD_TIMEOUT_S`` / ``BODY_TIMEOUT_S``
  is dropped (head: ``_Protocol``) or answered with 408 (body).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
import socket
import threading
import time
import traceback
import webbrowser
from collections.abc import Iterator
from http.cookies import SimpleCookie
from pathlib import Path
from typing import Any, TypeVar

import anyio
import uvicorn
from pydantic import BaseModel, ValidationError
from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.requests import Request
from starlette.responses import FileResponse, HTMLResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles
from starlette.types import ASGIApp, Message, Receive, Scope, Send
from uvicorn.protocols.http.h11_impl import H11Protocol

from ..scenario import to_dict
from . import api, controls
from .files import Roots
from .service import LIMITS, Service, StudioError, fail, load_text, toml_text
from .video import VideoJobs

HOST = "127.0.0.1"
HOSTS = (HOST, "localhost")
DEFAULT_PORT = 8765
STATIC = Path(__file__).parent / "static"
WORKERS = 2
MAX_WAITING = 8
PARSERS = 2
MAX_PARSE_WAITING = 32
#: Deepest nesting of arrays and objects a request body may have (a scenario needs 4).
MAX_NESTING = 32
#: Longest a simulation waits for the envelope requests being answered to finish first.
ENVELOPE_FIRST_S = 0.25
#: Seconds a client has to send a request's head, and then its body.
HEAD_TIMEOUT_S = 10.0
BODY_TIMEOUT_S = 10.0
KEEP_ALIVE_S = 5
MAX_HEAD_BYTES = 16 * 1024
TOKEN_HEADER = "x-birdflight-token"
TOKEN_ENV = "BIRDFLIGHT_STUDIO_TOKEN"
SECURITY_HEADERS = [
    (b"x-frame-options", b"DENY"),
    (b"content-security-policy", b"frame-ancestors 'none'; object-src 'none'; base-uri 'none'"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"cross-origin-opener-policy", b"same-origin"),
]

M = TypeVar("M", bound=BaseModel)


def _json(model: BaseModel, status: int = 200, headers: dict[str, str] | None = None) -> Response:
    return Response(model.model_dump_json(), status, headers, media_type="application/json")


#: Headers of a flight's answer (/api/simulate): its id and its bird's keys, as in the body.
FLIGHT_HEADERS = {
    "flight_id": "X-Birdflight-Flight",
    "geometry_key": "X-Birdflight-Geometry-Key",
    "texture_key": "X-Birdflight-Texture-Key",
}


def bird_headers(out: api.FlightOut) -> dict[str, str]:
    return {header: str(getattr(out, field)) for field, header in FLIGHT_HEADERS.items()}


def _error(err: StudioError) -> Response:
    return _json(api.ErrorResponse(error=err.error), err.status)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _finite_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(f"{text} is too large for a number (it would be infinite)")
    return v


def _depth_ok(data: Any, most: int) -> bool:
    """Whether ``data`` nests lists and dicts at most ``most`` deep (iteratively)."""
    stack = [(data, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict):
            children: Any = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        if depth > most:
            return False
        stack.extend((c, depth + 1) for c in children if isinstance(c, dict | list))
    return True


def decode(raw: bytes, model: type[M]) -> M:
    """Strict JSON -> ``model``; raises ``StudioError`` (400 not JSON, 422 not the model)."""
    try:
        data = json.loads(raw, parse_constant=_reject_constant, parse_float=_finite_float)
    except RecursionError:
        data = None
        nested = True
    except (ValueError, UnicodeDecodeError) as err:
        raise fail("request", f"the body is not valid JSON: {err}", 400) from None
    else:
        nested = not _depth_ok(data, MAX_NESTING)
    if nested:
        raise fail(
            "request", f"the body nests arrays or objects deeper than {MAX_NESTING} levels", 400
        )
    try:
        return model.model_validate(data)
    except ValidationError as err:
        found = [
            api.Problem(key=".".join(str(p) for p in e["loc"]), message=e["msg"])
            for e in err.errors()[:20]
        ]
        text = "; ".join(f"{p.key}: {p.message}" for p in found)
        raise fail("request", f"malformed {model.__name__}: {text}", 422, found) from None


def _guarded(fn: Any, *args: Any) -> Any:
    """Run ``fn``; an unexpected exception (a bug below the studio) becomes an error answer,
    with its traceback on the server's stderr."""
    try:
        return fn(*args)
    except StudioError:
        raise
    except RecursionError:
        raise fail("request", "the input is nested too deeply", 400) from None
    except Exception as err:
        traceback.print_exc()
        raise fail("request", f"internal error: {type(err).__name__}: {err}", 500) from None


# --- who may talk to the server -------------------------------------------------------------


def _same(given: str | None, token: str) -> bool:
    return given is not None and secrets.compare_digest(given.encode(), token.encode())


def cookie_name(port: int) -> str:
    return f"birdflight_token_{port}"


def _port(scope: Scope) -> int:
    server = scope.get("server") or (HOST, 0)
    return int(server[1] or 0)


def _header(scope: Scope, name: bytes) -> str | None:
    for k, v in scope.get("headers", []):
        if k == name:
            return str(v.decode("latin-1"))
    return None


def _cookie_token(scope: Scope) -> str | None:
    raw = _header(scope, b"cookie")
    if not raw:
        return None
    jar: SimpleCookie = SimpleCookie()
    try:
        jar.load(raw)
    except Exception:
        return None
    item = jar.get(cookie_name(_port(scope)))
    return item.value if item is not None else None


class _Guard:
    """ASGI middleware: the token and Origin checks of the API, and the security headers of
    every answer."""

    def __init__(self, app: ASGIApp, token: str) -> None:
        self.app = app
        self.token = token

    def valid(self, token: str | None) -> bool:
        return _same(token, self.token)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                message = {**message, "headers": [*message.get("headers", []), *SECURITY_HEADERS]}
            await send(message)

        path: str = scope["path"]
        if path.startswith("/api/"):
            problem = self.check(scope)
            if problem is not None:
                await self._drain(receive)
                await _error(problem)(scope, receive, send_with_headers)
                return
        await self.app(scope, receive, send_with_headers)

    def check(self, scope: Scope) -> StudioError | None:
        port = _port(scope)
        if scope["method"] not in ("GET", "HEAD"):
            origin = _header(scope, b"origin")
            allowed = {f"http://{h}:{port}" for h in HOSTS}
            if origin not in allowed:
                said = f"Origin {origin}" if origin else "no Origin header"
                return fail(
                    "request",
                    f"{scope['method']} refused: {said}; only the studio's own page "
                    f"(http://{HOST}:{port}) may send it",
                    403,
                )
        if not (
            self.valid(_header(scope, TOKEN_HEADER.encode())) or self.valid(_cookie_token(scope))
        ):
            return fail(
                "request",
                "no valid studio token: open the URL `birdflight studio` printed "
                f"(http://{HOST}:{port}/?token=...), or send the {TOKEN_HEADER} header",
                403,
            )
        return None

    @staticmethod
    async def _drain(receive: Receive) -> None:
        """Read (and drop) a refused request's body, so the connection stays usable."""
        with anyio.move_on_after(BODY_TIMEOUT_S):
            total = 0
            while True:
                message = await receive()
                total += len(message.get("body", b""))
                if not message.get("more_body") or total > LIMITS.max_body_bytes:
                    return


class _Protocol(H11Protocol):
    """uvicorn's h11 protocol, plus a deadline for a request's head: a client that opens a
    connection (or keeps one alive) and sends a request head slower than ``HEAD_TIMEOUT_S``
    is disconnected (uvicorn's keep-alive timer restarts on every byte received)."""

    def connection_made(self, transport: Any) -> None:
        super().connection_made(transport)
        self._arm_head_deadline()

    def on_response_complete(self) -> None:
        super().on_response_complete()
        self._arm_head_deadline()

    _head_timer: Any = None

    def _arm_head_deadline(self) -> None:
        seen = self.cycle

        def check() -> None:
            self._head_timer = None
            if self.transport is None or self.transport.is_closing():
                return
            if self.cycle is seen or self.cycle is None:  # no new complete request head
                self.transport.close()

        if self._head_timer is not None:
            self._head_timer.cancel()
        self._head_timer = self.loop.call_later(HEAD_TIMEOUT_S, check)

    def connection_lost(self, exc: Exception | None) -> None:
        if self._head_timer is not None:
            self._head_timer.cancel()
            self._head_timer = None
        super().connection_lost(exc)


class Studio:
    """The app's state: the roots, the start scenario, the simulations and the renders."""

    def __init__(
        self, roots: Roots, scenario: Path | None, limits: api.Limits = LIMITS, token: str = ""
    ) -> None:
        self.roots = roots
        self.limits = limits
        self.token = token or secrets.token_urlsafe(24)
        self.service = Service(limits)
        self.videos = VideoJobs(limits)
        self.limiter = anyio.CapacityLimiter(WORKERS)
        self.parsers = anyio.CapacityLimiter(PARSERS)
        self.envelopes = anyio.CapacityLimiter(1)
        self.envelope_waiting = 0
        self.enveloping: set[int] = set()  # envelopes being answered (a simulation waits)
        self._env_seq = 0
        self.waiting = 0
        self.parsing = 0
        self.initial_path = scenario
        self._controls: bytes | None = None
        self.warm_up_s = 0.0

    # --- helpers ------------------------------------------------------------------------
    async def raw_body(self, request: Request) -> bytes:
        """The body, at most ``max_body_bytes``, within ``BODY_TIMEOUT_S``."""
        ctype = request.headers.get("content-type", "")
        if not ctype.startswith("application/json"):
            raise fail("request", "send the body as JSON (Content-Type: application/json)", 415)
        limit = self.limits.max_body_bytes
        declared = request.headers.get("content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            raise fail(
                "limit", f"the request has {declared} bytes; at most {limit} are accepted", 413
            )
        chunks, size = [], 0
        with anyio.move_on_after(BODY_TIMEOUT_S) as scope:
            async for chunk in request.stream():
                size += len(chunk)
                if size > limit:
                    raise fail("limit", f"the request is larger than {limit} bytes", 413)
                chunks.append(chunk)
        if scope.cancelled_caught:
            raise fail(
                "request", f"the request body did not arrive within {BODY_TIMEOUT_S:g} s", 408
            )
        return b"".join(chunks)

    async def body(self, request: Request, model: type[M]) -> M:
        raw = await self.raw_body(request)
        out: M = await self.in_parser(decode, raw, model)
        return out

    async def in_worker(self, fn: Any, *args: Any) -> Any:
        if self.waiting >= MAX_WAITING:
            raise fail("busy", f"{self.waiting} simulations are waiting; try again shortly", 429)
        self.waiting += 1
        try:
            return await anyio.to_thread.run_sync(_guarded, fn, *args, limiter=self.limiter)
        finally:
            self.waiting -= 1

    async def in_parser(self, fn: Any, *args: Any) -> Any:
        """Parsing and file work: off the event loop, at most ``PARSERS`` at once and at most
        ``MAX_PARSE_WAITING`` waiting."""
        if self.parsing >= MAX_PARSE_WAITING:
            raise fail("busy", f"{self.parsing} files are being read; try again shortly", 429)
        self.parsing += 1
        try:
            return await anyio.to_thread.run_sync(_guarded, fn, *args, limiter=self.parsers)
        finally:
            self.parsing -= 1

    # --- endpoints ----------------------------------------------------------------------
    async def index(self, request: Request) -> Response:
        by_query = _same(request.query_params.get("token"), self.token)
        if not (by_query or _same(_cookie_token(request.scope), self.token)):
            return HTMLResponse(
                "<!doctype html><title>birdflight studio</title><h1>birdflight studio: open "
                "the link the command printed</h1><p>The studio answers only the page opened "
                "with its token: <code>http://127.0.0.1:PORT/?token=...</code>, as "
                "<code>birdflight studio</code> printed it in its terminal.</p>",
                403,
                headers={"Cache-Control": "no-store"},
            )
        page = STATIC / "index.html"
        if not page.is_file():
            return HTMLResponse(
                "<h1>birdflight studio: the page is not built</h1><p>Run "
                "<code>bash scripts/setup.sh full</code> (npm ci and the esbuild bundle in "
                "src/birdflight/studio/web).</p>",
                503,
            )
        response = FileResponse(page, headers={"Cache-Control": "no-store"})
        if by_query:
            response.set_cookie(
                cookie_name(_port(request.scope)),
                self.token,
                httponly=True,
                samesite="strict",
                path="/",
            )
        return response

    async def controls(self, request: Request) -> Response:
        if self._controls is None:
            phase, pose = controls.phase_controls()
            out = api.ControlsOut(
                groups=controls.groups(),
                phase_controls=phase,
                pose_controls=pose,
                mode_poses=controls.mode_poses(),
                models=["handcrafted", "moment", "sweep"],
                default_search=controls.default_searches(),
                limits=self.limits,
            )
            self._controls = out.model_dump_json().encode()
        return Response(self._controls, media_type="application/json")

    async def initial(self, request: Request) -> Response:
        if self.initial_path is None:
            from ..core.params import Scenario

            return _json(api.ScenarioOut(scenario=to_dict(Scenario()), source=None))
        return _json(await self.in_parser(self._read_initial, self.initial_path))

    async def files(self, request: Request) -> Response:
        files = await self.in_parser(self.roots.scenario_files)
        return _json(api.FilesOut(roots=[str(r) for r in self.roots.folders], files=files))

    def _read_initial(self, path: Path) -> api.ScenarioOut:
        """The scenario named on the command line (the person's own choice: read as given)."""
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise fail("path", f"cannot read {path}: {err}", 400) from None
        root = self.roots.folders[0] if self.roots.folders else None
        shown = str(path.relative_to(root)) if root and path.is_relative_to(root) else path.name
        return api.ScenarioOut(scenario=load_text(text, shown), source=shown)

    def _read(self, path: str) -> api.ScenarioOut:
        shown, text = self.roots.read_scenario(path)
        return api.ScenarioOut(scenario=load_text(text, shown), source=shown)

    async def _open(self, path: str) -> Response:
        return _json(await self.in_parser(self._read, path))

    async def open(self, request: Request) -> Response:
        req = await self.body(request, api.OpenRequest)
        return await self._open(req.path)

    async def parse(self, request: Request) -> Response:
        req = await self.body(request, api.ParseRequest)
        name = Path(req.name).name or "uploaded.toml"
        data = await self.in_parser(load_text, req.toml, name)
        return _json(api.ScenarioOut(scenario=data, source=None))

    async def simulate(self, request: Request) -> Response:
        t0 = time.perf_counter()
        raw = await self.raw_body(request)
        # The envelope's verdicts first: the page sends the envelope, then the simulation, for
        # every change, and the course (pure Python, ~25 ms) and the simulation would share the
        # interpreter (the GIL) if run together.  Only those already running are waited for
        # (envelopes keep coming while a target is dragged), at most ENVELOPE_FIRST_S.
        before = set(self.enveloping)
        with anyio.move_on_after(ENVELOPE_FIRST_S):
            while before & self.enveloping:
                await anyio.sleep(0.001)
        out: api.FlightOut = await self.in_worker(self._simulate, raw)
        out.timing.server_ms = round((time.perf_counter() - t0) * 1e3, 3)
        # The flight and its bird's keys in the headers too: the page asks for the bird (its
        # .glb or animation) as they arrive, while it still reads and checks the JSON.
        return _json(out, headers=bird_headers(out))

    async def envelope(self, request: Request) -> Response:
        """The envelope in a worker of its own (one at a time, the newest request of a tab
        wins on the page), so it never holds a simulation's place."""
        t0 = time.perf_counter()
        raw = await self.raw_body(request)
        if self.envelope_waiting >= MAX_WAITING:
            raise fail(
                "busy", f"{self.envelope_waiting} envelopes are waiting; try again shortly", 429
            )
        self.envelope_waiting += 1
        self._env_seq += 1
        me = self._env_seq
        self.enveloping.add(me)
        try:
            out: api.EnvelopeOut = await anyio.to_thread.run_sync(
                _guarded, self._envelope, raw, limiter=self.envelopes
            )
            out.timing.server_ms = round((time.perf_counter() - t0) * 1e3, 3)
            return _json(out)
        finally:
            self.envelope_waiting -= 1
            self.enveloping.discard(me)

    def _envelope(self, raw: bytes) -> api.EnvelopeOut:
        return self.service.envelope(decode(raw, api.EnvelopeRequest).scenario)

    def _simulate(self, raw: bytes) -> api.FlightOut:
        return self.service.simulate(decode(raw, api.SimulateRequest).scenario)

    async def toml(self, request: Request) -> Response:
        req = await self.body(request, api.TomlRequest)
        scn, text = await self.in_parser(toml_text, req.scenario)
        safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in scn.name) or "scenario"
        return _json(api.TomlOut(toml=text, filename=f"{safe}.toml"))

    def _save(self, req: api.SaveRequest) -> str:
        _, text = toml_text(req.scenario)
        return self.roots.write_scenario(req.path, text, req.overwrite)

    async def save(self, request: Request) -> Response:
        req = await self.body(request, api.SaveRequest)
        return _json(api.SavedOut(path=await self.in_parser(self._save, req)))

    async def glb(self, request: Request) -> Response:
        return await self._download(request, self.service.glb, "model/gltf-binary", "glb")

    async def ground(self, request: Request) -> Response:
        data = await self.in_worker(self.service.ground_png)
        return Response(data, media_type="image/png", headers={"Cache-Control": "max-age=3600"})

    async def glb_untextured(self, request: Request) -> Response:
        data = await self.in_worker(self.service.glb_untextured, request.path_params["fid"])
        return Response(data, media_type="model/gltf-binary")

    async def animation(self, request: Request) -> Response:
        data = await self.in_worker(self.service.animation, request.path_params["fid"])
        return Response(data, media_type="application/octet-stream")

    async def csv(self, request: Request) -> Response:
        return await self._download(request, self.service.csv, "text/csv", "csv")

    async def _download(self, request: Request, make: Any, media: str, ext: str) -> Response:
        """The file ``make(fid)`` builds in a worker, as an attachment named after the flight."""
        fid = request.path_params["fid"]
        data = await self.in_worker(make, fid)
        name = self.service.flight(fid).scenario.name
        name = "".join(c if c.isalnum() or c in "-_" else "_" for c in name) or "flight"
        return Response(
            data,
            media_type=media,
            headers={"Content-Disposition": f'attachment; filename="{name}.{ext}"'},
        )

    async def video_start(self, request: Request) -> Response:
        fid = request.path_params["fid"]
        req = await self.body(request, api.VideoRequest)
        flight = self.service.flight(fid)
        out = await anyio.to_thread.run_sync(self.videos.start, flight, req.fps)
        return _json(out)

    async def job(self, request: Request) -> Response:
        return _json(self.videos.out(self.videos.get(request.path_params["jid"])))

    async def job_cancel(self, request: Request) -> Response:
        jid = request.path_params["jid"]
        return _json(await anyio.to_thread.run_sync(self.videos.cancel, jid))

    async def job_file(self, request: Request) -> Response:
        job = self.videos.get(request.path_params["jid"])
        if job.state != "done":
            raise fail("not_found", f"the video is not ready ({job.state})", 404)
        return FileResponse(job.video, media_type="video/mp4", filename="flight.mp4")

    # --- app ----------------------------------------------------------------------------
    def app(self) -> Starlette:
        async def on_studio_error(request: Request, exc: Exception) -> Response:
            assert isinstance(exc, StudioError)
            return _error(exc)

        async def on_http(request: Request, exc: Exception) -> Response:
            assert isinstance(exc, HTTPException)
            kind = "not_found" if exc.status_code == 404 else "request"
            return _error(
                fail(kind, f"{request.method} {request.url.path}: {exc.detail}", exc.status_code)
            )

        async def on_any(request: Request, exc: Exception) -> Response:
            return _error(fail("request", f"internal error: {type(exc).__name__}: {exc}", 500))

        @contextlib.asynccontextmanager
        async def lifespan(app: Starlette) -> Any:
            scn = None
            if self.initial_path is not None:
                with contextlib.suppress(Exception):
                    from ..scenario import load

                    scn = load(self.initial_path)
            self.warm_up_s = await anyio.to_thread.run_sync(self.service.warm_up, scn)
            threading.Thread(target=self.service.warm_envelope, args=(scn,), daemon=True).start()
            yield
            self.videos.close()

        routes: list[Route | Mount] = [
            Route("/", self.index),
            Route("/api/controls", self.controls),
            Route("/api/initial", self.initial),
            Route("/api/files", self.files),
            Route("/api/open", self.open, methods=["POST"]),
            Route("/api/parse", self.parse, methods=["POST"]),
            Route("/api/simulate", self.simulate, methods=["POST"]),
            Route("/api/envelope", self.envelope, methods=["POST"]),
            Route("/api/toml", self.toml, methods=["POST"]),
            Route("/api/save", self.save, methods=["POST"]),
            Route("/api/flights/{fid:str}/flight.glb", self.glb),
            Route("/api/flights/{fid:str}/bird.glb", self.glb_untextured),
            Route("/api/ground.png", self.ground),
            Route("/api/flights/{fid:str}/animation.bin", self.animation),
            Route("/api/flights/{fid:str}/trajectory.csv", self.csv),
            Route("/api/flights/{fid:str}/video", self.video_start, methods=["POST"]),
            Route("/api/jobs/{jid:str}", self.job),
            Route("/api/jobs/{jid:str}/cancel", self.job_cancel, methods=["POST"]),
            Route("/api/jobs/{jid:str}/flight.mp4", self.job_file),
        ]
        if STATIC.is_dir():
            routes.append(Mount("/static", StaticFiles(directory=STATIC), name="static"))
        return Starlette(
            routes=routes,
            middleware=[
                Middleware(TrustedHostMiddleware, allowed_hosts=list(HOSTS)),
                Middleware(_Guard, token=self.token),
            ],
            exception_handlers={
                StudioError: on_studio_error,
                HTTPException: on_http,
                Exception: on_any,
            },
            lifespan=lifespan,
        )


def default_roots(scenario: Path | None, roots: list[Path] | None) -> list[Path]:
    """The folders the page may open and save in: ``roots`` if given, else the scenario's
    folder only (never the current folder); none without a scenario."""
    if roots:
        return list(roots)
    return [Path(scenario).resolve().parent] if scenario is not None else []


def create_app(
    scenario: Path | None = None,
    roots: list[Path] | None = None,
    limits: api.Limits = LIMITS,
    token: str | None = None,
) -> Starlette:
    """The studio app; ``roots`` default to the scenario's folder; ``token`` to a random one
    (or ``BIRDFLIGHT_STUDIO_TOKEN``)."""
    folders = default_roots(scenario, roots)
    tok = token or os.environ.get(TOKEN_ENV) or secrets.token_urlsafe(24)
    studio = Studio(Roots(folders), Path(scenario).resolve() if scenario else None, limits, tok)
    app = studio.app()
    app.state.token = studio.token
    return app


def bind(port: int | None) -> socket.socket:
    """A listening socket on 127.0.0.1: ``port``, or DEFAULT_PORT / any free one if None."""
    if port is not None and not 0 <= port <= 65535:
        raise ValueError(f"port {port}: a port is a number from 1 to 65535 (0: any free one)")
    # IPPROTO_TCP named explicitly: asyncio sets TCP_NODELAY on the accepted connections only
    # for a socket whose proto says TCP; with proto 0, Nagle's algorithm held each small answer
    # (sent as head + body) for the client's delayed ACK: 40 ms on every GET.
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((HOST, DEFAULT_PORT if port is None else port))
    except OSError:
        if port is not None:
            sock.close()
            raise
        sock.bind((HOST, 0))
    sock.listen(128)
    sock.setblocking(False)
    return sock


def _server(app: Starlette) -> uvicorn.Server:
    config = uvicorn.Config(
        app,
        log_level="warning",
        access_log=False,
        lifespan="on",
        http=_Protocol,
        ws="none",
        timeout_keep_alive=KEEP_ALIVE_S,
        h11_max_incomplete_event_size=MAX_HEAD_BYTES,
    )
    return uvicorn.Server(config)


def serve(
    scenario: Path | None,
    port: int | None = None,
    roots: list[Path] | None = None,
    open_browser: bool = True,
    announce: Any = print,
) -> None:
    """Run the studio until interrupted (the ``birdflight studio`` command)."""
    sock = bind(port)
    app = create_app(scenario, roots)
    url = f"http://{HOST}:{sock.getsockname()[1]}/?token={app.state.token}"
    server = _server(app)
    announce(url)
    if open_browser:
        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    server.run(sockets=[sock])


@contextlib.contextmanager
def running(
    scenario: Path | None = None,
    roots: list[Path] | None = None,
    limits: api.Limits = LIMITS,
    timeout: float = 60.0,
    token: str | None = None,
) -> Iterator[str]:
    """Serve the studio from a thread on a free port; yields its base URL (no trailing /).
    The token is ``token`` (tests pass one) or a random one."""
    app = create_app(scenario, roots, limits, token)
    sock = bind(0)
    server = _server(app)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    t0 = time.monotonic()
    while not server.started:
        if not thread.is_alive() or time.monotonic() - t0 > timeout:
            raise RuntimeError("the studio server did not start")
        time.sleep(0.02)
    try:
        yield f"http://{HOST}:{sock.getsockname()[1]}"
    finally:
        server.should_exit = True
        thread.join(timeout=10)
        sock.close()
