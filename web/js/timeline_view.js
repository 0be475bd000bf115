// The timeline editor's DOM: a time ruler, one row per track (header + lane of strips), a
// playhead. Strips are dragged to move (also to another track), their edges dragged to resize,
// snapping to a grid (0.1 s, frames or seconds) and to other strips' edges; Ctrl+wheel zooms the
// time axis. Shift- or Ctrl-click adds a strip to the selection; dragging one of several
// selected strips moves them together.
// The view owns no timeline state: it edits the model through timeline_model.js and tells the
// app (onEdit) when an edit is committed. Strips are keyboard-focusable (one tab stop, the
// selected strip: a roving tabindex); the arrow keys move the selection between strips.
import {
  BODY_PART_SHORT, addStripAt, allStrips, findStrip, moveStrip, moveStrips, resizeStrip, snapTime,
  isTrackSent, span,
} from './timeline_model.js';

export const HEAD_W = 240;  // px, track header column (the name and six buttons)
const kPad = 14;            // px between a lane's left border and t = 0
const kSnapPx = 8;          // snapping distance to another edge, in pixels
const kDragPx = 3;          // movement before a press becomes a drag

export class TimelineView {
  // root: the scrolling element; hooks: {timeline(), onEdit(what), onSelect(id), onScrub(t),
  // onRemoveTrack(track), onRenameTrack(track, name), onDragging(), onDropRefused(track, t),
  // onActivate(id) (Enter on a strip), onToggleLock(id), onLockedEdit(ids) (a drag of a locked
  // strip, refused), onRemoveKeyframe(id), onRemoveWaypoint(id)}
  constructor(root, hooks) {
    this.root = root;
    this.hooks = hooks;
    this.pps = 70;  // pixels per second
    this.selectedId = null;        // the primary selected strip
    this.selectedIds = new Set();  // every selected strip
    this.playheadT = 0;
    this.annotations = new Map();  // strip id -> {errors, conflicts, predicted, sameTrack}
    this.activeIds = new Set();
    this.snapGrid = 0.1;  // seconds; null: no snapping
    this.fps = 20;
    this.drag = null;
    this.snapLineT = null;
    window.addEventListener('pointermove', (e) => this.onPointerMove(e));
    window.addEventListener('pointerup', (e) => this.onPointerUp(e));
    root.addEventListener('wheel', (e) => this.onWheel(e), {passive: false});
    root.addEventListener('scroll', () => this.placePlayhead());
  }

  x(t) {
    return kPad + t * this.pps;
  }

  tAt(clientX, lane) {
    const r = lane.getBoundingClientRect();
    return (clientX - r.left - kPad) / this.pps;
  }

  setZoom(pps, anchorClientX = null) {
    const old = this.pps;
    pps = Math.min(400, Math.max(8, pps));
    if (pps === old) return;
    const rootRect = this.root.getBoundingClientRect();
    const ax = anchorClientX === null ? rootRect.left + HEAD_W : anchorClientX;
    const tAnchor = (this.root.scrollLeft + ax - rootRect.left - HEAD_W - kPad) / old;
    this.pps = pps;
    this.render();
    this.root.scrollLeft = Math.max(0, tAnchor * pps + kPad + HEAD_W - (ax - rootRect.left));
  }

  zoomBy(f) {
    this.setZoom(this.pps * f);
  }

  zoomToFit() {
    const {end} = span(this.hooks.timeline());
    const w = this.root.clientWidth - HEAD_W - 2 * kPad - 20;
    this.setZoom(end > 0 ? w / (end * 1.05) : 70);
    this.root.scrollLeft = 0;
  }

  onWheel(e) {
    if (!(e.ctrlKey || e.metaKey)) return;
    e.preventDefault();
    this.setZoom(this.pps * Math.exp(-e.deltaY * 0.002), e.clientX);
  }

  // Seconds between two labelled ruler ticks at the current zoom.
  tickStep() {
    for (const s of [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 30, 60]) if (s * this.pps >= 60) return s;
    return 120;
  }

