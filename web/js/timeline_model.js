// The editor's timeline model: tracks of strips (prompts on intervals of seconds), with the
// editing rules of an NLA editor (strips of one track never overlap), snapping, body-part
// conflicts and the conversion to and from the timeline JSON of docs/timeline-format.md.
// Pure functions over plain objects, no DOM, so node can test them (web/test/).

export const BODY_PARTS = ['left arm', 'right arm', 'legs', 'head', 'spine'];
export const BODY_PART_SHORT = {
  'left arm': 'L.arm',
  'right arm': 'R.arm',
  legs: 'legs',
  head: 'head',
  spine: 'spine',
};
export const SNAP_GRID_S = 0.1;     // the time grid strips snap to
export const MIN_DURATION_S = 0.1;  // shortest strip the editor makes (two frames at 20 fps)
export const DEFAULT_DURATION_S = 2.0;
const kEps = 1e-9;

let nextId = 1;
export function newId(prefix = 's') {
  return `${prefix}${nextId++}`;
}

// Times are kept at millisecond resolution so that the text export prints "2.3", not
// "2.3000000000000003" (the reference writer prints Python's str(float)).
export function roundTime(t) {
  return Math.round(t * 1000) / 1000;
}

export function createTimeline(nTracks = 2) {
  const tracks = [];
  for (let i = 0; i < nTracks; i++) tracks.push(createTrack(i));
  // loop: the end joins the start; keyframes: [{id, time, rotations (22 axis-angle triples),
  // bodyparts ([] = whole body), trackId (the track its marker is drawn on)}]; waypoints:
  // [{id, time, x, y}] (metres, the motion's frame). docs/timeline-format.md#constraints.
  return {name: '', overlap: null, tracks, loop: false, keyframes: [], waypoints: []};
}

export function createTrack(i) {
  return {id: newId('t'), name: `Track ${i + 1}`, strips: []};
}

export function createStrip(text, start, end, bodyparts = []) {
  return {id: newId('s'), text, start: roundTime(start), end: roundTime(end),
          bodyparts: sortParts(bodyparts)};
}

export function sortParts(parts) {
  return BODY_PARTS.filter((p) => parts.includes(p));
}

export function allStrips(tl) {
  const out = [];
  tl.tracks.forEach((track, ti) => track.strips.forEach((s) => out.push({strip: s, track, ti})));
  return out;
}

export function findStrip(tl, id) {
  for (const track of tl.tracks) {
    const s = track.strips.find((x) => x.id === id);
    if (s) return {strip: s, track};
  }
  return null;
}

export function span(tl) {
  const strips = allStrips(tl).map((x) => x.strip);
  if (strips.length === 0) return {start: 0, end: 0};
  return {start: Math.min(...strips.map((s) => s.start)),
          end: Math.max(...strips.map((s) => s.end))};
}

// The free time range [lo, hi] of `track` around time t, ignoring strip `excludeId`; null when t
// lies inside another strip. lo is never below 0 (the editor's time axis starts at 0 s).
export function freeGap(track, excludeId, t) {
  let lo = 0;
  let hi = Infinity;
  for (const s of track.strips) {
    if (s.id === excludeId) continue;
    if (s.end <= t + kEps) lo = Math.max(lo, s.end);
    else if (s.start >= t - kEps) hi = Math.min(hi, s.start);
    else return null;
  }
  return {lo, hi};
}

// Snap time t: to the nearest of `edges` within thresholdS, else to the 0.1 s grid.
// Returns {t, edge} (edge: the edge snapped to, or null for the grid).
export function snapTime(t, edges, thresholdS, grid = SNAP_GRID_S) {
  let best = null;
  for (const e of edges) {
    const d = Math.abs(e - t);
    if (d <= thresholdS && (best === null || d < Math.abs(best - t))) best = e;
  }
  if (best !== null) return {t: roundTime(best), edge: best};
  return {t: roundTime(Math.round(t / grid) * grid), edge: null};
}

// Every strip edge except those of strip excludeId, plus 0: what a dragged edge snaps to.
export function snapEdges(tl, excludeId, extra = []) {
  const edges = [0, ...extra];
  for (const {strip} of allStrips(tl)) {
    if (strip.id === excludeId) continue;
    edges.push(strip.start, strip.end);
  }
  return edges;
}

