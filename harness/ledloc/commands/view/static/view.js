// ledloc view: the page. Plain JavaScript and SVG; everything comes from the server's websocket
// (messages: ledloc/commands/view/session.py), every change goes back as one JSON request
// (ledloc/commands/view/messages.py). Coordinates: LED pitches, x along the columns, y along the
// rows, headings in degrees counter-clockwise from +x; row 0 is drawn at the bottom.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const MARGIN = 2; // pitches drawn around the floor (the robot may stand at its edge)
const $ = (id) => document.getElementById(id);

const view = {
  socket: null, hello: null, state: null, lastFix: null, pose: null, dragging: null,
  leds: [], ldrs: [], adc: [],
  // frames rendered, and those rendered while a fix ran (first/last wall times): updates/s
  stats: { frames: 0, running: 0, runFirst: null, runLast: null, errors: 0, lastError: null },
};
window.ledlocView = view;

function el(name, attrs, parent) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function send(message) {
  if (view.socket && view.socket.readyState === WebSocket.OPEN) view.socket.send(JSON.stringify(message));
}

function fmt(v, digits) { return v === null || v === undefined ? "-" : Number(v).toFixed(digits); }

// A brightness 0..1 as a colour from a dark LED to a lit white one.
function glow(b) {
  const mix = (a, c) => Math.round(a + (c - a) * b);
  return `rgb(${mix(27, 255)},${mix(31, 246)},${mix(36, 200)})`;
}

function ring(pose, heading) {
  const b = view.hello.board;
  const out = [];
  for (let k = 0; k < b.sensors; k++) {
    const a = (b.sensor0_angle_deg + k * 360 / b.sensors + heading) * Math.PI / 180;
    out.push([pose.x + b.sensor_radius * Math.cos(a), pose.y + b.sensor_radius * Math.sin(a)]);
  }
  return out;
}

// --- the floor ---------------------------------------------------------------------------------
function buildFloor() {
  const b = view.hello.board;
  const svg = $("floor");
  svg.setAttribute("viewBox", `${-0.5 - MARGIN} ${-0.5 - MARGIN} ${b.cols + 2 * MARGIN} ${b.rows + 2 * MARGIN}`);
  $("world").setAttribute("transform", `translate(0, ${b.rows - 1}) scale(1, -1)`);
  const leds = $("leds");
  leds.replaceChildren();
  view.leds = [];
  el("rect", { x: -0.5, y: -0.5, width: b.cols, height: b.rows, fill: "#15191f" }, leds);
  for (let r = 0; r < b.rows; r++) {
    for (let c = 0; c < b.cols; c++) {
      view.leds.push(el("circle", { cx: c, cy: r, r: 0.32, class: "led", fill: glow(0) }, leds));
    }
  }
  $("robot-body").setAttribute("r", b.robot_radius);
  $("estimate-body").setAttribute("r", b.robot_radius);
  const ldrs = $("ldrs");
  ldrs.replaceChildren();
  view.ldrs = [];
  for (let k = 0; k < b.sensors; k++) view.ldrs.push(el("circle", { r: 0.25, class: "ldr" }, ldrs));
}

function showFrame(msg) {
  view.lastFrame = msg;
  const hex = msg.leds;
  for (let i = 0; i < view.leds.length; i++) {
    view.leds[i].setAttribute("fill", glow(parseInt(hex.substr(2 * i, 2), 16) / 255));
  }
  view.adc = msg.adc || [];
  drawLdrLevels();
  $("sim-time").textContent = msg.t === null ? "-" : msg.t.toFixed(3);
  const now = performance.now();
  view.stats.frames += 1;
  if (view.state && view.state.running) {
    view.stats.running += 1;
    if (view.stats.runFirst === null) view.stats.runFirst = now;
    view.stats.runLast = now;
  }
}

// --- the robot ---------------------------------------------------------------------------------
function drawRobot() {
  const robot = $("robot");
  if (!view.pose) { robot.classList.add("hidden"); return; }
  robot.classList.remove("hidden");
  const b = view.hello.board, p = view.pose;
  $("robot-body").setAttribute("cx", p.x);
  $("robot-body").setAttribute("cy", p.y);
  const a = p.heading * Math.PI / 180;
  const line = $("robot-heading");
  line.setAttribute("x1", p.x); line.setAttribute("y1", p.y);
  line.setAttribute("x2", p.x + b.robot_radius * Math.cos(a));
  line.setAttribute("y2", p.y + b.robot_radius * Math.sin(a));
  const handle = $("heading-handle");
  handle.setAttribute("cx", p.x + 1.25 * b.robot_radius * Math.cos(a));
  handle.setAttribute("cy", p.y + 1.25 * b.robot_radius * Math.sin(a));
  ring(p, p.heading).forEach(([x, y], k) => {
    view.ldrs[k].setAttribute("cx", x);
    view.ldrs[k].setAttribute("cy", y);
  });
}

