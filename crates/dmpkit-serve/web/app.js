// dmp serve: the page draws and sends requests; every number it shows comes from the
// server's JSON API (README, "dmp serve"). Plain modern JavaScript, no build step.
"use strict";

const $ = (id) => document.getElementById(id);
const pathCanvas = $("path");
const forcingCanvas = $("forcing");
const statesCanvas = $("states");
const COLORS = ["#2060c0", "#c04020", "#208040", "#8040a0", "#a07000", "#008090"];

// Everything the page knows; exposed as window.dmpState for tests and the console.
const S = {
  view: { x0: 0, x1: 1, y0: 0, y1: 1 }, // the world box shown on the path canvas
  stroke: null, // being drawn: {t: [...], y: [[x, y], ...]}
  demo: null, // the demonstration learned last: {names, t, y: [columns]}
  demoCsv: null,
  demoFile: "stroke.csv",
  drawnStroke: null, // the stroke drawn last, {t, y} (relearned as the kind chosen)
  learnCommand: "",
  model: null, // the model file's text
  modelFile: "model.json",
  info: null, // kind, names, tau, start, goal, dt of the model
  start: null, // dragged start (null: the model's)
  goal: null, // dragged goal (null: the model's)
  tauScale: 0, // log2 of τ over the model's τ (0: the model's)
  obstacles: [], // [[x, y, r], ...]; a pose model's: [[x, y, r, z], ...]
  rollout: null, // the last rollout answer
  run: null, // the options of what the CSV download gives (the static rollout or the last play)
  play: null, // the movement being played
  drag: null,
  inFlight: false,
  again: false,
  latencies: [], // ms from the end of a stroke to the drawn rollout
  error: "",
  requests: 0,
  drawn: null, // what the last draw showed (for tests): {pose, path, triads, series}
};
window.dmpState = S;

// ------------------------------------------------------------------------------------
// requests

async function api(path, body) {
  S.requests += 1;
  const res = await fetch(path, {
    method: "POST",
    headers: { "content-type": "application/json" },
    body: JSON.stringify(body),
  });
  const isCsv = (res.headers.get("content-type") || "").startsWith("text/csv");
  if (!res.ok) {
    let msg = `HTTP ${res.status}`;
    try {
      msg = (await res.json()).error || msg;
    } catch (_) {
      /* not JSON */
    }
    throw new Error(msg);
  }
  return isCsv ? res.text() : res.json();
}

function showError(msg) {
  S.error = msg;
  $("error").textContent = msg ? `error: ${msg}` : "";
}

function status(msg) {
  $("status").textContent = msg;
}

function learnOptions() {
  const basis = Number($("basis").value);
  return {
    kind: $("kind").value,
    basis: Number.isFinite(basis) ? basis : $("basis").value,
    overlap: Number($("overlap").value),
    regression: $("regression").value,
  };
}

function tauValue() {
  if (!S.info || S.tauScale === 0) return null;
  return S.info.tau * Math.pow(2, S.tauScale);
}

// The dmp-rollout options of the static rollout.
function rolloutOptions() {
  const o = {};
  if (S.start) o.start = S.start.slice();
  if (S.goal) o.goal = S.goal.slice();
  const tau = tauValue();
  if (tau !== null) o.tau = tau;
  if (S.obstacles.length) o.obstacle = obstacleOptions(isPose(S.info));
  return o;
}

// The `obstacle` option: [x, y, r] in the plane, or [x, y, z, r] for a pose model (its
// position; the path canvas is its top view).
function obstacleOptions(pose) {
  return S.obstacles.map(([x, y, r, z]) => (pose ? [x, y, z || 0, r] : [x, y, r]));
}

// A Cartesian pose model or rollout (kind "cartesian pose", "cartesian pose (rhythmic)").
function isPose(r) {
  return !!(r && r.kind && r.kind.startsWith("cartesian"));
}

const QUAT = ["qw", "qx", "qy", "qz"];
const OMEGA = ["wx", "wy", "wz"];

// The columns of a pose rollout answer (or of a played run: {names, y}) by role: the
// position (its three names first), quaternion, angular velocity and acceleration.
function poseParts(names, y) {
  const col = (n) => y[names.indexOf(n)] || [];
  const pos = names.slice(0, 3);
  return {
    names: pos,
    y: pos.map(col),
    yd: pos.map((n) => col(`${n}_d`)),
    ydd: pos.map((n) => col(`${n}_dd`)),
    q: QUAT.map(col),
    w: OMEGA.map(col),
    wd: OMEGA.map((n) => col(`${n}_d`)),
  };
}

// A pose demonstration's columns in the rollout's order: position, then qw, qx, qy, qz.
function poseDemo(d) {
  if (!d) return d;
  const pos = d.names.filter((n) => !QUAT.includes(n));
  const order = pos.concat(QUAT).map((n) => d.names.indexOf(n));
  if (order.some((j) => j < 0)) return d;
  return { names: order.map((j) => d.names[j]), t: d.t, y: order.map((j) => d.y[j]) };
}

