// Server validation: every edit sends the timeline to POST /api/plan (debounced); the answer's
// errors are put on the strips they name, its predicted body parts and text warnings kept.
import {api, errorList} from './api.js';
import {overlapOption} from './jobs.js';
import {renderAll} from './render.js';
import {$, app} from './state.js';
import {toTimelineJson} from './timeline_model.js';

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

// Puts a response's errors on the strips they name (track/interval index into the JSON sent).
export function placeErrors(errors, refs) {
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

async function validateNow() {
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
