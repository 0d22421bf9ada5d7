// One websocket to the insitu server: commands with promises, events by session, reconnects.
// After a drop it signs in again and resubscribes from the last seq it saw, so nothing is lost.
export class Socket {
  constructor(auth, { onEvent = () => {}, onStatus = () => {}, onOther = () => {} } = {}) {
    this.auth = auth;
    this.onEvent = onEvent;
    this.onStatus = onStatus;
    this.onOther = onOther;
    this.nextId = 1;
    this.pending = new Map();
    this.subscribed = new Map(); // session id -> last seq seen
    this.open = false;
    this.connect();
  }

  connect() {
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    this.ws = new WebSocket(`${scheme}://${location.host}/ws`);
    this.ws.onopen = async () => {
      this.open = true;
      try {
        await this.call("auth", this.auth);
        for (const [sessionId, afterSeq] of [...this.subscribed]) {
          // A session that is not there (a restart took it) is forgotten here; the page finds
          // out from `sessions.list` once online, as before `not_found` existed (issue 34).
          await this.call("session.subscribe", { session_id: sessionId, after_seq: afterSeq })
            .catch((error) => { if (error.code !== "not_found") throw error; this.subscribed.delete(sessionId); });
        }
        this.onStatus("online");
      } catch (error) {
        this.onStatus("error", error);
      }
    };
    this.ws.onmessage = (message) => this.receive(JSON.parse(message.data));
    this.ws.onclose = () => {
      this.open = false;
      for (const { reject } of this.pending.values()) reject(new Error("connection lost"));
      this.pending.clear();
      this.onStatus("offline");
      setTimeout(() => this.connect(), 1500);
    };
  }

  receive(data) {
    if (data.type === "event") {
      const sessionId = data.event.session_id;
      const last = this.subscribed.get(sessionId) ?? 0;
      if (data.seq <= last) return; // seen already (a replay overlapping the live stream)
      this.subscribed.set(sessionId, data.seq);
      this.onEvent(data.event, data.seq);
      // For a page's own small modules (the tablet's help calls): every event, once.
      dispatchEvent(new CustomEvent("insitu:event", { detail: { event: data.event, seq: data.seq } }));
    } else if (data.id != null && this.pending.has(data.id)) {
      const { resolve, reject } = this.pending.get(data.id);
      this.pending.delete(data.id);
      if (data.type === "result") resolve(data.result);
      else reject(Object.assign(new Error(data.error.message), { code: data.error.code }));
    } else {
      this.onOther(data);
    }
  }

  call(type, body = {}) {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      if (!this.open) return reject(new Error("not connected"));
      this.pending.set(id, { resolve, reject });
      this.ws.send(JSON.stringify({ id, type, ...body }));
    });
  }

  async subscribe(sessionId) {
    if (!this.subscribed.has(sessionId)) this.subscribed.set(sessionId, 0);
    return this.call("session.subscribe", {
      session_id: sessionId,
      after_seq: this.subscribed.get(sessionId),
    });
  }
}

export function clock(seconds) {
  const s = Math.max(0, Math.round(seconds));
  return `${Math.floor(s / 60)}:${String(s % 60).padStart(2, "0")}`;
}

export const COLOURS = { green: "#2fbf71", yellow: "#f2c230", blue: "#3b82f6", white: "#e5e7eb" };
export const STYLE_COLOUR = { positive: "green", challenging: "yellow", sympathetic: "blue", neutral: "white" };
const NAMES = { warmup: "warm-up", cooldown: "cool-down", passive_accepted: "let pass",
  unseen: "unseen, not run",
  not_now: "not now", check_pre: "check PRE", not_great: "not great",
  check_user: "check in" }; // the research page's word too: one name for one action type
export const LABEL = (name) => NAMES[name] ?? name.replaceAll("_", " ");
