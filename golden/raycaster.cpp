// The golden raycaster. Work is split into bands of base-plane rows; each
// band walks every sample plane in compositing order and keeps a ring of
// three rows of samples so that x/y neighbours are computed once. Every
// number comes from an arith.h function with operands in a fixed order, so
// the band split (and the thread count) cannot change a bit.
#include "golden/raycaster.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <optional>

#include "golden/input/errors.h"
#include "golden/input/memory_error.h"
#include "golden/arith/sample_ops.h"

namespace vpsim {
namespace {

using arith::Rgba;
using arith::Vec3f;

// The volume in permuted order (i fastest) with kMargin voxels of edge
// replication on every face: reading it directly is the clamped addressing
// of the contract, without a clamp per read. Every read of the renderer lies
// within the margin (neighbours of neighbours of an inside sample).
constexpr int kMargin = 2;

class PaddedVolume {
 public:
  PaddedVolume(const FrameSetup& f, const Volume& v) {
    const int ni = f.pdims[0], nj = f.pdims[1], nk = f.pdims[2];
    const int64_t wi = ni + 2 * kMargin, wj = nj + 2 * kMargin, wk = nk + 2 * kMargin;
    sj_ = wi;
    st_ = wi * wj;
    origin_ = kMargin * (1 + sj_ + st_);
    const size_t n = size_t(wi * wj * wk);
    allocating("the renderer's padded copy of the volume", n * sizeof(uint16_t), [&] { data_.resize(n); });
    tbb::parallel_for(int64_t(0), wk, [&](int64_t t) {
      const int ct = std::clamp(int(t) - kMargin, 0, nk - 1);
      for (int64_t j = 0; j < wj; ++j) {
        const int cj = std::clamp(int(j) - kMargin, 0, nj - 1);
        for (int64_t i = 0; i < wi; ++i) {
          const int ci = std::clamp(int(i) - kMargin, 0, ni - 1);
          data_[size_t(i + j * sj_ + t * st_)] = v.voxels[size_t(f.voxel_index(ci, cj, ct))];
        }
      }
    });
  }
  uint16_t raw(int i, int j, int t) const { return data_[size_t(origin_ + i + j * sj_ + t * st_)]; }
  float at(int i, int j, int t) const { return float(raw(i, j, t)); }

 private:
  std::vector<uint16_t> data_;
  int64_t sj_ = 0, st_ = 0, origin_ = 0;
};

// Everything the per-sample work needs, fixed for the frame.
class Sampler {
 public:
  Sampler(const FrameSetup& f, const Volume& v) : f_(f), vol_(f, v) {
    if (f.order == ClassifyOrder::Pre) voxel_rgba_ = ops::voxel_colour_table(f, v.max_value());
    needs_gradient_ = ops::needs_gradient(f);
  }

  const FrameSetup& frame() const { return f_; }
  bool needs_gradient() const { return needs_gradient_; }

  // Voxel (i, j, t) of the permuted volume, edge-extended.
  float voxel(int i, int j, int t) const { return vol_.at(i, j, t); }
  float diff_i(int i, int j, int t) const { return arith::central_difference(voxel(i - 1, j, t), voxel(i + 1, j, t)); }
  float diff_j(int i, int j, int t) const { return arith::central_difference(voxel(i, j - 1, t), voxel(i, j + 1, t)); }
  float diff_k(int i, int j, int t) const { return arith::central_difference(voxel(i, j, t - 1), voxel(i, j, t + 1)); }
  Rgba voxel_rgba(int i, int j, int t) const { return voxel_rgba_[vol_.raw(i, j, t)]; }

  // Interpolates a per-voxel quantity at ray (u, v) of plane g: bilinear in
  // slice t (and t+1), then between slices.
  template <typename Fetch>
  auto interpolate(const PlaneGeometry& g, int u, int v, Fetch fetch) const {
    const int i = u + g.shift_i, j = v + g.shift_j;
    auto in_slice = [&](int t) {
      return arith::bilinear(fetch(i, j, t), fetch(i + 1, j, t), fetch(i, j + 1, t), fetch(i + 1, j + 1, t), g.wi,
                             g.wj);
    };
    const auto b0 = in_slice(g.t);
    return g.wk == 0.0f ? b0 : arith::between_slices(b0, in_slice(g.t + 1), g.wk);
  }

