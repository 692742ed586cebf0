"""The studio's server without a browser: the API schema the page uses is the server's, the
controls cover every scenario field, and bad input of every kind gets a readable error (never
a crash, never a silently ignored value)."""

from __future__ import annotations

import asyncio
import copy
import json
import math
import os
import subprocess
import time
from pathlib import Path

import httpx
import numpy as np
import pytest

from birdflight.core.columns import columns_of
from birdflight.core.flight import FlightError
from birdflight.core.params import Scenario
from birdflight.scenario import ScenarioError, dumps, from_dict, load, loads, to_dict
from birdflight.studio import controls, server, service, typegen
from birdflight.studio.api import api_schema
from birdflight.studio.server import running

from .conftest import ROOT, SCENARIOS

WEB = ROOT / "src/birdflight/studio/web"
TOKEN = "studio-test-token"


def studio_client(url: str, timeout: float = 60) -> httpx.Client:
    """A client of the studio at ``url`` as its page is: the token and the studio's Origin."""
    return httpx.Client(
        base_url=url, timeout=timeout, headers={"X-Birdflight-Token": TOKEN, "Origin": url}
    )


@pytest.fixture(scope="module")
def client(root: Path):
    """The studio on a free port of 127.0.0.1 (a thread of this process), over real HTTP."""
    with running(root / "scenarios/eagle_moment.toml", roots=[root], token=TOKEN) as url:
        with studio_client(url) as c:
            yield c


@pytest.fixture(scope="module")
def moment(client: httpx.Client) -> dict:
    return client.get("/api/initial").json()["scenario"]


def _changed(scn: dict, section: str, key: str, value: object) -> dict:
    out = copy.deepcopy(scn)
    out.setdefault(section, {})[key] = value
    return out


# --- the schema the page compiles against and checks answers with ---------------------------


def test_page_schema_and_types_match_the_server():
    """web/src/generated/ is what the pydantic models give now (else: run typegen)."""
    assert typegen.stale() == [], "run `python -m birdflight.studio.typegen`"
    schema = json.loads((typegen.GENERATED / "api.schema.json").read_text())
    assert schema == json.loads(json.dumps(api_schema()))
    ts = (typegen.GENERATED / "api.ts").read_text()
    for name in ("FlightOut", "ErrorResponse", "SimulateRequest", "ControlsOut", "JobOut"):
        assert f"export interface {name} " in ts


def test_page_typechecks_with_tsc():
    """``tsc --noEmit`` over the page's TypeScript (needs scripts/setup.sh full: npm ci)."""
    tsc = WEB / "node_modules/.bin/tsc"
    assert tsc.exists(), "run scripts/setup.sh full (npm ci in src/birdflight/studio/web)"
    res = subprocess.run(
        [str(tsc), "--noEmit", "-p", str(WEB)], capture_output=True, text=True, timeout=180
    )
    assert res.returncode == 0, res.stdout + res.stderr


def test_typegen_translates_schema_constructs():
    ts = typegen._ts
    assert ts({"anyOf": [{"type": "number"}, {"type": "null"}]}) == "number | null"
    assert ts({"type": "array", "prefixItems": [{"type": "number"}, {"type": "number"}]}) == (
        "[number, number]"
    )
    assert ts({"enum": ["a", 1]}) == '"a" | 1'
    assert ts({"type": "object", "additionalProperties": {"type": "integer"}}) == (
        "Record<string, number>"
    )
    assert ts({"$ref": "#/$defs/Problem"}) == "Problem"


# --- controls generated from the scenario's JSON schema --------------------------------------


def _file_keys(data: dict, prefix: str = "") -> set[str]:
    keys = set()
    for k, v in data.items():
        path = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and k != "pose":
            keys |= _file_keys(v, path)
        else:
            keys.add(path)
    return keys


def test_every_scenario_field_has_a_control():
    """Every key of a full scenario file (phases and targets have panels of their own; the
    wind's [[wind.thermals]], an array of tables like phases, has no panel yet: the page keeps
    a loaded file's thermals as they are)."""
    scn = Scenario(control={"cg_shift_limit": 0.2, "free_setpoint": 0.1})  # type: ignore[arg-type]
    keys = _file_keys({k: v for k, v in to_dict(scn).items() if k not in ("phases", "targets")})
    keys.discard("wind.thermals")
    have = controls.all_keys()
    optional = {
        c.key for g in controls.groups() for c in g.controls if c.optional
    }  # left out of to_dict when None
    assert keys - have == set()
    assert optional >= {"aero.lift_slope", "control.cg_shift_limit", "simulation.min_altitude"}
    phase, pose = controls.phase_controls()
    assert {c.key for c in phase} >= {"start", "mode", "blend", "profile_drag"}
    assert len(pose) == 6 and all(c.key.startswith("pose.") and c.unit == "deg" for c in pose)


