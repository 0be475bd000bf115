// Import and export of the timeline: the reference's text format (via /api/timeline/format and
// /api/timeline/parse) and the editor's timeline JSON, from pasted text or a file.
import {api, errorList} from './api.js';
import {downloadBlob} from './dom.js';
import {replaceTimeline} from './history.js';
import {setProgress} from './jobs.js';
import {fileBase} from './takes.js';
import {plainMessage} from './messages.js';
import {$, app} from './state.js';
import {checkTimelineText} from './timeline_checks.js';
import {fromTimelineJson, toTimelineJson} from './timeline_model.js';

export async function exportText() {
  const {json} = toTimelineJson(app.tl);
  if (json.tracks.length === 0) return;
  const res = await api.formatText(json);
  if (!res.ok) {
    alert(`The timeline cannot be written as text: ${errorList(res.data)[0].message}`);
    return;
  }
  downloadBlob(`${fileBase('timeline')}.txt`, new Blob([res.text], {type: 'text/plain'}));
}

// The timeline JSON with the locks (`"locked": true` on a locked interval: the editor's key,
// read back by Import; the server's reader refuses it, so requests never carry it).
export function exportJson() {
  const {json} = toTimelineJson(app.tl, {locks: true});
  downloadBlob(`${fileBase('timeline')}.json`, new Blob([JSON.stringify(json, null, 2) + '\n'],
                                         {type: 'application/json'}));
}

// Replaces the timeline with `content` (text format or JSON; nameHint: the file's name).
// Returns false, with the reason in the dialog, when it cannot be read.
export async function importContent(content, nameHint = '') {
  const err = $('import-error');
  err.textContent = '';
  const trimmed = content.trim();
  if (!trimmed) {
    err.textContent = 'Nothing to import: paste a timeline or choose a file.';
    return false;
  }
  let json;
  if (nameHint.endsWith('.json') || trimmed.startsWith('{') || trimmed.startsWith('[')) {
    try {
      json = JSON.parse(trimmed);
    } catch (e) {
      err.textContent = `Not valid JSON: ${e.message}`;
      return false;
    }
  } else {
    // Every bad line, once, from the editor's own reading; the server (which names only the
    // first problem) reads what passes.
    const bad = checkTimelineText(content);
    const res = bad.length ? null : await api.parseText(content);
    if (bad.length || !res.ok) {
      const list = bad.length ? bad : errorList(res.data);
      err.textContent = `${list.length} line${list.length === 1 ? '' : 's'} cannot be read:\n` +
          list.map((e) => (e.line ? `Line ${e.line}: ${plainMessage(e.message)}` :
                                    plainMessage(e.message))).join('\n');
      return false;
    }
    json = res.data.timelines ? res.data : res.data.timeline;
  }
  try {
    const {tl, dropped} = fromTimelineJson(json);
    replaceTimeline(tl, 'import');
    if (dropped > 0) {
      setProgress(0, `imported the first timeline of the file (${dropped} more left out)`, 'idle');
    }
    return true;
  } catch (e) {
    err.textContent = e.message;
    return false;
  }
}
