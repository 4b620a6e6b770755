// Browser test of a generated viewer page: Debian's Chromium, headless, driven by playwright-core.
//   node test/browser_test.mjs PAGE.html SCREENSHOT.png [RESULT.json]
// Opens the page from file://, waits for the first frame, asserts non-background pixels in the
// canvas's map region, toggles every layer and checks that the pixels change (and come back),
// drives a scripted orbit with pointer events and measures the frame time in the page (moving:
// the level-of-detail budget; idle: the whole map), saves a screenshot. Timings are printed,
// never asserted. Exit 0 pass, 1 fail, 77 skipped
// (no Chromium or no playwright-core: run `npm ci` in tools/viewer).
import { existsSync, mkdtempSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const SKIP = 77;
const [pageArg, pngArg, jsonArg] = process.argv.slice(2);
if (!pageArg || !pngArg) {
  console.error('usage: node test/browser_test.mjs PAGE.html SCREENSHOT.png [RESULT.json]');
  process.exit(2);
}
const candidates = [process.env.LVI_CHROMIUM, '/usr/bin/chromium', '/usr/bin/chromium-browser'].filter(Boolean);
const executablePath = candidates.find((p) => existsSync(p));
if (!executablePath) {
  console.log(`SKIP: Chromium not found (looked at ${candidates.join(', ')}; apt-get install chromium, or set LVI_CHROMIUM)`);
  process.exit(SKIP);
}
let chromium;
try {
  ({ chromium } = await import('playwright-core'));
} catch (e) {
  console.log(`SKIP: playwright-core is not installed (run \`npm ci\` in tools/viewer): ${e.message}`);
  process.exit(SKIP);
}
if (!existsSync(pageArg)) {
  console.error(`FAIL: page ${pageArg} does not exist`);
  process.exit(1);
}

const failures = [];
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures.push(what); };
const profile = mkdtempSync(join(tmpdir(), 'lvi-viewer-chromium-'));
// A fresh, empty profile (--user-data-dir) each run. No GPU here: WebGL runs on SwiftShader.
const browser = await chromium.launchPersistentContext(profile, {
  executablePath,
  headless: true,
  viewport: { width: 1280, height: 800 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
const result = {};
try {
  const page = await browser.newPage();
  const consoleErrors = [];
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  const requests = [];
  page.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) requests.push(r.url()); });

  const t0 = Date.now();
  await page.goto(pathToFileURL(resolve(pageArg)).href);
  await page.waitForFunction(() => window.lviViewer && (window.lviViewer.error || window.lviViewer.frames > 0), null, { timeout: 60000 });
  result.first_frame_ms = Date.now() - t0;
  result.page_bytes = statSync(pageArg).size;
  result.timings = await page.evaluate(() => {
    const v = window.lviViewer, nav = performance.getEntriesByType('navigation')[0];
    return v.timings ? { ...v.timings, firstFrameEndMs: v.frameLog.length ? v.frameLog[0].end : null,
      domContentLoadedMs: nav ? nav.domContentLoadedEventEnd : null, loadEventMs: nav ? nav.loadEventEnd : null } : null;
  });
  const tm = result.timings;
  console.log(`page ${result.page_bytes} bytes; first frame ${result.first_frame_ms} ms after goto()` + (tm
    ? `; page clock: scene JSON parse ${tm.parseMs.toFixed(0)} ms, decode + set-up ${tm.setupMs.toFixed(0)} ms, ` +
      `set-up done at ${tm.sinceNavigationMs.toFixed(0)} ms, first frame done at ${tm.firstFrameEndMs !== null ? tm.firstFrameEndMs.toFixed(0) : '?'} ms, load event at ${tm.loadEventMs !== null ? tm.loadEventMs.toFixed(0) : '?'} ms`
    : ''));
  const error = await page.evaluate(() => window.lviViewer.error);
  check(!error, `page reports no error${error ? ': ' + error : ''}`);
  if (error) throw new Error(error);
  check(requests.length === 0, `no network requests (${requests.join(', ') || 'none'})`);

  const sample = () => page.evaluate(() => window.lviViewer.sample());
  const base = await sample();
  result.base = base;
  const fraction = base.nonBackgroundInMapRegion / Math.max(1, base.mapRegionPixels);
  check(base.mapRegionPixels > 1000 && fraction > 0.02,
    `map region ${base.mapRegion.x0},${base.mapRegion.y0}-${base.mapRegion.x1},${base.mapRegion.y1}: ` +
    `${base.nonBackgroundInMapRegion} of ${base.mapRegionPixels} pixels are not background (${(100 * fraction).toFixed(1)} %)`);

  result.layers = {};
  for (const name of ['map', 'trajectory', 'ground_truth', 'loops']) {
    const enabled = await page.evaluate((n) => !document.getElementById(`layer-${n}`).disabled, name);
    if (!enabled) { console.log(`--   layer ${name}: not in this page`); continue; }
    await page.click(`#layer-${name}`);
    const off = await sample();
    await page.click(`#layer-${name}`);
    const on = await sample();
    const changed = off.checksum !== base.checksum;
    const restored = on.checksum === base.checksum;
    result.layers[name] = { nonBackgroundOff: off.nonBackground, nonBackgroundOn: on.nonBackground, changed, restored };
    if (name === 'map') {
      check(changed && off.nonBackground < 0.5 * base.nonBackground,
        `layer map: hiding it clears the canvas (${base.nonBackground} → ${off.nonBackground} non-background pixels)`);
    } else {
      const before = base.layerColourPixels[name], after = off.layerColourPixels[name];
      check(changed && before > 0 && after < before,
        `layer ${name}: hiding it changes the canvas (${before} → ${after} pixels of its colour)`);
    }
    check(restored, `layer ${name}: showing it again restores the canvas`);
  }
  if (base.layerColourPixels) result.layer_colour_pixels = base.layerColourPixels;

  // --- Frame time, measured in the page (SwiftShader here: docs/viewer.md) ---
  // Every frame ends with a 1-pixel readback from now on, so a frame's end time includes its GPU
  // work; the page logs each frame (kind, start, end, the first input it answers, points drawn).
  const stat = (v) => {
    const s = [...v].sort((a, b) => a - b);
    return s.length ? { median: s[Math.floor(s.length / 2)], p95: s[Math.floor(0.95 * (s.length - 1))], n: s.length } : { median: NaN, p95: NaN, n: 0 };
  };
  const fmt = (st) => `median ${st.median.toFixed(1)} ms (p95 ${st.p95.toFixed(1)})`;
  const lod = () => page.evaluate(() => window.lviViewer.lod());
  const waitFull = async () => {
    const t = Date.now();
    await page.waitForFunction(() => { const l = window.lviViewer.lod(); return l.drawn === l.count; }, null, { timeout: 120000, polling: 100 });
    return Date.now() - t;
  };
  await page.evaluate(() => { window.lviViewer.measureSync = true; });
  await waitFull();
  const box = await page.evaluate(() => { const r = document.querySelector('#lvi-canvas-host canvas').getBoundingClientRect(); return { x: r.x, y: r.y, w: r.width, h: r.height }; });
  const cx = box.x + 0.6 * box.w, cy = box.y + 0.5 * box.h;
  const logLength = () => page.evaluate(() => window.lviViewer.frameLog.length);
  const logSince = (k) => page.evaluate((k) => window.lviViewer.frameLog.slice(k), k);

  // (a) 60 pointer moves of a left-button drag (OrbitControls' own code path), one frame each:
  // the time from the input event to the end of the frame that answers it.
  const before = await sample();
  let k0 = await logLength();
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  for (let i = 1; i <= 60; ++i) {
    const f = await page.evaluate(() => window.lviViewer.frames);
    await page.mouse.move(cx + 5 * i, cy + (i % 2));
    await page.waitForFunction((f) => window.lviViewer.frames > f, f, { timeout: 60000, polling: 'raf' });
  }
  await page.mouse.up();
  const stepped = (await logSince(k0)).filter((e) => e.kind === 'move');
  const lodState = await lod();
  check(stepped.length >= 55, `scripted orbit: ${stepped.length} moving frames for 60 pointer moves`);
  check(stepped.every((e) => e.count > 0 && e.count <= lodState.count),
    `moving frames draw a prefix of the map (${stat(stepped.map((e) => e.count)).median} of ${lodState.count} points, budget ${lodState.budget})`);
  const latency = stat(stepped.filter((e) => e.input !== null).map((e) => e.end - e.input));
  const moveRender = stat(stepped.map((e) => e.end - e.start));

  // (b) A continuous drag, 60 moves as fast as the browser takes them: the interval between the
  // frames that answer them (what a user dragging sees).
  k0 = await logLength();
  await page.mouse.down();
  await page.mouse.move(cx - 300, cy + 40, { steps: 60 });
  const tUp = await page.evaluate(() => performance.now());
  await page.mouse.up();
  const dragLog = (await logSince(k0)).filter((e) => e.kind === 'move');
  const dragInterval = stat(dragLog.slice(1).map((e, i) => e.start - dragLog[i].start));

  // (c) Idle: the rest of the map is added chunk by chunk until the whole map is drawn.
  await waitFull();
  const afterDrag = await logSince(k0);
  const lastMove = afterDrag.map((e) => e.kind).lastIndexOf('move');
  const idleLog = afterDrag.slice(lastMove + 1).filter((e) => e.kind === 'refine');
  const full = await lod();
  check(full.drawn === full.count, `idle: the whole map is drawn once the camera stops (${full.drawn} of ${full.count} points, ${idleLog.length} refinement frames)`);
  const refineEnd = idleLog.length ? idleLog[idleLog.length - 1].end : tUp;
  const after = await sample();
  check(after.checksum !== before.checksum && after.nonBackgroundInMapRegion > 0.02 * after.mapRegionPixels,
    `the drag orbited the camera (canvas changed, ${after.nonBackgroundInMapRegion} map-region pixels drawn)`);
  // (d) Drags that start while the rest of the map is being added (5 times): the first frame
  // waits for at most the refinement chunk in flight.
  const interruptMs = [];
  let refining = 0;
  for (let r = 0; r < 5; ++r) {
    const mark = await logLength();
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx + 10, cy);
    await page.mouse.up();
    await page.waitForFunction((m) => window.lviViewer.frameLog.slice(m).some((e) => e.kind === 'refine'), mark, { timeout: 60000, polling: 'raf' });
    const m2 = await logLength();
    const l = await lod();
    if (l.drawn < l.count) refining += 1;
    const f = await page.evaluate(() => window.lviViewer.frames);
    await page.mouse.down();
    await page.mouse.move(cx - 10, cy);
    await page.waitForFunction((f) => window.lviViewer.frames > f, f, { timeout: 60000, polling: 'raf' });
    await page.mouse.up();
    const first = (await logSince(m2)).find((e) => e.kind === 'move' && e.input !== null);
    if (first) interruptMs.push(first.end - first.input);
  }
  const interrupt = stat(interruptMs);
  await waitFull();

  // (e) Full-map frames (what every frame cost without the LOD), orbiting 0.5° each.
  const fullFrames = await page.evaluate(() => window.lviViewer.measureFrames(10, true));
  const fullRender = stat(fullFrames.renderMs), fullInterval = stat(fullFrames.intervalMs);
  result.frame_time = {
    map_points: full.count, lod_budget: lodState.budget, ns_per_point: lodState.nsPerPoint,
    moving_points_median: stat(stepped.map((e) => e.count)).median,
    moving_input_to_frame_ms: latency, moving_render_ms: moveRender, drag_frame_interval_ms: dragInterval,
    idle_refine_ms: refineEnd - tUp, idle_refine_frames: idleLog.length,
    full_render_ms: fullRender, full_frame_interval_ms: fullInterval,
    drags_during_refinement: refining, refinement_interrupt_input_to_frame_ms: interrupt,
  };
  console.log(`frame time, moving (LOD ${result.frame_time.moving_points_median} of ${full.count} points): ` +
    `input→frame ${fmt(latency)}, frame render+GPU ${fmt(moveRender)}, drag frame interval ${fmt(dragInterval)}`);
  console.log(`frame time, idle (full ${full.count} points): whole map drawn ${(refineEnd - tUp).toFixed(0)} ms after the drag ` +
    `(${idleLog.length} refinement frames); a full frame render+GPU ${fmt(fullRender)}, rAF interval ${fmt(fullInterval)}`);
  console.log(`frame time, a drag starting during the refinement (${refining} of 5 did): first input→frame ${fmt(interrupt)}, max ${Math.max(...interruptMs).toFixed(1)} ms`);
  result.renderer = await page.evaluate(() => {
    const gl = document.createElement('canvas').getContext('webgl2');
    const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
    return ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : 'unknown';
  });
  console.log(`WebGL renderer: ${result.renderer}`);
  await page.evaluate(() => { document.querySelector('#lvi-canvas-host canvas').dispatchEvent(new Event('resize')); });
  await page.evaluate(() => window.lviViewer.sample());
  await page.screenshot({ path: pngArg });
  console.log(`screenshot: ${resolve(pngArg)}`);
  check(consoleErrors.length === 0, `no console errors${consoleErrors.length ? ': ' + consoleErrors.join(' | ') : ''}`);
} catch (e) {
  failures.push(String(e));
  console.error(`FAIL: ${e.stack || e}`);
} finally {
  await browser.close();
  rmSync(profile, { recursive: true, force: true });
}
result.failures = failures;
if (jsonArg) writeFileSync(jsonArg, JSON.stringify(result, null, 2));
console.log(failures.length ? `${failures.length} check(s) failed` : 'all browser checks passed');
process.exit(failures.length ? 1 : 0);
