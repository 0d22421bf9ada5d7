// The kiosk's "tap your picture" grid, shared by every scenario's kiosk page.
import { el } from "/static/dom.js";

const HUES = ["#7dd3fc", "#fca5a5", "#86efac", "#fcd34d", "#c4b5fd", "#f9a8d4", "#a5b4fc"];

export async function showPeople(socket, container, onPick) {
  const people = await socket.call("participants.list");
  container.replaceChildren(...people.map((p, i) => {
    const avatar = el("span", { class: "avatar", text: [...p.display_name][0] ?? "" });
    avatar.style.background = HUES[i % HUES.length]; // CSSOM, which the CSP allows
    const b = el("button", {}, avatar, p.display_name);
    b.dataset.participant = p.id;
    b.onclick = () => onPick(p);
    return b;
  }));
}
