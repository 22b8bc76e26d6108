// The 2D warp from the base plane to the final image: affine, bilinear,
// composited over the background. Shared by the golden and the hardware
// model's host step.
#pragma once

#include "golden/frame/frame.h"
#include "golden/frame/image.h"

namespace vpsim {

// Final image (image_width x image_height, alpha 1): for every pixel centre the
// base plane is sampled bilinearly at base_to_image⁻¹(x, y), texels outside
// the base plane count as transparent, and the result is composited over the
// background: rgb + (1 - a) * background.
Image warp_to_image(const Image& base_plane, const FrameSetup& frame);

}  // namespace vpsim
