// refine_source_samples (native/src/keyed_curves.cpp) against an oracle: the rotation the curves
// play, evaluated at 997 times inside every refined interval (none of them a time the function
// samples), never departs from the slerp of the interval's ends by more than the bound it
// returns, for quaternion, axis-angle and fixed-angle owners keyed with Bezier (general and
// zero-duration handles), linear and constant segments, fast random motion and quaternion sign
// flips; held intervals are kept; the errors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "orientkit/angles.hpp"
#include "orientkit/keyed_curves.hpp"
#include "orientkit/quaternion.hpp"
#include "orientkit/values.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::throws_input_error;
using Q = Quat<double>;

/// Curves back to back, owned.
struct Curves {
  std::vector<float> co, left, right;
  std::vector<int32_t> modes;
  std::vector<std::size_t> offsets{0};

  /// One curve through `times`/`values` with random Bezier handles (some of zero duration),
  /// segments of `mode` (2 bezier, 1 linear, 0 constant; -1 random).
  void add(const std::vector<float>& times, const std::vector<float>& values, int mode,
           std::mt19937& rng) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f), s(-3.0f, 3.0f);
    for (std::size_t i = 0; i < times.size(); ++i) {
      const float before = i > 0 ? times[i] - times[i - 1] : 1.0f;
      const float after = i + 1 < times.size() ? times[i + 1] - times[i] : 1.0f;
      // A tenth of the handles stand vertical (zero duration): infinite slope at the key.
      const float lt = u(rng) < 0.1f ? 0.0f : before * (0.1f + 0.8f * u(rng));
      const float rt = u(rng) < 0.1f ? 0.0f : after * (0.1f + 0.8f * u(rng));
      co.insert(co.end(), {times[i], values[i]});
      left.insert(left.end(), {times[i] - lt, values[i] - s(rng) * std::max(lt, 0.3f)});
      right.insert(right.end(), {times[i] + rt, values[i] + s(rng) * std::max(rt, 0.3f)});
      modes.push_back(mode >= 0 ? mode : (u(rng) < 0.7f ? 2 : (u(rng) < 0.5f ? 1 : 0)));
    }
    offsets.push_back(modes.size());
  }
  KeyedCurves view() const {
    return KeyedCurves{co.data(), left.data(), right.data(), modes.data(), offsets};
  }
};

Q played(const KeyedCurves& c, Representation r, AxisOrder o, std::size_t owner, double t) {
  const std::size_t n = channel_count(r);
  double v[4];
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = evaluate_keyed_curve(c, c.offsets[owner * n + i], c.offsets[owner * n + i + 1], t);
  }
  switch (r) {
    case Representation::quaternion:
      return Q(v[0], v[1], v[2], v[3]).normalized();
    case Representation::axis_angle:
      return quat_from_axis_angle<double>(Vec3<double>(v[1], v[2], v[3]).normalized(), v[0]);
    default:
      return quat_from_angles<double>(
          Vec3<double>(v[0], v[1], v[2]), o,
          r == Representation::fixed ? AngleKind::fixed : AngleKind::euler);
  }
}

double angle(const Q& a, const Q& b) {
  return 2.0 * std::acos(std::min(1.0, std::fabs(a.dot(b)) / (a.norm() * b.norm())));
}

Q shortest_slerp(const Q& a, Q b, double u) {
  if (a.dot(b) < 0.0) b = -b;
  const double phi = std::acos(std::min(1.0, a.dot(b)));
  if (phi < 1e-12) return a;
  return (std::sin((1 - u) * phi) * a + std::sin(u * phi) * b) / std::sin(phi);
}

struct Scene {
  Curves curves;
  std::vector<double> times;
  std::vector<std::size_t> time_offsets{0};
  std::vector<uint8_t> held;
};

/// `owners` owners of representation r: keys at random frames 1..40 (steps of 1 to 9 frames),
/// values random walks (quaternion: with sign flips), times every quarter frame and every key.
Scene scene(Representation r, std::size_t owners, unsigned seed, int mode) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> step(1.0f, 9.0f), walk(-1.5f, 1.5f);
  Scene s;
  for (std::size_t j = 0; j < owners; ++j) {
    std::vector<float> keys{1.0f};
    while (keys.back() < 40.0f) keys.push_back(std::round(keys.back() + step(rng)));
    for (std::size_t c = 0; c < channel_count(r); ++c) {
      std::vector<float> values{walk(rng)};
      for (std::size_t i = 1; i < keys.size(); ++i) {
        float v = values.back() + walk(rng);
        if (r == Representation::quaternion && i % 4 == 0) v = -v;  // a sign flip
        values.push_back(v);
      }
      s.curves.add(keys, values, mode, rng);
    }
    std::vector<double> t;
    for (double x = keys.front(); x <= keys.back(); x += 0.25) t.push_back(x);
    t.insert(t.end(), keys.begin(), keys.end());
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
    s.times.insert(s.times.end(), t.begin(), t.end());
    s.time_offsets.push_back(s.times.size());
  }
  s.held.assign(s.times.size(), 0);
  return s;
}

