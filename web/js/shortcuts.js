// The editor's keyboard shortcuts: Ctrl+Z / Ctrl+Shift+Z / Ctrl+Y (undo, redo), Delete or
// Backspace (remove the selected strip), Space (play / pause); none while typing in a field.
import {redo, undo} from './history.js';
import {deleteSelectedStrip} from './inspector.js';
import {togglePlaying} from './playback.js';
import {$} from './state.js';

export function installShortcuts() {
  document.addEventListener('keydown', (e) => {
    const typing = ['INPUT', 'TEXTAREA', 'SELECT'].includes(document.activeElement?.tagName);
    const ctrl = e.ctrlKey || e.metaKey;
    if (ctrl && e.key.toLowerCase() === 'z' && !typing) {
      e.preventDefault();
      if (e.shiftKey) redo();
      else undo();
    } else if (ctrl && e.key.toLowerCase() === 'y' && !typing) {
      e.preventDefault();
      redo();
    } else if (typing || $('import-dialog').open) {
      return;
    } else if (e.key === 'Delete' || e.key === 'Backspace') {
      deleteSelectedStrip();
    } else if (e.key === ' ') {
      e.preventDefault();
      togglePlaying();
    }
  });
}
