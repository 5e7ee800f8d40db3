#pragma once
// The commit the programs were built from, as every run folder records it:
// the short hash, "-dirty" appended when tracked files differed from it, or
// "unknown" outside a git checkout. Written at build time (see
// cmake/build_commit.cmake), so an incremental build after new commits
// names the new one.

namespace nmpc {
const char* BuildCommit();
}  // namespace nmpc
