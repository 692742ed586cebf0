// A small canvas plotter: axes with round ticks, lines, shaded bands, markers, a cursor and a
// hover readout.  Enough for the studio's three plots, with nothing to download.

export interface Line {
  x: ArrayLike<number>;
  y: ArrayLike<number>;
  color: string;
  label: string;
  width?: number;
  dash?: number[];
  right?: boolean; // on the right-hand axis
}

export interface Marker {
  x: number;
  y: number;
  color: string;
  label?: string;
  /** Radius in data units (a circle drawn to scale), else a dot of ``size`` px. */
  radius?: number;
  size?: number;
  fill?: string;
  draggable?: boolean;
  id?: number;
}

export interface Band {
  x0: number;
  x1: number;
  color: string;
  label?: string;
}

/** A filled outline in data units, drawn under the lines; it does not set the axes' range. */
export interface Polygon {
  x: number[];
  y: number[];
  fill: string;
  stroke?: string;
  label?: string;
}

export interface PlotSpec {
  title: string;
  xLabel: string;
  yLabel: string;
  y2Label?: string;
  lines: Line[];
  bands?: Band[];
  polygons?: Polygon[];
  markers?: Marker[];
  segments?: Array<[number, number, number, number, string]>;
  equal?: boolean;
  xRange?: [number, number];
  yRange?: [number, number];
  cursorX?: number;
  legend?: boolean;
  /** The y axis grows downward (a top view seen from above: world Z, to the right of a bird
   * flying toward +X, is down the screen when X runs to the right). */
  yDown?: boolean;
}

interface Frame {
  x0: number;
  x1: number;
  y0: number;
  y1: number;
  r0: number;
  r1: number;
  left: number;
  right: number;
  top: number;
  bottom: number;
}

function niceTicks(lo: number, hi: number, count = 6): number[] {
  const span = hi - lo;
  if (!(span > 0) || !Number.isFinite(span)) return [lo];
  const raw = span / count;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const steps = [1, 2, 2.5, 5, 10].map((m) => m * mag);
  const step = steps.reduce((best, s) => (Math.abs(Math.log(s / raw)) < Math.abs(Math.log(best / raw)) ? s : best), steps[0]);
  const out: number[] = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Number(v.toPrecision(12)));
  return out;
}

