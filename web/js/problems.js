// The problems bar under the timeline (a live region): every problem of the timeline in plain
// words — the editor's and the server's errors, body-part conflicts, the model's text warnings —
// each naming its strip ("Prompt 1 on Track 2") and selecting it on a click, with the API's
// field path on a details line; or a line saying the server accepts the timeline.
import {selectStrip} from './selection.js';
import {$, app, ui} from './state.js';
import {shortText, stripPlace} from './timeline_checks.js';
import {roundTime, span} from './timeline_model.js';

let shownKey = null;

const lowerFirst = (t) => t.charAt(0).toLowerCase() + t.slice(1);

// The bar's items: [{cls, text, details, id}].
export function problemItems() {
  const v = app.validation;
  const items = [];
  const placed = (p) => ({cls: p.cls, id: p.id, details: p.details, title: p.raw,
                          text: p.id ? `${stripPlace(app.tl, p.id)}: ${lowerFirst(p.text)}` : p.text});
  for (const p of v.problems) if (p.cls === 'error') items.push(placed(p));
  for (const [id, a] of ui.view.annotations) {
    for (const c of a.conflicts) {
      if (c.other.id < id) continue;  // each pair once
      items.push({cls: 'conflict', id,
                  text: `${stripPlace(app.tl, id)} and ${stripPlace(app.tl, c.other.id)} ` +
                        `("${shortText(c.other.text)}") both drive the ${c.parts.join(', ')} from ` +
                        `${c.from} to ${c.to} s: untoggle one of them`});
    }
  }
  for (const p of v.problems) if (p.cls === 'warning') items.push(placed(p));
  return items;
}

export function renderProblems() {
  const box = $('problems');
  const v = app.validation;
  const nStrips = app.tl.tracks.reduce((n, t) => n + t.strips.length, 0);
  const items = problemItems();
  let lines;
  if (nStrips === 0) {
    lines = [{cls: 'ok', text: 'No prompts yet.'}];
  } else if (items.length === 0) {
    const s = span(app.tl);
    lines = [{cls: 'ok', text: v.pending ? 'checking…' :
                               `✓ ${nStrips} prompt(s), ${roundTime(s.end - s.start)} s: the ` +
                               'server accepts this timeline'}];
  } else {
    lines = items;
  }
  box.dataset.state = v.pending ? 'pending' : items.some((i) => i.cls === 'error') ? 'error' : 'ok';
  // Rebuilt only when it says something new: a live region re-reads what is replaced.
  const key = JSON.stringify(lines);
  if (key === shownKey) return;
  shownKey = key;
  box.replaceChildren(...lines.map((it) => {
    const li = document.createElement('li');
    li.className = it.cls;
    if (it.title) li.title = it.title;
    if (it.id) {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'problem-link';
      b.textContent = it.text;
      b.title = 'Select this prompt';
      b.addEventListener('click', () => selectStrip(it.id, {focus: true}));
      li.classList.add('link');
      li.appendChild(b);
    } else {
      li.appendChild(document.createTextNode(it.text));
    }
    if (it.details) {
      const d = document.createElement('span');
      d.className = 'problem-details';
      d.textContent = it.details;
      li.appendChild(d);
    }
    return li;
  }));
}
