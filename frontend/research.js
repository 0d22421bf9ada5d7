// The researcher's page: the paper's figures from the log, tests, learning curves, replay, exports.
import uPlot from "/static/vendor/uplot/uPlot.esm.js";
import { el, table, td, th } from "/static/dom.js";
import { wireSignIn } from "/static/signin.js";

const $ = (id) => document.getElementById(id);
// Dark enough on the charts' light ground for 3:1 (lines) and 4.5:1 (legend text, WCAG AA).
const PALETTE = ["#1d4ed8", "#c2410c", "#15803d", "#b91c1c", "#7e22ce", "#0e7490", "#a16207", "#be185d"];
// Groups with fewer actions than this are too small to trust a test on: the chi-squared test
// wants an expected count of 5 or more in a cell (Cochran), and the actions spread over about
// six kinds, so 30 per group is the least that can give that.
const MIN_ACTIONS = 30;
const TYPE_NAMES = { check_user: "Check in", get_closer: "Get closer", back_off: "Back off" };
// "check_user/sympathetic" as a reader says it: "Check in (sympathetic)".
function actionName(label) {
  const [type, style] = label.split("/");
  const name = TYPE_NAMES[type] ?? type.charAt(0).toUpperCase() + type.slice(1).replaceAll("_", " ");
  return style ? `${name} (${style})` : name;
}
let totals = {}; // compare: group name -> its number of actions
let token = sessionStorage.getItem("research-token");
const charts = {};

async function api(path, options = {}) {
  const answer = await fetch(path, { ...options, headers: { ...(options.headers || {}), Authorization: `Bearer ${token}` } });
  if (answer.status === 401) { signOut(); throw new Error("sign in again"); }
  if (answer.status === 403) {
    signOut("This page is for researchers and admins: that account cannot see it. Sign in with a researcher account.");
    throw new Error("not a researcher");
  }
  if (!answer.ok) throw new Error((await answer.json()).detail ?? answer.statusText);
  return answer;
}
const json = async (path, options) => (await api(path, options)).json();

function signOut(why = "") {
  sessionStorage.removeItem("research-token");
  token = null;
  $("login-error").textContent = why; // said on the form, not only in the console (item 15)
  show();
}

function show() {
  $("login").classList.toggle("hidden", !!token);
  $("app").classList.toggle("hidden", !token);
  if (!token) return;
  loadDistributions().catch(report);
  // Who is signed in, beside Sign out (issue 33, item 17: the page said neither).
  json("/api/auth/me").then((me) => { $("whoami").textContent = `Signed in as ${me.email} (${me.role})`; }).catch(report);
}

function report(error) { console.error(error); }

function place(id, options, data, words = null) {
  charts[id]?.destroy();
  const target = $(id);
  const width = Math.max(target.clientWidth - 20, 480);
  charts[id] = new uPlot({ width, height: 320, legend: { live: false }, ...options }, data, target);
  target.setAttribute("aria-label", options.title);
  inWords(id, options.title, words ?? plotted(options, data));
}

// What a line chart plots, as a table: a row a point, a column a series, the axes' titles said.
function plotted(options, data) {
  const [x, y] = options.axes;
  const value = y.values ? (v) => y.values(null, [v])[0] : (v) => +v.toFixed(3);
  return {
    axes: `Across: ${x.label}. Up: ${y.label}.`,
    head: [x.label, ...options.series.slice(1).map((s) => s.label)],
    rows: data[0].map((v, i) => [v, ...data.slice(1).map((d) => (d[i] == null ? "—" : value(d[i])))]),
  };
}

// A canvas says nothing to a screen reader or a test: each chart keeps its figures in the page,
// one tap away under it, with the chart's title, its axes' titles and the actions in words.
function inWords(id, title, { axes, head, rows }) {
  const holder = document.getElementById(`${id}-words`) ?? $(id).insertAdjacentElement("afterend", el("details", { id: `${id}-words`, class: "in-words" }));
  const t = table(head, rows);
  t.prepend(el("caption", {}, el("b", { text: title }), ` ${axes}`));
  holder.replaceChildren(el("summary", { text: `The figures as a table: ${title}` }), t);
}

// A chart with nothing to draw is hidden, and so are its figures in words.
function showChart(id, shown) {
  for (const node of [$(id), document.getElementById(`${id}-words`)]) node?.classList.toggle("hidden", !shown);
}