// Where a strip of duration dur lands when dropped with its start at `start` on `track`:
// clamped into the free gap around its middle, or null if it does not fit there.
export function placeStrip(track, stripId, start, dur) {
  const gap = freeGap(track, stripId, start + dur / 2);
  if (!gap || gap.hi - gap.lo < dur - kEps) return null;
  const s = Math.min(Math.max(start, gap.lo), gap.hi - dur);
  return roundTime(s);
}

// Moves a strip (start snapped by the caller) to `toTrack`; returns false when it does not fit.
export function moveStrip(tl, stripId, toTrack, start) {
  const found = findStrip(tl, stripId);
  if (!found) return false;
  const {strip, track} = found;
  const dur = strip.end - strip.start;
  const s = placeStrip(toTrack, stripId, start, dur);
  if (s === null) return false;
  strip.start = s;
  strip.end = roundTime(s + dur);
  if (toTrack !== track) {
    track.strips.splice(track.strips.indexOf(strip), 1);
    toTrack.strips.push(strip);
  }
  sortTrack(toTrack);
  return true;
}

// Moves one edge of a strip, clamped to its neighbours on the track and to MIN_DURATION_S.
export function resizeStrip(tl, stripId, edge, t) {
  const found = findStrip(tl, stripId);
  if (!found) return;
  const {strip, track} = found;
  const gap = freeGap(track, stripId, (strip.start + strip.end) / 2) || {lo: 0, hi: Infinity};
  if (edge === 'start') {
    strip.start = roundTime(Math.min(Math.max(t, gap.lo), strip.end - MIN_DURATION_S));
  } else {
    strip.end = roundTime(Math.max(Math.min(t, gap.hi), strip.start + MIN_DURATION_S));
  }
}

// A new strip on `track` near time t (default length, shortened to fit the free gap); null when
// t is inside a strip or the gap is shorter than MIN_DURATION_S.
export function addStripAt(tl, track, t, text = '') {
  const gap = freeGap(track, null, t);
  if (!gap) return null;
  let start = Math.max(gap.lo, t);
  let end = Math.min(gap.hi, start + DEFAULT_DURATION_S);
  if (end - start < DEFAULT_DURATION_S && gap.hi - gap.lo >= DEFAULT_DURATION_S) {
    start = Math.max(gap.lo, end - DEFAULT_DURATION_S);
  }
  if (end - start < MIN_DURATION_S - kEps) return null;
  const s = createStrip(text, start, end, []);
  track.strips.push(s);
  sortTrack(track);
  return s;
}

export function removeStrip(tl, stripId) {
  for (const track of tl.tracks) {
    const i = track.strips.findIndex((s) => s.id === stripId);
    if (i >= 0) {
      track.strips.splice(i, 1);
      return true;
    }
  }
  return false;
}

export function sortTrack(track) {
  track.strips.sort((a, b) => a.start - b.start);
}

// Pairs of strips that overlap in time and drive a common body part. STMC resolves them (the
// later prompt, or the one with fewer parts, wins; docs/timeline-format.md §4), but the user
// usually did not mean it, so the editor flags them. `predicted` maps strip id -> parts the
// server predicted for strips that name none. Returns Map stripId -> [{other, parts, from, to,
// predicted}].
export function findConflicts(tl, predicted = new Map()) {
  const items = allStrips(tl).map(({strip, ti}) => {
    const own = strip.bodyparts.length > 0;
    return {strip, ti, parts: own ? strip.bodyparts : predicted.get(strip.id) || [],
            predicted: !own};
  });
  const out = new Map();
  const add = (a, b, parts, from, to) => {
    if (!out.has(a.strip.id)) out.set(a.strip.id, []);
    out.get(a.strip.id).push({other: b.strip, otherTrack: b.ti, parts, from, to,
                              predicted: a.predicted || b.predicted});
  };
  for (let i = 0; i < items.length; i++) {
    for (let j = i + 1; j < items.length; j++) {
      const a = items[i];
      const b = items[j];
      const from = Math.max(a.strip.start, b.strip.start);
      const to = Math.min(a.strip.end, b.strip.end);
      if (to - from <= kEps) continue;
      const parts = a.parts.filter((p) => b.parts.includes(p));
      if (parts.length === 0) continue;
      add(a, b, parts, from, to);
      add(b, a, parts, from, to);
    }
  }
  return out;
}

