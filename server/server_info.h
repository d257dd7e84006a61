#pragma once
#include "guff/v1/info.pb.h"

namespace guff::server {
// The server's self-description.
guff::v1::ServerInfo make_server_info(unsigned tick_rate_hz);
}  // namespace guff::server
