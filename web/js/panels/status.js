// The header: status badges a person reads from a metre away (each red or amber with a
// one-line reason when it trips), the teleop and e-stop buttons, and the banners.
import { post } from "../api.js";
import { el, fill } from "../dom.js";
import { act, subscribe, ui } from "../store.js";

const $ = (id) => document.getElementById(id);
let banners = null;

function pill(id, text, cls) { const p = $(id); p.textContent = text; p.className = "pill " + (cls || ""); }

export function estop() {
  const latched = ui.last && ui.last.safety && ui.last.safety.estop;
  act(() => post(latched ? "/api/estop/release" : "/api/estop"), latched ? "e-stop released" : "E-STOP latched");
}

export function teleop() {
  const on = ui.last && ui.last.safety && ui.last.safety.teleop;
  act(() => post("/api/teleop", { enabled: !on }), on ? "teleop disabled" : "teleop enabled");
}

export function baseLock() {
  const locked = ui.last && ui.last.safety && ui.last.safety.base_locked;
  act(() => post("/api/base-lock", { locked: !locked }), locked ? "base free" : "base locked");
}

// Where frames come from: a stream's rate and losses, a replay's position; "silent" is red.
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
}

function render(m) {
  const sf = m.safety || {};
  const es = $("btn-estop");
  es.classList.toggle("latched", !!sf.estop); es.textContent = sf.estop ? "E-STOP LATCHED — release" : "E-STOP";
  $("btn-teleop").textContent = "Teleop: " + (sf.teleop ? "on" : "off");
  $("btn-teleop").classList.toggle("active", !!sf.teleop);
  pill("pill-teleop", sf.teleop ? "TELEOP ON" : "teleop off · T to enable", sf.teleop ? "ok" : "warn");
  $("btn-base").textContent = "Base: " + (sf.base_locked ? "locked" : "free");
  $("btn-base").classList.toggle("active", !!sf.base_locked);
  $("pill-teleop").title = sf.teleop ? "the robot follows the classified contact motions" : "commands are computed but not sent: press T or the Teleop button";
  const reason = sf.last_event || "";
  pill("pill-estop", sf.estop ? "E-STOP LATCHED" + (reason ? ": " + reason : "") : "e-stop free", sf.estop ? "bad" : "ok");
  const ikOk = sf.ik === "ok" || sf.ik === undefined;
  pill("pill-ik", ikOk ? "IK ok" : "IK: " + sf.ik, ikOk ? "ok" : "bad");
  pill("pill-sim", sf.simulation === false ? "sim off" : "sim t=" + m.t.toFixed(1) + " s", sf.simulation === false ? "warn" : "ok");
  renderSource(m);
  pill("pill-model", m.model ? "model " + m.model : "classifier off", m.model ? "ok" : "warn");
  const dogOk = sf.watchdog === "ok";
  pill("pill-watchdog", dogOk ? "watchdog ok" : "WATCHDOG: " + (reason.startsWith("no good skin frame") ? reason : "no skin frames"), dogOk ? "ok" : "bad");
  pill("pill-rtf", "RTF " + m.rtf.toFixed(2), m.rtf >= 0.95 ? "ok" : "warn");
  const text = (m.banners || []).join("\n");
  if (text !== banners) { banners = text; fill($("banners"), (m.banners || []).map((b) => el("div", {}, b))); }
}

export function initStatus() {
  $("btn-estop").onclick = estop;
  $("btn-teleop").onclick = teleop;
  $("btn-base").onclick = baseLock;
  $("btn-reset").onclick = () => act(() => post("/api/reset"), "scene reset");
  subscribe("tick", render);
  subscribe("conn", (ok) => pill("pill-conn", ok ? "connected" : "offline", ok ? "ok" : "bad"));
}