// An LDR's fill: the light its ADC level means (the divider's direction from the board file).
function drawLdrLevels() {
  const b = view.hello.board;
  view.adc.forEach((level, k) => {
    const light = b.divider === "ldr-to-gnd" ? 1 - level / b.adc_max : level / b.adc_max;
    const node = view.ldrs[k];
    node.classList.remove("lit", "dark");
    node.setAttribute("fill", glow(Math.max(0, Math.min(1, light))));
    node.setAttribute("data-adc", level);
  });
}

// An LDR's ring: its detection in the last fix; a finding marks it faulty.
function drawDecisions(fix) {
  const faulty = new Set((fix ? fix.report.findings : []).map((f) => f.ldr));
  view.ldrs.forEach((node, k) => {
    node.classList.remove("found", "multiple", "ambiguous", "none", "faulty");
    const s = fix && fix.report.sensors.find((x) => x.ldr === k);
    if (s) node.classList.add(s.status);
    if (faulty.has(k)) node.classList.add("faulty");
  });
}

function drawEstimate(fix) {
  const group = $("estimate");
  const est = fix && fix.report.estimate;
  const marks = $("estimate-ldrs");
  marks.replaceChildren();
  if (!est) { group.classList.add("hidden"); return; }
  group.classList.remove("hidden");
  const b = view.hello.board;
  $("estimate-body").setAttribute("cx", est.x);
  $("estimate-body").setAttribute("cy", est.y);
  const line = $("estimate-heading");
  const h = est.heading === null ? 0 : est.heading;
  line.setAttribute("x1", est.x); line.setAttribute("y1", est.y);
  line.setAttribute("x2", est.x + b.robot_radius * Math.cos(h * Math.PI / 180));
  line.setAttribute("y2", est.y + b.robot_radius * Math.sin(h * Math.PI / 180));
  for (const row of fix.ldrs) {
    if (!row.estimated) continue;
    const [x, y] = row.estimated;
    el("rect", { x: x - 0.12, y: y - 0.12, width: 0.24, height: 0.24, class: "est-ldr" }, marks);
    if (row.actual) el("line", { x1: row.actual[0], y1: row.actual[1], x2: x, y2: y, class: "err-line" }, marks);
  }
}

// --- dragging: the body moves the robot, the handle turns it -----------------------------------
function worldPoint(evt) {
  const pt = $("floor").createSVGPoint();
  pt.x = evt.clientX; pt.y = evt.clientY;
  return pt.matrixTransform($("world").getScreenCTM().inverse());
}

function startDrag(kind, evt) {
  if (!view.hello || view.hello.mode !== "emulated" || !view.pose) return;
  evt.preventDefault();
  const p = worldPoint(evt);
  view.dragging = { kind, dx: view.pose.x - p.x, dy: view.pose.y - p.y };
  $("floor").setPointerCapture(evt.pointerId);
}

function moveDrag(evt) {
  if (!view.dragging) return;
  const b = view.hello.board, p = worldPoint(evt);
  const clamp = (v, hi) => Math.max(-0.5, Math.min(hi - 0.5, v));
  if (view.dragging.kind === "move") {
    view.pose = { ...view.pose, x: clamp(p.x + view.dragging.dx, b.cols), y: clamp(p.y + view.dragging.dy, b.rows) };
  } else {
    const h = Math.atan2(p.y - view.pose.y, p.x - view.pose.x) * 180 / Math.PI;
    view.pose = { ...view.pose, heading: Math.round(h * 100) / 100 };
  }
  drawRobot();
}

function endDrag() {
  if (!view.dragging) return;
  view.dragging = null;
  const r = (v) => Math.round(v * 1000) / 1000;
  send({ type: "pose", x: r(view.pose.x), y: r(view.pose.y), heading: view.pose.heading });
}

