// The control panel, built from the server's ControlsOut (itself generated from the
// scenario's JSON schema).  Every edit goes into the ScenarioStore; the server validates it,
// and its problems come back here to be shown next to their controls.
import type { ControlSpec, ControlsOut, Problem } from "./generated/api";
import { fmt, type ScenarioStore } from "./state";

export interface Handle {
  /** Show (or clear, with null) an error under the control. */
  setError(msg: string | null): void;
  /** Re-read the value from the store. */
  refresh(): void;
  /** The element to reveal when it has an error. */
  el: HTMLElement;
  /** Show (or clear) a note under the control: what the page did to it, and why. */
  setNote?(msg: string | null): void;
}

function h<K extends keyof HTMLElementTagNameMap>(
  tag: K,
  attrs: Record<string, string> = {},
  ...children: Array<Node | string>
): HTMLElementTagNameMap[K] {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") el.className = v;
    else el.setAttribute(k, v);
  }
  for (const c of children) el.append(c);
  return el;
}

/** Text typed into a number field: a number when it reads as one, else the text itself (so
 * the server's validation names the bad value; nothing is silently dropped). */
function parseNumber(text: string, integer: boolean): unknown {
  const s = text.trim();
  if (s === "") return null;
  const n = Number(s);
  if (!Number.isFinite(n)) return s;
  return integer && Number.isInteger(n) ? Math.trunc(n) : n;
}

let uid = 0;

export class ControlPanel {
  readonly handles = new Map<string, Handle>();
  private phasesBox!: HTMLElement;
  private phaseHandles: string[] = [];
  /** The search was chosen by the person in this session (not just read from the file): a
   * switch of model then keeps it. */
  private searchChosen = false;

  constructor(
    private readonly root: HTMLElement,
    private readonly spec: ControlsOut,
    private readonly store: ScenarioStore,
  ) {
    this.build();
    store.onChange((reason) => {
      if (reason === "load") {
        this.searchChosen = false;
        this.handles.get("control.search")?.setNote?.(null);
      }
      if (reason === "load" || reason === "undo") this.refreshAll();
      else if (reason === "phases") this.buildPhases();
      if (reason === "load" || reason === "undo" || reason === "control.model" || reason === "control.search") this.applyShowWhen();
    });
  }

  /** A choice's value, or what it is when left out: the model's default search (energy for
   * the moment and sweep models; Control.search in core/params.py). */
  private valueOf(key: string): string {
    const v = this.store.get(key);
    if (v !== undefined && v !== null) return String(v);
    const model = String(this.store.get("control.model") ?? "handcrafted");
    if (key === "control.model") return "handcrafted";
    if (key === "control.search") return this.spec.default_search[model] ?? "line";
    return "";
  }

  /** Switch the control model; the search follows to the new model's default (ControlsOut.
   * default_search) unless the person chose one in this session.  One undo step; the search
   * control shows the new value and says why it changed. */
  switchModel(model: string): void {
    const note = this.handles.get("control.search");
    const search = this.valueOf("control.search");
    const own = this.spec.default_search[model];
    if (!this.searchChosen && own !== undefined && model !== "handcrafted") {
      this.store.setQuiet("control.search", own);
      note?.setNote?.(own === search ? null : `switched from ${search} to ${own}, the ${model} model's default (choose one to keep it across switches)`);
    } else if (model !== "handcrafted") note?.setNote?.(`kept ${search}: you chose it`);
    this.store.set("control.model", model);
    note?.refresh();
  }

  /** Show only the controls of the chosen control model (and search method). */
  applyShowWhen(): void {
    for (const box of this.root.querySelectorAll<HTMLElement>(".ctl[data-show-when]")) {
      const when = JSON.parse(box.dataset.showWhen ?? "{}") as Record<string, string[]>;
      const shown = Object.entries(when).every(([k, values]) => values.includes(this.valueOf(k)));
      box.hidden = !shown;
    }
  }

  private build(): void {
    this.root.replaceChildren();
    this.root.append(h("h2", {}, "Scenario"));
    for (const g of this.spec.groups) {
      const details = h("details", { class: "group", "data-group": g.id });
      if (g.id === "control" || g.id === "scenario") details.open = true;
      const err = h("div", { class: "error group-error" });
      const summary = h("summary", { title: g.description }, g.title);
      details.append(summary, err);
      for (const c of g.controls) details.append(this.control(c, c.key));
      this.root.append(details);
      this.handles.set(g.id, {
        el: details,
        setError: (msg) => {
          err.textContent = msg ?? "";
          details.classList.toggle("has-error", !!msg);
        },
        refresh: () => undefined,
      });
      if (g.id === "control") this.root.append(this.phasesGroup());
    }
  }

  private refreshAll(): void {
    this.buildPhases();
    for (const hd of this.handles.values()) hd.refresh();
  }

