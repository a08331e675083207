// orientkit — continuous channel values of one orientation (internal header; see bake.hpp).
#pragma once

#include "orientkit/bake.hpp"

namespace orientkit::detail {

/// Writes q in representation r. With a reference row (the previous sample's values) the result
/// is the equivalent row nearest it: quaternion sign toward it; axis–angle axis not flipped
/// against it and the angle unwrapped toward it; angles of either decomposition of the middle
/// angle and any whole turns of each angle, nearest it (ties next to gimbal lock go to
/// `tie_ref`). Without a reference, the canonical row.
void write_values(const Quat<double>& q, Representation r, AxisOrder o, const double* ref,
                  double* out, const double* tie_ref = nullptr);

/// The row equal to `row` (same orientation, found without a round trip through a quaternion)
/// nearest `ref`, by the rules of write_values: `row` itself, exactly, when it is the nearest.
void nearest_equivalent(const double* row, Representation r, AxisOrder o, const double* ref,
                        double* out);

}  // namespace orientkit::detail
