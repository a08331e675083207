// Bake and fit entry points (native/src/bake.cpp, fit.cpp) at the edges of their input range:
// sample-count and angle limits, sample times at extreme steps and ranges, curve progress far
// from the keys, fit handles at any sample spacing.
#include "orientkit/bake.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "orientkit/fit.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::error_of;

constexpr double kMax = std::numeric_limits<double>::max();

BakeOptions range(double start, double end, double step) {
  BakeOptions opt;
  opt.start = start;
  opt.end = end;
  opt.step = step;
  return opt;
}

bool increasing_within(const std::vector<double>& t, double start, double end) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || t[i] < start || t[i] > end) return false;
    if (i > 0 && !(t[i] > t[i - 1])) return false;
  }
  return !t.empty();
}

TEST(BakeSampleTimes, RefusesMoreThanTheSampleLimit) {
  const double keys[] = {0.0, 1.0};
  for (double step : {1e-300, 1e-9, 5e-8}) {
    const auto e = error_of([&] { bake_sample_times(keys, 2, nullptr, range(0.0, 1.0, step)); });
    ASSERT_TRUE(e.has_value()) << step;
    EXPECT_EQ(e->argument(), "step");
    EXPECT_NE(std::string(e->what()).find("must be below 10000000"), std::string::npos);
  }
  // Blender's longest frame range at 4 checks per frame is well inside.
  const double frames[] = {0.0, 1048574.0};
  EXPECT_EQ(bake_sample_times(frames, 2, nullptr, range(0.0, 1048574.0, 0.25)).size(),
            4u * 1048574u + 1u);
}

TEST(BakeSampleTimes, DenormalStepGivesDistinctTimes) {
  const double keys[] = {0.0, 1e-323};
  const auto t = bake_sample_times(keys, 2, nullptr, range(0.0, 1e-323, 1e-323));
  EXPECT_EQ(t, (std::vector<double>{0.0, 1e-323}));
}

TEST(BakeSampleTimes, RangeAcrossTheDoubles) {
  const double keys[] = {0.0, 1.0};
  EXPECT_TRUE(increasing_within(
      bake_sample_times(keys, 2, nullptr, range(-kMax, -1e-300, kMax / 3)), -kMax, -1e-300));
  EXPECT_EQ(bake_sample_times(keys, 1, nullptr, range(-kMax, kMax, kMax / 2)),
            (std::vector<double>{-kMax, -kMax / 2, 0.0, kMax / 2, kMax}));
}

TEST(BakeSampleTimes, NoSampleAfterEnd) {
  const double keys[] = {0.5, 1.0};
  const double end = 0.9999999999999999;
  EXPECT_EQ(bake_sample_times(keys, 2, nullptr, range(-0.5, end, 0.5)),
            (std::vector<double>{-0.5, 0.0, 0.5, end}));
}

