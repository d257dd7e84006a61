#include "rpc_validation.h"

#include <algorithm>
#include <cmath>

#include "server_limits.h"

namespace guff::server {
namespace {

bool finite_coordinate(float v) { return std::isfinite(v) && std::fabs(v) <= limits::kMaxCoordinate; }

bool valid_name(const std::string& name) { return !name.empty() && name.size() <= limits::kMaxNameLength; }

// The limits as the messages quote them (server_limits.h).
const std::string kMaxCoordinateText = "1e7";
static_assert(limits::kMaxCoordinate == 1e7f, "update kMaxCoordinateText");
const std::string kPositionMessage = "position must be finite with |x|, |y|, |z| <= " + kMaxCoordinateText;

}  // namespace

grpc::Status invalid(const std::string& message) { return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message); }

std::string_view code_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNKNOWN: return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED: return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE: return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    default: break;
  }
  return "UNKNOWN_CODE";
}

bool valid_vec(const guff::v1::Vec3& v) {
  return finite_coordinate(v.x()) && finite_coordinate(v.y()) && finite_coordinate(v.z());
}
Vec3 to_vec(const guff::v1::Vec3& v) { return Vec3(v.x(), v.y(), v.z()); }
void set_vec(guff::v1::Vec3* out, const Vec3& v) {
  out->set_x(v.x);
  out->set_y(v.y);
  out->set_z(v.z);
}

grpc::Status check_type_name(const std::string& type) {
  if (!valid_name(type)) return invalid("type must be 1.." + std::to_string(limits::kMaxNameLength) + " characters");
  return grpc::Status::OK;
}

grpc::Status check_chunk_bytes(uint32_t chunk_bytes) {
  if (chunk_bytes == 0 ||
      (chunk_bytes >= limits::kMinSnapshotChunkBytes && chunk_bytes <= limits::kMaxSnapshotChunkBytes))
    return grpc::Status::OK;
  return invalid("chunk_bytes must be 0 (the default, " + std::to_string(limits::kDefaultSnapshotChunkBytes) +
                 ") or in [" + std::to_string(limits::kMinSnapshotChunkBytes) + ", " +
                 std::to_string(limits::kMaxSnapshotChunkBytes) + "], got " + std::to_string(chunk_bytes));
}

grpc::Status check_spawn(const guff::v1::SpawnRequest& req) {
  if (grpc::Status s = check_type_name(req.type()); !s.ok()) return s;
  if (req.state().size() > limits::kMaxNameLength)
    return invalid("state must be at most " + std::to_string(limits::kMaxNameLength) + " characters");
  if (!valid_vec(req.position())) return invalid(kPositionMessage);
  if (!std::isfinite(req.heading()) || std::fabs(req.heading()) > limits::kMaxHeading)
    return invalid("heading must be a finite angle in radians with |heading| <= " +
                   std::to_string(static_cast<int>(limits::kMaxHeading)));
  return grpc::Status::OK;
}

grpc::Status check_command(const guff::v1::CommandRequest& req) {
  const std::string names = std::to_string(limits::kMaxNameLength);
  switch (req.command_case()) {
    case guff::v1::CommandRequest::kEvent:
      if (!valid_name(req.event().event())) return invalid("event name must be 1.." + names + " characters");
      return grpc::Status::OK;
    case guff::v1::CommandRequest::kForceState:
      if (!valid_name(req.force_state().state())) return invalid("state name must be 1.." + names + " characters");
      return grpc::Status::OK;
    case guff::v1::CommandRequest::kDamage:
      if (req.damage().hits() == 0 || req.damage().hits() > limits::kMaxHits)
        return invalid("hits must be in 1.." + std::to_string(limits::kMaxHits));
      return grpc::Status::OK;
    case guff::v1::CommandRequest::kMoveEntity:
      if (!valid_vec(req.move_entity().position())) return invalid(kPositionMessage);
      return grpc::Status::OK;
    case guff::v1::CommandRequest::kFire: {
      const auto& c = req.fire();
      if (!valid_vec(c.origin()) || !valid_vec(c.direction()))
        return invalid("origin and direction must be finite with |x|, |y|, |z| <= " + kMaxCoordinateText);
      if (!std::isfinite(c.range()) || c.range() < 0.0f) return invalid("range must be finite and >= 0 (0: unlimited)");
      return grpc::Status::OK;
    }
    case guff::v1::CommandRequest::kAddEntity:
      if (!valid_vec(req.add_entity().position())) return invalid(kPositionMessage);
      return grpc::Status::OK;
    case guff::v1::CommandRequest::COMMAND_NOT_SET: break;
  }
  return invalid("command is empty");
}