def test_controls_carry_units_ranges_and_the_papers_values():
    by_key = {c.key: c for g in controls.groups() for c in g.controls}
    f = by_key["beat.frequency"]
    assert (f.unit, f.paper, f.paper_source, f.default) == ("Hz", 2.4, "Table 1", 2.4)
    assert f.minimum is not None and f.maximum is not None and 0 <= f.minimum < 2.4 < f.maximum
    lo = ">" if f.exclusive_minimum else ">="
    assert f.allowed == f"{lo} {f.minimum:.6g} and <= {f.maximum:.6g} Hz"
    a = by_key["beat.flap_amplitude_secondaries_deg"]  # an angle: degrees, under *_deg
    assert (a.unit, a.minimum, a.maximum, a.paper) == ("deg", 0.0, 90.0, 45.0)
    assert by_key["aero.stall"].paper is False  # Aero.paper(): the paper's model has no stall
    assert by_key["control.model"].choices == ["handcrafted", "moment", "sweep"]
    assert set(controls.PAPER) <= set(by_key), "a PAPER key no longer names a control"
    titles = [g.title for g in controls.groups()]
    assert titles[:6] == ["Scenario", "Bird", "Wing", "Beating", "Aerodynamics", "Control"]
    for c in by_key.values():
        if c.kind in ("number", "integer"):
            assert c.slider_min is not None and c.slider_max is not None
            assert c.slider_min < c.slider_max, c.key


def test_controls_say_which_model_they_belong_to_and_the_papers_symbol():
    by_key = {c.key: c for g in controls.groups() for c in g.controls}
    phase = {c.key for c in controls.phase_controls()[0]}
    assert set(controls.SHOW_WHEN) <= set(by_key)
    assert set(controls.SYMBOLS) | set(controls.LABELS) <= set(by_key) | phase
    model = "control.model"
    assert by_key["control.body_angle_deg"].show_when == {model: ["handcrafted"]}
    assert by_key["control.moment_kp"].show_when == {model: ["moment"]}
    for k in ("sweep_kp", "cg_shift_e", "cg_shift_limit", "sweep_limits_deg"):
        assert by_key[f"control.{k}"].show_when == {model: ["sweep"]}, k
    assert by_key["control.search_trials"].show_when == {
        model: ["moment", "sweep"],
        "control.search": ["closest"],
    }
    assert by_key["control.target_radius"].show_when == {}  # every model reports targets
    kp = by_key["control.moment_kp"]
    assert (kp.label, kp.symbol) == ("Proportional gain", "k_p/I")
    for c in by_key.values():  # the symbol is a hint beside the label, not in it
        if c.symbol:
            assert c.symbol not in c.label.split(), c.key


# --- the round trip ----------------------------------------------------------------------------


def test_simulate_answers_the_flight_and_its_report(client: httpx.Client, moment: dict):
    r = client.post("/api/simulate", json={"scenario": moment})
    assert r.status_code == 200, r.text
    f = r.json()
    direct = service.fly(loads(dumps(load(SCENARIOS / "eagle_moment.toml"))))
    assert [t["closest_distance_m"] for t in f["targets"]] == [
        t.to_dict()["closest_distance_m"] for t in direct.targets
    ]
    assert f["search"]["cycles"] == direct.search["cycles"]
    assert len(f["series"]["t"]) == len(direct.t) and f["stride"] == 1
    assert f["series"]["x"][-1] == pytest.approx(direct.x[-1], rel=1e-5)
    assert from_dict(f["scenario"]) == loads(dumps(load(SCENARIOS / "eagle_moment.toml")))
    glb = client.get(f["downloads"]["glb"])
    assert glb.status_code == 200 and glb.content[:4] == b"glTF"
    csv = client.get(f["downloads"]["csv"])
    assert csv.status_code == 200 and csv.text.startswith("t,x,y,")
    for r, ext, media in ((glb, "glb", "model/gltf-binary"), (csv, "csv", "text/csv")):
        assert r.headers["content-type"].startswith(media)
        assert r.headers["content-disposition"] == f'attachment; filename="eagle_moment.{ext}"'
    assert len(csv.text.strip().splitlines()) == len(direct.t) + 1


def _animation(data: bytes) -> tuple[dict, dict[str, np.ndarray]]:
    """``animation.bin`` (api.ANIMATION_FORMAT) read back: its header and arrays."""
    import struct

    assert data[:4] == b"BFAN"
    version, h = struct.unpack_from("<II", data, 4)
    assert version == 1 and h % 4 == 0
    head = json.loads(data[12 : 12 + h])
    n, j = head["frames"], len(head["joints"])
    body = np.frombuffer(data, "<f4", offset=12 + h)
    assert len(body) == n * (1 + 3 + 4 + 4 * j)  # nothing more, nothing less
    cut = np.cumsum([n, 3 * n, 4 * n])
    times, tr, rot, joints = np.split(body, cut)
    return head, {
        "times": times,
        "translation": tr.reshape(n, 3),
        "rotation": rot.reshape(n, 4),
        "joints": joints.reshape(j, n, 4),
    }


