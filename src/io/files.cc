#include "io/files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace td3sim {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& what, const std::string& path) {
  const int error = errno;
  throw FileError("cannot " + what + " '" + path + "': " + std::strerror(error), error);
}

void write_all(int fd, std::string_view bytes, const std::string& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int saved = errno ? errno : ENOSPC;
      ::close(fd);
      errno = saved;
      fail("write", path);
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
}

void write_with_flags(const std::string& path, std::string_view bytes, int flags, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | flags, 0644);
  if (fd < 0) fail("open", path);
  write_all(fd, bytes, path);
  if (sync && ::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    fail("fsync", path);
  }
  if (::close(fd) != 0) fail("close", path);
}

}  // namespace

void write_file_durably(const std::string& path, std::string_view bytes) {
  write_with_flags(path, bytes, O_TRUNC, true);
}

void append_file(const std::string& path, std::string_view bytes) {
  write_with_flags(path, bytes, O_APPEND, false);
}

namespace {

void fsync_opened(const std::string& path, int flags, const char* what) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) fail("open", path);
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  errno = saved;
  if (rc != 0) fail(what, path);
}

}  // namespace

void fsync_file(const std::string& path) {
  fsync_opened(path, O_RDONLY, "fsync");
}

void fsync_directory(const std::string& dir) {
  fsync_opened(dir.empty() ? "." : dir, O_RDONLY | O_DIRECTORY, "fsync directory");
}

void write_file_atomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp";
  try {
    write_file_durably(tmp, bytes);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) fail("rename '" + tmp + "' to", path);
  } catch (const FileError&) {
    ::unlink(tmp.c_str());
    throw;
  }
  fsync_directory(fs::path(path).parent_path().string());
}

namespace {

// The last `tail` bytes of `path` (all of it when 0).
std::string read_regular(const std::string& path, size_t tail) {
  // Opened without blocking, so that a FIFO (or a device) is refused rather than waited on.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) fail("open", path);
  struct stat st {};
  if (::fstat(fd, &st) != 0 || ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    fail("read", path);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw FileError("cannot read '" + path + "': not a regular file (allowed: a regular file)");
  }
  if (tail > 0 && st.st_size > static_cast<off_t>(tail)) {
    ::lseek(fd, st.st_size - static_cast<off_t>(tail), SEEK_SET);
  }
  std::string out;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int saved = errno;
      ::close(fd);
      errno = saved;
      fail("read", path);
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

}  // namespace

std::string read_file(const std::string& path) {
  return read_regular(path, 0);
}

bool FileError::machine_failure() const {
  return machine_errno(error_);
}

bool machine_errno(int error) {
  switch (error) {
    case ENOSPC:
    case EDQUOT:
    case EFBIG:
    case EIO:
    case ENOMEM:
    case EMFILE:
    case ENFILE:
      return true;
    default:
      return false;
  }
}

std::optional<std::string> read_if_regular(const std::string& path, size_t tail) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return std::nullopt;
  try {
    return read_regular(path, tail);
  } catch (const FileError& e) {     // replaced since, or unreadable: absent; but a machine's
    if (e.machine_failure()) throw;  // failure is no absence
    return std::nullopt;
  }
}

uint64_t fnv1a64(std::string_view bytes) {
  uint64_t h = 14695981039346656037ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

namespace {

// A lock on the whole of a file, for fcntl's open-file-description (OFD) locks.
struct flock whole_file(short type) {
  struct flock fl {};
  fl.l_type = type;
  fl.l_whence = SEEK_SET;
  return fl;  // l_start 0, l_len 0: to the end, however long the file grows
}

constexpr const char* kInheritedLock = "TD3SIM_RUN_DIR_LOCK";

// The descriptor of `path`'s lock that a sweep took for this process and left open across
// exec (TD3SIM_RUN_DIR_LOCK), or -1. The variable is for this process only, so it goes.
int inherited_lock(const std::string& path) {
  const char* text = std::getenv(kInheritedLock);
  if (text == nullptr) return -1;
  const int fd = std::atoi(text);
  ::unsetenv(kInheritedLock);
  struct stat mine {};
  if (fd <= STDERR_FILENO || ::fstat(fd, &mine) != 0) return -1;
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);  // ours or not, it goes no further
  struct stat theirs {};
  if (::stat(path.c_str(), &theirs) != 0 || mine.st_dev != theirs.st_dev ||
      mine.st_ino != theirs.st_ino) {
    return -1;
  }
  return fd;
}

}  // namespace

RunDirLock::RunDirLock(const std::string& dir) {
  const std::string path = (fs::path(dir) / ".lock").string();
  fd_ = inherited_lock(path);
  if (fd_ < 0) fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) fail("open the lock file", path);
  // Taken again on an inherited descriptor: the same description already holds it, so this
  // succeeds exactly when the sweep's lock is still ours.
  struct flock fl = whole_file(F_WRLCK);
  if (::fcntl(fd_, F_OFD_SETLK, &fl) != 0) {
    const int saved = errno;
    ::close(fd_);
    fd_ = -1;
    if (saved != EAGAIN && saved != EACCES) {
      errno = saved;
      fail("lock", path);
    }
    const pid_t pid = holder(dir);
    throw RunDirInUse("run directory '" + dir + "' is in use by another td3sim process" +
                      (pid > 0 ? " (pid " + std::to_string(pid) + ")" : std::string()) +
                      " (allowed: one process per run directory; wait for it or stop it)");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    const int saved = errno;
    ::close(fd_);  // and with it the lock: the object is not made
    fd_ = -1;
    errno = saved;
    fail("write the lock file", path);
  }
}

RunDirLock::~RunDirLock() {
  if (fd_ >= 0) ::close(fd_);  // the lock goes with the last descriptor of its description
}

void RunDirLock::pass_to_child() const {
  ::fcntl(fd_, F_SETFD, 0);  // kept across exec
  ::setenv(kInheritedLock, std::to_string(fd_).c_str(), 1);
}

pid_t RunDirLock::holder(const std::string& dir) {
  const std::string path = (fs::path(dir) / ".lock").string();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return 0;
  // Asks whether a lock would conflict, taking none: a run that starts meanwhile is not refused.
  struct flock fl = whole_file(F_WRLCK);
  pid_t pid = 0;
  if (::fcntl(fd, F_OFD_GETLK, &fl) != 0 || fl.l_type != F_UNLCK) {  // held by someone
    char buf[32] = {};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    pid = n > 0 ? static_cast<pid_t>(std::atol(buf)) : -1;
    if (pid <= 0) pid = -1;
  }
  ::close(fd);
  return pid;
}

}  // namespace td3sim
