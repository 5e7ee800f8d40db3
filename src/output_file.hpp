#pragma once
// The files a run leaves behind, written so that a full disk, a size limit
// or a folder without permission is reported, never ignored: every failure
// to open, write, flush or close a file throws WriteError, which names the
// file and the system's reason. A file is complete only once Close has
// returned; callers put it under its final name (a rename) only then.

#include <cstdio>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "plant/input_error.hpp"

namespace nmpc {

// Where --out points is the user's to put right: bad input (exit 2).
class WriteError : public InputError {
 public:
  WriteError(const std::string& path, const std::string& reason);
  const std::string& path() const { return where().file; }
  const std::string& reason() const { return reason_; }

 private:
  std::string reason_;
};

class OutputFile {
 public:
  // Creates or truncates `path`; throws WriteError when it cannot.
  explicit OutputFile(std::string path);
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  // Closes the file if Close was not called (an error is on its way then).
  ~OutputFile();

  void Write(std::string_view bytes);
  template <typename... T>
  void Print(fmt::format_string<T...> format, T&&... args) {
    buffer_.clear();
    fmt::format_to(fmt::appender(buffer_), format, std::forward<T>(args)...);
    Write({buffer_.data(), buffer_.size()});
  }
  // Hands what is written to the system (a file that grows during a run).
  void Flush();
  // Flushes, syncs to the disk and closes; throws WriteError if any write
  // since the open failed or these do.
  void Close();
  const std::string& path() const { return path_; }

 private:
  [[noreturn]] void Fail(int error);
  std::string path_;
  std::FILE* file_ = nullptr;
  fmt::memory_buffer buffer_;
};

// A file written under a temporary name beside its own (".NAME.part") and
// renamed to `path` by Commit, so that `path` only ever names a complete
// file. Dropped (the temporary removed) when destroyed uncommitted.
class StagedFile {
 public:
  explicit StagedFile(const std::string& path);  // throws WriteError
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile();
  OutputFile& file() { return file_; }
  // Closes the temporary and renames it to `path`; throws WriteError.
  void Commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  OutputFile file_;
  bool committed_ = false;
};

// `text` as the whole of the file `path` (OutputFile, closed).
void WriteTextFile(const std::string& path, std::string_view text);

// Syncs a folder's entries to the disk (after a rename into it); a failure
// throws WriteError naming the folder.
void SyncFolder(const std::string& path);

}  // namespace nmpc
