// The studio page: controls -> scenario -> /api/simulate -> view, timeline, plots, report.
import { api, ApiFailure, flightHeaders, type FileScenario } from "./client";
import { ControlPanel } from "./controls";
import type { ControlsOut, EnvelopeOut, FlightOut, JobOut } from "./generated/api";
import { nearest, Plot, type Band, type Marker, type Polygon } from "./plot";
import { clone, fmt, ScenarioStore } from "./state";
import { TargetsPanel } from "./targets";
import { lateral, parseAnimation, VERDICT_COLORS, View3D, type CameraMode } from "./view3d";

/** A flight's id and its bird's keys (FlightOut's, or its answer's headers). */
type BirdKeys = Pick<FlightOut, "flight_id" | "geometry_key" | "texture_key">;
/** The address of one of a flight's files (as FlightOut.downloads names them). */
const flightUrl = (fid: string, file: "flight.glb" | "bird.glb") => `/api/flights/${fid}/${file}`;

const $ = <T extends HTMLElement = HTMLElement>(id: string) => document.getElementById(id) as T;
const STROKES = ["none", "downstroke", "upstroke"];

/** An angle in degrees brought into (-180, 180]: the readout's ground track (the series is
 * continuous through +-180 deg so that the plots do not jump; a reader wants the direction). */
function wrapDeg(a: number): number {
  const w = a - 360 * Math.round(a / 360);
  return w === -180 ? 180 : w;
}
const GLB_DELAY_MS = 50; // after the last edit (benchmarks/studio_roundtrip.py --browser times an edit to its bird)
/** A change this soon after the one before is a step of a drag (a slider, a target): its new
 * bird waits for the drag to pause instead of being fetched with its flight. */
const BURST_MS = 250;

/** A circle of radius r about (x, y), as a polygon's points (data units). */
function circle(x: number, y: number, r: number, n = 64): { x: number[]; y: number[] } {
  const xs: number[] = [];
  const ys: number[] = [];
  for (let i = 0; i < n; i++) {
    const a = (2 * Math.PI * i) / n;
    xs.push(x + r * Math.cos(a));
    ys.push(y + r * Math.sin(a));
  }
  return { x: xs, y: ys };
}

/** The scenario format takes a target's Z ([X, Y, Z], m): the top view's drag of a 3-D
 * flight's target writes it. Without it a drag there moves X only. */
const TARGETS_3D = true;
/** Why a planar scenario's top view moves its targets along X only. */
const PLANAR_TOP = "3-D needs simulation.dynamics = 6dof";

interface StudioHooks {
  ready: boolean;
  flights: number;
  errors: number;
  /** The flight whose bird is drawn (by its .glb or by its animation.bin). */
  glbLoaded: string | null;
  /** How each new bird came: its .glb fetched and parsed, or only its animation (the loaded
   * bird kept: its geometry key did not change), and the ms from asking to applied. */
  birdLoads: Array<{
    flight: string;
    path: "glb" | "animation";
    ms: number;
    textures: "fetched" | "held" | "none";
    prefetched: boolean;
    /** performance.now() when the load began, its bytes were at hand, and it was parsed. */
    at: { start: number; fetched: number; parsed: number };
  }>;
  /** "auto": a new .glb only when the geometry key changes; "glb": every flight (the old
   * way; benchmarks/studio_roundtrip.py times both in one session). */
  setBirdUpdate(mode: "auto" | "glb"): void;
  /** The loaded bird's rest positions, texture key and sampled textures (``View3D.birdInfo``). */
  birdInfo(step?: number): ReturnType<View3D["birdInfo"]>;
  /** The meadow's image is on the ground. */
  groundLoaded(): boolean;
  /** The last frame drew the bird's shadow map (its patch of ground in view). */
  shadowDrawn(): boolean;
  /** Load the shown flight's bird again (by the current mode); resolves once drawn. */
  reloadBird(): Promise<void>;
  /** World position (glTF axes, m) of a node of the bird (glTF name) at time t. */
  nodeWorld(name: string, t: number): [number, number, number] | null;
  flight: FlightOut | null;
  lastError: string | null;
  roundTripMs: number[];
  /** Where the time of each round trip went (ms), for benchmarks/studio_roundtrip.py. */
  phases: Array<Record<string, number>>;
  time(): number;
  setTime(t: number): void;
  play(on: boolean): void;
  setBirdVisible(v: boolean): void;
  /** Each thermal column the 3-D view draws now (world X, Z, radius, bottom, top in m). */
  thermalColumns(): { visible: boolean; x: number; z: number; radius: number; bottom: number; top: number }[];
  birdScreen(): { x: number; y: number };
  targetScreen(i: number): { x: number; y: number } | null;
  /** The 3-D view's trail, as drawn (three/glTF axes: x y z per point, x = -Z world). */
  trail(): number[];
  /** Where target i is drawn in the top view (CSS px of its canvas), or null. */
  topTargetScreen(i: number): { x: number; y: number } | null;
  setMode(m: CameraMode): void;
  scenario(): FileScenario;
  idle(): boolean;
  /** Resolves once a simulation answered (a flight drawn or an error shown) after ``n``. */
  answered(n: number): Promise<number>;
  /** The last envelope answer (/api/envelope) and how many came (or failed). */
  envelope: EnvelopeOut | null;
  envelopes: number;
  /** Milliseconds from a change to its envelope verdicts drawn, one per answer that matched
   * the scenario as it then stood (benchmarks/studio_roundtrip.py, the drag test). */
  envelopeMs: number[];
  /** Where each of those went (ms): waiting for the last request, the answer, the drawing. */
  envelopePhases: Array<Record<string, number>>;
  /** Ask for the envelope beside each simulation (the default), or not (benchmarks). */
  setEnvelopeOn(on: boolean): void;
}

declare global {
  interface Window {
    __studio: StudioHooks;
  }
}

class Studio {
  readonly store = new ScenarioStore();
  readonly view = new View3D($<HTMLCanvasElement>("view"));
  panel!: ControlPanel;
  targets!: TargetsPanel;
  flight: FlightOut | null = null;
  source: string | null = null;

  // timeline
  t = 0;
  playing = true;
  rate = 1;
  private last = performance.now();
  private lastPlot = 0;

