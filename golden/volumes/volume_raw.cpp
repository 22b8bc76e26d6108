// Headerless raw volumes: x fastest, layout from the Open SciVis file name
// (name_WxHxD_type.raw) or given explicitly (dims=, type=, endian=, offset=).
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <filesystem>

#include "golden/input/input_file.h"
#include "golden/input/memory_error.h"
#include "golden/volumes/volume_readers.h"

namespace vpsim::detail {

std::optional<RawLayout> raw_layout_from_name(const std::string& path) {
  std::string name = std::filesystem::path(path).filename().string();
  std::string ext = name.size() > 4 ? name.substr(name.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".raw") return std::nullopt;
  name.resize(name.size() - 4);
  // The last two '_'-separated fields are the dims and the type.
  size_t type_sep = name.rfind('_');
  if (type_sep == std::string::npos || type_sep == 0) return std::nullopt;
  size_t dims_sep = name.rfind('_', type_sep - 1);
  if (dims_sep == std::string::npos) return std::nullopt;
  std::string type = name.substr(type_sep + 1);
  auto dims = try_parse_dims(std::string_view(name).substr(dims_sep + 1, type_sep - dims_sep - 1));
  if (!type_from_name(type) || !dims) return std::nullopt;
  RawLayout layout;
  for (int i = 0; i < 3; ++i) {
    if ((*dims)[i] < INT32_MIN || (*dims)[i] > INT32_MAX) return std::nullopt;
    layout.dims[i] = int((*dims)[i]);  // zero or negative is reported by check_dims
  }
  layout.type = type;
  return layout;
}

namespace {

// Raw data is stored in the file's byte order; make it the host's.
void to_host_order(std::vector<unsigned char>& bytes, size_t elem, bool big_endian) {
  bool host_big = std::endian::native == std::endian::big;
  if (elem == 1 || big_endian == host_big) return;
  for (size_t i = 0; i + elem <= bytes.size(); i += elem) std::reverse(&bytes[i], &bytes[i] + elem);
}

}  // namespace

Volume read_raw(const std::string& spec, const std::string& path, const VolumeLoadOptions& options) {
  const RawLayout& raw = *options.raw;
  if (raw.dims == std::array<int, 3>{0, 0, 0})
    fail_volume(spec, "headerless raw file needs dims=WxHxD (and type=, default uint8)");
  std::optional<SampleType> type = type_from_name(raw.type);
  if (!type) fail_volume(spec, "raw type '" + raw.type + "' is not one of uint8 int8 uint16 int16 uint32 int32 float32 float64");
  std::array<int, 3> dims =
      check_dims(spec, {raw.dims[0], raw.dims[1], raw.dims[2]}, options.max_bytes, unsigned(type_size(*type)));

  // Exact size: a mismatch almost always means wrong dims, type or offset.
  uint64_t count = uint64_t(dims[0]) * uint64_t(dims[1]) * uint64_t(dims[2]);  // bounded by check_dims
  std::optional<uint64_t> data_bytes = checked_mul(count, type_size(*type));
  // The file as checked (load_volume checked it by name; this is the open that is read).
  InputFile file(path, spec, UINT64_MAX, "volume files");
  const uint64_t actual = file.size();
  if (!data_bytes || *data_bytes > UINT64_MAX - raw.header_bytes || raw.header_bytes + *data_bytes != actual) {
    std::string expected = data_bytes && *data_bytes <= UINT64_MAX - raw.header_bytes
                               ? std::to_string(raw.header_bytes + *data_bytes)
                               : std::string("more than 2^64");
    fail_volume(spec, "file size does not match the layout: expected " + expected + " bytes (offset " +
                          std::to_string(raw.header_bytes) + " + " + std::to_string(dims[0]) + "x" +
                          std::to_string(dims[1]) + "x" + std::to_string(dims[2]) + " " + raw.type +
                          "), file has " + std::to_string(actual) + " bytes");
  }

  std::vector<unsigned char> bytes = allocating("the " + std::to_string(*data_bytes) + "-byte raw data", *data_bytes,
                                                [&] { return std::vector<unsigned char>(*data_bytes); });
  uint64_t got = 0;
  while (got < *data_bytes) {
    const ssize_t n = ::pread(file.fd(), bytes.data() + got, size_t(*data_bytes - got), off_t(raw.header_bytes + got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += uint64_t(n);
  }
  if (got != *data_bytes)
    fail_volume(spec, "read only " + std::to_string(got) + " of " + std::to_string(*data_bytes) + " data bytes");
  to_host_order(bytes, type_size(*type), raw.big_endian);

  Samples samples{*type, bytes.data()};
  return make_volume(spec, dims, samples, FileSpacing{}, options);
}

}  // namespace vpsim::detail
