// The target list (add, type, remove) with each target's report beside it, the search
// statistics and the flight's summary figures.
import type { Handle } from "./controls";
import type { EnvelopeOut, FlightOut, SearchOut } from "./generated/api";
import { fmt, type ScenarioStore } from "./state";

function el<K extends keyof HTMLElementTagNameMap>(tag: K, cls = "", text = ""): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text) e.textContent = text;
  return e;
}

export class TargetsPanel {
  readonly handles = new Map<string, Handle>();
  private flight: FlightOut | null = null;
  private envelope: EnvelopeOut | null = null;
  private list!: HTMLElement;
  private generalError!: HTMLElement;
  private envelopeBox!: HTMLElement;

  constructor(
    root: HTMLElement,
    private readonly searchRoot: HTMLElement,
    private readonly summaryRoot: HTMLElement,
    private readonly store: ScenarioStore,
  ) {
    const head = el("div", "panel-head");
    head.append(el("h2", "", "Targets"));
    const add = el("button", "small", "+ target");
    add.id = "add-target";
    add.title = "Add a target after the last one (or double-click in the side view)";
    add.addEventListener("click", () => this.add());
    head.append(add);
    this.generalError = el("div", "error");
    this.list = el("div", "targets");
    this.envelopeBox = el("div", "envelope-facts");
    root.append(head, this.generalError, this.envelopeBox, this.list, el("p", "hint", "Drag targets in the side view or on the trajectory plot (X, Y) or in the top view (X, Z); double-click the side view or the plot to add one."));
    this.handles.set("targets", {
      el: root,
      setError: (msg) => {
        this.generalError.textContent = msg ?? "";
      },
      refresh: () => this.render(),
    });
    store.onChange((reason) => {
      if (reason === "load" || reason === "undo" || reason === "targets-list") this.render();
    });
  }

  add(at?: [number, number]): void {
    const targets = this.store.targets().map((t) => [...t]);
    let p: [number, number];
    if (at) p = at;
    else {
      const h = Number((this.store.get("initial.heading") as number | undefined) ?? 1);
      const last = targets[targets.length - 1];
      const start = (this.store.get("initial.position") as [number, number] | undefined) ?? [0, 0];
      p = last ? [last[0] + 15 * h, last[1]] : [start[0] + 25 * h, start[1]];
    }
    targets.push([Number(p[0].toFixed(2)), Number(p[1].toFixed(2))]);
    this.store.setQuiet("targets", targets);
    this.store.touch("targets-list");
  }

  remove(i: number): void {
    const targets = this.store.targets().filter((_, j) => j !== i);
    this.store.setQuiet("targets", targets);
    this.store.touch("targets-list");
  }

  /** Set target i to (x, y), or to (x, y, z) with a z (a drag is one undo step). */
  move(i: number, x: number, y: number, z?: number): void {
    const targets = this.store.targets().map((t) => [...t]);
    if (!targets[i]) return;
    const r = (v: number) => Number(v.toFixed(2));
    targets[i] = z === undefined ? [r(x), r(y)] : [r(x), r(y), r(z)];
    this.store.set("targets", targets, true);
    this.showPosition(i, targets[i]);
  }

  showPosition(i: number, p: number[]): void {
    const row = this.list.querySelector<HTMLElement>(`[data-target="${i}"]`);
    if (!row) return;
    const inputs = row.querySelectorAll<HTMLInputElement>("input");
    p.forEach((v, k) => {
      if (inputs[k]) inputs[k].value = fmt(v);
    });
  }

  /** The envelope's verdicts (before any flight), or why there is none. */
  setEnvelope(e: EnvelopeOut | null, error: string | null): void {
    this.envelope = e;
    const box = this.envelopeBox;
    box.replaceChildren();
    if (e) {
      const f = e.figures;
      box.append(
        `Envelope (model, still air): climbs at most ${fmt(f.best_climb_deg, 2)}\u00b0 (at ${fmt(f.best_climb_speed_mps, 3)} m/s), ` +
          `glides at ${fmt(-f.best_glide_deg, 2)}\u00b0 down; speed band ${fmt(f.floor_speed_mps, 3)}-${fmt(f.top_speed_mps, 3)} m/s, cruise ${fmt(f.cruise_speed_mps, 3)} m/s. ` +
          "The side view shows what it reaches from the start.",
      );
    } else if (error) box.append(el("span", "error", `No envelope: ${error}`));
    this.render();
  }

  setFlight(f: FlightOut): void {
    this.flight = f;
    this.render();
    this.renderSearch(f.search, f);
    this.renderSummary(f);
  }