def test_animation_payload_is_the_glb_flight_animation(client: httpx.Client, moment: dict):
    """animation.bin carries the .glb's own ``flight`` keys (bit for bit), without the mesh and textures;
    the geometry key changes with the bird's feathers and not with its course."""
    import pygltflib

    f = client.post("/api/simulate", json={"scenario": moment}).json()
    r = client.get(f["downloads"]["animation"])
    assert r.status_code == 200 and r.headers["content-type"] == "application/octet-stream"
    head, a = _animation(r.content)
    glb = client.get(f["downloads"]["glb"]).content
    doc = pygltflib.GLTF2.load_from_bytes(glb)
    blob = doc.binary_blob()
    assert head["geometry_key"] == f["geometry_key"] and head["flight_id"] == f["flight_id"]
    assert head["fps"] == doc.scenes[0].extras["frame_rate_fps"]
    assert len(r.content) < 0.6 * len(glb)  # no mesh, skin, textures or other animations
    nodes = {n.name: i for i, n in enumerate(doc.nodes)}
    anim = next(x for x in doc.animations if x.name == "flight")

    def keys(node: str, path: str) -> tuple[np.ndarray, np.ndarray]:
        ch = next(
            c for c in anim.channels if c.target.node == nodes[node] and c.target.path == path
        )
        s = anim.samplers[ch.sampler]

        def acc(i: int) -> np.ndarray:
            ac = doc.accessors[i]
            view = doc.bufferViews[ac.bufferView]
            width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[ac.type]
            arr = np.frombuffer(blob, "<f4", ac.count * width, view.byteOffset or 0)
            return arr.reshape(ac.count, width).squeeze()

        return acc(s.input), acc(s.output)

    t, tr = keys(head["rig"], "translation")
    assert len(t) == head["frames"] > 500  # the whole 13 s flight at 50 fps
    np.testing.assert_array_equal(a["times"], t)
    np.testing.assert_array_equal(a["translation"], tr)
    np.testing.assert_array_equal(a["rotation"], keys(head["rig"], "rotation")[1])
    assert "wing.R.wrist" in head["joints"] and len(head["joints"]) == len(anim.channels) - 2
    for k, name in enumerate(head["joints"]):
        np.testing.assert_array_equal(a["joints"][k], keys(name, "rotation")[1], err_msg=name)
    wrist = a["joints"][head["joints"].index("wing.R.wrist")]
    assert np.ptp(wrist, axis=0).max() > 0.05  # the wing beats in it
    # The key: the same for a moved target, another for a bigger bird.
    moved = copy.deepcopy(moment)
    moved["targets"][0] = [moved["targets"][0][0], moved["targets"][0][1] + 2.0]
    g = client.post("/api/simulate", json={"scenario": moved}).json()
    assert g["geometry_key"] == f["geometry_key"] and g["flight_id"] != f["flight_id"]
    _, b = _animation(client.get(g["downloads"]["animation"]).content)
    m = min(len(a["times"]), len(b["times"]))
    assert np.abs(b["translation"][:m] - a["translation"][:m]).max() > 0.5  # another path
    n_sec = moment.get("appearance", {}).get("secondaries", 14)
    fewer = _changed(moment, "appearance", "secondaries", n_sec - 2)  # another mesh
    h = client.post("/api/simulate", json={"scenario": fewer})
    assert h.status_code == 200, h.text
    assert h.json()["geometry_key"] != f["geometry_key"]
    assert client.get("/api/flights/feedbeef/animation.bin").status_code == 404


def test_a_mass_edit_keeps_the_bird_and_a_span_edit_keeps_its_textures(
    client: httpx.Client, moment: dict
):
    """The mass moves the flight, not the mesh: the geometry key stays (the page re-animates
    the bird it holds). The hand's span is another mesh with the same images: a new geometry
    key, the same texture key, and bird.glb is the flight's .glb with one-pixel images. The
    answer's headers carry the flight's id and keys (the page fetches the bird on them)."""
    import pygltflib

    from birdflight.studio.server import FLIGHT_HEADERS

    f = client.post("/api/simulate", json={"scenario": moment})
    assert {h: f.headers[h] for h in FLIGHT_HEADERS.values()} == {
        h: f.json()[k] for k, h in FLIGHT_HEADERS.items()
    }
    f = f.json()
    mass = moment.get("bird", {}).get("mass", 4.0)
    heavier = client.post(
        "/api/simulate", json={"scenario": _changed(moment, "bird", "mass", mass * 1.05)}
    ).json()
    assert heavier["ok"] and heavier["geometry_key"] == f["geometry_key"]
    assert heavier["texture_key"] == f["texture_key"]
    assert heavier["summary"] != f["summary"]  # another flight
    span = moment.get("wing", {}).get("semispan_primaries", 0.7)
    longer = client.post(
        "/api/simulate",
        json={"scenario": _changed(moment, "wing", "semispan_primaries", span + 0.05)},
    ).json()
    assert longer["geometry_key"] != f["geometry_key"]
    assert longer["texture_key"] == f["texture_key"]
    paler = client.post(
        "/api/simulate", json={"scenario": _changed(moment, "appearance", "plumage", "#806040")}
    ).json()
    assert paler["texture_key"] != f["texture_key"]
    full = client.get(longer["downloads"]["glb"])
    bare = client.get(longer["downloads"]["glb_untextured"])
    assert bare.status_code == 200 and bare.headers["content-type"] == "model/gltf-binary"
    a, b = (
        pygltflib.GLTF2.load_from_bytes(full.content),
        pygltflib.GLTF2.load_from_bytes(bare.content),
    )
    assert b.scenes[0].extras["texture_key"] == longer["texture_key"]
    assert b.scenes[0].extras["textures"] == "placeholders"
    assert len(bare.content) < len(full.content) - 200_000
    assert [n.name for n in a.nodes] == [n.name for n in b.nodes]
    assert client.get("/api/flights/feedbeef/bird.glb").status_code == 404


def test_handcrafted_flight_has_no_search(client: httpx.Client, root: Path):
    scn = client.post("/api/open", json={"path": "scenarios/eagle_handcrafted.toml"}).json()
    r = client.post("/api/simulate", json={"scenario": scn["scenario"]})
    assert r.status_code == 200 and r.json()["search"] is None


