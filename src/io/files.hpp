// Files read and written safely: inputs must be regular files (a FIFO would block in open, a
// device never ends), small results are replaced atomically (temp file in the same folder, then
// rename), and an output folder is locked by the run that writes it.
#pragma once

#include <string>

#include "common/error.hpp"

namespace loopsim {

// The whole file; InputError at `path:0` when it is missing, a directory, not a regular file
// (FIFO, socket, device), a symlink loop, or unreadable.
std::string read_regular_file(const std::string& path);

// Writes `text` to `path` through `path.tmp-PID`: written, flushed, fsynced and renamed over
// `path`, every call checked. A reader sees the old file or the new one, never a part.
// Throws OutputError ("cannot write PATH: REASON") and removes the temp file on failure.
// sync = false skips the fsync (for files rewritten often, where a crash of the process, not of the
// machine, is what must leave them whole).
void write_file_atomic(const std::string& path, const std::string& text, bool sync = true);

// An exclusive lock on a folder (flock on DIR/.loopsim.lock, released when the process ends,
// however it ends). try_lock_folder returns false when another process holds it.
class FolderLock {
 public:
  FolderLock() = default;
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  // Creates the folder if needed. Throws OutputError when the lock file cannot be created.
  bool lock(const std::string& dir);

 private:
  int fd_ = -1;
};

}  // namespace loopsim
