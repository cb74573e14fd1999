// The live 3-D map: the city as planned against, truck, balconies, routes, and each vehicle
// live over a WebSocket (or a recorded flight in replay mode). ENU metres as the ground
// station sends them: x east, y north, z up (the camera's up is +z).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const params = new URLSearchParams(location.search);
const HIDE_CITY = params.has('nocity');   // tests: the same page without buildings
const TRAIL_MAX = 40000;
const VEHICLE_COLORS = [0xff3b6b, 0x3bd4ff, 0xffd23b, 0xb07bff, 0x5bff8a];
const STATUS_COLORS = { pending: 0xf0a030, delivered: 0x40d070, refused: 0xf05050 };

// What tests and the bench read (window.__gcs).
const stats = window.__gcs = {
  mode: null, connected: false, connects: 0, sceneName: null, cityTriangles: 0,
  firstCityFrameMs: null, frames: 0, statesReceived: 0, vehicles: {}, balconies: {},
  events: 0, lagsMs: [], replayT: null, replayRange: null, trailPoints: {},
};

// --- three.js scene ---------------------------------------------------------------------
const view = document.getElementById('view');
// A software rasteriser (SwiftShader, llvmpipe: no GPU) draws without multisampling at one pixel per
// pixel, several times cheaper: the page must not take the CPU the ground station flies on.
function softwareGL() {
  const gl = document.createElement('canvas').getContext('webgl');
  if (!gl) return false;
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return /swiftshader|llvmpipe|software/i.test(String(name));
}
stats.softwareGL = softwareGL();
const renderer = new THREE.WebGLRenderer({ antialias: !stats.softwareGL, preserveDrawingBuffer: true });
renderer.setPixelRatio(stats.softwareGL ? 1 : (window.devicePixelRatio || 1));
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1f24);
const camera = new THREE.PerspectiveCamera(50, 1, 0.5, 50000);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
controls.enableDamping = true;
// Frames are drawn on demand (a new state, the camera moving, replay time), not 60 a second: an
// idle tab costs nothing, and several tabs on a software renderer do not starve each other.
// Telemetry alone redraws at most STATE_FPS times a second (the states come at 20 Hz); the camera
// moving or a replay playing draws every display frame.
const STATE_FPS = 15;
let frameWanted = false, lastDrawn = 0, stateTimer = null;
function wantFrame() {
  if (!frameWanted) { frameWanted = true; requestAnimationFrame(frame); }
}
function wantStateFrame() {
  const wait = lastDrawn + 1000 / STATE_FPS - performance.now();
  if (wait <= 0) { wantFrame(); return; }
  if (stateTimer === null) stateTimer = setTimeout(() => { stateTimer = null; wantFrame(); }, wait);
}
controls.addEventListener('change', wantFrame);
scene.add(new THREE.HemisphereLight(0xdde6ff, 0x303030, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.4);
sun.position.set(-0.4, -0.7, 1.0);
scene.add(sun);

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
  wantFrame();
}
window.addEventListener('resize', resize);
resize();

let world = null;        // the static scene's group
let markerScale = 1;     // markers grow with the city so they stay visible (span / 150 m)
let cityPending = false; // a city was added: the next frame is its first
const balconyMeshes = {};
const vehicles = {};     // id -> {group, marker, trail, trailN, color, state}

// Box corners (ix, iy, iz in 0/1) -> index ix*4 + iy*2 + iz; six faces, two triangles each.
const BOX_TRIS = [
  [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6],   // west, east
  [0, 1, 5], [0, 5, 4], [2, 6, 7], [2, 7, 3],   // south, north
  [1, 3, 7], [1, 7, 5], [0, 4, 6], [0, 6, 2],   // top, bottom
];

function pushBox(out, corners) {
  for (const t of BOX_TRIS) for (const i of t) out.push(corners[i][0], corners[i][1], corners[i][2]);
}

