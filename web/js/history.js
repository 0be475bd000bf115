// The undo history of the timeline and its copy in the browser's local storage: every committed
// edit is a snapshot; undo() / redo() step through them.
import {cloneTimeline, createTimeline, fromTimelineJson} from './timeline_model.js';
import {saveProject} from './project.js';
import {renderAll} from './render.js';
import {pruneSelection, selectStrips} from './selection.js';
import {$, app, ui} from './state.js';
import {scheduleValidate} from './validation.js';

const kStorageKey = 'stmc-timeline-v1';
const kMaxHistory = 200;

// The timeline saved by an older editor (before projects), else an empty one with two tracks.
export function loadSavedTimeline() {
  try {
    const saved = localStorage.getItem(kStorageKey);
    if (saved) return fromTimelineJson(JSON.parse(saved)).tl;
  } catch (e) {
    console.warn('could not restore the saved timeline', e);
  }
  return createTimeline(2);
}

// Starts the history with `tl` as its only entry (nothing to undo).
export function startHistory(tl) {
  app.tl = tl;
  commit('start');
  app.history = [app.history[app.history.length - 1]];
  app.historyIndex = 0;
}

// Records the edit just made to app.tl (`what` names it), saves it and re-validates.
export function commit(what, {focusText = false} = {}) {
  app.history.splice(app.historyIndex + 1);
  app.history.push({what, tl: cloneTimeline(app.tl)});
  if (app.history.length > kMaxHistory) app.history.shift();
  app.historyIndex = app.history.length - 1;
  saveProject();  // the project (timeline, options, takes) in local storage
  renderAll();
  if (focusText) $('strip-text')?.focus();
  scheduleValidate();
}

export const canUndo = () => app.historyIndex > 0;
export const canRedo = () => app.historyIndex < app.history.length - 1;

export function undo() {
  stepHistory(-1);
}

export function redo() {
  stepHistory(1);
}

// Moves `delta` entries through the history (-1: undo, +1: redo); nothing past either end.
function stepHistory(delta) {
  const i = app.historyIndex + delta;
  if (i < 0 || i >= app.history.length) return;
  app.historyIndex = i;
  app.tl = cloneTimeline(app.history[i].tl);
  pruneSelection();
  renderAll();
  scheduleValidate();
}

// A whole new timeline (New, an example, an import), undoable as one edit.
export function replaceTimeline(tl, what) {
  app.tl = tl;
  selectStrips([]);
  commit(what);
  ui.view.zoomToFit();
}
