// The project file (.stmc.json, docs/web.md "Projects"): the timeline (its locks by place), the
// Options and the kept takes (the motion JSON the server returned, with the job id, seed and
// options). Building it, reading it back with a plain message for what is wrong, and fitting it
// in the browser's local storage. Pure functions (no DOM), unit-tested under node.
import {fromTimelineJson, toTimelineJson} from './timeline_model.js';

export const kProjectFormat = 'stmc-project';
export const kProjectVersion = 1;
const kModes = ['stmc', 'sinc', 'sinc-lerp', 'onetext', 'singletrack'];
const kSamplers = ['', 'ddpm', 'hybrid', 'ddim'];

// What a result depends on, from a timeline JSON: the prompts of each track, the loop and the
// constraints (not the names).
export function keyOfTimelineJson(json) {
  return JSON.stringify([json.tracks.map((t) => t.intervals), json.loop || false,
                         json.constraints || null]);
}

// The project of the editor's timeline `tl`, Options `options` and `takes` (takes.js's records).
export function buildProject(tl, options, takes, shown) {
  const {json, refs} = toTimelineJson(tl);
  const locked = new Set(tl.tracks.flatMap((t) => t.strips.filter((s) => s.locked).map((s) => s.id)));
  const locks = [];
  refs.forEach((ids, i) => ids.forEach((id, j) => locked.has(id) && locks.push([i, j])));
  // Mute and solo by the track's place in `timeline.tracks` (toTimelineJson keeps the tracks
  // with strips, in order).
  const kept = tl.tracks.filter((t) => t.strips.length);
  const places = (key) => kept.flatMap((t, i) => (t[key] ? [i] : []));
  return {
    format: kProjectFormat, version: kProjectVersion, name: tl.name || '',
    timeline: json, locks, muted: places('muted'), solo: places('solo'), options,
    takes: takes.map((t) => ({n: t.n, job_id: t.id, seed: t.seed ?? null, options: t.options,
                              timeline: t.timeline, offset: t.offset,
                              diagnostics: t.diagnostics ?? null, motion: t.motion})),
    shown: takes.length ? Math.max(0, Math.min(takes.length - 1, shown)) : -1,
  };
}

const isObj = (v) => v !== null && typeof v === 'object' && !Array.isArray(v);
const num = (v) => typeof v === 'number' && Number.isFinite(v);

// What is wrong with a motion JSON (docs/formats.md), or '' when it can be shown.
export function motionProblem(m) {
  if (!isObj(m)) return 'the motion is missing';
  if (!num(m.fps) || m.fps <= 0) return 'the motion has no "fps"';
  if (!Array.isArray(m.parents) || !m.parents.length) return 'the motion has no "parents"';
  if (!Array.isArray(m.joints) || !m.joints.length) return 'the motion has no "joints" (frames of joint positions)';
  const nJ = m.parents.length;
  for (let f = 0; f < m.joints.length; f++) {
    const fr = m.joints[f];
    if (!Array.isArray(fr) || fr.length < nJ || !fr.every((p) => Array.isArray(p) && p.length === 3 && p.every(num))) {
      return `frame ${f + 1} of the motion's "joints" is not ${nJ} points of 3 numbers`;
    }
  }
  if (m.rotations !== undefined && (!Array.isArray(m.rotations) || m.rotations.length !== m.joints.length)) {
    return 'the motion\'s "rotations" do not have one entry per frame';
  }
  return '';
}