// A drawn stroke as a pose demonstration: z = 0 and the orientation turning about z with
// the stroke's direction (over ±3 samples, unwrapped).
function strokePose(st) {
  const n = st.y.length;
  let prev = null;
  const y = st.y.map(([x, yy], k) => {
    const a = st.y[Math.max(0, k - 3)];
    const b = st.y[Math.min(n - 1, k + 3)];
    let h = Math.atan2(b[1] - a[1], b[0] - a[0]);
    if (prev !== null) h = prev + Math.atan2(Math.sin(h - prev), Math.cos(h - prev));
    prev = h;
    return [x, yy, 0, Math.cos(h / 2), 0, 0, Math.sin(h / 2)];
  });
  return { t: st.t, y, names: ["x", "y", "z"].concat(QUAT) };
}

// "position (x, y, z) + orientation" or "2 DOF (x, y)".
function describe(r) {
  if (isPose(r)) return `position (${r.names.slice(0, 3).join(", ")}) + orientation (qw, qx, qy, qz)`;
  return `${r.names.length} DOF (${r.names.join(", ")})`;
}

async function learn(body, file) {
  const t0 = performance.now();
  showError("");
  S.inFlight = true;
  try {
    const obstacle = S.obstacles.length ? obstacleOptions(learnOptions().kind.startsWith("cartesian")) : undefined;
    const r = await api("/api/learn", {
      ...body,
      file,
      ...learnOptions(),
      rollout: obstacle ? { obstacle } : {},
    });
    S.model = r.model;
    S.modelFile = "model.json";
    S.info = { kind: r.kind, names: r.names, tau: r.tau, start: r.start, goal: r.goal, dt: r.dt, period: r.period };
    S.demo = isPose(r) ? poseDemo(r.demo) : r.demo;
    S.demoCsv = r.demo_csv;
    S.demoFile = file;
    S.learnCommand = r.command;
    S.start = null;
    S.goal = null;
    S.tauScale = 0;
    $("tau").value = "0";
    S.play = null;
    const t1 = performance.now();
    setRollout(r.rollout, rolloutOptions());
    const ms = performance.now() - t0;
    S.timing = { server: r.compute_ms, request: t1 - t0, draw: ms - (t1 - t0) };
    S.latencies.push(ms);
    let fit = "";
    if (r.fit && isPose(r)) {
      fit = ` Reproduction: position RMSE ${r.fit.position.toExponential(2)}, orientation RMSE ${r.fit.orientation.toExponential(2)} rad.`;
    } else if (r.fit) {
      fit = ` position error ${(100 * Math.max(...r.fit.position)).toExponential(2)} % of range.`;
    }
    status(`Learned ${r.kind} model: ${describe(r)}, ${r.basis} kernels, τ = ${r.tau.toFixed(3)} s${r.period ? `, period ${r.period.toFixed(3)} s` : ""}.${fit}`);
    if (r.fit && r.fit.warning) status($("status").textContent + " " + r.fit.warning);
    $("latency").textContent = `learn + rollout: ${ms.toFixed(1)} ms in the page (server ${r.compute_ms.toFixed(2)} ms)`;
    return true;
  } catch (e) {
    showError(e.message);
    draw();
    return false;
  } finally {
    S.inFlight = false;
    updateButtons();
  }
}

// Rolls the current model out with the current options; while one request is out, the
// latest change waits for it (the rollout follows a drag without queueing).
async function rollout() {
  if (!S.model) return;
  if (S.inFlight) {
    S.again = true;
    return;
  }
  S.inFlight = true;
  const opts = rolloutOptions();
  try {
    const r = await api("/api/rollout", { model: S.model, model_file: S.modelFile, ...opts });
    showError("");
    if (!S.info.start) Object.assign(S.info, { start: r.start, goal: r.goal });
    setRollout(r, opts);
  } catch (e) {
    showError(e.message);
  } finally {
    S.inFlight = false;
    updateButtons();
  }
  if (S.again) {
    S.again = false;
    rollout();
  }
}

function setRollout(r, opts) {
  if (S.play && S.play.done) S.play = null;
  S.rollout = r;
  S.run = opts;
  $("command").textContent = r.command;
  $("learn-command").textContent = S.model && S.learnCommand && S.modelFile === "model.json" ? S.learnCommand : "";
  draw();
}

// ------------------------------------------------------------------------------------
// coordinates

function is1d() {
  return S.info && S.info.names.length === 1;
}

function toPx(x, y) {
  const v = S.view;
  const W = pathCanvas.width;
  const H = pathCanvas.height;
  return [((x - v.x0) / (v.x1 - v.x0)) * W, H - ((y - v.y0) / (v.y1 - v.y0)) * H];
}

function toWorld(px, py) {
  const v = S.view;
  const W = pathCanvas.width;
  const H = pathCanvas.height;
  return [v.x0 + (px / W) * (v.x1 - v.x0), v.y0 + ((H - py) / H) * (v.y1 - v.y0)];
}

function eventPx(e) {
  const b = pathCanvas.getBoundingClientRect();
  return [((e.clientX - b.left) * pathCanvas.width) / b.width, ((e.clientY - b.top) * pathCanvas.height) / b.height];
}

