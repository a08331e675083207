// Slerp keys: the per-channel cubic Bezier curves with slerp_keys' handles, normalized, lie on
// slerp's great circle and keep within the stated speed error of Eigen's slerp (an independent
// oracle); signs, stepped/linear segments, mirrored outer handles, inserted keys and errors.
#include "orientkit/slerp_keys.hpp"

#include <Eigen/Geometry>
#include <random>

#include "test_support.hpp"

namespace {

using oktest::throws_input_error;
using orientkit::InputError;
using orientkit::slerp_keys;
using orientkit::SlerpKeysOptions;
using orientkit::SlerpKeysResult;
using Q = Eigen::Vector4d;

constexpr double kDeg = oktest::kPi<double> / 180.0;

/// A unit quaternion [w, x, y, z] turning by `angle` about `axis` from `from`.
Q turned(const Q& from, const Eigen::Vector3d& axis, double angle) {
  const Eigen::Quaterniond a(from[0], from[1], from[2], from[3]);
  const Eigen::Quaterniond r(Eigen::AngleAxisd(angle, axis.normalized()));
  const Eigen::Quaterniond q = a * r;
  return Q(q.w(), q.x(), q.y(), q.z());
}

Eigen::Quaterniond eigen(const Q& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]); }

/// The four channels' cubic Bezier curves of output segment i at fraction u, with the handle
/// times at a third of the segment (as slerp_keys writes them, so u is the time fraction).
Q bezier(const SlerpKeysResult& r, std::size_t i, double u) {
  Q p;
  const double a = (1 - u) * (1 - u) * (1 - u), b = 3 * u * (1 - u) * (1 - u);
  const double c = 3 * u * u * (1 - u), d = u * u * u;
  for (int ch = 0; ch < 4; ++ch) {
    p[ch] = a * r.values[4 * i + ch] + b * r.handle_right[8 * i + 2 * ch + 1] +
            c * r.handle_left[8 * (i + 1) + 2 * ch + 1] + d * r.values[4 * (i + 1) + ch];
  }
  return p;
}

Q value(const SlerpKeysResult& r, std::size_t i) {
  return Q(r.values[4 * i], r.values[4 * i + 1], r.values[4 * i + 2], r.values[4 * i + 3]);
}

/// Largest rotation angle to Eigen's slerp and largest distance of the normalized curve from
/// the plane of the two keys, over many times of output segment i.
std::pair<double, double> measure(const SlerpKeysResult& r, std::size_t i) {
  const Q q0 = value(r, i).normalized(), q1 = value(r, i + 1).normalized();
  // An orthonormal basis of span(q0, q1).
  const Q e1 = (q1 - q1.dot(q0) * q0).normalized();
  double angle = 0, plane = 0;
  for (int s = 1; s < 400; ++s) {
    const double u = s / 400.0;
    const Q p = bezier(r, i, u).normalized();
    plane = std::max(plane, (p - p.dot(q0) * q0 - p.dot(e1) * e1).norm());
    const Eigen::Quaterniond want = eigen(q0).slerp(u, eigen(q1));
    angle = std::max(angle, want.angularDistance(eigen(p)));
  }
  return {angle, plane};
}

SlerpKeysResult two_keys(double angle_deg, double s1 = 1.0, const SlerpKeysOptions& opt = {}) {
  const Q q0 = turned(Q(1, 0, 0, 0), Eigen::Vector3d(0.3, -0.5, 0.8), 0.7);
  const Q q1 = s1 * turned(q0, Eigen::Vector3d(1, 2, -0.5), angle_deg * kDeg);
  const double times[] = {1.0, 13.0};
  const double quats[] = {q0[0], q0[1], q0[2], q0[3], q1[0], q1[1], q1[2], q1[3]};
  return slerp_keys(times, quats, 2, nullptr, nullptr, opt);
}

