#include "traces/files/atomic_file.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>
#include <filesystem>

#include "golden/input/errors.h"

namespace vpsim {
namespace {

// --- registry of files to remove on a signal ---
// Fixed storage and lock-free atomics only: the signal handler may read it at
// any moment, and may call nothing but unlink, rmdir, the thread ids and _exit.
constexpr int kSlots = 64;
enum SlotState : int { kFree, kFilling, kArmedFile, kArmedDir };
struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};
static_assert(std::atomic<int>::is_always_lock_free);
Slot g_slots[kSlots];
std::atomic<pid_t> g_main_thread{0};  // the thread that renames files into place

int register_slot(const std::string& path, SlotState armed) {
  if (path.size() >= PATH_MAX) fail_input("path too long: " + path);
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (g_slots[i].state.compare_exchange_strong(expected, kFilling)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(armed);
      return i;
    }
  }
  throw InternalError("more than 64 output files in flight");
}

int register_cleanup(const std::string& path) { return register_slot(path, kArmedFile); }

void release_cleanup(int slot) { g_slots[slot].state.store(kFree); }

// Releases a registry slot however the scope is left.
struct Registered {
  int slot;
  explicit Registered(const std::string& path) : slot(register_cleanup(path)) {}
  ~Registered() { release_cleanup(slot); }
  Registered(const Registered&) = delete;
  Registered& operator=(const Registered&) = delete;
};

pid_t thread_id() { return pid_t(syscall(SYS_gettid)); }

extern "C" void remove_registered_and_exit(int sig) {
  // Cleaning up on the main thread means no rename of its can slip in after
  // the unlinks; a signal another thread took is passed on to it.
  const pid_t main_thread = g_main_thread.load();
  if (main_thread != 0 && thread_id() != main_thread) {
    const int saved = errno;  // the interrupted thread goes on
    syscall(SYS_tgkill, getpid(), main_thread, sig);
    errno = saved;
    return;
  }
  for (Slot& s : g_slots)
    if (s.state.load() == kArmedFile) unlink(s.path);
  // Directories last, and only empty ones (rmdir refuses others); repeated
  // until none goes, so nested ones go from the deepest up.
  for (bool removed = true; removed;) {
    removed = false;
    for (Slot& s : g_slots)
      if (s.state.load() == kArmedDir && rmdir(s.path) == 0) removed = true;
  }
  _exit(128 + sig);
}

// --- writing ---
[[noreturn]] void fail_io(const std::string& path, int err) {
  fail_input("cannot write " + path + ": " + std::strerror(err));
}

// Durability before the rename: otherwise a crash can leave a renamed but empty file.
void sync_path(const std::string& file, const std::string& path_for_errors) {
  const int fd = open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail_io(path_for_errors, errno);
  if (fsync(fd) != 0) {
    const int err = errno;
    close(fd);
    fail_io(path_for_errors, err);
  }
  close(fd);
}

// Best effort: makes the rename itself durable; failure loses nothing already written.
void sync_directory_of(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const int fd = open(parent.empty() ? "." : parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)fsync(fd);
  close(fd);
}

// Returns 0 or the errno of the failed write.
int write_fd(int fd, const char* p, size_t left) {
  while (left > 0) {
    const ssize_t n = write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    p += n;
    left -= size_t(n);
  }
  return 0;
}

void write_all(const std::string& file, const std::string& text, const std::string& path_for_errors) {
  const int fd = open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) fail_io(path_for_errors, errno);
  if (const int err = write_fd(fd, text.data(), text.size())) {
    close(fd);
    fail_io(path_for_errors, err);
  }
  if (close(fd) != 0) fail_io(path_for_errors, errno);
}

