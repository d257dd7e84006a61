// The guff.v1 messages the viewer reads and writes (proto/guff/v1/guff.proto), in protobuf's
// binary encoding, by hand: a reader over a Uint8Array and a writer. Hand-written rather than
// protobufjs because the viewer needs a dozen messages, the Frame decoder runs for every frame
// and can reuse its objects and point into the received bytes (the pose stays a subarray, no
// copy), and there is no code generation step to keep in the build. SCHEMA lists every field
// used with its number; tests/js/proto_schema_test.mjs checks it against guff.proto, so a
// renumbered or renamed field fails the suite instead of decoding garbage.

export const SCHEMA = {
  GetServerInfoRequest: {},
  ServerInfo: { version: 1, tick_rate_hz: 2, max_fps: 3, max_streams: 4, auth_required: 5 },
  ListTypesRequest: {},
  ListTypesReply: { types: 1 },
  CharacterTypeInfo: {
    name: 1, fps_ref: 2, joint_names: 3, parents: 4, bind_local: 5, states: 6, sequences: 7, num_vertices: 8,
    events: 9,
  },
  GetTypeAssetsRequest: { type: 1 },
  TypeAssets: { content_hash: 2, num_joints: 4, num_vertices: 5, inverse_bind: 6, sections: 7, max_conversion_error: 8 },
  TypeAssetsSection: {
    shader: 1, first_vertex: 3, num_vertices: 4, num_triangles: 5, positions: 6, normals: 7, triangles: 9, joints: 10,
    weights: 11,
  },
  Vec3: { x: 1, y: 2, z: 3 },
  SpawnRequest: { type: 1, position: 2, heading: 3, state: 4 },
  SpawnReply: { id: 1 },
  CommandRequest: { event: 1, force_state: 2, damage: 3 },
  SendEvent: { id: 1, event: 2 },
  ForceState: { id: 1, state: 2 },
  Damage: { id: 1, hits: 2 },
  GetSnapshotRequest: { include_binary: 1 },
  CharacterSummary: { id: 1, type: 2, state: 3, sequence: 4, frame: 5, life: 6, position: 7, clock: 8 },
  EntitySummary: { id: 1, player: 2, position: 3 },
  ShotSummary: { tick: 1, shooter: 2, hit: 3, distance: 4, origin: 5 },
  Snapshot: { tick: 1, time: 2, characters: 3, entities: 4, shots: 6 },
  ClientReport: {
    fps: 1, interest: 2, format: 3, ack_tick: 4, missing_baseline: 5, decodes_every_frame: 6, max_kbps: 7, view: 8,
    compact_header: 9,
  },
  View: { eye: 1, forward: 2, half_angle: 3 },
  Interest: { all: 1 },
  CharacterFrame: {
    id: 1, type_index: 2, state_index: 3, sequence_index: 4, frame: 5, clock: 6, position: 7, heading: 8, format: 9,
    pose: 10, following_index: 11, blend_weight: 12, header: 13,
  },
  Frame: {
    tick: 1, server_time: 2, sampled_unix_ns: 3, drops: 4, characters: 5, fps: 6, deferred_id_gaps: 7, max_kbps: 8,
    budget_kbps: 9,
  },
};

const F = SCHEMA;
const utf8 = new TextDecoder();
const utf8Encoder = new TextEncoder();
const TWO32 = 4294967296;

export class ProtoError extends Error {}

// ---- reading ----------------------------------------------------------------------------------

