// The inspector: the selected strip's text, start and end, body-part toggles and its problems
// (server errors, conflicts); without a selection, a short help.
import {listItem} from './dom.js';
import {deleteSelectedStrips} from './editing.js';
import {refuseLocked, setLocked} from './edits.js';
import {commit} from './history.js';
import {applyLimits} from './limits.js';
import {$, app, ui} from './state.js';
import {DEFAULT_LIMITS, shortText, utf8Bytes} from './timeline_checks.js';
import {overlapOption} from './jobs.js';
import {BODY_PARTS, effectiveOverlap, findStrip, resizeStrip, roundTime} from './timeline_model.js';
import {scheduleValidate} from './validation.js';


// Builds the inspector for the selected strip (only when the selection changed), then fills it.
export function renderInspector() {
  const box = $('inspector');
  const found = app.selectedId ? findStrip(app.tl, app.selectedId) : null;
  if (!found) {
    box.dataset.strip = '';
    box.innerHTML = `
      <h2>Prompt</h2>
      <p class="hint">Select a strip on the timeline to edit its text, times and body parts.</p>
      <ul class="hint">
        <li><b>Double-click</b> a track (or press its <b>+</b>) to add a prompt.</li>
        <li><b>Drag</b> a strip to move it, its <b>edges</b> to resize; it snaps to 0.1 s and to
          other strips' edges (hold Alt for free dragging).</li>
        <li>Prompts on different tracks may overlap: each drives the <b>body parts</b> you pick
          (none: predicted from the text).</li>
        <li><b>Ctrl+wheel</b> zooms the time axis; click the ruler to move the playhead.</li>
        <li><b>Tab</b> to the strips, then the <b>arrow keys</b> move between them and
          <b>Enter</b> edits the text.</li>
        <li><b>Generate</b> sends the timeline to the server; the motion plays above.</li>
      </ul>`;
    return;
  }
  const {strip, track} = found;
  if (box.dataset.strip !== strip.id) {
    buildStripForm(box, strip);
  }
  box.querySelector('.track-tag').textContent = `on ${track.name}`;
  renderInspectorFields();
}

// The inspector's form for `strip`, its inputs editing that strip.
function buildStripForm(box, strip) {
  box.dataset.strip = strip.id;
  box.innerHTML = `
    <h2>Prompt <span class="track-tag"></span></h2>
    <label class="field">Text
      <textarea id="strip-text" rows="2" placeholder="describe the motion, e.g. walking forward"
        title="What this prompt does, in plain English"></textarea>
      <span class="text-count" id="strip-text-count" aria-live="polite"></span></label>
    <div class="times">
      <label class="field" title="Start, seconds">Start (s)
        <input id="strip-start" type="number" step="0.1" min="0"></label>
      <label class="field" title="End, seconds">End (s)
        <input id="strip-end" type="number" step="0.1" min="0"></label>
    </div>
    <div class="field">Body parts
      <div class="parts" id="strip-parts" title="The body parts this prompt drives; none: predicted from the text"></div>
      <div class="predicted-note" id="strip-predicted"></div>
    </div>
    <div class="field transition" role="group" aria-labelledby="strip-transition-title">
      <span id="strip-transition-title">Blend in / out</span>
      <div class="transition-row">
        <output id="strip-transition" aria-labelledby="strip-transition-title"
          aria-describedby="strip-transition-note"></output>
        <button id="btn-edit-overlap" title="Open Options at the transition overlap, the blend of every prompt">Change in Options</button>
      </div>
      <p class="transition-note" id="strip-transition-note"></p>
    </div>
    <button id="strip-lock" class="lock-toggle" aria-pressed="false"
      title="Locked: Regenerate keeps this prompt's frames (L)">Lock</button>
    <p class="locked-note" id="strip-locked-note" hidden>Locked: its text, times and body parts
      are kept as they are; unlock it (L) to change them.</p>
    <ul class="strip-problems" id="strip-problems"></ul>
    <button id="btn-delete-strip" class="danger" title="Remove the selected prompts (Delete)">Delete prompt</button>`;
  applyLimits(app.health && app.health.limits, $);
  const text = $('strip-text');
  // The server's limit is in bytes of UTF-8; the box counts characters, so it also stops typing
  // past the byte limit (and the check names a longer pasted text).
  const maxBytes = app.health?.limits?.max_text_bytes ?? DEFAULT_LIMITS.max_text_bytes;
  text.maxLength = maxBytes;
  const showCount = () => {
    const n = utf8Bytes(text.value);
    $('strip-text-count').textContent = n > maxBytes * 0.8 ? `${n} / ${maxBytes}` : '';
  };
  // A locked strip's fields are read-only (its parts' toggles aria-disabled): a key that would
  // type, a paste or a toggle is refused, the status line saying why; nothing is committed.
  text.addEventListener('input', () => {
    if (strip.locked) return;
    showCount();
    strip.text = text.value.replace(/[\r\n]+/g, ' ');
    const div = document.querySelector(`.strip[data-id="${strip.id}"] .strip-text`);
    if (div) div.textContent = strip.text.trim() || '(type a prompt)';
    scheduleValidate();
  });
  text.addEventListener('change', () => {
    if (!strip.locked) commit('edit text');
  });
  text.addEventListener('keydown', (e) => {
    if (e.key === 'Enter') {
      e.preventDefault();
      text.blur();
    }
  });
  for (const [id, edge] of [['strip-start', 'start'], ['strip-end', 'end']]) {
    $(id).addEventListener('change', () => {
      if (strip.locked) return;
      const v = Number($(id).value);
      if (Number.isFinite(v)) resizeStrip(app.tl, strip.id, edge, roundTime(Math.max(0, v)));
      commit(`edit ${edge}`);
    });
  }
  const parts = $('strip-parts');
  for (const p of BODY_PARTS) {
    const b = document.createElement('button');
    b.className = 'part';
    b.dataset.part = p;
    b.textContent = p;
    b.title = `Toggle: this prompt drives the ${p}`;
    b.addEventListener('click', () => {
      if (refuseLocked([strip.id])) return;
      const has = strip.bodyparts.includes(p);
      strip.bodyparts = BODY_PARTS.filter((q) => (q === p ? !has : strip.bodyparts.includes(q)));
      commit('body parts');
    });
    parts.appendChild(b);
  }
  for (const id of ['strip-text', 'strip-start', 'strip-end']) {
    const field = $(id);
    field.addEventListener('keydown', (e) => {
      if (!strip.locked || e.ctrlKey || e.metaKey || e.altKey) return;
      const types = e.key.length === 1 || e.key === 'Backspace' || e.key === 'Delete' ||
          (field.type === 'number' && (e.key === 'ArrowUp' || e.key === 'ArrowDown'));
      if (types) {
        e.preventDefault();
        refuseLocked([strip.id]);
      }
    });
    field.addEventListener('paste', (e) => {
      if (!strip.locked) return;
      e.preventDefault();
      refuseLocked([strip.id]);
    });
  }
  $('btn-delete-strip').addEventListener('click', () => deleteSelectedStrips());
  $('strip-lock').addEventListener('click', () => setLocked([strip.id], !strip.locked));
  $('btn-edit-overlap').addEventListener('click', () => {
    $('options').open = true;
    $('opt-overlap').focus();
    $('opt-overlap').select();
  });
}

