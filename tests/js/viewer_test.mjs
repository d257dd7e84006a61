// The browser viewer in a real browser: Debian's headless Chromium (WebGL through SwiftShader)
// driven by puppeteer-core, against the real guffd serving the bundled viewer (docs/viewer.md).
//
//   node tests/js/viewer_test.mjs --bin BUILD/bin --node-modules BUILD/web-node/node_modules [--chromium PATH]
//                                 [--figures DIR]   (or GUFF_VIEWER_FIGURES=DIR: rewrite the README's pictures)
//
// Exits 77 (ctest: skipped) with a message when Chromium, the npm modules or the bundle are missing.
// Waits are counted in received frames and server time, never wall-clock windows; each wait has
// a generous deadline that only guards against a hang.
import { spawn, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, writeFileSync, mkdtempSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';

import { makeApng } from './apng.mjs';

const args = Object.fromEntries(
  process.argv.slice(2).reduce((acc, a, i, all) => (a.startsWith('--') ? [...acc, [a.slice(2), all[i + 1]]] : acc), []),
);
const bin = resolve(args.bin ?? 'build/release/bin');
const nodeModules = resolve(args['node-modules'] ?? join(bin, '..', 'web-node', 'node_modules'));
const chromium = args.chromium ?? ['/usr/bin/chromium', '/usr/bin/chromium-browser'].find((p) => existsSync(p));
const figures = args.figures ?? process.env.GUFF_VIEWER_FIGURES;
const webRoot = join(bin, '..', 'share', 'guff', 'web');

function skip(why) {
  console.log(`JsViewer.Browser skipped: ${why}`);
  process.exit(77);
}
if (!chromium || !existsSync(chromium)) skip('no chromium (tools/install-deps.sh installs Debian\'s chromium)');
if (!existsSync(join(nodeModules, 'puppeteer-core'))) skip(`no puppeteer-core in ${nodeModules} (the build's npm ci)`);
if (!existsSync(join(webRoot, 'index.html'))) skip(`the viewer is not bundled (${webRoot}: node and npm at build time)`);
const puppeteer = createRequire(join(nodeModules, 'x.js'))('puppeteer-core');

// ---- guffd ---------------------------------------------------------------------------------------
async function startGuffd(extra) {
  const child = spawn(join(bin, 'guffd'), ['--listen', '127.0.0.1:0', '--http', '127.0.0.1:0', '--log-level', 'warn', ...extra], {
    stdio: ['ignore', 'pipe', 'inherit'],
  });
  let out = '';
  const ready = await new Promise((res) => {
    const timer = setTimeout(() => res(false), 60000);
    child.stdout.on('data', (d) => {
      out += d;
      if (/listening on \S+\n/.test(out)) {
        clearTimeout(timer);
        res(true);
      }
    });
    child.on('exit', () => res(false));
  });
  if (!ready) throw new Error(`guffd did not start: ${out}`);
  return {
    child,
    grpc: /listening on (\S+)/.exec(out)[1],
    url: /viewer at (\S+)/.exec(out)[1],
    stop: () => new Promise((res) => {
      child.on('exit', (code) => res(code));
      child.kill('SIGTERM');
    }),
  };
}

function guff(...cmd) {
  const r = spawnSync(join(bin, 'guff'), cmd, { encoding: 'utf8' });
  if (r.status !== 0) throw new Error(`guff ${cmd.join(' ')}: ${r.stderr}`);
  return r.stdout.trim();
}

// ---- checks --------------------------------------------------------------------------------------
let passed = 0;
let failed = 0;
function check(ok, what) {
  if (ok) ++passed;
  else ++failed;
  console.log(`${ok ? 'PASS' : 'FAIL'} ${what}`);
  return ok;
}

async function until(page, fn, arg, what, seconds = 60) {
  try {
    await page.waitForFunction(fn, { timeout: seconds * 1000, polling: 50 }, arg);
    return true;
  } catch {
    return check(false, `${what} (still not true after ${seconds} s)`);
  }
}

// The screen rectangle (drawing-buffer pixels, y down) of a world box, from the capture's
// view-projection; null when it is not all in front of the camera.
function project(vp, x, y, z, width, height) {
  const cx = vp[0] * x + vp[4] * y + vp[8] * z + vp[12];
  const cy = vp[1] * x + vp[5] * y + vp[9] * z + vp[13];
  const cw = vp[3] * x + vp[7] * y + vp[11] * z + vp[15];
  if (cw <= 0) return null;
  return [((cx / cw + 1) / 2) * width, ((1 - cy / cw) / 2) * height];
}

const R = 45; // characters.js BODY_RADIUS / BODY_HEIGHT: the box a soldier stays within
const H = 80;
function boxOf(capture, chars) {
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const c of chars)
    for (const dx of [-R, R]) for (const dy of [-R, R]) for (const z of [0, H]) {
      const p = project(capture.viewProjection, c.x + dx, c.y + dy, c.z + z, capture.width, capture.height);
      if (!p) return null;
      x0 = Math.min(x0, p[0]); y0 = Math.min(y0, p[1]); x1 = Math.max(x1, p[0]); y1 = Math.max(y1, p[1]);
    }
  const clamp = (v, hi) => Math.max(0, Math.min(hi, Math.round(v)));
  const box = [clamp(x0, capture.width), clamp(y0, capture.height), clamp(x1, capture.width), clamp(y1, capture.height)];
  return box[2] - box[0] >= 4 && box[3] - box[1] >= 4 ? box : null;
}

