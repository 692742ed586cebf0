"""The studio's HTTP server: a small Starlette app under uvicorn, bound to 127.0.0.1 only.

Every request body is read with a size limit, parsed as strict JSON (no NaN or Infinity) and
validated by its ``api`` model; every answer is an ``api`` model too, and every failure an
``ErrorResponse`` (never a traceback, never a silently ignored value).  Simulations run in
worker threads (at most ``WORKERS`` at once, at most ``MAX_WAITING`` waiting), so a slow one
does not stop the page from being served; the server holds no per-tab state, so any number of
tabs work at once.  ``running`` starts the server in a thread for tests and benchmarks.
"""

from __future__ import annotations

import contextlib
import json
import socket
import threading
import time
import traceback
import webbrowser
from collections.abc import Iterator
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

from ..scenario import ScenarioError, loads, to_dict
from . import api, controls
from .files import Roots
from .service import LIMITS, Service, StudioError, fail, problems, toml_text
from .video import VideoJobs

HOST = "127.0.0.1"
DEFAULT_PORT = 8765
STATIC = Path(__file__).parent / "static"
WORKERS = 2
MAX_WAITING = 8

M = TypeVar("M", bound=BaseModel)


def _json(model: BaseModel, status: int = 200, headers: dict[str, str] | None = None) -> Response:
    return Response(model.model_dump_json(), status, headers, media_type="application/json")


def _error(err: StudioError) -> Response:
    return _json(api.ErrorResponse(error=err.error), err.status)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _guarded(fn: Any, *args: Any) -> Any:
    """Run ``fn``; an unexpected exception (a bug below the studio) becomes an error answer,
    with its traceback on the server's stderr."""
    try:
        return fn(*args)
    except StudioError:
        raise
    except Exception as err:
        traceback.print_exc()
        raise fail("request", f"internal error: {type(err).__name__}: {err}", 500) from None


