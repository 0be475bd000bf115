// The web app: wires the timeline model and view, the strip inspector, server validation
// (POST /api/plan, debounced), generation jobs (POST /api/jobs, polled), the 3D viewer and its
// playback, downloads and import/export. See docs/web.md.
import {api, errorList} from './api.js';
import {EXAMPLES} from './examples.js';
import {applyLimits} from './limits.js';
import {
  BODY_PARTS, activeStrips, cloneTimeline, createTimeline, createTrack, findConflicts,
  findStrip, findTrackOverlaps, fromTimelineJson, removeStrip, resizeStrip, roundTime, span,
  toTimelineJson,
} from './timeline_model.js';
import {TimelineView} from './timeline_view.js';
import {Viewer} from './viewer.js';

const $ = (id) => document.getElementById(id);
const kStorageKey = 'stmc-timeline-v1';
const kValidateDelayMs = 350;
const kPollMs = 250;

const app = {
  tl: null,
  history: [],
  historyIndex: -1,
  selectedId: null,
  validation: {seq: 0, errorsById: new Map(), global: [], warnings: [], predicted: new Map(),
               pending: false},
  job: null,      // {id, refs, snapshot, status}
  result: null,   // {id, offset, duration, stale}
  playback: {t: 0, playing: false, last: 0},
  health: null,
};

// ---- state and history ------------------------------------------------------------------

function loadInitial() {
  try {
    const saved = localStorage.getItem(kStorageKey);
    if (saved) return fromTimelineJson(JSON.parse(saved)).tl;
  } catch (e) {
    console.warn('could not restore the saved timeline', e);
  }
  return createTimeline(2);
}

function commit(what, {focusText = false} = {}) {
  app.history.splice(app.historyIndex + 1);
  app.history.push({what, tl: cloneTimeline(app.tl)});
  if (app.history.length > 200) app.history.shift();
  app.historyIndex = app.history.length - 1;
  try {
    localStorage.setItem(kStorageKey, JSON.stringify(toTimelineJson(app.tl).json));
  } catch (e) { /* private mode: no persistence */ }
  if (app.result) app.result.stale = true;
  renderAll();
  if (focusText) $('strip-text')?.focus();
  scheduleValidate();
}

function undo(step) {
  const i = app.historyIndex + step;
  if (i < 0 || i >= app.history.length) return;
  app.historyIndex = i;
  app.tl = cloneTimeline(app.history[i].tl);
  if (app.selectedId && !findStrip(app.tl, app.selectedId)) app.selectedId = null;
  renderAll();
  scheduleValidate();
}

function replaceTimeline(tl, what) {
  app.tl = tl;
  app.selectedId = null;
  commit(what);
  view.zoomToFit();
}

// ---- rendering --------------------------------------------------------------------------

const view = new TimelineView($('timeline'), {
  timeline: () => app.tl,
  onEdit: (what, opts) => commit(what, opts),
  onSelect: (id) => select(id),
  onScrub: (t) => scrubTimeline(t),
  onRemoveTrack: (track) => {
    if (track.strips.length && !confirm(`Remove "${track.name}" and its ${track.strips.length} ` +
                                        'prompt(s)?')) {
      return;
    }
    app.tl.tracks.splice(app.tl.tracks.indexOf(track), 1);
    if (app.tl.tracks.length === 0) app.tl.tracks.push(createTrack(0));
    commit('remove track');
  },
  onRenameTrack: (track, name) => {
    track.name = name;
    commit('rename track');
  },
  onDragging: () => renderInspectorFields(),
});

function annotate() {
  // The last result's marks, while the timeline is the one it was made from.
  const quality = app.result && !app.result.stale ? app.result.quality : null;
  const conflicts = findConflicts(app.tl, app.validation.predicted);
  const same = findTrackOverlaps(app.tl);
  const ann = new Map();
  for (const track of app.tl.tracks) {
    for (const s of track.strips) {
      ann.set(s.id, {errors: app.validation.errorsById.get(s.id) || [],
                     conflicts: conflicts.get(s.id) || [],
                     predicted: app.validation.predicted.get(s.id) || [],
                     sameTrack: same.get(s.id) || null,
                     quality: quality ? quality.byId.get(s.id) || null : null});
    }
  }
  view.annotations = ann;
  view.seams = quality ? quality.seams : [];
  view.weakJerk = quality ? quality.weakJerk : null;
  return ann;
}

