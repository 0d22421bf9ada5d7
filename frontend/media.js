// Generated content for the companion's activities: every photo, clip and song comes from its
// activity and item number through a seeded generator, so the same item looks and sounds the same.

import { svg } from "/static/dom.js";

function rng(text) {
  let h = 1779033703 ^ text.length;
  for (let i = 0; i < text.length; i++) h = Math.imul(h ^ text.charCodeAt(i), 3432918353), h = (h << 13) | (h >>> 19);
  return () => {
    h = Math.imul(h ^ (h >>> 16), 2246822507); h = Math.imul(h ^ (h >>> 13), 3266489909);
    return ((h ^= h >>> 16) >>> 0) / 4294967296;
  };
}
const pick = (r, list) => list[Math.floor(r() * list.length)];
const hsl = (h, s, l) => `hsl(${Math.round(h)} ${Math.round(s)}% ${Math.round(l)}%)`;

// -- photos: SVG scenes, built as elements (svg() in dom.js), never as markup ----------------
const PHOTO = {
  animals(r) {
    const fur = pick(r, ["#8b5a2b", "#d9a066", "#f2f2f2", "#3b3b3b", "#c2783e", "#e8c07d"]);
    const x = 260 + r() * 280, y = 330 + r() * 40, s = 0.8 + r() * 0.5;
    const ear = r() < 0.5 ? svg("polygon", { points: `${x + 95 * s},${y - 95 * s} ${x + 110 * s},${y - 140 * s} ${x + 125 * s},${y - 92 * s}`, fill: fur })
      : svg("ellipse", { cx: x + 100 * s, cy: y - 100 * s, rx: 14 * s, ry: 34 * s, fill: fur });
    return [
      svg("rect", { width: 800, height: 300, fill: hsl(200 + r() * 20, 70, 70 + r() * 10) }),
      svg("rect", { y: 300, width: 800, height: 200, fill: hsl(100 + r() * 30, 45, 38 + r() * 10) }),
      svg("circle", { cx: 100 + r() * 600, cy: 60 + r() * 50, r: 38, fill: "#fde68a" }),
      ...[0, 1, 2, 3].map((i) => svg("rect", { x: x - 70 * s + i * 40 * s, y: y + 20 * s, width: 16 * s, height: 70 * s, rx: 6, fill: fur })),
      svg("ellipse", { cx: x, cy: y, rx: 110 * s, ry: 55 * s, fill: fur }),
      ear, svg("circle", { cx: x + 110 * s, cy: y - 60 * s, r: 42 * s, fill: fur }),
      svg("circle", { cx: x + 124 * s, cy: y - 68 * s, r: 6 * s, fill: "#111" }),
      svg("ellipse", { cx: x + 150 * s, cy: y - 52 * s, rx: 9 * s, ry: 6 * s, fill: "#3a2a20" }),
      svg("path", { d: `M${x - 108 * s} ${y - 10 * s} q${-40 * s} ${-30 * s} ${-30 * s} ${-70 * s}`, stroke: fur, "stroke-width": 12 * s, fill: "none", "stroke-linecap": "round" }),
    ];
  },
  landscapes(r) {
    const hue = 180 + r() * 60;
    const layers = [0, 1, 2].map((i) => {
      let d = `M0 ${500}`;
      for (let x = 0; x <= 800; x += 80) d += ` L${x} ${200 + i * 70 + r() * 90}`;
      return svg("path", { d: `${d} L800 500 Z`, fill: hsl(hue - i * 25, 30 + i * 10, 55 - i * 14) });
    });
    const sky = svg("defs", {}, svg("linearGradient", { id: "sky", x1: 0, y1: 0, x2: 0, y2: 1 },
      svg("stop", { offset: 0, "stop-color": hsl(hue, 70, 55) }),
      svg("stop", { offset: 1, "stop-color": hsl(30 + r() * 20, 90, 80) })));
    return [
      sky, svg("rect", { width: 800, height: 500, fill: "url(#sky)" }),
      svg("circle", { cx: 150 + r() * 500, cy: 120 + r() * 60, r: 40 + r() * 30, fill: "#fff4c2" }), ...layers,
      svg("rect", { y: 430, width: 800, height: 70, fill: hsl(hue + 10, 50, 35), opacity: 0.9 }),
    ];
  },
  monuments(r) {
    const stone = hsl(35 + r() * 15, 30, 62 + r() * 12);
    const kind = pick(r, ["pyramid", "tower", "arch", "columns"]);
    const shapes = {
      pyramid: [svg("polygon", { points: `220,420 400,${130 + r() * 40} 580,420`, fill: stone }), svg("polygon", { points: `400,${140 + r() * 20} 580,420 470,420`, fill: "#0002" })],
      tower: [...[0, 1, 2, 3].map((i) => svg("rect", { x: 355 - 40 + i * 12, y: 380 - i * 75, width: 90 - i * 24, height: 78, fill: stone, stroke: "#0003" })), svg("polygon", { points: "388,110 400,60 412,110", fill: stone })],
      arch: [svg("path", { d: "M250 420 V220 Q400 90 550 220 V420 H480 V260 Q400 180 320 260 V420 Z", fill: stone })],
      columns: [svg("rect", { x: 230, y: 170, width: 340, height: 30, fill: stone }), svg("polygon", { points: "220,170 400,110 580,170", fill: stone }),
        ...[0, 1, 2, 3, 4].map((i) => svg("rect", { x: 245 + i * 68, y: 200, width: 30, height: 220, fill: stone, stroke: "#0002" }))],
    };
    return [svg("rect", { width: 800, height: 500, fill: hsl(205, 60, 72 + r() * 10) }), svg("rect", { y: 420, width: 800, height: 80, fill: hsl(40, 25, 50) }), ...shapes[kind]];
  },
  sad(r) {
    const rain = Array.from({ length: 70 }, () => { const x = r() * 800, y = r() * 500; return svg("line", { x1: x, y1: y, x2: x - 8, y2: y + 26, stroke: "#c8d0da", "stroke-width": 2, opacity: 0.6 }); });
    const x = 250 + r() * 300;
    return [
      svg("rect", { width: 800, height: 500, fill: hsl(215, 10, 35 + r() * 10) }), svg("rect", { y: 400, width: 800, height: 100, fill: "#3b4048" }),
      svg("path", { d: `M${x - 70} 260 Q${x} 190 ${x + 70} 260 Z`, fill: "#1f2937" }), svg("line", { x1: x, y1: 255, x2: x, y2: 330, stroke: "#1f2937", "stroke-width": 5 }),
      svg("circle", { cx: x, cy: 300, r: 18, fill: "#6b7280" }), svg("rect", { x: x - 16, y: 318, width: 32, height: 70, rx: 10, fill: "#4b5563" }), ...rain,
    ];
  },
};

