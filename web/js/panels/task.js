// The Task panel: pick a demonstration (its scene is loaded into the live loop), let the
// simulated operator perform it through the skin (Run demo), take over at any time with
// the Inject panel (the operator waits; Resume hands the task back), and see the step it
// is on, the time, the motions and the outcome.
import { get, post, put } from "../api.js";
import { el, fill } from "../dom.js";
import { subscribe } from "../store.js";

const $ = (id) => document.getElementById(id);
let tasks = {};      // name -> {title, steps, time_limit_s}
let shown = null;    // the last status drawn (JSON), to redraw only on change
let wanted = null;   // the task asked for, until the tick says it is loaded

const STATE_TAG = {
  loaded: ["ready", ""], starting: ["starting", "warn"], running: ["running", "ok"],
  "taken-over": ["taken over", "warn"], success: ["success", "ok"], failed: ["failed", "bad"],
};

function say(text, bad = false) {
  $("task-msg").textContent = text;
  $("task-msg").classList.toggle("bad-text", bad);
}

async function call(fn, ok) {
  try { const r = await fn(); if (ok) say(ok); return r; }
  catch (e) { say(`${e.status || ""} ${e.message}`.trim(), true); return null; }
}

function pick() {
  const task = $("task-pick").value;
  wanted = task;
  say(task === "none" ? "loading the plain scene…" : `loading the ${task} scene…`);
  call(() => put("/api/task", { task }));
}

function demo(action) {
  const seed = Math.max(0, parseInt($("task-seed").value, 10) || 0);
  call(() => post("/api/demo", { action, seed }));
}

function steps(t) {
  const info = tasks[t.task];
  if (!info) return [];
  return info.steps.map((name, i) => {
    const cls = i < t.step_index || (t.state === "success") ? "done" : i === t.step_index ? "now" : "";
    return el("li", { class: cls }, name);
  });
}

function render(m) {
  const t = m.task;
  const loaded = t ? t.task : "none";
  if (wanted !== null && wanted === loaded) wanted = null;
  if (wanted === null && $("task-pick").value !== loaded && document.activeElement !== $("task-pick")) {
    $("task-pick").value = loaded;
  }
  const key = JSON.stringify(t) + (wanted || "");
  if (key === shown) return;
  shown = key;
  const panel = $("task-panel");
  panel.dataset.task = loaded;
  panel.dataset.state = t ? t.state : "none";
  const tag = $("task-state");
  if (!t) {
    tag.textContent = wanted ? "loading…" : "plain scene"; tag.className = "tag";
    fill($("task-steps")); $("task-info").textContent = "";
    ["btn-demo", "btn-demo-resume", "btn-demo-stop"].forEach((id) => { $(id).disabled = true; });
    if (!wanted) say("pick a task to load its scene: the robot goes home, teleop goes off");
    return;
  }
  const [label, cls] = STATE_TAG[t.state] || [t.state, ""];
  tag.textContent = `${t.title}: ${label}`; tag.className = "tag " + cls;
  fill($("task-steps"), steps(t));
  const n = Math.min(t.step_index + 1, t.steps);
  $("task-info").textContent = t.state === "loaded" && !t.motions ? "" :
    `step ${n}/${t.steps} · ${t.elapsed_s.toFixed(1)} s · ${t.motions} motions · ${t.misread} misread` +
    (t.redos ? ` · ${t.redos} ${t.redos === 1 ? "redo" : "redos"}` : "") + ` · seed ${t.seed}`;
  $("btn-demo").disabled = t.state === "starting";
  $("btn-demo").textContent = t.state === "running" || t.state === "taken-over" ? "Restart demo" : "Run demo";
  $("btn-demo-resume").disabled = t.state !== "taken-over";
  $("btn-demo-stop").disabled = !(t.state === "running" || t.state === "starting");
  if (!wanted) say(t.state === "running" ? `now: ${t.step}` : t.message, t.state === "failed");
}

export async function initTask() {
  const list = await get("/api/tasks");
  for (const t of list.tasks) {
    tasks[t.name] = t;
    $("task-pick").appendChild(el("option", { value: t.name }, `${t.name}: ${t.title}`));
  }
  $("task-pick").value = list.loaded;
  $("task-pick").disabled = !list.can_load;
  if (!list.can_load) say(`Task scenes off: ${list.note}.`);
  $("task-pick").onchange = pick;
  $("btn-demo").onclick = () => demo("run");
  $("btn-demo-resume").onclick = () => demo("resume");
  $("btn-demo-stop").onclick = () => demo("stop");
  subscribe("tick", render);
}
