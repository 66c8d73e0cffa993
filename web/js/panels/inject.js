// The Inject panel: fire or hold a motion of the simulated hand; disabled (with the
// source's reason) when frames come from a source that cannot inject.
import { post } from "../api.js";
import { act, subscribe, ui } from "../store.js";

const $ = (id) => document.getElementById(id);
let holding = false;

function fillSelect(sel, items, labels) {
  for (let i = 0; i < items.length; i++) {
    const o = document.createElement("option"); o.value = items[i]; o.textContent = labels ? labels[i] : items[i];
    sel.appendChild(o);
  }
}

function body(hold) {
  return {
    patch: $("inj-patch").value, motion: $("inj-motion").value, operator: $("inj-operator").value,
    force: parseFloat($("inj-force").value), duration_s: parseFloat($("inj-duration").value), hold,
  };
}

export function fire() {
  if (ui.injectOff) return;
  act(() => post("/api/inject", body(false)), (r) => `injected ${r.motion} on ${r.sides.join("+")}`);
}

export function toggleHold() {
  if (ui.injectOff) return;
  if (holding) act(() => post("/api/inject/stop"), "released");
  else act(() => post("/api/inject", body(true)), (r) => `holding ${r.motion}`);
  holding = !holding; $("btn-hold").classList.toggle("active", holding);
}

export function choosePatch(k) { $("inj-patch").value = ["left", "right", "both"][k]; }

export function stepMotion(by) {
  const sel = $("inj-motion");
  sel.selectedIndex = (sel.selectedIndex + by + sel.options.length) % sel.options.length;
}

function render(m) {
  $("inject-state").dataset.injecting = m.injecting ? JSON.stringify(m.injecting) : "";
  const src = m.source;
  const off = !!src && !src.can_inject;
  if (off === ui.injectOff) return;
  ui.injectOff = off;
  ["btn-inject", "btn-hold"].forEach((id) => { $(id).disabled = off; });
  $("inject-off").textContent = off ? `Injection off: ${src.note}.` : "";
  $("inject-off").classList.toggle("hidden", !off);
}

export function initInject() {
  fillSelect($("inj-motion"), ui.meta.classes, ui.meta.class_names);
  fillSelect($("inj-operator"), ui.meta.operators);
  $("inj-force").addEventListener("input", () => { $("inj-force-v").textContent = (+$("inj-force").value).toFixed(1); });
  $("btn-inject").onclick = fire;
  $("btn-hold").onclick = toggleHold;
  subscribe("tick", render);
}