// -- videos: canvas animations -----------------------------------------------------------
const VIDEO = {
  cooking(c, t, r) {
    c.fillStyle = "#3b2f2a"; c.fillRect(0, 0, 800, 500);
    c.fillStyle = "#222"; c.beginPath(); c.ellipse(400, 300, 220, 90, 0, 0, 7); c.fill();
    c.fillStyle = "#e8a33d"; c.beginPath(); c.ellipse(400, 292, 190, 70, 0, 0, 7); c.fill();
    for (let i = 0; i < 14; i++) {
      const a = i * 2.1 + t * (0.6 + (i % 3) * 0.2), rr = 40 + (i * 37) % 130;
      c.fillStyle = ["#c0392b", "#27ae60", "#f5f0e1"][i % 3];
      c.beginPath(); c.arc(400 + Math.cos(a) * rr, 292 + Math.sin(a) * rr * 0.33, 12, 0, 7); c.fill();
    }
    for (let i = 0; i < 5; i++) { c.strokeStyle = "#fff5"; c.lineWidth = 4; c.beginPath(); const x = 300 + i * 50, y = 200 - ((t * 40 + i * 30) % 150); c.moveTo(x, y); c.quadraticCurveTo(x + 15, y - 20, x, y - 40); c.stroke(); }
  },
  film_trailers(c, t, r) {
    c.fillStyle = "#05070b"; c.fillRect(0, 0, 800, 500);
    for (let i = 0; i < 3; i++) { c.fillStyle = `hsla(${40 + i * 20},90%,70%,0.18)`; c.beginPath(); const a = Math.sin(t * 0.7 + i * 2) * 0.6; c.moveTo(400, 520); c.lineTo(400 + Math.sin(a - 0.12) * 700, 520 - Math.cos(a - 0.12) * 700); c.lineTo(400 + Math.sin(a + 0.12) * 700, 520 - Math.cos(a + 0.12) * 700); c.fill(); }
    c.fillStyle = "#f5e6b8"; c.font = "bold 64px system-ui"; c.textAlign = "center";
    c.globalAlpha = Math.min(1, (t % 6) / 2); c.fillText(["COMING SOON", "THIS SUMMER", "ONE LAST RUN"][Math.floor(t / 6) % 3], 400, 270); c.globalAlpha = 1;
  },
  funny(c, t, r) {
    c.fillStyle = "#fef3c7"; c.fillRect(0, 0, 800, 500);
    for (let i = 0; i < 4; i++) {
      const x = 120 + i * 180, y = 360 - Math.abs(Math.sin(t * 2.2 + i)) * 200;
      c.fillStyle = ["#f472b6", "#60a5fa", "#34d399", "#f59e0b"][i]; c.beginPath(); c.ellipse(x, y, 60, 60 - Math.abs(Math.cos(t * 2.2 + i)) * 12, 0, 0, 7); c.fill();
      for (const dx of [-20, 20]) { c.fillStyle = "#fff"; c.beginPath(); c.arc(x + dx, y - 12, 16, 0, 7); c.fill(); c.fillStyle = "#111"; c.beginPath(); c.arc(x + dx + Math.sin(t * 5 + i) * 7, y - 12 + Math.cos(t * 4) * 7, 7, 0, 7); c.fill(); }
    }
  },
  comedy(c, t, r) {
    c.fillStyle = "#2a0f14"; c.fillRect(0, 0, 800, 500);
    for (let x = 0; x < 800; x += 40) { c.fillStyle = x % 80 ? "#7f1d1d" : "#991b1b"; c.fillRect(x, 0, 40, 500); }
    c.fillStyle = "#fff8"; c.beginPath(); c.ellipse(400, 430, 200, 40, 0, 0, 7); c.fill();
    const y = 300 + Math.sin(t * 3) * 10; c.fillStyle = "#fde047"; c.beginPath(); c.arc(400, y, 70, 0, 7); c.fill();
    c.fillStyle = "#111"; c.beginPath(); c.arc(375, y - 15, 8, 0, 7); c.arc(425, y - 15, 8, 0, 7); c.fill();
    c.strokeStyle = "#111"; c.lineWidth = 6; c.beginPath(); c.arc(400, y + 5, 35, 0.2, Math.PI - 0.2); c.stroke();
    c.fillStyle = "#d1d5db"; c.fillRect(470, y - 10, 8, 90); c.beginPath(); c.arc(474, y - 18, 14, 0, 7); c.fill();
  },
  sport(c, t, r) {
    c.fillStyle = "#15803d"; c.fillRect(0, 0, 800, 500);
    c.strokeStyle = "#ffffffb0"; c.lineWidth = 4; c.strokeRect(30, 30, 740, 440); c.beginPath(); c.moveTo(400, 30); c.lineTo(400, 470); c.stroke(); c.beginPath(); c.arc(400, 250, 70, 0, 7); c.stroke();
    const x = 400 + Math.sin(t * 0.9) * 330, y = 250 + Math.sin(t * 1.7) * 170;
    c.fillStyle = "#fff"; c.beginPath(); c.arc(x, y, 14, 0, 7); c.fill();
    for (let i = 0; i < 6; i++) { c.fillStyle = i < 3 ? "#dc2626" : "#2563eb"; c.beginPath(); c.arc(x + Math.cos(t + i) * (90 + i * 12), y + Math.sin(t * 1.3 + i) * 80, 16, 0, 7); c.fill(); }
  },
};