  render() {
    const tl = this.hooks.timeline();
    // A re-render replaces the strips: the focused one gets the focus back.
    const focusedId = this.root.contains(document.activeElement) ?
        document.activeElement.dataset?.id || null : null;
    const sp = span(tl);
    const visible = (this.root.clientWidth - HEAD_W - kPad) / this.pps;
    const len = Math.max(sp.end + 10, visible, 12);
    const laneW = Math.ceil(this.x(len));
    const inner = document.createElement('div');
    inner.className = 'tl-inner';
    inner.style.width = `${HEAD_W + laneW}px`;

    // Ruler.
    const rulerRow = el('div', 'tl-row tl-ruler-row');
    const corner = el('div', 'tl-head tl-corner');
    corner.textContent = 'seconds';
    corner.title = 'Click or drag on the ruler to move the playhead';
    const ruler = el('div', 'tl-ruler');
    ruler.style.width = `${laneW}px`;
    ruler.title = 'Click or drag to move the playhead';
    const step = this.tickStep();
    const minor = step / 5;
    for (let i = 0; i * minor <= len; i++) {
      const t = i * minor;
      const major = i % 5 === 0;
      const tick = el('div', major ? 'tl-tick major' : 'tl-tick');
      tick.style.left = `${this.x(t)}px`;
      if (major) tick.textContent = formatTick(t, step);
      ruler.appendChild(tick);
    }
    // The last result's seams (diagnostics): a mark at each, red where the seam is rough.
    for (const sm of this.seams || []) {
      const m = el('div', sm.weak ? 'tl-seam weak' : 'tl-seam');
      m.style.left = `${this.x(sm.t)}px`;
      m.title = `seam at ${sm.t.toFixed(2)} s: peak jerk ${Math.round(sm.jerk)} m/s³` +
          (this.weakJerk ? ` (rough above ${this.weakJerk})` : '') +
          (Number.isFinite(sm.trans) ? `, transition ${sm.trans.toFixed(2)} cm` : '');
      ruler.appendChild(m);
    }
    // Root waypoints (timeline-level): a marker on the ruler each; a click removes it.
    (tl.waypoints || []).forEach((w, i) => {
      const m = this.markerButton('tl-waypoint', w.time,
          `Remove waypoint ${i + 1} at ${w.time} s (x ${w.x} m, y ${w.y} m)`,
          () => this.hooks.onRemoveWaypoint?.(w.id));
      m.textContent = String(i + 1);
      ruler.appendChild(m);
    });
    ruler.addEventListener('pointerdown', (e) => {
      if (e.target.closest('.tl-marker')) return;
      this.drag = {mode: 'scrub', lane: ruler};
      this.hooks.onScrub(Math.max(0, this.tAt(e.clientX, ruler)));
      e.preventDefault();
    });
    rulerRow.append(corner, ruler);
    inner.appendChild(rulerRow);

    // Tracks.
    this.laneByTrack = new Map();
    tl.tracks.forEach((track, ti) => {
      const row = el('div', 'tl-row tl-track');
      row.dataset.track = track.id;
      const head = el('div', 'tl-head');
      const name = document.createElement('input');
      name.className = 'tl-track-name';
      name.value = track.name;
      name.title = 'Track name (kept in the JSON export)';
      name.setAttribute('aria-label', `Name of track ${ti + 1}`);
      name.addEventListener('change', () => this.hooks.onRenameTrack(track, name.value));
      const add = el('button', 'tl-btn tl-add-strip');
      add.textContent = '+';
      add.title = 'Add a prompt to this track (after its last strip)';
      add.setAttribute('aria-label', `Add a prompt to ${track.name}`);
      add.addEventListener('click', () => {
        const last = track.strips.reduce((m, s) => Math.max(m, s.end), 0);
        const s = addStripAt(tl, track, last);
        if (s) this.commitNew(s);
      });
      const del = el('button', 'tl-btn tl-del-track');
      del.textContent = '×';
      del.title = 'Remove this track and its strips';
      del.setAttribute('aria-label', `Remove ${track.name}`);
      del.addEventListener('click', () => this.hooks.onRemoveTrack(track));
      // Mute / solo (what goes to the server) and the track's place (up / down), undoable.
      const toggle = (cls, label, key, title) => {
        const b = el('button', `tl-btn ${cls}`);
        b.textContent = label;
        b.title = title;
        b.setAttribute('aria-label', `${key === 'muted' ? 'Mute' : 'Solo'} ${track.name}`);
        b.setAttribute('aria-pressed', String(!!track[key]));
        b.addEventListener('click', () => this.hooks.onToggleTrack?.(track, key));
        return b;
      };
      const mute = toggle('tl-mute', 'M', 'muted', 'Mute: leave this track out of Generate');
      const solo = toggle('tl-solo', 'S', 'solo', 'Solo: send only the soloed tracks');
      const move = (cls, label, dir, what) => {
        const b = el('button', `tl-btn ${cls}`);
        b.textContent = label;
        b.title = `Move this track ${what}`;
        b.setAttribute('aria-label', `Move ${track.name} ${what}`);
        b.disabled = ti + dir < 0 || ti + dir >= tl.tracks.length;
        b.addEventListener('click', () => this.hooks.onMoveTrack?.(track, dir, cls));
        return b;
      };
      const up = move('tl-move-up', '↑', -1, 'up');
      const down = move('tl-move-down', '↓', 1, 'down');
      head.append(name, mute, solo, up, down, add, del);
      const sent = isTrackSent(tl, track);
      let note = null;
      if (!sent) {
        row.classList.add('not-sent');
        note = el('span', 'tl-not-sent');
        note.textContent = track.muted ? 'muted: not sent' : 'not soloed: not sent';
        head.title = `${track.name} is left out of the timeline sent to the server`;
      }
      const lane = el('div', 'tl-lane');
      lane.style.width = `${laneW}px`;
      lane.title = 'Double-click to add a prompt here';
      lane.setAttribute('role', 'listbox');
      lane.setAttribute('aria-label', `${track.name}: prompts` +
                        (sent ? '' : track.muted ? ' (muted: not sent)' : ' (not soloed: not sent)'));
      if (note) lane.appendChild(note);
      lane.setAttribute('aria-orientation', 'horizontal');
      lane.addEventListener('dblclick', (e) => {
        if (e.target !== lane) return;
        const t = snapTime(Math.max(0, this.tAt(e.clientX, lane)), [], 0, this.snapGrid || 0.001).t;
        const s = addStripAt(tl, track, t);
        if (s) this.commitNew(s);
      });
      lane.addEventListener('pointerdown', (e) => {
        if (e.target === lane) this.hooks.onSelect(null);
      });
      for (const s of track.strips) lane.appendChild(this.stripElement(s, track, lane));
      // Pose keyframes: a diamond on the track they were pinned from (else the first); a click
      // removes it.
      for (const k of tl.keyframes || []) {
        const on = tl.tracks.some((t) => t.id === k.trackId) ? k.trackId : tl.tracks[0].id;
        if (on !== track.id) continue;
        lane.appendChild(this.markerButton('tl-keyframe', k.time,
            `Remove the pose keyframe at ${k.time} s (${k.bodyparts.join(', ') || 'whole body'})`,
            () => this.hooks.onRemoveKeyframe?.(k.id)));
      }
      // A strip's message sits under it, inside its own row (a taller one).
      if (lane.querySelector('.strip-msg')) row.classList.add('has-msg');
      this.laneByTrack.set(track.id, lane);
      row.append(head, lane);
      inner.appendChild(row);
    });

    if (sp.end === 0) {
      const hint = el('div', 'tl-empty');
      hint.innerHTML = 'The timeline is empty. <b>Double-click a track</b> to add a prompt, ' +
          'press <b>+</b> on a track, pick an <b>Example</b> above, or <b>Import</b> a ' +
          'timeline text file.';
      inner.appendChild(hint);
    }

    this.playhead = el('div', 'tl-playhead');
    this.playhead.title = 'Playhead';
    inner.appendChild(this.playhead);
    this.snapLine = el('div', 'tl-snapline');
    inner.appendChild(this.snapLine);
    const scroll = this.root.scrollLeft;
    this.root.replaceChildren(inner);
    this.root.scrollLeft = scroll;
    this.placePlayhead();
    this.placeSnapLine();
    this.updateTabStop();
    if (focusedId) this.focusStrip(focusedId, {scroll: false});
  }