// The blend that applies to `strip`: one transition overlap for the whole timeline (the
// engine has no per-prompt blend-in / out), read-only here, set in Options.
function renderTransition(strip) {
  const o = effectiveOverlap(app.tl, overlapOption(), ui.view.fps);
  const s = `${o.seconds} s`;
  $('strip-transition').value = `${s} (${o.frames} frame${o.frames === 1 ? '' : 's'})`;
  const from = o.source === 'options' ? '' : o.source === 'timeline' ?
      ' (empty there, so the timeline\'s own "overlap" applies)' : ' (empty there, so the default applies)';
  const short = strip.end - strip.start < o.seconds - 1e-9 ?
      ` This prompt (${roundTime(strip.end - strip.start)} s) is shorter than the blend.` : '';
  $('strip-transition-note').textContent =
      `One for the whole timeline, set in Options → Transition overlap${from}: the engine ` +
      'blends every change of prompt over the same overlap, so a prompt has no blend-in or ' +
      'blend-out of its own.' + short;
}

// Fills the inspector's inputs from the selected strip (leaving the focused one as typed) and
// lists its problems.
export function renderInspectorFields() {
  const found = app.selectedId ? findStrip(app.tl, app.selectedId) : null;
  if (!found || $('inspector').dataset.strip !== found.strip.id) return;
  const {strip} = found;
  const text = $('strip-text');
  if (document.activeElement !== text) text.value = strip.text;
  for (const [id, v] of [['strip-start', strip.start], ['strip-end', strip.end]]) {
    if (document.activeElement !== $(id)) $(id).value = v;
  }
  const lock = $('strip-lock');
  lock.setAttribute('aria-pressed', strip.locked ? 'true' : 'false');
  lock.textContent = strip.locked ? '🔒 Locked: Regenerate keeps it' : '🔓 Lock (keep on Regenerate)';
  // Its name is its visible text (no aria-label that differs from it); aria-pressed the state.
  // A locked prompt's frames are the result's: its text, times and parts are not edited. They
  // stay focusable (read-only, aria-disabled), so a try says why instead of doing nothing.
  for (const id of ['strip-text', 'strip-start', 'strip-end']) $(id).readOnly = !!strip.locked;
  $('strip-locked-note').hidden = !strip.locked;
  for (const b of $('strip-parts').children) {
    b.setAttribute('aria-disabled', strip.locked ? 'true' : 'false');
    const on = strip.bodyparts.includes(b.dataset.part);
    b.classList.toggle('on', on);
    b.setAttribute('aria-pressed', on ? 'true' : 'false');
  }
  renderTransition(strip);
  const a = ui.view.annotations.get(strip.id) || {};
  $('strip-predicted').textContent = strip.bodyparts.length ? '' :
      a.predicted && a.predicted.length ? `none picked: predicted ${a.predicted.join(', ')}` :
                                          'none picked: predicted from the text';
  const ul = $('strip-problems');
  ul.replaceChildren();
  for (const p of [...(a.errors || []), ...(a.warnings || [])]) {
    const item = listItem(p.text, p.cls);
    if (p.details) {
      const d = document.createElement('span');
      d.className = 'problem-details';
      d.textContent = p.details;
      item.appendChild(d);
    }
    ul.appendChild(item);
  }
  for (const c of a.conflicts || []) {
    ul.appendChild(listItem(`Conflict: ${c.parts.join(', ')} also driven by "${shortText(c.other.text)}" ` +
                            `(track ${c.otherTrack + 1}) from ${c.from} to ${c.to} s. STMC gives the ` +
                            'part to the prompt with fewer parts (or the later one); untoggle one to ' +
                            'choose yourself.', 'conflict'));
  }
  if (a.sameTrack) {
    ul.appendChild(listItem(`Overlaps "${shortText(a.sameTrack.text)}" on the same track.`,
                            'conflict'));
  }
}