  // --- one control ------------------------------------------------------------------
  private control(c: ControlSpec, key: string): HTMLElement {
    const box = h("div", { class: `ctl ctl-${c.kind}`, "data-key": key });
    if (c.show_when && Object.keys(c.show_when).length) box.dataset.showWhen = JSON.stringify(c.show_when);
    const symbol = c.symbol ? `the paper's symbol: ${c.symbol}` : "";
    const tip = [c.description, symbol, c.allowed ? `allowed: ${c.allowed}` : "", `key: ${key}`].filter(Boolean).join("\n");
    const label = h("label", { class: "ctl-label", title: tip }, c.label);
    if (c.symbol) label.append(" ", h("small", { class: "symbol", title: symbol }, c.symbol));
    if (c.unit) label.append(h("span", { class: "unit" }, ` [${c.unit}]`));
    const row = h("div", { class: "ctl-row" });
    const meta = h("div", { class: "ctl-meta" });
    const error = h("div", { class: "error" });
    const note = h("div", { class: "note" });
    box.append(label, row, meta, note, error);
    const setError = (msg: string | null) => {
      error.textContent = msg ?? "";
      box.classList.toggle("has-error", !!msg);
    };
    let refresh: () => void = () => undefined;

    let auto: HTMLInputElement | null = null;
    if (c.optional) {
      auto = h("input", { type: "checkbox", title: "automatic (leave the key out)" });
      row.append(h("label", { class: "auto" }, auto, "auto"));
    }
    const isAuto = () => {
      const v = this.store.get(key);
      return v === undefined || v === null;
    };

    switch (c.kind) {
      case "number":
      case "integer": {
        const integer = c.kind === "integer";
        const range = h("input", { type: "range", class: "slider" });
        const text = h("input", { type: "text", class: "num", inputmode: "decimal", "aria-label": key });
        const lo = c.slider_min ?? 0;
        const hi = c.slider_max ?? 1;
        range.min = String(lo);
        range.max = String(hi);
        range.step = String(c.step ?? "any");
        if (typeof c.paper === "number") {
          const id = `dl${uid++}`;
          const dl = h("datalist", { id }, h("option", { value: String(c.paper) }));
          range.setAttribute("list", id);
          row.append(dl);
        }
        row.append(range, text);
        const show = (v: unknown) => {
          text.value = fmt(v);
          if (typeof v === "number") {
            if (v < Number(range.min)) range.min = String(v);
            if (v > Number(range.max)) range.max = String(v);
            range.value = String(v);
          }
          const off = isAuto();
          range.disabled = off && c.optional;
          text.disabled = off && c.optional;
          if (auto) auto.checked = off;
          markPaper(v);
        };
        range.addEventListener("input", () => {
          const v = integer ? Math.round(Number(range.value)) : Number(range.value);
          text.value = fmt(v);
          markPaper(v);
          this.store.set(key, v, true); // a drag of the slider is one undo step
        });
        range.addEventListener("pointerdown", () => this.store.hold());
        range.addEventListener("pointerup", () => this.store.settle()); // held, not moved
        range.addEventListener("change", () => this.store.settle());
        text.addEventListener("change", () => {
          const v = parseNumber(text.value, integer);
          if (typeof v === "number") {
            range.value = String(v);
            markPaper(v);
          }
          this.store.set(key, v);
        });
        auto?.addEventListener("change", () => {
          if (auto!.checked) this.store.set(key, undefined);
          else {
            const v = typeof c.paper === "number" ? c.paper : integer ? Math.round((lo + hi) / 2) : Number(((lo + hi) / 2).toPrecision(3));
            this.store.set(key, v);
          }
          show(this.store.get(key));
        });
        refresh = () => show(this.store.get(key));
        break;
      }
      case "boolean": {
        const cb = h("input", { type: "checkbox", "aria-label": key });
        row.append(cb);
        cb.addEventListener("change", () => {
          this.store.set(key, cb.checked);
          markPaper(cb.checked);
        });
        refresh = () => {
          const v = this.store.get(key);
          cb.checked = v === undefined ? Boolean(c.default) : Boolean(v);
          markPaper(cb.checked);
        };
        break;
      }
      case "choice": {
        const sel = h("select", { "aria-label": key });
        for (const ch of c.choices) sel.append(h("option", { value: String(ch) }, String(ch)));
        row.append(sel);
        sel.addEventListener("change", () => {
          const ch = c.choices.find((x) => String(x) === sel.value);
          if (key === "control.model") {
            this.switchModel(String(ch));
            return;
          }
          if (key === "control.search") {
            this.searchChosen = true;
            note.textContent = "";
          }
          this.store.set(key, ch);
        });
        refresh = () => {
          const v = this.store.get(key);
          sel.value = v === undefined || v === null ? this.valueOf(key) || String(c.default) : String(v);
        };
        break;
      }
      case "text": {
        const inp = h("input", { type: "text", class: "text", "aria-label": key });
        row.append(inp);
        inp.addEventListener("change", () => this.store.set(key, inp.value));
        refresh = () => {
          const v = this.store.get(key);
          inp.value = v === undefined ? String(c.default ?? "") : String(v);
        };
        break;
      }
      case "pair": {
        const inputs = c.labels.map((lab, i) => {
          const inp = h("input", { type: "text", class: "num", inputmode: "decimal", "aria-label": `${key}[${i}]` });
          row.append(h("span", { class: "pair-label" }, lab), inp);
          return inp;
        });
        const read = () => inputs.map((inp) => parseNumber(inp.value, false));
        for (const inp of inputs) inp.addEventListener("change", () => this.store.set(key, read()));
        auto?.addEventListener("change", () => {
          this.store.set(key, auto!.checked ? undefined : [-30, 30]);
          refresh();
        });
        refresh = () => {
          const v = this.store.get(key);
          const arr = Array.isArray(v) ? v : Array.isArray(c.default) ? (c.default as unknown[]) : [];
          inputs.forEach((inp, i) => {
            inp.value = fmt(arr[i]);
            inp.disabled = !!auto && isAuto();
          });
          if (auto) auto.checked = isAuto();
        };
        break;
      }
      case "keyframes": {
        const table = h("div", { class: "keyframes" });
        const add = h("button", { class: "small", title: "Add a keyframe" }, "+ keyframe");
        row.append(table);
        meta.append(add);
        const rows = (): unknown[][] => {
          const v = this.store.get(key);
          return Array.isArray(v) ? (v as unknown[][]) : [[0, 0]];
        };
        const render = () => {
          table.replaceChildren(h("span", { class: "kf-head" }, c.labels[0] ?? "t"), h("span", { class: "kf-head" }, c.labels[1] ?? "value"), h("span", {}));
          rows().forEach((r, i) => {
            const ti = h("input", { type: "text", class: "num", "aria-label": `${key}[${i}][0]` });
            const vi = h("input", { type: "text", class: "num", "aria-label": `${key}[${i}][1]` });
            ti.value = fmt(r[0]);
            vi.value = fmt(r[1]);
            const del = h("button", { class: "small", title: "Remove this keyframe" }, "\u00d7");
            const commit = () => {
              const all = rows().map((x) => [...x]);
              all[i] = [parseNumber(ti.value, false), parseNumber(vi.value, false)];
              this.store.set(key, all);
            };
            ti.addEventListener("change", commit);
            vi.addEventListener("change", commit);
            del.addEventListener("click", () => {
              const all = rows().filter((_, j) => j !== i);
              this.store.set(key, all);
              render();
            });
            table.append(ti, vi, del);
          });
        };
        add.addEventListener("click", () => {
          const all = rows().map((x) => [...x]);
          const last = all[all.length - 1] ?? [0, 0];
          all.push([Number(last[0]) + 1, last[1]]);
          this.store.set(key, all);
          render();
        });
        refresh = render;
        break;
      }
    }

    // The paper's value (or the default), a click away.
    const markPaper = (v: unknown) => {
      const ref = c.paper ?? null;
      if (ref === null) return;
      const same = typeof ref === "number" && typeof v === "number" ? Math.abs(ref - v) <= 1e-9 * Math.max(1, Math.abs(ref)) : ref === v;
      box.classList.toggle("at-paper", same);
    };
    if (c.paper !== null && c.paper !== undefined) {
      const chip = h("button", { class: "chip paper", title: `The paper's value (${c.paper_source ?? ""}); click to use it` }, `paper ${fmt(c.paper)}`);
      chip.addEventListener("click", () => {
        this.store.set(key, c.paper);
        refresh();
      });
      meta.prepend(chip);
    } else if (key === "control.search") {
      // The default search is the control model's own (ControlsOut.default_search).
      const own = () => this.spec.default_search[String(this.store.get("control.model") ?? "handcrafted")] ?? String(c.default);
      const chip = h("button", { class: "chip", title: "This control model's default; click to use it" });
      chip.addEventListener("click", () => {
        this.searchChosen = true;
        note.textContent = "";
        this.store.set(key, own());
        refresh();
      });
      meta.prepend(chip);
      const show = refresh;
      refresh = () => {
        chip.textContent = `default ${own()}`;
        show();
      };
    } else if (c.default !== null && c.default !== undefined && c.kind !== "keyframes" && c.kind !== "text") {
      const chip = h("button", { class: "chip", title: "The model's default; click to use it" }, `default ${Array.isArray(c.default) ? c.default.map((x) => fmt(x)).join(", ") : fmt(c.default)}`);
      chip.addEventListener("click", () => {
        this.store.set(key, c.default);
        refresh();
      });
      meta.prepend(chip);
    }
    if (c.allowed && c.kind !== "text" && c.kind !== "boolean") meta.append(h("span", { class: "allowed" }, c.allowed));

    const setNote = (msg: string | null) => {
      note.textContent = msg ?? "";
    };
    this.handles.set(key, { el: box, setError, refresh, setNote });
    return box;
  }

