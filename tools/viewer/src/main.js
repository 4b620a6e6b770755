// lvi_slam viewer page: decodes the scene that lvi::viewer::writeViewerHtml() embedded and draws
// the map (points coloured by height or intensity), the estimated trajectory, the ground truth and
// the loop edges with three.js. World frame: z up, metres. Everything runs from file://.
//
// window.lviViewer is the page's test/automation interface (tools/viewer/test/browser_test.mjs):
//   frames, ready, error          render count, scene decoded, error text
//   setLayerVisible(name, on)     'map' | 'trajectory' | 'ground_truth' | 'loops'
//   sample()                      renders now, reads the canvas back: pixel counts and a checksum
//   measureFrames(n)              renders n animated frames; per-frame times [ms]
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { Line2 } from 'three/examples/jsm/lines/Line2.js';
import { LineGeometry } from 'three/examples/jsm/lines/LineGeometry.js';
import { LineMaterial } from 'three/examples/jsm/lines/LineMaterial.js';
import { LineSegments2 } from 'three/examples/jsm/lines/LineSegments2.js';
import { LineSegmentsGeometry } from 'three/examples/jsm/lines/LineSegmentsGeometry.js';

const BACKGROUND = 0x101418;
const COLORS = { trajectory: 0xff5a36, ground_truth: 0x3fe07a, loops: 0xe040fb };

const api = { frames: 0, ready: false, error: null, layers: {} };
window.lviViewer = api;

function fail(message) {
  api.error = message;
  document.getElementById('lvi-error').textContent = message;
}

function decodeBase64(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  return bytes.buffer;
}

// Map positions: int16 per axis, p = min + (q + 32768) · (max − min) / 65535, relative to origin.
function decodeMap(map) {
  const q = new Int16Array(decodeBase64(map.xyz_i16));
  const n = map.count;
  if (q.length !== 3 * n) throw new Error(`map: expected ${3 * n} values, got ${q.length}`);
  const out = new Float32Array(3 * n);
  const s = [0, 1, 2].map((k) => (map.max[k] - map.min[k]) / 65535);
  for (let i = 0; i < n; ++i) {
    for (let k = 0; k < 3; ++k) out[3 * i + k] = map.min[k] + (q[3 * i + k] + 32768) * s[k];
  }
  return out;
}

function decodeF32(layer) {
  const v = new Float32Array(decodeBase64(layer.xyz_f32));
  if (v.length !== 3 * layer.count) throw new Error(`expected ${3 * layer.count} values, got ${v.length}`);
  return v;
}

// Blue → cyan → green → yellow → red.
const STOPS = [[0.19, 0.25, 0.85], [0.1, 0.75, 0.95], [0.25, 0.85, 0.35], [0.98, 0.85, 0.2], [0.95, 0.3, 0.2]];
function colormap(t, out, o) {
  const x = Math.min(Math.max(t, 0), 1) * (STOPS.length - 1);
  const i = Math.min(Math.floor(x), STOPS.length - 2);
  const f = x - i;
  for (let k = 0; k < 3; ++k) out[o + k] = STOPS[i][k] * (1 - f) + STOPS[i + 1][k] * f;
}

// Robust range: the 2nd and 98th percentile of a sample of the values.
function robustRange(get, n) {
  const m = Math.min(n, 20000);
  const sample = new Float32Array(m);
  for (let i = 0; i < m; ++i) sample[i] = get(Math.floor((i * n) / m));
  sample.sort();
  const lo = sample[Math.floor(0.02 * (m - 1))];
  const hi = sample[Math.floor(0.98 * (m - 1))];
  return hi > lo ? [lo, hi] : [lo, lo + 1];
}

