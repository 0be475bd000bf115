// Unit tests of the web editor's timeline model (web/js/timeline_model.js): the NLA editing
// rules, snapping, conflicts and the timeline JSON conversion. Run by web_model.sh (node --test).
import test from 'node:test';
import assert from 'node:assert/strict';
import {
  activeStrips, addStripAt, createStrip, createTimeline, effectiveOverlap, findConflicts, findTrackOverlaps,
  freeGap, fromTimelineJson, moveStrip, moveTrack, resizeStrip, roundTime, sentTimeline, snapTime,
  span, toTimelineJson,
} from '../../web/js/timeline_model.js';
import {buildProject, parseProject, storeProject} from '../../web/js/project_model.js';

function twoTracks() {
  const tl = createTimeline(2);
  const walk = createStrip('walking forward', 0, 7, ['legs']);
  const wave = createStrip('wave the right hand', 3, 5, ['right arm']);
  tl.tracks[0].strips.push(walk);
  tl.tracks[1].strips.push(wave);
  return {tl, walk, wave};
}

test('snap: grid, and edges win within the threshold', () => {
  assert.equal(snapTime(1.23, [], 0.1).t, 1.2);
  assert.equal(snapTime(1.26, [], 0.1).t, 1.3);
  assert.deepEqual(snapTime(1.24, [1.3, 1.22], 0.07), {t: 1.22, edge: 1.22});
  assert.equal(snapTime(1.26, [2.0], 0.05).edge, null);
  assert.equal(roundTime(0.1 + 0.2), 0.3);  // no 0.30000000000000004 in the text export
});

test('a strip moves only into a free gap of the target track', () => {
  const {tl, walk, wave} = twoTracks();
  assert.equal(moveStrip(tl, wave.id, tl.tracks[1], 4.5), true);
  assert.deepEqual([wave.start, wave.end], [4.5, 6.5]);
  // Onto track 0 it would sit inside "walking forward": refused, nothing changes.
  assert.equal(moveStrip(tl, wave.id, tl.tracks[0], 2), false);
  assert.equal(tl.tracks[1].strips.length, 1);
  // After the walk on track 0 it fits; it is clamped to start at the walk's end.
  assert.equal(moveStrip(tl, wave.id, tl.tracks[0], 6.9), true);
  assert.deepEqual([wave.start, wave.end], [7, 9]);
  assert.equal(tl.tracks[0].strips.length, 2);
  assert.equal(tl.tracks[1].strips.length, 0);
  assert.equal(walk.start, 0);
  // Negative times are clamped to 0.
  moveStrip(tl, walk.id, tl.tracks[1], -3);
  assert.equal(walk.start, 0);
});

test('resizing stops at the neighbours and keeps a minimum length', () => {
  const tl = createTimeline(1);
  const a = createStrip('a', 0, 2);
  const b = createStrip('b', 4, 6);
  tl.tracks[0].strips.push(a, b);
  resizeStrip(tl, a.id, 'end', 5);
  assert.equal(a.end, 4);
  resizeStrip(tl, b.id, 'start', 1);
  assert.equal(b.start, 4);
  resizeStrip(tl, b.id, 'start', 10);
  assert.equal(b.start, 5.9);
  resizeStrip(tl, a.id, 'start', -1);
  assert.equal(a.start, 0);
});

test('new strips fill the free gap they are put in', () => {
  const tl = createTimeline(1);
  const t = tl.tracks[0];
  t.strips.push(createStrip('a', 0, 2), createStrip('b', 3, 5));
  assert.equal(addStripAt(tl, t, 1), null);  // inside "a"
  const s = addStripAt(tl, t, 2.2);
  assert.deepEqual([s.start, s.end], [2.2, 3]);
  const u = addStripAt(tl, t, 5);
  assert.deepEqual([u.start, u.end], [5, 7]);
  assert.deepEqual(freeGap(t, null, 8), {lo: 7, hi: Infinity});
});