export class Reader {
  constructor(bytes, start = 0, end = bytes.length) {
    this.bytes = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.pos = start;
    this.end = end;
    this.hi = 0; // the high 32 bits of the last varint
  }
  more() {
    return this.pos < this.end;
  }
  need(n) {
    if (this.pos + n > this.end) throw new ProtoError('message truncated');
  }
  // The low 32 bits (unsigned) of a varint; its high bits land in this.hi.
  varint() {
    let lo = 0;
    let hi = 0;
    let shift = 0;
    for (let i = 0; i < 10; ++i) {
      this.need(1);
      const b = this.bytes[this.pos++];
      if (shift < 28) lo |= (b & 0x7f) << shift;
      else if (shift === 28) {
        lo |= (b & 0x0f) << 28;
        hi |= (b & 0x7f) >> 4;
      } else hi |= (b & 0x7f) << (shift - 32);
      shift += 7;
      if (b < 0x80) {
        this.hi = hi >>> 0;
        return lo >>> 0;
      }
    }
    throw new ProtoError('varint longer than 10 bytes');
  }
  uint32() {
    return this.varint();
  }
  int32() {
    return this.varint() | 0;
  }
  bool() {
    return this.varint() !== 0;
  }
  // uint64 / int64 as a Number (exact below 2^53; nanoseconds since 1970 keep ~256 ns).
  uint64() {
    const lo = this.varint();
    return this.hi * TWO32 + lo;
  }
  int64() {
    const lo = this.varint();
    return (this.hi | 0) * TWO32 + lo;
  }
  double() {
    this.need(8);
    const v = this.view.getFloat64(this.pos, true);
    this.pos += 8;
    return v;
  }
  float() {
    this.need(4);
    const v = this.view.getFloat32(this.pos, true);
    this.pos += 4;
    return v;
  }
  // A length-delimited field: [start, end) of its bytes.
  delimited() {
    const n = this.varint();
    this.need(n);
    const start = this.pos;
    this.pos += n;
    return [start, this.pos];
  }
  bytesView() {
    const [s, e] = this.delimited();
    return this.bytes.subarray(s, e);
  }
  string() {
    return utf8.decode(this.bytesView());
  }
  sub() {
    const [s, e] = this.delimited();
    return new Reader(this.bytes, s, e);
  }
  skip(wire) {
    switch (wire) {
      case 0: this.varint(); return;
      case 1: this.need(8); this.pos += 8; return;
      case 2: this.delimited(); return;
      case 5: this.need(4); this.pos += 4; return;
      default: throw new ProtoError(`wire type ${wire}`);
    }
  }
  // Each field as (number, wire type); fn reads it (or returns false to have it skipped).
  fields(fn) {
    while (this.more()) {
      const key = this.varint();
      const wire = key & 7;
      if (fn(key >>> 3, wire) === false) this.skip(wire);
    }
  }
  // A repeated scalar, packed (wire type 2) or not: each value through read().
  repeated(wire, read, push) {
    if (wire !== 2) {
      push(read());
      return;
    }
    const [start, end] = this.delimited();
    const saved = this.end;
    this.pos = start; // back to the start of the packed run
    this.end = end;
    while (this.pos < end) push(read());
    this.end = saved;
    this.pos = end;
  }
}

function vec3(r, out = { x: 0, y: 0, z: 0 }) {
  out.x = 0;
  out.y = 0;
  out.z = 0;
  r.fields((n) => {
    if (n === F.Vec3.x) out.x = r.float();
    else if (n === F.Vec3.y) out.y = r.float();
    else if (n === F.Vec3.z) out.z = r.float();
    else return false;
  });
  return out;
}

export function decodeServerInfo(bytes) {
  const r = new Reader(bytes);
  const out = { version: '', tickRateHz: 0, maxFps: 0, maxStreams: 0, authRequired: false };
  r.fields((n) => {
    if (n === F.ServerInfo.version) out.version = r.string();
    else if (n === F.ServerInfo.tick_rate_hz) out.tickRateHz = r.uint32();
    else if (n === F.ServerInfo.max_fps) out.maxFps = r.double();
    else if (n === F.ServerInfo.max_streams) out.maxStreams = r.uint32();
    else if (n === F.ServerInfo.auth_required) out.authRequired = r.bool();
    else return false;
  });
  return out;
}

function decodeType(r) {
  const t = {
    name: '', fpsRef: 0, jointNames: [], parents: [], bindLocal: [], states: [], sequences: [], numVertices: 0,
    events: [],
  };
  const C = F.CharacterTypeInfo;
  r.fields((n, wire) => {
    if (n === C.name) t.name = r.string();
    else if (n === C.fps_ref) t.fpsRef = r.double();
    else if (n === C.joint_names) t.jointNames.push(r.string());
    else if (n === C.parents) r.repeated(wire, () => r.int32(), (v) => t.parents.push(v));
    else if (n === C.bind_local) r.repeated(wire, () => r.float(), (v) => t.bindLocal.push(v));
    else if (n === C.states) t.states.push(r.string());
    else if (n === C.sequences) t.sequences.push(r.string());
    else if (n === C.num_vertices) t.numVertices = r.uint32();
    else if (n === C.events) t.events.push(r.string());
    else return false;
  });
  t.bindLocal = Float32Array.from(t.bindLocal);
  return t;
}

