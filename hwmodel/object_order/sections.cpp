#include "hwmodel/object_order/sections.h"

#include <algorithm>
#include <climits>

#include "golden/input/errors.h"

namespace vpsim::hw {

std::vector<Section> make_sections(const FrameSetup& frame, int width, int pipelines,
                                   const std::vector<int>& plane_order) {
  VPSIM_CHECK(width >= 0 && pipelines > 0 && !plane_order.empty());
  const int ni = frame.pdims[0];
  const auto groups_for = [&](int columns) { return (columns + pipelines - 1) / pipelines; };
  if (width == 0 || width >= ni) return {Section{-1, groups_for(ni + 2), INT_MIN, INT_MAX}};
  // Columns a-1 .. b for the outputs [a, b), and voxel b+1 for column b's lerp.
  const int groups = groups_for(width + 3);
  std::vector<Section> s;
  for (int a = 0; a < ni; a += width) {
    const bool first = a == 0, last = a + width >= ni;
    s.push_back({a - 1, groups, first ? INT_MIN : a, last ? INT_MAX : a + width});
  }
  // Ray u sits in column u + shift_i: if the shift falls over the planes, rays
  // drift toward lower columns and meet the high sections first.
  const int drift = plane_geometry(frame, plane_order.back()).shift_i - plane_geometry(frame, plane_order.front()).shift_i;
  if (drift < 0) std::reverse(s.begin(), s.end());
  return s;
}

}  // namespace vpsim::hw
