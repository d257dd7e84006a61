// The geometry a GPU-skinning renderer needs: GetTypeAssets (docs/wire-format.md "Type assets"),
// decoded into the buffers three.js takes: the sections' vertices one after another (the vertex
// formats' order), triangles re-indexed into that order and turned counter-clockwise (the
// md5mesh's front faces are clockwise; WebGL's are counter-clockwise), four u16 joints and f32
// weights per vertex, and the inverse bind matrices as column-major 4×4. A guffd without the
// call answers UNIMPLEMENTED: the viewer then draws joints as skeletons and vertices as points.
import { CallError } from './connection.js';
import { ProtoError, Reader, SCHEMA, Writer } from './proto.js';

const A = SCHEMA.TypeAssets;
const S = SCHEMA.TypeAssetsSection;

// bytes (any alignment) as a typed array of `Type` holding `count` items; throws when the length
// is not exactly that. (Copied: a view of the message may not be aligned for Float32Array.)
function typed(Type, bytes, count, what) {
  if (bytes.length !== count * Type.BYTES_PER_ELEMENT) {
    throw new ProtoError(`${what}: ${bytes.length} bytes, expected ${count * Type.BYTES_PER_ELEMENT}`);
  }
  return new Type(bytes.slice().buffer); // little-endian on every platform a browser runs on
}

function decodeSection(r) {
  const s = { shader: '', firstVertex: 0, numVertices: 0, numTriangles: 0 };
  const raw = {};
  r.fields((n) => {
    if (n === S.shader) s.shader = r.string();
    else if (n === S.first_vertex) s.firstVertex = r.uint32();
    else if (n === S.num_vertices) s.numVertices = r.uint32();
    else if (n === S.num_triangles) s.numTriangles = r.uint32();
    else if (n === S.positions) raw.positions = r.bytesView();
    else if (n === S.normals) raw.normals = r.bytesView();
    else if (n === S.triangles) raw.triangles = r.bytesView();
    else if (n === S.joints) raw.joints = r.bytesView();
    else if (n === S.weights) raw.weights = r.bytesView();
    else return false;
  });
  const v = s.numVertices;
  const empty = new Uint8Array(0);
  s.positions = typed(Float32Array, raw.positions ?? empty, 3 * v, 'positions');
  s.normals = typed(Float32Array, raw.normals ?? empty, 3 * v, 'normals');
  s.triangles = typed(Uint32Array, raw.triangles ?? empty, 3 * s.numTriangles, 'triangles');
  s.joints = typed(Uint16Array, raw.joints ?? empty, 4 * v, 'joints');
  s.weights = typed(Float32Array, raw.weights ?? empty, 4 * v, 'weights');
  return s;
}

// A TypeAssets reply into { positions, normals, skinIndices, skinWeights, triangles, inverseBind,
// sections, hash, maxConversionError }, checked against the type (ListTypes).
export function decodeTypeAssets(bytes, info) {
  const r = new Reader(bytes);
  const sections = [];
  const inverse = [];
  let joints = 0;
  let vertices = 0;
  let hash = 0n;
  let maxConversionError = 0;
  r.fields((n, wire) => {
    if (n === A.num_joints) joints = r.uint32();
    else if (n === A.num_vertices) vertices = r.uint32();
    else if (n === A.content_hash) {
      const lo = r.view.getUint32(r.pos, true);
      const hi = r.view.getUint32(r.pos + 4, true);
      r.pos += 8;
      hash = (BigInt(hi) << 32n) | BigInt(lo);
    } else if (n === A.inverse_bind) r.repeated(wire, () => r.float(), (x) => inverse.push(x));
    else if (n === A.sections) sections.push(decodeSection(r.sub()));
    else if (n === A.max_conversion_error) maxConversionError = r.float();
    else return false;
  });
  if (joints !== info.jointNames.length || vertices !== info.numVertices || inverse.length !== 12 * joints) {
    throw new ProtoError(`assets of ${info.name}: ${joints} joints / ${vertices} vertices do not match ListTypes`);
  }
  const positions = new Float32Array(3 * vertices);
  const normals = new Float32Array(3 * vertices);
  const skinIndices = new Uint16Array(4 * vertices);
  const skinWeights = new Float32Array(4 * vertices);
  const triangleCount = sections.reduce((n, s) => n + s.numTriangles, 0);
  const triangles = new Uint32Array(3 * triangleCount);
  let at = 0;
  let t = 0;
  for (const s of sections) {
    if (s.firstVertex !== at) throw new ProtoError(`assets of ${info.name}: section starts at ${s.firstVertex}, not ${at}`);
    positions.set(s.positions, 3 * at);
    normals.set(s.normals, 3 * at);
    skinIndices.set(s.joints, 4 * at);
    skinWeights.set(s.weights, 4 * at);
    for (let k = 0; k < s.triangles.length; k += 3) {
      const a = s.triangles[k], b = s.triangles[k + 1], c = s.triangles[k + 2];
      if (a >= s.numVertices || b >= s.numVertices || c >= s.numVertices) {
        throw new ProtoError(`assets of ${info.name}: triangle index beyond its section`);
      }
      triangles[t++] = at + a;
      triangles[t++] = at + c; // clockwise (a, b, c) is counter-clockwise (a, c, b)
      triangles[t++] = at + b;
    }
    at += s.numVertices;
  }
  if (at !== vertices) throw new ProtoError(`assets of ${info.name}: sections hold ${at} vertices, not ${vertices}`);
  for (let k = 0; k < skinIndices.length; ++k) {
    if (skinIndices[k] >= joints) throw new ProtoError(`assets of ${info.name}: joint index ${skinIndices[k]}`);
  }
  // 3×4 row-major (model -> joint) to 4×4 column-major.
  const inverseBind = new Float32Array(16 * joints);
  for (let j = 0; j < joints; ++j) {
    for (let row = 0; row < 3; ++row) {
      for (let col = 0; col < 4; ++col) inverseBind[16 * j + 4 * col + row] = inverse[12 * j + 4 * row + col];
    }
    inverseBind[16 * j + 15] = 1;
  }
  return { positions, normals, skinIndices, skinWeights, triangles, inverseBind, sections, hash, maxConversionError };
}

export function encodeTypeAssetsRequest(type) {
  const w = new Writer();
  w.string(SCHEMA.GetTypeAssetsRequest.type, type);
  return w.finish();
}

// Fetches and decodes every type's assets into its TypeModel (characters.js).
export async function loadAssets(conn, types) {
  for (const type of types) {
    let bytes;
    try {
      bytes = await conn.call('GetTypeAssets', encodeTypeAssetsRequest(type.info.name));
    } catch (e) {
      if (e instanceof CallError && e.status === 'UNIMPLEMENTED') return; // a guffd from before GetTypeAssets
      throw e;
    }
    const assets = decodeTypeAssets(bytes, type.info);
    if (assets.sections.length > 0) type.setAssets(assets);
  }
}
