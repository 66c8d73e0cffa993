// The 3D view: viser's page in an iframe (through the console's relay when a token guards
// it), shown on load. Where the browser renders WebGL in software, the panel says so in
// its title and viser's own notice, which covers the view, is closed.
import { ui } from "../store.js";

const $ = (id) => document.getElementById(id);
const SOFTWARE = /swiftshader|llvmpipe|softpipe|software/i;
export const NOTICE_TITLE = "Software WebGL rendering detected";  // viser's wording

// The WebGL renderer this browser gives a page ("" if it does not say).
export function webglRenderer() {
  try {
    const gl = document.createElement("canvas").getContext("webgl2") || document.createElement("canvas").getContext("webgl");
    if (!gl) return "none";
    const info = gl.getExtension("WEBGL_debug_renderer_info");
    return info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
  } catch (e) { return "none"; }
}

// Close viser's software-rendering notification inside the frame (same origin through the
// relay; a cross-origin frame is left alone).
function closeNotice(frame) {
  let doc;
  try { doc = frame.contentDocument; } catch (e) { return; }
  if (!doc || !doc.body) return;
  const sweep = () => {
    for (const node of doc.querySelectorAll("[role='alert'], [class*='Notification-root']")) {
      if (!node.textContent.includes(NOTICE_TITLE) || node.dataset.smiClosed) continue;
      node.dataset.smiClosed = "1";
      const close = node.querySelector("button");
      if (close) close.click();
      node.style.display = "none";
    }
  };
  sweep();
  new MutationObserver(sweep).observe(doc.body, { childList: true, subtree: true });
}

export function initView3d() {
  const status = ui.status, frame = $("viser");
  if (status.viser_url && status.viser_url.startsWith("/")) {  // relayed behind the token
    const ws = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/viser/ws";
    status.viser_url = status.viser_url + "?websocket=" + encodeURIComponent(ws);
  }
  if (!status.viser_url) {
    frame.classList.add("hidden"); $("viser-missing").classList.remove("hidden");
    return;
  }
  const renderer = webglRenderer();
  const software = SOFTWARE.test(renderer) || renderer === "none";
  const note = $("viser-note");
  note.textContent = renderer === "none" ? "no WebGL in this browser" : software ? "software WebGL: slow, hide it to free the CPU" : "";
  note.title = renderer;
  note.classList.toggle("hidden", !software);
  frame.addEventListener("load", () => closeNotice(frame));
  frame.src = status.viser_url; $("viser-link").href = status.viser_url;
  $("btn-3d").onclick = () => {  // hiding the 3D view frees the CPU its rendering takes
    const off = frame.classList.toggle("hidden");
    frame.src = off ? "about:blank" : status.viser_url;
    $("btn-3d").textContent = off ? "show 3D" : "hide 3D";
  };
}
