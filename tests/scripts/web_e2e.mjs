// End-to-end test of the web app against a running `stmc serve` (started by web_e2e.sh):
// playwright-core drives Debian's chromium headless. The timeline is built with clicks, drags
// and typing only (no JSON injected); the app's state is only read, to check what the UI did.
//   node web_e2e.mjs --url http://127.0.0.1:PORT --out DIR [--shots DIR] [--chromium PATH]
//                    [--steps N] [--stmc BIN --model FILE --web DIR]
// With --stmc, --model and --web it starts a second server (a restarted one: none of the
// first one's jobs) for the saved takes' downloads.
// Exit 0 = passed, 1 = a check failed (the message and a screenshot in DIR say which).
import {spawn} from 'node:child_process';
import {createRequire} from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import {fileURLToPath} from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const require = createRequire(path.join(here, '../../web/package.json'));
const {chromium} = require('playwright-core');

const args = {chromium: '/usr/bin/chromium', steps: '10'};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
if (!args.url || !args.out) {
  console.error('usage: node web_e2e.mjs --url URL --out DIR [--shots DIR]');
  process.exit(2);
}
fs.mkdirSync(args.out, {recursive: true});

// STMC_E2E_KEEP_GOING=1: report a failed check and go on (to see every check that fails
// against an older web app); the run still fails.
const keepGoing = process.env.STMC_E2E_KEEP_GOING === '1';
let checks = 0;
let failed = 0;
function check(cond, what) {
  if (!cond) {
    if (!keepGoing) throw new Error(`check failed: ${what}`);
    failed++;
    console.log(`  FAILED  ${what}`);
    return;
  }
  checks++;
  console.log(`  ok  ${what}`);
}

// A group of steps and checks; with STMC_E2E_KEEP_GOING=1 an error in it (a click that finds
// nothing in an older app) counts as a failed check and the test goes on with the next group.
async function section(what, fn) {
  if (!keepGoing) return fn();
  try {
    await fn();
  } catch (e) {
    failed++;
    console.log(`  FAILED  ${what}: ${e.message.split('\n')[0]}`);
  }
}