export function decodeListTypes(bytes) {
  const r = new Reader(bytes);
  const types = [];
  r.fields((n) => {
    if (n === F.ListTypesReply.types) types.push(decodeType(r.sub()));
    else return false;
  });
  return types;
}

export function decodeSpawnReply(bytes) {
  const r = new Reader(bytes);
  let id = 0;
  r.fields((n) => {
    if (n === F.SpawnReply.id) id = r.uint32();
    else return false;
  });
  return id;
}

export function decodeSnapshot(bytes) {
  const r = new Reader(bytes);
  const out = { tick: 0, time: 0, characters: [], entities: [], shots: [] };
  r.fields((n) => {
    if (n === F.Snapshot.tick) out.tick = r.uint64();
    else if (n === F.Snapshot.time) out.time = r.double();
    else if (n === F.Snapshot.characters) {
      const s = r.sub();
      const c = { id: 0, type: '', state: '', sequence: '', frame: 0, life: 0, position: { x: 0, y: 0, z: 0 }, clock: 0 };
      const C = F.CharacterSummary;
      s.fields((m) => {
        if (m === C.id) c.id = s.uint32();
        else if (m === C.type) c.type = s.string();
        else if (m === C.state) c.state = s.string();
        else if (m === C.sequence) c.sequence = s.string();
        else if (m === C.frame) c.frame = s.double();
        else if (m === C.life) c.life = s.int32();
        else if (m === C.position) vec3(s.sub(), c.position);
        else if (m === C.clock) c.clock = s.double();
        else return false;
      });
      out.characters.push(c);
    } else if (n === F.Snapshot.entities) {
      const s = r.sub();
      const e = { id: 0, player: false, position: { x: 0, y: 0, z: 0 } };
      s.fields((m) => {
        if (m === F.EntitySummary.id) e.id = s.uint32();
        else if (m === F.EntitySummary.player) e.player = s.bool();
        else if (m === F.EntitySummary.position) vec3(s.sub(), e.position);
        else return false;
      });
      out.entities.push(e);
    } else if (n === F.Snapshot.shots) {
      const s = r.sub();
      const shot = { tick: 0, shooter: 0, hit: 0, distance: 0, origin: { x: 0, y: 0, z: 0 } };
      const H = F.ShotSummary;
      s.fields((m) => {
        if (m === H.tick) shot.tick = s.uint64();
        else if (m === H.shooter) shot.shooter = s.uint32();
        else if (m === H.hit) shot.hit = s.uint32();
        else if (m === H.distance) shot.distance = s.float();
        else if (m === H.origin) vec3(s.sub(), shot.origin);
        else return false;
      });
      out.shots.push(shot);
    } else return false;
  });
  return out;
}

// A Frame into `out` (reused across frames: its characters array and their objects are kept and
// overwritten; each character's `pose` is a view into `bytes`, valid while `bytes` is). A
// budgeted stream's deferred characters (deferred_id_gaps, summed back into ids) are the first
// deferredCount entries of `deferred`, ascending: characters the frame leaves out that are still
// there (keep their last pose). maxKbps is the budget the frame was made under (0: none),
// budgetKbps what the stream used in the second before it.
export function newFrame() {
  return {
    tick: 0, serverTime: 0, sampledUnixNs: 0, drops: 0, fps: 0, count: 0, characters: [],
    deferred: new Uint32Array(16), deferredCount: 0, maxKbps: 0, budgetKbps: 0,
  };
}

// One deferred_id_gaps value: the gap to the previous id (the first: the id). Summed in uint32, as
// the C++ readers do; the array doubles when full (a frame of as many deferred as any before
// allocates nothing).
function addDeferred(out, gap) {
  const n = out.deferredCount;
  if (n === out.deferred.length) {
    const next = new Uint32Array(2 * n);
    next.set(out.deferred);
    out.deferred = next;
  }
  out.deferred[n] = n === 0 ? gap : out.deferred[n - 1] + gap;
  out.deferredCount = n + 1;
}

function clearCharacter(c) {
  c.id = 0;
  c.typeIndex = 0;
  c.stateIndex = 0;
  c.sequenceIndex = 0;
  c.frame = 0;
  c.clock = 0;
  c.position.x = c.position.y = c.position.z = 0;
  c.heading = 0;
  c.format = 0;
  c.pose = EMPTY;
  c.followingIndex = 0;
  c.blendWeight = 0;
  c.header = EMPTY; // compact headers (delta.js DeltaResolver restores the fields and empties it)
  c.resolved = null; // wire.js DeltaResolver's result for a POSE_JOINTS_QUANTIZED_DELTA record
}
const EMPTY = new Uint8Array(0);