// The largest speed error per angle between the keys (the path exact), with the handle length
// tuned to the arc: a quarter of issue 21's figures for slerp's own lengths (0.0003° at 45°,
// 0.010° at 90°, 0.30° at 179°).
TEST(SlerpKeys, ErrorPerStep) {
  const struct {
    double angle_deg, at_most_deg, at_least_deg;
  } steps[] = {{10, 1e-5, 0},          {45, 0.00014, 0.00011}, {90, 0.0029, 0.0027},
               {135, 0.0200, 0.0190},  {170, 0.0595, 0.0580},  {179, 0.0755, 0.0745},
               {179.9, 0.0772, 0.0765}};
  for (const auto& step : steps) {
    SCOPED_TRACE(step.angle_deg);
    const SlerpKeysResult r = two_keys(step.angle_deg);
    const auto [angle, plane] = measure(r, 0);
    EXPECT_LT(plane, 1e-14);
    EXPECT_LE(angle, step.at_most_deg * kDeg);
    EXPECT_GE(angle, step.at_least_deg * kDeg);
    // The stated error is the oracle's to the sampling (the maximum lies between samples).
    EXPECT_NEAR(r.segment_error[0], angle, 1e-3 * angle + 1e-12);
    EXPECT_GE(r.segment_error[0], angle * (1 - 1e-9));
  }
}

// Random pairs up to 179°: 0.0772° at most; keys of other lengths (within 10% of 1) keep their
// values and the path, their speed less exact (0.42° at 179° for lengths 1 and 1.1, 0.76° the
// worst of 3000 random pairs of lengths in [0.9, 1.1]).
TEST(SlerpKeys, RandomPairs) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> unit(-1, 1), step(1, 179), scale(0.9, 1.1);
  for (int n = 0; n < 300; ++n) {
    const bool unit_keys = n % 5 != 0;
    const Q q0 =
        Q(unit(rng), unit(rng), unit(rng), unit(rng)).normalized() * (unit_keys ? 1.0 : scale(rng));
    const Q q1 = turned(q0.normalized(), Eigen::Vector3d(unit(rng), unit(rng), unit(rng)),
                        step(rng) * kDeg) *
                 (n % 2 ? -1.0 : 1.0) * (unit_keys ? 1.0 : scale(rng));
    const double times[] = {-3.0, 2.5};
    const double quats[] = {q0[0], q0[1], q0[2], q0[3], q1[0], q1[1], q1[2], q1[3]};
    const SlerpKeysResult r = slerp_keys(times, quats, 2, nullptr, nullptr, {});
    EXPECT_EQ(r.flipped[1], q0.dot(q1) < 0 ? 1 : 0);
    const Q v1 = value(r, 1);
    EXPECT_TRUE(v1 == q1 || v1 == -q1);
    EXPECT_TRUE(value(r, 0) == q0);
    const auto [angle, plane] = measure(r, 0);
    EXPECT_LT(plane, 1e-13);
    EXPECT_LE(angle, (unit_keys ? 0.0772 : 0.77) * kDeg);
    EXPECT_NEAR(r.segment_error[0], angle, 2e-3 * angle + 1e-12);
  }
}

// The stated error is the curve's largest, not a sample's: for random pairs of any angle, and
// keys of other lengths, within [1 - 1e-9, 1 + 1e-6] of the largest angle between the Bezier
// curve and Eigen's slerp at 20 000 times of the segment (an oracle that finds the maximum to
// about 2e-7 of itself, and rounds to about 1e-16 rad).
TEST(SlerpKeys, StatedErrorIsTheMaximum) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1), step(0.5, 179.9), scale(0.8, 1.2);
  for (int n = 0; n < 120; ++n) {
    SCOPED_TRACE(n);
    const bool unit_keys = n % 3 != 0;
    const Q q0 =
        Q(unit(rng), unit(rng), unit(rng), unit(rng)).normalized() * (unit_keys ? 1.0 : scale(rng));
    const Q q1 = turned(q0.normalized(), Eigen::Vector3d(unit(rng), unit(rng), unit(rng)),
                        step(rng) * kDeg) *
                 (unit_keys ? 1.0 : scale(rng));
    const double times[] = {0.0, 7.0};
    const double quats[] = {q0[0], q0[1], q0[2], q0[3], q1[0], q1[1], q1[2], q1[3]};
    const SlerpKeysResult r = slerp_keys(times, quats, 2, nullptr, nullptr, {});
    const Q u0 = value(r, 0).normalized(), u1 = value(r, 1).normalized();
    double oracle = 0.0;
    for (int s = 1; s < 20000; ++s) {
      const double u = s / 20000.0;
      const Q p = bezier(r, 0, u).normalized();
      oracle = std::max(oracle, eigen(u0).slerp(u, eigen(u1)).angularDistance(eigen(p)));
    }
    EXPECT_GE(r.segment_error[0], oracle * (1 - 1e-9) - 1e-15);  // the oracle's own rounding
    EXPECT_LE(r.segment_error[0], oracle * (1 + 1e-6) + 1e-15);
  }
}

