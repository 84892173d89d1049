// Browser checks of viewer.html, report.html and mc_report.html in headless Chromium
// (`node --test`, run by .ci/browser-check, which makes the pages first).
//
// Environment:
//   RVDOCK_RUN_DIR       a short run with viewer.html and report.html (required)
//   RVDOCK_CORRIDOR_DIR  the same run, its viewer.html written with one approach corridor
//   RVDOCK_MC_DIR        a campaign with mc_report.html
//   RVDOCK_PAPER_DIR     the paper run with viewer.html: its size and load time are printed
//   RVDOCK_BROWSER_OUT   where the screenshots go (default: the run directory)
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { pathToFileURL } from 'node:url';

import { launch, openPage } from './chromium.mjs';

const RUN = process.env.RVDOCK_RUN_DIR;
if (!RUN) throw new Error('RVDOCK_RUN_DIR is not set: .ci/browser-check makes the run and sets it');
const OUT = process.env.RVDOCK_BROWSER_OUT || RUN;
fs.mkdirSync(OUT, { recursive: true });
const url = (dir, file, hash = '') => pathToFileURL(path.join(dir, file)).href + hash;

/** trajectory.csv as rows of { t, id, x, y, z, pos_err } (the run's own header names). */
function trajectory(dir) {
  const [head, ...lines] = fs.readFileSync(path.join(dir, 'trajectory.csv'), 'utf8').trim().split('\n');
  const cols = head.split(',');
  const at = (name) => {
    const k = cols.indexOf(name);
    assert.ok(k >= 0, 'trajectory.csv has no column ' + name);
    return k;
  };
  const [t, id, x, y, z, e] = ['t_s', 'id', 'x_m', 'y_m', 'z_m', 'pos_err_m'].map(at);
  return lines.map((l) => {
    const c = l.split(',');
    return { t: Number(c[t]), id: Number(c[id]), x: Number(c[x]), y: Number(c[y]), z: Number(c[z]), posErr: Number(c[e]) };
  });
}

let browser;
before(async () => {
  browser = await launch();
});
after(async () => {
  await browser?.close();
});

async function openViewer(dir, problems, hash = '') {
  const page = await openPage(browser.context, url(dir, 'viewer.html', hash), problems);
  await page.waitForFunction(() => window.rvdockViewer && window.rvdockViewer.ready, null, { timeout: 60000 });
  return page;
}

/** The fraction of pixels that differ between two PNG screenshots, decoded by the page. */
async function pixelDifference(page, a, b) {
  return page.evaluate(async ([a, b]) => {
    const load = (b64) => new Promise((resolve, reject) => {
      const img = new Image();
      img.onload = () => resolve(img);
      img.onerror = () => reject(new Error('a screenshot did not decode'));
      img.src = 'data:image/png;base64,' + b64;
    });
    const [ia, ib] = await Promise.all([load(a), load(b)]);
    const pixels = (img) => {
      const c = document.createElement('canvas');
      c.width = img.width;
      c.height = img.height;
      const ctx = c.getContext('2d');
      ctx.drawImage(img, 0, 0);
      return ctx.getImageData(0, 0, c.width, c.height).data;
    };
    const pa = pixels(ia);
    const pb = pixels(ib);
    if (pa.length !== pb.length) return 1;
    let n = 0;
    for (let k = 0; k < pa.length; k += 4) {
      if (Math.abs(pa[k] - pb[k]) + Math.abs(pa[k + 1] - pb[k + 1]) + Math.abs(pa[k + 2] - pb[k + 2]) > 24) n += 1;
    }
    return n / (pa.length / 4);
  }, [a.toString('base64'), b.toString('base64')]);
}