test('conflicts: overlapping strips sharing a body part, predicted parts included', () => {
  const {tl, walk, wave} = twoTracks();
  assert.equal(findConflicts(tl).size, 0);
  wave.bodyparts = ['legs', 'right arm'];
  const c = findConflicts(tl);
  assert.equal(c.size, 2);
  assert.deepEqual(c.get(walk.id)[0].parts, ['legs']);
  assert.deepEqual([c.get(walk.id)[0].from, c.get(walk.id)[0].to], [3, 5]);
  // Touching strips do not conflict.
  wave.start = 7;
  wave.end = 9;
  assert.equal(findConflicts(tl).size, 0);
  // A strip with no parts conflicts through the server's prediction.
  wave.start = 3;
  wave.end = 5;
  wave.bodyparts = [];
  assert.equal(findConflicts(tl).size, 0);
  const c2 = findConflicts(tl, new Map([[wave.id, ['legs']]]));
  assert.equal(c2.get(wave.id)[0].predicted, true);
});

test('timeline JSON: empty tracks dropped, refs map server indices to strips', () => {
  const {tl, walk, wave} = twoTracks();
  tl.tracks.splice(1, 0, {id: 'tx', name: 'empty', strips: []});
  const later = createStrip('running', 7, 9, ['legs']);
  tl.tracks[0].strips.unshift(later);  // out of time order on purpose
  const {json, refs} = toTimelineJson(tl);
  assert.equal(json.tracks.length, 2);
  assert.deepEqual(json.tracks[0].intervals.map((i) => i.text), ['walking forward', 'running']);
  assert.deepEqual(refs, [[walk.id, later.id], [wave.id]]);
  assert.deepEqual(Object.keys(json.tracks[0].intervals[0]), ['text', 'start', 'end', 'bodyparts']);
  const back = fromTimelineJson({timelines: [json, json]});
  assert.equal(back.dropped, 1);
  assert.deepEqual(toTimelineJson(back.tl).json.tracks, json.tracks);
  assert.throws(() => fromTimelineJson({intervals: []}), /tracks/);
  assert.throws(() => fromTimelineJson({tracks: [{intervals: [{text: 'a', start: 0, end: 'x'}]}]}),
                /tracks\[0\]\.intervals\[0\]/);
});

test('same-track overlaps of imported JSON are found; active strips at a time', () => {
  const tl = fromTimelineJson({tracks: [{intervals: [
    {text: 'a', start: 0, end: 3}, {text: 'b', start: 2, end: 4}]}]}).tl;
  assert.equal(findTrackOverlaps(tl).size, 2);
  assert.deepEqual(activeStrips(tl, 2.5).map((s) => s.text), ['a', 'b']);
  assert.deepEqual(activeStrips(tl, 3).map((s) => s.text), ['b']);
  assert.deepEqual(activeStrips(tl, 4).map((s) => s.text), []);
});

test('the option inputs take their limits from /api/health, not from the page', async () => {
  const {applyLimits} = await import('../../web/js/limits.js');
  const inputs = {'opt-guidance': {}, 'opt-steps': {}, 'opt-overlap': {}, 'strip-end': {}};
  applyLimits({max_guidance: 50, max_steps: 100, max_overlap_s: 5, max_duration_s: 600},
              (id) => inputs[id]);
  assert.equal(inputs['opt-guidance'].max, '50');
  assert.equal(inputs['opt-steps'].max, '100');
  assert.equal(inputs['opt-overlap'].max, '5');
  assert.equal(inputs['strip-end'].max, '600');
  const later = {};
  applyLimits({max_steps: 10}, (id) => (id === 'opt-steps' ? later : undefined));
  assert.equal(later.max, '10');
  applyLimits(undefined, () => { throw new Error('no lookup without limits'); });
});

// The editor's own checks (web/js/timeline_checks.js) and the server's messages in plain words
// (web/js/messages.js).
import {checkTimeline, checkTimelineText, shortText, stripPlace} from '../../web/js/timeline_checks.js';
import {plainMessage, plainNote, unknownWords} from '../../web/js/messages.js';

