// The checks the editor runs itself before asking the server (POST /api/plan), in plain words:
// every problem of the timeline, where the server reports only its first, and no request (so no
// 422 in the console) for the ordinary ones — an empty text, a gap nobody covers, a strip that
// ends before it starts, a text over the limit, too many prompts or seconds, a bad overlap.
// The rules are the server's (docs/timeline-format.md "Validation", docs/api.md "Limits"); the
// server still checks everything these pass. Pure functions, unit-tested under node.
import {allStrips, sentTimeline, span, toTimelineJson} from './timeline_model.js';

const kEps = 1e-9;
const kMaxWaypointSpeed = 10;  // m/s, the server's kMaxWaypointSpeed
export const DEFAULT_LIMITS = {max_text_bytes: 1000, max_prompts: 64, max_duration_s: 600,
                               max_overlap_s: 5};

// "Prompt 2 on Track 1": strip `id` by its position in its track (in time order).
export function stripPlace(tl, id) {
  for (const track of tl.tracks) {
    const sorted = [...track.strips].sort((a, b) => a.start - b.start);
    const k = sorted.findIndex((s) => s.id === id);
    if (k >= 0) return `Prompt ${k + 1} on ${track.name || 'its track'}`;
  }
  return 'A prompt';
}

// The API's path of strip `id` in the timeline JSON the server gets (tracks[i].intervals[j]).
export function stripPath(refs, id) {
  for (let i = 0; i < refs.length; i++) {
    const j = refs[i].indexOf(id);
    if (j >= 0) return `tracks[${i}].intervals[${j}]`;
  }
  return '';
}

export const utf8Bytes = (s) => new TextEncoder().encode(s).length;

// A text shortened to `max` characters with an ellipsis, for messages that quote it.
export function shortText(text, max = 40) {
  const t = String(text ?? '').trim();
  return t.length > max ? `${t.slice(0, max - 1)}…` : t;
}

// Every problem the editor can see: [{id (strip, or null for the whole timeline), field,
// message (plain), path (the API's field path, for the details line)}], in time order.
export function checkTimeline(tl, {limits = DEFAULT_LIMITS, fps = 20, overlap} = {}) {
  const lim = {...DEFAULT_LIMITS, ...(limits || {})};
  tl = sentTimeline(tl);  // a muted track's strips are not sent, so not checked
  const {refs} = toTimelineJson(tl);
  const out = [];
  const add = (id, field, message) => {
    const p = id ? stripPath(refs, id) : '';
    out.push({id, field, message, path: p && field ? `${p}.${field}` : p || 'timeline'});
  };
  const strips = allStrips(tl).map((x) => x.strip).sort((a, b) => a.start - b.start);
  for (const s of strips) {
    if (!s.text.trim()) add(s.id, 'text', 'the text is empty: write what the body should do');
    const n = utf8Bytes(s.text.trim());
    if (n > lim.max_text_bytes) {
      add(s.id, 'text', `the text is too long (${n} characters; at most ${lim.max_text_bytes}): ` +
                        'shorten it');
    }
    if (!(s.end > s.start + kEps)) {
      add(s.id, s.end < s.start ? 'start' : 'end',
          s.end < s.start ? `it starts (${s.start} s) after it ends (${s.end} s): swap them` :
                            'it lasts no time: set its end after its start');
    }
  }
  if (strips.length > lim.max_prompts) {
    add(null, '', `${strips.length} prompts: at most ${lim.max_prompts} fit in one timeline`);
  }
  const sp = span(tl);
  if (strips.length && sp.end - sp.start > lim.max_duration_s + kEps) {
    add(null, '', `the timeline lasts ${sp.end - sp.start} s: at most ${lim.max_duration_s} s ` +
                  'can be generated');
  }
  if (overlap !== undefined && overlap !== null &&
      !(overlap >= 0 && overlap <= lim.max_overlap_s)) {
    add(null, '', `the overlap (Options) is ${overlap} s: it must be 0 to ${lim.max_overlap_s} s`);
  }
  // Root waypoints: at most 10 m/s from the previous one (the first from the start, at the
  // origin), as the server's check_constraints (docs/editing.md).
  const wps = [...(tl.waypoints || [])].sort((a, b) => a.time - b.time);
  let prev = {time: strips.length ? sp.start : 0, x: 0, y: 0, name: 'the start'};
  wps.forEach((w, k) => {
    const speed = Math.hypot(w.x - prev.x, w.y - prev.y) / Math.max(w.time - prev.time, 1e-9);
    if (speed > kMaxWaypointSpeed) {
      add(null, '', `Waypoint ${k + 1}: reaching it from ${prev.name} takes ${speed.toFixed(1)} ` +
                    `m/s; at most ${kMaxWaypointSpeed} m/s is allowed (move it closer or later)`);
    }
    prev = {time: w.time, x: w.x, y: w.y, name: `waypoint ${k + 1}`};
  });
  // Gaps: the server works in frames (int(fps * seconds)), so a gap shorter than a frame is none.
  const frame = (t) => Math.trunc(fps * t);
  let coveredTo = null;
  let last = null;
  for (const s of strips) {
    if (!(s.end > s.start)) continue;
    if (coveredTo !== null && frame(s.start) > frame(coveredTo)) {
      add(last.id, 'end', `nothing plays from ${coveredTo} s to ${s.start} s, after ` +
                          `"${shortText(last.text, 30) || 'this prompt'}": every moment needs a ` +
                          'prompt; extend this one or add one over the gap');
    }
    if (coveredTo === null || s.end > coveredTo) {
      coveredTo = s.end;
      last = s;
    }
  }
  return out;
}

