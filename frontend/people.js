// The kiosk's "tap your picture" grid, shared by every scenario's kiosk page.
const HUES = ["#7dd3fc", "#fca5a5", "#86efac", "#fcd34d", "#c4b5fd", "#f9a8d4", "#a5b4fc"];

export async function showPeople(socket, container, onPick) {
  const people = await socket.call("participants.list");
  container.replaceChildren(...people.map((p, i) => {
    const b = document.createElement("button");
    b.innerHTML = `<span class="avatar" style="background:${HUES[i % HUES.length]}">${p.display_name[0]}</span>`;
    b.append(p.display_name);
    b.dataset.participant = p.id;
    b.onclick = () => onPick(p);
    return b;
  }));
}
