// fit_keys' bound at every time (native/src/fit.cpp) against closed forms: a turn about one
// fixed axis, where the reference slerp between samples is the linear interpolation of the
// angle and the model's angle to it is the difference of the channel from that line.
#include "orientkit/fit.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "test_support.hpp"

namespace {

using namespace orientkit;

double stored(double x) { return static_cast<double>(static_cast<float>(x)); }

/// Channel c of the fitted curves at time t, from the float32-stored keys and handles,
/// evaluated in double: the Bezier's time cubic solved by bisection, then its value cubic.
double curve_at(const FitResult& r, std::size_t width, std::size_t c, double t) {
  std::size_t k = 0;
  while (k + 2 < r.times.size() && t >= r.times[k + 1]) ++k;
  const double x[4] = {stored(r.times[k]), stored(r.handle_right[2 * (width * k + c)]),
                       stored(r.handle_left[2 * (width * (k + 1) + c)]), stored(r.times[k + 1])};
  const double y[4] = {
      stored(r.values[width * k + c]), stored(r.handle_right[2 * (width * k + c) + 1]),
      stored(r.handle_left[2 * (width * (k + 1) + c) + 1]), stored(r.values[width * (k + 1) + c])};
  auto bezier = [](const double* p, double u) {
    const double v = 1.0 - u;
    return v * v * v * p[0] + 3 * v * v * u * p[1] + 3 * v * u * u * p[2] + u * u * u * p[3];
  };
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 60; ++i) {
    const double u = (lo + hi) / 2.0;
    (bezier(x, u) < t ? lo : hi) = u;
  }
  return bezier(y, (lo + hi) / 2.0);
}

/// Largest difference, at 64 points per check interval, between the fitted Z channel of fixed
/// xyz angles (X and Y held at 0) and the samples' linear interpolation: the rotation angle
/// between the model and the reference, which turns about Z as well.
double measured_z(const FitResult& r, const std::vector<double>& t, const std::vector<double>& z) {
  double worst = 0.0;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    for (int j = 0; j <= 64; ++j) {
      const double u = j / 64.0, at = t[k] + u * (t[k + 1] - t[k]);
      const double ref = z[k] + u * (z[k + 1] - z[k]);
      worst = std::max(worst, std::abs(curve_at(r, 3, 2, at) - ref));
    }
  }
  return worst;
}

/// Z(t) = 2 sin(t / 3) as fixed xyz angles (X and Y at 0) at quarter frames over 24 frames.
void sine_samples(std::vector<double>& t, std::vector<double>& v, std::vector<double>& z) {
  for (int i = 0; i <= 96; ++i) {
    t.push_back(i / 4.0);
    z.push_back(2.0 * std::sin(t.back() / 3.0));
    v.insert(v.end(), {0.0, 0.0, z.back()});
  }
}

TEST(FitKeys, BoundHoldsBetweenTheCheckTimes) {
  // Z(t) = 2 sin(t / 3) at quarter frames: the check times alone would miss the swing of the
  // cubic between them; the bound covers every time. (The reference is the samples' polyline,
  // which leaves the sine by up to 1.7e-3 rad: tighter tolerances key every sample, straight.)
  std::vector<double> t, v, z;
  sine_samples(t, v, z);
  for (double tol : {3e-3, 1e-2, 3e-2}) {
    FitOptions opt;
    opt.representation = Representation::fixed;
    opt.tolerance = tol;
    const FitResult r = fit_keys(t.data(), v.data(), t.size(), nullptr, nullptr, nullptr, opt);
    const double measured = measured_z(r, t, z);
    EXPECT_LE(measured, r.max_error + 1e-12) << tol;
    EXPECT_LE(r.max_error, tol) << tol;
    EXPECT_LT(r.times.size(), t.size()) << tol;
  }
}

