// The page's side of the API: every response is checked against the server's JSON schema
// (generated/api.schema.json, written from the pydantic models) before the page uses it.
import Ajv2020 from "ajv/dist/2020";
import type { ValidateFunction } from "ajv";
import schema from "./generated/api.schema.json";
import type {
  ApiError,
  ControlsOut,
  EnvelopeOut,
  EnvelopeRequest,
  ErrorResponse,
  FilesOut,
  FlightOut,
  JobOut,
  OpenRequest,
  ParseRequest,
  SaveRequest,
  SavedOut,
  ScenarioOut,
  SimulateRequest,
  TomlOut,
  TomlRequest,
  VideoRequest,
} from "./generated/api";

export type FileScenario = Record<string, unknown>;

const ajv = new Ajv2020({ strict: false, allErrors: false });
ajv.addSchema(schema, "api");
const validators = new Map<string, ValidateFunction>();

function validator(name: string): ValidateFunction {
  let v = validators.get(name);
  if (!v) {
    const found = ajv.getSchema(`api#/$defs/${name}`);
    if (!found) throw new Error(`no schema for ${name}`);
    v = found;
    validators.set(name, v);
  }
  return v;
}

/** Check ``data`` against the schema of message ``name``; throw on a mismatch. */
export function check<T>(name: string, data: unknown): T {
  const v = validator(name);
  if (!v(data)) {
    const e = v.errors?.[0];
    throw new ApiFailure({
      kind: "request",
      message: `the server's ${name} does not match the page's schema: ${e?.instancePath ?? ""} ${e?.message ?? ""}`,
      problems: [],
    });
  }
  return data as T;
}

/** An error answer of the server (or a broken answer), as the page shows it. */
export class ApiFailure extends Error {
  constructor(public readonly error: ApiError, public readonly status = 0) {
    super(error.message);
  }
}

async function answer<T>(res: Response, name: string): Promise<T> {
  let data: unknown;
  try {
    data = await res.json();
  } catch {
    throw new ApiFailure({ kind: "request", message: `HTTP ${res.status}: the answer is not JSON`, problems: [] }, res.status);
  }
  // An answer about the scenario (invalid, blew up, too large) comes with status 200 and
  // ok: false; a wrong request or a server failure with a 4xx/5xx status.
  if (!res.ok || (data !== null && typeof data === "object" && (data as { ok?: unknown }).ok === false)) {
    const err = check<ErrorResponse>("ErrorResponse", data);
    throw new ApiFailure(err.error, res.status);
  }
  return check<T>(name, data);
}

async function get<T>(url: string, name: string): Promise<T> {
  let res: Response;
  try {
    res = await fetch(url, { cache: "no-store" });
  } catch (e) {
    throw new ApiFailure({ kind: "request", message: `the studio server does not answer (${String(e)})`, problems: [] });
  }
  return answer<T>(res, name);
}

async function post<Req, T>(url: string, reqName: string, body: Req, name: string, onHeaders?: (h: Headers) => void): Promise<T> {
  check<Req>(reqName, body);
  let res: Response;
  try {
    res = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  } catch (e) {
    throw new ApiFailure({ kind: "request", message: `the studio server does not answer (${String(e)})`, problems: [] });
  }
  if (res.ok && onHeaders) onHeaders(res.headers);
  return answer<T>(res, name);
}

/** A flight's id and its bird's keys from the headers of its answer (server.FLIGHT_HEADERS),
 * before its JSON is read; null when the answer carries none (an error). */
export function flightHeaders(h: Headers): { flight_id: string; geometry_key: string; texture_key: string } | null {
  const flight_id = h.get("X-Birdflight-Flight");
  const geometry_key = h.get("X-Birdflight-Geometry-Key");
  const texture_key = h.get("X-Birdflight-Texture-Key");
  return flight_id && geometry_key && texture_key ? { flight_id, geometry_key, texture_key } : null;
}

export const api = {
  controls: () => get<ControlsOut>("/api/controls", "ControlsOut"),
  initial: () => get<ScenarioOut>("/api/initial", "ScenarioOut"),
  files: () => get<FilesOut>("/api/files", "FilesOut"),
  open: (req: OpenRequest) => post<OpenRequest, ScenarioOut>("/api/open", "OpenRequest", req, "ScenarioOut"),
  parse: (req: ParseRequest) => post<ParseRequest, ScenarioOut>("/api/parse", "ParseRequest", req, "ScenarioOut"),
  simulate: (req: SimulateRequest, onHeaders?: (h: Headers) => void) =>
    post<SimulateRequest, FlightOut>("/api/simulate", "SimulateRequest", req, "FlightOut", onHeaders),
  envelope: (req: EnvelopeRequest) => post<EnvelopeRequest, EnvelopeOut>("/api/envelope", "EnvelopeRequest", req, "EnvelopeOut"),
  toml: (req: TomlRequest) => post<TomlRequest, TomlOut>("/api/toml", "TomlRequest", req, "TomlOut"),
  save: (req: SaveRequest) => post<SaveRequest, SavedOut>("/api/save", "SaveRequest", req, "SavedOut"),
  video: (url: string, req: VideoRequest) => post<VideoRequest, JobOut>(url, "VideoRequest", req, "JobOut"),
  job: (id: string) => get<JobOut>(`/api/jobs/${id}`, "JobOut"),
  async cancelJob(id: string): Promise<JobOut> {
    const res = await fetch(`/api/jobs/${id}/cancel`, { method: "POST" });
    return answer<JobOut>(res, "JobOut");
  },
  async binary(url: string): Promise<ArrayBuffer> {
    const res = await fetch(url, { cache: "no-store" });
    if (!res.ok) await answer<never>(res, "ErrorResponse");
    return res.arrayBuffer();
  },
};
