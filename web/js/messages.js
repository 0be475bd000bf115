// The server's messages (docs/api.md "Errors", the plan's "warnings", a job's "notes") in plain
// words: the API's places (`timeline: tracks[1].intervals[0].text:`, `timeline 0:`,
// `timeline.txt:3:`) become the strip's name ("Prompt 1 on Track 2") or go, bytes and tokens
// become characters and words; the API's field path is kept for a details line. Pure functions.
import {shortText} from './timeline_checks.js';

const kRefRe = /(?:timeline: )?tracks\[(\d+)\]\.intervals\[(\d+)\](?:\.(\w+))?/;
const kRefReAll = new RegExp(kRefRe.source, 'g');

// {track, interval, field, path} of the first API place in `msg`, or null.
export function apiPlace(msg) {
  const m = kRefRe.exec(msg);
  if (!m) return null;
  return {track: Number(m[1]), interval: Number(m[2]), field: m[3] || null,
          path: `tracks[${m[1]}].intervals[${m[2]}]${m[3] ? `.${m[3]}` : ''}`};
}

// The message without its place prefix, with places inside it named by `placeOf(track,
// interval)` (a function giving e.g. "Prompt 1 on Track 2", or null when unknown) and the
// API's units in plain words.
export function plainMessage(msg, placeOf = () => null, text = null) {
  let s = String(msg ?? '');
  s = s.replace(/^timeline\.txt:\d+:\s*/, '')
      .replace(/^(?:timeline: )?timeline \d+:\s*/, '')
      .replace(/^(?:timeline: )?tracks\[\d+\]\.intervals\[\d+\](?:\.\w+)?:\s*/, '')
      .replace(/^options\.(\w+)(?:\[\d+\])?:\s*/, (_, k) => `the ${k} option (Options) `)
      .replace(/^(?:timeline: )?(?:timeline\.)?constraints\.(waypoints|keyframes)\[(\d+)\](?:\.\w+)?:\s*/,
               (_, k, i) => `${k === 'waypoints' ? 'Waypoint' : 'Pose keyframe'} ${Number(i) + 1}: `)
      .replace(/(\d+\.\d{2,}) m\/s/g, (_, v) => `${Number(v).toFixed(1)} m/s`);
  // A warning quotes the strip's whole text first: the strip already shows it.
  if (text !== null && s.startsWith(`'${text}': `)) s = s.slice(text.length + 4);
  else s = s.replace(/^'[^']*': /, '');
  s = s.replace(kRefReAll, (all, i, j) => placeOf(Number(i), Number(j)) || 'a prompt')
      .replace(/frames \d+ to \d+, /, '')
      .replace(/no interval covers/, 'nothing plays from')
      .replace(/(^|[\s(])"([^"]{41,})"(?=[,):\s]|$)/g, (_, pre, t) => `${pre}"${shortText(t)}"`)
      .replace(/the text is (\d+) bytes long; at most (\d+) are allowed \([^)]*\)/,
               'the text is too long ($1 characters; at most $2): shorten it')
      .replace(/unknown word\(s\) (.+?) \(the model never saw them[^)]*\)/,
               (_, w) => `the model does not know ${w.includes(',') ? 'the words' : 'the word'} ` +
                         `"${w}" (it reads ${w.includes(',') ? 'each' : 'it'} as "unknown"): describe the ` +
                         'movement with common words (walk, raise the arms, turn, jump…)')
      .replace(/(\d+) word\(s\) beyond the model's (\d+)-token limit are ignored/,
               'the model reads only the first $2 words; the last $1 are ignored: shorten it');
  return s.charAt(0).toUpperCase() + s.slice(1);
}

// The words the model does not know, from a text warning ("unknown word(s) a, b (...)").
export function unknownWords(msg) {
  const m = /unknown word\(s\) (.+?) \(/.exec(String(msg));
  return m ? m[1].split(/,\s*/) : [];
}

// A job note in plain words: "body parts: timeline: tracks[1].intervals[0]: 'wave' -> right arm
// (p=0.98) (write them ...)" and "warning: ..." notes.
export function plainNote(note, placeOf = () => null) {
  const s = String(note);
  const bp = /^body parts: .*?tracks\[(\d+)\]\.intervals\[(\d+)\]: '.*' -> (.+?) \(p=([\d.]+)\)/.exec(s);
  if (bp) {
    const place = placeOf(Number(bp[1]), Number(bp[2])) || 'A prompt';
    return `${place}: body parts predicted from the text: ${bp[3]} ` +
           `(${Math.round(Number(bp[4]) * 100)} % sure; pick them in the inspector to choose)`;
  }
  const w = /^warning: (.*)$/.exec(s);
  if (w) {
    const p = apiPlace(w[1]);
    const place = p ? placeOf(p.track, p.interval) : null;
    return `${place ? `${place}: ` : ''}${plainMessage(w[1], placeOf)}`;
  }
  return plainMessage(s, placeOf);
}
