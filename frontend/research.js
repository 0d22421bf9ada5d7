// The researcher's page: the paper's figures from the log, tests, learning curves, replay, exports.
import uPlot from "/static/vendor/uplot/uPlot.esm.js";

const $ = (id) => document.getElementById(id);
const PALETTE = ["#2563eb", "#f97316", "#16a34a", "#dc2626", "#9333ea", "#0891b2", "#ca8a04", "#db2777"];
let token = sessionStorage.getItem("research-token");
const charts = {};

async function api(path, options = {}) {
  const answer = await fetch(path, { ...options, headers: { ...(options.headers || {}), Authorization: `Bearer ${token}` } });
  if (answer.status === 401 || answer.status === 403) { signOut(); throw new Error("sign in as a researcher"); }
  if (!answer.ok) throw new Error((await answer.json()).detail ?? answer.statusText);
  return answer;
}
const json = async (path, options) => (await api(path, options)).json();

function signOut() { sessionStorage.removeItem("research-token"); token = null; show(); }

async function signIn(event) {
  event.preventDefault();
  const form = new URLSearchParams({ username: $("email").value, password: $("password").value });
  const answer = await fetch("/api/auth/login", { method: "POST", body: form });
  if (!answer.ok) { $("login-error").textContent = "Wrong email or password."; return; }
  token = (await answer.json()).access_token;
  sessionStorage.setItem("research-token", token);
  show();
}

function show() {
  $("login").classList.toggle("hidden", !!token);
  $("app").classList.toggle("hidden", !token);
  if (token) loadDistributions().catch(report);
}

function report(error) { console.error(error); }

function place(id, options, data) {
  charts[id]?.destroy();
  const target = $(id);
  const width = Math.max(target.clientWidth - 20, 480);
  charts[id] = new uPlot({ width, height: 320, legend: { live: false }, ...options }, data, target);
}

// Grouped bars: x is the action's index; one series per group.
async function loadDistributions() {
  const by = $("by").value;
  const report = await json(`/api/research/distributions?by=${by}`);
  const groups = Object.keys(report.groups);
  $("dist-empty").classList.toggle("hidden", report.labels.length > 0);
  $("dist-chart").classList.toggle("hidden", report.labels.length === 0);
  if (!report.labels.length) return;
  // One x position per (action, group), each series valued only at its own positions.
  const G = groups.length, width = 0.8 / G;
  const xs = [];
  report.labels.forEach((_, i) => groups.forEach((__, g) => xs.push(i - 0.4 + width * (g + 0.5))));
  const data = groups.map((name, g) => xs.map((_, k) => (k % G === g ? report.groups[name].distribution[report.labels[Math.floor(k / G)]] : null)));
  const series = [{ label: "action" }, ...groups.map((name, g) => ({
    label: `${name} (${report.groups[name].total} actions)`,
    fill: PALETTE[g % PALETTE.length], stroke: PALETTE[g % PALETTE.length],
    paths: uPlot.paths.bars({ size: [0.92, 120] }), points: { show: false },
  }))];
  const ticks = report.labels.map((_, i) => i);
  place("dist-chart", {
    title: `Normalised action distributions by ${by}`,
    scales: { x: { time: false, range: [-0.6, report.labels.length - 0.4] }, y: { range: [0, 1] } },
    axes: [{ splits: () => ticks, values: (_, t) => t.map((v) => report.labels[Math.round(v)] ?? ""), rotate: -25, size: 80 },
           { label: "share of actions" }],
    series,
  }, [xs, ...data]);
  fillChoices(by === "participant" ? groups : null);
}

async function fillChoices(codes) {
  if (!codes) codes = Object.keys((await json("/api/research/distributions?by=participant")).groups);
  for (const id of ["curve-who", "rp-who"]) {
    const keep = id === "rp-who" ? [`<option value="">all</option>`] : [`<option value="">everyone</option>`];
    $(id).innerHTML = keep.concat(codes.map((c) => `<option>${c}</option>`)).join("");
  }
  await fillCompare();
}

async function fillCompare() {
  const by = $("cmp-by").value;
  const names = Object.keys((await json(`/api/research/distributions?by=${by}`)).groups);
  for (const [id, pick] of [["cmp-a", 0], ["cmp-b", 1]]) {
    $(id).innerHTML = names.map((n) => `<option>${n}</option>`).join("");
    $(id).selectedIndex = Math.min(pick, names.length - 1);
  }
}

async function runCompare() {
  const by = $("cmp-by").value, a = $("cmp-a").value, b = $("cmp-b").value;
  try {
    const r = await json(`/api/research/compare?by=${by}&a=${encodeURIComponent(a)}&b=${encodeURIComponent(b)}`);
    const verdict = r.p_value < 0.01 ? "differ (p < 0.01)" : r.p_value < 0.05 ? "differ (p < 0.05)" : "do not differ significantly";
    $("cmp-result").classList.remove("muted");
    $("cmp-result").innerHTML = `<b>${a}</b> and <b>${b}</b> ${verdict}: p = ${r.p_value.toPrecision(3)}<br><span class="muted">${r.method}</span>`;
    $("cmp-table").innerHTML = `<table><thead><tr><th></th>${r.columns.map((c) => `<th>${c}</th>`).join("")}</tr></thead><tbody>` +
      [a, b].map((name, i) => `<tr><th>${name}</th>${r.table[i].map((v) => `<td>${v}</td>`).join("")}</tr>`).join("") + "</tbody></table>";
  } catch (error) { $("cmp-result").textContent = error.message; }
}

