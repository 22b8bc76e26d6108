// Guarded input files: golden/input/input_file.h.
#include "golden/input/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "golden/input/errors.h"
#include "golden/input/quote.h"

namespace vpsim {
namespace {

// "" for a regular file, else what it is.
std::string kind_of(mode_t mode) {
  if (S_ISREG(mode)) return "";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}

// Why a path could not be examined or opened, by errno.
std::string open_problem(int err) {
  switch (err) {
    case ENOENT: return "file not found";
    case ENOTDIR: return "file not found (a part of the path is not a directory)";
    case ELOOP: return "a symbolic link loop (too many levels of symbolic links)";
    case EACCES: return "permission denied";
    case ENAMETOOLONG: return "the file name is too long";
    default: return std::string("cannot open: ") + std::strerror(err);
  }
}

}  // namespace

InputFile::InputFile(const std::string& path, const std::string& label, uint64_t max_bytes, const std::string& what)
    : max_bytes_(max_bytes), label_(quote_input(label)) {
  auto fail = [&](const std::string& problem) { fail_input(label_ + ": " + problem); };
  if (path.empty()) fail("no file name given");
  auto check = [&](const struct stat& st) {
    if (const std::string kind = kind_of(st.st_mode); !kind.empty())
      fail("is " + kind + ", not a regular file (" + what + " are read from regular files only)");
    if (uint64_t(st.st_size) > max_bytes)
      fail("the file is " + std::to_string(uint64_t(st.st_size)) + " bytes, over the limit of " +
           std::to_string(max_bytes) + " bytes for " + what);
  };
  // Before opening: a special file is refused without being opened at all.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) fail(open_problem(errno));
  check(st);
  // O_NONBLOCK: should the path have become a FIFO since, the open returns
  // at once and fstat refuses it.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd_ < 0) fail(open_problem(errno));
  if (::fstat(fd_, &st) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    fail(std::string("cannot examine the open file: ") + std::strerror(err));
  }
  try {
    check(st);
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  size_ = uint64_t(st.st_size);
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::string InputFile::read_all() {
  std::string text;
  text.resize(size_t(size_));
  size_t got = 0;
  while (true) {
    if (got == text.size()) {
      if (text.size() >= max_bytes_ + 1) break;
      text.resize(std::min<uint64_t>(max_bytes_ + 1, text.size() + 4096));  // does it go on past its size?
    }
    const ssize_t n = ::read(fd_, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail_input(label_ + ": read error: " + std::strerror(errno));
    if (n == 0) break;
    got += size_t(n);
  }
  if (got > max_bytes_)
    fail_input(label_ + ": the file grew past the limit of " + std::to_string(max_bytes_) + " bytes while read");
  text.resize(got);
  return text;
}

std::string read_input_file(const std::string& path, const std::string& label, uint64_t max_bytes,
                            const std::string& what) {
  return InputFile(path, label, max_bytes, what).read_all();
}

void check_input_file(const std::string& path, const std::string& label, uint64_t max_bytes, const std::string& what) {
  InputFile(path, label, max_bytes, what);
}

}  // namespace vpsim