  float value(const PlaneGeometry& g, int u, int v) const {
    return ops::sample_value(f_, interpolate(g, u, v, [this](int i, int j, int t) { return voxel(i, j, t); }));
  }

  // Physical gradient at ray (u, v), given the samples of its four neighbours.
  Vec3f gradient(const PlaneGeometry& g, int u, int v, float left, float right, float down, float up) const {
    float gi, gj;
    if (f_.gradient == GradientEstimator::SampleGrid) {
      gi = arith::central_difference(left, right);
      gj = arith::central_difference(down, up);
    } else {
      gi = interpolate(g, u, v, [this](int i, int j, int t) { return diff_i(i, j, t); });
      gj = interpolate(g, u, v, [this](int i, int j, int t) { return diff_j(i, j, t); });
    }
    const float gk = interpolate(g, u, v, [this](int i, int j, int t) { return diff_k(i, j, t); });
    return ops::gradient_value(f_, gi, gj, gk);
  }

  // Classified sample (associated colour).
  Rgba classify(const PlaneGeometry& g, int u, int v, float value, float previous) const {
    switch (f_.order) {
      case ClassifyOrder::Pre:
        return interpolate(g, u, v, [this](int i, int j, int t) { return voxel_rgba(i, j, t); });
      case ClassifyOrder::Preintegrated:
        return ops::classify_preintegrated(f_, previous, value);
      case ClassifyOrder::Post:
        break;
    }
    return ops::classify_post(f_, value);
  }

