// Validation: after every edit (debounced) the editor checks the timeline itself
// (timeline_checks.js: every problem, and no request for the ordinary ones) and, when that
// passes, asks the server (POST /api/plan) for its verdict, the predicted body parts and the
// model's text warnings (unknown words). Problems are kept in plain words, each with the strip it
// is about and the API's field path for the details line.
import {api, errorList} from './api.js';
import {clearValidationProgress, overlapOption} from './jobs.js';
import {apiPlace, plainMessage, unknownWords} from './messages.js';
import {renderAll} from './render.js';
import {$, app} from './state.js';
import {checkTimeline, stripPlace} from './timeline_checks.js';
import {findStrip, toTimelineJson} from './timeline_model.js';

const kValidateDelayMs = 350;

let validateTimer = null;
export function scheduleValidate() {
  clearTimeout(validateTimer);
  // A new edit makes any answer still in flight stale: bump the sequence now, not when the
  // request goes out, or an older answer arriving inside the delay would clear `pending`.
  ++app.validation.seq;
  app.validation.pending = true;
  validateTimer = setTimeout(validateNow, kValidateDelayMs);
}

// The editor's own findings: [{id, cls: 'error', text, details}].
export function localProblems() {
  const fps = app.health?.model?.fps || 20;
  return checkTimeline(app.tl, {limits: app.health?.limits, fps, overlap: overlapOption()})
      .map((p) => ({id: p.id, cls: 'error', text: p.message, details: p.path}));
}

// The server's messages (errors of a 422, or the plan's warnings) as problems on the strips they
// name: `refs[track][interval]` is the strip id of the JSON sent.
export function serverProblems(messages, refs, cls = 'error') {
  const placeOf = (i, j) => (refs[i]?.[j] ? stripPlace(app.tl, refs[i][j]) : null);
  return messages.map((e) => {
    const raw = typeof e === 'string' ? e : e.message;
    const where = apiPlace(raw);
    const track = Number.isInteger(e.track) ? e.track : where?.track;
    const interval = Number.isInteger(e.interval) ? e.interval : where?.interval;
    const id = Number.isInteger(track) && Number.isInteger(interval) ?
        refs[track]?.[interval] || null : null;
    const field = e.field || where?.field;
    const details = id !== null ? `tracks[${track}].intervals[${interval}]${field ? `.${field}` : ''}` :
        field ? field : 'timeline';
    const found = id ? findStrip(app.tl, id) : null;
    const words = unknownWords(raw);
    const forText = found ? found.strip.text.trim() : null;
    return {id, cls, text: plainMessage(raw, placeOf, forText), details, raw, words, forText,
            label: words.length ? `the model does not know: ${words.join(', ')}` : null};
  });
}

export const hasErrors = () => app.validation.problems.some((p) => p.cls === 'error');

async function validateNow() {
  const v = app.validation;
  const seq = v.seq;
  const {json, refs} = toTimelineJson(app.tl, {sent: true});
  if (json.tracks.length === 0) {
    Object.assign(v, {problems: [], predicted: new Map(), pending: false});
    renderAll();
    clearValidationProgress();
    return;
  }
  const local = localProblems();
  if (local.length) {
    // The server is not asked: its last warnings stay for the strips whose text is unchanged
    // (an unknown word elsewhere stays marked while a new strip has no text yet).
    const kept = v.problems.filter((p) => p.cls === 'warning' && p.id &&
                                          findStrip(app.tl, p.id)?.strip.text.trim() === p.forText);
    Object.assign(v, {problems: [...local, ...kept], pending: false});
    renderAll();
    return;
  }
  const res = await api.plan(json, overlapOption(), $('opt-mode').value);
  if (seq !== v.seq) return;  // an edit came in meanwhile; its own check is scheduled
  v.pending = false;
  if (res.ok) {
    v.predicted = new Map();
    for (const b of res.data.bodyparts || []) {
      const id = refs[b.track]?.[b.interval];
      if (id) v.predicted.set(id, b.bodyparts || []);
    }
    v.problems = serverProblems(res.data.warnings || [], refs, 'warning');
  } else {
    v.problems = serverProblems(errorList(res.data), refs);
  }
  renderAll();
  if (!hasErrors()) clearValidationProgress();
}