  // simulation scheduling: one request at a time, the newest scenario wins
  private inflight = false;
  private dirty = false;
  private glbBusy = false;
  private glbWanted: FlightOut | null = null;
  private changedAt = 0;
  /** Milliseconds between the last change and the one before it (a drag: a few tens). */
  private changeGap = Infinity;
  /** The new bird's .glb, asked for as soon as its flight answered (a bird edit, not a drag):
   * the server builds it while the page draws the flight. */
  private prefetch: { flight: string; url: string; data: Promise<ArrayBuffer> } | null = null;
  private glbTimer = 0;
  private birdUpdate: "auto" | "glb" = "auto";
  private lastPhases: Record<string, number> = {};
  // the envelope (/api/envelope): its own request, one at a time, the newest scenario wins
  envelope: EnvelopeOut | null = null;
  private envInflight = false;
  private envDirty = false;
  private envChangedAt = 0;
  private shownRegion = "";
  private shownVerdicts = "";
  /** Off: no envelope requests (benchmarks/studio_roundtrip.py times the page both ways). */
  envelopeOn = true;
  private readonly verdictLabels = $("verdicts");
  /** The model was just switched: a refusal says so (cleared by the next flight). */
  private switchedModel: string | null = null;
  private waiters: Array<{ n: number; resolve: (done: number) => void }> = [];

  private wake(): void {
    const done = this.hooks.flights + this.hooks.errors;
    const left = [];
    for (const w of this.waiters) {
      if (done > w.n) w.resolve(done);
      else left.push(w);
    }
    this.waiters = left;
  }

  readonly plotTraj = new Plot($<HTMLCanvasElement>("plot-traj"), $("hover-traj"));
  /** The top view: the ground track (X against Z) and the targets, dragged in X and Z. */
  readonly plotTop = new Plot($<HTMLCanvasElement>("plot-top"), $("hover-top"));
  readonly plotWing = new Plot($<HTMLCanvasElement>("plot-wing"), $("hover-wing"));
  readonly plotForce = new Plot($<HTMLCanvasElement>("plot-force"), $("hover-force"));

  readonly hooks: StudioHooks;

  constructor(readonly spec: ControlsOut) {
    this.panel = new ControlPanel($("controls"), spec, this.store);
    this.targets = new TargetsPanel($("targets-panel"), $("search-panel"), $("summary-panel"), this.store);
    this.store.onChange((reason) => {
      if (reason === "load") {
        this.showName();
        this.view.refit();
      }
      if (reason === "name" || reason === "undo") this.showName();
      const now = performance.now();
      this.changeGap = this.changedAt ? now - this.changedAt : Infinity;
      this.changedAt = now;
      if (reason === "control.model") this.switchedModel = String(this.store.get("control.model") ?? "");
      // The envelope first (the server answers it before the simulation: the verdict beside a
      // dragged target comes at once, the flight ~25 ms later), one pair at a time: while
      // either is on its way the newest scenario waits for both (a drag's pairs would
      // otherwise overlap on the server and slow each other).
      this.envChangedAt = this.changedAt;
      if (this.inflight || this.envInflight) {
        this.dirty = true;
        this.envDirty = this.envelopeOn;
      } else {
        if (this.envelopeOn) void this.requestEnvelope();
        void this.simulate();
      }
      // Added or removed targets show at once; moved ones with the flight that answers
      // (a drag moves its marker itself), so a change costs one frame of the 3-D view.
      if (reason === "targets-list" || reason === "load" || reason === "undo") this.drawTargets();
      this.showHistory();
    });
    const studio = this;
    this.hooks = {
      ready: false,
      flights: 0,
      errors: 0,
      glbLoaded: null,
      birdLoads: [],
      setBirdUpdate: (mode) => {
        this.birdUpdate = mode;
      },
      reloadBird: async () => {
        if (!this.flight) return;
        this.glbWanted = this.flight;
        while (this.glbBusy) await new Promise((r) => setTimeout(r, 5));
        await this.loadGlb();
        await new Promise((r) => requestAnimationFrame(() => r(undefined)));
      },
      nodeWorld: (name, t) => this.view.nodeWorld(name, t),
      birdInfo: (step) => this.view.birdInfo(step),
      groundLoaded: () => this.view.groundLoaded,
      shadowDrawn: () => this.view.shadowDrawn,
      flight: null,
      lastError: null,
      roundTripMs: [],
      phases: [],
      envelope: null,
      envelopes: 0,
      envelopeMs: [],
      envelopePhases: [],
      setEnvelopeOn: (on) => {
        this.envelopeOn = on;
      },
      time: () => this.t,
      setTime: (t) => {
        this.seek(t);
        this.view.draw();
      },
      play: (on) => this.setPlaying(on),
      setBirdVisible: (v) => {
        this.view.setBirdVisible(v);
        this.view.draw();
      },
      birdScreen: () => this.view.birdScreen(),
      thermalColumns: () => this.view.thermalColumnsDrawn(),
      targetScreen: (i) => this.view.targetScreen(i),
      trail: () => this.view.trailPositions.slice(),
      topTargetScreen: (i) => {
        const t = this.store.targets()[i];
        return t ? this.plotTop.screenOf(Number(t[0]), Number(t[2] ?? 0)) : null;
      },
      setMode: (m) => {
        this.setMode(m);
        this.view.draw();
      },
      scenario: () => clone(this.store.data),
      idle: () => !studio.inflight && !studio.dirty && !studio.envInflight && !studio.envDirty && !studio.glbBusy && !studio.glbTimer && !studio.glbWanted,
      answered: (n) =>
        new Promise<number>((resolve) => {
          const done = this.hooks.flights + this.hooks.errors;
          if (done > n) resolve(done);
          else this.waiters.push({ n, resolve });
        }),
    };
    window.__studio = this.hooks;
    this.wireView();
    this.wireTimeline();
    this.wireToolbar();
    this.wireHistory();
    this.wirePlots();
    requestAnimationFrame((now) => this.frame(now));
  }

  // --- simulation round trip ------------------------------------------------------------
  async simulate(): Promise<void> {
    if (this.inflight) {
      this.dirty = true;
      return;
    }
    this.inflight = true;
    this.dirty = false;
    const started = this.changedAt || performance.now();
    this.status("simulating...");
    try {
      const t0 = performance.now();
      const gap = this.changeGap;
      const f = await api.simulate({ scenario: clone(this.store.data) }, (h) => {
        const k = flightHeaders(h);
        if (k && !this.dirty && gap > BURST_MS) this.prefetchBird(k);
      });
      const t1 = performance.now();
      this.onFlight(f);
      this.lastPhases.answer = t1 - t0;
      this.lastPhases.total = performance.now() - started;
      this.hooks.phases.push({ ...this.lastPhases });
      this.wake();
      this.hooks.roundTripMs.push(performance.now() - started);
      this.status(`simulated in ${fmt(f.timing.simulate_ms, 3)} ms; round trip ${fmt(performance.now() - started, 3)} ms`);
    } catch (e) {
      this.onError(e);
      this.wake();
    } finally {
      this.inflight = false;
      this.next();
    }
  }

