// The web app's entry point: makes the timeline view and the 3D viewer, wires the page's
// buttons and fields to the modules below, reads the server's health, and starts. See
// docs/web.md.
//   state.js          the shared state (timeline, history, selection, validation, job, result)
//   history.js        undo / redo and the copy in local storage
//   render.js         redraws the timeline view, inspector and problems bar after a change
//   inspector.js      the selected strip's fields
//   problems.js       the problems bar under the timeline
//   validation.js     POST /api/plan after every edit, its errors on the strips
//   jobs.js           submit / poll / cancel a generation, its progress, the result
//   playback.js       play / pause / scrub, the playhead in step with the viewer
//   import_export.js  the timeline as text or JSON, import from text or a file
//   selection.js      the selected strips (several with Shift/Ctrl+click)
//   editing.js        delete, copy / paste / duplicate, split, nudge the selection
//   shortcuts.js      the keyboard shortcuts
//   edits.js          lock strips, pin a pose, root waypoints (Regenerate: jobs.js)
//   takes.js          the takes of Generate: flip between them, keep one, delete
//   project.js        Save / Open the project file, its copy in local storage
import {api} from './api.js';
import {EXAMPLES} from './examples.js';
import {commit, loadSavedTimeline, redo, replaceTimeline, undo} from './history.js';
import {openProjectText, restoreSavedProject, saveProject, saveProjectFile} from './project.js';
import {splitAtPlayhead} from './editing.js';
import {
  addWaypoint, pinPose, refuseLocked, removeKeyframe, removeWaypoint, say, setLocked,
  setWaypointMode,
} from './edits.js';
import {exportJson, exportText, importContent} from './import_export.js';
import {renderInspectorFields} from './inspector.js';
import {cancelJob, generate, loadMesh, refuseStaleDownload} from './jobs.js';
import {applyLimits} from './limits.js';
import {
  scrubToMotionTime, scrubToTimelineTime, showPlaybackTime, startPlaybackClock, togglePlaying,
} from './playback.js';
import {renderAll} from './render.js';
import {selectStrip} from './selection.js';
import {installShortcuts} from './shortcuts.js';
import {downloadShown, keepShownTake} from './takes.js';
import {$, app, ui} from './state.js';
import {
  createTimeline, createTrack, fromTimelineJson, moveTrack, toTimelineJson,
} from './timeline_model.js';
import {TimelineView} from './timeline_view.js';
import {scheduleValidate} from './validation.js';
import {Viewer} from './viewer.js';

function removeTrack(track) {
  // A track with a locked strip stays (the strip would go with it).
  if (refuseLocked(track.strips.map((s) => s.id))) return;
  if (track.strips.length && !confirm(`Remove "${track.name}" and its ${track.strips.length} ` +
                                      'prompt(s)?')) {
    return;
  }
  app.tl.tracks.splice(app.tl.tracks.indexOf(track), 1);
  if (app.tl.tracks.length === 0) app.tl.tracks.push(createTrack(0));
  commit('remove track');
}

// Mute or solo (key: 'muted' / 'solo') a track: what Generate and /api/plan get; undoable.
function toggleTrack(track, key) {
  track[key] = !track[key];
  commit(`${track[key] ? '' : 'un'}${key === 'muted' ? 'mute' : 'solo'} track`);
  focusTrackControl(track.id, key === 'muted' ? 'tl-mute' : 'tl-solo');
}

// Moves a track up (dir -1) or down (+1); the focus stays on the button pressed (or its
// twin, at either end), so the keyboard can go on.
function moveTrackBy(track, dir, cls) {
  if (!moveTrack(app.tl, track.id, dir)) return;
  commit('move track');
  focusTrackControl(track.id, cls, cls === 'tl-move-up' ? 'tl-move-down' : 'tl-move-up');
}

function focusTrackControl(id, cls, other) {
  const row = document.querySelector(`.tl-track[data-track="${id}"]`);
  const b = row?.querySelector(`.${cls}`);
  if (b && !b.disabled) b.focus();
  else row?.querySelector(`.${other}`)?.focus();
}

function renameTrack(track, name) {
  track.name = name;
  commit('rename track');
}

function wireHeader() {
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
  $('btn-undo').addEventListener('click', undo);
  $('btn-redo').addEventListener('click', redo);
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

  $('btn-generate').addEventListener('click', () => generate());
  $('btn-regenerate').addEventListener('click', () => generate());
  $('btn-regen').addEventListener('click', () => generate({regenerate: true}));
  $('opt-loop').addEventListener('change', () => {
    app.tl.loop = $('opt-loop').checked;
    commit($('opt-loop').checked ? 'loop on' : 'loop off');
  });
  $('btn-cancel').addEventListener('click', cancelJob);
  $('btn-keep-take').addEventListener('click', keepShownTake);
  $('btn-save-project').addEventListener('click', saveProjectFile);
  $('btn-open-project').addEventListener('click', () => $('project-file').click());
  $('project-file').addEventListener('change', async () => {
    const f = $('project-file').files[0];
    if (!f) return;
    openProjectText(await f.text(), f.name);
    $('project-file').value = '';
  });
  $('project-name').addEventListener('change', () => {
    app.tl.name = $('project-name').value.trim();
    commit('rename project');
  });
  for (const id of ['opt-mode', 'opt-sampler', 'opt-overlap', 'opt-guidance', 'opt-steps',
                    'opt-seed', 'opt-seed-fixed']) {
    $(id).addEventListener('change', saveProject);
  }
  $('opt-mode').addEventListener('change', scheduleValidate);
  $('opt-overlap').addEventListener('change', scheduleValidate);
  // The inspector shows the blend that applies (the overlap is the whole timeline's).
  for (const ev of ['input', 'change']) $('opt-overlap').addEventListener(ev, renderInspectorFields);
}