  // --- phases -------------------------------------------------------------------------
  private phasesGroup(): HTMLElement {
    const details = h("details", { class: "group", "data-group": "phases" });
    details.open = true;
    const err = h("div", { class: "error group-error" });
    const add = h("button", { class: "small", id: "add-phase" }, "+ phase");
    add.addEventListener("click", () => {
      const phases = this.phases();
      const last = phases[phases.length - 1] ?? { start: 0, blend: 0.6 };
      const start = Number(last.start ?? 0) + Number(last.blend ?? 0.6) + 1;
      phases.push({ start: Number(start.toFixed(2)), mode: "glide", blend: 0.6 });
      this.store.setQuiet("phases", phases);
      this.store.touch("phases");
    });
    this.phasesBox = h("div", { class: "phases" });
    details.append(h("summary", { title: "Flight phases ([[phases]]): flap, glide, dive, land, blended smoothly" }, "Phases"), err, this.phasesBox, add);
    this.handles.set("phases", {
      el: details,
      setError: (msg) => {
        err.textContent = msg ?? "";
        details.classList.toggle("has-error", !!msg);
      },
      refresh: () => undefined,
    });
    return details;
  }

  private phases(): Array<Record<string, unknown>> {
    const p = this.store.get("phases");
    return Array.isArray(p) ? (p as Array<Record<string, unknown>>) : [];
  }

