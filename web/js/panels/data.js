// The Data tab: record, "that was wrong", trajectory list, playback, relabel/tag/delete/undo, counts.
import { api, decodeFrames, del, get, patch, post } from "../api.js";
import { act, subscribe, ui } from "../store.js";
import { el, fill as fillNode } from "../dom.js";
import { drawCounts } from "../draw.js";

const $ = (id) => document.getElementById(id);
const playback = { frames: null, steps: 0, side: "right", timer: null };  // ui.playback: it has the heatmap

function fill(sel, items, labels) {
  items.forEach((v, i) => {
    const o = document.createElement("option"); o.value = v; o.textContent = labels ? labels[i] : v; sel.appendChild(o);
  });
}

function filters() {
  const q = new URLSearchParams();
  for (const [k, id] of [["label", "f-label"], ["side", "f-side"], ["operator", "f-operator"], ["source", "f-source"], ["tag", "f-tag"]]) {
    const v = $(id).value.trim(); if (v) q.set(k, v);
  }
  return q.toString();
}

function classOptions(selected) {
  return ui.meta.classes.map((c) => el("option", { value: c, selected: c === selected }, c));
}

function trajectoryRow(r) {
  // "new": the active model never saw it (not in its trained.json): a retrain would learn it
  return el("tr", { dataset: { id: r.id }, class: r.new ? "new-since-model" : "" },
    el("td", {}, r.id, r.new ? el("span", { class: "badge-new", title: "new since the active model: it neither trained nor validated on this recording" }, "new") : null),
    el("td", {}, el("select", { class: "relabel" }, classOptions(r.label))),
    el("td", {}, r.side), el("td", {}, r.operator), el("td", {}, r.source),
    el("td", { class: "tags" }, r.tags.map((t) => el("span", { class: "tag" }, t,
      el("button", { class: "tag-rm", title: `remove tag ${t}`, dataset: { tag: t } }, "×")))),
    el("td", {}, el("button", { class: "play" }, "play"), " ",
      el("button", { class: "tag-add" }, "+tag"), " ", el("button", { class: "delete" }, "delete")));
}

async function refreshList() {
  let data;
  try { data = await get("/api/trajectories?" + filters()); }
  catch (e) { $("traj-total").textContent = e.message; return; }
  $("traj-total").textContent = `${data.total} trajectories`;
  const head = el("tr", {}, ["id", "label", "patch", "operator", "source", "tags", ""].map((h) => el("th", {}, h)));
  fillNode($("traj-table"), head, data.items.map(trajectoryRow));
}

async function refreshCounts() {
  try {
    const c = await get("/api/counts");
    drawCounts($("counts"), c.counts, c.classes);
    const s = await get("/api/suggestions");
    const items = s.items.map((x) => el("li", {}, el("b", {}, x.class), " ", el("span", { class: "muted" }, x.why)));
    fillNode($("suggestions"), items.length ? items : [el("li", { class: "muted" }, "nothing stands out")]);
  } catch (e) { fillNode($("suggestions"), el("li", { class: "muted" }, e.message)); }
}

function onStoreRev() { refreshList(); refreshCounts(); }

function drawPlayback() {
  const i = +$("pb-scrub").value, W = 301;
  const frame = new Float32Array(602);
  const off = playback.side === "left" ? 0 : W;
  frame.set(playback.frames.subarray(i * W, (i + 1) * W), off);
  const sides = { left: playback.side === "left" ? 0 : null, right: playback.side === "right" ? W : null };
  ui.heat.draw(frame, $("modality").value, null, sides);
  $("pb-info").textContent = `#${playback.id} ${playback.label} (${playback.side}) step ${i + 1}/${playback.steps}`;
}