function renderAll() {
  annotate();
  view.selectedId = app.selectedId;
  view.render();
  renderInspector();
  renderProblems();
  $('btn-undo').disabled = app.historyIndex <= 0;
  $('btn-redo').disabled = app.historyIndex >= app.history.length - 1;
  updateActive();
}

function select(id) {
  if (id === app.selectedId) return;
  // Pressing a strip does not move the focus (its pointerdown is cancelled to allow dragging):
  // blur the inspector's field so its pending edit is committed to the strip it belongs to.
  const focused = document.activeElement;
  if (focused && $('inspector').contains(focused)) focused.blur();
  app.selectedId = id;
  view.selectedId = id;
  for (const div of document.querySelectorAll('.strip')) {
    div.classList.toggle('selected', div.dataset.id === id);
  }
  renderInspector();
}

function renderInspector() {
  const box = $('inspector');
  const found = app.selectedId ? findStrip(app.tl, app.selectedId) : null;
  if (!found) {
    box.dataset.strip = '';
    box.innerHTML = `
      <h3>Prompt</h3>
      <p class="hint">Select a strip on the timeline to edit its text, times and body parts.</p>
      <ul class="hint">
        <li><b>Double-click</b> a track (or press its <b>+</b>) to add a prompt.</li>
        <li><b>Drag</b> a strip to move it, its <b>edges</b> to resize; it snaps to 0.1 s and to
          other strips' edges (hold Alt for free dragging).</li>
        <li>Prompts on different tracks may overlap: each drives the <b>body parts</b> you pick
          (none: predicted from the text).</li>
        <li><b>Ctrl+wheel</b> zooms the time axis; click the ruler to move the playhead.</li>
        <li><b>Generate</b> sends the timeline to the server; the motion plays above.</li>
      </ul>`;
    return;
  }
  const {strip, track} = found;
  if (box.dataset.strip !== strip.id) {
    box.dataset.strip = strip.id;
    box.innerHTML = `
      <h3>Prompt <span class="track-tag"></span></h3>
      <label class="field">Text
        <textarea id="strip-text" rows="2" placeholder="describe the motion, e.g. walking forward"
          title="What this prompt does, in plain English"></textarea></label>
      <div class="times">
        <label class="field" title="Start, seconds">Start (s)
          <input id="strip-start" type="number" step="0.1" min="0"></label>
        <label class="field" title="End, seconds">End (s)
          <input id="strip-end" type="number" step="0.1" min="0"></label>
      </div>
      <div class="field">Body parts
        <div class="parts" id="strip-parts" title="The body parts this prompt drives; none: predicted from the text"></div>
        <div class="predicted-note" id="strip-predicted"></div>
      </div>
      <ul class="strip-problems" id="strip-problems"></ul>
      <button id="btn-delete-strip" class="danger" title="Remove this prompt (Delete)">Delete prompt</button>`;
    applyLimits(app.health && app.health.limits, $);
    const text = $('strip-text');
    text.addEventListener('input', () => {
      strip.text = text.value.replace(/[\r\n]+/g, ' ');
      const div = document.querySelector(`.strip[data-id="${strip.id}"] .strip-text`);
      if (div) div.textContent = strip.text.trim() || '(type a prompt)';
      scheduleValidate();
    });
    text.addEventListener('change', () => commit('edit text'));
    text.addEventListener('keydown', (e) => {
      if (e.key === 'Enter') {
        e.preventDefault();
        text.blur();
      }
    });
    for (const [id, edge] of [['strip-start', 'start'], ['strip-end', 'end']]) {
      $(id).addEventListener('change', () => {
        const v = Number($(id).value);
        if (Number.isFinite(v)) resizeStrip(app.tl, strip.id, edge, roundTime(Math.max(0, v)));
        commit(`edit ${edge}`);
      });
    }
    const parts = $('strip-parts');
    for (const p of BODY_PARTS) {
      const b = document.createElement('button');
      b.className = 'part';
      b.dataset.part = p;
      b.textContent = p;
      b.title = `Toggle: this prompt drives the ${p}`;
      b.addEventListener('click', () => {
        const has = strip.bodyparts.includes(p);
        strip.bodyparts = BODY_PARTS.filter((q) => (q === p ? !has : strip.bodyparts.includes(q)));
        commit('body parts');
      });
      parts.appendChild(b);
    }
    $('btn-delete-strip').addEventListener('click', () => deleteSelected());
  }
  box.querySelector('.track-tag').textContent = `on ${track.name}`;
  renderInspectorFields();
}