  private buildPhases(): void {
    for (const k of this.phaseHandles) this.handles.delete(k);
    this.phaseHandles = [];
    this.phasesBox.replaceChildren();
    this.phases().forEach((ph, i) => {
      const box = h("div", { class: "phase", "data-phase": String(i) });
      const head = h("div", { class: "phase-head" }, h("b", {}, `phase ${i + 1}`));
      const del = h("button", { class: "small", title: "Remove this phase" }, "\u00d7");
      del.addEventListener("click", () => {
        const all = this.phases().filter((_, j) => j !== i);
        this.store.setQuiet("phases", all);
        this.store.touch("phases");
      });
      const own = h("input", { type: "checkbox" });
      own.checked = ph.pose !== undefined && ph.pose !== null;
      own.addEventListener("change", () => {
        const mode = String(this.store.get(`phases[${i}].mode`) ?? "flap");
        this.store.setQuiet(`phases[${i}].pose`, own.checked ? { ...(this.spec.mode_poses[mode] ?? {}) } : undefined);
        this.store.touch("phases");
      });
      head.append(h("label", { class: "own-pose", title: "Give this phase its own held wing pose" }, own, "own pose"), del);
      box.append(head);
      for (const c of this.spec.phase_controls) {
        const key = `phases[${i}].${c.key}`;
        box.append(this.control(c, key));
        this.phaseHandles.push(key);
      }
      if (own.checked) {
        for (const c of this.spec.pose_controls) {
          const key = `phases[${i}].${c.key}`;
          box.append(this.control(c, key));
          this.phaseHandles.push(key);
        }
      }
      this.phasesBox.append(box);
    });
    for (const k of this.phaseHandles) this.handles.get(k)?.refresh();
  }

  // --- errors -------------------------------------------------------------------------
  clearErrors(): void {
    for (const hd of this.handles.values()) hd.setError(null);
  }

  /** Show each problem at its control (or the nearest enclosing one); returns the problems
   * no control took. */
  showProblems(problems: Problem[], extra?: Map<string, Handle>): Problem[] {
    const left: Problem[] = [];
    const messages = new Map<Handle, string[]>();
    for (const p of problems) {
      const hd = this.find(p.key, extra);
      if (!hd || hd.el.hidden) {
        left.push(p);
        continue;
      }
      messages.set(hd, [...(messages.get(hd) ?? []), p.message]);
    }
    let first = true;
    for (const [hd, msgs] of messages) {
      hd.setError(msgs.join("\n"));
      const details = hd.el.closest("details");
      if (details) details.open = true;
      if (first) hd.el.scrollIntoView({ block: "nearest" });
      first = false;
    }
    return left;
  }

  private find(key: string, extra?: Map<string, Handle>): Handle | undefined {
    let k = key;
    while (k) {
      const hd = this.handles.get(k) ?? extra?.get(k);
      if (hd) return hd;
      const next = k.replace(/\[\d+\]$/, "") !== k ? k.replace(/\[\d+\]$/, "") : k.includes(".") ? k.slice(0, k.lastIndexOf(".")) : "";
      k = next;
    }
    return undefined;
  }
}
