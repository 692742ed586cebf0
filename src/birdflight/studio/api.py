"""The studio's HTTP API: every message, defined once.

The server validates each request body with these models (unknown keys are errors) and builds
each response from them; ``api_schema()`` is their JSON schema, which ``typegen`` turns into the
page's TypeScript types and which the page uses to check every response it receives (Ajv).
``tests/test_studio_api.py`` checks that the page's copy (``web/src/generated/``) is this one.

The scenario inside a message is in *file form*: the dictionary a scenario TOML file holds
(``birdflight.scenario.to_dict``), with angles in degrees under ``*_deg`` keys.  It is checked
by ``birdflight.scenario.from_dict``, the validation scenario files get, so a bad value is
answered with the same message a bad file would get (key, value, unit, allowed range).

Every ``/api`` call needs the studio's token (header ``X-Birdflight-Token``, or the cookie the
page gets from ``/?token=...``) and every POST the studio's own ``Origin`` (see ``server``).

Endpoints (all JSON).  A failure is an ``ErrorResponse`` (``ok: false``): with status 200 when
it is an answer about the scenario (not valid, blew up, too long or too large to simulate: what
a person designing a flight meets all the time), with a 4xx/5xx status when the request itself
is wrong (malformed, too big, a path outside the roots, an unknown flight) or the server failed.

    GET  /api/controls                 ControlsOut     the control panel, from the schema
    GET  /api/initial                  ScenarioOut     the scenario the studio was started with
    GET  /api/files                    FilesOut        scenario files under the roots
    POST /api/open      OpenRequest    ScenarioOut     load a scenario file (inside a root)
    POST /api/parse     ParseRequest   ScenarioOut     validate an uploaded TOML text
    POST /api/simulate  SimulateRequest FlightOut      validate and fly
    POST /api/envelope  EnvelopeRequest EnvelopeOut    the bird's flight envelope and each
                                                        target's verdict (``core.envelope``),
                                                        without flying: a request of its own
                                                        so the flight's round trip keeps its
                                                        time
    POST /api/toml      TomlRequest    TomlOut         the scenario as TOML (``scenario.dumps``)
    POST /api/save      SaveRequest    SavedOut        write that TOML inside a root (409 if
                                                        the file exists and not overwrite)
    GET  /api/flights/{id}/flight.glb                  skinned, animated bird (``export.gltf``)
    GET  /api/flights/{id}/bird.glb                    the same with one-pixel textures: the
                                                        page keeps the textures it holds when
                                                        the flight's ``texture_key`` is unchanged
    GET  /api/flights/{id}/animation.bin               the .glb's ``flight`` animation alone
                                                        (``ANIMATION_FORMAT``): the page
                                                        re-animates the bird it holds when the
                                                        flight's ``geometry_key`` is unchanged
    GET  /api/flights/{id}/trajectory.csv              ``export.tables.write_csv``
    GET  /api/ground.png                               the meadow of the studio's ground (one
                                                        tile of ``export.video.ground_texture``)
    POST /api/flights/{id}/video  VideoRequest JobOut  start an MP4 render (``export.video``)
    GET  /api/jobs/{id}                JobOut          its progress
    POST /api/jobs/{id}/cancel         JobOut
    GET  /api/jobs/{id}/flight.mp4                     the finished video
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model
from pydantic.json_schema import models_json_schema

from ..core.columns import COLUMNS, SIXDOF_COLUMNS

#: Longest path or file name accepted in a request.
MAX_PATH_CHARS = 1000
#: Longest TOML text accepted by /api/parse (characters).
MAX_TOML_CHARS = 200_000


class Message(BaseModel):
    model_config = ConfigDict(extra="forbid", json_schema_serialization_defaults_required=True)


#: The layout of ``animation.bin`` (all little-endian): the 4 bytes ``BFAN``, a uint32
#: format version (1), a uint32 header length h, h bytes of UTF-8 JSON (``frames`` n,
#: ``fps``, ``rig`` the rig node's name, ``joints`` the J joint names in skeleton order,
#: ``geometry_key``, ``flight_id``; padded with spaces to a multiple of 4), then float32
#: arrays: key times (n) s; the rig node's translation (n x 3) m and rotation (n x 4,
#: quaternion x y z w), glTF axes; per joint, in ``joints`` order, its rotation (n x 4).
#: The very arrays ``export.gltf.build`` writes as the ``flight`` animation.
ANIMATION_FORMAT = b"BFAN"
ANIMATION_VERSION = 1


# --- requests -------------------------------------------------------------------------------


class SimulateRequest(Message):
    """Fly this scenario (file form)."""

    scenario: dict[str, Any] = Field(description="Scenario in file form (degrees in *_deg keys)")


class EnvelopeRequest(Message):
    """The flight envelope of this scenario's bird and the verdict of each leg (file form)."""

    scenario: dict[str, Any] = Field(description="Scenario in file form (degrees in *_deg keys)")


