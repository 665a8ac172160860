// `pointvis view` in a real browser: Debian's chromium, headless, driven by puppeteer-core (pinned
// in package.json / package-lock.json beside this file, installed by scripts/install-deps.sh).
//
// Scene known by construction: a red sphere (centre (0,0,0.5), radius 0.25) in front of a grey
// wall (z = 0, [-1,1]^2). Checks, each against rays cast here from the documented camera model:
//  1. from the frontal camera C0 with live visibility on, every sphere and wall pixel shows its
//     undimmed colour (the view sees what it shows);
//  2. holding C0's mask and moving to the side camera C1, wall pixels in the sphere's shadow from
//     C0 are dimmed and the rest of the wall is not;
//  3. the frusta of both cameras are drawn where their cameras are; clicking C1's flies there and
//     shows C1's mask (as the server computes it);
//  4. mouse, keyboard and touch move the view, R resets it;
//  5. "Save camera" downloads camera JSON that `pointvis visible --camera` accepts, and its mask
//     equals, point for point, the live mask the page showed for that view;
//  6. the static export (--export) opens from file:// and shows the same first view;
//  7. no console errors anywhere. Screenshots of the bundled dragon go to --docs when given.
// Exit 0 pass, 1 fail, 77 when chromium cannot start (ctest reports a skip, with the reason).
import { spawn, execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";

const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith("--") ? [...acc, [a.slice(2), all[i + 1]]] : acc), []));
const POINTVIS = args.pointvis, DATA = args.data, DOCS = args.docs;
const CHROMIUM = args.chromium || "/usr/bin/chromium";
if (!POINTVIS || !DATA) {
  console.error("usage: node viewer_browser_test.mjs --pointvis BIN --data DIR [--docs DIR] [--chromium PATH]");
  process.exit(2);
}
const here = path.dirname(fileURLToPath(import.meta.url));
let puppeteer;
try {
  puppeteer = (await import(path.join(here, "node_modules/puppeteer-core/lib/esm/puppeteer/puppeteer-core.js"))).default;
} catch (e) {
  console.error(`FAIL: puppeteer-core is not installed in ${here}/node_modules (scripts/install-deps.sh runs npm ci there): ${e.message}`);
  process.exit(1);
}

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "pointvis-viewer-test-"));
const W = 960, H = 640;
let failures = 0, checks = 0;
function check(ok, what, detail = "") {
  checks++;
  if (ok) console.log(`ok   ${what}`);
  else { failures++; console.log(`FAIL ${what} ${detail}`); }
}

// ---- scene -------------------------------------------------------------------------------------
const SPHERE = { c: [0, 0, 0.5], r: 0.25 };
function writeScene(file) {
  const lines = [];
  const n = 200;
  for (let j = 0; j < n; ++j)
    for (let i = 0; i < n; ++i) lines.push(`${(-1 + (2 * i) / (n - 1)).toFixed(6)} ${(-1 + (2 * j) / (n - 1)).toFixed(6)} 0 0 0 1 150 150 150`);
  const m = 20000, golden = Math.PI * (3 - Math.sqrt(5));
  for (let k = 0; k < m; ++k) {
    const y = 1 - (2 * k + 1) / m, r = Math.sqrt(1 - y * y), phi = k * golden;
    const d = [r * Math.cos(phi), y, r * Math.sin(phi)];
    const p = d.map((x, a) => SPHERE.c[a] + SPHERE.r * x);
    lines.push(`${p.map((x) => x.toFixed(6)).join(" ")} ${d.map((x) => x.toFixed(6)).join(" ")} 220 40 40`);
  }
  fs.writeFileSync(file, `ply\nformat ascii 1.0\nelement vertex ${lines.length}\nproperty float x\nproperty float y\nproperty float z\n` +
    `property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n${lines.join("\n")}\n`);
  return lines.map((l) => l.split(" ").slice(0, 3).map((x) => Math.fround(parseFloat(x))));
}