function cityGeometry(obs) {
  const p = [];
  for (const [x0, y0, z0, x1, y1, z1] of obs.boxes) {
    const c = [];
    for (const x of [x0, x1]) for (const y of [y0, y1]) for (const z of [z0, z1]) c.push([x, y, z]);
    pushBox(p, c);
  }
  for (const ob of obs.oriented_boxes) {
    const [cx, cy, cz] = ob.center, h = ob.size.map(v => v / 2), R = ob.rotation;
    const c = [];
    for (const sx of [-1, 1]) for (const sy of [-1, 1]) for (const sz of [-1, 1]) {
      const l = [sx * h[0], sy * h[1], sz * h[2]];
      c.push([cx + R[0] * l[0] + R[1] * l[1] + R[2] * l[2],
              cy + R[3] * l[0] + R[4] * l[1] + R[5] * l[2],
              cz + R[6] * l[0] + R[7] * l[1] + R[8] * l[2]]);
    }
    pushBox(p, c);
  }
  for (const m of obs.meshes) {
    const v = m.vertices, t = m.triangles;
    for (let i = 0; i < t.length; i++) { const k = 3 * t[i]; p.push(v[k], v[k + 1], v[k + 2]); }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(p, 3));
  g.computeVertexNormals();  // not indexed: flat faces
  return g;
}

function line(points, color, opacity = 1, overlay = false) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(points.flat(), 3));
  const l = new THREE.Line(g, new THREE.LineBasicMaterial({ color, transparent: true, opacity,
                                                             depthTest: !overlay }));
  if (overlay) l.renderOrder = 2;  // drawn over the buildings: a route or trail behind a tower stays seen
  return l;
}

function buildScene(sc) {
  if (world) { scene.remove(world); }
  world = new THREE.Group();
  stats.sceneName = sc.name;
  document.getElementById('title').textContent = sc.name + (stats.mode === 'replay' ? ' (replay)' : '');
  const lo = sc.bounds.min, hi = sc.bounds.max;
  const size = [hi[0] - lo[0], hi[1] - lo[1]], mid = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2];
  const ms = Math.max(size[0], size[1], 100) / 150;
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(size[0], size[1]),
                                new THREE.MeshLambertMaterial({ color: 0x2c3440 }));
  ground.position.set(mid[0], mid[1], -0.05);
  world.add(ground);
  const grid = new THREE.GridHelper(Math.max(size[0], size[1]), 20, 0x3c4654, 0x3c4654);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(mid[0], mid[1], 0);
  world.add(grid);
  if (!HIDE_CITY) {
    const g = cityGeometry(sc.obstacles);
    stats.cityTriangles = g.attributes.position.count / 3;
    const city = new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: 0x9aa4b4, side: THREE.DoubleSide }));
    world.add(city);
    world.add(new THREE.LineSegments(new THREE.EdgesGeometry(g, 25),
                                     new THREE.LineBasicMaterial({ color: 0x4c5666 })));
  }
  // the truck and its pad
  const [tx, ty, tz] = sc.truck.position, [px, py] = sc.truck.pad_size;
  const pad = new THREE.Mesh(new THREE.BoxGeometry(px, py, Math.max(tz, 0.05)),
                             new THREE.MeshLambertMaterial({ color: 0x2f9e55 }));
  pad.position.set(tx, ty, Math.max(tz, 0.05) / 2);
  world.add(pad);
  const truck = new THREE.Mesh(new THREE.BoxGeometry(2.5 * ms, 1.2 * ms, 1.2 * ms),  // seen at any zoom
                               new THREE.MeshLambertMaterial({ color: 0x2f9e55, transparent: true, opacity: 0.6 }));
  truck.position.set(tx, ty, tz + 0.6 * ms);
  world.add(truck);
  for (const b of sc.balconies) {
    const m = new THREE.Mesh(new THREE.SphereGeometry(1.3 * ms, 16, 12),
                             new THREE.MeshBasicMaterial({ color: STATUS_COLORS.pending, depthTest: false }));
    m.renderOrder = 3;
    m.position.set(...b.position);
    world.add(m);
    balconyMeshes[b.name] = m;
    if (!(b.name in stats.balconies)) stats.balconies[b.name] = 'pending';
  }
  for (const r of sc.routes) world.add(line(r.points, 0x4aa3ff, 0.6, true));
  scene.add(world);
  // camera: the whole city from the south-west, above
  const span = Math.max(size[0], size[1], 100);
  markerScale = span / 150;
  for (const v of Object.values(vehicles)) v.body.scale.setScalar(markerScale);
  controls.target.set(mid[0], mid[1], 0);
  camera.position.set(mid[0] - 0.7 * span, mid[1] - 0.95 * span, 0.9 * span);
  controls.update();
  cityPending = true;
  renderBalconies();
  wantFrame();
}