function wireTimelineToolbar() {
  const view = ui.view;
  $('btn-add-track').addEventListener('click', () => {
    app.tl.tracks.push(createTrack(app.tl.tracks.length));
    commit('add track');
  });
  $('btn-zoom-in').addEventListener('click', () => view.zoomBy(1.5));
  $('btn-zoom-out').addEventListener('click', () => view.zoomBy(1 / 1.5));
  $('btn-zoom-fit').addEventListener('click', () => view.zoomToFit());
  $('snap-grid').addEventListener('change', () => {
    const v = $('snap-grid').value;
    view.snapGrid = v === 'off' ? null : v === 'frame' ? 1 / view.fps : Number(v);
  });
  $('btn-split').addEventListener('click', splitAtPlayhead);
}

function wireTransport() {
  const viewer = ui.viewer;
  $('btn-play').addEventListener('click', togglePlaying);
  for (const fmt of ['bvh', 'glb', 'npz', 'json']) {
    $(`dl-${fmt}`).addEventListener('click', refuseStaleDownload);
    $(`dl-${fmt}`).addEventListener('click', (e) => downloadShown(e, fmt));
  }
  $('scrub').addEventListener('input', () => scrubToMotionTime(Number($('scrub').value)));
  $('chk-follow').addEventListener('change', () => viewer.setFollow($('chk-follow').checked));
  $('chk-skeleton').addEventListener('change',
                                     () => viewer.setSkeletonVisible($('chk-skeleton').checked));
  $('btn-pin-pose').addEventListener('click', pinPose);
  $('btn-waypoint-mode').addEventListener('click',
                                          () => setWaypointMode(!app.waypointMode));
  // In the waypoint mode a click (a press and release without a drag) on the ground adds a
  // waypoint at the playhead time; a drag still orbits.
  let press = null;
  viewer.canvas.addEventListener('pointerdown', (e) => (press = {x: e.clientX, y: e.clientY}));
  viewer.canvas.addEventListener('click', (e) => {
    if (!app.waypointMode || !press || Math.hypot(e.clientX - press.x, e.clientY - press.y) > 4) return;
    const p = viewer.groundAt(e.clientX, e.clientY);
    if (p) addWaypoint(p[0], p[1]);
  });
  $('chk-mesh').addEventListener('change', () => {
    if ($('chk-mesh').checked) loadMesh();
    else viewer.setMeshData(null);
  });
}

// The server's health: the model badge, the limits of the inputs, Generate off without a model.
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
  if (m && m.fps > 0) ui.view.fps = m.fps;
  applyLimits(res.data.limits, $);
  if (!m) {
    $('btn-generate').disabled = true;
    $('btn-generate').title = 'The server has no model: start it with --model FILE';
  }
}

ui.view = new TimelineView($('timeline'), {
  timeline: () => app.tl,
  onEdit: (what, opts) => commit(what, opts),
  onSelect: (id, opts) => selectStrip(id, opts),
  selectedIds: () => app.selectedIds,
  onScrub: (t) => scrubToTimelineTime(t),
  onRemoveTrack: removeTrack,
  onRenameTrack: renameTrack,
  onToggleTrack: toggleTrack,
  onMoveTrack: moveTrackBy,
  onDragging: () => renderInspectorFields(),
  onDropRefused: (track, t) => say(
      `No room on ${track.name} at ${t.toFixed(1)} s: the prompt stays where it was.`),
  onActivate: () => $('strip-text')?.focus(),
  onToggleLock: (id) => setLocked([id]),
  onLockedEdit: (ids) => refuseLocked(ids),
  onRemoveKeyframe: removeKeyframe,
  onRemoveWaypoint: removeWaypoint,
});
ui.viewer = new Viewer($('viewer'));

wireHeader();
wireTimelineToolbar();
wireTransport();
installShortcuts();
window.addEventListener('resize', () => ui.view.render());

restoreSavedProject(loadSavedTimeline);
renderAll();
ui.view.zoomToFit();
showPlaybackTime();
startPlaybackClock();
checkHealth();
// For the console and the browser test (which only reads it).
window.stmc = {app, view: ui.view, viewer: ui.viewer,
               timelineJson: () => toTimelineJson(app.tl).json,
               sentJson: () => toTimelineJson(app.tl, {sent: true}).json};
