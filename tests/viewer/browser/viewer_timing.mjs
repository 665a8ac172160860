// Timings of `pointvis view` in headless chromium (a measurement, not a test; speed lives outside
// the test suite): how long after the command starts the page first draws points and has the
// whole cloud, and the live-visibility answer (server compute, encode, the handler, the round
// trip seen by the page) over --requests views orbiting the home view.
// Run: node tests/viewer/browser/viewer_timing.mjs --pointvis build/cli/pointvis --cloud CLOUD [--requests 30]
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";

const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith("--") ? [...acc, [a.slice(2), all[i + 1]]] : acc), []));
if (!args.pointvis || !args.cloud) {
  console.error("usage: node viewer_timing.mjs --pointvis BIN --cloud CLOUD [--requests N] [--chromium PATH]");
  process.exit(2);
}
const here = path.dirname(fileURLToPath(import.meta.url));
const puppeteer = (await import(path.join(here, "node_modules/puppeteer-core/lib/esm/puppeteer/puppeteer-core.js"))).default;
const requests = parseInt(args.requests || "30", 10);
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "pointvis-viewer-timing-"));
const browser = await puppeteer.launch({
  executablePath: args.chromium || "/usr/bin/chromium", headless: true, userDataDir: path.join(tmp, "profile"),
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"], timeout: 60000,
});
const page = await browser.newPage();
await page.setViewport({ width: 1280, height: 720, deviceScaleFactor: 1 });
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2; };

const t0 = Date.now();
const child = spawn(args.pointvis, ["view", args.cloud, "--port", "0"], { stdio: ["ignore", "pipe", "pipe"] });
let out = "";
child.stderr.on("data", (d) => (out += d));
const url = await new Promise((resolve, reject) => {
  child.stdout.on("data", (d) => { out += d; const m = out.match(/open (http:\/\/\S+)/); if (m) resolve(m[1]); });
  child.on("exit", (code) => reject(new Error(`pointvis view exited with ${code}: ${out}`)));
});
const tUrl = Date.now() - t0;
// The server's stages as a client polling /api/scene sees them (besides the page).
const stages = {};
let polling = true;
const poll = (async () => {
  while (polling) {
    try {
      const s = await (await fetch(url + "api/scene")).json();
      if (!(s.stage in stages)) stages[s.stage] = { at: Date.now() - t0, prepared: s.ms_prepared, read: s.ms_read };
      if (s.stage === "complete" || s.stage === "failed") return;
    } catch (e) { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 20));
  }
})();
await page.goto(url, { waitUntil: "domcontentloaded" });
const tPage = Date.now() - t0;
let first = null;
for (;;) {
  const s = await page.evaluate(() => window.pointvisViewer && window.pointvisViewer.state());
  if (s && s.error) throw new Error(s.error);
  if (s && first === null && s.firstPointsMs !== null) first = { at: Date.now() - t0, page: s.firstPointsMs, chunk: s.firstChunkMs, loaded: s.loaded };
  if (s && s.allLoaded) break;
  await new Promise((r) => setTimeout(r, 10));
}
const tAll = Date.now() - t0;
polling = false;
await poll;
const scene = await page.evaluate(async () => (await fetch("/api/scene")).json());
console.log(`${args.cloud}: ${scene.points} points, ${scene.chunks.length} chunks; load average ${os.loadavg().map((x) => x.toFixed(1)).join(" ")}`);
console.log(`URL printed after ${tUrl} ms; page requested at ${tPage} ms`);
console.log(`first draw (${first.loaded} points) at ${first.at} ms after the command started (${first.page.toFixed(0)} ms after the page started; its chunk was on the GPU at ${first.chunk.toFixed(0)} ms)`);
for (const [name, v] of Object.entries(stages))
  console.log(`stage ${name}: seen at ${v.at} ms` + (v.prepared !== undefined ? ` (prepared in ${v.prepared.toFixed(0)} ms, of which reading the file ${v.read.toFixed(0)} ms)` : ""));
console.log(`server ready (complete) after ${scene.ms_prepared.toFixed(0)} ms of preparation; whole cloud on the page at ${tAll} ms`);

if (requests > 0) {
// Live visibility: the page's own camera, orbited a little each time (each answer is a fresh view).
const live = await page.evaluate(async (n) => {
  const v = window.pointvisViewer, rows = [];
  const home = v.cameraJson();
  for (let i = 0; i < n; ++i) {
    const c = JSON.parse(JSON.stringify(home));
    const a = (i / n) * 0.6 - 0.3, ca = Math.cos(a), sa = Math.sin(a);
    // Turn the camera about its own vertical axis: R' = Ry(a) R, t' = Ry(a) t (a rotation about the eye).
    const m = c.world_to_camera, R = [[m[0], m[1], m[2], m[3]], [m[4], m[5], m[6], m[7]], [m[8], m[9], m[10], m[11]]];
    const r0 = R[0].map((x, k) => ca * x + sa * R[2][k]), r2 = R[2].map((x, k) => -sa * R[0][k] + ca * x);
    c.world_to_camera = [...r0, ...R[1], ...r2, 0, 0, 0, 1];
    const t = performance.now();
    const r = await fetch("/api/visibility", { method: "POST", body: JSON.stringify(c) });
    const bits = await r.arrayBuffer();
    rows.push({ trip: performance.now() - t, ms: +r.headers.get("X-Pointvis-Ms"), encode: +r.headers.get("X-Pointvis-Encode-Ms"),
      wall: +r.headers.get("X-Pointvis-Wall-Ms"), bytes: bits.byteLength, visible: +r.headers.get("X-Pointvis-Visible") });
  }
  return { rows, width: home.width, height: home.height };
}, requests);
const col = (k) => live.rows.map((r) => r[k]);
console.log(`live visibility, ${requests} views of ${live.width}x${live.height}, medians: compute ${median(col("ms")).toFixed(1)} ms, ` +
  `encode ${median(col("encode")).toFixed(2)} ms, handler ${median(col("wall")).toFixed(1)} ms, round trip ${median(col("trip")).toFixed(1)} ms ` +
  `(${live.rows[0].bytes} bytes, ${median(col("visible"))} visible); load average ${os.loadavg().map((x) => x.toFixed(1)).join(" ")}`);
}
child.kill("SIGTERM");
await browser.close();
fs.rmSync(tmp, { recursive: true, force: true });
