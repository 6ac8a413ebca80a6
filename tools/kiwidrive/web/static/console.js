// The kiwidrive console page: telemetry batches from /ws into plots, commands back.
// window.kiwi exposes the plotted data (kiwi.series) and the link state for tests.
"use strict";

const KEEP_POINTS = 1500;  // per series: about 15 s of 10 ms telemetry
const TWIST_RESEND_MS = 100;  // the server stops a moving twist not refreshed within 1 s

const kiwi = window.kiwi = {
  series: {t: [], est_xi: [], est_eta: [], est_omega: [], cmd_xi: [], cmd_eta: [], cmd_omega: [],
           wheel_t: [], w1: [], w2: [], w3: [], current_t: [], i1: [], i2: [], i3: [],
           voltage_t: [], u1: [], u2: [], u3: [], x: [], y: []},
  status: null, holdsLock: false, client: null, batches: 0, frames: 0, lastSequence: -1, sequenceGaps: 0,
  replies: [], params: {},
};
const $ = (id) => document.getElementById(id);
let t0 = null;
let ws = null;
let nextId = 1;
const pending = new Map();
let recording = null;

function push(name, value) {
  const a = kiwi.series[name];
  a.push(value);
  if (a.length > KEEP_POINTS) a.shift();
}

function send(cmd, args = {}) {
  const id = nextId++;
  ws.send(JSON.stringify({id, cmd, args}));
  return new Promise((resolve, reject) => pending.set(id, {resolve, reject}));
}

function showMessage(text, error) {
  $("message").textContent = text;
  $("message").className = error ? "error" : "";
}

async function command(cmd, args) {
  try {
    const result = await send(cmd, args);
    if (cmd !== "twist") showMessage(`${cmd}: done`, false);
    return result;
  } catch (error) {
    showMessage(`${cmd}: ${error.message}`, true);
    throw error;
  }
}

// --- plots
function makePlot(id, title, labels, colors, dashes = []) {
  const el = $(id);
  const series = [{}].concat(labels.map((label, i) => ({label, stroke: colors[i], dash: dashes[i]})));
  return new uPlot({title, width: el.clientWidth || 480, height: 210, series, legend: {live: false},
                    scales: {x: {time: false}}, axes: [{label: "s"}, {}]},
                   [[], ...labels.map(() => [])], el);
}
const plots = {
  twist: makePlot("plot-twist", "twist: commanded (dashed) vs estimated",
                  ["ξ est m/s", "η est m/s", "ω est rad/s", "ξ cmd", "η cmd", "ω cmd"],
                  ["#1f77b4", "#2ca02c", "#d62728", "#1f77b4", "#2ca02c", "#d62728"],
                  [undefined, undefined, undefined, [6, 4], [6, 4], [6, 4]]),
  wheels: makePlot("plot-wheels", "wheel speeds rad/s", ["ω1", "ω2", "ω3"], ["#1f77b4", "#2ca02c", "#d62728"]),
  currents: makePlot("plot-currents", "motor currents A", ["i1", "i2", "i3"], ["#1f77b4", "#2ca02c", "#d62728"]),
  voltages: makePlot("plot-voltages", "motor voltages V", ["u1", "u2", "u3"], ["#1f77b4", "#2ca02c", "#d62728"]),
};
function redraw() {
  const s = kiwi.series;
  plots.twist.setData([s.t, s.est_xi, s.est_eta, s.est_omega, s.cmd_xi, s.cmd_eta, s.cmd_omega]);
  plots.wheels.setData([s.wheel_t, s.w1, s.w2, s.w3]);
  plots.currents.setData([s.current_t, s.i1, s.i2, s.i3]);
  plots.voltages.setData([s.voltage_t, s.u1, s.u2, s.u3]);
  drawPath();
}
function drawPath() {
  const c = $("path"), g = c.getContext("2d"), xs = kiwi.series.x, ys = kiwi.series.y;
  g.clearRect(0, 0, c.width, c.height);
  const span = Math.max(0.5, ...xs.map(Math.abs), ...ys.map(Math.abs)) * 1.1;
  const px = (x) => c.width / 2 + x / span * c.width / 2, py = (y) => c.height / 2 - y / span * c.height / 2;
  g.strokeStyle = "#ddd";
  g.beginPath(); g.moveTo(0, c.height / 2); g.lineTo(c.width, c.height / 2);
  g.moveTo(c.width / 2, 0); g.lineTo(c.width / 2, c.height); g.stroke();
  g.strokeStyle = "#1f77b4";
  g.beginPath();
  xs.forEach((x, i) => (i ? g.lineTo(px(x), py(ys[i])) : g.moveTo(px(x), py(ys[i]))));
  g.stroke();
  g.fillStyle = "#666";
  g.fillText(`±${span.toFixed(2)} m`, 4, 12);
}
let redrawQueued = false;
function queueRedraw() {
  if (!redrawQueued) {
    redrawQueued = true;
    requestAnimationFrame(() => { redrawQueued = false; redraw(); });
  }
}

