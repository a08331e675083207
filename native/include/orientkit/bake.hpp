// orientkit — baking interpolated orientations into rotation channel values.
//
// A bake takes keys of one owner in one rotation representation, interpolates orientations
// between them with the chosen method, samples every `step` from `start` to `end` (plus every key
// time) and returns the samples in the same representation, with continuous values:
//   quaternion  [w, x, y, z]; signs continuous, the first sample on the first key's side
//   axis_angle  [angle, x, y, z] (unit axis); the axis never flips, the angle is unwrapped;
//               a zero axis is the identity rotation
//   fixed/euler three angles in `order` (see angles.hpp); each sample takes, of the equivalent
//               angle triples, the one nearest the previous sample, so nothing jumps by 2π
// At key times the keyed values are moved to the equivalent row nearest the previous sample by
// the same rules (whole turns, the other Euler branch, a flipped axis), so a wrapped key (-179°
// after 179°) or a key on the other Euler branch does not make the curve jump; the keyed values
// are returned exactly where they are that row (the first key, a keyed spin's end: a keyed 720°
// stays 720°). Direct interpolation of the owner's own angles (method euler) returns the keyed
// values as they are.
//
// Stepped segments (blocking keys) hold their first key up to the next key; the bake marks that
// key `constant` and writes no samples inside the segment.
//
// Spins (keep_spins): when angle or axis–angle keys describe more than a half turn between two
// keys, the segment turns about the slerp axis by the keyed amount instead of the shortest way,
// unless the segment is a wrap of dense samples. The keyed amount is the rotation vector
// w = Σ_j Δa_j n_j of the channel changes, each about its own axis n_j in the body frame at the
// first key (exact when a single channel changes, e.g. Z keyed 0° then 720°); the segment rotates
// by the angle φ ≡ θ (mod 2π) about the slerp axis n (θ = shortest angle) that brings φ n closest
// to w. Such segments move at constant angular speed whatever the method.
//
// Spin or wrap (times in frames; |w| > π the segment's keyed turn, d its duration): a segment is
// a wrap, baked the shortest way, when
//   - it turns more than half a turn per frame (|w| > π d): playback at whole frames cannot show
//     such a turn, and for samples a frame or less apart this is exactly the rule of Maya's and
//     Blender's Euler filters (every jump of more than 180° is a wrap); or
//   - its neighbours are evenly spaced with it (durations within a factor 1.5), at least one of
//     them moves, and each turns less than half of |w|: dense samples of a motion (every 2 frames,
//     0.8 frames apart) whose one segment jumps by a turn while its neighbours move a little.
// Otherwise it is an animator's spin: a single segment (0° to 720° over 48 frames), evenly spaced
// spins (0°, 360°, 720°, 1080° every 12 frames), a spin between holds. Stepped segments count as
// holds (no turn). With `wraps` off no segment is a wrap: every keyed turn of more than half a
// turn is a spin, for keys whose angles must stay as keyed (the shortest way arrives at them
// whole turns away).

#pragma once

#include <cstdint>
#include <vector>

#include "orientkit/names.hpp"
#include "orientkit/values.hpp"

namespace orientkit {

/// Limits of a bake (InputError beyond them). Sample count: (end - start) / step must stay below
/// this (10^7 samples per call: a 1 048 574-frame Blender range at 4 checks per frame is 4.2e6).
constexpr std::size_t kMaxBakeSamples = 10'000'000;
/// Angle values (fixed/euler angles, the axis-angle angle) of the keys, in radians: beyond 1e9 a
/// double keeps fewer than 8 digits of the angle within a turn (its spacing is 1.2e-7 rad), too
/// few to unwrap the samples by whole turns next to it.
constexpr double kMaxBakeAngle = 1e9;

struct BakeOptions {
  Representation representation = Representation::quaternion;
  AxisOrder order{{0, 1, 2}};
  BakeMethod method = BakeMethod::slerp;
  double step = 1.0;
  double start = 0.0, end = 0.0;
  bool keep_spins = true;
  bool wraps = true;  // keep_spins: a segment may be a wrap (see above)
};

struct BakeResult {
  std::vector<double> times;      // S sample times, increasing
  std::vector<double> values;     // S × channels
  std::vector<uint8_t> constant;  // S: 1 where the sample starts a stepped segment
};

/// The sample times of a bake: the step grid over [start, end], the end, and every key time in
/// the range, without the times strictly inside stepped segments; increasing, within
/// [start, end]. Throws InputError (also for more than kMaxBakeSamples samples).
std::vector<double> bake_sample_times(const double* key_times, std::size_t n_keys,
                                      const uint8_t* stepped, const BakeOptions& options);

/// Bakes `n_keys` keys (times strictly increasing, values n_keys × channel_count). `stepped`
/// (n_keys - 1 flags, or null) marks segments that hold their first key. `curve_values`, if not
/// null, are the original channel curves at the bake_sample_times (S × channel_count, same
/// layout as the keys): timing 'keys', where each segment's progress follows them (see
/// keyed_progress in bake.cpp; finite, and clamped to a thousand key changes either way).
/// Throws InputError (also for angle keys beyond kMaxBakeAngle).
BakeResult bake_rotation(const double* key_times, const double* key_values, std::size_t n_keys,
                         const uint8_t* stepped, const BakeOptions& options,
                         const double* curve_values = nullptr);

/// bake_rotation into rows the caller holds: `times` must be the n_times bake_sample_times of
/// these keys and options (they are not checked again); values (n_times × channel_count) and
/// constant (n_times) receive the result's rows, the same numbers bake_rotation returns. Throws
/// InputError as bake_rotation does for the keys and curve_values; the rows are then undefined.
void bake_rotation_into(const double* key_times, const double* key_values, std::size_t n_keys,
                        const uint8_t* stepped, const BakeOptions& options,
                        const double* curve_values, const double* times, std::size_t n_times,
                        double* values, uint8_t* constant);

}  // namespace orientkit