test('checks: every problem, in plain words, with the API path', () => {
  const tl = createTimeline(2);
  const a = createStrip('', 0, 2);
  const b = createStrip('walk', 3, 5);
  const c = createStrip('', 4, 6);
  tl.tracks[0].strips.push(a, b);
  tl.tracks[1].strips.push(c);
  const p = checkTimeline(tl);
  assert.deepEqual(p.map((x) => [x.id, x.field, x.path]), [
    [a.id, 'text', 'tracks[0].intervals[0].text'],
    [c.id, 'text', 'tracks[1].intervals[0].text'],
    [a.id, 'end', 'tracks[0].intervals[0].end'],  // the gap from 2 to 3 s, after "a"
  ]);
  assert.match(p[2].message, /nothing plays from 2 s to 3 s/);
  assert.equal(stripPlace(tl, b.id), 'Prompt 2 on Track 1');
  // A gap shorter than a frame (0.05 s at 20 fps) is none: the server works in frames.
  b.start = 2.01;
  a.text = 'x';
  c.text = 'y';
  assert.deepEqual(checkTimeline(tl), []);
  assert.match(checkTimeline(tl, {overlap: 9})[0].message, /overlap .* 0 to 5 s/);
  a.text = 'é'.repeat(501);  // 1002 bytes of UTF-8
  assert.match(checkTimeline(tl)[0].message, /too long \(1002 characters; at most 1000\)/);
  assert.equal(shortText('x'.repeat(50)).length, 40);
});

test('checks: every bad line of a text timeline, once', () => {
  const bad = checkTimelineText('walk # 0 # 2 # legs\nbad line\nrun # x # 3 # legs\n' +
                                'wave # 1 # 2 # Left Arm\n\njump # .5 # 1e1 # torso # left hand\n  \n');
  assert.deepEqual(bad.map((b) => b.line), [2, 3, 4, 7]);
  assert.match(bad[2].message, /"Left Arm" is unknown \(names are lower case: "left arm"\)/);
});

test('messages: the API places and units in plain words', () => {
  const place = (i, j) => `Prompt ${j + 1} on Track ${i + 1}`;
  assert.equal(plainMessage('timeline: tracks[0].intervals[1].text: the text is empty; write it', place),
               'The text is empty; write it');
  assert.equal(plainMessage('timeline: timeline 0: no interval covers frames 60 to 100, 3.0 s to 5.0 s ' +
                            '(between "walk", timeline: tracks[0].intervals[0], and "run", ' +
                            'timeline: tracks[1].intervals[0]): add one', place),
               'Nothing plays from 3.0 s to 5.0 s (between "walk", Prompt 1 on Track 1, and "run", ' +
               'Prompt 1 on Track 2): add one');
  const w = "timeline: tracks[0].intervals[0]: 'play the theremin': unknown word(s) theremin (the " +
            "model never saw them; they count as one 'unknown' token each)";
  assert.match(plainMessage(w, place, 'play the theremin'), /^The model does not know the word "theremin"/);
  assert.deepEqual(unknownWords(w), ['theremin']);
  assert.match(plainMessage('timeline: tracks[0].intervals[0]: the text is 1001 bytes long; at most ' +
                            '1000 are allowed (the text encoder reads 77 tokens)'),
               /too long \(1001 characters; at most 1000\)/);
  assert.equal(plainNote("body parts: timeline: tracks[1].intervals[0]: 'wave' -> right arm (p=0.98) " +
                         '(write them in the timeline to override)', place),
               'Prompt 1 on Track 2: body parts predicted from the text: right arm (98 % sure; ' +
               'pick them in the inspector to choose)');
});

import {copyStrips, moveStrips, pasteStrips, splitStrip} from '../../web/js/timeline_model.js';

