// Canvas drawing: heatmaps, probability bars, counts, and the fallback history and curves.
// Cell values mirror smi_console/server/colors.py (same modalities, same colour stops).

const N_CELLS = 43, N_CH = 7, WIDTH = 301;
let STOPS = [[0, [16, 20, 48]], [1, [252, 255, 164]]];
export function setStops(stops) { STOPS = stops; }

export function color(v) {
  v = Math.sqrt(Math.min(1, Math.max(0, v)));  // as colors.py: light touches stay visible
  for (let i = 1; i < STOPS.length; i++) {
    const [p1, c1] = STOPS[i], [p0, c0] = STOPS[i - 1];
    if (v <= p1) {
      const t = (v - p0) / (p1 - p0 || 1);
      return `rgb(${c0.map((c, k) => Math.round(c + t * (c1[k] - c))).join(",")})`;
    }
  }
  return `rgb(${STOPS[STOPS.length - 1][1].join(",")})`;
}

export function cellValues(frame, offset, modality) {
  const out = new Float32Array(N_CELLS);
  for (let i = 0; i < N_CELLS; i++) {
    const b = offset + i * N_CH;
    const force = (frame[b] + frame[b + 1] + frame[b + 2]) / 3;
    const prox = frame[b + 3];
    const ax = frame[b + 4] - 0.5, ay = frame[b + 5] - 0.5, az = frame[b + 6] - 0.5;
    const acc = Math.min(1, 2 * Math.sqrt(ax * ax + ay * ay + az * az));
    out[i] = modality === "force" ? force : modality === "proximity" ? prox
      : modality === "acceleration" ? acc : Math.max(force, prox, acc);
  }
  return out;
}

function hexPath(ctx, x, y, r) {
  ctx.beginPath();
  for (let k = 0; k < 6; k++) {
    const a = Math.PI / 6 + (k * Math.PI) / 3;
    const px = x + r * Math.cos(a), py = y + r * Math.sin(a);
    k ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
  }
  ctx.closePath();
}

// Both patches side by side, each as seen from outside the robot (own x to the right).
export class Heatmap {
  constructor(canvas, layout) {
    this.c = canvas; this.ctx = canvas.getContext("2d"); this.layout = layout;
    const w = canvas.width / 2, h = canvas.height - 30;
    const xs = layout.right.map((p) => p[0]), ys = layout.right.map((p) => p[1]);
    const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys)) + 2 * layout.cell_radius_m;
    this.scale = Math.min(w, h) / span * 0.95;
    this.centres = { left: [w * 0.5, 20 + h / 2], right: [w * 1.5, 20 + h / 2] };
  }
  cellXY(side, i) {
    const [cx, cy] = this.centres[side], p = this.layout[side][i];
    return [cx + p[0] * this.scale, cy - p[1] * this.scale];
  }
  hit(x, y) {
    const r = this.layout.cell_radius_m * this.scale;
    for (const side of ["left", "right"]) {
      for (let i = 0; i < N_CELLS; i++) {
        const [px, py] = this.cellXY(side, i);
        if ((px - x) ** 2 + (py - y) ** 2 < r * r) return { side, cell: i };
      }
    }
    return null;
  }
  // frames: Float32Array(602) or per-side arrays; ft: [[3],[3]] or null
  draw(frames, modality, ft, sides = { left: 0, right: WIDTH }) {
    const ctx = this.ctx, r = this.layout.cell_radius_m * this.scale;
    ctx.fillStyle = "#1a1f26"; ctx.fillRect(0, 0, this.c.width, this.c.height);
    ctx.font = "12px sans-serif";
    for (const side of ["left", "right"]) {
      const [cx] = this.centres[side];
      ctx.fillStyle = "#8a94a3";
      ctx.fillText(`${side} patch`, cx - 30, 14);
      if (sides[side] === null || !frames) continue;
      const v = cellValues(frames, sides[side], modality);
      for (let i = 0; i < N_CELLS; i++) {
        const [x, y] = this.cellXY(side, i);
        hexPath(ctx, x, y, r * 0.98);
        ctx.fillStyle = color(v[i]); ctx.fill();
      }
      if (ft) {
        const f = ft[side === "left" ? 0 : 1], [fx, fy] = this.centres[side];
        const k = 4;  // px per newton
        ctx.strokeStyle = "#4aa3ff"; ctx.lineWidth = 3; ctx.beginPath();
        ctx.moveTo(fx, fy); ctx.lineTo(fx + f[0] * k, fy - f[1] * k); ctx.stroke();
        ctx.beginPath(); ctx.arc(fx, fy, Math.min(40, Math.abs(f[2]) * k * 0.5), 0, 2 * Math.PI); ctx.stroke();
      }
    }
  }
}

// Each cell filled with its own colour: fills = { left: [css, ...43], right: [...] }.
export function paintCells(heatmap, fills, title = "") {
  const hm = heatmap, ctx = hm.ctx, r = hm.layout.cell_radius_m * hm.scale;
  ctx.fillStyle = "#1a1f26"; ctx.fillRect(0, 0, hm.c.width, hm.c.height);
  ctx.font = "12px sans-serif";
  for (const side of ["left", "right"]) {
    const [cx] = hm.centres[side];
    ctx.fillStyle = "#8a94a3";
    ctx.fillText(`${side} patch ${title}`, cx - 30, 14);
    const f = fills && fills[side];
    for (let i = 0; i < N_CELLS; i++) {
      const [x, y] = hm.cellXY(side, i);
      hexPath(ctx, x, y, r * 0.98);
      ctx.fillStyle = f ? f[i] : "#2c333d"; ctx.fill();
    }
  }
}

