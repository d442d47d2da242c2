// The mi20 field view: draws each frame the server pushes over the WebSocket (metres on
// the wire, scaled here), and sends the operator's swaps, poses and re-identifications.
// Plain JavaScript, no build step. window.mi20 exposes what was drawn, for the tests.
"use strict";

const canvas = document.getElementById("field");
const ctx = canvas.getContext("2d");
const $ = (id) => document.getElementById(id);

const view = {
  field: null,      // the field message: shape, robot size, mode
  frame: null,      // the latest frame message
  drawn: [],        // what the last draw put where: {team, id, x, y, px, py}
  drawnFrame: null, // the frame number of the last draw
  drawnContacts: [],  // contact markers drawn: {x, y, px, py}
  drawnPoses: [],   // MP and MC outlines drawn: {id, kind, x, y}
  drawnPossession: null,  // the ring drawn around the robot holding the ball
  drawnKick: null,  // the kick path drawn: {t, path, stop, px, py, robot}
  answers: [],      // the server's answers, in order
  received: 0,      // frames received since the page loaded
  selected: null,   // the own robot clicked first, waiting for the second
  sliding: false,   // the operator holds the log's slider
  drag: null,       // {id, theta, from: [px, py], at: [x, y] | null}
  scale: 1, ox: 0, oy: 0,
  socket: null,
  readOnly: null,   // why this page may not steer (no token), or null
};
window.mi20 = view;

const MARGIN = 0.08; // m around the field and its goals
const DRAG_START = 5; // px a press moves before it is a drag, not a click

function layout() {
  const f = view.field;
  const w = f.length + 2 * f.goal_depth + 2 * MARGIN;
  const h = f.width + 2 * MARGIN;
  view.scale = Math.min(canvas.width / w, canvas.height / h);
  view.ox = canvas.width / 2;
  view.oy = canvas.height / 2;
}

function toPixel(x, y) { return [view.ox + x * view.scale, view.oy - y * view.scale]; }
function toField(px, py) { return [(px - view.ox) / view.scale, (view.oy - py) / view.scale]; }
view.toPixel = toPixel;
view.toField = toField;

// -- drawing ------------------------------------------------------------------------------

