// vrt in the browser: the embeddable viewer (createViewer, <vrt-viewer>) over the wasm build
// of vrt's renderer (web/pkg, built by `cargo xtask web`). See docs/web.md.

import init, { createViewer as createRaw } from './pkg/vrt_web.js';

let wasmReady = null;

/** Reads a File or a fetch Response body to a Uint8Array, reporting (done, total) bytes. */
async function readAll(stream, total, onProgress) {
  const reader = stream.getReader();
  const parts = [];
  let done = 0;
  for (;;) {
    const { value, done: end } = await reader.read();
    if (end) break;
    parts.push(value);
    done += value.length;
    onProgress?.(done, total);
  }
  const out = new Uint8Array(done);
  let at = 0;
  for (const p of parts) { out.set(p, at); at += p.length; }
  return out;
}

/**
 * Opens a vrt view on `canvas` (its width and height attributes are the render size).
 * opts: { wasmUrl, onError(message), onProgress(done, total, name), onInfo(text), show }
 * (show: false renders frames without drawing them on the canvas, for pixels() and bench()).
 * Resolves to a viewer whose frames are submitted from requestAnimationFrame, never waited for.
 */
export async function createViewer(canvas, opts = {}) {
  if (!navigator.gpu) throw new Error('this browser has no WebGPU (navigator.gpu is missing)');
  wasmReady ??= init({ module_or_path: opts.wasmUrl ?? new URL('./pkg/vrt_web_bg.wasm', import.meta.url) });
  await wasmReady;
  opts.onInfo?.('wasm loaded');
  const raw = await createRaw(canvas);
  if (opts.show === false) raw.show = false;
  return new Viewer(raw, canvas, opts);
}