// Handle times at thirds, free sides, mirrored ends; stepped and linear segments left alone and
// the linear one's keys keep their relative sign.
TEST(SlerpKeys, SegmentsAndSigns) {
  const Q a(1, 0, 0, 0);
  const Q b = -turned(a, Eigen::Vector3d::UnitZ(), 2.5);  // opposite hemisphere
  const Q c = turned(b, Eigen::Vector3d::UnitX(), 1.0);
  const Q d = -turned(c, Eigen::Vector3d::UnitY(), 1.0);
  const Q e = turned(d, Eigen::Vector3d::UnitY(), 1.0);
  const double times[] = {0, 10, 20, 30, 45};
  std::vector<double> quats;
  for (const Q& q : {a, b, c, d, e}) quats.insert(quats.end(), q.data(), q.data() + 4);
  // bezier, linear, constant, bezier
  const uint8_t slerp[] = {1, 0, 0, 1, 0};
  const uint8_t keep[] = {0, 1, 0, 0, 0};
  const SlerpKeysResult r = slerp_keys(times, quats.data(), 5, slerp, keep, {});
  ASSERT_EQ(r.times.size(), 5u);
  EXPECT_EQ(std::vector<uint8_t>(r.flipped), (std::vector<uint8_t>{0, 1, 1, 0, 0}));
  EXPECT_EQ(std::vector<uint8_t>(r.free_left), (std::vector<uint8_t>{1, 1, 0, 0, 1}));
  EXPECT_EQ(std::vector<uint8_t>(r.free_right), (std::vector<uint8_t>{1, 0, 0, 1, 1}));
  // b flipped to a's side; c keeps its sign relative to b over the linear segment; d's dot with
  // c decides over the constant one.
  EXPECT_GT(value(r, 0).dot(value(r, 1)), 0);
  EXPECT_EQ(value(r, 2), -c);
  EXPECT_GT(value(r, 3).dot(value(r, 2)), 0);
  EXPECT_GT(value(r, 4).dot(value(r, 3)), 0);
  for (int ch = 0; ch < 4; ++ch) {
    EXPECT_DOUBLE_EQ(r.handle_right[2 * ch], 10.0 / 3.0);
    EXPECT_DOUBLE_EQ(r.handle_left[8 + 2 * ch], 20.0 / 3.0);
    EXPECT_DOUBLE_EQ(r.handle_left[2 * ch], -10.0 / 3.0);  // mirrored
    EXPECT_DOUBLE_EQ(r.handle_left[2 * ch + 1] + r.handle_right[2 * ch + 1], 2 * r.values[ch]);
    EXPECT_DOUBLE_EQ(r.handle_right[8 * 4 + 2 * ch], 50.0);  // last key's mirror
    // A side not written holds the key itself.
    EXPECT_EQ(r.handle_right[8 + 2 * ch], 10.0);
    EXPECT_EQ(r.handle_right[8 + 2 * ch + 1], r.values[4 + ch]);
  }
  EXPECT_EQ(r.segment_error[1], 0.0);
  EXPECT_EQ(r.segment_error[2], 0.0);
  EXPECT_LT(measure(r, 0).second, 1e-14);
  EXPECT_LT(measure(r, 3).first, 0.02 * kDeg);
}

