// mimic view: three.js player for the data.js that `mimic view` writes
// (three.js is the three.js beside it: window.THREE). Cameras, lighting and
// colours follow src/render/raster.c, so a frame here matches
// `mimic render --frame K --size WxH --view V` in silhouette. Test hooks:
// window.mimicSetFrame(k), mimicPause(), mimicPlay(), mimicSetView(v),
// mimicPixels() (RGBA of the canvas, top row first, base64), mimicRenderer.
'use strict';
(function () {
  const D = window.MIMIC_DATA;
  const $ = (id) => document.getElementById(id);
  const fail = (msg) => { $('error').textContent = msg; throw new Error(msg); };
  if (!D || D.version !== 1) fail('data.js is missing or not from this mimic version');

  const bytes = (b64) => {
    const s = atob(b64), out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  };
  // data.js stores 32-bit words little-endian, as typed arrays on every
  // platform a browser runs on.
  const words = (b64, T) => { const b = bytes(b64); return new T(b.buffer, 0, b.length / 4); };

  if (!window.THREE || !THREE.WebGLRenderer) fail('three.js did not load (three.js beside index.html)');
  const canvas = $('view');
  // Colours are raster.c's sRGB bytes times its shade factor: no colour
  // management, no tone mapping, no antialiasing (the silhouette must match).
  THREE.ColorManagement.enabled = false;
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
  } catch (e) { fail('WebGL is not available in this browser: ' + e.message); }
  renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
  renderer.setPixelRatio(1);
  renderer.setClearColor(0xffffff, 1);
  renderer.autoClear = false;

  // raster.c's light: 0.2 ambient + 0.8 |n·L|, L = (-0.25, 0.35, 0.9) in
  // camera axes. three's Lambert divides irradiance by π, hence the π; a
  // DoubleSide material faces each normal to the viewer, hence the |·|.
  const AMBIENT = 0.2 * Math.PI, KEY = 0.8 * Math.PI, LIGHT = [-0.25, 0.35, 0.9];
  const GREY = [190, 190, 190];
  const fillMaterial = new THREE.MeshLambertMaterial({
    vertexColors: true, side: THREE.DoubleSide, flatShading: true,
    // Lines drawn over the fill must win the depth test.
    polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
  });
  const lineMaterial = new THREE.LineBasicMaterial({ color: 0x262626 });

  const actors = D.actors.map((a) => {
    const A = {
      a, nv: a.nv, frames: a.frames,
      index: words(a.index, Uint32Array), pos: words(a.pos, Float32Array),
      weld: a.weld ? words(a.weld, Uint32Array) : null, colors: {},
    };
    for (const [k, c] of Object.entries(a.colors)) A.colors[k] = { perFrame: c.perFrame, rgb: bytes(c.rgb) };
    const plain = new Uint8Array(3 * a.nv);
    for (let i = 0; i < plain.length; i++) plain[i] = GREY[i % 3];
    A.colors.plain = { perFrame: false, rgb: plain };
    // One geometry per actor; each frame rewrites its position (and, when
    // they change, normal and colour) attributes in place.
    const dyn = (T, normalized) => new THREE.BufferAttribute(new T(3 * a.nv), 3, normalized).setUsage(THREE.DynamicDrawUsage);
    A.position = dyn(Float32Array, false);
    A.normal = dyn(Float32Array, false);
    A.color = dyn(Uint8Array, true);
    const geo = new THREE.BufferGeometry();
    geo.setIndex(new THREE.BufferAttribute(A.index, 1));
    geo.setAttribute('position', A.position);
    geo.setAttribute('normal', A.normal);
    geo.setAttribute('color', A.color);
    // Unique edges for the wireframe, over the same position attribute.
    const seen = new Set(), edges = [];
    for (let t = 0; t < a.ntri; t++)
      for (let e = 0; e < 3; e++) {
        let i = A.index[3 * t + e], j = A.index[3 * t + (e + 1) % 3];
        if (i > j) [i, j] = [j, i];
        const key = i * a.nv + j;
        if (!seen.has(key)) { seen.add(key); edges.push(i, j); }
      }
    const lineGeo = new THREE.BufferGeometry();
    lineGeo.setIndex(new THREE.BufferAttribute(new Uint32Array(edges), 1));
    lineGeo.setAttribute('position', A.position);
    A.mesh = new THREE.Mesh(geo, fillMaterial);
    A.lines = new THREE.LineSegments(lineGeo, lineMaterial);
    // The bounds move every frame; the cameras already frame all frames.
    A.mesh.frustumCulled = A.lines.frustumCulled = false;
    A.scene = new THREE.Scene();
    A.key = new THREE.DirectionalLight(0xffffff, KEY);
    A.scene.add(A.mesh, A.lines, new THREE.AmbientLight(0xffffff, AMBIENT), A.key);
    // The two cameras of data.js (front, side): orthographic along -back,
    // s pixels per unit, depth bounding |d·back| of every vertex of every
    // frame, as src/render/raster.c projects.
    const [pw, ph] = D.panel;
    A.cameras = a.cameras.map((c) => {
      const hw = pw / 2 / c.scale, hh = ph / 2 / c.scale;
      const cam = new THREE.OrthographicCamera(-hw, hw, hh, -hh, 0, 2 * c.depth);
      const v = (x) => new THREE.Vector3(...x);
      cam.matrixAutoUpdate = false;
      cam.matrix.makeBasis(v(c.right), v(c.up), v(c.back))
        .setPosition(v(c.back).multiplyScalar(c.depth).add(v(c.center)));
      cam.updateMatrixWorld(true);
      cam.light = v([0, 1, 2].map((d) => LIGHT[0] * c.right[d] + LIGHT[1] * c.up[d] + LIGHT[2] * c.back[d])).normalize();
      return cam;
    });
    A.shown = { frame: -1, color: null, smooth: null };
    return A;
  });

  // Per-vertex normals as raster.c: area-weighted, summed over welded vertices.
  const normals = (A, p) => {
    const nw = A.weld ? Math.max(...A.weld) + 1 : A.nv;
    const acc = new Float64Array(3 * nw), out = new Float32Array(3 * A.nv), I = A.index;
    const id = (v) => (A.weld ? A.weld[v] : v);
    for (let t = 0; t < I.length; t += 3) {
      const a = 3 * I[t], b = 3 * I[t + 1], c = 3 * I[t + 2];
      const e1 = [p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]];
      const e2 = [p[c] - p[a], p[c + 1] - p[a + 1], p[c + 2] - p[a + 2]];
      const n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
      for (let k = 0; k < 3; k++) { const v = 3 * id(I[t + k]); acc[v] += n[0]; acc[v + 1] += n[1]; acc[v + 2] += n[2]; }
    }
    for (let i = 0; i < A.nv; i++) {
      const v = 3 * id(i), l = Math.hypot(acc[v], acc[v + 1], acc[v + 2]) || 1;
      out[3 * i] = acc[v] / l; out[3 * i + 1] = acc[v + 1] / l; out[3 * i + 2] = acc[v + 2] / l;
    }
    return out;
  };

  // UI.
  const state = { frame: 0, t: 0, playing: true, speed: 1, color: D.color, view: 'front', wire: false, smooth: false };
  const modes = ['plain', 'parts', 'error', 'penetration'].filter((m) => actors.some((A) => A.colors[m]));
  if (!modes.includes(state.color)) state.color = 'plain';
  for (const m of modes) { const o = document.createElement('option'); o.value = o.textContent = m; $('color').appendChild(o); }
  $('color').value = state.color;
  $('scrub').max = String(D.frames - 1);
  $('last').textContent = String(D.frames - 1);
  $('scalemax').textContent = D.scaleMax;

  const views = () => (state.view === 'both' ? [0, 1] : state.view === 'side' ? [1] : [0]);
  const layout = () => {
    const [pw, ph] = D.panel, n = actors.length * views().length;
    if (canvas.width !== pw * n) canvas.width = pw * n;
    if (canvas.height !== ph) canvas.height = ph;
    canvas.style.width = canvas.width + 'px'; canvas.style.height = canvas.height + 'px';
    const names = $('names'); names.innerHTML = '';
    for (const A of actors) for (let v of views()) {
      const d = document.createElement('div'); d.style.width = pw + 'px';
      d.textContent = `${A.a.role}: ${A.a.name}${views().length > 1 ? (v ? ' (side)' : ' (front)') : ''}`;
      names.appendChild(d);
    }
    $('scale').style.display = state.color === 'error' ? 'flex' : 'none';
  };

  // Loads frame f's positions (and normals, colours when they change) into
  // the actor's attributes.
  const update = (A, f) => {
    const S = A.shown, nv = A.nv, c = A.colors[state.color] || A.colors.plain;
    if (S.frame === f && S.color === state.color && S.smooth === state.smooth) return;
    const p = A.pos.subarray(3 * nv * f, 3 * nv * (f + 1));
    if (S.frame !== f) { A.position.array.set(p); A.position.needsUpdate = true; }
    if (state.smooth && (S.frame !== f || !S.smooth)) { A.normal.array.set(normals(A, p)); A.normal.needsUpdate = true; }
    if (S.color !== state.color || (c.perFrame && S.frame !== f)) {
      A.color.array.set(c.perFrame ? c.rgb.subarray(3 * nv * f, 3 * nv * (f + 1)) : c.rgb);
      A.color.needsUpdate = true;
    }
    Object.assign(S, { frame: f, color: state.color, smooth: state.smooth });
  };

  const draw = () => {
    layout();
    const [pw, ph] = D.panel;
    if (renderer.domElement.width !== canvas.width || renderer.domElement.height !== canvas.height)
      renderer.setSize(canvas.width, canvas.height);
    renderer.setScissorTest(false);
    renderer.clear();
    renderer.setScissorTest(true);
    if (fillMaterial.flatShading === state.smooth) { fillMaterial.flatShading = !state.smooth; fillMaterial.needsUpdate = true; }
    let slot = 0;
    for (const A of actors) {
      update(A, Math.min(state.frame, A.frames - 1));
      A.lines.visible = state.wire;
      for (const v of views()) {
        const cam = A.cameras[v];
        renderer.setViewport(slot * pw, 0, pw, ph);
        renderer.setScissor(slot * pw, 0, pw, ph);
        slot++;
        A.key.position.copy(cam.light);
        renderer.render(A.scene, cam);
      }
    }
    $('frame').textContent = String(state.frame);
    $('scrub').value = String(state.frame);
  };

  const setFrame = (k) => { state.frame = Math.max(0, Math.min(D.frames - 1, k | 0)); state.t = state.frame; draw(); };
  const setPlaying = (p) => { state.playing = p; $('play').textContent = p ? 'Pause' : 'Play'; };
  $('play').onclick = () => setPlaying(!state.playing);
  $('scrub').oninput = (e) => { setPlaying(false); setFrame(+e.target.value); };
  $('speed').onchange = (e) => { state.speed = +e.target.value; };
  $('color').onchange = (e) => { state.color = e.target.value; draw(); };
  $('viewsel').onchange = (e) => { state.view = e.target.value; draw(); };
  $('wire').onchange = (e) => { state.wire = e.target.checked; draw(); };
  $('smooth').onchange = (e) => { state.smooth = e.target.checked; draw(); };

  let last = null;
  const tick = (now) => {
    if (last !== null && state.playing && D.frames > 1) {
      state.t = (state.t + ((now - last) / 1000) * D.fps * state.speed) % D.frames;
      const k = Math.floor(state.t);
      if (k !== state.frame) { state.frame = k; draw(); }
    }
    last = now;
    requestAnimationFrame(tick);
  };

  window.mimicSetFrame = (k) => { setPlaying(false); setFrame(k); return state.frame; };
  window.mimicPause = () => setPlaying(false);
  window.mimicPlay = () => setPlaying(true);
  window.mimicRenderer = renderer;
  window.mimicSetView = (v) => { state.view = v; $('viewsel').value = v; draw(); };
  window.mimicPixels = () => {
    draw();
    const gl = renderer.getContext();
    const w = canvas.width, h = canvas.height, px = new Uint8Array(4 * w * h), row = 4 * w;
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    const flip = new Uint8Array(px.length);
    for (let y = 0; y < h; y++) flip.set(px.subarray((h - 1 - y) * row, (h - y) * row), y * row);
    let s = '';
    for (let i = 0; i < flip.length; i += 0x8000) s += String.fromCharCode.apply(null, flip.subarray(i, i + 0x8000));
    return { width: w, height: h, rgba: btoa(s) };
  };
  draw();
  requestAnimationFrame(tick);
})();
