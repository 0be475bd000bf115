// The editor's keyboard shortcuts (none while typing in a field): Ctrl+Z / Ctrl+Shift+Z /
// Ctrl+Y undo and redo; Delete or Backspace removes the selected strips; Ctrl+C / Ctrl+X /
// Ctrl+V / Ctrl+D copy, cut, paste at the playhead, duplicate; Ctrl+A selects every strip; K splits at the
// playhead; L locks / unlocks the selected strips; Alt+←/→ nudges the selection by a frame, Alt+Shift+←/→ by 0.1 s; Space plays.
// (The plain arrows move between strips: timeline_view.js.)
import {
  copySelectedStrips, cutSelectedStrips, deleteSelectedStrips, duplicateSelectedStrips, nudgeSelectedStrips,
  pasteAtPlayhead, selectAllStrips, splitAtPlayhead,
} from './editing.js';
import {toggleSelectedLock} from './edits.js';
import {redo, undo} from './history.js';
import {togglePlaying} from './playback.js';
import {$, app} from './state.js';

export function installShortcuts() {
  document.addEventListener('keydown', (e) => {
    const typing = ['INPUT', 'TEXTAREA', 'SELECT'].includes(document.activeElement?.tagName);
    const ctrl = e.ctrlKey || e.metaKey;
    const key = e.key.toLowerCase();
    if (ctrl && key === 'z' && !typing) {
      e.preventDefault();
      if (e.shiftKey) redo();
      else undo();
    } else if (ctrl && key === 'y' && !typing) {
      e.preventDefault();
      redo();
    } else if (typing || $('import-dialog').open) {
      return;
    } else if (ctrl && key === 'c') {
      if (copySelectedStrips()) e.preventDefault();
    } else if (ctrl && key === 'x') {
      e.preventDefault();
      cutSelectedStrips();
    } else if (ctrl && key === 'v') {
      e.preventDefault();
      pasteAtPlayhead();
    } else if (ctrl && key === 'd') {
      e.preventDefault();
      duplicateSelectedStrips();
    } else if (ctrl && key === 'a') {
      e.preventDefault();
      selectAllStrips();
    } else if (e.altKey && (e.key === 'ArrowLeft' || e.key === 'ArrowRight')) {
      e.preventDefault();
      const step = e.shiftKey ? 0.1 : 1 / (app.health?.model?.fps || 20);
      nudgeSelectedStrips(e.key === 'ArrowLeft' ? -step : step);
    } else if (ctrl || e.altKey) {
      return;
    } else if (e.key === 'Delete' || e.key === 'Backspace') {
      deleteSelectedStrips();
    } else if (key === 'k') {
      splitAtPlayhead();
    } else if (key === 'l') {
      toggleSelectedLock();
    } else if (e.key === ' ') {
      e.preventDefault();
      togglePlaying();
    }
  });
}
