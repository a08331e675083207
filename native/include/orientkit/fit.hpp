// orientkit — the fewest Bezier keys that reproduce an orientation curve within a tolerance.
//
// The input is an orientation curve sampled densely (check times, typically 4 per frame) as
// continuous channel values in one representation (see bake.hpp: quaternion, axis_angle,
// fixed or euler angles). The output is a subset of those times as keys, each channel a cubic
// Bezier between consecutive keys whose handles sit at a third of the segment in time, so the
// channel is the cubic Hermite curve through the key values with the key slopes — exactly what
// Blender evaluates for BEZIER keys with FREE handles placed so. Between keys the curves are
// turned back into an orientation the way Blender does (quaternion channels normalized, Euler
// angles composed, axis–angle with its axis normalized) and compared with the input
// orientation at every check time: the largest rotation angle between them is at most the
// tolerance.
//
// Keys are chosen greedily: from each key, the farthest candidate time (integer frames by
// default) whose segment stays within the tolerance, found by bisection; where even the next
// candidate fails, the next check time is used. Required times (original keys, range ends) are
// always keys. Samples marked constant start a stepped segment: its end is the next key and
// nothing is fitted inside it. Slopes are finite differences of the check values, one-sided
// at required keys (the curve may have a corner there, so left and right slopes differ) and
// central elsewhere.
#pragma once

#include <cstdint>
#include <vector>

#include "orientkit/bake.hpp"

namespace orientkit {

struct FitOptions {
  Representation representation = Representation::quaternion;
  AxisOrder order{{0, 1, 2}};
  double tolerance = 0.0;  // radians, > 0
};

struct FitResult {
  std::vector<double> times;         // N key times
  std::vector<double> values;        // N × C
  std::vector<double> handle_left;   // N × C × 2: (time, value)
  std::vector<double> handle_right;  // N × C × 2
  std::vector<uint8_t> constant;     // N: the key starts a stepped segment
  double max_error = 0.0;            // radians, largest over the check times
};

/// Fits keys to m check samples (times strictly increasing; values m × channel_count,
/// continuous). required/constant/candidate: m flags each, or null (required: first and last;
/// constant: none; candidate: integer times). Throws InputError.
FitResult fit_keys(const double* times, const double* values, std::size_t m,
                   const uint8_t* required, const uint8_t* constant, const uint8_t* candidate,
                   const FitOptions& options);

}  // namespace orientkit