TEST(BakeRotation, CurvesFarFromTheKeysGiveUnitSamples) {
  const double times[] = {0.0, 1.0};
  const double keys[] = {1, 0, 0, 0, 0, 1, 0, 0};
  double curves[] = {1, 0, 0, 0, 1e308, -1e308, 0, 0, 0, 1, 0, 0};
  const BakeResult res = bake_rotation(times, keys, 2, nullptr, range(0.0, 1.0, 0.5), curves);
  ASSERT_EQ(res.times.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const Eigen::Map<const Quat<double>> q(&res.values[4 * i]);
    EXPECT_NEAR(q.norm(), 1.0, 1e-12) << i;
  }
  curves[4] = std::numeric_limits<double>::quiet_NaN();
  const auto e =
      error_of([&] { bake_rotation(times, keys, 2, nullptr, range(0, 1, 0.5), curves); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "curve_values");
  EXPECT_EQ(e->index(), 1u);
}

TEST(BakeRotation, RefusesAngleKeysBeyondTheLimit) {
  const double times[] = {0.0, 12.5};
  BakeOptions opt = range(0.0, 12.5, 1.0);
  opt.representation = Representation::fixed;
  const double spin_overflow[] = {0, 0, 0, 1.7e308, 0, 0};
  const double no_digits[] = {1e32, 1e32, 1e32, 1e32, 1e-304, 0};
  for (const double* keys : {spin_overflow, no_digits}) {
    const auto e = error_of([&] { bake_rotation(times, keys, 2, nullptr, opt); });
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->argument(), "key_values");
    EXPECT_EQ(e->index(), keys == spin_overflow ? 1u : 0u);
  }
  opt.representation = Representation::axis_angle;
  const double axis_angle[] = {kMaxBakeAngle, 1, 0, 0, 2 * kMaxBakeAngle, 1, 0, 0};
  const auto e = error_of([&] { bake_rotation(times, axis_angle, 2, nullptr, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->index(), 1u);
}

TEST(FitKeys, NamesItsTimesArgument) {
  const double times[] = {0.0, 0.0};
  const double values[] = {1, 0, 0, 0, 1, 0, 0, 0};
  FitOptions opt;
  opt.tolerance = 1e-4;
  const auto e = error_of([&] { fit_keys(times, values, 2, nullptr, nullptr, nullptr, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "times");
  EXPECT_EQ(e->index(), 1u);
}

TEST(FitKeys, HandlesAtAnySpacingAreTheScaledOnes) {
  // Spacings scaled by powers of two store the same float32 times, scaled: the same fit.
  const double base[] = {0.0, 0.25, 0.5, 0.75, 1.0};
  const double values[] = {0, 0, 0, 0.3, 0.1, 0, 0.5, -0.2, 0.1, 0.2, 0, 0, 0, 0, 0};
  const uint8_t candidate[] = {1, 1, 1, 1, 1};
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 1e-2;  // no check step needs inserted samples (their length is absolute)
  const FitResult want = fit_keys(base, values, 5, nullptr, nullptr, candidate, opt);
  for (int exponent : {-100, -50, 50, 100}) {
    const double scale = std::ldexp(1.0, exponent);
    double times[5];
    for (int i = 0; i < 5; ++i) times[i] = base[i] * scale;
    const FitResult got = fit_keys(times, values, 5, nullptr, nullptr, candidate, opt);
    ASSERT_EQ(got.times.size(), want.times.size()) << scale;
    EXPECT_EQ(got.max_error, want.max_error) << scale;
    for (std::size_t j = 1; j < got.handle_left.size(); j += 2) {
      EXPECT_NEAR(got.handle_left[j], want.handle_left[j], 1e-9) << scale;
      EXPECT_NEAR(got.handle_right[j], want.handle_right[j], 1e-9) << scale;
    }
  }
}

TEST(FitKeys, ExtremeInputsGiveFiniteHandlesAndBoundOrRefusals) {
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 1e-4;
  const double values[] = {0, 0, 0, 1e10, 0, 0, 0, 0, 0};
  // Spacings float32 cannot store (all times round to 0) or 1e38 apart: finite handles, and a
  // finite bound of at most π.
  for (const auto& times :
       {std::vector<double>{0.0, 1e-300, 2e-300}, std::vector<double>{0.0, 5e-324, 1e38}}) {
    const FitResult res = fit_keys(times.data(), values, 3, nullptr, nullptr, nullptr, opt);
    for (double h : res.handle_left) EXPECT_TRUE(std::isfinite(h));
    for (double h : res.handle_right) EXPECT_TRUE(std::isfinite(h));
    EXPECT_TRUE(res.max_error >= 0.0 && res.max_error <= kPi<double>) << res.max_error;
  }
  const double huge_times[] = {0.0, 2e300, std::numeric_limits<double>::quiet_NaN()};
  auto e = error_of([&] { fit_keys(huge_times, values, 3, nullptr, nullptr, nullptr, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "times");
  EXPECT_EQ(e->index(), 1u);
  const double times[] = {0.0, 1.0, 2.0};
  const double huge_values[] = {0, 0, 0, 0, kMax, 0, 0, 0, 0};
  e = error_of([&] { fit_keys(times, huge_values, 3, nullptr, nullptr, nullptr, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "values");
  EXPECT_EQ(e->index(), 1u);
}

TEST(FitKeys, RefusesQuaternionChannelsFloat32CannotStore) {
  // Channels near 1e300 are valid doubles and the same orientation as any multiple, but
  // Blender stores float32 (largest 3.4e38): refused at the first such row, not an infinite
  // bound. Channels within float32's range give a finite bound.
  FitOptions opt;
  opt.tolerance = 1e-4;
  const double times[] = {0.0, 0.25, 0.5};
  const double near_1e300[] = {1e300, 0, 0, 0, 1e300, 0, 0, 1e299, 0.9e300, 0, 0, 2e299};
  const auto e = error_of([&] { fit_keys(times, near_1e300, 3, nullptr, nullptr, nullptr, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "values");
  EXPECT_EQ(e->index(), 0u);
  const double near_1e38[] = {1e38, 0, 0, 0, 1e38, 0, 0, 1e37, 0.9e38, 0, 0, 2e37};
  const FitResult res = fit_keys(times, near_1e38, 3, nullptr, nullptr, nullptr, opt);
  EXPECT_TRUE(std::isfinite(res.max_error) && res.max_error <= kPi<double>);
}

TEST(BakeRotation, AngleSamplesAfterAKeyDoNotDependOnTheKeysBeforeIt) {
  // Fixed-angle keys of a random walk (turns of up to 2.6 rad, so the keys' chain of quaternion
  // signs flips): the bake of the keys from key 6 on holds the bits of the whole bake at every
  // sample from key 7 on (its first segment misses a neighbour for the spin rule).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> step(-1.3, 1.3), middle(-1.1, 1.1);
  std::vector<double> times, keys;
  double a = 0.0, c = 0.0;
  for (int k = 0; k < 30; ++k) {
    times.push_back(1.0 + 9.0 * k + (k % 3));
    a += step(rng);
    c += step(rng);
    keys.insert(keys.end(), {a, middle(rng), c});
  }
  BakeOptions opt;
  opt.representation = Representation::fixed;
  opt.step = 0.25;
  opt.start = times.front();
  opt.end = times.back();
  const BakeResult whole = bake_rotation(times.data(), keys.data(), times.size(), nullptr, opt);
  constexpr std::size_t from = 6;
  BakeOptions part_opt = opt;
  part_opt.start = times[from];
  const BakeResult part = bake_rotation(times.data() + from, keys.data() + 3 * from,
                                        times.size() - from, nullptr, part_opt);
  std::size_t i = 0, j = 0;
  while (whole.times[i] < times[from + 1]) ++i;
  while (part.times[j] < times[from + 1]) ++j;
  ASSERT_EQ(whole.times.size() - i, part.times.size() - j);
  for (; i < whole.times.size(); ++i, ++j) {
    ASSERT_EQ(whole.times[i], part.times[j]);
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_EQ(whole.values[3 * i + ch], part.values[3 * j + ch]) << i;
  }
}

}  // namespace
