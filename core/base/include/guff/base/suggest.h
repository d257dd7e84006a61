#pragma once
// "Did you mean" hints for names a person typed (config keys, field names, enum values, sequence
// names): the closest known name, when it is close enough to be a plausible typo.

#include <string>
#include <string_view>
#include <vector>

namespace guff {

// Levenshtein distance (insertions, deletions, substitutions), O(|a| |b|); names are short.
size_t edit_distance(std::string_view a, std::string_view b);

// The candidate `name` most plausibly meant, or "" when none is close. A candidate that differs
// only in case, '_' and '-' ("rootMotion", "root-motion" for "root_motion") wins outright;
// otherwise the one at the smallest edit distance, when that is at most `max_distance` and less
// than the candidate's length (so "x" does not suggest "y"). Ties go to the earlier candidate.
std::string closest_name(std::string_view name, const std::vector<std::string_view>& candidates,
                         size_t max_distance = 2);

// " (did you mean \"x\"?)" for closest_name's answer, "" when there is none.
std::string did_you_mean(std::string_view name, const std::vector<std::string_view>& candidates,
                         size_t max_distance = 2);

}  // namespace guff
