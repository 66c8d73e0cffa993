// Building DOM nodes from data: every string goes in as text, never parsed as HTML.

// el("td", { class: "tags", dataset: { id: 3 } }, "text", childNode, ...)
export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v == null || v === false) continue;
    if (k === "dataset") Object.assign(node.dataset, v);
    else if (k === "class") node.className = v;
    else if (k === "selected") node.selected = true;
    else node.setAttribute(k, String(v));
  }
  for (const c of children.flat()) {
    if (c == null) continue;
    node.appendChild(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}

// Replace the children of `parent` with `nodes`.
export function fill(parent, ...nodes) { parent.replaceChildren(...nodes.flat()); }