bool changes_settings(const guff::v1::ClientReport& report) {
  return report.fps() != 0.0 || report.has_interest() || report.has_format() || report.has_decodes_every_frame() ||
         report.has_compact_header() || report.has_max_kbps() || report.has_view();
}

grpc::Status apply_report(const guff::v1::ClientReport& report, double max_fps, const StreamSettings& current,
                          StreamSettings& next) {
  next = current;
  const double fps = report.fps();
  if (!std::isfinite(fps) || fps < 0.0 || fps > limits::kMaxReportedFps)
    return invalid("fps must be a finite number in (0, " + std::to_string(static_cast<int>(limits::kMaxReportedFps)) +
                   "], got " + std::to_string(fps));
  if (fps > 0.0) next.fps = std::min(fps, max_fps);
  if (next.fps <= 0.0) return invalid("the first report must set fps > 0");
  if (report.has_decodes_every_frame()) next.decodes_every_frame = report.decodes_every_frame();
  if (report.has_compact_header()) next.compact_header = report.compact_header();
  if (report.has_max_kbps()) {
    const uint32_t kbps = report.max_kbps();
    if (kbps != 0 && (kbps < limits::kMinBudgetKbps || kbps > limits::kMaxBudgetKbps))
      return invalid("max_kbps must be 0 (no budget) or in [" + std::to_string(limits::kMinBudgetKbps) + ", " +
                     std::to_string(limits::kMaxBudgetKbps) + "], got " + std::to_string(kbps));
    next.max_kbps = kbps;
  }
  if (report.has_view()) {
    const auto& view = report.view();
    if (!valid_vec(view.eye()) || !valid_vec(view.forward()))
      return invalid("view.eye and view.forward must be finite with |x|, |y|, |z| <= " + kMaxCoordinateText);
    const float half = view.half_angle();
    if (!std::isfinite(half) || half < 0.0f || half > 3.14159274f)
      return invalid("view.half_angle must be in [0, pi] radians (0: no cone), got " + std::to_string(half));
    const Vec3 forward = to_vec(view.forward());
    const float length = glm::length(forward);
    next.has_view = true;
    next.eye = to_vec(view.eye());
    const bool cone = half > 0.0f && length > 0.0f && std::isfinite(length);
    next.forward = cone ? forward / length : Vec3(0.0f);
    next.cos_half_angle = cone ? std::cos(half) : -1.0f;
  }
  if (report.has_format()) {
    if (!guff::v1::PoseFormat_IsValid(report.format()))
      return invalid("unknown format " + std::to_string(report.format()));
    next.format = report.format();
  }
  if (report.has_interest()) {
    const auto& in = report.interest();
    Interest& interest = next.interest;
    switch (in.set_case()) {
      case guff::v1::Interest::kAll:
      case guff::v1::Interest::SET_NOT_SET:
        interest.kind = Interest::Kind::kAll;
        interest.ids.clear();
        break;
      case guff::v1::Interest::kIds:
        if (static_cast<size_t>(in.ids().ids_size()) > limits::kMaxInterestIds)
          return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                              "interest.ids has " + std::to_string(in.ids().ids_size()) + " ids; at most " +
                                  std::to_string(limits::kMaxInterestIds));
        interest.kind = Interest::Kind::kIds;
        interest.ids.assign(in.ids().ids().begin(), in.ids().ids().end());
        // A set: frames list the characters in ascending id order, each once.
        std::sort(interest.ids.begin(), interest.ids.end());
        interest.ids.erase(std::unique(interest.ids.begin(), interest.ids.end()), interest.ids.end());
        break;
      case guff::v1::Interest::kRadius:
        if (!valid_vec(in.radius().centre()))
          return invalid("interest.radius.centre must be finite with |x|, |y|, |z| <= " + kMaxCoordinateText);
        if (!finite_coordinate(in.radius().radius()) || in.radius().radius() <= 0.0f)
          return invalid("interest.radius.radius must be in (0, " + kMaxCoordinateText + "]");
        interest.kind = Interest::Kind::kRadius;
        interest.centre = to_vec(in.radius().centre());
        interest.radius = in.radius().radius();
        interest.ids.clear();
        break;
    }
  }
  return grpc::Status::OK;
}

}  // namespace guff::server