  /** Once the envelope and the flight of a change have both answered: the newest scenario's
   * pair, or (nothing newer) the bird's .glb. */
  private next(): void {
    if (this.inflight || this.envInflight) return;
    const env = this.envDirty;
    const sim = this.dirty;
    if (env) void this.requestEnvelope();
    if (sim) void this.simulate();
    if (!env && !sim) {
      // The new bird's .glb already on its way: no pause to wait for.
      if (this.prefetch && this.prefetch.flight === this.glbWanted?.flight_id) void this.loadGlb();
      else this.scheduleGlb();
    }
  }

  // --- the envelope: the region in the side view, each target's verdict at once ------------
  async requestEnvelope(): Promise<void> {
    if (this.envInflight) {
      this.envDirty = true;
      return;
    }
    this.envInflight = true;
    this.envDirty = false;
    const started = this.envChangedAt || performance.now();
    const sent = JSON.stringify(this.store.targets());
    try {
      const t0 = performance.now();
      const e = await api.envelope({ scenario: clone(this.store.data) });
      const t1 = performance.now();
      this.envelope = e;
      this.hooks.envelope = e;
      // Redraw only what changed: while a target inside the envelope is dragged, nothing.
      if (e.region_key !== this.shownRegion) this.view.setRegion(e.region as Array<[number, number]>);
      const shown = JSON.stringify([e.region_key, e.legs.map((l) => [l.verdict, l.cause, l.speed_end_mps]), this.store.targets().length]);
      if (shown !== this.shownVerdicts) {
        // With a flight on its way, its drawing (a frame of the 3-D view, the plots) shows
        // the targets' colours too: only the verdicts' text is laid out now.
        const later = this.inflight;
        this.showVerdicts(!later);
        if (!later) this.drawTrajectory(false); // the top view shows no verdicts
        this.targets.setEnvelope(e, null);
      }
      this.shownRegion = e.region_key;
      this.shownVerdicts = shown;
      if (!this.envDirty && sent === JSON.stringify(this.store.targets())) {
        const now = performance.now();
        this.hooks.envelopeMs.push(now - started);
        this.hooks.envelopePhases.push({ wait: t0 - started, answer: t1 - t0, draw: now - t1, server: e.timing.server_ms });
      }
    } catch (err) {
      // A scenario the server refuses is shown by the flight's answer (the same message);
      // an envelope-only failure (a bird that holds no level flight, flown by a search) here.
      this.envelope = null;
      this.hooks.envelope = null;
      const message = err instanceof ApiFailure ? err.error.message : String(err);
      this.shownRegion = this.shownVerdicts = "";
      this.view.setRegion([]);
      this.showVerdicts();
      this.drawTrajectory();
      const kind = err instanceof ApiFailure ? err.error.kind : "request";
      this.targets.setEnvelope(null, kind === "scenario" || kind === "limit" ? null : message);
    } finally {
      this.hooks.envelopes++;
      this.envInflight = false;
      this.next();
    }
  }

  /** Each target's verdict next to it in the side view (and its colour in every view). */
  private showVerdicts(redraw = true): void {
    const e = this.envelope;
    const targets = this.store.targets();
    const legs = targets.map((_, i) => e?.legs.find((l) => l.index === i) ?? null);
    this.view.setVerdicts(legs.map((l) => l?.verdict ?? ""), redraw);
    const boxes = legs.map((l, i) => {
      const div = document.createElement("div");
      div.className = "verdict-label";
      div.dataset.target = String(i);
      if (!l || l.verdict === "reachable") {
        div.hidden = true;
        return div;
      }
      div.dataset.verdict = l.verdict;
      const head = document.createElement("b");
      head.textContent = `P${i + 1} ${l.verdict}`;
      div.append(head, ` ${l.cause ?? ""}`);
      return div;
    });
    this.verdictLabels.replaceChildren(...boxes);
    this.placeVerdicts();
  }

  /** Keep each verdict beside its target (after every draw of the view). */
  private placeVerdicts(): void {
    const side = this.view.mode === "side";
    this.verdictLabels.hidden = !side;
    if (!side) return;
    const w = this.verdictLabels.clientWidth;
    for (const div of this.verdictLabels.children as HTMLCollectionOf<HTMLElement>) {
      if (div.hidden) continue;
      const p = this.view.targetScreen(Number(div.dataset.target));
      if (!p) continue;
      // Right of the target, or left of it near the right edge.
      const left = p.x + 18 + div.offsetWidth > w ? p.x - 18 - div.offsetWidth : p.x + 18;
      div.style.left = `${Math.max(4, left)}px`;
      div.style.top = `${Math.max(4, p.y - 14)}px`;
    }
  }

  private onFlight(f: FlightOut): void {
    this.switchedModel = null;
    this.flight = f;
    this.hooks.flight = f;
    this.hooks.lastError = null;
    this.panel.clearErrors();
    for (const hd of this.targets.handles.values()) hd.setError(null);
    this.banner(null);
    const duration = f.summary.duration_s;
    if (this.t > duration) this.t = 0;
    const a = performance.now();
    this.view.setFlight(f);
    this.drawTargets();
    const b = performance.now();
    this.targets.setFlight(f);
    const c = performance.now();
    const scrub = $<HTMLInputElement>("scrub");
    scrub.max = String(f.series.t.length - 1);
    this.drawPlots();
    this.readout();
    this.lastPhases = { view: b - a, report: c - b, plots: performance.now() - c };
    this.glbWanted = f;
    this.hooks.flights++; // last: the view, plots and report are drawn
  }

  /** Load the newest flight's bird once changes have paused for GLB_DELAY_MS: while a slider
   * or a target is being dragged only the trail, plots and report follow every step (the
   * .glb takes a few hundred ms to build and parse). */
  private scheduleGlb(): void {
    if (this.glbTimer) clearTimeout(this.glbTimer);
    this.glbTimer = setTimeout(() => {
      this.glbTimer = 0;
      // Not while a pair is on its way (next() asks again once both answered): building the
      // .glb would share the server's interpreter with them.
      if (!this.inflight && !this.dirty && !this.envInflight) void this.loadGlb();
    }, GLB_DELAY_MS);
  }

