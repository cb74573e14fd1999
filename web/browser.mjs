// A headless Chromium (SwiftShader WebGL) for the tests and `gcs bench web`, driven line by line:
// each line on stdin is a JSON command, each answer one JSON line on stdout
//   {"id": 1, "cmd": "open", "url": "...", "tab": 0, "width": 1280, "height": 800}
//   {"id": 2, "cmd": "eval", "expr": "window.__gcs.frames", "tab": 0}
//   {"id": 3, "cmd": "wait", "expr": "window.__gcs.firstCityFrameMs", "timeout_ms": 10000}
//   {"id": 4, "cmd": "screenshot", "path": "/tmp/x.png"}   {"cmd": "reload"}   {"cmd": "closetab"}
// -> {"id": 1, "ok": true, "value": ...} or {"id": 1, "ok": false, "error": "..."}
import chromium from '@sparticuz/chromium';
import puppeteer from 'puppeteer-core';
import readline from 'node:readline';

const browser = await puppeteer.launch({
  // every tab keeps drawing and running its timers in the background (several tabs at once)
  args: [...chromium.args, '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--disable-background-timer-throttling', '--disable-renderer-backgrounding',
         '--disable-backgrounding-occluded-windows'],
  executablePath: await chromium.executablePath(),
  headless: true,
  defaultViewport: { width: 1280, height: 800 },
});
const tabs = {};
const logs = [];

async function tab(i, width = 1280, height = 800) {
  if (!tabs[i]) {
    const p = await browser.newPage();
    await p.setViewport({ width, height });
    p.on('console', (m) => logs.push(`[tab ${i}] ${m.type()}: ${m.text()}`));
    p.on('pageerror', (e) => logs.push(`[tab ${i}] pageerror: ${e.message}`));
    tabs[i] = p;
  }
  return tabs[i];
}

async function run(c) {
  const i = c.tab ?? 0;
  switch (c.cmd) {
    case 'open': {
      const p = await tab(i, c.width, c.height);
      await p.bringToFront();
      await p.goto(c.url, { waitUntil: 'domcontentloaded', timeout: c.timeout_ms ?? 20000 });
      return true;
    }
    case 'eval': return await (await tab(i)).evaluate(c.expr);
    case 'wait': {
      const p = await tab(i);
      const h = await p.waitForFunction(c.expr, { timeout: c.timeout_ms ?? 10000, polling: c.poll_ms ?? 50 });
      return await h.jsonValue();
    }
    case 'screenshot': {
      const p = await tab(i);
      await p.bringToFront();
      await p.screenshot({ path: c.path });
      return c.path;
    }
    case 'reload': {
      await (await tab(i)).reload({ waitUntil: 'domcontentloaded' });
      return true;
    }
    case 'closetab': {
      if (tabs[i]) { await tabs[i].close(); delete tabs[i]; }
      return true;
    }
    case 'logs': return logs.splice(0);
    default: throw new Error(`unknown command ${c.cmd}`);
  }
}

process.stdout.write(JSON.stringify({ id: 0, ok: true, value: 'ready' }) + '\n');
const rl = readline.createInterface({ input: process.stdin });
for await (const line of rl) {
  if (!line.trim()) continue;
  let c;
  try { c = JSON.parse(line); } catch (e) {
    process.stdout.write(JSON.stringify({ id: null, ok: false, error: `bad JSON: ${e.message}` }) + '\n');
    continue;
  }
  if (c.cmd === 'quit') {
    process.stdout.write(JSON.stringify({ id: c.id, ok: true, value: true }) + '\n');
    await browser.close();
    process.exit(0);
  }
  try {
    const value = await run(c);
    process.stdout.write(JSON.stringify({ id: c.id, ok: true, value: value ?? null }) + '\n');
  } catch (e) {
    process.stdout.write(JSON.stringify({ id: c.id, ok: false, error: String(e && e.message || e) }) + '\n');
  }
}
await browser.close();
