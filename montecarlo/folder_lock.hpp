// An exclusive lock on an output folder, held for as long as a campaign, a
// sweep, a resume or a report writes into it, so that two pfmc processes
// never append to one runs.jsonl.
#pragma once

#include <string>

namespace pfmc {

/// An advisory lock (flock) on DIR/.pfmc.lock, which also holds the holder's
/// PID and command for the message a second process gets. The kernel drops
/// the lock when the process ends, however it ends, so a killed campaign
/// never leaves its folder locked. Creates DIR if it does not exist.
class FolderLock {
 public:
  /// Throws Error (bad_input) naming the folder and the holder's PID when
  /// another process holds the lock; `command` is what this process says it is.
  FolderLock(const std::string& dir, const std::string& command);
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock();

 private:
  int fd_ = -1;
};

}  // namespace pfmc
