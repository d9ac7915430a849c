// The page of `dmp serve` in headless Chromium (playwright-core driving Debian's
// chromium): draw a stroke with the mouse, drag the goal, add an obstacle, play with a
// goal switch and a hold, download the files and reproduce them with `dmp rollout`, load
// a model, see the messages of bad input, measure learning + rollout latency; load, learn,
// draw and play a Cartesian pose model.
//
// Run by scripts/test-browser (which installs what it needs):
//   DMP_BIN=target/release/dmp PLAYWRIGHT_DIR=target/browser-test node --test <this file>
// Environment: SCREENSHOT=path (default target/browser-test/serve.png), SCREENSHOT_POSE=path
// (the page with a pose model; default target/browser-test/serve-pose.png).
"use strict";

const { test, before, after } = require("node:test");
const assert = require("node:assert/strict");
const { spawn, execFileSync, spawnSync } = require("node:child_process");
const fs = require("node:fs");
const os = require("node:os");
const path = require("node:path");

const root = path.resolve(__dirname, "../../../..");
const BIN = path.resolve(root, process.env.DMP_BIN || "target/release/dmp");
const PW = path.resolve(root, process.env.PLAYWRIGHT_DIR || "target/browser-test");
const SHOT = path.resolve(root, process.env.SCREENSHOT || "target/browser-test/serve.png");
const SHOT_POSE = path.resolve(root, process.env.SCREENSHOT_POSE || "target/browser-test/serve-pose.png");
const { chromium } = require(path.join(PW, "node_modules", "playwright-core"));

const work = fs.mkdtempSync(path.join(os.tmpdir(), "dmp-browser-"));
let server;
let url;
let browser;
let page;
const consoleErrors = [];

before(async () => {
  server = spawn(BIN, ["serve", "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
  url = await new Promise((resolve, reject) => {
    let out = "";
    server.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/http:\/\/[0-9.:]+\//);
      if (m) resolve(m[0]);
    });
    server.on("exit", (c) => reject(new Error(`dmp serve exited (${c}): ${out}`)));
    setTimeout(() => reject(new Error(`no address from dmp serve: ${out}`)), 10000);
  });
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    args: [
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
      "--disable-dev-shm-usage",
    ],
  });
  const context = await browser.newContext({ viewport: { width: 1340, height: 1060 }, acceptDownloads: true });
  page = await context.newPage();
  page.on("pageerror", (e) => {
    throw e;
  });
  page.on("console", (m) => {
    if (m.type() === "error") consoleErrors.push(m.text());
  });
  await page.goto(url);
});

after(async () => {
  if (browser) await browser.close();
  if (server) server.kill();
});

// ---- helpers --------------------------------------------------------------------------

const state = (f) => page.evaluate(f);

// Page pixel (for the mouse) of a world point on the path canvas.
async function pixelOf(wx, wy) {
  const box = await page.locator("#path").boundingBox();
  const v = await state(() => window.dmpState.view);
  return [box.x + ((wx - v.x0) / (v.x1 - v.x0)) * box.width, box.y + box.height - ((wy - v.y0) / (v.y1 - v.y0)) * box.height];
}

async function worldOf(px, py) {
  const box = await page.locator("#path").boundingBox();
  const v = await state(() => window.dmpState.view);
  return [v.x0 + ((px - box.x) / box.width) * (v.x1 - v.x0), v.y0 + ((box.y + box.height - py) / box.height) * (v.y1 - v.y0)];
}

// Draws a stroke through world points f(s), s in [0, 1], with real pauses between moves.
async function drawStroke(f, n = 36, pause = 12) {
  const before = await state(() => window.dmpState.latencies.length);
  const [x0, y0] = await pixelOf(...f(0));
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  for (let i = 1; i <= n; i++) {
    await page.waitForTimeout(pause);
    await page.mouse.move(...(await pixelOf(...f(i / n))));
  }
  await page.mouse.up();
  await page.waitForFunction((k) => window.dmpState.latencies.length > k && !window.dmpState.inFlight, before);
}

async function settled() {
  await page.waitForFunction(() => !window.dmpState.inFlight && !window.dmpState.again);
}

