// orientkit — quaternion keys whose per-channel cubic Bezier curves play slerp.
//
// Blender interpolates each quaternion channel [w, x, y, z] on its own and normalizes the result.
// Between two keys q0, q1 (sign-aligned, q0·q1 >= 0; u0, u1 the unit keys, cos θ = u0·u1, so θ
// is half the rotation angle between them, θ in [0, π/2]) give each key's outer handle the time
// offset ±Δ/3 of the segment (Δ its length) and the value offset m/3 with the slerp end slopes
//
//   d0 = λ(θ) θ/sin θ · (u1 − cos θ · u0)      (slerp's derivative at t = 0, t in [0, 1])
//   d1 = λ(θ) θ/sin θ · (cos θ · u1 − u0)      (at t = 1; both → u1 − u0 as θ → 0)
//
// (for unit keys m0 = d0 and m1 = d1). Each channel is then the cubic Hermite curve through the
// keys with these slopes; the slopes and keys lie in span(u0, u1), so the normalized 4-vector
// stays exactly on slerp's great circle and only its speed along the circle deviates. λ(θ), a
// handle length 1.00007 at 45° between the keys, 1.0009 at 90° and 1.0125 at 179°, is tuned to
// the arc so that the rotation angle to slerp at the same time is at most 0.00013° for 45°
// between the keys, 0.0028° at 90° and 0.075° at 179° (with slerp's own lengths, λ = 1: 0.0003°,
// 0.010° and 0.30°, issue 21's figures). slerp_keys_test checks these.
//
// Keys of any non-zero length keep their values: q_i = s_i u_i (s_i = |q_i|), and the curve
// models s(t) · slerp(t) with s linear from s0 to s1, whose end slopes are
// m0 = (s1 − s0) u0 + s0 d0 and m1 = (s1 − s0) u1 + s1 d1; it is on the great circle as well.
//
// The error of a segment is measured in the plane of u0, u1 (exact there): the angle φ(t) of the
// Hermite curve from u0 against slerp's t θ, the rotation error being 2 |φ(t) − t θ|; its
// maximum over t in [0, 1] is found by 32 samples and a parabolic (Brent) refinement around each
// sampled bump within 10 % of the largest (the error is a smooth function with at most four
// bumps). Blender's float32 storage of keys and
// handles adds about 1e-5° to what Blender plays, outside this figure.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "orientkit/names.hpp"

namespace orientkit {

struct SlerpKeysOptions {
  /// Radians, >= 0. Above 0: a slerp segment whose error exceeds it is cut into the fewest
  /// equal-time pieces whose errors stay within it, by inserted keys. 0: no key is inserted.
  double tolerance = 0.0;
  /// Inserted keys are at least this far apart in time (>= 0); a segment shorter than twice it
  /// gets no inserted key (Blender merges keys closer than 0.01 frame).
  double min_spacing = 0.0;
};

struct SlerpKeysResult {
  std::vector<double> times;          // N key times: the K keys and the inserted ones, sorted
  std::vector<double> values;         // N × 4: the keys' values, sign-aligned
  std::vector<std::int64_t> source;   // N: the input key index, or -1 for an inserted key
  std::vector<uint8_t> slerp;         // N: the segment from key i plays slerp (last: false)
  std::vector<double> handle_left;    // N × 4 × 2: (time, value) per channel
  std::vector<double> handle_right;   // N × 4 × 2
  std::vector<uint8_t> free_left;     // N: handle_left holds a FREE handle to write
  std::vector<uint8_t> free_right;    // N: handle_right holds a FREE handle to write
  std::vector<uint8_t> flipped;       // K: the input key's values were negated
  std::vector<double> segment_error;  // K − 1: radians, the largest error over each input
                                      // segment's pieces (0 where it is not slerp)
};

/// Rotation angle (radians) of the largest deviation from slerp of the curve through the keys
/// q0, q1 (finite, non-zero, any sign: q1 is taken on q0's side) with the slopes above, over
/// t in [0, 1].
double slerp_segment_error(const double* q0, const double* q1);

/// The slerp keys of k quaternion keys at strictly increasing times.
///
/// slerp (k flags, or null: all): the segment from key i to key i+1 gets the slerp handles
/// (a Bezier segment; the last flag is unused). keep_sign (k flags, or null: none): the segment
/// from key i keeps the relative sign of its two keys (a segment played as keyed, e.g. linear:
/// negating one end only would change its path). Every other segment has its end key made to
/// point into its start key's hemisphere (values negated where the dot is negative), in key order.
///
/// Where free_left / free_right is set, the handle belongs to a slerp segment; the first key's
/// left and the last key's right handle of a slerp segment at the ends mirror the key's other
/// handle (held by constant extrapolation, continued by linear extrapolation). Elsewhere the
/// handle arrays hold the key itself and are meant to stay as the caller has them.
///
/// Inserted keys (source −1) are on slerp at equal fractions of their segment, their times and
/// values rounded to float32 (the caller's storage) before their handles are computed, so that
/// the stored keys give the same handles again. Throws InputError (argument, first index) for
/// non-finite or zero quaternions, times not finite or not strictly increasing, no key, a
/// negative or NaN tolerance or min_spacing.
SlerpKeysResult slerp_keys(const double* times, const double* quats, std::size_t k,
                           const uint8_t* slerp, const uint8_t* keep_sign,
                           const SlerpKeysOptions& options);

}  // namespace orientkit