// A tolerance below a segment's error inserts the fewest keys that bring every piece within
// it; the inserted keys are float32 numbers on slerp, and a second call on the result (the
// stored keys) gives the same handles.
TEST(SlerpKeys, InsertedKeys) {
  SlerpKeysOptions opt;
  opt.tolerance = 0.002 * kDeg;
  opt.min_spacing = 0.01;
  const SlerpKeysResult r = two_keys(179, 1.0, opt);
  ASSERT_GT(r.times.size(), 2u);
  const std::size_t n = r.times.size() - 1;  // pieces
  EXPECT_EQ(n, 3u);  // 179° / 2 = 89.5° is 0.0027° off, 179° / 3 0.00042°
  EXPECT_LE(r.segment_error[0], opt.tolerance);
  EXPECT_GT(two_keys(179.0 / 2.0).segment_error[0], opt.tolerance);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(r.source[i], i == 0 ? 0 : -1);
    EXPECT_TRUE(r.slerp[i]);
    EXPECT_EQ(static_cast<double>(static_cast<float>(r.times[i])), r.times[i]);
    const auto [angle, plane] = measure(r, i);
    EXPECT_LE(angle, opt.tolerance * 1.01);
    EXPECT_LT(plane, 1e-6);
  }
  // The inserted keys lie on the slerp of the two keys, at their times.
  const Q q0 = value(r, 0), q1 = value(r, n);
  for (std::size_t i = 1; i < n; ++i) {
    const double u = (r.times[i] - r.times[0]) / (r.times[n] - r.times[0]);
    EXPECT_LT(eigen(q0).slerp(u, eigen(q1)).angularDistance(eigen(value(r, i))), 1e-6);
  }
  // Again on its own output: nothing inserted, the same handles.
  const SlerpKeysResult again =
      slerp_keys(r.times.data(), r.values.data(), r.times.size(), nullptr, nullptr, opt);
  EXPECT_EQ(again.times, r.times);
  EXPECT_EQ(again.values, r.values);
  EXPECT_EQ(again.handle_left, r.handle_left);
  EXPECT_EQ(again.handle_right, r.handle_right);
  // Without a tolerance nothing is inserted; within min_spacing neither.
  EXPECT_EQ(two_keys(179).times.size(), 2u);
  opt.min_spacing = 10.0;
  EXPECT_EQ(two_keys(179, 1.0, opt).times.size(), 2u);
}

TEST(SlerpKeys, IdenticalAndSingleKeys) {
  const double times[] = {0, 1, 2};
  const double quats[] = {0, 1, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0};
  const SlerpKeysResult r = slerp_keys(times, quats, 3, nullptr, nullptr, {});
  for (double h : r.handle_right) EXPECT_TRUE(std::isfinite(h));
  EXPECT_DOUBLE_EQ(r.handle_right[2 * 1 + 1], 1.0 + 0.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.handle_left[8 + 2 * 1 + 1], 1.0);  // slope (s1 - s0) u = 0 into key 1
  EXPECT_DOUBLE_EQ(r.handle_right[8 + 2 * 1 + 1], 1.0 + 1.0 / 3.0);
  const SlerpKeysResult one = slerp_keys(times, quats, 1, nullptr, nullptr, {});
  EXPECT_EQ(one.times.size(), 1u);
  EXPECT_EQ(one.free_left[0] + one.free_right[0], 0);
}

TEST(SlerpKeys, BadInput) {
  const double times[] = {0, 1, 2};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double good[] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  double bad[12];
  std::copy(good, good + 12, bad);
  bad[6] = nan;
  EXPECT_TRUE(throws_input_error([&] { slerp_keys(times, bad, 3, nullptr, nullptr, {}); },
                                 "key_quats", 1, "non-finite"));
  std::fill(bad + 4, bad + 8, 0.0);
  EXPECT_TRUE(throws_input_error([&] { slerp_keys(times, bad, 3, nullptr, nullptr, {}); },
                                 "key_quats", 1, "zero quaternion"));
  const double back[] = {0, 2, 1};
  EXPECT_TRUE(throws_input_error([&] { slerp_keys(back, good, 3, nullptr, nullptr, {}); },
                                 "key_times", 2, "strictly increasing"));
  EXPECT_TRUE(throws_input_error([&] { slerp_keys(times, good, 0, nullptr, nullptr, {}); },
                                 "key_times", 0, "at least one key"));
  SlerpKeysOptions opt;
  opt.tolerance = nan;
  EXPECT_THROW(slerp_keys(times, good, 3, nullptr, nullptr, opt), InputError);
}

}  // namespace