  /** The flight's bird once no newer simulation is waiting: when the bird held has the
   * flight's geometry key (only the flight changed, not the bird, its wing or appearance),
   * the flight's animation alone (animation.bin: the .glb's keys, ~1/3 of its bytes, no
   * textures to decode, no rig to rebuild, no shaders to compile) on the bird held;
   * otherwise its .glb (export.gltf). */
  private async loadGlb(): Promise<void> {
    if (this.glbBusy || !this.glbWanted) return;
    const f = this.glbWanted;
    this.glbWanted = null;
    this.glbBusy = true;
    const t0 = performance.now();
    const pre = this.prefetch;
    this.prefetch = null;
    try {
      let path: "glb" | "animation" = "glb";
      let textures: "fetched" | "held" | "none" = "none";
      let prefetched = false;
      let fetched = 0;
      if (this.birdUpdate === "auto" && this.view.birdGeometryKey === f.geometry_key) {
        const data = await api.binary(f.downloads.animation);
        fetched = performance.now();
        if (this.view.animateBird(parseAnimation(data))) path = "animation";
      }
      if (path === "glb") {
        const url = this.birdUrl(f);
        prefetched = pre !== null && pre.flight === f.flight_id && pre.url === url;
        const data = prefetched ? await pre!.data : await api.binary(url);
        fetched = performance.now();
        const held = url === f.downloads.glb_untextured;
        await this.view.loadBird(data, f.flight_id, f.geometry_key, f.texture_key, held);
        textures = held ? "held" : "fetched";
      }
      this.hooks.glbLoaded = f.flight_id;
      const parsed = performance.now();
      this.hooks.birdLoads.push({ flight: f.flight_id, path, ms: parsed - t0, textures, prefetched, at: { start: t0, fetched, parsed } });
    } catch (e) {
      this.banner(`The bird could not be loaded: ${e instanceof Error ? e.message : String(e)}`);
    } finally {
      this.glbBusy = false;
      if (this.glbWanted && !this.inflight) this.scheduleGlb();
    }
  }

  /** The .glb of flight ``f``'s bird: without its images when the page holds the textures of
   * its texture key (an edit of the bird's shape, not of its colours), else the whole file. */
  private birdUrl(f: BirdKeys): string {
    const keep = this.birdUpdate === "auto" && this.view.birdTextureKey === f.texture_key;
    return flightUrl(f.flight_id, keep ? "bird.glb" : "flight.glb");
  }

  /** Ask for the .glb of a flight whose bird is not the one held as soon as the flight has
   * answered (its headers), so the server builds it while the page reads and draws the flight
   * (an edit of the bird's shape or colours; a drag's steps wait for their pause, BURST_MS).
   * A bird held is re-animated after the usual pause (GLB_DELAY_MS): fetching every flight's
   * animation at once made the next edits of a series wait for it (tried: the change to the
   * drawn trail took 548 and 585 ms median against main's 253 and 284, whole runs in turn at a
   * load of 6; docs/export.md). */
  private prefetchBird(f: BirdKeys): void {
    if (this.birdUpdate !== "auto" || f.geometry_key === this.view.birdGeometryKey) return;
    const url = this.birdUrl(f);
    const data = api.binary(url);
    data.catch(() => undefined); // a failure is shown once loadGlb awaits it
    this.prefetch = { flight: f.flight_id, url, data };
  }

  /** Enable undo, redo and reset as the history allows. */
  private showHistory(): void {
    $<HTMLButtonElement>("undo").disabled = !this.store.canUndo();
    $<HTMLButtonElement>("redo").disabled = !this.store.canRedo();
    $<HTMLButtonElement>("reset").disabled = !this.store.changed();
  }

  /** An error of a file action (open, save, load): the banner says what failed and why. */
  private onFileError(action: string, e: unknown): void {
    const err = e instanceof ApiFailure ? e.error : { kind: "request" as const, message: String(e), problems: [] };
    if (err.kind === "scenario" || err.kind === "limit") {
      this.onError(e);
      return;
    }
    this.hooks.lastError = err.message;
    this.banner(`${action}: ${err.message}`, err.kind);
    this.status(`error: ${err.kind}`);
  }

  private onError(e: unknown): void {
    this.hooks.errors++;
    const err = e instanceof ApiFailure ? e.error : { kind: "request" as const, message: String(e), problems: [] };
    this.hooks.lastError = err.message;
    this.panel.clearErrors();
    for (const hd of this.targets.handles.values()) hd.setError(null);
    const left = this.panel.showProblems(err.problems, this.targets.handles);
    const what: Record<string, string> = {
      scenario: "Not simulated: a value is not allowed (see the marked controls).",
      limit: "Not simulated: the scenario is larger than the studio simulates.",
      flight: "The simulation blew up.",
      timeout: "The simulation took too long and was stopped.",
      busy: "The server is busy; try again.",
    };
    const lines = [what[err.kind] ?? `The request failed: ${err.message}`, ...left.map((p) => p.message)];
    if (this.switchedModel && (err.kind === "scenario" || err.kind === "flight")) {
      // Right after a switch of model: say what the switch did and why it does not fly, in
      // full (the marked controls may be in a closed group).
      const search = String(this.store.get("control.search") ?? "");
      lines.splice(
        0,
        lines.length,
        `Switched to the ${this.switchedModel} model (search: ${search}); it does not fly this scenario as it stands:`,
        ...(err.kind === "flight" ? [err.message] : err.problems.map((p) => p.message)),
      );
    }
    if (err.kind === "flight" || err.kind === "timeout" || err.kind === "busy") lines.push(err.message);
    if (this.flight) lines.push("Showing the last good flight.");
    this.banner(lines.join("\n"), err.kind);
    this.status(`error: ${err.kind}`);
    this.drawTargets();
  }

  private banner(text: string | null, kind = ""): void {
    const b = $("banner");
    b.hidden = !text;
    b.textContent = text ?? "";
    b.dataset.kind = kind;
  }

  private status(text: string): void {
    $("status").textContent = text;
  }

  private showName(): void {
    const name = String(this.store.get("name") ?? "");
    $("scenario-name").textContent = this.source ? `${name} (${this.source})` : name;
  }

  private drawTargets(): void {
    const f = this.flight;
    const same = f && JSON.stringify(f.scenario.targets ?? []) === JSON.stringify(this.store.targets());
    this.view.setTargets(this.store.targets(), same ? f.targets : (f?.targets ?? null), f?.target_radius_m ?? Number(this.store.get("control.target_radius") ?? 2));
    this.drawTrajectory();
  }

  // --- 3-D view ---------------------------------------------------------------------------
  private wireView(): void {
    for (const b of document.querySelectorAll<HTMLButtonElement>("#view-modes button")) {
      b.addEventListener("click", () => this.setMode(b.dataset.mode as CameraMode));
    }
    this.view.onTargetDrag = (i, x, y, done) => this.dragTarget(i, x, y, done);
    this.view.onAddTarget = (x, y) => this.targets.add([x, y]);
    this.view.onDrawn = () => this.placeVerdicts();
    this.setMode("follow");
  }

  /** Target i dragged in the side view or the trajectory plot: its X and Y (its Z kept). */
  private dragTarget(i: number, x: number, y: number, done: boolean): void {
    const z = this.store.targets()[i]?.[2];
    this.moveTarget(i, x, y, z === undefined ? undefined : Number(z), done);
  }

