#include "montecarlo/folder_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include "montecarlo/error.hpp"
#include "montecarlo/record.hpp"

namespace pfmc {

FolderLock::FolderLock(const std::string& dir, const std::string& command) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir))
    throw Error(ErrorKind::bad_input, dir + ": expected an output folder, got " +
                                          (fs::exists(dir) ? "a file of that name" : "a path that cannot be created (" + ec.message() + ")"));
  const std::string path = (fs::path(dir) / ".pfmc.lock").string();
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(ErrorKind::bad_input, path + ": cannot open the folder's lock file: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[512] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) throw Error(ErrorKind::bad_input, path + ": cannot lock the folder: " + std::strerror(err));
    std::string holder(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
    const std::size_t nl = holder.find('\n');
    const std::string pid = holder.substr(0, nl);
    const std::string cmd = nl == std::string::npos ? "" : holder.substr(nl + 1, holder.find('\n', nl + 1) - nl - 1);
    throw Error(ErrorKind::bad_input, dir + ": in use by another pfmc process (PID " + (pid.empty() ? "unknown" : pid) +
                                          (cmd.empty() ? "" : ", `" + cmd + "`") +
                                          "); wait for it to finish, or choose another --out");
  }
  const std::string me = std::to_string(::getpid()) + "\n" + command + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t w = ::pwrite(fd_, me.data(), me.size(), 0);
    (void)w;  // the PID is for the message only; the lock itself is held
  }
  // Every pfmc writer of this folder holds this lock and names its
  // temporaries .NAME.pfmc-tmp (temp_path_for), so any such file now is left
  // from a killed writer. Nobody else's files carry that suffix.
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.front() == '.' && e.path().extension() == kTempSuffix && (e.is_regular_file(ec) || e.is_symlink(ec)))
      fs::remove(e.path(), ec);
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the lock
}

}  // namespace pfmc
