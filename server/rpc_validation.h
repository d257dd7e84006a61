#pragma once
// Checks of request values (names, coordinates, fps, interest, hits...) into grpc::Status, each
// range once (server_limits.h). What needs the World (does the type exist, is there room) is checked by
// the service where the World is. Pure functions: callable from any thread.

#include <grpcpp/support/status.h>

#include <string>
#include <string_view>

#include "guff/base/math.h"
#include "guff/v1/guff.pb.h"
#include "publisher.h"

namespace guff::server {

grpc::Status invalid(const std::string& message);  // INVALID_ARGUMENT
// "INVALID_ARGUMENT", "NOT_FOUND"... (for logs).
std::string_view code_name(grpc::StatusCode code);

// Finite and within limits::kMaxCoordinate on every axis.
bool valid_vec(const guff::v1::Vec3& v);
Vec3 to_vec(const guff::v1::Vec3& v);
void set_vec(guff::v1::Vec3* out, const Vec3& v);

// A type name as requests give it (Spawn, GetTypeAssets): 1..kMaxNameLength bytes.
grpc::Status check_type_name(const std::string& type);
// A Spawn's own values: type and state names, position, heading.
grpc::Status check_spawn(const guff::v1::SpawnRequest& req);
// DownloadSnapshotRequest.chunk_bytes: 0 (the default) or kMinSnapshotChunkBytes..kMaxSnapshotChunkBytes.
grpc::Status check_chunk_bytes(uint32_t chunk_bytes);
// A Command's own values (names, hits, positions, rays); the command must be set.
grpc::Status check_command(const guff::v1::CommandRequest& req);

// A stream's report checked against its current settings: `next` is `current` with the report
// applied (fps capped at max_fps, interest ids sorted and unique) when the status is OK.
// Does the report change a setting? (A report of only ack_tick / missing_baseline does not: the
// stream skips apply_report for it.)
bool changes_settings(const guff::v1::ClientReport& report);
grpc::Status apply_report(const guff::v1::ClientReport& report, double max_fps, const StreamSettings& current,
                          StreamSettings& next);

}  // namespace guff::server