async function startPlayback(id) {
  const t = await act(() => get(`/api/trajectories/${id}`));
  if (!t) return;
  ui.playback = true;
  Object.assign(playback, { frames: decodeFrames(t.frames), steps: t.steps, side: t.record.side, id, label: t.record.label });
  $("pb-scrub").max = t.steps - 1; $("pb-scrub").value = 0;
  $("playback").classList.remove("hidden"); $("heat-mode").textContent = "playback";
  drawPlayback();
}

function stopPlayback() {
  clearInterval(playback.timer); playback.timer = null; ui.playback = false;
  $("playback").classList.add("hidden"); $("heat-mode").textContent = "live";
}

function togglePlay() {
  if (playback.timer) { clearInterval(playback.timer); playback.timer = null; $("pb-play").textContent = "▶"; return; }
  $("pb-play").textContent = "⏸";
  playback.timer = setInterval(() => {
    const s = $("pb-scrub"); s.value = (+s.value + 4) % playback.steps; drawPlayback();
  }, 40);  // 4 steps per 40 ms = real time at 100 Hz
}

export function initData() {
  fill($("rec-label"), ui.meta.classes);
  fill($("wrong-label"), ui.meta.classes);
  fill($("f-label"), ui.meta.classes);
  $("btn-record").onclick = () => act(() => post("/api/record", { label: $("rec-label").value || null, patch: $("rec-patch").value }), (r) => `recording ${r.label}…`);
  $("btn-wrong").onclick = () => act(() => post("/api/record/wrong", { label: $("wrong-label").value, patch: $("rec-patch").value }), (r) => `saved ${r.ids.length} correction(s) as ${r.label}`);
  $("btn-undo").onclick = () => act(() => post("/api/trajectories/undo"), (r) => `undid ${r.op} of #${r.id}`);
  for (const id of ["f-label", "f-side", "f-source"]) $(id).onchange = refreshList;
  for (const id of ["f-operator", "f-tag"]) $(id).onchange = refreshList;
  $("traj-table").addEventListener("click", (ev) => {
    const tr = ev.target.closest("tr[data-id]"); if (!tr) return;
    const id = +tr.dataset.id;
    if (ev.target.classList.contains("play")) startPlayback(id);
    else if (ev.target.classList.contains("delete")) act(() => del(`/api/trajectories/${id}`), `deleted #${id} (undo to restore)`);
    else if (ev.target.classList.contains("tag-rm")) {
      const tag = ev.target.dataset.tag;
      act(() => patch(`/api/trajectories/${id}`, { remove_tags: [tag] }), `removed tag ${tag} from #${id} (undo to restore)`);
    } else if (ev.target.classList.contains("tag-add")) {
      const tag = prompt("tag to add"); if (tag) act(() => patch(`/api/trajectories/${id}`, { add_tags: [tag] }), `tagged #${id}`);
    }
  });
  $("traj-table").addEventListener("change", (ev) => {
    if (!ev.target.classList.contains("relabel")) return;
    const id = +ev.target.closest("tr").dataset.id;
    act(() => patch(`/api/trajectories/${id}`, { label: ev.target.value }), `relabelled #${id} as ${ev.target.value}`);
  });
  $("pb-scrub").oninput = drawPlayback;
  $("pb-play").onclick = togglePlay;
  $("pb-close").onclick = stopPlayback;
  $("import-file").onchange = async () => {
    const f = $("import-file").files[0]; if (!f) return;
    await act(() => api("POST", "/api/import", f), (r) => `imported ${JSON.stringify(r.imported)}`);
    $("import-file").value = "";
  };
  subscribe("rev:store", onStoreRev);
  subscribe("tick", renderRecording);
  onStoreRev();
}

// The recording's progress (from the stream).
function renderRecording(m) {
  const rec = m.recording;
  $("rec-progress").value = rec && !rec.finished ? rec.done : 0;
  $("rec-state").textContent = rec ? (rec.finished ? (rec.error ? "recording failed: " + rec.error : `recorded ${rec.label} (ids ${(rec.ids || []).join(", ")})`) : `recording ${rec.label}… ${rec.done}/${rec.steps}`) : "";
}
