// The participant's path: one page that shows whatever stage the server says they are at.
// Reloading asks the server again, so the participant resumes where they were.
"use strict";

const code = decodeURIComponent(location.pathname.split("/").filter(Boolean).pop());
const api = `/api/p/${encodeURIComponent(code)}`;
const app = document.getElementById("app");
const errorBox = document.getElementById("error");
let polling = null;
let busy = false;

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (key === "text") node.textContent = value;
    else node.setAttribute(key, value);
  }
  for (const child of children) node.append(child);
  return node;
}

function showError(message) {
  errorBox.textContent = message;
  errorBox.hidden = !message;
}

async function call(path, body) {
  const options = body === undefined ? {} : {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body),
  };
  const response = await fetch(api + path, options);
  const data = await response.json().catch(() => ({}));
  if (!response.ok) {
    const detail = typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail);
    throw new Error(detail || `HTTP ${response.status}`);
  }
  return data;
}

async function act(path, body) {
  if (busy) return;
  busy = true;
  try {
    showError("");
    render(await call(path, body));
  } catch (err) {
    showError(err.message);
    refresh();
  } finally {
    busy = false;
  }
}

async function refresh() {
  try {
    render(await call(""));
  } catch (err) {
    showError(err.message);
    schedule(2000); // the server may be restarting: try again
  }
}

function schedule(ms) {
  clearTimeout(polling);
  polling = setTimeout(refresh, ms);
}

function render(state) {
  clearTimeout(polling);
  app.replaceChildren();
  app.dataset.stage = state.stage;
  const heading = (text) => app.append(el("h1", { text }));
  switch (state.stage) {
    case "consent": {
      heading("Before you start");
      app.append(el("p", { id: "consent", text: state.consent }));
      const agree = el("button", { id: "agree", type: "button", text: "I agree to take part" });
      const decline = el("button", { id: "decline", type: "button", text: "I do not agree" });
      agree.addEventListener("click", () => act("/consent", { agree: true }));
      decline.addEventListener("click", () => act("/consent", { agree: false }));
      app.append(agree, decline);
      break;
    }
    case "instructions": {
      heading(`Trial ${state.position} of ${state.trials}: instructions`);
      const list = el("ol", { id: "instructions" });
      for (const text of state.instructions) list.append(el("li", { text }));
      const start = el("button", { id: "start", type: "button", text: `Start trial ${state.position}` });
      start.addEventListener("click", () => act("/start", { position: state.position }));
      app.append(list, start);
      break;
    }
    case "trial":
      renderTrial(state);
      break;
    case "questionnaire":
      renderQuestionnaire(state);
      break;
    case "preference": {
      heading("One last question");
      app.append(el("p", { id: "question", text: state.preference.question }));
      for (const choice of state.preference.choices) {
        const button = el("button", {
          id: `prefer-${choice}`, type: "button", text: `The ${choice} robot`,
        });
        button.addEventListener("click", () => act("/preference", { choice }));
        app.append(button);
      }
      break;
    }
    case "done":
      heading("Thank you!");
      if (state.declined) {
        app.append(el("p", { id: "completion", text: "You chose not to take part. You may close this page." }));
      } else {
        const p = el("p", { text: "Your completion code is " });
        p.append(el("strong", { id: "completion-code", text: state.completion_code }));
        app.append(p);
      }
      break;
    default:
      heading(`Unknown stage ${state.stage}`);
  }
}

function renderTrial(state) {
  const trial = state.trial;
  app.append(el("h1", { text: `Trial ${state.position} of ${state.trials}: ${state.task.title}` }));
  const left = el("div", {}, el("img", { id: "frame", src: trial.frame, alt: "The apartment: you, the robot and the things of the task" }));
  const transcript = el("ul", { id: "transcript" });
  for (const event of trial.transcript) {
    if (!event.text) continue;
    const who = event.speaker === "human" ? "you" : event.speaker;
    transcript.append(el("li", { class: event.speaker, text: `${who}: ${event.text}` }));
  }
  const right = el("div", {}, transcript);
  if (trial.waiting_for_experimenter) {
    right.append(el("p", { id: "waiting", text: "The robot is waiting for the experimenter to approve its next action…" }));
  }
  if (trial.phase === "your_turn") {
    const form = el("form", { id: "say-form" });
    const line = el("input", { id: "line", type: "text", maxlength: "500", autocomplete: "off", placeholder: "Type what you would say to the robot" });
    const say = el("button", { id: "say", type: "submit", text: "Say" });
    const silent = el("button", { id: "silent", type: "button", text: "Stay silent" });
    form.append(line, say, silent);
    form.addEventListener("submit", (e) => { e.preventDefault(); act("/say", { text: line.value }); });
    silent.addEventListener("click", () => act("/say", { text: "" }));
    right.append(form);
    setTimeout(() => line.focus(), 0);
  } else if (trial.finished) {
    right.append(el("p", { id: "ended", text: "This trial has ended." }));
    schedule(500);
  } else {
    right.append(el("p", { id: "robot-turn", text: "The robot is working…" }));
    schedule(800);
  }
  transcript.scrollTop = transcript.scrollHeight;
  app.append(el("div", { class: "trial" }, left, right));
}

function renderQuestionnaire(state) {
  app.append(el("h1", { text: `About trial ${state.position}` }));
  app.append(el("p", { text: "How much do you agree with each statement about the robot you just worked with? (1 = the left label, 5 = the right label)" }));
  const form = el("form", { id: "questionnaire" });
  for (const item of state.questionnaire) {
    const scale = el("div", { class: "scale" });
    scale.append(el("span", { text: `${item.low} ` }));
    for (let v = 1; v <= 5; v++) {
      const id = `${item.id}-${v}`;
      scale.append(el("input", { type: "radio", name: item.id, value: String(v), id }));
      scale.append(el("label", { for: id, text: String(v) }));
    }
    scale.append(el("span", { text: ` ${item.high}` }));
    form.append(el("fieldset", { class: "item" }, el("legend", { text: item.text }), scale));
  }
  const submit = el("button", { id: "submit-answers", type: "submit", text: "Submit" });
  form.append(submit);
  form.addEventListener("submit", (e) => {
    e.preventDefault();
    const answers = {};
    for (const item of state.questionnaire) {
      const chosen = form.querySelector(`input[name="${item.id}"]:checked`);
      if (!chosen) { showError("Please answer every statement."); return; }
      answers[item.id] = Number(chosen.value);
    }
    act("/answers", { position: state.position, answers });
  });
  app.append(form);
}

refresh();
