// Drives the kiwidrive console in Debian's headless Chromium (playwright-core, no downloaded browser)
// as a person would: take control, edit and save a parameter, enable, hold the joystick, check that
// the plotted estimated twist follows the command, close the tab and check from a second page that
// the drive timed out to a stop. Every wait is on state the page reports.
// usage: node console_browser.cjs URL SCREENSHOT.png   (NODE_PATH: tools/kiwidrive/web/node_modules)
"use strict";
const fs = require("fs");
const os = require("os");
const path = require("path");
const {chromium} = require("playwright-core");

const [url, screenshot] = process.argv.slice(2);
const WAIT_MS = 60000;  // bound on any wait: the lock-step pair runs at a fraction of real time here
const started = Date.now();
const log = (text) => console.log(`[${((Date.now() - started) / 1000).toFixed(1)} s] ${text}`);

async function waitFor(page, what, fn, arg) {
  try {
    return await page.waitForFunction(fn, arg, {timeout: WAIT_MS, polling: 100});
  } catch (error) {
    const status = await page.evaluate(() => JSON.stringify(window.kiwi && window.kiwi.status)).catch(() => "?");
    throw new Error(`timed out waiting for ${what}; page status ${status}; last message ` +
                    await page.textContent("#message").catch(() => "?"));
  }
}
async function lastReply(page, cmd) {
  const handle = await waitFor(page, `the reply to ${cmd}`,
    (c) => window.kiwi.replies.filter((r) => r.cmd === c).slice(-1)[0], cmd);
  const reply = await handle.jsonValue();
  if (!reply.ok) throw new Error(`${cmd} refused: ${reply.error}`);
  return reply;
}

async function main() {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "kiwi-chromium."));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: "/usr/bin/chromium", headless: false,  // --headless=new below, as Debian's build wants
    args: ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run"],
    viewport: {width: 1280, height: 900},
  });
  try {
    const page = context.pages()[0] || await context.newPage();
    page.on("pageerror", (error) => log(`page error: ${error.message}`));
    await page.goto(url);
    await waitFor(page, "a heartbeat on the page", () => window.kiwi.status && window.kiwi.status.state);
    log(`page up, drive ${await page.evaluate(() => window.kiwi.status.state)}`);

    await page.click("#lock");
    await waitFor(page, "the control lock", () => window.kiwi.holdsLock);
    await waitFor(page, "the parameter table", () => "command_timeout_ms" in window.kiwi.params);
    const before = await page.evaluate(() => window.kiwi.params.command_timeout_ms);
    const wanted = before === 600 ? 700 : 600;
    const row = page.locator('#params tr[data-name="command_timeout_ms"]');
    await row.locator("input").fill(String(wanted));
    await row.locator("button.write").click();
    await lastReply(page, "param_write");
    await page.click("#params-save");
    await lastReply(page, "param_save");
    await page.evaluate(() => { window.kiwi.params = {}; });
    await page.click("#params-read");
    await waitFor(page, "the parameters read back", () => "command_timeout_ms" in window.kiwi.params);
    const readBack = await page.evaluate(() => window.kiwi.params.command_timeout_ms);
    if (readBack !== wanted) throw new Error(`command_timeout_ms reads ${readBack} after writing ${wanted}`);
    log(`command_timeout_ms ${before} -> ${readBack} ms, saved`);

    await page.click('#buttons button[data-cmd="enable"]');
    await waitFor(page, "operation_enabled", () => window.kiwi.status.state === "operation_enabled");
    log("enabled");

    // Hold the stick half way up: +xi at half the 0.3 m/s maximum.
    const box = await page.locator("#joystick").boundingBox();
    const cx = box.x + box.width / 2, cy = box.y + box.height / 2, reach = box.width / 2 - 20;
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx, cy - 0.5 * reach, {steps: 5});
    const follows = () => {
      const s = window.kiwi.series, n = s.t.length, last = 10;
      if (n < last) return false;
      for (let i = n - last; i < n; i++) {
        if (!(s.cmd_xi[i] > 0.1) || Math.abs(s.est_xi[i] - s.cmd_xi[i]) > 0.02 || Math.abs(s.est_eta[i]) > 0.02) {
          return false;
        }
      }
      return true;
    };
    await waitFor(page, "the estimated twist to follow the commanded one", follows);
    const sample = await page.evaluate(() => {
      const s = window.kiwi.series, n = s.t.length - 1;
      return {cmd_xi: s.cmd_xi[n], est_xi: s.est_xi[n], est_eta: s.est_eta[n], points: n + 1};
    });
    log(`estimated xi ${sample.est_xi.toFixed(3)} m/s follows commanded ${sample.cmd_xi} m/s (${sample.points} points)`);
    await waitFor(page, "an odometry path", () => window.kiwi.series.x.length > 5 &&
                  window.kiwi.series.x[window.kiwi.series.x.length - 1] > 0.01);
    await page.screenshot({path: screenshot, fullPage: true});
    log(`screenshot ${screenshot}`);

    // A second page watches; the controlling tab closes while the stick is still held.
    const watcher = await context.newPage();
    await watcher.goto(url);
    await waitFor(watcher, "the watcher's heartbeat", () => window.kiwi.status && window.kiwi.status.locked);
    // The reply to this disable, not any reply: the page's own parameter read
    // (sent when it connects, answered late on a busy machine) is accepted.
    const refused = await watcher.evaluate(() => new Promise((resolve) => {
      const before = window.kiwi.replies.length;
      document.querySelector('#buttons button[data-cmd="disable"]').disabled = false;
      document.querySelector('#buttons button[data-cmd="disable"]').click();
      const poll = setInterval(() => {
        const reply = window.kiwi.replies.slice(before).find((r) => r.cmd === "disable");
        if (reply) { clearInterval(poll); resolve(reply); }
      }, 50);
    }));
    if (refused.ok) throw new Error("a watching page's command was accepted");
    log(`watcher's disable refused: ${refused.error}`);
    await page.close();
    await waitFor(watcher, "command_timeout after the tab closed",
                  () => window.kiwi.status.faults.includes("command_timeout") && !window.kiwi.status.locked);
    await waitFor(watcher, "the estimated twist back to zero", () => {
      const s = window.kiwi.series, n = s.t.length;
      return n > 3 && [1, 2, 3].every((k) => Math.abs(s.est_xi[n - k]) < 0.01 && Math.abs(s.est_eta[n - k]) < 0.01);
    });
    const stopped = await watcher.evaluate(() => window.kiwi.status);
    log(`tab closed: drive ${stopped.state}, faults ${stopped.faults.join(",")}, twist back to zero`);
    const stats = await watcher.evaluate(() => ({frames: window.kiwi.frames, gaps: window.kiwi.sequenceGaps,
                                                 dropped: window.kiwi.droppedBatches}));
    log(`watcher: ${stats.frames} frames, ${stats.gaps} sequence gaps, ${stats.dropped} batches dropped`);
    console.log("PASS");
  } finally {
    await context.close();
    fs.rmSync(profile, {recursive: true, force: true});
  }
}

main().catch((error) => { console.log(`FAIL: ${error.message}`); process.exit(1); });
