// The console page: live view, injection, safety; labelling and training live in their modules.
import { api, decodeFrames, get, post, stream, url } from "./api.js";
import { drawBars, Heatmap, History, setStops } from "./draw.js";
import { initData, onStoreRev, playback } from "./data.js";
import { el, fill } from "./dom.js";
import { initHealth } from "./health.js";
import { initTrain, onJob, onModelsRev } from "./train.js";

const $ = (id) => document.getElementById(id);
export const ui = { meta: null, last: null, heat: null, history: null, hold: false, revs: {}, banners: null, cmdCells: null, jobFetch: 0 };

export function toast(msg, bad = false) {
  const el = $("inject-state");
  el.textContent = msg; el.style.color = bad ? "#e5484d" : "";
  console[bad ? "warn" : "log"](msg);
}

export async function act(fn, ok) {
  try { const r = await fn(); if (ok) toast(typeof ok === "function" ? ok(r) : ok); return r; }
  catch (e) { toast(`${e.status || ""} ${e.message}`, true); alert(e.message); return null; }
}

function fillSelect(sel, items, labels) {
  for (let i = 0; i < items.length; i++) {
    const o = document.createElement("option"); o.value = items[i]; o.textContent = labels ? labels[i] : items[i];
    sel.appendChild(o);
  }
}

function tabs() {
  document.querySelectorAll(".tabs button").forEach((b) => b.addEventListener("click", () => {
    document.querySelectorAll(".tabs button").forEach((x) => x.classList.toggle("active", x === b));
    document.querySelectorAll(".tab").forEach((t) => t.classList.toggle("hidden", t.id !== "tab-" + b.dataset.tab));
  }));
}

function injectBody(hold) {
  return {
    patch: $("inj-patch").value, motion: $("inj-motion").value, operator: $("inj-operator").value,
    force: parseFloat($("inj-force").value), duration_s: parseFloat($("inj-duration").value), hold,
  };
}

function fire() { act(() => post("/api/inject", injectBody(false)), (r) => `injected ${r.motion} on ${r.sides.join("+")}`); }
function toggleHold() {
  if (ui.hold) act(() => post("/api/inject/stop"), "released");
  else act(() => post("/api/inject", injectBody(true)), (r) => `holding ${r.motion}`);
  ui.hold = !ui.hold; $("btn-hold").classList.toggle("active", ui.hold);
}
function estop() {
  const latched = ui.last && ui.last.safety && ui.last.safety.estop;
  act(() => post(latched ? "/api/estop/release" : "/api/estop"), latched ? "e-stop released" : "E-STOP latched");
}
function teleop() {
  const on = ui.last && ui.last.safety && ui.last.safety.teleop;
  act(() => post("/api/teleop", { enabled: !on }), on ? "teleop disabled" : "teleop enabled");
}

