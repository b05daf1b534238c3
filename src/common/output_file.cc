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
#include <random>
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

// A name for one of the process's own descriptors: /dev/stdout, /dev/stderr, /dev/fd/N,
// /proc/<pid or self>/fd/N. Such a path is written through the descriptor, never replaced.
// Sets *fd to N when it names a numbered descriptor (1 for /dev/stdout).
bool IsDescriptorAlias(const fs::path& path, int* fd) {
  const std::string p = path.lexically_normal().string();
  auto number = [&](const std::string& digits) {
    if (digits.empty() || digits.size() > 9 ||
        digits.find_first_not_of("0123456789") != std::string::npos) {
      return false;
    }
    *fd = std::atoi(digits.c_str());
    return true;
  };
  if (p == "/dev/stdin") return *fd = 0, true;
  if (p == "/dev/stdout") return *fd = 1, true;
  if (p == "/dev/stderr") return *fd = 2, true;
  if (p.rfind("/dev/fd/", 0) == 0) return number(p.substr(8));
  if (p.rfind("/proc/", 0) == 0) {  // /proc/<pid or self>/fd/N
    const size_t slash = p.find('/', 6);
    if (slash == std::string::npos || slash == 6) return false;
    if (p.compare(slash, 4, "/fd/") != 0) return false;
    return number(p.substr(slash + 4));
  }
  return false;
}

// Whether `path`, or any link it passes through (each hop, and the real directory it lies in),
// is a descriptor alias: `ln -s /dev/stdout out.json` must not rename over what fd 1 is.
bool ReachesDescriptor(const std::string& path, int* fd) {
  std::error_code ec;
  fs::path p = fs::absolute(path, ec);
  for (int hop = 0; hop < 40 && !ec; ++hop) {
    if (IsDescriptorAlias(p, fd)) return true;
    const fs::path dir = fs::weakly_canonical(p.parent_path(), ec);
    if (!ec && IsDescriptorAlias(dir / p.filename(), fd)) return true;
    if (!fs::is_symlink(p, ec) || ec) return false;
    const fs::path next = fs::read_symlink(p, ec);
    p = next.is_absolute() ? next : p.parent_path() / next;
  }
  return false;
}

const char* TypeName(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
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
      const int code = errno;
      if (code == EINTR) continue;
      return Fail(error, path + ": cannot write: " + SystemReason(code));
    }
    done += static_cast<size_t>(n);
  }
  return true;
}

// After the rename the new content is in place; a directory that cannot be synced only
// weakens durability across a power cut, so it is not reported as a failed write.
void SyncDirectoryOf(const std::string& file) {
  fs::path dir = fs::path(file).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Creates a fresh, hidden file beside `target` with the target's extension (ffmpeg and the
// GIF encoder choose their format by it), exclusively: a name left by a killed run, or taken
// by another process, is skipped. Returns the open descriptor (or -1 with *error).
int CreateStagingFile(const std::string& target, std::string* staging, std::string* error) {
  static std::atomic<unsigned long> counter{0};
  static const unsigned long salt = std::random_device{}();
  const fs::path t(target);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const std::string name = "." + t.stem().string() + ".tmp-" + std::to_string(::getpid()) +
                             "-" + std::to_string(salt % 1000000) + "-" +
                             std::to_string(counter++) + t.extension().string();
    *staging = (t.parent_path() / name).string();
    const int fd = ::open(staging->c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) return fd;
    const int code = errno;
    if (code != EEXIST) {
      Fail(error, target + ": cannot create a file beside it: " + SystemReason(code));
      return -1;
    }
  }
  Fail(error, target + ": cannot create a file beside it: every staging name is taken");
  return -1;
}

// Carries an existing target's mode (and, as root, owner) over to the staging file, before
// any data is in it.
void CopyMetadata(int fd, const std::string& target) {
  struct stat st{};
  if (::stat(target.c_str(), &st) != 0) return;
  if (::fchmod(fd, st.st_mode & 07777) != 0) return;
  if (::geteuid() == 0 && ::fchown(fd, st.st_uid, st.st_gid) != 0) return;  // best effort
}

bool PutInPlace(const std::string& staging, const OutputTarget& out, std::string* error) {
  if (::rename(staging.c_str(), out.target.c_str()) != 0) {
    const int code = errno;
    return Fail(error, out.path + ": cannot replace the file: " + SystemReason(code));
  }
  SyncDirectoryOf(out.target);
  return true;
}