export function decodeFrame(bytes, out) {
  const r = new Reader(bytes);
  out.tick = out.serverTime = out.sampledUnixNs = out.drops = out.fps = 0;
  out.count = out.deferredCount = out.maxKbps = out.budgetKbps = 0;
  const Fr = F.Frame;
  const C = F.CharacterFrame;
  r.fields((n, wire) => {
    if (n === Fr.tick) out.tick = r.uint64();
    else if (n === Fr.server_time) out.serverTime = r.double();
    else if (n === Fr.sampled_unix_ns) out.sampledUnixNs = r.int64();
    else if (n === Fr.drops) out.drops = r.uint64();
    else if (n === Fr.fps) out.fps = r.double();
    // guffd packs it, but a parser must take both encodings (and runs split over several fields).
    else if (n === Fr.deferred_id_gaps) r.repeated(wire, () => r.uint32(), (gap) => addDeferred(out, gap));
    else if (n === Fr.max_kbps) out.maxKbps = r.uint32();
    else if (n === Fr.budget_kbps) out.budgetKbps = r.float();
    else if (n === Fr.characters) {
      if (out.count === out.characters.length) out.characters.push({ position: { x: 0, y: 0, z: 0 } });
      const c = out.characters[out.count++];
      clearCharacter(c);
      const s = r.sub();
      s.fields((m) => {
        if (m === C.id) c.id = s.uint32();
        else if (m === C.type_index) c.typeIndex = s.uint32();
        else if (m === C.state_index) c.stateIndex = s.uint32();
        else if (m === C.sequence_index) c.sequenceIndex = s.uint32();
        else if (m === C.frame) c.frame = s.double();
        else if (m === C.clock) c.clock = s.double();
        else if (m === C.position) vec3(s.sub(), c.position);
        else if (m === C.heading) c.heading = s.float();
        else if (m === C.format) c.format = s.uint32();
        else if (m === C.pose) c.pose = s.bytesView();
        else if (m === C.following_index) c.followingIndex = s.int32();
        else if (m === C.blend_weight) c.blendWeight = s.float();
        else if (m === C.header) c.header = s.bytesView();
        else return false;
      });
    } else return false;
  });
  return out;
}

// ---- writing ----------------------------------------------------------------------------------

export class Writer {
  constructor() {
    this.buf = new Uint8Array(64);
    this.view = new DataView(this.buf.buffer);
    this.len = 0;
  }
  grow(n) {
    if (this.len + n <= this.buf.length) return;
    const next = new Uint8Array(Math.max(this.buf.length * 2, this.len + n));
    next.set(this.buf.subarray(0, this.len));
    this.buf = next;
    this.view = new DataView(next.buffer);
  }
  rawVarint(v) {
    // v: a non-negative integer below 2^53, or a negative int32 (written as 10 bytes, sign-extended).
    if (v < 0) {
      let lo = v >>> 0;
      let hi = 0xffffffff;
      this.grow(10);
      for (let i = 0; i < 9; ++i) {
        this.buf[this.len++] = (lo & 0x7f) | 0x80;
        lo = (lo >>> 7) | ((hi & 0x7f) << 25);
        hi >>>= 7;
      }
      this.buf[this.len++] = 1;
      return;
    }
    this.grow(10);
    while (v >= 0x80) {
      this.buf[this.len++] = (v % 0x80) | 0x80;
      v = Math.floor(v / 0x80);
    }
    this.buf[this.len++] = v;
  }
  tag(n, wire) {
    this.rawVarint(n * 8 + wire);
  }
  varint(n, v) {
    this.tag(n, 0);
    this.rawVarint(v);
  }
  bool(n, v) {
    this.varint(n, v ? 1 : 0);
  }
  double(n, v) {
    this.tag(n, 1);
    this.grow(8);
    this.view.setFloat64(this.len, v, true);
    this.len += 8;
  }
  float(n, v) {
    this.tag(n, 5);
    this.grow(4);
    this.view.setFloat32(this.len, v, true);
    this.len += 4;
  }
  bytes(n, data) {
    this.tag(n, 2);
    this.rawVarint(data.length);
    this.grow(data.length);
    this.buf.set(data, this.len);
    this.len += data.length;
  }
  string(n, s) {
    this.bytes(n, utf8Encoder.encode(s));
  }
  message(n, fill) {
    const w = new Writer();
    fill(w);
    this.bytes(n, w.finish());
  }
  finish() {
    return this.buf.slice(0, this.len);
  }
}