function main() {
  let scene;
  try {
    scene = JSON.parse(document.getElementById('lvi-scene').textContent);
  } catch (e) {
    fail('This viewer page holds no scene (it is the bare template): write it with lvi_view or writeViewerHtml().');
    return;
  }
  if (scene.title) {
    document.title = scene.title;
    document.getElementById('lvi-title').textContent = scene.title;
  }

  const host = document.getElementById('lvi-canvas-host');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true });
  } catch (e) {
    fail('WebGL is not available in this browser: ' + e.message);
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(host.clientWidth, host.clientHeight);
  renderer.setClearColor(BACKGROUND, 1);
  host.appendChild(renderer.domElement);

  const world = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, host.clientWidth / host.clientHeight, 0.1, 1e6);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  controls.screenSpacePanning = true;

  const bbox = new THREE.Box3();
  const lineMaterials = [];
  const stats = [];

  // --- map ---
  let mapPositions = null;
  let pointsMaterial = null;
  let mapGeometry = null;
  const intensity = scene.map && scene.map.intensity_u8 ? new Uint8Array(decodeBase64(scene.map.intensity_u8)) : null;
  if (scene.map && scene.map.count > 0) {
    mapPositions = decodeMap(scene.map);
    mapGeometry = new THREE.BufferGeometry();
    mapGeometry.setAttribute('position', new THREE.BufferAttribute(mapPositions, 3));
    mapGeometry.setAttribute('color', new THREE.BufferAttribute(new Float32Array(mapPositions.length), 3));
    mapGeometry.computeBoundingBox();
    mapGeometry.computeBoundingSphere();
    bbox.union(mapGeometry.boundingBox);
    pointsMaterial = new THREE.PointsMaterial({ size: scene.point_size || 2, sizeAttenuation: false, vertexColors: true });
    const points = new THREE.Points(mapGeometry, pointsMaterial);
    world.add(points);
    api.layers.map = points;
    document.getElementById('count-map').textContent = `(${scene.map.count.toLocaleString()} pts)`;
    stats.push(`map: ${scene.map.count.toLocaleString()} of ${Number(scene.map.input_count).toLocaleString()} points, voxel ${Number(scene.map.voxel).toFixed(2)} m`);
  }

  function colourMap(mode) {
    if (!mapGeometry) return;
    const n = scene.map.count;
    const c = mapGeometry.getAttribute('color').array;
    if (mode === 'intensity' && intensity) {
      const [lo, hi] = robustRange((i) => intensity[i], n);
      for (let i = 0; i < n; ++i) {
        const g = 0.15 + 0.85 * Math.min(Math.max((intensity[i] - lo) / (hi - lo), 0), 1);
        colormap(g, c, 3 * i);
      }
    } else {
      const [lo, hi] = robustRange((i) => mapPositions[3 * i + 2], n);
      for (let i = 0; i < n; ++i) colormap((mapPositions[3 * i + 2] - lo) / (hi - lo), c, 3 * i);
    }
    mapGeometry.getAttribute('color').needsUpdate = true;
  }
  const colorSelect = document.getElementById('color-mode');
  if (!intensity) colorSelect.querySelector('option[value=intensity]').disabled = true;
  colorSelect.value = scene.color_by === 'intensity' && intensity ? 'intensity' : 'height';
  colourMap(colorSelect.value);
  colorSelect.addEventListener('change', () => { colourMap(colorSelect.value); requestRender(); });

  // --- trajectories and loop edges (screen-space wide lines) ---
  function addLine(name, layer, segments) {
    const element = document.getElementById(`layer-${name}`);
    if (!layer || layer.count < (segments ? 2 : 2)) {
      element.disabled = true;
      element.checked = false;
      element.parentElement.style.opacity = 0.45;
      return;
    }
    const xyz = decodeF32(layer);
    const geometry = segments ? new LineSegmentsGeometry() : new LineGeometry();
    geometry.setPositions(xyz);
    // The ground truth is drawn wider and under the estimate, so that both stay visible where
    // they overlap (a good estimate lies within a few pixels of it).
    const width = { trajectory: 2.5, ground_truth: 6, loops: 2 }[name];
    const material = new LineMaterial({ color: COLORS[name], linewidth: width, depthTest: false, transparent: true });
    material.resolution.set(host.clientWidth, host.clientHeight);
    lineMaterials.push(material);
    const line = segments ? new LineSegments2(geometry, material) : new Line2(geometry, material);
    line.computeLineDistances();
    line.renderOrder = name === 'trajectory' ? 3 : 2;
    world.add(line);
    api.layers[name] = line;
    const tmp = new THREE.BufferGeometry();
    tmp.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
    tmp.computeBoundingBox();
    bbox.union(tmp.boundingBox);
    const count = segments ? layer.count / 2 : layer.count;
    document.getElementById(`count-${name}`).textContent = `(${count.toLocaleString()})`;
  }
  addLine('ground_truth', scene.ground_truth, false);
  addLine('trajectory', scene.trajectory, false);
  addLine('loops', scene.loops, true);
  if (scene.trajectory && scene.trajectory.length_m !== undefined) {
    stats.push(`trajectory: ${Number(scene.trajectory.length_m).toFixed(0)} m`);
  }
  document.getElementById('lvi-stats').innerHTML = stats.join('<br>');
  if (bbox.isEmpty()) bbox.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));

  // --- camera ---
  const centre = bbox.getCenter(new THREE.Vector3());
  const size = bbox.getSize(new THREE.Vector3());
  const radius = Math.max(size.x, size.y, size.z, 1) * 0.5;
  camera.near = Math.max(radius / 2000, 0.01);
  camera.far = radius * 100;
  camera.updateProjectionMatrix();
  function resetView(top) {
    const d = radius / Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.05;
    controls.target.copy(centre);
    if (top) camera.position.set(centre.x, centre.y - 0.001 * d, centre.z + d);
    else camera.position.set(centre.x - 0.35 * d, centre.y - 0.55 * d, centre.z + 0.75 * d);
    controls.update();
    requestRender();
  }

  // --- layer toggles ---
  for (const name of ['map', 'trajectory', 'ground_truth', 'loops']) {
    const box = document.getElementById(`layer-${name}`);
    if (name === 'map' && !api.layers.map) { box.disabled = true; box.checked = false; }
    box.addEventListener('change', () => { if (api.layers[name]) api.layers[name].visible = box.checked; requestRender(); });
  }
  api.setLayerVisible = (name, on) => {
    const box = document.getElementById(`layer-${name}`);
    if (!box || box.disabled) return false;
    box.checked = on;
    box.dispatchEvent(new Event('change'));
    return true;
  };
  document.getElementById('point-size').value = String(scene.point_size || 2);
  document.getElementById('point-size').addEventListener('input', (e) => {
    if (pointsMaterial) pointsMaterial.size = Number(e.target.value);
    requestRender();
  });

  // --- scale bar: metres per pixel at the orbit target ---
  const scaleBar = document.getElementById('lvi-scale-bar');
  const scaleLabel = document.getElementById('lvi-scale-label');
  function updateScaleBar() {
    const d = camera.position.distanceTo(controls.target);
    const metresPerPixel = (2 * d * Math.tan(THREE.MathUtils.degToRad(camera.fov / 2))) / host.clientHeight;
    const target = 120 * metresPerPixel;
    const p = Math.pow(10, Math.floor(Math.log10(target)));
    const nice = [5, 2, 1].map((k) => k * p).find((v) => v <= target) || p;
    scaleBar.style.width = `${(nice / metresPerPixel).toFixed(0)}px`;
    scaleLabel.textContent = nice >= 1000 ? `${nice / 1000} km` : nice >= 1 ? `${nice} m` : `${(nice * 100).toFixed(0)} cm`;
  }

  // --- rendering (on demand) ---
  let pending = false;
  function renderNow() {
    updateScaleBar();
    renderer.render(world, camera);
    api.frames += 1;
  }
  function requestRender() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; renderNow(); });
  }
  controls.addEventListener('change', requestRender);
  window.addEventListener('resize', () => {
    camera.aspect = host.clientWidth / host.clientHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(host.clientWidth, host.clientHeight);
    for (const m of lineMaterials) m.resolution.set(host.clientWidth, host.clientHeight);
    requestRender();
  });
  window.addEventListener('keydown', (e) => {
    if (e.key === 'r' || e.key === 'R') resetView(false);
    if (e.key === 't' || e.key === 'T') resetView(true);
  });

  // Screen rectangle of the map's bounding box (CSS pixels), clipped to the canvas.
  function mapRegion() {
    const box = api.layers.map ? mapGeometry.boundingBox : bbox;
    const w = host.clientWidth, h = host.clientHeight;
    let x0 = w, y0 = h, x1 = 0, y1 = 0;
    for (let i = 0; i < 8; ++i) {
      const v = new THREE.Vector3(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z).project(camera);
      const x = (v.x * 0.5 + 0.5) * w, y = (1 - (v.y * 0.5 + 0.5)) * h;
      x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y);
    }
    return { x0: Math.max(0, Math.floor(x0)), y0: Math.max(0, Math.floor(y0)), x1: Math.min(w, Math.ceil(x1)), y1: Math.min(h, Math.ceil(y1)) };
  }

  // Renders and reads the drawing buffer back in the same task (no preserveDrawingBuffer needed).
  api.sample = () => {
    renderNow();
    const gl = renderer.getContext();
    const W = gl.drawingBufferWidth, H = gl.drawingBufferHeight;
    const px = new Uint8Array(4 * W * H);
    gl.readPixels(0, 0, W, H, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const bg = [(BACKGROUND >> 16) & 255, (BACKGROUND >> 8) & 255, BACKGROUND & 255];
    const r = mapRegion();
    const sx = W / host.clientWidth, sy = H / host.clientHeight;
    let nonBackground = 0, inRegion = 0, regionPixels = 0, checksum = 0;
    const colours = { trajectory: 0, ground_truth: 0, loops: 0 };
    for (let y = 0; y < H; ++y) {
      const cssY = (H - 1 - y) / sy;  // readPixels rows start at the bottom
      for (let x = 0; x < W; ++x) {
        const o = 4 * (y * W + x);
        const R = px[o], G = px[o + 1], B = px[o + 2];
        const differs = Math.abs(R - bg[0]) + Math.abs(G - bg[1]) + Math.abs(B - bg[2]) > 24;
        const cssX = x / sx;
        const inside = cssX >= r.x0 && cssX < r.x1 && cssY >= r.y0 && cssY < r.y1;
        if (inside) regionPixels += 1;
        if (differs) { nonBackground += 1; if (inside) inRegion += 1; }
        checksum = (checksum * 31 + R * 7 + G * 3 + B) >>> 0;
        // Pixels close to a line layer's colour.
        for (const [name, c] of Object.entries(COLORS)) {
          if (Math.abs(R - ((c >> 16) & 255)) + Math.abs(G - ((c >> 8) & 255)) + Math.abs(B - (c & 255)) < 40) colours[name] += 1;
        }
      }
    }
    return { width: W, height: H, nonBackground, mapRegion: r, mapRegionPixels: regionPixels, nonBackgroundInMapRegion: inRegion, layerColourPixels: colours, checksum };
  };

  // n frames, the camera orbiting 0.5° per frame; times of the render call including a GPU
  // finish (cpuMs) and the interval between animation frames (intervalMs).
  api.measureFrames = (n) => new Promise((resolve) => {
    const gl = renderer.getContext();
    const cpu = [], interval = [];
    let last = null, k = 0;
    const step = (t) => {
      if (last !== null) interval.push(t - last);
      last = t;
      const offset = camera.position.clone().sub(controls.target);
      offset.applyAxisAngle(new THREE.Vector3(0, 0, 1), THREE.MathUtils.degToRad(0.5));
      camera.position.copy(controls.target).add(offset);
      camera.lookAt(controls.target);
      const t0 = performance.now();
      renderNow();
      gl.finish();
      cpu.push(performance.now() - t0);
      if (++k < n) requestAnimationFrame(step);
      else resolve({ cpuMs: cpu, intervalMs: interval });
    };
    requestAnimationFrame(step);
  });

  resetView(false);
  api.ready = true;
}

try {
  main();
} catch (e) {
  fail('viewer error: ' + e.message);
}