// Whether `track`'s strips go to the server: not when it is muted, and, once any track is
// soloed, only when it is soloed (and not muted).
export function isTrackSent(tl, track) {
  if (track.muted) return false;
  return tl.tracks.some((t) => t.solo) ? !!track.solo : true;
}

// The transition overlap that applies to every prompt of `tl` (the engine has one for the
// whole timeline, no per-prompt blend-in / out): the Options' field `option` (seconds, or
// undefined / null when empty), else the timeline's own "overlap", else the server's 0.5 s
// (docs/api.md). {seconds, frames (int(fps * overlap), as the planner counts them), source:
// 'options' | 'timeline' | 'default'}.
export const DEFAULT_OVERLAP_S = 0.5;
export function effectiveOverlap(tl, option, fps = 20) {
  const [seconds, source] = option !== undefined && option !== null && Number.isFinite(option) ?
      [option, 'options'] :
      tl && tl.overlap !== null && tl.overlap !== undefined ? [tl.overlap, 'timeline'] :
      [DEFAULT_OVERLAP_S, 'default'];
  return {seconds, frames: Math.floor(fps * seconds + 1e-9), source};
}

// The timeline as the server gets it: the muted (or not soloed) tracks left out.
export function sentTimeline(tl) {
  return {...tl, tracks: tl.tracks.filter((t) => isTrackSent(tl, t))};
}

// Moves track `id` by `dir` (-1 up, +1 down); false at either end.
export function moveTrack(tl, id, dir) {
  const i = tl.tracks.findIndex((t) => t.id === id);
  const j = i + dir;
  if (i < 0 || j < 0 || j >= tl.tracks.length) return false;
  const [t] = tl.tracks.splice(i, 1);
  tl.tracks.splice(j, 0, t);
  return true;
}

// The timeline JSON the server reads (docs/timeline-format.md §2). Empty tracks are left out
// (a track needs intervals), and with {sent: true} the muted / not soloed ones (what Generate,
// Regenerate and /api/plan get; Export JSON and the project keep every track); `refs[i][j]`
// is the strip id of tracks[i].intervals[j], to put the server's messages on the right strip.
// {locks: true} (Export JSON only) adds `"locked": true` to a locked strip's interval: the
// editor's own key, which the server refuses (422 "unknown key"), so no request carries it.
export function toTimelineJson(tl, {sent = false, locks = false} = {}) {
  const tracks = [];
  const refs = [];
  for (const track of tl.tracks) {
    if (sent && !isTrackSent(tl, track)) continue;
    if (track.strips.length === 0) continue;
    const strips = [...track.strips].sort((a, b) => a.start - b.start);
    tracks.push({
      name: track.name,
      intervals: strips.map((s) => ({text: s.text.trim(), start: s.start, end: s.end,
                                     bodyparts: s.bodyparts,
                                     ...(locks && s.locked ? {locked: true} : {})})),
    });
    refs.push(strips.map((s) => s.id));
  }
  const json = {tracks};
  if (tl.name) json.name = tl.name;
  if (tl.overlap !== null && tl.overlap !== undefined) json.overlap = tl.overlap;
  if (tl.loop) json.loop = true;
  const constraints = constraintsJson(tl);
  if (constraints) json.constraints = constraints;
  return {json, refs};
}

// The timeline's pose keyframes and root waypoints as the JSON's "constraints" (both in time
// order), or null when it has none.
export function constraintsJson(tl) {
  const kfs = [...(tl.keyframes || [])].sort((a, b) => a.time - b.time);
  const wps = [...(tl.waypoints || [])].sort((a, b) => a.time - b.time);
  if (!kfs.length && !wps.length) return null;
  const out = {};
  if (kfs.length) {
    out.keyframes = kfs.map((k) => ({time: k.time, rotations: k.rotations,
                                     ...(k.bodyparts?.length ? {bodyparts: k.bodyparts} : {})}));
  }
  if (wps.length) out.waypoints = wps.map((w) => ({time: w.time, x: w.x, y: w.y}));
  return out;
}