// A ClientReport: fps (0 keeps the rate), format (undefined keeps it; proto3 `optional`, so a
// present POSE_NONE is written), interest all when `all` is true; for the delta formats ackTick
// (ack_tick, the newest frame's tick the client resolved; 0: absent) and missingBaseline
// (missing_baseline). A report of only the last two changes no setting (docs/wire-format.md).
// decodesEveryFrame (undefined: absent) is decodes_every_frame: the viewer resolves every frame.
// maxKbps (undefined: absent, keeps the budget; 0 written: no budget) is max_kbps; view ({ eye,
// forward: { x, y, z }, halfAngle }, undefined: absent) the eye and view cone the budget's
// priorities use; compactHeader (undefined: absent) is compact_header. Fields in number order and zeros left out, as protobuf writes them, so tests
// can compare bytes.
export function encodeClientReport({ fps = 0, format, all = false, ackTick = 0, missingBaseline = false,
  decodesEveryFrame, maxKbps, view, compactHeader }) {
  const w = new Writer();
  if (fps) w.double(F.ClientReport.fps, fps);
  if (all) w.message(F.ClientReport.interest, (i) => i.bool(F.Interest.all, true));
  if (format !== undefined) w.varint(F.ClientReport.format, format);
  if (ackTick) w.varint(F.ClientReport.ack_tick, ackTick);
  if (missingBaseline) w.bool(F.ClientReport.missing_baseline, true);
  if (decodesEveryFrame !== undefined) w.bool(F.ClientReport.decodes_every_frame, decodesEveryFrame);
  if (maxKbps !== undefined) w.varint(F.ClientReport.max_kbps, maxKbps);
  if (view) {
    w.message(F.ClientReport.view, (v) => {
      if (view.eye) v.message(F.View.eye, (e) => writeVec3(e, view.eye));
      if (view.forward) v.message(F.View.forward, (e) => writeVec3(e, view.forward));
      if (floatPresent(view.halfAngle ?? 0)) v.float(F.View.half_angle, view.halfAngle);
    });
  }
  if (compactHeader !== undefined) w.bool(F.ClientReport.compact_header, compactHeader);
  return w.finish();
}

// proto3 leaves out a float field whose bits are zero: +0, but not -0 (protobuf compares bits).
function floatPresent(v) {
  return v !== 0 || 1 / v < 0;
}

function writeVec3(w, { x = 0, y = 0, z = 0 }) {
  if (floatPresent(x)) w.float(F.Vec3.x, x);
  if (floatPresent(y)) w.float(F.Vec3.y, y);
  if (floatPresent(z)) w.float(F.Vec3.z, z);
}

export function encodeCommand(kind, id, value) {
  const w = new Writer();
  const C = F.CommandRequest;
  if (kind === 'event') {
    w.message(C.event, (m) => {
      m.varint(F.SendEvent.id, id);
      m.string(F.SendEvent.event, value);
    });
  } else if (kind === 'force_state') {
    w.message(C.force_state, (m) => {
      m.varint(F.ForceState.id, id);
      m.string(F.ForceState.state, value);
    });
  } else if (kind === 'damage') {
    w.message(C.damage, (m) => {
      m.varint(F.Damage.id, id);
      m.varint(F.Damage.hits, value ?? 1);
    });
  } else {
    throw new Error(`unknown command ${kind}`);
  }
  return w.finish();
}

export function encodeSpawn({ type, x = 0, y = 0, z = 0, heading = 0, state = '' }) {
  const w = new Writer();
  w.string(F.SpawnRequest.type, type);
  w.message(F.SpawnRequest.position, (v) => {
    if (x) v.float(F.Vec3.x, x);
    if (y) v.float(F.Vec3.y, y);
    if (z) v.float(F.Vec3.z, z);
  });
  if (heading) w.float(F.SpawnRequest.heading, heading);
  if (state) w.string(F.SpawnRequest.state, state);
  return w.finish();
}

export const EMPTY_MESSAGE = new Uint8Array(0);
