// Playback of the result: play / pause, scrubbing (the scrub bar, the ruler), the clock that
// drives the viewer, and the playhead with the prompts under it kept in step.
import {$, app, ui} from './state.js';
import {activeStrips} from './timeline_model.js';

export function setPlaying(on) {
  const pb = app.playback;
  if (on && !app.result) return;
  if (on && pb.t >= app.result.duration - 1e-6) pb.t = 0;
  pb.playing = on;
  pb.last = performance.now();
  $('btn-play').textContent = on ? '❚❚ Pause' : '▶ Play';
}

export function togglePlaying() {
  setPlaying(!app.playback.playing);
}

// t on the timeline axis (seconds): from the ruler.
export function scrubToTimelineTime(t) {
  if (app.result) {
    app.playback.t = Math.min(app.result.duration, Math.max(0, t - app.result.offset));
  } else {
    app.playback.t = t;
  }
  setPlaying(false);
  showPlaybackTime();
}

// t in seconds from the motion's first frame: from the scrub bar.
export function scrubToMotionTime(t) {
  app.playback.t = t;
  setPlaying(false);
  showPlaybackTime();
}

// The playback time on the timeline's axis (the motion starts at the timeline's first start).
function timelineTime() {
  return app.result ? app.result.offset + app.playback.t : app.playback.t;
}

// Highlights the strips under the playhead and lists them in the viewer's corner.
export function highlightActiveStrips() {
  const active = activeStrips(app.tl, timelineTime());
  ui.view.setActive(active.map((s) => s.id));
  $('active-prompts').replaceChildren(...active.map((s) => {
    const e = document.createElement('div');
    e.textContent = `▶ ${s.text}`;
    return e;
  }));
}

// Puts the viewer, the playhead, the scrub bar and the time label at the playback time.
export function showPlaybackTime() {
  const pb = app.playback;
  ui.viewer.setTime(pb.t);
  ui.view.setPlayhead(timelineTime());
  highlightActiveStrips();
  if (app.result) {
    $('scrub').value = String(pb.t);
    const f = Math.round(pb.t * ui.viewer.fps);
    $('time-label').textContent = `${pb.t.toFixed(2)} / ${app.result.duration.toFixed(2)} s · ` +
        `frame ${f + 1}/${ui.viewer.nFrames}${app.result.stale ? ' · timeline edited since' : ''}`;
  } else {
    $('time-label').textContent = `${pb.t.toFixed(2)} s`;
  }
}

// The animation frame callback: advances the clock while playing (looping or stopping at the
// end) and keeps the playhead in view.
function advancePlayback(now) {
  const pb = app.playback;
  if (pb.playing && app.result) {
    pb.t += (now - pb.last) / 1000;
    pb.last = now;
    if (pb.t > app.result.duration) {
      if ($('chk-loop').checked) {
        pb.t = 0;
      } else {
        pb.t = app.result.duration;
        setPlaying(false);
      }
    }
    showPlaybackTime();
    ui.view.scrollToPlayhead();
  }
  requestAnimationFrame(advancePlayback);
}

export function startPlaybackClock() {
  requestAnimationFrame(advancePlayback);
}
