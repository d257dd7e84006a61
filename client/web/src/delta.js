// POSE_JOINTS_QUANTIZED_DELTA on the receiving side (docs/wire-format.md, docs/network.md
// "Acknowledgements"): the history of decoded codes and the resolver that decodes each frame's
// records against it and says what to acknowledge. The record codec itself is in wire.js.

import {
  PoseFormat, WireError, applyHeader, decodeHeader, decodeJointCodes, jointsOfCodes, newHeaderBaseline, readHeaderTicks,
  readJointsRecordHeader,
} from './wire.js';

// The ring both histories keep their frames in (C++ FrameRing, core/wire/include/guff/wire/frame_ring.h):
// entries { tick, serial, characters: Map(id -> { serial, ... }) } and one staged entry. Commits
// the staged one (its characters not added this frame dropped) and returns the next staged index.
function commitRing(entries, staged) {
  const e = entries[staged];
  for (const [id, c] of e.characters) if (c.serial !== e.serial) e.characters.delete(id);
  // A frame of a tick already held replaces it (a stream's ticks only grow; a resolver used
  // across streams without reset() would otherwise find either).
  for (let i = 0; i < entries.length; ++i) if (i !== staged && entries[i].tick === e.tick) entries[i].tick = 0;
  // The oldest committed entry (the smallest tick; an empty one first) is staged next.
  let oldest = staged === 0 ? 1 : 0;
  for (let i = 0; i < entries.length; ++i) {
    if (i !== staged && entries[i].tick < entries[oldest].tick) oldest = i;
  }
  entries[oldest].tick = 0; // never found while staged
  return oldest;
}

// The codes of the last `frames` frames that held delta records, by tick and character id: the
// receiver's side of C++ JointsHistory (core/wire/include/guff/wire/joints_history.h). A frame is
// staged (beginFrame, add) while its records decode against the committed entries, then commit()
// makes it the newest entry and drops the oldest. Storage is reused: once warm, a frame of the
// same characters allocates nothing.
export class JointsHistory {
  constructor(frames = 32, maxJoints = 1 << 16) {
    this.entries = [];
    for (let i = 0; i < Math.max(frames, 1) + 1; ++i) this.entries.push({ tick: 0, serial: 0, joints: 0, characters: new Map() });
    this.staged = 0;
    this.maxJoints = maxJoints;
    this.serial = 0;
  }
  get frames() {
    return this.entries.length - 1;
  }
  // { codes: Int32Array (4 per joint, exactly), step } of character id in the committed frame of
  // `tick`, or null. Valid until that entry is overwritten (frames commits later).
  find(tick, id) {
    if (!tick) return null;
    for (let i = 0; i < this.entries.length; ++i) {
      const e = this.entries[i];
      if (i === this.staged || e.tick !== tick) continue;
      const c = e.characters.get(id);
      return c && c.serial === e.serial ? c : null;
    }
    return null;
  }
  holds(tick) {
    if (!tick) return false;
    return this.entries.some((e, i) => i !== this.staged && e.tick === tick);
  }
  beginFrame(tick) {
    const e = this.entries[this.staged];
    e.tick = tick;
    e.serial = ++this.serial;
    e.joints = 0;
  }
  // Copies a character's codes (the first 4 × joints of `codes`) into the staged frame; false
  // (nothing added) beyond maxJoints joints in the frame.
  add(id, codes, step, joints = codes.length >> 2) {
    const e = this.entries[this.staged];
    if (e.joints + joints > this.maxJoints) return false;
    e.joints += joints;
    let c = e.characters.get(id);
    if (!c) e.characters.set(id, (c = { codes: null, step: 0, serial: 0 }));
    if (!c.codes || c.codes.length !== 4 * joints) c.codes = new Int32Array(4 * joints);
    c.codes.set(codes.length === 4 * joints ? codes : codes.subarray(0, 4 * joints));
    c.step = step;
    c.serial = e.serial;
    return true;
  }
  commit() {
    this.staged = commitRing(this.entries, this.staged);
  }
  clear() {
    for (const e of this.entries) e.tick = 0;
  }
}

