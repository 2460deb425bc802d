// Browser tests of armhand's report.html, in Debian's Chromium driven headless by
// playwright-core. Run by .ci/report.sh, which makes the reports and sets:
//   REPORT_DEFAULT  a folder from `armhand run --report` (the default scenario)
//   REPORT_EARLY    a folder from a run that ended early, with `armhand report`
//   REPORT_EMPTY    a folder from a run that ended before its first sample (`run --report`)
//   REPORT_CONTEXT  a folder with `armhand report --check --compare --sweep SWEEP`
//   SWEEP_DIR       that sweep's folder
//   SHOTS           where screenshots go (under target/)
//   DOCS_SHOT       the README's screenshot to regenerate (optional)
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const env = (k) => {
  const v = process.env[k];
  if (!v) throw new Error(`${k} is not set (run .ci/report.sh)`);
  return v;
};
const DEFAULT = env('REPORT_DEFAULT');
const EARLY = env('REPORT_EARLY');
const EMPTY = env('REPORT_EMPTY');
const CONTEXT = env('REPORT_CONTEXT');
const SWEEP = env('SWEEP_DIR');
const SHOTS = env('SHOTS');
fs.mkdirSync(SHOTS, { recursive: true });

/** run.csv as columns of numbers, by header name. */
function readCsv(file) {
  const lines = fs.readFileSync(file, 'utf8').trim().split('\n');
  const header = lines[0].split(',');
  const cols = Object.fromEntries(header.map((h) => [h, []]));
  for (const line of lines.slice(1)) {
    line.split(',').forEach((v, j) => cols[header[j]].push(Number(v)));
  }
  return { header, cols, rows: lines.length - 1 };
}

let browser;
let userDir;
before(async () => {
  // A fresh profile each run (playwright passes it as --user-data-dir).
  userDir = fs.mkdtempSync(path.join(os.tmpdir(), 'armhand-report-chromium-'));
  browser = await chromium.launchPersistentContext(userDir, {
    executablePath: '/usr/bin/chromium',
    headless: true,
    args: [
      '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
    ],
    viewport: { width: 1280, height: 800 },
    deviceScaleFactor: 1,
  });
});
after(async () => {
  await browser?.close();
  fs.rmSync(userDir, { recursive: true, force: true });
});

/** Opens a report with every console error, page error, failed request and non-file
 * request recorded. */
async function open(dir, viewport = { width: 1280, height: 800 }) {
  const page = await browser.newPage();
  await page.setViewportSize(viewport);
  const context = page; // closed by the test
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console ${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`failed request: ${r.url()}`));
  page.on('request', (r) => {
    const u = r.url();
    if (!u.startsWith('file:') && !u.startsWith('data:')) problems.push(`network request: ${u}`);
  });
  const url = pathToFileURL(path.join(dir, 'report.html')).href;
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForSelector('body[data-ready="1"]', { timeout: 10000 });
  return { page, context, problems };
}

const rgbAt = (page, x, y) => page.evaluate(([x, y]) => {
  const c = document.getElementById('arm');
  const d = window.armhand.view.dpr;
  return Array.from(c.getContext('2d').getImageData(Math.round(x * d), Math.round(y * d), 1, 1).data.slice(0, 3));
}, [x, y]);
const near = (a, b, tol = 12) => a.every((v, i) => Math.abs(v - b[i]) <= tol);