// The point shown for sample k of a rollout-like {t, y} (1-D: time across).
function samplePoint(r, k) {
  if (r.y.length === 1) return [r.t[k], r.y[0][k]];
  return [r.y[0][k], r.y[1][k]];
}

function startPoint() {
  const s = S.start || (S.info && S.info.start);
  if (!s) return null;
  return is1d() ? [0, s[0]] : [s[0], s[1]];
}

function goalPoint() {
  const g = (S.play && S.play.goalNow) || S.goal || (S.info && S.info.goal);
  if (!g) return null;
  return is1d() ? [S.rollout ? S.rollout.duration : 1, g[0]] : [g[0], g[1]];
}

// Shows the demonstration and the rollout (a loaded file may be anywhere).
function fitView() {
  let xs = [];
  let ys = [];
  const add = (r) => {
    if (!r) return;
    for (let k = 0; k < r.t.length; k++) {
      const p = samplePoint(r, k);
      xs.push(p[0]);
      ys.push(p[1]);
    }
  };
  add(S.demo);
  add(S.rollout);
  if (!xs.length) return;
  let [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  if (!is1d()) {
    const c = [(x0 + x1) / 2, (y0 + y1) / 2];
    const half = (Math.max(x1 - x0, y1 - y0, 1e-9) / 2) * 1.3;
    S.view = { x0: c[0] - half, x1: c[0] + half, y0: c[1] - half, y1: c[1] + half };
  } else {
    const pad = Math.max(y1 - y0, 1e-9) * 0.2;
    S.view = { x0: x0 - 0.05 * (x1 - x0), x1: x1 + 0.05 * (x1 - x0), y0: y0 - pad, y1: y1 + pad };
  }
}

// ------------------------------------------------------------------------------------
// the path canvas

function draw() {
  const ctx = pathCanvas.getContext("2d");
  const W = pathCanvas.width;
  const H = pathCanvas.height;
  ctx.clearRect(0, 0, W, H);
  drawGrid(ctx, W, H);
  const line = (pts, color, width) => {
    if (pts.length < 2) return;
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.beginPath();
    pts.forEach((p, i) => {
      const [x, y] = toPx(p[0], p[1]);
      if (i === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    });
    ctx.stroke();
  };
  const pointsOf = (r) => (r ? r.t.map((_, k) => samplePoint(r, k)) : []);
  if (S.stroke) {
    line(S.stroke.y, "#9aa3b2", 4);
  } else {
    line(pointsOf(S.demo), "#c3c9d3", 6);
  }
  for (const [x, y, r] of S.obstacles) {
    const [px, py] = toPx(x, y);
    const rad = Math.max(4, (r / (S.view.x1 - S.view.x0)) * W);
    ctx.fillStyle = "rgba(230, 140, 30, 0.25)";
    ctx.strokeStyle = "#d07000";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.arc(px, py, rad, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
    dot(ctx, px, py, 3, "#d07000");
  }
  if (!S.stroke) line(pointsOf(S.rollout), S.play ? "rgba(32, 96, 192, 0.35)" : COLORS[0], 2.5);
  if (S.play) {
    const p = S.play;
    line(p.t.map((_, k) => samplePoint(p, k)), "#7030a0", 3);
    if (p.actual && p.actual[0].length) {
      const a = { t: p.t, y: p.actual };
      line(a.t.map((_, k) => samplePoint(a, k)), "#e08000", 2);
    }
    const k = p.t.length - 1;
    if (k >= 0) {
      const [x, y] = toPx(...samplePoint(p, k));
      dot(ctx, x, y, 9, p.holding ? "#e08000" : "#7030a0");
    }
    for (const g of p.goal_at) {
      const [x, y] = toPx(...(is1d() ? [g.t, g.goal[0]] : g.goal));
      dot(ctx, x, y, 3, "#c04020");
    }
  }
  const drawn = { pose: isPose(S.info), path: S.rollout ? S.rollout.t.length : 0, triads: 0, series: [] };
  if (!S.stroke && drawn.pose && S.rollout) drawn.triads = drawTriads(ctx);
  S.drawn = drawn;
  if (!S.stroke) {
    const s = startPoint();
    const g = goalPoint();
    if (s) handle(ctx, s, "#208040", "start");
    if (g) handle(ctx, g, "#c04020", S.info && /rhythmic/.test(S.info.kind) ? "anchor" : "goal");
  }
  drawPlots();
}

// A unit quaternion [w, x, y, z] as the columns of its rotation matrix (the body axes).
function axesOf([w, x, y, z]) {
  return [
    [1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)],
    [2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)],
    [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)],
  ];
}

const AXIS_COLORS = ["#d03030", "#30a030", "#3060d0"];

// The orientation frame (x red, y green, z blue) at world point p seen from above: each
// body axis's (x, y) components, `len` pixels for a unit axis.
function triad(ctx, p, q, len) {
  const [px, py] = toPx(p[0], p[1]);
  axesOf(q).forEach((a, i) => {
    ctx.strokeStyle = AXIS_COLORS[i];
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(px, py);
    ctx.lineTo(px + len * a[0], py - len * a[1]);
    ctx.stroke();
  });
}