// The compact headers of the last `frames` frames that held any, by tick and character id: the
// receiver's side of C++ HeaderHistory (core/wire/include/guff/wire/header_history.h). Staged
// (beginFrame, add) while a frame's headers decode against the committed entries, then committed;
// the oldest entry is reused (its baselines too: once warm, nothing is allocated).
const EMPTY_HEADER = new Uint8Array(0);

export class HeaderHistory {
  constructor(frames = 32) {
    this.entries = [];
    for (let i = 0; i < Math.max(frames, 1) + 1; ++i) this.entries.push({ tick: 0, serial: 0, characters: new Map() });
    this.staged = 0;
    this.serial = 0;
  }
  find(tick, id) {
    if (!tick) return null;
    for (let i = 0; i < this.entries.length; ++i) {
      const e = this.entries[i];
      if (i === this.staged || e.tick !== tick) continue;
      const b = e.characters.get(id);
      return b && b.serial === e.serial ? b : null;
    }
    return null;
  }
  beginFrame(tick) {
    const e = this.entries[this.staged];
    e.tick = tick;
    e.serial = ++this.serial;
  }
  // The staged frame's baseline object for `id`, to decode into (it becomes the frame's on commit).
  slot(id) {
    const e = this.entries[this.staged];
    let b = e.characters.get(id);
    if (!b) e.characters.set(id, (b = newHeaderBaseline()));
    b.serial = 0;
    return b;
  }
  keep(b) {
    b.serial = this.entries[this.staged].serial;
  }
  commit() {
    this.staged = commitRing(this.entries, this.staged);
  }
  clear() {
    for (const e of this.entries) e.tick = 0;
  }
}

// POSE_JOINTS_QUANTIZED_DELTA on the receiving side, as the C++ SDK's guff::client::DeltaResolver
// (client/lib/src/delta.cpp): keeps the codes of the last `frames` frames it resolved and decodes
// each record of a frame against the right baseline. Resolve every frame, in the order they arrive
// (a frame skipped is simply never a baseline), then acknowledge: send a ClientReport with
// ack_tick = ackTick (when non-zero) and missing_baseline = missing. reset() for a new stream.
//
// resolve(frame, types): frame as proto.js decodeFrame gives it ({ tick, count, characters: [{ id,
// typeIndex, format, pose }] }); types[typeIndex] = { joints, bindLocal } (TypeModel.decodeInfo),
// for the poses. Every character of format 6 gets `c.resolved` = { status, joints, key, error }:
//   status 'ok'          joints: its pose, 7 floats per joint (tx ty tz qx qy qz qw); key: it
//                        arrived as a key
//   'no_baseline', 'baseline_mismatch'   a delta whose baseline is not held (a reconnect, a
//                        history too short): unresolved, the frame's result says missing; keep the
//                        last pose, keys follow
//   'malformed', 'count_mismatch'        the record (or its pose: a count other than the type's,
//                        an unsent joint without bind pose, an unknown type) does not decode;
//                        error: the WireError
// The resolved objects, their joints arrays and the returned result are the resolver's, reused
// by the next resolve() (per character id). Returns { keys, deltas, unresolved, malformed,
// ackTick, missing } (ackTick 0 and the history untouched for a frame without format-6 records).
export class DeltaResolver {
  constructor(frames = 32, maxJoints = 1 << 16) {
    this.history = new JointsHistory(frames, maxJoints);
    this.headers = new HeaderHistory(frames);
    this.scratch = new Int32Array(4 * 64);
    this.poses = new Map(); // id -> the resolved object of its last format-6 record
    this.serial = 0;
    this.result = {
      keys: 0, deltas: 0, unresolved: 0, malformed: 0, ackTick: 0, missing: false, headers: 0, unresolvedHeaders: 0,
    };
    this.header = {};
  }

  // Forgets every baseline (a new stream: the server holds none of the old one's).
  reset() {
    this.history.clear();
    this.headers.clear();
  }

