// The console page: live view, injection, safety; labelling, training and health live in
// their modules, and the shared state in store.js (modules import it, never this file).
import { api, decodeFrames, get, post, stream, url } from "./api.js";
import { ProbHistory } from "./charts.js";
import { drawBars, Heatmap, setStops } from "./draw.js";
import { initData, onStoreRev, playback } from "./data.js";
import { el, fill } from "./dom.js";
import { initHealth } from "./health.js";
import { act, toast, ui } from "./store.js";
import { initTrain, onJob, onModelsRev } from "./train.js";

const $ = (id) => document.getElementById(id);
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

function help(show) { $("help").classList.toggle("hidden", show === undefined ? undefined : !show); }

function keys() {
  document.addEventListener("keydown", (ev) => {
    if (["INPUT", "SELECT", "TEXTAREA"].includes(document.activeElement.tagName) && ev.key !== "Escape") return;
    const sel = $("inj-motion");
    const k = ev.key;
    const helpOpen = !$("help").classList.contains("hidden");
    if (k === "?") { help(); ev.preventDefault(); return; }
    if (helpOpen && k === "Escape") { help(false); ev.preventDefault(); return; }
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

// The three most likely classes per patch, large.
function renderTop3(probs, names) {
  ["left", "right"].forEach((side, i) => {
    const p = probs ? probs[i] : null;
    const order = p ? p.map((v, k) => [v, k]).sort((a, b) => b[0] - a[0]).slice(0, 3) : [];
    fill($("top3-" + side), order.length
      ? order.map(([v, k]) => el("li", {}, names[k], el("span", { class: "p" }, (100 * v).toFixed(0) + " %")))
      : [el("li", {}, "classifier off")]);
  });
}

// The commands per side as gauges: the bar is the share of each command's saturation.
function renderGauges(commands) {
  const names = ui.meta.commands, sat = ui.meta.command_saturation;
  if (!ui.gauges) {
    ui.gauges = [[], []];
    fill($("gauges"), ["left", "right"].map((side, i) => el("div", { class: "gauge-side" },
      el("h3", {}, side + " arm"),
      names.map((n) => {
        const f = el("div", { class: "fill" }), v = el("span", { class: "mono" });
        ui.gauges[i].push([f, v]);
        return el("div", { class: "gauge", dataset: { cmd: `${side}-${n}` } },
          el("span", {}, n), el("div", { class: "track" }, el("div", { class: "mid" }), f), v);
      }))));
  }
  commands.forEach((row, i) => row.forEach((x, j) => {
    const [f, v] = ui.gauges[i][j], s = Math.max(-1, Math.min(1, x / (sat[j] || 1)));
    f.style.left = (s < 0 ? 50 + 50 * s : 50) + "%"; f.style.width = Math.abs(50 * s) + "%";
    v.textContent = x.toFixed(3);
  }));
}

// What stops the robot now, in words (as control.safety.stop_reasons says it).
function safetyLine(sf) {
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

function render(m) {
  const names = ui.meta.class_names;
  const probs = m.probs;
  renderTop3(probs, names);
  drawBars($("bars-left"), probs ? probs[0] : null, names);
  drawBars($("bars-right"), probs ? probs[1] : null, names);
  $("pred-left").textContent = m.pred[0] || "—";
  $("pred-right").textContent = m.pred[1] || "—";
  ui.history.push(m.t, probs);
  ui.history.draw();
  if (!playback.active) {
    ui.heat.draw(decodeFrames(m.frames), $("modality").value, m.ft);
    $("ft").textContent = "F_t (N)  left " + m.ft[0].map((v) => v.toFixed(2)).join(" ") + "   right " + m.ft[1].map((v) => v.toFixed(2)).join(" ");
  }
  renderGauges(m.commands);
  const sf = m.safety || {};
  $("safety").textContent = "safety: " + safetyLine(sf);
  const lat = m.latency_ms, budget = 1000 / ui.meta.rate_hz;
  const stages = ["physics", "sensing", "inference", "mapping", "ik", "publish"].filter((k) => k in lat);
  const tick = stages.reduce((a, k) => a + lat[k], 0);
  const c2c = ["left", "right"].map((s) => lat[`contact→command ${s}`]).filter((v) => v !== undefined);
  $("latency").textContent = `tick ${tick.toFixed(1)} ms of its ${budget.toFixed(0)} ms budget`
    + ` (${stages.map((k) => `${k} ${lat[k].toFixed(1)}`).join(", ")})`
    + `  ·  last contact → first command ${c2c.length ? Math.max(...c2c).toFixed(0) + " ms" : "—"}`;
  $("latency").classList.toggle("late", tick > budget);
  const es = $("btn-estop");
  es.classList.toggle("latched", !!sf.estop); es.textContent = sf.estop ? "E-STOP LATCHED — release" : "E-STOP";
  $("btn-teleop").textContent = "Teleop: " + (sf.teleop ? "on" : "off");
  $("btn-teleop").classList.toggle("active", !!sf.teleop);
  pill("pill-teleop", sf.teleop ? "TELEOP ON" : "teleop off · T to enable", sf.teleop ? "ok" : "warn");
  $("pill-teleop").title = sf.teleop ? "the robot follows the classified contact motions" : "commands are computed but not sent: press T or the Teleop button";
  const reason = sf.last_event || "";
  pill("pill-estop", sf.estop ? "E-STOP LATCHED" + (reason ? ": " + reason : "") : "e-stop free", sf.estop ? "bad" : "ok");
  pill("pill-ik", sf.ik === "ok" || sf.ik === undefined ? "IK ok" : "IK: " + sf.ik, sf.ik === "ok" || sf.ik === undefined ? "ok" : "bad");
  pill("pill-sim", sf.simulation === false ? "sim off" : "sim t=" + m.t.toFixed(1) + " s", sf.simulation === false ? "warn" : "ok");
  renderSource(m);
  pill("pill-model", m.model ? "model " + m.model : "classifier off", m.model ? "ok" : "warn");
  const dogOk = sf.watchdog === "ok";
  pill("pill-watchdog", dogOk ? "watchdog ok" : "WATCHDOG: " + (reason.startsWith("no good skin frame") ? reason : "no skin frames"), dogOk ? "ok" : "bad");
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
  ui.history = new ProbHistory($("history-box"), $("history"), ui.meta.class_names);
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
  $("btn-help").onclick = () => help();
  $("help").onclick = (ev) => { if (ev.target === $("help")) help(false); };
  $("btn-reset").onclick = () => act(() => post("/api/reset"), "scene reset");
  $("btn-export").href = url("/api/export");
  tabs(); keys();
  initData(); initTrain(); initHealth(layout);
  stream((m) => { ui.last = m; window.__smi_last = m; render(m); }, (ok) => pill("pill-conn", ok ? "connected" : "offline", ok ? "ok" : "bad"));
  document.body.dataset.ready = "1";
}

main();