// Orientation frames at 9 samples of the pose rollout (of the run while one plays) and
// at the start and goal poses; answers the number drawn.
function drawTriads(ctx) {
  const r = S.play && S.play.t.length ? { names: S.rollout.names, t: S.play.t, y: S.play.y } : S.rollout;
  const P = poseParts(r.names, r.y);
  const n = r.t.length;
  let count = 0;
  for (let i = 0; i <= 8 && n > 1; i++) {
    const k = Math.round((i * (n - 1)) / 8);
    triad(ctx, [P.y[0][k], P.y[1][k]], P.q.map((c) => c[k]), 26);
    count += 1;
  }
  const s = S.start || (S.info && S.info.start);
  const g = (S.play && S.play.goalNow) || S.goal || (S.info && S.info.goal);
  for (const pose of [s, g]) {
    if (pose && pose.length === 7) {
      triad(ctx, pose, pose.slice(3), 20);
      count += 1;
    }
  }
  return count;
}

function drawGrid(ctx, W, H) {
  const v = S.view;
  const step = niceStep((v.x1 - v.x0) / 8);
  ctx.strokeStyle = "#eef0f4";
  ctx.lineWidth = 1;
  ctx.fillStyle = "#8a93a3";
  ctx.font = "11px sans-serif";
  for (let x = Math.ceil(v.x0 / step) * step; x <= v.x1; x += step) {
    const [px] = toPx(x, 0);
    ctx.beginPath();
    ctx.moveTo(px, 0);
    ctx.lineTo(px, H);
    ctx.stroke();
    ctx.fillText(fmt(x), px + 2, H - 3);
  }
  const ystep = niceStep((v.y1 - v.y0) / 8);
  for (let y = Math.ceil(v.y0 / ystep) * ystep; y <= v.y1; y += ystep) {
    const [, py] = toPx(0, y);
    ctx.beginPath();
    ctx.moveTo(0, py);
    ctx.lineTo(W, py);
    ctx.stroke();
    ctx.fillText(fmt(y), 2, py - 2);
  }
  if (S.info) {
    ctx.fillStyle = "#5b6678";
    const n = S.info.names;
    const axes = is1d() ? `t [s] →   ${n[0]} ↑` : `${n[0]} →   ${n[1]} ↑`;
    const label = isPose(S.info) ? `top view: ${axes}   frames: x, y, z` : axes;
    ctx.fillText(label, W - Math.max(90, ctx.measureText(label).width + 8), 14);
  }
}

function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(raw || 1)));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

// A label: three significant digits; 0 below a thousandth of `span` (a panel's range, so
// that the rounding-level end of a range reads 0); tiny or huge values in exponent form.
function fmt(v, span = 0) {
  const a = Math.abs(v);
  if (a < 1e-12 || a < 1e-3 * span) return "0";
  if (a < 1e-3 || a >= 1e6) return v.toExponential(1);
  return Number(v.toPrecision(3)).toString();
}

function dot(ctx, x, y, r, color) {
  ctx.fillStyle = color;
  ctx.beginPath();
  ctx.arc(x, y, r, 0, 2 * Math.PI);
  ctx.fill();
}

function handle(ctx, p, color, label) {
  const [x, y] = toPx(p[0], p[1]);
  ctx.fillStyle = "#fff";
  ctx.strokeStyle = color;
  ctx.lineWidth = 3;
  ctx.beginPath();
  ctx.arc(x, y, 8, 0, 2 * Math.PI);
  ctx.fill();
  ctx.stroke();
  ctx.fillStyle = color;
  ctx.font = "12px sans-serif";
  ctx.fillText(label, x + 11, y - 9);
}

// ------------------------------------------------------------------------------------
// plots: kernels and forcing term, y / ẏ / ÿ per DOF (a pose model: orientation over
// time, then position, velocity, acceleration per axis)