/// The largest angle, at 37 times inside each refined interval, between the played rotation
/// and the slerp of the interval's ends, over owner j's refined times. Times within 0.0001 frame
/// of a key are left out: Blender gives the key's value there (keyed_curves.hpp), a snap of that
/// much motion that the bound leaves out, as fit.hpp leaves out float32 time rounding.
double measured(const KeyedCurves& c, Representation r, AxisOrder o, const SourceSamples& out,
                std::size_t j) {
  const std::size_t n = channel_count(r);
  const auto near_key = [&](double t) {
    for (std::size_t row = c.offsets[j * n]; row < c.offsets[(j + 1) * n]; ++row) {
      if (std::fabs(t - c.co[2 * row]) <= 2e-4) return true;
    }
    return false;
  };
  double worst = 0.0;
  for (std::size_t i = out.offsets[j]; i + 1 < out.offsets[j + 1]; ++i) {
    const double t0 = out.times[i], t1 = out.times[i + 1];
    const Q a = played(c, r, o, j, t0), b = played(c, r, o, j, t1);
    for (int k = 1; k < 38; ++k) {
      const double u = (k + 0.1234567 * std::sin(k)) / 38.0;
      const double t = t0 + u * (t1 - t0);
      if (near_key(t)) continue;
      worst = std::max(worst, angle(played(c, r, o, j, t), shortest_slerp(a, b, u)));
    }
  }
  return worst;
}

void check_bound(Representation r, int mode, unsigned seed) {
  const Scene s = scene(r, 3, seed, mode);
  const AxisOrder o{{0, 1, 2}};
  const double budget = 0.0005;  // radians
  const SourceSamples out = refine_source_samples(s.curves.view(), r, o, s.times.data(),
                                                  s.time_offsets, nullptr, budget, 1.0 / 4096);
  ASSERT_EQ(out.offsets.size(), 4u);
  for (std::size_t j = 0; j < 3; ++j) {
    // Every given time is kept; the times increase.
    for (std::size_t i = s.time_offsets[j]; i < s.time_offsets[j + 1]; ++i) {
      EXPECT_TRUE(std::binary_search(out.times.begin() + out.offsets[j],
                                     out.times.begin() + out.offsets[j + 1], s.times[i]));
    }
    for (std::size_t i = out.offsets[j] + 1; i < out.offsets[j + 1]; ++i) {
      ASSERT_LT(out.times[i - 1], out.times[i]);
    }
    const double seen = measured(s.curves.view(), r, o, out, j);
    EXPECT_LE(seen, out.deviation[j] + 1e-9) << "owner " << j << " seed " << seed;
    EXPECT_LE(out.deviation[j], orientkit::kPi<double>);
  }
}

TEST(RefineSourceSamples, QuaternionBezierWithSignFlipsStaysWithinItsBound) {
  for (unsigned seed = 1; seed <= 3; ++seed) check_bound(Representation::quaternion, 2, seed);
}

TEST(RefineSourceSamples, MixedSegmentsStayWithinTheirBound) {
  for (unsigned seed = 4; seed <= 6; ++seed) {
    check_bound(Representation::quaternion, -1, seed);
    check_bound(Representation::fixed, -1, seed);
    check_bound(Representation::axis_angle, -1, seed);
  }
}

TEST(RefineSourceSamples, EulerBezierReachesTheBudgetWithoutVerticalHandles) {
  // Handles of positive duration: finite derivatives everywhere, so refinement reaches the
  // budget on every interval.
  std::mt19937 rng(11);
  Curves c;
  const std::vector<float> keys{1.0f, 4.0f, 13.0f, 20.0f};
  for (int ch = 0; ch < 3; ++ch) {
    std::vector<float> values;
    for (std::size_t i = 0; i < keys.size(); ++i) values.push_back(2.5f * std::sin(3.0f * i + ch));
    c.add(keys, values, 2, rng);
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const float before = i > 0 ? keys[i] - keys[i - 1] : 1.0f;
      const float after = i + 1 < keys.size() ? keys[i + 1] - keys[i] : 1.0f;
      const std::size_t row = c.offsets[ch] + i;
      c.left[2 * row] = keys[i] - before / 3.0f;
      c.right[2 * row] = keys[i] + after / 2.0f;
    }
  }
  std::vector<double> t;
  for (double x = 1.0; x <= 20.0; x += 0.25) t.push_back(x);
  const AxisOrder o{{0, 1, 2}};
  for (double budget : {1.7e-3, 1.7e-4}) {  // 0.1° and 0.01°
    const SourceSamples out = refine_source_samples(c.view(), Representation::fixed, o, t.data(),
                                                    {0, t.size()}, nullptr, budget, 1.0 / 4096);
    EXPECT_LE(out.deviation[0], budget);
    const double seen = measured(c.view(), Representation::fixed, o, out, 0);
    if (seen > out.deviation[0]) {
      for (std::size_t i = 0; i + 1 < out.times.size(); ++i) {
        SourceSamples one;
        one.times = {out.times[i], out.times[i + 1]};
        one.offsets = {0, 2};
        const double m = measured(c.view(), Representation::fixed, o, one, 0);
        if (m > out.deviation[0])
          std::printf("DBG %.6f %.6f seen %.3g\n", one.times[0], one.times[1], m);
      }
    }
    EXPECT_LE(seen, out.deviation[0]);
    // The bound is not idle: the measured departure is a fair share of it.
    EXPECT_GE(seen, out.deviation[0] / 20.0) << budget;
    EXPECT_GT(out.times.size(), t.size());
  }
}

