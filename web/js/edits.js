// Editing a generated motion (docs/editing.md): locking strips (their frames are kept by
// Regenerate), pinning the result's pose at the playhead as a keyframe, root waypoints added
// by clicking the ground in the viewer, and removing either. The regeneration itself is a job
// (jobs.js generate({regenerate: true})).
import {commit} from './history.js';
import {$, app, ui} from './state.js';
import {stripPlace} from './timeline_checks.js';
import {findStrip, newId, roundTime} from './timeline_model.js';

// A unit quaternion (w, x, y, z; the motion JSON's rotations) as an axis-angle triple (rad).
export function quatToAxisAngle([w, x, y, z]) {
  const n = Math.hypot(x, y, z);
  if (n < 1e-12) return [0, 0, 0];
  const a = 2 * Math.atan2(n, w);
  return [x / n * a, y / n * a, z / n * a];
}

// Locks (or unlocks) the strips `ids`: one undoable edit. `on` undefined: toggles, all to
// locked unless every one already is.
export function setLocked(ids, on) {
  const strips = ids.map((id) => findStrip(app.tl, id)?.strip).filter(Boolean);
  if (!strips.length) return;
  if (on === undefined) on = !strips.every((s) => s.locked);
  for (const s of strips) s.locked = on;
  commit(on ? 'lock' : 'unlock');
}

// A locked strip is changed by no edit (docs/web.md "Editing a result"): an edit of the strips
// `ids` (a move, resize, split, delete, cut, the inspector's fields) that includes a locked one
// is refused as a whole, before anything changes (so the undo history gets no entry), and the
// timeline's status line says which prompt is locked and how to unlock it. True: refused.
export function refuseLocked(ids) {
  const locked = ids.map((id) => findStrip(app.tl, id)?.strip).filter((s) => s && s.locked);
  if (!locked.length) return false;
  const names = locked.map((s) => stripPlace(app.tl, s.id));
  const others = ids.length > locked.length ? ' (nothing was changed)' : '';
  say(names.length === 1 ? `${names[0]} is locked: unlock it (L) to change it${others}` :
      `${names.slice(0, -1).join(', ')} and ${names[names.length - 1]} are locked: unlock ` +
      `them (L) to change them${others}`);
  return true;
}

export function toggleSelectedLock() {
  setLocked([...app.selectedIds]);
}

// The playback time on the timeline's axis.
export function playheadTime() {
  return app.result ? app.result.offset + app.playback.t : app.playback.t;
}

// "Pin pose": the shown result's pose at the playhead becomes a keyframe at that time, for the
// selected strip's body parts (none selected, or it names none: the whole body), its marker on
// that strip's track. A keyframe already on that frame is replaced.
export function pinPose() {
  const motion = ui.viewer.motion;
  if (!app.result || !motion || !Array.isArray(motion.rotations)) {
    say('Pin pose needs a generated motion: press Generate first.');
    return;
  }
  const fps = motion.fps || 20;
  const f = Math.min(motion.rotations.length - 1, Math.max(0, Math.round(app.playback.t * fps)));
  const time = roundTime(app.result.offset + f / fps);
  const found = app.selectedId ? findStrip(app.tl, app.selectedId) : null;
  const bodyparts = found ? [...found.strip.bodyparts] : [];
  const trackId = found ? found.track.id : app.tl.tracks[0]?.id ?? null;
  app.tl.keyframes = (app.tl.keyframes || []).filter((k) => Math.abs(k.time - time) > 0.5 / fps);
  app.tl.keyframes.push({id: newId('k'), time, trackId, bodyparts,
                         rotations: motion.rotations[f].map(quatToAxisAngle)});
  app.tl.keyframes.sort((a, b) => a.time - b.time);
  commit('pin pose');
  say(`Pose of frame ${f + 1} pinned at ${time} s (${bodyparts.join(', ') || 'whole body'}).`);
}

export function removeKeyframe(id) {
  app.tl.keyframes = app.tl.keyframes.filter((k) => k.id !== id);
  commit('remove keyframe');
}

// A root waypoint at the playhead time, at (x, y) on the ground (metres, the motion's frame);
// one already at that time is replaced.
export function addWaypoint(x, y) {
  const fps = app.health?.model?.fps || 20;
  const time = roundTime(Math.round(playheadTime() * fps) / fps);
  const r = (v) => Math.round(v * 1000) / 1000;
  app.tl.waypoints = (app.tl.waypoints || []).filter((w) => Math.abs(w.time - time) > 0.5 / fps);
  app.tl.waypoints.push({id: newId('w'), time, x: r(x), y: r(y)});
  app.tl.waypoints.sort((a, b) => a.time - b.time);
  commit('add waypoint');
  say(`Waypoint at ${time} s: x ${r(x)} m, y ${r(y)} m.`);
}

export function removeWaypoint(id) {
  app.tl.waypoints = app.tl.waypoints.filter((w) => w.id !== id);
  commit('remove waypoint');
}

// The waypoint mode: a click on the ground of the viewer adds a waypoint (else it orbits).
export function setWaypointMode(on) {
  app.waypointMode = on;
  $('btn-waypoint-mode').setAttribute('aria-pressed', on ? 'true' : 'false');
  $('viewer').classList.toggle('waypoint-mode', on);
}

// A passing note in the timeline's toolbar (a live region).
let sayTimer = null;
export function say(text) {
  $('tl-status').textContent = text;
  clearTimeout(sayTimer);
  sayTimer = setTimeout(() => ($('tl-status').textContent = ''), 6000);
}