function drawPlots() {
  const r = S.rollout;
  for (const c of [forcingCanvas, statesCanvas]) c.getContext("2d").clearRect(0, 0, c.width, c.height);
  if (!r) return;
  const p = S.play && S.play.t.length ? S.play : null;
  const pose = isPose(r);
  // the static rollout and the run played, as {names, y, yd, ydd} per DOF (position)
  const P = pose ? poseParts(r.names, r.y) : null;
  const PP = pose && p ? poseParts(r.names, p.y) : null;
  const st = pose ? P : r;
  const played = p ? (pose ? PP : p) : null;
  const d = Math.min(st.names.length, 3);
  const W = forcingCanvas.width / d;
  const tmax = Math.max(r.t[r.t.length - 1], p ? p.t[p.t.length - 1] : 0);
  const fctx = forcingCanvas.getContext("2d");
  const series = S.drawn ? S.drawn.series : [];
  if (pose) {
    drawOrientation(fctx, r, P, p, PP, tmax, series);
  } else if (r.forcing) {
    for (let j = 0; j < d; j++) {
      const box = { x: j * W + 40, y: 18, w: W - 52, h: forcingCanvas.height - 40 };
      const t = r.forcing.t;
      frame(fctx, box, `kernels ψᵢ and forcing term f (${r.names[j]})`, t[0], t[t.length - 1]);
      for (const psi of r.forcing.psi) curve(fctx, box, t, psi, [0, 1], "rgba(120, 130, 150, 0.55)", 1);
      const f = r.forcing.f[j];
      curve(fctx, box, t, f, range(f), COLORS[j], 2, true);
    }
  } else {
    fctx.fillStyle = "#5b6678";
    fctx.fillText("(this model runs in its own frame: no forcing term to show)", 20, 30);
  }
  const sctx = statesCanvas.getContext("2d");
  const rows = [
    ["y", st.y, played && played.y],
    ["ẏ", st.yd, played && played.yd],
    ["ÿ", st.ydd, played && played.ydd],
  ];
  const H = statesCanvas.height / 3;
  rows.forEach(([label, data, pd], i) => {
    if (!data) return;
    for (let j = 0; j < d; j++) {
      const box = { x: j * W + 52, y: i * H + 16, w: W - 64, h: H - 34 };
      frame(sctx, box, `${label} ${st.names[j]}`, 0, tmax);
      const has = pd && pd[j] && pd[j].length;
      const rg = range(has ? data[j].concat(pd[j]) : data[j]);
      curve(sctx, box, r.t, data[j], rg, has ? "rgba(32, 96, 192, 0.35)" : COLORS[j], 1.8, true, [0, tmax]);
      if (has) curve(sctx, box, p.t, pd[j], rg, "#7030a0", 1.8, false, [0, tmax]);
      series.push(`${label} ${st.names[j]}`);
    }
  });
}

// A pose rollout's orientation over time: the quaternion's components, the angular
// velocity ω and the angle to the goal orientation (2·acos |⟨q, q_g⟩|).
function drawOrientation(ctx, r, P, p, PP, tmax, series) {
  const W = forcingCanvas.width / 3;
  const H = forcingCanvas.height;
  const goal = (S.play && S.play.goalNow) || r.goal;
  const angle = (Q) => {
    const g = goal.slice(3);
    return Q[0].map((_, k) => {
      const dot = Math.abs(Q[0][k] * g[0] + Q[1][k] * g[1] + Q[2][k] * g[2] + Q[3][k] * g[3]);
      return 2 * Math.acos(Math.min(1, dot));
    });
  };
  const panels = [
    ["quaternion qw, qx, qy, qz", P.q, PP && PP.q, QUAT, [-1, 1]],
    ["angular velocity ω (wx, wy, wz) [rad/s]", P.w, PP && PP.w, OMEGA, null],
    ["angle to the goal orientation [rad]", [angle(P.q)], PP && [angle(PP.q)], ["angle"], null],
  ];
  panels.forEach(([title, cols, pcols, names, fixed], i) => {
    const box = { x: i * W + 44, y: 18, w: W - 56, h: H - 40 };
    frame(ctx, box, title, 0, tmax);
    const all = cols.concat(pcols || []).flat();
    const rg = fixed || range(all);
    cols.forEach((c, j) => {
      const color = cols.length > 1 ? COLORS[j] : COLORS[3];
      curve(ctx, box, r.t, c, rg, pcols ? fadeOf(color) : color, 1.8, j === 0, [0, tmax]);
      if (pcols && pcols[j].length) curve(ctx, box, p.t, pcols[j], rg, color, 2.2, false, [0, tmax]);
      series.push(names[j]);
    });
    if (cols.length > 1) {
      ctx.font = "10px sans-serif";
      names.forEach((n, j) => {
        ctx.fillStyle = COLORS[j];
        ctx.fillText(n, box.x + box.w - 24 * (names.length - j), box.y + 11);
      });
    }
  });
}

// A colour of COLORS faded (the static rollout under a run played).
function fadeOf(hex) {
  const v = parseInt(hex.slice(1), 16);
  return `rgba(${v >> 16}, ${(v >> 8) & 255}, ${v & 255}, 0.35)`;
}

function range(v) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const x of v) {
    if (x < lo) lo = x;
    if (x > hi) hi = x;
  }
  if (!(hi > lo)) {
    lo -= 1;
    hi += 1;
  }
  return [lo, hi];
}

function frame(ctx, b, title, t0, t1) {
  ctx.strokeStyle = "#d5dae3";
  ctx.lineWidth = 1;
  ctx.strokeRect(b.x, b.y, b.w, b.h);
  ctx.fillStyle = "#1d2430";
  ctx.font = "12px sans-serif";
  ctx.fillText(title, b.x, b.y - 4);
  ctx.fillStyle = "#8a93a3";
  ctx.font = "10px sans-serif";
  ctx.fillText(`${fmt(t0)} s`, b.x, b.y + b.h + 11);
  ctx.fillText(`${fmt(t1)} s`, b.x + b.w - 28, b.y + b.h + 11);
}

