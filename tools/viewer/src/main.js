// lvi_slam viewer page: decodes the scene that lvi::viewer::writeViewerHtml() embedded and draws
// the map (points coloured by height or intensity), the estimated trajectory, the ground truth and
// the loop edges with three.js. World frame: z up, metres. Everything runs from file://.
//
// Rendering (docs/viewer.md, "Frame time"): on demand only. The map is stored in level-of-detail
// order (every prefix is an even subsample, lvi::viewer::lodOrder), so a frame draws the first
// `budget` points; the budget is set from the measured cost per point so that a moving frame
// stays near TARGET_MAP_MS. The map goes into an offscreen target; when the camera stops, the
// rest of the map is added to that target chunk by chunk (each chunk one budget), so a new input
// never waits for more than one chunk. Each frame copies the target to the canvas and draws the
// lines on top.
//
// window.lviViewer is the page's test/automation interface (tools/viewer/test/browser_test.mjs):
//   frames, ready, error          frame count, scene decoded, error text
//   setLayerVisible(name, on)     'map' | 'trajectory' | 'ground_truth' | 'loops'
//   sample()                      renders the full map now, reads the canvas back: pixel counts, checksum
//   measureFrames(n, full)        n frames orbiting 0.5° each, rendered (full map or LOD budget)
//                                 and finished (1-pixel readback); per-frame times [ms]
//   lod()                         { count, drawn, budget, nsPerPoint, probes, lodEnabled }
//   profile(n)                    the parts of a frame, each finished on the GPU [ms]
//   timings                       page set-up: JSON parse, decode + GPU set-up [ms]
//   frameLog, measureSync         per-frame records; when measureSync is set every frame ends
//                                 with a readback, so its `end` time includes the GPU work
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

// No colour management: hex colours, vertex colours and the canvas are all display (sRGB) values.
THREE.ColorManagement.enabled = false;

const BACKGROUND = 0x101418;
const COLORS = { trajectory: 0xff5a36, ground_truth: 0x3fe07a, loops: 0xe040fb };
const TARGET_MAP_MS = 25;      // GPU time for the map in a moving frame
const MIN_BUDGET = 20000;      // points: never draw fewer while moving
const FIRST_BUDGET = 50000;    // points: before the first measurement
const IDLE_MS = 120;           // after the last camera change, start adding the rest of the map
const REFINE_MAP_MS = 80;      // GPU time for the map in a refinement frame (an input waits for one)

const api = { frames: 0, ready: false, error: null, layers: {}, frameLog: [], measureSync: false };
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

function decodeF32(layer) {
  const v = new Float32Array(decodeBase64(layer.xyz_f32));
  if (v.length !== 3 * layer.count) throw new Error(`expected ${3 * layer.count} values, got ${v.length}`);
  return v;
}

// Blue → cyan → green → yellow → red, as a 1024-entry table of display (sRGB-encoded) bytes.
const STOPS = [[0.19, 0.25, 0.85], [0.1, 0.75, 0.95], [0.25, 0.85, 0.35], [0.98, 0.85, 0.2], [0.95, 0.3, 0.2]];
const LUT = (() => {
  const lut = new Uint8Array(3 * 1024);
  const srgb = (c) => (c <= 0.0031308 ? 12.92 * c : 1.055 * Math.pow(c, 1 / 2.4) - 0.055);
  for (let j = 0; j < 1024; ++j) {
    const x = (j / 1023) * (STOPS.length - 1);
    const i = Math.min(Math.floor(x), STOPS.length - 2);
    const f = x - i;
    for (let k = 0; k < 3; ++k) lut[3 * j + k] = Math.round(255 * srgb(STOPS[i][k] * (1 - f) + STOPS[i + 1][k] * f));
  }
  return lut;
})();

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

