// The Guff viewer (docs/viewer.md): connects to the guffd that served the page, learns the
// character types, subscribes to the stream and draws every character it receives, with the
// world's entities and shots from a slow GetSnapshot poll. window.guffViewer is the test hook
// (tests/js/viewer_test.mjs): read-only state and a canvas read-back, nothing a user needs.
import { Vector3 } from 'three';

import { CharacterView, TypeModel } from './characters.js';
import { loadAssets } from './assets.js';
import { Connection, CallError } from './connection.js';
import { Hud } from './hud.js';
import * as proto from './proto.js';
import { Scene } from './scene.js';
import { DeltaResolver } from './delta.js';

const $ = (id) => document.getElementById(id);
const SNAPSHOT_PERIOD_MS = 250;
const VIEW_PERIOD_MS = 250; // a budgeted stream's view follows the camera at most this often

const app = {
  conn: null,
  scene: null,
  hud: null,
  types: [],
  decodeInfos: [], // per type index, TypeModel.decodeInfo: what the delta resolver's poses need
  resolver: new DeltaResolver(), // POSE_JOINTS_QUANTIZED_DELTA baselines of the current stream
  views: new Map(), // character id -> CharacterView
  frame: proto.newFrame(),
  frames: 0, // frames received on this page
  headers: 0, // compact headers restored (delta formats: ClientReport.compact_header)
  removed: 0, // views disposed because a frame neither sent nor deferred their character
  fps: Number($('fps').value),
  format: Number($('format').value),
  selected: 0,
  serverInfo: null,
  snapshotTimer: 0,
  shotsSeen: new Set(),
  shotsDrawn: 0,
  errorShown: false,
  maxKbps: budgetOfUrl(), // ?max_kbps=N: the stream's bandwidth budget (undefined: none asked)
  reported: null, // the connection whose stream the first report opened (views go only to it)
  viewSent: null, // the last view reported, to send only changes
  viewAt: 0,
};

// ---- the budget: ?max_kbps=N (docs/network.md "Bandwidth budget") -----------------------------
// In the query rather than a control: a budget is a property of the link the page is opened over,
// and a test or a bookmark sets it before the first report. guffd checks the range (0: none; else
// 16 to 1,000,000) and ends the stream with a visible error otherwise; anything not a whole
// number is not a budget at all.
function budgetOfUrl() {
  const text = new URLSearchParams(location.search).get('max_kbps');
  if (text === null) return undefined;
  if (!/^\d+$/.test(text.trim())) {
    console.warn(`guff: max_kbps=${text} is not a whole number of kbit/s; no budget`);
    return undefined;
  }
  return Number(text);
}

// The camera as a ClientReport.view: the eye, where it looks and the half angle of a cone around
// the whole frustum (its corners: the vertical half fov widened by the diagonal of the aspect).
const viewForward = new Vector3();
function cameraView() {
  const camera = app.scene.camera;
  camera.getWorldDirection(viewForward);
  const tanHalf = Math.tan((camera.fov * Math.PI) / 360);
  const halfAngle = Math.min(Math.PI, Math.atan(tanHalf * Math.hypot(1, camera.aspect)));
  const { x, y, z } = camera.position;
  return { eye: { x, y, z }, forward: { x: viewForward.x, y: viewForward.y, z: viewForward.z }, halfAngle };
}

// Within a world unit and a milliradian or so: closer than that changes no priority that matters.
function sameView(a, b) {
  const near = (p, q, eps) => Math.abs(p.x - q.x) <= eps && Math.abs(p.y - q.y) <= eps && Math.abs(p.z - q.z) <= eps;
  return b !== null && near(a.eye, b.eye, 1) && near(a.forward, b.forward, 1e-3) &&
    Math.abs(a.halfAngle - b.halfAngle) <= 1e-3;
}

// Budgeted streams only (without a budget the server ignores the view): the camera, when it has
// moved, a few times a second at most.
function reportView(now) {
  if (!app.maxKbps || app.reported !== app.conn || now - app.viewAt < VIEW_PERIOD_MS) return;
  app.viewAt = now;
  const view = cameraView();
  if (sameView(view, app.viewSent)) return;
  app.viewSent = view;
  app.conn.report(proto.encodeClientReport({ view }));
}

// ---- errors ---------------------------------------------------------------------------------
function showError(title, text, askToken = false) {
  app.errorShown = true;
  $('error-title').textContent = title;
  $('error-text').textContent = text;
  $('token-form').style.display = askToken ? 'flex' : 'none';
  $('error').classList.add('shown');
  $('hud').textContent = title;
}

function hideError() {
  app.errorShown = false;
  $('error').classList.remove('shown');
}

function refused(e) {
  if (e instanceof CallError && e.status === 'UNAUTHENTICATED') {
    showError(
      'guffd refused the token',
      `${e.method}: UNAUTHENTICATED (${e.detail}). This guffd wants a token from its token file: enter it below, or ` +
        'open the page as …/#token=TOKEN (the part after # never leaves the browser).',
      true,
    );
  } else {
    showError('guffd refused the viewer', e.message, false);
  }
}

