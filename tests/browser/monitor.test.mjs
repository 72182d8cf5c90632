// End-to-end tests of the VES monitor in Debian's headless Chromium (driven by playwright-core
// through /usr/bin/chromium; no browser download): the page against a recorded run and against
// a live simulation, screenshots to $VES_OUT (target/monitor/).
//
// Environment: VES_BIN (the release `ves`), VES_OUT (screenshot directory).
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { after, before, describe, test } from "node:test";
import { chromium } from "playwright-core";

const VES = process.env.VES_BIN;
const OUT = process.env.VES_OUT;
assert.ok(VES && fs.existsSync(VES), `VES_BIN=${VES} is not the ves binary`);
assert.ok(OUT, "VES_OUT not set");
fs.mkdirSync(OUT, { recursive: true });
const work = fs.mkdtempSync(path.join(os.tmpdir(), "ves-monitor-"));
// Page size (CSS px, 1 device px each); target/monitor/replay-page.png is the README's picture.
const VIEWPORT = { width: 1200, height: 700 };

// ------------------------------------------------------------------ helpers

const procs = new Set();

/** Starts `ves ARGS`; resolves when a stdout line matches `ready` (with the match). */
function start(args, ready) {
  const p = spawn(VES, args, { stdio: ["ignore", "pipe", "pipe"] });
  procs.add(p);
  p.out = "";
  p.err = "";
  p.on("exit", () => procs.delete(p));
  p.stderr.on("data", (d) => (p.err += d));
  const m = new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`ves ${args.join(" ")}: no ${ready} in 30 s\n${p.out}\n${p.err}`)), 30000);
    p.stdout.on("data", (d) => {
      p.out += d;
      const hit = ready && p.out.match(ready);
      if (hit) {
        clearTimeout(timer);
        resolve(hit);
      }
    });
    p.on("exit", (code) => {
      clearTimeout(timer);
      if (!ready) resolve(code);
      else reject(new Error(`ves ${args.join(" ")} exited (${code}) before ${ready}\n${p.out}\n${p.err}`));
    });
  });
  return { p, ready: m };
}

/** Runs `ves ARGS` to completion; resolves with stdout, rejects on a non-zero exit. */
function run(args) {
  return new Promise((resolve, reject) => {
    const p = spawn(VES, args, { stdio: ["ignore", "pipe", "pipe"] });
    let out = "";
    let err = "";
    p.stdout.on("data", (d) => (out += d));
    p.stderr.on("data", (d) => (err += d));
    p.on("exit", (code) => (code === 0 ? resolve(out) : reject(new Error(`ves ${args.join(" ")}: exit ${code}\n${err}`))));
  });
}

function stop(p, signal = "SIGINT") {
  return new Promise((resolve) => {
    if (p.exitCode !== null) return resolve(p.exitCode);
    p.once("exit", (code) => resolve(code));
    p.kill(signal);
  });
}

function readCsv(file) {
  const lines = fs.readFileSync(file, "utf8").trim().split("\n");
  const header = lines[0].split(",");
  const rows = lines.slice(1).map((l) => l.split(",").map(Number));
  const col = (name) => {
    const k = header.indexOf(name);
    assert.ok(k >= 0, `no column ${name} in ${file}`);
    return k;
  };
  return { header, rows, col };
}

/** The Fig. 12 scenario (the FMU's default) with some `key = value` lines replaced. */
async function scenario(name, replace) {
  let text = await run(["scenario", "show", "fig12"]);
  for (const [from, to] of replace) {
    assert.ok(text.includes(from), `default scenario lacks ${from}`);
    text = text.replace(from, to);
  }
  const file = path.join(work, name);
  fs.writeFileSync(file, text);
  return file;
}

let browser;
async function openPage(url) {
  const page = await browser.newPage();
  page.logs = [];
  page.on("console", (m) => page.logs.push(`${m.type()}: ${m.text()}`));
  page.on("pageerror", (e) => page.logs.push(`pageerror: ${e.message}`));
  await page.goto(url);
  return page;
}