/// Largest difference between the fitted Z channel and the samples' linear interpolation at
/// `count` random times (seeded) strictly between samples: times the fit never sampled.
double measured_z_random(const FitResult& r, const std::vector<double>& t,
                         const std::vector<double>& z, int count) {
  std::mt19937 rng(20261223);
  std::uniform_real_distribution<double> pick(t.front(), t.back());
  double worst = 0.0;
  for (int i = 0; i < count; ++i) {
    const double at = pick(rng);
    std::size_t k = 0;
    while (k + 2 < t.size() && at >= t[k + 1]) ++k;
    const double u = (at - t[k]) / (t[k + 1] - t[k]);
    worst = std::max(worst, std::abs(curve_at(r, 3, 2, at) - (z[k] + u * (z[k + 1] - z[k]))));
  }
  return worst;
}

TEST(FitKeys, LeastSquaresSlopesKeyACubicOnce) {
  // Z(t) = 1.5 (t / 24)³ at quarter frames over 24 frames: one cubic Hermite segment is the
  // motion itself when its end slopes are the cubic's (0 and 3 · 1.5 / 24 rad a frame), which
  // the least-squares slopes recover; a one-sided difference does not. The reference (the
  // samples' polyline) leaves the cubic by at most h²/8 · max|Z''| = 0.25²/8 · 9/576 = 1.2e-4
  // rad, so at 5e-4 rad the fit writes the two range ends and nothing else, and the bound holds
  // at random times it never sampled.
  std::vector<double> t, v, z;
  for (int i = 0; i <= 96; ++i) {
    t.push_back(i / 4.0);
    z.push_back(1.5 * std::pow(t.back() / 24.0, 3));
    v.insert(v.end(), {0.0, 0.0, z.back()});
  }
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 5e-4;
  const FitResult r = fit_keys(t.data(), v.data(), t.size(), nullptr, nullptr, nullptr, opt);
  ASSERT_EQ(r.times.size(), 2u);
  EXPECT_LE(r.max_error, opt.tolerance);
  EXPECT_GE(r.max_error, 0.9e-4);  // the polyline's largest distance to the cubic, about 1e-4
  EXPECT_LE(measured_z_random(r, t, z, 5000), r.max_error + 1e-12);
  EXPECT_LE(measured_z(r, t, z), r.max_error + 1e-12);
  // The handles carry the cubic's end slopes: 0 at the start, 3 · 1.5 / 24 rad a frame at the
  // end (to float32 and the least-squares fit of the samples).
  const double start_slope =
      (r.handle_right[2 * 2 + 1] - r.values[2]) / (r.handle_right[2 * 2] - 0.0);
  const double end_slope =
      (r.values[3 + 2] - r.handle_left[2 * (3 + 2) + 1]) / (24.0 - r.handle_left[2 * (3 + 2)]);
  EXPECT_NEAR(start_slope, 0.0, 1e-5);
  EXPECT_NEAR(end_slope, 4.5 / 24.0, 1e-5);
}

TEST(FitKeys, ATolerancePastFloat32InsertsAtMost32SamplesPerSampleOverAllRounds) {
  // Nine fixed-representation samples whose steps no float32 curve fits within 8e-227 rad (a
  // fuzzer's input): every round of refinement fails again, and the cap on inserted samples
  // holds across the rounds together (each round's own cap once let 9 samples grow to 131 077
  // keys and 46 s).
  constexpr double pi = kPi<double>;
  std::vector<double> t;
  for (int i = 1; i <= 9; ++i) t.push_back(i * pi);
  const std::vector<double> v = {pi,
                                 pi,
                                 pi,
                                 pi,
                                 pi,
                                 pi,
                                 6.711181640625,
                                 7.210693359375,
                                 7.026611328125,
                                 5.962158203125,
                                 6.838134765625,
                                 7.778076171875,
                                 6.58935546875,
                                 7.152099609375,
                                 6.6953125,
                                 2.029541015625,
                                 6.838134765625,
                                 2.028076171875,
                                 -0.99999999999999645,
                                 6.27783203125,
                                 6.08935546875,
                                 3.404541015625,
                                 pi,
                                 pi,
                                 pi,
                                 pi,
                                 pi};
  const std::vector<uint8_t> required(9, 1), constant = {1, 1, 0, 0, 0, 1, 1, 0, 1},
                                             candidate = {1, 1, 1, 1, 1, 1, 1, 0, 1};
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 8.4453531251451961e-227;
  const FitResult r = fit_keys(t.data(), v.data(), t.size(), required.data(), constant.data(),
                               candidate.data(), opt);
  EXPECT_LE(r.times.size(), 9u * 33u);
  EXPECT_TRUE(std::isfinite(r.max_error));
  EXPECT_LE(r.max_error, pi);
}