function extent(arrays: Array<ArrayLike<number>>, pad = 0.05): [number, number] {
  let lo = Infinity;
  let hi = -Infinity;
  for (const a of arrays)
    for (let i = 0; i < a.length; i++) {
      const v = a[i];
      if (Number.isFinite(v)) {
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    }
  if (!Number.isFinite(lo)) return [0, 1];
  if (hi - lo < 1e-9) {
    lo -= 1;
    hi += 1;
  }
  const p = (hi - lo) * pad;
  return [lo - p, hi + p];
}

export class Plot {
  private spec: PlotSpec | null = null;
  private frame: Frame | null = null;
  private hoverPx: [number, number] | null = null;
  private drag: { id: number } | null = null;
  /** Text for the hover readout at a data x (and y); set by the owner. */
  hoverText: (x: number, y: number) => string = () => "";
  /** Called while a draggable marker moves (done=false) and when it is let go (done=true). */
  onDrag: ((id: number, x: number, y: number, done: boolean) => void) | null = null;
  /** Shown under the plot while the pointer is elsewhere. */
  idleText = "";
  /** Called for a double click on an empty spot, in data units. */
  onDoubleClick: ((x: number, y: number) => void) | null = null;

  constructor(
    readonly canvas: HTMLCanvasElement,
    private readonly readout: HTMLElement,
  ) {
    canvas.addEventListener("pointermove", (e) => this.move(e));
    canvas.addEventListener("pointerleave", () => {
      this.hoverPx = null;
      this.readout.textContent = this.idleText;
      this.draw();
    });
    canvas.addEventListener("pointerdown", (e) => this.down(e));
    canvas.addEventListener("pointerup", (e) => this.up(e));
    canvas.addEventListener("dblclick", (e) => {
      const d = this.toData(e);
      if (d && this.onDoubleClick && this.markerAt(e) === null) this.onDoubleClick(d[0], d[1]);
    });
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  set(spec: PlotSpec): void {
    this.spec = spec;
    if (!this.hoverPx) this.readout.textContent = this.idleText;
    this.draw();
  }

  setCursor(x: number): void {
    if (this.spec) {
      this.spec.cursorX = x;
      this.draw();
    }
  }

  /** Where the data point (x, y) is drawn, in CSS pixels of the canvas (null before a draw). */
  screenOf(x: number, y: number): { x: number; y: number } | null {
    return this.frame ? { x: this.sx(x), y: this.sy(y) } : null;
  }

  private px(e: PointerEvent | MouseEvent): [number, number] {
    const r = this.canvas.getBoundingClientRect();
    return [e.clientX - r.left, e.clientY - r.top];
  }

  private toData(e: PointerEvent | MouseEvent): [number, number] | null {
    const f = this.frame;
    if (!f) return null;
    const [px, py] = this.px(e);
    const x = f.x0 + ((px - f.left) / (f.right - f.left)) * (f.x1 - f.x0);
    const u = (this.spec?.yDown ? py - f.top : f.bottom - py) / (f.bottom - f.top);
    return [x, f.y0 + u * (f.y1 - f.y0)];
  }

  private markerAt(e: PointerEvent | MouseEvent): Marker | null {
    const f = this.frame;
    if (!f || !this.spec?.markers) return null;
    const [px, py] = this.px(e);
    let best: Marker | null = null;
    let bestD = 12;
    for (const m of this.spec.markers) {
      if (!m.draggable) continue;
      const d = Math.hypot(this.sx(m.x) - px, this.sy(m.y) - py);
      if (d < bestD) {
        best = m;
        bestD = d;
      }
    }
    return best;
  }

  private down(e: PointerEvent): void {
    const m = this.markerAt(e);
    if (m && m.id !== undefined && this.onDrag) {
      this.drag = { id: m.id };
      this.canvas.setPointerCapture(e.pointerId);
      e.preventDefault();
    }
  }

  private up(e: PointerEvent): void {
    if (!this.drag) return;
    const d = this.toData(e);
    const id = this.drag.id;
    this.drag = null;
    this.canvas.releasePointerCapture(e.pointerId);
    if (d && this.onDrag) this.onDrag(id, d[0], d[1], true);
  }

  private move(e: PointerEvent): void {
    this.hoverPx = this.px(e);
    const d = this.toData(e);
    if (this.drag && d && this.onDrag) this.onDrag(this.drag.id, d[0], d[1], false);
    this.canvas.style.cursor = this.drag || this.markerAt(e) ? "grab" : "crosshair";
    if (d) this.readout.textContent = this.hoverText(d[0], d[1]);
    this.draw();
  }

  private sx(x: number): number {
    const f = this.frame!;
    return f.left + ((x - f.x0) / (f.x1 - f.x0)) * (f.right - f.left);
  }

  private sy(y: number, right = false): number {
    const f = this.frame!;
    const [a, b] = right ? [f.r0, f.r1] : [f.y0, f.y1];
    const u = (y - a) / (b - a);
    return this.spec?.yDown && !right ? f.top + u * (f.bottom - f.top) : f.bottom - u * (f.bottom - f.top);
  }

  draw(): void {
    const spec = this.spec;
    const cv = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = cv.clientWidth;
    const hgt = cv.clientHeight;
    if (w === 0 || hgt === 0) return;
    if (cv.width !== Math.round(w * dpr) || cv.height !== Math.round(hgt * dpr)) {
      cv.width = Math.round(w * dpr);
      cv.height = Math.round(hgt * dpr);
    }
    const g = cv.getContext("2d")!;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, hgt);
    g.fillStyle = "#fff";
    g.fillRect(0, 0, w, hgt);
    if (!spec) return;

    const left = 52;
    const right = w - (spec.y2Label ? 50 : 12);
    // The legend sits in rows under the title, outside the data.
    g.font = "11px system-ui, sans-serif";
    const legendItems = spec.legend === false ? [] : spec.lines.filter((l) => l.label);
    const legendRows: Array<Array<[Line, number]>> = [];
    {
      let x = left;
      let row: Array<[Line, number]> = [];
      for (const l of legendItems) {
        const tw = g.measureText(l.label).width + 26;
        if (x + tw > right && row.length) {
          legendRows.push(row);
          row = [];
          x = left;
        }
        row.push([l, x]);
        x += tw + 4;
      }
      if (row.length) legendRows.push(row);
    }
    const top = 22 + legendRows.length * 14;
    const bottom = hgt - 34;
    const leftLines = spec.lines.filter((l) => !l.right);
    const rightLines = spec.lines.filter((l) => l.right);
    const markerXs = (spec.markers ?? []).flatMap((m) => [m.x - (m.radius ?? 0), m.x + (m.radius ?? 0)]);
    const markerYs = (spec.markers ?? []).flatMap((m) => [m.y - (m.radius ?? 0), m.y + (m.radius ?? 0)]);
    let [x0, x1] = spec.xRange ?? extent([...spec.lines.map((l) => l.x), markerXs], spec.equal ? 0.04 : 0);
    let [y0, y1] = spec.yRange ?? extent([...leftLines.map((l) => l.y), markerYs], 0.08);
    const [r0, r1] = extent(rightLines.map((l) => l.y), 0.08);
    if (spec.equal) {
      // Same metres per pixel on both axes (Fig. 11 style).
      const sx = (x1 - x0) / (right - left);
      const sy = (y1 - y0) / (bottom - top);
      if (sx > sy) {
        const c = (y0 + y1) / 2;
        const half = (sx * (bottom - top)) / 2;
        [y0, y1] = [c - half, c + half];
      } else {
        const c = (x0 + x1) / 2;
        const half = (sy * (right - left)) / 2;
        [x0, x1] = [c - half, c + half];
      }
    }
    this.frame = { x0, x1, y0, y1, r0, r1, left, right, top, bottom };

    // Bands (strokes, phases).
    g.save();
    g.beginPath();
    g.rect(left, top, right - left, bottom - top);
    g.clip();
    for (const b of spec.bands ?? []) {
      g.fillStyle = b.color;
      const a = this.sx(b.x0);
      g.fillRect(a, top, this.sx(b.x1) - a, bottom - top);
      if (b.label) {
        g.fillStyle = "#778";
        g.font = "10px system-ui, sans-serif";
        g.textAlign = "left";
        g.fillText(b.label, a + 3, bottom - 4);
        if (b.x0 > this.frame!.x0) {
          g.strokeStyle = "#aab";
          g.beginPath();
          g.moveTo(Math.round(a) + 0.5, top);
          g.lineTo(Math.round(a) + 0.5, bottom);
          g.stroke();
        }
      }
    }
    for (const p of spec.polygons ?? []) {
      if (p.x.length < 3) continue;
      g.beginPath();
      g.moveTo(this.sx(p.x[0]), this.sy(p.y[0]));
      for (let i = 1; i < p.x.length; i++) g.lineTo(this.sx(p.x[i]), this.sy(p.y[i]));
      g.closePath();
      g.fillStyle = p.fill;
      g.fill();
      if (p.stroke) {
        g.strokeStyle = p.stroke;
        g.lineWidth = 1;
        g.setLineDash([4, 3]);
        g.stroke();
        g.setLineDash([]);
      }
      if (p.label) {
        g.fillStyle = p.stroke ?? "#667";
        g.font = "10px system-ui, sans-serif";
        g.textAlign = "right";
        g.fillText(p.label, right - 4, top + 12);
      }
    }
    g.restore();

    // Axes and ticks.
    g.strokeStyle = "#d8dde3";
    g.fillStyle = "#445";
    g.lineWidth = 1;
    g.font = "11px system-ui, sans-serif";
    g.textAlign = "center";
    g.textBaseline = "top";
    for (const t of niceTicks(x0, x1, Math.max(3, Math.floor((right - left) / 60)))) {
      const p = Math.round(this.sx(t)) + 0.5;
      g.beginPath();
      g.moveTo(p, top);
      g.lineTo(p, bottom);
      g.stroke();
      g.fillText(String(t), p, bottom + 4);
    }
    g.textAlign = "right";
    g.textBaseline = "middle";
    for (const t of niceTicks(y0, y1, Math.max(4, Math.floor((bottom - top) / 28)))) {
      const p = Math.round(this.sy(t)) + 0.5;
      g.beginPath();
      g.moveTo(left, p);
      g.lineTo(right, p);
      g.stroke();
      g.fillText(String(t), left - 4, p);
    }
    if (spec.y2Label) {
      g.textAlign = "left";
      for (const t of niceTicks(r0, r1, Math.max(4, Math.floor((bottom - top) / 28)))) g.fillText(String(t), right + 4, this.sy(t, true));
    }
    g.strokeStyle = "#889";
    g.strokeRect(left + 0.5, top + 0.5, right - left, bottom - top);
    g.textAlign = "center";
    g.textBaseline = "alphabetic";
    g.fillText(spec.xLabel, (left + right) / 2, hgt - 4);
    g.save();
    g.translate(12, (top + bottom) / 2);
    g.rotate(-Math.PI / 2);
    g.fillText(spec.yLabel, 0, 0);
    g.restore();
    if (spec.y2Label) {
      g.save();
      g.translate(w - 8, (top + bottom) / 2);
      g.rotate(Math.PI / 2);
      g.fillText(spec.y2Label, 0, 0);
      g.restore();
    }
    g.font = "bold 12px system-ui, sans-serif";
    g.textAlign = "left";
    g.fillStyle = "#223";
    g.fillText(spec.title, left, 15);

    // Data.
    g.save();
    g.beginPath();
    g.rect(left, top, right - left, bottom - top);
    g.clip();
    for (const l of spec.lines) {
      g.strokeStyle = l.color;
      g.lineWidth = l.width ?? 1.5;
      g.setLineDash(l.dash ?? []);
      g.beginPath();
      let pen = false;
      for (let i = 0; i < l.x.length; i++) {
        const X = this.sx(l.x[i]);
        const Y = this.sy(l.y[i], l.right);
        if (!Number.isFinite(X) || !Number.isFinite(Y)) {
          pen = false;
          continue;
        }
        if (pen) g.lineTo(X, Y);
        else g.moveTo(X, Y);
        pen = true;
      }
      g.stroke();
    }
    g.setLineDash([]);
    for (const [ax, ay, bx, by, col] of spec.segments ?? []) {
      g.strokeStyle = col;
      g.lineWidth = 1.2;
      g.beginPath();
      g.moveTo(this.sx(ax), this.sy(ay));
      g.lineTo(this.sx(bx), this.sy(by));
      g.stroke();
    }
    for (const m of spec.markers ?? []) {
      const X = this.sx(m.x);
      const Y = this.sy(m.y);
      const r = m.radius !== undefined ? Math.abs(this.sx(m.x + m.radius) - X) : (m.size ?? 4);
      g.beginPath();
      g.arc(X, Y, Math.max(r, 2), 0, 2 * Math.PI);
      if (m.fill) {
        g.fillStyle = m.fill;
        g.fill();
      }
      g.strokeStyle = m.color;
      g.lineWidth = 1.5;
      g.stroke();
      if (m.radius !== undefined) {
        g.beginPath();
        g.arc(X, Y, 2.5, 0, 2 * Math.PI);
        g.fillStyle = m.color;
        g.fill();
      }
      if (m.label) {
        g.fillStyle = "#223";
        g.font = "11px system-ui, sans-serif";
        g.textAlign = "left";
        g.fillText(m.label, X + Math.max(r, 4) + 2, Y - 4);
      }
    }
    if (spec.cursorX !== undefined) {
      const X = Math.round(this.sx(spec.cursorX)) + 0.5;
      g.strokeStyle = "#e8452c";
      g.lineWidth = 1;
      g.beginPath();
      g.moveTo(X, top);
      g.lineTo(X, bottom);
      g.stroke();
    }
    if (this.hoverPx && !this.drag) {
      const [hx, hy] = this.hoverPx;
      if (hx >= left && hx <= right && hy >= top && hy <= bottom) {
        g.strokeStyle = "rgba(0,0,0,0.25)";
        g.setLineDash([3, 3]);
        g.beginPath();
        g.moveTo(hx + 0.5, top);
        g.lineTo(hx + 0.5, bottom);
        g.moveTo(left, hy + 0.5);
        g.lineTo(right, hy + 0.5);
        g.stroke();
        g.setLineDash([]);
      }
    }
    g.restore();

    g.font = "11px system-ui, sans-serif";
    g.textAlign = "left";
    legendRows.forEach((row, k) => {
      const y = 22 + k * 14 + 8;
      for (const [l, x] of row) {
        g.strokeStyle = l.color;
        g.lineWidth = Math.max(2, l.width ?? 1.5);
        g.setLineDash(l.dash ?? []);
        g.beginPath();
        g.moveTo(x, y - 4);
        g.lineTo(x + 16, y - 4);
        g.stroke();
        g.setLineDash([]);
        g.fillStyle = "#223";
        g.fillText(l.label, x + 20, y);
      }
    });
  }
}

/** Index of the sample of sorted ``xs`` nearest to ``x``. */
export function nearest(xs: ArrayLike<number>, x: number): number {
  let lo = 0;
  let hi = xs.length - 1;
  if (hi < 0) return -1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (xs[mid] < x) lo = mid;
    else hi = mid;
  }
  return Math.abs(xs[lo] - x) <= Math.abs(xs[hi] - x) ? lo : hi;
}