function curve(ctx, b, t, v, [lo, hi], color, width, labels, trange) {
  if (!v || v.length < 2) return;
  const [t0, t1] = trange || [t[0], t[t.length - 1]];
  const X = (x) => b.x + ((x - t0) / (t1 - t0 || 1)) * b.w;
  const Y = (y) => b.y + b.h - ((y - lo) / (hi - lo)) * b.h;
  ctx.strokeStyle = color;
  ctx.lineWidth = width;
  ctx.beginPath();
  const step = Math.max(1, Math.floor(v.length / 1500));
  for (let k = 0; k < v.length; k += step) {
    if (k === 0) ctx.moveTo(X(t[k]), Y(v[k]));
    else ctx.lineTo(X(t[k]), Y(v[k]));
  }
  ctx.lineTo(X(t[v.length - 1]), Y(v[v.length - 1]));
  ctx.stroke();
  if (labels) {
    ctx.fillStyle = "#8a93a3";
    ctx.font = "10px sans-serif";
    ctx.fillText(fmt(hi, hi - lo), b.x - 36, b.y + 8);
    ctx.fillText(fmt(lo, hi - lo), b.x - 36, b.y + b.h);
  }
}

// ------------------------------------------------------------------------------------
// mouse: draw a stroke, drag start/goal/obstacles, hold the moving point

function playing() {
  return S.play && !S.play.done;
}

function hit(px, py) {
  const near = (p, r) => p && Math.hypot(toPx(...p)[0] - px, toPx(...p)[1] - py) <= r;
  if (playing() && S.play.t.length) {
    if (near(samplePoint(S.play, S.play.t.length - 1), 30)) return { what: "point" };
  }
  if (near(goalPoint(), 14)) return { what: "goal" };
  if (!playing() && near(startPoint(), 14)) return { what: "start" };
  if (!playing()) {
    for (let i = S.obstacles.length - 1; i >= 0; i--) {
      const [x, y, r] = S.obstacles[i];
      const rad = Math.max(10, (r / (S.view.x1 - S.view.x0)) * pathCanvas.width);
      if (near([x, y], rad)) return { what: "obstacle", i };
    }
  }
  return null;
}

pathCanvas.addEventListener("pointerdown", (e) => {
  const [px, py] = eventPx(e);
  const h = hit(px, py);
  pathCanvas.setPointerCapture(e.pointerId);
  if (h) {
    S.drag = h;
    if (h.what === "point") startHold();
    else if (!playing()) S.play = null; // a change after a run shows the static rollout again
    return;
  }
  if (playing()) return;
  S.play = null;
  S.stroke = { t0: e.timeStamp, t: [0], y: [toWorld(px, py)] };
  S.drag = { what: "stroke" };
  draw();
});

pathCanvas.addEventListener("pointermove", (e) => {
  if (!S.drag) return;
  const [px, py] = eventPx(e);
  const w = toWorld(px, py);
  const d = S.drag;
  if (d.what === "stroke") {
    const s = S.stroke;
    const t = (e.timeStamp - s.t0) / 1000;
    const last = s.y[s.y.length - 1];
    // a new sample every 4 ms at most, and only when the pen moved
    if (t - s.t[s.t.length - 1] >= 0.004 && (w[0] !== last[0] || w[1] !== last[1])) {
      s.t.push(t);
      s.y.push(w);
      draw();
    }
  } else if (d.what === "goal") {
    const g = ((S.play && S.play.goalNow) || S.goal || S.info.goal).slice();
    if (is1d()) g[0] = w[1];
    else [g[0], g[1]] = w;
    if (playing()) {
      switchGoal(g);
    } else {
      S.goal = g;
      rollout();
    }
  } else if (d.what === "start") {
    const s = (S.start || S.info.start).slice();
    if (is1d()) s[0] = w[1];
    else [s[0], s[1]] = w;
    S.start = s;
    rollout();
  } else if (d.what === "obstacle") {
    const o = S.obstacles[d.i];
    [o[0], o[1]] = w;
    rollout();
  }
});

function endDrag() {
  const d = S.drag;
  S.drag = null;
  if (!d) return;
  if (d.what === "point") endHold();
  if (d.what === "stroke") {
    const s = S.stroke;
    S.stroke = null;
    if (s.t.length < 5) {
      showError("draw a longer stroke (at least 5 samples)");
      draw();
      return;
    }
    S.drawnStroke = { t: s.t, y: s.y };
    learn({ demo: strokeDemo(S.drawnStroke) }, "stroke.csv");
  }
}
pathCanvas.addEventListener("pointerup", endDrag);
pathCanvas.addEventListener("pointercancel", endDrag);

pathCanvas.addEventListener(
  "wheel",
  (e) => {
    const [px, py] = eventPx(e);
    const h = hit(px, py);
    if (!h || h.what !== "obstacle") return;
    e.preventDefault();
    const o = S.obstacles[h.i];
    o[2] = Math.max(0, o[2] * (e.deltaY < 0 ? 1.1 : 1 / 1.1));
    rollout();
  },
  { passive: false },
);

pathCanvas.addEventListener("dblclick", (e) => {
  const [px, py] = eventPx(e);
  const h = hit(px, py);
  if (h && h.what === "obstacle") {
    S.obstacles.splice(h.i, 1);
    rollout();
  }
});

