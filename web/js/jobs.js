// Generation jobs: submit the timeline and the Options (POST /api/jobs), poll the job for its
// progress, cancel it, and load the finished motion into the viewer with its quality marks
// (seams, weak prompts) and the download links; once the timeline is edited, the result is
// marked stale and its downloads refused until it is generated again (or the edits undone).
import {api, errorList} from './api.js';
import {plainNote} from './messages.js';
import {renderAll} from './render.js';
import {$, app, ui} from './state.js';
import {keyOfTimelineJson} from './project_model.js';
import {addTake} from './takes.js';
import {stripPlace} from './timeline_checks.js';
import {cloneTimeline, regenerateWindows, sentTimeline, span, toTimelineJson} from
    './timeline_model.js';
import {hasErrors, localProblems, serverProblems} from './validation.js';

const kFormats = ['bvh', 'glb', 'npz', 'json'];

const kPollMs = 250;

// The Options' overlap in seconds, or undefined when the field is empty.
export function overlapOption() {
  const v = $('opt-overlap').value;
  return v === '' ? undefined : Number(v);
}

// The job's options from the Options panel; empty fields are left to the server's defaults.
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

// After a job is submitted with the Options' seed: unless the seed is fixed, the next one
// (so Generate again gives another take; the field shows the seed the next Generate uses).
function advanceSeed(options) {
  if ($('opt-seed-fixed').checked || options.seed === undefined) return;
  $('opt-seed').value = String(options.seed + 1);
  $('opt-seed').dispatchEvent(new Event('change'));
}

// The header's progress box: bar fraction, a short label, state (idle, running, done, error);
// `message`: the whole story (the result's summary and notes), on the line under the header;
// `kind`: 'validation' for "fix the marked prompts", cleared once they are fixed.
export function setProgress(fraction, label, state, {message = '', kind = ''} = {}) {
  const pct = Math.round(Math.max(0, Math.min(1, fraction)) * 100);
  $('progress-bar').style.width = `${pct}%`;
  $('progress-label').textContent = label;
  $('progress').dataset.state = state;
  $('progress').dataset.kind = kind;
  $('progress').setAttribute('aria-valuenow', String(pct));
  $('progress').title = message || label;
  const line = $('job-message');
  line.textContent = message;
  line.hidden = !message;
  line.dataset.state = state;
}

// After the marked prompts were fixed: the "fix the marked prompts" goes.
export function clearValidationProgress() {
  if ($('progress').dataset.kind === 'validation') setProgress(0, 'ready', 'idle');
}

function refuseForProblems() {
  const n = app.validation.problems.filter((p) => p.cls === 'error').length;
  setProgress(0, 'fix the marked prompts', 'error', {
    kind: 'validation',
    message: `Fix the marked prompts first: ${n} problem${n === 1 ? '' : 's'}, listed under the ` +
             'timeline (click one to select its prompt).'});
}

// Generate (regenerate: false) or Regenerate: a job on the shown result (options.base_job)
// that replaces the time ranges of the strips that are not locked (options.regenerate) and
// keeps every other frame, the locked strips' included. Its keyframes and waypoints outside
// those ranges are left out (the base's frames are kept there; the server refuses them).
export async function generate({regenerate = false} = {}) {
  if (app.job) return;  // one at a time (Generate and Regenerate are off meanwhile)
  const {json, refs} = toTimelineJson(app.tl, {sent: true});
  if (json.tracks.length === 0) {
    const muted = app.tl.tracks.some((t) => t.strips.length);
    setProgress(0, muted ? 'every track with prompts is muted' : 'add a prompt first', 'error');
    return;
  }
  const options = jobOptions();
  if (regenerate) {
    if (!app.result) {
      setProgress(0, 'generate first', 'error', {
        message: 'Regenerate changes a generated motion: press Generate first, lock the ' +
                 'prompts to keep, then Regenerate the others.'});
      return;
    }
    const windows = regenerateWindows(sentTimeline(app.tl));
    if (!windows.length) {
      setProgress(0, 'nothing to regenerate', 'error', {
        message: 'Every prompt is locked (or covered by a locked one in time): unlock the ' +
                 'prompts to regenerate (the lock on the strip or in the inspector, or L).'});
      return;
    }
    options.base_job = app.result.id;
    options.regenerate = windows;
    const inside = (t) => windows.some(([a, b]) => t >= a - 1e-9 && t <= b + 1e-9);
    if (json.constraints) {
      for (const k of ['keyframes', 'waypoints']) {
        if (json.constraints[k]) json.constraints[k] = json.constraints[k].filter((c) => inside(c.time));
        if (json.constraints[k] && !json.constraints[k].length) delete json.constraints[k];
      }
      if (!Object.keys(json.constraints).length) delete json.constraints;
    }
  }
  // The editor's own checks first: what they find needs no request (and no 422).
  const local = localProblems();
  if (local.length) {
    app.validation.problems = local;
    renderAll();
    refuseForProblems();
    return;
  }
  $('btn-generate').disabled = true;
  $('btn-regen').disabled = true;
  setProgress(0, 'submitting…', 'running');
  app.lastRequest = {timeline: json, options};
  const res = await api.submit(json, options);
  if (!res.ok) {
    $('btn-generate').disabled = false;
    $('btn-regen').disabled = !app.result;
    if (res.status === 422) {
      app.validation.problems = serverProblems(errorList(res.data), refs);
      renderAll();
      // A prompt's problem is marked on its strip; one of the timeline's (a waypoint too fast,
      // a regenerated window) is said in full.
      if (app.validation.problems.some((p) => p.cls === 'error' && p.id)) refuseForProblems();
      else {
        const msg = plainNote(errorList(res.data)[0].message);
        setProgress(0, 'refused: see the message', 'error', {message: msg});
      }
    } else if (res.status === 503) {
      setProgress(0, 'server busy (queue full): try again shortly', 'error');
    } else {
      setProgress(0, res.data.error, 'error');
    }
    return;
  }
  app.job = {id: res.data.id, refs, snapshot: cloneTimeline(app.tl), status: 'queued',
             key: timelineKey(app.tl), options};
  advanceSeed(options);
  $('btn-cancel').disabled = false;
  pollJob(app.job);
}

