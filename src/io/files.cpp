#include "io/files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace loopsim {

namespace fs = std::filesystem;

std::string read_regular_file(const std::string& path) {
  // O_NONBLOCK: opening a FIFO without a writer returns at once (and is then refused below).
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    const std::string why = e == ENOENT    ? "no such file"
                            : e == ELOOP   ? "too many levels of symbolic links (a symlink loop)"
                            : e == ENOTDIR ? "no such file (a part of the path is not a folder)"
                                           : std::string("cannot read the file: ") + std::strerror(e);
    throw InputError({path, 0}, why);
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw InputError({path, 0}, S_ISDIR(st.st_mode) ? "is a directory, not a file"
                                                    : "is not a regular file (a FIFO, socket or device); give a file");
  }
  std::string text;
  text.reserve(static_cast<size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      throw InputError({path, 0}, std::string("cannot read the file: ") + std::strerror(e));
    }
    text.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return text;
}

namespace {
[[noreturn]] void write_failed(const std::string& path, int e) {
  throw OutputError("cannot write " + path + ": " + std::strerror(e));
}
}  // namespace

void write_file_atomic(const std::string& path, const std::string& text, bool sync) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) write_failed(path, errno);
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : ENOSPC;
      ::close(fd);
      ::unlink(tmp.c_str());
      write_failed(path, e);
    }
    done += static_cast<size_t>(n);
  }
  if (sync && ::fsync(fd) != 0 && errno != EINVAL) {
    const int e = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    write_failed(path, e);
  }
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    write_failed(path, e);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    write_failed(path, e);
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);
}

bool FolderLock::lock(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw OutputError("cannot create the folder " + dir + ": " + ec.message());
  const std::string path = (fs::path(dir) / ".loopsim.lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) write_failed(path, errno);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    if (e == EWOULDBLOCK) return false;
    write_failed(path, e);
  }
  return true;
}

}  // namespace loopsim
