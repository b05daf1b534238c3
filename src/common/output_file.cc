#include "fleetrhc/common/output_file.h"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace fleetrhc {
namespace {

namespace fs = std::filesystem;

std::mutex standard_output_mutex;
int data_fd = STDOUT_FILENO;  // where "-" goes; moved by ReserveStandardOutputForData

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

std::string SystemReason(int code) { return std::strerror(code); }

// /dev and /proc hold devices and the process's own descriptors (/dev/stdout, /proc/self/fd/1):
// nothing there is ever renamed over or created.
bool UnderDevOrProc(const std::string& path) {
  std::error_code ec;
  const std::string p = fs::absolute(path, ec).lexically_normal().string();
  return p.rfind("/dev/", 0) == 0 || p.rfind("/proc/", 0) == 0;
}

const char* TypeName(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "not a regular file, character device or FIFO";
}

constexpr const char* kExpected =
    ": expected a regular file (new or existing), a character device, a FIFO or - for standard "
    "output";

bool WriteAll(int fd, std::string_view bytes, const std::string& path, std::string* error) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return Fail(error, path + ": cannot write: " + SystemReason(errno));
    }
    done += static_cast<size_t>(n);
  }
  return true;
}

bool SyncDirectoryOf(const std::string& file, std::string* error) {
  fs::path dir = fs::path(file).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Fail(error, dir.string() + ": cannot open the directory: " + SystemReason(errno));
  const bool ok = ::fsync(fd) == 0 || errno == EINVAL;  // EINVAL: a file system without fsync
  const int code = errno;
  ::close(fd);
  return ok || Fail(error, dir.string() + ": cannot sync the directory: " + SystemReason(code));
}

// A fresh name beside `target`, hidden, with the target's extension (ffmpeg and the GIF
// encoder choose their format by it).
std::string StagingPathFor(const std::string& target) {
  static std::atomic<long> counter{0};
  const fs::path t(target);
  const std::string name = "." + t.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + t.extension().string();
  return (t.parent_path() / name).string();
}

// Renames the finished staging file over the target: the target's permissions carried over,
// then the directory synced so the rename itself survives a crash.
bool PutInPlace(const std::string& staging, const OutputTarget& out, std::string* error) {
  struct stat st{};
  if (::stat(out.target.c_str(), &st) == 0) ::chmod(staging.c_str(), st.st_mode & 07777);
  if (::rename(staging.c_str(), out.target.c_str()) != 0) {
    return Fail(error, out.path + ": cannot replace the file: " + SystemReason(errno));
  }
  return SyncDirectoryOf(out.target, error);
}

bool WriteStream(const OutputTarget& out, std::string_view bytes, std::string* error) {
  struct stat st{};
  const bool fifo = ::stat(out.path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
  // A FIFO nobody reads would block for ever: wait up to kFifoWait for a reader, then say so.
  int flags = O_WRONLY | O_CLOEXEC | O_NOCTTY | (fifo ? O_NONBLOCK : 0);
  if (S_ISREG(st.st_mode)) flags |= O_APPEND;  // e.g. /dev/stdout redirected to a file
  constexpr auto kFifoWait = std::chrono::seconds(10);
  const auto start = std::chrono::steady_clock::now();
  int fd = ::open(out.path.c_str(), flags);
  while (fd < 0 && fifo && errno == ENXIO && std::chrono::steady_clock::now() - start < kFifoWait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    fd = ::open(out.path.c_str(), flags);
  }
  if (fd < 0) {
    return Fail(error, out.path + (fifo && errno == ENXIO
                                       ? ": is a FIFO that nobody read within 10 s"
                                       : ": cannot open: " + SystemReason(errno)));
  }
  if (fifo) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  bool ok = WriteAll(fd, bytes, out.path, error);
  if (::close(fd) != 0 && ok) ok = Fail(error, out.path + ": cannot write: " + SystemReason(errno));
  return ok;
}

bool WriteFileAtomically(const OutputTarget& out, std::string_view bytes, std::string* error) {
  const std::string staging = StagingPathFor(out.target);
  const int fd = ::open(staging.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) {
    return Fail(error, out.path + ": cannot create a file beside it: " + SystemReason(errno));
  }
  bool ok = WriteAll(fd, bytes, out.path, error);
  if (ok && ::fsync(fd) != 0 && errno != EINVAL) {
    ok = Fail(error, out.path + ": cannot write: " + SystemReason(errno));
  }
  if (::close(fd) != 0 && ok) ok = Fail(error, out.path + ": cannot write: " + SystemReason(errno));
  if (ok) ok = PutInPlace(staging, out, error);
  if (!ok) ::unlink(staging.c_str());
  return ok;
}

}  // namespace

