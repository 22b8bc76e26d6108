// The --out directory of a run, held for the length of the run. Created if
// missing and locked exclusively (flock on the directory itself, so no lock
// file is ever left in it): a second vpsim run into the same directory fails
// at once instead of mixing its files with this run's. The directories it
// created are removed again if the run leaves them empty, after an error and
// after a signal alike (they are registered with the signal handler).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace vpsim {

class OutputDir {
 public:
  // InputError if `dir` exists and is not a directory, cannot be created, or
  // another run holds it. Where the file system cannot lock a directory (NFS)
  // the run goes on unlocked, with a note saying so on `notes`.
  OutputDir(const std::string& dir, std::ostream& notes);
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  ~OutputDir();  // removes the directories it created if still empty (unless kept); unlocks

  void keep();  // the run wrote its files: leave the directories

 private:
  void remove_created();
  std::vector<std::string> created_;  // outermost first
  std::vector<int> slots_;            // their cleanup-registry slots
  int fd_ = -1;
  bool kept_ = false;
};

}  // namespace vpsim