// --- results -----------------------------------------------------------------------------------
function showFix(fix) {
  view.lastFix = fix;
  const r = fix.report;
  $("fix-number").textContent = fix.n;
  $("fix-status").textContent = r.status === "ok" ? "ok" : `${r.status} (${r.terminal})`;
  $("true-x").textContent = r.true ? fmt(r.true.x, 3) : "unknown";
  $("true-y").textContent = r.true ? fmt(r.true.y, 3) : "-";
  $("true-h").textContent = r.true ? fmt(r.true.heading, 2) : "-";
  $("est-x").textContent = r.estimate ? fmt(r.estimate.x, 3) : "-";
  $("est-y").textContent = r.estimate ? fmt(r.estimate.y, 3) : "-";
  $("est-h").textContent = r.estimate ? fmt(r.estimate.heading, 2) : "-";
  $("err-pos").textContent = r.error_mm === null ? "-" : `${fmt(r.error_mm, 2)} mm (${fmt(r.error_pitch, 3)} pitch)`;
  $("err-h").textContent = fmt(r.heading_error_deg, 2);
  $("fix-facts").textContent = `${r.strategy} search, ${r.estimator} · frames ${r.frames ?? "-"} · ` +
    `scan ${fmt(r.scan_ms, 1)} ms · retries ${r.retries ?? "-"} · reference ${r.reference ?? "not checked"}`;
  const body = $("ldr-table").tBodies[0];
  body.replaceChildren();
  for (const row of fix.ldrs) {
    const s = r.sensors.find((x) => x.ldr === row.ldr);
    const tr = body.insertRow();
    const xy = (p) => (p ? `${fmt(p[0], 3)}, ${fmt(p[1], 3)}` : "-");
    [row.ldr, xy(row.actual), xy(row.estimated), fmt(row.error_mm, 2), s ? s.status : "-"]
      .forEach((v) => { tr.insertCell().textContent = v; });
  }
  const findings = $("findings");
  findings.replaceChildren();
  for (const f of r.findings) {
    const div = document.createElement("div");
    div.className = "finding";
    const where = f.led ? `LED ${f.led[0]},${f.led[1]}` : f.point ? `${fmt(f.point[0], 3)}, ${fmt(f.point[1], 3)}` : "-";
    div.textContent = `LDR ${f.ldr}: ${f.kind} at ${where}`;
    findings.appendChild(div);
  }
  const frames = $("trace-frames");
  frames.replaceChildren();
  fix.trace.forEach((frame, i) => {
    const button = document.createElement("button");
    button.textContent = frame.n;
    button.title = `frame ${frame.n}: ${frame.leds.length} LEDs, LDRs lit ${frame.bits.toString(16)}`;
    button.onclick = () => showTraceFrame(i, button);
    frames.appendChild(button);
  });
  if (!fix.trace.length) frames.textContent = r.fault_plan ? "not traced under a fault plan" : "-";
  $("trace-marks").replaceChildren();
  drawEstimate(fix);
  drawDecisions(fix);
}

// One traced frame of the last fix: its LEDs outlined, each LDR filled by its decision.
function showTraceFrame(i, button) {
  const frame = view.lastFix.trace[i];
  const b = view.hello.board;
  const marks = $("trace-marks");
  marks.replaceChildren();
  for (const led of frame.leds) {
    el("circle", { cx: led % b.cols, cy: Math.floor(led / b.cols), r: 0.42, class: "trace-led" }, marks);
  }
  view.ldrs.forEach((node, k) => {
    node.classList.remove("lit", "dark");
    node.classList.add((frame.bits >> k) & 1 ? "lit" : "dark");
    node.removeAttribute("fill");
  });
  for (const other of $("trace-frames").children) other.classList.remove("selected");
  button.classList.add("selected");
}

function showHistory(fixes) {
  const body = $("history").tBodies[0];
  body.replaceChildren();
  for (const f of [...fixes].reverse()) {
    const tr = body.insertRow();
    const pose = (p) => (p ? `${fmt(p.x, 3)}, ${fmt(p.y, 3)}, ${fmt(p.heading, 1)}` : "-");
    const faults = [...f.faults, ...f.findings.map((k) => `→ ${k}`)].join(" ");
    [f.n, f.status, pose(f.true), pose(f.estimate), fmt(f.error_mm, 2), f.frames ?? "-", fmt(f.scan_ms, 1),
      `${f.strategy}/${f.estimator}`, faults || "-"].forEach((v) => { tr.insertCell().textContent = v; });
  }
}

// --- controls ----------------------------------------------------------------------------------
function options(select, values, labels) {
  select.replaceChildren();
  values.forEach((v, i) => {
    const o = document.createElement("option");
    o.value = v === null ? "" : v;
    o.textContent = labels ? labels[i] : v;
    select.appendChild(o);
  });
}

