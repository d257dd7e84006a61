#include "guff/client/types.h"

#include <algorithm>
#include <cmath>

namespace guff::client {
namespace {

// A bind rotation further than this from unit length is not a rotation the server could have sent
// (its skeletons come from md5mesh quaternions, unit to float precision).
constexpr float kUnitTolerance = 1e-3f;

template <typename Strings>
int index_in(const Strings& names, std::string_view name) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

std::string_view name_at(const std::vector<std::string>& names, int64_t index) {
  return index >= 0 && static_cast<uint64_t>(index) < names.size() ? std::string_view(names[size_t(index)])
                                                                   : std::string_view();
}

Error type_error(int index, const std::string& name, const std::string& what) {
  return Error{"ListTypes", 0, 0, "type " + std::to_string(index) + " \"" + name + "\": " + what};
}

Result<TypeInfo> describe(const guff::v1::CharacterTypeInfo& in, int index) {
  TypeInfo t;
  t.index = static_cast<uint32_t>(index);
  t.name = in.name();
  const auto fail = [&](const std::string& what) { return type_error(index, t.name, what); };
  if (!(std::isfinite(in.fps_ref()) && in.fps_ref() > 0.0))
    return fail("fps_ref = " + std::to_string(in.fps_ref()) + " is not a positive number");
  t.fps_ref = in.fps_ref();
  t.num_vertices = in.num_vertices();
  const size_t n = static_cast<size_t>(in.joint_names_size());
  if (static_cast<size_t>(in.parents_size()) != n)
    return fail("parents has " + std::to_string(in.parents_size()) + " entries for " + std::to_string(n) +
                " joint_names");
  if (static_cast<size_t>(in.bind_local_size()) != 7 * n)
    return fail("bind_local has " + std::to_string(in.bind_local_size()) +
                " floats, expected 7 per joint = " + std::to_string(7 * n));
  t.joint_names.assign(in.joint_names().begin(), in.joint_names().end());
  t.parents.resize(n);
  t.bind_local.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const int p = in.parents(static_cast<int>(j));
    if (p < -1 || p >= static_cast<int>(j))
      return fail("parents[" + std::to_string(j) + "] = " + std::to_string(p) + " does not precede joint " +
                  std::to_string(j) + " (\"" + t.joint_names[j] + "\"): parents must be -1 or an earlier joint");
    t.parents[j] = p;
    float v[7];
    bool finite = true;
    for (int k = 0; k < 7; ++k) {
      v[k] = in.bind_local(static_cast<int>(7 * j) + k);
      finite = finite && std::isfinite(v[k]);
    }
    const std::string where = "bind_local[" + std::to_string(7 * j) + ".." + std::to_string(7 * j + 6) + "] (joint " +
                              std::to_string(j) + " \"" + t.joint_names[j] + "\")";
    if (!finite) return fail(where + " is not finite");
    const Quat q(v[6], v[3], v[4], v[5]);
    const float len = std::sqrt(glm::dot(q, q));
    if (std::fabs(len - 1.0f) > kUnitTolerance)
      return fail(where + ": the rotation's length is " + std::to_string(len) + ", not 1");
    t.bind_local[j] = Transform{Vec3(v[0], v[1], v[2]), q / len};
  }
  t.bind_model.resize(n);
  t.inverse_bind.resize(n);
  t.inverse_bind_3x4.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const int p = t.parents[j];
    t.bind_model[j] = p < 0 ? t.bind_local[j] : compose(t.bind_model[size_t(p)], t.bind_local[j]);
    t.inverse_bind[j] = inverse(t.bind_model[j]);
    t.inverse_bind_3x4[j] = to_mat3x4(t.inverse_bind[j]);
  }
  t.states.assign(in.states().begin(), in.states().end());
  t.sequences.assign(in.sequences().begin(), in.sequences().end());
  t.events.assign(in.events().begin(), in.events().end());
  return t;
}

// The rotation matrix of a unit quaternion, r[row][column].
void rotation_matrix(const Quat& q, float r[3][3]) {
  const float xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
  const float xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
  const float wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
  r[0][0] = 1.0f - 2.0f * (yy + zz);
  r[0][1] = 2.0f * (xy - wz);
  r[0][2] = 2.0f * (xz + wy);
  r[1][0] = 2.0f * (xy + wz);
  r[1][1] = 1.0f - 2.0f * (xx + zz);
  r[1][2] = 2.0f * (yz - wx);
  r[2][0] = 2.0f * (xz - wy);
  r[2][1] = 2.0f * (yz + wx);
  r[2][2] = 1.0f - 2.0f * (xx + yy);
}

}  // namespace

Mat3x4 to_mat3x4(const Transform& x) {
  float r[3][3];
  rotation_matrix(x.rotation, r);
  Mat3x4 out;
  for (int row = 0; row < 3; ++row) {
    for (int c = 0; c < 3; ++c) out.m[4 * row + c] = r[row][c];
    out.m[4 * row + 3] = x.translation[row];
  }
  return out;
}

Mat4 to_mat4(const Transform& x) {
  // The same numbers as the 3x4 (row-major, translation in column 3), transposed into column-major.
  const Mat3x4 a = to_mat3x4(x);
  Mat4 out;
  for (int c = 0; c < 4; ++c) {
    for (int row = 0; row < 3; ++row) out.m[4 * c + row] = a.m[4 * row + c];
    out.m[4 * c + 3] = c == 3 ? 1.0f : 0.0f;
  }
  return out;
}

int TypeInfo::joint(std::string_view n) const { return index_in(joint_names, n); }
int TypeInfo::state(std::string_view n) const { return index_in(states, n); }
int TypeInfo::sequence(std::string_view n) const { return index_in(sequences, n); }
int TypeInfo::event(std::string_view n) const { return index_in(events, n); }
std::string_view TypeInfo::state_name(int64_t i) const { return name_at(states, i); }
std::string_view TypeInfo::sequence_name(int64_t i) const { return name_at(sequences, i); }

Result<TypeTable> TypeTable::build(const guff::v1::ListTypesReply& reply) {
  TypeTable table;
  table.types_.reserve(static_cast<size_t>(reply.types_size()));
  for (int i = 0; i < reply.types_size(); ++i) {
    auto t = describe(reply.types(i), i);
    if (!t.ok()) return t.error();
    if (const TypeInfo* same = table.find(t->name))
      return type_error(i, t->name, "the name is also type " + std::to_string(same->index) + "'s");
    table.max_joints_ = std::max(table.max_joints_, t->num_joints());
    table.max_vertices_ = std::max(table.max_vertices_, static_cast<size_t>(t->num_vertices));
    table.types_.push_back(std::move(*t));
  }
  return table;
}

const TypeInfo* TypeTable::find(std::string_view name) const {
  for (const TypeInfo& t : types_)
    if (t.name == name) return &t;
  return nullptr;
}

}  // namespace guff::client
