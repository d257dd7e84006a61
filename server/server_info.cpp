#include "server_info.h"

namespace guff::server {
guff::v1::ServerInfo make_server_info(unsigned tick_rate_hz) {
  guff::v1::ServerInfo info;
  info.set_version("0.1.0");
  info.set_tick_rate_hz(tick_rate_hz);
  return info;
}
}  // namespace guff::server