  private render(): void {
    for (const k of [...this.handles.keys()]) if (k !== "targets") this.handles.delete(k);
    this.list.replaceChildren();
    const reports = this.flight?.targets ?? [];
    this.store.targets().forEach((p, i) => {
      const row = el("div", "target");
      row.dataset.target = String(i);
      const name = el("b", "", `P${i + 1}`);
      // X and Y; Z too where the target gives one (a target of a flight in 3-D).
      const names = p.length > 2 ? ["X", "Y", "Z"] : ["X", "Y"];
      const inputs = names.map((_, k) => {
        const input = el("input", "num");
        input.type = "text";
        input.setAttribute("aria-label", `targets[${i}][${k}]`);
        input.value = fmt(p[k]);
        return input;
      });
      const commit = () => {
        const targets = this.store.targets().map((t) => [...t] as unknown[]);
        const num = (s: string) => (s.trim() === "" ? null : Number.isFinite(Number(s)) ? Number(s) : s);
        targets[i] = inputs.map((input) => num(input.value));
        this.store.set("targets", targets);
      };
      for (const input of inputs) input.addEventListener("change", commit);
      const del = el("button", "small", "\u00d7");
      del.title = `Remove P${i + 1}`;
      del.addEventListener("click", () => this.remove(i));
      const coords = el("div", "coords");
      coords.append(name, ...inputs.flatMap((input, k) => [el("span", "pair-label", names[k]), input]), el("span", "unit", "m"), del);
      const report = el("div", "report");
      const r = reports.find((x) => x.index === i);
      const same = r && r.position_m.length === p.length && r.position_m.every((v, k) => Math.abs(v - Number(p[k])) < 1e-9);
      if (r) {
        report.classList.add(r.reached ? "reached" : "missed");
        if (!same) report.classList.add("stale");
        report.append(el("span", "verdict", r.reached ? "\u2713 reached" : "\u2717 missed"));
        report.append(` closest ${fmt(r.closest_distance_m, 3)} m at ${fmt(r.closest_time_s, 4)} s`);
        if (r.cause) report.append(el("div", "cause", r.cause));
      } else report.append(el("span", "pending", "not simulated yet"));
      const leg = this.envelope?.legs.find((l) => l.index === i);
      const ahead = el("div", "ahead");
      if (leg) {
        ahead.dataset.verdict = leg.verdict;
        ahead.append(el("span", "verdict-word", leg.verdict === "reachable" ? "within reach" : leg.verdict));
        ahead.append(leg.verdict === "reachable" ? ` (envelope: about ${fmt(leg.speed_end_mps, 3)} m/s there)` : `: ${leg.cause ?? ""}`);
      }
      const error = el("div", "error");
      row.append(coords, ahead, report, error);
      this.list.append(row);
      this.handles.set(`targets[${i}]`, {
        el: row,
        setError: (msg) => {
          error.textContent = msg ?? "";
          row.classList.toggle("has-error", !!msg);
        },
        refresh: () => undefined,
      });
    });
  }

  private renderSearch(s: SearchOut | null, f: FlightOut): void {
    this.searchRoot.replaceChildren(el("h2", "", "Search"));
    if (!s) {
      this.searchRoot.append(el("p", "hint", f.summary.model === "handcrafted" ? "Hand-crafted model: the body angle is keyframed, nothing is searched." : "No search statistics."));
      return;
    }
    const dl = el("dl", "facts");
    const row = (k: string, v: string) => {
      dl.append(el("dt", "", k), el("dd", "", v));
    };
    row("control cycles", `${s.cycles} (${s.searched_cycles} searched)`);
    if (s.method === "closest") row("search", "closest approach over the horizon, one batch per cycle");
    else row("bisection iterations", `mean ${fmt(s.iterations_mean, 3)}, max ${s.iterations_max}`);
    row("fallbacks", String(s.fallbacks));
    for (const [why, n] of Object.entries(s.fallback_reasons)) row(`\u2003${why}`, `\u00d7${n}`);
    row("trial runs", String(s.trial_runs));
    this.searchRoot.append(dl);
  }

  private renderSummary(f: FlightOut): void {
    const s = f.summary;
    this.summaryRoot.replaceChildren(el("h2", "", "Flight"));
    const dl = el("dl", "facts");
    const row = (k: string, v: string) => dl.append(el("dt", "", k), el("dd", "", v));
    row("model", s.model);
    row("duration", `${fmt(s.duration_s, 4)} s (${s.steps} steps of ${s.dt_s} s)`);
    row("speed", `${fmt(s.speed_min_mps, 3)} - ${fmt(s.speed_max_mps, 3)} m/s`);
    row("altitude", `${fmt(s.altitude_min_m, 3)} - ${fmt(s.altitude_max_m, 3)} m`);
    row("ends at", `(${fmt(s.final_position_m[0], 4)}, ${fmt(s.final_position_m[1], 4)}) m`);
    row("CPU", `${fmt(s.cpu_seconds * 1e3, 3)} ms`);
    row("server", `${fmt(f.timing.simulate_ms, 3)} ms simulate, ${fmt(f.timing.server_ms, 3)} ms in all`);
    this.summaryRoot.append(dl);
  }
}