// Screen-space wide lines without instancing (software GL pays per instance): every segment is
// one quad of 4 vertices holding both endpoints, widened in the vertex shader to `width` CSS px
// plus a 1 px feathered edge (the canvas has no MSAA), with square caps that close the joints.
const LINE_VERTEX = /* glsl */ `
uniform vec2 resolution;   // drawing buffer [px]
uniform float halfWidth;   // [px], feather included
uniform float cameraNear;
attribute vec3 pb;
attribute vec2 corner;     // x: 0 start / 1 end, y: -1 / +1 side
varying float vAcross;     // [px] from the centre line
void main() {
  vec4 va = modelViewMatrix * vec4(position, 1.0);
  vec4 vb = modelViewMatrix * vec4(pb, 1.0);
  // Trim to the near plane (view space looks down -z).
  if (va.z > -cameraNear && vb.z > -cameraNear) { gl_Position = vec4(2.0, 2.0, 2.0, 1.0); vAcross = 0.0; return; }
  if (va.z > -cameraNear) va = mix(va, vb, (va.z + cameraNear) / (va.z - vb.z));
  if (vb.z > -cameraNear) vb = mix(vb, va, (vb.z + cameraNear) / (vb.z - va.z));
  vec4 ca = projectionMatrix * va;
  vec4 cb = projectionMatrix * vb;
  vec2 sa = ca.xy / ca.w * 0.5 * resolution;
  vec2 sb = cb.xy / cb.w * 0.5 * resolution;
  vec2 d = sb - sa;
  vec2 dir = dot(d, d) > 1e-8 ? normalize(d) : vec2(1.0, 0.0);
  vec2 nrm = vec2(-dir.y, dir.x);
  vec4 c = corner.x < 0.5 ? ca : cb;
  vec2 off = (nrm * corner.y + dir * (corner.x < 0.5 ? -0.5 : 0.5)) * halfWidth;
  c.xy += off / (0.5 * resolution) * c.w;
  gl_Position = c;
  vAcross = corner.y * halfWidth;
}`;
const LINE_FRAGMENT = /* glsl */ `
uniform vec3 color;
uniform float halfWidth;
varying float vAcross;
void main() {
  float a = clamp(halfWidth - abs(vAcross), 0.0, 1.0);
  gl_FragColor = vec4(color, a);
}`;

function lineGeometry(xyz, segments) {
  const m = xyz.length / 3;
  const count = segments ? Math.floor(m / 2) : m - 1;
  const pa = new Float32Array(12 * count), pb = new Float32Array(12 * count), corner = new Float32Array(8 * count);
  const index = new Uint32Array(6 * count);
  for (let s = 0; s < count; ++s) {
    const i0 = segments ? 2 * s : s, i1 = i0 + 1;
    for (let v = 0; v < 4; ++v) {
      const o = 4 * s + v;
      for (let k = 0; k < 3; ++k) { pa[3 * o + k] = xyz[3 * i0 + k]; pb[3 * o + k] = xyz[3 * i1 + k]; }
      corner[2 * o] = v >> 1;
      corner[2 * o + 1] = v & 1 ? 1 : -1;
    }
    index.set([4 * s, 4 * s + 1, 4 * s + 2, 4 * s + 2, 4 * s + 1, 4 * s + 3], 6 * s);
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pa, 3));
  g.setAttribute('pb', new THREE.BufferAttribute(pb, 3));
  g.setAttribute('corner', new THREE.BufferAttribute(corner, 2));
  g.setIndex(new THREE.BufferAttribute(index, 1));
  return g;
}

