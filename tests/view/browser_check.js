#!/usr/bin/env node
// Opens a viewer folder written by `mobileposer view` in headless Chromium (playwright-core),
// from file:// and from a local static server, and checks the page through
// window.mobileposerViewer: frame and joint counts, the drawn pose changes when the slider moves,
// the screenshot is not blank, no request leaves the folder, no page error.
// Usage: node browser_check.js --dir VIEW_DIR --frames N [--item ID] [--report REPORT_HTML]
//        [--screenshot OUT.png] [--http no]
// Exit 0 = pass, 77 = skipped (no chromium or no web/node_modules), 1 = failure.
'use strict';

const fs = require('fs');
const http = require('http');
const path = require('path');

const SKIP = 77;
const CHROMIUM = process.env.MP_CHROMIUM || '/usr/bin/chromium';
const WEB = path.resolve(__dirname, '..', '..', 'web');
const TIMEOUT_MS = 60000;  // per step; generous for a loaded 2-core CI machine

function args() {
  const out = {};
  const a = process.argv.slice(2);
  for (let i = 0; i < a.length; i += 2) out[a[i].replace(/^--/, '')] = a[i + 1];
  return out;
}

function fail(message) {
  console.error('browser_check: FAIL: ' + message);
  process.exit(1);
}

// A static server of `root` on 127.0.0.1 (an ephemeral port).
function serve(root) {
  const types = { '.html': 'text/html', '.js': 'text/javascript', '.png': 'image/png' };
  const server = http.createServer((req, res) => {
    const url = decodeURIComponent(req.url.split(/[?#]/)[0]);
    const file = path.join(root, url === '/' ? 'index.html' : url);
    if (!file.startsWith(root) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
      res.writeHead(404);
      res.end();
      return;
    }
    res.writeHead(200, { 'Content-Type': types[path.extname(file)] || 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => resolve(server)));
}

async function checkViewer(browser, url, opt, allowed, label) {
  const page = await browser.newPage({ viewport: { width: 1100, height: 700 } });
  const errors = [];
  const requests = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push('console: ' + m.text()); });
  page.on('request', (r) => requests.push(r.url()));
  // A script error fails at once instead of waiting out the timeout for `ready`.
  let failed;
  const pageFailed = new Promise((resolve) => { failed = resolve; });
  page.on('pageerror', (e) => failed(String(e)));
  await page.goto(url);
  const early = await Promise.race([
    page.waitForFunction(
      () => window.mobileposerViewer && (window.mobileposerViewer.ready || window.mobileposerViewer.error),
      null, { timeout: TIMEOUT_MS }).then(() => null),
    pageFailed]);
  if (early) fail(label + ': page error: ' + early);
  const info = await page.evaluate(() => {
    const v = window.mobileposerViewer;
    return { error: v.error, frames: v.frames, joints: v.joints, frame: v.frame, item: v.item };
  });
  if (info.error) fail(label + ': page error: ' + info.error);
  if (info.frames !== Number(opt.frames)) fail(label + ': frames ' + info.frames + ', expected ' + opt.frames);
  if (info.joints !== 24) fail(label + ': joints ' + info.joints + ', expected 24');
  if (opt.item && info.item !== opt.item) fail(label + ': item ' + info.item + ', expected ' + opt.item);

  const before = await page.evaluate(() => window.mobileposerViewer.drawnJoints('pred'));
  const beforeTrue = await page.evaluate(() => window.mobileposerViewer.drawnJoints('true'));
  if (before.length !== 24 || before.some((p) => p.some((x) => !Number.isFinite(x)))) {
    fail(label + ': drawn joints are not 24 finite points');
  }
  const target = Math.min(info.frames - 1, Math.max(1, Math.floor(info.frames / 2)));
  await page.locator('#slider').fill(String(target));  // sets the value and fires input
  const after = await page.evaluate(() => ({
    frame: window.mobileposerViewer.frame,
    pred: window.mobileposerViewer.drawnJoints('pred'),
    true: window.mobileposerViewer.drawnJoints('true'),
    time: document.getElementById('time').textContent,
  }));
  if (after.frame !== target) fail(label + ': slider to ' + target + ' left frame at ' + after.frame);
  if (!after.time.startsWith('frame ' + target + ' ')) fail(label + ': time label "' + after.time + '"');
  const moved = (a, b) => Math.max(...a.map((p, j) => Math.hypot(p[0] - b[j][0], p[1] - b[j][1], p[2] - b[j][2])));
  if (!(moved(before, after.pred) > 1e-4)) fail(label + ': predicted pose did not change with the slider');
  if (!(moved(beforeTrue, after.true) > 1e-4)) fail(label + ': true pose did not change with the slider');
  // setFrame from the hook moves the slider back.
  await page.evaluate(() => window.mobileposerViewer.setFrame(0));
  const slider = await page.locator('#slider').inputValue();
  if (slider !== '0') fail(label + ': setFrame(0) left the slider at ' + slider);
  await page.evaluate((t) => window.mobileposerViewer.setFrame(t), target);

  const png = await page.screenshot();
  if (opt.screenshot && label === 'file') fs.writeFileSync(opt.screenshot, png);
  // Not blank: the screenshot, decoded by the browser, has many colours in the 3D view.
  const colours = await page.evaluate(async (b64) => {
    const img = new Image();
    img.src = 'data:image/png;base64,' + b64;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width; c.height = img.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(img, 0, 0);
    const d = ctx.getImageData(0, 0, Math.floor(img.width * 0.6), img.height).data;
    const seen = new Set();
    for (let i = 0; i < d.length; i += 4 * 7) seen.add((d[i] >> 3) << 10 | (d[i + 1] >> 3) << 5 | d[i + 2] >> 3);
    return seen.size;
  }, png.toString('base64'));
  if (colours < 20) fail(label + ': screenshot looks blank (' + colours + ' colours in the 3D view)');
  // Body pixels: the prediction's orange and the truth's blue are both on screen.
  const bodyPixels = await page.evaluate(() => {
    const gl = document.getElementById('scene');
    const c = document.createElement('canvas');
    c.width = gl.width; c.height = gl.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let orange = 0, blue = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i] > 150 && d[i + 1] > 70 && d[i + 1] < 160 && d[i + 2] < 110) ++orange;
      if (d[i + 2] > 140 && d[i] < 110 && d[i + 1] > 80 && d[i + 1] < 170) ++blue;
    }
    return { orange, blue };
  });
  if (bodyPixels.orange < 50 || bodyPixels.blue < 50) {
    fail(label + ': bodies not drawn (orange ' + bodyPixels.orange + ', blue ' + bodyPixels.blue + ' pixels)');
  }
  if (errors.length) fail(label + ': ' + errors.join('; '));
  const outside = requests.filter((u) => !allowed(u));
  if (outside.length) fail(label + ': requests outside the folder: ' + outside.join(', '));
  await page.close();
  console.log('browser_check: ' + label + ': ok (' + info.frames + ' frames, item ' + info.item +
              ', slider ' + target + ', ' + colours + ' colours, ' + requests.length + ' requests)');
}

