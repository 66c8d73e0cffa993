// The Train tab: retrain: start/cancel, progress and curves, comparison with the current model, model list.
import { get, post } from "../api.js";
import { act, subscribe, ui } from "../store.js";
import { el, fill } from "../dom.js";
import { TrainCurves } from "../charts.js";
import { color } from "../draw.js";

const $ = (id) => document.getElementById(id);
let shownResult = null, curves = null, jobFetch = 0;

function pct(v) { return v == null ? "—" : (100 * v).toFixed(1) + "%"; }

// The change of a class's ACC, in percentage points, coloured by its sign.
function change(a, b) {
  if (a == null || b == null) return el("td", {}, "—");
  const d = 100 * (b - a);
  return el("td", { class: d > 0.05 ? "up" : d < -0.05 ? "down" : "" }, (d > 0 ? "+" : "") + d.toFixed(1) + " pp");
}

// A confusion matrix as a labelled heatmap: rows the true class, columns the predicted
// one (numbered as the rows), each cell the share of its row; hover for the counts.
function confusionTable(cm, names) {
  if (!cm) return el("p", { class: "muted" }, "no confusion matrix");
  const head = el("tr", {}, el("th"), names.map((n, j) => el("th", { title: n }, String(j + 1))));
  return el("table", { class: "cm" }, head, cm.map((row, i) => {
    const tot = row.reduce((a, b) => a + b, 0) || 1;
    return el("tr", {}, el("th", { class: "row" }, `${i + 1} ${names[i]}`), row.map((v, j) => {
      const share = v / tot;
      const td = el("td", { title: `${names[i]} → ${names[j]}: ${v} (${(100 * share).toFixed(0)} %)` },
        share >= 0.1 ? (100 * share).toFixed(0) : "");
      td.style.background = color(share); td.style.color = share > 0.5 ? "#000" : "#e6e9ee";
      return td;
    }));
  }));
}

function renderResult(job) {
  const cur = job.current ? job.current.metrics || {} : {};
  const neu = job.metrics || {};
  const names = ui.meta.classes;
  const pcur = cur.per_class || [], pnew = neu.per_class || [];
  const rows = [
    el("tr", {}, el("th"), el("th", {}, `current ${job.current ? job.current.version : "(none)"}`), el("th", {}, `new ${job.version}`), el("th", {}, "change")),
    el("tr", {}, el("td", {}, el("b", {}, "val ACC (eq. 11)")), el("td", {}, pct(cur.acc)), el("td", {}, pct(neu.acc)), change(cur.acc, neu.acc)),
  ];
  // What the data allow beside it: the share of steps at or after the action begins.
  [["ceiling (data allow)", "ceiling"], ["ACC after action", "acc_after_action"], ["ACC at last step", "acc_last"]]
    .forEach(([label, key]) => rows.push(el("tr", {}, el("td", {}, label), el("td", {}, pct(cur[key])), el("td", {}, pct(neu[key])), key === "ceiling" ? el("td") : change(cur[key], neu[key]))));
  // The verdict's two parts: the recordings made since the lineage's first model and the known ones.
  const v = neu.comparison;
  for (const [label, part, key] of v ? [["recorded since the first model", v.fresh, "acc_after_action"], ["known trajectories", v.known, "acc"]] : []) {
    if (!part) continue;
    const a = part.current[key], b = part.new[key];
    rows.push(el("tr", {}, el("td", {}, el("b", {}, `${label} (${part.n_val}) ${key === "acc" ? "eq. 11" : "after action"}`)), el("td", {}, pct(a)), el("td", {}, pct(b)), change(a, b)));
  }
  names.forEach((n, i) => rows.push(el("tr", {}, el("td", {}, n), el("td", {}, pct(pcur[i])), el("td", {}, pct(pnew[i])), change(pcur[i], pnew[i]))));
  fill($("tr-compare"), rows);
  // Which classes the new model gets worse (per-class ACC on the same trajectories).
  const worse = names.map((n, i) => [ui.meta.class_names[i], pcur[i], pnew[i]])
    .filter(([, a, b]) => a != null && b != null && b < a - 0.005)
    .sort((x, y) => (x[2] - x[1]) - (y[2] - y[1]));
  const same = job.current && job.current.same_split ? "both on the new model's validation trajectories" : "each on its own validation split";
  $("tr-worse").textContent = (v ? (v.better ? "Verdict: better. " : "Verdict: not better. ") : "") + (worse.length
    ? `Activating makes ${worse.length} class${worse.length > 1 ? "es" : ""} worse: ` + worse.map(([n, a, b]) => `${n} ${(100 * (b - a)).toFixed(1)} pts`).join(", ")
    : "No class gets worse.") + ` (${same})` + (v ? ` — rule: ${v.rule}` : "");
  $("btn-activate-new").textContent = worse.length ? `Activate new model (${worse.length} worse)` : "Activate new model";
  const labels = ui.meta.class_names;
  fill($("cm-current"), confusionTable(cur.confusion, labels));
  fill($("cm-new"), confusionTable(neu.confusion, labels));
  $("tr-result").classList.remove("hidden");
  $("btn-activate-new").onclick = () => act(() => post(`/api/models/${job.version}/activate`), `activated ${job.version}`).then(() => $("tr-result").classList.add("hidden"));
  $("btn-keep").onclick = () => $("tr-result").classList.add("hidden");
}

