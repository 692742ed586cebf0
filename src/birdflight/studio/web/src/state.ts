// The scenario being designed, in file form (what a scenario TOML file holds), with key
// paths such as "beat.frequency", "bird.body.front" or "phases[1].start".
import type { FileScenario } from "./client";

type Part = string | number;

export function parsePath(path: string): Part[] {
  const parts: Part[] = [];
  for (const piece of path.split(".")) {
    const m = piece.match(/^([^[\]]*)((?:\[\d+\])*)$/);
    if (!m) {
      parts.push(piece);
      continue;
    }
    if (m[1]) parts.push(m[1]);
    for (const idx of m[2].matchAll(/\[(\d+)\]/g)) parts.push(Number(idx[1]));
  }
  return parts;
}

export function getPath(obj: unknown, path: string): unknown {
  let cur: unknown = obj;
  for (const p of parsePath(path)) {
    if (cur === null || typeof cur !== "object") return undefined;
    cur = (cur as Record<string | number, unknown>)[p];
  }
  return cur;
}

/** Set ``path`` to ``value``; ``undefined`` removes the key (the field's default applies). */
export function setPath(obj: Record<string, unknown>, path: string, value: unknown): void {
  const parts = parsePath(path);
  let cur: Record<string | number, unknown> = obj;
  for (let i = 0; i < parts.length - 1; i++) {
    const p = parts[i];
    let next = cur[p];
    if (next === null || typeof next !== "object") {
      next = typeof parts[i + 1] === "number" ? [] : {};
      cur[p] = next;
    }
    cur = next as Record<string | number, unknown>;
  }
  const last = parts[parts.length - 1];
  if (value === undefined) delete cur[last];
  else cur[last] = value;
}

export function clone<T>(v: T): T {
  return JSON.parse(JSON.stringify(v)) as T;
}

/** Continuous edits (``merge``: a slider or a target being dragged) of the same key closer
 * together than this (ms) are one undo step, ended early by ``settle``; within a gesture
 * (``hold`` to ``settle``: the pointer held down) they are one step however slowly they come
 * (a loaded machine, or a user pausing mid-drag). */
export const COALESCE_MS = 1000;
const MAX_UNDO = 200;

/** The scenario, who wants to hear of its changes, and its history (undo, redo, reset).
 *
 * Reasons given to listeners: "load" (a file was opened: a new scenario), "undo" (undo, redo
 * or reset put an earlier state back), else the key path that changed (or a name such as
 * "targets-list" or "phases"). */
export class ScenarioStore {
  data: FileScenario = {};
  private listeners: Array<(reason: string) => void> = [];
  private current = "{}";
  private loaded = "{}";
  private undoStack: string[] = [];
  private redoStack: string[] = [];
  private lastReason = "";
  private lastAt = 0;
  private holding = false;

  onChange(fn: (reason: string) => void): void {
    this.listeners.push(fn);
  }

  /** Replace the whole scenario (a file was opened); ``reason`` "load".  The history starts
   * again, and "reset" comes back to this. */
  load(data: FileScenario): void {
    this.data = clone(data);
    this.current = JSON.stringify(this.data);
    this.loaded = this.current;
    this.undoStack = [];
    this.redoStack = [];
    this.lastReason = "";
    this.holding = false;
    this.emit("load");
  }

  get(path: string): unknown {
    return getPath(this.data, path);
  }

  set(path: string, value: unknown, merge = false): void {
    setPath(this.data, path, value);
    this.touch(path, merge);
  }

  /** Change without notifying (several edits followed by one ``touch``). */
  setQuiet(path: string, value: unknown): void {
    setPath(this.data, path, value);
  }

  /** Tell the listeners of an edit: one undo step, or with ``merge`` part of the last one if
   * that was a continuous edit of the same key less than ``COALESCE_MS`` ago. */
  touch(reason: string, merge = false): void {
    const now = performance.now();
    const snap = JSON.stringify(this.data);
    if (snap !== this.current) {
      const same = merge && reason === this.lastReason && (this.holding || now - this.lastAt < COALESCE_MS);
      if (!same) {
        this.undoStack.push(this.current);
        if (this.undoStack.length > MAX_UNDO) this.undoStack.shift();
      }
      this.redoStack = [];
      this.current = snap;
    }
    this.lastReason = merge ? reason : "";
    this.lastAt = now;
    this.emit(reason);
  }

  /** A continuous edit is under way (a pointer held on a slider or a target): its edits
   * join one undo step until ``settle``, however far apart in time. */
  hold(): void {
    this.holding = true;
  }

  /** A continuous edit ended (slider released, drag dropped): the next edit is a new step. */
  settle(): void {
    this.lastReason = "";
    this.holding = false;
  }

  canUndo(): boolean {
    return this.undoStack.length > 0;
  }

  canRedo(): boolean {
    return this.redoStack.length > 0;
  }

  /** Whether the scenario differs from the file as it was loaded. */
  changed(): boolean {
    return this.current !== this.loaded;
  }

  undo(): boolean {
    const prev = this.undoStack.pop();
    if (prev === undefined) return false;
    this.redoStack.push(this.current);
    this.restore(prev);
    return true;
  }

  redo(): boolean {
    const next = this.redoStack.pop();
    if (next === undefined) return false;
    this.undoStack.push(this.current);
    this.restore(next);
    return true;
  }

  /** Back to the file as it was loaded (itself a step that undo takes back). */
  reset(): boolean {
    if (!this.changed()) return false;
    this.undoStack.push(this.current);
    this.redoStack = [];
    this.restore(this.loaded);
    return true;
  }

  private restore(snap: string): void {
    this.current = snap;
    this.data = JSON.parse(snap) as FileScenario;
    this.lastReason = "";
    this.emit("undo");
  }

  /** The targets as written: [X, Y] (m), or [X, Y, Z] where the scenario gives a Z. */
  targets(): number[][] {
    const t = this.data.targets;
    return Array.isArray(t) ? (t as number[][]) : [];
  }

  /** The scenario flies in 3-D (simulation.dynamics = "6dof"): its targets may leave the
   * plane Z = 0. */
  threeD(): boolean {
    return this.get("simulation.dynamics") === "6dof";
  }

  private emit(reason: string): void {
    for (const fn of this.listeners) fn(reason);
  }
}

/** A short number for a field: up to 6 significant digits, no float noise. */
export function fmt(v: unknown, digits = 6): string {
  if (typeof v !== "number" || !Number.isFinite(v)) return v === undefined || v === null ? "" : String(v);
  return String(Number(v.toPrecision(digits)));
}
