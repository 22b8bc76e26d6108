// The volume as the hardware sees it: unsigned integer voxels of 8, 12 or 16
// bits, x fastest, with anisotropic spacing. Every reader and generator
// produces this type; nothing downstream knows where the data came from.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace vpsim {

struct Volume {
  std::array<int, 3> dims{0, 0, 0};           // voxels along x, y, z
  std::array<double, 3> spacing{1.0, 1.0, 1.0};  // physical size of a voxel (mm)
  int bits = 8;                                // 8, 12 or 16
  std::vector<uint16_t> voxels;                // dims[0]*dims[1]*dims[2], x fastest

  // Provenance, for `vpsim info` and the resolved scene.
  std::string source;                // path or builtin spec as given
  std::string source_type;           // "uint8", "int16", "float32", ... or "builtin"
  std::array<double, 2> source_range{0.0, 0.0};  // min, max of the source values
  std::array<double, 2> window{0.0, 0.0};        // source values mapped to 0 and max_value()

  uint32_t max_value() const { return (1u << bits) - 1u; }
  size_t voxel_count() const {
    return size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);
  }
  size_t index(int x, int y, int z) const {
    return (size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]) + size_t(x);
  }
  uint16_t at(int x, int y, int z) const { return voxels[index(x, y, z)]; }
};

// Explicit layout for headerless raw files whose name does not carry it.
struct RawLayout {
  std::array<int, 3> dims{0, 0, 0};
  std::string type = "uint8";          // uint8 int8 uint16 int16 uint32 int32 float32 float64
  bool big_endian = false;
  uint64_t header_bytes = 0;           // bytes to skip at the start of the file
};

struct VolumeLoadOptions {
  int bits = 0;                                  // 8, 12, 16; 0 = auto (see docs/volumes.md)
  std::optional<std::array<double, 2>> window;   // source values mapped to [0, max]
  std::optional<std::array<double, 3>> spacing;  // overrides the file's spacing
  std::optional<RawLayout> raw;                  // for headerless files
  uint64_t max_bytes = uint64_t(256) << 20;      // memory limit for the voxel array (docs/volumes.md)
};

// Loads a volume from a spec: a file path (.nii, .nii.gz, .nrrd, .nhdr, .raw),
// optionally followed by "?key=value&..." (raw layout: dims=WxHxD, type=,
// endian=little|big, offset=, spacing=sx,sy,sz; any file: bits=, window=lo,hi),
// or "builtin:NAME?key=value&..." (see builtin.h). Throws InputError naming the
// spec and the problem on any bad input; never returns a partial volume.
Volume load_volume(const std::string& spec, const VolumeLoadOptions& options = {});

// The conversion rule from source values to voxels, shared by every reader:
//   v = round(clamp((x - lo) / (hi - lo), 0, 1) * max_value)
// with round = nearest, halves away from zero. Exposed for tests and docs.
uint16_t convert_to_voxel(double x, double lo, double hi, uint32_t max_value);

}  // namespace vpsim