// The reference's text format, checked line by line as the server's reader does
// (docs/timeline-format.md §1): every bad line, once, as [{line, message}].
const kFloat = /^[+-]?(?:(?:\d(?:_?\d)*)(?:\.(?:\d(?:_?\d)*)?)?|\.\d(?:_?\d)*)(?:[eE][+-]?\d(?:_?\d)*)?$/;
const kSpecialFloat = /^[+-]?(?:inf|infinity|nan)$/i;
const kPartNames = new Set(['left arm', 'right arm', 'legs', 'head', 'spine', 'torso', 'neck',
                            'left hand', 'right hand', 'left leg', 'right leg']);
export function checkTimelineText(content) {
  const out = [];
  const lines = content.replace(/^\uFEFF/, '').split(/\r\n|\r|\n/);
  lines.forEach((raw, i) => {
    const line = raw.trim();
    if (raw === '') return;
    if (line === '') {
      out.push({line: i + 1, message: 'a line of spaces: leave it empty to separate timelines, ' +
                                      'or remove it'});
      return;
    }
    const f = line.split('#').map((x) => x.trim());
    if (f.length < 3) {
      out.push({line: i + 1, message: `${f.length} field${f.length > 1 ? 's' : ''}; a line needs ` +
                                      '`text # start # end` (then its body parts)'});
      return;
    }
    const bad = [];
    for (const [k, name] of [[1, 'start'], [2, 'end']]) {
      if (!kFloat.test(f[k]) && !kSpecialFloat.test(f[k])) bad.push(`the ${name} "${f[k]}" is not a number of seconds`);
    }
    for (const p of f.slice(3)) {
      if (p === '') {
        bad.push('an empty body part: remove the extra `#`');
      } else if (!kPartNames.has(p)) {
        const lower = p.toLowerCase();
        bad.push(`the body part "${p}" is unknown` +
                 (kPartNames.has(lower) ? ` (names are lower case: "${lower}")` :
                                          ': use left arm, right arm, legs, head or spine'));
      }
    }
    if (bad.length) out.push({line: i + 1, message: bad.join('; ')});
  });
  return out;
}