function vehicle(id) {
  let v = vehicles[id];
  if (v) return v;
  const color = VEHICLE_COLORS[(Object.keys(vehicles).length) % VEHICLE_COLORS.length];
  const group = new THREE.Group();
  const marker = new THREE.Mesh(new THREE.ConeGeometry(1.6, 4.8, 12),
                                new THREE.MeshBasicMaterial({ color, depthTest: false }));
  marker.rotation.x = -Math.PI / 2;  // the cone's tip along +y (north) before the heading turns it
  marker.renderOrder = 4;
  const body = new THREE.Group();
  body.add(marker);
  body.scale.setScalar(markerScale);
  group.add(body);
  const drop = line([[0, 0, 0], [0, 0, -1]], color, 0.35);  // a plumb line to the ground
  group.add(drop);
  const tg = new THREE.BufferGeometry();
  tg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * TRAIL_MAX), 3));
  tg.setDrawRange(0, 0);
  const trail = new THREE.Line(tg, new THREE.LineBasicMaterial({ color, depthTest: false }));
  trail.frustumCulled = false;
  trail.renderOrder = 2;
  scene.add(group, trail);
  group.visible = false;
  v = vehicles[id] = { id, group, body, drop, trail, trailN: 0, color, state: null, dirty: false };
  return v;
}

function setTrail(v, points) {
  const a = v.trail.geometry.attributes.position;
  const n = Math.min(points.length, TRAIL_MAX);
  for (let i = 0; i < n; i++) a.setXYZ(i, points[i][0], points[i][1], points[i][2]);
  v.trailN = n;
  stats.trailPoints[v.id] = n;
  a.needsUpdate = true;
  v.trail.geometry.setDrawRange(0, n);
}

function pushTrail(v, p) {
  const a = v.trail.geometry.attributes.position;
  if (v.trailN > 0) {
    const i = v.trailN - 1, dx = a.getX(i) - p[0], dy = a.getY(i) - p[1], dz = a.getZ(i) - p[2];
    if (dx * dx + dy * dy + dz * dz < 0.25) return;
  }
  if (v.trailN >= TRAIL_MAX) return;
  a.setXYZ(v.trailN++, p[0], p[1], p[2]);
  stats.trailPoints[v.id] = v.trailN;
  a.needsUpdate = true;
  v.trail.geometry.setDrawRange(0, v.trailN);
}

function placeVehicle(v, s) {
  if (!s.position) return;
  const [x, y, z] = s.position;
  v.group.visible = true;
  v.group.position.set(x, y, z);
  v.body.rotation.z = -THREE.MathUtils.degToRad(s.heading_deg || 0);  // compass: clockwise from north
  v.drop.scale.set(1, 1, Math.max(z, 0.01));
  stats.vehicles[s.vehicle_id] = { position: s.position, mode: s.mode, armed: s.armed, t_s: s.t_s,
                                   leg: s.leg_name, battery_pct: s.battery_pct };
}

// --- the side panel ------------------------------------------------------------------------
const fmt = (x, d = 0) => (x === null || x === undefined) ? '-' : Number(x).toFixed(d);
let panelDue = 0;
function renderVehicles(now, force = false) {
  if (now < panelDue && !force) return;
  panelDue = now + 200;
  const rows = [];
  for (const [id, v] of Object.entries(vehicles)) {
    const s = v.state;
    if (!s) continue;
    const col = '#' + v.color.toString(16).padStart(6, '0');
    rows.push(`<tr><td style="color:${col}">${id}</td><td>${s.mode}${s.armed ? '' : ' (disarmed)'}</td>` +
      `<td>${fmt(s.position && s.position[2], 1)}</td><td>${fmt(s.speed_mps, 1)}</td>` +
      `<td>${fmt(s.heading_deg)}</td><td>${fmt(s.battery_pct)}%</td>` +
      `<td title="sortie ${s.sortie}">${s.leg_name || '-'}</td></tr>`);
  }
  document.querySelector('#vehicles tbody').innerHTML = rows.join('');
}

function renderBalconies() {
  const ul = document.getElementById('balconies');
  ul.innerHTML = Object.entries(stats.balconies)
    .map(([n, st]) => `<li class="${st}">${n}: ${st}</li>`).join('');
  for (const [n, st] of Object.entries(stats.balconies)) {
    if (balconyMeshes[n]) balconyMeshes[n].material.color.setHex(STATUS_COLORS[st] || 0xffffff);
  }
  wantFrame();
}