class OpenRequest(Message):
    """Load a scenario file; ``path`` is relative to a root (or absolute inside one)."""

    path: str = Field(min_length=1, max_length=MAX_PATH_CHARS)


class ParseRequest(Message):
    """Validate the text of a scenario file the person picked in the browser."""

    toml: str = Field(max_length=MAX_TOML_CHARS)
    name: str = Field("uploaded.toml", max_length=MAX_PATH_CHARS)


class TomlRequest(Message):
    """The scenario as the TOML text ``birdflight fly`` accepts."""

    scenario: dict[str, Any]


class SaveRequest(Message):
    """Write the scenario as TOML to ``path`` (inside a root, ending in .toml)."""

    scenario: dict[str, Any]
    path: str = Field(min_length=1, max_length=MAX_PATH_CHARS)
    overwrite: bool = False


class VideoRequest(Message):
    """Render the flight as MP4 at this frame rate (the video runs in real time)."""

    fps: Literal[10, 25, 50] = 25


# --- responses ------------------------------------------------------------------------------

ErrorKind = Literal[
    "scenario",  # the scenario does not validate (problems name the keys)
    "flight",  # the simulation blew up (FlightError)
    "limit",  # the request is larger than the studio simulates or accepts
    "timeout",  # the simulation ran past its time limit
    "busy",  # too many simulations waiting
    "request",  # the message itself is malformed
    "path",  # a file path outside the roots, or a file that cannot be read or written
    "not_found",  # an unknown flight, job or route
    "export",  # an export (glb, csv, video) failed
    "envelope",  # a valid scenario whose flight envelope cannot be computed (core.envelope)
]


class Problem(Message):
    """One problem, attached to the control of ``key`` (file-form path, e.g.
    ``beat.frequency``, ``phases[1].start``, ``targets[0]``; empty: the whole scenario)."""

    key: str
    message: str
    value: str | None = Field(None, description="The value as written (file units)")
    allowed: str | None = Field(None, description="What is allowed, in file units")
    unit: str | None = None
    line: int | None = Field(None, description="Line of the key in the file, if from a file")
    column: int | None = None


class ApiError(Message):
    kind: ErrorKind
    message: str
    problems: list[Problem] = Field(default_factory=list)


class ErrorResponse(Message):
    ok: Literal[False] = False
    error: ApiError


class TargetOut(Message):
    """``TargetReport.to_dict()``: one target's outcome."""

    index: int
    position_m: tuple[float, float] | tuple[float, float, float] = Field(
        description="The target as the scenario gives it: (X, Y), or (X, Y, Z)"
    )
    reached: bool
    closest_distance_m: float
    closest_time_s: float
    cause: str | None


class ThermalOut(Message):
    """One of the scenario's thermals as the bird meets it, at each series sample: its axis,
    which drifts with the steady wind, and the outer radius r2 of its updraft at the bird's
    height (``core.kernel_wind.thermal_cores``)."""

    index: int
    axis_x_m: list[float]
    axis_z_m: list[float]
    core_radius_m: list[float | None] = Field(
        description="Allen's r2 at the bird's height (null: the bird is outside the mixing layer)"
    )


class SearchOut(Message):
    """``flight.search``: statistics of the targeting search (moment and sweep models)."""

    method: str
    cycles: int
    searched_cycles: int
    iterations_mean: float
    iterations_max: int
    fallbacks: int
    fallback_reasons: dict[str, int]
    trial_runs: int


class SummaryOut(Message):
    """The figures of ``export.tables.summary`` the page shows."""

    scenario: str
    model: str
    duration_s: float
    steps: int
    dt_s: float
    cpu_seconds: float
    speed_min_mps: float
    speed_max_mps: float
    altitude_min_m: float
    altitude_max_m: float
    final_position_m: tuple[float, float]


SERIES_DOC = """Arrays over time, one entry every ``stride`` steps: the columns of
``core.columns.COLUMNS`` marked ``studio``, each in its unit (angles in degrees, forces in N,
moment in N m, positions in m, world X horizontal, Y up); a flight in 3-D
(``simulation.dynamics = "6dof"``) adds the columns of ``SERIES_3D`` (world Z to the right),
which are null for a planar flight (its Z is 0 throughout)."""

