#include "guff/base/result.h"

namespace guff {

std::string Error::to_string() const {
  std::string s = file;
  if (line > 0) {
    s += ':' + std::to_string(line);
    if (column > 0) s += ':' + std::to_string(column);
  }
  if (!s.empty()) s += ": ";
  s += message;
  return s;
}

}  // namespace guff