// Presses on the moving point (some tries: it moves on between the look and the press)
// and holds it for `ms`; false when the run ends first (a press after the end starts a
// stroke, and the run is gone).
async function grabPoint(ms) {
  for (let i = 0; i < 25; i++) {
    const p = await state(() => {
      const P = window.dmpState.play;
      if (!P || P.done) return null;
      const k = P.t.length - 1;
      return [P.y[0][k], P.y[1][k]];
    });
    if (!p) return false;
    const [px, py] = await pixelOf(...p);
    await page.mouse.move(px, py);
    await page.mouse.down();
    if (await state(() => Boolean(window.dmpState.play && window.dmpState.play.holding))) {
      await page.waitForTimeout(ms);
      await page.mouse.up();
      return true;
    }
    await page.mouse.up();
  }
  return false;
}

// Presses Play and, 150 samples in, drags the goal handle by (dx, dy) pixels.
async function playAndSwitchGoal(dx, dy) {
  await page.click("#play");
  await page.waitForFunction(() => window.dmpState.play && window.dmpState.play.t.length > 150);
  const g = await state(() => (window.dmpState.goal || window.dmpState.info.goal).slice());
  const [gx, gy] = await pixelOf(g[0], g[1]);
  await page.mouse.move(gx, gy);
  await page.mouse.down();
  await page.mouse.move(gx + dx, gy + dy, { steps: 5 });
  await page.mouse.up();
}

// A run with a goal switch (drag by dx, dy) and a hold of `ms`, `pause` ms after the
// switch; played again (up to three times) when a busy machine lets the run end before
// the moving point is caught.
async function playSwitchAndHold(dx, dy, ms, pause) {
  for (let attempt = 0; attempt < 3; attempt++) {
    await playAndSwitchGoal(dx, dy);
    await page.waitForTimeout(pause);
    if (await grabPoint(ms)) return true;
    await page.waitForFunction(() => !window.dmpState.play || window.dmpState.play.done, null, { timeout: 15000 });
    // (a press that came just after the end drew a one-sample stroke, refused with an
    // error; a fresh rollout clears it)
    await state(() => document.getElementById("tau").dispatchEvent(new Event("input")));
    await settled();
  }
  return false;
}

