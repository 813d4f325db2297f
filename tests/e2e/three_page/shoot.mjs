// Drive Debian's Chromium headless (playwright-core, no browser download) to a page that sets
// window.__done, then save the canvas as PNG. Software WebGL: SwiftShader.
// Usage: node shoot.mjs MODULE_DIR URL OUT.png
import { createRequire } from "module";
import path from "path";
const [, , modules, url, out] = process.argv;
const require = createRequire(path.join(path.resolve(modules), "noop.js"));
const { chromium } = require("playwright-core");
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
         "--no-sandbox"],
});
try {
  const page = await browser.newPage();
  const logs = [];
  page.on("console", (m) => { if (m.type() === "error") logs.push(m.text()); });
  page.on("pageerror", (e) => logs.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.__done === true, null, { timeout: 400000 });
  const { errors, info } = await page.evaluate(() => ({ errors: window.__errors, info: window.__info }));
  await page.locator("canvas").screenshot({ path: out });
  console.log(JSON.stringify({ errors: [...errors, ...logs], info }));
} finally {
  await browser.close();
}