// The time ranges a Regenerate replaces: those of the strips that are not locked, less those
// of the locked strips (their frames are kept), merged, in time order; pieces shorter than a
// frame are dropped. [[start, end], ...] in the timeline's seconds.
export function regenerateWindows(tl, minS = 0.05) {
  const merge = (ranges) => {
    const out = [];
    for (const [a, b] of [...ranges].sort((x, y) => x[0] - y[0])) {
      if (out.length && a <= out[out.length - 1][1] + kEps) {
        out[out.length - 1][1] = Math.max(out[out.length - 1][1], b);
      } else {
        out.push([a, b]);
      }
    }
    return out;
  };
  const strips = allStrips(tl).map((x) => x.strip);
  const open = merge(strips.filter((s) => !s.locked).map((s) => [s.start, s.end]));
  const kept = merge(strips.filter((s) => s.locked).map((s) => [s.start, s.end]));
  const out = [];
  for (const [a0, b0] of open) {
    let pieces = [[a0, b0]];
    for (const [ka, kb] of kept) {
      pieces = pieces.flatMap(([a, b]) => {
        if (kb <= a + kEps || ka >= b - kEps) return [[a, b]];
        return [[a, ka], [kb, b]].filter(([x, y]) => y > x + kEps);
      });
    }
    out.push(...pieces);
  }
  return out.filter(([a, b]) => b - a >= minS - kEps).map(([a, b]) => [roundTime(a), roundTime(b)]);
}

// The editor model of a timeline JSON (as /api/timeline/parse returns it, or a .json file).
// Accepts {"timelines": [...]} and arrays by taking the first; returns {tl, dropped} where
// dropped is the number of further timelines left out.
export function fromTimelineJson(json) {
  let dropped = 0;
  if (Array.isArray(json)) {
    dropped = json.length - 1;
    json = json[0];
  } else if (json && Array.isArray(json.timelines)) {
    dropped = json.timelines.length - 1;
    json = json.timelines[0];
  }
  if (!json || !Array.isArray(json.tracks)) throw new Error('not a timeline: "tracks" is missing');
  const tl = {name: json.name || '', overlap: json.overlap ?? null, tracks: [],
              loop: json.loop === true, keyframes: [], waypoints: []};
  const c = json.constraints || {};
  for (const k of c.keyframes || []) {
    // A keyframe naming a motion file has no pose here (the server reads no files): left out.
    if (!Array.isArray(k.rotations) || !Number.isFinite(Number(k.time))) continue;
    tl.keyframes.push({id: newId('k'), time: roundTime(Number(k.time)), rotations: k.rotations,
                       bodyparts: sortParts(k.bodyparts || []), trackId: null});
  }
  for (const w of c.waypoints || []) {
    if (![w.time, w.x, w.y].every((v) => Number.isFinite(Number(v)))) continue;
    tl.waypoints.push({id: newId('w'), time: roundTime(Number(w.time)), x: Number(w.x),
                       y: Number(w.y)});
  }
  json.tracks.forEach((t, i) => {
    const track = createTrack(i);
    if (t.name) track.name = t.name;
    (t.intervals || []).forEach((iv, j) => {
      const start = Number(iv.start);
      const end = Number(iv.end);
      if (!Number.isFinite(start) || !Number.isFinite(end)) {
        throw new Error(`tracks[${i}].intervals[${j}]: start and end must be numbers of seconds`);
      }
      const strip = createStrip(String(iv.text ?? ''), start, end, iv.bodyparts || []);
      if (iv.locked === true) strip.locked = true;  // the editor's export (toTimelineJson locks)
      track.strips.push(strip);
    });
    sortTrack(track);
    tl.tracks.push(track);
  });
  if (tl.tracks.length === 0) tl.tracks.push(createTrack(0));
  return {tl, dropped: Math.max(0, dropped)};
}

// Strips of one track that overlap each other (imported JSON may have them; the editor's own
// edits never make them).
export function findTrackOverlaps(tl) {
  const out = new Map();
  for (const track of tl.tracks) {
    const s = [...track.strips].sort((a, b) => a.start - b.start);
    for (let i = 1; i < s.length; i++) {
      if (s[i].start < s[i - 1].end - kEps) {
        out.set(s[i].id, s[i - 1]);
        out.set(s[i - 1].id, s[i]);
      }
    }
  }
  return out;
}