function drawField() {
  const f = view.field;
  ctx.fillStyle = "#2e6b34";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.beginPath();
  f.boundary.forEach(([x, y], k) => {
    const [px, py] = toPixel(x, y);
    if (k === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  ctx.closePath();
  ctx.fillStyle = "#1f5a27";
  ctx.fill();
  ctx.strokeStyle = "#f4f4f4";
  ctx.lineWidth = 2;
  ctx.stroke();
  ctx.lineWidth = 1.5;
  ctx.beginPath(); // centre line and circle
  ctx.moveTo(...toPixel(0, -f.width / 2));
  ctx.lineTo(...toPixel(0, f.width / 2));
  ctx.moveTo(...toPixel(f.centre_radius, 0));
  ctx.arc(view.ox, view.oy, f.centre_radius * view.scale, 0, 2 * Math.PI);
  ctx.stroke();
  const [depth, width] = f.goal_area; // each goal area, in front of its goal
  for (const side of [-1, 1]) {
    const x0 = side * f.length / 2;
    const [ax, ay] = toPixel(Math.min(x0, x0 - side * depth), width / 2);
    ctx.strokeRect(ax, ay, depth * view.scale, width * view.scale);
  }
}

function box(x, y, theta, fill, stroke, lineWidth = 1.5, dash = []) {
  const r = view.field.robot;
  const [px, py] = toPixel(x, y);
  ctx.save();
  ctx.translate(px, py);
  ctx.rotate(-theta);
  ctx.setLineDash(dash);
  const w = 2 * r.half_length * view.scale, h = 2 * r.half_width * view.scale;
  if (fill) { ctx.fillStyle = fill; ctx.fillRect(-w / 2, -h / 2, w, h); }
  if (stroke) {
    ctx.strokeStyle = stroke; ctx.lineWidth = lineWidth; ctx.strokeRect(-w / 2, -h / 2, w, h);
  }
  ctx.setLineDash([]);
  if (fill) { // the heading: a line from the centre to the front
    ctx.strokeStyle = "#102030"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(0, 0); ctx.lineTo(w / 2, 0); ctx.stroke();
  }
  ctx.restore();
  return [px, py];
}

function label(text, px, py, colour) {
  ctx.fillStyle = colour;
  ctx.font = "bold 12px system-ui, sans-serif";
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.fillText(text, px, py - view.field.robot.half_width * view.scale - 9);
}

function drawOwn(robot, doubted) {
  const colours = { seen: "#42a5f5", coasting: "rgba(66,165,245,0.45)", lost: "#8d8d8d" };
  const outline = robot.swapped ? "#ff1744" : view.selected === robot.id ? "#ffffff" : "#0d47a1";
  const [px, py] = box(robot.x, robot.y, robot.theta, colours[robot.visibility] || "#42a5f5",
                       outline, robot.swapped || view.selected === robot.id ? 3 : 1.5,
                       robot.visibility === "lost" ? [4, 3] : []);
  const doubt = doubted.has(robot.id); // all were lost and came back off the start rule
  label(doubt ? `${robot.id}?` : String(robot.id), px, py,
        robot.swapped ? "#ff8a80" : doubt ? "#ffd54f" : "#e3f2fd");
  view.drawn.push({ team: "own", id: robot.id, x: robot.x, y: robot.y, px, py,
                    visibility: robot.visibility, doubt });
}

function drawOpponent(robot) {
  const [px, py] = box(robot.x, robot.y, robot.theta,
                       robot.visibility === "seen" ? "#fdd835" : "rgba(253,216,53,0.45)",
                       "#8d6e00");
  view.drawn.push({ team: "opponent", id: robot.id, x: robot.x, y: robot.y, px, py,
                    visibility: robot.visibility });
}

// The ball by how it was seen: solid seen, a dashed ring occluded (hidden by a robot),
// faded coasting, a grey ring lost.
const BALL_LOOK = {
  seen: { fill: "#ff9800", stroke: null, dash: [] },
  occluded: { fill: "rgba(255,152,0,0.25)", stroke: "#ff9800", dash: [3, 2] },
  coasting: { fill: "rgba(255,152,0,0.5)", stroke: null, dash: [] },
  lost: { fill: null, stroke: "#9e9e9e", dash: [2, 2] },
};

function drawBall(ball) {
  const [px, py] = toPixel(ball.x, ball.y);
  const visibility = ball.visibility || (ball.seen ? "seen" : "coasting");
  const look = BALL_LOOK[visibility] || BALL_LOOK.seen;
  const radius = Math.max(4, 0.0214 * view.scale);
  ctx.beginPath(); ctx.arc(px, py, radius, 0, 2 * Math.PI);
  if (look.fill) { ctx.fillStyle = look.fill; ctx.fill(); }
  if (look.stroke) {
    ctx.setLineDash(look.dash); ctx.strokeStyle = look.stroke; ctx.lineWidth = 2;
    ctx.stroke(); ctx.setLineDash([]);
  }
  if (visibility !== "lost") {
    const [qx, qy] = toPixel(ball.x + 0.3 * ball.vx, ball.y + 0.3 * ball.vy); // 0.3 s ahead
    ctx.strokeStyle = "#ffcc80"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(qx, qy); ctx.stroke();
  }
  view.drawn.push({ team: "ball", id: 0, x: ball.x, y: ball.y, px, py, visibility });
}

// The robot holding the ball: a ring around it.
function drawPossession(holder) {
  const robot = view.drawn.find((r) => r.team === holder.team && r.id === holder.id);
  if (!robot) return;
  const r = view.field.robot;
  ctx.strokeStyle = "#ff9800"; ctx.lineWidth = 3;
  ctx.beginPath();
  ctx.arc(robot.px, robot.py, Math.hypot(r.half_length, r.half_width) * view.scale + 5, 0,
          2 * Math.PI);
  ctx.stroke();
  view.drawnPossession = { team: holder.team, id: holder.id, px: robot.px, py: robot.py };
}

// A kick just made: its predicted path (bounces and all) to where it stops, marked.
function drawKick(kick) {
  ctx.strokeStyle = "#ffeb3b"; ctx.lineWidth = 2; ctx.setLineDash([8, 4]);
  ctx.beginPath();
  kick.path.forEach(([x, y], k) => {
    const [px, py] = toPixel(x, y);
    if (k === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  ctx.stroke(); ctx.setLineDash([]);
  const [sx, sy] = toPixel(...kick.stop);
  ctx.beginPath(); ctx.arc(sx, sy, 6, 0, 2 * Math.PI); ctx.stroke();
  view.drawnKick = { t: kick.t, path: kick.path, stop: kick.stop, px: sx, py: sy,
                     robot: kick.robot };
}

function drawContactPoses(robot) {
  for (const [kind, colour, dash] of [["predicted", "#ffab40", [5, 3]],
                                      ["corrected", "#e040fb", []]]) {
    const [x, y, theta] = robot[kind];
    box(x, y, theta, null, colour, 2, dash);
    view.drawnPoses.push({ id: robot.id, kind, x, y });
  }
}

function draw() {
  if (!view.field) return;
  drawField();
  view.drawn = []; view.drawnContacts = []; view.drawnPoses = [];
  view.drawnPossession = null; view.drawnKick = null;
  const frame = view.frame;
  if (!frame) return;
  if (frame.truth && $("show-truth").checked) {
    for (const r of frame.truth.own.concat(frame.truth.opponents)) {
      box(r.x, r.y, r.theta, null, "rgba(255,255,255,0.85)", 1, [3, 3]);
    }
    const ball = frame.truth.ball;
    if (ball) { // the true ball, faintly: a dashed ring where the estimate's disc should be
      const [px, py] = toPixel(ball.x, ball.y);
      ctx.strokeStyle = "rgba(255,255,255,0.85)"; ctx.lineWidth = 1; ctx.setLineDash([2, 2]);
      ctx.beginPath(); ctx.arc(px, py, Math.max(4, 0.0214 * view.scale), 0, 2 * Math.PI);
      ctx.stroke(); ctx.setLineDash([]);
    }
  }
  frame.opponents.forEach(drawOpponent);
  const doubted = new Set(frame.in_doubt || []);
  frame.own.forEach((robot) => drawOwn(robot, doubted));
  if ($("show-contact").checked) {
    frame.own.filter((r) => r.collided).forEach(drawContactPoses);
  }
  for (const [x, y] of frame.contact_points) {
    const [px, py] = toPixel(x, y);
    ctx.strokeStyle = "#ff5252"; ctx.lineWidth = 2.5;
    ctx.beginPath();
    ctx.moveTo(px - 5, py - 5); ctx.lineTo(px + 5, py + 5);
    ctx.moveTo(px + 5, py - 5); ctx.lineTo(px - 5, py + 5);
    ctx.stroke();
    view.drawnContacts.push({ x, y, px, py });
  }
  if (frame.kick) drawKick(frame.kick);
  if (frame.possession) drawPossession(frame.possession);
  if (frame.ball) drawBall(frame.ball);
  if (view.drag && view.drag.at) {
    const [x, y] = view.drag.at;
    box(x, y, view.drag.theta, "rgba(255,255,255,0.3)", "#ffffff", 2, [6, 3]);
  }
  view.drawnFrame = frame.frame_number;
}

// -- the side panel -----------------------------------------------------------------------

function ms(pair) { return pair ? `${(1000 * pair[0]).toFixed(1)} / ${(1000 * pair[1]).toFixed(1)}` : "-"; }

function showFigures(frame) {
  const f = frame.figures;
  $("frame").textContent = frame.frame_number;
  $("rate").textContent = f.rate.toFixed(1);
  $("contacts").textContent = frame.contacts;
  $("corrected").textContent = f.corrected;
  $("swaps").textContent = frame.truth ? f.swaps : "no truth";
  $("score").textContent = f.score == null ? "no ball" : f.score;
  const doubt = frame.in_doubt || [];
  $("doubt").textContent = doubt.length ? `${doubt.join(", ")} (re-identify)` : "none";
  $("doubt").className = doubt.length ? "warn" : "";
  const held = frame.possession;
  $("ball").textContent = !frame.ball ? "never seen"
    : `${frame.ball.visibility || (frame.ball.seen ? "seen" : "coasting")}, held by `
      + (held ? `${held.team} ${held.id}` : "none");
  $("kicks").textContent = f.kicks === undefined ? "-" : f.kicks;
  const rows = Object.entries(f.latency).map(
    ([stage, pair]) => `<tr><th>${stage}</th><td>${ms(pair)}</td></tr>`);
  $("latency").innerHTML = rows.length ? rows.join("")
    : "<tr><td>not measured (a recorded game)</td></tr>";
  if (view.field.mode === "log") {
    const slider = $("slider");
    if (!view.sliding) slider.value = frame.index; // not while the operator holds it
    // counted from 1, as the frames are: the first of 152 is "1 of 152", the last "152 of 152"
    const position = `${frame.index + 1} of ${view.field.frames}`;
    $("position").textContent = position;
    slider.setAttribute("aria-valuetext", position);
    $("play").textContent = frame.playing ? "Pause" : "Play";
  }
}

function showAnswer(message) {
  view.answers.push(message);
  const p = $("answer");
  p.textContent = message.detail;
  p.className = message.ok ? "ok" : "bad";
}

// -- the operator's requests --------------------------------------------------------------

function send(request) {
  if (view.socket && view.socket.readyState === WebSocket.OPEN) {
    view.socket.send(JSON.stringify(request));
  } else {
    showAnswer({ ok: false, detail: "not connected: the request was not sent" });
  }
}

function canvasPoint(event) {
  const rect = canvas.getBoundingClientRect();
  return [(event.clientX - rect.left) * canvas.width / rect.width,
          (event.clientY - rect.top) * canvas.height / rect.height];
}

function ownRobotAt(px, py) {
  const reach = Math.max(10, Math.SQRT2 * view.field.robot.half_length * view.scale);
  let best = null, bestDistance = reach;
  for (const r of view.drawn) {
    if (r.team !== "own") continue;
    const d = Math.hypot(r.px - px, r.py - py);
    if (d <= bestDistance) { best = r; bestDistance = d; }
  }
  return best;
}

canvas.addEventListener("mousedown", (event) => {
  if (!view.field || !view.field.control) return;
  const [px, py] = canvasPoint(event);
  const robot = ownRobotAt(px, py);
  if (!robot) { view.selected = null; draw(); return; }
  const theta = view.frame.own.find((r) => r.id === robot.id).theta;
  view.drag = { id: robot.id, theta, from: [px, py], at: null };
});

canvas.addEventListener("mousemove", (event) => {
  if (!view.drag) return;
  const [px, py] = canvasPoint(event);
  if (!view.drag.at && Math.hypot(px - view.drag.from[0], py - view.drag.from[1]) < DRAG_START) {
    return;
  }
  view.drag.at = toField(px, py);
  draw();
});

window.addEventListener("mouseup", () => {
  const drag = view.drag;
  view.drag = null;
  if (!drag) return;
  if (drag.at) { // dropped: the robot stands there
    const [x, y] = drag.at;
    send({ type: "set", id: drag.id, x, y, theta: drag.theta });
    view.selected = null;
  } else if (view.selected === null) {
    view.selected = drag.id;
  } else if (view.selected === drag.id) {
    view.selected = null;
  } else {
    send({ type: "swap", ids: [view.selected, drag.id] });
    view.selected = null;
  }
  draw();
});

$("reidentify").addEventListener("click", () => send({ type: "reidentify" }));
$("show-contact").addEventListener("change", draw);
$("show-truth").addEventListener("change", draw);
$("play").addEventListener("click", () => {
  send({ type: view.frame && view.frame.playing ? "pause" : "play" });
});
$("slider").addEventListener("pointerdown", () => { view.sliding = true; });
window.addEventListener("pointerup", () => { view.sliding = false; });
$("slider").addEventListener("input", (event) => {
  send({ type: "seek", index: Number(event.target.value) });
});

// -- the link to the server ---------------------------------------------------------------

function connect() {
  const socket = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  view.socket = socket;
  socket.addEventListener("open", () => {
    $("connection").textContent = "connected";
    $("connection").className = "ok";
  });
  socket.addEventListener("message", (event) => {
    const message = JSON.parse(event.data);
    if (message.type === "field") {
      view.field = message;
      layout();
      $("mode").textContent = message.mode === "log" ? "replay" : "live";
      $("control").hidden = !message.control;
      // without the view's token: the field, but no steering (the server refuses it too)
      view.readOnly = message.read_only || null;
      $("read-only").textContent = view.readOnly || "";
      $("read-only").hidden = !view.readOnly;
      $("play").disabled = $("slider").disabled = Boolean(view.readOnly);
      $("playback").hidden = message.mode !== "log";
      $("slider").max = Math.max(0, message.frames - 1);
      draw();
    } else if (message.type === "frame") {
      view.received += 1;
      view.frame = message;
      draw();
      showFigures(message);
      showCameras(message.cameras); // cameras.js
    } else if (message.type === "answer") {
      showAnswer(message);
    }
  });
  socket.addEventListener("close", () => {
    $("connection").textContent = "disconnected: trying again…";
    $("connection").className = "warn";
    setTimeout(connect, 1000); // the server may be restarting
  });
}

connect();
