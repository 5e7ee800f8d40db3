#pragma once
// What the command-line tests share: running a program as a shell would,
// reading a file whole, and a fresh folder under the test's temporary
// directory.

#include <filesystem>
#include <string>

namespace nmpc::test {

struct CommandResult {
  int code = -1;        // the exit status; -1 when the program did not exit
  std::string output;  // stdout and stderr, interleaved
};

// Runs `program args` through the shell.
CommandResult RunCommand(const std::string& program, const std::string& args);

// The file's bytes; empty when it cannot be read.
std::string Slurp(const std::filesystem::path& path);

// TempDir()/name, emptied and made.
std::filesystem::path FreshFolder(const std::string& name);

}  // namespace nmpc::test
