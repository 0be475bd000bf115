// The project (docs/web.md "Projects"): Save writes the timeline, the Options and the takes as a
// .stmc.json file, Open reads one back (project_model.js checks it); the same project is kept
// in the browser's local storage across reloads (without the takes' motions when they do not
// fit).
import {downloadBlob} from './dom.js';
import {replaceTimeline, startHistory} from './history.js';
import {setProgress, timelineKey} from './jobs.js';
import {buildProject, parseProject, storeProject} from './project_model.js';
import {renderAll} from './render.js';
import {$, app} from './state.js';
import {clearResult, fileBase, renderTakes, showTake} from './takes.js';
import {toTimelineJson} from './timeline_model.js';

const kStorageKey = 'stmc-project-v1';
const kNumFields = {overlap: 'opt-overlap', guidance: 'opt-guidance', steps: 'opt-steps', seed: 'opt-seed'};
let restoring = false;

// The Options panel as the project keeps it.
export function readOptions() {
  const o = {mode: $('opt-mode').value, sampler: $('opt-sampler').value,
             seed_fixed: $('opt-seed-fixed').checked};
  for (const [k, id] of Object.entries(kNumFields)) o[k] = $(id).value === '' ? null : Number($(id).value);
  return o;
}

function writeOptions(o) {
  $('opt-mode').value = o.mode;
  $('opt-sampler').value = o.sampler;
  $('opt-seed-fixed').checked = o.seed_fixed;
  for (const [k, id] of Object.entries(kNumFields)) $(id).value = o[k] === null ? '' : String(o[k]);
}

function currentProject() {
  return buildProject(app.tl, readOptions(), app.takes || [], app.shownTake);
}

// The project into local storage after every edit, take and option change: debounced (the
// takes' motions make it a few MB of JSON), and at once when the page goes away.
let saveTimer = null;
export function saveProject() {
  if (restoring || !app.tl) return;
  clearTimeout(saveTimer);
  saveTimer = setTimeout(saveProjectNow, 250);
}
window.addEventListener('pagehide', () => saveTimer !== null && saveProjectNow());

function saveProjectNow() {
  clearTimeout(saveTimer);
  saveTimer = null;
  if (!app.tl) return;
  let r;
  try {
    r = storeProject(currentProject(), localStorage, kStorageKey);
  } catch (e) {
    return;  // no local storage (private mode): nothing is kept
  }
  const note = $('storage-note');
  note.hidden = r.full;
  note.textContent = r.full ? '' :
      `The takes' motions (${(r.chars / 1e6).toFixed(1)} MB) do not fit in the browser's ` +
      'storage: a reload brings back the timeline and the options only. Save the project to keep them.';
}

// Puts a read project (parseProject's) into the editor: the timeline (undoable as one edit),
// the Options, the takes (the shown one played when `play`).
function applyProject({tl, options, takes, shown}, {play, fresh = false, what = 'open project'}) {
  restoring = true;
  try {
    if (fresh) startHistory(tl);
    else replaceTimeline(tl, what);
    writeOptions(options);
    const key = timelineKey(app.tl);
    const refs = toTimelineJson(app.tl).refs;
    // A take of this very timeline gets its quality marks on the strips.
    app.takes = takes.map((t) => ({...t, refs: t.key === key ? refs : []}));
    if (takes.length) showTake(shown, {play});
    else clearResult();
  } finally {
    restoring = false;
  }
  saveProject();
  renderTakes();
  renderAll();  // the inspector's blend follows the Options' overlap
}

// At start: the project of the last session (or the timeline of an older editor's), else an
// empty timeline. Returns whether one was restored.
export function restoreSavedProject(fallback) {
  let text = null;
  try {
    text = localStorage.getItem(kStorageKey);
  } catch (e) { /* no storage */ }
  if (text) {
    try {
      const p = parseProject(text);
      applyProject(p, {play: false, fresh: true});
      const left = JSON.parse(text).takes_left_out;
      if (left) {
        setProgress(0, 'takes not restored', 'idle', {message: `The ${left} take${left > 1 ? 's' : ''}` +
            ' did not fit in the browser\'s storage: the timeline and the options are back, the ' +
            'motions are not (Open the saved project file to get them).'});
      }
      return true;
    } catch (e) {
      console.warn('could not restore the saved project', e);
    }
  }
  restoring = true;
  startHistory(fallback());
  restoring = false;
  saveProject();
  return false;
}

export function saveProjectFile() {
  const p = currentProject();
  downloadBlob(`${fileBase('untitled')}.stmc.json`,
               new Blob([JSON.stringify(p) + '\n'], {type: 'application/json'}));
  setProgress(1, 'project saved', 'done', {message: `Saved ${fileBase('untitled')}.stmc.json: the ` +
      `timeline, the options and ${p.takes.length} take${p.takes.length === 1 ? '' : 's'}.`});
}

// Open: a .stmc.json file's text; a bad file changes nothing and says what is wrong.
export function openProjectText(text, fileName) {
  let p;
  try {
    p = parseProject(text);
  } catch (e) {
    setProgress(0, 'cannot open the project', 'error',
                {message: `"${fileName}" cannot be opened: ${e.message}.`});
    return false;
  }
  applyProject(p, {play: true});
  setProgress(1, 'project opened', 'done', {message: `Opened "${fileName}": ${p.takes.length} ` +
      `take${p.takes.length === 1 ? '' : 's'}${p.takes.length ? ', playing ' + `Take ${p.takes[p.shown].n}` : ''}.`});
  return true;
}