#: The columns of a flight in 3-D (``core.columns.SIXDOF_COLUMNS``) the page draws: the
#: lateral position (the trail, the bird's cg, the top view), the roll and the ground track
#: (the readout).  Sent only for a 6dof flight, so a planar flight's answer keeps its size.
SERIES_3D = ("z", "roll_deg", "heading_deg")
#: Series in which a value may be missing (null): the ground track of a bird at rest over the
#: ground has no direction (``Flight.ground_track`` is nan there).
SERIES_GAPS = ("heading_deg",)


def series_model() -> type[Message]:
    """``SeriesOut``, built from the column declaration (``core.columns``): one list per studio
    column, of integers for an index or label column, its description naming its unit."""
    fields: dict[str, Any] = {}
    for c in COLUMNS:
        if not c.studio:
            continue
        item: type = int if c.whole else float
        unit = f" [{c.unit}]" if c.unit else ""
        fields[c.name] = (list[item], Field(description=c.description + unit))  # type: ignore[valid-type]
    by_name = {c.name: c for c in SIXDOF_COLUMNS}
    for name in SERIES_3D:
        c = by_name[name]  # a name the declaration lost fails here, at import
        value: Any = list[float | None] if name in SERIES_GAPS else list[float]
        unit = f" [{c.unit}]" if c.unit else ""
        fields[name] = (
            value | None,
            Field(None, description=f"{c.description}{unit}; 3-D flights only (null if planar)"),
        )
    return create_model("SeriesOut", __base__=Message, __doc__=SERIES_DOC, **fields)


if TYPE_CHECKING:  # a generated model: to the type checker, a message like any other
    SeriesOut = Message
else:
    SeriesOut = series_model()


class PhaseOut(Message):
    start: float
    mode: str
    blend: float


class TimingOut(Message):
    validate_ms: float
    simulate_ms: float
    server_ms: float


class DownloadsOut(Message):
    glb: str
    glb_untextured: str = Field(
        description="The same .glb with one-pixel images for its textures, for a page that "
        "holds the textures of the flight's texture_key"
    )
    animation: str
    csv: str
    video: str


class FlightOut(Message):
    """A simulated flight and everything the page shows of it."""

    ok: Literal[True] = True
    flight_id: str
    scenario: dict[str, Any] = Field(description="The validated scenario, file form")
    summary: SummaryOut
    targets: list[TargetOut]
    search: SearchOut | None
    series: SeriesOut
    thermals: list[ThermalOut] = Field(description="The scenario's thermals, per series sample")
    stride: int
    phases: list[PhaseOut]
    beat_frequency_hz: float
    weight_n: float
    target_radius_m: float
    heading: int
    ground_y_m: float = Field(description="Height of the drawn ground (as in the video)")
    geometry_key: str = Field(
        description="What the .glb's mesh, skeleton and textures depend on "
        "(export.gltf.geometry_key): equal keys, the same bird but its animation"
    )
    texture_key: str = Field(
        description="What the .glb's textures are painted from (export.appearance.texture_key): "
        "equal keys, the same images"
    )
    timing: TimingOut
    downloads: DownloadsOut


Verdict = Literal["reachable", "marginal", "out of reach"]


class LegOut(Message):
    """``core.envelope.Leg``: the leg from the previous target (or the start) to target
    ``index``, judged against the bird's envelope before any flight."""

    index: int
    target_m: tuple[float, float]
    verdict: Verdict
    cause: str | None = Field(description="Why not (None when reachable), in the user's terms")
    line_angle_deg: float = Field(description="Climb angle of the straight line to the target")
    speed_start_mps: float
    speed_end_mps: float = Field(description="Speed at the target, or where the leg failed")
    path: list[tuple[float, float]] = Field(
        description="The planned path (world X, Y m) as the envelope's model flies it"
    )


class EnvelopeFiguresOut(Message):
    """The envelope's key figures (``core.envelope.Envelope``); speeds m/s, angles deg."""

    min_level_speed_mps: float
    floor_speed_mps: float
    cruise_speed_mps: float
    top_speed_mps: float
    best_climb_deg: float
    best_climb_speed_mps: float
    best_brake_deg: float
    best_glide_deg: float


class EnvelopeTimingOut(Message):
    envelope_ms: float = Field(
        description="Validation, trim table and envelope (the last two cached per bird)"
    )
    course_ms: float
    region_ms: float = Field(description="0 when the region came from the cache")
    server_ms: float


