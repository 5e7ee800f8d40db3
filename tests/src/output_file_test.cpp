// OutputFile and StagedFile against the system's own failures: /dev/full
// (no space left), a path under a regular file (no folder there), and a
// file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored, in a child process so
// that the limit binds nothing else). Each failure must surface as a
// WriteError naming the file and the system's reason, and a staged file
// must never appear under its own name unless complete.

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "src/output_file.hpp"

namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / ("output_file_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(OutputFile, WritesExactlyWhatItIsGiven) {
  const fs::path path = Scratch("writes") / "a.csv";
  nmpc::OutputFile f(path.string());
  f.Print("{},{:.17g}\n", 7, 0.1);
  f.Write("tail");
  f.Close();
  EXPECT_EQ(Slurp(path), "7,0.10000000000000001\ntail");
}

TEST(OutputFile, FullDiskIsAWriteErrorAtTheLatestOnClose) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  try {
    nmpc::OutputFile f("/dev/full");
    f.Write("a line that stdio keeps in its buffer\n");
    f.Close();
    FAIL() << "no error";
  } catch (const nmpc::WriteError& e) {
    EXPECT_EQ(e.path(), "/dev/full");
    EXPECT_EQ(e.reason(), "No space left on device");
    EXPECT_STREQ(e.what(), "/dev/full: cannot write (No space left on device)");
  }
}

TEST(OutputFile, NoFolderThereIsAWriteErrorOnOpen) {
  const fs::path dir = Scratch("no_folder");
  std::ofstream(dir / "file") << "a regular file\n";
  const std::string path = (dir / "file" / "log.csv").string();
  try {
    nmpc::OutputFile f(path);
    FAIL() << "opened " << path;
  } catch (const nmpc::WriteError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_EQ(e.reason(), "Not a directory");
  }
}

// In a child under a 1000-byte file-size limit: 0 when writing 4000 bytes
// threw WriteError "File too large", else a code saying what happened.
int WriteUnderSizeLimit(const fs::path& path, bool staged) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{1000, 1000};
    if (setrlimit(RLIMIT_FSIZE, &limit) != 0) _exit(10);
    try {
      const std::string block(4000, 'x');
      if (staged) {
        nmpc::StagedFile f(path.string());
        f.file().Write(block);
        f.Commit();
      } else {
        nmpc::OutputFile f(path.string());
        f.Write(block);
        f.Close();
      }
      _exit(11);  // no error
    } catch (const nmpc::WriteError& e) {
      _exit(e.reason() == "File too large" && e.path() == path.string() ? 0 : 12);
    } catch (...) {
      _exit(13);
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

TEST(OutputFile, SizeLimitIsAWriteError) {
  const fs::path path = Scratch("size_limit") / "horizon.csv";
  EXPECT_EQ(WriteUnderSizeLimit(path, false), 0);
}

TEST(StagedFile, SizeLimitLeavesNoFileUnderEitherName) {
  const fs::path dir = Scratch("staged_limit");
  EXPECT_EQ(WriteUnderSizeLimit(dir / "truth.csv", true), 0);
  EXPECT_TRUE(fs::is_empty(dir)) << fs::directory_iterator(dir)->path();
}

TEST(StagedFile, AppearsUnderItsNameOnlyOnCommit) {
  const fs::path dir = Scratch("staged");
  const fs::path path = dir / "truth.csv";
  {
    nmpc::StagedFile f(path.string());
    f.file().Print("seq,t\n");
    EXPECT_FALSE(fs::exists(path));
    f.Commit();
  }
  EXPECT_EQ(Slurp(path), "seq,t\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(StagedFile, UncommittedLeavesNothing) {
  const fs::path dir = Scratch("uncommitted");
  {
    nmpc::StagedFile f((dir / "emulator.json").string());
    f.file().Print("{{\n");
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(StagedFile, ErrorsNameTheFileAskedFor) {
  const fs::path dir = Scratch("staged_no_folder");
  std::ofstream(dir / "file") << "a regular file\n";
  const std::string path = (dir / "file" / "truth.csv").string();
  try {
    nmpc::StagedFile f(path);
    FAIL() << "opened " << path;
  } catch (const nmpc::WriteError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_EQ(e.reason(), "Not a directory");
  }
}

}  // namespace