function renderInspectorFields() {
  const found = app.selectedId ? findStrip(app.tl, app.selectedId) : null;
  if (!found || $('inspector').dataset.strip !== found.strip.id) return;
  const {strip} = found;
  const text = $('strip-text');
  if (document.activeElement !== text) text.value = strip.text;
  for (const [id, v] of [['strip-start', strip.start], ['strip-end', strip.end]]) {
    if (document.activeElement !== $(id)) $(id).value = v;
  }
  for (const b of $('strip-parts').children) {
    const on = strip.bodyparts.includes(b.dataset.part);
    b.classList.toggle('on', on);
    b.setAttribute('aria-pressed', on ? 'true' : 'false');
  }
  const a = view.annotations.get(strip.id) || {};
  $('strip-predicted').textContent = strip.bodyparts.length ? '' :
      a.predicted && a.predicted.length ? `none picked: predicted ${a.predicted.join(', ')}` :
                                          'none picked: predicted from the text';
  const ul = $('strip-problems');
  ul.replaceChildren();
  for (const e of a.errors || []) ul.appendChild(li(e, 'error'));
  for (const c of a.conflicts || []) {
    ul.appendChild(li(`Conflict: ${c.parts.join(', ')} also driven by "${c.other.text}" ` +
                      `(track ${c.otherTrack + 1}) from ${c.from} to ${c.to} s. STMC gives the ` +
                      'part to the prompt with fewer parts (or the later one); untoggle one to ' +
                      'choose yourself.', 'conflict'));
  }
  if (a.sameTrack) ul.appendChild(li(`Overlaps "${a.sameTrack.text}" on the same track.`, 'conflict'));
}

function li(text, cls) {
  const e = document.createElement('li');
  e.className = cls;
  e.textContent = text;
  return e;
}

function renderProblems() {
  const box = $('problems');
  box.replaceChildren();
  const v = app.validation;
  const nStrips = app.tl.tracks.reduce((n, t) => n + t.strips.length, 0);
  const items = [];
  for (const [id, errs] of v.errorsById) {
    const f = findStrip(app.tl, id);
    for (const e of errs) items.push({cls: 'error', text: `"${f ? f.strip.text : '?'}": ${e}`, id});
  }
  for (const e of v.global) items.push({cls: 'error', text: e});
  for (const [id, list] of view.annotations) {
    if (list.conflicts.length) {
      const f = findStrip(app.tl, id);
      items.push({cls: 'conflict', id,
                  text: `"${f.strip.text}": ${list.conflicts[0].parts.join(', ')} conflict with ` +
                        `"${list.conflicts[0].other.text}"`});
    }
  }
  for (const w of v.warnings) items.push({cls: 'warning', text: w});
  if (nStrips === 0) {
    box.appendChild(li('No prompts yet.', 'ok'));
  } else if (items.length === 0) {
    const s = span(app.tl);
    box.appendChild(li(v.pending ? 'checking…' :
                       `✓ ${nStrips} prompt(s), ${roundTime(s.end - s.start)} s: the server ` +
                       'accepts this timeline', 'ok'));
  }
  for (const it of items) {
    const e = li(it.text, it.cls);
    if (it.id) {
      e.classList.add('link');
      e.title = 'Select this strip';
      e.addEventListener('click', () => select(it.id));
    }
    box.appendChild(e);
  }
  box.dataset.state = v.pending ? 'pending' : items.some((i) => i.cls === 'error') ? 'error' : 'ok';
}

// ---- server validation ------------------------------------------------------------------

let validateTimer = null;
function scheduleValidate() {
  clearTimeout(validateTimer);
  // A new edit makes any answer still in flight stale: bump the sequence now, not when the
  // request goes out, or an older answer arriving inside the delay would clear `pending`.
  ++app.validation.seq;
  app.validation.pending = true;
  validateTimer = setTimeout(validate, kValidateDelayMs);
}