async function waitForServer(url, seconds) {
  const t0 = Date.now();
  for (;;) {
    try {
      const r = await fetch(`${url}/api/health`);
      if (r.ok) return r.json();
    } catch (e) { /* not up yet */ }
    if (Date.now() - t0 > seconds * 1000) throw new Error(`no /api/health from ${url}`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

// Pixels of the viewer's WebGL canvas that are coloured like the skeleton (left side blue, right
// side red): the grid and the background are grey, so a blank or grid-only view gives ~0.
async function skeletonPixels(page) {
  return page.evaluate(() => {
    const src = document.getElementById('viewer-canvas');
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let blue = 0;
    let red = 0;
    let sig = 0;
    for (let i = 0; i < d.length; i += 4) {
      const [r, gg, b] = [d[i], d[i + 1], d[i + 2]];
      if (b > r + 60 && b > gg + 20) blue++;
      if (r > b + 60 && r > gg + 40) red++;
      if (b > r + 60 || r > b + 60) sig = (sig * 31 + i) % 1000000007;
    }
    return {blue, red, sig, w: c.width, h: c.height};
  });
}

async function drag(page, x0, y0, x1, y1) {
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  await page.mouse.move((x0 + x1) / 2, (y0 + y1) / 2, {steps: 4});
  await page.mouse.move(x1, y1, {steps: 4});
  await page.mouse.up();
}

// The editor's timeline as the server will get it (read, never written).
const readTimeline = (page) => page.evaluate(() => window.stmc.timelineJson());

// An accessibility audit with axe-core (web/node_modules/axe-core, a devDependency): injected
// into the page and run on the whole document in its present state. No rule is disabled; a
// violation of impact "serious" or "critical" fails the check, each printed with its id,
// impact and target nodes (the "moderate" and "minor" ones are printed only).
const axePath = path.join(here, '../../web/node_modules/axe-core/axe.min.js');
async function axeAudit(page, what) {
  if (!(await page.evaluate(() => !!window.axe))) await page.addScriptTag({path: axePath});
  const violations = await page.evaluate(async () => {
    const r = await window.axe.run(document, {resultTypes: ['violations']});
    return r.violations.map((v) => ({id: v.id, impact: v.impact, help: v.help,
                                     targets: v.nodes.map((n) => n.target.join(' '))}));
  });
  for (const v of violations) {
    console.log(`    axe ${v.impact} ${v.id} (${v.help}): ${v.targets.join(', ')}`);
  }
  const bad = violations.filter((v) => v.impact === 'serious' || v.impact === 'critical');
  check(bad.length === 0, `axe: no serious or critical violations ${what}` +
        (bad.length ? ` (${bad.map((v) => `${v.impact} ${v.id} on ${v.targets.join(', ')}`).join('; ')})` : ''));
}

async function main() {
  const health = await waitForServer(args.url, 60);
  check(health.status === 'ok' && health.model, `server up with a model (${health.model?.path})`);

  const browser = await chromium.launch({
    executablePath: args.chromium,
    headless: true,
    // Software WebGL (SwiftShader): the test machine has no GPU.
    args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-sandbox'],
  });
  const context = await browser.newContext({viewport: {width: 1400, height: 860},
                                            acceptDownloads: true});
  const page = await context.newPage();
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(e.message));
  // Nothing may be logged as an error, the browser's "Failed to load resource: ... 422" of a
  // validation answer included: ordinary problems are found without a failing request.
  page.on('console', (m) => {
    if (m.type() === 'error') pageErrors.push(`console: ${m.text()}`);
  });
  try {
    // --only sizes: just the user flows at the three sizes (for work on the layout).
    if (args.only !== 'sizes') {
      await run(page);
      await runUserTestFixes(browser, pageErrors);
      await runMotionEdits(browser, pageErrors);
      await runTakes(browser, pageErrors);
      await runRestartedServer(browser, pageErrors);
      await runTracks(browser, pageErrors);
      await runTransitions(browser, pageErrors);
    }
    await runSizes(browser, pageErrors);
    check(pageErrors.length === 0, `no errors in the page (${pageErrors.join(' | ')})`);
  } catch (e) {
    await page.screenshot({path: path.join(args.out, 'failure.png')}).catch(() => {});
    console.error(`FAIL: ${e.message}`);
    if (pageErrors.length) console.error(`page errors: ${pageErrors.join('\n')}`);
    await browser.close();
    process.exit(1);
  }
  await browser.close();
  if (failed) {
    console.error(`FAIL: ${failed} checks failed, ${checks} passed`);
    process.exit(1);
  }
  console.log(`web e2e: ${checks} checks passed`);
}

// The window sizes the user flows (the mouse flow and the keyboard-only flow) run at; the rest
// of the suite runs at 1400x860 only.
const SIZES = [[800, 600], [1280, 800], [1920, 1080]];

// What of the elements matching `sels` cannot be seen: an element is fine when it lies inside
// every clipping ancestor (overflow hidden / clip) and the window, or inside a scroll container
// (overflow auto / scroll) that itself shows at least min(its size, 24 px) and is fine in turn
// (it can be scrolled into view); one shown now must not be covered by another element at its
// middle. A hidden element (display none) is skipped when `optional`.
async function unreachable(page, sels, {optional = false} = {}) {
  return page.evaluate(({sels, optional}) => {
    const out = [];
    const name = (e) => e.id ? `#${e.id}` : `${e.tagName.toLowerCase()}.${[...e.classList].join('.')}`;
    for (const sel of sels) {
      const els = [...document.querySelectorAll(sel)];
      if (!els.length && !optional) out.push(`${sel}: none`);
      for (const e of els) {
        // A closed <details>' content is not shown (Chromium still gives it a box).
        if (e.closest('details:not([open]) > :not(summary)')) continue;
        const r = e.getBoundingClientRect();
        if (r.width === 0 && r.height === 0) {
          if (!optional) out.push(`${sel}: not shown`);
          continue;
        }
        // The part that must be visible, per axis: [lo, hi].
        let x = [r.left, r.right];
        let y = [r.top, r.bottom];
        const bad = [];
        const fits = (a, lo, hi, what, axis) => {
          if (a[0] < lo - 1 || a[1] > hi + 1) {
            bad.push(`${axis} ${Math.round(a[0])}..${Math.round(a[1])} outside ${what} ` +
                     `${Math.round(lo)}..${Math.round(hi)}`);
          }
        };
        for (let a = e.parentElement; a && a !== document.body && a !== document.documentElement;
             a = a.parentElement) {
          const st = getComputedStyle(a);
          if (st.position === 'fixed') break;
          const b = a.getBoundingClientRect();
          for (const [axis, ov, lo, hi] of [['x', st.overflowX, b.left, b.right],
                                            ['y', st.overflowY, b.top, b.bottom]]) {
            if (ov === 'visible') continue;
            const cur = axis === 'x' ? x : y;
            if (ov === 'auto' || ov === 'scroll') {
              // Reachable by scrolling this box: from now on the box must be seen (part of it).
              const need = Math.min(cur[1] - cur[0], 24);
              if (hi - lo < need - 1) bad.push(`${axis}: ${name(a)} shows ${Math.round(hi - lo)} px`);
              const next = [lo, Math.min(hi, lo + Math.max(need, 1))];
              if (axis === 'x') x = next; else y = next;
            } else {
              fits(cur, lo, hi, name(a), axis);
            }
          }
        }
        fits(x, 0, innerWidth, 'the window', 'x');
        fits(y, 0, innerHeight, 'the window', 'y');
        // Shown now (not scrolled away): its middle is not covered by another element.
        const cx = (r.left + r.right) / 2;
        const cy = (r.top + r.bottom) / 2;
        let inView = cx >= 0 && cx < innerWidth && cy >= 0 && cy < innerHeight;
        for (let a = e.parentElement; inView && a && a !== document.body; a = a.parentElement) {
          const st = getComputedStyle(a);
          const b = a.getBoundingClientRect();
          if (st.overflowX !== 'visible' && (cx < b.left || cx >= b.right)) inView = false;
          if (st.overflowY !== 'visible' && (cy < b.top || cy >= b.bottom)) inView = false;
        }
        const hit = inView && document.elementFromPoint(cx, cy);
        if (!bad.length && inView && hit && !e.contains(hit) && !hit.contains(e)) {
          bad.push(`covered by ${name(hit)}`);
        }
        if (bad.length) out.push(`${sel} (${name(e)}): ${bad.join(', ')}`);
      }
    }
    return out;
  }, {sels, optional});
}

// Strips, their texts and messages start right of the track-name column (after Fit, nothing
// scrolled sideways), and a strip's text is not covered by anything else.
async function stripOverlaps(page) {
  return page.evaluate(() => {
    const out = [];
    const head = document.querySelector('.tl-track .tl-head').getBoundingClientRect();
    for (const s of document.querySelectorAll('.strip')) {
      for (const e of [s, ...s.querySelectorAll('.strip-text, .strip-parts, .strip-msg')]) {
        const r = e.getBoundingClientRect();
        if (r.width && r.left < head.right - 0.5) {
          out.push(`${e.className} "${s.textContent.slice(0, 20)}" at ${Math.round(r.left)} < ${Math.round(head.right)}`);
        }
      }
      const t = s.querySelector('.strip-text').getBoundingClientRect();
      const hit = document.elementFromPoint(t.left + Math.min(8, t.width / 2), t.top + t.height / 2);
      if (!hit || !s.contains(hit)) out.push(`"${s.textContent.slice(0, 20)}" covered by ${hit?.className}`);
    }
    return out;
  });
}

// The page's helpers: positions on the timeline, strips by text, typing a prompt, waiting for
// the validation to settle.
async function helpers(page) {
  const pps = await page.evaluate(() => window.stmc.view.pps);
  // An element's box, retried: the editor re-renders its DOM when a validation answer arrives,
  // so on a loaded machine a located element can be replaced just before it is measured.
  const box = async (locator) => {
    for (let i = 0; i < 50; ++i) {
      const b = await locator.boundingBox({timeout: 2000}).catch(() => null);
      if (b) return b;
      await page.waitForTimeout(100);
    }
    throw new Error('no bounding box for ' + locator);
  };
  const lane = async (i) => box(page.locator('.tl-track .tl-lane').nth(i));
  const xAt = (box, t) => box.x + 14 + t * pps;  // 14 px: the lane's padding before t = 0
  // A strip by its own prompt text (not by a message on it, which may quote a neighbour's text).
  const strip = (text) => page.locator('.strip').filter(
      {has: page.locator('.strip-text').getByText(text, {exact: true})});
  const handle = async (text, side) => {
    const b = await box(strip(text));
    return {x: side === 'left' ? b.x + 3 : b.x + b.width - 3, y: b.y + b.height / 2};
  };
  const typePrompt = async (text, {enter = true} = {}) => {
    await page.waitForFunction(() => document.activeElement?.id === 'strip-text');
    await page.keyboard.type(text);
    if (enter) await page.keyboard.press('Enter');
  };
  const togglePart = (part) => page.click(`#strip-parts .part[data-part="${part}"]`);
  const settle = () => page.waitForFunction(() => !window.stmc.app.validation.pending,
                                            null, {timeout: 30000});
  return {pps, box, lane, xAt, strip, handle, typePrompt, togglePart, settle};
}

async function run(page) {
  await page.goto(args.url + '/');
  await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
  // The guidance field starts empty (the job then uses the model's weight) and shows that weight.
  const health = await (await fetch(`${args.url}/api/health`)).json();
  check(typeof health.model.guidance === 'number', `health names the model's guidance (${health.model.guidance})`);
  const g = await page.$eval('#opt-guidance', (e) => ({value: e.value, placeholder: e.placeholder}));
  check(g.value === '' && g.placeholder === `model: ${health.model.guidance}`,
        `guidance field empty with the model's weight as placeholder (${JSON.stringify(g)})`);
  check(await page.isVisible('.tl-empty'), 'empty timeline shows the hint');
  await axeAudit(page, 'at the start');
  const blank = await skeletonPixels(page);
  check(blank.w > 100 && blank.blue + blank.red < 20,
        `viewer has no skeleton before generating (${blank.blue + blank.red} coloured px)`);

  // Three tracks: two by default, one added.
  check(await page.locator('.tl-track').count() === 2, 'two tracks to start with');
  await page.click('#btn-add-track');
  check(await page.locator('.tl-track').count() === 3, '+ Track adds a track');

  const {pps, box, lane, xAt, strip, handle, typePrompt, togglePart, settle} = await helpers(page);

  // 1. "walking forward" on track 1: double-click at 0.5 s (a 2 s strip), type, legs,
  //    drag its left edge to 0 and its right edge to 6 s.
  let b0 = await lane(0);
  await page.mouse.dblclick(xAt(b0, 0.5), b0.y + b0.height / 2);
  await typePrompt('walking forward');
  await togglePart('legs');
  let h = await handle('walking forward', 'left');
  await drag(page, h.x, h.y, xAt(b0, 0) - 10, h.y);
  h = await handle('walking forward', 'right');
  await drag(page, h.x, h.y, xAt(b0, 6.0), h.y);

  // 2. "wave the right hand" on track 2 at 2 s, moved by dragging to 3..5 s.
  const b1 = await lane(1);
  await page.mouse.dblclick(xAt(b1, 2.0), b1.y + b1.height / 2);
  await typePrompt('wave the right hand');
  await togglePart('right arm');
  let sb = await box(strip('wave the right hand'));
  await drag(page, sb.x + sb.width / 2, sb.y + 10, sb.x + sb.width / 2 + 1.0 * pps, sb.y + 10);

  // 3. A strip at 7 s on track 1, no text yet, after a gap (6 to 7 s): both problems are listed
  //    (the server names only its first), in plain words, each on its strip and linked to it.
  b0 = await lane(0);
  await page.mouse.dblclick(xAt(b0, 7.0), b0.y + b0.height / 2);
  await settle();
  const untitled = strip('(type a prompt)');
  check(await untitled.evaluate((e) => e.classList.contains('has-error')),
        'a prompt without text is marked');
  const errMsg = await untitled.locator('.strip-msg').textContent();
  check(/text is empty/i.test(errMsg), `the message is on the strip: "${errMsg}"`);
  const problems = await page.$$eval('#problems li.error', (lis) => lis.map((li) => ({
    text: li.querySelector('.problem-link')?.textContent || '',
    details: li.querySelector('.problem-details')?.textContent || ''})));
  check(problems.length === 2, `both problems are listed (${JSON.stringify(problems)})`);
  check(problems.some((p) => p.text.startsWith('Prompt 2 on Track 1: the text is empty') &&
                             p.details === 'tracks[0].intervals[1].text'),
        'the empty text in plain words, its API path on the details line');
  check(problems.some((p) => /^Prompt 1 on Track 1: nothing plays from 6 s to 7 s/.test(p.text)),
        'the gap in plain words');
  check(problems.every((p) => !/tracks\[|timeline:|bytes|token/.test(p.text)),
        'no API words in the messages');
  await axeAudit(page, 'with problems listed');
  await section('problems link to their strips', async () => {
    await page.locator('#problems .problem-link', {hasText: 'nothing plays'}).click({timeout: 5000});
    check(await page.textContent('.strip.selected .strip-text') === 'walking forward',
          'a click on the gap\'s problem selects the prompt before the gap');
    await page.locator('#problems .problem-link', {hasText: 'text is empty'}).click({timeout: 5000});
    check(await page.evaluate(() => document.activeElement?.matches('.strip.selected') &&
                                    document.activeElement.textContent.includes('(type a prompt)')),
          'a click on the empty text\'s problem selects and focuses that prompt');
  });
  await strip('(type a prompt)').click();
  //    Generate refuses while there are problems; the message goes once they are fixed.
  await page.click('#btn-generate');
  await page.waitForFunction(() => document.getElementById('progress').dataset.state === 'error');
  check(await page.textContent('#progress-label') === 'fix the marked prompts' &&
        /2 problems/.test(await page.textContent('#job-message').catch(() => '')),
        'Generate with problems: "fix the marked prompts"');
  await page.click('#strip-text');
  await typePrompt('running forward');
  await togglePart('legs');
  //    Drag it left by 1.3 s: it stops at the end of "walking forward" (6 s), no gap.
  sb = await box(strip('running forward'));
  await drag(page, sb.x + sb.width / 2, sb.y + 10, sb.x + sb.width / 2 - 1.3 * pps, sb.y + 10);
  await settle();
  check(await page.locator('.strip.has-error').count() === 0, 'no server errors left');
  check(!/fix/.test(await page.textContent('#progress-label')) &&
        await page.getAttribute('#progress', 'data-state') !== 'error',
        `"fix the marked prompts" cleared once fixed (${await page.textContent('#progress-label')})`);

  // A body-part conflict is flagged on both strips, and cleared.
  await strip('wave the right hand').click();
  await togglePart('legs');
  check(await page.locator('.strip.has-conflict').count() === 2,
        'legs on two overlapping prompts: both strips flagged as a conflict');
  if (args.shots) await page.screenshot({path: path.join(args.shots, 'web_conflict.png')});
  await togglePart('legs');
  check(await page.locator('.strip.has-conflict').count() === 0, 'conflict cleared');
  await settle();

  const tl = await readTimeline(page);
  const ivs = tl.tracks.flatMap((t) => t.intervals);
  const want = [['walking forward', 0, 6, ['legs']], ['running forward', 6, 8, ['legs']],
                ['wave the right hand', 3, 5, ['right arm']]];
  check(ivs.length === 3, `the UI built 3 prompts (${JSON.stringify(tl)})`);
  for (const [text, s, e, parts] of want) {
    const iv = ivs.find((x) => x.text === text);
    check(iv && Math.abs(iv.start - s) < 1e-9 && Math.abs(iv.end - e) < 1e-9 &&
          JSON.stringify(iv.bodyparts) === JSON.stringify(parts),
          `"${text}" is ${s}-${e} s on ${parts} (got ${JSON.stringify(iv)})`);
  }
  check(await page.getAttribute('#problems', 'data-state') === 'ok', 'the server accepts it');
  await axeAudit(page, 'with the timeline built (a strip selected, its inspector shown)');

  // Zoom scales the strips; Delete removes the selected strip and Ctrl+Z brings it back.
  const w0 = (await box(strip('walking forward'))).width;
  await page.click('#btn-zoom-in');
  const w1 = (await box(strip('walking forward'))).width;
  check(Math.abs(w1 / w0 - 1.5) < 0.02, `zoom in widens the strips 1.5x (${w0} -> ${w1} px)`);
  await page.click('#btn-zoom-out');
  await strip('running forward').click();
  await page.keyboard.press('Delete');
  check(await page.locator('.strip').count() === 2, 'Delete removes the selected strip');
  await page.keyboard.press('Control+z');
  check(await strip('running forward').count() === 1,
        'Ctrl+Z restores it');
  await settle();

  // Generate (DDIM, few steps: fast).
  await page.click('#options summary');
  await page.selectOption('#opt-sampler', 'ddim');
  await page.fill('#opt-steps', args.steps);
  await axeAudit(page, 'with the Options panel open');
  await page.click('#options summary');
  await page.click('#btn-generate');
  const seen = new Set();
  const t0 = Date.now();
  for (;;) {
    const state = await page.getAttribute('#progress', 'data-state');
    const label = await page.textContent('#progress-label');
    if (/denoising|queued/.test(label)) seen.add(label.split(' ')[0]);
    if (state === 'done') break;
    if (state === 'error') throw new Error(`generation failed: ${label}`);
    if (Date.now() - t0 > 240000) throw new Error(`generation timed out: ${label}`);
    await page.waitForTimeout(100);
  }
  check(true, `generated in ${((Date.now() - t0) / 1000).toFixed(1)} s ` +
        `(progress seen: ${[...seen].join(', ') || 'none (too fast)'}): ` +
        `${await page.textContent('#progress-label')}`);

  // The result's diagnostics: its seams marked on the ruler (walking | running at 6 s, the wave's
  // ends at 3 and 5 s), the feet's skating in the status line.
  const seamMarks = await page.locator('.tl-ruler .tl-seam').count();
  check(seamMarks === 3, `the result's seams are marked on the ruler (${seamMarks})`);
  // The result's message is readable in full (it wraps under the header), not cut off.
  await section('the result message', async () => {
    const msg = await page.$eval('#job-message', (e) => ({
      text: e.textContent, hidden: e.hidden, sw: e.scrollWidth, cw: e.clientWidth,
      sh: e.scrollHeight, ch: e.clientHeight}));
    check(!msg.hidden && /feet slide \d/.test(msg.text),
          `the result's message gives the foot skating (${msg.text})`);
    check(msg.sw <= msg.cw + 1 && msg.sh <= msg.ch + 1,
          `the result's message is shown in full (${msg.sw}x${msg.sh} in ${msg.cw}x${msg.ch})`);
    check(!/tracks\[|timeline:/.test(msg.text), 'the result\'s notes in plain words');
    const label = await page.$eval('#progress-label', (e) => [e.scrollWidth, e.clientWidth]);
    check(label[0] <= label[1] + 1, `the progress label fits its box (${label})`);
  });

  // The viewer draws the skeleton, and it moves while playing; so does the playhead.
  // (SwiftShader draws slowly on a loaded machine: the first frame is waited for.)
  let px1 = await skeletonPixels(page);
  for (let i = 0; i < 30 && (px1.blue <= 50 || px1.red <= 50); i++) {
    await page.waitForTimeout(100);
    px1 = await skeletonPixels(page);
  }
  check(px1.blue > 50 && px1.red > 50,
        `viewer canvas shows the skeleton (${px1.blue} blue, ${px1.red} red px of ${px1.w}x${px1.h})`);
  const head1 = await box(page.locator('.tl-playhead'));
  await page.waitForTimeout(800);
  const head2 = await box(page.locator('.tl-playhead'));
  const px2 = await skeletonPixels(page);
  check(head2.x > head1.x + 5, `playhead moves during playback (${head1.x} -> ${head2.x} px)`);
  check(px2.sig !== px1.sig, 'the skeleton moves during playback (canvas changed)');
  await axeAudit(page, 'after a generation (playing, a take listed)');

  // Pause and scrub on the ruler to 4 s: walking and waving are active, running is not.
  await page.click('#btn-play');
  const ruler = await box(page.locator('.tl-ruler'));
  await page.mouse.click(xAt(ruler, 4.0), ruler.y + ruler.height / 2);
  const headAt4 = await box(page.locator('.tl-playhead'));
  check(Math.abs(headAt4.x + headAt4.width / 2 - xAt(ruler, 4.0)) < 3, 'scrub moves the playhead to 4 s');
  check(Math.abs(Number(await page.inputValue('#scrub')) - 4.0) < 0.06, 'the scrub bar follows');
  const active = await page.locator('.strip.active').allTextContents();
  check(active.length === 2 && active.some((t) => t.includes('walking forward')) &&
        active.some((t) => t.includes('wave the right hand')),
        `active prompts at 4 s highlighted (${active.join(' | ')})`);
  check((await page.textContent('#active-prompts')).includes('wave the right hand'),
        'the viewer lists the active prompts');
  if (args.shots) {
    await page.screenshot({path: path.join(args.shots, 'web_editor.png')});
    // docs/web.md: the editor at three window sizes (Fit after each resize, as a user would),
    // the wave selected: the inspector shows its text, times, parts and blend.
    await strip('wave the right hand').click();
    for (const [width, height] of [[800, 600], [1280, 800], [1920, 1080]]) {
      await page.setViewportSize({width, height});
      await page.click('#btn-zoom-fit');
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      await page.waitForTimeout(400);  // the viewer redraws at the new size
      await page.screenshot({path: path.join(args.shots, `web_editor_${width}x${height}.png`)});
    }
    await page.setViewportSize({width: 1400, height: 860});
    await page.click('#btn-zoom-fit');
  }

  // Downloads: BVH of the motion and the timeline text.
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#dl-bvh')]);
  const bvhPath = path.join(args.out, 'motion.bvh');
  await dl.saveAs(bvhPath);
  const bvh = fs.readFileSync(bvhPath, 'utf8');
  const frames = Number((bvh.match(/Frames:\s*(\d+)/) || [])[1]);
  check(bvh.startsWith('HIERARCHY') && frames >= 150,
        `BVH download arrives (${dl.suggestedFilename()}, ${frames} frames)`);
  // An edit makes the result stale: the viewer says so and the downloads are refused; undoing
  // the edit makes it current again.
  await section('a stale result', async () => {
    check(await page.isHidden('#stale-note'), 'the new result is not marked out of date');
    await strip('running forward').click();
    await togglePart('head');
    await page.waitForSelector('#stale-note', {state: 'visible', timeout: 3000});
    check(await page.getAttribute('#dl-bvh', 'aria-disabled') === 'true',
          'after an edit the downloads are marked out of date');
    const gotDownload = page.waitForEvent('download', {timeout: 1000}).then(() => true, () => false);
    await page.click('#dl-bvh', {force: true});  // force: Playwright skips aria-disabled links
    check(!(await gotDownload) && /edited/.test(await page.textContent('#job-message')),
          'a download of the out-of-date motion is refused, with the reason');
    await page.keyboard.press('Control+z');
    await page.waitForSelector('#stale-note', {state: 'hidden', timeout: 3000});
    check(await page.getAttribute('#dl-bvh', 'aria-disabled') === 'false',
          'undoing the edit makes the result current again');
  });
  const [dl2] = await Promise.all([page.waitForEvent('download'),
                                   page.click('#btn-export-text')]);
  const txtPath = path.join(args.out, 'timeline.txt');
  await dl2.saveAs(txtPath);
  const lines = fs.readFileSync(txtPath, 'utf8').split('\n').filter((l) => l.trim());
  for (const l of ['walking forward # 0.0 # 6.0 # legs', 'running forward # 6.0 # 8.0 # legs',
                   'wave the right hand # 3.0 # 5.0 # right arm']) {
    check(lines.includes(l), `timeline text export has "${l}"`);
  }

  // Import the exported text: the same three prompts come back.
  await page.click('#btn-new');
  check(await page.locator('.strip').count() === 0, 'New empties the timeline');
  await page.click('#btn-import');
  await page.setInputFiles('#import-file', txtPath);
  await page.waitForFunction(() => document.querySelectorAll('.strip').length === 3);
  const back = (await readTimeline(page)).tracks.flatMap((t) => t.intervals);
  check(want.every(([text, s, e]) => back.some((x) => x.text === text && x.start === s &&
                                                     x.end === e)),
        'importing the text export restores the 3 prompts');
  check(await page.locator('.tl-track').count() === 2,
        'import puts overlapping prompts on separate tracks');
}

// A fresh page (empty local storage) at `viewport`, its console errors going to `errors`.
async function freshPage(browser, errors, viewport = {width: 1400, height: 860}) {
  const context = await browser.newContext({viewport});
  const page = await context.newPage();
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(`console: ${m.text()}`);
  });
  await page.goto(args.url + '/');
  await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
  return page;
}

async function loadExample(page, label) {
  await page.selectOption('#examples', {label});
  await page.waitForFunction(() => !window.stmc.app.validation.pending, null, {timeout: 30000});
}

// The defects of the user test (issue 24), each checked on a fresh page.
// The defects of the user test (issue 24), each checked on one fresh page (a page load is
// slow under software WebGL); New or an example starts each check afresh.
async function runUserTestFixes(browser, errors) {
  const t0 = Date.now();
  const page = await freshPage(browser, errors, {width: 800, height: 600});
  // The header fits the window: nothing past an edge, the model badge and the Method menu whole.
  await page.click('#options summary');
  for (const [width, height] of [[800, 600], [1280, 800], [1920, 1080]]) {
    await page.setViewportSize({width, height});
    const r = await page.evaluate(() => {
      const out = [];
      const els = document.querySelectorAll('.topbar *');
      for (const e of els) {
        const b = e.getBoundingClientRect();
        if (b.width === 0 || b.height === 0 || e.tagName === 'OPTION') continue;
        if (b.left < -0.5 || b.right > innerWidth + 0.5 || b.top < -0.5 || b.bottom > innerHeight + 0.5) {
          out.push(`${e.id || e.className || e.tagName} ${Math.round(b.left)}..${Math.round(b.right)}`);
        }
      }
      const badge = document.getElementById('server-status');
      if (badge.scrollWidth > badge.clientWidth + 1) out.push('model badge cut off');
      // A select shows its option's text in its box less the arrow (about 24 px) and padding.
      const g = document.createElement('canvas').getContext('2d');
      for (const sel of document.querySelectorAll('.topbar select')) {
        const st = getComputedStyle(sel);
        g.font = `${st.fontWeight} ${st.fontSize} ${st.fontFamily}`;
        // Examples… shows only its title; a setting shows whichever option is picked.
        const shown = sel.id === 'examples' ? [sel.options[sel.selectedIndex]] : [...sel.options];
        const need = Math.max(...shown.map((o) => g.measureText(o.text).width));
        if (sel.clientWidth - 24 - parseFloat(st.paddingLeft) < need - 0.5) {
          out.push(`${sel.id} shows ${Math.round(sel.clientWidth)} px of ${Math.round(need)} px text`);
        }
      }
      return out;
    });
    check(r.length === 0, `at ${width}x${height} the whole header is in the window (${r.join('; ')})`);
  }
  await page.click('#options summary');
  await page.setViewportSize({width: 1400, height: 860});

  // Focus after a drag: typed text (no Enter), then a drag: Ctrl+Z undoes the move, not the
  // typing, and Delete removes the strip.
  await section('focus after a drag', async () => {
    await page.click('#btn-new');
    const {pps, box, lane, xAt, strip, typePrompt} = await helpers(page);
    const b0 = await lane(0);
    await page.mouse.dblclick(xAt(b0, 1.0), b0.y + b0.height / 2);
    await typePrompt('walking', {enter: false});
    const sb = await box(strip('walking'));
    await drag(page, sb.x + sb.width / 2, sb.y + 10, sb.x + sb.width / 2 + 1.0 * pps, sb.y + 10);
    const moved = await readTimeline(page);
    check(moved.tracks[0].intervals[0].start === 2,
          `the strip was dragged to 2 s (${moved.tracks[0].intervals[0].start})`);
    check(await page.evaluate(() => document.activeElement?.classList.contains('strip')),
          'after a drag the focus is on the strip, not in the text box');
    await page.keyboard.press('Control+z');
    const undone = (await readTimeline(page)).tracks[0].intervals[0];
    check(undone.start === 1 && undone.text === 'walking',
          `Ctrl+Z after the drag undoes the move, the text stays (${JSON.stringify(undone)})`);
    await page.keyboard.press('Delete');
    check(await page.locator('.strip').count() === 0, 'Delete after a drag removes the strip');
  });

  // Cues on the timeline: selection stronger than "under the playhead"; an error label inside
  // its own row; the playhead not over the track names; a refused drop onto a full track.
  await section('cues on the timeline', async () => {
    await loadExample(page, 'Walk + wave');
    const {box, xAt, strip, settle} = await helpers(page);  // after the example's zoom to fit
    const ruler = await box(page.locator('.tl-ruler'));
    await page.mouse.click(xAt(ruler, 4.0), ruler.y + ruler.height / 2);
    await strip('walking forward').click();
    const cue = await page.evaluate(() => {
      const st = (e) => getComputedStyle(e);
      const sel = document.querySelector('.strip.selected');
      const act = document.querySelector('.strip.active:not(.selected)');
      return {sel: [st(sel).outlineStyle, parseFloat(st(sel).outlineWidth)],
              act: [st(act).outlineStyle, st(act).boxShadow]};
    });
    check(cue.sel[0] === 'solid' && cue.sel[1] >= 3 && cue.act[0] === 'none' &&
          /inset/.test(cue.act[1]),
          `the selected strip has the strongest cue (${JSON.stringify(cue)})`);

    // An error label stays in its row.
    await strip('walking forward').click();
    await page.fill('#strip-text', '');
    await page.locator('#strip-text').blur();
    await settle();
    const lab = await page.evaluate(() => {
      const m = document.querySelector('.strip-msg');
      const row = m.closest('.tl-row');
      return {msg: m.getBoundingClientRect().bottom, row: row.getBoundingClientRect().bottom};
    });
    check(lab.msg <= lab.row + 0.5, `a strip's label stays inside its track (${JSON.stringify(lab)})`);

    // Zoomed in and scrolled right, the playhead (at 4 s) is behind the track names: not drawn.
    for (let i = 0; i < 4; i++) await page.click('#btn-zoom-in');
    await page.evaluate(() => {
      const v = window.stmc.view;
      v.root.scrollLeft = v.x(v.playheadT) + 60;
    });
    // The scroll event comes before the next frame is drawn.
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const ph = await page.evaluate(() => {
      const p = document.querySelector('.tl-playhead');
      const head = document.querySelector('.tl-track .tl-head').getBoundingClientRect();
      const b = p.getBoundingClientRect();
      return {shown: getComputedStyle(p).display !== 'none', left: b.left, headRight: head.right};
    });
    check(!ph.shown || ph.left >= ph.headRight,
          `the playhead is not drawn over the track names (${JSON.stringify(ph)})`);

    // Drag the wave onto track 1 (full there) and 1 s right: refused, said, put back.
    await loadExample(page, 'Walk + wave');
    const wb = await box(strip('wave the right hand'));
    const lb = await box(page.locator('.tl-track .tl-lane').nth(0));
    await drag(page, wb.x + wb.width / 2, wb.y + 10, wb.x + wb.width / 2 + 70, lb.y + lb.height / 2);
    const after = await readTimeline(page);
    const wave = after.tracks[1]?.intervals[0];
    check(after.tracks[0].intervals.length === 1 && wave && wave.text === 'wave the right hand' &&
          wave.start === 3 && wave.end === 5,
          `a drop onto a full track is refused: the strip stays (${JSON.stringify(after.tracks)})`);
    const said = await page.textContent('#tl-status', {timeout: 2000}).catch(() => '');
    check(/No room on locomotion/.test(said), `and the refusal is said (${said})`);
  });

  // Keyboard and screen readers: strips are one tab stop, the arrows move between them, Enter
  // goes to the text; symbol buttons have names; live regions; a labelled canvas; no stray <li>.
  await section('keyboard and screen readers', async () => {
    await loadExample(page, 'Walk + wave');
    const a11y = await page.evaluate(() => {
      const out = [];
      for (const b of document.querySelectorAll('button')) {
        const name = b.getAttribute('aria-label') || b.textContent.trim();
        if (!/[A-Za-z]{2}/.test(name)) out.push(`button "${b.textContent.trim()}" has no name`);
      }
      for (const li of document.querySelectorAll('li')) {
        if (!['UL', 'OL'].includes(li.parentElement.tagName)) out.push(`<li> in <${li.parentElement.tagName}>`);
      }
      const live = (id) => document.getElementById(id).closest('[aria-live]');
      if (!live('progress-label')) out.push('progress not live');
      if (!live('problems')) out.push('problems not live');
      if (!document.getElementById('viewer-canvas').getAttribute('aria-label')) out.push('canvas unlabelled');
      const stops = [...document.querySelectorAll('.strip')].filter((s) => s.tabIndex === 0);
      if (stops.length !== 1) out.push(`${stops.length} strip tab stops`);
      return out;
    });
    check(a11y.length === 0, `names, live regions, canvas label, lists, one tab stop (${a11y.join('; ')})`);
    await page.focus('.strip[tabindex="0"]');
    const focusedText = () => page.evaluate(() => document.activeElement.querySelector('.strip-text')?.textContent);
    const selectedText = () => page.evaluate(() => document.querySelector('.strip.selected .strip-text')?.textContent);
    await page.keyboard.press('ArrowDown');
    check(await focusedText() === 'wave the right hand' && await selectedText() === 'wave the right hand',
          'ArrowDown selects and focuses the strip on the track below');
    await page.keyboard.press('ArrowUp');
    check(await focusedText() === 'walking forward' && await selectedText() === 'walking forward',
          'ArrowUp goes back');
    check(await page.evaluate(() => document.activeElement.getAttribute('aria-selected')) === 'true',
          'the selected strip says so (aria-selected)');
    await page.keyboard.press('Enter');
    check(await page.evaluate(() => document.activeElement?.id) === 'strip-text',
          'Enter on a strip goes to its text');
    await page.keyboard.press('Escape');
  });

  // A word the model does not know: marked on the strip before Generate, with what to do; the
  // text box has a limit; long texts are not repeated in full under the timeline.
  await section('unknown words and long texts', async () => {
    await page.click('#btn-new');
    const {lane, xAt, strip, typePrompt, togglePart, settle} = await helpers(page);
    const b0 = await lane(0);
    await page.mouse.dblclick(xAt(b0, 0), b0.y + b0.height / 2);
    await typePrompt('play the theremin');
    await togglePart('right arm');
    await settle();
    const w = await page.evaluate(() => ({
      strip: document.querySelector('.strip .strip-msg.warning')?.textContent || '',
      inspector: document.getElementById('strip-problems').textContent,
      bar: document.getElementById('problems').textContent}));
    check(/theremin/.test(w.strip), `the unknown word is on the strip before Generate (${w.strip})`);
    check(/does not know/.test(w.inspector) && /describe the movement/.test(w.inspector),
          `the inspector says what to do (${w.inspector})`);
    check(/Prompt 1 on Track 1: The model does not know|Prompt 1 on Track 1: the model does not know/i
              .test(w.bar), `the bar names the prompt (${w.bar})`);

    // A new strip without text (found by the editor, no server check): the warning stays.
    const b1 = await lane(1);
    await page.mouse.dblclick(xAt(b1, 0), b1.y + b1.height / 2);
    await settle();
    check(/theremin/.test(await strip('play the theremin').locator('.strip-msg')
                              .textContent({timeout: 3000}).catch(() => '')),
          'the unknown word stays marked while another strip has no text yet');
    await strip('(type a prompt)').click();
    await page.keyboard.press('Delete');
    await strip('play the theremin').click();

    await page.click('#strip-text');
    await page.keyboard.press('Control+a');
    const long = 'walk forward and wave '.repeat(60);  // 1320 characters
    await page.keyboard.insertText(long);
    const n = await page.$eval('#strip-text', (e) => e.value.length);
    check(n === 1000, `the text box stops at the server's 1000 characters (${n})`);
    await page.keyboard.press('Enter');
    await settle();
    const bar = await page.$eval('#problems', (e) => ({
      sw: e.scrollWidth, cw: e.clientWidth,
      longest: Math.max(0, ...[...e.querySelectorAll('li')].map((li) => li.textContent.length))}));
    check(bar.sw <= bar.cw + 1 && bar.longest < 300,
          `the bar under the timeline does not repeat the long text (${JSON.stringify(bar)})`);
  });

  // Pasted text: every bad line once, without the file's name.
  await section('pasted text', async () => {
    await page.click('#btn-import');
    await axeAudit(page, 'with the import dialog open');
    await page.fill('#import-text', 'walk # 0 # 2 # legs\nbad line\nrun # x # 3 # legs\n' +
                                    'wave # 1 # 2 # Left Arm\n');
    await page.click('#btn-import-go');
    await page.waitForFunction(() => document.getElementById('import-error').textContent !== '');
    const err = await page.textContent('#import-error');
    const count = (re) => (err.match(re) || []).length;
    check(count(/Line 2:/g) === 1 && count(/Line 3:/g) === 1 && count(/Line 4:/g) === 1 &&
          count(/Line 1:/g) === 0 && !/timeline\.txt/.test(err) && /"Left Arm"/.test(err),
          `every bad line of pasted text once (${err.replace(/\n/g, ' | ')})`);
    await page.keyboard.press('Escape');
  });
  await runEditingTools(page);
  await page.context().close();
  console.log(`  (the user-test checks took ${((Date.now() - t0) / 1000).toFixed(1)} s)`);
}

// Issue 24, item 4: several strips selected and moved together, copy / paste / duplicate,
// nudging by a frame or 0.1 s, split at the playhead, snapping to frames or seconds.
async function runEditingTools(page) {
  const prompts = async () => (await readTimeline(page)).tracks.map((t) => t.intervals.map(
      (i) => `${i.text.split(' ')[0]} ${i.start}-${i.end}`).join(', ')).join(' | ');
  const scrubTo = async (t) => {
    const {box, xAt} = await helpers(page);
    const ruler = await box(page.locator('.tl-ruler'));
    await page.mouse.click(xAt(ruler, t), ruler.y + ruler.height / 2);
  };

  await section('multi-select and group move', async () => {
    await loadExample(page, 'Walk + wave');
    const {pps, box, strip} = await helpers(page);
    await strip('walking forward').click();
    await strip('wave the right hand').click({modifiers: ['Shift']});
    check(await page.locator('.strip.selected').count() === 2, 'Shift+click adds a strip to the selection');
    const wb = await box(strip('walking forward'));
    await drag(page, wb.x + wb.width / 2, wb.y + 10, wb.x + wb.width / 2 + 1.0 * pps, wb.y + 10);
    check(await prompts() === 'walking 1-8 | wave 4-6',
          `dragging one of two selected strips moves both by 1 s (${await prompts()})`);
    await page.keyboard.press('Control+z');
    check(await prompts() === 'walking 0-7 | wave 3-5', `one undo puts both back (${await prompts()})`);
    await strip('wave the right hand').click({modifiers: ['Control']});
    check(await page.locator('.strip.selected').count() === 1 &&
          await page.textContent('.strip.selected .strip-text') === 'walking forward',
          'Ctrl+click takes a strip out of the selection');
  });

  await section('copy, paste, duplicate', async () => {
    await loadExample(page, 'Walk + wave');
    await scrubTo(6);
    const {strip} = await helpers(page);
    await strip('wave the right hand').click();
    await page.keyboard.press('Control+c');
    await page.keyboard.press('Control+v');
    check(await prompts() === 'walking 0-7 | wave 3-5, wave 6-8',
          `Ctrl+C, Ctrl+V: a copy at the playhead, 6 s (${await prompts()})`);
    await page.keyboard.press('Control+d');
    check(await prompts() === 'walking 0-7 | wave 3-5, wave 6-8, wave 8-10',
          `Ctrl+D: a copy of the selection right after it (${await prompts()})`);
    const parts = (await readTimeline(page)).tracks[1].intervals.map((i) => i.bodyparts.join());
    check(parts.length === 3 && parts.every((p) => p === 'right arm'), 'copies keep the body parts');
  });

  await section('nudge', async () => {
    await loadExample(page, 'Walk + wave');
    const {strip} = await helpers(page);
    await strip('wave the right hand').click();
    await page.keyboard.press('Alt+ArrowRight');
    check(await prompts() === 'walking 0-7 | wave 3.05-5.05', `Alt+→ nudges by a frame (${await prompts()})`);
    await page.keyboard.press('Alt+Shift+ArrowRight');
    check(await prompts() === 'walking 0-7 | wave 3.15-5.15', `Alt+Shift+→ by 0.1 s (${await prompts()})`);
    await page.keyboard.press('Alt+ArrowLeft');
    check(await prompts() === 'walking 0-7 | wave 3.1-5.1', `Alt+← back a frame (${await prompts()})`);
    await strip('walking forward').click();
    await page.keyboard.press('Alt+ArrowLeft');
    check(await prompts() === 'walking 0-7 | wave 3.1-5.1', 'a nudge stops at 0 s');
  });

  await section('split at the playhead', async () => {
    await loadExample(page, 'Walk + wave');
    await scrubTo(4);
    const {strip} = await helpers(page);
    await strip('walking forward').click();
    await page.keyboard.press('k');
    check(await prompts() === 'walking 0-4, walking 4-7 | wave 3-5',
          `K splits the selected strip at the playhead (${await prompts()})`);
    await page.keyboard.press('Control+z');
    await page.click('#btn-split');
    check(await prompts() === 'walking 0-4, walking 4-7 | wave 3-4, wave 4-5',
          `Split with nothing selected splits the prompts under the playhead (${await prompts()})`);
  });

  await section('snapping to frames and seconds', async () => {
    await loadExample(page, 'Walk + wave');
    const {xAt, lane, handle} = await helpers(page);
    const b1 = await lane(1);
    // The handle is grabbed 3 px inside the edge: the drop is 3 px before the time wanted.
    const dragEndTo = async (t) => {
      const h = await handle('wave the right hand', 'right');
      await drag(page, h.x, h.y, xAt(b1, t) - 3, h.y);
      return (await readTimeline(page)).tracks[1].intervals[0].end;
    };
    let end = await dragEndTo(5.37);
    check(end === 5.4, `the 0.1 s grid: 5.37 s -> ${end}`);
    await page.selectOption('#snap-grid', 'frame');
    end = await dragEndTo(5.57);
    check(end === 5.55, `frames (0.05 s): 5.57 s -> ${end}`);
    await page.selectOption('#snap-grid', '1');
    end = await dragEndTo(5.37);
    check(end === 5, `seconds: 5.37 s -> ${end}`);
    await page.selectOption('#snap-grid', '0.1');
  });

  // A locked strip is changed by no edit, whatever the input; each try is refused with the
  // reason in the status line and leaves the timeline and the undo history as they were. A
  // group with a locked strip is refused as a whole (docs/web.md). Unlocking makes them work.
  await section('a locked strip refuses every edit', async () => {
    await loadExample(page, 'Walk + wave');
    await scrubTo(4);
    const {pps, box, strip, handle, settle} = await helpers(page);
    await strip('wave the right hand').click();
    await page.keyboard.press('l');
    const state = () => page.evaluate(() => JSON.stringify([window.stmc.timelineJson(),
        window.stmc.app.history.length, window.stmc.app.historyIndex,
        window.stmc.app.tl.tracks.map((t) => t.strips.map((x) => !!x.locked))]));
    const before = await state();
    const said = /Prompt 1 on arms is locked: unlock it \(L\) to change it/;
    const refused = async (what, act, re = said) => {
      await page.evaluate(() => (document.getElementById('tl-status').textContent = ''));
      await act();
      const status = await page.textContent('#tl-status');
      const after = await state();
      check(after === before && re.test(status), `locked: ${what} is refused (${status || 'nothing said'})` +
            (after === before ? '' : `, but the timeline or history changed: ${after}`));
    };
    const onStrip = () => strip('wave the right hand').click();
    await refused('Alt+→', async () => { await onStrip(); await page.keyboard.press('Alt+ArrowRight'); });
    await refused('Alt+Shift+←', () => page.keyboard.press('Alt+Shift+ArrowLeft'));
    await refused('K (split at the playhead)', () => page.keyboard.press('k'));
    await refused('the Split button', () => page.click('#btn-split'));
    await refused('Delete', async () => { await onStrip(); await page.keyboard.press('Delete'); });
    await refused('Backspace', () => page.keyboard.press('Backspace'));
    await refused('Ctrl+X (cut)', () => page.keyboard.press('Control+x'));
    await refused('a drag', async () => {
      const b = await box(strip('wave the right hand'));
      await drag(page, b.x + b.width / 2, b.y + 10, b.x + b.width / 2 + pps, b.y + 10);
    });
    await refused('a drag of its right edge', async () => {
      const h = await handle('wave the right hand', 'right');
      await drag(page, h.x, h.y, h.x + pps, h.y);
    });
    await refused('typing in its text', async () => {
      await page.click('#strip-text');
      await page.keyboard.type('x');
    });
    await refused('typing its start', async () => {
      await page.click('#strip-start');
      await page.keyboard.press('Backspace');
      await page.keyboard.type('1');
      await page.keyboard.press('Enter');
    });
    await refused('a body-part toggle', () => page.click('#strip-parts .part[data-part="head"]', {force: true}));
    await refused('the inspector\'s Delete prompt', () => page.click('#btn-delete-strip'));
    check(await page.getAttribute('#strip-parts .part[data-part="head"]', 'aria-disabled') === 'true' &&
          await page.isVisible('#strip-locked-note'),
          'the inspector says the locked prompt is not edited (read-only fields, aria-disabled parts, a note)');
    await refused('removing its track', () => page.click('.tl-track >> nth=1 >> .tl-del-track'));
    // A group with the locked strip: refused as a whole (the unlocked strip does not move).
    const group = /Prompt 1 on arms is locked: unlock it \(L\) to change it \(nothing was changed\)/;
    await refused('Alt+→ on a group with it', async () => {
      await strip('walking forward').click();
      await strip('wave the right hand').click({modifiers: ['Shift']});
      await page.keyboard.press('Alt+ArrowRight');
    }, group);
    await refused('a drag of a group with it', async () => {
      const b = await box(strip('walking forward'));
      await drag(page, b.x + b.width / 2, b.y + 10, b.x + b.width / 2 + pps, b.y + 10);
    }, group);
    await refused('Delete on a group with it', () => page.keyboard.press('Delete'), group);
    // Unlocked (L), the edits work again; locked and unlocked by the inspector's button too.
    await onStrip();
    await page.keyboard.press('l');
    await page.keyboard.press('Alt+ArrowRight');
    check(await prompts() === 'walking 0-7 | wave 3.05-5.05', `unlocked (L), Alt+→ nudges it (${await prompts()})`);
    await page.keyboard.press('l');
    await page.click('#strip-lock');
    await page.click('#strip-text');
    await page.keyboard.press('End');
    await page.keyboard.type(' high');
    await page.keyboard.press('Enter');
    await settle();
    check((await readTimeline(page)).tracks[1].intervals[0].text === 'wave the right hand high',
          'unlocked by the inspector\'s Lock button, its text is edited again');
    await strip('wave the right hand high').click();
    await page.keyboard.press('Delete');
    check(await prompts() === 'walking 0-7', `and Delete removes it (${await prompts()})`);
  });

  // Locks in the timeline JSON: Export JSON writes `"locked": true` on a locked interval and
  // Import reads it back; no request to the server carries it (its reader refuses the key).
  await section('locks in the timeline JSON', async () => {
    const bodies = [];
    const refusals = [];
    const onReq = (r) => { if (r.method() === 'POST' && r.url().includes('/api/')) bodies.push(`${new URL(r.url()).pathname} ${r.postData() || ''}`); };
    const onRes = (r) => { if (r.url().includes('/api/') && r.status() === 422) refusals.push(r.url()); };
    page.on('request', onReq);
    page.on('response', onRes);
    try {
      await loadExample(page, 'Walk + wave');
      const {strip, settle} = await helpers(page);
      await strip('wave the right hand').click();
      await page.keyboard.press('l');
      await settle();
      const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#btn-export-json')]);
      const jsonPath = path.join(args.out, 'locked-timeline.json');
      await dl.saveAs(jsonPath);
      const exported = JSON.parse(fs.readFileSync(jsonPath, 'utf8'));
      check(exported.tracks[1].intervals[0].locked === true && !('locked' in exported.tracks[0].intervals[0]),
            `Export JSON writes "locked": true on the locked interval only (${JSON.stringify(exported.tracks.map((t) => t.intervals.map((i) => i.locked ?? null)))})`);
      await page.click('#btn-new');
      await settle();
      await page.click('#btn-import');
      await page.setInputFiles('#import-file', jsonPath);
      await page.waitForFunction(() => window.stmc.app.tl.tracks.some((t) => t.strips.length), null, {timeout: 10000});
      await settle();
      const locks = await page.evaluate(() => window.stmc.app.tl.tracks.map((t) => t.strips.map((x) => !!x.locked)));
      check(JSON.stringify(locks) === '[[false],[true]]' &&
            /, locked/.test(await strip('wave the right hand').getAttribute('aria-label')),
            `imported back, the strip is locked again (${JSON.stringify(locks)})`);
      await strip('wave the right hand').click();
      await page.keyboard.press('Delete');
      check(await prompts() === 'walking 0-7 | wave 3-5', 'and refuses a Delete');
      await Promise.all([page.waitForEvent('download'), page.click('#btn-export-text')]);
      await settle();
      check(bodies.length > 0 && bodies.every((b) => !b.includes('"locked"')) && refusals.length === 0,
            `no request to the server carries "locked" (${bodies.length} POSTs: ${[...new Set(bodies.map((b) => b.split(' ')[0]))].join(', ')}; ${refusals.length} refused)`);
    } finally {
      page.off('request', onReq);
      page.off('response', onRes);
    }
  });
}

// Issue 22: editing a result. Every job is posted by the UI; the request body is read from the
// browser's request, the motions from GET /api/jobs/<id>/result?format=json.
async function runMotionEdits(browser, errors) {
  const t0 = Date.now();
  const page = await freshPage(browser, errors);
  await page.click('#options summary');
  await page.selectOption('#opt-sampler', 'ddim');
  await page.fill('#opt-steps', args.steps);
  await page.click('#options summary');
  const motionOf = async (id) => (await fetch(`${args.url}/api/jobs/${id}/result?format=json`)).json();
  // Clicks `button`, returns {body (the POST /api/jobs JSON), id} once the job's motion is shown.
  const submit = async (button) => {
    const [req] = await Promise.all([
      page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/jobs'), {timeout: 10000}),
      page.click(button)]);
    const body = req.postDataJSON();
    const res = await (await req.response()).json();
    await page.waitForFunction((id) => window.stmc.app.result?.id === id ||
                                       document.getElementById('progress').dataset.state === 'error',
                               res.id, {timeout: 120000});
    return {body, id: res.id, state: await page.getAttribute('#progress', 'data-state'),
            message: await page.textContent('#job-message')};
  };
  const scrubTo = async (t) => {
    const {box, xAt} = await helpers(page);
    const ruler = await box(page.locator('.tl-ruler'));
    await page.mouse.click(xAt(ruler, t), ruler.y + ruler.height / 2);
  };

  let base = null;
  await section('lock and regenerate', async () => {
    // Three strips: walking 0-2, walking 2-4 (split at 2 s), running 4-8.
    await loadExample(page, 'Walk, then run');
    await scrubTo(2);
    const {strip, settle} = await helpers(page);
    await strip('walking forward').click();
    await page.keyboard.press('k');
    check(await page.isDisabled('#btn-regen'), 'Regenerate is off before there is a result');
    base = await submit('#btn-generate');
    check(base.state === 'done', `the base job is done (${base.message})`);
    const walks = page.locator('.strip').filter({hasText: 'walking forward'});
    // Lock the first walk with its strip's lock, the run from the keyboard (L), the second walk
    // stays unlocked.
    await walks.nth(0).locator('.strip-lock').click();
    await strip('running forward').click();
    await page.keyboard.press('l');
    const locks = await page.evaluate(() => window.stmc.app.tl.tracks[0].strips.map((s) => !!s.locked));
    check(JSON.stringify(locks) === '[true,false,true]', `two of the three strips locked (${locks})`);
    // The strip's lock is a pointer's shortcut (hidden from screen readers: no control inside
    // the strip's option); the strip's name says "locked".
    const lockUi = await page.evaluate(() => [...document.querySelectorAll('.strip')].map((d) => {
      const l = d.querySelector('.strip-lock');
      return `${l.dataset.locked}:${l.getAttribute('aria-hidden')}:${l.title.split(' (')[0]}:` +
             `${/, locked/.test(d.getAttribute('aria-label'))}`;
    }));
    check(lockUi[0] === 'true:true:Unlock "walking forward":true' &&
          lockUi[1] === 'false:true:Lock "walking forward":false' &&
          lockUi[2] === 'true:true:Unlock "running forward":true', `the locks say so (${lockUi.join(', ')})`);
    check(await page.getAttribute('#strip-lock', 'aria-pressed') === 'true' &&
          !(await page.isEditable('#strip-text')),
          'the inspector shows the lock; a locked prompt\'s text is not edited');
    await axeAudit(page, 'with locked strips (and their inspector)');
    // A locked strip is not dragged.
    const {box, pps} = await helpers(page);
    const rb = await box(strip('running forward'));
    await drag(page, rb.x + rb.width / 2, rb.y + 10, rb.x + rb.width / 2 + pps, rb.y + 10);
    check((await readTimeline(page)).tracks[0].intervals[2].start === 4 &&
          /Prompt 3 on locomotion is locked: unlock it \(L\) to change it/.test(await page.textContent('#tl-status')),
          `a locked strip stays put, and the status says why (${await page.textContent('#tl-status')})`);
    // The unlocked one: a new text and seed, then Regenerate.
    await walks.nth(1).click();
    await page.click('#strip-text');
    await page.keyboard.press('Control+a');
    await page.keyboard.type('jumping on the spot');
    await page.keyboard.press('Enter');
    await page.click('#options summary');
    await page.fill('#opt-seed', '7');
    await page.click('#options summary');
    await settle();
    const edit = await submit('#btn-regen');
    check(edit.state === 'done', `the regenerate job is done (${edit.message})`);
    check(edit.body.options.base_job === base.id &&
          JSON.stringify(edit.body.options.regenerate) === '[[2,4]]' && edit.body.options.seed === 7,
          `Regenerate sends base_job and the unlocked strip's window (${JSON.stringify(edit.body.options)})`);
    check(edit.body.timeline.tracks[0].intervals[1].text === 'jumping on the spot' &&
          !JSON.stringify(edit.body.timeline).includes('locked'),
          'with the edited text (and no editor-only keys)');
    const [m0, m1] = [await motionOf(base.id), await motionOf(edit.id)];
    const fps = m0.fps;
    let same = 0;
    let outside = 0;
    let differ = 0;
    for (let f = 0; f < Math.min(m0.n_frames, m1.n_frames); f++) {
      const t = f / fps;
      const eq = JSON.stringify([m0.joints[f], m0.rotations[f]]) ===
                 JSON.stringify([m1.joints[f], m1.rotations[f]]);
      if (t < 2 - 1e-6 || t > 4 + 1e-6) {
        outside++;
        if (eq) same++;
      } else if (!eq) {
        differ++;
      }
    }
    check(m0.n_frames === m1.n_frames && outside > 100 && same === outside,
          `the frames outside 2-4 s are the base's (${same} of ${outside}, ${m0.n_frames} / ${m1.n_frames} frames)`);
    check(differ > 10, `frames inside 2-4 s changed (${differ} of ${2 * fps + 1})`);
    // Everything locked: nothing to regenerate, said plainly, no job.
    await strip('jumping on the spot').click();
    await page.keyboard.press('l');
    await page.click('#btn-regen');
    check(await page.textContent('#progress-label') === 'nothing to regenerate' &&
          /Every prompt is locked/.test(await page.textContent('#job-message')),
          'Regenerate with every prompt locked is refused, with the reason');
    await page.keyboard.press('Control+z');  // unlocked again
    check((await readTimeline(page)).tracks[0].intervals[1].text === 'jumping on the spot' &&
          await page.evaluate(() => !window.stmc.app.tl.tracks[0].strips[1].locked),
          'Ctrl+Z undoes a lock');
  });

  await section('loop', async () => {
    await page.click('#options summary');
    await page.check('#opt-loop');
    await page.click('#options summary');
    check((await readTimeline(page)).loop === true, 'the loop option is in the timeline');
    const job = await submit('#btn-generate');
    check(job.body.timeline.loop === true && job.state === 'done',
          `Generate sends "loop": true and the job succeeds (${job.message})`);
    await page.click('#options summary');
    await page.uncheck('#opt-loop');
    await page.click('#options summary');
  });

  await section('pin pose', async () => {
    await scrubTo(3);
    const {strip} = await helpers(page);
    await strip('running forward').click();
    const shown = await page.evaluate(() => window.stmc.app.result.id);
    await page.click('#btn-pin-pose');
    const kfs = (await readTimeline(page)).constraints?.keyframes || [];
    check(kfs.length === 1 && kfs[0].time === 3 && kfs[0].rotations.length === 22 &&
          JSON.stringify(kfs[0].bodyparts) === '["legs"]',
          `Pin pose adds a keyframe at 3 s for the strip's parts (${JSON.stringify(kfs.map((k) => [k.time, k.bodyparts]))})`);
    // Its rotations are the shown motion's at that frame (quaternions as axis-angle).
    const m = await motionOf(shown);
    const q = m.rotations[Math.round(3 * m.fps)];
    const err = Math.max(...q.map(([w, x, y, z], j) => {
      const n = Math.hypot(x, y, z);
      const a = 2 * Math.atan2(n, w);
      const aa = n < 1e-12 ? [0, 0, 0] : [x / n * a, y / n * a, z / n * a];
      return Math.max(...aa.map((v, i) => Math.abs(v - kfs[0].rotations[j][i])));
    }));
    check(err < 1e-9, `the keyframe holds the motion's pose at 3 s (max error ${err} rad)`);
    check(await page.locator('.tl-track').nth(0).locator('.tl-keyframe').count() === 1,
          'a keyframe marker on the strip\'s track');
    const job = await submit('#btn-generate');
    check(job.state === 'done' && job.body.timeline.constraints?.keyframes?.length === 1 &&
          job.body.timeline.constraints.keyframes[0].time === 3,
          `the keyframe is sent and the job succeeds (${job.message})`);
    await page.click('.tl-keyframe');
    check(await page.locator('.tl-keyframe').count() === 0 &&
          !(await readTimeline(page)).constraints, 'a click on the marker removes the keyframe');
  });

  await section('waypoints', async () => {
    await scrubTo(3);
    await page.click('#btn-waypoint-mode');
    check(await page.getAttribute('#btn-waypoint-mode', 'aria-pressed') === 'true', 'the waypoint mode is on');
    const vb = await page.locator('#viewer-canvas').boundingBox();
    const [cx, cy] = [vb.x + vb.width * 0.5, vb.y + vb.height * 0.8];
    await page.mouse.click(cx, cy);
    let wps = (await readTimeline(page)).constraints?.waypoints || [];
    check(wps.length === 1 && wps[0].time === 3, `a click on the ground adds a waypoint at 3 s (${JSON.stringify(wps)})`);
    const px = await page.evaluate(([x, y]) => window.stmc.viewer.project(x, y), [wps[0].x, wps[0].y]);
    check(Math.hypot(px[0] - cx, px[1] - cy) < 3, `where the click was (${px.map(Math.round)} vs ${cx},${cy})`);
    check(await page.evaluate(() => window.stmc.viewer.waypointGroup.children.length) === 3 &&
          await page.locator('.tl-ruler .tl-waypoint').count() === 1,
          'the viewer draws it (ring, post) and the path to it; a marker on the ruler');
    const ok = await submit('#btn-generate');
    check(ok.state === 'done' && ok.body.timeline.constraints?.waypoints?.[0]?.x === wps[0].x,
          `the waypoint is sent and the job succeeds (${ok.message})`);
    // One far from the start at 0.1 s is faster than 10 m/s: the server's refusal, plainly.
    await page.click('.tl-ruler .tl-waypoint');
    check(await page.locator('.tl-ruler .tl-waypoint').count() === 0, 'a click on its marker removes it');
    await scrubTo(0.1);
    await page.mouse.click(cx, vb.y + vb.height * 0.6);
    wps = (await readTimeline(page)).constraints?.waypoints || [];
    check(wps.length === 1 && Math.hypot(wps[0].x, wps[0].y) > 1.2, `a far waypoint at 0.1 s (${JSON.stringify(wps)})`);
    // The editor finds it itself (no request, so no 422 in the console), in the server's words.
    let posted = 0;
    const count = (r) => { if (r.method() === 'POST' && r.url().endsWith('/api/jobs')) posted++; };
    page.on('request', count);
    await page.click('#btn-generate');
    await page.waitForFunction(() => document.getElementById('progress').dataset.state === 'error');
    const listed = await page.$$eval('#problems li', (lis) => lis.map((li) => li.textContent));
    page.off('request', count);
    check(posted === 0 && listed.some((t) =>
              /Waypoint 1: reaching it from the start takes \d+\.\d m\/s; at most 10 m\/s/.test(t)),
          `too fast: listed in plain words, nothing sent (${posted} requests; ${listed.join(' | ')})`);
    await page.click('#btn-waypoint-mode');
  });
  await page.context().close();
  console.log(`  (the editing checks took ${((Date.now() - t0) / 1000).toFixed(1)} s)`);
}

// Takes (issue 24, item 5): Generate again keeps the earlier results; flipping between them
// changes the shown motion, the downloads and Regenerate's base; Keep and delete.
async function runTakes(browser, errors) {
  const t0 = Date.now();
  const page = await freshPage(browser, errors);
  await page.click('#options summary');
  await page.selectOption('#opt-sampler', 'ddim');
  await page.fill('#opt-steps', args.steps);
  await page.click('#options summary');
  await loadExample(page, 'Walk, then run');
  const nTakes = () => page.evaluate(() => window.stmc.app.takes.length);
  const submit = async (button) => {
    const n = await nTakes();
    const [req] = await Promise.all([
      page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/jobs'), {timeout: 10000}),
      page.click(button)]);
    const res = await (await req.response()).json();
    await page.waitForFunction((n) => window.stmc.app.takes.length > n && !window.stmc.app.job ||
                                      document.getElementById('progress').dataset.state === 'error',
                               n, {timeout: 120000});
    return {body: req.postDataJSON(), id: res.id};
  };
  const shown = () => page.evaluate(() => ({id: window.stmc.app.result?.id,
                                            frame: JSON.stringify(window.stmc.viewer.motion?.joints[40])}));
  const labels = () => page.$$eval('#takes-list .take-show',
                                   (bs) => bs.map((b) => `${b.textContent}${b.getAttribute('aria-pressed') === 'true' ? '*' : ''}`));
  const motionOf = async (id) => (await fetch(`${args.url}/api/jobs/${id}/result?format=json`)).json();
  const takes = {};
  await section('takes', async () => {
    check(await page.inputValue('#opt-seed') === '0' && !(await page.isChecked('#opt-seed-fixed')),
          'the seed starts at 0, not fixed');
    check(await page.isHidden('#takes'), 'no takes list before a result');
    takes.a = await submit('#btn-generate');
    check(takes.a.body.options.seed === 0 && await page.inputValue('#opt-seed') === '1',
          `Generate sends seed 0 and the field moves on to 1 (${await page.inputValue('#opt-seed')})`);
    takes.b = await submit('#btn-generate');
    check(takes.b.body.options.seed === 1, `Generate again sends a new seed (${takes.b.body.options.seed})`);
    let l = await labels();
    check(JSON.stringify(l) === JSON.stringify(['Take 1 · seed 0', 'Take 2 · seed 1*']),
          `two takes listed, the new one shown (${l.join(', ')})`);
    const s2 = await shown();
    check(s2.id === takes.b.id, 'the viewer shows take 2');
    await page.click('#takes-list .take-show >> nth=0');
    const s1 = await shown();
    const [m1, m2] = [await motionOf(takes.a.id), await motionOf(takes.b.id)];
    check(s1.id === takes.a.id && s1.frame !== s2.frame && s1.frame === JSON.stringify(m1.joints[40]) &&
          s2.frame === JSON.stringify(m2.joints[40]),
          'flipping to take 1 changes the shown motion (frame 40 is take 1\'s, not take 2\'s)');
    check((await labels())[0].endsWith('*'), 'take 1 is marked as shown (aria-pressed)');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#dl-json')]);
    const dlPath = path.join(args.out, 'take1.json');
    await dl.saveAs(dlPath);
    const got = JSON.parse(fs.readFileSync(dlPath, 'utf8'));
    check(JSON.stringify(got.joints[40]) === s1.frame && dl.suggestedFilename() === 'walk-then-run-take1.json',
          `the download follows the shown take (${dl.suggestedFilename()}, frame 40 is take 1's)`);
    // The downloads are buttons (no href to copy or middle-click past the export fallback);
    // the BVH one fetches the shown take's job.
    const bvhGet = page.waitForRequest((r) => r.url().includes('/result?format=bvh'), {timeout: 10000});
    const [bvhDl] = await Promise.all([page.waitForEvent('download'), page.click('#dl-bvh')]);
    check((await bvhGet).url().includes(`/api/jobs/${encodeURIComponent(takes.a.id)}/`) &&
          bvhDl.suggestedFilename() === 'walk-then-run-take1.bvh' &&
          await page.evaluate(() => document.querySelectorAll('[href*="/api/jobs/"]').length) === 0 &&
          await page.evaluate(() => document.getElementById('dl-bvh').tagName) === 'BUTTON',
          `so do the other downloads: buttons, no href to a job (${bvhDl.suggestedFilename()})`);
    // The keyboard: → on a take's button shows the next one.
    await page.focus('#takes-list .take-show >> nth=0');
    await page.keyboard.press('ArrowRight');
    check((await shown()).id === takes.b.id &&
          await page.evaluate(() => document.activeElement.textContent) === 'Take 2 · seed 1',
          'ArrowRight on the takes list shows take 2 and moves the focus there');
    await page.keyboard.press('ArrowLeft');
    check((await shown()).id === takes.a.id, 'ArrowLeft goes back to take 1');
    check(await page.getAttribute('#takes', 'aria-label') === 'Takes' &&
          await page.getAttribute('#takes-list .take-delete >> nth=0', 'aria-label') === 'Delete Take 1 · seed 0',
          'the takes list and its delete buttons are labelled');
    // Regenerate works on the shown take; with the seed fixed it stays.
    await page.click('#options summary');
    await page.check('#opt-seed-fixed');
    await page.click('#options summary');
    takes.c = await submit('#btn-regen');
    check(takes.c.body.options.base_job === takes.a.id && takes.c.body.options.seed === 2 &&
          await page.inputValue('#opt-seed') === '2',
          `Regenerate's base_job is the shown take; a fixed seed stays (${JSON.stringify(takes.c.body.options)})`);
    l = await labels();
    check(l.length === 3 && l[2] === 'Take 3 · seed 2*', `the regenerated motion is take 3 (${l.join(', ')})`);
    // Delete: the × of the shown take 3; Delete on take 2's button.
    await page.click('#takes-list .take-delete >> nth=2');
    l = await labels();
    check(JSON.stringify(l) === JSON.stringify(['Take 1 · seed 0', 'Take 2 · seed 1*']) &&
          (await shown()).id === takes.b.id, `× deletes a take, the next one is shown (${l.join(', ')})`);
    await page.focus('#takes-list .take-show >> nth=1');
    await page.keyboard.press('Delete');
    l = await labels();
    check(JSON.stringify(l) === JSON.stringify(['Take 1 · seed 0*']) && (await shown()).id === takes.a.id &&
          await page.locator('.strip').count() === 2,
          `Delete on a take's button deletes the take, not the strips (${l.join(', ')})`);
    takes.d = await submit('#btn-generate');
  });

  // The project file: Save, a reload, Open in a fresh page, a broken file; local storage's limit.
  let page2 = page;
  await section('project', async () => {
    const {strip} = await helpers(page);
    await page.fill('#project-name', 'my walk');
    await page.press('#project-name', 'Enter');
    await page.locator('#project-name').blur();
    const dlName = (await Promise.all([page.waitForEvent('download'), page.click('#dl-bvh')]))[0].suggestedFilename();
    check(dlName === 'my-walk-take2.bvh', `downloads are named after the project (${dlName})`);
    await strip('running forward').locator('.strip-lock').click();
    await page.click('#options summary');
    await page.check('#opt-loop');
    await page.click('#options summary');
    await page.click('#btn-pin-pose');  // a keyframe at the playhead
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#btn-save-project')]);
    const file = path.join(args.out, 'my-walk.stmc.json');
    await dl.saveAs(file);
    const saved = JSON.parse(fs.readFileSync(file, 'utf8'));
    check(dl.suggestedFilename() === 'my-walk.stmc.json', `Save names the file after the project (${dl.suggestedFilename()})`);
    check(saved.format === 'stmc-project' && saved.timeline.tracks[0].intervals.length === 2 &&
          JSON.stringify(saved.locks) === '[[0,1]]' && saved.timeline.loop === true &&
          saved.timeline.constraints?.keyframes?.length === 1 && saved.name === 'my walk',
          `the file has the 2-strip timeline with its lock, loop and keyframe (${JSON.stringify(saved.locks)})`);
    check(saved.options.sampler === 'ddim' && saved.options.steps === Number(args.steps) &&
          saved.options.seed_fixed === true && saved.options.seed === 2,
          `and the options (${JSON.stringify(saved.options)})`);
    check(saved.takes.length === 2 && saved.takes[0].job_id === takes.a.id && saved.takes[1].job_id === takes.d.id &&
          saved.takes[0].seed === 0 && saved.takes[1].seed === 2 && saved.takes[0].options.steps === Number(args.steps) &&
          JSON.stringify(saved.takes[0].motion.joints[40]) === JSON.stringify((await motionOf(takes.a.id)).joints[40]),
          'and both takes: job ids, seeds, options and the server\'s motion JSON');

    // A reload: the same state.
    const before = await page.evaluate(() => ({tl: window.stmc.timelineJson(), shown: window.stmc.app.result.id,
                                               frame: JSON.stringify(window.stmc.viewer.motion.joints[40])}));
    await page.reload();
    await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
    const after = await page.evaluate(() => ({tl: window.stmc.timelineJson(), shown: window.stmc.app.result?.id,
                                              frame: JSON.stringify(window.stmc.viewer.motion?.joints[40]),
                                              locks: window.stmc.app.tl.tracks[0].strips.map((x) => !!x.locked)}));
    check(JSON.stringify(after.tl) === JSON.stringify(before.tl) && JSON.stringify(after.locks) === '[false,true]',
          'after a reload the timeline is back (texts, times, loop, keyframe, name, the lock)');
    check(await page.inputValue('#opt-sampler') === 'ddim' && await page.inputValue('#opt-steps') === args.steps &&
          await page.inputValue('#opt-seed') === '2' && await page.isChecked('#opt-seed-fixed') &&
          await page.inputValue('#project-name') === 'my walk', 'and the options and the name');
    check(JSON.stringify(await labels()) === JSON.stringify(['Take 1 · seed 0', 'Take 2 · seed 2*']) &&
          after.shown === before.shown && after.frame === before.frame,
          `and the takes, the shown one in the viewer (${(await labels()).join(', ')})`);

    // Open in a fresh page whose local storage holds 200 kB only: the takes are there and play;
    // they do not fit in the storage, so a reload brings back the timeline and the options only.
    const ctx = await browser.newContext({viewport: {width: 1400, height: 860}});
    await ctx.addInitScript(() => {
      const set = Storage.prototype.setItem;
      Storage.prototype.setItem = function(k, v) {
        if (String(v).length > 200000) throw new DOMException('quota', 'QuotaExceededError');
        return set.call(this, k, v);
      };
    });
    page2 = await ctx.newPage();
    page2.on('pageerror', (e) => errors.push(e.message));
    page2.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
    await page2.goto(args.url + '/');
    await page2.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
    await page2.setInputFiles('#project-file', file);
    await page2.waitForFunction(() => window.stmc.app.takes.length === 2, null, {timeout: 10000});
    const t1 = await page2.evaluate(() => window.stmc.app.playback.t);
    await page2.waitForTimeout(500);
    const opened = await page2.evaluate(() => ({t: window.stmc.app.playback.t, playing: window.stmc.app.playback.playing,
                                                shown: window.stmc.app.result?.id, strips: window.stmc.timelineJson().tracks[0].intervals.length,
                                                frame: JSON.stringify(window.stmc.viewer.motion?.joints[40])}));
    check(opened.shown === takes.d.id && opened.strips === 2 && opened.frame === before.frame,
          'Open in a fresh page: the timeline and both takes, the saved shown take in the viewer');
    check(opened.playing && opened.t > t1 && !(await page2.isDisabled('#btn-play')),
          `and it plays (${t1.toFixed(2)} -> ${opened.t.toFixed(2)} s)`);
    await page2.click('#takes-list .take-show >> nth=0');
    check(await page2.evaluate(() => JSON.stringify(window.stmc.viewer.motion.joints[40])) ===
          JSON.stringify(saved.takes[0].motion.joints[40]), 'its other take shows too');
    check(/do not fit in the browser's storage/.test(await page2.textContent('#storage-note')) &&
          await page2.isVisible('#storage-note'), 'the motions over the storage limit: said');
    await page2.reload();
    await page2.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
    check(await page2.evaluate(() => window.stmc.app.takes.length) === 0 &&
          await page2.evaluate(() => window.stmc.timelineJson().tracks[0].intervals.length) === 2 &&
          await page2.inputValue('#opt-steps') === args.steps &&
          /did not fit/.test(await page2.textContent('#job-message')),
          `after a reload there: the timeline and options, no takes, and why (${await page2.textContent('#job-message')})`);
    // A broken file: a plain message naming what is wrong, nothing changes.
    const bad = JSON.parse(JSON.stringify(saved));
    bad.takes[1].motion.joints = 'x';
    const badFile = path.join(args.out, 'broken.stmc.json');
    fs.writeFileSync(badFile, JSON.stringify(bad));
    await page2.setInputFiles('#project-file', badFile);
    await page2.waitForFunction(() => document.getElementById('progress').dataset.state === 'error');
    const msg = await page2.textContent('#job-message');
    check(/^"broken\.stmc\.json" cannot be opened: Take 2: the motion has no "joints"/.test(msg) &&
          await page2.evaluate(() => window.stmc.app.takes.length) === 0,
          `a broken file: a plain message naming what is wrong (${msg})`);
    fs.writeFileSync(badFile, '{"format": "stmc-project", "version": 1, ');
    await page2.setInputFiles('#project-file', badFile);
    await page2.waitForFunction(() => /not JSON/.test(document.getElementById('job-message').textContent));
    const msg2 = await page2.textContent('#job-message');
    const still = await page2.evaluate(() => window.stmc.timelineJson());
    check(/^"broken\.stmc\.json" cannot be opened: it is not JSON \(/.test(msg2) &&
          still.name === 'my walk' && still.tracks[0].intervals.length === 2,
          `a file that is not JSON: said so, the timeline unchanged (${msg2})`);
    await ctx.close();
  });

  await section('keep', async () => {
    await page.click('#takes-list .take-show >> nth=0');
    await page.click('#btn-keep-take');
    const l = await labels();
    check(JSON.stringify(l) === JSON.stringify(['Take 1 · seed 0*']) && (await shown()).id === takes.a.id,
          `Keep deletes the other takes (${l.join(', ')})`);
  });
  await page.context().close();
  console.log(`  (the takes checks took ${((Date.now() - t0) / 1000).toFixed(1)} s)`);
}

main().catch((e) => {
  console.error(`FAIL: ${e.stack || e.message}`);
  process.exit(1);
});

// Track header controls (issue 24): mute and solo decide which tracks go to the server (said on
// the track), and a track moves up / down by keyboard, undoably.
async function runTracks(browser, errors) {
  const page = await freshPage(browser, errors);
  await loadExample(page, 'Walk, look, punch (3 tracks)');
  const sentNames = () => page.evaluate(() => window.stmc.sentJson().tracks.map((t) => t.name));
  const names = () => page.$$eval('.tl-track .tl-track-name', (is) => is.map((i) => i.value));
  await section('mute and solo', async () => {
    check(JSON.stringify(await sentNames()) === '["legs","head","arms"]', 'every track is sent');
    const plan = page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/plan'),
                                     {timeout: 10000});
    await page.click('.tl-track >> nth=1 >> .tl-mute');
    const body = (await plan).postDataJSON();
    const planTracks = (body.timeline || body).tracks.map((t) => t.name);
    check(JSON.stringify(planTracks) === '["legs","arms"]',
          `/api/plan gets no muted track (${planTracks})`);
    check(await page.getAttribute('.tl-track >> nth=1 >> .tl-mute', 'aria-pressed') === 'true',
          'the mute button is pressed');
    check(await page.locator('.tl-track >> nth=1 >> .tl-not-sent').innerText() === 'muted: not sent',
          'the muted track says it is not sent');
    check(JSON.stringify(await sentNames()) === '["legs","arms"]', 'the muted track is not sent');
    check((await page.evaluate(() => window.stmc.timelineJson().tracks.length)) === 3,
          'Export JSON keeps the muted track');
    await page.click('.tl-track >> nth=2 >> .tl-solo');
    check(JSON.stringify(await sentNames()) === '["arms"]', 'solo: only the soloed track is sent');
    check(await page.locator('.tl-track >> nth=0 >> .tl-not-sent').innerText() === 'not soloed: not sent',
          'a track that is not soloed says so');
    await page.keyboard.press('Control+z');
    await page.keyboard.press('Control+z');
    check(JSON.stringify(await sentNames()) === '["legs","head","arms"]' &&
          await page.locator('.tl-not-sent').count() === 0, 'undo takes back solo and mute');
  });
  await section('reorder tracks by keyboard', async () => {
    check(await page.isDisabled('.tl-track >> nth=0 >> .tl-move-up') &&
          await page.isDisabled('.tl-track >> nth=2 >> .tl-move-down'), 'no move past either end');
    await page.focus('.tl-track >> nth=0 >> .tl-move-down');
    await page.keyboard.press('Enter');
    check(JSON.stringify(await names()) === '["head","legs","arms"]', 'Enter moves a track down');
    check(await page.evaluate(() => document.activeElement.closest('.tl-track')
                                    ?.querySelector('.tl-track-name').value) === 'legs',
          'the focus stays with the moved track');
    await page.keyboard.press('Enter');
    check(JSON.stringify(await names()) === '["head","arms","legs"]', 'and again');
    check(await page.evaluate(() => document.activeElement.classList.contains('tl-move-up')),
          'at the bottom the focus goes to its up button');
    check(JSON.stringify(await sentNames()) === '["head","arms","legs"]', 'the sent order follows');
    await page.keyboard.press('Control+z');
    check(JSON.stringify(await names()) === '["head","legs","arms"]', 'Ctrl+Z undoes a move');
  });
  // Mute and solo are kept in the project file and across reloads; an older file without them
  // opens with every track sent.
  await section('mute and solo saved', async () => {
    await loadExample(page, 'Walk, look, punch (3 tracks)');
    await page.click('.tl-track >> nth=0 >> .tl-mute');
    await page.click('.tl-track >> nth=2 >> .tl-solo');
    const state = () => page.evaluate(() => [...document.querySelectorAll('.tl-track')].map((r) =>
        `${r.querySelector('.tl-track-name').value}:${r.querySelector('.tl-mute').getAttribute('aria-pressed')}` +
        `:${r.querySelector('.tl-solo').getAttribute('aria-pressed')}:${r.querySelector('.tl-not-sent')?.textContent || 'sent'}`));
    const want = JSON.stringify(['legs:true:false:muted: not sent', 'head:false:false:not soloed: not sent',
                                 'arms:false:true:sent']);
    check(JSON.stringify(await state()) === want && JSON.stringify(await sentNames()) === '["arms"]',
          `legs muted, arms soloed (${(await state()).join(', ')})`);
    await axeAudit(page, 'with a track muted and one soloed');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#btn-save-project')]);
    const file = path.join(args.out, 'mute-solo.stmc.json');
    await dl.saveAs(file);
    const saved = JSON.parse(fs.readFileSync(file, 'utf8'));
    check(JSON.stringify(saved.muted) === '[0]' && JSON.stringify(saved.solo) === '[2]',
          `the project file has them ("muted": ${JSON.stringify(saved.muted)}, "solo": ${JSON.stringify(saved.solo)})`);
    await page.reload();
    await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
    check(JSON.stringify(await state()) === want && JSON.stringify(await sentNames()) === '["arms"]',
          `after a reload: the same mute and solo (${(await state()).join(', ')})`);
    const other = await freshPage(browser, errors);
    await other.setInputFiles('#project-file', file);
    await other.waitForFunction(() => /project opened/.test(document.getElementById('progress-label').textContent));
    const opened = await other.evaluate(() => [...document.querySelectorAll('.tl-track')].map((r) =>
        `${r.querySelector('.tl-track-name').value}:${r.querySelector('.tl-mute').getAttribute('aria-pressed')}` +
        `:${r.querySelector('.tl-solo').getAttribute('aria-pressed')}:${r.querySelector('.tl-not-sent')?.textContent || 'sent'}`));
    check(JSON.stringify(opened) === want &&
          JSON.stringify(await other.evaluate(() => window.stmc.sentJson().tracks.map((t) => t.name))) === '["arms"]',
          `Open in a fresh page: the same mute and solo (${opened.join(', ')})`);
    // An older editor's file (no "muted", "solo"): every track sent.
    delete saved.muted;
    delete saved.solo;
    const oldFile = path.join(args.out, 'old.stmc.json');
    fs.writeFileSync(oldFile, JSON.stringify(saved));
    await other.setInputFiles('#project-file', oldFile);
    await other.waitForFunction(() => /Opened "old\.stmc\.json"/.test(document.getElementById('job-message').textContent));
    check(JSON.stringify(await other.evaluate(() => window.stmc.sentJson().tracks.map((t) => t.name))) ===
          '["legs","head","arms"]' && await other.locator('.tl-mute[aria-pressed="true"], .tl-solo[aria-pressed="true"]').count() === 0,
          'a project file without them (an older editor\'s) opens, every track sent');
    await other.context().close();
  });
  await page.context().close();
}

// Per-strip blend-in / out (issue 24): the engine has one transition overlap for the whole
// timeline, so the inspector shows the one that applies, read-only, says where it is set and
// why; changing it in Options changes what the inspector shows, /api/plan and the job get.
async function runTransitions(browser, errors) {
  const page = await freshPage(browser, errors);
  await loadExample(page, 'Walk, then run');
  const {strip} = await helpers(page);
  await section('blend in / out: the timeline\'s overlap', async () => {
    await strip('running forward').click();
    const shown = async () => ({value: await page.textContent('#strip-transition'),
                                note: await page.textContent('#strip-transition-note')});
    const t0 = await shown();
    check(t0.value === '0.5 s (10 frames)' && /whole timeline, set in Options → Transition overlap/.test(t0.note) &&
          /no blend-in or blend-out of its own/.test(t0.note),
          `the inspector shows the blend that applies and where it is set (${t0.value}: ${t0.note})`);
    check(await page.locator('#inspector .transition').locator('input, textarea, select').count() === 0 &&
          await page.getAttribute('#strip-transition', 'aria-describedby') === 'strip-transition-note',
          'read-only there (no field), the sentence describing it');
    await page.click('#btn-edit-overlap');
    check(await page.evaluate(() => document.getElementById('options').open &&
                                    document.activeElement?.id === 'opt-overlap'),
          '"Change in Options" opens Options at the overlap field');
    const plan = page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/plan'),
                                     {timeout: 10000});
    await page.keyboard.type('1');
    await page.keyboard.press('Tab');
    const t1 = await shown();
    check(t1.value === '1 s (20 frames)', `an overlap of 1 s in Options: the inspector shows it (${t1.value})`);
    const pb = (await plan).postDataJSON();
    check(pb.overlap === 1, `and /api/plan gets it (${pb.overlap})`);
    await page.selectOption('#opt-sampler', 'ddim');
    await page.fill('#opt-steps', args.steps);
    await page.click('#options summary');
    const [req] = await Promise.all([
      page.waitForRequest((r) => r.method() === 'POST' && r.url().endsWith('/api/jobs'), {timeout: 10000}),
      page.click('#btn-generate')]);
    const body = req.postDataJSON();
    check(body.options.overlap === 1, `Generate sends the overlap (options.overlap ${body.options.overlap})`);
    await page.waitForFunction(() => window.stmc.app.takes.length === 1 && !window.stmc.app.job ||
                                     document.getElementById('progress').dataset.state === 'error',
                               null, {timeout: 120000});
    check(await page.getAttribute('#progress', 'data-state') === 'done',
          `and the job with it is done (${await page.textContent('#job-message')})`);
    await strip('walking forward').click();
    check((await shown()).value === '1 s (20 frames)', 'every strip shows the same blend');
  });
  await page.context().close();
}

// A saved take's downloads after a server restart (issue 24): generate, save the project, open
// it on a second server (a restarted one: none of the first one's jobs): its BVH and GLB come
// from POST /api/export with the take's motion JSON, after the job's own URL answered 404.
async function runRestartedServer(browser, errors) {
  if (!args.stmc) {
    check(false, 'a second server for the restart test (--stmc, --model, --web)');
    return;
  }
  const file = path.join(args.out, 'restart.stmc.json');
  await section('generate and save a project', async () => {
    const page = await freshPage(browser, errors);
    await page.click('#options summary');
    await page.selectOption('#opt-sampler', 'ddim');
    await page.fill('#opt-steps', args.steps);
    await page.click('#options summary');
    await loadExample(page, 'Walk, then run');
    await page.click('#btn-generate');
    await page.waitForFunction(() => window.stmc.app.takes.length === 1 && !window.stmc.app.job ||
                                     document.getElementById('progress').dataset.state === 'error',
                               null, {timeout: 120000});
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#btn-save-project')]);
    await dl.saveAs(file);
    await page.context().close();
  });
  const saved = JSON.parse(fs.readFileSync(file, 'utf8'));
  const take = saved.takes[saved.shown];
  check(saved.takes.length === 1 && take.motion.joints.length > 100,
        `a project with a take saved (${take.motion.joints.length} frames, job ${take.job_id})`);
  const srv = await startServer();
  try {
    const probe = await fetch(`${srv.url}/api/export?format=bvh`, {method: 'POST', body: '{}'});
    const probeText = await probe.text();
    if (probe.status === 404 && /no such endpoint/.test(probeText)) {
      // An stmc older than POST /api/export: said plainly, not counted (STMC_E2E_REQUIRE_EXPORT=1
      // makes it a failure).
      const msg = `the server ${args.stmc} has no POST /api/export: the restarted-server download test needs a newer stmc`;
      if (process.env.STMC_E2E_REQUIRE_EXPORT === '1') check(false, msg);
      else console.log(`  SKIPPED  ${msg}`);
      return;
    }
    const context = await browser.newContext({viewport: {width: 1400, height: 860}, acceptDownloads: true});
    const page = await context.newPage();
    page.on('pageerror', (e) => errors.push(e.message));
    // The job's own URL answers 404 on this server (it has no such job): the one console error
    // expected, as the browser logs every 4xx answer.
    page.on('console', (m) => {
      if (m.type() !== 'error') return;
      if (/status of 404/.test(m.text()) && m.location().url.includes(`/api/jobs/${take.job_id}/result`)) return;
      errors.push(`console: ${m.text()}`);
    });
    const answers = [];
    page.on('response', (r) => {
      const u = new URL(r.url());
      if (u.pathname.startsWith('/api/jobs/') || u.pathname === '/api/export') {
        answers.push(`${r.request().method()} ${u.pathname.replace(take.job_id, 'ID')}${u.search} ${r.status()}`);
      }
    });
    await page.goto(srv.url + '/');
    await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
    await section('downloads of a saved take after a restart', async () => {
      await page.setInputFiles('#project-file', file);
      await page.waitForFunction(() => window.stmc.app.takes.length === 1, null, {timeout: 10000});
      check(await page.evaluate(() => window.stmc.app.result?.id) === take.job_id,
            `on a restarted server the saved project shows its take (job ${take.job_id}, unknown there)`);
      const [dl] = await Promise.all([page.waitForEvent('download', {timeout: 20000}), page.click('#dl-bvh')]);
      const bvhPath = path.join(args.out, 'restarted.bvh');
      await dl.saveAs(bvhPath);
      const bvh = fs.readFileSync(bvhPath, 'utf8');
      const frames = Number((bvh.match(/Frames:\s*(\d+)/) || [])[1]);
      const want = take.motion.n_frames ?? take.motion.joints.length;
      check(bvh.startsWith('HIERARCHY') && /MOTION/.test(bvh) && frames === want && take.motion.joints.length === want,
            `its BVH downloads, valid, with the take's ${want} frames (${dl.suggestedFilename()}: ${frames} frames)`);
      const n = bvh.split('\n').filter((l) => /^-?\d/.test(l.trim())).length;
      check(n === want, `one line of channels per frame (${n})`);
      check(JSON.stringify(answers) === JSON.stringify(['GET /api/jobs/ID/result?format=bvh 404',
                                                        'POST /api/export?format=bvh 200']),
            `by the job first, then POST /api/export with the take's motion (${answers.join(', ')})`);
      // Nothing on the page links to a job this server does not have (a copied or middle-clicked
      // link would bypass the export fallback): the downloads are buttons.
      const jobLinks = await page.evaluate(() => [...document.querySelectorAll('[href]')]
          .map((e) => e.getAttribute('href')).filter((h) => h.includes('/api/jobs/')));
      check(jobLinks.length === 0 && await page.evaluate(() =>
                ['bvh', 'glb', 'npz', 'json'].every((f) => document.getElementById(`dl-${f}`).tagName === 'BUTTON')),
            `no element's href points at a job of the first server (${jobLinks.join(', ') || 'none'}): the downloads are buttons`);
      const [glb] = await Promise.all([page.waitForEvent('download', {timeout: 20000}), page.click('#dl-glb')]);
      const glbPath = path.join(args.out, 'restarted.glb');
      await glb.saveAs(glbPath);
      check(fs.readFileSync(glbPath).subarray(0, 4).toString('latin1') === 'glTF',
            `and its GLB (${glb.suggestedFilename()})`);
    });
    await context.close();
  } finally {
    srv.stop();
  }
}

// Starts another `stmc serve` (a free port) like web_e2e.sh does; {url, stop}.
function startServer() {
  return new Promise((resolve, reject) => {
    const p = spawn(args.stmc, ['serve', '--host', '127.0.0.1', '--port', '0', '--model', args.model,
                                '--web', args.web], {stdio: ['ignore', 'pipe', 'pipe']});
    let log = '';
    const timer = setTimeout(() => { p.kill(); reject(new Error(`no URL from the second server: ${log}`)); }, 60000);
    const read = (d) => {
      log += d;
      const m = log.match(/http:\/\/127\.0\.0\.1:\d+/);
      if (m) {
        clearTimeout(timer);
        resolve({url: m[0], stop: () => p.kill()});
      }
    };
    p.stdout.on('data', read);
    p.stderr.on('data', read);
    p.on('exit', (code) => { clearTimeout(timer); reject(new Error(`the second server exited (${code}): ${log}`)); });
  });
}

// The mouse flow at one window size (SIZES): a fresh page, three strips on three tracks built
// with double-clicks, typing and the inspector's part buttons, the Options (DDIM, few steps),
// Generate, play, scrub, the four motion downloads. At each step the controls it uses must be
// in the window or reachable by scrolling, the inspector and the Options panel too, and the
// strips must not run under the track-name column.
async function runMouseFlow(browser, errors, [width, height]) {
  const at = `at ${width}x${height}`;
  const context = await browser.newContext({viewport: {width, height}, acceptDownloads: true});
  const page = await context.newPage();
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  await page.goto(args.url + '/');
  await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
  const seen = async (sels, what, opts) => {
    const bad = await unreachable(page, sels, opts);
    check(bad.length === 0, `${at} ${what} (${bad.join('; ')})`);
  };
  await section(`mouse flow ${at}`, async () => {
    await seen(['.topbar button', '.topbar select', '.topbar input:not([hidden])', '#options summary',
                '#btn-add-track', '#btn-zoom-fit', '#btn-zoom-in', '#btn-zoom-out', '#snap-grid',
                '#btn-split', '#btn-play', '#scrub', '.downloads .dl', '.tl-track .tl-head button',
                '.tl-track .tl-track-name', '.tl-track .tl-lane', '#inspector'],
               'every control of the empty editor is in the window or scrollable to');
    await page.click('#btn-add-track');
    const {lane, xAt, typePrompt, togglePart, settle} = await helpers(page);
    // Scrolled into view first (the timeline scrolls up and down at a small size; only
    // vertically: the lane starts at 0 s, right of the sticky track names), as a user would.
    const laneAt = async (i) => {
      await page.evaluate((i) => {
        const root = document.getElementById('timeline');
        const r = document.querySelectorAll('.tl-track .tl-lane')[i].getBoundingClientRect();
        const c = root.getBoundingClientRect();
        const ruler = document.querySelector('.tl-ruler-row').offsetHeight;
        if (r.bottom > c.top + root.clientHeight) root.scrollTop += r.bottom - c.top - root.clientHeight;
        else if (r.top < c.top + ruler) root.scrollTop -= c.top + ruler - r.top;
      }, i);
      return lane(i);
    };
    const add = async (i, t, text, part) => {
      const b = await laneAt(i);
      if (t === null) await page.locator('.tl-track .tl-add-strip').nth(i).click();
      else await page.mouse.dblclick(xAt(b, t), b.y + b.height / 2);
      await typePrompt(text);
      await seen(['#inspector #strip-text', '#strip-parts .part'],
                 `the inspector of "${text}" is in the window or scrollable to`);
      await togglePart(part);
    };
    await add(0, 0.0, 'walking forward', 'legs');
    // The second on Track 1 by its + button (after its last strip: 2 s), not a double-click
    // on the first strip's end.
    await add(0, null, 'running forward', 'legs');
    await add(2, 1.0, 'wave the right hand', 'right arm');
    await settle();
    // (An empty track is left out of the timeline sent.)
    const ivs = (await readTimeline(page)).tracks.map((t) => t.intervals.map((i) =>
        `${i.text} ${i.start}-${i.end}`).join(','));
    check(JSON.stringify(ivs) === '["walking forward 0-2,running forward 2-4","wave the right hand 1-3"]' &&
          await page.getAttribute('#problems', 'data-state') === 'ok',
          `${at} three strips built with the mouse, accepted (${ivs.join(' | ')})`);
    await page.click('#btn-zoom-fit');
    // (From the top: scrolled down, the sticky ruler covers the first track, as it should.)
    await page.evaluate(() => { document.getElementById('timeline').scrollTop = 0; });
    const over = await stripOverlaps(page);
    check(over.length === 0, `${at} strips and their labels clear of the track names (${over.join('; ')})`);
    await seen(['.strip', '.strip .strip-text'], 'every strip is in the window or scrollable to');
    await page.click('#options summary');
    await seen(['.options-panel', '.options-panel input', '.options-panel select'],
               'the Options panel is in the window or scrollable to');
    await page.selectOption('#opt-sampler', 'ddim');
    await page.fill('#opt-steps', args.steps);
    await page.click('#options summary');
    await page.click('#btn-generate');
    await page.waitForFunction(() => ['done', 'error'].includes(
        document.getElementById('progress').dataset.state), null, {timeout: 240000});
    check(await page.getAttribute('#progress', 'data-state') === 'done',
          `${at} generated (${await page.textContent('#progress-label')})`);
    await seen(['#btn-play', '#scrub', '.downloads .dl', '.take-show', '#btn-keep-take',
                '.tl-ruler'], 'the transport, downloads and takes are in the window or scrollable to');
    // Playing (it starts by itself): the time moves; pause; scrub on the ruler to 1 s.
    // (Waited for: software WebGL draws slowly on a loaded machine.)
    const t1 = Number(await page.inputValue('#scrub'));
    await page.waitForFunction((t1) => Number(document.getElementById('scrub').value) !== t1, t1,
                               {timeout: 5000}).catch(() => {});
    const t2 = Number(await page.inputValue('#scrub'));
    await page.click('#btn-play');
    check(t2 !== t1, `${at} it plays (${t1} -> ${t2} s)`);
    const h = await helpers(page);  // after Fit: its pixels per second
    const ruler = await h.box(page.locator('.tl-ruler'));
    await page.mouse.click(h.xAt(ruler, 1.0), ruler.y + ruler.height / 2);
    check(Math.abs(Number(await page.inputValue('#scrub')) - 1.0) < 0.06,
          `${at} a click on the ruler scrubs to 1 s (${await page.inputValue('#scrub')})`);
    for (const [id, magic] of [['bvh', 'HIERARCHY'], ['glb', 'glTF'], ['npz', 'PK'], ['json', '{']]) {
      const [dl] = await Promise.all([page.waitForEvent('download'), page.click(`#dl-${id}`)]);
      const file = path.join(args.out, `mouse-${width}.${id}`);
      await dl.saveAs(file);
      const head = fs.readFileSync(file).subarray(0, magic.length).toString('latin1');
      check(head === magic, `${at} ${id} download (${dl.suggestedFilename()}, starts "${head}")`);
    }
    await page.screenshot({path: path.join(args.out, `mouse-${width}x${height}.png`)});
    // The motion stays watchable with the takes row shown: the viewer at least 180 px tall and
    // 60% of the window's width less the inspector, the result's message over its lower third
    // at most, the header 100 px at most (three rows of buttons).
    const v = await page.evaluate(() => {
      const r = (s) => document.querySelector(s).getBoundingClientRect();
      const msg = document.getElementById('job-message');
      return {w: r('#viewer').width, h: r('#viewer').height, msg: msg.hidden ? 0 : r('#job-message').height,
              bar: r('.topbar').height};
    });
    check(v.h >= 180 && v.msg <= v.h / 3 && v.bar <= 100,
          `${at} the viewer is ${Math.round(v.w)}x${Math.round(v.h)} px, its message ` +
          `${Math.round(v.msg)} px tall, the header ${Math.round(v.bar)} px`);
    // The inspector of a selected strip, scrolled to its end, is whole or scrollable.
    await page.locator('.strip', {hasText: 'wave the right hand'}).click();
    await seen(['#inspector button', '#inspector input', '#inspector textarea',
                '#inspector select'], 'every control of the inspector is in the window or scrollable to',
               {optional: true});
  });
  await context.close();
}

// The user flows at each window size (SIZES), each on fresh pages.
async function runSizes(browser, errors) {
  for (const size of SIZES) {
    await runMouseFlow(browser, errors, size);
    await runKeyboardOnly(browser, errors, size);
  }
}

// The whole flow by keyboard only (issue 24): no pointer event after the page loads. Three
// strips, two takes, Save, reload, BVH — with Tab, Enter, typing and the shortcuts.
async function runKeyboardOnly(browser, errors, [width, height]) {
  const at = `at ${width}x${height}`;
  const context = await browser.newContext({viewport: {width, height},
                                            acceptDownloads: true});
  // Counts every real pointer press, on every load of the page.
  await context.addInitScript(() => {
    window.__pointerDowns = 0;
    document.addEventListener('pointerdown', (e) => { if (e.isTrusted) window.__pointerDowns++; },
                              true);
  });
  const page = await context.newPage();
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  await page.goto(args.url + '/');
  await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
  const key = (k) => page.keyboard.press(k);
  // Tab (wrapping round the page) until the focus is on `sel`; the focused control must then
  // be in the window or scrollable to (each one's problems are gathered in `hidden`).
  const hidden = [];
  const tabTo = async (sel) => {
    for (let i = 0; i < 400; i++) {
      if (await page.evaluate((sel) => !!document.activeElement?.matches(sel), sel)) {
        await page.evaluate(() => document.activeElement.setAttribute('data-e2e-focus', ''));
        hidden.push(...await unreachable(page, ['[data-e2e-focus]']).then((r) => r.map((x) => `${sel}: ${x}`)));
        await page.evaluate(() => document.querySelector('[data-e2e-focus]')?.removeAttribute('data-e2e-focus'));
        return;
      }
      await key('Tab');
    }
    throw new Error(`Tab never reached ${sel}`);
  };
  const settle = () => page.waitForFunction(() => !window.stmc.app.validation.pending, null,
                                            {timeout: 30000});
  const addPrompt = async (track, text) => {
    await tabTo(`.tl-add-strip[aria-label="Add a prompt to ${track}"]`);
    await key('Enter');
    await page.waitForFunction(() => document.activeElement?.id === 'strip-text');
    await page.keyboard.type(text);
    await key('Enter');
  };
  const nTakes = () => page.evaluate(() => window.stmc.app.takes.length);
  const generate = async () => {
    const n = await nTakes();
    await tabTo('#btn-generate');
    await key('Enter');
    await page.waitForFunction((n) => window.stmc.app.takes.length > n && !window.stmc.app.job ||
                                      document.getElementById('progress').dataset.state === 'error',
                               n, {timeout: 120000});
  };
  const pointerDowns = () => page.evaluate(() => window.__pointerDowns);
  await section(`keyboard only ${at}: build, generate twice, save, reload, BVH`, async () => {
    await addPrompt('Track 1', 'walking forward');
    await addPrompt('Track 1', 'running forward');
    await addPrompt('Track 2', 'wave the right hand');
    await settle();
    const texts = await page.evaluate(() => window.stmc.timelineJson().tracks
        .map((t) => t.intervals.map((i) => i.text).join(',')));
    check(JSON.stringify(texts) === '["walking forward,running forward","wave the right hand"]',
          `${at} three strips typed in by keyboard (${texts.join(' | ')})`);
    // Options: DDIM with few steps, by keyboard (a closed select steps with the arrows).
    await tabTo('#options summary');
    await key('Enter');
    await tabTo('#opt-sampler');
    for (let i = 0; i < 3; i++) await key('ArrowDown');
    await tabTo('#opt-steps');
    await page.keyboard.type(args.steps);
    check(await page.inputValue('#opt-sampler') === 'ddim' &&
          await page.inputValue('#opt-steps') === args.steps, `${at} options set by keyboard`);
    await generate();
    await generate();
    check(await nTakes() === 2, `${at} two takes generated by keyboard (${await nTakes()})`);
    await tabTo('#btn-save-project');
    const [saved] = await Promise.all([page.waitForEvent('download'), key('Enter')]);
    const savedPath = path.join(args.out, `keyboard-${width}.stmc.json`);
    await saved.saveAs(savedPath);
    const project = JSON.parse(fs.readFileSync(savedPath, 'utf8'));
    check(saved.suggestedFilename() === 'untitled.stmc.json' && project.takes?.length === 2,
          `${at} Save by keyboard: ${saved.suggestedFilename()} with ${project.takes?.length} takes`);
    check(await pointerDowns() === 0, `${at} no pointer press before the reload`);
    await page.reload();
    await page.waitForSelector('#server-status[data-state="ok"]', {timeout: 15000});
    await settle();
    check(await nTakes() === 2 &&
          (await page.evaluate(() => window.stmc.timelineJson().tracks.flatMap((t) => t.intervals)
              .length)) === 3, `${at} after the reload: the three strips and two takes`);
    await tabTo('#dl-bvh:enabled');
    const [dl] = await Promise.all([page.waitForEvent('download'), key('Enter')]);
    const bvhPath = path.join(args.out, `keyboard-${width}.bvh`);
    await dl.saveAs(bvhPath);
    check(fs.readFileSync(bvhPath, 'utf8').startsWith('HIERARCHY'),
          `${at} BVH exported by keyboard (${dl.suggestedFilename()})`);
    check(await pointerDowns() === 0, `${at} no pointer press after the reload`);
    check(hidden.length === 0, `${at} every control the keyboard reached was in the window or ` +
          `scrollable to (${hidden.join('; ')})`);
  });
  await context.close();
}