// Seconds left, from when this page saw the epochs end (the reports carry no times).
const seen = { version: null, marks: [] };
function eta(job, epochs) {
  if (job.version !== seen.version) { seen.version = job.version; seen.marks = []; }
  const e = job.epoch || 0, last = seen.marks[seen.marks.length - 1];
  if (!last || last[0] !== e) seen.marks.push([e, performance.now()]);
  if (job.state !== "running" || seen.marks.length < 2) return "";
  const [e0, t0] = seen.marks[0], [e1, t1] = seen.marks[seen.marks.length - 1];
  if (e1 <= e0) return "";
  const s = ((t1 - t0) / 1000 / (e1 - e0)) * (epochs - e1);
  return ` · about ${s < 90 ? Math.round(s) + " s" : Math.round(s / 60) + " min"} left`;
}

function onJob(job) {
  if (!job) return;
  const h = job.history || [];
  const epochs = job.epochs || 1;
  $("tr-progress").max = epochs; $("tr-progress").value = job.state === "done" ? epochs : job.epoch || 0;
  $("tr-state").textContent = `${job.state}${job.version ? " " + job.version : ""} · epoch ${job.epoch || 0}/${epochs}` + eta(job, epochs) + (job.error ? " · " + job.error.split("\n")[0] : "") + (job.waiting ? " · " + job.waiting : "");
  $("tr-state").dataset.state = job.state;
  if (!curves) curves = new TrainCurves($("tr-curves-box"), $("tr-curves"));
  curves.set(h);
  if (job.state === "done" && shownResult !== job.version) { shownResult = job.version; renderResult(job); }
}

function modelRow(v, active) {
  const on = v.version === active;
  return el("tr", { dataset: { version: v.version }, class: on ? "selected" : "" },
    el("td", {}, v.version + (on ? " (active)" : "")), el("td", {}, pct((v.metrics || {}).acc)),
    el("td", {}, (v.data_hash || "").slice(0, 10)), el("td", {}, new Date(v.created * 1000).toLocaleString()),
    el("td", {}, v.note), el("td", {}, on ? null : el("button", { class: "activate" }, "activate")));
}

async function onModelsRev() {
  let m;
  try { m = await get("/api/models"); } catch (e) { fill($("model-table"), el("tr", {}, el("td", {}, e.message))); return; }
  const head = el("tr", {}, ["version", "val ACC", "data hash", "date", "note", ""].map((h) => el("th", {}, h)));
  fill($("model-table"), head, m.items.map((v) => modelRow(v, m.active)));
}

export function initTrain() {
  $("btn-train").onclick = () => act(() => post("/api/train", { epochs: $("tr-epochs").value ? +$("tr-epochs").value : null, fine_tune: $("tr-finetune").checked, preset: $("tr-preset").value }), (j) => `retrain ${j.version} started`);
  $("btn-train-cancel").onclick = () => act(() => post("/api/train/cancel"), "cancel requested");
  $("btn-rollback").onclick = () => act(() => post("/api/models/rollback"), (v) => `rolled back to ${v.version}`);
  $("model-table").addEventListener("click", (ev) => {
    if (!ev.target.classList.contains("activate")) return;
    const v = ev.target.closest("tr").dataset.version;
    act(() => post(`/api/models/${v}/activate`), `activated ${v}`);
  });
  subscribe("rev:models", onModelsRev);
  subscribe("rev:job", () => {  // the stream carries a summary; curves and results come from /api/train
    const n = ++jobFetch;
    get("/api/train").then((j) => { if (n === jobFetch) onJob(j); }).catch(() => {});
  });
  onModelsRev();
  get("/api/train").then(onJob).catch(() => { $("tr-state").textContent = "training not available"; });
}