@pytest.mark.parametrize(
    ("section", "key", "value", "where", "words"),
    [
        (
            "beat",
            "frequency",
            -1,
            "beat.frequency",
            ["-1 Hz", "greater than 0", "> 0 and <= 50 Hz"],
        ),
        ("beat", "frequency", "fast", "beat.frequency", ["'fast'", "valid number"]),
        (
            "beat",
            "flap_amplitude_secondaries_deg",
            120,
            "beat.flap_amplitude_secondaries_deg",
            ["120", "deg", "<= 90 deg"],
        ),
        ("beat", "frequency", None, "beat.frequency", ["None", "valid number"]),
        (
            "bird",
            "wing_mass_fraction",
            0.49,
            "bird.wing_mass_fraction",  # a check across fields: shown at the first one named
            ["2*wing_mass_fraction + head_mass_fraction must be below 1"],
        ),
        ("control", "bracket_deg", [10, -10], "control.bracket_deg", ["low < high"]),
        (
            "beat",
            "frequency",
            5.0,
            "beat.twist_change_time",
            ["twist_change_time = 0.05 s must be at most half"],
        ),
        ("beat", "flapping", 1, "beat.flapping", ["unknown key"]),
        ("control", "model", "autopilot", "control.model", ["'autopilot'", "handcrafted"]),
    ],
)
def test_bad_value_is_answered_with_the_scenario_files_message(
    client: httpx.Client,
    moment: dict,
    section: str,
    key: str,
    value: object,
    where: str,
    words: list[str],
):
    bad = _changed(moment, section, key, value)
    r = client.post("/api/simulate", json={"scenario": bad})
    assert r.status_code == 200 and r.json()["ok"] is False  # an answer about the scenario
    err = r.json()["error"]
    assert err["kind"] == "scenario"
    with pytest.raises(ScenarioError) as direct:
        from_dict(bad, "studio")
    assert err["message"] == str(direct.value)  # the same validation as scenario files
    _problems_are_the_errors(direct.value, err, where)


def _problems_are_the_errors(direct: ScenarioError, err: dict, where: str) -> None:
    """The answer's problems are the ScenarioError's structured problems, field for field
    (no text parsed); an error without them is one problem holding its whole message."""
    structured = getattr(direct, "problems", None)
    if not structured:
        assert [(p["key"], p["message"]) for p in err["problems"]] == [("", str(direct))]
        return
    assert [p["key"] for p in err["problems"]] == [p.key for p in structured][:50]
    assert any(p["key"] == where for p in err["problems"]), (where, err["problems"])
    for mine, theirs in zip(err["problems"], structured, strict=False):
        assert theirs.message in mine["message"]
        assert mine["line"] == theirs.line and mine["allowed"] == theirs.allowed


def test_phase_problem_is_attached_to_the_phases(client: httpx.Client, moment: dict):
    bad = copy.deepcopy(moment)
    bad["phases"][1]["start"] = 0.1
    err = client.post("/api/simulate", json={"scenario": bad}).json()["error"]
    assert "before the blend" in err["message"]
    with pytest.raises(ScenarioError) as direct:
        from_dict(bad, "studio")
    _problems_are_the_errors(direct.value, err, "phases[1].start")
    bad = copy.deepcopy(moment)
    bad["targets"][2] = [1.0, "high"]
    err = client.post("/api/simulate", json={"scenario": bad}).json()["error"]
    with pytest.raises(ScenarioError) as direct:
        from_dict(bad, "studio")
    _problems_are_the_errors(direct.value, err, "targets[2][1]")


def test_blown_up_simulation_is_an_error_and_the_server_goes_on(client: httpx.Client, moment: dict):
    r = client.post("/api/simulate", json={"scenario": _changed(moment, "initial", "speed", 0.0)})
    assert r.status_code == 200 and r.json()["ok"] is False
    err = r.json()["error"]
    assert err["kind"] == "flight" and "blew up" in err["message"] and "tumbled" in err["message"]
    assert client.post("/api/simulate", json={"scenario": moment}).status_code == 200


def test_a_crash_inside_the_simulation_is_an_error_response(
    client: httpx.Client, moment: dict, monkeypatch: pytest.MonkeyPatch
):
    def broken(*a: object, **k: object) -> None:
        raise ZeroDivisionError("inside the kernel")

    monkeypatch.setattr(service, "fly", broken)
    r = client.post("/api/simulate", json={"scenario": moment})
    assert r.status_code == 500
    assert r.json()["error"]["message"] == "internal error: ZeroDivisionError: inside the kernel"


def test_size_and_time_are_bounded(
    client: httpx.Client, moment: dict, monkeypatch: pytest.MonkeyPatch
):
    long = copy.deepcopy(moment)
    long["simulation"] = {"dt": 0.001, "duration": 600.0}
    err = client.post("/api/simulate", json={"scenario": long}).json()["error"]
    assert err["kind"] == "limit"
    assert {p["key"] for p in err["problems"]} == {"simulation.duration", "simulation.dt"}
    assert "600000 steps" in err["message"]
    heavy = copy.deepcopy(moment)
    heavy["simulation"] = {"dt": 0.001, "duration": 12.0}
    heavy["control"].update(cycle_time=10.0, max_iterations=200)
    err = client.post("/api/simulate", json={"scenario": heavy}).json()["error"]
    assert err["kind"] == "limit" and "control cycle" in err["message"]
    wide = copy.deepcopy(moment)
    wide["simulation"] = {"dt": 0.0002, "duration": 4.0}
    wide["control"].update(search="closest", horizon=10.0, search_trials=32)
    err = client.post("/api/simulate", json={"scenario": wide}).json()["error"]
    assert err["kind"] == "limit" and "50000 steps of horizon x 32 trials" in err["message"]
    assert {p["key"] for p in err["problems"]} == {"control.horizon", "control.search_trials"}
    many = copy.deepcopy(moment)
    many["targets"] = [[-10.0 * i, 30.0] for i in range(1, 100)]
    assert (
        client.post("/api/simulate", json={"scenario": many}).json()["error"]["problems"][0]["key"]
        == "targets"
    )

    # A simulation past its time limit is stopped at the next progress report.
    monkeypatch.setattr(service.LIMITS, "simulation_timeout_s", 0.0)
    t0 = time.perf_counter()
    r = client.post("/api/simulate", json={"scenario": moment})
    assert r.status_code == 200 and r.json()["error"]["kind"] == "timeout"
    assert time.perf_counter() - t0 < 2.0


