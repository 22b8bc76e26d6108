#include "traces/files/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <ostream>

#include "golden/input/errors.h"
#include "traces/files/atomic_file.h"

namespace vpsim {
namespace fs = std::filesystem;

OutputDir::OutputDir(const std::string& dir, std::ostream& notes) {
  fs::path path = fs::path(dir).lexically_normal();
  if (path.filename().empty()) path = path.parent_path();  // "out/"
  std::error_code ec;
  if (fs::exists(path, ec) && !fs::is_directory(path, ec))
    fail_input("--out " + dir + " exists and is not a directory");
  try {
    // A removal by a run that ended meanwhile can leave the lock on a deleted
    // directory: then the path is created and locked again.
    for (int attempt = 0;; ++attempt) {
      std::vector<std::string> missing;
      for (fs::path q = path; !q.empty() && !fs::exists(q, ec); q = q.parent_path()) missing.push_back(q.string());
      // One level at a time, so that only what this run made itself is removed
      // again (another run may be creating the same directory right now).
      for (auto m = missing.rbegin(); m != missing.rend(); ++m) {
        const int slot = register_directory_cleanup(*m);  // before it exists, so a signal cannot miss it
        if (mkdir(m->c_str(), 0777) == 0) {
          slots_.push_back(slot);
          created_.push_back(*m);
          continue;
        }
        const int err = errno;
        release_directory_cleanup(slot);
        if (err != EEXIST) fail_input("cannot create output directory " + dir + ": " + std::strerror(err));
      }
      fd_ = open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
      if (fd_ < 0) fail_input("cannot open output directory " + dir + ": " + std::strerror(errno));
      if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        const int err = errno;
        if (err == EWOULDBLOCK) {
          keep();  // the run holding it may be about to write there, even into a directory this one made
          fail_input("--out " + dir + " is in use by another vpsim run; wait for it to end or choose another directory");
        }
        notes << "vpsim: note: cannot lock --out " << dir << " (" << std::strerror(err)
              << "): a second run into it at the same time would not be stopped\n";
        return;
      }
      struct stat locked {}, now {};
      if (fstat(fd_, &locked) == 0 && stat(path.c_str(), &now) == 0 && locked.st_dev == now.st_dev &&
          locked.st_ino == now.st_ino)
        return;
      if (attempt == 2) fail_input("--out " + dir + " keeps being removed while this run starts");
      close(fd_);
      fd_ = -1;
    }
  } catch (...) {
    remove_created();
    throw;
  }
}

OutputDir::~OutputDir() { remove_created(); }

void OutputDir::remove_created() {
  if (!kept_)
    for (auto d = created_.rbegin(); d != created_.rend(); ++d) rmdir(d->c_str());  // only if empty
  for (int slot : slots_) release_directory_cleanup(slot);
  slots_.clear();
  created_.clear();
  if (fd_ >= 0) close(fd_);  // releases the lock, after the removal
  fd_ = -1;
}

void OutputDir::keep() {
  kept_ = true;
  for (int slot : slots_) release_directory_cleanup(slot);
  slots_.clear();
}

}  // namespace vpsim