// Puts a response's errors on the strips they name (track/interval index into the JSON sent).
function placeErrors(errors, refs) {
  const byId = new Map();
  const global = [];
  for (const e of errors) {
    const id = Number.isInteger(e.track) && Number.isInteger(e.interval) ?
        refs[e.track]?.[e.interval] : undefined;
    const msg = e.message;
    if (id) {
      if (!byId.has(id)) byId.set(id, []);
      byId.get(id).push(msg);
    } else {
      global.push(msg);
    }
  }
  return {byId, global};
}

async function validate() {
  const v = app.validation;
  const seq = v.seq;
  const {json, refs} = toTimelineJson(app.tl);
  if (json.tracks.length === 0) {
    Object.assign(v, {errorsById: new Map(), global: [], warnings: [], predicted: new Map(),
                      pending: false});
    renderAll();
    return;
  }
  const res = await api.plan(json, overlapOption(), $('opt-mode').value);
  if (seq !== v.seq) return;  // an edit came in meanwhile; its own check is scheduled
  v.pending = false;
  v.predicted = new Map();
  v.warnings = [];
  if (res.ok) {
    v.errorsById = new Map();
    v.global = [];
    for (const b of res.data.bodyparts || []) {
      const id = refs[b.track]?.[b.interval];
      if (id) v.predicted.set(id, b.bodyparts || []);
    }
    v.warnings = res.data.warnings || [];
  } else {
    const placed = placeErrors(errorList(res.data), refs);
    v.errorsById = placed.byId;
    v.global = placed.global;
  }
  renderAll();
}

// ---- generation -------------------------------------------------------------------------

function overlapOption() {
  const v = $('opt-overlap').value;
  return v === '' ? undefined : Number(v);
}

function jobOptions() {
  const o = {mode: $('opt-mode').value};
  if ($('opt-sampler').value !== '') o.sampler = $('opt-sampler').value;
  const num = (id) => ($(id).value === '' ? undefined : Number($(id).value));
  if (num('opt-overlap') !== undefined) o.overlap = num('opt-overlap');
  if (num('opt-guidance') !== undefined) o.guidance = num('opt-guidance');
  if (num('opt-steps') !== undefined) o.steps = num('opt-steps');
  if (num('opt-seed') !== undefined) o.seed = num('opt-seed');
  return o;
}

function setProgress(fraction, label, state) {
  $('progress-bar').style.width = `${Math.round(Math.max(0, Math.min(1, fraction)) * 100)}%`;
  $('progress-label').textContent = label;
  $('progress').dataset.state = state;
}

async function generate() {
  const {json, refs} = toTimelineJson(app.tl);
  if (json.tracks.length === 0) {
    setProgress(0, 'add a prompt first', 'error');
    return;
  }
  $('btn-generate').disabled = true;
  setProgress(0, 'submitting…', 'running');
  const res = await api.submit(json, jobOptions());
  if (!res.ok) {
    $('btn-generate').disabled = false;
    if (res.status === 422) {
      const placed = placeErrors(errorList(res.data), refs);
      app.validation.errorsById = placed.byId;
      app.validation.global = placed.global;
      renderAll();
      setProgress(0, 'fix the marked prompts', 'error');
    } else if (res.status === 503) {
      setProgress(0, 'server busy (queue full): try again shortly', 'error');
    } else {
      setProgress(0, res.data.error, 'error');
    }
    return;
  }
  app.job = {id: res.data.id, refs, snapshot: cloneTimeline(app.tl), status: 'queued'};
  $('btn-cancel').disabled = false;
  poll(app.job);
}

async function poll(job) {
  if (app.job !== job) return;
  const res = await api.job(job.id);
  if (app.job !== job) return;
  if (!res.ok) {
    finishJob(`lost the job: ${res.data.error}`, 'error');
    return;
  }
  const j = res.data;
  job.status = j.status;
  const p = j.progress || {};
  if (j.status === 'queued') {
    setProgress(0, 'queued…', 'running');
  } else if (j.status === 'running') {
    const f = p.total ? p.step / p.total : 0;
    setProgress(f, p.total ? `denoising ${p.step} / ${p.total}` : 'running…', 'running');
  } else if (j.status === 'done') {
    setProgress(1, 'loading the motion…', 'running');
    await loadResult(job, j);
    return;
  } else if (j.status === 'failed') {
    finishJob(`failed: ${j.error || 'unknown error'}`, 'error');
    return;
  } else if (j.status === 'cancelled') {
    finishJob('cancelled', 'idle');
    return;
  }
  setTimeout(() => poll(job), kPollMs);
}