// Asks for the job's status every kPollMs until it is done, failed or cancelled.
async function pollJob(job) {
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
    const msg = plainNote(j.error || 'unknown error');
    finishJob('failed: see the message', 'error', 0, `The server refused the job: ${msg}`);
    return;
  } else if (j.status === 'cancelled') {
    finishJob('cancelled', 'idle');
    return;
  }
  setTimeout(() => pollJob(job), kPollMs);
}

function finishJob(label, state, fraction = 0, message = '') {
  app.job = null;
  $('btn-generate').disabled = false;
  $('btn-regen').disabled = !app.result;
  $('btn-cancel').disabled = true;
  setProgress(fraction, label, state, {message});
}

export async function cancelJob() {
  const job = app.job;
  if (!job) return;
  $('btn-cancel').disabled = true;
  setProgress(0, 'cancelling…', 'running');
  await api.cancel(job.id);
  // The next poll sees "cancelled" (or "done" if it finished first).
}

// A done job's motion: a new take (takes.js), shown and played; its downloads enabled.
async function loadResult(job, status) {
  const res = await api.result(job.id, 'json');
  if (!res.ok) {
    finishJob(`could not fetch the motion: ${res.data.error}`, 'error');
    return;
  }
  let motion;
  try {
    motion = JSON.parse(res.text);
    ui.viewer.setMotion(motion);
  } catch (e) {
    finishJob(`bad motion: ${e.message}`, 'error');
    return;
  }
  const offset = span(sentTimeline(job.snapshot)).start;
  const placeOf = (i, j) => (job.refs[i]?.[j] ? stripPlace(job.snapshot, job.refs[i][j]) : null);
  const notes = (status.notes || []).map((n) => plainNote(n, placeOf));
  const label = `done: ${ui.viewer.nFrames} frames`;
  const quality = qualityMarks(status.diagnostics, job.refs, offset);
  const {regenerate, base_job: base, ...options} = job.options;
  addTake({id: job.id, seed: job.options.seed ?? null, options, motion, offset, key: job.key,
           timeline: toTimelineJson(job.snapshot, {sent: true}).json,
           diagnostics: status.diagnostics || null, refs: job.refs,
           ...(base ? {base_job: base, regenerate} : {})});
  finishJob(label, 'done', 1,
            [`${label} (${(ui.viewer.duration).toFixed(1)} s)${quality.summary}`, ...notes]
                .join(' · '));
}

// What the result depends on: the prompts of each track (not the tracks' names).
export function timelineKey(tl) {
  return keyOfTimelineJson(toTimelineJson(tl, {sent: true}).json);
}

// Marks the result stale (or fresh again, after an undo) and its downloads with it.
export function renderResultState() {
  const r = app.result;
  if (!r) return;
  r.stale = timelineKey(app.tl) !== r.key;
  $('stale-note').hidden = !r.stale;
  for (const fmt of kFormats) {
    const a = $(`dl-${fmt}`);
    a.classList.toggle('stale', r.stale);
    a.setAttribute('aria-disabled', r.stale ? 'true' : 'false');
    a.dataset.title ??= a.title;
    a.title = r.stale ? 'The timeline was edited after this motion was generated: Generate ' +
                        'again (or undo the edits) to download it' : a.dataset.title;
  }
}

// A click on a download of a stale result: refused, with the reason.
export function refuseStaleDownload(e) {
  if (!app.result || !app.result.stale) return;
  e.preventDefault();
  setProgress(1, 'motion out of date', 'error', {
    message: 'The timeline was edited after this motion was generated, so the download would ' +
             'not match it: press Generate for the new motion, or undo the edits.'});
}

// The job's diagnostics (docs/cleanup.md) as marks: each prompt's evaluator score by strip id
// (the diagnostics list the prompts in the order of the JSON sent, track by track), the seams
// at their times on the editor's clock.
export function qualityMarks(d, refs, offset) {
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

// The result's GLB (skinned body) into the viewer.
export async function loadMesh() {
  if (!app.result) return;
  try {
    const r = await fetch(api.resultUrl(app.result.id, 'glb'));
    if (!r.ok) throw new Error(`HTTP ${r.status}`);
    await ui.viewer.setMeshData(await r.arrayBuffer());
  } catch (e) {
    setProgress(1, `could not load the mesh: ${e.message}`, 'error');
  }
}