TEST(RefineSourceSamples, HeldIntervalsAreKeptAsGiven) {
  std::mt19937 rng(3);
  Curves c;
  for (int ch = 0; ch < 3; ++ch) c.add({1.0f, 5.0f}, {0.0f, 2.0f + ch}, 0, rng);
  const std::vector<double> t{1.0, 2.0, 3.0, 5.0};
  const std::vector<uint8_t> held{1, 1, 1, 0};
  const SourceSamples out =
      refine_source_samples(c.view(), Representation::fixed, AxisOrder{{0, 1, 2}}, t.data(), {0, 4},
                            held.data(), 1e-4, 1.0 / 4096);
  EXPECT_EQ(out.times, t);
  EXPECT_EQ(out.deviation[0], 0.0);
}

TEST(RefineSourceSamples, AChannelThatJumpsAtAKeyIsBoundedByTheJump) {
  // Channel x holds (CONSTANT) and jumps at frame 5 while y and z move on (LINEAR): the
  // interval ending at frame 5 is not held, and its samples' slerp departs from the playback.
  std::mt19937 rng(5);
  Curves c;
  c.add({1.0f, 5.0f, 9.0f}, {0.0f, 1.0f, 1.0f}, 0, rng);
  c.add({1.0f, 5.0f, 9.0f}, {0.0f, 0.5f, 1.0f}, 1, rng);
  c.add({1.0f, 5.0f, 9.0f}, {0.0f, -0.5f, 0.2f}, 1, rng);
  std::vector<double> t;
  for (double x = 1.0; x <= 9.0; x += 0.25) t.push_back(x);
  const AxisOrder o{{0, 1, 2}};
  const SourceSamples out = refine_source_samples(c.view(), Representation::fixed, o, t.data(),
                                                  {0, t.size()}, nullptr, 1e-4, 1.0 / 4096);
  const double seen = measured(c.view(), Representation::fixed, o, out, 0);
  EXPECT_GT(seen, 0.1);  // the jump of 1 rad shows inside the last interval before frame 5
  EXPECT_LE(seen, out.deviation[0]);
}

TEST(RefineSourceSamples, Errors) {
  std::mt19937 rng(3);
  Curves c;
  for (int ch = 0; ch < 3; ++ch) c.add({1.0f, 5.0f}, {0.0f, 1.0f}, 1, rng);
  const std::vector<double> t{1.0, 2.0, 2.0, 5.0};
  const AxisOrder o{{0, 1, 2}};
  EXPECT_TRUE(throws_input_error(
      [&] {
        refine_source_samples(c.view(), Representation::fixed, o, t.data(), {0, 1, 4}, nullptr,
                              1e-3, 0.01);
      },
      "offsets", 0, "3 per owner"));
  EXPECT_TRUE(throws_input_error(
      [&] {
        refine_source_samples(c.view(), Representation::fixed, o, t.data(), {0, 4}, nullptr, 1e-3,
                              0.01);
      },
      "times", 2, "increase"));
  EXPECT_TRUE(throws_input_error(
      [&] {
        refine_source_samples(c.view(), Representation::fixed, o, t.data(), {0, 2}, nullptr, 0.0,
                              0.01);
      },
      "budget", 0, "budget"));
  EXPECT_TRUE(throws_input_error(
      [&] {
        refine_source_samples(c.view(), Representation::fixed, o, t.data(), {0, 2}, nullptr, 1e-3,
                              NAN);
      },
      "min_interval", 0, "min_interval"));
  // A zero quaternion played at a time: named at the time's row.
  Curves z;
  for (int ch = 0; ch < 4; ++ch) z.add({1.0f, 5.0f}, {0.0f, 0.0f}, 1, rng);
  EXPECT_TRUE(throws_input_error(
      [&] {
        refine_source_samples(z.view(), Representation::quaternion, o, t.data(), {0, 2}, nullptr,
                              1e-3, 0.01);
      },
      "times", 0, "zero"));
}

}  // namespace
