// The one way fleetrhc writes an output file (JSON, CSV, YAML, figures, animations), so that
// writing a result never destroys what the path named before:
// - "-" is the process's standard output, and so is /dev/stdout (or a link to it);
// - an existing character device or FIFO (e.g. /dev/null), and a name of one of the process's
//   descriptors (/dev/stderr, /dev/fd/N, /proc/self/fd/N, or a link through one), is written
//   in place and never replaced (a FIFO needs a reader within 10 s);
// - a regular file, existing or new, is replaced atomically: written to a new hidden file in
//   the same directory (created exclusively, with the target's mode), fsync'd, renamed over the
//   target, and the directory fsync'd. A crash or a full disk leaves the earlier file intact,
//   never a half-written one in its place;
// - a symbolic link is followed and its target replaced that way (the link stays);
// - a directory, a block device, a socket, a dangling link or a new file whose parent directory
//   does not exist is refused, so callers check paths with ResolveOutput before any work.
#ifndef FLEETRHC_COMMON_OUTPUT_FILE_H_
#define FLEETRHC_COMMON_OUTPUT_FILE_H_

#include <string>
#include <string_view>

namespace fleetrhc {

enum class OutputKind {
  kStandardOutput,  // "-"
  kStream,          // written in place: a character device, a FIFO, a descriptor's name
  kFile,            // a regular file (or a new one): replaced atomically
};

struct OutputTarget {
  OutputKind kind = OutputKind::kFile;
  std::string path;    // as given
  std::string target;  // the file actually written: symbolic links followed (kFile only)
};

// Classifies `path`. Returns false, with *error naming the path, what it is and what was
// expected, for a path that must not or cannot be written (see the file comment).
bool ResolveOutput(const std::string& path, OutputTarget* target, std::string* error);

// Writes `bytes` as the whole content of `path` (see the file comment for each kind). Returns
// false with *error (the path and the system's reason: e.g. no space left on device) when the
// path is refused or a write fails; a regular file is then left as it was.
bool WriteOutputFile(const std::string& path, std::string_view bytes, std::string* error);

// Whether a checkpoint (a partial result rewritten as a long run proceeds) may go to `path`:
// only a regular file can be rewritten; a stream or standard output gets the final result once.
bool AcceptsCheckpoints(const std::string& path);

// An output produced by a writer that needs a file name of its own (a GIF encoder, ffmpeg):
// it writes staging_path(), which has the target's extension; Commit() puts the file in place
// atomically. Destroyed without Commit(), the staging file is removed and the target untouched.
// A stream is written directly (staging_path() is the stream itself).
class StagedOutput {
 public:
  StagedOutput() = default;
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;
  ~StagedOutput();

  // False with *error when `path` is refused (ResolveOutput) or is standard output.
  bool Open(const std::string& path, std::string* error);
  const std::string& staging_path() const { return staging_; }
  bool Commit(std::string* error);

 private:
  OutputTarget target_;
  std::string staging_;
  bool committed_ = false;
};

// Makes standard output carry nothing but the data written to "-": from this call on, what the
// process prints on its standard output (std::cout, printf) goes to standard error, and
// WriteOutputFile("-", ...) to the original standard output. Idempotent; call it before any
// output when a path is "-".
void ReserveStandardOutputForData();

}  // namespace fleetrhc

#endif  // FLEETRHC_COMMON_OUTPUT_FILE_H_
