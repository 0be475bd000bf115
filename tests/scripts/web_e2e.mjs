// End-to-end test of the web app against a running `stmc serve` (started by web_e2e.sh):
// playwright-core drives Debian's chromium headless. The timeline is built with clicks, drags
// and typing only (no JSON injected); the app's state is only read, to check what the UI did.
//   node web_e2e.mjs --url http://127.0.0.1:PORT --out DIR [--shots DIR] [--chromium PATH]
//                    [--steps N]
// Exit 0 = passed, 1 = a check failed (the message and a screenshot in DIR say which).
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

let checks = 0;
function check(cond, what) {
  if (!cond) throw new Error(`check failed: ${what}`);
  checks++;
  console.log(`  ok  ${what}`);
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
  page.on('console', (m) => {
    // The 422s of the validation checks are expected; anything else logged as an error is not.
    if (m.type() === 'error' && !m.text().startsWith('Failed to load resource')) {
      pageErrors.push(`console: ${m.text()}`);
    }
  });
  try {
    await run(page);
    check(pageErrors.length === 0, `no errors in the page (${pageErrors.join(' | ')})`);
  } catch (e) {
    await page.screenshot({path: path.join(args.out, 'failure.png')}).catch(() => {});
    console.error(`FAIL: ${e.message}`);
    if (pageErrors.length) console.error(`page errors: ${pageErrors.join('\n')}`);
    await browser.close();
    process.exit(1);
  }
  await browser.close();
  console.log(`web e2e: ${checks} checks passed`);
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
  const blank = await skeletonPixels(page);
  check(blank.w > 100 && blank.blue + blank.red < 20,
        `viewer has no skeleton before generating (${blank.blue + blank.red} coloured px)`);

  // Three tracks: two by default, one added.
  check(await page.locator('.tl-track').count() === 2, 'two tracks to start with');
  await page.click('#btn-add-track');
  check(await page.locator('.tl-track').count() === 3, '+ Track adds a track');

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
  const typePrompt = async (text) => {
    await page.waitForFunction(() => document.activeElement?.id === 'strip-text');
    await page.keyboard.type(text);
    await page.keyboard.press('Enter');
  };
  const togglePart = (part) => page.click(`#strip-parts .part[data-part="${part}"]`);
  const settle = () => page.waitForFunction(() => !window.stmc.app.validation.pending,
                                            null, {timeout: 30000});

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

  // 3. A strip at 7 s on track 1, no text yet: the server's message shows on that strip.
  b0 = await lane(0);
  await page.mouse.dblclick(xAt(b0, 7.0), b0.y + b0.height / 2);
  await settle();
  const errStrip = page.locator('.strip.has-error');
  check(await errStrip.count() === 1, 'a prompt without text is marked by the server\'s check');
  const errMsg = await errStrip.locator('.strip-msg').textContent();
  check(/text/i.test(errMsg), `the message is on the strip: "${errMsg}"`);
  await typePrompt('running forward');
  await togglePart('legs');
  //    Drag it left by 1.3 s: it stops at the end of "walking forward" (6 s), no gap.
  sb = await box(strip('running forward'));
  await drag(page, sb.x + sb.width / 2, sb.y + 10, sb.x + sb.width / 2 - 1.3 * pps, sb.y + 10);
  await settle();
  check(await page.locator('.strip.has-error').count() === 0, 'no server errors left');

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
  check(/feet slide \d/.test(await page.textContent('#progress-label')),
        'the status line gives the foot skating of the result');

  // The viewer draws the skeleton, and it moves while playing; so does the playhead.
  await page.waitForTimeout(300);
  const px1 = await skeletonPixels(page);
  check(px1.blue > 50 && px1.red > 50,
        `viewer canvas shows the skeleton (${px1.blue} blue, ${px1.red} red px of ${px1.w}x${px1.h})`);
  const head1 = await box(page.locator('.tl-playhead'));
  await page.waitForTimeout(800);
  const head2 = await box(page.locator('.tl-playhead'));
  const px2 = await skeletonPixels(page);
  check(head2.x > head1.x + 5, `playhead moves during playback (${head1.x} -> ${head2.x} px)`);
  check(px2.sig !== px1.sig, 'the skeleton moves during playback (canvas changed)');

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
  if (args.shots) await page.screenshot({path: path.join(args.shots, 'web_editor.png')});

  // Downloads: BVH of the motion and the timeline text.
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#dl-bvh')]);
  const bvhPath = path.join(args.out, 'motion.bvh');
  await dl.saveAs(bvhPath);
  const bvh = fs.readFileSync(bvhPath, 'utf8');
  const frames = Number((bvh.match(/Frames:\s*(\d+)/) || [])[1]);
  check(bvh.startsWith('HIERARCHY') && frames >= 150,
        `BVH download arrives (${dl.suggestedFilename()}, ${frames} frames)`);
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

main().catch((e) => {
  console.error(`FAIL: ${e.stack || e.message}`);
  process.exit(1);
});
