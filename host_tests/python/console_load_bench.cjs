// Opens the console in Debian's headless Chromium and samples, every 5 s for S s, what the page got:
// frames, sequence gaps, dropped batches and the JS heap. Prints one JSON line per sample.
// usage: node console_load_bench.cjs URL SECONDS   (NODE_PATH: tools/kiwidrive/web/node_modules)
"use strict";
const fs = require("fs");
const os = require("os");
const path = require("path");
const {chromium} = require("playwright-core");

async function main() {
  const [url, seconds] = process.argv.slice(2);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), "kiwi-chromium."));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: "/usr/bin/chromium", headless: false,
    args: ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", "--enable-precise-memory-info",
           "--js-flags=--expose-gc"],
  });
  try {
    const page = context.pages()[0] || await context.newPage();
    await page.goto(url);
    await page.waitForFunction(() => window.kiwi.frames > 0, null, {timeout: 60000});
    for (let elapsed = 0; elapsed <= Number(seconds); elapsed += 5) {
      const sample = await page.evaluate(() => {
        if (window.gc) window.gc();
        return {frames: window.kiwi.frames, gaps: window.kiwi.sequenceGaps, dropped: window.kiwi.droppedBatches,
                last_sequence: window.kiwi.lastSequence, heap_mb: performance.memory.usedJSHeapSize / 1e6};
      });
      console.log(JSON.stringify({t_s: elapsed, ...sample}));
      if (elapsed < Number(seconds)) await page.waitForTimeout(5000);  // a benchmark's sampling period
    }
  } finally {
    await context.close();
    fs.rmSync(profile, {recursive: true, force: true});
  }
}
main().catch((error) => { console.log(`FAIL: ${error.message}`); process.exit(1); });
