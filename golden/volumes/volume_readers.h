// Internal to the volume readers (volume*.cpp, builtin.cpp): the pieces every
// reader shares, so that validation, limits and conversion behave the same
// whatever the format. Not for use outside golden/volume*.cpp and builtin.cpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "golden/volumes/volume.h"

namespace vpsim::detail {

// Every error a reader reports is one line: "<spec>: <problem>".
[[noreturn]] void fail_volume(const std::string& spec, const std::string& problem);

// ---- spec query strings ("key=value&key=value") -------------------------

using Query = std::vector<std::pair<std::string, std::string>>;

// Splits a query; empty items are skipped, a key without '=' or a repeated
// key is an error.
Query parse_query(const std::string& spec, std::string_view text);

// Value parsers: each names the spec and key in its error.
int64_t parse_int(const std::string& spec, const std::string& key, const std::string& value);
double parse_double(const std::string& spec, const std::string& key, const std::string& value);
std::array<int64_t, 3> parse_dims(const std::string& spec, const std::string& value);
std::optional<std::array<int64_t, 3>> try_parse_dims(std::string_view value);
std::array<double, 3> parse_spacing(const std::string& spec, const std::string& value);
std::array<double, 2> parse_window(const std::string& spec, const std::string& value);
int parse_bits(const std::string& spec, const std::string& value);

// Checks user-given settings (from options or the query); bits 0 is auto.
void check_option_bits(const std::string& spec, int bits);
void check_window(const std::string& spec, const std::array<double, 2>& window);
// Spacing: each in [kMinSpacingMm, kMaxSpacingMm].
inline constexpr double kMinSpacingMm = 1e-6, kMaxSpacingMm = 1e6;
void check_spacing(const std::string& spec, const std::array<double, 3>& spacing);

// ---- sizes and limits ----------------------------------------------------

// Validates dims read from a header or a spec (each >= 2 and fits an int)
// and the memory limit with overflow-checked arithmetic, before anything is
// allocated or decompressed. The limit holds what loading keeps at once: the
// 2-byte voxels plus the file's samples (`stored_bytes` per voxel; 0 for a
// built-in signal, computed straight into voxels), so that it bounds the time
// and memory an untrusted file can cost, not only the voxel array. Returns
// the dims as int.
std::array<int, 3> check_dims(const std::string& spec, const std::array<int64_t, 3>& dims,
                              uint64_t max_bytes, unsigned stored_bytes);

// a * b, or nullopt on 64-bit overflow.
std::optional<uint64_t> checked_mul(uint64_t a, uint64_t b);

// ---- source samples and the conversion rule ------------------------------

enum class SampleType { u8, i8, u16, i16, u32, i32, f32, f64 };

const char* type_name(SampleType type);
size_t type_size(SampleType type);
std::optional<SampleType> type_from_name(std::string_view name);

// Samples in host byte order, x fastest, with an optional linear scaling
// (NIfTI scl_slope/scl_inter) applied before the conversion rule.
struct Samples {
  SampleType type = SampleType::u8;
  const void* data = nullptr;
  double slope = 1.0;
  double inter = 0.0;
  bool scaled() const { return slope != 1.0 || inter != 0.0; }
};

// Spacing the file gave, per axis; nullopt where the file says nothing.
using FileSpacing = std::array<std::optional<double>, 3>;

// Builds the Volume from validated dims and samples: rejects non-finite
// values, picks bits and window (docs/volumes.md "Conversion"), converts
// every sample with convert_to_voxel and resolves the spacing.
Volume make_volume(const std::string& spec, const std::array<int, 3>& dims, const Samples& samples,
                   const FileSpacing& file_spacing, const VolumeLoadOptions& options);

// ---- readers -------------------------------------------------------------
// Each gets the spec (for messages), the file path and the options with the
// spec's query keys already applied.

Volume read_nifti(const std::string& spec, const std::string& path, const VolumeLoadOptions& options);
Volume read_nrrd(const std::string& spec, const std::string& path, const VolumeLoadOptions& options);
// options.raw must be set (from the query, the caller or the file name).
Volume read_raw(const std::string& spec, const std::string& path, const VolumeLoadOptions& options);

// The layout carried by an Open SciVis name, "name_WxHxD_type.raw"
// (little-endian, no header); nullopt if the name does not follow it.
std::optional<RawLayout> raw_layout_from_name(const std::string& path);

}  // namespace vpsim::detail