  // Marks the strips `ids` selected, `primary` the inspector's, without re-rendering.
  markSelected(ids, primary) {
    this.selectedIds = new Set(ids);
    this.selectedId = primary;
    for (const div of this.root.querySelectorAll('.strip')) {
      const on = this.selectedIds.has(div.dataset.id);
      div.classList.toggle('selected', on);
      div.setAttribute('aria-selected', on ? 'true' : 'false');
    }
    this.updateTabStop();
  }

  // One tab stop among the strips: the selected one, else the first.
  updateTabStop() {
    const divs = [...this.root.querySelectorAll('.strip')];
    const stop = divs.find((d) => d.dataset.id === this.selectedId) || divs[0];
    for (const d of divs) d.tabIndex = d === stop ? 0 : -1;
  }

  // scroll: bring the strip into view (keyboard navigation), not while it is dragged.
  focusStrip(id, {scroll = true} = {}) {
    const div = this.root.querySelector(`.strip[data-id="${id}"]`);
    if (div) div.focus({preventScroll: !scroll});
  }

  // The strip an arrow key goes to from strip `id`: the next / previous on its track
  // (Right / Left), the one nearest in time on the track below / above (Down / Up).
  neighbour(id, key) {
    const tl = this.hooks.timeline();
    const ti = tl.tracks.findIndex((t) => t.strips.some((s) => s.id === id));
    if (ti < 0) return null;
    const cur = tl.tracks[ti].strips.find((s) => s.id === id);
    if (key === 'ArrowLeft' || key === 'ArrowRight') {
      const sorted = [...tl.tracks[ti].strips].sort((a, b) => a.start - b.start);
      const k = sorted.indexOf(cur) + (key === 'ArrowRight' ? 1 : -1);
      return sorted[k] ? sorted[k].id : null;
    }
    const mid = (cur.start + cur.end) / 2;
    const dir = key === 'ArrowDown' ? 1 : -1;
    for (let t = ti + dir; t >= 0 && t < tl.tracks.length; t += dir) {
      const strips = tl.tracks[t].strips;
      if (!strips.length) continue;
      const dist = (s) => (mid >= s.start && mid <= s.end ? 0 : Math.min(Math.abs(s.start - mid),
                                                                        Math.abs(s.end - mid)));
      return strips.reduce((best, s) => (dist(s) < dist(best) ? s : best)).id;
    }
    return null;
  }

