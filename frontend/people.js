// The kiosk's "tap your picture" grid and its "Start?" step, shared by every scenario's kiosk.
// A public screen shows pictures, not names (issue 23, item 9): each person's picture, picked at
// enrolment (Twemoji, CC-BY 4.0: frontend/vendor/twemoji/README), and their initial. Someone in
// a session already is shown as busy, not offered (item 11).
import { el } from "/static/dom.js";

const PICTURE = /^[a-z-]{1,32}$/;

export function picture(icon, size = "avatar") {
  const img = el("img", { class: size, alt: "", width: 96, height: 96 });
  if (PICTURE.test(icon ?? "")) img.src = `/static/vendor/twemoji/${icon}.svg`;
  return img;
}

export const initial = (name) => `${[...(name ?? "")][0] ?? ""}.`;

export async function showPeople(socket, container, onPick) {
  const people = await socket.call("participants.list");
  container.replaceChildren(...people.map((p) => {
    const b = el("button", {}, picture(p.icon), el("span", { class: "initial", text: initial(p.display_name) }),
      p.busy ? el("span", { class: "busy", text: "in a session now" }) : null);
    b.setAttribute("aria-label", `${p.icon} ${initial(p.display_name)}${p.busy ? ", in a session now" : ""}`);
    b.dataset.participant = p.id;
    b.disabled = !!p.busy;
    b.onclick = () => onPick(p);
    return b;
  }));
}

// Ask before starting: the picture, the question with the person's name, what comes, Start or
// Back. Nothing starts on the first tap (item 14): a wrong tap on a picture costs nothing.
export function askToStart(person, { question, detail = [], onStart }) {
  document.getElementById("start-confirm")?.remove();
  const go = el("button", { id: "go", class: "go", text: "Start" });
  const back = el("button", { id: "back", class: "back", text: "Back" });
  const box = el("div", { id: "start-confirm", role: "dialog", "aria-modal": "true", "aria-labelledby": "start-text" },
    el("div", { class: "panel" }, picture(person.icon, "avatar large"),
      el("h2", { id: "start-text", text: question }),
      ...detail.map((line) => el("p", { class: "detail", text: line })),
      el("div", { class: "buttons" }, go, back)));
  const close = () => box.remove();
  go.onclick = () => { close(); onStart(); };
  back.onclick = close;
  document.body.append(box);
  go.focus();
  return { close, say: (text) => { box.querySelector("h2").textContent = text; } };
}

// Say something to the person who tapped (a refusal in plain words), with one button to close.
export function tell(person, text) {
  const { close } = askToStart(person, { question: text, onStart: () => {} });
  document.getElementById("go").remove();
  const ok = document.getElementById("back");
  ok.textContent = "OK";
  ok.focus();
  return close;
}