 private:
  const FrameSetup& f_;
  PaddedVolume vol_;
  std::vector<Rgba> voxel_rgba_;
  bool needs_gradient_ = false;
};

// The intermediate values of a sample step, for the tracer; render_band's
// observer only counts the samples that reach compositing, so the compiler
// drops the other calls.
struct BandObserver {
  uint64_t& composited;
  void reached() { ++composited; }
  void value(float) {}
  void visibility(float) {}
  void classified(const Rgba&) {}
  void gradient(const Vec3f&) {}
  void shaded(const Rgba&) {}
};

// One sample of ray r at (u, v) of plane g, in the order docs/numerics.md
// gives: value, visibility, then compositing (MIP family) or classify,
// gradient, modulate and shade, weight and composite. `value_of` and
// `gradient_of` compute the sample's value and gradient, only when needed;
// `gradient` is s.needs_gradient(), hoisted by the caller.
// The one definition of the per-sample work: render_band and the tracer both
// call it.
template <typename ValueOf, typename GradientOf, typename Observer>
inline SampleFate sample_step(const Sampler& s, const ops::Blend& blend, const PlaneGeometry& g, int u, int v,
                              int64_t pj, bool gradient, ops::RayState& r, ValueOf value_of,
                              GradientOf gradient_of, Observer& observe) {
  const FrameSetup& f = s.frame();
  if (r.done) return SampleFate::RayDone;
  const float value = value_of();
  observe.value(value);
  const float previous = r.previous;
  const bool had_previous = r.has_previous;
  r.previous = value;
  r.has_previous = true;
  const float w = ops::visibility(f, g.pos_i(u), pj, g.pos_k);
  observe.visibility(w);
  if (w == 0.0f) return SampleFate::Invisible;
  observe.reached();
  if (!ops::alpha_mode(f.mode)) {
    ops::accumulate_value(f, r, value);
    return SampleFate::Accumulated;
  }
  if (f.order == ClassifyOrder::Preintegrated && !had_previous) return SampleFate::NoSegment;
  const Rgba c = s.classify(g, u, v, value, previous);
  observe.classified(c);
  if (ops::transparent_black(c)) return SampleFate::Transparent;
  Vec3f grad;
  if (gradient) {
    grad = gradient_of();
    observe.gradient(grad);
  }
  const Rgba shaded = ops::modulate_and_shade(f, c, grad);
  observe.shaded(shaded);
  ops::composite(blend, r, shaded, w);
  return SampleFate::Composited;
}

// Renders base-plane rows [v0, v1) into `out`.
struct BandStats {
  uint64_t samples = 0, composited = 0, rays = 0;
};

BandStats render_band(const Sampler& s, int v0, int v1, Image& out) {
  const FrameSetup& f = s.frame();
  const int width = f.base_width;
  std::vector<ops::RayState> rays(size_t(v1 - v0) * size_t(width));
  std::vector<uint8_t> touched(rays.size(), 0);
  // Three rows of samples (v-1, v, v+1), each with one column of margin.
  std::vector<float> ring(size_t(3) * size_t(width + 2));
  auto ring_row = [&](int v) { return ring.data() + size_t(((v % 3) + 3) % 3) * size_t(width + 2) + 1; };
  BandStats st;
  const bool reverse = f.mode == CompositeMode::BackToFront;
  const ops::Blend blend = ops::blend_of(f);
  const bool gradient = s.needs_gradient();

  for (int n = 0; n < f.planes; ++n) {
    const int p = reverse ? f.planes - 1 - n : n;
    const PlaneGeometry g = plane_geometry(f, p);
    const int vs = std::max(v0, g.v_lo), ve = std::min(v1 - 1, g.v_hi);
    const int us = g.u_lo, ue = g.u_hi;
    if (vs > ve || us > ue) continue;
    VPSIM_CHECK(us >= 0 && ue < width && g.v_lo >= 0 && g.v_hi < f.base_height);
    auto fill = [&](int v) {
      float* row = ring_row(v);
      for (int u = us - 1; u <= ue + 1; ++u) row[u] = s.value(g, u, v);
    };
    const bool ring_needed = gradient && f.gradient == GradientEstimator::SampleGrid;
    if (ring_needed) {
      fill(vs - 1);
      fill(vs);
    }
    for (int v = vs; v <= ve; ++v) {
      if (ring_needed) fill(v + 1);
      const float* row = ring_row(v);
      const float* below = ring_row(v - 1);
      const float* above = ring_row(v + 1);
      const int64_t pj = g.pos_j(v);
      ops::RayState* line = rays.data() + size_t(v - v0) * size_t(width);
      uint8_t* seen = touched.data() + size_t(v - v0) * size_t(width);
      for (int u = us; u <= ue; ++u) {
        seen[u] = 1;
        ++st.samples;
        BandObserver counter{st.composited};
        sample_step(
            s, blend, g, u, v, pj, gradient, line[u], [&] { return ring_needed ? row[u] : s.value(g, u, v); },
            [&] {
              return ring_needed ? s.gradient(g, u, v, row[u - 1], row[u + 1], below[u], above[u])
                                 : s.gradient(g, u, v, 0, 0, 0, 0);
            },
            counter);
      }
    }
  }
  for (int v = v0; v < v1; ++v)
    for (int u = 0; u < width; ++u) {
      const size_t k = size_t(v - v0) * size_t(width) + size_t(u);
      out.at(u, v) = ops::finish_ray(f, rays[k]);
      st.rays += touched[k];
    }
  return st;
}

constexpr int kBandRows = 16;

}  // namespace

GoldenResult render_golden(const FrameSetup& frame, const Volume& volume, int threads) {
  const auto start = std::chrono::steady_clock::now();
  VPSIM_CHECK_EQ(volume.voxels.size(), volume.voxel_count());
  VPSIM_CHECK(frame.pdims[0] == volume.dims[frame.perm[0]] && frame.pdims[2] == volume.dims[frame.perm[2]]);
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  std::optional<Sampler> sampler_storage;
  arena.execute([&] { sampler_storage.emplace(frame, volume); });
  const Sampler& sampler = *sampler_storage;
  GoldenResult result;
  result.base_plane = Image(frame.base_width, frame.base_height);
  const int bands = (frame.base_height + kBandRows - 1) / kBandRows;
  std::vector<BandStats> band_stats(static_cast<size_t>(bands));
  auto run_band = [&](int b) {
    const int v0 = b * kBandRows, v1 = std::min(frame.base_height, v0 + kBandRows);
    band_stats[size_t(b)] = render_band(sampler, v0, v1, result.base_plane);
  };
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& r) {
      for (int b = r.begin(); b != r.end(); ++b) run_band(b);
    }, tbb::simple_partitioner());
  });
  for (const BandStats& s : band_stats) {
    result.stats.samples += s.samples;
    result.stats.composited += s.composited;
    result.stats.rays += s.rays;
  }
  result.stats.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

