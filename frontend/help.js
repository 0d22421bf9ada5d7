// The kiosk's "Help / stop" (issue 33, item 16): the participant could not tell anyone "I need to
// stop" or "I need help". A tap opens the two choices (a stray tap costs nothing); the choice goes
// to the server as `help.call`, which logs it before the instructor's tablet is told, and the
// kiosk says that the instructor knows. Shared by the coach's, the tutor's and the companion's
// kiosks; shown only while the kiosk has a session.
import { el } from "/static/dom.js";

const TOLD_MS = 8000; // how long "The instructor knows" stays before the choices close
const WORDS = {
  stop: "I need to stop",
  help: "I need help",
};

export function offerHelp(socket, sessionOf) {
  document.head.append(el("link", { rel: "stylesheet", href: "/static/help.css" }));
  const open = el("button", { id: "help-open", type: "button", text: "Help / stop", "aria-haspopup": "dialog" });
  const said = el("p", { id: "help-said", role: "status" });
  const choices = el("div", { class: "choices" },
    ...Object.entries(WORDS).map(([need, text]) => {
      const b = el("button", { type: "button", class: `need ${need}`, text, data: { need } });
      b.onclick = () => call(need);
      return b;
    }));
  const back = el("button", { id: "help-back", type: "button", class: "back", text: "Back" });
  const box = el("div", { id: "help-box", class: "hidden", role: "dialog", "aria-modal": "true", "aria-labelledby": "help-title" },
    el("div", { class: "panel" }, el("h2", { id: "help-title", text: "Tell the instructor" }), choices, said, back));
  document.body.append(open, box);
  let closing = null;

  const close = () => { box.classList.add("hidden"); said.textContent = ""; choices.classList.remove("hidden"); open.focus(); };
  open.onclick = () => { clearTimeout(closing); box.classList.remove("hidden"); box.querySelector(".need").focus(); };
  back.onclick = close;

  async function call(need) {
    const sessionId = sessionOf();
    if (!sessionId) return close();
    choices.classList.add("hidden");
    said.textContent = "Telling the instructor…";
    try {
      await socket.call("help.call", { session_id: sessionId, need });
      said.textContent = need === "stop"
        ? "The instructor knows you need to stop. Slow down and step off carefully if you must: they are coming."
        : "The instructor knows you need help. They are coming.";
    } catch (error) {
      console.warn("help.call refused:", error?.code); // the code only
      said.textContent = "It did not go through. Please wave or call out to the instructor.";
    }
    clearTimeout(closing);
    closing = setTimeout(close, TOLD_MS);
  }

  // Shown while there is a session to call about; the pick screen has no one to call for.
  const show = () => {
    const on = !!sessionOf();
    open.classList.toggle("hidden", !on);
    document.body.classList.toggle("has-help", on); // room below the page for the button
  };
  show();
  setInterval(show, 500);
}