  /** Target i dragged in the top view to (x, z): its X, and its Z if the scenario flies in
   * 3-D (a planar one has none: the drag moves X only, and the view says why). */
  private dragTop(i: number, x: number, z: number, done: boolean): void {
    const t = this.store.targets()[i];
    if (!t) return;
    const lateralOk = TARGETS_3D && this.store.threeD();
    const keep = t[2] === undefined ? undefined : Number(t[2]);
    this.moveTarget(i, x, Number(t[1]), lateralOk ? z : keep, done);
  }

  private moveTarget(i: number, x: number, y: number, z: number | undefined, done: boolean): void {
    this.view.moveTarget(i, x, y, z ?? 0);
    const p = z === undefined ? [x, y] : [x, y, z];
    this.targets.showPosition(i, p);
    // Every move re-simulates (requests coalesce: one in flight, the newest wins).
    if (!done) this.store.hold(); // the drag is one undo step, however slow
    this.targets.move(i, x, y, z);
    if (done) {
      this.store.settle();
      this.drawTargets();
    }
  }

  private setMode(m: CameraMode): void {
    this.view.setMode(m);
    for (const b of document.querySelectorAll<HTMLButtonElement>("#view-modes button")) b.classList.toggle("on", b.dataset.mode === m);
    $("view-hint").textContent =
      m === "side"
        ? "side view: drag a target to move it, double-click to add one, drag the sky to pan, wheel to zoom"
        : m === "orbit"
          ? "orbit: drag to turn, wheel to zoom, right-drag to pan"
          : "following the bird";
  }

  // --- timeline ---------------------------------------------------------------------------
  private wireTimeline(): void {
    $("play").addEventListener("click", () => this.setPlaying(!this.playing));
    $("step-back").addEventListener("click", () => this.step(-1));
    $("step-fwd").addEventListener("click", () => this.step(1));
    const scrub = $<HTMLInputElement>("scrub");
    scrub.addEventListener("input", () => {
      this.setPlaying(false);
      const s = this.flight?.series;
      if (s) this.seek(s.t[Number(scrub.value)] ?? 0);
    });
    const rate = $<HTMLSelectElement>("rate");
    rate.addEventListener("change", () => {
      this.rate = Number(rate.value);
    });
    window.addEventListener("keydown", (e) => {
      const tag = (e.target as HTMLElement).tagName;
      if (tag === "INPUT" || tag === "SELECT" || tag === "TEXTAREA") return;
      if (e.key === " ") {
        e.preventDefault();
        this.setPlaying(!this.playing);
      } else if (e.key === "ArrowRight") this.step(1);
      else if (e.key === "ArrowLeft") this.step(-1);
    });
  }

  // --- history ------------------------------------------------------------------------------
  private wireHistory(): void {
    $("undo").addEventListener("click", () => this.store.undo());
    $("redo").addEventListener("click", () => this.store.redo());
    $("reset").addEventListener("click", () => this.store.reset());
    // Ctrl+Z / Ctrl+Shift+Z (and Ctrl+Y), except in a text box holding typing not yet
    // entered (the box's own undo takes that back).
    const typing = new WeakSet<EventTarget>();
    document.addEventListener("input", (e) => {
      if (e.target instanceof HTMLInputElement && e.target.type === "text") typing.add(e.target);
    }, true);
    document.addEventListener("change", (e) => {
      if (e.target) typing.delete(e.target);
    }, true);
    window.addEventListener("keydown", (e) => {
      if (!(e.ctrlKey || e.metaKey) || e.altKey) return;
      const k = e.key.toLowerCase();
      if (k !== "z" && k !== "y") return;
      const t = e.target as HTMLElement;
      if (t.tagName === "TEXTAREA" || typing.has(t)) return;
      e.preventDefault();
      if (k === "y" || e.shiftKey) this.store.redo();
      else this.store.undo();
    });
  }

  setPlaying(on: boolean): void {
    this.playing = on;
    $("play").innerHTML = on ? "&#10074;&#10074;" : "&#9654;";
    $("play").setAttribute("aria-pressed", String(on));
    this.last = performance.now();
  }

  private step(n: number): void {
    this.setPlaying(false);
    const s = this.flight?.series;
    if (!s) return;
    const i = Math.min(s.t.length - 1, Math.max(0, nearest(s.t, this.t) + n));
    this.seek(s.t[i]);
  }

  seek(t: number): void {
    const d = this.flight?.summary.duration_s ?? 0;
    this.t = Math.min(Math.max(0, t), d);
    this.view.setTime(this.t);
    this.readout();
    this.cursor();
  }

  private frame(now: number): void {
    const dt = (now - this.last) / 1000;
    this.last = now;
    if (this.playing && this.flight) {
      const d = this.flight.summary.duration_s;
      this.t += dt * this.rate;
      if (this.t > d) this.t = 0;
      this.view.setTime(this.t);
      this.readout();
      if (now - this.lastPlot > 50) {
        this.cursor();
        this.lastPlot = now;
      }
    }
    requestAnimationFrame((n) => this.frame(n));
  }

  private readout(): void {
    const f = this.flight;
    if (!f) return;
    const s = f.series;
    const i = nearest(s.t, this.t);
    $<HTMLInputElement>("scrub").value = String(i);
    const phase = f.phases[s.phase[i]]?.mode ?? "?";
    const target = s.target[i] >= 0 ? `P${s.target[i] + 1}` : "none";
    const items: Array<[string, string]> = [
      ["t", `${this.t.toFixed(2)} s`],
      ["playback", `${this.rate}x`],
      ["speed", `${s.speed[i].toFixed(2)} m/s`],
      ["climb", `${s.climb_deg[i].toFixed(1)}\u00b0`],
      ["body", `${s.body_deg[i].toFixed(1)}\u00b0`],
      ...(s.z ? ([["Z", `${s.z[i].toFixed(2)} m`]] as Array<[string, string]>) : []),
      ...(s.roll_deg ? ([["roll", `${s.roll_deg[i].toFixed(1)}\u00b0`]] as Array<[string, string]>) : []),
      ...(s.heading_deg ? ([["track", s.heading_deg[i] === null ? "-" : `${wrapDeg(s.heading_deg[i]!).toFixed(1)}\u00b0`]] as Array<[string, string]>) : []),
      ["stroke", STROKES[s.stroke[i]] ?? "?"],
      ["phase", `${s.phase[i] + 1} ${phase}`],
      ["steering to", target],
    ];
    const r = $("readout");
    r.replaceChildren(
      ...items.map(([k, v]) => {
        const span = document.createElement("span");
        span.dataset.item = k;
        span.innerHTML = `<i>${k}</i> ${v}`;
        return span;
      }),
    );
  }