@pytest.mark.parametrize(
    ("body", "ctype", "status", "words"),
    [
        (b'{"scenario": {"simulation": {"dt": NaN}}}', "application/json", 400, "NaN"),
        (b'{"scenario": ', "application/json", 400, "not valid JSON"),
        (b'{"scenario": {}, "extra": 1}', "application/json", 422, "extra"),
        (b'{"scenario": []}', "application/json", 422, "scenario"),
        (b"scenario=1", "application/x-www-form-urlencoded", 415, "JSON"),
        (b"[" * 10 + b"1" + b"]" * 10, "application/json", 422, "SimulateRequest"),
    ],
)
def test_malformed_requests(client: httpx.Client, body: bytes, ctype: str, status: int, words: str):
    r = client.post("/api/simulate", content=body, headers={"content-type": ctype})
    assert r.status_code == status
    assert r.json()["ok"] is False and words in r.json()["error"]["message"]


def test_request_body_size_is_limited(client: httpx.Client):
    big = b'{"scenario": {"name": "' + b"x" * 1_100_000 + b'"}}'
    r = client.post("/api/simulate", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and r.json()["error"]["kind"] == "limit"


def test_small_answers_are_not_held_back(client: httpx.Client, monkeypatch: pytest.MonkeyPatch):
    """The listening socket says TCP, so asyncio turns Nagle's algorithm off on each accepted
    connection: a small answer (head and body written apart) is not held for the client's
    delayed ACK (it was 44 ms for every GET). Checked on the studio's own accepted socket, not
    by timing a request (a timed check breaks on a shared machine)."""
    import socket

    sock = server.bind(0)
    try:
        assert sock.proto == socket.IPPROTO_TCP
    finally:
        sock.close()
    seen: list[int] = []
    made = server._Protocol.connection_made

    def spy(self: server._Protocol, transport: asyncio.Transport) -> None:
        accepted = transport.get_extra_info("socket")
        seen.append(accepted.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY))
        made(self, transport)

    monkeypatch.setattr(server._Protocol, "connection_made", spy)
    with studio_client(str(client.base_url).rstrip("/")) as fresh:  # a new connection
        assert fresh.get("/api/files").status_code == 200
    assert seen and all(flag != 0 for flag in seen), seen


def test_unknown_routes_flights_and_hosts(client: httpx.Client):
    assert client.get("/api/nothing").json()["error"]["kind"] == "not_found"
    r = client.get("/api/flights/feedbeef/flight.glb")
    assert r.status_code == 404 and "no flight" in r.json()["error"]["message"]
    assert client.get("/api/controls", headers={"host": "evil.example"}).status_code == 400


# --- files: inside the roots only --------------------------------------------------------------


def test_open_lists_and_reads_scenario_files_inside_the_root(client: httpx.Client, root: Path):
    files = client.get("/api/files").json()["files"]
    assert "scenarios/eagle_moment.toml" in files and "scenarios/eagle_sweep.toml" in files
    out = client.post("/api/open", json={"path": "scenarios/eagle_sweep.toml"}).json()
    assert out["source"] == "scenarios/eagle_sweep.toml"
    assert out["scenario"]["control"]["model"] == "sweep"
    absolute = client.post("/api/open", json={"path": str(root / "scenarios/eagle_moment.toml")})
    assert absolute.status_code == 200


@pytest.mark.parametrize(
    ("path", "words"),
    [
        ("../../etc/passwd.toml", "outside the scenario folder"),
        ("/etc/passwd.toml", "outside the scenario folder"),
        ("scenarios/../../x.toml", "outside the scenario folder"),
        ("link/hostname.toml", "link is a symbolic link"),
        ("~/.bashrc.toml", "'~' is not expanded"),
        (".hidden/x.toml", "hidden"),
    ],
)
def test_paths_cannot_leave_the_root(client: httpx.Client, root: Path, path: str, words: str):
    link = root / "link"
    if not link.exists():
        os.symlink("/etc", link)
    r = client.post("/api/open", json={"path": path})
    assert r.status_code == 403 and r.json()["error"]["kind"] == "path"
    assert words in r.json()["error"]["message"], r.json()
    w = client.post("/api/save", json={"scenario": {}, "path": path.replace("passwd", "x")})
    assert w.status_code == 403 and words in w.json()["error"]["message"]
    assert w.json()["error"]["message"].startswith("cannot save")
    assert not Path("/etc/x.toml").exists()


def test_open_reports_a_bad_file(client: httpx.Client, root: Path):
    (root / "broken.toml").write_text("[beat]\nfrequency = -2\n")
    err = client.post("/api/open", json={"path": "broken.toml"}).json()["error"]
    assert err["kind"] == "scenario" and "frequency" in err["message"]
    with pytest.raises(ScenarioError) as direct:
        loads("[beat]\nfrequency = -2\n", "broken.toml")
    _problems_are_the_errors(direct.value, err, "beat.frequency")
    assert client.post("/api/open", json={"path": "missing.toml"}).status_code == 404


