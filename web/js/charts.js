// Charts drawn by uPlot (MIT, from the npm registry; scripts/setup.sh installs it into
// web/node_modules and index.html loads it as window.uPlot). Without it (no npm on the
// machine) the page falls back to the canvas drawings of draw.js.
import { CLASS_COLORS, drawCurves, History } from "./draw.js";

const uPlot = window.uPlot;
export const haveCharts = typeof uPlot === "function";

const AXIS = { stroke: "#8a94a3", grid: { stroke: "#2c333d", width: 1 }, ticks: { stroke: "#2c333d" } };

// The probability history of both patches: a time axis (s), a fixed colour and a legend
// entry per class; the last `seconds` of the stream.
export class ProbHistory {
  constructor(box, canvas, names, seconds = 10) {
    this.seconds = seconds; this.t = []; this.p = [[], []]; this.last = 0;
    if (!haveCharts) { this.fallback = new History(canvas, seconds); return; }
    canvas.classList.add("hidden");
    const width = Math.max(320, box.clientWidth - 8);
    this.plots = ["left", "right"].map((side) => new uPlot({
      title: side + " patch", width, height: 170,
      scales: { x: { time: false }, y: { range: [0, 1] } },
      axes: [{ ...AXIS, label: "s" }, { ...AXIS, size: 40, values: (u, v) => v.map((x) => x.toFixed(1)) }],
      legend: { live: false },
      cursor: { show: false },
      series: [{ label: "t" }, ...names.map((n, k) => ({ label: n, stroke: CLASS_COLORS[k], width: 1.5, points: { show: false } }))],
    }, [[], ...names.map(() => [])], box));
  }
  push(t, probs) {
    if (this.fallback) { this.fallback.push(probs); return; }
    this.t.push(t);
    for (let s = 0; s < 2; s++) this.p[s].push(probs ? probs[s] : null);
    while (this.t.length && this.t[0] < t - this.seconds) { this.t.shift(); this.p[0].shift(); this.p[1].shift(); }
  }
  draw() {
    if (this.fallback) { this.fallback.draw(); return; }
    const now = performance.now();
    if (now - this.last < 100) return;  // 10 Hz is enough for the eye
    this.last = now;
    const t1 = this.t.length ? this.t[this.t.length - 1] : 0;
    const x = this.t.map((t) => t - t1);
    this.plots.forEach((u, s) => {
      const cols = CLASS_COLORS.map((_, k) => this.p[s].map((p) => (p ? p[k] : null)));
      u.setData([x, ...cols]);
    });
  }
}

// Loss and validation ACC per epoch, with axes (ACC on its own 0..1 scale).
export class TrainCurves {
  constructor(box, canvas) {
    this.canvas = canvas; this.box = box;
    if (!haveCharts) return;
    canvas.classList.add("hidden");
    this.plot = new uPlot({
      width: Math.max(320, box.clientWidth - 8), height: 180,
      scales: { x: { time: false }, acc: { range: [0, 1] } },
      axes: [{ ...AXIS, label: "epoch" }, { ...AXIS, label: "loss", size: 50 },
        { ...AXIS, scale: "acc", side: 1, label: "val ACC", size: 50, grid: { show: false } }],
      series: [{ label: "epoch" },
        { label: "loss", stroke: "#f0b429", width: 2 },
        { label: "val ACC", stroke: "#38c172", width: 2, scale: "acc" }],
    }, [[], [], []], box);
  }
  set(history) {
    if (!this.plot) {
      drawCurves(this.canvas, [
        { name: "loss", color: "#f0b429", values: history.map((x) => x.loss) },
        { name: "val ACC", color: "#38c172", values: history.map((x) => x.val_acc), max: 1 },
      ]);
      return;
    }
    const width = Math.max(320, this.box.clientWidth - 8);  // built while its tab was hidden
    if (this.box.clientWidth > 0 && Math.abs(width - this.plot.width) > 4) this.plot.setSize({ width, height: 180 });
    this.plot.setData([history.map((x, i) => x.epoch ?? i + 1), history.map((x) => x.loss), history.map((x) => x.val_acc ?? null)]);
  }
}