const lastOf = (col) => col[col.length - 1];
const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b} (±${tol})`);

async function post(pathname, body) {
  const res = await fetch(new URL(pathname, url), { method: "POST", body: JSON.stringify(body) });
  return { status: res.status, body: await res.json() };
}

function dmp(args) {
  const r = spawnSync(BIN, args, { cwd: work, encoding: "utf8" });
  return { ok: r.status === 0, stderr: r.stderr.trim() };
}

async function download(button) {
  const [d] = await Promise.all([page.waitForEvent("download"), page.click(button)]);
  const file = path.join(work, d.suggestedFilename());
  await d.saveAs(file);
  return file;
}

const reach = (s) => {
  const m = s * s * s * (10 - 15 * s + 6 * s * s);
  return [0.18 + 0.62 * m, 0.25 + 0.45 * m + 0.12 * Math.sin(Math.PI * m)];
};

// ---- the tests (in order: they share the page) ---------------------------------------

test("a drawn stroke is learned at once and its rollout drawn over it", async () => {
  await drawStroke(reach);
  const s = await state(() => {
    const S = window.dmpState;
    return { error: S.error, info: S.info, r: S.rollout, demo: S.demo, status: document.getElementById("status").textContent };
  });
  assert.equal(s.error, "");
  assert.equal(s.info.kind, "discrete");
  assert.deepEqual(s.info.names, ["x", "y"]);
  assert.ok(s.demo.t.length >= 20, `${s.demo.t.length} samples drawn`);
  assert.match(s.status, /^Learned discrete model: 2 DOF \(x, y\), 20 kernels/);
  // the rollout ends where the stroke ended, at the learned goal
  close(lastOf(s.r.y[0]), lastOf(s.demo.y[0]), 2e-3, "x end");
  close(lastOf(s.r.y[1]), lastOf(s.demo.y[1]), 2e-3, "y end");
  close(s.info.goal[0], reach(1)[0], 0.01, "goal x");
  // kernels (20 + the rest kernel) and the forcing term for the plots
  assert.equal(s.r.forcing.psi.length, 21);
  assert.equal(s.r.forcing.f.length, 2);
});

test("dragging the goal: the rollout follows and ends at the new goal", async () => {
  const info = await state(() => window.dmpState.info);
  const before = await state(() => window.dmpState.requests);
  const [gx, gy] = await pixelOf(info.goal[0], info.goal[1]);
  await page.mouse.move(gx, gy);
  await page.mouse.down();
  const to = [gx + 60, gy + 110];
  for (let i = 1; i <= 12; i++) {
    await page.mouse.move(gx + (60 * i) / 12, gy + (110 * i) / 12);
    await page.waitForTimeout(15);
  }
  await page.mouse.up();
  await settled();
  const s = await state(() => ({ goal: window.dmpState.goal, r: window.dmpState.rollout, n: window.dmpState.requests, model: window.dmpState.model }));
  assert.ok(s.n - before >= 3, `the rollout followed the drag (${s.n - before} requests)`);
  const want = await worldOf(...to);
  close(s.goal[0], want[0], 2e-3, "dragged goal x");
  close(s.goal[1], want[1], 2e-3, "dragged goal y");
  close(lastOf(s.r.y[0]), s.goal[0], 2e-3, "rollout end x");
  close(lastOf(s.r.y[1]), s.goal[1], 2e-3, "rollout end y");
  assert.deepEqual(s.r.goal, s.goal);
  // what the page drew is what the API answers for that goal
  const api = await post("/api/rollout", { model: s.model, goal: s.goal });
  assert.equal(api.status, 200);
  assert.deepEqual(api.body.y, s.r.y);
  assert.match(s.r.command, /^dmp rollout model\.json -o rollout\.csv --goal /);
});

test("τ slider and an obstacle change the rollout", async () => {
  const tau0 = await state(() => window.dmpState.info.tau);
  await page.locator("#tau").fill("0.5");
  await settled();
  let r = await state(() => window.dmpState.rollout);
  close(r.tau, tau0 * Math.SQRT2, 1e-9, "τ");
  close(lastOf(r.t), tau0 * Math.SQRT2, 0.0011, "duration follows τ");
  const plain = r.y;
  await page.click("#add-obstacle");
  await settled();
  r = await state(() => window.dmpState.rollout);
  const obstacles = await state(() => window.dmpState.obstacles);
  assert.equal(obstacles.length, 1);
  assert.match(r.command, /--obstacle /);
  assert.notDeepEqual(r.y, plain);
  const [ox, oy, rad] = obstacles[0];
  let nearest = Infinity;
  for (let k = 0; k < r.t.length; k++) nearest = Math.min(nearest, Math.hypot(r.y[0][k] - ox, r.y[1][k] - oy));
  assert.ok(nearest > 0.5 * rad, `the path keeps off the obstacle (closest ${nearest}, radius ${rad})`);
  // drag the obstacle a little: the rollout follows
  const [px, py] = await pixelOf(ox, oy);
  await page.mouse.move(px, py);
  await page.mouse.down();
  await page.mouse.move(px + 8, py - 8, { steps: 4 });
  await page.mouse.up();
  await settled();
  const moved = await state(() => window.dmpState.obstacles[0]);
  assert.ok(moved[0] > ox && moved[1] > oy);
});

test("play with a goal switch and a hold; the CSV download is what dmp rollout writes", async () => {
  // switch the goal while it runs: drag the goal handle
  // and hold the moving point for a while
  assert.ok(await playSwitchAndHold(-70, -40, 350, 120), "the moving point was caught");
  await page.waitForFunction(() => window.dmpState.play && window.dmpState.play.done, null, { timeout: 15000 });
  await page.waitForTimeout(200); // the command line of the run
  const run = await state(() => ({ run: window.dmpState.run, play: window.dmpState.play, command: document.getElementById("command").textContent }));
  assert.ok(run.play.goal_at.length >= 1, "a goal switch was recorded");
  assert.ok(run.play.hold && run.play.hold[1] - run.play.hold[0] > 0.2, `a hold was recorded: ${run.play.hold}`);
  assert.match(run.command, /--goal-at .* --hold /);
  // the robot stood still while held
  const t = run.play.t;
  const k0 = t.findIndex((x) => x >= run.play.hold[0]) + 1;
  const k1 = t.findIndex((x) => x >= run.play.hold[1]) - 1;
  assert.ok(k1 > k0);
  assert.equal(run.play.actual[0][k0], run.play.actual[0][k1]);
  // downloads: the model and the played run; dmp rollout writes the same bytes
  const model = await download("#save-model");
  const csv = await download("#save-rollout");
  assert.equal(path.basename(model), "model.json");
  const words = run.command.split(/\s+/);
  assert.equal(words[0], "dmp");
  const out = path.join(work, "cli.csv");
  const r = dmp(words.slice(1).map((w) => (w === "rollout.csv" ? out : w)));
  assert.ok(r.ok, r.stderr);
  const a = fs.readFileSync(csv, "utf8");
  assert.equal(a, fs.readFileSync(out, "utf8"), "the downloaded CSV is dmp rollout's");
  assert.match(a.split("\n")[0], /^t,x,y,x_d,y_d,x_dd,y_dd,x_a,y_a,x_cmd,y_cmd$/);
  // and the played samples are the file's rows
  const rows = a.trim().split("\n").slice(1);
  assert.equal(rows.length, t.length);
  const mid = Math.floor(rows.length / 2);
  assert.equal(Number(rows[mid].split(",")[1]), run.play.y[0][mid]);
});

// Median over 9 strokes; up to three sets while they are slow, since the two cores are
// shared with whatever else runs (the load average is printed with each figure).
test("learning + rollout latency of a 2-D stroke", async () => {
  await page.click("#clear-obstacles");
  await settled();
  let best = Infinity;
  for (let round = 0; round < 3 && best >= 20; round++) {
    const runs = [];
    const server = [];
    for (let i = 0; i < 9; i++) {
      // each stroke starts away from the last one's start handle (pressing there drags it)
      const k = (i % 5) + 1 + (i >= 5 ? 0.5 : 0);
      await drawStroke((s) => {
        const [x, y] = reach(s);
        return [x, y + 0.03 * k];
      }, 30, 10);
      runs.push(await state(() => window.dmpState.latencies[window.dmpState.latencies.length - 1]));
      server.push(await state(() => window.dmpState.timing.server));
      assert.equal(await state(() => window.dmpState.error), "");
    }
    const sorted = runs.slice().sort((a, b) => a - b);
    const median = sorted[4];
    server.sort((a, b) => a - b);
    const samples = await state(() => window.dmpState.demo.t.length);
    console.log(
      `learn + rollout latency in the page (mouse up → rollout drawn), 9 strokes of ~${samples} samples: ` +
        `median ${median.toFixed(1)} ms, min ${sorted[0].toFixed(1)} ms, max ${lastOf(sorted).toFixed(1)} ms ` +
        `(computed in the server: median ${server[4].toFixed(2)} ms; load average ${os.loadavg()[0].toFixed(1)} on ${os.cpus().length} cores)`,
    );
    best = Math.min(best, median);
  }
  // The target is 20 ms (live dragging); the README states the measured figure. The test
  // fails at 50 ms, which no load from this test suite alone reaches on this machine but a
  // slower learn or rollout path would.
  console.log(`20 ms target ${best < 20 ? "met" : "NOT met"}: best median ${best.toFixed(1)} ms`);
  assert.ok(best < 50, `median latency ${best} ms`);
});

test("a model file loads; bad input shows the command line's message", async () => {
  // a rhythmic model written by the command line
  let csv = "t,a,b\n";
  for (let k = 0; k <= 3000; k++) {
    const t = k / 1000;
    const w = 2 * Math.PI * t;
    csv += `${t},${0.5 + 0.25 * Math.sin(w)},${0.5 + 0.25 * Math.sin(2 * w)}\n`;
  }
  fs.writeFileSync(path.join(work, "eight.csv"), csv);
  assert.ok(dmp(["learn", "eight.csv", "-o", "eight.json", "--kind", "rhythmic"]).ok);
  await page.setInputFiles("#load-model", path.join(work, "eight.json"));
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("Loaded eight.json"));
  const s = await state(() => ({ info: window.dmpState.info, r: window.dmpState.rollout, error: window.dmpState.error }));
  assert.equal(s.error, "");
  assert.equal(s.info.kind, "rhythmic");
  assert.deepEqual(s.info.names, ["a", "b"]);
  close(lastOf(s.r.t), 2.0, 0.002, "two periods");
  assert.equal(s.r.command, "dmp rollout eight.json -o rollout.csv");

  // the demonstration itself, learned as rhythmic from its CSV file
  await page.selectOption("#kind", "rhythmic");
  await settled();
  await page.setInputFiles("#load-demo", path.join(work, "eight.csv"));
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("Learned rhythmic"));
  const d = await state(() => ({ info: window.dmpState.info, error: window.dmpState.error, file: window.dmpState.demoFile, cmd: document.getElementById("learn-command").textContent }));
  assert.equal(d.error, "");
  close(d.info.period, 1.0, 1e-4, "period");
  assert.equal(d.file, "eight.csv");
  assert.equal(d.cmd, "dmp learn eight.csv -o model.json --kind rhythmic --basis 20 --regression least-squares --overlap 0.5");
  await page.selectOption("#kind", "discrete");
  await page.setInputFiles("#load-model", path.join(work, "eight.json"));
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("Loaded eight.json"));

  // a broken model file: the page shows dmp rollout's message for it
  fs.writeFileSync(path.join(work, "broken.json"), '{"format": "dmpkit-model", "version": 2, "kind": ');
  await page.setInputFiles("#load-model", path.join(work, "broken.json"));
  await page.waitForFunction(() => window.dmpState.error !== "");
  const shown = await page.locator("#error").textContent();
  const cli = dmp(["rollout", "broken.json", "-o", "x.csv"]);
  assert.ok(!cli.ok);
  assert.equal(shown, cli.stderr);
  assert.match(shown, /^error: broken\.json: /);
  const kept = await state(() => window.dmpState.modelFile);
  assert.equal(kept, "eight.json", "the loaded model stays");

  // a bad kernel count
  await drawStroke(reach, 24, 10);
  await page.locator("#basis").fill("0");
  await page.locator("#basis").dispatchEvent("change");
  await page.waitForFunction(() => window.dmpState.error !== "");
  assert.equal(await page.locator("#error").textContent(), "error: invalid value '0' for '--basis <N>': must be a whole number ≥ 1");
  await page.locator("#basis").fill("20");
  await page.locator("#basis").dispatchEvent("change");
  await page.waitForFunction(() => window.dmpState.error === "" && !window.dmpState.inFlight);
});

// Coloured (not white, not grey) pixels of a canvas region: curves and frames drawn.
async function colouredPixels(id, x0, x1) {
  return page.evaluate(
    ([id, x0, x1]) => {
      const c = document.getElementById(id);
      const d = c.getContext("2d").getImageData(x0, 0, x1 - x0, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) {
        const [r, g, b, a] = [d[i], d[i + 1], d[i + 2], d[i + 3]];
        if (a > 0 && Math.max(r, g, b) - Math.min(r, g, b) > 60) n += 1;
      }
      return n;
    },
    [id, x0, x1],
  );
}

// A reach turning about a tilted axis: t, px, py, pz, qw, qx, qy, qz.
function poseCsv() {
  const n = [0.3, 0.2, 1].map((v) => v / Math.hypot(0.3, 0.2, 1));
  let csv = "t,px,py,pz,qw,qx,qy,qz\n";
  for (let k = 0; k <= 800; k++) {
    const t = k / 1000;
    const s = t / 0.8;
    const m = s * s * s * (10 - 15 * s + 6 * s * s);
    const a = 1.4 * m;
    const [c, sn] = [Math.cos(a / 2), Math.sin(a / 2)];
    csv += `${t},${0.2 + 0.5 * m},${0.3 + 0.3 * m + 0.1 * Math.sin(Math.PI * m)},${0.4 - 0.2 * m},${c},${n[0] * sn},${n[1] * sn},${n[2] * sn}\n`;
  }
  return csv;
}

test("a pose model: loaded, drawn from above with its frames and its orientation over time, played", async () => {
  consoleErrors.length = 0;
  fs.writeFileSync(path.join(work, "pose.csv"), poseCsv());
  const learned = dmp(["learn", "pose.csv", "-o", "pose.json", "--kind", "cartesian"]);
  assert.ok(learned.ok, learned.stderr);
  await page.setInputFiles("#load-model", path.join(work, "pose.json"));
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("Loaded pose.json"));
  let s = await state(() => ({ S: window.dmpState, status: document.getElementById("status").textContent }));
  assert.equal(s.S.error, "");
  assert.equal(s.S.info.kind, "cartesian pose");
  assert.match(s.status, /cartesian pose model, position \(px, py, pz\) \+ orientation \(qw, qx, qy, qz\)/);
  assert.equal(s.S.rollout.names.length, 19);
  assert.equal(s.S.rollout.command, "dmp rollout pose.json -o rollout.csv");
  // drawn: the path from above with 9 frames along it and at the start and goal poses;
  // the quaternion, ω and the angle to the goal over time; position, velocity and
  // acceleration per axis
  assert.ok(s.S.drawn.pose);
  assert.equal(s.S.drawn.path, s.S.rollout.t.length);
  assert.equal(s.S.drawn.triads, 11);
  for (const name of ["qw", "qx", "qy", "qz", "wx", "wy", "wz", "angle", "y px", "y pz", "ẏ py", "ÿ pz"]) {
    assert.ok(s.S.drawn.series.includes(name), `${name} drawn: ${s.S.drawn.series}`);
  }
  const third = 320;
  for (const [x0, x1, what] of [
    [0, third, "quaternion"],
    [third, 2 * third, "angular velocity"],
    [2 * third, 3 * third, "angle to the goal"],
  ]) {
    const n = await colouredPixels("forcing", x0, x1);
    assert.ok(n > 300, `${what} curves drawn (${n} coloured pixels)`);
  }
  assert.ok((await colouredPixels("states", 0, 960)) > 1500, "position plots drawn");
  assert.ok((await colouredPixels("path", 0, 640)) > 1500, "path and frames drawn");
  // the rollout ends at the learned goal pose, the quaternion stays unit
  const col = (r, n) => r.y[r.names.indexOf(n)];
  const g = s.S.info.goal;
  for (const [j, n] of ["px", "py", "pz", "qw", "qx", "qy", "qz"].entries()) close(lastOf(col(s.S.rollout, n)), g[j], 2e-3, `${n} end`);

  // a spherical obstacle at the path's height half way: the path keeps off it
  assert.equal(await page.locator("#add-obstacle").isDisabled(), false);
  await page.click("#add-obstacle");
  await settled();
  s = await state(() => ({ r: window.dmpState.rollout, o: window.dmpState.obstacles, error: window.dmpState.error }));
  assert.equal(s.error, "");
  const [ox, oy, rad, oz] = s.o[0];
  assert.match(s.r.command, new RegExp(`--obstacle ${ox},${oy},${oz},${rad}$`.replace(/\./g, "\\.")));
  let nearest = Infinity;
  for (let k = 0; k < s.r.t.length; k++) {
    nearest = Math.min(nearest, Math.hypot(col(s.r, "px")[k] - ox, col(s.r, "py")[k] - oy, col(s.r, "pz")[k] - oz));
  }
  assert.ok(nearest > 0.5 * rad, `the path keeps off the obstacle (closest ${nearest}, radius ${rad})`);

  // play with a goal switch and a hold; the CSV download is what dmp rollout writes (at
  // twice τ: time to catch the moving point on a busy machine)
  await page.locator("#tau").fill("1");
  await settled();
  assert.ok(await playSwitchAndHold(-50, 40, 300, 100), "the moving point was caught");
  await page.waitForFunction(() => window.dmpState.play && window.dmpState.play.done, null, { timeout: 15000 });
  await page.waitForTimeout(200);
  const run = await state(() => ({ play: window.dmpState.play, drawn: window.dmpState.drawn, error: window.dmpState.error, command: document.getElementById("command").textContent }));
  assert.equal(run.error, "");
  assert.ok(run.play.goal_at.length >= 1 && run.play.goal_at[0].goal.length === 7, "a 7-value goal switch");
  assert.ok(run.play.hold, "a hold was recorded");
  assert.equal(run.play.actual.length, 3, "the held point mass: the position");
  assert.match(run.command, /--tau 1\.6 .*--obstacle .* --goal-at .* --hold /);
  assert.equal(run.drawn.triads, 11);
  const csv = await download("#save-rollout");
  const out = path.join(work, "pose-cli.csv");
  const words = run.command.split(/\s+/);
  const r = dmp(words.slice(1).map((w) => (w === "rollout.csv" ? out : w)));
  assert.ok(r.ok, r.stderr);
  const a = fs.readFileSync(csv, "utf8");
  assert.equal(a, fs.readFileSync(out, "utf8"), "the downloaded CSV is dmp rollout's");
  assert.match(a.split("\n")[0], /,wz_d,px_a,py_a,pz_a,px_cmd,py_cmd,pz_cmd$/);
  assert.equal(a.trim().split("\n").length - 1, run.play.t.length);

  // learning a pose model on the page: the demo CSV, then a drawn stroke
  await page.selectOption("#kind", "cartesian");
  await page.setInputFiles("#load-demo", path.join(work, "pose.csv"));
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("Learned cartesian pose"));
  s = await state(() => ({ S: window.dmpState, cmd: document.getElementById("learn-command").textContent, status: document.getElementById("status").textContent }));
  assert.equal(s.S.error, "");
  assert.equal(s.cmd, "dmp learn pose.csv -o model.json --kind cartesian --basis 20 --regression least-squares --overlap 0.5");
  assert.match(s.status, /orientation RMSE [0-9.e-]+ rad/);
  assert.deepEqual(s.S.demo.names, ["px", "py", "pz", "qw", "qx", "qy", "qz"]);
  assert.equal(s.S.drawn.triads, 11);
  await drawStroke(reach, 30, 10);
  s = await state(() => ({ S: window.dmpState, status: document.getElementById("status").textContent }));
  assert.equal(s.S.error, "");
  assert.match(s.status, /^Learned cartesian pose model: position \(x, y, z\) \+ orientation/);
  assert.equal(s.S.drawn.triads, 11);
  // the stroke's direction turns the orientation about z only
  const q = s.S.rollout.y.slice(3, 7).map(lastOf);
  close(Math.hypot(q[1], q[2]), 0, 1e-6, "a turn about z only");
  close(lastOf(col(s.S.rollout, "x")), reach(1)[0], 0.01, "x end");
  assert.deepEqual(consoleErrors, [], "no console errors");
  await page.selectOption("#kind", "discrete");
  await settled();
});

test("screenshot", async () => {
  await page.reload();
  // a stroke, a dragged goal, an obstacle and a played run with a hold
  await drawStroke((s) => {
    const m = s * s * s * (10 - 15 * s + 6 * s * s);
    return [0.14 + 0.7 * m, 0.72 - 0.42 * m + 0.16 * Math.sin(2 * Math.PI * m)];
  }, 40, 12);
  const info = await state(() => window.dmpState.info);
  const [gx, gy] = await pixelOf(info.goal[0], info.goal[1]);
  await page.mouse.move(gx, gy);
  await page.mouse.down();
  await page.mouse.move(gx + 30, gy + 70, { steps: 6 });
  await page.mouse.up();
  await settled();
  await page.click("#add-obstacle");
  await settled();
  await page.click("#play");
  await page.waitForFunction(() => window.dmpState.play && window.dmpState.play.t.length > 250);
  assert.ok(await grabPoint(300));
  await page.waitForFunction(() => window.dmpState.play.done, null, { timeout: 15000 });
  await page.waitForTimeout(250);
  await writeScreenshot(SHOT);

  // a pose model: the reach turning about a tilted axis, a spherical obstacle on its path,
  // played (at twice τ) with a goal switch and a hold
  fs.writeFileSync(path.join(work, "pose.csv"), poseCsv());
  const learned = dmp(["learn", "pose.csv", "-o", "pose.json", "--kind", "cartesian"]);
  assert.ok(learned.ok, learned.stderr);
  await page.reload();
  await page.setInputFiles("#load-model", path.join(work, "pose.json"));
  await page.waitForFunction(() => document.getElementById("status").textContent.startsWith("Loaded pose.json"));
  await page.click("#add-obstacle");
  await settled();
  await page.locator("#tau").fill("1");
  await settled();
  await playAndSwitchGoal(-50, 40);
  await page.waitForTimeout(100);
  assert.ok(await grabPoint(300), "the moving point was caught");
  await page.waitForFunction(() => window.dmpState.play.done, null, { timeout: 15000 });
  await page.waitForTimeout(250);
  const s = await state(() => ({ error: window.dmpState.error, drawn: window.dmpState.drawn, play: window.dmpState.play, o: window.dmpState.obstacles }));
  assert.equal(s.error, "");
  assert.equal(s.drawn.triads, 11);
  assert.equal(s.o.length, 1);
  assert.ok(s.play.goal_at.length >= 1 && s.play.hold, "a goal switch and a hold were played");
  await writeScreenshot(SHOT_POSE);
});

async function writeScreenshot(file) {
  fs.mkdirSync(path.dirname(file), { recursive: true });
  await page.screenshot({ path: file, fullPage: true });
  assert.ok(fs.statSync(file).size > 20000);
  console.log(`screenshot: ${path.relative(root, file)}`);
}
