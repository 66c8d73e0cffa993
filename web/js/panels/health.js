// The skin-health panel: each cell coloured by its verdict on the patch layout, the
// first problems, and a network stream's counters. Polls /api/health (cached 1 s there).
import { get } from "../api.js";
import { Heatmap, paintCells } from "../draw.js";
import { el, fill } from "../dom.js";
import { ui } from "../store.js";

const $ = (id) => document.getElementById(id);
const FILL = { ok: "#1e7a4a", warn: "#c9961a", bad: "#e5484d" };
const state = { map: null, report: null, busy: false };

function render(h) {
  state.report = h;
  const panel = $("health-panel");
  panel.dataset.verdict = h.verdict;
  const tag = $("health-verdict");
  tag.textContent = h.verdict; tag.className = "tag " + (h.verdict === "ok" ? "ok" : h.verdict === "unknown" ? "" : h.verdict === "warn" ? "warn" : "bad");
  const fills = h.patches && Object.fromEntries(["left", "right"].map((s) => [s, h.patches[s].cells.map(([v]) => FILL[v] || "#2c333d")]));
  paintCells(state.map, fills);
  const lines = h.problems.length ? h.problems : ["no problem found"];
  const notes = h.patches ? ["left", "right"].flatMap((s) => h.patches[s].notes.map((n) => `${s}: ${n}`)) : [];
  fill($("health-problems"), [...lines, ...notes.slice(0, 2)].map((t) => el("li", {}, t)));
  const st = h.stream;
  $("health-stream").textContent = st
    ? `stream: ${st.rate_hz.map((r) => r.toFixed(0)).join(" / ")} Hz · received ${st.received} · lost ${st.lost} · late ${st.late} · reordered ${st.reordered} · duplicated ${st.duplicated} · malformed ${st.malformed}`
      + (st.latency_ms !== null ? ` · latency ${st.latency_ms.toFixed(1)} ms (p95 ${st.latency_p95_ms.toFixed(1)})` : "")
    : `window ${h.window_s.toFixed(1)} s`;
}

function cellAt(ev) {
  const c = $("health-map"), r = c.getBoundingClientRect();
  const hit = state.map.hit((ev.clientX - r.left) * c.width / r.width, (ev.clientY - r.top) * c.height / r.height);
  if (!hit || !state.report || !state.report.patches) return null;
  const [verdict, reason] = state.report.patches[hit.side].cells[hit.cell];
  return `${hit.side} cell ${hit.cell}: ${verdict}${reason ? " — " + reason : ""}`;
}

async function poll() {
  if (state.busy || $("tab-live").classList.contains("hidden")) return;
  state.busy = true;
  try { render(await get("/api/health")); } catch (e) { $("health-stream").textContent = "health: " + e.message; }
  finally { state.busy = false; }
}

export function initHealth() {
  state.map = new Heatmap($("health-map"), ui.layout);
  paintCells(state.map, null);
  $("health-map").addEventListener("mousemove", (ev) => { $("health-map").title = cellAt(ev) || ""; });
  poll();
  setInterval(poll, 2000);
}
