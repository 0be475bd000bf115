// The problems bar under the timeline: the server's errors (a click selects the strip they name),
// body-part conflicts, the model's text warnings, or a line saying the timeline is accepted.
import {listItem} from './dom.js';
import {selectStrip} from './inspector.js';
import {$, app, ui} from './state.js';
import {findStrip, roundTime, span} from './timeline_model.js';

export function renderProblems() {
  const box = $('problems');
  box.replaceChildren();
  const v = app.validation;
  const nStrips = app.tl.tracks.reduce((n, t) => n + t.strips.length, 0);
  const items = [];
  for (const [id, errs] of v.errorsById) {
    const f = findStrip(app.tl, id);
    for (const e of errs) items.push({cls: 'error', text: `"${f ? f.strip.text : '?'}": ${e}`, id});
  }
  for (const e of v.global) items.push({cls: 'error', text: e});
  for (const [id, list] of ui.view.annotations) {
    if (list.conflicts.length) {
      const f = findStrip(app.tl, id);
      items.push({cls: 'conflict', id,
                  text: `"${f.strip.text}": ${list.conflicts[0].parts.join(', ')} conflict with ` +
                        `"${list.conflicts[0].other.text}"`});
    }
  }
  for (const w of v.warnings) items.push({cls: 'warning', text: w});
  if (nStrips === 0) {
    box.appendChild(listItem('No prompts yet.', 'ok'));
  } else if (items.length === 0) {
    const s = span(app.tl);
    box.appendChild(listItem(v.pending ? 'checking…' :
                             `✓ ${nStrips} prompt(s), ${roundTime(s.end - s.start)} s: the server ` +
                             'accepts this timeline', 'ok'));
  }
  for (const it of items) {
    const e = listItem(it.text, it.cls);
    if (it.id) {
      e.classList.add('link');
      e.title = 'Select this strip';
      e.addEventListener('click', () => selectStrip(it.id));
    }
    box.appendChild(e);
  }
  box.dataset.state = v.pending ? 'pending' : items.some((i) => i.cls === 'error') ? 'error' : 'ok';
}