function eventText(e) {
  const v = e.vehicle_id ? `vehicle ${e.vehicle_id}: ` : '';
  switch (e.kind) {
    case 'parcel_released':
      return `${v}parcel released at ${e.target}, ${e.delivered ? 'delivered' : 'refused (off target)'}` +
             (e.offset_m !== null && e.offset_m !== undefined ? ` (${fmt(e.offset_m, 2)} m)` : '');
    case 'failsafe': return `${v}FAILSAFE ${e.reason}`;
    case 'hold': return `${v}hold: ${e.reason}` + (e.distance_m ? ` (${fmt(e.distance_m, 1)} m)` : '');
    case 'resume': return `${v}resumed: ${e.reason}`;
    case 'link_lost': return `${v}LINK LOST (silent ${fmt(e.silent_s, 1)} s)`;
    case 'link_back': return `${v}link back after ${fmt(e.lost_for_s, 1)} s`;
    case 'alert': return `${v}${e.text}`;
    case 'sortie_started': return `${v}sortie ${e.sortie} started: ${(e.targets || []).join(' ')}`;
    case 'sortie_done': return `${v}sortie ${e.sortie} ${e.success ? 'done' : 'FAILED'}, ` +
                               `${e.parcels_delivered} delivered` + (e.message ? ` (${e.message})` : '');
    case 'leg_progress': return `${v}leg ${e.leg_name}`;
    case 'notice': return `${v}${e.text}`;
    default: return `${v}${e.kind}`;
  }
}

const eventList = document.getElementById('events');
const QUIET_EVENTS = new Set(['upload_progress']);  // the status line's business, not the list's
function addEvent(e, t) {
  if (QUIET_EVENTS.has(e.kind)) return;
  if (e.kind === 'parcel_released') {
    stats.balconies[e.target] = e.delivered ? 'delivered' : 'refused';
    renderBalconies();
  }
  const li = document.createElement('li');
  li.className = 'ev-' + e.kind;
  const when = (t !== undefined && t !== null) ? `t=${fmt(t, 1)} s ` : '';
  li.textContent = when + eventText(e);
  eventList.insertBefore(li, eventList.firstChild);
  while (eventList.children.length > 300) eventList.removeChild(eventList.lastChild);
  stats.events += 1;
}

// --- live ------------------------------------------------------------------------------------
let clockOffsetS = 0;
let replaying = false;
function applyState(s) {
  const v = vehicle(s.vehicle_id);
  v.state = s;
  v.dirty = true;
  stats.statesReceived += 1;
  wantStateFrame();
}

function applySnapshot(snap) {
  eventList.innerHTML = '';
  stats.events = 0;
  if (snap.balconies) Object.assign(stats.balconies, snap.balconies);
  if (snap.scene) buildScene(snap.scene);
  for (const [id, pts] of Object.entries(snap.trails || {})) setTrail(vehicle(Number(id)), pts);
  for (const s of snap.vehicles || []) applyState(s);
  for (const e of snap.events || []) addEvent(e, e.t_s);
  renderBalconies();
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  const conn = document.getElementById('conn');
  ws.onopen = () => { stats.connected = true; stats.connects += 1; conn.textContent = 'live'; };
  ws.onclose = () => {
    stats.connected = false;
    if (replaying) return;
    conn.textContent = 'disconnected: retrying';
    setTimeout(connect, 1000);  // the ground station flies on; this tab catches up on reconnect
  };
  ws.onmessage = (msg) => {
    const m = JSON.parse(msg.data);
    if (m.kind === 'hello') {
      clockOffsetS = m.clock_offset_s;
      if (m.mode === 'replay') {  // a recorded flight: the page plays it by itself
        replaying = true;
        ws.close();
        if (!rep) startReplay();
        return;
      }
      stats.mode = m.mode;
      applySnapshot(m.snapshot);
    } else if (m.kind === 'batch') {
      for (const e of m.events) {
        if (e.kind === 'plan_ready') { buildScene(e.scene); continue; }
        addEvent(e, e.t_s);
      }
      for (const s of m.states) applyState(s);
    }
  };
}

// --- replay ----------------------------------------------------------------------------------
let rep = null;  // {doc, t, playing, speed, shown}
function bisect(ts, t) {  // last index with ts[i] <= t (or -1)
  let lo = 0, hi = ts.length;
  while (lo < hi) { const m = (lo + hi) >> 1; if (ts[m] <= t) lo = m + 1; else hi = m; }
  return lo - 1;
}