function finishJob(label, state, fraction = 0) {
  app.job = null;
  $('btn-generate').disabled = false;
  $('btn-cancel').disabled = true;
  setProgress(fraction, label, state);
}

async function cancel() {
  const job = app.job;
  if (!job) return;
  $('btn-cancel').disabled = true;
  setProgress(0, 'cancelling…', 'running');
  await api.cancel(job.id);
  // The next poll sees "cancelled" (or "done" if it finished first).
}

async function loadResult(job, status) {
  const res = await api.result(job.id, 'json');
  if (!res.ok) {
    finishJob(`could not fetch the motion: ${res.data.error}`, 'error');
    return;
  }
  let motion;
  try {
    motion = JSON.parse(res.text);
    viewer.setMotion(motion);
  } catch (e) {
    finishJob(`bad motion: ${e.message}`, 'error');
    return;
  }
  const offset = span(job.snapshot).start;
  app.result = {id: job.id, offset, duration: viewer.duration, stale: false,
                quality: qualityMarks(status.diagnostics, job.refs, offset)};
  const notes = (status.notes || []).join(' · ');
  finishJob(`done: ${viewer.nFrames} frames${app.result.quality.summary}${notes ? ` · ${notes}` : ''}`,
            'done', 1);
  renderAll();
  $('viewer-hint').style.display = 'none';
  for (const fmt of ['bvh', 'glb', 'npz', 'json']) {
    const a = $(`dl-${fmt}`);
    a.href = api.resultUrl(job.id, fmt);
    a.download = `motion.${fmt}`;
    a.classList.remove('disabled');
  }
  $('btn-play').disabled = false;
  $('scrub').disabled = false;
  $('scrub').max = String(app.result.duration);
  if ($('chk-mesh').checked) loadMesh();
  app.playback.t = 0;
  setPlaying(true);
}

// The job's diagnostics (docs/cleanup.md) as marks: each prompt's evaluator score by strip id
// (the diagnostics list the prompts in the order of the JSON sent, track by track), the seams
// at their times on the editor's clock.
function qualityMarks(d, refs, offset) {
  const byId = new Map();
  const seams = [];
  if (!d) return {byId, seams, summary: ''};
  const next = new Map();
  for (const p of d.prompts || []) {
    const k = next.get(p.track) || 0;
    next.set(p.track, k + 1);
    const id = refs[p.track]?.[k];
    if (id) byId.set(id, p);
  }
  for (const sm of d.seams || []) {
    seams.push({t: offset + sm.time_s, weak: !!sm.weak, jerk: sm.peak_jerk,
                trans: sm.transition_cm});
  }
  const weakSeams = seams.filter((x) => x.weak).length;
  const weakPrompts = [...byId.values()].filter((p) => p.weak).length;
  let summary = '';
  if (Number.isFinite(d.foot_skating_cm_s)) summary += ` · feet slide ${d.foot_skating_cm_s.toFixed(1)} cm/s`;
  if (weakSeams) summary += ` · ${weakSeams} rough seam${weakSeams > 1 ? 's' : ''}`;
  if (weakPrompts) summary += ` · ${weakPrompts} weak prompt${weakPrompts > 1 ? 's' : ''}`;
  return {byId, seams, summary, weakJerk: d.weak_seam_jerk, weakPercentile: d.weak_prompt_percentile};
}

async function loadMesh() {
  if (!app.result) return;
  try {
    const r = await fetch(api.resultUrl(app.result.id, 'glb'));
    if (!r.ok) throw new Error(`HTTP ${r.status}`);
    await viewer.setMeshData(await r.arrayBuffer());
  } catch (e) {
    setProgress(1, `could not load the mesh: ${e.message}`, 'error');
  }
}

// ---- playback ---------------------------------------------------------------------------

function setPlaying(on) {
  const pb = app.playback;
  if (on && !app.result) return;
  if (on && pb.t >= app.result.duration - 1e-6) pb.t = 0;
  pb.playing = on;
  pb.last = performance.now();
  $('btn-play').textContent = on ? '❚❚ Pause' : '▶ Play';
}

// t on the timeline axis (seconds): from the ruler.
function scrubTimeline(t) {
  if (app.result) {
    app.playback.t = Math.min(app.result.duration, Math.max(0, t - app.result.offset));
  } else {
    app.playback.t = t;
  }
  setPlaying(false);
  showTime();
}

