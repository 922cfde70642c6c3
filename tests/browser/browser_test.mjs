// Browser test of `mimic view`: loads the written page in headless Chromium
// (software WebGL) and checks it against `mimic render`, and that three.js
// (the folder's three.js, window.THREE) is what draws.
// usage: node browser_test.mjs VIEW_DIR RENDER_PNG FRAME [SERVE_URL [TURNED_DIR UPRIGHT_PNG]]
// TURNED_DIR: the page of a character turned to another up direction;
// UPRIGHT_PNG: `mimic render` of it upright; the page must draw it upright.
// Prints one line per check and, last, "browser: N passed, N failed".
import { chromium } from 'playwright-core';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { inflateSync } from 'node:zlib';
import http from 'node:http';

const [viewDir, pngPath, frameArg, serveUrl, turnedDir, uprightPng] = process.argv.slice(2);
const frame = Number(frameArg);
let passed = 0, failed = 0;
const check = (name, ok, detail = '') => {
  if (ok) passed++; else failed++;
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${name}${detail ? ': ' + detail : ''}`);
};

// A PNG decoder for 8-bit RGB/RGBA non-interlaced images (what libpng's
// simplified writer produces): chunks, zlib, the five row filters.
function decodePng(buf) {
  if (buf.readUInt32BE(0) !== 0x89504e47) throw new Error('not a PNG');
  let off = 8, w = 0, h = 0, type = 0, idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off), tag = buf.toString('ascii', off + 4, off + 8);
    const data = buf.subarray(off + 8, off + 8 + len);
    if (tag === 'IHDR') {
      w = data.readUInt32BE(0); h = data.readUInt32BE(4); type = data[9];
      if (data[8] !== 8 || (type !== 2 && type !== 6) || data[12] !== 0) throw new Error('unsupported PNG layout');
    } else if (tag === 'IDAT') idat.push(data);
    else if (tag === 'IEND') break;
    off += 12 + len;
  }
  const bpp = type === 6 ? 4 : 3, stride = w * bpp, raw = inflateSync(Buffer.concat(idat));
  const out = new Uint8Array(w * h * 3), cur = new Uint8Array(stride), prev = new Uint8Array(stride);
  for (let y = 0; y < h; y++) {
    const f = raw[y * (stride + 1)], row = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let i = 0; i < stride; i++) {
      const a = i >= bpp ? cur[i - bpp] : 0, b = prev[i], c = i >= bpp ? prev[i - bpp] : 0;
      let p = 0;
      if (f === 1) p = a; else if (f === 2) p = b; else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) { const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      cur[i] = (row[i] + p) & 255;
    }
    for (let x = 0; x < w; x++) for (let k = 0; k < 3; k++) out[3 * (y * w + x) + k] = cur[x * bpp + k];
    prev.set(cur);
  }
  return { width: w, height: h, rgb: out };
}

// Foreground = any channel away from the white background by more than 8.
const mask = (px, n, channels) => {
  const m = new Uint8Array(n);
  for (let i = 0; i < n; i++)
    for (let k = 0; k < 3; k++) if (px[channels * i + k] < 247) { m[i] = 1; break; }
  return m;
};

const pageErrors = [];
const profile = mkdtempSync(join(tmpdir(), 'mimic-chromium-'));
const ctx = await chromium.launchPersistentContext(profile, {
  executablePath: '/usr/bin/chromium', headless: true,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync',
    '--enable-unsafe-swiftshader'],
  viewport: { width: 1600, height: 1000 },
});
try {
  const page = ctx.pages()[0] || await ctx.newPage();
  const errors = pageErrors;
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  // Nothing may leave the machine: the page must be self-contained.
  const external = [];
  await page.route('**/*', (r) => {
    const u = r.request().url();
    if (u.startsWith('file:') || u.startsWith('data:') || u.startsWith('http://127.0.0.1')) return r.continue();
    external.push(u); return r.abort();
  });

  const t0 = Date.now();
  await page.goto('file://' + resolve(viewDir, 'index.html'));
  await page.waitForFunction(() => typeof window.mimicPixels === 'function', null, { timeout: 20000 });
  console.log(`page ready in ${Date.now() - t0} ms`);

  // three.js, loaded from the folder, is what draws the canvas.
  const three = await page.evaluate(() => ({
    revision: window.THREE && window.THREE.REVISION,
    renderer: !!window.mimicRenderer && window.mimicRenderer instanceof window.THREE.WebGLRenderer &&
      window.mimicRenderer.domElement === document.getElementById('view'),
  }));
  check('three.js draws the canvas', /^\d+$/.test(String(three.revision)) && three.renderer,
    `THREE.REVISION ${three.revision}, WebGLRenderer on #view: ${three.renderer}`);

  const shot = await page.evaluate(() => window.mimicPixels());
  const px = Buffer.from(shot.rgba, 'base64'), n = shot.width * shot.height;
  const fg = mask(px, n, 4).reduce((s, v) => s + v, 0);
  check('canvas is not blank', fg > n * 0.01, `${fg} of ${n} pixels differ from the background`);

  const f0 = Number(await page.textContent('#frame'));
  await page.waitForTimeout(1200);
  const f1 = Number(await page.textContent('#frame'));
  check('frame counter advances while playing', f1 !== f0, `${f0} -> ${f1}`);

  const set = await page.evaluate((k) => window.mimicSetFrame(k), frame);
  const counter = Number(await page.textContent('#frame'));
  check('mimicSetFrame pauses on the frame', set === frame && counter === frame, `frame ${counter}`);
  await page.waitForTimeout(300);
  check('paused frame stays', Number(await page.textContent('#frame')) === frame);

  const view = await page.evaluate(() => window.mimicPixels());
  const ref = decodePng(readFileSync(pngPath));
  if (ref.width !== view.width || ref.height < view.height) {
    check('page and render have the same layout', false, `${view.width}x${view.height} vs ${ref.width}x${ref.height}`);
  } else {
    // The render may carry a scale-bar strip below the panels: compare panels.
    const vm = mask(Buffer.from(view.rgba, 'base64'), view.width * view.height, 4);
    const rm = mask(ref.rgb, view.width * view.height, 3);
    let inter = 0, uni = 0;
    for (let i = 0; i < vm.length; i++) { inter += vm[i] & rm[i]; uni += vm[i] | rm[i]; }
    const iou = uni ? inter / uni : 0;
    check(`silhouette of frame ${frame} matches mimic render`, iou >= 0.9, `IoU ${iou.toFixed(4)} (${inter}/${uni})`);
    // Same flat Lambert shading of the same colours where both cover a
    // pixel; edge pixels may sample a neighbouring face, hence a mean.
    const vp = Buffer.from(view.rgba, 'base64');
    let diff = 0;
    for (let i = 0; i < vm.length; i++)
      if (vm[i] & rm[i]) for (let k = 0; k < 3; k++) diff += Math.abs(vp[4 * i + k] - ref.rgb[3 * i + k]);
    const mean = inter ? diff / (3 * inter) : 255;
    check(`shading of frame ${frame} matches mimic render`, mean < 8, `mean |RGB difference| ${mean.toFixed(2)} of 255`);
  }

  for (const sel of ['#wire', '#smooth']) await page.click(sel);
  await page.selectOption('#viewsel', 'both');
  for (const mode of await page.$$eval('#color option', (o) => o.map((x) => x.value))) await page.selectOption('#color', mode);
  const after = await page.evaluate(() => window.mimicPixels());
  check('controls (wireframe, smooth, both views, colour modes) keep it drawing',
    after.width === 2 * view.width && mask(Buffer.from(after.rgba, 'base64'), after.width * after.height, 4).some((v) => v));

  if (serveUrl) {
    await page.goto(serveUrl);
    await page.waitForFunction(() => typeof window.mimicPixels === 'function', null, { timeout: 20000 });
    const s = await page.evaluate(() => window.mimicPixels());
    check('page works over --serve', mask(Buffer.from(s.rgba, 'base64'), s.width * s.height, 4).some((v) => v));
    const status = (p) => new Promise((ok) => {
      const u = new URL(serveUrl);
      http.get({ host: u.hostname, port: u.port, path: p }, (r) => { r.resume(); ok(r.statusCode); })
        .on('error', () => ok(0));
    });
    const codes = [await status('/../../../../etc/passwd'), await status('/%2e%2e/%2e%2e/etc/passwd'),
      await status('/index.html'), await status('/missing.js')];
    check('server refuses path traversal, serves files', codes[0] === 403 && codes[1] === 403 &&
      codes[2] === 200 && codes[3] === 404, codes.join(' '));
  }
  if (turnedDir) {
    await page.goto('file://' + resolve(turnedDir, 'index.html'));
    await page.waitForFunction(() => typeof window.mimicPixels === 'function', null, { timeout: 20000 });
    const t = await page.evaluate(() => window.mimicPixels());
    const up = decodePng(readFileSync(uprightPng));
    const tm = mask(Buffer.from(t.rgba, 'base64'), t.width * t.height, 4), um = mask(up.rgb, up.width * up.height, 3);
    let inter = 0, uni = 0;
    if (t.width === up.width && t.height === up.height)
      for (let i = 0; i < tm.length; i++) { inter += tm[i] & um[i]; uni += tm[i] | um[i]; }
    const iou = uni ? inter / uni : 0;
    check('a character turned to -x is drawn upright', iou >= 0.9,
      `IoU ${iou.toFixed(4)} against the upright render (${t.width}x${t.height}, ${up.width}x${up.height})`);
  }
  check('no console errors', errors.length === 0, errors.slice(0, 3).join(' | '));
  check('no network requests outside the machine', external.length === 0, external.slice(0, 3).join(' '));
} catch (e) {
  check('browser test ran', false, String(e && e.stack || e));
  if (pageErrors.length) console.log('page errors: ' + pageErrors.slice(0, 5).join(' | '));
} finally {
  await ctx.close();
  rmSync(profile, { recursive: true, force: true });
}
console.log(`browser: ${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