test('the default run: no console error, no request, under 2 MB, a first-render figure', async () => {
  const size = fs.statSync(path.join(DEFAULT, 'report.html')).size;
  assert.ok(size < 2 * 1024 * 1024, `report.html is ${size} bytes`);
  const { page, context, problems } = await open(DEFAULT);
  const timing = await page.evaluate(() => {
    const nav = performance.getEntriesByType('navigation')[0];
    return { marks: window.armhand.marks, scriptMs: window.armhand.renderMs, firstRenderMs: window.armhand.firstRenderAt, loadEventEndMs: nav.loadEventEnd };
  });
  fs.writeFileSync(path.join(SHOTS, 'timing.json'), JSON.stringify({ bytes: size, ...timing }, null, 2) + '\n');
  console.log(`# report.html ${size} bytes; first render ${timing.firstRenderMs.toFixed(0)} ms after navigation start (script ${timing.scriptMs.toFixed(0)} ms: ${JSON.stringify(timing.marks)}, load event end ${timing.loadEventEndMs.toFixed(0)} ms)`);
  // The decimation is said on the page.
  assert.match(await page.textContent('#decimation'), /every 2nd sample of run\.csv \(6001 of 12001 rows/);
  await page.screenshot({ path: path.join(SHOTS, 'default-1280x800.png') });
  await page.screenshot({ path: path.join(SHOTS, 'default-full.png'), fullPage: true });
  assert.deepEqual(problems, []);
  await context.close();
});

test('moving the slider to t = 6 s draws the endpoint where run.csv puts it', async () => {
  const csv = readCsv(path.join(DEFAULT, 'run.csv'));
  const k6 = csv.cols.t.findIndex((t) => t === 6);
  const k9 = csv.cols.t.findIndex((t) => t === 9);
  assert.ok(k6 > 0 && k9 > 0);
  const { page, context, problems } = await open(DEFAULT);
  const info = await page.evaluate(() => ({ stride: window.armhand.data.stride, rows: window.armhand.rows, colour: window.armhand.endpointColour }));
  // The slider, as a person moves it: its value changes and it fires `input`.
  const moveSlider = (t) => page.evaluate((t) => {
    const s = document.getElementById('slider');
    s.value = String(window.armhand.indexAt(t));
    s.dispatchEvent(new Event('input', { bubbles: true }));
  }, t);
  await moveSlider(6);
  const st = await page.evaluate(() => {
    const a = window.armhand; const i = a.state.i;
    return { i, t: a.columns.t[i], x: a.columns.x[i], y: a.columns.y[i], row: a.fileRow(i), view: { ...a.view }, text: document.getElementById('time').textContent };
  });
  // The page's own state: the sample at t = 6 s with run.csv's endpoint, exactly.
  assert.equal(st.t, 6);
  assert.equal(st.row, k6);
  assert.equal(st.x, csv.cols.x[k6]);
  assert.equal(st.y, csv.cols.y[k6]);
  assert.match(st.text, /^t = 6\.000 s/);
  // The canvas: where run.csv's endpoint maps (the page's scale, equal on both axes), the
  // endpoint's disc (radius 7 px): its centre and 8 points 5 px around it have the disc's
  // colour, which the 2 px trace alone would not give; where the endpoint will be at
  // t = 9 s, no disc yet.
  const px = (x, y) => [st.view.ox + st.view.scale * x, st.view.oy - st.view.scale * y];
  const disc = async ([x, y]) => {
    let hits = near(await rgbAt(page, x, y), info.colour) ? 1 : 0;
    for (let a = 0; a < 8; a++) {
      if (near(await rgbAt(page, x + 5 * Math.cos(a * Math.PI / 4), y + 5 * Math.sin(a * Math.PI / 4)), info.colour)) hits++;
    }
    return hits;
  };
  const p6 = px(csv.cols.x[k6], csv.cols.y[k6]);
  const p9 = px(csv.cols.x[k9], csv.cols.y[k9]);
  assert.ok(Math.hypot(p9[0] - p6[0], p9[1] - p6[1]) > 20, 'the two probes are apart');
  assert.equal(await disc(p6), 9, 'the endpoint disc at run.csv\'s t = 6 s endpoint');
  assert.ok((await disc(p9)) <= 3, 'no disc at the t = 9 s endpoint at t = 6 s');
  await page.locator('#animation').screenshot({ path: path.join(SHOTS, 'default-t6.png') });
  await moveSlider(9);
  assert.equal(await disc(p9), 9, 'at t = 9 s the disc is at run.csv\'s t = 9 s endpoint');
  assert.ok((await disc(p6)) <= 3, 'and no longer at the t = 6 s one');
  assert.deepEqual(problems, []);
  await context.close();
});

test('play advances time, faster at 4× than at 0.1×; the arrow keys step one sample', async () => {
  const { page, context, problems } = await open(DEFAULT);
  const ti = () => page.evaluate(() => ({ i: window.armhand.state.i, t: window.armhand.columns.t[window.armhand.state.i] }));
  await page.evaluate(() => window.armhand.setIndex(0));
  await page.selectOption('#speed', '0.1');
  await page.click('#play');
  await page.waitForTimeout(800);
  await page.click('#play'); // pause
  const slow = (await ti()).t;
  assert.ok(slow > 0, 'time advanced at 0.1×');
  await page.evaluate(() => window.armhand.setIndex(0));
  await page.selectOption('#speed', '4');
  await page.click('#play');
  await page.waitForTimeout(800);
  await page.click('#play');
  const fast = (await ti()).t;
  assert.ok(fast > slow, `4× (${fast} s) is ahead of 0.1× (${slow} s)`);
  assert.equal(await page.getAttribute('#play', 'aria-label'), 'Play');
  const a = await ti();
  await page.locator('#title').click();
  await page.keyboard.press('ArrowRight');
  assert.equal((await ti()).i, a.i + 1);
  await page.keyboard.press('ArrowLeft');
  await page.keyboard.press('ArrowLeft');
  assert.equal((await ti()).i, a.i - 1);
  assert.deepEqual(problems, []);
  await context.close();
});

test('a hover readout equals run.csv at that sample, and a click jumps the animation there', async () => {
  const csv = readCsv(path.join(DEFAULT, 'run.csv'));
  const { page, context, problems } = await open(DEFAULT);
  // Fig. 5 (b), the torques: hover at t = 4.445 s.
  const plot = page.locator('#fig5-plots .plot').nth(1);
  await plot.scrollIntoViewIfNeeded();
  const pos = await page.evaluate(() => {
    const u = window.armhand.plots[1];
    const r = u.over.getBoundingClientRect();
    return { x: r.left + u.valToPos(4.445, 'x'), y: r.top + r.height / 2 };
  });
  await page.mouse.move(pos.x, pos.y);
  const read = await page.evaluate(() => {
    const u = window.armhand.plots[1];
    const vals = Array.from(u.root.querySelectorAll('.u-legend .u-series .u-value')).map((e) => e.textContent);
    return { idx: u.cursor.idx, row: window.armhand.fileRow(u.cursor.idx), vals };
  });
  assert.ok(read.idx != null);
  const k = read.row;
  assert.ok(Math.abs(csv.cols.t[k] - 4.445) < 0.02, `hovered t = ${csv.cols.t[k]}`);
  assert.equal(Number(read.vals[0]), csv.cols.t[k]);
  assert.equal(Number(read.vals[1]), csv.cols.tau1[k], 'τ1 readout');
  assert.equal(Number(read.vals[2]), csv.cols.tau2[k], 'τ2 readout');
  await plot.screenshot({ path: path.join(SHOTS, 'default-hover.png') });
  await page.mouse.click(pos.x, pos.y);
  const i = await page.evaluate(() => window.armhand.state.i);
  assert.equal(i, read.idx, 'the click moved the animation to the hovered sample');
  assert.deepEqual(problems, []);
  await context.close();
});

test('a run that ended early: the outcome is shown and the animation stops there', async () => {
  const csv = readCsv(path.join(EARLY, 'run.csv'));
  const summary = JSON.parse(fs.readFileSync(path.join(EARLY, 'summary.json'), 'utf8'));
  assert.notEqual(summary.outcome.kind, 'completed');
  const { page, context, problems } = await open(EARLY);
  const banner = await page.textContent('#outcome-banner');
  assert.ok(banner.includes(summary.outcome.message), banner);
  assert.equal(await page.getAttribute('#outcome-banner', 'class'), 'stopped');
  const lastT = csv.cols.t[csv.rows - 1];
  await page.click('#goto-stop');
  const st = await page.evaluate(() => ({ i: window.armhand.state.i, n: window.armhand.rows, t: window.armhand.columns.t[window.armhand.state.i], max: document.getElementById('slider').max }));
  assert.equal(st.i, st.n - 1);
  assert.equal(st.t, lastT);
  assert.equal(Number(st.max), st.n - 1);
  // Played from just before the end, it stops at the last sample and stays paused.
  await page.evaluate(() => { window.armhand.setIndex(window.armhand.rows - 30); });
  await page.selectOption('#speed', '4');
  await page.click('#play');
  await page.waitForFunction(() => !window.armhand.state.playing, null, { timeout: 10000 });
  assert.equal(await page.evaluate(() => window.armhand.state.i), st.n - 1);
  assert.match(await page.textContent('#time'), /the run stopped here/);
  await page.screenshot({ path: path.join(SHOTS, 'early-1280x800.png') });
  assert.deepEqual(problems, []);
  await context.close();
});

test('a run without a sample: its outcome and scenario, no animation, no error', async () => {
  const summary = JSON.parse(fs.readFileSync(path.join(EMPTY, 'summary.json'), 'utf8'));
  const { page, context, problems } = await open(EMPTY);
  assert.ok((await page.textContent('#outcome-banner')).includes(summary.outcome.message));
  assert.equal(await page.isVisible('#animation'), false);
  assert.equal(await page.isVisible('#scenario-table'), true);
  assert.match(await page.textContent('#outcome-text'), /No sample was recorded/);
  await page.screenshot({ path: path.join(SHOTS, 'empty-1280x800.png') });
  assert.deepEqual(problems, []);
  await context.close();
});

test('check, compare and sweep on the same page', async () => {
  const sweep = JSON.parse(fs.readFileSync(path.join(SWEEP, 'summary.json'), 'utf8'));
  const { page, context, problems } = await open(CONTEXT);
  for (const id of ['#check', '#compare', '#sweep']) assert.equal(await page.isVisible(id), true, id);
  const check = await page.evaluate(() => ({
    loops: window.armhand.data.check.loops.length,
    tables: document.querySelectorAll('.check-table').length,
    explained: Array.from(document.querySelectorAll('.check-table details p:first-of-type')).filter((p) => p.textContent.length > 40).length,
    rows: document.querySelectorAll('.check-table tr').length,
  }));
  assert.equal(check.tables, check.loops);
  assert.ok(check.explained > 0 && check.explained === check.rows - check.tables, `every condition has its explanation (${check.explained})`);
  const rows = await page.locator('#compare-table tr').count();
  assert.equal(rows, 1 + 8, 'a row per controller');
  const overlay = await page.evaluate(() => window.armhand.plots[2].series.map((s) => s.label));
  assert.ok(overlay.some((l) => l.startsWith('compare: ')), `compare curves on Fig. 5 (c): ${overlay}`);
  assert.equal(await page.textContent('#worst-command'), sweep.worst.command);
  assert.equal(await page.locator('#sweep .hists canvas').count(), 4);
  await page.locator('#sweep').screenshot({ path: path.join(SHOTS, 'context-sweep.png') });
  await page.screenshot({ path: path.join(SHOTS, 'context-full.png'), fullPage: true });
  assert.deepEqual(problems, []);
  await context.close();
});

test('readable on a phone-width screen', async () => {
  const { page, context, problems } = await open(DEFAULT, { width: 390, height: 844 });
  const widths = await page.evaluate(() => ({ doc: document.documentElement.scrollWidth, win: window.innerWidth }));
  assert.ok(widths.doc <= widths.win + 1, `no sideways scrolling: ${widths.doc} > ${widths.win}`);
  await page.screenshot({ path: path.join(SHOTS, 'default-phone.png') });
  assert.deepEqual(problems, []);
  await context.close();
});

test('the README screenshot', { skip: !process.env.DOCS_SHOT }, async () => {
  const { page, context, problems } = await open(DEFAULT);
  await page.evaluate(() => window.armhand.setTime(6));
  await page.screenshot({ path: process.env.DOCS_SHOT });
  assert.deepEqual(problems, []);
  await context.close();
});