test('group move: the shift closest to the wanted one where nothing collides', () => {
  const tl = createTimeline(2);
  const a = createStrip('a', 0, 2);
  const b = createStrip('b', 3, 4);
  const c = createStrip('c', 1, 2);
  tl.tracks[0].strips.push(a, b);
  tl.tracks[1].strips.push(c);
  const from = new Map([[a.id, 0], [c.id, 1]]);
  assert.equal(moveStrips(tl, [a.id, c.id], 0.5, from), 0.5);
  assert.deepEqual([a.start, a.end, c.start, c.end], [0.5, 2.5, 1.5, 2.5]);
  // "a" would run into "b" (3 s): it stops there, and "c" with it.
  assert.equal(moveStrips(tl, [a.id, c.id], 1.5, from), 1);
  assert.deepEqual([a.end, c.start], [3, 2]);
  // Not before 0 s.
  assert.equal(moveStrips(tl, [a.id, c.id], -5, from), 0);
});

test('copy, paste (on free tracks), split', () => {
  const tl = createTimeline(2);
  const a = createStrip('walk', 0, 4, ['legs']);
  tl.tracks[0].strips.push(a);
  const clip = copyStrips(tl, [a.id]);
  const [p] = pasteStrips(tl, clip, 2);  // overlaps "walk" on track 0: goes to track 1
  assert.deepEqual([p.start, p.end, p.text, p.bodyparts], [2, 6, 'walk', ['legs']]);
  assert.equal(tl.tracks[1].strips[0], p);
  const [q] = pasteStrips(tl, clip, 3);  // no room on either: a new track
  assert.equal(tl.tracks.length, 3);
  assert.equal(tl.tracks[2].strips[0], q);
  const r = splitStrip(tl, a.id, 1.5);
  assert.deepEqual([a.start, a.end, r.start, r.end, r.text], [0, 1.5, 1.5, 4, 'walk']);
  assert.equal(splitStrip(tl, a.id, 1.45), null);  // too close to the end
});

test('regenerate windows: unlocked strips less the locked ones; constraints and loop in the JSON', async () => {
  const {regenerateWindows} = await import('../../web/js/timeline_model.js');
  const {tl, walk, wave} = twoTracks();  // walking 0-7 (track 1), wave 3-5 (track 2)
  assert.deepEqual(regenerateWindows(tl), [[0, 7]]);
  walk.locked = true;
  assert.deepEqual(regenerateWindows(tl), []);  // the wave's time is the walk's: kept
  walk.locked = false;
  wave.locked = true;
  assert.deepEqual(regenerateWindows(tl), [[0, 3], [5, 7]]);
  tl.loop = true;
  tl.waypoints = [{id: 'w2', time: 4, x: 1, y: 2}, {id: 'w1', time: 2, x: 0.5, y: 1}];
  tl.keyframes = [{id: 'k1', time: 3, rotations: [[0, 0, 0]], bodyparts: [], trackId: null}];
  const {json} = toTimelineJson(tl);
  assert.equal(json.loop, true);
  assert.deepEqual(json.constraints, {
    keyframes: [{time: 3, rotations: [[0, 0, 0]]}],
    waypoints: [{time: 2, x: 0.5, y: 1}, {time: 4, x: 1, y: 2}]});
  assert.ok(!JSON.stringify(json).includes('locked'));
  const back = fromTimelineJson(json).tl;
  assert.equal(back.loop, true);
  assert.deepEqual(back.waypoints.map((w) => w.time), [2, 4]);
  assert.equal(back.keyframes.length, 1);
  // A keyframe naming a motion file has no pose in the editor: left out.
  assert.equal(fromTimelineJson({tracks: [], constraints: {keyframes: [{time: 1, motion: 'a.json'}]}})
      .tl.keyframes.length, 0);
});

test('messages: constraints and the waypoint speed in plain words', async () => {
  const {plainNote} = await import('../../web/js/messages.js');
  assert.equal(plainNote('timeline: constraints.waypoints[0]: reaching it from the start takes ' +
                         '30.0666 m/s; at most 10 m/s is allowed (move it closer or later)'),
               'Waypoint 1: reaching it from the start takes 30.1 m/s; at most 10 m/s is allowed ' +
               '(move it closer or later)');
  assert.match(plainNote('timeline: constraints.keyframes[1]: time 2 s is outside the regenerated ' +
                         'windows'), /^Pose keyframe 2: time 2 s/);
});

