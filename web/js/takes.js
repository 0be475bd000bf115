// Takes: every finished generation is kept as a take (its job id, seed, options and the motion
// JSON the server returned); the takes list under the transport bar flips between them (the
// viewer, the downloads and Regenerate's base_job follow the shown take), Keep deletes the
// others and × deletes one. See docs/web.md "Takes".
import {api} from './api.js';
import {downloadBlob} from './dom.js';
import {loadMesh, qualityMarks, setProgress} from './jobs.js';
import {setPlaying, showPlaybackTime} from './playback.js';
import {saveProject} from './project.js';
import {renderAll} from './render.js';
import {$, app, ui} from './state.js';

export const kFormats = ['bvh', 'glb', 'npz', 'json'];

export const takeLabel = (t) => `Take ${t.n} · seed ${t.seed ?? 'model'}`;

// The base name of the downloads: the project's name (the timeline's "name"; letters, digits,
// - and _), else "motion".
export function fileBase(fallback = 'motion') {
  const s = (app.tl?.name || '').trim().replace(/[^\p{L}\p{N}_-]+/gu, '-')
      .replace(/^-+|-+$/g, '');
  return s || fallback;
}

// Adds a finished job's take (and shows it). take: {id, seed, options, motion, offset, key,
// diagnostics, refs, message}.
export function addTake(take, {play = true} = {}) {
  app.takes ??= [];
  take.n = Math.max(0, ...app.takes.map((t) => t.n)) + 1;
  app.takes.push(take);
  showTake(app.takes.length - 1, {play});
}

// Shows take i: its motion in the viewer, its downloads, the result the editor works on.
export function showTake(i, {play = false} = {}) {
  const take = app.takes[i];
  if (!take) return;
  app.shownTake = i;
  ui.viewer.setMotion(take.motion);
  app.result = {id: take.id, offset: take.offset, duration: ui.viewer.duration, stale: false,
                key: take.key, quality: qualityMarks(take.diagnostics, take.refs || [], take.offset)};
  renderDownloads();
  renderAll();
  renderTakes();
  $('viewer-hint').style.display = 'none';
  $('btn-play').disabled = false;
  $('scrub').disabled = false;
  $('scrub').max = String(app.result.duration);
  if ($('chk-mesh').checked) loadMesh();
  app.playback.t = Math.min(app.playback.t, app.result.duration);
  if (play) {
    app.playback.t = 0;
    setPlaying(true);
  } else {
    showPlaybackTime();
  }
  saveProject();
}

// The download buttons of the shown take (off without one). They are buttons, not links to
// the job's URL: every way of downloading (a click, Enter, Space) goes through downloadShown,
// so a job the server no longer has falls back to POST /api/export, and no href names a job
// (a copied or middle-clicked link would bypass that).
export function renderDownloads() {
  const take = app.takes?.[app.shownTake];
  for (const fmt of kFormats) {
    $(`dl-${fmt}`).disabled = !take;
  }
}

// A click on a download: the shown take's file, named after the project and the take (the
// server's own name would be motion.FMT); the motion JSON comes from the take itself.
export async function downloadShown(e, fmt) {
  const take = app.takes?.[app.shownTake];
  if (!take || e.defaultPrevented) return;
  e.preventDefault();
  const name = `${fileBase()}-take${take.n}.${fmt}`;
  if (fmt === 'json') {
    downloadBlob(name, new Blob([JSON.stringify(take.motion)], {type: 'application/json'}));
    return;
  }
  try {
    downloadBlob(name, await fetchTakeFile(take, fmt));
  } catch (err) {
    setProgress(1, `could not download the ${fmt}`, 'error', {message: `The ${fmt} of ${takeLabel(take)}: ${err.message}`});
  }
}

