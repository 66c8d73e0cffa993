// The console page's entry: it loads what the panels need, starts each panel, and
// publishes the server's stream to the store (store.js) that the panels subscribe to.
// It renders nothing itself; each panel is a module of panels/.
import { get, stream, url } from "./api.js";
import { setStops } from "./draw.js";
import { initKeys } from "./keys.js";
import { initData } from "./panels/data.js";
import { initHealth } from "./panels/health.js";
import { initInject } from "./panels/inject.js";
import { initLive } from "./panels/live.js";
import { initPatches } from "./panels/patches.js";
import { initStatus } from "./panels/status.js";
import { initTask } from "./panels/task.js";
import { initTrain } from "./panels/train.js";
import { initView3d } from "./panels/view3d.js";
import { publish, ui } from "./store.js";

const $ = (id) => document.getElementById(id);

function tabs() {
  document.querySelectorAll(".tabs button").forEach((b) => b.addEventListener("click", () => {
    document.querySelectorAll(".tabs button").forEach((x) => x.classList.toggle("active", x === b));
    document.querySelectorAll(".tab").forEach((t) => t.classList.toggle("hidden", t.id !== "tab-" + b.dataset.tab));
  }));
}

// Revisions the stream carries: a change tells the panel that shows it to fetch again.
const REVS = ["store", "models", "job"];
let revs = {};

async function main() {
  ui.meta = await get("/api/meta");
  setStops(ui.meta.color_stops);
  ui.status = await get("/api/status");
  ui.layout = await get("/api/layout");
  initStatus(); initView3d(); initPatches(); initInject(); initLive();
  initData(); initTrain(); initHealth(); initKeys(); tabs();
  await initTask();
  $("btn-export").href = url("/api/export");
  stream((m) => {
    window.__smi_last = m;
    publish("tick", m);
    for (const r of REVS) if (m.revs[r] !== revs[r]) publish("rev:" + r, m.revs[r]);
    revs = m.revs;
  }, (ok) => publish("conn", ok));
  document.body.dataset.ready = "1";
}

main();