def test_save_writes_toml_that_loads_back(client: httpx.Client, root: Path, moment: dict):
    edited = _changed(moment, "beat", "frequency", 2.2)
    r = client.post("/api/save", json={"scenario": edited, "path": "designs/../mine.toml"})
    assert r.status_code == 200, r.text
    assert r.json()["path"] == "mine.toml"
    assert load(root / "mine.toml") == from_dict(edited)
    again = client.post("/api/save", json={"scenario": edited, "path": "mine.toml"})
    assert again.status_code == 409 and "confirm to replace" in again.json()["error"]["message"]
    ok = client.post("/api/save", json={"scenario": edited, "path": "mine.toml", "overwrite": True})
    assert ok.status_code == 200
    txt = client.post("/api/save", json={"scenario": edited, "path": "mine.txt"})
    assert txt.status_code == 400
    toml = client.post("/api/toml", json={"scenario": edited}).json()
    assert toml["filename"] == "eagle_moment.toml" and loads(toml["toml"]) == from_dict(edited)


def test_parse_validates_uploaded_text(client: httpx.Client):
    good = (SCENARIOS / "eagle_handcrafted.toml").read_text()
    out = client.post("/api/parse", json={"toml": good, "name": "../../up.toml"}).json()
    assert out["scenario"]["name"] == "eagle_handcrafted"
    err = client.post("/api/parse", json={"toml": "x = [", "name": "up.toml"}).json()["error"]
    assert err["kind"] == "scenario" and "broken TOML" in err["message"]


# --- tabs at once ------------------------------------------------------------------------------


def test_concurrent_simulations_from_several_tabs(root: Path, moment: dict):
    """Four clients at once over real HTTP; each gets its own flight."""
    import concurrent.futures

    with running(root / "scenarios/eagle_moment.toml", roots=[root], token=TOKEN) as url:

        def one(k: int) -> tuple[int, float]:
            scn = _changed(moment, "simulation", "duration", 9.0 + k)
            with studio_client(url, timeout=30) as c:
                r = c.post("/api/simulate", json={"scenario": scn})
                return r.status_code, r.json()["summary"]["duration_s"]

        with concurrent.futures.ThreadPoolExecutor(4) as pool:
            results = list(pool.map(one, range(4)))
    assert [s for s, _ in results] == [200] * 4
    assert [v for _, v in results] == pytest.approx([9.0, 10.0, 11.0, 12.0])


# --- the MP4, in the background ----------------------------------------------------------------


def test_video_job_renders_in_the_background_with_progress(client: httpx.Client, moment: dict):
    short = copy.deepcopy(moment)
    short["simulation"]["duration"] = 0.3
    fid = client.post("/api/simulate", json={"scenario": short}).json()["flight_id"]
    job = client.post(f"/api/flights/{fid}/video", json={"fps": 10}).json()
    assert job["state"] == "running" and job["frames_total"] == 4
    busy = client.post(f"/api/flights/{fid}/video", json={"fps": 10})
    assert busy.status_code == 429
    deadline = time.time() + 120
    while job["state"] == "running" and time.time() < deadline:
        time.sleep(0.5)
        job = client.get(f"/api/jobs/{job['job_id']}").json()
    assert job["state"] == "done", job
    assert job["frames_done"] == 4 and job["size_bytes"] > 1000
    mp4 = client.get(job["url"])
    assert mp4.status_code == 200 and mp4.content[4:8] == b"ftyp"
    too_long = client.post(f"/api/flights/{fid}/video", json={"fps": 60})
    assert too_long.status_code == 422  # not one of 10, 25, 50


def test_video_job_can_be_cancelled(client: httpx.Client, moment: dict):
    fid = client.post("/api/simulate", json={"scenario": moment}).json()["flight_id"]
    job = client.post(f"/api/flights/{fid}/video", json={"fps": 25}).json()
    out = client.post(f"/api/jobs/{job['job_id']}/cancel").json()
    assert out["state"] == "cancelled"
    assert client.get(f"/api/jobs/{job['job_id']}/flight.mp4").status_code == 404


def test_warm_up_survives_a_scenario_that_blows_up():
    svc = service.Service()
    scn = from_dict(
        {
            "initial": {"climb_angle_deg": -89.0, "body_angle_deg": 60.0, "speed": 20.0},
            "control": {"model": "moment"},
            "targets": [[50.0, 0.0]],
        }
    )
    with pytest.raises(FlightError):
        service.fly(scn)
    assert svc.warm_up(scn) >= 0.0


def test_cli_studio_command_checks_the_scenario_first(tmp_path: Path):
    from typer.testing import CliRunner

    from birdflight.cli import app

    bad = tmp_path / "bad.toml"
    bad.write_text("[beat]\nfrequency = 0\n")
    res = CliRunner().invoke(app, ["studio", str(bad), "--no-browser"])
    assert res.exit_code == 2
    assert "beat.frequency = 0 Hz" in res.output
    res = CliRunner().invoke(app, ["studio", "--help"])
    assert res.exit_code == 0 and "--port" in res.output and "127.0.0.1" in res.output
    res = CliRunner().invoke(app, ["studio", "--port", "99999", "--no-browser"])
    assert res.exit_code != 0 and res.exception is None or isinstance(res.exception, SystemExit)
    assert "cannot start the studio: port 99999" in res.output and "Traceback" not in res.output