/** Waits until process `p`'s stderr matches `re` (stderr and stdout arrive independently). */
async function stderrMatch(p, re, timeout = 10000) {
  const t0 = Date.now();
  while (!re.test(p.err)) {
    if (Date.now() - t0 > timeout) assert.match(p.err, re);
    await new Promise((r) => setTimeout(r, 20));
  }
}

async function until(page, what, fn, arg, timeout = 20000) {
  try {
    await page.waitForFunction(fn, arg, { timeout, polling: 50 });
  } catch (e) {
    const st = await page.evaluate(() => window.__ves && window.__ves.state()).catch(() => null);
    throw new Error(`${what}: not within ${timeout} ms; page state ${JSON.stringify(st)}\n${page.logs.join("\n")}`);
  }
}

const lum = (c) => 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
const dist = (a, b) => Math.abs(a[0] - b[0]) + Math.abs(a[1] - b[1]) + Math.abs(a[2] - b[2]);

/** The views are not blank: pixel statistics of both canvases. */
async function assertNotBlank(page) {
  const o = await page.evaluate(() => window.__ves.pixelStats("outside"));
  const e = await page.evaluate(() => window.__ves.pixelStats("endo"));
  assert.ok(o.width > 300 && o.height > 250, `outside canvas ${o.width}x${o.height}`);
  // Colon, scope, rings and arrows cover a good part of the outside view in many colours.
  assert.ok(o.drawn > 0.05, `outside view: only ${(100 * o.drawn).toFixed(1)} % drawn`);
  assert.ok(o.colours > 40 && o.std > 4, `outside view: ${o.colours} colours, std ${o.std.toFixed(1)}`);
  // The lit wall fills the endoscopic view, shaded from bright near to dark far.
  assert.ok(e.drawn > 0.3, `endoscopic view: only ${(100 * e.drawn).toFixed(1)} % drawn`);
  assert.ok(e.mean > 12 && e.std > 8 && e.colours > 60, `endoscopic view: mean ${e.mean.toFixed(1)}, std ${e.std.toFixed(1)}, ${e.colours} colours`);
  return { o, e };
}

/**
 * The scope is drawn where the data puts it: project node positions through the page's
 * camera; the pixel there is the scope's (dark) and changes when the scope alone is hidden,
 * while a pixel off the scope does not. One evaluation, so no frame arrives in between.
 * `nodes` null: nodes 5 and 2 of the frame the page shows.
 */
async function assertScopeAt(page, nodes, offScope) {
  const r = await page.evaluate(
    ({ nodes, offScope }) => {
      const v = window.__ves;
      const f = v.currentFrame();
      const pts = nodes || [f.nodes[5], f.nodes[2]];
      const shot = () => {
        const px = pts.map((p) => v.project("outside", p));
        const off = v.project("outside", offScope);
        return { px, on: px.map((q) => v.pixelAt("outside", q.x, q.y)), off: v.pixelAt("outside", off.x, off.y) };
      };
      ["arrows", "markers"].forEach((l) => v.setVisible(l, false));
      const a = shot();
      v.setVisible("scope", false);
      const b = shot();
      ["scope", "arrows", "markers"].forEach((l) => v.setVisible(l, true));
      return { a, b, time: f.time };
    },
    { nodes, offScope },
  );
  const { a, b } = r;
  a.px.forEach((q, i) => {
    const at = `point ${i} at (${q.x.toFixed(0)}, ${q.y.toFixed(0)})`;
    assert.ok(q.x > 0 && q.y > 0 && q.x < VIEWPORT.width / 2 && q.y < VIEWPORT.height, `${at} is off the canvas`);
    // The (black) scope darkens the pixel, and clearly.
    assert.ok(lum(a.on[i]) < lum(b.on[i]) - 15, `${at}: pixel ${a.on[i]} with the scope, ${b.on[i]} without`);
    assert.ok(dist(a.on[i], b.on[i]) > 40, `${at}: pixel ${a.on[i]} with the scope, ${b.on[i]} without`);
  });
  assert.ok(dist(a.off, b.off) < 6, `off the scope the pixel changed: ${a.off} vs ${b.off}`);
  return r;
}