// Opens a stream target for writing: a FIFO nobody reads would block for ever, so it waits up
// to 10 s for a reader, then says so. The descriptor must still be what was resolved (a
// device, FIFO or descriptor alias), not a file swapped in since.
int OpenStream(const OutputTarget& out, std::string* error) {
  struct stat st{};
  const bool fifo = ::stat(out.path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
  int flags = O_WRONLY | O_CLOEXEC | O_NOCTTY | (fifo ? O_NONBLOCK : 0);
  if (S_ISREG(st.st_mode)) flags |= O_APPEND;  // a descriptor alias of a file: after its content
  constexpr auto kFifoWait = std::chrono::seconds(10);
  const auto start = std::chrono::steady_clock::now();
  int fd = ::open(out.path.c_str(), flags);
  int code = errno;
  while (fd < 0 && fifo && code == ENXIO && std::chrono::steady_clock::now() - start < kFifoWait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    fd = ::open(out.path.c_str(), flags);
    code = errno;
  }
  if (fd < 0) {
    Fail(error, out.path + (fifo && code == ENXIO ? ": is a FIFO that nobody read within 10 s"
                                                  : ": cannot open: " + SystemReason(code)));
    return -1;
  }
  struct stat opened{};
  int alias_fd = -1;
  if (::fstat(fd, &opened) != 0 ||
      !(S_ISCHR(opened.st_mode) || S_ISFIFO(opened.st_mode) ||
        ReachesDescriptor(out.path, &alias_fd))) {
    ::close(fd);
    Fail(error, out.path + ": changed while being opened: expected a device or FIFO");
    return -1;
  }
  if (fifo) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return fd;
}

bool WriteStream(const OutputTarget& out, std::string_view bytes, std::string* error) {
  const int fd = OpenStream(out, error);
  if (fd < 0) return false;
  bool ok = WriteAll(fd, bytes, out.path, error);
  if (::close(fd) != 0 && ok) {
    const int code = errno;
    ok = Fail(error, out.path + ": cannot write: " + SystemReason(code));
  }
  return ok;
}

bool WriteFileAtomically(const OutputTarget& out, std::string_view bytes, std::string* error) {
  std::string staging;
  const int fd = CreateStagingFile(out.target, &staging, error);
  if (fd < 0) return false;
  CopyMetadata(fd, out.target);
  bool ok = WriteAll(fd, bytes, out.path, error);
  if (ok && ::fsync(fd) != 0 && errno != EINVAL) {  // EINVAL: a file system without fsync
    const int code = errno;
    ok = Fail(error, out.path + ": cannot write: " + SystemReason(code));
  }
  if (::close(fd) != 0 && ok) {
    const int code = errno;
    ok = Fail(error, out.path + ": cannot write: " + SystemReason(code));
  }
  if (ok) ok = PutInPlace(staging, out, error);
  if (!ok) ::unlink(staging.c_str());
  return ok;
}

}  // namespace

bool ResolveOutput(const std::string& path, OutputTarget* target, std::string* error) {
  OutputTarget out;
  out.path = path;
  if (path.empty()) return Fail(error, "the output path is empty" + std::string(kExpected));
  int alias_fd = -1;
  const bool alias = ReachesDescriptor(path, &alias_fd);
  if (path == "-" || (alias && alias_fd == STDOUT_FILENO)) {  // /dev/stdout is "-" too
    out.kind = OutputKind::kStandardOutput;
    *target = out;
    return true;
  }
  struct stat link{};
  struct stat st{};
  const bool exists = ::lstat(path.c_str(), &link) == 0;
  if (exists && ::stat(path.c_str(), &st) != 0) {
    const int code = errno;
    return Fail(error, path + ": is a symbolic link to a missing file (" + SystemReason(code) +
                           ")" + kExpected);
  }
  if (alias) {
    if (!exists) return Fail(error, path + ": names no open descriptor of this process");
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
    const int code = errno;
    return Fail(error, path + ": cannot create files in '" + dir.string() + "': " +
                           SystemReason(code));
  }
  if (exists && ::access(out.target.c_str(), W_OK) != 0) {
    const int code = errno;
    return Fail(error, path + ": is not writable: " + SystemReason(code));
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
    return Fail(error, path + ": expected a file name (this output cannot go to standard output)");
  }
  committed_ = false;
  if (target_.kind == OutputKind::kStream) {
    // Written in place by a writer that opens the path itself: a FIFO must have a reader.
    const int fd = OpenStream(target_, error);
    if (fd < 0) return false;
    ::close(fd);
    staging_ = path;
    return true;
  }
  // Created here, exclusively, so the writer fills a file of ours, never one planted there.
  const int fd = CreateStagingFile(target_.target, &staging_, error);
  if (fd < 0) return false;
  CopyMetadata(fd, target_.target);
  ::close(fd);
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