# --- the envelope (/api/envelope): the side view's region and each target's verdict ----------


def test_envelope_answers_the_region_and_the_cores_verdicts(client: httpx.Client, moment: dict):
    from birdflight.core import envelope as E

    r = client.post("/api/envelope", json={"scenario": moment})
    assert r.status_code == 200, r.text
    e = r.json()
    assert e["ok"] is True and len(e["region"]) > 10
    assert e["region"][0] == e["region"][-1] == list(moment["initial"]["position"])
    assert [leg["verdict"] for leg in e["legs"]] == ["reachable"] * 4
    # P2 dragged 60 m above P1: out of reach, with the core's own words.
    far = copy.deepcopy(moment)
    far["targets"][1] = [-55.0, 90.0]
    e2 = client.post("/api/envelope", json={"scenario": far}).json()
    scn = from_dict(far)
    direct = E.course(scn)
    assert [leg["verdict"] for leg in e2["legs"]] == [leg.verdict for leg in direct]
    assert e2["legs"][1]["verdict"] == "out of reach"
    assert e2["legs"][1]["cause"] == direct[1].cause and "needs a" in direct[1].cause
    assert e2["legs"][1]["target_m"] == [-55.0, 90.0] and e2["targets"][1] == [-55.0, 90.0]
    assert e2["figures"]["best_climb_deg"] == pytest.approx(
        np.degrees(E.envelope(scn).best_climb), abs=0.01
    )
    # The region depends on all but the targets: cached across a drag, new for another bird.
    assert e2["region_key"] == e["region_key"] and e2["timing"]["region_ms"] == 0.0
    heavy = _changed(moment, "bird", "mass", 5.0)
    e3 = client.post("/api/envelope", json={"scenario": heavy}).json()
    assert e3["ok"] and e3["region_key"] != e["region_key"] and e3["region"] != e["region"]


def test_envelope_judges_a_course_control_flight_in_3d(client: httpx.Client, root: Path):
    """eagle_turns flies a square under course control: the verdicts are the 3-D ones
    (``course_3d``), which find every corner within reach, where the planar ``course`` calls
    the third "behind the bird's direction of flight"; no leg draws a path in the side view
    (its path lies in the plane unrolled along the ground track)."""
    from birdflight.core import envelope as E

    scn = load(root / "scenarios/eagle_turns.toml")
    e = client.post("/api/envelope", json={"scenario": to_dict(scn)}).json()
    assert e["ok"] is True, e
    assert [leg["verdict"] for leg in e["legs"]] == [leg.verdict for leg in E.course_3d(scn)]
    assert all(leg["verdict"] != "out of reach" for leg in e["legs"])
    assert "behind" in E.course(scn)[2].cause  # what the studio showed before
    assert all(leg["path"] == [] for leg in e["legs"])


def test_a_flight_carries_its_thermals_where_the_bird_met_them(client: httpx.Client, root: Path):
    """eagle_thermal circles a drifting thermal: the flight's ``thermals`` give, at each series
    sample, an axis that the bird circles (its distance from it stays within the circling
    band's 33-37 m at every sample after 10 s) and the updraft's r2 at the bird's height,
    which holds that circle; a flight without thermals carries none."""
    scn = load(root / "scenarios/eagle_thermal.toml")
    out = client.post("/api/simulate", json={"scenario": to_dict(scn)}).json()
    assert out["ok"] is True, out
    (th,) = out["thermals"]
    s = out["series"]
    n = len(s["t"])
    assert len(th["axis_x_m"]) == len(th["axis_z_m"]) == len(th["core_radius_m"]) == n
    late = [i for i in range(n) if s["t"][i] >= 10.0]
    d = [math.hypot(s["x"][i] - th["axis_x_m"][i], s["z"][i] - th["axis_z_m"][i]) for i in late]
    assert 33.0 < min(d) and max(d) < 37.0, (min(d), max(d))
    assert all(r is not None and r > max(d) for r in th["core_radius_m"])
    assert th["axis_x_m"][-1] != th["axis_x_m"][0]  # it drifts with the wind
    plain = client.post(
        "/api/simulate", json={"scenario": to_dict(load(root / "scenarios/eagle_moment.toml"))}
    )
    assert plain.json()["thermals"] == []


@pytest.mark.parametrize(
    ("body", "status", "words"),
    [
        (b'{"scenario": ', 400, "not valid JSON"),
        (b'{"scenario": {"simulation": {"dt": NaN}}}', 400, "NaN"),
        (b"{}", 422, "scenario: Field required"),
        (b'{"scenario": {}, "extra": 1}', 422, "extra"),
        (b'{"scenario": 3}', 422, "EnvelopeRequest"),
    ],
)
def test_envelope_refuses_a_malformed_request(
    client: httpx.Client, body: bytes, status: int, words: str
):
    r = client.post("/api/envelope", content=body, headers={"content-type": "application/json"})
    assert r.status_code == status
    assert r.json()["ok"] is False and words in r.json()["error"]["message"]