const sub = (a, b) => a.map((x, i) => x - b[i]);
const add = (a, b) => a.map((x, i) => x + b[i]);
const scale = (a, s) => a.map((x) => x * s);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const normalize = (a) => scale(a, 1 / Math.hypot(...a));

/// Camera JSON (intrinsics form) looking from eye at target, up +y, for the page's canvas size.
function lookAt(eye, target, fovDeg) {
  const f = normalize(sub(target, eye)), r = normalize(cross(f, [0, 1, 0])), d = cross(f, r);
  const fy = H / 2 / Math.tan((fovDeg * Math.PI) / 360);
  const t = [r, d, f].map((row) => -dot(row, eye));
  return { width: W, height: H, fx: fy, fy, cx: W / 2, cy: H / 2, world_to_camera: [...r, t[0], ...d, t[1], ...f, t[2], 0, 0, 0, 1] };
}
function cameraFrame(c) {
  const m = c.world_to_camera;
  const R = [[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]];
  const t = [m[3], m[7], m[11]];
  const eye = [0, 1, 2].map((j) => -(R[0][j] * t[0] + R[1][j] * t[1] + R[2][j] * t[2]));
  return { R, eye };
}
/// camera.h's projection: u = fx x / z + cx, v = fy y / z + cy in the OpenCV frame.
function project(c, p) {
  const { R } = cameraFrame(c), m = c.world_to_camera;
  const q = [0, 1, 2].map((i) => dot(R[i], p) + m[4 * i + 3]);
  if (q[2] <= 0) return null;
  return [(c.fx * q[0]) / q[2] + c.cx, (c.fy * q[1]) / q[2] + c.cy];
}
/// The first surface the ray through pixel centre (i + 0.5, j + 0.5) meets.
function castRay(c, i, j) {
  const { R, eye } = cameraFrame(c);
  const x = (i + 0.5 - c.cx) / c.fx, y = (j + 0.5 - c.cy) / c.fy;
  const dir = normalize([0, 1, 2].map((k) => R[0][k] * x + R[1][k] * y + R[2][k]));
  const oc = sub(eye, SPHERE.c), b = dot(oc, dir), disc = b * b - (dot(oc, oc) - SPHERE.r * SPHERE.r);
  let sphereT = Infinity;
  if (disc >= 0) sphereT = -b - Math.sqrt(disc);
  const wallT = dir[2] !== 0 ? -eye[2] / dir[2] : Infinity;
  const wallP = add(eye, scale(dir, wallT));
  const onWall = wallT > 0 && Math.abs(wallP[0]) <= 1 && Math.abs(wallP[1]) <= 1;
  // How close the ray passes to the sphere's silhouette, in world units at the hit (for margins).
  const rim = Math.abs(Math.sqrt(Math.max(0, dot(oc, oc) - b * b)) - SPHERE.r);
  const wallEdge = Math.min(1 - Math.abs(wallP[0]), 1 - Math.abs(wallP[1]));
  if (sphereT > 0 && sphereT < Infinity && (!onWall || sphereT < wallT)) return { what: "sphere", p: add(eye, scale(dir, sphereT)), rim, eye };
  if (onWall) return { what: "wall", p: wallP, rim, wallEdge, eye };
  return { what: "background", rim, eye };
}
/// Clearance of the sight line from `eye` to p past the sphere (< 0: the sphere blocks it).
function clearance(eye, p) {
  const d = sub(p, eye), t = Math.max(0, Math.min(1, dot(sub(SPHERE.c, eye), d) / dot(d, d)));
  return Math.hypot(...sub(add(eye, scale(d, t)), SPHERE.c)) - SPHERE.r;
}

const isRed = (px) => px[0] > 170 && px[1] < 70 && px[2] < 70;
const isGrey = (px, level, tol) => px.every((v, k) => k > 2 || Math.abs(v - level) <= tol);

