// The Patches panel: both patches' cells as a heatmap of the chosen modality (shared with
// other tabs and the 3D view through /api/view), F_t per patch, and a click pokes a cell.
import { api, decodeFrames, post } from "../api.js";
import { Heatmap } from "../draw.js";
import { act, subscribe, ui } from "../store.js";

const $ = (id) => document.getElementById(id);

function render(m) {
  if (!ui.playback) {  // a playback of a stored trajectory (Data tab) borrows the heatmap
    ui.heat.draw(decodeFrames(m.frames), $("modality").value, m.ft);
    $("ft").textContent = "F_t (N)  left " + m.ft[0].map((v) => v.toFixed(2)).join(" ") + "   right " + m.ft[1].map((v) => v.toFixed(2)).join(" ");
  }
  const mod = m.view && m.view.modality;  // changed by another page or the 3D view's GUI
  if (mod && mod !== ui.modality && document.activeElement !== $("modality")) { ui.modality = mod; $("modality").value = mod; }
}

export function initPatches() {
  ui.heat = new Heatmap($("heatmap"), ui.layout);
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
  subscribe("tick", render);
}
