// Where a viewer page's frame time goes, measured in the page: for each point count, the map
// drawn into the offscreen target, the copy to the canvas and the lines, each finished on the GPU
// (1-pixel readback), median of 5 (window.lviViewer.profile()).
//   node test/profile_page.mjs PAGE.html [COUNT,COUNT,...]      (default 0,20000,100000,all)
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [pageArg, countsArg] = process.argv.slice(2);
if (!pageArg || !existsSync(pageArg)) {
  console.error('usage: node test/profile_page.mjs PAGE.html [COUNT,COUNT,...]');
  process.exit(2);
}
const executablePath = [process.env.LVI_CHROMIUM, '/usr/bin/chromium', '/usr/bin/chromium-browser'].filter(Boolean).find((p) => existsSync(p));
if (!executablePath) { console.log('SKIP: Chromium not found'); process.exit(77); }
const { chromium } = await import('playwright-core');
const profile = mkdtempSync(join(tmpdir(), 'lvi-viewer-profile-'));
const browser = await chromium.launchPersistentContext(profile, {
  executablePath, headless: true, viewport: { width: 1280, height: 800 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = await browser.newPage();
  await page.goto(pathToFileURL(resolve(pageArg)).href);
  await page.waitForFunction(() => window.lviViewer && (window.lviViewer.error || window.lviViewer.frames > 0), null, { timeout: 120000 });
  const count = await page.evaluate(() => window.lviViewer.lod().count);
  const counts = (countsArg || `0,20000,100000,${count}`).split(',').map(Number);
  for (const n of counts) {
    const p = await page.evaluate((n) => window.lviViewer.profile(n, 5), n);
    console.log(`${String(p.points).padStart(8)} points: map ${p.mapMs.toFixed(1)} ms, copy ${p.copyMs.toFixed(1)} ms, ` +
      `lines ${p.linesMs.toFixed(1)} ms, readback alone ${p.readbackMs.toFixed(1)} ms`);
  }
} finally {
  await browser.close();
  rmSync(profile, { recursive: true, force: true });
}