// ---- browser and server ----------------------------------------------------------------------------
function startServer(cloud, extra = []) {
  return new Promise((resolve, reject) => {
    const child = spawn(POINTVIS, ["view", cloud, "--port", "0", ...extra], { stdio: ["ignore", "pipe", "pipe"] });
    let out = "";
    const timer = setTimeout(() => reject(new Error("pointvis view printed no URL in 120 s: " + out)), 120000);
    child.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/open (http:\/\/\S+)/);
      if (m) { clearTimeout(timer); resolve({ child, url: m[1] }); }
    });
    child.stderr.on("data", (d) => (out += d));
    child.on("exit", (code) => reject(new Error(`pointvis view exited with ${code}: ${out}`)));
  });
}

let browser;
try {
  browser = await puppeteer.launch({
    executablePath: CHROMIUM, headless: true, userDataDir: path.join(tmp, "profile"),
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
      "--disable-component-update", "--disable-sync", `--user-data-dir=${path.join(tmp, "profile")}`],
    timeout: 60000,
  });
} catch (e) {
  console.log(`SKIP: chromium cannot start (${CHROMIUM}): ${String(e.message).split("\n")[0]}`);
  process.exit(77);
}

const consoleErrors = [];
async function openPage(url) {
  const page = await browser.newPage();
  await page.setViewport({ width: W, height: H, deviceScaleFactor: 1, hasTouch: true });
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(`${url}: ${m.text()}`); });
  page.on("pageerror", (e) => consoleErrors.push(`${url}: ${e.message}`));
  await page.goto(url, { waitUntil: "load", timeout: 60000 });
  await page.waitForFunction(() => window.pointvisViewer && window.pointvisViewer.state().allLoaded, { timeout: 60000 });
  return page;
}
const viewerState = (page) => page.evaluate(() => window.pointvisViewer.state());
async function settle(page) {
  // The view is still, no mask request is in flight and the last one answered the current view.
  await page.waitForFunction(() => {
    const s = window.pointvisViewer.state();
    const live = document.getElementById("live").checked && !document.getElementById("hold").checked;
    return !s.animating && !s.live.inFlight && (!live || (s.dimSource === "live" && s.live.sentVersion === s.viewVersion));
  }, { timeout: 30000, polling: 50 });
}
async function pixels(page) {
  const p = await page.evaluate(() => window.pointvisViewer.readPixels());
  const bytes = Buffer.from(p.rgba, "base64");
  return { width: p.width, height: p.height, at: (i, j) => { const o = 4 * (j * p.width + i); return [bytes[o], bytes[o + 1], bytes[o + 2]]; } };
}
async function select(page, id, value) {
  await page.select("#" + id, value);
}
async function setChecked(page, id, on) {
  if ((await page.$eval("#" + id, (e) => e.checked)) !== on) await page.click("#" + id);
}