// Whether a soldier shows in `box`: at least 2 % of the box's pixels (and 12) differ from the same view
// without the characters. A fraction, not a count: the camera frames all soldiers, so as they wander
// apart each one covers fewer pixels (a soldier fills 5-10 % of its upright box at any size).
function shows(bg, fg, box) {
  if (!box) return { ok: false, n: 0, area: 0 };
  const n = differing(bg, fg, box);
  const area = (box[2] - box[0]) * (box[3] - box[1]);
  return { ok: n >= Math.max(12, 0.02 * area), n, area };
}

// Pixels inside `box` (y down) where two captures differ by more than `threshold` in a channel.
function differing(a, b, box, threshold = 24) {
  const pa = Buffer.from(a.rgba, 'base64');
  const pb = Buffer.from(b.rgba, 'base64');
  let n = 0;
  for (let y = box[1]; y < box[3]; ++y) {
    const row = a.height - 1 - y; // readPixels rows are bottom-up
    for (let x = box[0]; x < box[2]; ++x) {
      const i = 4 * (row * a.width + x);
      if (Math.abs(pa[i] - pb[i]) > threshold || Math.abs(pa[i + 1] - pb[i + 1]) > threshold ||
          Math.abs(pa[i + 2] - pb[i + 2]) > threshold) ++n;
    }
  }
  return n;
}

const frames = (page) => page.evaluate(() => window.guffViewer.frames);
const waitFrames = (page, n, what) => until(page, (k) => window.guffViewer.frames >= k, n, what);

