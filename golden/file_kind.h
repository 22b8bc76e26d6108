// What a path names when it is not a regular file. Opening a FIFO blocks
// until a writer appears, a terminal or device may never end, and a
// directory cannot be read: every file vpsim reads (volume, scene, table,
// hardware config) is refused with an InputError naming the path and what
// it is, before it is opened (docs/reliability.md "Bad inputs tried").
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

namespace vpsim {

// "" for a regular file (or a link to one) and for a path that does not
// exist or cannot be examined (the caller's open reports those); else what
// it is: "a directory", "a FIFO (named pipe)", "a character device", ...
inline std::string special_file_kind(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st) || fs::is_regular_file(st)) return "";
  if (fs::is_directory(st)) return "a directory";
  if (fs::is_fifo(st)) return "a FIFO (named pipe)";
  if (fs::is_character_file(st)) return "a character device";
  if (fs::is_block_file(st)) return "a block device";
  if (fs::is_socket(st)) return "a socket";
  return "a special file";
}

}  // namespace vpsim
