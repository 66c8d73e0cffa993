// The page's shared state and the small store panels subscribe to. app.js publishes what
// the server sends ("tick": each stream message; "conn": the stream's state; "rev:store",
// "rev:models", "rev:job": a revision that changed); each panel (panels/*.js) subscribes
// to what it shows. Panels import this module, never app.js or each other, so the modules
// form no import circle (tests/web/test_page_source.py).

const $ = (id) => document.getElementById(id);

export const ui = {
  meta: null, layout: null, status: null, last: null, heat: null, injectOff: undefined, modality: null,
  playback: false,  // the Data tab plays a stored trajectory on the heatmap
};

const topics = new Map();

// Call fn(value) on every publish of `topic`; returns the unsubscribe function.
export function subscribe(topic, fn) {
  if (!topics.has(topic)) topics.set(topic, new Set());
  topics.get(topic).add(fn);
  return () => topics.get(topic).delete(fn);
}

// Give `value` to every subscriber of `topic`; one failing panel does not stop the others.
export function publish(topic, value) {
  if (topic === "tick") ui.last = value;
  for (const fn of topics.get(topic) || []) {
    try { fn(value); } catch (e) { console.error(`panel failed on ${topic}:`, e); }
  }
}

export function toast(msg, bad = false) {
  const el = $("inject-state");
  el.textContent = msg; el.style.color = bad ? "#e5484d" : "";
  console[bad ? "warn" : "log"](msg);
}

export async function act(fn, ok) {
  try { const r = await fn(); if (ok) toast(typeof ok === "function" ? ok(r) : ok); return r; }
  catch (e) { toast(`${e.status || ""} ${e.message}`, true); alert(e.message); return null; }
}
