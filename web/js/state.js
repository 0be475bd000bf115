// The app's shared state: the timeline being edited, its undo history, the selection, the
// server's last validation, the running job, the loaded result and the playback clock; `ui`
// holds the timeline view and the 3D viewer once main.js has made them. See docs/web.md.

export const $ = (id) => document.getElementById(id);

export const app = {
  tl: null,
  history: [],
  historyIndex: -1,
  selectedId: null,       // the primary selected strip (the inspector's)
  selectedIds: new Set(),  // all selected strips
  // problems: [{id (strip or null), cls (error, warning), text (plain), details (API path),
  // label (short, for the strip), words (unknown to the model)}]
  validation: {seq: 0, problems: [], predicted: new Map(), pending: false},
  job: null,      // {id, refs, snapshot, status}
  result: null,   // {id, offset, duration, stale}: the shown take's
  takes: [],      // [{n, id, seed, options, motion, offset, key, diagnostics, refs}] (takes.js)
  shownTake: -1,
  playback: {t: 0, playing: false, last: 0},
  health: null,
};

// The timeline view (timeline_view.js) and the 3D viewer (viewer.js), set by main.js.
export const ui = {view: null, viewer: null};
