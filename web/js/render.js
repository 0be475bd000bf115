// Redraws everything that shows the timeline: the strips' marks (server errors, body-part
// conflicts, predicted parts, the last result's quality), the timeline view, the inspector, the
// problems bar, the undo buttons and the prompts under the playhead.
import {canRedo, canUndo} from './history.js';
import {renderInspector} from './inspector.js';
import {renderResultState, timelineKey} from './jobs.js';
import {highlightActiveStrips} from './playback.js';
import {renderProblems} from './problems.js';
import {$, app, ui} from './state.js';
import {findConflicts, findTrackOverlaps} from './timeline_model.js';

// Sets the view's per-strip marks from the validation, the conflicts and the result.
function annotateStrips() {
  const view = ui.view;
  if (app.result) app.result.stale = timelineKey(app.tl) !== app.result.key;
  // The last result's marks, while the timeline is the one it was made from.
  const quality = app.result && !app.result.stale ? app.result.quality : null;
  const conflicts = findConflicts(app.tl, app.validation.predicted);
  const same = findTrackOverlaps(app.tl);
  const ann = new Map();
  const byStrip = (cls, id) => app.validation.problems.filter((p) => p.cls === cls && p.id === id);
  for (const track of app.tl.tracks) {
    for (const s of track.strips) {
      ann.set(s.id, {errors: byStrip('error', s.id),
                     warnings: byStrip('warning', s.id),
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

export function renderAll() {
  annotateStrips();
  ui.view.selectedIds = app.selectedIds;
  ui.view.selectedId = app.selectedId;
  ui.view.render();
  renderInspector();
  renderProblems();
  $('btn-undo').disabled = !canUndo();
  $('btn-redo').disabled = !canRedo();
  highlightActiveStrips();
  renderResultState();
  renderEditControls();
}

// The timeline-level edit controls: the loop option, Regenerate and Pin pose (with a result),
// the waypoints in the viewer.
let shownWaypoints = '';
function renderEditControls() {
  $('opt-loop').checked = !!app.tl.loop;
  if (document.activeElement !== $('project-name')) $('project-name').value = app.tl.name || '';
  $('btn-regen').disabled = !app.result || !!app.job;
  $('btn-pin-pose').disabled = !app.result;
  const wps = app.tl.waypoints || [];
  const key = JSON.stringify(wps);
  if (key !== shownWaypoints) {
    shownWaypoints = key;
    ui.viewer.setWaypoints(wps);
  }
}
