// Pairing a screen: a kiosk or robot page keeps the device token it was paired with. Unpaired,
// it tries the open role (allowed outside production); refused, it asks for a pairing code.
import { el } from "/static/dom.js";

const KEY = "insitu-device-token";

export function deviceAuth(role) {
  const token = localStorage.getItem(KEY);
  return token ? { device_token: token } : { [role]: true };
}

export function needsPairing(error) {
  return error && (error.code === "unpaired" || error.code === "unauthorized");
}

export function askToPair(role) {
  if (document.getElementById("pairing")) return;
  localStorage.removeItem(KEY);
  const box = document.createElement("form");
  box.id = "pairing";
  box.className = "panel";
  box.append(
    el("h2", { text: `Pair this ${role === "robot" ? "robot page" : "screen"}` }),
    el("div", { class: "muted", text: 'Ask the instructor for a pairing code ("Pair a screen" on the tablet) and type it here.' }),
    el("input", { id: "pairing-code", inputmode: "numeric", autocomplete: "one-time-code", maxlength: "6", pattern: "\\d{6}", placeholder: "six digits", required: "" }),
    el("button", { type: "submit", text: "Pair" }),
    el("div", { id: "pairing-error", class: "muted", role: "alert" }),
  );
  box.onsubmit = async (event) => {
    event.preventDefault();
    const answer = await fetch("/api/devices/pair", {
      method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ code: document.getElementById("pairing-code").value }),
    });
    if (!answer.ok) {
      document.getElementById("pairing-error").textContent = answer.status === 429 ? "Too many tries: wait a minute." : "That code is unknown or has expired.";
      return;
    }
    localStorage.setItem(KEY, (await answer.json()).token);
    location.reload();
  };
  document.body.append(box);
}