  // --- plots ------------------------------------------------------------------------------
  private wirePlots(): void {
    this.plotTraj.idleText = "Fig. 11 style: the cg's path, the body axis every 0.5 s, closest approaches. Drag a target; double-click to add one.";
    this.plotWing.idleText = "Solid: secondaries, dashed: primaries; downstrokes shaded. Follows the timeline.";
    this.plotForce.idleText = "Thin: thrust and normal force; bold: their mean over a beat; moment on the right axis (N m).";
    this.plotTraj.onDrag = (id, x, y, done) => this.dragTarget(id, x, y, done);
    this.plotTop.onDrag = (id, x, z, done) => this.dragTop(id, x, z, done);
    this.plotTop.hoverText = (x, z) => {
      const s = this.flight?.series;
      if (!s) return "";
      const zs = lateral(s);
      let best = 0;
      let bd = Infinity;
      for (let i = 0; i < s.x.length; i++) {
        const d = (s.x[i] - x) ** 2 + (zs[i] - z) ** 2;
        if (d < bd) {
          bd = d;
          best = i;
        }
      }
      return `X ${x.toFixed(1)} m, Z ${z.toFixed(1)} m | nearest path point: t ${s.t[best].toFixed(2)} s at (${s.x[best].toFixed(1)}, ${zs[best].toFixed(1)}) m`;
    };
    this.plotTraj.onDoubleClick = (x, y) => this.targets.add([x, y]);
    this.plotTraj.hoverText = (x, y) => {
      const s = this.flight?.series;
      if (!s) return "";
      let best = 0;
      let bd = Infinity;
      for (let i = 0; i < s.x.length; i++) {
        const d = (s.x[i] - x) ** 2 + (s.y[i] - y) ** 2;
        if (d < bd) {
          bd = d;
          best = i;
        }
      }
      return `X ${x.toFixed(1)} m, Y ${y.toFixed(1)} m | nearest path point: t ${s.t[best].toFixed(2)} s at (${s.x[best].toFixed(1)}, ${s.y[best].toFixed(1)}) m, ${s.speed[best].toFixed(1)} m/s`;
    };
    const at = (x: number, keys: Array<[string, keyof FlightOut["series"], string]>) => {
      const s = this.flight?.series;
      if (!s) return "";
      const i = nearest(s.t, x);
      return `t ${s.t[i].toFixed(2)} s: ` + keys.map(([label, k, unit]) => `${label} ${((s[k] as number[])[i]).toFixed(2)}${unit}`).join(", ");
    };
    this.plotWing.hoverText = (x) =>
      at(x, [
        ["\u03b2s", "dihedral_secondaries_deg", "\u00b0"],
        ["\u03b2p", "dihedral_primaries_deg", "\u00b0"],
        ["\u03b6s", "sweep_secondaries_deg", "\u00b0"],
        ["\u03b6p", "sweep_primaries_deg", "\u00b0"],
        ["\u0398s", "twist_secondaries_deg", "\u00b0"],
        ["\u0398p", "twist_primaries_deg", "\u00b0"],
      ]);
    this.plotForce.hoverText = (x) =>
      at(x, [
        ["thrust", "thrust", " N"],
        ["normal", "normal", " N"],
        ["moment", "moment", " N m"],
      ]);
  }

  private drawPlots(): void {
    this.drawTrajectory();
    this.drawWing();
    this.drawForce();
  }

  /** The side-view plot, and (``top``) the top view: an envelope's answer changes only the
   * former (its region and verdicts are a side view's). */
  private drawTrajectory(top = true): void {
    if (top) this.drawTop();
    const f = this.flight;
    const targets = this.store.targets();
    const radius = f?.target_radius_m ?? 2;
    const env = this.envelope;
    const markers: Marker[] = targets.map(([x, y], i) => {
      const r = f?.targets.find((q) => q.index === i);
      const color = r ? (r.reached ? "#1f9a3c" : "#d02828") : "#777";
      const verdict = env?.legs.find((l) => l.index === i)?.verdict ?? "reachable";
      const fill = verdict === "reachable" ? "rgba(255,212,0,0.25)" : VERDICT_COLORS[verdict];
      const label = verdict === "reachable" ? `P${i + 1}` : `P${i + 1} ${verdict}`;
      return { x: Number(x), y: Number(y), radius, color, fill, label, draggable: true, id: i };
    });
    const polygons = env && env.region.length >= 3 ? [{ x: env.region.map((p) => p[0]), y: env.region.map((p) => p[1]), fill: "rgba(47,127,216,0.07)", stroke: "rgba(47,127,216,0.55)", label: "reach from the start (envelope)" }] : [];
    const lines = [];
    // Where the envelope's model of the flight gives up on a leg out of reach (or marginal):
    // its planned path, dashed in the verdict's colour.
    for (const l of env?.legs ?? []) {
      if (l.verdict === "reachable" || l.path.length < 2) continue;
      lines.push({ x: l.path.map((p) => p[0]), y: l.path.map((p) => p[1]), color: VERDICT_COLORS[l.verdict], label: "", width: 1.2, dash: [5, 4] });
    }
    const segments: Array<[number, number, number, number, string]> = [];
    if (f) {
      const s = f.series;
      lines.push({ x: s.x, y: s.y, color: "#2a4d7a", label: "path of the cg", width: 1.6 });
      // Body axis every 0.5 s (Fig. 11): a short line along the body at its angle.
      const every = Math.max(1, Math.round(0.5 / ((s.t[1] ?? 0.02) - (s.t[0] ?? 0))));
      const L = 1.6;
      for (let i = 0; i < s.t.length; i += every) {
        const a = (s.body_deg[i] * Math.PI) / 180;
        const dx = f.heading * Math.cos(a) * L;
        const dy = Math.sin(a) * L;
        segments.push([s.x[i] - dx / 2, s.y[i] - dy / 2, s.x[i] + dx / 2, s.y[i] + dy / 2, "#555"]);
      }
      for (const r of f.targets) {
        const i = nearest(s.t, r.closest_time_s);
        segments.push([r.position_m[0], r.position_m[1], s.x[i], s.y[i], r.reached ? "#1f9a3c" : "#d02828"]);
      }
      const [bx, by] = this.view.birdAt(this.t);
      markers.push({ x: bx, y: by, color: "#e8452c", fill: "#e8452c", size: 4 });
      markers.push({ x: s.x[0], y: s.y[0], color: "#2a4d7a", size: 3, label: "start" });
    }
    this.plotTraj.set({
      title: "Trajectory and targets",
      xLabel: "X (m)",
      yLabel: "Y (m)",
      lines,
      markers,
      segments,
      polygons,
      equal: true,
      legend: false,
    });
  }

