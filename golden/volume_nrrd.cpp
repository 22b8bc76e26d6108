// NRRD (.nrrd, or .nhdr with detached data) through Teem. The header is read
// alone first (skipData) so dims, type and the memory limit are checked
// before Teem allocates anything.
#include <teem/nrrd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <memory>

#include "golden/volume_readers.h"

namespace vpsim::detail {
namespace {

struct NrrdFree {
  void operator()(Nrrd* n) const { nrrdNuke(n); }
};
struct NioFree {
  void operator()(NrrdIoState* n) const { nrrdIoStateNix(n); }
};
using NrrdPtr = std::unique_ptr<Nrrd, NrrdFree>;
using NioPtr = std::unique_ptr<NrrdIoState, NioFree>;

// Teem keeps errors in biff as a stack of lines, outermost first; we keep the
// innermost (the cause) and free the text as biff requires.
std::string biff_cause() {
  char* err = biffGetDone(NRRD);
  std::string text = err ? err : "";
  std::free(err);
  std::string cause;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) cause = text.substr(start, end - start);
    start = end + 1;
  }
  if (cause.rfind("[nrrd] ", 0) == 0) cause.erase(0, 7);
  return cause.empty() ? "unknown Teem error" : cause;
}

std::optional<SampleType> sample_type(int type) {
  switch (type) {
    case nrrdTypeUChar: return SampleType::u8;
    case nrrdTypeChar: return SampleType::i8;
    case nrrdTypeUShort: return SampleType::u16;
    case nrrdTypeShort: return SampleType::i16;
    case nrrdTypeUInt: return SampleType::u32;
    case nrrdTypeInt: return SampleType::i32;
    case nrrdTypeFloat: return SampleType::f32;
    case nrrdTypeDouble: return SampleType::f64;
    default: return std::nullopt;
  }
}

// Returns the dims after checking dimension, type, axis kinds and the limit.
std::array<int, 3> check_header(const std::string& spec, const Nrrd& n, uint64_t max_bytes) {
  if (n.dim != 3)
    fail_volume(spec, "NRRD has dimension " + std::to_string(n.dim) + "; only 3D scalar volumes are supported");
  if (!sample_type(n.type))
    fail_volume(spec, std::string("unsupported NRRD type ") + airEnumStr(nrrdType, n.type) +
                          " (supported: uint8 int8 uint16 int16 uint32 int32 float32 float64)");
  for (unsigned i = 0; i < 3; ++i) {
    int kind = n.axis[i].kind;
    // A colour or vector axis would be misread as a spatial one.
    if (kind != nrrdKindUnknown && !nrrdKindIsDomain(kind))
      fail_volume(spec, "NRRD axis " + std::to_string(i) + " is of kind '" + airEnumStr(nrrdKind, kind) +
                            "', not spatial; only scalar volumes are supported");
  }
  std::array<int64_t, 3> dims{};
  for (int i = 0; i < 3; ++i) dims[i] = int64_t(std::min<size_t>(n.axis[i].size, size_t(INT64_MAX)));
  return check_dims(spec, dims, max_bytes);
}

FileSpacing spacing_of(const Nrrd& n) {
  FileSpacing out;
  for (unsigned i = 0; i < 3; ++i) {
    double sp = 0.0, dir[NRRD_SPACE_DIM_MAX];
    int status = nrrdSpacingCalculate(&n, i, &sp, dir);
    // Scalar "spacings" or the norm of "space directions"; nothing if unset.
    if (status == nrrdSpacingStatusScalarNoSpace || status == nrrdSpacingStatusScalarWithSpace ||
        status == nrrdSpacingStatusDirection)
      out[i] = sp;
  }
  return out;
}

NrrdPtr load(const std::string& spec, const std::string& path, bool header_only) {
  NioPtr nio(nrrdIoStateNew());
  nio->skipData = header_only ? AIR_TRUE : AIR_FALSE;
  NrrdPtr n(nrrdNew());
  if (nrrdLoad(n.get(), path.c_str(), nio.get()) != 0)
    fail_volume(spec, std::string(header_only ? "not a readable NRRD file: " : "NRRD data truncated or unreadable: ") + biff_cause());
  return n;
}

}  // namespace

Volume read_nrrd(const std::string& spec, const std::string& path, const VolumeLoadOptions& options) {
  check_header(spec, *load(spec, path, true), options.max_bytes);
  NrrdPtr n = load(spec, path, false);
  std::array<int, 3> dims = check_header(spec, *n, options.max_bytes);  // the file may have changed
  if (!n->data) fail_volume(spec, "NRRD has no data");
  Samples samples{*sample_type(n->type), n->data};
  return make_volume(spec, dims, samples, spacing_of(*n), options);
}

}  // namespace vpsim::detail