// ---- the token: #token=… once (then out of the address bar), else this tab's last one ------
function initialToken() {
  const m = /(?:^#|&)token=([^&]*)/.exec(location.hash);
  if (m) {
    const token = decodeURIComponent(m[1]);
    sessionStorage.setItem('guff-token', token);
    history.replaceState(null, '', location.pathname + location.search);
    return token;
  }
  return sessionStorage.getItem('guff-token') ?? '';
}

// ---- connecting -----------------------------------------------------------------------------
async function connect(token) {
  app.conn?.close();
  for (const v of app.views.values()) v.dispose();
  app.views.clear();
  select(0);
  const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/guff`;
  const conn = new Connection(url, token, {
    onFrame: (bytes) => {
      if (app.conn === conn) onFrame(bytes); // not a replaced connection's late frames (its baselines)
    },
    onStreamEnd: (code, message) => {
      if (app.conn !== conn) return;
      refused(new CallError('Stream', code, message));
    },
    onClose: (code, reason) => {
      if (app.conn !== conn || app.errorShown) return;
      showError('the connection to guffd closed', `WebSocket close ${code}${reason ? `: ${reason}` : ''}. Reload to reconnect.`);
    },
  });
  app.conn = conn;
  try {
    await conn.open();
    app.serverInfo = proto.decodeServerInfo(await conn.call('GetServerInfo', proto.EMPTY_MESSAGE));
    const types = proto.decodeListTypes(await conn.call('ListTypes', proto.EMPTY_MESSAGE));
    app.types = types.map((info, i) => new TypeModel(info, i));
    app.decodeInfos = app.types.map((t) => t.decodeInfo);
    await loadAssets(conn, app.types);
  } catch (e) {
    refused(e);
    return;
  }
  hideError();
  app.resolver.reset(); // a new stream: the server holds none of the old one's baselines
  // decodesEveryFrame: every frame goes through the resolver, in order (docs/network.md "Acknowledgements").
  // A budget from the URL, with the camera's view, from the first frame on.
  app.viewSent = app.maxKbps ? cameraView() : null;
  conn.report(proto.encodeClientReport({
    fps: app.fps, format: app.format, all: true, decodesEveryFrame: true, maxKbps: app.maxKbps,
    view: app.viewSent ?? undefined, compactHeader: true, // delta formats: the resolver restores them
  }));
  app.reported = conn;
  clearInterval(app.snapshotTimer);
  app.snapshotTimer = setInterval(pollSnapshot, SNAPSHOT_PERIOD_MS);
}

// ---- the stream -----------------------------------------------------------------------------
function onFrame(bytes) {
  const t0 = performance.now();
  const f = proto.decodeFrame(bytes, app.frame);
  ++app.frames;
  // Delta records against this stream's earlier frames (every frame, before anything may skip a
  // character), then the acknowledgement: a report of only ack_tick (and missing_baseline when a
  // delta named a baseline we do not hold, after which the server sends keys).
  const resolved = app.resolver.resolve(f, app.decodeInfos);
  app.headers += resolved.headers;
  if (resolved.ackTick !== 0 || resolved.missing) {
    app.conn.report(proto.encodeClientReport({ ackTick: resolved.ackTick, missingBaseline: resolved.missing }));
  }
  for (let i = 0; i < f.count; ++i) {
    const c = f.characters[i];
    let view = app.views.get(c.id);
    if (c.header.length !== 0) {  // its compact header's baseline is lost (reported): kept as it was
      if (view) view.seen = app.frames;
      continue;
    }
    if (!view) {
      const type = app.types[c.typeIndex];
      if (!type) continue;
      view = new CharacterView(c.id, type, $('show-labels').checked);
      app.views.set(c.id, view);
      app.scene.characters.add(view.group);
    }
    try {
      view.update(c, app.frames);
    } catch (e) {
      showError('a pose did not decode', `character ${c.id}: ${e.message}`);
    }
  }
  // A budget's deferred characters are still there, as they were: kept, with their last pose.
  for (let i = 0; i < f.deferredCount; ++i) {
    const view = app.views.get(f.deferred[i]);
    if (view) view.seen = app.frames;
  }
  for (const [id, view] of app.views) {
    if (view.seen === app.frames) continue;
    view.dispose();
    app.views.delete(id);
    ++app.removed;
    if (app.selected === id) select(0);
  }
  if (app.frames === 1) app.scene.fit([...app.views.values()]);
  if (app.selected) updateSelection();
  app.hud.frame(f, bytes.length + 1, performance.now() - t0);
}

async function pollSnapshot() {
  if (!app.conn) return;
  try {
    const snap = proto.decodeSnapshot(await app.conn.call('GetSnapshot', proto.EMPTY_MESSAGE));
    app.scene.setEntities(snap.entities);
    for (const s of snap.shots ?? []) {
      const key = `${s.tick}:${s.shooter}:${s.hit}`;
      if (app.shotsSeen.has(key)) continue;
      app.shotsSeen.add(key);
      if (s.tick + 120 < snap.tick) continue; // too old to draw
      const target = app.views.get(s.hit);
      const to = target ? target.position.clone().setZ(target.position.z + 45) : null;
      if (!to) continue;
      app.scene.addShot({ x: s.origin.x, y: s.origin.y, z: s.origin.z }, to);
      ++app.shotsDrawn;
    }
    if (app.shotsSeen.size > 4096) app.shotsSeen.clear();
  } catch (e) {
    if (e instanceof CallError && e.status !== 'UNAVAILABLE') console.warn(`guff: ${e.message}`);
  }
}

// ---- selection and commands -----------------------------------------------------------------
function fillSelect(select, names) {
  select.replaceChildren(...names.map((n) => new Option(n, n)));
}

function select(id) {
  const old = app.views.get(app.selected);
  old?.setSelected(false);
  app.selected = id;
  const view = app.views.get(id);
  view?.setSelected(true);
  for (const b of ['damage', 'event', 'send-event', 'state', 'force-state']) $(b).disabled = !view;
  $('command-status').textContent = '';
  if (!view) {
    $('selected-name').textContent = 'click a character';
    return;
  }
  fillSelect($('event'), view.type.info.events);
  fillSelect($('state'), view.type.info.states);
  updateSelection();
}

function updateSelection() {
  const view = app.views.get(app.selected);
  if (view) $('selected-name').textContent = `#${view.id} ${view.type.info.name}, ${view.state}`;
}

async function command(kind, value) {
  const id = app.selected;
  if (!id || !app.conn) return;
  $('command-status').textContent = '…';
  try {
    await app.conn.call('Command', proto.encodeCommand(kind, id, value));
    $('command-status').textContent = `${kind}: OK`;
  } catch (e) {
    $('command-status').textContent = e instanceof CallError ? `${e.status}: ${e.detail}` : e.message;
  }
}

// ---- the page -------------------------------------------------------------------------------
function wire() {
  $('fps').addEventListener('change', () => {
    app.fps = Number($('fps').value);
    app.conn?.report(proto.encodeClientReport({ fps: app.fps }));
  });
  $('format').addEventListener('change', () => {
    app.format = Number($('format').value);
    app.conn?.report(proto.encodeClientReport({ format: app.format }));
  });
  $('show-labels').addEventListener('change', () => {
    for (const v of app.views.values()) v.label.visible = $('show-labels').checked;
  });
  $('damage').addEventListener('click', () => command('damage', 1));
  $('send-event').addEventListener('click', () => command('event', $('event').value));
  $('force-state').addEventListener('click', () => command('force_state', $('state').value));
  $('token-form').addEventListener('submit', (e) => {
    e.preventDefault();
    const token = $('token').value;
    sessionStorage.setItem('guff-token', token);
    hideError();
    connect(token);
  });
  window.addEventListener('keydown', (e) => {
    if (e.key === 'f' && e.target === document.body) app.scene.fit([...app.views.values()], true);
  });
  // A click (not a drag of the orbit camera) selects the character under it.
  const canvas = $('view');
  let down = null;
  canvas.addEventListener('pointerdown', (e) => {
    down = { x: e.clientX, y: e.clientY };
  });
  canvas.addEventListener('pointerup', (e) => {
    if (down && Math.hypot(e.clientX - down.x, e.clientY - down.y) < 5) select(app.scene.pick(e.clientX, e.clientY));
    down = null;
  });
}

function loop(last) {
  requestAnimationFrame((now) => {
    const t0 = performance.now();
    app.scene.render(Math.min(0.1, (now - last) / 1000));
    app.hud.rendered(now, performance.now() - t0);
    reportView(now);
    loop(now);
  });
}

app.scene = new Scene($('view'), $('labels'));
app.hud = new Hud($('hud'), () => ({ characters: app.views.size, info: app.serverInfo, types: app.types }));
wire();
loop(performance.now());
connect(initialToken());

window.guffViewer = {
  get frames() {
    return app.frames;
  },
  get removed() {
    return app.removed;
  },
  get headers() {
    return app.headers;
  },
  stats: () => app.hud.snapshot(),
  characters: () =>
    [...app.views.values()].map((v) => ({
      id: v.id, x: v.position.x, y: v.position.y, z: v.position.z, heading: v.heading, state: v.state,
      label: v.labelElement.textContent, drawn: v.drawnKind,
    })),
  capture: (options) => app.scene.capture(options),
  // Frames every character, or only those whose ids are given.
  fit: (ids) => app.scene.fit([...app.views.values()].filter((v) => !ids || ids.includes(v.id)), true),
  selected: () => app.selected,
  entities: () => [...app.scene.entities.values()].map((m) => ({ name: m.name, x: m.position.x, y: m.position.y })),
  get shotsDrawn() {
    return app.shotsDrawn;
  },
  geometry: () => app.types.map((t) => Boolean(t.assets)),
};
