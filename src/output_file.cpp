#include "src/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace nmpc {

WriteError::WriteError(const std::string& path, const std::string& reason)
    : InputError({path, 0, 0}, fmt::format("cannot write ({})", reason)), reason_(reason) {}

OutputFile::OutputFile(std::string path) : path_(std::move(path)) {
  file_ = std::fopen(path_.c_str(), "wb");
  if (file_ == nullptr) Fail(errno);
}

OutputFile::~OutputFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void OutputFile::Fail(int error) {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
  throw WriteError(path_, std::strerror(error));
}

void OutputFile::Write(std::string_view bytes) {
  if (file_ == nullptr) throw WriteError(path_, "already closed");
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) Fail(errno);
}

void OutputFile::Flush() {
  if (file_ == nullptr) throw WriteError(path_, "already closed");
  if (std::fflush(file_) != 0) Fail(errno);
}

void OutputFile::Close() {
  if (file_ == nullptr) throw WriteError(path_, "already closed");
  // A write that failed inside the stdio buffer shows in the error flag.
  errno = 0;
  if (std::fflush(file_) != 0 || std::ferror(file_) != 0) Fail(errno != 0 ? errno : EIO);
  if (fsync(fileno(file_)) != 0 && errno != EINVAL && errno != EROFS) Fail(errno);
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) throw WriteError(path_, std::strerror(errno));
}

namespace {

std::string TemporaryName(const std::string& path) {
  const std::filesystem::path p(path);
  return (p.parent_path() / fmt::format(".{}.part", p.filename().string())).string();
}

}  // namespace

// Errors name the file the caller asked for, not its temporary.
StagedFile::StagedFile(const std::string& path) try : path_(path), file_(TemporaryName(path)) {
} catch (const WriteError& e) {
  throw WriteError(path, e.reason());
}

StagedFile::~StagedFile() {
  if (!committed_) std::remove(file_.path().c_str());
}

void StagedFile::Commit() {
  try {
    file_.Close();
  } catch (const WriteError& e) {
    throw WriteError(path_, e.reason());
  }
  if (std::rename(file_.path().c_str(), path_.c_str()) != 0) throw WriteError(path_, std::strerror(errno));
  committed_ = true;
}

void WriteTextFile(const std::string& path, std::string_view text) {
  OutputFile f(path);
  f.Write(text);
  f.Close();
}

void SyncFolder(const std::string& path) {
  const int fd = open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw WriteError(path, std::strerror(errno));
  const int status = fsync(fd);
  const int error = errno;
  close(fd);
  if (status != 0 && error != EINVAL && error != EROFS) throw WriteError(path, std::strerror(error));
}

}  // namespace nmpc