  resolve(frame, types) {
    const r = this.result;
    r.keys = r.deltas = r.unresolved = r.malformed = r.ackTick = r.headers = r.unresolvedHeaders = 0;
    r.missing = false;
    const serial = ++this.serial;
    // Compact headers first (ClientReport.compact_header): they restore each character's format,
    // type and the rest. One that cannot be decoded keeps `header` (and format 0) and is reported.
    let anyHeader = false;
    for (let i = 0; i < frame.count; ++i) {
      const c = frame.characters[i];
      if (!c.header || c.header.length === 0) continue;
      if (!anyHeader) this.headers.beginFrame(frame.tick);
      anyHeader = true;
      const ticks = readHeaderTicks(c.header);
      const base = ticks ? (ticks <= frame.tick ? this.headers.find(frame.tick - ticks, c.id) : null) : null;
      if (ticks === null || (ticks !== 0 && base === null)) {
        ++r.unresolvedHeaders;
        continue;
      }
      const out = this.headers.slot(c.id);
      try {
        decodeHeader(c.header, base, out);
      } catch (e) {
        if (!(e instanceof WireError)) throw e;
        ++r.unresolvedHeaders;
        continue;
      }
      this.headers.keep(out);
      applyHeader(out, c);
      c.header = EMPTY_HEADER;
      ++r.headers;
    }
    if (anyHeader) this.headers.commit();
    let any = false;
    for (let i = 0; i < frame.count; ++i) {
      const c = frame.characters[i];
      if (c.format !== PoseFormat.POSE_JOINTS_QUANTIZED_DELTA) continue;
      if (!any) this.history.beginFrame(frame.tick); // frames without delta records leave the history alone
      any = true;
      const out = this.slot(c.id, serial);
      c.resolved = out;
      const h = readJointsRecordHeader(c.pose, this.header);
      if (h === null) {
        this.fail(out, 'malformed', new WireError(`character ${c.id}: delta joints record with a malformed header`));
        ++r.malformed;
        continue;
      }
      let base = null;
      let n;
      if (h.delta) {
        base = h.ticks <= frame.tick ? this.history.find(frame.tick - h.ticks, c.id) : null;
        if (base === null) {
          this.fail(out, 'no_baseline', null);
          ++r.unresolved;
          continue;
        }
        n = base.codes.length >> 2;
      } else {
        n = h.joints;
      }
      if (this.scratch.length < 4 * n) this.scratch = new Int32Array(Math.max(4 * n, 2 * this.scratch.length));
      let decoded;
      try {
        decoded = decodeJointCodes(c.pose, n, base, this.scratch);
      } catch (e) {
        if (!(e instanceof WireError)) throw e;
        const unresolved = e.status === 'no_baseline' || e.status === 'baseline_mismatch';
        this.fail(out, e.status, unresolved ? null : e);
        if (unresolved) ++r.unresolved;
        else ++r.malformed;
        continue;
      }
      if (h.delta) ++r.deltas;
      else ++r.keys;
      this.history.add(c.id, this.scratch, decoded.step, n);
      out.key = !h.delta;
      // The pose, from the type (the codes are a baseline whatever the type says).
      const type = types?.[c.typeIndex];
      if (!type || type.joints !== n) {
        this.fail(out, 'count_mismatch', new WireError(`character ${c.id}: a record of ${n} joints, its type has ${type ? type.joints : 'no type'}`, 'count_mismatch'));
        continue;
      }
      if (!out.joints || out.joints.length !== 7 * n) out.joints = new Float32Array(7 * n);
      try {
        jointsOfCodes(this.scratch, decoded.step, type.bindLocal, n, out.joints);
      } catch (e) {
        if (!(e instanceof WireError)) throw e;
        this.fail(out, e.status, e);
        continue;
      }
      out.status = 'ok';
      out.error = null;
    }
    if (any) {
      this.history.commit();
      r.ackTick = frame.tick;
    }
    r.missing = r.unresolved > 0 || r.unresolvedHeaders > 0;
    for (const [id, p] of this.poses) if (p.serial !== serial) this.poses.delete(id);
    return r;
  }

  slot(id, serial) {
    let p = this.poses.get(id);
    if (!p) this.poses.set(id, (p = { status: '', joints: null, key: false, error: null, serial: 0 }));
    p.serial = serial;
    return p;
  }

  fail(out, status, error) {
    out.status = status;
    out.error = error;
    out.key = false;
  }
}