/** Gauges show `row`'s values (data-value to `rel`, text as formatted). Replay: the page
 *  holds the CSV's numbers (exact); live: the stream's, which the CSV rounds to 10 digits. */
async function assertGauges(page, csv, row, rel = 1e-12) {
  const g = await page.evaluate(() =>
    Object.fromEntries(
      ["g-force", "g-torque", "g-depth", "g-roll", "g-contacts", "g-maxf"].map((id) => {
        const el = document.getElementById(id);
        return [id, { value: el.dataset.value, text: el.textContent }];
      }),
    ),
  );
  const want = [
    ["g-force", "handle_force", 1, 3],
    ["g-torque", "handle_torque", 1000, 2],
    ["g-depth", "insertion_depth", 100, 2],
    ["g-roll", "roll_angle", 180 / Math.PI, 1],
    ["g-maxf", "max_contact_force", 1, 3],
  ];
  for (const [id, colName, scale, digits] of want) {
    const v = row[csv.col(colName)];
    const shown = Number(g[id].value);
    assert.ok(Math.abs(shown - v) <= rel * Math.max(1, Math.abs(v)), `${id}: data-value ${g[id].value}, run ${v}`);
    assert.equal(g[id].text, (v * scale).toFixed(digits), `${id} text`);
  }
  assert.equal(Number(g["g-contacts"].value), row[csv.col("contact_count")], "contact count");
  return g;
}

async function screenshots(page, name) {
  await page.locator("#outside-view").screenshot({ path: path.join(OUT, `${name}-outside.png`) });
  await page.locator("#endo-view").screenshot({ path: path.join(OUT, `${name}-endoscopic.png`) });
  await page.screenshot({ path: path.join(OUT, `${name}-page.png`) });
}

// ------------------------------------------------------------------ setup