TEST(FitKeys, BoundHoldsAtRandomTimesBetweenSamples) {
  // The sine of BoundHoldsBetweenTheCheckTimes, measured at random times rather than a grid.
  std::vector<double> t, v, z;
  sine_samples(t, v, z);
  for (double tol : {3e-3, 1e-2, 3e-2}) {
    FitOptions opt;
    opt.representation = Representation::fixed;
    opt.tolerance = tol;
    const FitResult r = fit_keys(t.data(), v.data(), t.size(), nullptr, nullptr, nullptr, opt);
    EXPECT_LE(measured_z_random(r, t, z, 5000), r.max_error + 1e-12) << tol;
    EXPECT_LE(r.max_error, tol) << tol;
  }
}

TEST(FitKeys, WrappedSamplesAreMadeContinuous) {
  // Z samples wrapped into (-π, π] (a steady turn of 0.5 rad a quarter frame): the same
  // orientations as the unwrapped line, which the fit keys exactly (two keys, bound ~0).
  std::vector<double> t, v;
  for (int i = 0; i <= 40; ++i) {
    t.push_back(i / 4.0);
    v.insert(v.end(), {0.0, 0.0, std::remainder(0.5 * i, 2.0 * kPi<double>)});
  }
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 1e-4;
  const FitResult r = fit_keys(t.data(), v.data(), t.size(), nullptr, nullptr, nullptr, opt);
  ASSERT_EQ(r.times.size(), 2u);
  EXPECT_NEAR(r.values[5], 0.5 * 40, 1e-12);
  EXPECT_LE(r.max_error, opt.tolerance);
}

TEST(FitKeys, OtherEulerBranchIsTheSameOrientation) {
  // Every other sample written on the other decomposition (a1 + π, π − a2, a3 + π): the fit
  // takes the equivalent nearest the sample before, so the curves stay smooth: few keys, the
  // middle angle on the first branch at every sample time.
  std::vector<double> t, v;
  for (int i = 0; i <= 20; ++i) {
    t.push_back(i / 4.0);
    const double a = 0.1 * i, b = 0.3, c = 0.0;  // a turn about one body axis: a slerp
    if (i % 2) {
      v.insert(v.end(), {a + kPi<double>, kPi<double> - b, c + kPi<double>});
    } else {
      v.insert(v.end(), {a, b, c});
    }
  }
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 1e-4;
  const FitResult r = fit_keys(t.data(), v.data(), t.size(), nullptr, nullptr, nullptr, opt);
  EXPECT_LE(r.max_error, opt.tolerance);
  ASSERT_EQ(r.times.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(r.values[3 * k], 0.1 * 4 * r.times[k], 1e-9) << k;
    EXPECT_NEAR(r.values[3 * k + 1], 0.3, 1e-9) << k;
    EXPECT_NEAR(r.values[3 * k + 2], 0.0, 1e-9) << k;
  }
}