class Viewer {
  constructor(raw, canvas, opts) {
    this.raw = raw;
    this.canvas = canvas;
    this.opts = opts;
    this.stopped = false;
    this.waiting = [];
    this.gestures();
    const loop = () => {
      if (this.stopped) return;
      try {
        if (this.raw.frame()) this.settle(null);
      } catch (e) {
        this.error(String(e));
        this.settle(String(e));
      }
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  get adapter() { return this.raw.adapter; }
  error(msg) { (this.opts.onError ?? console.error)(msg); }

  /** Opens File objects (drop, picker) as a new scene; throws the loader's message. */
  async openFiles(files) {
    const names = [], bytes = [];
    for (const f of files) {
      names.push(f.name);
      bytes.push(await readAll(f.stream(), f.size, (d, t) => this.opts.onProgress?.(d, t, f.name)));
    }
    return this.raw.open(names, bytes);
  }

  /** Opens bytes already in memory: names[i] (which picks the reader) for bytes[i]. */
  openBytes(names, bytes) { return this.raw.open(names, bytes); }

  /** Fetches a URL (same origin, or one that allows it) and opens it. */
  async openUrl(url) {
    const r = await fetch(url);
    if (!r.ok) throw new Error(`${url}: HTTP ${r.status} ${r.statusText}`);
    const name = decodeURIComponent(new URL(url, location.href).pathname.split('/').pop() || 'file');
    const total = Number(r.headers.get('Content-Length')) || 0;
    const data = await readAll(r.body, total, (d, t) => this.opts.onProgress?.(d, t, name));
    return this.raw.open([name], [data]);
  }

  /** Renders the view again on the next animation frame. */
  redraw() { this.raw.redraw(); }
  /** Whether frames are drawn on the canvas (on unless created with show: false). */
  get show() { return this.raw.show; }
  set show(on) { this.raw.show = on; }
  /**
   * Renders the view again and resolves right after that frame is submitted, in the same
   * animation frame: the canvas still holds it then, so `drawImage(canvas)` or
   * `canvas.toDataURL()` in the code after `await v.drawn()` reads this frame (a WebGPU canvas
   * read in a later task may come back blank: headless Chromium gives transparent black).
   * Rejects with the error if the frame fails, or if the viewer is stopped first.
   */
  drawn() {
    if (this.stopped) return Promise.reject(new Error('the viewer was stopped'));
    this.redraw();
    return new Promise((ok, no) => this.waiting.push([ok, no]));
  }
  openDefault() { this.raw.openDefault(); }
  resetView() { this.raw.resetView(); }
  levelInfo() { return this.raw.levelInfo(); }
  setLevel(x) { this.raw.setLevel(x); }
  setMoleculeStyle(style, color) { this.raw.setMoleculeStyle(style, color); }
  setEffect(name, on) { this.raw.setEffect(name, on); }
  effect(name) { return this.raw.effect(name); }
  hasMolecules() { return this.raw.hasMolecules(); }
  resize(w, h) { this.canvas.width = w; this.canvas.height = h; this.raw.resize(w, h); }
  /** RGBA8 pixels of a fresh frame (what `vrt render` writes). */
  pixels() { return this.raw.pixels(); }
  /** Median frame time in ms over `frames` frames, each waited for. */
  bench(frames = 10) { return this.raw.bench(frames); }

  /** Saves the current view as a PNG download. */
  async savePng(name = 'vrt.png') {
    const px = await this.raw.pixels();
    const c = document.createElement('canvas');
    c.width = this.canvas.width; c.height = this.canvas.height;
    c.getContext('2d').putImageData(new ImageData(new Uint8ClampedArray(px.buffer), c.width, c.height), 0, 0);
    const blob = await new Promise((ok) => c.toBlob(ok, 'image/png'));
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }

  stop() {
    this.stopped = true;
    this.settle('the viewer was stopped');
  }

  /** Resolves the drawn() promises waiting for a frame, or rejects them with `err`. */
  settle(err) {
    const w = this.waiting;
    this.waiting = [];
    for (const [ok, no] of w) err === null ? ok() : no(new Error(err));
  }

  /** Mouse: left drag orbits, right drag (or shift) pans, the wheel zooms. Touch: one finger
   * orbits, two pan and pinch-zoom. */
  gestures() {
    const c = this.canvas;
    const pts = new Map();
    let last = null;
    c.style.touchAction = 'none';
    c.addEventListener('contextmenu', (e) => e.preventDefault());
    const centre = () => {
      const p = [...pts.values()];
      const x = p.reduce((s, q) => s + q.x, 0) / p.length, y = p.reduce((s, q) => s + q.y, 0) / p.length;
      const d = p.length > 1 ? Math.hypot(p[0].x - p[1].x, p[0].y - p[1].y) : 0;
      return { x, y, d };
    };
    c.addEventListener('pointerdown', (e) => {
      c.setPointerCapture(e.pointerId);
      pts.set(e.pointerId, { x: e.offsetX, y: e.offsetY, button: e.button, shift: e.shiftKey });
      last = centre();
    });
    const end = (e) => { pts.delete(e.pointerId); last = pts.size ? centre() : null; };
    c.addEventListener('pointerup', end);
    c.addEventListener('pointercancel', end);
    c.addEventListener('pointermove', (e) => {
      const p = pts.get(e.pointerId);
      if (!p || !last) return;
      p.x = e.offsetX; p.y = e.offsetY;
      const now = centre();
      const scale = c.width / Math.max(1, c.clientWidth);
      const dx = (now.x - last.x) * scale, dy = (now.y - last.y) * scale;
      if (pts.size >= 2) {
        this.raw.pan(dx, dy);
        if (last.d > 0 && now.d > 0) this.raw.zoom(last.d / now.d);
      } else if (p.button === 2 || p.button === 1 || p.shift) {
        this.raw.pan(dx, dy);
      } else {
        this.raw.orbit(dx, dy);
      }
      last = now;
    });
    c.addEventListener('wheel', (e) => { e.preventDefault(); this.raw.zoom(Math.exp(e.deltaY * 0.001)); }, { passive: false });
    c.addEventListener('dblclick', () => this.raw.resetView());
  }
}

/** <vrt-viewer src="map.mrc" width="640" height="480">: a canvas with a viewer on it. */
class VrtViewerElement extends HTMLElement {
  async connectedCallback() {
    if (this.canvas) return;
    this.canvas = document.createElement('canvas');
    this.canvas.width = Number(this.getAttribute('width')) || 640;
    this.canvas.height = Number(this.getAttribute('height')) || 480;
    this.canvas.style.width = '100%';
    this.appendChild(this.canvas);
    const report = (m) => this.dispatchEvent(new CustomEvent('vrt-error', { detail: m }));
    try {
      this.viewer = await createViewer(this.canvas, { wasmUrl: this.getAttribute('wasm') || undefined, onError: report });
      const src = this.getAttribute('src');
      if (src) await this.viewer.openUrl(src);
      this.dispatchEvent(new CustomEvent('vrt-ready', { detail: this.viewer }));
    } catch (e) {
      report(String(e));
    }
  }
}
if (!customElements.get('vrt-viewer')) customElements.define('vrt-viewer', VrtViewerElement);