  onStripKey(e, id) {
    if (e.key.startsWith('Arrow') && !e.ctrlKey && !e.metaKey && !e.altKey && !e.shiftKey) {
      e.preventDefault();
      const to = this.neighbour(id, e.key);
      if (to) {
        this.hooks.onSelect(to);
        this.focusStrip(to);
      }
    } else if (e.key === 'Enter') {
      e.preventDefault();
      this.hooks.onActivate?.(id);
    }
  }

  // A small button at time t (a keyframe or waypoint marker); `label` names what a click does.
  markerButton(cls, t, label, onClick) {
    const b = el('button', `tl-marker ${cls}`);
    b.style.left = `${this.x(t)}px`;
    b.title = label;
    b.setAttribute('aria-label', label);
    b.addEventListener('pointerdown', (e) => e.stopPropagation());
    b.addEventListener('click', (e) => {
      e.stopPropagation();
      onClick();
    });
    return b;
  }

  stripElement(s, track, lane) {
    const a = this.annotations.get(s.id) || {};
    const div = el('div', 'strip');
    div.dataset.id = s.id;
    div.setAttribute('role', 'option');
    div.setAttribute('aria-selected', this.selectedIds.has(s.id) ? 'true' : 'false');
    div.tabIndex = -1;
    div.style.left = `${this.x(s.start)}px`;
    div.style.width = `${Math.max(4, (s.end - s.start) * this.pps)}px`;
    if (this.selectedIds.has(s.id)) div.classList.add('selected');
    if (this.activeIds.has(s.id)) div.classList.add('active');
    if (a.errors && a.errors.length) div.classList.add('has-error');
    if ((a.conflicts && a.conflicts.length) || a.sameTrack) div.classList.add('has-conflict');
    if (!s.text.trim()) div.classList.add('no-text');
    if (a.quality && a.quality.weak) div.classList.add('weak-prompt');
    if (s.locked) div.classList.add('locked');

    const body = el('div', 'strip-body');
    const text = el('div', 'strip-text');
    text.textContent = s.text.trim() || '(type a prompt)';
    const parts = el('div', 'strip-parts');
    if (s.bodyparts.length) {
      parts.textContent = s.bodyparts.map((p) => BODY_PART_SHORT[p]).join(' · ');
    } else if (a.predicted && a.predicted.length) {
      parts.textContent = `auto: ${a.predicted.map((p) => BODY_PART_SHORT[p]).join(' · ')}`;
      parts.classList.add('predicted');
    } else {
      parts.textContent = 'auto body parts';
      parts.classList.add('predicted');
    }
    // The lock: a locked strip's frames are kept by Regenerate (and it is not dragged). A
    // pointer's shortcut only, hidden from screen readers (a control inside the strip's option
    // is a nested control): the strip's name says "locked", and L or the inspector's Lock
    // button toggle it from the keyboard.
    const lock = el('span', 'strip-lock');
    lock.textContent = s.locked ? '🔒' : '🔓';
    lock.setAttribute('aria-hidden', 'true');
    lock.dataset.locked = s.locked ? 'true' : 'false';
    const lockName = `${s.locked ? 'Unlock' : 'Lock'} "${s.text.trim() || 'prompt without text'}"`;
    lock.title = `${lockName} (L): a locked prompt's frames are kept by Regenerate`;
    lock.addEventListener('pointerdown', (e) => e.stopPropagation());
    lock.addEventListener('click', (e) => {
      e.stopPropagation();
      this.hooks.onToggleLock?.(s.id);
    });
    body.append(text, ' ', parts);  // the space: words apart for a screen reader's visible text
    const hl = el('div', 'strip-handle left');
    hl.title = 'Drag to change the start';
    const hr = el('div', 'strip-handle right');
    hr.title = 'Drag to change the end';
    div.append(hl, lock, body, hr);

    const msgs = [];
    for (const e of a.errors || []) msgs.push(e.label || e.text);
    for (const w of a.warnings || []) msgs.push(w.label || w.text);
    for (const c of a.conflicts || []) {
      msgs.push(`${c.parts.join(', ')} also driven by "${c.other.text || '(no text)'}" ` +
                `(track ${c.otherTrack + 1}) from ${c.from} to ${c.to} s` +
                `${c.predicted ? ' (predicted parts)' : ''}`);
    }
    if (a.sameTrack) msgs.push(`overlaps "${a.sameTrack.text}" on the same track`);
    const q = a.quality;
    const scored = q && Number.isFinite(q.percentile);
    if (scored && q.weak) {
      msgs.push(`weak: the evaluator scores it at percentile ${Math.round(q.percentile)} of ` +
                `${q.reference_clips} ground-truth clips of similar texts`);
    }
    if (msgs.length) {
      const kind = a.errors && a.errors.length ? ' error' :
          a.warnings && a.warnings.length ? ' warning' : '';
      const badge = el('div', `strip-msg${kind}`);
      badge.textContent = msgs[0] + (msgs.length > 1 ? ` (+${msgs.length - 1})` : '');
      div.append(' ', badge);
    }
    div.title = [`${s.text || '(no text)'}`, `${s.start} – ${s.end} s`,
                 `body parts: ${s.bodyparts.join(', ') || 'predicted from the text'}`,
                 ...msgs,
                 ...(scored && !q.weak ? [`evaluator score: percentile ${Math.round(q.percentile)}`] : []),
                 'Drag to move, drag the edges to resize, Delete to remove']
        .join('\n');
    // The name starts with the strip's visible text (its prompt, parts and label, in that
    // order), as a speech user says what they see.
    const badgeText = div.querySelector('.strip-msg')?.textContent;
    div.setAttribute('aria-label', [text.textContent, parts.textContent, badgeText].filter(Boolean)
                                       .join(', ') +
                                   `; ${s.start} to ${s.end} s${s.locked ? ', locked' : ''}` +
                                   `${msgs.length > 1 ? `; ${msgs.slice(1).join('; ')}` : ''}`);
    div.addEventListener('keydown', (e) => this.onStripKey(e, s.id));

    div.addEventListener('pointerdown', (e) => {
      if (e.button !== 0) return;
      e.preventDefault();
      e.stopPropagation();
      const mode = e.target === hl ? 'start' : e.target === hr ? 'end' : 'move';
      // The press is cancelled (to drag), so the focus would stay where it was, e.g. in the
      // text box, where Ctrl+Z and Delete would edit the text: it goes to the strip.
      const focused = document.activeElement;
      if (focused && focused !== document.body && !this.root.contains(focused)) focused.blur();
      const toggle = e.shiftKey || e.ctrlKey || e.metaKey;
      // A press on one of several selected strips keeps them (to drag them together); a click
      // without a drag then selects it alone.
      const inGroup = !toggle && this.selectedIds.size > 1 && this.selectedIds.has(s.id);
      if (!inGroup) this.hooks.onSelect(s.id, {toggle});
      else this.hooks.onSelect(s.id, {toggle: false, keepGroup: true});
      this.focusStrip(s.id, {scroll: false});
      const group = mode === 'move' && this.selectedIds.size > 1 && this.selectedIds.has(s.id) ?
          [...this.selectedIds] : null;
      if (toggle && !this.selectedIds.has(s.id)) return;  // taken out of the selection
      // A locked strip (or a group with one) stays where it is: selected, not dragged; a drag
      // (past kDragPx) is refused as a whole, once, with the reason (onLockedEdit).
      const ids = group || [s.id];
      const locked = ids.some((id) => findStrip(this.hooks.timeline(), id)?.strip.locked);
      this.drag = {mode, id: s.id, locked, ids, x0: e.clientX, y0: e.clientY, start0: s.start, end0: s.end,
                   moved: false, lane, track0: track, refused: null, group, inGroup,
                   from: new Map(allStrips(this.hooks.timeline())
                       .map(({strip}) => [strip.id, strip.start]))};
    });
    return div;
  }

