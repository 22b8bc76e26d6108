// Output files appear whole or not at all. Each is written under a temporary
// name in its own directory (`<path>.tmp.<pid>`), flushed to disk and renamed
// into place, so a reader never sees half a file and a failed or interrupted
// run leaves nothing behind. Temporaries in flight are registered so that a
// signal handler (SIGHUP, SIGINT, SIGQUIT, SIGPIPE, SIGTERM) can remove them
// before the process exits.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace vpsim {

// Writes `text` to `path` atomically. Throws InputError naming the path on
// any failure (directory missing or not writable, disk full, ...).
void write_text_atomic(const std::string& path, const std::string& text);

// For writers that need a file name (image libraries): calls write(tmp_path),
// which must create and close tmp_path, then syncs it and renames it to
// `path`. If write throws, or the file cannot be synced or renamed, the
// temporary is removed and the error propagates (InputError naming `path`
// for file-system failures).
void with_atomic_file(const std::string& path, const std::function<void(const std::string& tmp_path)>& write);

// A file written while a run goes on (a trace), which still appears whole or
// not at all: the bytes go, buffered, to `<path>.tmp.<pid>`, registered for
// the signal handler; commit() flushes, syncs and renames it into place. A
// stream destroyed before commit() (an exception) removes its temporary.
class AtomicStream {
 public:
  explicit AtomicStream(std::string path);  // creates the temporary (InputError naming `path`)
  AtomicStream(const AtomicStream&) = delete;
  AtomicStream& operator=(const AtomicStream&) = delete;
  ~AtomicStream();

  void write(std::string_view data) {
    buffer_.append(data);
    bytes_ += data.size();
    if (buffer_.size() >= kFlushBytes) flush();
  }
  uint64_t bytes() const { return bytes_; }  // written so far
  const std::string& path() const { return path_; }
  void commit();  // add `path()` to the FileSet first, so that a later error removes it

 private:
  static constexpr size_t kFlushBytes = size_t(1) << 20;
  void flush();
  std::string path_, tmp_;
  int fd_ = -1, slot_ = -1;
  std::string buffer_;
  uint64_t bytes_ = 0;
  bool committed_ = false;
};

// Several files that appear together or not at all. Each is add()ed, then
// written atomically by its own writer (added first, so that an interrupt
// right after its rename still removes it); if the set is destroyed before
// commit() (an exception), or the process is interrupted, the files added so
// far are removed again.
class FileSet {
 public:
  FileSet() = default;
  FileSet(const FileSet&) = delete;
  FileSet& operator=(const FileSet&) = delete;
  ~FileSet();

  void add(const std::string& path);  // a file about to be written (or just written)
  void commit();                      // keep them all
  const std::vector<std::string>& paths() const { return paths_; }

 private:
  std::vector<std::string> paths_;
  std::vector<int> slots_;  // cleanup-registry slots of paths_
  bool committed_ = false;
};

// A directory a run created, removed by the signal handler if it is empty
// then (after the registered files). Returns the slot to release.
int register_directory_cleanup(const std::string& dir);
void release_directory_cleanup(int slot);

// Installs handlers of SIGHUP, SIGINT, SIGQUIT, SIGPIPE and SIGTERM that
// unlink every registered file, remove the registered directories left empty
// and exit with 128 + signal (129, 130, 131, 141, 143); SIGHUP ignored at
// startup (nohup) stays ignored. Ignores SIGXFSZ, so a write past
// the file-size limit fails with EFBIG like any other write error. Call
// once, early in main, on the main thread (the one writing the outputs).
void install_cleanup_signal_handlers();

}  // namespace vpsim