function buildControls() {
  const h = view.hello;
  options($("strategy"), h.strategies);
  options($("estimator"), [null, ...h.estimators], ["default", ...h.estimators]);
  options($("rate"), h.rates, h.rates.map((r) => (r === null ? "max" : `${r}×`)));
  const list = $("fault-list");
  list.replaceChildren();
  for (const [kind, params] of Object.entries(h.fault_toggles)) {
    const label = document.createElement("label");
    const box = document.createElement("input");
    box.type = "checkbox";
    box.dataset.kind = kind;
    box.onchange = sendFaults;
    const detail = Object.entries(params).map(([k, v]) => `${k}=${v}`).join(" ");
    label.append(box, ` ${kind} `);
    const small = document.createElement("small");
    small.textContent = detail;
    label.appendChild(small);
    list.appendChild(label);
  }
  const emulated = h.mode === "emulated";
  for (const id of ["ambient", "height", "noise", "apply-env"]) $(id).disabled = !emulated;
  for (const box of list.querySelectorAll("input")) box.disabled = !emulated;
  $("hint").textContent = emulated ? "Drag the robot to move it, the round handle to turn it."
    : `A real scanner (${h.scanner}): its fixes only, the true pose is unknown.`;
}

function sendFaults() {
  const kinds = [...$("fault-list").querySelectorAll("input:checked")].map((b) => b.dataset.kind);
  send({ type: "faults", kinds });
}

function showState(state) {
  view.state = state;
  if (!view.dragging) view.pose = state.pose;
  drawRobot();
  $("strategy").value = state.strategy;
  $("estimator").value = state.estimator === null ? "" : state.estimator;
  $("rate").value = state.rate === null ? "" : String(state.rate);
  const env = state.environment;
  for (const [id, key] of [["ambient", "ambient_lux"], ["height", "height_mm"], ["noise", "noise_mv"]]) {
    if (document.activeElement !== $(id)) $(id).value = env[key];
  }
  for (const box of $("fault-list").querySelectorAll("input")) box.checked = state.faults.includes(box.dataset.kind);
  $("run-fix").disabled = state.running;
  $("pause").textContent = state.paused ? "Resume" : "Pause";
  $("status").textContent = state.running ? (state.paused ? "fix paused" : "fix running") : "idle";
  $("status").dataset.running = state.running;
}

function showError(msg) {
  view.stats.errors += 1;
  view.stats.lastError = msg.message;
  const box = $("errors");
  const div = document.createElement("div");
  div.textContent = msg.message;
  box.prepend(div);
  while (box.children.length > 5) box.lastChild.remove();
}

function wire() {
  $("run-fix").onclick = () => send({ type: "fix" });
  $("strategy").onchange = $("estimator").onchange = () =>
    send({ type: "settings", strategy: $("strategy").value, estimator: $("estimator").value || null });
  $("apply-env").onclick = () => send({ type: "environment", ambient_lux: Number($("ambient").value),
    height_mm: Number($("height").value), noise_mv: Number($("noise").value) });
  $("rate").onchange = () => send({ type: "rate", rate: $("rate").value === "" ? null : Number($("rate").value) });
  $("pause").onclick = () => send({ type: "pause", paused: !(view.state && view.state.paused) });
  $("step").onclick = () => send({ type: "step" });
  $("robot-body").addEventListener("pointerdown", (e) => startDrag("move", e));
  $("heading-handle").addEventListener("pointerdown", (e) => startDrag("turn", e));
  $("floor").addEventListener("pointermove", moveDrag);
  $("floor").addEventListener("pointerup", endDrag);
  $("floor").addEventListener("pointercancel", endDrag);
  setInterval(() => {
    const s = view.stats;
    const span = (s.runLast - s.runFirst) / 1000;
    $("ups").textContent = s.running > 1 && span > 0 ? ((s.running - 1) / span).toFixed(1) : "0";
  }, 500);
}

const handlers = {
  hello(msg) { view.hello = msg; $("scanner").textContent = msg.scanner; buildFloor(); buildControls(); },
  state: showState,
  frame: showFrame,
  fix: showFix,
  history(msg) { showHistory(msg.fixes); },
  error: showError,
};

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const socket = new WebSocket(`${scheme}://${location.host}/ws`);
  view.socket = socket;
  socket.onopen = () => { $("connection").textContent = "live"; $("connection").className = "good"; };
  socket.onmessage = (evt) => {
    const msg = JSON.parse(evt.data);
    if (msg.type === "state" && msg.running && !(view.state && view.state.running)) {
      // a fix starts: count its frames afresh, and the floor is live again (no traced frame shown)
      Object.assign(view.stats, { running: 0, runFirst: null, runLast: null });
      $("trace-marks").replaceChildren();
      for (const button of $("trace-frames").children) button.classList.remove("selected");
    }
    const handler = handlers[msg.type];
    if (handler) handler(msg);
  };
  socket.onclose = () => {
    $("connection").textContent = "offline"; $("connection").className = "bad";
    setTimeout(connect, 1000);
  };
}

wire();
connect();
