// The Live tab's classification and commands: the top three classes per patch (large),
// the probability bars and history, the commands per side as gauges, safety in words,
// and the tick against its budget.
import { ProbHistory } from "../charts.js";
import { el, fill } from "../dom.js";
import { drawBars } from "../draw.js";
import { subscribe, ui } from "../store.js";

const $ = (id) => document.getElementById(id);
let history = null, gauges = null;

function renderTop3(probs, names) {
  ["left", "right"].forEach((side, i) => {
    const p = probs ? probs[i] : null;
    const order = p ? p.map((v, k) => [v, k]).sort((a, b) => b[0] - a[0]).slice(0, 3) : [];
    fill($("top3-" + side), order.length
      ? order.map(([v, k]) => el("li", {}, names[k], el("span", { class: "p" }, (100 * v).toFixed(0) + " %")))
      : [el("li", {}, "classifier off")]);
  });
}

// The bar is the share of each command's saturation.
function renderGauges(commands) {
  const names = ui.meta.commands, sat = ui.meta.command_saturation;
  if (!gauges) {
    gauges = [[], []];
    fill($("gauges"), ["left", "right"].map((side, i) => el("div", { class: "gauge-side" },
      el("h3", {}, side + " arm"),
      names.map((n) => {
        const f = el("div", { class: "fill" }), v = el("span", { class: "mono" });
        gauges[i].push([f, v]);
        return el("div", { class: "gauge", dataset: { cmd: `${side}-${n}` } },
          el("span", {}, n), el("div", { class: "track" }, el("div", { class: "mid" }), f), v);
      }))));
  }
  commands.forEach((row, i) => row.forEach((x, j) => {
    const [f, v] = gauges[i][j], s = Math.max(-1, Math.min(1, x / (sat[j] || 1)));
    f.style.left = (s < 0 ? 50 + 50 * s : 50) + "%"; f.style.width = Math.abs(50 * s) + "%";
    v.textContent = x.toFixed(3);
  }));
}

// What stops the robot now, in words (as control.safety.stop_reasons says it).
export function safetyLine(sf) {
  const all = [];
  if (sf.estop) all.push("E-STOP latched");
  if (sf.watchdog === "overdue") all.push("watchdog: no skin frames");
  if (sf.malformed) all.push("malformed frames");
  if (!sf.teleop) all.push("teleop off (commands not sent)");
  const sides = ["left", "right"].map((s, i) => (sf.side_stale || [])[i] ? `${s} patch silent`
    : (sf.side_stopped || [])[i] ? `${s}: no touch or low force` : null).filter(Boolean);
  const reasons = all.length ? all : sides;
  return reasons.length ? "stopped — " + reasons.join("; ") : "both arms may move";
}

function renderLatency(lat) {
  const budget = 1000 / ui.meta.rate_hz;
  const stages = ["physics", "sensing", "inference", "mapping", "ik", "publish"].filter((k) => k in lat);
  const tick = stages.reduce((a, k) => a + lat[k], 0);
  const c2c = ["left", "right"].map((s) => lat[`contact→command ${s}`]).filter((v) => v !== undefined);
  $("latency").textContent = `tick ${tick.toFixed(1)} ms of its ${budget.toFixed(0)} ms budget`
    + ` (${stages.map((k) => `${k} ${lat[k].toFixed(1)}`).join(", ")})`
    + `  ·  last contact → first command ${c2c.length ? Math.max(...c2c).toFixed(0) + " ms" : "—"}`;
  $("latency").classList.toggle("late", tick > budget);
}

function render(m) {
  const names = ui.meta.class_names, probs = m.probs;
  renderTop3(probs, names);
  drawBars($("bars-left"), probs ? probs[0] : null, names);
  drawBars($("bars-right"), probs ? probs[1] : null, names);
  $("pred-left").textContent = m.pred[0] || "—";
  $("pred-right").textContent = m.pred[1] || "—";
  history.push(m.t, probs);
  history.draw();
  renderGauges(m.commands);
  $("safety").textContent = "safety: " + safetyLine(m.safety || {});
  renderLatency(m.latency_ms);
}

export function initLive() {
  history = new ProbHistory($("history-box"), $("history"), ui.meta.class_names);
  subscribe("tick", render);
}
