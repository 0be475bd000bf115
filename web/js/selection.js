// The selection: one or more strips (Shift- or Ctrl-click adds or removes one); the primary one
// (the last picked) is the one the inspector edits.
import {renderInspector} from './inspector.js';
import {$, app, ui} from './state.js';
import {findStrip} from './timeline_model.js';

// The selected strips' ids, the primary one last.
export function selectedIds() {
  return [...app.selectedIds];
}

// Selects strip `id` alone (null: none); toggle: adds it to the selection or takes it out;
// focus: also gives the strip the keyboard focus. Does not re-render the timeline.
// keepGroup: makes `id` (already selected) the primary one and keeps the others.
export function selectStrip(id, {focus = false, toggle = false, keepGroup = false} = {}) {
  const before = app.selectedId;
  if (keepGroup && app.selectedIds.has(id)) {
    app.selectedId = id;
  } else if (toggle && id) {
    if (app.selectedIds.has(id)) {
      app.selectedIds.delete(id);
      app.selectedId = [...app.selectedIds].pop() || null;
    } else {
      app.selectedIds.add(id);
      app.selectedId = id;
    }
  } else {
    app.selectedIds = new Set(id ? [id] : []);
    app.selectedId = id;
  }
  if (app.selectedId !== before) {
    // Blur the inspector's field so its pending edit is committed to the strip it belongs to.
    const focused = document.activeElement;
    if (focused && $('inspector').contains(focused)) focused.blur();
    renderInspector();
  }
  ui.view.markSelected(app.selectedIds, app.selectedId);
  if (focus && id) ui.view.focusStrip(id);
}

// Sets the selection to `ids` (the last one primary).
export function selectStrips(ids) {
  app.selectedIds = new Set(ids);
  app.selectedId = ids.length ? ids[ids.length - 1] : null;
}

// Drops strips that no longer exist (after an undo) from the selection.
export function pruneSelection() {
  for (const id of [...app.selectedIds]) if (!findStrip(app.tl, id)) app.selectedIds.delete(id);
  if (app.selectedId && !app.selectedIds.has(app.selectedId)) {
    app.selectedId = [...app.selectedIds].pop() || null;
  }
}
