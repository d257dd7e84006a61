#pragma once
// Files a user keeps (world snapshots, `guff tune` outputs, the sample character) are written so
// that a crash at any moment — SIGKILL, power loss, a full disk — leaves either the previous file
// or the whole new one, never a cut or mixed one:
//
//   1. the bytes go to a new temporary file in the same directory (".NAME.tmp-XXXXXX", so the
//      rename below never crosses file systems), created with the old file's permissions, or
//      0666 less the umask for a new file;
//   2. fsync(temporary): the bytes are on disk before any name points at them;
//   3. rename(temporary, NAME): atomic on POSIX file systems; readers see the old or the new file;
//   4. fsync(directory): the rename itself survives a power loss.
//
// A crash before 3 leaves the old file and a stray temporary (a later write does not reuse it;
// delete ".NAME.tmp-*" at leisure); a failure (no space, no permission) removes the temporary and
// returns an Error naming NAME, with the old file untouched. Not for files written as they grow
// (recordings are record-atomic instead: a cut tail is detected and dropped).
//
// Test hook (tests/net/snapshot_kill_test.cpp): when the environment variable
// GUFF_TEST_KILL_WRITE_AT is set, the process kills itself with SIGKILL in the middle of the
// write: "N" after N bytes of the temporary are written (N >= size: all of them, before the
// fsync), "synced" after step 2, "renamed" after step 3. Never set it outside tests.
//
// Thread-safe (no shared state); blocking (disk writes): not for a thread with a deadline.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "guff/base/result.h"

namespace guff {

Result<bool> write_file_atomic(const std::string& path, std::span<const uint8_t> bytes);
Result<bool> write_file_atomic(const std::string& path, std::string_view text);

}  // namespace guff
