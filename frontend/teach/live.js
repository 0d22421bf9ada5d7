// The participant panel of a coached session: programme, segment clock, heart rate, speed, PRE.
import { setText } from "/static/dom.js";
import { clock, COLOURS, STYLE_COLOUR, LABEL } from "/static/socket.js";
import { drawStall } from "/static/stall.js";
import { store, shown, onPaint } from "/static/teach/store.js";
import { declared } from "/static/teach/scenarios.js";

const $ = (id) => document.getElementById(id);

function paint(parts) {
  const s = shown();
  const coach = declared(s?.scenario)?.panel === "coach";
  $("main").classList.toggle("hidden", !s || !coach || store.overview);
  if (!s || !coach || !parts.has("live")) return;
  const st = s.state;
  setText($("who"), s.info?.display_name ?? s.summary?.display_name ?? "");
  setText($("programme"), s.info ? `week ${s.info.week} · run ${s.info.run}` : "");
  // An ended session's last figures are not live ones: no clock, readings or robot state stay
  // on as if the run went on (issue 23: the panel kept its last 2 Hz state after the end).
  const over = !!s.ended;
  if (!st || over) for (const id of ["segment-left", "hr", "speed", "pre", "robot", "sensors"]) setText($(id), "–");
  if (!st && !over) setText($("segment"), "–");
  setText($("segment-note"), !over ? "until the next change"
    : st && s.info ? `ended ${clock(st.elapsed_s)} into ${clock(s.info.duration_s)}` : "ended");
  $("robot").classList.toggle("alarm", !over && !!st && !st.robot.online);
  if (over) {
    drawStall($("stalled"), null); // at once, not on the next second's check: it is not stalled
    setText($("segment"), "ended");
    $("segment").className = "chip ended";
  }
  if (st && !over) {
    setText($("segment"), LABEL(st.segment.kind));
    $("segment").className = `chip ${st.segment.kind}`;
    setText($("segment-left"), clock(st.segment.remaining_s));
    // this part's, under its clock: the whole run's read "15 % full" with 0:15 of the warm-up left
    const part = st.segment.seconds;
    $("progress").value = part ? 1 - st.segment.remaining_s / part : 0;
    setText($("hr"), st.heart_rate_bpm == null ? "–" : Math.round(st.heart_rate_bpm));
    setText($("speed"), st.speed_mph == null ? "–" : st.speed_mph.toFixed(1));
    setText($("pre"), st.pre ? LABEL(st.pre) : "–");
    setText($("robot"), !st.robot.online ? "offline" : st.robot.speaking ? "speaking" : "ready");
    const stale = Object.entries(st.sensors ?? {}).filter(([k, v]) => v.stale && k !== "face").map(([k]) => LABEL(k));
    setText($("sensors"), stale.length ? `no ${stale.join(", ")}` : "all live");
  }
  const style = over ? null : s.style;
  setText($("style"), style ?? "–");
  $("eye").style.background = style ? COLOURS[STYLE_COLOUR[style]] : "transparent";
  if (s.hr.length > 1) {
    const lo = Math.min(...s.hr) - 2, hi = Math.max(...s.hr) + 2;
    $("spark-line").setAttribute("points", s.hr.map((v, i) => `${(i / (s.hr.length - 1)) * 120},${42 - ((v - lo) / (hi - lo)) * 42}`).join(" "));
  }
}

// The stall banner is checked every second: a silent session gets no events to repaint it.
export function watchStalls(stalls) {
  setInterval(() => {
    const s = shown();
    if (s && declared(s.scenario)?.panel === "coach") drawStall($("stalled"), s.ended ? null : stalls.stalled(s.id));
  }, 1000);
}

onPaint(paint);