// Reads a project file's text. Returns {tl, options, takes, shown} (takes as takes.js keeps
// them, less their n's renumbering); throws an Error whose message says in plain words what is
// wrong ("Take 2: the motion has no "joints"").
export function parseProject(text) {
  let p;
  try {
    p = JSON.parse(text);
  } catch (e) {
    throw new Error(`it is not JSON (${e.message})`);
  }
  if (!isObj(p)) throw new Error('it is not a project: the file holds no JSON object');
  if (p.format !== kProjectFormat) {
    if (Array.isArray(p.tracks) || Array.isArray(p.timelines)) {
      throw new Error('it is a timeline, not a project: open it with Import…');
    }
    throw new Error(`it is not a project: "format" should be "${kProjectFormat}"`);
  }
  if (!Number.isInteger(p.version) || p.version < 1) throw new Error('its "version" is missing');
  if (p.version > kProjectVersion) {
    throw new Error(`it was saved by a newer editor (version ${p.version}; this one reads ${kProjectVersion})`);
  }
  if (!isObj(p.timeline)) throw new Error('it has no "timeline"');
  let tl;
  try {
    tl = fromTimelineJson(p.timeline).tl;
  } catch (e) {
    throw new Error(`its timeline cannot be read: ${e.message}`);
  }
  if (typeof p.name === 'string' && p.name) tl.name = p.name;
  for (const [k, l] of (Array.isArray(p.locks) ? p.locks : []).entries()) {
    const s = Array.isArray(l) ? tl.tracks[l[0]]?.strips[l[1]] : null;
    if (!s) throw new Error(`lock ${k + 1} names no prompt of the timeline (${JSON.stringify(l)})`);
    s.locked = true;
  }
  // Mute and solo (track places in the timeline; a file of an older editor has none).
  for (const [key, what] of [['muted', 'muted'], ['solo', 'soloed']]) {
    if (p[key] === undefined) continue;
    if (!Array.isArray(p[key])) throw new Error(`its "${key}" is not a list of track numbers`);
    for (const i of p[key]) {
      if (!Number.isInteger(i) || !tl.tracks[i]) {
        throw new Error(`a ${what} track (${JSON.stringify(i)}) names no track of the timeline`);
      }
      tl.tracks[i][key] = true;
    }
  }
  if (p.options !== undefined && !isObj(p.options)) throw new Error('its "options" are not an object');
  const options = optionsOf(p.options || {});
  if (p.takes !== undefined && !Array.isArray(p.takes)) throw new Error('its "takes" are not a list');
  const takes = (p.takes || []).map((t, i) => {
    const where = `Take ${i + 1}`;
    if (!isObj(t)) throw new Error(`${where} is not an object`);
    if (typeof t.job_id !== 'string' || !t.job_id) throw new Error(`${where} has no "job_id"`);
    if (t.seed !== null && t.seed !== undefined && !Number.isInteger(t.seed)) {
      throw new Error(`${where}: its "seed" is not a whole number`);
    }
    const bad = motionProblem(t.motion);
    if (bad) throw new Error(`${where}: ${bad}`);
    if (!isObj(t.timeline) || !Array.isArray(t.timeline.tracks)) {
      throw new Error(`${where} has no "timeline" (the one it was generated from)`);
    }
    return {n: Number.isInteger(t.n) && t.n > 0 ? t.n : i + 1, id: t.job_id, seed: t.seed ?? null,
            options: isObj(t.options) ? t.options : {}, timeline: t.timeline,
            key: keyOfTimelineJson(t.timeline), offset: num(t.offset) ? t.offset : 0,
            diagnostics: isObj(t.diagnostics) ? t.diagnostics : null, motion: t.motion};
  });
  const shown = Number.isInteger(p.shown) && p.shown >= 0 && p.shown < takes.length ? p.shown :
                takes.length - 1;
  return {tl, options, takes, shown};
}

// The Options as saved: {mode, sampler, overlap, guidance, steps, seed (numbers or null),
// seed_fixed}; what is missing takes the defaults, what is wrong throws.
export function optionsOf(o) {
  const out = {mode: 'stmc', sampler: '', overlap: 0.5, guidance: null, steps: null, seed: 0,
               seed_fixed: false};
  if (o.mode !== undefined) {
    if (!kModes.includes(o.mode)) throw new Error(`the option "mode" is not one of ${kModes.join(', ')}`);
    out.mode = o.mode;
  }
  if (o.sampler !== undefined && o.sampler !== null) {
    if (!kSamplers.includes(o.sampler)) throw new Error(`the option "sampler" is not one of ddpm, hybrid, ddim`);
    out.sampler = o.sampler;
  }
  for (const k of ['overlap', 'guidance', 'steps', 'seed']) {
    if (o[k] === undefined) continue;
    if (o[k] !== null && (!num(o[k]) || o[k] < 0)) throw new Error(`the option "${k}" is not a number ≥ 0`);
    out[k] = o[k];
  }
  out.seed_fixed = o.seed_fixed === true;
  return out;
}

// Writes the project to `storage` under `key`; when it does not fit (the browser's limit, a few
// MB), the project without the takes' motions. Returns {full, chars} (chars: the full size).
export function storeProject(project, storage, key) {
  const text = JSON.stringify(project);
  try {
    storage.setItem(key, text);
    return {full: true, chars: text.length};
  } catch (e) {
    const lite = {...project, takes: [], shown: -1, takes_left_out: project.takes.length};
    try {
      storage.setItem(key, JSON.stringify(lite));
    } catch (e2) { /* private mode: nothing is kept */ }
    return {full: false, chars: text.length};
  }
}