// The take's file in `fmt`: from its job while the server has it, else (404: restarted or
// evicted, 409: not a finished job there) exported from the take's own motion JSON by
// POST /api/export. Throws an Error in plain words.
async function fetchTakeFile(take, fmt) {
  const failed = async (r) => {
    const text = await r.text().catch(() => '');
    try {
      return JSON.parse(text).error || `HTTP ${r.status}`;
    } catch (e) {
      return `HTTP ${r.status}`;
    }
  };
  let r;
  try {
    r = await fetch(api.resultUrl(take.id, fmt));
    if (r.ok) return await r.blob();
    if (r.status !== 404 && r.status !== 409) throw new Error(await failed(r));
    r = await fetch(api.exportUrl(fmt), {method: 'POST', headers: {'Content-Type': 'application/json'},
                                         body: JSON.stringify(take.motion)});
  } catch (err) {
    if (err instanceof TypeError) throw new Error(`the server is unreachable (${err.message})`);
    throw err;
  }
  if (r.ok) return r.blob();
  const why = await failed(r);
  if (r.status === 404 && /no such endpoint/.test(why)) {
    throw new Error('the server no longer has this job and is too old to export a saved take ' +
                    '(no POST /api/export): Generate it again, or download the JSON');
  }
  throw new Error(`the server no longer has this job, and exporting the saved motion failed: ${why}`);
}

export function deleteTake(i) {
  if (!app.takes?.[i]) return;
  const shown = app.takes[app.shownTake];
  app.takes.splice(i, 1);
  if (!app.takes.length) {
    clearResult();
  } else if (shown && app.takes.includes(shown)) {
    app.shownTake = app.takes.indexOf(shown);
    renderTakes();
  } else {
    showTake(Math.min(i, app.takes.length - 1));
  }
  saveProject();
  const first = $('takes-list').querySelector('.take-show[aria-pressed="true"]');
  if (first) first.focus();
}

// Keep: the shown take stays, the others go.
export function keepShownTake() {
  const take = app.takes?.[app.shownTake];
  if (!take) return;
  app.takes = [take];
  app.shownTake = 0;
  renderTakes();
  saveProject();
  setProgress(1, `kept ${takeLabel(take)}`, 'done');
}

// No take left: no result, an empty viewer.
export function clearResult() {
  app.takes = [];
  app.shownTake = -1;
  app.result = null;
  ui.viewer.clearMotion();
  setPlaying(false);
  $('btn-play').disabled = true;
  $('scrub').disabled = true;
  $('viewer-hint').style.display = '';
  renderDownloads();
  renderAll();
  renderTakes();
  $('stale-note').hidden = true;
}

// The takes list: one toggle button per take (the shown one pressed), its delete button; Keep.
export function renderTakes() {
  const box = $('takes');
  const list = $('takes-list');
  const takes = app.takes || [];
  box.hidden = takes.length === 0;
  list.replaceChildren(...takes.map((t, i) => {
    const li = document.createElement('li');
    li.className = 'take';
    const b = document.createElement('button');
    b.className = 'take-show';
    b.textContent = takeLabel(t);
    b.setAttribute('aria-pressed', i === app.shownTake ? 'true' : 'false');
    b.title = `Show ${takeLabel(t)} (job ${t.id}): the viewer, the downloads and Regenerate use it`;
    b.addEventListener('click', () => showTake(i));
    b.addEventListener('keydown', (e) => {
      if (e.key === 'Delete') {
        e.preventDefault();
        e.stopPropagation();
        deleteTake(i);
        return;
      }
      const d = e.key === 'ArrowRight' || e.key === 'ArrowDown' ? 1 :
                e.key === 'ArrowLeft' || e.key === 'ArrowUp' ? -1 : 0;
      if (!d || !takes[i + d]) return;
      e.preventDefault();
      e.stopPropagation();
      showTake(i + d);
      list.querySelectorAll('.take-show')[i + d]?.focus();
    });
    const x = document.createElement('button');
    x.className = 'take-delete';
    x.textContent = '×';
    x.setAttribute('aria-label', `Delete ${takeLabel(t)}`);
    x.title = `Delete ${takeLabel(t)}`;
    x.addEventListener('click', () => deleteTake(i));
    li.append(b, x);
    return li;
  }));
  $('btn-keep-take').disabled = takes.length < 2;
}