before(async () => {
  // A fresh profile every run (Playwright passes it as --user-data-dir).
  browser = await chromium.launchPersistentContext(fs.mkdtempSync(path.join(os.tmpdir(), "ves-chromium-")), {
    executablePath: "/usr/bin/chromium",
    headless: true,
    viewport: VIEWPORT,
    deviceScaleFactor: 1,
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
});

after(async () => {
  await browser?.close();
  for (const p of procs) p.kill("SIGKILL");
  fs.rmSync(work, { recursive: true, force: true });
});

// ------------------------------------------------------------------ replay

describe("replay of a recorded run", () => {
  let csvFile;
  let csv;
  let view;
  let page;

  before(async () => {
    // The Fig. 12 case (VES Fig. 12), 60 s, 601 rows.
    csvFile = path.join(work, "fig12.csv");
    await run(["run", "--case", "fig12", "--out", csvFile, "--quiet"]);
    csv = readCsv(csvFile);
    view = start(["view", csvFile, "--addr", "127.0.0.1:0"], /monitor +(http:\/\/\S+)/);
    const [, url] = await view.ready;
    page = await openPage(url);
  });
  after(async () => {
    await page?.close();
    if (view) await stop(view.p);
  });

  test("the recording arrives and the first frame is drawn", async () => {
    await until(page, "first frame", () => window.__ves.state().drawn > 0 && window.__ves.state().frames === window.__ves.state().total);
    const st = await page.evaluate(() => window.__ves.state());
    assert.equal(st.mode, "replay");
    assert.equal(st.frames, csv.rows.length);
    assert.equal(st.nodeCount, 6);
    assert.ok(st.hasColon, "no colon geometry");
    assert.equal(st.bannerLevel, "", `unexpected banner: ${st.banner}`);
  });

  test("in the bend at 35 s: not blank, scope where the run puts it, gauges show the run", async () => {
    const k = csv.rows.findIndex((r) => r[0] >= 35 - 1e-9);
    await page.evaluate((k) => window.__ves.seek(k), k);
    const st = await page.evaluate(() => window.__ves.state());
    assert.equal(st.index, k);
    assert.ok(Math.abs(st.time - csv.rows[k][0]) < 1e-12);
    await screenshots(page, "replay");
    await assertNotBlank(page);
    const row = csv.rows[k];
    const node = (i) => ["x", "y", "z"].map((c) => row[csv.col(`node_${i}_${c}`)]);
    // Off the scope: the colon's far end (the cap, at about (0.45, 0.43, 0)).
    await assertScopeAt(page, [node(5), node(3), node(2)], [0.45, 0.43, 0]);
    await assertGauges(page, csv, row);
    // The run is in contact there, and the page marks it.
    const states = [0, 1, 2, 3, 4, 5].map((i) => row[csv.col(`contact_${i}_state`)]);
    assert.ok(states.some((s) => s > 0), `no contact at 35 s: ${states}`);
    const unit = await page.textContent("#g-contacts-unit");
    assert.equal(unit, `nodes: ${states.filter((s) => s === 1).length} stick · ${states.filter((s) => s === 2).length} slip`);
  });

  test("play, pause and speed move through the run", async () => {
    await page.evaluate(() => window.__ves.seek(0));
    await page.selectOption("#speed", "2");
    await page.click("#play");
    const t0 = await page.evaluate(() => [performance.now(), window.__ves.state().time]);
    await page.waitForTimeout(3000);
    const t1 = await page.evaluate(() => [performance.now(), window.__ves.state().time]);
    await page.click("#play");
    // At 2x the run advances twice the page's clock. The time shown lags by up to one
    // animation frame (long on a loaded software renderer): 1 s of run time either way, and
    // 1x would be off by 3 s.
    const wall = (t1[0] - t0[0]) / 1000;
    const ran = t1[1] - t0[1];
    assert.ok(Math.abs(ran - 2 * wall) < 1 + 0.1 * 2 * wall, `${ran.toFixed(2)} s of the run in ${wall.toFixed(2)} s at 2x`);
    assert.ok(ran > 3, `the replay did not move: ${ran} s`);
    assert.equal((await page.evaluate(() => window.__ves.state())).playing, false, "not paused");
    const t2 = (await page.evaluate(() => window.__ves.state())).time;
    await page.waitForTimeout(300);
    assert.equal((await page.evaluate(() => window.__ves.state())).time, t2, "still moving after pause");
    assert.equal(await page.inputValue("#slider"), String((await page.evaluate(() => window.__ves.state())).index));
  });
});

describe("bad data", () => {
  test("a run without node columns shows why on the page", async () => {
    const scen = await scenario("nonodes.toml", [
      ["duration = 60.0", "duration = 0.5"],
      ['fields = ["handle", "wrench", "tip", "energy", "solver", "contacts", "nodes", "contact_vectors"]', 'fields = ["handle"]'],
    ]);
    const csvFile = path.join(work, "nonodes.csv");
    await run(["run", scen, "--out", csvFile, "--quiet"]);
    const v = start(["view", csvFile, "--addr", "127.0.0.1:0"], /monitor +(http:\/\/\S+)/);
    const [, url] = await v.ready;
    // stderr is a separate pipe: its data may arrive after stdout's "monitor" line.
    await stderrMatch(v.p, /no node position columns/);
    const page = await openPage(url);
    await until(page, "error banner", () => window.__ves.state().bannerLevel === "error");
    const st = await page.evaluate(() => window.__ves.state());
    assert.match(st.banner, /no node position columns \(node_0_x, node_0_y, node_0_z, …\)/);
    assert.match(st.banner, /add "nodes" and "contact_vectors" to `fields`/);
    assert.match(await page.textContent("#outside-overlay"), /no node position columns/);
    await page.screenshot({ path: path.join(OUT, "bad-data-page.png") });
    await page.close();
    await stop(v.p);
  });
});

// ------------------------------------------------------------------ live

describe("live stream from a running simulation", () => {
  let view;
  let port;
  let page;
  let scen;

  before(async () => {
    view = start(["view", "--live", "127.0.0.1:0"], /monitor +http:\/\/127\.0\.0\.1:(\d+)\//);
    [, port] = await view.ready;
    page = await openPage(`http://127.0.0.1:${port}/`);
    // Tip started in the bend so the wall is touched at once; 4 s in real time.
    scen = await scenario("live.toml", [
      ["duration = 60.0", "duration = 4.0"],
      ["initial_depth = 0.02", "initial_depth = 0.3"],
    ]);
  });
  after(async () => {
    await page?.close();
    if (view) await stop(view.p);
  });

  test("waits for a simulation, then shows its stream at >= 30 frames/s", async () => {
    await until(page, "waiting", () => window.__ves.state().link === "waiting");
    assert.match((await page.evaluate(() => window.__ves.state())).banner, /waiting for a simulation to stream to ws:\/\/127\.0\.0\.1:\d+\/ingest/);
    const csvFile = path.join(work, "live.csv");
    const sim = start(["run", scen, "--live", `127.0.0.1:${port}`, "--out", csvFile, "--quiet"], null);
    await until(page, "streaming", () => window.__ves.state().link === "streaming" && window.__ves.state().drawn > 0);
    const n0 = (await page.evaluate(() => window.__ves.state())).received;
    await page.waitForTimeout(1000);
    const n1 = (await page.evaluate(() => window.__ves.state())).received;
    assert.ok(n1 - n0 >= 30, `${n1 - n0} frames in 1 s`);
    // The endoscopic view of a streamed frame: once seen blank in one CI run of 2026-12-23
    // (0.0 % drawn, not reproduced in 3 reruns); it must be drawn within 5 s of streaming.
    await until(page, "endoscopic view drawn", () => window.__ves.pixelStats("endo").drawn > 0.3, null, 5000);
    await screenshots(page, "live");
    await assertNotBlank(page);
    // While streaming: the drawn scope is at the nodes of the frame the page holds.
    await assertScopeAt(page, null, [0.45, 0.43, 0]);
    assert.equal(await sim.ready, 0, `ves run --live failed: ${sim.p.err}`);
    // The run ended: the page says so and holds its last state, which is the CSV's last row.
    await until(page, "ended", () => window.__ves.state().link === "ended");
    const csv = readCsv(csvFile);
    const last = csv.rows[csv.rows.length - 1];
    const cur = await page.evaluate(() => window.__ves.currentFrame());
    assert.ok(Math.abs(cur.time - last[0]) < 1e-9, `last frame t = ${cur.time}, run ends at ${last[0]}`);
    for (let i = 0; i < 6; i++) {
      for (const [a, c] of ["x", "y", "z"].entries()) {
        assert.ok(Math.abs(cur.nodes[i][a] - last[csv.col(`node_${i}_${c}`)]) < 1e-9, `node ${i} ${c}`);
      }
    }
    await assertGauges(page, csv, last, 1e-9);
    assert.match(sim.p.out, /live +\d+ frames sent to ws:\/\/127\.0\.0\.1:\d+\/ingest/);
  });

  test("a simulation that dies is reported lost, and the next one is shown", async () => {
    const killed = start(["run", scen, "--live", `127.0.0.1:${port}`, "--out", path.join(work, "killed.csv"), "--quiet"], null);
    await until(page, "streaming again", () => window.__ves.state().link === "streaming");
    await page.waitForTimeout(300);
    killed.p.kill("SIGKILL");
    await until(page, "lost", () => window.__ves.state().link === "lost");
    assert.match((await page.evaluate(() => window.__ves.state())).banner, /stream lost at t = [\d.]+ s: the simulation disconnected/);
    const again = start(["run", scen, "--live", `127.0.0.1:${port}`, "--out", path.join(work, "again.csv"), "--quiet", "--pace", "4"], null);
    await until(page, "streaming after the loss", () => window.__ves.state().link === "streaming");
    assert.equal(await again.ready, 0);
  });

  test("the page reconnects when the monitor server comes back", async () => {
    await stop(view.p);
    await until(page, "disconnected", () => window.__ves.state().link === "disconnected");
    assert.match((await page.evaluate(() => window.__ves.state())).banner, /Connection to the monitor server lost/);
    view = start(["view", "--live", `127.0.0.1:${port}`], /monitor +http/);
    await view.ready;
    await until(page, "reconnected", () => window.__ves.state().link === "waiting", undefined, 15000);
    assert.equal((await page.evaluate(() => window.__ves.state())).bannerLevel !== "error", true);
  });
});