test('checks: a waypoint faster than 10 m/s from the one before', () => {
  const tl = createTimeline(1);
  tl.tracks[0].strips.push(createStrip('walk', 0, 6));
  tl.waypoints = [{time: 2, x: 3, y: 4}, {time: 3, x: 3, y: 4.5}];  // 2.5 m/s, then 0.5 m/s
  assert.deepEqual(checkTimeline(tl), []);
  tl.waypoints.push({time: 3.5, x: 3, y: 10.5});  // 12 m/s from waypoint 2
  const p = checkTimeline(tl);
  assert.equal(p.length, 1);
  assert.equal(p[0].message, 'Waypoint 3: reaching it from waypoint 2 takes 12.0 m/s; at most ' +
                             '10 m/s is allowed (move it closer or later)');
});

// The project file (web/js/project_model.js).

function projectFixture() {
  const {tl, walk, wave} = twoTracks();
  tl.name = 'my walk';
  tl.loop = true;
  wave.locked = true;
  tl.keyframes.push({id: 'k1', time: 2, rotations: Array.from({length: 22}, () => [0, 0, 0]),
                     bodyparts: ['legs'], trackId: null});
  tl.waypoints.push({id: 'w1', time: 4, x: 1, y: 2});
  const motion = {fps: 20, parents: [-1, 0], joints: [[[0, 0, 0], [0, 0, 1]], [[0, 1, 0], [0, 1, 1]]],
                  rotations: [[], []]};
  const take = {n: 3, id: 'job3', seed: 4, options: {mode: 'stmc', seed: 4}, motion, offset: 0,
                timeline: toTimelineJson(tl).json, diagnostics: null};
  const options = {mode: 'stmc', sampler: 'ddim', overlap: 0.5, guidance: null, steps: 10, seed: 5,
                   seed_fixed: true};
  return {tl, walk, wave, take, options};
}

test('project: the timeline (locks, loop, keyframes, waypoints), options and takes round-trip', () => {
  const {tl, take, options} = projectFixture();
  const p = buildProject(tl, options, [take], 0);
  assert.deepEqual(p.locks, [[1, 0]]);
  const back = parseProject(JSON.stringify(p));
  assert.deepEqual(toTimelineJson(back.tl).json, toTimelineJson(tl).json);
  assert.deepEqual(back.tl.tracks.map((t) => t.strips.map((s) => !!s.locked)), [[false], [true]]);
  assert.equal(back.tl.waypoints.length, 1);
  assert.equal(back.tl.keyframes.length, 1);
  assert.deepEqual(back.options, options);
  assert.equal(back.takes.length, 1);
  assert.deepEqual([back.takes[0].id, back.takes[0].seed, back.takes[0].n], ['job3', 4, 3]);
  assert.deepEqual(back.takes[0].motion, take.motion);
  assert.equal(back.shown, 0);
});