// --- telemetry
function onBatch(batch) {
  kiwi.batches++;
  kiwi.status = batch.status;
  kiwi.holdsLock = batch.you_hold_lock;
  kiwi.droppedBatches = batch.dropped_batches;
  const commanded = batch.status.commanded;
  const cmd = commanded && commanded.message === "TwistCommand" ? commanded.values : null;
  for (const [sequence, timestamp, name, v] of batch.frames) {
    if (kiwi.lastSequence >= 0 && sequence !== kiwi.lastSequence + 1) kiwi.sequenceGaps++;
    kiwi.lastSequence = sequence;
    kiwi.frames++;
    if (t0 === null) t0 = timestamp;
    const t = timestamp - t0;
    if (recording) recording.push([timestamp, name, v]);
    if (name === "EstimatedTwist") {
      push("t", t); push("est_xi", v.xi_dot_m_s); push("est_eta", v.eta_dot_m_s); push("est_omega", v.omega_rad_s);
      push("cmd_xi", cmd ? cmd.xi_dot_m_s : 0); push("cmd_eta", cmd ? cmd.eta_dot_m_s : 0);
      push("cmd_omega", cmd ? cmd.omega_rad_s : 0);
    } else if (name === "WheelSpeeds") {
      push("wheel_t", t); push("w1", v.wheel_speed_1_rad_s); push("w2", v.wheel_speed_2_rad_s);
      push("w3", v.wheel_speed_3_rad_s);
    } else if (name === "MotorCurrents") {
      push("current_t", t); push("i1", v.motor_current_1_a); push("i2", v.motor_current_2_a);
      push("i3", v.motor_current_3_a);
    } else if (name === "MotorVoltages") {
      push("voltage_t", t); push("u1", v.motor_voltage_1_v); push("u2", v.motor_voltage_2_v);
      push("u3", v.motor_voltage_3_v);
    } else if (name === "OdometryPose") {
      push("x", v.x_m); push("y", v.y_m);
    }
  }
  showStatus(batch);
  queueRedraw();
}

function showStatus(batch) {
  const s = batch.status;
  $("state").textContent = s.state || "no heartbeat";
  $("mode").textContent = s.mode || "—";
  $("faults").textContent = s.faults.length ? s.faults.join(", ") : "none";
  $("faults").className = s.faults.length ? "latched" : "";
  $("lock").textContent = kiwi.holdsLock ? "release control" : "take control";
  $("lock-state").textContent = kiwi.holdsLock ? "you control this drive"
    : s.locked ? "another page controls the drive (watching)" : "watching";
  for (const b of document.querySelectorAll("#buttons button")) b.disabled = !kiwi.holdsLock;
  const rows = [["bus load", `${(100 * s.bus_load).toFixed(1)} %`], ["frames received", s.frames_received],
                ["undecodable", s.frames_undecodable], ["pages", s.clients],
                ["batches dropped (this page)", batch.dropped_batches]];
  for (const [k, v] of Object.entries(s.counters)) rows.push([k, v]);
  $("counters").innerHTML = rows.map(([k, v]) => `<tr><td>${k}</td><td>${v}</td></tr>`).join("");
}

// --- parameters
function renderParameters(parameters) {
  $("params").querySelector("tbody").innerHTML = parameters.map((p) =>
    `<tr data-name="${p.name}"><td title="${p.comment}">${p.name}</td>` +
    `<td><input type="number" step="${p.integer ? 1 : "any"}" min="${p.min}" max="${p.max}"></td>` +
    `<td>${p.unit}</td><td>${p.min} … ${p.max}</td><td>${p.default}</td>` +
    `<td><button class="write">write</button></td></tr>`).join("");
  for (const row of $("params").querySelectorAll("tbody tr")) {
    row.querySelector(".write").onclick = async () => {
      const value = Number(row.querySelector("input").value);
      const written = await command("param_write", {name: row.dataset.name, value});
      kiwi.params[row.dataset.name] = written;
      row.querySelector("input").value = written;
    };
  }
}
async function readParameters() {
  const parameters = await command("params");
  for (const p of parameters) {
    kiwi.params[p.name] = p.value;
    const row = $("params").querySelector(`tr[data-name="${p.name}"]`);
    if (row) row.querySelector("input").value = p.value;
  }
}

