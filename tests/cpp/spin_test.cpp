// keep_spins (native/src/bake.cpp, rule in bake.hpp): an animator's spin is kept, a wrap of dense
// samples is baked the shortest way. Turns about Z alone, where both are closed forms: the Z
// angle interpolated linearly between its keyed values (a spin) or between the unwrapped ones
// (the shortest way).
#include <cmath>
#include <vector>

#include "orientkit/bake.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;

constexpr double kDeg = kPi<double> / 180.0;

/// Fixed xyz keys turning about Z by `degrees`.
std::vector<double> z_keys(const std::vector<double>& degrees) {
  std::vector<double> v;
  for (double d : degrees) v.insert(v.end(), {0.0, 0.0, d * kDeg});
  return v;
}

/// Linear interpolation of `z` (radians) at t.
double line(const std::vector<double>& frames, const std::vector<double>& z, double t) {
  std::size_t k = 0;
  while (k + 2 < frames.size() && t >= frames[k + 1]) ++k;
  const double u = (t - frames[k]) / (frames[k + 1] - frames[k]);
  return z[k] + u * (z[k + 1] - z[k]);
}

/// Largest difference between the bake's Z channel and the line through `want_degrees`.
double z_error(const std::vector<double>& frames, const std::vector<double>& keyed_degrees,
               const std::vector<double>& want_degrees, double step, bool wraps = true) {
  BakeOptions opt;
  opt.wraps = wraps;
  opt.representation = Representation::fixed;
  opt.step = step;
  opt.start = frames.front();
  opt.end = frames.back();
  const std::vector<double> keys = z_keys(keyed_degrees);
  const BakeResult r = bake_rotation(frames.data(), keys.data(), frames.size(), nullptr, opt);
  std::vector<double> want;
  for (double d : want_degrees) want.push_back(d * kDeg);
  double worst = 0.0;
  for (std::size_t i = 0; i < r.times.size(); ++i) {
    worst = std::max(worst, std::abs(r.values[3 * i + 2] - line(frames, want, r.times[i])));
    worst = std::max({worst, std::abs(r.values[3 * i]), std::abs(r.values[3 * i + 1])});
  }
  return worst;
}

TEST(KeepSpins, AnimatorSpinsAreKept) {
  EXPECT_LT(z_error({0, 48}, {0, 720}, {0, 720}, 1.0), 1e-9);
  EXPECT_LT(z_error({0, 12, 24, 36}, {0, 360, 720, 1080}, {0, 360, 720, 1080}, 1.0), 1e-9);
  EXPECT_LT(z_error({0, 10, 34, 44}, {0, 0, 720, 720}, {0, 0, 720, 720}, 1.0), 1e-9);
}

/// Keys every `spacing` frames of Z turning 10° a frame, wrapped into [-180°, 180°), and the
/// same angles unwrapped.
void wrapped(double spacing, std::vector<double>& frames, std::vector<double>& keyed,
             std::vector<double>& unwrapped) {
  for (int i = 0; i * spacing <= 100.0; ++i) {
    frames.push_back(i * spacing);
    unwrapped.push_back(10.0 * i * spacing);
    keyed.push_back(std::remainder(unwrapped.back(), 360.0));
  }
}

TEST(KeepSpins, WrapsOfDenseSamplesAreNotSpins) {
  // Every frame, every 2 frames (15 fps in a 30 fps scene), 0.8 frames apart (30 fps capture
  // in a 24 fps scene): the bake is the unwrapped line, at quarter frames.
  for (double spacing : {1.0, 2.0, 0.8}) {
    std::vector<double> frames, keyed, unwrapped;
    wrapped(spacing, frames, keyed, unwrapped);
    EXPECT_LT(z_error(frames, keyed, unwrapped, 0.25), 1e-9) << spacing;
  }
}

TEST(KeepSpins, WithoutWrapsEveryKeyedTurnIsKept) {
  // The same dense samples with wraps off: each jump of nearly a turn is a keyed turn, so the
  // bake is the line through the keyed angles as they are.
  for (double spacing : {1.0, 2.0, 0.8}) {
    std::vector<double> frames, keyed, unwrapped;
    wrapped(spacing, frames, keyed, unwrapped);
    EXPECT_LT(z_error(frames, keyed, keyed, 0.25, false), 1e-9) << spacing;
  }
}

TEST(KeepSpins, AWrapBetweenUnevenKeysSlowerThanHalfATurnAFrameIsASpin) {
  // 0°, 10°, then 350° keyed 12 frames later: 340° in 12 frames between keys 1 and 12 frames
  // apart (uneven) is an animator's turn the long way.
  EXPECT_LT(z_error({0, 1, 13}, {0, 10, 350}, {0, 10, 350}, 1.0), 1e-9);
}

}  // namespace
