// Edits of the selected strips: delete, cut, copy / paste (at the playhead) / duplicate (right
// after them), split at the playhead, nudge by a frame or 0.1 s. Each is one undoable edit; one
// that would change a locked strip is refused as a whole (edits.js refuseLocked).
import {refuseLocked} from './edits.js';
import {commit} from './history.js';
import {selectedIds, selectStrips} from './selection.js';
import {app, ui} from './state.js';
import {
  activeStrips, allStrips, copyStrips, moveStrips, pasteStrips, removeStrip, splitStrip,
} from './timeline_model.js';

let clipboard = [];

export function deleteSelectedStrips() {
  const ids = selectedIds();
  if (!ids.length || refuseLocked(ids)) return;
  for (const id of ids) removeStrip(app.tl, id);
  selectStrips([]);
  commit(ids.length > 1 ? 'delete strips' : 'delete strip');
}

// Cut: copies the selected strips and removes them (one edit); refused, copying nothing, when
// one is locked.
export function cutSelectedStrips() {
  const ids = selectedIds();
  if (!ids.length || refuseLocked(ids)) return false;
  clipboard = copyStrips(app.tl, ids);
  for (const id of ids) removeStrip(app.tl, id);
  selectStrips([]);
  commit('cut');
  return true;
}

export function copySelectedStrips() {
  clipboard = copyStrips(app.tl, selectedIds());
  return clipboard.length;
}

// The copied strips at the playhead (on their tracks where there is room); they become the
// selection.
export function pasteAtPlayhead() {
  if (!clipboard.length) return;
  const added = pasteStrips(app.tl, clipboard, ui.view.playheadT);
  selectStrips(added.map((s) => s.id));
  commit('paste');
}

// Copies of the selected strips right after them.
export function duplicateSelectedStrips() {
  const clip = copyStrips(app.tl, selectedIds());
  if (!clip.length) return;
  const end = Math.max(...clip.map((c) => c.end));
  const start = Math.min(...clip.map((c) => c.start));
  const added = pasteStrips(app.tl, clip, start + (end - start));
  selectStrips(added.map((s) => s.id));
  commit('duplicate');
}

// Splits the selected strips (none selected: those under the playhead) at the playhead.
export function splitAtPlayhead() {
  const t = ui.view.playheadT;
  const ids = selectedIds().length ? selectedIds() : activeStrips(app.tl, t).map((s) => s.id);
  if (refuseLocked(ids)) return false;
  const right = ids.map((id) => splitStrip(app.tl, id, t)).filter(Boolean);
  if (!right.length) return false;
  selectStrips(right.map((s) => s.id));
  commit('split');
  return true;
}

// Moves the selected strips by dt seconds (together; they stop at a neighbour or 0 s).
export function nudgeSelectedStrips(dt) {
  const ids = selectedIds();
  if (!ids.length || refuseLocked(ids)) return;
  const from = new Map(allStrips(app.tl).map(({strip}) => [strip.id, strip.start]));
  if (moveStrips(app.tl, ids, dt, from) !== 0) commit('nudge');
}

export function selectAllStrips() {
  selectStrips(allStrips(app.tl).map(({strip}) => strip.id));
  ui.view.markSelected(app.selectedIds, app.selectedId);
}