// Grouped bars: one x position per (label, group); each series is valued only at its own
// positions, so uPlot draws the groups side by side.
function groupedBars(id, { title, labels, names, values, xLabel, yLabel, yRange, legend = names }) {
  const G = names.length, width = 0.8 / G;
  const xs = [];
  labels.forEach((_, i) => names.forEach((__, g) => xs.push(i - 0.4 + width * (g + 0.5))));
  const data = names.map((_, g) => xs.map((__, k) => (k % G === g ? values[g][Math.floor(k / G)] ?? null : null)));
  const ticks = labels.map((_, i) => i);
  place(id, {
    title,
    scales: { x: { time: false, range: [-0.6, labels.length - 0.4] }, y: yRange ? { range: yRange } : { auto: true } },
    axes: [{ splits: () => ticks, values: (_, t) => t.map((v) => labels[Math.round(v)] ?? ""), rotate: labels.length > 4 ? -25 : 0, size: labels.length > 4 ? 80 : 40, label: xLabel },
           { label: yLabel }],
    series: [{ label: "" }, ...names.map((name, g) => ({
      label: legend[g], fill: PALETTE[g % PALETTE.length], stroke: PALETTE[g % PALETTE.length],
      paths: uPlot.paths.bars({ size: [0.92, 120] }), points: { show: false },
    }))],
  }, [xs, ...data], { axes: `Across: ${xLabel}. Up: ${yLabel}.`, head: [xLabel, ...legend], rows: labels.map((label, i) => [label, ...values.map((v) => (v[i] == null ? "—" : +v[i].toFixed(3)))]) });
}

// Fig. 4 / Fig. 5: per action, one bar per group.
async function loadDistributions() {
  const by = $("by").value;
  const report = await json(`/api/research/distributions?by=${by}`);
  const groups = Object.keys(report.groups);
  $("dist-empty").classList.toggle("hidden", report.labels.length > 0);
  showChart("dist-chart", report.labels.length > 0);
  if (!report.labels.length) return;
  groupedBars("dist-chart", {
    title: `Normalised action distributions by ${by}`,
    labels: report.labels.map(actionName), names: groups,
    legend: groups.map((name) => `${name} (${report.groups[name].total} actions)`),
    values: groups.map((name) => report.labels.map((l) => report.groups[name].distribution[l])),
    xLabel: "action", yLabel: "share of actions", yRange: [0, 1],
  });
  fillChoices(by === "participant" ? groups : null);
}

async function fillChoices(codes) {
  if (!codes) codes = Object.keys((await json("/api/research/distributions?by=participant")).groups);
  $("rp-who").replaceChildren(el("option", { value: "", text: "all" }), ...codes.map((c) => el("option", { text: c })));
  // The curves are one person's at a time: different people's sessions are not one line (item 16).
  const picked = $("curve-who").value;
  $("curve-who").replaceChildren(...codes.map((c) => el("option", { text: c })));
  if (codes.includes(picked)) $("curve-who").value = picked;
  await fillCompare();
}

async function fillCompare() {
  const by = $("cmp-by").value;
  const groups = (await json(`/api/research/distributions?by=${by}`)).groups;
  totals = Object.fromEntries(Object.entries(groups).map(([n, g]) => [n, g.total]));
  const names = Object.keys(groups);
  for (const [id, pick] of [["cmp-a", 0], ["cmp-b", 1]]) {
    $(id).replaceChildren(...names.map((n) => el("option", { text: n })));
    $(id).selectedIndex = Math.min(pick, names.length - 1);
  }
  checkCompare();
}

// The same group twice is no comparison (it gave p = 1.00): Test stays off and says why (item 17).
function checkCompare() {
  const same = $("cmp-a").value === $("cmp-b").value;
  $("cmp-go").disabled = same || !$("cmp-a").value;
  $("cmp-note").textContent = same ? "Pick two different groups to compare." : "";
}

async function runCompare() {
  const by = $("cmp-by").value, a = $("cmp-a").value, b = $("cmp-b").value;
  try {
    const r = await json(`/api/research/compare?by=${by}&a=${encodeURIComponent(a)}&b=${encodeURIComponent(b)}`);
    const verdict = r.p_value < 0.01 ? "differ (p < 0.01)" : r.p_value < 0.05 ? "differ (p < 0.05)" : "do not differ significantly";
    $("cmp-result").classList.remove("muted");
    const few = [a, b].filter((name) => (totals[name] ?? 0) < MIN_ACTIONS);
    const warning = few.length
      ? el("p", { class: "warning", text: `Too few actions to trust this: ${few.map((n) => `${n} has ${totals[n] ?? 0}`).join(", ")} (at least ${MIN_ACTIONS} each are needed).` })
      : null;
    $("cmp-result").replaceChildren(el("b", { text: a }), " and ", el("b", { text: b }),
      ` ${verdict}: p = ${r.p_value.toPrecision(3)}`, el("br"), el("span", { class: "muted", text: r.method }), warning);
    $("cmp-table").replaceChildren(table(["", ...r.columns.map(actionName)], [a, b].map((name, i) => [th({}, name), ...r.table[i]])));
  } catch (error) { $("cmp-result").textContent = error.message; }
}