function keys() {
  document.addEventListener("keydown", (ev) => {
    if (["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement.tagName) && ev.key !== "Escape") return;
    const sel = $("inj-motion");
    const k = ev.key;
    if (k === "Escape" || k === "e" || k === "E") estop();
    else if ((k === "i" || k === "I") && !ui.injectOff) fire();
    else if ((k === "h" || k === "H") && !ui.injectOff) toggleHold();
    else if (k === "t" || k === "T") teleop();
    else if (k === "1" || k === "2" || k === "3") $("inj-patch").value = ["left", "right", "both"][+k - 1];
    else if (k === "[" || k === "]") sel.selectedIndex = (sel.selectedIndex + (k === "]" ? 1 : sel.options.length - 1)) % sel.options.length;
    else if (k === "r" || k === "R") $("btn-record").click();
    else if (k === "w" || k === "W") $("btn-wrong").click();
    else if ((k === "z" || k === "Z") && (ev.ctrlKey || ev.metaKey)) $("btn-undo").click();
    else return;
    ev.preventDefault();
  });
}

function pill(id, text, cls) { const el = $(id); el.textContent = text; el.className = "pill " + (cls || ""); }

// Where frames come from; a source that cannot inject disables the injection controls.
function renderSource(m) {
  const src = m.source;
  if (!src) { pill("pill-source", "no source", "warn"); return; }
  const st = src.stream;
  let text = "source " + src.kind, cls = "ok";
  if (st) {
    const rate = Math.min(...st.rate_hz);
    text = `${src.name} ${rate.toFixed(0)} Hz · lost ${st.lost} · late ${st.late}` + (st.malformed ? ` · bad ${st.malformed}` : "");
    if (st.silent_s === null || st.silent_s > 0.1) { text = `${src.name} silent` + (st.silent_s ? ` ${st.silent_s.toFixed(1)} s` : ""); cls = "bad"; }
    else if (rate < 90) cls = "warn";
  } else if (src.position) {
    text = `${src.kind} ${src.position[0]}/${src.position[1]}` + (src.looping ? " ⟳" : "");
  }
  const stale = (m.safety && m.safety.side_stale) || [];
  ["left", "right"].forEach((s, i) => { if (stale[i]) { text += ` · ${s} silent`; cls = "bad"; } });
  pill("pill-source", text, cls);
  $("pill-source").title = src.name + (src.note ? " — " + src.note : "");
  const off = !src.can_inject;
  if (off !== ui.injectOff) {
    ui.injectOff = off;
    ["btn-inject", "btn-hold"].forEach((id) => { $(id).disabled = off; });
    $("inject-off").textContent = off ? `Injection off: ${src.note}.` : "";
    $("inject-off").classList.toggle("hidden", !off);
  }
}

function render(m) {
  const names = ui.meta.class_names;
  const probs = m.probs;
  drawBars($("bars-left"), probs ? probs[0] : null, names);
  drawBars($("bars-right"), probs ? probs[1] : null, names);
  $("pred-left").textContent = m.pred[0] || "—";
  $("pred-right").textContent = m.pred[1] || "—";
  ui.history.push(probs);
  ui.history.draw();
  if (!playback.active) {
    ui.heat.draw(decodeFrames(m.frames), $("modality").value, m.ft);
    $("ft").textContent = "F_t (N)  left " + m.ft[0].map((v) => v.toFixed(2)).join(" ") + "   right " + m.ft[1].map((v) => v.toFixed(2)).join(" ");
  }
  const cmd = ui.meta.commands;
  if (!ui.cmdCells) {  // built once; later ticks only set the numbers
    ui.cmdCells = [[], []];
    const rows = [el("tr", {}, el("th"), cmd.map((c) => el("th", {}, c)))];
    ["left", "right"].forEach((s, i) => rows.push(el("tr", {}, el("td", {}, s),
      cmd.map((c) => { const td = el("td", { dataset: { cmd: `${s}-${c}` } }); ui.cmdCells[i].push(td); return td; }))));
    fill($("commands"), rows);
  }
  m.commands.forEach((row, i) => row.forEach((v, j) => { ui.cmdCells[i][j].textContent = v.toFixed(3); }));
  const sf = m.safety || {};
  $("safety").textContent = "safety: " + Object.entries(sf).map(([k, v]) => `${k}=${typeof v === "object" ? JSON.stringify(v) : v}`).join("  ");
  $("latency").textContent = "latency (ms): " + (Object.entries(m.latency_ms).map(([k, v]) => `${k} ${v.toFixed(2)}`).join("  ") || "—");
  const es = $("btn-estop");
  es.classList.toggle("latched", !!sf.estop); es.textContent = sf.estop ? "E-STOP LATCHED — release" : "E-STOP";
  $("btn-teleop").textContent = "Teleop: " + (sf.teleop ? "on" : "off");
  $("btn-teleop").classList.toggle("active", !!sf.teleop);
  pill("pill-sim", sf.simulation === false ? "sim off" : "sim t=" + m.t.toFixed(1) + " s", sf.simulation === false ? "warn" : "ok");
  renderSource(m);
  pill("pill-model", m.model ? "model " + m.model : "classifier off", m.model ? "ok" : "warn");
  pill("pill-watchdog", "watchdog " + (sf.watchdog ?? "?"), sf.watchdog === "ok" || sf.watchdog === true ? "ok" : "bad");
  pill("pill-rtf", "RTF " + m.rtf.toFixed(2), m.rtf >= 0.95 ? "ok" : "warn");
  $("inject-state").dataset.injecting = m.injecting ? JSON.stringify(m.injecting) : "";
  const banners = (m.banners || []).join("\n");
  if (banners !== ui.banners) { ui.banners = banners; fill($("banners"), (m.banners || []).map((b) => el("div", {}, b))); }
  const mod = m.view && m.view.modality;  // shared with other pages and the 3D view
  if (mod && mod !== ui.modality && document.activeElement !== $("modality")) { ui.modality = mod; $("modality").value = mod; }
  const rec = m.recording;
  $("rec-progress").value = rec && !rec.finished ? rec.done : 0;
  $("rec-state").textContent = rec ? (rec.finished ? (rec.error ? "recording failed: " + rec.error : `recorded ${rec.label} (ids ${(rec.ids || []).join(", ")})`) : `recording ${rec.label}… ${rec.done}/${rec.steps}`) : "";
  if (m.revs.store !== ui.revs.store) onStoreRev();
  if (m.revs.models !== ui.revs.models) onModelsRev();
  if (m.revs.job !== ui.revs.job) {  // the stream carries a summary; curves and results come from /api/train
    const n = ++ui.jobFetch;
    get("/api/train").then((j) => { if (n === ui.jobFetch) onJob(j); }).catch(() => {});
  }
  ui.revs = m.revs;
}

async function main() {
  ui.meta = await get("/api/meta");
  setStops(ui.meta.color_stops);
  const status = await get("/api/status");
  const layout = await get("/api/layout");
  ui.heat = new Heatmap($("heatmap"), layout);
  ui.history = new History($("history"));
  fillSelect($("inj-motion"), ui.meta.classes, ui.meta.class_names);
  fillSelect($("inj-operator"), ui.meta.operators);
  $("inj-force").addEventListener("input", () => { $("inj-force-v").textContent = (+$("inj-force").value).toFixed(1); });
  if (status.viser_url && status.viser_url.startsWith("/")) {  // relayed behind the token
    const ws = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/viser/ws";
    status.viser_url = status.viser_url + "?websocket=" + encodeURIComponent(ws);
  }
  if (status.viser_url) {
    $("viser").src = status.viser_url; $("viser-link").href = status.viser_url;
    $("btn-3d").onclick = () => {  // hiding the 3D view frees the CPU its rendering takes
      const on = $("viser").classList.toggle("hidden");
      $("viser").src = on ? "about:blank" : status.viser_url;
      $("btn-3d").textContent = on ? "show 3D" : "hide 3D";
    };
  } else {
    $("viser").classList.add("hidden"); $("viser-missing").classList.remove("hidden");
  }
  $("heatmap").addEventListener("click", (ev) => {
    const r = $("heatmap").getBoundingClientRect();
    const sx = $("heatmap").width / r.width, sy = $("heatmap").height / r.height;
    const hit = ui.heat.hit((ev.clientX - r.left) * sx, (ev.clientY - r.top) * sy);
    if (hit && !ui.injectOff) act(() => post("/api/poke", { patch: hit.side, cell: hit.cell }), `poked ${hit.side} cell ${hit.cell}`);
  });
  $("modality").onchange = () => {
    ui.modality = $("modality").value;
    $("modality").blur();  // focus would keep other tabs' and the 3D view's changes out
    act(() => api("PUT", "/api/view", { modality: ui.modality }));
  };
  $("btn-inject").onclick = fire;
  $("btn-hold").onclick = toggleHold;
  $("btn-estop").onclick = estop;
  $("btn-teleop").onclick = teleop;
  $("btn-reset").onclick = () => act(() => post("/api/reset"), "scene reset");
  $("btn-export").href = url("/api/export");
  tabs(); keys();
  initData(); initTrain(); initHealth(layout);
  stream((m) => { ui.last = m; window.__smi_last = m; render(m); }, (ok) => pill("pill-conn", ok ? "connected" : "offline", ok ? "ok" : "bad"));
  document.body.dataset.ready = "1";
}

main();
