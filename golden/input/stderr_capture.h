// Library chatter kept off the terminal. niftilib prints some errors to
// stderr whatever its debug level ("** ERROR: nifti_convert_n1hdr2nim: bad
// datatype"), Teem warns on a successful read ("file not at EOF"), libpng
// (through OpenImageIO) prints "libpng error: ..." before OIIO reports the
// failure itself. vpsim's contract is one line, its own: so around such a
// library call file descriptor 2 is pointed at an anonymous in-memory file,
// and what the library wrote is returned (for an error message that wants
// it) or dropped. While a capture is active anything any thread writes to
// fd 2 is captured; captures in two threads take turns (one lock).
#pragma once

#include <string>

namespace vpsim {

class StderrCapture {
 public:
  StderrCapture();  // starts capturing (if fd 2 cannot be redirected, nothing is captured)
  ~StderrCapture();  // stops, dropping the text
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

  // Stops and returns what was written (at most its first 4 KB), trailing
  // whitespace removed.
  std::string finish();

 private:
  int saved_ = -1, file_ = -1;
  bool locked_ = false;
};

}  // namespace vpsim