test('project: a bad file says what is wrong', () => {
  const {tl, take, options} = projectFixture();
  const good = buildProject(tl, options, [take], 0);
  const bad = (f) => {
    const p = JSON.parse(JSON.stringify(good));
    f(p);
    return () => parseProject(JSON.stringify(p));
  };
  assert.throws(() => parseProject('{"format":'), /not JSON/);
  assert.throws(() => parseProject(JSON.stringify(good.timeline)), /a timeline, not a project: open it with Import/);
  assert.throws(bad((p) => delete p.format), /"format" should be "stmc-project"/);
  assert.throws(bad((p) => (p.version = 9)), /newer editor \(version 9/);
  assert.throws(bad((p) => (p.timeline.tracks[0].intervals[0].start = 'a')), /timeline cannot be read: tracks\[0\]\.intervals\[0\]/);
  assert.throws(bad((p) => (p.locks = [[5, 0]])), /lock 1 names no prompt/);
  assert.throws(bad((p) => (p.options.mode = 'x')), /option "mode"/);
  assert.throws(bad((p) => (p.options.steps = -1)), /option "steps"/);
  assert.throws(bad((p) => delete p.takes[0].job_id), /^Error: Take 1 has no "job_id"/);
  assert.throws(bad((p) => (p.takes[0].seed = 1.5)), /Take 1: its "seed"/);
  assert.throws(bad((p) => (p.takes[0].motion.joints = 'x')), /Take 1: the motion has no "joints"/);
  assert.throws(bad((p) => (p.takes[0].motion.joints[1] = [[0, 0]])), /frame 2 of the motion's "joints"/);
});

test('project: mute and solo round-trip by track place; older files without them open', () => {
  const {tl, take, options} = projectFixture();
  // An empty track between them: the places are those of timeline.tracks (empty ones dropped).
  tl.tracks.splice(1, 0, {id: 'tE', name: 'empty', strips: [], muted: true});
  tl.tracks[0].muted = true;
  tl.tracks[2].solo = true;
  const p = buildProject(tl, options, [take], 0);
  assert.deepEqual([p.muted, p.solo], [[0], [1]]);
  const back = parseProject(JSON.stringify(p));
  assert.deepEqual(back.tl.tracks.map((t) => [!!t.muted, !!t.solo]), [[true, false], [false, true]]);
  assert.deepEqual(sentTimeline(back.tl).tracks.map((t) => t.name), [tl.tracks[2].name]);
  const old = JSON.parse(JSON.stringify(p));
  delete old.muted;
  delete old.solo;
  const o = parseProject(JSON.stringify(old));
  assert.deepEqual(o.tl.tracks.map((t) => [!!t.muted, !!t.solo]), [[false, false], [false, false]]);
  assert.equal(o.tl.tracks[1].strips[0].locked, true);  // its locks still open
  assert.throws(() => parseProject(JSON.stringify({...p, muted: [2]})), /a muted track \(2\) names no track/);
  assert.throws(() => parseProject(JSON.stringify({...p, solo: 'x'})), /"solo" is not a list/);
});

test('the blend that applies: the Options\' overlap, else the timeline\'s, else 0.5 s', () => {
  const tl = createTimeline(1);
  assert.deepEqual(effectiveOverlap(tl, 1.25), {seconds: 1.25, frames: 25, source: 'options'});
  assert.deepEqual(effectiveOverlap(tl, 0), {seconds: 0, frames: 0, source: 'options'});
  assert.deepEqual(effectiveOverlap(tl, undefined), {seconds: 0.5, frames: 10, source: 'default'});
  tl.overlap = 0.35;
  assert.deepEqual(effectiveOverlap(tl, null), {seconds: 0.35, frames: 7, source: 'timeline'});
  assert.equal(effectiveOverlap(tl, 0.3, 30).frames, 9);
});

test('project: over the storage limit the motions are left out, the timeline kept', () => {
  const {tl, take, options} = projectFixture();
  const p = buildProject(tl, options, [take], 0);
  const store = (limit) => {
    const items = new Map();
    return {items, setItem: (k, v) => {
      if (v.length > limit) throw new Error('QuotaExceededError');
      items.set(k, v);
    }};
  };
  const big = store(1e6);
  assert.equal(storeProject(p, big, 'k').full, true);
  assert.equal(parseProject(big.items.get('k')).takes.length, 1);
  const small = store(JSON.stringify(p).length - 1);
  const r = storeProject(p, small, 'k');
  assert.equal(r.full, false);
  assert.equal(r.chars, JSON.stringify(p).length);
  const kept = JSON.parse(small.items.get('k'));
  assert.equal(kept.takes_left_out, 1);
  const back = parseProject(small.items.get('k'));
  assert.equal(back.takes.length, 0);
  assert.deepEqual(toTimelineJson(back.tl).json, toTimelineJson(tl).json);
  assert.deepEqual(back.options, options);
});

test('mute and solo: what the timeline sent to the server contains', () => {
  const tl = createTimeline(3);
  tl.tracks[0].strips.push(createStrip('walking forward', 0, 4, ['legs']));
  tl.tracks[1].strips.push(createStrip('wave the right hand', 1, 3, ['right arm']));
  tl.tracks[2].strips.push(createStrip('nod the head', 2, 3, ['head']));
  const sentTexts = () => toTimelineJson(tl, {sent: true}).json.tracks
      .map((t) => t.intervals.map((i) => i.text).join(','));
  assert.deepEqual(sentTexts(), ['walking forward', 'wave the right hand', 'nod the head']);
  tl.tracks[1].muted = true;
  assert.deepEqual(sentTexts(), ['walking forward', 'nod the head']);
  // refs follow the tracks sent, so the server's tracks[1] is "nod the head".
  assert.deepEqual(toTimelineJson(tl, {sent: true}).refs[1], [tl.tracks[2].strips[0].id]);
  // Without {sent}, (Export JSON, the project) every track is kept.
  assert.equal(toTimelineJson(tl).json.tracks.length, 3);
  // Solo: only the soloed tracks; a muted one stays out even when soloed.
  tl.tracks[2].solo = true;
  assert.deepEqual(sentTexts(), ['nod the head']);
  tl.tracks[1].solo = true;
  assert.deepEqual(sentTexts(), ['nod the head']);
  tl.tracks[1].muted = false;
  assert.deepEqual(sentTexts(), ['wave the right hand', 'nod the head']);
  tl.tracks[1].solo = tl.tracks[2].solo = false;
  tl.tracks.forEach((t) => (t.muted = true));
  assert.deepEqual(sentTexts(), []);
  // The checks skip what is not sent: an empty text on a muted track is no problem.
  tl.tracks.forEach((t) => (t.muted = false));
  tl.tracks[0].strips[0].text = '';
  assert.equal(checkTimeline(tl).filter((p) => p.field === 'text').length, 1);
  tl.tracks[0].muted = true;
  assert.equal(checkTimeline(tl).filter((p) => p.field === 'text').length, 0);
  // The span of the sent timeline starts at the first sent strip (the motion's offset).
  assert.equal(span(sentTimeline(tl)).start, 1);
});

test('moveTrack: up and down, refused at the ends; the sent order follows', () => {
  const tl = createTimeline(3);
  tl.tracks.forEach((t, i) => t.strips.push(createStrip(`p${i}`, i, i + 1)));
  const [a, b, c] = tl.tracks.map((t) => t.id);
  assert.equal(moveTrack(tl, a, -1), false);
  assert.equal(moveTrack(tl, c, 1), false);
  assert.equal(moveTrack(tl, c, -1), true);
  assert.deepEqual(tl.tracks.map((t) => t.id), [a, c, b]);
  assert.equal(moveTrack(tl, a, 1), true);
  assert.deepEqual(tl.tracks.map((t) => t.id), [c, a, b]);
  assert.deepEqual(toTimelineJson(tl, {sent: true}).json.tracks.map((t) => t.intervals[0].text),
                   ['p2', 'p0', 'p1']);
});

test('locks in the timeline JSON: "locked" with {locks: true} only, read back by import', () => {
  const {tl, wave} = twoTracks();
  wave.locked = true;
  // What the server gets (and the default) has no "locked": its reader refuses the key.
  assert.ok(!JSON.stringify(toTimelineJson(tl).json).includes('locked'));
  assert.ok(!JSON.stringify(toTimelineJson(tl, {sent: true}).json).includes('locked'));
  const {json} = toTimelineJson(tl, {locks: true});
  assert.equal(json.tracks[1].intervals[0].locked, true);
  assert.ok(!('locked' in json.tracks[0].intervals[0]));
  const back = fromTimelineJson(JSON.parse(JSON.stringify(json))).tl;
  assert.deepEqual(back.tracks.map((t) => t.strips.map((s) => !!s.locked)), [[false], [true]]);
  // Only a literal true locks (a string or 1 from another tool does not).
  json.tracks[0].intervals[0].locked = 'yes';
  assert.equal(fromTimelineJson(json).tl.tracks[0].strips[0].locked, undefined);
});
