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

// Grouped bars: one x position per (label, group); each series is valued only at its own
// positions, so uPlot draws the groups side by side.
function groupedBars(id, { title, labels, names, values, yLabel, yRange, legend = names }) {
  const G = names.length, width = 0.8 / G;
  const xs = [];
  labels.forEach((_, i) => names.forEach((__, g) => xs.push(i - 0.4 + width * (g + 0.5))));
  const data = names.map((_, g) => xs.map((__, k) => (k % G === g ? values[g][Math.floor(k / G)] ?? null : null)));
  const ticks = labels.map((_, i) => i);
  place(id, {
    title,
    scales: { x: { time: false, range: [-0.6, labels.length - 0.4] }, y: yRange ? { range: yRange } : { auto: true } },
    axes: [{ splits: () => ticks, values: (_, t) => t.map((v) => labels[Math.round(v)] ?? ""), rotate: labels.length > 4 ? -25 : 0, size: labels.length > 4 ? 80 : 40 },
           { label: yLabel }],
    series: [{ label: "" }, ...names.map((name, g) => ({
      label: legend[g], fill: PALETTE[g % PALETTE.length], stroke: PALETTE[g % PALETTE.length],
      paths: uPlot.paths.bars({ size: [0.92, 120] }), points: { show: false },
    }))],
  }, [xs, ...data]);
}

// Fig. 4 / Fig. 5: per action, one bar per group.
async function loadDistributions() {
  const by = $("by").value;
  const report = await json(`/api/research/distributions?by=${by}`);
  const groups = Object.keys(report.groups);
  $("dist-empty").classList.toggle("hidden", report.labels.length > 0);
  $("dist-chart").classList.toggle("hidden", report.labels.length === 0);
  if (!report.labels.length) return;
  groupedBars("dist-chart", {
    title: `Normalised action distributions by ${by}`,
    labels: report.labels, names: groups,
    legend: groups.map((name) => `${name} (${report.groups[name].total} actions)`),
    values: groups.map((name) => report.labels.map((l) => report.groups[name].distribution[l])),
    yLabel: "share of actions", yRange: [0, 1],
  });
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

const fmt = (v, digits = 2) => (v == null ? "—" : Number(v).toFixed(digits));

async function loadTutor() {
  const rows = await json("/api/research/tutor");
  $("tutor-table").innerHTML = rows.length ? `<table><thead><tr><th>session</th><th>participant</th><th>condition</th><th>pre (s)</th><th>post (s)</th><th>improvement (s)</th><th>Exp3 rounds</th></tr></thead><tbody>` +
    rows.map((r) => `<tr><td>${r.session_id}</td><td>${r.participant_code}</td><td>${r.condition}</td><td>${fmt(r.pre_s, 1)}</td><td>${fmt(r.post_s, 1)}</td><td><b>${fmt(r.improvement_s, 1)}</b></td><td>${r.exp3_rounds ?? "—"}</td></tr>`).join("") + "</tbody></table>"
    : `<div class="muted">No nonogram sessions yet.</div>`;
  $("tutor-chart").classList.toggle("hidden", !rows.length);
  if (!rows.length) return;
  groupedBars("tutor-chart", {
    title: "Solving time alone, before and after the interaction",
    labels: rows.map((r) => `${r.participant_code} · ${r.condition}`), names: ["pre", "post"],
    values: [rows.map((r) => r.pre_s), rows.map((r) => r.post_s)], yLabel: "seconds",
  });
}

async function loadCompanion() {
  const report = await json("/api/companion/evaluation");
  const conditions = Object.keys(report.conditions || {});
  const groups = ["all", "photos", "videos", "music"];
  $("companion-table").innerHTML = conditions.length ? `<table><thead><tr><th>condition</th><th>users</th>${groups.map((g) => `<th>RMSE ${g}</th><th>Spearman ${g}</th>`).join("")}</tr></thead><tbody>` +
    conditions.map((c) => { const r = report.conditions[c]; return `<tr><td><b>${c}</b></td><td>${r.users}</td>${groups.map((g) => `<td>${fmt(r[g].rmse)}</td><td>${fmt(r[g].spearman)}</td>`).join("")}</tr>`; }).join("") + "</tbody></table>" +
    (report.engagement_anova ? `<p class="muted">Engagement (one-way ANOVA on time with the robot): F = ${fmt(report.engagement_anova.f)}, p = ${fmt(report.engagement_anova.p, 3)}</p>` : "")
    : `<div class="muted">No companion sessions with a survey yet.</div>`;
  $("companion-chart").classList.toggle("hidden", !conditions.length);
  if (!conditions.length) return;
  groupedBars("companion-chart", {
    title: "RMSE between survey and learned Q-values (lower is closer)",
    labels: groups, names: conditions,
    values: conditions.map((c) => groups.map((g) => report.conditions[c][g].rmse)), yLabel: "RMSE", yRange: [0, 5],
  });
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
    ({ distributions: loadDistributions, curves: loadCurves, exports: loadExports, tutor: loadTutor, companion: loadCompanion }[button.dataset.view] ?? (() => {}))()?.catch?.(report);
  };
}
$("by").onchange = () => loadDistributions().catch(report);
$("cmp-by").onchange = () => fillCompare().catch(report);
$("cmp-go").onclick = runCompare;
$("curve-who").onchange = () => loadCurves().catch(report);
$("rp-go").onclick = runReplay;
$("login").onsubmit = signIn;
show();
