// The page's shared state and the two helpers every panel uses. Panels import this
// module (never app.js), so the modules form no import circle (tests/web/test_page_source.py).

const $ = (id) => document.getElementById(id);

export const ui = {
  meta: null, last: null, heat: null, history: null, hold: false, revs: {}, banners: null,
  gauges: null, curves: null, jobFetch: 0, injectOff: undefined, modality: null,
};

export function toast(msg, bad = false) {
  const el = $("inject-state");
  el.textContent = msg; el.style.color = bad ? "#e5484d" : "";
  console[bad ? "warn" : "log"](msg);
}

export async function act(fn, ok) {
  try { const r = await fn(); if (ok) toast(typeof ok === "function" ? ok(r) : ok); return r; }
  catch (e) { toast(`${e.status || ""} ${e.message}`, true); alert(e.message); return null; }
}