class Studio:
    """The app's state: the roots, the start scenario, the simulations and the renders."""

    def __init__(self, roots: Roots, scenario: Path | None, limits: api.Limits = LIMITS) -> None:
        self.roots = roots
        self.limits = limits
        self.service = Service(limits)
        self.videos = VideoJobs(limits)
        self.limiter = anyio.CapacityLimiter(WORKERS)
        self.waiting = 0
        self.initial_path = scenario
        self._controls: bytes | None = None
        self.warm_up_s = 0.0

    # --- helpers ------------------------------------------------------------------------
    async def body(self, request: Request, model: type[M]) -> M:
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
        async for chunk in request.stream():
            size += len(chunk)
            if size > limit:
                raise fail("limit", f"the request is larger than {limit} bytes", 413)
            chunks.append(chunk)
        try:
            raw = json.loads(b"".join(chunks), parse_constant=_reject_constant)
        except (ValueError, UnicodeDecodeError) as err:
            raise fail("request", f"the body is not valid JSON: {err}", 400) from None
        try:
            return model.model_validate(raw)
        except ValidationError as err:
            found = [
                api.Problem(key=".".join(str(p) for p in e["loc"]), message=e["msg"])
                for e in err.errors()
            ]
            text = "; ".join(f"{p.key}: {p.message}" for p in found)
            raise fail("request", f"malformed {model.__name__}: {text}", 422, found) from None

    async def in_worker(self, fn: Any, *args: Any) -> Any:
        if self.waiting >= MAX_WAITING:
            raise fail("busy", f"{self.waiting} simulations are waiting; try again shortly", 429)
        self.waiting += 1
        try:
            return await anyio.to_thread.run_sync(_guarded, fn, *args, limiter=self.limiter)
        finally:
            self.waiting -= 1

    # --- endpoints ----------------------------------------------------------------------
    async def index(self, request: Request) -> Response:
        page = STATIC / "index.html"
        if not page.is_file():
            return HTMLResponse(
                "<h1>birdflight studio: the page is not built</h1><p>Run "
                "<code>bash scripts/setup.sh full</code> (npm ci and the esbuild bundle in "
                "src/birdflight/studio/web).</p>",
                503,
            )
        return FileResponse(page, headers={"Cache-Control": "no-store"})

    async def controls(self, request: Request) -> Response:
        if self._controls is None:
            phase, pose = controls.phase_controls()
            out = api.ControlsOut(
                groups=controls.groups(),
                phase_controls=phase,
                pose_controls=pose,
                mode_poses=controls.mode_poses(),
                models=["handcrafted", "moment", "sweep"],
                limits=self.limits,
            )
            self._controls = out.model_dump_json().encode()
        return Response(self._controls, media_type="application/json")

    async def initial(self, request: Request) -> Response:
        if self.initial_path is None:
            from ..core.params import Scenario

            return _json(api.ScenarioOut(scenario=to_dict(Scenario()), source=None))
        return await self._open(str(self.initial_path))

    async def files(self, request: Request) -> Response:
        files = await anyio.to_thread.run_sync(self.roots.scenario_files)
        return _json(api.FilesOut(roots=[str(r) for r in self.roots.folders], files=files))

    async def _open(self, path: str) -> Response:
        real, text = self.roots.read_scenario(path)
        shown = self.roots.display(real)
        try:
            scn = loads(text, shown)
        except ScenarioError as err:
            raise fail("scenario", str(err), problems=problems(err)) from None
        return _json(api.ScenarioOut(scenario=to_dict(scn), source=shown))

    async def open(self, request: Request) -> Response:
        req = await self.body(request, api.OpenRequest)
        return await self._open(req.path)

    async def parse(self, request: Request) -> Response:
        req = await self.body(request, api.ParseRequest)
        name = Path(req.name).name or "uploaded.toml"
        try:
            scn = loads(req.toml, name)
        except ScenarioError as err:
            raise fail("scenario", str(err), problems=problems(err)) from None
        return _json(api.ScenarioOut(scenario=to_dict(scn), source=None))

    async def simulate(self, request: Request) -> Response:
        t0 = time.perf_counter()
        req = await self.body(request, api.SimulateRequest)
        out: api.FlightOut = await self.in_worker(self.service.simulate, req.scenario)
        out.timing.server_ms = round((time.perf_counter() - t0) * 1e3, 3)
        return _json(out)

    async def toml(self, request: Request) -> Response:
        req = await self.body(request, api.TomlRequest)
        scn, text = toml_text(req.scenario)
        safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in scn.name) or "scenario"
        return _json(api.TomlOut(toml=text, filename=f"{safe}.toml"))

    async def save(self, request: Request) -> Response:
        req = await self.body(request, api.SaveRequest)
        _, text = toml_text(req.scenario)
        real = await anyio.to_thread.run_sync(
            self.roots.write_scenario, req.path, text, req.overwrite
        )
        return _json(api.SavedOut(path=self.roots.display(real)))

    async def glb(self, request: Request) -> Response:
        return await self._download(request, self.service.glb, "model/gltf-binary", "glb")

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
        return _json(self.videos.cancel(request.path_params["jid"]))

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
            Route("/api/toml", self.toml, methods=["POST"]),
            Route("/api/save", self.save, methods=["POST"]),
            Route("/api/flights/{fid:str}/flight.glb", self.glb),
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
            middleware=[Middleware(TrustedHostMiddleware, allowed_hosts=[HOST, "localhost"])],
            exception_handlers={
                StudioError: on_studio_error,
                HTTPException: on_http,
                Exception: on_any,
            },
            lifespan=lifespan,
        )


def create_app(
    scenario: Path | None = None, roots: list[Path] | None = None, limits: api.Limits = LIMITS
) -> Starlette:
    """The studio app; ``roots`` default to the current folder and the scenario's folder."""
    folders = list(roots) if roots else [Path.cwd()]
    if scenario is not None and not roots:
        folders.append(Path(scenario).resolve().parent)
    return Studio(Roots(folders), Path(scenario).resolve() if scenario else None, limits).app()


def bind(port: int | None) -> socket.socket:
    """A listening socket on 127.0.0.1: ``port``, or DEFAULT_PORT / any free one if None."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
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
    config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="on")
    return uvicorn.Server(config)


def serve(
    scenario: Path | None,
    port: int | None = None,
    roots: list[Path] | None = None,
    open_browser: bool = True,
    announce: Any = print,
) -> None:
    """Run the studio until interrupted (the ``birdflight studio`` command)."""
    app = create_app(scenario, roots)
    sock = bind(port)
    url = f"http://{HOST}:{sock.getsockname()[1]}/"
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
) -> Iterator[str]:
    """Serve the studio from a thread on a free port; yields its base URL (no trailing /)."""
    app = create_app(scenario, roots, limits)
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