// --- twist: joystick and keyboard
const stick = {xi: 0, eta: 0, held: false};
const keys = new Set();
let lastSent = null;
function currentTwist() {
  const max = Number($("max-speed").value) || 0.3;
  let xi = stick.xi, eta = stick.eta, omega = Number($("omega").value);
  if (keys.size) {
    xi = (keys.has("w") ? 1 : 0) - (keys.has("s") ? 1 : 0);
    eta = (keys.has("a") ? 1 : 0) - (keys.has("d") ? 1 : 0);
    omega = (keys.has("q") ? 1 : 0) - (keys.has("e") ? 1 : 0);
  }
  return {xi_dot_m_s: +(xi * max).toFixed(3), eta_dot_m_s: +(eta * max).toFixed(3), omega_rad_s: +omega.toFixed(3)};
}
function sendTwist(force) {
  if (!ws || ws.readyState !== WebSocket.OPEN || !kiwi.holdsLock) return;
  const twist = currentTwist();
  const moving = twist.xi_dot_m_s || twist.eta_dot_m_s || twist.omega_rad_s;
  const key = JSON.stringify(twist);
  if (moving || force || key !== lastSent) {
    lastSent = key;
    $("command").textContent = `cmd ξ ${twist.xi_dot_m_s} η ${twist.eta_dot_m_s} ω ${twist.omega_rad_s}`;
    command("twist", twist).catch(() => {});
  }
}
function stopTwist() {
  stick.xi = stick.eta = 0; stick.held = false; keys.clear(); $("omega").value = 0;
  drawStick();
  sendTwist(true);
}
setInterval(() => sendTwist(false), TWIST_RESEND_MS);
function drawStick() {
  const c = $("joystick"), g = c.getContext("2d"), r = c.width / 2;
  g.clearRect(0, 0, c.width, c.height);
  g.strokeStyle = "#999"; g.beginPath(); g.arc(r, r, r - 2, 0, 2 * Math.PI); g.stroke();
  g.fillStyle = stick.held ? "#1f77b4" : "#888";
  g.beginPath(); g.arc(r - stick.eta * (r - 20), r - stick.xi * (r - 20), 16, 0, 2 * Math.PI); g.fill();
}
function stickFrom(event) {
  const c = $("joystick"), box = c.getBoundingClientRect(), r = box.width / 2;
  // Screen up is +ξ (forward), screen left is +η (the robot's left).
  let xi = (r - (event.clientY - box.top)) / (r - 20), eta = (r - (event.clientX - box.left)) / (r - 20);
  const norm = Math.hypot(xi, eta);
  if (norm > 1) { xi /= norm; eta /= norm; }
  stick.xi = xi; stick.eta = eta;
  drawStick();
}
$("joystick").addEventListener("pointerdown", (e) => {
  $("joystick").setPointerCapture(e.pointerId); stick.held = true; stickFrom(e); sendTwist(true);
});
$("joystick").addEventListener("pointermove", (e) => { if (stick.held) stickFrom(e); });
$("joystick").addEventListener("pointerup", stopTwist);
$("joystick").addEventListener("pointercancel", stopTwist);
$("omega").addEventListener("change", () => sendTwist(true));
document.addEventListener("keydown", (e) => {
  const k = e.key.toLowerCase();
  if ("wasdqe".includes(k) && k.length === 1 && e.target.tagName !== "INPUT") { keys.add(k); sendTwist(true); }
});
document.addEventListener("keyup", (e) => {
  if (keys.delete(e.key.toLowerCase())) sendTwist(true);
});
window.addEventListener("blur", stopTwist);
document.addEventListener("visibilitychange", () => { if (document.hidden) stopTwist(); });

// --- recording to CSV
$("record").onclick = () => {
  if (!recording) {
    recording = [];
    $("record").textContent = "stop and download CSV";
    $("record-state").textContent = "recording…";
    return;
  }
  const lines = ["timestamp_s,message,signal,value"];
  for (const [timestamp, name, values] of recording) {
    for (const [signal, value] of Object.entries(values)) lines.push(`${timestamp},${name},${signal},${value}`);
  }
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([lines.join("\n") + "\n"], {type: "text/csv"}));
  a.download = `kiwidrive-node${kiwi.nodeId}-${new Date().toISOString().replace(/[:.]/g, "-")}.csv`;
  a.click();
  $("record-state").textContent = `${recording.length} frames saved`;
  recording = null;
  $("record").textContent = "start recording";
};

// --- buttons and the link
for (const b of document.querySelectorAll("#buttons button")) {
  b.onclick = () => command(b.dataset.cmd, b.dataset.cmd === "enable" ? {mode: "twist"} : {}).catch(() => {});
}
$("lock").onclick = () => command(kiwi.holdsLock ? "unlock" : "lock").catch(() => {});
$("params-read").onclick = () => readParameters().catch(() => {});
$("params-save").onclick = () => command("param_save").catch(() => {});
$("params-restore").onclick = () => command("param_restore").then(readParameters).catch(() => {});

function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => { $("link").textContent = "connected"; };
  ws.onclose = () => { $("link").textContent = "disconnected: reload the page"; kiwi.holdsLock = false; };
  ws.onmessage = (event) => {
    const message = JSON.parse(event.data);
    if (message.type === "batch") onBatch(message);
    else if (message.type === "reply") {
      kiwi.replies.push(message);
      const p = pending.get(message.id);
      pending.delete(message.id);
      if (p) message.ok ? p.resolve(message.result) : p.reject(new Error(message.error));
    } else if (message.type === "hello") {
      kiwi.client = message.client;
      kiwi.nodeId = message.node_id;
      $("node").textContent = `node ${message.node_id}`;
      renderParameters(message.parameters);
      readParameters().catch(() => {});
    }
  };
}
drawStick();
connect();