// One person's sessions, in order; one quantity per chart, each axis titled with its unit.
async function loadCurves() {
  const who = $("curve-who").value;
  if (!who) return;
  const points = await json(`/api/research/curves?participant=${encodeURIComponent(who)}`);
  const xs = points.map((p) => p.session);
  const x = { splits: () => xs, values: (_, ticks) => ticks.map((t) => `${t}`), label: `${who}'s sessions, in order`, labelSize: 30 };
  const line = (label, colour, extra = {}) => ({ label, stroke: colour, width: 2, points: { show: true, size: 7, fill: colour }, ...extra });
  place("curve-rate", {
    title: `How often the learner suggested: ${who}`,
    scales: { x: { time: false }, y: { auto: true, range: (_, lo, hi) => [0, Math.max(1, hi * 1.1)] } },
    axes: [x, { label: "suggestions per minute", labelSize: 30 }],
    series: [{ label: "session" }, line("suggestions per minute", PALETTE[0])],
  }, [xs, points.map((p) => p.suggestions_per_minute)]);
  place("curve-acceptance", {
    title: `How many of them the instructor accepted: ${who}`,
    scales: { x: { time: false }, y: { range: [0, 1] } },
    axes: [x, { label: "accepted (% answered)", labelSize: 30, size: 60, values: (_, t) => t.map((v) => `${Math.round(v * 100)} %`) }],
    series: [{ label: "session" }, line("acceptance", PALETTE[2])],
  }, [xs, points.map((p) => p.acceptance)]);
  // The two thresholds are often equal: the second is dashed with hollow points, so it shows.
  place("curve-thresholds", {
    title: `The learners' confidence thresholds after each session: ${who}`,
    scales: { x: { time: false }, y: { range: [0, 1] } },
    axes: [x, { label: "threshold (similarity × reward)", labelSize: 30 }],
    series: [{ label: "session" }, line("style learner", PALETTE[4], { width: 3 }),
             line("action learner", PALETTE[5], { dash: [8, 5], points: { show: true, size: 11, fill: "#f8fafc", stroke: PALETTE[5], width: 2 } })],
  }, [xs, points.map((p) => p.threshold_style), points.map((p) => p.threshold_action_type)]);
  const answers = [["accepted", PALETTE[2]], ["refused", PALETTE[3]], ["not_now", "#475569"], ["timeouts", PALETTE[6]], ["initiated", PALETTE[0]]];
  place("curve-answers", {
    title: `The instructor's answers to the learner, and their own exemplars: ${who}`,
    scales: { x: { time: false } },
    axes: [x, { label: "actions in the session (count)", labelSize: 30 }],
    series: [{ label: "session" }, ...answers.map(([k, c]) => line(k === "timeouts" ? "timed out, ran" : k.replace("_", " "), c))],
  }, [xs, ...answers.map(([k]) => points.map((p) => p[k]))]);
}