test('viewer: bodies, positions at two times from trajectory.csv, screenshots that differ', async () => {
  const problems = [];
  const rows = trajectory(RUN);
  const ids = [...new Set(rows.map((r) => r.id))].sort((a, b) => a - b);
  const times = [...new Set(rows.map((r) => r.t))].sort((a, b) => a - b);
  const page = await openViewer(RUN, problems);
  const v = 'window.rvdockViewer';

  assert.equal(await page.evaluate(`${v}.bodyCount()`), ids.length + 1, 'the target and one body per servicer');
  const kinds = await page.evaluate(`${v}.bodies().map((b) => b.kind + ':' + b.id)`);
  assert.deepEqual(kinds, ['target:0', ...ids.map((id) => 'servicer:' + id)]);

  const shots = [];
  for (const frac of [0.2, 0.7]) {
    const t = times[Math.round(frac * (times.length - 1))];
    const got = await page.evaluate(`${v}.setTime(${t})`);
    assert.ok(Math.abs(got - t) < 1e-9, `setTime(${t}) returned ${got}`);
    const bodies = await page.evaluate(`${v}.bodies()`);
    assert.deepEqual(bodies[0].position, [0, 0, 0], 'the target sits at the LVLH origin');
    for (const id of ids) {
      const want = rows.find((r) => r.id === id && r.t === t);
      const b = bodies.find((x) => x.kind === 'servicer' && x.id === id);
      const err = Math.hypot(b.position[0] - want.x, b.position[1] - want.y, b.position[2] - want.z);
      assert.ok(err < 1e-3, `servicer ${id} at t = ${t} s is ${err} m from trajectory.csv`);
      const q = b.quaternion;
      assert.ok(Math.abs(Math.hypot(...q) - 1) < 1e-6, 'a unit attitude quaternion');
      const panel = await page.evaluate(`${v}.panel(${id})`);
      assert.match(panel.dist, / m$/);
      assert.ok(Math.abs(parseFloat(panel.dist) - want.posErr) <= 5e-4 + 1e-9,
        `servicer ${id}'s distance to its port at ${t} s: panel ${panel.dist}, trajectory.csv ${want.posErr}`);
    }
    const file = path.join(OUT, `viewer-t${t.toFixed(2)}.png`);
    shots.push(await page.screenshot({ path: file }));
  }
  const diff = await pixelDifference(page, shots[0], shots[1]);
  console.log(`viewer: ${(100 * diff).toFixed(2)} % of the pixels differ between the two times`);
  assert.ok(diff > 0.002, `the screenshots at two times differ in only ${(100 * diff).toFixed(3)} % of the pixels`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('viewer: events, scrubber, layers, playback, #t= address', async () => {
  const problems = [];
  const page = await openViewer(RUN, problems, '#t=1.25');
  const v = 'window.rvdockViewer';
  assert.equal(await page.evaluate(`${v}.time()`), 1.25, 'viewer.html#t=1.25 opens at 1.25 s');

  const events = await page.evaluate(`${v}.events()`);
  const approaches = events.filter((e) => e.kind === 'closest_approach');
  const n = (await page.evaluate(`${v}.data.servicers.length`));
  assert.equal(approaches.length, (n * (n - 1)) / 2, 'one closest approach per pair');
  const i = events.indexOf(events.find((e) => e.kind === 'closest_approach'));
  await page.selectOption('#events', String(i));
  assert.equal(await page.evaluate(`${v}.time()`), events[i].t_s, 'the event list jumps to the event');
  // At the closest approach the pair is as far apart as summary.json says (interpolated
  // between MPC samples; the summary's minimum is over integrator steps, so within the
  // distance travelled in one MPC step).
  const summary = JSON.parse(fs.readFileSync(path.join(RUN, 'summary.json'), 'utf8'));
  const pair = summary.servicer_pairs.find((p) => p.ids.join() === events[i].servicers.join());
  const bodies = await page.evaluate(`${v}.bodies()`);
  const [a, b] = pair.ids.map((id) => bodies.find((x) => x.id === id).position);
  const d = Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  assert.ok(Math.abs(d - pair.min_separation_m) < 0.02, `separation ${d} m at the event, summary ${pair.min_separation_m} m`);

  await page.locator('#scrub').fill('2.5');
  assert.ok(Math.abs((await page.evaluate(`${v}.time()`)) - 2.5) < 1e-9, 'the scrubber sets the time');

  const layers = await page.evaluate(`${v}.layers()`);
  for (const name of ['target', 'servicers', 'axes', 'trails', 'holding', 'cas', 'obstacles', 'corridors', 'lvlh']) {
    assert.equal(layers[name], true, `layer ${name} is on by default`);
  }
  await page.locator('#layers input[data-layer="trails"]').uncheck();
  assert.equal((await page.evaluate(`${v}.layers()`)).trails, false, 'the check box turns the trails off');
  await page.evaluate(`${v}.setLayer('trails', true)`);
  assert.ok(await page.locator('#layers input[data-layer="trails"]').isChecked());

  await page.evaluate(`${v}.setTime(0)`);
  // At 0.5× the 0.3 s of the wait take 0.6 s: the run (several seconds) is far from its end.
  await page.selectOption('#speed', '0.5');
  await page.click('#play');
  assert.equal(await page.evaluate(`${v}.isPlaying()`), true, 'the button plays');
  await page.waitForFunction(() => window.rvdockViewer.time() > 0.3, null, { timeout: 20000 });
  await page.click('#play');
  assert.equal(await page.evaluate(`${v}.isPlaying()`), false, 'the button pauses');
  const t = await page.evaluate(`${v}.time()`);
  await page.keyboard.press('ArrowRight');
  assert.ok((await page.evaluate(`${v}.time()`)) > t, 'the right arrow steps forward');
  await page.click('#focus');
  await page.screenshot({ path: path.join(OUT, 'viewer-target.png') });
  assert.deepEqual(problems, []);
  await page.close();
});

test('viewer: an approach corridor from the data is drawn', { skip: !process.env.RVDOCK_CORRIDOR_DIR }, async () => {
  const dir = process.env.RVDOCK_CORRIDOR_DIR;
  const problems = [];
  const page = await openViewer(dir, problems);
  const v = 'window.rvdockViewer';
  const withCorridor = await page.evaluate(`${v}.data.servicers.filter((s) => s.corridor).length`);
  assert.ok(withCorridor >= 1, 'the data carry a corridor');
  assert.equal(await page.evaluate(`${v}.corridorCount()`), withCorridor);
  await page.evaluate(`${v}.fitTarget()`);
  const on = await page.screenshot({ path: path.join(OUT, 'viewer-corridor.png') });
  await page.evaluate(`${v}.setLayer('corridors', false)`);
  const off = await page.screenshot();
  assert.ok((await pixelDifference(page, on, off)) > 0.001, 'turning the corridor layer off changes the picture');
  assert.deepEqual(problems, []);
  await page.close();
});

async function checkReport(dir, file, shot) {
  const problems = [];
  const page = await openPage(browser.context, url(dir, file), problems);
  await page.waitForLoadState('load');
  const images = await page.evaluate(async () => {
    const imgs = [...document.images];
    await Promise.all(imgs.map((i) => (i.complete ? null : new Promise((r) => { i.onload = i.onerror = r; }))));
    return imgs.map((i) => ({ name: i.alt, ok: i.complete && i.naturalWidth > 0 }));
  });
  for (const i of images) assert.ok(i.ok, `${file}: image ${i.name} did not load`);
  const external = await page.evaluate(() => [...document.querySelectorAll('[src], link[href]')]
    .map((e) => e.getAttribute('src') || e.getAttribute('href')).filter((s) => !s.startsWith('data:')));
  assert.deepEqual(external, [], `${file} loads nothing from outside itself`);
  await page.screenshot({ path: path.join(OUT, shot) });
  assert.deepEqual(problems, []);
  await page.close();
  return images;
}

/** Figure stems in dir/figures with `prefix` (one image each, SVG or PNG). */
function figureStems(dir, prefix) {
  const figs = path.join(dir, 'figures');
  if (!fs.existsSync(figs)) return [];
  return [...new Set(fs.readdirSync(figs).filter((f) => /\.(svg|png)$/.test(f) && f.startsWith(prefix))
    .map((f) => f.replace(/\.(svg|png)$/, '')))];
}

test('report.html: no errors, every figure embedded and loaded', async () => {
  const images = await checkReport(RUN, 'report.html', 'report.png');
  assert.equal(images.length, figureStems(RUN, '').length);
  assert.ok(images.length > 0, 'the run has figures');
});

test('mc_report.html: no errors, every figure embedded and loaded', { skip: !process.env.RVDOCK_MC_DIR }, async () => {
  const dir = process.env.RVDOCK_MC_DIR;
  const images = await checkReport(dir, 'mc_report.html', 'mc_report.png');
  assert.equal(images.length, figureStems(dir, 'mc_').length);
});

test('paper run: viewer.html size and load time (printed, not asserted)', { skip: !process.env.RVDOCK_PAPER_DIR }, async () => {
  const dir = process.env.RVDOCK_PAPER_DIR;
  const bytes = fs.statSync(path.join(dir, 'viewer.html')).size;
  const problems = [];
  const wall = [];
  const inPage = [];
  for (let k = 0; k < 3; k++) {
    const t0 = performance.now();
    const page = await openViewer(dir, problems);
    wall.push(performance.now() - t0);
    inPage.push(await page.evaluate('window.rvdockViewer.loadMs'));
    if (k === 0) await page.screenshot({ path: path.join(OUT, 'viewer-paper.png') });
    await page.close();
  }
  const med = (v) => [...v].sort((a, b) => a - b)[1];
  console.log(`paper viewer.html: ${bytes} bytes (${(bytes / 1e6).toFixed(2)} MB); load to first frame ` +
    `${med(inPage).toFixed(0)} ms in the page, ${med(wall).toFixed(0)} ms with navigation (median of 3)`);
  assert.deepEqual(problems, []);
});
