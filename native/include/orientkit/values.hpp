// orientkit — rotation channel values: one row per orientation in a representation
//   quaternion  [w, x, y, z]
//   axis_angle  [angle, x, y, z]; a zero axis is the identity rotation
//   fixed/euler three angles in `order` (see angles.hpp)
// converted to and from unit quaternions, continuous along a sequence.
#pragma once

#include <cstddef>
#include <vector>

#include "orientkit/batch.hpp"
#include "orientkit/names.hpp"

namespace orientkit {

/// Number of values per row of a representation: 4, 4, 3, 3.
std::size_t channel_count(Representation r);

/// Unit quaternion of row i of `values` in representation r (a zero axis–angle axis is the
/// identity). Throws InputError naming `argument` and i for non-finite or zero quaternions.
Quat<double> quat_of_values(const double* values, Representation r, AxisOrder o,
                            const char* argument, std::size_t i);

/// Converts n rows from one representation to another, same orientations, values continuous
/// along the sequence (the first row with no reference). Throws InputError.
std::vector<double> convert_rotation(const double* values, std::size_t n, Representation from,
                                     AxisOrder from_order, Representation to, AxisOrder to_order);

}  // namespace orientkit
