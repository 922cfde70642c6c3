// mimic view: WebGL 2 player for the data.js that `mimic view` writes.
// Cameras, lighting and colours follow src/render/raster.c, so a frame here
// matches `mimic render --frame K --size WxH --view V` pixel for pixel in
// silhouette. Test hooks: window.mimicSetFrame(k), mimicPause(), mimicPlay(),
// mimicPixels() (RGBA of the canvas, top row first, base64).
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

  const canvas = $('view');
  const gl = canvas.getContext('webgl2', { antialias: false, preserveDrawingBuffer: true });
  if (!gl) fail('WebGL 2 is not available in this browser');

  const VS = `#version 300 es
  in vec3 pos; in vec3 nrm; in vec3 col;
  uniform vec3 center, right, up, back; uniform vec2 halfSize; uniform float scale, depth;
  out vec3 vWorld; out vec3 vN; out vec3 vCol;
  void main() {
    vec3 d = pos - center;
    gl_Position = vec4(scale * dot(d, right) / halfSize.x, scale * dot(d, up) / halfSize.y,
                       -dot(d, back) / depth, 1.0);
    vWorld = pos; vN = nrm; vCol = col;
  }`;
  const FS = `#version 300 es
  precision highp float;
  in vec3 vWorld; in vec3 vN; in vec3 vCol;
  uniform vec3 light; uniform int smoothN; uniform int lines;
  out vec4 color;
  void main() {
    if (lines == 1) { color = vec4(0.15, 0.15, 0.15, 1.0); return; }
    vec3 n = smoothN == 1 ? normalize(vN) : normalize(cross(dFdx(vWorld), dFdy(vWorld)));
    float shade = 0.2 + 0.8 * abs(dot(n, light));
    color = vec4(min(vCol * shade, vec3(1.0)), 1.0);
  }`;
  const compile = (type, src) => {
    const s = gl.createShader(type);
    gl.shaderSource(s, src); gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) fail(gl.getShaderInfoLog(s));
    return s;
  };
  const prog = gl.createProgram();
  gl.attachShader(prog, compile(gl.VERTEX_SHADER, VS));
  gl.attachShader(prog, compile(gl.FRAGMENT_SHADER, FS));
  gl.bindAttribLocation(prog, 0, 'pos'); gl.bindAttribLocation(prog, 1, 'nrm'); gl.bindAttribLocation(prog, 2, 'col');
  gl.linkProgram(prog);
  if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) fail(gl.getProgramInfoLog(prog));
  const U = {};
  for (const n of ['center', 'right', 'up', 'back', 'halfSize', 'scale', 'depth', 'light', 'smoothN', 'lines'])
    U[n] = gl.getUniformLocation(prog, n);

  const GREY = [190, 190, 190];
  const actors = D.actors.map((a) => {
    const A = {
      a, nv: a.nv, frames: a.frames,
      index: words(a.index, Uint32Array), pos: words(a.pos, Float32Array),
      weld: a.weld ? words(a.weld, Uint32Array) : null,
      colors: {}, vao: gl.createVertexArray(),
      bPos: gl.createBuffer(), bNrm: gl.createBuffer(), bCol: gl.createBuffer(),
      bIdx: gl.createBuffer(), bEdge: gl.createBuffer(),
    };
    for (const [k, c] of Object.entries(a.colors)) A.colors[k] = { perFrame: c.perFrame, rgb: bytes(c.rgb) };
    const plain = new Uint8Array(3 * a.nv);
    for (let i = 0; i < plain.length; i++) plain[i] = GREY[i % 3];
    A.colors.plain = { perFrame: false, rgb: plain };
    // Unique edges for the wireframe.
    const seen = new Set(), edges = [];
    for (let t = 0; t < a.ntri; t++)
      for (let e = 0; e < 3; e++) {
        let i = A.index[3 * t + e], j = A.index[3 * t + (e + 1) % 3];
        if (i > j) [i, j] = [j, i];
        const key = i * a.nv + j;
        if (!seen.has(key)) { seen.add(key); edges.push(i, j); }
      }
    A.nedge = edges.length;
    gl.bindVertexArray(A.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, A.bPos); gl.enableVertexAttribArray(0); gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, A.bNrm); gl.enableVertexAttribArray(1); gl.vertexAttribPointer(1, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, A.bCol); gl.enableVertexAttribArray(2); gl.vertexAttribPointer(2, 3, gl.UNSIGNED_BYTE, true, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, A.bIdx); gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, A.index, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, A.bEdge); gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, new Uint32Array(edges), gl.STATIC_DRAW);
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

  const draw = () => {
    layout();
    const [pw, ph] = D.panel;
    gl.disable(gl.SCISSOR_TEST);
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.clearColor(1, 1, 1, 1); gl.clearDepth(1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST); gl.depthFunc(gl.LESS);
    gl.useProgram(prog);
    let slot = 0;
    for (const A of actors) {
      const f = Math.min(state.frame, A.frames - 1), nv = A.nv;
      const p = A.pos.subarray(3 * nv * f, 3 * nv * (f + 1));
      gl.bindBuffer(gl.ARRAY_BUFFER, A.bPos); gl.bufferData(gl.ARRAY_BUFFER, p, gl.DYNAMIC_DRAW);
      gl.bindBuffer(gl.ARRAY_BUFFER, A.bNrm); gl.bufferData(gl.ARRAY_BUFFER, state.smooth ? normals(A, p) : new Float32Array(3 * nv), gl.DYNAMIC_DRAW);
      const c = A.colors[state.color] || A.colors.plain;
      const rgb = c.perFrame ? c.rgb.subarray(3 * nv * f, 3 * nv * (f + 1)) : c.rgb;
      gl.bindBuffer(gl.ARRAY_BUFFER, A.bCol); gl.bufferData(gl.ARRAY_BUFFER, rgb, gl.DYNAMIC_DRAW);
      for (const v of views()) {
        const cam = A.a.cameras[v];
        gl.viewport(slot * pw, 0, pw, ph);
        gl.scissor(slot * pw, 0, pw, ph);
        slot++;
        gl.uniform3fv(U.center, cam.center); gl.uniform3fv(U.right, cam.right);
        gl.uniform3fv(U.up, cam.up); gl.uniform3fv(U.back, cam.back);
        gl.uniform2f(U.halfSize, pw / 2, ph / 2); gl.uniform1f(U.scale, cam.scale); gl.uniform1f(U.depth, cam.depth);
        // The key light of raster.c: (-0.25, 0.35, 0.9) in camera axes.
        const L = [0, 1, 2].map((d) => -0.25 * cam.right[d] + 0.35 * cam.up[d] + 0.9 * cam.back[d]);
        const ll = Math.hypot(...L);
        gl.uniform3f(U.light, L[0] / ll, L[1] / ll, L[2] / ll);
        gl.uniform1i(U.smoothN, state.smooth ? 1 : 0);
        gl.bindVertexArray(A.vao);
        gl.uniform1i(U.lines, 0);
        gl.enable(gl.POLYGON_OFFSET_FILL); gl.polygonOffset(1, 1);
        gl.drawElements(gl.TRIANGLES, A.index.length, gl.UNSIGNED_INT, 0);
        gl.disable(gl.POLYGON_OFFSET_FILL);
        if (state.wire) {
          gl.uniform1i(U.lines, 1);
          gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, A.bEdge);
          gl.drawElements(gl.LINES, A.nedge, gl.UNSIGNED_INT, 0);
          gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, A.bIdx);
        }
        gl.bindVertexArray(null);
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
  window.mimicSetView = (v) => { state.view = v; $('viewsel').value = v; draw(); };
  window.mimicPixels = () => {
    draw();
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
