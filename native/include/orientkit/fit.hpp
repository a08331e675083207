// orientkit — the fewest Bezier keys that reproduce an orientation curve within a tolerance.
//
// The input is an orientation curve sampled densely (check times, typically 4 per frame; times
// are frames) as channel values in one representation (see bake.hpp: quaternion, axis_angle,
// fixed or euler angles). The reference motion r(t) between two consecutive samples is the
// shortest slerp between their orientations. The output is a set of keys, each channel a cubic
// Bezier between consecutive keys whose handles sit at a third of the segment in time, so the
// channel is the cubic Hermite curve through the key values with the key slopes — what Blender
// evaluates for BEZIER keys with FREE handles placed so.
//
// The promise, at every time: the model is the fitted curves with key times, values and handles
// rounded to float32 as Blender stores them, turned into an orientation as Blender does
// (quaternion channels normalized, Euler angles composed, axis–angle with its axis normalized).
// max_error is a rigorous upper bound (to double rounding) of the largest rotation angle
// between the model and r(t) over ALL t in the sampled range, not only at the check times:
// finite, at most π, and at most the tolerance unless a check interval cannot be fitted even
// at the minimum interval (below). Blender's float32 *arithmetic* while evaluating is outside the
// bound: evaluating the cubics and composing the angles, about 1e-7 rad (~1e-5°) for values of
// a few radians; solving the Bezier for its parameter, a time error of about float32's spacing
// at that frame (6e-5 frames near frame 1000), i.e. that much motion (6e-4° at 10° a frame).
// Stepped segments hold their first key and are not measured.
//
// The bound (fit.cpp, Fitter::piece_bound): each check interval is cut into pieces (halved
// while the bound is above the tolerance, at most 64 pieces). On a piece of duration δ, with
// m(t) the model quaternion and ρ(t) linear between ρ_j = m_j · r_j at its ends, m and ρ r each
// stay within δ²/8 sup|f''| of their chords, so the part of m off the reference is at most
// e_j + δ²/8 (sup|m''| + sup|(ρ r)''|) (e_j that part at the ends) and the angle at most twice
// the arcsine of that over ρ_j. sup|m''| comes from the exact bounds of each channel's cubic
// derivatives on the piece (Euler/fixed: each channel a rotation about a unit axis, the outer
// two axes at the cosine s(a2) to each other, so that next to gimbal lock their speeds cancel
// in |ω|² = a2'² + (a1' + s a3')² + (1 − s²) a3'² instead of adding; quaternion: the channels
// themselves; axis–angle: angle and axis, over the least axis length); the slerp's angular
// speed bounds sup|(ρ r)''|. Stored times shift the curve in time by at most their rounding: a
// further rounding × the model's angular speed (|ω| above, at most Σ|a_c'|; 2|q'|/min|q|;
// |θ'| + 2|axis'|/min|axis|).
//
// Keys are chosen greedily: from each key, the farthest candidate time (integer frames by
// default) whose segment's bound is within the tolerance, found by galloping and bisection;
// where even the next candidate fails, the next check times are used. The search tries each
// segment at the check times only; the segment it ends on is then bounded, and where that bound
// is above the tolerance the search runs again with the bound of every segment it tries, so a
// kept segment's bound is always within the tolerance (where one fits). Required times
// (original keys, range ends) are always keys. Samples marked constant start a stepped segment:
// its end is the next key and nothing is fitted inside it. Key values are the samples'. Each
// segment has slopes of its own at both ends (the handles are FREE: a key's left and right
// handle need not be aligned): the least-squares fit of the segment's cubic to its samples (the
// key values fixed, the two end slopes free, per channel), or where that is above the
// tolerance, or fewer than two samples lie inside, finite differences of the check values,
// one-sided at required keys (the curve may have a corner there) and central elsewhere. The
// slopes are a choice, not part of the promise: the bound is that of the curve written,
// whatever its slopes.
//
// Continuity and refinement: the samples are first made continuous (each row the equivalent of
// itself nearest the row before: quaternion sign; axis–angle axis not flipped, angle unwrapped;
// Euler/fixed angles over both decompositions of the middle angle and all whole turns), so key
// values may be those equivalents (the same orientations). Where a single check step cannot be
// fitted (motion too fast for the check times, Euler curves swinging next to gimbal lock),
// samples are inserted at interval midpoints — the slerp of the interval's ends, written
// continuous with the sample before — recursively down to a minimum interval of 1/16384 frame
// (times exact in float32 below frame 1024); the fit then runs again and may key the inserted
// times. Segments between consecutive required samples are fitted and refined each on its own:
// the keys, slopes and bound of one depend on its own samples only (the slopes' time unit is a
// power of two, which scales exactly), not on the samples before or after it, except where the
// budget of inserted samples (kMaxInsertedPerSample per input sample over the whole curve) runs
// out, which only a tolerance float32 cannot hold reaches. Where even that does not fit, the bound
// of that step is reported as it is: above the tolerance only where the path passes (all but)
// exactly through gimbal lock, where every Euler curve must jump, or where float32 cannot store
// values or times finely enough.
#pragma once

#include <cstdint>
#include <vector>

#include "orientkit/bake.hpp"

namespace orientkit {

struct FitOptions {
  Representation representation = Representation::quaternion;
  AxisOrder order{{0, 1, 2}};
  double tolerance = 0.0;  // radians, > 0
  /// Keys (other than required ones) are at least this far apart, and inserted samples split a
  /// check interval only into pieces at least this long (time units, >= 0; Blender merges keys
  /// closer than 0.01 frame when it updates an F-curve).
  double min_spacing = 0.0;
};

struct FitResult {
  std::vector<double> times;         // N key times
  std::vector<double> values;        // N × C
  std::vector<double> handle_left;   // N × C × 2: (time, value)
  std::vector<double> handle_right;  // N × C × 2
  std::vector<uint8_t> constant;     // N: the key starts a stepped segment
  double max_error = 0.0;            // radians: bound of the angle to r(t) at every time, <= π
};

/// Fits keys to m check samples (times strictly increasing; values m × channel_count).
/// required/constant/candidate: m flags each, or null (required: first and last; constant:
/// none; candidate: integer times). Throws InputError, also for times and values beyond
/// float32's range (|x| > 3.4e38: Blender cannot store them), naming the argument and the first
/// index.
FitResult fit_keys(const double* times, const double* values, std::size_t m,
                   const uint8_t* required, const uint8_t* constant, const uint8_t* candidate,
                   const FitOptions& options);

}  // namespace orientkit