// -- music: WebAudio melodies ------------------------------------------------------------
const MUSIC = {
  spanish_pop: { bpm: 116, scale: [0, 2, 4, 5, 7, 9, 11], wave: "triangle", root: 60 },
  english_pop: { bpm: 122, scale: [0, 2, 4, 7, 9], wave: "sine", root: 64 },
  latin: { bpm: 100, scale: [0, 2, 3, 5, 7, 8, 10], wave: "triangle", root: 57 },
  spanish_rock: { bpm: 138, scale: [0, 1, 4, 5, 7, 8, 10], wave: "square", root: 52 },
  english_rock: { bpm: 132, scale: [0, 3, 5, 7, 10], wave: "sawtooth", root: 52 },
  noise: { bpm: 90, noise: true },
};

let audio = null, timer = null, frame = null;

export function stopMedia() {
  clearInterval(timer); cancelAnimationFrame(frame); timer = frame = null;
  if (audio) { audio.close().catch(() => {}); audio = null; }
}

export function render(stage, category, activity, number, seconds) {
  stopMedia();
  const r = rng(`${activity}:${number}`);
  if (category === "photos") {
    stage.replaceChildren(svg("svg", { viewBox: "0 0 800 500", role: "img", "aria-label": `${activity} photo ${number + 1}` }, ...PHOTO[activity](r)));
    return;
  }
  const canvas = document.createElement("canvas");
  canvas.width = 800; canvas.height = 500;
  canvas.setAttribute("aria-label", `${activity} ${category === "music" ? "song" : "video"} ${number + 1}`);
  stage.replaceChildren(canvas);
  const c = canvas.getContext("2d");
  const start = performance.now();
  if (category === "videos") {
    const draw = () => { VIDEO[activity](c, (performance.now() - start) / 1000, r); frame = requestAnimationFrame(draw); };
    draw();
    return;
  }
  const song = MUSIC[activity];
  const bars = new Array(24).fill(0);
  try {
    audio = new AudioContext();
    const beat = 60 / song.bpm / 2;
    const phrase = Array.from({ length: 16 }, () => (song.noise ? r() : pick(r, song.scale) + 12 * Math.floor(r() * 2)));
    let step = 0;
    timer = setInterval(() => {
      if (!audio) return;
      const now = audio.currentTime, gain = audio.createGain();
      gain.gain.setValueAtTime(0.12, now); gain.gain.exponentialRampToValueAtTime(0.001, now + beat * 1.8);
      gain.connect(audio.destination);
      if (song.noise) {
        const buffer = audio.createBuffer(1, audio.sampleRate * beat, audio.sampleRate);
        buffer.getChannelData(0).forEach((_, i, d) => (d[i] = Math.random() * 2 - 1));
        const source = audio.createBufferSource(); source.buffer = buffer; source.connect(gain); source.start();
      } else {
        const osc = audio.createOscillator(); osc.type = song.wave;
        osc.frequency.value = 440 * 2 ** ((song.root + phrase[step % 16] - 69) / 12);
        osc.connect(gain); osc.start(now); osc.stop(now + beat * 1.9);
      }
      bars[(step * 7) % bars.length] = 1;
      step++;
    }, (60 / song.bpm / 2) * 1000);
  } catch { /* no audio device: the bars still move */ }
  const draw = () => {
    c.fillStyle = "#0b1220"; c.fillRect(0, 0, 800, 500);
    bars.forEach((v, i) => {
      bars[i] = Math.max(0.08 + 0.05 * Math.sin(performance.now() / 300 + i), v * 0.94);
      c.fillStyle = hsl(200 + i * 6, 80, 60); c.fillRect(40 + i * 30, 460 - bars[i] * 380, 22, bars[i] * 380);
    });
    frame = requestAnimationFrame(draw);
  };
  draw();
}