function main() {
  let scene;
  const tStart = performance.now();
  try {
    scene = JSON.parse(document.getElementById('lvi-scene').textContent);
  } catch (e) {
    fail('This viewer page holds no scene (it is the bare template): write it with lvi_view or writeViewerHtml().');
    return;
  }
  const tParsed = performance.now();
  if (scene.title) {
    document.title = scene.title;
    document.getElementById('lvi-title').textContent = scene.title;
  }

  const host = document.getElementById('lvi-canvas-host');
  let renderer;
  try {
    // No MSAA: points need none, the lines feather their own edges (and MSAA triples a software
    // renderer's cost).
    renderer = new THREE.WebGLRenderer({ antialias: false, powerPreference: 'high-performance' });
  } catch (e) {
    fail('WebGL is not available in this browser: ' + e.message);
    return;
  }
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;  // no conversion: colours are display values
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(host.clientWidth, host.clientHeight);
  renderer.setClearColor(BACKGROUND, 1);
  renderer.autoClear = false;
  host.appendChild(renderer.domElement);
  const gl = renderer.getContext();

  const mapScene = new THREE.Scene();
  const lineScene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, host.clientWidth / host.clientHeight, 0.1, 1e6);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  controls.screenSpacePanning = true;

  const bbox = new THREE.Box3();
  const mapBox = new THREE.Box3();
  const lineMaterials = [];
  const stats = [];

  // --- map: int16 positions, p = min + (q + 32768) · (max − min) / 65535 (relative to the origin),
  // applied by the object's transform; uint8 colours ---
  let points = null;
  let mapGeometry = null;
  const mapCount = scene.map && scene.map.count > 0 ? scene.map.count : 0;
  const intensity = scene.map && scene.map.intensity_u8 ? new Uint8Array(decodeBase64(scene.map.intensity_u8)) : null;
  let q = null;
  if (mapCount > 0) {
    q = new Int16Array(decodeBase64(scene.map.xyz_i16));
    if (q.length !== 3 * mapCount) throw new Error(`map: expected ${3 * mapCount} values, got ${q.length}`);
    mapGeometry = new THREE.BufferGeometry();
    mapGeometry.setAttribute('position', new THREE.BufferAttribute(q, 3));
    mapGeometry.setAttribute('color', new THREE.BufferAttribute(new Uint8Array(3 * mapCount), 3, true));
    const s = [0, 1, 2].map((k) => (scene.map.max[k] - scene.map.min[k]) / 65535);
    const material = new THREE.PointsMaterial({ size: scene.point_size || 2, sizeAttenuation: false, vertexColors: true });
    points = new THREE.Points(mapGeometry, material);
    points.scale.set(s[0], s[1], s[2]);
    points.position.set(...[0, 1, 2].map((k) => scene.map.min[k] + 32768 * s[k]));
    points.frustumCulled = false;
    mapScene.add(points);
    api.layers.map = points;
    mapBox.set(new THREE.Vector3(...scene.map.min), new THREE.Vector3(...scene.map.max));
    bbox.union(mapBox);
    document.getElementById('count-map').textContent = `(${mapCount.toLocaleString()} pts)`;
    stats.push(`map: ${mapCount.toLocaleString()} of ${Number(scene.map.input_count).toLocaleString()} points, voxel ${Number(scene.map.voxel).toFixed(2)} m`);
  }
  // Height of point i [m, relative to the origin].
  const heightOf = (i) => scene.map.min[2] + (q[3 * i + 2] + 32768) * ((scene.map.max[2] - scene.map.min[2]) / 65535);

  function colourMap(mode) {
    if (!mapGeometry) return;
    const n = mapCount;
    const c = mapGeometry.getAttribute('color').array;
    const put = (t, i) => {
      const j = 3 * Math.round(1023 * Math.min(Math.max(t, 0), 1));
      c[3 * i] = LUT[j]; c[3 * i + 1] = LUT[j + 1]; c[3 * i + 2] = LUT[j + 2];
    };
    if (mode === 'intensity' && intensity) {
      const [lo, hi] = robustRange((i) => intensity[i], n);
      for (let i = 0; i < n; ++i) put(0.15 + 0.85 * Math.min(Math.max((intensity[i] - lo) / (hi - lo), 0), 1), i);
    } else {
      const [lo, hi] = robustRange(heightOf, n);
      for (let i = 0; i < n; ++i) put((heightOf(i) - lo) / (hi - lo), i);
    }
    mapGeometry.getAttribute('color').needsUpdate = true;
  }
  const colorSelect = document.getElementById('color-mode');
  if (!intensity) colorSelect.querySelector('option[value=intensity]').disabled = true;
  colorSelect.value = scene.color_by === 'intensity' && intensity ? 'intensity' : 'height';
  colourMap(colorSelect.value);
  colorSelect.addEventListener('change', () => { colourMap(colorSelect.value); invalidate('map'); });

  // --- trajectories and loop edges ---
  function addLine(name, layer, segments) {
    const element = document.getElementById(`layer-${name}`);
    if (!layer || layer.count < 2) {
      element.disabled = true;
      element.checked = false;
      element.parentElement.style.opacity = 0.45;
      return;
    }
    const xyz = decodeF32(layer);
    // The ground truth is drawn wider and under the estimate, so that both stay visible where
    // they overlap (a good estimate lies within a few pixels of it).
    const width = { trajectory: 2.5, ground_truth: 6, loops: 2 }[name];
    const c = COLORS[name];
    const material = new THREE.ShaderMaterial({
      vertexShader: LINE_VERTEX,
      fragmentShader: LINE_FRAGMENT,
      uniforms: {
        color: { value: new THREE.Vector3(((c >> 16) & 255) / 255, ((c >> 8) & 255) / 255, (c & 255) / 255) },
        halfWidth: { value: 0.5 * width + 0.5 },
        cssHalfWidth: { value: 0.5 * width + 0.5 },
        resolution: { value: new THREE.Vector2(1, 1) },
        cameraNear: { value: 0.1 },
      },
      side: THREE.DoubleSide,  // the quads' winding follows the segment's screen direction
      transparent: true,
      depthTest: false,
      depthWrite: false,
    });
    lineMaterials.push(material);
    const line = new THREE.Mesh(lineGeometry(xyz, segments), material);
    line.frustumCulled = false;
    line.renderOrder = name === 'trajectory' ? 3 : 2;
    lineScene.add(line);
    api.layers[name] = line;
    const box = new THREE.Box3().setFromArray(xyz);
    bbox.union(box);
    const count = segments ? layer.count / 2 : layer.count;
    document.getElementById(`count-${name}`).textContent = `(${count.toLocaleString()})`;
  }
  addLine('ground_truth', scene.ground_truth, false);
  addLine('trajectory', scene.trajectory, false);
  addLine('loops', scene.loops, true);
  if (scene.trajectory && scene.trajectory.length_m !== undefined) {
    stats.push(`trajectory: ${Number(scene.trajectory.length_m).toFixed(0)} m`);
  }
  const statsElement = document.getElementById('lvi-stats');
  const baseStats = stats.join('<br>');
  statsElement.innerHTML = baseStats;
  if (bbox.isEmpty()) bbox.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));

  // --- offscreen map target, copied to the canvas each frame ---
  const mapTarget = new THREE.WebGLRenderTarget(1, 1, { depthBuffer: true, samples: 0, generateMipmaps: false });
  // Copies the target's colour to the canvas (a framebuffer blit: cheaper than a textured quad on
  // a software renderer).
  function copyTargetToCanvas() {
    if (!renderer.properties.get(mapTarget).__webglFramebuffer) {
      renderer.setRenderTarget(mapTarget);
      renderer.clear(true, true, false);
    }
    const fb = renderer.properties.get(mapTarget).__webglFramebuffer;
    renderer.setRenderTarget(null);
    renderer.state.bindFramebuffer(gl.READ_FRAMEBUFFER, fb);
    renderer.state.bindFramebuffer(gl.DRAW_FRAMEBUFFER, null);
    gl.blitFramebuffer(0, 0, mapTarget.width, mapTarget.height, 0, 0, mapTarget.width, mapTarget.height, gl.COLOR_BUFFER_BIT, gl.NEAREST);
    renderer.state.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
  }
  function resizeTargets() {
    const size = renderer.getDrawingBufferSize(new THREE.Vector2());
    mapTarget.setSize(size.x, size.y);
    for (const m of lineMaterials) {
      m.uniforms.resolution.value.copy(size);
      m.uniforms.halfWidth.value = m.uniforms.cssHalfWidth.value * renderer.getPixelRatio();
    }
  }
  resizeTargets();

  // --- camera ---
  const centre = bbox.getCenter(new THREE.Vector3());
  const size = bbox.getSize(new THREE.Vector3());
  const radius = Math.max(size.x, size.y, size.z, 1) * 0.5;
  camera.near = Math.max(radius / 2000, 0.01);
  camera.far = radius * 100;
  camera.updateProjectionMatrix();
  for (const m of lineMaterials) m.uniforms.cameraNear.value = camera.near;
  function resetView(top) {
    const d = radius / Math.tan(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.05;
    controls.target.copy(centre);
    if (top) camera.position.set(centre.x, centre.y - 0.001 * d, centre.z + d);
    else camera.position.set(centre.x - 0.35 * d, centre.y - 0.55 * d, centre.z + 0.75 * d);
    controls.update();
    invalidate('camera');
  }

  // --- layer toggles ---
  for (const name of ['map', 'trajectory', 'ground_truth', 'loops']) {
    const box = document.getElementById(`layer-${name}`);
    if (name === 'map' && !api.layers.map) { box.disabled = true; box.checked = false; }
    box.addEventListener('change', () => {
      if (api.layers[name]) api.layers[name].visible = box.checked;
      invalidate(name === 'map' ? 'map' : 'lines');
    });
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
    if (points) points.material.size = Number(e.target.value);
    invalidate('map');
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

  // --- level of detail ---
  const lodEnabled = scene.map && scene.map.lod_order === true;
  const lod = { budget: lodEnabled ? Math.min(FIRST_BUDGET, mapCount) : mapCount, drawn: 0, nsPerPoint: null, probes: 0 };
  const probePixel = new Uint8Array(4);
  const finishGpu = () => gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, probePixel);

  // Points [from, from + count) into `target` (null: the canvas), cleared first when from is 0.
  // With `probe`, waits for the GPU and updates the cost per point, hence the budget.
  function drawMap(target, from, count, probe) {
    renderer.setRenderTarget(target);
    if (from === 0) renderer.clear(true, true, false);
    if (points && points.visible && count > 0) {
      mapGeometry.setDrawRange(from, count);
      const t0 = performance.now();
      renderer.render(mapScene, camera);
      if (probe && lodEnabled && count >= 5000) {
        finishGpu();
        const ns = ((performance.now() - t0) * 1e6) / count;
        lod.nsPerPoint = lod.nsPerPoint === null ? ns : 0.5 * lod.nsPerPoint + 0.5 * ns;
        lod.budget = Math.round(Math.min(mapCount, Math.max(MIN_BUDGET, (TARGET_MAP_MS * 1e6) / lod.nsPerPoint)));
        lod.probes += 1;
      }
    }
    renderer.setRenderTarget(null);
    return points && points.visible ? Math.min(mapCount, from + count) : mapCount;
  }
  function finishFrame() {
    updateScaleBar();
    renderer.render(lineScene, camera);
    api.frames += 1;
  }

  // --- rendering on demand ---
  // A moving frame draws the budget straight to the canvas. Once the camera has rested IDLE_MS,
  // refinement frames fill the offscreen target (cleared, then one budget more per frame) and
  // copy it to the canvas, until the whole map is drawn. `inTarget`: points in the target (-1:
  // the target is stale).
  let dirtyCamera = true, dirtyMap = true, dirtyLines = true, inTarget = -1;
  let lastCameraChange = -1e9, pendingInput = null, scheduled = false, idleTimer = null, motionFrames = 0;
  function invalidate(what) {
    if (what === 'camera') { dirtyCamera = true; lastCameraChange = performance.now(); }
    else if (what === 'map') dirtyMap = true;
    else dirtyLines = true;
    schedule();
  }
  function schedule() {
    if (scheduled) return;
    scheduled = true;
    requestAnimationFrame(frame);
  }
  function frame() {
    scheduled = false;
    const start = performance.now();
    let kind, from = 0, count = 0;
    const idle = start - lastCameraChange >= IDLE_MS;
    if (dirtyCamera || dirtyMap) {
      kind = dirtyCamera ? 'move' : 'map';
      count = Math.min(lod.budget, mapCount);
      // Probe the first frame of an interaction, then every 8th (not the page's first frame: it
      // includes shader compilation and the upload of the whole map).
      lod.drawn = drawMap(null, 0, count, api.frames > 0 && (kind === 'map' || motionFrames % 8 === 0));
      inTarget = -1;
      if (kind === 'move') motionFrames += 1;
    } else if (lod.drawn < mapCount && idle) {
      kind = 'refine';
      from = inTarget < 0 ? 0 : inTarget;
      const chunk = lod.nsPerPoint ? Math.max(lod.budget, Math.round((REFINE_MAP_MS * 1e6) / lod.nsPerPoint)) : lod.budget;
      count = Math.min(mapCount - from, inTarget < 0 ? lod.drawn + chunk : chunk);
      inTarget = drawMap(mapTarget, from, count, true);
      lod.drawn = inTarget;
      copyTargetToCanvas();
      motionFrames = 0;
    } else if (dirtyLines) {
      kind = 'lines';
      if (inTarget >= 0) copyTargetToCanvas();
      else drawMap(null, 0, lod.drawn, false);
    } else {
      if (lod.drawn < mapCount) waitIdle(start);
      return;
    }
    dirtyCamera = dirtyMap = dirtyLines = false;
    finishFrame();
    if (api.measureSync) finishGpu();
    const entry = { kind, start, end: performance.now(), input: pendingInput, from, count, drawn: lod.drawn, budget: lod.budget };
    pendingInput = null;
    api.frameLog.push(entry);
    if (api.frameLog.length > 2000) api.frameLog.splice(0, 1000);
    statsElement.innerHTML = baseStats + (lod.drawn < mapCount ? `<br>drawing ${lod.drawn.toLocaleString()} of ${mapCount.toLocaleString()} points` : '');
    if (lod.drawn < mapCount) waitIdle(performance.now());
  }
  function waitIdle(now) {
    const wait = IDLE_MS - (now - lastCameraChange);
    if (wait <= 0) { schedule(); return; }
    if (idleTimer === null) idleTimer = setTimeout(() => { idleTimer = null; schedule(); }, wait + 1);
  }
  controls.addEventListener('change', () => invalidate('camera'));
  // The time of the first input a frame answers (for the measured input → frame latency).
  for (const type of ['pointerdown', 'pointermove', 'wheel']) {
    renderer.domElement.addEventListener(type, (e) => { if (pendingInput === null) pendingInput = e.timeStamp; }, { passive: true });
  }
  window.addEventListener('resize', () => {
    camera.aspect = host.clientWidth / host.clientHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(host.clientWidth, host.clientHeight);
    resizeTargets();
    invalidate('map');
  });
  window.addEventListener('keydown', (e) => {
    if (e.key === 'r' || e.key === 'R') resetView(false);
    if (e.key === 't' || e.key === 'T') resetView(true);
  });

  // Renders the full map now (no LOD), composited.
  function renderFull() {
    lod.drawn = drawMap(null, 0, mapCount, false);
    inTarget = -1;
    dirtyCamera = dirtyMap = dirtyLines = false;
    finishFrame();
  }
  // Where a frame's time goes [ms, each part finished on the GPU]: n points into the target, the
  // copy to the canvas, the lines, the readback itself (median of `reps`).
  api.profile = (n = lod.budget, reps = 5) => {
    const med = (f) => { const v = []; for (let r = 0; r < reps; ++r) { finishGpu(); const t = performance.now(); f(); finishGpu(); v.push(performance.now() - t); } v.sort((a, b) => a - b); return v[Math.floor(reps / 2)]; };
    const out = {
      points: Math.min(n, mapCount),
      readbackMs: med(() => {}),
      mapMs: med(() => drawMap(mapTarget, 0, Math.min(n, mapCount), false)),
      copyMs: med(copyTargetToCanvas),
      linesMs: med(() => renderer.render(lineScene, camera)),
    };
    invalidate('map');
    return out;
  };
  api.lod = () => ({ count: mapCount, drawn: lod.drawn, budget: lod.budget, nsPerPoint: lod.nsPerPoint, probes: lod.probes, lodEnabled });

  // Screen rectangle of the map's bounding box (CSS pixels), clipped to the canvas.
  function mapRegion() {
    const box = api.layers.map ? mapBox : bbox;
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
    renderFull();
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

  // n frames, the camera orbiting 0.5° per frame, each the full map (full) or the LOD budget,
  // finished with a 1-pixel readback: the render + GPU time (renderMs) and the interval between
  // animation frames (intervalMs).
  api.measureFrames = (n, full = true) => new Promise((resolve) => {
    const render = [], interval = [];
    let last = null, k = 0;
    const step = (t) => {
      if (last !== null) interval.push(t - last);
      last = t;
      const offset = camera.position.clone().sub(controls.target);
      offset.applyAxisAngle(new THREE.Vector3(0, 0, 1), THREE.MathUtils.degToRad(0.5));
      camera.position.copy(controls.target).add(offset);
      camera.lookAt(controls.target);
      const t0 = performance.now();
      lod.drawn = drawMap(null, 0, full ? mapCount : Math.min(lod.budget, mapCount), false);
      inTarget = -1;
      finishFrame();
      finishGpu();
      render.push(performance.now() - t0);
      if (++k < n) requestAnimationFrame(step);
      else { lastCameraChange = performance.now(); schedule(); resolve({ renderMs: render, intervalMs: interval, points: full ? mapCount : Math.min(lod.budget, mapCount) }); }
    };
    requestAnimationFrame(step);
  });

  api.timings = { parseMs: tParsed - tStart, setupMs: performance.now() - tParsed, sinceNavigationMs: performance.now() };
  resetView(false);
  api.ready = true;
}

try {
  main();
} catch (e) {
  fail('viewer error: ' + e.message);
}
