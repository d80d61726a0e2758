// The experimenter's page: sign in with the secret, then the live participants and the gate.
"use strict";

const errorBox = document.getElementById("error");
const panel = document.getElementById("panel");
let secret = sessionStorage.getItem("micobot-study-secret") || "";
let timer = null;

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (key === "text") node.textContent = value;
    else node.setAttribute(key, value);
  }
  for (const child of children) node.append(child);
  return node;
}

async function call(path, body) {
  const options = { headers: { Authorization: `Bearer ${secret}` } };
  if (body !== undefined) {
    options.method = "POST";
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(`/api/experimenter${path}`, options);
  const data = await response.json().catch(() => ({}));
  if (!response.ok) throw new Error(data.detail || `HTTP ${response.status}`);
  return data;
}

// What each list last showed: a list is rebuilt only when what it shows changes, so that a
// button or link is not swapped for a copy of itself under the pointer at every poll (a
// click landing on the old one would be lost).
const shown = { gates: null, participants: null };

function changed(name, value) {
  const key = JSON.stringify(value);
  if (shown[name] === key) return false;
  shown[name] = key;
  return true;
}

function show(overview) {
  errorBox.hidden = true;
  panel.hidden = false;
  if (changed("gates", overview.gates)) showGates(overview.gates);
  if (changed("participants", overview.participants)) showParticipants(overview.participants);
}

function showGates(waiting) {
  const gates = document.getElementById("gates");
  gates.replaceChildren();
  if (!waiting.length) gates.append(el("li", { class: "hint", text: "Nothing is waiting." }));
  for (const gate of waiting) {
    const approve = el("button", { class: "approve", type: "button", "data-trial": String(gate.trial), text: "Approve" });
    const block = el("button", { class: "block", type: "button", "data-trial": String(gate.trial), text: "Block" });
    approve.addEventListener("click", () => decide(gate.trial, true));
    block.addEventListener("click", () => decide(gate.trial, false));
    gates.append(el("li", { class: "gate" }, `trial ${gate.trial}, step ${gate.step}: ${gate.primitive} `, approve, block));
  }
}

function showParticipants(participants) {
  const body = document.getElementById("participants");
  body.replaceChildren();
  for (const p of participants) {
    const trials = p.trials.map((t) => `${t.position}:${t.condition} ${t.status}` +
      (t.steps_total ? ` ${t.steps_completed}/${t.steps_total}${t.success ? " ✓" : ""}` : "") +
      (t.fell_back ? " (the model failed: ran offline)" : "")).join("; ");
    body.append(el("tr", { "data-number": String(p.number) },
      el("td", { text: String(p.number) }),
      el("td", {}, el("a", { href: `/p/${p.code}`, text: p.code })),
      el("td", { text: p.task }),
      el("td", { text: p.order.join(" → ") }),
      el("td", { class: "stage", text: `${p.stage} ${p.position}` }),
      el("td", { class: "status", text: p.status + (p.simulated ? " (simulated)" : "") }),
      el("td", { text: trials })));
  }
}

async function poll() {
  clearTimeout(timer);
  try {
    show(await call("/overview"));
    timer = setTimeout(poll, 1000);
  } catch (err) {
    errorBox.textContent = err.message;
    errorBox.hidden = false;
    if (secret) timer = setTimeout(poll, 3000);
  }
}

async function decide(trial, allow) {
  try { show(await call("/gate", { trial, allow })); } catch (err) {
    errorBox.textContent = err.message; errorBox.hidden = false;
  }
}

document.getElementById("signin-form").addEventListener("submit", (e) => {
  e.preventDefault();
  secret = document.getElementById("secret").value;
  sessionStorage.setItem("micobot-study-secret", secret);
  poll();
});

document.getElementById("enroll").addEventListener("click", async () => {
  try {
    const p = await call("/participants", {});
    const link = `${location.origin}${p.link}`;
    const out = document.getElementById("new-link");
    out.replaceChildren(`participant ${p.number}: `, el("a", { id: "participant-link", href: link, text: link }));
    poll();
  } catch (err) { errorBox.textContent = err.message; errorBox.hidden = false; }
});

if (secret) poll();