// OpenEXR drops a write that failed at close without a word, so a file cut
// off by the file-size limit would pass for whole: a file that reached the
// limit is taken as cut off (EFBIG).
void check_size_limit(const std::string& file, const std::string& path_for_errors) {
  rlimit limit{};
  if (getrlimit(RLIMIT_FSIZE, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return;
  struct stat st {};
  if (stat(file.c_str(), &st) == 0 && uint64_t(st.st_size) >= uint64_t(limit.rlim_cur)) fail_io(path_for_errors, EFBIG);
}

}  // namespace

void with_atomic_file(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = path + ".tmp." + std::to_string(getpid());
  Registered registered(tmp);  // before the file exists, so a signal can never miss it
  try {
    write(tmp);
    check_size_limit(tmp, path);
    sync_path(tmp, path);
    if (std::rename(tmp.c_str(), path.c_str()) != 0) fail_io(path, errno);
  } catch (...) {
    unlink(tmp.c_str());
    throw;
  }
  sync_directory_of(path);
}

void write_text_atomic(const std::string& path, const std::string& text) {
  with_atomic_file(path, [&](const std::string& tmp) { write_all(tmp, text, path); });
}

// --- AtomicStream ---
AtomicStream::AtomicStream(std::string path) : path_(std::move(path)) {
  tmp_ = path_ + ".tmp." + std::to_string(getpid());
  slot_ = register_cleanup(tmp_);  // before the file exists, so a signal can never miss it
  fd_ = open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    const int err = errno;
    release_cleanup(slot_);
    fail_io(path_, err);
  }
}

AtomicStream::~AtomicStream() {
  if (fd_ >= 0) close(fd_);
  if (!committed_) unlink(tmp_.c_str());
  release_cleanup(slot_);
}

void AtomicStream::flush() {
  if (const int err = write_fd(fd_, buffer_.data(), buffer_.size())) fail_io(path_, err);
  buffer_.clear();
}

void AtomicStream::commit() {
  flush();
  const int fd = fd_;
  fd_ = -1;
  if (fsync(fd) != 0) {
    const int err = errno;
    close(fd);
    fail_io(path_, err);
  }
  if (close(fd) != 0) fail_io(path_, errno);
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) fail_io(path_, errno);
  committed_ = true;
  sync_directory_of(path_);
}

// --- FileSet ---
FileSet::~FileSet() {
  if (!committed_)
    for (const std::string& p : paths_) unlink(p.c_str());
  for (int slot : slots_) release_cleanup(slot);
}

void FileSet::add(const std::string& path) {
  paths_.push_back(path);  // first: removed on unwinding even if registering throws
  slots_.push_back(register_cleanup(path));
}

void FileSet::commit() {
  for (int slot : slots_) release_cleanup(slot);
  slots_.clear();
  committed_ = true;
}

int register_directory_cleanup(const std::string& dir) { return register_slot(dir, kArmedDir); }

void release_directory_cleanup(int slot) { release_cleanup(slot); }

void install_cleanup_signal_handlers() {
  g_main_thread.store(thread_id());
  constexpr int kSignals[] = {SIGHUP, SIGINT, SIGQUIT, SIGPIPE, SIGTERM};
  struct sigaction sa {};
  sa.sa_handler = remove_registered_and_exit;
  sa.sa_flags = SA_RESTART;  // a worker thread passing a signal on goes back to its system call
  sigemptyset(&sa.sa_mask);
  for (int sig : kSignals) sigaddset(&sa.sa_mask, sig);  // one handler at a time
  for (int sig : kSignals) {
    struct sigaction old {};
    // Under nohup SIGHUP stays ignored. The others are caught even when
    // ignored at startup (a background job of a script ignores SIGINT and
    // SIGQUIT): an interrupt must still clean up.
    if (sig == SIGHUP && sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaction(sig, &sa, nullptr);
  }
  // Past RLIMIT_FSIZE a write then fails with EFBIG, an error like a full
  // disk, instead of the default action killing the process mid-file.
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGXFSZ, &ignore, nullptr);
}

}  // namespace vpsim
