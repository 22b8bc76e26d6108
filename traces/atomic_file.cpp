#include "traces/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>
#include <filesystem>

#include "golden/errors.h"

namespace vpsim {
namespace {

// --- registry of files to remove on a signal ---
// Fixed storage and lock-free atomics only: the signal handler may read it at
// any moment, and may call nothing but unlink and _exit.
constexpr int kSlots = 64;
struct Slot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 armed
  char path[PATH_MAX];
};
static_assert(std::atomic<int>::is_always_lock_free);
Slot g_slots[kSlots];

int register_cleanup(const std::string& path) {
  if (path.size() >= PATH_MAX) fail_input("path too long: " + path);
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_slots[i].state.compare_exchange_strong(expected, 1)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(2);
      return i;
    }
  }
  throw InternalError("more than 64 output files in flight");
}

void release_cleanup(int slot) { g_slots[slot].state.store(0); }

// Releases a registry slot however the scope is left.
struct Registered {
  int slot;
  explicit Registered(const std::string& path) : slot(register_cleanup(path)) {}
  ~Registered() { release_cleanup(slot); }
  Registered(const Registered&) = delete;
  Registered& operator=(const Registered&) = delete;
};

extern "C" void remove_registered_and_exit(int sig) {
  for (Slot& s : g_slots)
    if (s.state.load() == 2) unlink(s.path);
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

}  // namespace

void with_atomic_file(const std::string& path, const std::function<void(const std::string&)>& write) {
  const std::string tmp = path + ".tmp." + std::to_string(getpid());
  Registered registered(tmp);  // before the file exists, so a signal can never miss it
  try {
    write(tmp);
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

void install_cleanup_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = remove_registered_and_exit;
  sigemptyset(&sa.sa_mask);
  sigaddset(&sa.sa_mask, SIGINT);  // one handler at a time
  sigaddset(&sa.sa_mask, SIGTERM);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace vpsim