  commitNew(strip) {
    this.hooks.onSelect(strip.id);
    this.hooks.onEdit('add strip', {focusText: true});
  }

  trackUnder(clientY) {
    const tl = this.hooks.timeline();
    for (const track of tl.tracks) {
      const lane = this.laneByTrack.get(track.id);
      if (!lane) continue;
      const r = lane.getBoundingClientRect();
      if (clientY >= r.top && clientY < r.bottom) return track;
    }
    return null;
  }

  onPointerMove(e) {
    const d = this.drag;
    if (!d) return;
    if (d.mode === 'scrub') {
      this.hooks.onScrub(Math.max(0, this.tAt(e.clientX, d.lane)));
      return;
    }
    if (!d.moved && Math.hypot(e.clientX - d.x0, e.clientY - d.y0) < kDragPx) return;
    if (d.locked) {
      if (!d.moved) this.hooks.onLockedEdit?.(d.ids);
      d.moved = true;
      return;
    }
    d.moved = true;
    const tl = this.hooks.timeline();
    const found = findStrip(tl, d.id);
    if (!found) return;
    const dt = (e.clientX - d.x0) / this.pps;
    const useSnap = this.snapGrid !== null && !e.altKey;
    const thr = useSnap ? kSnapPx / this.pps : 0;
    // The edges of the strips that stay, 0 and the playhead: what a dragged edge snaps to.
    const moving = new Set(d.group || [d.id]);
    const edges = !useSnap ? [] : [0, this.playheadT, ...allStrips(tl)
        .filter(({strip}) => !moving.has(strip.id)).flatMap(({strip}) => [strip.start, strip.end])];
    const grid = useSnap ? this.snapGrid : 0.001;
    this.snapLineT = null;
    if (d.mode === 'move') {
      const dur = d.end0 - d.start0;
      const a = snapTime(Math.max(0, d.start0 + dt), edges, thr, grid);
      const b = snapTime(d.start0 + dt + dur, edges, thr, grid);
      let start = a.t;
      // The end snaps to an edge only when it is closer to one than the start is.
      if (b.edge !== null && (a.edge === null ||
          Math.abs(b.edge - (d.start0 + dt + dur)) < Math.abs(a.edge - (d.start0 + dt)))) {
        start = b.t - dur;
        this.snapLineT = b.t;
      } else if (a.edge !== null) {
        this.snapLineT = a.t;
      }
      if (d.group) {
        // Several strips: together, in time only, each on its track.
        moveStrips(tl, d.group, Math.max(0, start) - d.start0, d.from);
        this.render();
        this.hooks.onDragging?.();
        return;
      }
      const to = this.trackUnder(e.clientY) || found.track;
      // Onto a track with no room there: refused (the strip stays on its track meanwhile, the
      // lane is marked and the drop puts it back where it was).
      d.refused = null;
      if (!moveStrip(tl, d.id, to, Math.max(0, start)) && to !== found.track) {
        d.refused = {track: to, t: Math.max(0, start)};
        moveStrip(tl, d.id, found.track, Math.max(0, start));
      }
    } else {
      const t0 = d.mode === 'start' ? d.start0 : d.end0;
      const r = snapTime(Math.max(0, t0 + dt), edges, thr, grid);
      if (r.edge !== null) this.snapLineT = r.t;
      resizeStrip(tl, d.id, d.mode, r.t);
    }
    this.render();
    if (d.refused) this.laneByTrack.get(d.refused.track.id)?.classList.add('drop-refused');
    this.hooks.onDragging?.();
  }