struct SampleProber::Impl {
  Impl(const FrameSetup& f, const Volume& v) : frame(f), sampler(f, v) {}
  const FrameSetup& frame;
  Sampler sampler;
};

SampleProber::SampleProber(const FrameSetup& frame, const Volume& volume)
    : impl_(std::make_unique<Impl>(frame, volume)) {}
SampleProber::~SampleProber() = default;

namespace {

// A gradient of the permuted frame (+k along t) in object axes.
std::array<double, 3> object_axes(const FrameSetup& f, const Vec3f& g) {
  std::array<double, 3> out{};
  out[size_t(f.perm[0])] = g.x;
  out[size_t(f.perm[1])] = g.y;
  out[size_t(f.perm[2])] = f.flip_k ? -g.z : g.z;
  return out;
}

// The sample-grid gradient from the four neighbouring rays' samples, as
// render_band's ring holds them.
Vec3f neighbour_gradient(const Sampler& s, const PlaneGeometry& g, int u, int v) {
  return s.gradient(g, u, v, s.value(g, u - 1, v), s.value(g, u + 1, v), s.value(g, u, v - 1), s.value(g, u, v + 1));
}

// Records a step's intermediate values into a trace entry.
struct TraceObserver {
  SampleTrace& t;
  const FrameSetup& f;
  void reached() {}
  void value(float x) { t.value = x; }
  void visibility(float w) { t.visibility = w; }
  void classified(const Rgba& c) { t.classified = c; }
  void gradient(const Vec3f& g) {
    t.gradient_used = true;
    t.gradient_object = object_axes(f, g);
  }
  void shaded(const Rgba& c) { t.shaded = c; }
};

}  // namespace

SampleProbe SampleProber::operator()(int u, int v, int plane) const {
  const FrameSetup& frame = impl_->frame;
  const Sampler& s = impl_->sampler;
  VPSIM_CHECK(plane >= 0 && plane < frame.planes);
  const PlaneGeometry g = plane_geometry(frame, plane);
  SampleProbe probe;
  probe.inside = u >= g.u_lo && u <= g.u_hi && v >= g.v_lo && v <= g.v_hi;
  if (!probe.inside) return probe;  // no sample there (and its neighbours are beyond the margin)
  probe.value = s.value(g, u, v);
  probe.gradient_object = object_axes(frame, neighbour_gradient(s, g, u, v));
  return probe;
}

std::vector<SampleTrace> SampleProber::trace_ray(int u, int v) const {
  const FrameSetup& f = impl_->frame;
  const Sampler& s = impl_->sampler;
  VPSIM_CHECK(u >= 0 && u < f.base_width && v >= 0 && v < f.base_height);
  const ops::Blend blend = ops::blend_of(f);
  const bool reverse = f.mode == CompositeMode::BackToFront;
  std::vector<SampleTrace> trace;
  ops::RayState r;
  for (int n = 0; n < f.planes; ++n) {
    const int p = reverse ? f.planes - 1 - n : n;
    const PlaneGeometry g = plane_geometry(f, p);
    if (u < g.u_lo || u > g.u_hi || v < g.v_lo || v > g.v_hi) continue;
    SampleTrace& t = trace.emplace_back();
    t.plane = p;
    t.position = {g.pos_i(u), g.pos_j(v), g.pos_k};
    t.object = f.object_position(t.position[0], t.position[1], t.position[2]);
    TraceObserver observe{t, f};
    t.fate = sample_step(
        s, blend, g, u, v, g.pos_j(v), s.needs_gradient(), r, [&] { return s.value(g, u, v); },
        [&] { return neighbour_gradient(s, g, u, v); }, observe);
    if (!t.gradient_used) t.gradient_object = object_axes(f, neighbour_gradient(s, g, u, v));
    t.after = r;
  }
  return trace;
}

SampleProbe probe_sample(const FrameSetup& frame, const Volume& volume, int u, int v, int plane) {
  return SampleProber(frame, volume)(u, v, plane);
}

}  // namespace vpsim