const C0 = lookAt([0, 0, 3], [0, 0, 0], 50);
const C1 = lookAt([1.9, 0.5, 2.2], [0, 0, 0.1], 50);
const children = [];
try {
  const cloud = path.join(tmp, "sphere_wall.ply");
  const filePositions = writeScene(cloud);
  fs.writeFileSync(path.join(tmp, "cams.json"), JSON.stringify([C0, C1]));
  const server = await startServer(cloud, ["--cameras", path.join(tmp, "cams.json")]);
  children.push(server.child);
  const page = await openPage(server.url);
  const home = await page.evaluate(() => window.pointvisViewer.cameraJson());
  check((await viewerState(page)).loaded === filePositions.length, "the page loads every point", JSON.stringify(await viewerState(page)));

  // 1. Live visibility from C0: nothing the view shows is dimmed.
  await select(page, "lighting", "none");
  await page.evaluate((c) => window.pointvisViewer.setCamera(c), C0);
  await setChecked(page, "live", true);
  await settle(page);
  const liveInfo = await page.$eval("#visibility-info", (e) => e.textContent);
  check(/ms on the server/.test(liveInfo), "live visibility shows the server's compute time", liveInfo);
  let img = await pixels(page);
  let stats = { sphere: 0, sphereOk: 0, wall: 0, wallOk: 0 };
  for (let j = 0; j < H; j += 2)
    for (let i = 0; i < W; i += 2) {
      const hit = castRay(C0, i, j), px = img.at(i, j);
      if (hit.rim < 0.02 || (hit.what === "wall" && hit.wallEdge < 0.03)) continue;
      if (hit.what === "sphere") { stats.sphere++; stats.sphereOk += isRed(px); }
      if (hit.what === "wall") { stats.wall++; stats.wallOk += isGrey(px, 150, 12); }
    }
  check(stats.sphere > 1000 && stats.sphereOk >= 0.98 * stats.sphere, "C0, live: sphere pixels red, not dimmed", JSON.stringify(stats));
  check(stats.wall > 10000 && stats.wallOk >= 0.98 * stats.wall, "C0, live: wall pixels grey, not dimmed", JSON.stringify(stats));
  await page.screenshot({ path: path.join(tmp, "live_c0.png") });

  // 2. Hold C0's mask, move to C1: the sphere's shadow on the wall (from C0) is dimmed, the rest not.
  await setChecked(page, "hold", true);
  await page.evaluate((c) => window.pointvisViewer.setCamera(c), C1);
  await settle(page);
  img = await pixels(page);
  const eye0 = cameraFrame(C0).eye;
  stats = { shadow: 0, shadowDim: 0, lit: 0, litBright: 0 };
  for (let j = 0; j < H; j += 2)
    for (let i = 0; i < W; i += 2) {
      const hit = castRay(C1, i, j);
      if (hit.what !== "wall" || hit.rim < 0.02 || hit.wallEdge < 0.03) continue;
      const c = clearance(eye0, hit.p), px = img.at(i, j);
      if (c < -0.03) { stats.shadow++; stats.shadowDim += isGrey(px, 45, 12); }
      if (c > 0.03) { stats.lit++; stats.litBright += isGrey(px, 150, 12); }
    }
  check(stats.shadow > 500 && stats.shadowDim >= 0.97 * stats.shadow, "C1 with C0's mask held: wall behind the sphere dimmed", JSON.stringify(stats));
  check(stats.lit > 10000 && stats.litBright >= 0.97 * stats.lit, "C1 with C0's mask held: the rest of the wall not dimmed", JSON.stringify(stats));
  await page.screenshot({ path: path.join(tmp, "held_c0_from_c1.png") });

  // 3. Frusta, seen from an overview; then a click on C1's flies there and shows its mask.
  await setChecked(page, "hold", false);
  await setChecked(page, "live", false);
  const overview = lookAt([3.2, 2.2, 5.5], [0.4, 0.2, 1.0], 50);
  await page.evaluate((c) => window.pointvisViewer.setCamera(c), overview);
  await settle(page);
  img = await pixels(page);
  const isFrustum = (px) => px[0] > 200 && px[1] > 150 && px[2] < 100;
  let clickAt = null;
  for (const [k, cam] of [[0, C0], [1, C1]]) {
    const segments = await page.evaluate((k) => window.pointvisViewer.frustumSegments(k), k);
    const { eye, R } = cameraFrame(cam);
    check(Math.hypot(...sub(segments[0][0], eye)) < 1e-6, `frustum ${k} starts at its camera's eye`);
    const farCentre = scale(add(segments[0][1], segments[4][1]), 0.5);
    check(dot(normalize(sub(farCentre, eye)), R[2]) > 0.999, `frustum ${k} opens along its camera's view direction`);
    let samples = 0, drawn = 0;
    for (const [a, b] of segments)
      for (let t = 0.1; t <= 0.9; t += 0.1) {
        const s = project(overview, add(a, scale(sub(b, a), t)));
        if (!s || s[0] < 260 || s[0] >= W - 2 || s[1] < 2 || s[1] >= H - 2) continue;
        samples++;
        let found = false;
        for (let dj = -2; dj <= 2 && !found; ++dj)
          for (let di = -2; di <= 2 && !found; ++di) found = isFrustum(img.at(Math.floor(s[0]) + di, Math.floor(s[1]) + dj));
        drawn += found;
        if (k === 1 && found && !clickAt && t > 0.45 && t < 0.55) clickAt = s;
      }
    check(samples > 20 && drawn >= 0.9 * samples, `frustum ${k} drawn where camera ${k} is`, `${drawn} of ${samples}`);
  }
  await page.screenshot({ path: path.join(tmp, "frusta.png") });
  check(!!clickAt, "a point on frustum 1 to click");
  if (clickAt) {
    await page.mouse.click(clickAt[0], clickAt[1]);
    await page.waitForFunction(() => { const s = window.pointvisViewer.state(); return s.selectedCamera === 1 && !s.animating && s.dimSource === "camera 1"; }, { timeout: 20000 });
    const now = await page.evaluate(() => window.pointvisViewer.cameraJson());
    const poseError = Math.max(...now.world_to_camera.map((x, i) => Math.abs(x - C1.world_to_camera[i])));
    check(poseError < 1e-6, "clicking frustum 1 flies to camera 1", `pose differs by ${poseError}`);
    const info = await page.$eval("#visibility-info", (e) => e.textContent);
    const serverVisible = await page.evaluate(async () => (await fetch("/api/cameras/1/mask")).headers.get("X-Pointvis-Visible"));
    check(info.includes(`${Number(serverVisible).toLocaleString("en-US")} of`), "the page shows camera 1's mask", `${info} / server ${serverVisible}`);
    await page.screenshot({ path: path.join(tmp, "clicked_c1.png") });
  }

  // 4. Mouse, keyboard, touch; reset.
  await page.evaluate((c) => window.pointvisViewer.setCamera(c), C0);
  const before = await page.evaluate(() => window.pointvisViewer.cameraJson());
  await page.mouse.move(600, 300);
  await page.mouse.down();
  await page.mouse.move(680, 260, { steps: 5 });
  await page.mouse.up();
  const dragged = await page.evaluate(() => window.pointvisViewer.cameraJson());
  check(dragged.world_to_camera.some((x, i) => Math.abs(x - before.world_to_camera[i]) > 1e-3), "a mouse drag orbits");
  await page.focus("#view");
  await page.keyboard.press("ArrowLeft");
  const keyed = await page.evaluate(() => window.pointvisViewer.cameraJson());
  check(keyed.world_to_camera.some((x, i) => Math.abs(x - dragged.world_to_camera[i]) > 1e-3), "an arrow key orbits");
  const eyeDistance = (c) => Math.hypot(...cameraFrame(c).eye);
  const client = await page.createCDPSession();
  await client.send("Input.dispatchTouchEvent", { type: "touchStart", touchPoints: [{ x: 500, y: 320, id: 1 }, { x: 700, y: 320, id: 2 }] });
  await client.send("Input.dispatchTouchEvent", { type: "touchMove", touchPoints: [{ x: 450, y: 320, id: 1 }, { x: 750, y: 320, id: 2 }] });
  await client.send("Input.dispatchTouchEvent", { type: "touchMove", touchPoints: [{ x: 400, y: 320, id: 1 }, { x: 800, y: 320, id: 2 }] });
  await client.send("Input.dispatchTouchEvent", { type: "touchEnd", touchPoints: [] });
  const pinched = await page.evaluate(() => window.pointvisViewer.cameraJson());
  check(eyeDistance(pinched) < eyeDistance(keyed) - 0.05, "a two-finger spread zooms in", `${eyeDistance(keyed)} -> ${eyeDistance(pinched)}`);
  await page.keyboard.press("r");
  const reset = await page.evaluate(() => window.pointvisViewer.cameraJson());
  check(reset.world_to_camera.every((x, i) => Math.abs(x - home.world_to_camera[i]) < 1e-9), "R resets the view");

  // 5. Save camera -> pointvis visible --camera: the same mask the page showed for that view.
  await page.mouse.move(600, 300);
  await page.mouse.down();
  await page.mouse.move(560, 330, { steps: 4 });
  await page.mouse.up();
  await setChecked(page, "live", true);
  await settle(page);
  const downloads = path.join(tmp, "downloads");
  fs.mkdirSync(downloads);
  await client.send("Browser.setDownloadBehavior", { behavior: "allow", downloadPath: downloads });
  await page.click("#save-camera");
  const saved = path.join(downloads, "camera.json");
  // Chrome may create the file before it has written it (CI once read it empty), so wait until
  // what is there parses, not only until it exists.
  const readSaved = () => {
    try {
      return JSON.parse(fs.readFileSync(saved, "utf8"));
    } catch {
      return undefined;
    }
  };
  let savedCamera = readSaved();
  for (let i = 0; i < 200 && savedCamera === undefined; ++i) {
    await new Promise((r) => setTimeout(r, 100));
    savedCamera = readSaved();
  }
  check(savedCamera !== undefined, "save camera downloads camera.json",
        fs.existsSync(saved) ? `it holds ${JSON.stringify(fs.readFileSync(saved, "utf8").slice(0, 80))} after 20 s` : "no file after 20 s");
  const shown = await page.evaluate(() => window.pointvisViewer.state().live.camera);
  check(JSON.stringify(savedCamera) === JSON.stringify(shown), "the saved camera is the one the shown mask was computed for");
  execFileSync(POINTVIS, ["visible", cloud, "--camera", saved, "--mask", path.join(tmp, "saved.mask"), "--quiet"]);
  const cliMask = fs.readFileSync(path.join(tmp, "saved.mask"), "utf8").trim().split("\n").map(Number);
  // The page's mask is in the server's progressive order; match its points to the file's by position.
  const pageMask = await page.evaluate(async (cam) => {
    const r = await fetch("/api/visibility", { method: "POST", body: JSON.stringify(cam) });
    const bits = new Uint8Array(await r.arrayBuffer());
    const scene = await (await fetch("/api/scene")).json();
    const positions = [];
    for (let k = 0; k < scene.chunks.length; ++k)
      for (const x of new Float32Array(await (await fetch(`/api/points/${k}/positions`)).arrayBuffer())) positions.push(x);
    return { bits: Array.from(bits), positions };
  }, savedCamera);
  const fileIndex = new Map(filePositions.map((p, i) => [p.join(","), i]));
  let compared = 0, differ = 0;
  for (let j = 0; j * 3 < pageMask.positions.length; ++j) {
    const i = fileIndex.get(pageMask.positions.slice(3 * j, 3 * j + 3).join(","));
    if (i === undefined) continue;
    compared++;
    differ += ((pageMask.bits[j >> 3] >> (j & 7)) & 1) !== cliMask[i];
  }
  check(compared === filePositions.length && differ === 0, "pointvis visible --camera SAVED gives the page's mask", `${differ} of ${compared} differ`);

  // 6. The static export opens from file:// and shows the same view.
  const exportDir = path.join(tmp, "export");
  execFileSync(POINTVIS, ["view", cloud, "--cameras", path.join(tmp, "cams.json"), "--export", exportDir, "--quiet"]);
  const exported = await openPage("file://" + path.join(exportDir, "index.html"));
  await select(exported, "lighting", "none");
  await exported.evaluate((c) => window.pointvisViewer.setCamera(c), C0);
  await settle(exported);
  img = await pixels(exported);
  stats = { sphere: 0, sphereOk: 0, wall: 0, wallOk: 0 };
  for (let j = 0; j < H; j += 4)
    for (let i = 0; i < W; i += 4) {
      const hit = castRay(C0, i, j), px = img.at(i, j);
      if (hit.rim < 0.02 || (hit.what === "wall" && hit.wallEdge < 0.03)) continue;
      if (hit.what === "sphere") { stats.sphere++; stats.sphereOk += isRed(px); }
      if (hit.what === "wall") { stats.wall++; stats.wallOk += isGrey(px, 150, 12); }
    }
  check(stats.sphere > 200 && stats.sphereOk >= 0.98 * stats.sphere && stats.wallOk >= 0.98 * stats.wall, "the static export shows the scene from file://", JSON.stringify(stats));
  await exported.evaluate(() => window.pointvisViewer.selectCamera(0, false));
  await exported.waitForFunction(() => window.pointvisViewer.state().dimSource === "camera 0", { timeout: 20000 });
  check(true, "the static export shows a camera's precomputed mask");
  await exported.close();

  // 7. The dragon, for the docs: cameras around it, one clicked, its mask held while orbiting.
  if (DOCS) {
    fs.mkdirSync(DOCS, { recursive: true });
    const dragon = path.join(DATA, "dragon_res2.ply");
    const centre = [-0.006, 0.125, -0.005];
    const cams = [0, 1, 2, 3, 4].map((k) => {
      const a = (k / 5) * 2 * Math.PI;
      return lookAt([centre[0] + 0.32 * Math.sin(a), centre[1] + 0.08, centre[2] + 0.32 * Math.cos(a)], centre, 40);
    });
    fs.writeFileSync(path.join(tmp, "dragon_cams.json"), JSON.stringify(cams));
    const ds = await startServer(dragon, ["--cameras", path.join(tmp, "dragon_cams.json")]);
    children.push(ds.child);
    const dp = await openPage(ds.url);
    const far = lookAt([0.4, 0.55, 0.8], add(centre, [-0.09, 0, 0]), 40);
    await dp.evaluate((c) => window.pointvisViewer.setCamera(c), far);
    await settle(dp);
    await dp.screenshot({ path: path.join(DOCS, "viewer_dragon_cameras.png") });
    await dp.evaluate(() => window.pointvisViewer.selectCamera(0, false));
    await dp.waitForFunction(() => { const s = window.pointvisViewer.state(); return s.dimSource === "camera 0" && !s.animating; }, { timeout: 20000 });
    await dp.screenshot({ path: path.join(DOCS, "viewer_dragon_camera0.png") });
    // Orbit 70 degrees away holding camera 0's mask: what camera 0 does not see is dimmed.
    const side = lookAt([centre[0] + 0.32 * Math.sin(1.2), centre[1] + 0.12, centre[2] + 0.32 * Math.cos(1.2)], centre, 40);
    await dp.evaluate((c) => window.pointvisViewer.setCamera(c), side);
    await settle(dp);
    await dp.screenshot({ path: path.join(DOCS, "viewer_dragon_mask_orbit.png") });
    await setChecked(dp, "live", true);
    await settle(dp);
    await dp.screenshot({ path: path.join(DOCS, "viewer_dragon_live.png") });
    const dragonLive = (await viewerState(dp)).live;
    console.log(`dragon live visibility: ${dragonLive.ms} ms on the server, ${dragonLive.roundTripMs.toFixed(1)} ms round trip`);
    fs.copyFileSync(path.join(tmp, "held_c0_from_c1.png"), path.join(DOCS, "viewer_sphere_wall_held.png"));
    await dp.close();
  }
  check(consoleErrors.length === 0, "no console errors", consoleErrors.join("\n"));
} catch (e) {
  failures++;
  console.log("FAIL " + (e.stack || e));
} finally {
  await browser.close();
  for (const c of children) c.kill("SIGTERM");
  if (failures === 0) fs.rmSync(tmp, { recursive: true, force: true });
  else console.log(`artifacts kept in ${tmp}`);
}
console.log(`${checks - failures} passed, ${failures} failed`);
process.exit(failures ? 1 : 0);