  onPointerUp() {
    const d = this.drag;
    this.drag = null;
    if (!d) return;
    if (d.locked) {
      if (!d.moved && d.inGroup) this.hooks.onSelect(d.id);
      return;
    }
    if (d.mode !== 'scrub' && d.moved) {
      this.snapLineT = null;
      if (d.refused) {
        const tl = this.hooks.timeline();
        moveStrip(tl, d.id, d.track0, d.start0);
        this.render();
        this.hooks.onDropRefused?.(d.refused.track, d.refused.t);
        return;
      }
      this.hooks.onEdit(d.group ? 'move strips' : d.mode === 'move' ? 'move strip' : 'resize strip');
    } else if (d.mode !== 'scrub' && d.inGroup) {
      this.hooks.onSelect(d.id);
    }
  }

  setPlayhead(t) {
    this.playheadT = t;
    this.placePlayhead();
  }

  placePlayhead() {
    if (!this.playhead) return;
    const x = HEAD_W + this.x(this.playheadT);
    this.playhead.style.left = `${x}px`;
    // Scrolled behind the track-name column: not drawn over the names.
    this.playhead.style.display = x < this.root.scrollLeft + HEAD_W ? 'none' : 'block';
  }

  placeSnapLine() {
    if (!this.snapLine) return;
    this.snapLine.style.display = this.snapLineT === null ? 'none' : 'block';
    if (this.snapLineT !== null) this.snapLine.style.left = `${HEAD_W + this.x(this.snapLineT)}px`;
  }

  // Marks the strips playing at the playhead without re-rendering.
  setActive(ids) {
    this.activeIds = new Set(ids);
    for (const div of this.root.querySelectorAll('.strip')) {
      div.classList.toggle('active', this.activeIds.has(div.dataset.id));
    }
  }

  // Keeps the playhead in view while playing.
  scrollToPlayhead() {
    const x = HEAD_W + this.x(this.playheadT);
    const left = this.root.scrollLeft + HEAD_W;
    const right = this.root.scrollLeft + this.root.clientWidth;
    if (x < left || x > right - 20) this.root.scrollLeft = Math.max(0, x - HEAD_W - 40);
  }
}

function el(tag, cls) {
  const e = document.createElement(tag);
  e.className = cls;
  return e;
}

function formatTick(t, step) {
  const digits = step < 1 ? 1 : 0;
  return `${t.toFixed(digits)}`;
}