export const CLASS_COLORS = Array.from({ length: 17 }, (_, i) => `hsl(${(i * 360) / 17},70%,60%)`);

export function drawBars(canvas, probs, names) {
  const ctx = canvas.getContext("2d"), W = canvas.width, H = canvas.height;
  ctx.fillStyle = "#1a1f26"; ctx.fillRect(0, 0, W, H);
  const rowH = H / names.length, labelW = 118;
  ctx.font = "11px sans-serif"; ctx.textBaseline = "middle";
  let best = -1;
  if (probs) best = probs.indexOf(Math.max(...probs));
  names.forEach((n, i) => {
    const p = probs ? probs[i] : 0, y = i * rowH;
    ctx.fillStyle = i === best ? "#e6e9ee" : "#8a94a3";
    ctx.fillText(n, 2, y + rowH / 2);
    ctx.fillStyle = "#2c333d"; ctx.fillRect(labelW, y + 2, W - labelW - 40, rowH - 4);
    ctx.fillStyle = i === best ? "#4aa3ff" : CLASS_COLORS[i];
    ctx.fillRect(labelW, y + 2, (W - labelW - 40) * p, rowH - 4);
    ctx.fillStyle = "#e6e9ee"; ctx.fillText((p * 100).toFixed(0) + "%", W - 36, y + rowH / 2);
  });
}

// Scrolling history of probabilities (both patches stacked), drawn like uPlot: one polyline per class.
export class History {
  constructor(canvas, seconds = 10, rate = 25) {
    this.c = canvas; this.n = seconds * rate; this.buf = [[], []];
  }
  push(probs) {
    for (let s = 0; s < 2; s++) {
      this.buf[s].push(probs ? probs[s] : null);
      if (this.buf[s].length > this.n) this.buf[s].shift();
    }
  }
  draw() {
    const ctx = this.c.getContext("2d"), W = this.c.width, H = this.c.height, h = H / 2;
    ctx.fillStyle = "#1a1f26"; ctx.fillRect(0, 0, W, H);
    ctx.strokeStyle = "#2c333d"; ctx.beginPath(); ctx.moveTo(0, h); ctx.lineTo(W, h); ctx.stroke();
    ctx.fillStyle = "#8a94a3"; ctx.font = "10px sans-serif";
    ctx.fillText("left", 4, 10); ctx.fillText("right", 4, h + 10);
    for (let s = 0; s < 2; s++) {
      const b = this.buf[s], y0 = s * h;
      for (let k = 0; k < 17; k++) {
        ctx.strokeStyle = CLASS_COLORS[k]; ctx.lineWidth = 1.2; ctx.beginPath();
        let started = false;
        for (let i = 0; i < b.length; i++) {
          if (!b[i]) { started = false; continue; }
          const x = W - (b.length - 1 - i) * (W / this.n), y = y0 + h - 2 - b[i][k] * (h - 14);
          started ? ctx.lineTo(x, y) : ctx.moveTo(x, y); started = true;
        }
        ctx.stroke();
      }
    }
  }
}

// Line curves, each {name, color, values, max}; x = index.
export function drawCurves(canvas, series) {
  const ctx = canvas.getContext("2d"), W = canvas.width, H = canvas.height;
  ctx.fillStyle = "#1a1f26"; ctx.fillRect(0, 0, W, H);
  const n = Math.max(2, ...series.map((s) => s.values.length));
  ctx.font = "11px sans-serif";
  series.forEach((s, j) => {
    const max = s.max || Math.max(1e-9, ...s.values.filter((v) => v != null));
    ctx.strokeStyle = s.color; ctx.lineWidth = 2; ctx.beginPath();
    s.values.forEach((v, i) => {
      if (v == null) return;
      const x = 30 + (i / (n - 1)) * (W - 40), y = H - 16 - (v / max) * (H - 30);
      i ? ctx.lineTo(x, y) : ctx.moveTo(x, y);
    });
    ctx.stroke();
    const last = s.values.length ? s.values[s.values.length - 1] : null;
    ctx.fillStyle = s.color;
    ctx.fillText(`${s.name}${last != null ? ": " + last.toFixed(3) : ""}`, 34 + j * 150, 12);
  });
}

export function drawCounts(canvas, counts, names) {
  const ctx = canvas.getContext("2d"), W = canvas.width, H = canvas.height;
  ctx.fillStyle = "#1a1f26"; ctx.fillRect(0, 0, W, H);
  const max = Math.max(1, ...counts), w = W / counts.length;
  ctx.font = "9px sans-serif";
  counts.forEach((c, i) => {
    const h = (c / max) * (H - 40);
    ctx.fillStyle = CLASS_COLORS[i]; ctx.fillRect(i * w + 2, H - 28 - h, w - 4, h);
    ctx.fillStyle = "#e6e9ee"; ctx.fillText(String(c), i * w + 4, H - 32 - h);
    ctx.save(); ctx.translate(i * w + 4, H - 2); ctx.rotate(-0.5);
    ctx.fillStyle = "#8a94a3"; ctx.fillText(names[i].slice(0, 12), 0, 0); ctx.restore();
  });
}