def test_envelope_of_a_bad_or_unflyable_scenario_is_a_clear_answer(
    client: httpx.Client, moment: dict
):
    """A bad value is answered as /api/simulate answers it (ok: false, the key named; an answer
    about the scenario, so HTTP 200, as every scenario answer of the API); a bird that holds no
    level flight gets the core's reason in numbers; the server answers on."""
    bad = _changed(moment, "bird", "mass", -1.0)
    r = client.post("/api/envelope", json={"scenario": bad})
    assert r.status_code == 200 and r.json()["ok"] is False
    err = r.json()["error"]
    assert err["kind"] == "scenario" and err["problems"][0]["key"] == "bird.mass"
    lead = _changed(moment, "bird", "mass", 40.0)
    err = client.post("/api/envelope", json={"scenario": lead}).json()["error"]
    assert err["kind"] == "envelope" and "no flight envelope for this bird" in err["message"]
    assert "cannot hold level flight" in err["message"]
    # A start at rest is outside the envelope model's range: said so, not a 500.
    rest = _changed(moment, "initial", "speed", 0.0)
    r = client.post("/api/envelope", json={"scenario": rest})
    assert r.status_code == 200 and r.json()["error"]["kind"] == "envelope"
    assert "cannot judge this scenario's course" in r.json()["error"]["message"]
    assert client.post("/api/envelope", json={"scenario": moment}).json()["ok"] is True


def test_controls_say_each_models_default_search(client: httpx.Client):
    got = client.get("/api/controls").json()["default_search"]
    assert got == {"handcrafted": "line", "moment": "energy", "sweep": "energy"}
    assert Scenario.model_validate({"control": {"model": "moment"}}).control.search == got["moment"]


def test_the_ground_is_the_videos_meadow(client: httpx.Client):
    """/api/ground.png is one tile of the video's meadow (export.video.ground_texture), pixel
    for pixel, at the studio's size."""
    import io

    from PIL import Image

    from birdflight.export.video import ground_texture

    r = client.get("/api/ground.png")
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    img = np.asarray(Image.open(io.BytesIO(r.content)).convert("RGB"))
    assert img.shape == (service.GROUND_PIXELS, service.GROUND_PIXELS, 3)
    np.testing.assert_array_equal(img, ground_texture(service.GROUND_PIXELS))


# --- flights in 3-D ---------------------------------------------------------------------------


def sixdof(scn: dict) -> dict:
    """The moment scenario flown as a rigid body in 3-D, its nose 10 deg to the right of the
    heading at the start: the bird drifts off the plane (to -Z: it flies toward -X) by about
    50 m while it passes P1-P4."""
    out = _changed(scn, "simulation", "dynamics", "6dof")
    out["initial"]["yaw_angle_deg"] = -10.0
    return out


def test_a_3d_flight_sends_its_lateral_series(client: httpx.Client, moment: dict):
    scn = sixdof(moment)
    r = client.post("/api/simulate", json={"scenario": scn})
    assert r.status_code == 200, r.text
    f = r.json()
    assert f["ok"], f
    direct = service.fly(from_dict(scn))
    assert direct.sixdof
    s = f["series"]
    assert f["stride"] == 1 and len(s["z"]) == len(direct.t)
    by_name = {c.name: c for c in columns_of(direct)}
    # Each 3-D series is its declared column (core.columns), rounded as the others are.
    np.testing.assert_allclose(s["z"], by_name["z"].values(direct), atol=0.6e-4, rtol=0)
    np.testing.assert_allclose(s["roll_deg"], by_name["roll_deg"].values(direct), atol=0.6e-4)
    track = by_name["heading_deg"].values(direct)
    sent = np.array([np.nan if v is None else v for v in s["heading_deg"]])
    assert np.array_equal(np.isnan(sent), np.isnan(track))
    np.testing.assert_allclose(sent, track, atol=0.6e-4)
    assert min(s["z"]) < -20.0  # it left the plane: there is a 3-D path to draw
    # The bird's .glb is at the same place: the rig's translation in animation.bin is glTF's
    # (x_gltf = -Z, y = Y, z_gltf = X), at the .glb's frames.
    head, arrays = _animation(client.get(f["downloads"]["animation"]).content)
    times, trans = arrays["times"], arrays["translation"]
    z_at = np.interp(times, direct.t, direct.z)
    x_at = np.interp(times, direct.t, direct.x)
    assert np.max(np.abs(-trans[:, 0] - z_at)) < 0.5 and np.ptp(trans[:, 0]) > 20.0
    assert np.max(np.abs(trans[:, 2] - x_at)) < 0.5


def test_targets_off_the_plane_are_a_3d_flights_only(client: httpx.Client, moment: dict):
    scn = sixdof(moment)
    scn["targets"][0] = [*scn["targets"][0], -5.0]
    f = client.post("/api/simulate", json={"scenario": scn}).json()
    assert f["ok"], f
    assert f["scenario"]["targets"][0] == scn["targets"][0]
    assert f["targets"][0]["position_m"] == scn["targets"][0]
    assert len(f["targets"][1]["position_m"]) == 2  # as the scenario gives it
    planar = copy.deepcopy(moment)
    planar["targets"][0] = [*planar["targets"][0], -5.0]
    err = client.post("/api/simulate", json={"scenario": planar}).json()
    assert not err["ok"] and err["error"]["kind"] == "scenario"
    assert [p["key"] for p in err["error"]["problems"]] == ["targets[0]"]


def test_a_planar_flight_sends_no_lateral_series(client: httpx.Client, moment: dict):
    r = client.post("/api/simulate", json={"scenario": moment})
    f = r.json()
    assert f["ok"]
    assert all(f["series"][k] is None for k in ("z", "roll_deg", "heading_deg"))
    # The three nulls are what the answer grows by: its size stays what it was.
    without = {**f, "series": {k: v for k, v in f["series"].items() if v is not None}}
    grown = len(r.content) - len(json.dumps(without, separators=(",", ":")))
    assert 0 < grown < 60, grown