// Strips active at time t (seconds on the timeline axis): start <= t < end.
export function activeStrips(tl, t) {
  return allStrips(tl).filter(({strip}) => strip.start <= t + kEps && t < strip.end - kEps)
      .map((x) => x.strip);
}

export function cloneTimeline(tl) {
  return JSON.parse(JSON.stringify(tl));
}

// Moves the strips `ids` together by `dt` seconds from their starts in `from` (id -> start at
// the drag's beginning), each on its own track: the applied shift is the one closest to `dt`
// at which no moved strip overlaps a strip that stays or starts before 0 s (0 always works).
// Returns the shift applied.
export function moveStrips(tl, ids, dt, from) {
  const group = new Set(ids);
  const items = [];
  for (const track of tl.tracks) {
    const others = track.strips.filter((s) => !group.has(s.id));
    for (const s of track.strips) {
      if (!group.has(s.id)) continue;
      const start0 = from.get(s.id) ?? s.start;
      items.push({s, track, others, start0, dur: s.end - s.start});
    }
  }
  const fits = (d) => items.every(({others, start0, dur}) => {
    const a = start0 + d;
    if (a < -kEps) return false;
    return others.every((o) => a + dur <= o.start + kEps || a >= o.end - kEps);
  });
  // The candidates: dt itself, and the shifts at which a moved strip touches an obstacle or 0.
  const cands = [dt, 0];
  for (const {others, start0, dur} of items) {
    cands.push(-start0);
    for (const o of others) cands.push(o.end - start0, o.start - dur - start0);
  }
  let best = 0;
  for (const c of cands) if (fits(c) && Math.abs(c - dt) < Math.abs(best - dt)) best = c;
  for (const {s, track, start0, dur} of items) {
    s.start = roundTime(start0 + best);
    s.end = roundTime(start0 + best + dur);
    sortTrack(track);
  }
  return best;
}

// Puts copies of `clip` ([{text, start, end, bodyparts, trackIndex}]) into the timeline, shifted
// so the earliest starts at `at`: each on its own track index if it fits there, else on the
// next track where it fits, else on a new track. Returns the new strips.
export function pasteStrips(tl, clip, at) {
  if (!clip.length) return [];
  const shift = at - Math.min(...clip.map((c) => c.start));
  const out = [];
  for (const c of clip) {
    const start = roundTime(Math.max(0, c.start + shift));
    const end = roundTime(start + (c.end - c.start));
    let ti = Math.min(c.trackIndex, tl.tracks.length - 1);
    const free = (track) => track.strips.every((o) => end <= o.start + kEps || start >= o.end - kEps);
    while (ti < tl.tracks.length && !free(tl.tracks[ti])) ti++;
    if (ti === tl.tracks.length) tl.tracks.push(createTrack(ti));
    const s = createStrip(c.text, start, end, c.bodyparts);
    tl.tracks[ti].strips.push(s);
    sortTrack(tl.tracks[ti]);
    out.push(s);
  }
  return out;
}

// The strips `ids` as a clip for pasteStrips.
export function copyStrips(tl, ids) {
  const clip = [];
  tl.tracks.forEach((track, trackIndex) => {
    for (const s of track.strips) {
      if (ids.includes(s.id)) {
        clip.push({text: s.text, start: s.start, end: s.end, bodyparts: [...s.bodyparts], trackIndex});
      }
    }
  });
  return clip;
}

// Splits strip `id` at time t into two strips with its text and parts; null when t is not at
// least MIN_DURATION_S inside it. Returns the new (right) strip.
export function splitStrip(tl, id, t) {
  const found = findStrip(tl, id);
  if (!found) return null;
  const {strip, track} = found;
  t = roundTime(t);
  if (t < strip.start + MIN_DURATION_S - kEps || t > strip.end - MIN_DURATION_S + kEps) return null;
  const right = createStrip(strip.text, t, strip.end, strip.bodyparts);
  strip.end = t;
  track.strips.push(right);
  sortTrack(track);
  return right;
}