async function loadCurves() {
  const who = $("curve-who").value;
  const points = await json(`/api/research/curves${who ? `?participant=${encodeURIComponent(who)}` : ""}`);
  const xs = points.map((p) => p.session);
  const axis = { splits: () => xs, values: (_, ticks) => ticks.map((t) => `#${t}`) };
  place("curve-rate", {
    title: "Suggestions per minute, acceptance and thresholds, session by session",
    scales: { x: { time: false }, y: { range: [0, 1.05] }, rate: { auto: true } },
    axes: [axis, { label: "share / threshold" }, { scale: "rate", side: 1, label: "per minute", grid: { show: false } }],
    series: [{ label: "session" }, { label: "suggestions / min", scale: "rate", stroke: "#2563eb", width: 2 },
             { label: "acceptance", stroke: "#16a34a", width: 2 },
             { label: "threshold (style)", stroke: "#9333ea", dash: [6, 4] },
             { label: "threshold (action)", stroke: "#db2777", dash: [2, 3] }],
  }, [xs, points.map((p) => p.suggestions_per_minute), points.map((p) => p.acceptance), points.map((p) => p.threshold_style), points.map((p) => p.threshold_action_type)]);
  place("curve-answers", {
    title: "The expert's answers to the learner's suggestions",
    scales: { x: { time: false } },
    axes: [axis, { label: "suggestions" }],
    series: [{ label: "session" }, ...[["accepted", "#16a34a"], ["refused", "#dc2626"], ["not_now", "#64748b"], ["timeouts", "#f59e0b"], ["initiated", "#2563eb"]]
      .map(([k, c]) => ({ label: k.replace("_", " "), stroke: c, width: 2 }))],
  }, [xs, ...["accepted", "refused", "not_now", "timeouts", "initiated"].map((k) => points.map((p) => p[k]))]);
}

async function runReplay() {
  $("rp-result").textContent = "Replaying…";
  const body = { learner: $("rp-learner").value, without: $("rp-face").checked ? ["lip_pull", "mouth_open"] : [], participant: $("rp-who").value || null };
  try {
    const r = await json("/api/research/replay", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const pct = (v) => (v == null ? "—" : `${Math.round(v * 1000) / 10} %`);
    $("rp-result").classList.remove("muted");
    $("rp-result").innerHTML = `<table>
      <tr><th>decisions replayed</th><td>${r.decisions}</td><th>expert's own choices</th><td>${r.expert_choices}</td></tr>
      <tr><th>live learner agreed</th><td>${pct(r.live_agreement)}</td><th>${r.learner.toUpperCase()}${r.features_removed.length ? " without " + r.features_removed.join(", ") : ""} agrees</th><td><b>${pct(r.replay_agreement)}</b></td></tr>
      <tr><th>quiet where the expert said "not now"</th><td>${pct(r.replay_quiet_when_not_now)}</td><th>repeats a refused action</th><td>${pct(r.replay_repeats_refused)}</td></tr>
      <tr><th>final thresholds</th><td colspan="3">style ${r.thresholds.style.toFixed(3)}, action ${r.thresholds.action_type.toFixed(3)}</td></tr></table>`;
  } catch (error) { $("rp-result").textContent = error.message; }
}

async function loadExports() {
  const dictionary = await json("/api/export/dictionary");
  const rows = Object.entries(dictionary).map(([name, columns]) => `<tr><td><b>${name}</b></td><td class="muted">${Object.keys(columns).join(", ")}</td>
    <td><button class="plain" data-download="/api/export/${name}?format=csv">CSV</button> <button class="plain" data-download="/api/export/${name}?format=jsonl">JSON Lines</button></td></tr>`);
  rows.push(`<tr><td><b>bundle</b></td><td class="muted">every dataset as CSV and the data dictionary, in one zip</td><td><button class="primary" data-download="/api/export/bundle">Download zip</button></td></tr>`);
  $("export-table").querySelector("tbody").innerHTML = rows.join("");
}

async function download(path) {
  const answer = await api(path);
  const name = (answer.headers.get("Content-Disposition") || "").match(/filename="([^"]+)"/)?.[1] ?? path.split("/").pop().split("?")[0];
  const url = URL.createObjectURL(await answer.blob());
  const a = Object.assign(document.createElement("a"), { href: url, download: name });
  a.click();
  URL.revokeObjectURL(url);
}

document.addEventListener("click", (event) => {
  const target = event.target.closest("[data-download]");
  if (!target) return;
  let path = target.dataset.download;
  if (path.endsWith("&by=")) path += $("by").value;
  download(path).catch(report);
});
for (const button of document.querySelectorAll("nav button")) {
  button.onclick = () => {
    for (const b of document.querySelectorAll("nav button")) b.setAttribute("aria-pressed", b === button);
    for (const v of document.querySelectorAll("section.view")) v.classList.toggle("hidden", v.id !== button.dataset.view);
    ({ distributions: loadDistributions, curves: loadCurves, exports: loadExports }[button.dataset.view] ?? (() => {}))()?.catch?.(report);
  };
}
$("by").onchange = () => loadDistributions().catch(report);
$("cmp-by").onchange = () => fillCompare().catch(report);
$("cmp-go").onclick = runCompare;
$("curve-who").onchange = () => loadCurves().catch(report);
$("rp-go").onclick = runReplay;
$("login").onsubmit = signIn;
show();