async function startReplay() {
  const doc = await (await fetch('/api/replay')).json();
  stats.mode = 'replay';
  document.getElementById('replay').hidden = false;
  document.getElementById('conn').textContent = `replay of ${doc.logs.length} log(s)`;
  buildScene(doc.scene);
  rep = { doc, t: doc.t_min_s, playing: false, speed: 10, shownEvents: -1 };
  stats.replayRange = [doc.t_min_s, doc.t_max_s];
  for (const [id, tr] of Object.entries(doc.vehicles)) {
    const v = vehicle(Number(id));
    setTrail(v, tr.position);
    v.replay = tr;
  }
  const slider = document.getElementById('slider'), play = document.getElementById('play');
  slider.oninput = () => { rep.t = doc.t_min_s + (doc.t_max_s - doc.t_min_s) * slider.value / 1000; showReplay(); };
  play.onclick = () => {
    rep.playing = !rep.playing;
    play.textContent = rep.playing ? 'pause' : 'play';
    lastFrame = performance.now();
    wantFrame();
  };
  document.getElementById('speed').onchange = (e) => { rep.speed = Number(e.target.value); };
  showReplay();
}

function showReplay() {
  const doc = rep.doc, t = rep.t;
  stats.replayT = t;
  document.getElementById('clock').textContent = `t = ${t.toFixed(1)} s of ${doc.t_max_s.toFixed(1)} s`;
  document.getElementById('slider').value = String(Math.round(1000 * (t - doc.t_min_s) /
                                                         Math.max(1e-9, doc.t_max_s - doc.t_min_s)));
  for (const v of Object.values(vehicles)) {
    const tr = v.replay;
    if (!tr) continue;
    const i = bisect(tr.t_s, t);
    if (i < 0) { v.group.visible = false; v.trail.geometry.setDrawRange(0, 0); continue; }
    const j = Math.min(i + 1, tr.t_s.length - 1);
    const f = j > i ? Math.min(1, (t - tr.t_s[i]) / (tr.t_s[j] - tr.t_s[i])) : 0;
    const p = tr.position[i].map((c, k) => c + f * (tr.position[j][k] - c));
    const s = { vehicle_id: tr.vehicle_id, position: p, heading_deg: tr.heading_deg[i], mode: tr.mode[i],
                armed: tr.armed[i], battery_pct: tr.battery_pct[i], speed_mps: tr.speed_mps[i],
                leg_name: tr.leg_name[i], sortie: tr.sortie[i], t_s: t };
    v.state = s;
    placeVehicle(v, s);
    v.trail.geometry.setDrawRange(0, i + 1);
  }
  wantFrame();
  renderVehicles(performance.now(), true);
  const n = bisect(doc.events.map(e => e.t_s), t) + 1;
  if (n !== rep.shownEvents) {
    rep.shownEvents = n;
    eventList.innerHTML = '';
    for (const b of Object.keys(stats.balconies)) stats.balconies[b] = 'pending';
    for (const e of doc.events.slice(0, n)) addEvent(e, e.t_s);
    renderBalconies();
  }
}

// --- the frame loop ------------------------------------------------------------------------
let lastFrame = performance.now();
function frame(now) {
  frameWanted = false;
  const dt = Math.max(0, (now - lastFrame) / 1000);
  lastFrame = now;
  if (rep && rep.playing) {
    rep.t = Math.min(rep.doc.t_max_s, rep.t + dt * rep.speed);
    if (rep.t >= rep.doc.t_max_s) { rep.playing = false; document.getElementById('play').textContent = 'play'; }
    showReplay();
  }
  const drawn = [];
  for (const v of Object.values(vehicles)) {
    if (!v.dirty || !v.state) continue;
    v.dirty = false;
    placeVehicle(v, v.state);
    if (v.state.position) pushTrail(v, v.state.position);
    drawn.push(v.state);
  }
  const moving = controls.update();  // damping: the camera still glides
  const t0 = performance.now();
  renderer.render(scene, camera);
  lastDrawn = now;
  stats.renderMs = 0.9 * (stats.renderMs || 0) + 0.1 * (performance.now() - t0);
  stats.frames += 1;
  if (cityPending) {
    cityPending = false;
    const gl = renderer.getContext();
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));  // waits for the GPU
    if (stats.firstCityFrameMs === null) stats.firstCityFrameMs = performance.now();
  }
  if (stats.mode === 'live') {
    const nowS = Date.now() / 1000;
    for (const s of drawn) {
      stats.lagsMs.push(1000 * (nowS - (s.wall_s + clockOffsetS)));
      if (stats.lagsMs.length > 5000) stats.lagsMs.splice(0, 1000);
    }
  }
  renderVehicles(now);
  if (moving || (rep && rep.playing)) wantFrame();
}
wantFrame();

// The server's hello says whether it follows a live flight or holds a replay.
connect();
