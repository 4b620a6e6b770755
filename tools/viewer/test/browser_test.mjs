// Browser test of a generated viewer page: Debian's Chromium, headless, driven by playwright-core.
//   node test/browser_test.mjs PAGE.html SCREENSHOT.png [RESULT.json]
// Opens the page from file://, waits for the first frame, asserts non-background pixels in the
// canvas's map region, toggles every layer and checks that the pixels change (and come back),
// measures the frame time in the page, saves a screenshot. Exit 0 pass, 1 fail, 77 skipped
// (no Chromium or no playwright-core: run `npm ci` in tools/viewer).
import { existsSync, mkdtempSync, rmSync, writeFileSync } from 'node:fs';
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

  const frames = await page.evaluate(() => window.lviViewer.measureFrames(90));
  const stat = (v) => { const s = [...v].sort((a, b) => a - b); return { median: s[Math.floor(s.length / 2)], p95: s[Math.floor(0.95 * (s.length - 1))] }; };
  result.frame_render_ms = stat(frames.cpuMs);
  result.frame_interval_ms = stat(frames.intervalMs);
  console.log(`frame time: render+finish median ${result.frame_render_ms.median.toFixed(1)} ms (p95 ${result.frame_render_ms.p95.toFixed(1)}), ` +
    `rAF interval median ${result.frame_interval_ms.median.toFixed(1)} ms (p95 ${result.frame_interval_ms.p95.toFixed(1)})`);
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
