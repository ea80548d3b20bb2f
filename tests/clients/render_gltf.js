// A real client over files genusmap wrote: three.js (GLTFLoader + AnimationMixer) loads each GLB,
// poses it at the requested times and renders it in headless Debian Chromium (WebGL 2 through
// SwiftShader), one PNG per (file, time), all with the same camera so pictures of different files
// compare pixel by pixel (compare_png.js). The same load and pose also run here in Node, without
// rendering, for the numbers: clip count and duration, meshes, visible (not zero-scaled) meshes and
// morph target influences; the page reports its own and they must agree.
//
// Usage:
//   node render_gltf.js --out DIR --box minx,miny,minz,maxx,maxy,maxz [--view x,y,z] [--up x,y,z]
//        [--size N] [--per-frame] [--positions] [--timeout S] [--verbose] FILE.glb[:t1,t2,...] [FILE2.glb...]
// A time is seconds ("0.5"), a share of clip 0 ("50%") or "end", clamped to [0, duration]; it is
// ignored (applied time null) for a file without animation. No times means "0". "TIME@NAME" draws
// that frame with the file's KHR_materials_variants variant NAME ("end@target"). "weight=W" sets
// every mesh's morph target influences to W instead (a file without animation).
// --view: the direction the camera looks (default 0,0,-1: camera on +z looking to -z); --up:
// default 0,1,0. The camera frames the bounding sphere of --box. --size: square picture side in
// pixels (default 256). --positions: each entry also holds the world positions three.js computes
// for every visible mesh (Node side; gltf_frame.mjs worldPositions), for comparing files vertex by
// vertex.
// EXT_meshopt_compression files are decoded by three.js's MeshoptDecoder (gltf_frame.mjs).
// By default one Chromium session renders every frame and the page posts each canvas back as a
// PNG (toDataURL), which is several times faster than a browser per picture. --per-frame starts
// one `chromium --screenshot` per frame instead (the window's pixels, for cross-checking).
// Prints a JSON array on stdout, one entry per (file, time):
//   {file, time, appliedTime, png, nonWhitePixels, clips, duration, meshes, visibleMeshes,
//    influences: [[per mesh weights], ...]}
// and the wall time on stderr. Exit 1 on any load, page or WebGL error, a frame the page did not
// report, a missing picture or Node and the page disagreeing; 2 on bad usage.
// Chromium: $CHROMIUM, else `chromium` on PATH (scripts/clients.sh installs Debian's).
'use strict';
const fs = require('fs');
const http = require('http');
const os = require('os');
const path = require('path');
const { spawn } = require('child_process');
const { decodePng, countNonWhite } = require('./compare_png.js');

const CLIENTS_DIR = __dirname;
const STARTED = Date.now();
let verbose = false;

// --verbose: what happens when, on stderr (where a CI minute goes).
function trace(message) {
  if (!verbose) return;
  console.error(`render_gltf: ${((Date.now() - STARTED) / 1000).toFixed(3)} s ${message}`);
}

function usage(message) {
  if (message) console.error(`render_gltf: ${message}`);
  console.error('usage: node render_gltf.js --out DIR --box minx,miny,minz,maxx,maxy,maxz ' +
                '[--view x,y,z] [--up x,y,z] [--size N] [--per-frame] [--positions] [--timeout S] ' +
                '[--verbose] ' +
                'FILE.glb[:t1,t2,...] ...');
  process.exit(2);
}

