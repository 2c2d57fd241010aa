// The page (index.html): drag and drop, the picker, ?url=, the controls. The viewer itself is
// web/vrt.js's createViewer, which other pages embed the same way.
import { createViewer } from './vrt.js';

const $ = (id) => document.getElementById(id);
const msg = (text, error = false) => { $('msg').textContent = text; $('msg').className = error ? 'error' : ''; };
const bar = $('progress');
const progress = (done, total) => {
  bar.style.display = total > 0 && done < total ? 'block' : 'none';
  if (total > 0) bar.value = done / total;
};

const canvas = $('canvas');
const fit = () => {
  const r = canvas.parentElement.getBoundingClientRect();
  return [Math.max(1, Math.round(r.width * devicePixelRatio)), Math.max(1, Math.round(r.height * devicePixelRatio))];
};
[canvas.width, canvas.height] = fit();

let v;
try {
  v = await createViewer(canvas, { onError: (m) => msg(m, true), onProgress: progress });
} catch (e) {
  msg(`vrt cannot start: ${e}`, true);
  throw e;
}
$('adapter').textContent = `WebGPU adapter: ${v.adapter}`;
msg('The default scene. Drop a map or a model here.');

function refreshControls() {
  const l = v.levelInfo();
  $('levelbox').classList.toggle('hidden', !l);
  if (l) {
    Object.assign($('level'), { min: l.min, max: l.max, value: l.level });
    $('levelText').textContent = `${l.level.toPrecision(4)} (${l.sigma.toFixed(2)} σ)`;
  }
  $('molbox').classList.toggle('hidden', !v.hasMolecules());
  $('style').value = 'auto';
  $('shadows').checked = v.effect('shadows');
  $('ao').checked = v.effect('ao');
}
refreshControls();

async function open(what, how) {
  try {
    const note = await how();
    msg(note || `opened ${what}`);
    refreshControls();
  } catch (e) {
    msg(`${e}\n(the previous scene stays)`, true);
  } finally {
    progress(0, 0);
  }
}

const view = $('view');
view.addEventListener('dragover', (e) => { e.preventDefault(); view.classList.add('over'); });
view.addEventListener('dragleave', () => view.classList.remove('over'));
view.addEventListener('drop', (e) => {
  e.preventDefault();
  view.classList.remove('over');
  const files = [...e.dataTransfer.files];
  if (files.length) open(files.map((f) => f.name).join(', '), () => v.openFiles(files));
});
$('pick').addEventListener('change', (e) => {
  const files = [...e.target.files];
  if (files.length) open(files.map((f) => f.name).join(', '), () => v.openFiles(files));
});
$('default').addEventListener('click', () => open('the default scene', async () => { v.openDefault(); return 'The default scene.'; }));
$('level').addEventListener('input', (e) => {
  try { v.setLevel(Number(e.target.value)); refreshControls(); } catch (err) { msg(String(err), true); }
});
const style = () => { try { v.setMoleculeStyle($('style').value, $('color').value); } catch (err) { msg(String(err), true); } };
$('style').addEventListener('change', style);
$('color').addEventListener('change', () => { if ($('style').value === 'auto') $('style').value = 'cartoon'; style(); });
for (const fx of ['shadows', 'ao']) {
  $(fx).addEventListener('change', (e) => { try { v.setEffect(fx, e.target.checked); } catch (err) { msg(String(err), true); } });
}
$('reset').addEventListener('click', () => v.resetView());
$('save').addEventListener('click', () => v.savePng());
let resizeTimer;
new ResizeObserver(() => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => { const [w, h] = fit(); if (w !== canvas.width || h !== canvas.height) v.resize(w, h); }, 150);
}).observe(view);

const url = new URLSearchParams(location.search).get('url');
if (url) open(url, () => v.openUrl(url));
