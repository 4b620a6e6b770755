// Builds the viewer's HTML template: bundles src/main.js (three.js included) with esbuild and
// inlines it, with src/style.css, into src/template.html. One file, no network at view time.
//   node build.mjs [OUT.html]      (default: dist/lvi_viewer_template.html)
// lvi::viewer's writeViewerHtml() fills the template's single __LVI_SCENE__ placeholder.
import { build } from 'esbuild';
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const out = resolve(process.argv[2] ?? resolve(here, 'dist/lvi_viewer_template.html'));

const result = await build({
  entryPoints: [resolve(here, 'src/main.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: 'es2020',
  write: false,
  legalComments: 'none',
  logLevel: 'warning',
});
// A "</script" inside the bundle would end the inline script element early.
const js = result.outputFiles[0].text.replace(/<\/script/gi, '<\\/script');
const css = readFileSync(resolve(here, 'src/style.css'), 'utf8');
const html = readFileSync(resolve(here, 'src/template.html'), 'utf8');

const marker = (name) => {
  const count = html.split(name).length - 1;
  if (count !== 1) throw new Error(`template.html must hold ${name} exactly once (found ${count})`);
};
marker('<!--LVI_STYLE-->');
marker('<!--LVI_BUNDLE-->');
marker('__LVI_SCENE__');
if (js.includes('__LVI_SCENE__')) throw new Error('the bundle must not contain the scene placeholder');

const page = html
  .replace('<!--LVI_STYLE-->', () => `<style>\n${css}</style>`)
  .replace('<!--LVI_BUNDLE-->', () => `<script>\n${js}</script>`);
mkdirSync(dirname(out), { recursive: true });
writeFileSync(out, page);
console.log(`lvi viewer template: ${out} (${(page.length / 1024).toFixed(0)} KiB)`);