  /** The top view, seen from above (world Z, to the bird's right when it flies toward +X,
   * down the page): the ground track, the targets (a planar target at Z = 0), the bird and
   * the start. The envelope is a side view's: it is not drawn here. */
  private drawTop(): void {
    const f = this.flight;
    const threeD = this.store.threeD();
    const lateralOk = TARGETS_3D && threeD;
    const radius = f?.target_radius_m ?? 2;
    const markers: Marker[] = this.store.targets().map((t, i) => {
      const r = f?.targets.find((q) => q.index === i);
      const color = r ? (r.reached ? "#1f9a3c" : "#d02828") : "#777";
      return { x: Number(t[0]), y: Number(t[2] ?? 0), radius, color, fill: "rgba(255,212,0,0.25)", label: `P${i + 1}`, draggable: true, id: i };
    });
    const lines = [];
    const segments: Array<[number, number, number, number, string]> = [];
    const polygons: Polygon[] = [];
    if (f) {
      const s = f.series;
      const zs = lateral(s);
      // Each thermal's updraft (Allen's r2 at the bird's height) where it is at this instant.
      const k = nearest(s.t, this.t);
      for (const th of f.thermals) {
        const r = th.core_radius_m[k];
        if (r == null) continue;
        const ring = circle(th.axis_x_m[k], th.axis_z_m[k], r);
        polygons.push({ ...ring, fill: "rgba(255,150,40,0.12)", label: `thermal ${th.index + 1}, r2 ${r.toFixed(0)} m` });
        // Its edge as a line too, so the view takes the whole updraft in.
        lines.push({ x: [...ring.x, ring.x[0]], y: [...ring.y, ring.y[0]], color: "#e08a2c", label: "thermal", width: 1, dash: [4, 3] });
      }
      lines.push({ x: s.x, y: zs, color: "#2a4d7a", label: "ground track", width: 1.6 });
      // Each target's closest approach, as in the side view.
      for (const r of f.targets) {
        const i = nearest(s.t, r.closest_time_s);
        segments.push([r.position_m[0], r.position_m[2] ?? 0, s.x[i], zs[i], r.reached ? "#1f9a3c" : "#d02828"]);
      }
      const [bx, , bz] = this.view.birdAt(this.t);
      markers.push({ x: bx, y: bz, color: "#e8452c", fill: "#e8452c", size: 4 });
      markers.push({ x: s.x[0], y: zs[0], color: "#2a4d7a", size: 3, label: "start" });
    }
    this.plotTop.idleText = lateralOk
      ? "Top view from above: the ground track; drag a target to move its X and Z."
      : threeD
        ? "Top view from above: the ground track; a drag moves a target's X (this studio's scenarios take no target Z)."
        : `Top view from above: drag a target to move its X; no lateral drag: ${PLANAR_TOP}.`;
    this.plotTop.set({
      title: threeD ? "Top view (ground track)" : "Top view (planar: Z = 0)",
      xLabel: "X (m)",
      yLabel: "Z (m)",
      lines,
      markers,
      segments,
      polygons,
      equal: true,
      yDown: true,
      legend: false,
    });
  }

  private wingWindow(): [number, number] {
    const f = this.flight!;
    const w = 2 / f.beat_frequency_hz;
    const d = f.summary.duration_s;
    const t1 = Math.min(d, Math.max(this.t, Math.min(w, d)));
    return [Math.max(0, t1 - w), t1];
  }

  private strokeBands(a: number, b: number): Band[] {
    const s = this.flight!.series;
    const bands: Band[] = [];
    let start = -1;
    for (let i = 0; i < s.t.length; i++) {
      const down = s.stroke[i] === 1 && s.t[i] >= a - 0.1 && s.t[i] <= b + 0.1;
      if (down && start < 0) start = i;
      if ((!down || i === s.t.length - 1) && start >= 0) {
        bands.push({ x0: s.t[start], x1: s.t[i], color: "rgba(70,130,220,0.10)" });
        start = -1;
      }
    }
    return bands;
  }

  private drawWing(): void {
    const f = this.flight;
    if (!f) return;
    const s = f.series;
    const [a, b] = this.wingWindow();
    const i0 = Math.max(0, nearest(s.t, a) - 1);
    const i1 = Math.min(s.t.length, nearest(s.t, b) + 2);
    const sl = (k: keyof FlightOut["series"]) => (s[k] as number[]).slice(i0, i1);
    const t = s.t.slice(i0, i1);
    const all = [s.dihedral_secondaries_deg, s.dihedral_primaries_deg, s.sweep_secondaries_deg, s.sweep_primaries_deg, s.twist_secondaries_deg, s.twist_primaries_deg].flat();
    const lo = Math.min(...all);
    const hi = Math.max(...all);
    const pad = (hi - lo) * 0.08 + 1;
    this.plotWing.set({
      title: "Wing angles, last two beats",
      xLabel: "t (s)",
      yLabel: "angle (deg)",
      xRange: [a, b],
      yRange: [lo - pad, hi + pad],
      bands: this.strokeBands(a, b),
      cursorX: this.t,
      lines: [
        { x: t, y: sl("dihedral_secondaries_deg"), color: "#1f5fbf", label: "dihedral" },
        { x: t, y: sl("dihedral_primaries_deg"), color: "#1f5fbf", label: "", dash: [5, 3] },
        { x: t, y: sl("sweep_secondaries_deg"), color: "#c0392b", label: "sweep" },
        { x: t, y: sl("sweep_primaries_deg"), color: "#c0392b", label: "", dash: [5, 3] },
        { x: t, y: sl("twist_secondaries_deg"), color: "#27ae60", label: "twist" },
        { x: t, y: sl("twist_primaries_deg"), color: "#27ae60", label: "", dash: [5, 3] },
      ],
    });
  }

  private drawForce(): void {
    const f = this.flight;
    if (!f) return;
    const s = f.series;
    const d = f.summary.duration_s;
    const bands: Band[] = f.phases.map((p, i) => ({
      x0: p.start,
      x1: f.phases[i + 1]?.start ?? d,
      color: ["rgba(0,0,0,0)", "rgba(120,120,120,0.08)"][i % 2],
      label: p.mode,
    }));
    this.plotForce.set({
      title: "Forces and moment",
      yRange: robustRange([s.thrust, s.normal, [f.weight_n]]),
      xLabel: "t (s)",
      yLabel: "force (N)",
      y2Label: "moment (N m)",
      bands,
      cursorX: this.t,
      lines: [
        { x: s.t, y: s.thrust, color: "rgba(192,57,43,0.35)", label: "", width: 1 },
        { x: s.t, y: s.normal, color: "rgba(31,95,191,0.35)", label: "", width: 1 },
        { x: s.t, y: beatMean(s.t, s.thrust, f.beat_frequency_hz), color: "#c0392b", label: "thrust", width: 2 },
        { x: s.t, y: beatMean(s.t, s.normal, f.beat_frequency_hz), color: "#1f5fbf", label: "normal", width: 2 },
        { x: [0, d], y: [f.weight_n, f.weight_n], color: "#555", label: "weight", dash: [6, 4], width: 1 },
        { x: s.t, y: s.moment, color: "rgba(142,68,173,0.8)", label: "moment", right: true, width: 1 },
      ],
    });
  }