// ------------------------------------------------------------------------------------
// play: frames of /api/animate in real time

function play() {
  if (!S.rollout || playing()) return;
  const base = S.rollout.duration;
  S.play = {
    opts: rolloutOptions(), // fixed for the run: its past must not change
    wall0: performance.now(),
    base,
    t: [],
    y: S.rollout.names.map(() => []),
    yd: S.rollout.names.map(() => []),
    ydd: S.rollout.names.map(() => []),
    actual: null,
    goal_at: [],
    hold: null,
    holding: false,
    done: false,
    busy: false,
    goalNow: null,
    dirtyFrom: Infinity,
  };
  $("play").disabled = true;
  $("stop").disabled = false;
  requestAnimationFrame(frameTick);
}

// The options of the run so far: the static ones plus its events and its length.
function playOptions(p) {
  const o = JSON.parse(JSON.stringify(p.opts));
  if (p.goal_at.length) o.goal_at = p.goal_at.map((g) => ({ t: g.t, goal: g.goal.slice() }));
  if (p.hold) o.hold = p.hold.slice();
  // longer by the time held and, after a switch or a hold, by half a τ to settle
  const tau = p.opts.tau || S.info.tau;
  let extra = 0;
  if (p.hold) extra += Math.min(p.hold[1], lastT(p)) - p.hold[0] + 0.5 * tau;
  if (p.goal_at.length) extra = Math.max(extra, p.goal_at[p.goal_at.length - 1].t + 0.5 * tau - p.base);
  o.duration = Number((p.base + extra).toFixed(3));
  return o;
}

function lastT(p) {
  return p.t.length ? p.t[p.t.length - 1] : 0;
}

async function frameTick() {
  const p = S.play;
  if (!p || p.done) return;
  if (!p.busy) {
    p.busy = true;
    const until = (performance.now() - p.wall0) / 1000;
    // samples already shown stay; an event asks again from the first sample it changes
    const from = Math.min(p.t.length, p.dirtyFrom);
    p.dirtyFrom = Infinity;
    try {
      const r = await api("/api/animate", {
        model: S.model,
        model_file: S.modelFile,
        ...playOptions(p),
        from,
        until,
      });
      if (S.play !== p) return;
      const put = (arr, cols) => cols.forEach((c, j) => {
        arr[j].length = Math.min(arr[j].length, r.from);
        arr[j].push(...c);
      });
      p.t.length = Math.min(p.t.length, r.from);
      p.t.push(...r.t);
      put(p.y, r.y);
      // (a pose rollout has its rates among the columns y)
      if (r.yd) put(p.yd, r.yd);
      if (r.ydd) put(p.ydd, r.ydd);
      if (r.actual) {
        if (!p.actual) p.actual = r.actual.map(() => []);
        put(p.actual, r.actual);
      }
      $("clock").textContent = `t = ${lastT(p).toFixed(2)} s`;
      if (r.done && !p.holding) finishPlay(p);
      draw();
    } catch (e) {
      showError(e.message);
      finishPlay(p);
    } finally {
      p.busy = false;
    }
  }
  if (S.play === p && !p.done) requestAnimationFrame(frameTick);
}

function finishPlay(p) {
  p.done = true;
  if (p.holding) endHold();
  S.run = playOptions(p);
  $("command").textContent = commandOf(S.run);
  $("play").disabled = false;
  $("stop").disabled = true;
  status(`Played ${lastT(p).toFixed(2)} s${p.goal_at.length ? `, ${p.goal_at.length} goal switch${p.goal_at.length > 1 ? "es" : ""}` : ""}${p.hold ? `, held ${(p.hold[1] - p.hold[0]).toFixed(2)} s` : ""}; the CSV download gives this run.`);
  draw();
}

// The command line of a run, as the server writes it (asked once, when the run ends).
function commandOf(opts) {
  api("/api/rollout", { model: S.model, model_file: S.modelFile, ...opts })
    .then((r) => ($("command").textContent = r.command))
    .catch(() => {});
  return $("command").textContent;
}

function stopPlay() {
  if (S.play && !S.play.done) finishPlay(S.play);
}

function switchGoal(g) {
  const p = S.play;
  if (!p || p.done) return;
  // the switch happens after the last sample shown (the server applies it at that time)
  const t = lastT(p);
  p.dirtyFrom = Math.min(p.dirtyFrom, p.t.length);
  const lastEvent = p.goal_at[p.goal_at.length - 1];
  if (lastEvent && lastEvent.t === t) lastEvent.goal = g;
  else p.goal_at.push({ t, goal: g });
  p.goalNow = g; // the static goal stays; the switch is an event of this run
}

function startHold() {
  const p = S.play;
  if (!p || p.done || p.hold) return;
  // held from the last sample shown until released; the held robot (a PD point mass
  // following the DMP, eqs. 3.8-3.11) is part of the run from its start, so all of it is
  // asked for again
  p.hold = [lastT(p), 1e9];
  p.holding = true;
  p.dirtyFrom = 0;
}

