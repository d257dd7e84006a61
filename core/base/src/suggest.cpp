// guff/base/suggest.h.
#include "guff/base/suggest.h"

#include <algorithm>
#include <cctype>

#include "guff/base/json.h"

namespace guff {
namespace {

// Lower case without '_' and '-': the spelling-independent form of a name.
std::string folded(std::string_view s) {
  std::string out;
  for (const char c : s)
    if (c != '_' && c != '-') out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string closest_name(std::string_view name, const std::vector<std::string_view>& candidates, size_t max_distance) {
  const std::string key = folded(name);
  if (!key.empty())
    for (const std::string_view c : candidates)
      if (c != name && folded(c) == key) return std::string(c);
  std::string_view best;
  size_t best_distance = max_distance + 1;
  for (const std::string_view c : candidates) {
    const size_t d = edit_distance(name, c);
    if (d > 0 && d < best_distance && d < std::max<size_t>(c.size(), 1)) {
      best = c;
      best_distance = d;
    }
  }
  return std::string(best);
}

std::string did_you_mean(std::string_view name, const std::vector<std::string_view>& candidates, size_t max_distance) {
  const std::string best = closest_name(name, candidates, max_distance);
  if (best.empty()) return {};
  std::string out = " (did you mean ";
  append_json_string(out, best);
  return out + "?)";
}

}  // namespace guff