async function runReplay() {
  $("rp-result").textContent = "Replaying…";
  const body = { learner: $("rp-learner").value, without: $("rp-face").checked ? ["lip_pull", "mouth_open"] : [], participant: $("rp-who").value || null };
  try {
    const r = await json("/api/research/replay", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const pct = (v) => (v == null ? "—" : `${Math.round(v * 1000) / 10} %`);
    $("rp-result").classList.remove("muted");
    const learner = `${r.learner.toUpperCase()}${r.features_removed.length ? " without " + r.features_removed.join(", ") : ""} agrees`;
    $("rp-result").replaceChildren(table(null, [
      [th({}, "decisions replayed"), r.decisions, th({}, "expert's own choices"), r.expert_choices],
      [th({}, "live learner agreed"), pct(r.live_agreement), th({}, learner), el("b", { text: pct(r.replay_agreement) })],
      [th({}, 'quiet where the expert said "not now"'), pct(r.replay_quiet_when_not_now), th({}, "repeats a refused action"), pct(r.replay_repeats_refused)],
      [th({}, "final thresholds"), td({ colspan: 3 }, `style ${r.thresholds.style.toFixed(3)}, action ${r.thresholds.action_type.toFixed(3)}`)],
    ]));
  } catch (error) { $("rp-result").textContent = error.message; }
}

const fmt = (v, digits = 2) => (v == null ? "—" : Number(v).toFixed(digits));

// The tutor's support categories, in the order of its probabilities (paper 001, Section 3.2).
const CATEGORIES = ["information", "tangible", "esteem", "emotional"];
async function loadTutor() {
  const rows = await json("/api/research/tutor");
  $("tutor-table").replaceChildren(rows.length
    ? table(["session", "participant", "condition", "policy", "pre (s)", "post (s)", "improvement (s)", "rounds", ...CATEGORIES.map((c) => `p(${c})`)],
      rows.map((r) => [r.session_id, r.participant_code, r.condition, r.policy, fmt(r.pre_s, 1), fmt(r.post_s, 1), el("b", { text: fmt(r.improvement_s, 1) }), r.exp3_rounds ?? "—",
        ...CATEGORIES.map((_, i) => (r.probabilities ? `${Math.round(r.probabilities[i] * 100)} %` : "—"))]))
    : el("div", { class: "muted", text: "No nonogram sessions yet." }));
  showChart("tutor-chart", rows.length > 0);
  if (!rows.length) return;
  groupedBars("tutor-chart", {
    title: "Solving time alone, before and after the interaction",
    labels: rows.map((r) => `${r.participant_code} · ${r.condition}`), names: ["pre", "post"],
    values: [rows.map((r) => r.pre_s), rows.map((r) => r.post_s)], xLabel: "participant · condition", yLabel: "seconds",
  });
}

async function loadCompanion() {
  const report = await json("/api/companion/evaluation");
  const conditions = Object.keys(report.users || {});
  const groups = ["all", "photos", "videos", "music"];
  const anova = report.tests?.engagement_anova;
  // Both summaries, labelled: pooled is paper 002's (all pairs of a condition's users together).
  const ways = [["pooled", "pooled (paper 002)"], ["per_user", "mean over users"]];
  $("companion-table").replaceChildren(...(conditions.length ? [
    table(["condition", "users", "method", ...groups.flatMap((g) => [`RMSE ${g}`, `Spearman ${g}`])],
      conditions.flatMap((c) => ways.map(([way, label]) => { const r = report[way][c]; return [el("b", { text: c }), report.users[c], label, ...groups.flatMap((g) => [fmt(r[g].rmse), fmt(r[g].spearman)])]; }))),
    el("p", { class: "muted", text: `Pooled: ${report.methods.pooled}. Mean over users: ${report.methods.per_user}.` }),
    anova ? el("p", { class: "muted", text: `Engagement (one-way ANOVA on time with the robot): F = ${fmt(anova.f)}, p = ${fmt(anova.p, 3)}` }) : null,
  ].filter(Boolean) : [el("div", { class: "muted", text: "No companion sessions with a survey yet." })]));
  showChart("companion-chart", conditions.length > 0);
  if (!conditions.length) return;
  groupedBars("companion-chart", {
    title: "RMSE between survey and learned Q-values, pooled as paper 002 (lower is closer)",
    labels: groups, names: conditions,
    values: conditions.map((c) => groups.map((g) => report.pooled[c][g].rmse)), xLabel: "activities", yLabel: "RMSE", yRange: [0, 5],
  });
}

async function loadExports() {
  const dictionary = await json("/api/export/dictionary");
  const button = (kind, path, text) => el("button", { class: kind, data: { download: path }, text });
  const rows = Object.entries(dictionary).map(([name, columns]) => el("tr", {},
    el("td", {}, el("b", { text: name })), el("td", { class: "muted", text: Object.keys(columns).join(", ") }),
    el("td", {}, button("plain", `/api/export/${name}?format=csv`, "CSV"), " ", button("plain", `/api/export/${name}?format=jsonl`, "JSON Lines"))));
  rows.push(el("tr", {}, el("td", {}, el("b", { text: "bundle" })), el("td", { class: "muted", text: "every dataset as CSV and the data dictionary, in one zip" }),
    el("td", {}, button("primary", "/api/export/bundle", "Download zip"))));
  $("export-table").querySelector("tbody").replaceChildren(...rows);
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
$("cmp-a").onchange = checkCompare;
$("cmp-b").onchange = checkCompare;
$("cmp-go").onclick = runCompare;
$("curve-who").onchange = () => loadCurves().catch(report);
$("rp-go").onclick = runReplay;
$("signout").onclick = () => { $("whoami").textContent = ""; signOut("Signed out."); };
wireSignIn((issued) => {
  token = issued;
  sessionStorage.setItem("research-token", token);
  show();
});
show();
