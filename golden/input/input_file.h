// The one way vpsim opens a file a user names (volumes, scenes, hardware
// configs, fps set files, classification tables, images to compare): a
// regular file only, checked before it is opened and again on the open file
// descriptor (so what is read is what was checked), opened without blocking,
// and no bigger than a limit given by the caller, known before anything is
// read. A FIFO, a device, a socket or a directory is a one-line InputError
// and never blocks a run; so is a missing file, a symbolic-link loop, a
// permission problem or a file over its limit, each named as such
// (docs/reliability.md "Input files").
#pragma once

#include <cstdint>
#include <string>

namespace vpsim {

// Text inputs (scenes, hardware configs, set files, table files) are at most
// 16 MiB: a table of 4096 rows is about 160 KB, a scene a few KB.
inline constexpr uint64_t kMaxTextFileBytes = uint64_t(16) << 20;

// An open, checked input file (read-only, close-on-exec).
class InputFile {
 public:
  // Opens `path`; throws InputError "<label>: <problem>" (label quoted with
  // quote_input) if it cannot be read as above. `what` names the kind of
  // file in the size error ("scene files", "volume files").
  InputFile(const std::string& path, const std::string& label, uint64_t max_bytes, const std::string& what);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  uint64_t size() const { return size_; }
  int fd() const { return fd_; }
  // The whole file, at most the limit (a file that grows while it is read is
  // an error, not a longer read).
  std::string read_all();

 private:
  int fd_ = -1;
  uint64_t size_ = 0, max_bytes_ = 0;
  std::string label_;
};

// The whole text of an input file, checked as above.
std::string read_input_file(const std::string& path, const std::string& label, uint64_t max_bytes,
                            const std::string& what);

// For a file a library then opens by name (niftilib, Teem, OpenImageIO): the
// same checks, then closed. Between this check and the library's open a
// path another process replaces is opened as it then is.
void check_input_file(const std::string& path, const std::string& label, uint64_t max_bytes, const std::string& what);

}  // namespace vpsim