function timelineTime() {
  return app.result ? app.result.offset + app.playback.t : app.playback.t;
}

function updateActive() {
  const active = activeStrips(app.tl, timelineTime());
  view.setActive(active.map((s) => s.id));
  $('active-prompts').replaceChildren(...active.map((s) => {
    const e = document.createElement('div');
    e.textContent = `▶ ${s.text}`;
    return e;
  }));
}

function showTime() {
  const pb = app.playback;
  viewer.setTime(pb.t);
  view.setPlayhead(timelineTime());
  updateActive();
  if (app.result) {
    $('scrub').value = String(pb.t);
    const f = Math.round(pb.t * viewer.fps);
    $('time-label').textContent = `${pb.t.toFixed(2)} / ${app.result.duration.toFixed(2)} s · ` +
        `frame ${f + 1}/${viewer.nFrames}${app.result.stale ? ' · timeline edited since' : ''}`;
  } else {
    $('time-label').textContent = `${pb.t.toFixed(2)} s`;
  }
}

function tick(now) {
  const pb = app.playback;
  if (pb.playing && app.result) {
    pb.t += (now - pb.last) / 1000;
    pb.last = now;
    if (pb.t > app.result.duration) {
      if ($('chk-loop').checked) {
        pb.t = 0;
      } else {
        pb.t = app.result.duration;
        setPlaying(false);
      }
    }
    showTime();
    view.scrollToPlayhead();
  }
  requestAnimationFrame(tick);
}

// ---- import / export --------------------------------------------------------------------

function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10000);
}

async function exportText() {
  const {json} = toTimelineJson(app.tl);
  if (json.tracks.length === 0) return;
  const res = await api.formatText(json);
  if (!res.ok) {
    alert(`The timeline cannot be written as text: ${errorList(res.data)[0].message}`);
    return;
  }
  download('timeline.txt', new Blob([res.text], {type: 'text/plain'}));
}

function exportJson() {
  const {json} = toTimelineJson(app.tl);
  download('timeline.json', new Blob([JSON.stringify(json, null, 2) + '\n'],
                                     {type: 'application/json'}));
}

async function importContent(content, nameHint = '') {
  const err = $('import-error');
  err.textContent = '';
  const trimmed = content.trim();
  if (!trimmed) {
    err.textContent = 'Nothing to import: paste a timeline or choose a file.';
    return false;
  }
  let json;
  if (nameHint.endsWith('.json') || trimmed.startsWith('{') || trimmed.startsWith('[')) {
    try {
      json = JSON.parse(trimmed);
    } catch (e) {
      err.textContent = `Not valid JSON: ${e.message}`;
      return false;
    }
  } else {
    const res = await api.parseText(content);
    if (!res.ok) {
      err.textContent = errorList(res.data)
          .map((e) => (e.line ? `line ${e.line}: ${e.message}` : e.message)).join('\n');
      return false;
    }
    json = res.data.timelines ? res.data : res.data.timeline;
  }
  try {
    const {tl, dropped} = fromTimelineJson(json);
    replaceTimeline(tl, 'import');
    if (dropped > 0) {
      setProgress(0, `imported the first timeline of the file (${dropped} more left out)`, 'idle');
    }
    return true;
  } catch (e) {
    err.textContent = e.message;
    return false;
  }
}

// ---- wiring -----------------------------------------------------------------------------

const viewer = new Viewer($('viewer'));

function deleteSelected() {
  if (!app.selectedId) return;
  removeStrip(app.tl, app.selectedId);
  app.selectedId = null;
  commit('delete strip');
}