TEST(FitKeys, ASegmentWithinTheToleranceAtTheCheckTimesOnlyIsNotKept) {
  // Z(t) = (t - 2)² / 2 at quarter frames over 4 frames: the cubic through the range ends with
  // least-squares slopes is the parabola, within float32's rounding of every sample, but the
  // reference (the samples' polyline) leaves it by δ²/8 = 7.8e-3 rad between samples. The key
  // search tries segments at the check times first: that segment passes there, and its bound,
  // above 3e-3, must keep it out.
  std::vector<double> t, v, z;
  for (int i = 0; i <= 16; ++i) {
    t.push_back(i / 4.0);
    z.push_back((t.back() - 2.0) * (t.back() - 2.0) / 2.0);
    v.insert(v.end(), {0.0, 0.0, z.back()});
  }
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 3e-3;
  const FitResult r = fit_keys(t.data(), v.data(), t.size(), nullptr, nullptr, nullptr, opt);
  EXPECT_GT(r.times.size(), 2u);
  EXPECT_LE(r.max_error, opt.tolerance);
  EXPECT_LE(measured_z(r, t, z), r.max_error + 1e-12);
  EXPECT_LE(measured_z_random(r, t, z, 5000), r.max_error + 1e-12);
}

/// fit_keys at 1e-4 rad of nine quaternion samples a quarter frame apart from `start`, 2.6 rad of
/// turn apart about axes that change.
FitResult fast_turn_fit(double start) {
  std::vector<double> t, v;
  for (int i = 0; i <= 8; ++i) {
    t.push_back(start + i / 4.0);
    const double half = 1.3 * i, tilt = 0.4 * std::sin(i);
    v.insert(v.end(), {std::cos(half), std::sin(half) * std::cos(tilt),
                       std::sin(half) * std::sin(tilt), 0.0});
  }
  FitOptions opt;
  opt.tolerance = 1e-4;
  return fit_keys(t.data(), v.data(), t.size(), nullptr, nullptr, nullptr, opt);
}

TEST(FitKeys, TooFastForTheCheckTimesIsRefined) {
  // fast_turn_fit: a single check step's cubic does not follow the slerp within 1e-4 rad, so
  // midpoints are inserted and keyed.
  const FitResult r = fast_turn_fit(0.0);
  EXPECT_LE(r.max_error, 1e-4);
  EXPECT_GT(r.times.size(), 9u);
  EXPECT_NEAR(r.times.front(), 0.0, 0.0);
  EXPECT_NEAR(r.times.back(), 2.0, 0.0);
}

TEST(FitKeys, InsertedKeysAreAtTimesFloat32TellsApart) {
  // The fit of TooFastForTheCheckTimesIsRefined a million frames later, where float32 key times
  // are 1/16 frame apart, and a fuzzer's nine samples near frame 1.08e16, 4 frames apart in
  // double (float32 stores them all as one time): the keys' times as Blender stores them
  // increase, and the far samples get no key between them.
  const FitResult r = fast_turn_fit(1e6);
  EXPECT_GT(r.times.size(), 9u);
  for (std::size_t k = 1; k < r.times.size(); ++k) {
    EXPECT_GT(stored(r.times[k]), stored(r.times[k - 1])) << "key " << k;
  }
  EXPECT_TRUE(std::isfinite(r.max_error));

  std::vector<double> far;
  for (int i = 0; i < 9; ++i) far.push_back(10843961455707648.0 + 4.0 * i + (i >= 5 ? 2.0 : 0.0));
  const std::vector<double> angles = {17.672417223453522,
                                      17.672417223453522,
                                      17.672417223453522,
                                      17.672417223453522,
                                      0,
                                      0,
                                      0,
                                      0,
                                      0,
                                      0,
                                      0,
                                      0,
                                      1.05096435546875,
                                      0,
                                      2.1019287109375,
                                      2.1019287109375,
                                      2.1269526053465664e-320,
                                      0,
                                      0,
                                      0,
                                      0,
                                      8.40771484375,
                                      5.25482177734375,
                                      0,
                                      10.5096435546875,
                                      6.3057861328125,
                                      0};
  const std::vector<uint8_t> required = {0, 1, 1, 1, 1, 1, 1, 0, 0},
                             constant = {0, 1, 1, 1, 1, 0, 1, 1, 1},
                             candidate = {0, 1, 1, 1, 1, 1, 0, 0, 0};
  FitOptions fixed;
  fixed.representation = Representation::fixed;
  fixed.tolerance = 1e-3;
  const FitResult f = fit_keys(far.data(), angles.data(), far.size(), required.data(),
                               constant.data(), candidate.data(), fixed);
  for (std::size_t k = 0; k < f.times.size(); ++k) {
    EXPECT_TRUE(std::binary_search(far.begin(), far.end(), f.times[k])) << "key " << k;
    if (k > 0) {
      EXPECT_GT(f.times[k], f.times[k - 1]) << "key " << k;
    }
  }
  EXPECT_TRUE(std::isfinite(f.max_error));
  EXPECT_LE(f.max_error, kPi<double>);
}

