// Library stderr captured: golden/input/stderr_capture.h.
#include "golden/input/stderr_capture.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <mutex>

namespace vpsim {
namespace {

// fd 2 is one per process: two captures at once in two threads would save
// and restore each other's redirection. Recursive: a capture inside another
// (same thread) saves the outer one's file and restores it, as it should.
std::recursive_mutex& capture_mutex() {
  static std::recursive_mutex m;
  return m;
}

}  // namespace

StderrCapture::StderrCapture() {
  capture_mutex().lock();
  locked_ = true;
  std::fflush(stderr);
  file_ = memfd_create("vpsim-stderr", MFD_CLOEXEC);
  if (file_ < 0) return;
  saved_ = fcntl(2, F_DUPFD_CLOEXEC, 3);
  if (saved_ < 0 || dup2(file_, 2) < 0) {
    if (saved_ >= 0) close(saved_);
    close(file_);
    saved_ = file_ = -1;
  }
}

std::string StderrCapture::finish() {
  if (file_ < 0) {
    if (locked_) capture_mutex().unlock();
    locked_ = false;
    return "";
  }
  std::fflush(stderr);
  dup2(saved_, 2);
  close(saved_);
  std::string text(4096, '\0');
  const ssize_t n = pread(file_, text.data(), text.size(), 0);
  close(file_);
  saved_ = file_ = -1;
  text.resize(n > 0 ? size_t(n) : 0);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ' || text.back() == '\r')) text.pop_back();
  capture_mutex().unlock();
  locked_ = false;
  return text;
}

StderrCapture::~StderrCapture() { finish(); }

}  // namespace vpsim
