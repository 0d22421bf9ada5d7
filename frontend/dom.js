// Building the DOM from data: whatever a person typed goes in as text, never as markup. A
// participant once named `<img src=x onerror=...>` ran script on the tablet when markup was
// assembled from strings (issue 17); no page parses markup now (tests/test_edge.py checks),
// and the Content-Security-Policy forbids inline script and style.

const SVG = "http://www.w3.org/2000/svg";

function build(node, props, children) {
  for (const [key, value] of Object.entries(props)) {
    if (value == null) continue;
    if (key === "class") node.setAttribute("class", value);
    else if (key === "text") node.textContent = value;
    else if (key === "style") Object.assign(node.style, value); // CSSOM: allowed by the CSP
    else if (key === "data") Object.assign(node.dataset, value);
    else node.setAttribute(key, value);
  }
  node.append(...children.filter((c) => c != null && c !== false).map((c) => (typeof c === "number" ? String(c) : c)));
  return node;
}

// el("b", { class: "name" }, participant.display_name): strings become text nodes.
export const el = (tag, props = {}, ...children) => build(document.createElement(tag), props, children);

// svg("circle", { cx: 10, cy: 10, r: 4, fill: "#fff" }): the same for SVG shapes.
export const svg = (tag, props = {}, ...children) => build(document.createElementNS(SVG, tag), props, children);

// table(["a", "b"], [[1, 2], [3, el("b", {}, 4)]]): cells hold text or nodes; a th() or td()
// given as a cell is used as it is (row headers, colspan).
export function table(head, rows) {
  const cell = (tag, v) => (v instanceof Element && (v.tagName === "TH" || v.tagName === "TD") ? v : el(tag, {}, v));
  return el("table", {},
    head ? el("thead", {}, el("tr", {}, ...head.map((h) => cell("th", h)))) : null,
    el("tbody", {}, ...rows.map((r) => el("tr", {}, ...r.map((v) => cell("td", v))))));
}
export const th = (props, ...children) => el("th", props, ...children);
export const td = (props, ...children) => el("td", props, ...children);

// Write text only when it differs: a repaint that changes nothing touches no node.
export function setText(node, text) {
  const value = text == null ? "" : String(text);
  if (node.textContent !== value) node.textContent = value;
}

// Keep `container`'s children one per item, by key: a kept node is updated in place (so focus
// and hover survive a repaint), a new key gets `create(item)`, a gone key is removed.
export function keyed(container, items, key, create, update) {
  const old = new Map([...container.children].map((n) => [n.dataset.key, n]));
  let at = 0;
  for (const item of items) {
    const k = String(key(item));
    let node = old.get(k);
    if (!node) {
      node = create(item);
      node.dataset.key = k;
    }
    old.delete(k);
    update(node, item);
    if (container.children[at] !== node) container.insertBefore(node, container.children[at] ?? null);
    at += 1;
  }
  for (const node of old.values()) node.remove();
}