TEST(FitKeys, ASegmentBetweenRequiredSamplesIsFittedFromItsOwnSamples) {
  // Fixed-angle samples every quarter frame over 240 frames, required every 12 frames, with
  // stretches too fast for the check times (refined) and a tolerance that inserts keys: the
  // fit of the samples from one required sample to another holds the keys, values and inner
  // handles (bit for bit) of the fit of all of them between those two.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> speed(-0.12, 0.12);
  std::vector<double> t, v;
  std::vector<uint8_t> required;
  double a[3] = {0.0, 0.3, 0.0}, w[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i <= 960; ++i) {
    t.push_back(1.0 + i / 4.0);
    if (i % 16 == 0) {
      for (double& x : w) x = speed(rng);
      if (i % 160 == 32) w[0] = 2.2;  // a turn too fast for the check times
    }
    for (int c = 0; c < 3; ++c) a[c] += w[c] * (c == 1 ? 0.2 : 1.0);
    v.insert(v.end(), a, a + 3);
    required.push_back(i % 48 == 0 ? 1 : 0);
  }
  FitOptions opt;
  opt.representation = Representation::fixed;
  opt.tolerance = 2e-3;
  opt.min_spacing = 0.01;
  const FitResult whole =
      fit_keys(t.data(), v.data(), t.size(), required.data(), nullptr, nullptr, opt);
  for (const auto& [lo, hi] : {std::pair{48, 336}, std::pair{144, 960}, std::pair{0, 192}}) {
    const auto n = static_cast<std::size_t>(hi - lo + 1);
    const FitResult part =
        fit_keys(t.data() + lo, v.data() + 3 * lo, n, required.data() + lo, nullptr, nullptr, opt);
    std::size_t first = 0;
    while (whole.times[first] != t[lo]) ++first;
    ASSERT_LT(first + part.times.size(), whole.times.size() + 1);
    for (std::size_t k = 0; k < part.times.size(); ++k) {
      const std::size_t j = first + k;
      ASSERT_EQ(part.times[k], whole.times[j]) << lo << " " << k;
      for (std::size_t c = 0; c < 3; ++c) {
        EXPECT_EQ(part.values[3 * k + c], whole.values[3 * j + c]) << lo << " " << k;
        for (int x = 0; x < 2; ++x) {
          if (k > 0) {
            EXPECT_EQ(part.handle_left[2 * (3 * k + c) + x],
                      whole.handle_left[2 * (3 * j + c) + x]);
          }
          if (k + 1 < part.times.size()) {
            EXPECT_EQ(part.handle_right[2 * (3 * k + c) + x],
                      whole.handle_right[2 * (3 * j + c) + x]);
          }
        }
      }
    }
    EXPECT_EQ(part.times.back(), t[static_cast<std::size_t>(hi)]);
  }
  EXPECT_GT(whole.times.size(), 21u);  // keys between the required ones
}

}  // namespace