bool ResolveOutput(const std::string& path, OutputTarget* target, std::string* error) {
  OutputTarget out;
  out.path = path;
  if (path.empty()) return Fail(error, "the output path is empty" + std::string(kExpected));
  if (path == "-") {
    out.kind = OutputKind::kStandardOutput;
    *target = out;
    return true;
  }
  struct stat link{};
  struct stat st{};
  const bool exists = ::lstat(path.c_str(), &link) == 0;
  if (exists && ::stat(path.c_str(), &st) != 0) {
    return Fail(error, path + ": is a symbolic link to a missing file (" + SystemReason(errno) +
                           ")" + kExpected);
  }
  if (UnderDevOrProc(path)) {
    if (!exists) {
      return Fail(error, path + ": does not exist; under /dev and /proc fleetrhc writes only "
                                "to an existing device or descriptor");
    }
    if (!S_ISCHR(st.st_mode) && !S_ISFIFO(st.st_mode) && !S_ISREG(st.st_mode)) {
      return Fail(error, path + ": is " + TypeName(st.st_mode) + kExpected);
    }
    out.kind = OutputKind::kStream;
    *target = out;
    return true;
  }
  if (exists && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
    out.kind = OutputKind::kStream;
    *target = out;
    return true;
  }
  if (exists && !S_ISREG(st.st_mode)) {
    return Fail(error, path + ": is " + TypeName(st.st_mode) + kExpected);
  }
  out.kind = OutputKind::kFile;
  out.target = path;
  if (exists && S_ISLNK(link.st_mode)) {
    std::error_code ec;
    out.target = fs::canonical(path, ec).string();
    if (ec) return Fail(error, path + ": cannot follow the symbolic link: " + ec.message());
  }
  fs::path dir = fs::path(out.target).parent_path();
  if (dir.empty()) dir = ".";
  struct stat dir_stat{};
  if (::stat(dir.c_str(), &dir_stat) != 0 || !S_ISDIR(dir_stat.st_mode)) {
    return Fail(error, path + ": the directory '" + dir.string() + "' does not exist" +
                           ": expected a path in an existing directory");
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    return Fail(error, path + ": cannot create files in '" + dir.string() + "': " +
                           SystemReason(errno));
  }
  if (exists && ::access(out.target.c_str(), W_OK) != 0) {
    return Fail(error, path + ": is not writable: " + SystemReason(errno));
  }
  *target = out;
  return true;
}

bool WriteOutputFile(const std::string& path, std::string_view bytes, std::string* error) {
  OutputTarget out;
  if (!ResolveOutput(path, &out, error)) return false;
  switch (out.kind) {
    case OutputKind::kStandardOutput: {
      const std::lock_guard<std::mutex> lock(standard_output_mutex);
      std::fflush(stdout);
      return WriteAll(data_fd, bytes, "standard output", error);
    }
    case OutputKind::kStream:
      return WriteStream(out, bytes, error);
    case OutputKind::kFile:
      return WriteFileAtomically(out, bytes, error);
  }
  return Fail(error, path + ": unknown output kind");
}

bool AcceptsCheckpoints(const std::string& path) {
  OutputTarget out;
  return ResolveOutput(path, &out, nullptr) && out.kind == OutputKind::kFile;
}

StagedOutput::~StagedOutput() {
  if (!committed_ && target_.kind == OutputKind::kFile && !staging_.empty()) {
    ::unlink(staging_.c_str());
  }
}

bool StagedOutput::Open(const std::string& path, std::string* error) {
  if (!ResolveOutput(path, &target_, error)) return false;
  if (target_.kind == OutputKind::kStandardOutput) {
    return Fail(error, "-: expected a file name (this output cannot go to standard output)");
  }
  staging_ = target_.kind == OutputKind::kStream ? path : StagingPathFor(target_.target);
  committed_ = false;
  return true;
}

bool StagedOutput::Commit(std::string* error) {
  if (committed_ || staging_.empty()) return Fail(error, "nothing staged to commit");
  committed_ = true;
  if (target_.kind == OutputKind::kStream) return true;
  const int fd = ::open(staging_.c_str(), O_RDONLY | O_CLOEXEC);
  const bool synced = fd >= 0 && (::fsync(fd) == 0 || errno == EINVAL);
  const int code = errno;
  if (fd >= 0) ::close(fd);
  bool ok = synced || Fail(error, target_.path + ": cannot write: " + SystemReason(code));
  if (ok) ok = PutInPlace(staging_, target_, error);
  if (!ok) ::unlink(staging_.c_str());
  return ok;
}

void ReserveStandardOutputForData() {
  const std::lock_guard<std::mutex> lock(standard_output_mutex);
  if (data_fd != STDOUT_FILENO) return;
  std::cout.flush();
  std::fflush(stdout);
  const int saved = ::fcntl(STDOUT_FILENO, F_DUPFD_CLOEXEC, 3);
  if (saved < 0) return;  // no descriptor to spare: "-" stays plain standard output
  if (::dup2(STDERR_FILENO, STDOUT_FILENO) < 0) {
    ::close(saved);
    return;
  }
  data_fd = saved;
}

}  // namespace fleetrhc