class EnvelopeOut(Message):
    """The bird's envelope for the page's side view and target verdicts."""

    ok: Literal[True] = True
    region: list[tuple[float, float]] = Field(
        description="Closed polygon (world X, Y m) of what the bird can reach from its start "
        "(``core.envelope.reach_region``)"
    )
    region_key: str = Field(
        description="Changes whenever anything the region depends on does (all but the targets)"
    )
    legs: list[LegOut]
    figures: EnvelopeFiguresOut
    targets: list[tuple[float, float]] = Field(description="The targets the legs were judged for")
    timing: EnvelopeTimingOut


class ScenarioOut(Message):
    ok: Literal[True] = True
    scenario: dict[str, Any]
    source: str | None = Field(description="File it came from (relative to its root), if any")


class TomlOut(Message):
    ok: Literal[True] = True
    toml: str
    filename: str


class SavedOut(Message):
    ok: Literal[True] = True
    path: str


class FilesOut(Message):
    ok: Literal[True] = True
    roots: list[str]
    files: list[str] = Field(description="Scenario files, as paths OpenRequest accepts")


JobState = Literal["running", "done", "failed", "cancelled"]


class JobOut(Message):
    ok: Literal[True] = True
    job_id: str
    state: JobState
    frames_done: int
    frames_total: int
    elapsed_s: float
    message: str | None = None
    url: str | None = Field(None, description="Download of the finished video")
    size_bytes: int | None = None


ControlKind = Literal["number", "integer", "boolean", "choice", "text", "pair", "keyframes"]


class ControlSpec(Message):
    """One control, generated from a field of ``Scenario.model_json_schema()``."""

    key: str = Field(description="File-form key path (relative to a phase for phase controls)")
    label: str
    description: str
    kind: ControlKind
    unit: str = Field(description="Unit shown ('deg' for angles; '' for none)")
    allowed: str = Field(description="Allowed range as the validation states it")
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    exclusive_maximum: bool = False
    slider_min: float | None = None
    slider_max: float | None = None
    step: float | None = None
    default: Any = Field(None, description="Default in file units (None: automatic)")
    paper: Any = Field(None, description="The paper's value, where it gives one")
    paper_source: str | None = None
    optional: bool = Field(False, description="May be left automatic (None)")
    choices: list[str | int] = Field(default_factory=list)
    labels: list[str] = Field(default_factory=list, description="Names of pair components")
    symbol: str | None = Field(None, description="The paper's symbol for it, shown as a hint")
    show_when: dict[str, list[str]] = Field(
        default_factory=dict,
        description="Shown only while each of these keys has one of the values (e.g. "
        "control.model: [moment]); empty: always",
    )


class ControlGroup(Message):
    id: str
    title: str
    description: str
    controls: list[ControlSpec]


class Limits(Message):
    max_steps: int
    max_cycle_trial_steps: int
    max_targets: int
    max_phases: int
    max_keyframes: int
    max_body_bytes: int
    simulation_timeout_s: float
    video_max_frames: int
    video_timeout_s: float
    video_max_bytes: int


class ControlsOut(Message):
    ok: Literal[True] = True
    groups: list[ControlGroup]
    phase_controls: list[ControlSpec]
    pose_controls: list[ControlSpec]
    mode_poses: dict[str, dict[str, float]] = Field(
        description="Held wing pose of each phase mode (file form, degrees)"
    )
    models: list[str]
    default_search: dict[str, str] = Field(
        description="The search each model gets when the file does not name one "
        "(``Control.search``): what the page switches to when the model is switched"
    )
    limits: Limits


REQUESTS: tuple[type[Message], ...] = (
    SimulateRequest,
    EnvelopeRequest,
    OpenRequest,
    ParseRequest,
    TomlRequest,
    SaveRequest,
    VideoRequest,
)
RESPONSES: tuple[type[Message], ...] = (
    ErrorResponse,
    FlightOut,
    EnvelopeOut,
    ScenarioOut,
    TomlOut,
    SavedOut,
    FilesOut,
    JobOut,
    ControlsOut,
)


def api_schema() -> dict[str, Any]:
    """JSON schema (draft 2020-12) of every message, all under ``$defs``."""
    pairs: list[tuple[type[BaseModel], Literal["validation", "serialization"]]] = [
        (m, "validation") for m in REQUESTS
    ]
    pairs += [(m, "serialization") for m in RESPONSES]
    _, schema = models_json_schema(pairs, title="birdflight studio API")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    return schema