function endHold() {
  const p = S.play;
  if (!p || !p.holding) return;
  p.holding = false;
  p.hold = [p.hold[0], Math.max(lastT(p), p.hold[0] + 1e-3)];
  p.dirtyFrom = Math.min(p.dirtyFrom, p.t.length);
}

// ------------------------------------------------------------------------------------
// controls and files

function updateButtons() {
  $("save-model").disabled = !S.model;
  $("save-rollout").disabled = !S.model;
  $("save-demo").disabled = !S.demoCsv;
  $("add-obstacle").disabled = !(S.info && ((S.info.kind.startsWith("discrete") && S.info.names.length === 2) || isPose(S.info)));
  const tau = tauValue() ?? (S.info ? S.info.tau : null);
  $("tau-value").textContent = tau === null ? "–" : `${tau.toFixed(3)} s (×${Math.pow(2, S.tauScale).toFixed(2)})`;
  $("overlap-value").textContent = $("overlap").value;
}

// A drawn stroke as the demonstration of the kind chosen.
function strokeDemo(st) {
  return learnOptions().kind.startsWith("cartesian") ? strokePose(st) : { t: st.t, y: st.y, names: ["x", "y"] };
}

function relearn() {
  if (S.drawnStroke) learn({ demo: strokeDemo(S.drawnStroke) }, "stroke.csv");
  else if (S.demoCsv) learn({ csv: S.demoCsv }, S.demoFile);
}
for (const id of ["basis", "overlap", "regression"]) $(id).addEventListener("change", relearn);
$("kind").addEventListener("change", () => {
  // obstacles are planar for joint-space models, spheres for pose models
  if (S.info && isPose(S.info) !== $("kind").value.startsWith("cartesian")) S.obstacles = [];
  relearn();
});
$("overlap").addEventListener("input", updateButtons);
$("tau").addEventListener("input", () => {
  S.tauScale = Number($("tau").value);
  updateButtons();
  rollout();
});
$("add-obstacle").addEventListener("click", () => {
  const r = S.rollout;
  if (!r) return;
  const k = Math.floor(r.t.length / 2);
  const size = S.view.x1 - S.view.x0;
  const o = [r.y[0][k] + 0.01 * size, r.y[1][k] - 0.01 * size, 0.04 * size];
  // a pose model's obstacle is a sphere at the path's height there (drawn from above)
  if (isPose(r)) o.push(r.y[2][k]);
  S.obstacles.push(o);
  rollout();
});
$("clear-obstacles").addEventListener("click", () => {
  S.obstacles = [];
  rollout();
});
$("reset").addEventListener("click", () => {
  S.start = null;
  S.goal = null;
  S.tauScale = 0;
  $("tau").value = "0";
  S.play = null;
  rollout();
});
$("play").addEventListener("click", play);
// the space bar holds the moving point too
window.addEventListener("keydown", (e) => {
  if (e.code === "Space" && playing() && !e.repeat) {
    e.preventDefault();
    startHold();
  }
});
window.addEventListener("keyup", (e) => {
  if (e.code === "Space" && S.play && S.play.holding) {
    e.preventDefault();
    endHold();
  }
});
$("stop").addEventListener("click", stopPlay);

function readFile(input) {
  const f = input.files && input.files[0];
  input.value = "";
  return f ? f.text().then((text) => ({ name: f.name, text })) : Promise.reject(new Error("no file"));
}

$("load-demo").addEventListener("change", async (e) => {
  const f = await readFile(e.target);
  S.obstacles = [];
  S.drawnStroke = null;
  if (await learn({ csv: f.text }, f.name)) {
    fitView();
    draw();
  }
});

$("load-model").addEventListener("change", async (e) => {
  const f = await readFile(e.target);
  showError("");
  try {
    const r = await api("/api/rollout", { model: f.text, model_file: f.name });
    S.model = f.text;
    S.modelFile = f.name;
    S.info = { kind: r.kind, names: r.names, tau: r.tau, start: r.start, goal: r.goal, dt: r.dt };
    S.start = null;
    S.goal = null;
    S.tauScale = 0;
    $("tau").value = "0";
    S.obstacles = [];
    S.demo = null;
    S.demoCsv = null;
    S.drawnStroke = null;
    S.learnCommand = "";
    S.play = null;
    setRollout(r, {});
    fitView();
    draw();
    status(`Loaded ${f.name}: ${r.kind} model, ${describe(r)}, τ = ${r.tau.toFixed(3)} s.`);
  } catch (err) {
    showError(err.message);
  }
  updateButtons();
});

function download(name, text, type) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

$("save-model").addEventListener("click", () => download(S.modelFile, S.model, "application/json"));
$("save-demo").addEventListener("click", () => download(S.demoFile, S.demoCsv, "text/csv"));
$("save-rollout").addEventListener("click", async () => {
  try {
    const text = await api("/api/rollout/csv", { model: S.model, model_file: S.modelFile, ...(S.run || {}) });
    download("rollout.csv", text, "text/csv");
  } catch (e) {
    showError(e.message);
  }
});

updateButtons();
draw();
