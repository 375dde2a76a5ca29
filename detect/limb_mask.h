// SPDX-License-Identifier: MIT
// Where the Earth's limb crosses a staring camera's field.
//
// A camera far from the target (a 60 deg separation at GEO) can have the
// limb in its field. The background steps there by the whole Earth
// radiance, and within ~20 px of the step the detector's local background
// (annulus means corrected for curvature measured by boxes of +/-16 px)
// is off by several noise sigmas over wide areas: fragments of that band
// pass the threshold, wander along the limb, and made dozens of tracks on
// one 60 deg seed. The limb is static for a staring camera and its place
// follows from the camera's pose, so the pixels near it are excluded up
// front, as surveillance sensors do (a limb exclusion zone). A target
// crossing the band is lost there for as long as it takes to cross it.
#pragma once

#include <opencv2/core.hpp>

#include "detect/dataset_io.h"

namespace irtrack::detect {

// The pixels within margin_px (Chebyshev distance) of the boundary between
// the pixels whose line of sight hits the WGS84 ellipsoid and those that
// see space: 255 there, 0 elsewhere. Empty when the description has no
// pose, margin_px is 0, or no boundary is in the field (the Earth fills it,
// or is not in it).
cv::Mat1b LimbExclusionMask(const CameraDescription& camera, int margin_px);

}  // namespace irtrack::detect
