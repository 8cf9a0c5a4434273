#pragma once
// Files that survive a crash or a full disk: every write is checked (a short write, a failed
// fsync or close is an error naming the file), made durable with fsync, and whole files are
// replaced atomically (a temporary, then a rename, then an fsync of the directory). A run
// directory is held by one process at a time through an advisory lock.

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace td3sim {

// A file that cannot be read or written: names the file and the system's reason (`error`, the
// errno; 0 for a file of the wrong kind, a FIFO say). The machine's failure (a full disk, a
// file-size limit, an I/O error: exit code 1) or a path that cannot be used (a folder where the
// file goes, a missing folder: bad input, exit code 2), as machine_failure() tells.
// Whether an errno is the machine's failure (a full disk or quota, a file-size limit, an I/O
// error, out of memory or descriptors) rather than a path that cannot be used.
bool machine_errno(int error);

class FileError : public std::runtime_error {
 public:
  explicit FileError(const std::string& what, int error = 0)
      : std::runtime_error(what), error_(error) {}
  int error() const { return error_; }
  bool machine_failure() const;

 private:
  int error_;
};

// Writes `bytes` to `path` (created or truncated) and fsyncs it. Throws FileError on any
// failure.
void write_file_durably(const std::string& path, std::string_view bytes);

// Writes `bytes` to `path` through `path`.tmp, fsync and a rename, then fsyncs the directory:
// a reader sees the old file or the new one, never a part. On failure the temporary is removed.
void write_file_atomic(const std::string& path, std::string_view bytes);

// Appends `bytes` to `path` (created if missing), checked but not synced.
void append_file(const std::string& path, std::string_view bytes);

// Makes what was written to `path` durable.
void fsync_file(const std::string& path);

// Makes a rename or a new entry in `dir` durable.
void fsync_directory(const std::string& dir);

// The whole of `path`; throws FileError when it cannot be read or is not a regular file (a
// FIFO is refused, not waited on).
std::string read_file(const std::string& path);

// The whole of `path` when it is a readable regular file; nothing otherwise (missing, a FIFO, a
// directory). For files that may be absent: a run's results, a sweep's records. `tail` > 0:
// only the file's last `tail` bytes.
std::optional<std::string> read_if_regular(const std::string& path, size_t tail = 0);

// 64-bit FNV-1a of `bytes`: a checksum that catches flipped bits and truncation.
uint64_t fnv1a64(std::string_view bytes);

// Thrown when a run directory is held by another process (the command line turns it into exit
// code 2, like any bad input).
class RunDirInUse : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An exclusive lock on <dir>/.lock (an open-file-description lock, fcntl(2) F_OFD_SETLK), held
// for the life of the object: a second td3sim process that asks for the same run directory is
// refused with RunDirInUse, which names the holder's pid. The lock dies with its process, kill -9
// included. A sweep takes a run's lock before it starts the run's process and hands it over
// (pass_to_child), so that two sweeps of one file never start the same run.
class RunDirLock {
 public:
  // Takes the lock, or adopts the one a sweep passed to this process for `dir`.
  explicit RunDirLock(const std::string& dir);
  ~RunDirLock();
  RunDirLock(const RunDirLock&) = delete;
  RunDirLock& operator=(const RunDirLock&) = delete;

  // Between fork and exec: the lock stays open across exec and the new program's RunDirLock for
  // the same directory adopts it (TD3SIM_RUN_DIR_LOCK names the descriptor).
  void pass_to_child() const;

  // The pid holding <dir>'s lock now; 0 when none does (free or no lock file), -1 when one
  // does but its pid cannot be read. Takes no lock (F_OFD_GETLK), so it never refuses a run.
  static pid_t holder(const std::string& dir);

 private:
  int fd_ = -1;
};

}  // namespace td3sim