function wire() {
  const ex = $('examples');
  EXAMPLES.forEach((e, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    o.textContent = e.label;
    ex.appendChild(o);
  });
  ex.addEventListener('change', () => {
    if (ex.value === '') return;
    replaceTimeline(fromTimelineJson(EXAMPLES[Number(ex.value)].timeline).tl,
                    `example ${EXAMPLES[Number(ex.value)].label}`);
    ex.value = '';
  });
  $('btn-new').addEventListener('click', () => replaceTimeline(createTimeline(2), 'new'));
  $('btn-undo').addEventListener('click', () => undo(-1));
  $('btn-redo').addEventListener('click', () => undo(1));
  $('btn-export-text').addEventListener('click', exportText);
  $('btn-export-json').addEventListener('click', exportJson);
  const dlg = $('import-dialog');
  $('btn-import').addEventListener('click', () => {
    $('import-error').textContent = '';
    dlg.showModal();
  });
  $('btn-import-go').addEventListener('click', async (e) => {
    e.preventDefault();
    if (await importContent($('import-text').value)) dlg.close();
  });
  $('import-file').addEventListener('change', async () => {
    const f = $('import-file').files[0];
    if (!f) return;
    const content = await f.text();
    $('import-text').value = content;
    if (await importContent(content, f.name.toLowerCase())) dlg.close();
    $('import-file').value = '';
  });

  $('btn-generate').addEventListener('click', generate);
  $('btn-cancel').addEventListener('click', cancel);
  $('opt-mode').addEventListener('change', scheduleValidate);
  $('opt-overlap').addEventListener('change', scheduleValidate);

  $('btn-add-track').addEventListener('click', () => {
    app.tl.tracks.push(createTrack(app.tl.tracks.length));
    commit('add track');
  });
  $('btn-zoom-in').addEventListener('click', () => view.zoomBy(1.5));
  $('btn-zoom-out').addEventListener('click', () => view.zoomBy(1 / 1.5));
  $('btn-zoom-fit').addEventListener('click', () => view.zoomToFit());
  $('chk-snap').addEventListener('change', () => (view.snap = $('chk-snap').checked));

  $('btn-play').addEventListener('click', () => setPlaying(!app.playback.playing));
  $('scrub').addEventListener('input', () => {
    app.playback.t = Number($('scrub').value);
    setPlaying(false);
    showTime();
  });
  $('chk-follow').addEventListener('change', () => viewer.setFollow($('chk-follow').checked));
  $('chk-skeleton').addEventListener('change',
                                     () => viewer.setSkeletonVisible($('chk-skeleton').checked));
  $('chk-mesh').addEventListener('change', () => {
    if ($('chk-mesh').checked) loadMesh();
    else viewer.setMeshData(null);
  });

  document.addEventListener('keydown', (e) => {
    const typing = ['INPUT', 'TEXTAREA', 'SELECT'].includes(document.activeElement?.tagName);
    if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === 'z' && !typing) {
      e.preventDefault();
      undo(e.shiftKey ? 1 : -1);
    } else if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === 'y' && !typing) {
      e.preventDefault();
      undo(1);
    } else if (typing || $('import-dialog').open) {
      return;
    } else if (e.key === 'Delete' || e.key === 'Backspace') {
      deleteSelected();
    } else if (e.key === ' ') {
      e.preventDefault();
      setPlaying(!app.playback.playing);
    }
  });
  window.addEventListener('resize', () => view.render());
}

async function checkHealth() {
  const res = await api.health();
  const box = $('server-status');
  if (!res.ok) {
    box.textContent = 'server unreachable';
    box.dataset.state = 'error';
    box.title = res.data.error;
    return;
  }
  app.health = res.data;
  const m = res.data.model;
  const q = res.data.queue || {};
  box.dataset.state = m ? 'ok' : 'error';
  box.textContent = m ? `model ${String(m.path || '').split('/').pop()} · ${m.fps} fps` :
                        'no model loaded';
  box.title = `stmc ${res.data.version}\nmodel: ${m ? m.path : 'none'}\n` +
      `queue: ${q.pending ?? 0} waiting, ${q.running ?? 0} running, capacity ${q.capacity ?? '?'}` +
      (res.data.limits ? `\nlimits: ${res.data.limits.max_duration_s} s, ` +
                         `${res.data.limits.max_prompts} prompts per timeline` : '');
  if (m && typeof m.guidance === 'number') $('opt-guidance').placeholder = `model: ${m.guidance}`;
  applyLimits(res.data.limits, $);
  if (!m) {
    $('btn-generate').disabled = true;
    $('btn-generate').title = 'The server has no model: start it with --model FILE';
  }
}

wire();
app.tl = loadInitial();
commit('start');
app.history = [app.history[app.history.length - 1]];
app.historyIndex = 0;
renderAll();
view.zoomToFit();
showTime();
requestAnimationFrame(tick);
checkHealth();
// For the console and the browser test (which only reads it).
window.stmc = {app, view, viewer, timelineJson: () => toTimelineJson(app.tl).json};