// report.html: its viewer links lead to a viewer page that loads the linked item.
async function checkReport(browser, reportPath) {
  const page = await browser.newPage();
  await page.goto('file://' + reportPath);
  const links = await page.$$eval('a.view-link', (as) => as.map((a) => a.href));
  if (!links.length) fail('report: no viewer link');
  const rows = await page.$$eval('#metrics tr', (trs) => trs.length);
  if (rows < 2) fail('report: metrics table has no rows');
  const last = links[links.length - 1];
  await page.goto(last);
  await page.waitForFunction(
    () => window.mobileposerViewer && (window.mobileposerViewer.ready || window.mobileposerViewer.error),
    null, { timeout: TIMEOUT_MS });
  const item = await page.evaluate(() => window.mobileposerViewer.error || window.mobileposerViewer.item);
  const expected = decodeURIComponent(last.split('#item=')[1]);
  if (item !== expected) fail('report: link ' + last + ' opened item ' + item);
  await page.close();
  console.log('browser_check: report: ok (' + links.length + ' links, last opens ' + item + ')');
}

async function main() {
  const opt = args();
  if (!opt.dir || !opt.frames) fail('usage: browser_check.js --dir VIEW_DIR --frames N');
  if (!fs.existsSync(CHROMIUM)) {
    console.log('browser_check: SKIP: ' + CHROMIUM + ' not installed (apt-get install chromium)');
    process.exit(SKIP);
  }
  let playwright;
  try {
    playwright = require(path.join(WEB, 'node_modules', 'playwright-core'));
  } catch (e) {
    console.log('browser_check: SKIP: playwright-core not installed (cd web && npm ci)');
    process.exit(SKIP);
  }
  const dir = path.resolve(opt.dir);
  const watchdog = setTimeout(() => fail('timed out'), 4 * TIMEOUT_MS);
  const browser = await playwright.chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    timeout: TIMEOUT_MS,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           // Software WebGL (no GPU in CI); playwright gives each launch a fresh profile folder.
           '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  let server;
  try {
    const hash = opt.item ? '#item=' + opt.item : '';
    const fileUrl = 'file://' + path.join(dir, 'index.html');
    await checkViewer(browser, fileUrl + hash, opt, (u) => u.startsWith('file://' + dir + '/') ||
                      u.startsWith('data:') || u.startsWith('blob:'), 'file');
    if (opt.http === 'no') { if (opt.report) await checkReport(browser, path.resolve(opt.report)); return; }
    server = await serve(dir);
    const base = 'http://127.0.0.1:' + server.address().port + '/';
    await checkViewer(browser, base + 'index.html' + hash, opt, (u) => u.startsWith(base) ||
                      u.startsWith('data:') || u.startsWith('blob:'), 'http');
    if (opt.report) await checkReport(browser, path.resolve(opt.report));
  } finally {
    clearTimeout(watchdog);
    if (server) server.close();
    await browser.close();
  }
}

main().catch((e) => fail(e && e.stack || String(e)));