  private cursor(): void {
    if (!this.flight) return;
    this.drawWing();
    this.plotForce.setCursor(this.t);
    this.drawTrajectory();
  }

  // --- files and downloads ------------------------------------------------------------------
  private wireToolbar(): void {
    const select = $<HTMLSelectElement>("file-select");
    select.addEventListener("change", async () => {
      if (!select.value) return;
      try {
        const out = await api.open({ path: select.value });
        this.source = out.source;
        this.store.load(out.scenario);
      } catch (e) {
        this.onFileError(`Could not open ${select.value}`, e);
      }
    });
    void this.refreshFiles();
    const upload = $<HTMLInputElement>("file-upload");
    upload.addEventListener("change", async () => {
      const file = upload.files?.[0];
      if (!file) return;
      try {
        const out = await api.parse({ toml: await file.text(), name: file.name });
        this.source = file.name;
        this.store.load(out.scenario);
      } catch (e) {
        this.onFileError(`Could not load ${file.name}`, e);
      }
      upload.value = "";
    });
    $("save-toml").addEventListener("click", async () => {
      try {
        const out = await api.toml({ scenario: clone(this.store.data) });
        download(new Blob([out.toml], { type: "application/toml" }), out.filename);
      } catch (e) {
        this.onError(e);
      }
    });
    $("save-folder").addEventListener("click", async () => {
      const path = $<HTMLInputElement>("save-path").value.trim();
      if (!path) {
        this.banner("Type a path such as my_flight.toml to save into the studio's folder.");
        return;
      }
      const scenario = clone(this.store.data);
      try {
        let out;
        try {
          out = await api.save({ scenario, path, overwrite: false });
        } catch (e) {
          // The file exists: replace it only if the person says so.
          if (!(e instanceof ApiFailure && e.status === 409)) throw e;
          if (!window.confirm(`${path} exists. Replace it with this scenario?`)) {
            this.status(`not saved: ${path} exists`);
            return;
          }
          out = await api.save({ scenario, path, overwrite: true });
        }
        this.status(`saved ${out.path}`);
        this.banner(null);
        void this.refreshFiles();
      } catch (e) {
        this.onFileError(`Not saved`, e);
      }
    });
    $("dl-glb").addEventListener("click", () => this.flight && downloadUrl(this.flight.downloads.glb));
    $("dl-csv").addEventListener("click", () => this.flight && downloadUrl(this.flight.downloads.csv));
    $("dl-mp4").addEventListener("click", () => void this.video());
  }

  private async refreshFiles(): Promise<void> {
    try {
      const files = await api.files();
      const select = $<HTMLSelectElement>("file-select");
      select.replaceChildren(new Option("open a file...", ""), ...files.files.map((p) => new Option(p, p)));
    } catch (e) {
      this.onError(e);
    }
  }

  private async video(): Promise<void> {
    const f = this.flight;
    if (!f) return;
    const box = $("video-status");
    let job: JobOut;
    try {
      job = await api.video(f.downloads.video, { fps: Number($<HTMLSelectElement>("video-fps").value) as 10 | 25 | 50 });
    } catch (e) {
      box.textContent = e instanceof ApiFailure ? e.error.message : String(e);
      box.dataset.state = "failed";
      return;
    }
    const cancel = document.createElement("button");
    cancel.textContent = "cancel";
    cancel.className = "small";
    cancel.addEventListener("click", () => void api.cancelJob(job.job_id));
    const show = (j: JobOut) => {
      box.dataset.state = j.state;
      const pct = j.frames_total ? Math.round((100 * j.frames_done) / j.frames_total) : 0;
      box.replaceChildren(
        `mp4 ${j.state}: ${j.frames_done}/${j.frames_total} frames (${pct} %), ${j.elapsed_s.toFixed(0)} s`,
        ...(j.state === "running" ? [" ", cancel] : []),
      );
      if (j.message) box.append(` ${j.message}`);
    };
    show(job);
    while (job.state === "running") {
      await new Promise((r) => setTimeout(r, 700));
      try {
        job = await api.job(job.job_id);
      } catch (e) {
        box.textContent = e instanceof ApiFailure ? e.error.message : String(e);
        return;
      }
      show(job);
    }
    if (job.state === "done" && job.url) downloadUrl(job.url);
  }
}

/** Running mean of ``v`` over one beat period (centred), so the forces' trend reads through
 * their swing within each beat. */
function beatMean(t: number[], v: number[], freq: number): number[] {
  const dt = t.length > 1 ? t[1] - t[0] : 0.02;
  const half = Math.max(0, Math.round(1 / freq / dt / 2));
  const n = v.length;
  const prefix = new Float64Array(n + 1);
  for (let i = 0; i < n; i++) prefix[i + 1] = prefix[i] + v[i];
  const out = new Array<number>(n);
  for (let i = 0; i < n; i++) {
    const a = Math.max(0, i - half);
    const b = Math.min(n, i + half + 1);
    out[i] = (prefix[b] - prefix[a]) / (b - a);
  }
  return out;
}

/** y range holding all but the most extreme 0.5 % of samples at each end (force peaks at
 * stroke reversal would otherwise flatten everything else). */
function robustRange(arrays: number[][]): [number, number] {
  const all = arrays.flat().filter(Number.isFinite).sort((a, b) => a - b);
  if (!all.length) return [0, 1];
  const lo = all[Math.floor(all.length * 0.005)];
  const hi = all[Math.min(all.length - 1, Math.ceil(all.length * 0.995))];
  const pad = (hi - lo) * 0.1 + 1;
  return [lo - pad, hi + pad];
}

function download(blob: Blob, name: string): void {
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function downloadUrl(url: string): void {
  const a = document.createElement("a");
  a.href = url;
  a.download = "";
  document.body.append(a);
  a.click();
  a.remove();
}

async function main(): Promise<void> {
  // The token of the link the studio printed is now a cookie: keep it out of the address bar
  // (and of the history).
  if (new URLSearchParams(location.search).has("token")) history.replaceState(null, "", location.pathname);
  try {
    const [spec, initial] = await Promise.all([api.controls(), api.initial()]);
    const studio = new Studio(spec);
    studio.source = initial.source;
    studio.store.load(initial.scenario);
    studio.hooks.ready = true;
  } catch (e) {
    const b = $("banner");
    b.hidden = false;
    b.textContent = `The studio could not start: ${e instanceof Error ? e.message : String(e)}`;
  }
}

void main();