async function openPage(browser, url, errors) {
  const page = await browser.newPage();
  await page.setViewport({ width: 960, height: 540, deviceScaleFactor: 1 });
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()}`));
  await page.goto(url, { waitUntil: 'load' });
  return page;
}

// ---- the run -------------------------------------------------------------------------------------
const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
         '--disable-dev-shm-usage', '--disable-background-timer-throttling', '--disable-renderer-backgrounding'],
});
const servers = [];
try {
  // Four soldiers of the test's own (no demo: no enemy shoots them dead mid-test): two idle, two patrolling.
  const server = await startGuffd([]);
  servers.push(server);
  const ids = [[-150, -60, 'idle'], [150, -60, 'patrol'], [-150, 140, 'patrol'], [150, 140, 'idle']].map(
    ([x, y, state], i) => Number(guff('spawn', '--server', server.grpc, '--x', String(x), '--y', String(y),
                                      '--heading', String(i * 1.3), '--state', state)));
  const errors = [];
  const page = await openPage(browser, server.url, errors);
  check(await waitFrames(page, 10, 'frames arrive'), 'the page receives frames');
  const chars = await page.evaluate(() => window.guffViewer.characters());
  check(chars.length === 4 && ids.every((id) => chars.some((c) => c.id === id)), `the 4 soldiers are drawn (${chars.length})`);

  // Visible: each soldier's box differs from the same view without the characters.
  {
    const [bg, fg, now] = await page.evaluate(() => [window.guffViewer.fit(), window.guffViewer.capture({ hideCharacters: true }),
      window.guffViewer.capture(), window.guffViewer.characters()].slice(1));
    for (const c of now) {
      const box = boxOf(fg, [c]);
      const { ok, n, area } = shows(bg, fg, box);
      check(ok, `soldier ${c.id} (${c.state}) shows in its box ${box}: ${n} of ${area} pixels differ from the background`);
    }
  }

  // Animated: two captures 15 received frames (0.5 s of server time at 30 fps) apart differ in each box.
  {
    const [a, before] = await page.evaluate(() => [window.guffViewer.fit(), window.guffViewer.capture(),
      window.guffViewer.characters()].slice(1));
    await waitFrames(page, (await frames(page)) + 15, '15 more frames');
    const [b, after] = await page.evaluate(() => [window.guffViewer.capture(), window.guffViewer.characters()]);
    for (const c of before) {
      const d = after.find((x) => x.id === c.id);
      const box = d && boxOf(a, [c, d]);
      const n = box ? differing(a, b, box) : 0;
      check(box && n >= 10, `soldier ${c.id} animates: ${n} pixels of its box differ after 15 frames`);
    }
  }

  // Click a soldier (one not under a panel), send damage: its label says shot.
  {
    const [cap, now] = await page.evaluate(() => [window.guffViewer.fit(), window.guffViewer.capture(),
      window.guffViewer.characters()].slice(1));
    const panels = await page.evaluate(() => ['hud', 'controls'].map((id) => {
      const r = document.getElementById(id).getBoundingClientRect();
      return [r.left - 10, r.top - 10, r.right + 10, r.bottom + 10];
    }));
    const free = (p) => p && !panels.some((r) => p[0] >= r[0] && p[0] <= r[2] && p[1] >= r[1] && p[1] <= r[3]);
    const at = (c) => project(cap.viewProjection, c.x, c.y, c.z + 40, cap.width, cap.height);
    const target = now.find((c) => c.state !== 'shot' && c.state !== 'death' && free(at(c))) ?? now[0];
    const p = at(target);
    await page.mouse.click(p[0], p[1]);
    const picked = await until(page, (id) => window.guffViewer.selected() === id, target.id, 'the click selects');
    check(picked, `clicking soldier ${target.id} at (${p[0].toFixed(0)}, ${p[1].toFixed(0)}) selects it`);
    await page.click('#damage');
    const shot = await until(page, (id) => / shot · /.test(document.querySelector(`.label[data-id="${id}"]`)?.textContent ?? ''),
      target.id, 'the label turns to shot', 30);
    check(shot, `after damage the label reads "${await page.$eval(`.label[data-id="${target.id}"]`, (e) => e.textContent)}"`);
    check((await page.$eval('#command-status', (e) => e.textContent)) === 'damage: OK', 'the command reports OK');
  }

  // 15 fps: the stream's rate, counted against server time.
  {
    await page.select('#fps', '15');
    await until(page, () => window.guffViewer.stats().servedFps === 15, null, 'frames at 15 fps');
    const f0 = await frames(page);
    await waitFrames(page, f0 + 2, 'two frames at 15 fps');
    const s0 = await page.evaluate(() => window.guffViewer.stats());
    await waitFrames(page, s0.frames + 30, '30 frames at 15 fps');
    const s1 = await page.evaluate(() => window.guffViewer.stats());
    const rate = (s1.frames - s0.frames) / (s1.serverTime - s0.serverTime);
    check(Math.abs(rate - 15) <= 1, `at 15 fps the page receives ${rate.toFixed(2)} frames per server second`);
    check(Math.abs(s1.receivedFps - 15) <= 1, `the HUD says ${s1.receivedFps.toFixed(2)} fps`);
    await page.select('#fps', '30');
  }

  // GPU skinning from the quantized joints with GetTypeAssets' geometry; the skinned-vertex formats
  // (the server's own skinning) on the same triangles; back to joints.
  check((await page.evaluate(() => window.guffViewer.geometry())).every(Boolean), 'every type has its GetTypeAssets geometry');
  check((await page.evaluate(() => window.guffViewer.characters())).every((c) => c.drawn === 'skinned'),
        'quantized joints are drawn GPU-skinned');
  // Each character framed on its own: two of them patrol, and over a slow run (minutes on a loaded
  // machine) they walk far enough apart that a view of all four leaves each a few pixels.
  for (const [format, kinds] of [['4', ['vertices-mesh']], ['5', ['vertices-mesh']], ['1', ['skinned']], ['3', ['skinned']], ['6', ['skinned']]]) {
    await page.select('#format', format);
    const ok = await until(page, (k) => window.guffViewer.characters().every((c) => k.includes(c.drawn)), kinds, `format ${format}`);
    if (!ok) console.log(`  at the timeout: ${JSON.stringify(await page.evaluate(() => [window.guffViewer.stats(),
      window.guffViewer.characters().map((c) => `#${c.id} ${c.drawn}`)]))}`);
    const detail = [];
    let shown = 0;
    const now = await page.evaluate(() => window.guffViewer.characters());
    for (const c of now) {
      const [bg, fg, [d]] = await page.evaluate((id) => [window.guffViewer.fit([id]), window.guffViewer.capture({ hideCharacters: true }),
        window.guffViewer.capture(), window.guffViewer.characters().filter((x) => x.id === id)].slice(1), c.id);
      const s = shows(bg, fg, d && boxOf(fg, [d]));
      if (s.ok) ++shown;
      detail.push(`#${c.id} ${d?.drawn} ${s.n}/${s.area} px`);
    }
    check(ok && shown === now.length, `format ${format}: all ${now.length} drawn as ${now[0]?.drawn}, ${shown} visible (${detail.join(', ')})`);
  }
  await page.evaluate(() => window.guffViewer.fit());

  const stats = await page.evaluate(() => window.guffViewer.stats());
  console.log(`frame time in headless Chromium (SwiftShader, 960x540): draw ${stats.renderMs.toFixed(2)} ms, ` +
              `decode ${stats.decodeMs.toFixed(2)} ms per frame, a frame every ${stats.frameIntervalMs.toFixed(1)} ms; ` +
              `4 soldiers at 30 fps: ${stats.kibPerSecond.toFixed(1)} KiB/s, latency ${stats.latencyMs.toFixed(1)} ms`);
  check(!/budget/.test(await page.$eval('#hud', (e) => e.textContent)), 'without max_kbps the HUD shows no budget');
  check(errors.length === 0, `no console errors${errors.length ? `: ${errors.join(' | ')}` : ''}`);
  await page.close();

  // A bandwidth budget from the page's address (?max_kbps=64: a fifth of what 8 soldiers need in
  // quantized joints at 30 fps, so most frames defer most of them). Every soldier stays drawn, with
  // its last pose, across frames that leave it out: none is removed and re-made. Then the delta
  // format, whose deferred characters come back as deltas against older frames, and a camera move
  // (the viewer reports its view).
  {
    const budgeted = await startGuffd([]);
    servers.push(budgeted);
    const spots = [[-600, -200], [-200, -200], [200, -200], [600, -200], [-600, 500], [-200, 500], [200, 500], [600, 500]];
    const spawned = spots.map(([x, y], i) => Number(guff('spawn', '--server', budgeted.grpc, '--x', String(x), '--y', String(y),
                                                         '--heading', String(i * 0.8), '--state', i % 3 === 0 ? 'patrol' : 'idle')));
    const url = new URL(budgeted.url);
    url.searchParams.set('max_kbps', '64');
    const errs = [];
    const page3 = await openPage(browser, url.href, errs);
    const all = await until(page3, (n) => window.guffViewer.characters().length === n, spawned.length, 'every soldier drawn');
    check(all, `with max_kbps=64 all ${spawned.length} soldiers are drawn (${(await page3.evaluate(() => window.guffViewer.characters())).length})`);
    const hudShows = await until(page3, () => /budget 64 kbit\/s \(\d+ used, \d+ deferred\)/.test(document.getElementById('hud').textContent),
      null, 'the HUD shows the budget');
    const hudLine = await page3.$eval('#hud', (e) => [...e.children].map((d) => d.textContent).find((t) => t.startsWith('budget')));
    check(hudShows, `the HUD reads "${hudLine}"`);

    // Counted in the page at every frame it sees: the characters drawn and the frame's deferred ones.
    const watch = async (label, n) => {
      await page3.evaluate(() => {
        const w = (window.budgetWatch = { frames: 0, fewest: Infinity, most: 0, deferred: 0, removed: window.guffViewer.removed });
        let last = window.guffViewer.frames;
        clearInterval(window.budgetTimer);
        window.budgetTimer = setInterval(() => {
          if (window.guffViewer.frames === last) return;
          last = window.guffViewer.frames;
          const k = window.guffViewer.characters().length;
          w.frames++;
          w.fewest = Math.min(w.fewest, k);
          w.most = Math.max(w.most, k);
          w.deferred = Math.max(w.deferred, window.guffViewer.stats().deferred);
        }, 2);
      });
      await waitFrames(page3, (await frames(page3)) + n, `${n} budgeted frames (${label})`);
      const w = await page3.evaluate(() => {
        clearInterval(window.budgetTimer);
        return { ...window.budgetWatch, removed: window.guffViewer.removed - window.budgetWatch.removed };
      });
      const ids = (await page3.evaluate(() => window.guffViewer.characters())).map((c) => c.id);
      check(w.removed === 0 && w.fewest === spawned.length && w.most === spawned.length && spawned.every((id) => ids.includes(id)),
            `${label}: over ${w.frames} frames seen, ${w.fewest}..${w.most} of ${spawned.length} drawn, ${w.removed} removed`);
      check(w.deferred > 0, `${label}: the budget defers characters (up to ${w.deferred} in a frame)`);
      return w;
    };
    await watch('quantized joints', 90);
    const s = await page3.evaluate(() => window.guffViewer.stats());
    // budget_kbps is the server's own count of the last second (framing included): within the budget
    // and its one record of slack, and used.
    check(s.maxKbps === 64 && s.budgetKbps > 16 && s.budgetKbps <= 64 * 1.1,
          `frames say max_kbps ${s.maxKbps}, ${s.budgetKbps.toFixed(1)} kbit/s used`);

    await page3.select('#format', '6');
    await until(page3, () => window.guffViewer.characters().every((c) => c.drawn === 'skinned'), null, 'delta poses drawn');
    await page3.evaluate((id) => window.guffViewer.fit([id]), spawned[0]); // the camera moves: a view report
    await watch('quantized delta, camera moved', 90);
    check(await page3.evaluate(() => window.guffViewer.headers) > 0, 'the delta stream\'s compact headers are restored');
    check(await page3.$eval('#error', (e) => e.offsetHeight === 0), 'no error shows (every delta resolved, the view accepted)');
    check(errs.length === 0, `the budgeted page logs no errors${errs.length ? `: ${errs.join(' | ')}` : ''}`);
    await page3.close();
  }

  // A wrong token: a visible error, not a blank page; the right one works.
  {
    const dir = mkdtempSync(join(tmpdir(), 'guff-viewer-'));
    writeFileSync(join(dir, 'tokens'), 'viewer-secret\n');
    const locked = await startGuffd(['--demo', '--token-file', join(dir, 'tokens')]);
    servers.push(locked);
    const errs = [];
    const wrong = await openPage(browser, `${locked.url}#token=wrong`, errs);
    const shown = await until(wrong, () => document.getElementById('error').offsetHeight > 0, null, 'the error shows');
    const text = await wrong.$eval('#error', (e) => e.innerText);
    check(shown && /UNAUTHENTICATED/.test(text) && /unknown token/.test(text), `a wrong token shows: "${text.split('\n')[0]}…"`);
    check((await wrong.evaluate(() => location.hash)) === '', 'the token leaves the address bar');
    await wrong.type('#token', 'viewer-secret');
    await wrong.click('#token-form button');
    check(await waitFrames(wrong, 5, 'frames after the right token'), 'entering the right token connects');
    check(await wrong.$eval('#error', (e) => e.offsetHeight === 0), 'and the error goes');
    await wrong.close();
  }

  // The demo: its soldiers, the enemy entity, what it costs; the README's pictures when asked.
  {
    const demo = await startGuffd(['--demo']);
    servers.push(demo);
    const errs = [];
    const page2 = await openPage(browser, demo.url, errs);
    await waitFrames(page2, 90, 'three seconds of the demo');
    const s = await page2.evaluate(() => window.guffViewer.stats());
    const n = (await page2.evaluate(() => window.guffViewer.characters())).length;
    check(n === 12, `the demo's 12 soldiers (${n})`);
    check((await page2.evaluate(() => window.guffViewer.entities())).length === 1, 'the demo\'s enemy is drawn');
    check(await until(page2, () => window.guffViewer.shotsDrawn > 0, null, 'a shot is drawn', 90), 'the enemy\'s shots are drawn');
    console.log(`demo, 12 soldiers, quantized joints at 30 fps: ${s.kibPerSecond.toFixed(1)} KiB/s ` +
                `(${(s.bytesPerSecond / 30 / 12).toFixed(0)} bytes per soldier per frame), draw ${s.renderMs.toFixed(2)} ms, ` +
                `decode ${s.decodeMs.toFixed(2)} ms`);
    if (figures) {
      mkdirSync(figures, { recursive: true });
      await page2.select('#fps', '60');
      await waitFrames(page2, (await frames(page2)) + 60, 'a second at 60 fps');
      await page2.screenshot({ path: join(figures, 'viewer.png') });
      const shots = [];
      for (let i = 0; i < 16; ++i) {
        await waitFrames(page2, (await frames(page2)) + 6, 'six frames');
        shots.push(await page2.screenshot({ clip: { x: 180, y: 130, width: 600, height: 340 } }));
      }
      writeFileSync(join(figures, 'viewer-animated.png'), makeApng(shots, 100));
      console.log(`figures written to ${figures}: viewer.png, viewer-animated.png (${shots.length} frames, 0.1 s each)`);
    }
    check(errs.length === 0, `the demo page logs no errors${errs.length ? `: ${errs.join(' | ')}` : ''}`);
    await page2.close();
  }
} catch (e) {
  check(false, `the run threw: ${e.stack}`);
} finally {
  await browser.close();
  for (const s of servers) check((await s.stop()) === 0, `guffd on ${s.grpc} stops cleanly`);
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
