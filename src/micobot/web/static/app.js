// micobot serve: the page. Plain JS, no libraries, nothing fetched from elsewhere.
"use strict";

const $ = (id) => document.getElementById(id);
const state = { session: null, frameVersion: -1, spoken: 0, busy: false, polling: null };
const Recognition = window.SpeechRecognition || window.webkitSpeechRecognition;

async function api(method, path, body) {
  const options = { method, headers: {} };
  if (body !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(path, options);
  if (response.status === 204) return null;
  const data = await response.json().catch(() => ({}));
  if (!response.ok) {
    const detail = Array.isArray(data.detail)
      ? data.detail.map((d) => d.msg).join("; ")
      : data.detail || response.statusText;
    throw new Error(`${response.status}: ${detail}`);
  }
  return data;
}

function status(text) {
  $("status").textContent = text;
}

function setBusy(busy) {
  state.busy = busy;
  const yourTurn = !busy && state.phase === "your_turn";
  for (const id of ["line", "send", "silent"]) $(id).disabled = !yourTurn;
  $("mic").disabled = !yourTurn || !Recognition;
  $("allow").disabled = busy;
  $("block").disabled = busy;
}

async function loadTasks() {
  const [tasks, limits] = await Promise.all([api("GET", "/api/tasks"), api("GET", "/api/limits")]);
  const select = $("task");
  for (const task of tasks) {
    const option = document.createElement("option");
    option.value = task.name;
    option.textContent = `${task.title} (${task.name}, ${task.steps} steps)`;
    option.dataset.description = task.description;
    select.append(option);
  }
  select.value = tasks.some((t) => t.name === "pour_package") ? "pour_package" : tasks[0].name;
  $("line").maxLength = limits.max_chars;
  describeTask();
}

function describeTask() {
  const option = $("task").selectedOptions[0];
  $("task-about").textContent = option ? option.dataset.description : "";
}

async function start(event) {
  if (event) event.preventDefault();
  stopPolling();
  if (state.session) {
    await api("DELETE", `/api/sessions/${state.session}`).catch(() => null);
    state.session = null;
  }
  state.frameVersion = -1;
  state.spoken = 0;
  state.phase = "robot";
  $("chat").replaceChildren();
  setBusy(true);
  status("Starting…");
  try {
    const seed = Math.max(0, parseInt($("seed").value, 10) || 0);
    render(await api("POST", "/api/sessions", { task: $("task").value, seed }));
    $("reset").disabled = false;
  } catch (error) {
    status(`Could not start: ${error.message}`);
    setBusy(false);
  }
}

async function send(path, body, what) {
  if (!state.session || state.busy) return;
  setBusy(true);
  status(`${what}; the robot is thinking…`);
  try {
    render(await api("POST", `/api/sessions/${state.session}/${path}`, body));
  } catch (error) {
    status(error.message);
    setBusy(false);
  }
}

function say(event) {
  event.preventDefault();
  const text = $("line").value.trim();
  $("line").value = "";
  send("say", { text }, text ? "You spoke" : "You stayed silent");
}

function stopPolling() {
  if (state.polling) clearTimeout(state.polling);
  state.polling = null;
}

function poll() {
  state.polling = setTimeout(async () => {
    try {
      render(await api("GET", `/api/sessions/${state.session}`));
    } catch (error) {
      status(error.message);
    }
  }, 500);
}

function render(snapshot) {
  state.session = snapshot.session;
  state.phase = snapshot.phase;
  renderChat(snapshot.transcript);
  if (snapshot.frame_version !== state.frameVersion) {
    state.frameVersion = snapshot.frame_version;
    $("frame").src = snapshot.frame;
    $("frame").hidden = false;
    $("frame-placeholder").hidden = true;
  }
  renderLegend(snapshot.legend || []);
  renderPlan(snapshot.plan);
  drawPHelp(snapshot.p_help, snapshot.transcript);
  renderConfirm(snapshot.pending);
  renderSummary(snapshot);
  const messages = {
    your_turn: "Your turn: say something, or stay silent.",
    confirm: "The robot wants to act: confirm or block it.",
    robot: "The robot is moving…",
    finished: "The episode is over: press reset to play again.",
  };
  status(snapshot.error ? `Error: ${snapshot.error}` : messages[snapshot.phase]);
  setBusy(snapshot.phase === "robot" || snapshot.phase === "finished");
  if (snapshot.phase === "robot") poll();
  if (snapshot.phase === "your_turn") $("line").focus();
}

function renderLegend(markers) {
  const list = $("legend");
  for (const item of [...list.querySelectorAll("li.object")]) item.remove();
  for (const m of markers) {
    const item = document.createElement("li");
    item.className = "object";
    item.dataset.object = m.name;
    const key = document.createElement("span");
    key.className = "key";
    key.style.background = m.colour;
    key.textContent = m.letter;
    const where = document.createElement("span");
    where.className = "where";
    const states = m.states.length ? `, ${m.states.join(", ")}` : "";
    where.textContent = ` (${m.where}${states})`;
    item.append(key, ` ${m.label}`, where);
    list.append(item);
  }
}

function chatLine(entry) {
  const step = entry.step ? `step ${entry.step}: ` : "";
  if (entry.words) entry = { ...entry, text: entry.words };
  if (entry.speaker === "system") return ["system", entry.text];
  const who = entry.speaker === "robot" ? "robot" : "you";
  const verbs = {
    say: `${who}: ${entry.text}`,
    do: `${who} did ${step}${entry.text}`,
    fail: `${who} tried and failed ${step}${entry.text}`,
    blocked: `blocked: ${who} may not do ${step}${entry.text}`,
  };
  return [`${entry.speaker} ${entry.kind}`, verbs[entry.kind] || entry.text];
}

function renderChat(transcript) {
  const chat = $("chat");
  for (let i = chat.children.length; i < transcript.length; i++) {
    const [kind, text] = chatLine(transcript[i]);
    const item = document.createElement("li");
    item.className = kind;
    item.textContent = text;
    chat.append(item);
  }
  chat.scrollTop = chat.scrollHeight;
  speakNew(transcript);
}

function speakNew(transcript) {
  const fresh = transcript.slice(state.spoken);
  state.spoken = transcript.length;
  if (!("speechSynthesis" in window) || !$("voice").checked) return;
  for (const entry of fresh) {
    if (entry.speaker === "robot" && entry.kind === "say") {
      window.speechSynthesis.speak(new SpeechSynthesisUtterance(entry.text));
    }
  }
}

function renderPlan(plan) {
  const list = $("plan");
  list.replaceChildren();
  let group = null;
  for (const step of plan) {
    if (!group || group.dataset.abstract !== String(step.abstract)) {
      const item = document.createElement("li");
      const title = document.createElement("span");
      title.className = "abstract";
      title.textContent = step.abstract_name;
      group = document.createElement("ol");
      group.dataset.abstract = String(step.abstract);
      item.append(title, group);
      list.append(item);
    }
    const row = document.createElement("li");
    row.className = `step ${step.state}${step.agent ? ` agent-${step.agent}` : ""}${step.next ? " next" : ""}`;
    row.dataset.step = String(step.number);
    const who = step.by === "you" ? "you" : step.by === "robot" ? "the robot" : "";
    const label = {
      done: `done by ${who}`,
      planned: `${who} (planned)`,
      open: "open",
    }[step.state];
    const letter = document.createElement("span");
    letter.className = "letter";
    letter.textContent = step.agent || "·";
    const text = document.createElement("span");
    text.className = "primitive";
    text.textContent = `${step.number}. ${step.words}`;
    text.title = step.primitive; // the code, for those who want it
    text.dataset.code = step.primitive;
    const tag = document.createElement("span");
    tag.className = "status";
    tag.textContent = label + (step.next ? ", next" : "");
    row.append(letter, text, tag);
    group.append(row);
  }
}

// The person's answers as the robot's parser read them: the marks on the p_H plot.
const ACCEPTED = new Set(["accept", "volunteer", "propose_split"]);
const REFUSED = new Set(["reject"]);

function drawPHelp(history, transcript = []) {
  const canvas = $("phelp");
  const g = canvas.getContext("2d");
  const w = canvas.width;
  const h = canvas.height;
  const pad = { left: 36, right: 12, top: 10, bottom: 34 };
  g.clearRect(0, 0, w, h);
  g.font = "11px sans-serif";
  g.fillStyle = "#555";
  g.strokeStyle = "#ddd";
  g.lineWidth = 1;
  const lastTurn = Math.max(1, ...history.map((p) => p.turn));
  const x = (turn) => pad.left + (turn / lastTurn) * (w - pad.left - pad.right);
  const y = (p) => pad.top + (1 - p) * (h - pad.top - pad.bottom);
  for (const p of [0, 0.25, 0.5, 0.75, 1]) {
    g.beginPath();
    g.moveTo(pad.left, y(p));
    g.lineTo(w - pad.right, y(p));
    g.stroke();
    g.fillText(p.toFixed(2), 2, y(p) + 4);
  }
  // A tick and a number for every turn (every 2nd, 5th... when there are many).
  const every = [1, 2, 5, 10, 20, 50].find((k) => lastTurn / k <= 12) || 100;
  let ticks = 0;
  g.strokeStyle = "#999";
  for (let turn = 0; turn <= lastTurn; turn += every) {
    g.beginPath();
    g.moveTo(x(turn), y(0));
    g.lineTo(x(turn), y(0) + 4);
    g.stroke();
    const label = String(turn);
    g.fillText(label, x(turn) - g.measureText(label).width / 2, y(0) + 15);
    ticks++;
  }
  canvas.dataset.ticks = String(ticks);
  g.fillText("turn", (pad.left + w - pad.right) / 2 - 10, h - 3);
  const marks = { accepted: 0, refused: 0 };
  if (!history.length) {
    canvas.dataset.points = "0";
    canvas.dataset.accepted = "0";
    canvas.dataset.refused = "0";
    return;
  }
  const at = new Map(history.map((p) => [p.turn, p.p_help]));
  const pAt = (turn) => {
    let best = history[0].p_help;
    for (const p of history) if (p.turn <= turn) best = p.p_help;
    return at.has(turn) ? at.get(turn) : best;
  };
  g.strokeStyle = "#2a5bd7";
  g.lineWidth = 2;
  g.beginPath();
  history.forEach((point, i) => {
    if (i === 0) g.moveTo(x(point.turn), y(point.p_help));
    else g.lineTo(x(point.turn), y(point.p_help));
  });
  g.stroke();
  g.fillStyle = "#2a5bd7";
  for (const point of history) {
    g.beginPath();
    g.arc(x(point.turn), y(point.p_help), 2.5, 0, 2 * Math.PI);
    g.fill();
  }
  for (const entry of transcript) {
    if (entry.speaker !== "human" || entry.kind !== "say" || !entry.act) continue;
    // The robot hears the answer at the turn after it is said: mark the estimate then.
    const turn = Math.min(entry.turn + 1, lastTurn);
    const cx = x(turn);
    const cy = y(pAt(turn));
    g.lineWidth = 2.5;
    if (ACCEPTED.has(entry.act)) {
      g.fillStyle = "#1f7a35";
      g.beginPath();
      g.arc(cx, cy, 5, 0, 2 * Math.PI);
      g.fill();
      marks.accepted++;
    } else if (REFUSED.has(entry.act)) {
      g.strokeStyle = "#c0392b";
      g.beginPath();
      g.moveTo(cx - 5, cy - 5);
      g.lineTo(cx + 5, cy + 5);
      g.moveTo(cx + 5, cy - 5);
      g.lineTo(cx - 5, cy + 5);
      g.stroke();
      marks.refused++;
    }
  }
  canvas.dataset.points = String(history.length);
  canvas.dataset.last = history[history.length - 1].p_help.toFixed(3);
  canvas.dataset.accepted = String(marks.accepted);
  canvas.dataset.refused = String(marks.refused);
}

function renderConfirm(pending) {
  $("confirm").hidden = !pending;
  if (pending) {
    $("confirm-text").textContent = `The robot wants to do step ${pending.step}: ${pending.words}.`;
    $("confirm-text").title = pending.primitive;
  }
}

function renderSummary(snapshot) {
  const box = $("summary");
  const s = snapshot.summary;
  box.hidden = !snapshot.finished;
  if (!snapshot.finished) return;
  const ending = snapshot.ending || "it stopped";
  if (!s) {
    box.textContent = `The episode ended: ${ending}.`;
    return;
  }
  const outcome = s.success ? "Success" : "The episode ended";
  box.textContent =
    `${outcome}: ${ending}. ${s.steps_completed} of ${s.steps_total} steps done, ` +
    `${s.human_steps} by you (${s.human_effort_s.toFixed(1)} s of your effort), in ${s.turns} turns.`;
}

function setUpSpeech() {
  const mic = $("mic");
  if (!Recognition) {
    mic.title = "Speech input needs the Web Speech API (SpeechRecognition), which this browser lacks: type instead.";
    mic.dataset.unavailable = "true";
  } else {
    mic.title = "Speak one line to the robot";
    mic.addEventListener("click", () => {
      const recognizer = new Recognition();
      recognizer.lang = "en-US";
      recognizer.interimResults = false;
      recognizer.maxAlternatives = 1;
      recognizer.onresult = (event) => {
        $("line").value = event.results[0][0].transcript;
        $("say").requestSubmit();
      };
      recognizer.onerror = (event) => status(`Speech input failed (${event.error}): type instead.`);
      recognizer.onend = () => mic.classList.remove("listening");
      mic.classList.add("listening");
      status("Listening…");
      recognizer.start();
    });
  }
  if (!("speechSynthesis" in window)) {
    $("voice").checked = false;
    $("voice").disabled = true;
    $("voice-label").title = "This browser cannot read aloud (no speechSynthesis).";
  }
}

window.addEventListener("DOMContentLoaded", () => {
  setUpSpeech();
  $("setup").addEventListener("submit", start);
  $("reset").addEventListener("click", () => start());
  $("task").addEventListener("change", describeTask);
  $("say").addEventListener("submit", say);
  $("silent").addEventListener("click", () => send("say", { text: "" }, "You stayed silent"));
  $("allow").addEventListener("click", () => send("confirm", { allow: true }, "You confirmed"));
  $("block").addEventListener("click", () => send("confirm", { allow: false }, "You blocked it"));
  drawPHelp([]);
  loadTasks().catch((error) => status(`Could not load the tasks: ${error.message}`));
});