function parseArgs(argv) {
  const opts = { out: null, box: null, view: '0,0,-1', up: '0,1,0', size: 256, perFrame: false,
                 positions: false, timeout: null, inputs: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${a} needs a value`));
    if (a === '--out') opts.out = value();
    else if (a === '--box') opts.box = value();
    else if (a === '--view') opts.view = value();
    else if (a === '--up') opts.up = value();
    else if (a === '--size') opts.size = parseInt(value(), 10);
    else if (a === '--timeout') opts.timeout = parseFloat(value());
    else if (a === '--per-frame') opts.perFrame = true;
    else if (a === '--positions') opts.positions = true;
    else if (a === '--verbose') verbose = true;
    else if (a === '--help' || a === '-h') usage();
    else if (a.startsWith('--')) usage(`unknown option ${a}`);
    else {
      // FILE[:times]; a file name may itself hold ':', so split at the last one and only when
      // the part before it names an existing file.
      const colon = a.lastIndexOf(':');
      if (colon > 0 && fs.existsSync(a.slice(0, colon)))
        opts.inputs.push({ file: a.slice(0, colon), times: a.slice(colon + 1).split(',') });
      else opts.inputs.push({ file: a, times: ['0'] });
    }
  }
  if (!opts.out || !opts.box || opts.inputs.length === 0) usage();
  if (!(opts.size > 0 && opts.size <= 4096)) usage('bad --size');
  return opts;
}

// Static files (the page, gltf_frame.mjs, node_modules/three) from this folder, the GLBs under
// /glb/INDEX/NAME, job.json, and the page's reports (POST /frame/ID, /done, /error). `events`
// receives every report as it arrives.
function startServer(job, glbs, events) {
  const types = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript',
                  '.json': 'application/json', '.glb': 'model/gltf-binary' };
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    trace(`${req.method} ${url.pathname}`);
    const send = (status, body, type) => {
      res.writeHead(status, { 'Content-Type': type || 'text/plain', 'Cache-Control': 'no-store' });
      res.end(body);
    };
    if (req.method === 'POST') {
      const chunks = [];
      req.on('data', (c) => chunks.push(c));
      req.on('end', () => {
        let body;
        try { body = JSON.parse(Buffer.concat(chunks).toString('utf8') || '{}'); } catch (e) {
          send(400, 'bad JSON');
          return;
        }
        send(200, 'ok');
        events(url.pathname, body);
      });
      return;
    }
    if (url.pathname === '/job.json') return send(200, JSON.stringify(job), types['.json']);
    const glb = /^\/glb\/(\d+)\//.exec(url.pathname);
    let file = null;
    if (glb) file = glbs[Number(glb[1])];
    else {
      const rel = path.normalize(decodeURIComponent(url.pathname)).replace(/^([/\\])+/, '');
      const full = path.join(CLIENTS_DIR, rel);
      if (full.startsWith(CLIENTS_DIR + path.sep)) file = full;
    }
    if (!file || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      if (url.pathname !== '/favicon.ico') console.error(`render_gltf: 404 ${url.pathname}`);
      return send(404, 'not found');
    }
    send(200, fs.readFileSync(file), types[path.extname(file)] || 'application/octet-stream');
  });
  return new Promise((resolve, reject) => {
    server.on('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));  // port 0: a free one
  });
}

// Runs Chromium on `url` with a fresh profile until `until` resolves (a page report) or, when
// `until` is null, until Chromium exits by itself (--screenshot); then ends it and its children
// (its own process group) and removes the profile. Rejects on timeout or an early exit.
async function runChromium(url, extraFlags, until, timeoutMs) {
  const binary = process.env.CHROMIUM || 'chromium';
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'genusmap-chromium-'));
  const args = [
    '--headless', '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--hide-scrollbars', '--force-device-scale-factor=1', '--window-size=' + extraFlags.size,
    '--disable-background-networking', '--disable-component-update', '--no-first-run',
    '--no-default-browser-check', '--disable-extensions', '--mute-audio',
    `--user-data-dir=${profile}`, ...extraFlags.flags, url,
  ];
  trace(`${binary} ${args.join(' ')}`);
  const child = spawn(binary, args, { detached: true, stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  child.stdout.on('data', (d) => { log += d; });
  child.stderr.on('data', (d) => { log += d; });
  const exited = new Promise((resolve) => {
    child.on('exit', (code, signal) => resolve({ code, signal }));
    child.on('error', (e) => resolve({ code: -1, signal: null, error: e }));
  });
  const timedOut = delay(timeoutMs, 'timeout');
  try {
    const first = await Promise.race([until || exited.then(() => 'exit'), exited.then(() => 'exit'),
                                      timedOut]);
    if (first === 'timeout') throw new Error(`Chromium did not finish in ${timeoutMs / 1000} s`);
    if (first === 'exit' && until) {
      // Exited before the page reported: a crash or a bad flag; give the report a moment anyway.
      const late = await Promise.race([until, delay(200, null)]);
      if (late === null) {
        const e = await exited;
        throw new Error(`Chromium exited (${e.error ? e.error.message : `code ${e.code}`}) ` +
                        'before the page reported');
      }
    }
    if (!until) {
      const e = await exited;
      if (e.error || e.code !== 0)
        throw new Error(`Chromium failed (${e.error ? e.error.message : `code ${e.code}`})`);
    }
  } catch (e) {
    e.chromiumLog = log;
    throw e;
  } finally {
    const running = child.exitCode === null && child.signalCode === null;
    trace(`Chromium ${running ? 'running: ending it' : 'exited'}`);
    if (running) {
      try { process.kill(-child.pid, 'SIGTERM'); } catch (_) { /* already gone */ }
      const gone = await Promise.race([exited, delay(3000, null)]);
      if (gone === null) try { process.kill(-child.pid, 'SIGKILL'); } catch (_) { /* gone */ }
      await exited;
    }
    // Helpers (GPU, renderer, crashpad processes) left in its group once the browser has gone.
    try { process.kill(-child.pid, 'SIGKILL'); } catch (_) { /* none left */ }
    fs.rmSync(profile, { recursive: true, force: true });
    trace('Chromium gone');
  }
}

// A promise resolving to `value` after `ms`, whose timer does not keep Node running.
function delay(ms, value) {
  return new Promise((resolve) => setTimeout(() => resolve(value), ms).unref());
}

function sameStats(a, b) {
  return JSON.stringify(a) === JSON.stringify(b);
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  // GLTFLoader's texture path reads the browser global `self`: Node has no DOM to decode images
  // in, so the Node side loads a textured file without its textures (three.js logs that on
  // stderr); Chromium draws them.
  if (typeof globalThis.self === 'undefined') globalThis.self = globalThis;
  const frame = await import('./gltf_frame.mjs');
  let box, view, up;
  try {
    box = frame.parseVector(opts.box, 6, '--box');
    view = frame.parseVector(opts.view, 3, '--view');
    up = frame.parseVector(opts.up, 3, '--up');
    frame.makeCameraAndLights(box, view, up, 1);  // rejects a degenerate view here, not in the page
  } catch (e) {
    usage(e.message);
  }
  fs.mkdirSync(opts.out, { recursive: true });

  // The frames, with the Node side of each: load with GLTFLoader.parse, pose, read the stats.
  const glbs = [];
  const frames = [];
  const usedNames = new Set();
  for (const input of opts.inputs) {
    const index = glbs.length;
    glbs.push(path.resolve(input.file));
    let loaded;
    try {
      const bytes = fs.readFileSync(input.file);
      loaded = await frame.loadGltf(
        bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.length));
    } catch (e) {
      throw new Error(`${input.file}: three.js GLTFLoader failed: ${e.message}`);
    }
    for (const time of input.times) {
      let appliedTime;
      try {
        await frame.applyVariant(loaded, time);
        appliedTime = frame.pose(loaded, time);
      } catch (e) {
        usage(`${input.file}: ${e.message}`);
      }
      const stats = frame.frameStats(loaded);
      const positions = opts.positions ? frame.worldPositions(loaded) : undefined;
      // DIR/NAME_tTIME.png, made unique when a file and time are asked for twice.
      let name = `${path.basename(input.file).replace(/\.[^.]*$/, '')}_t${time}`
        .replace(/[^\w.%-]/g, '_');
      for (let k = 2; usedNames.has(name); k++) name = `${name}-${k}`;
      usedNames.add(name);
      frames.push({
        id: frames.length, url: `/glb/${index}/${encodeURIComponent(path.basename(input.file))}`,
        time, file: input.file, appliedTime, stats, positions, png: path.join(opts.out, `${name}.png`),
        report: null,
      });
    }
  }

  // The page's reports; the first error fails the run.
  let pageError = null;
  let signalDone;
  const done = new Promise((resolve) => { signalDone = resolve; });
  const events = (route, body) => {
    const m = /^\/frame\/(\d+)$/.exec(route);
    if (m && frames[Number(m[1])]) {
      frames[Number(m[1])].report = body;
      if (Number(m[1]) === 0) trace(`WebGL renderer: ${body.renderer}`);
    } else if (route === '/done') signalDone('done');
    else if (route === '/error') {
      pageError = pageError || body.message || 'unknown page error';
      signalDone('error');
    }
  };
  const job = {
    size: opts.size, box, view, up, readback: !opts.perFrame,
    frames: frames.map((f) => ({ id: f.id, url: f.url, time: f.time })),
  };
  const server = await startServer(job, glbs, events);
  const base = `http://127.0.0.1:${server.address().port}/render_gltf.html`;
  const chromiumFlags = { size: `${opts.size},${opts.size}`, flags: [] };
  let sessions = 0;
  try {
    if (!opts.perFrame) {
      // One session for every frame; the page posts each canvas as a PNG data URL.
      const timeout = (opts.timeout || 60 + 5 * frames.length) * 1000;
      sessions = 1;
      await runChromium(base, chromiumFlags, done, timeout);
      if (pageError) throw new Error(`page error: ${pageError}`);
      for (const f of frames) {
        if (!f.report || !f.report.png)
          throw new Error(`frame ${f.id} (${f.file} at ${f.time}) not reported`);
        const data = /^data:image\/png;base64,(.*)$/.exec(f.report.png);
        if (!data) throw new Error(`frame ${f.id}: page sent no PNG`);
        fs.writeFileSync(f.png, Buffer.from(data[1], 'base64'));
      }
    } else {
      // One `chromium --screenshot` per frame. Chromium takes the picture when the virtual time
      // budget is spent, whatever the page did: the picture counts only if the page reported the
      // frame before Chromium exited.
      for (const f of frames) {
        fs.rmSync(f.png, { force: true });
        const flags = {
          size: chromiumFlags.size,
          flags: ['--virtual-time-budget=10000', `--screenshot=${path.resolve(f.png)}`],
        };
        sessions++;
        await runChromium(`${base}?frame=${f.id}`, flags, null, (opts.timeout || 60) * 1000);
        if (pageError || !f.report) {
          fs.rmSync(f.png, { force: true });  // a picture of a failed page is no result
          if (pageError) throw new Error(`page error: ${pageError}`);
          throw new Error(`frame ${f.id} (${f.file} at ${f.time}): the page did not report it ` +
                          'before the screenshot');
        }
        if (!fs.existsSync(f.png)) throw new Error(`frame ${f.id}: Chromium wrote no screenshot`);
      }
    }
  } finally {
    server.close();
  }

  // The page posed the same files with the same code: its numbers must match Node's.
  for (const f of frames) {
    if (!f.report.webgl2) throw new Error(`frame ${f.id}: the page did not get a WebGL 2 context`);
    if (f.report.applied !== f.appliedTime || !sameStats(f.report.stats, f.stats))
      throw new Error(`frame ${f.id} (${f.file} at ${f.time}): page and Node disagree: ` +
                      `${JSON.stringify(f.report.stats)} vs ${JSON.stringify(f.stats)}`);
  }

  const results = frames.map((f) => {
    const image = decodePng(fs.readFileSync(f.png));
    if (image.width !== opts.size || image.height !== opts.size)
      throw new Error(`${f.png}: ${image.width}x${image.height}, not ${opts.size}x${opts.size}`);
    return {
      file: f.file, time: f.time, appliedTime: f.appliedTime, png: f.png,
      nonWhitePixels: countNonWhite(image),
      clips: f.stats.clips, duration: f.stats.duration, meshes: f.stats.meshes,
      visibleMeshes: f.stats.visibleMeshes, influences: f.stats.influences,
      ...(f.positions ? { positions: f.positions } : {}),
    };
  });
  console.log(JSON.stringify(results, null, 1));
  console.error(`render_gltf: ${frames.length} frames, ${sessions} Chromium session(s), ` +
                `${((Date.now() - STARTED) / 1000).toFixed(2)} s`);
}

main().catch((e) => {
  console.error(`render_gltf: ${e && e.message ? e.message : e}`);
  if (e && e.chromiumLog && e.chromiumLog.trim())
    console.error(`Chromium output:\n${e.chromiumLog.slice(-4000)}`);
  process.exit(1);
});
