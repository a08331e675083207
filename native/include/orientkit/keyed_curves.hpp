// orientkit — keyframed animation curves (one value channel each) evaluated at many times, by
// the rules Blender's F-curve evaluation applies to its keys (blenkernel fcurve.cc:
// fcurve_eval_keyframes, BKE_fcurve_correct_bezpart, findzero, berekeny), in the same float32
// arithmetic where it uses float32, so that a sample equals FCurve.evaluate to float32 rounding.
//
// A curve is K >= 1 keys in increasing time order, each a (time, value) point, its left and
// right handles ((time, value) each) and the interpolation of the segment it starts:
//   constant (0)  the key's value up to the next key
//   linear   (1)  a straight line to the next key
//   bezier   (2)  the cubic Bezier from the key through its right handle and the next key's left
//                 handle to the next key, as a function of time: each handle is first shortened
//                 along its direction to the segment's duration if it is longer (so the curve
//                 never runs backwards in time), the cubic in time is solved for its parameter
//                 (the first root in [0, 1]; a segment with none gives 0, as Blender does), and
//                 the value is the value polynomial there.
// Outside the keys a curve holds its first or last key's value (constant extrapolation). A time
// within 0.0001 of a key gives that key's value. Times are taken as float32, as Blender takes its
// frame. The codes are the integers Blender's Keyframe.interpolation uses for these three modes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "orientkit/names.hpp"

namespace orientkit {

/// The keys of C curves back to back: curve c's keys are rows offsets[c]:offsets[c+1] of every
/// array (K rows in all; offsets has C + 1 entries, 0 first, K last).
struct KeyedCurves {
  const float* co = nullptr;               // K × 2: (time, value) of each key
  const float* handle_left = nullptr;      // K × 2
  const float* handle_right = nullptr;     // K × 2
  const int32_t* interpolation = nullptr;  // K: 0 constant, 1 linear, 2 bezier
  std::vector<std::size_t> offsets;        // C + 1
};

/// One curve's value at `time` (keys rows first..last-1 of `curves`, checked by the caller).
float evaluate_keyed_curve(const KeyedCurves& curves, std::size_t first, std::size_t last,
                           double time);

/// Curve c's values at its times, rows time_offsets[c]:time_offsets[c+1] of `times` (C + 1
/// offsets, 0 first), as float64 holding the float32 results. Throws InputError: a curve without
/// keys ("offsets", at the curve), non-finite co or handles, key times that decrease within a
/// curve or an interpolation other than 0, 1, 2 ("co", "handle_left", "handle_right",
/// "interpolation", at the key row), non-finite times ("times", at the row).
std::vector<double> evaluate_keyed_curves(const KeyedCurves& curves, const double* times,
                                          const std::vector<std::size_t>& time_offsets);

/// The sample times of many owners' keyed rotations, refined until the motion the curves play
/// stays near the slerp of consecutive samples, and a bound of how far it departs.
///
/// Owner j's rotation is its C = channel_count(source) curves j·C .. j·C+C-1 of `curves` (its
/// channels in the native layout of `source` and `order`, values.hpp), played as Blender plays
/// them: every channel evaluated (evaluate_keyed_curve), quaternion channels normalised, the
/// axis–angle axis normalised, Euler/fixed angles composed. Its sample times are rows
/// time_offsets[j]:time_offsets[j+1] of `times` (strictly increasing). The reference between two
/// consecutive samples is the shortest slerp of their orientations (fit.hpp's r(t)).
///
/// For every interval that does not start at a `held` sample (a stepped segment, which the fit
/// does not measure), a rigorous bound (to double rounding; Blender's float32 arithmetic outside
/// it, as in fit.hpp) of the largest rotation angle between the played rotation and the slerp
/// over ALL times inside (but within 0.0001 of a key, where Blender gives the key's value: that
/// much motion is outside the bound, as float32 time rounding is in fit.hpp): from each
/// channel's exact value range, first and second time
/// derivative bounds on the piece of its segment (a Bezier segment's from its two cubics in the
/// segment parameter: v' = y_u / x_u, v'' = (y_uu x_u − y_u x_uu) / x_u³), the three least of a
/// zeroth-, first- and second-order bound of the chord between the two quaternions. Where the
/// bound is above `budget` the interval is halved (the new sample the played rotation there),
/// recursively down to `min_interval`. deviation[j] is the largest bound over owner j's
/// intervals after refinement: at most `budget` unless an interval of min_interval could not
/// reach it (the played rotation turns faster than that: a quaternion path through near-zero
/// norm, a Bezier handle of zero duration). An interval that crosses a key of a channel is
/// bounded by π; the times should include every key time in their range.
struct SourceSamples {
  std::vector<double> times;         // refined, strictly increasing per owner
  std::vector<std::size_t> offsets;  // O + 1
  std::vector<double> deviation;     // O: radians, <= π
  // times × C: the channels' values at the times, exactly evaluate_keyed_curves' there
  std::vector<double> values;
};

/// Throws InputError: as evaluate_keyed_curves for the curves; "offsets" when the curves are not
/// C per owner; "times" (at the row) for non-finite or non-increasing times or a zero quaternion
/// played there; "budget" unless > 0; "min_interval" unless > 0 and finite.
SourceSamples refine_source_samples(const KeyedCurves& curves, Representation source,
                                    AxisOrder order, const double* times,
                                    const std::vector<std::size_t>& time_offsets,
                                    const uint8_t* held, double budget, double min_interval,
                                    int threads = 0);

/// convert_rotation (values.hpp) of many owners: owner j's rows are offsets[j]:offsets[j+1] of
/// `values` (O + 1 offsets, as owners::check_offsets returns them), each owner continuous along
/// its own rows only, exactly its one-owner call's; concatenated. Throws owners::owner_error.
/// Both run their owners on owners::thread_count(threads, ...) threads (owners.hpp).
std::vector<double> convert_rotation_owners(const double* values,
                                            const std::vector<std::size_t>& offsets,
                                            Representation from, AxisOrder from_order,
                                            Representation to, AxisOrder to_order, int threads = 0);

}  // namespace orientkit
