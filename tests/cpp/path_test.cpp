// SegmentPath and sample_path: the one path that interpolate() and bake_rotation() sample,
// checked against long-double slerp and against each other.
#include "orientkit/path.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "orientkit/bake.hpp"
#include "orientkit/batch.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;
using Q = Quat<double>;
using LD = long double;
using QL = Quat<LD>;

/// n random unit keys [w, x, y, z] at random increasing times (gaps 0.5 to 7.5), each key
/// turned up to 1.5 rad from the previous one, every other key stored with the opposite sign.
struct RandomKeys {
  std::vector<double> times, quats;
  RandomKeys(std::size_t n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g;
    std::uniform_real_distribution<double> gap(0.5, 7.5), turn(0.0, 1.5);
    Q cur = Q(g(rng), g(rng), g(rng), g(rng)).normalized();
    double t = -3.25;
    for (std::size_t k = 0; k < n; ++k) {
      times.push_back(t);
      t += gap(rng);
      const Q stored = k % 2 == 1 ? Q(-cur) : cur;
      quats.insert(quats.end(), stored.data(), stored.data() + 4);
      const Vec3<double> axis = Vec3<double>(g(rng), g(rng), g(rng)).normalized();
      cur = quat_multiply(cur, quat_from_axis_angle<double>(axis, turn(rng)));
    }
  }
  std::size_t size() const { return times.size(); }
  Q key(std::size_t k) const { return Eigen::Map<const Q>(&quats[4 * k]); }
  /// The keys as unit quaternions, sign-continuous (what SegmentPath takes).
  std::vector<Q> continuous() const {
    std::vector<Q> q(size());
    for (std::size_t i = 0; i < size(); ++i) q[i] = key(i);
    make_continuous(q.data(), q.size());
    return q;
  }
};

/// Slerp between unit keys in long double (the shorter arc): sin((1-u)θ)/sin θ q0 + sin(uθ)/sin θ
/// q1.
QL slerp_ld(const Q& a, const Q& b, LD u) {
  const QL q0 = a.cast<LD>().normalized();
  QL q1 = b.cast<LD>().normalized();
  if (q0.dot(q1) < 0) q1 = -q1;
  const LD theta = 2 * std::atan2((q1 - q0).norm(), (q1 + q0).norm());
  const LD s = std::sin(theta);
  return (std::sin((1 - u) * theta) / s) * q0 + (std::sin(u * theta) / s) * q1;
}

/// Rotation angle between unit q and unit r (long double).
LD angle_ld(const Q& q, const QL& r) {
  const QL a = q.cast<LD>();
  const LD d = std::min((a - r).norm(), (a + r).norm());
  return 4 * std::asin(d / 2);
}

/// The segment [times[i], times[i+1]] holding t, for times[0] <= t <= times.back().
std::size_t segment_of(const std::vector<double>& times, double t, std::size_t hint) {
  const std::size_t n = times.size();
  if (t >= times[n - 2]) return n - 2;
  return t <= times[0] ? 0 : find_segment(times.data(), n, t, hint);
}

BakeOptions slerp_bake(const RandomKeys& k, double step) {
  BakeOptions opt;
  opt.representation = Representation::quaternion;
  opt.method = BakeMethod::slerp;
  opt.step = step;
  opt.start = k.times.front() - 1.0;
  opt.end = k.times.back() + 1.0;
  return opt;
}

TEST(SegmentPath, BakeSlerpSamplesMatchLongDoubleSlerpAtRandomTimes) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const RandomKeys k(40, seed);
    // A step of no simple ratio to the random key gaps: samples at random segment fractions.
    const BakeOptions opt = slerp_bake(k, 0.0371 * seed + 0.01);
    const BakeResult r =
        bake_rotation(k.times.data(), k.quats.data(), k.size(), nullptr, opt, nullptr);
    ASSERT_GT(r.times.size(), 1000u);
    std::size_t seg = 0, inside = 0;
    for (std::size_t s = 0; s < r.times.size(); ++s) {
      const double t = std::clamp(r.times[s], k.times.front(), k.times.back());
      seg = segment_of(k.times, t, seg);
      const LD u =
          (static_cast<LD>(t) - k.times[seg]) / (static_cast<LD>(k.times[seg + 1]) - k.times[seg]);
      inside += u > 0 && u < 1;
      const Q q = Eigen::Map<const Q>(&r.values[4 * s]);
      ASSERT_LE(angle_ld(q, slerp_ld(k.key(seg), k.key(seg + 1), u)), 1e-14L)
          << "seed " << seed << " t " << r.times[s];
    }
    EXPECT_GT(inside, 1000u);
  }
}

TEST(SegmentPath, InterpolateAndBakeGiveTheSameOrientations) {
  const std::pair<BakeMethod, InterpolationMethod> methods[] = {
      {BakeMethod::slerp, InterpolationMethod::slerp},
      {BakeMethod::squad, InterpolationMethod::squad},
      {BakeMethod::nlerp, InterpolationMethod::nlerp}};
  for (const auto& [bake_method, method] : methods) {
    const RandomKeys k(30, 7);
    BakeOptions opt = slerp_bake(k, 0.173);
    opt.method = bake_method;
    const BakeResult r =
        bake_rotation(k.times.data(), k.quats.data(), k.size(), nullptr, opt, nullptr);
    std::vector<double> out(4 * r.times.size());
    batch::interpolate(k.times.data(), k.quats.data(), k.size(), r.times.data(), r.times.size(),
                       method, out.data());
    for (std::size_t s = 0; s < r.times.size(); ++s) {
      const Q a = Eigen::Map<const Q>(&r.values[4 * s]), b = Eigen::Map<const Q>(&out[4 * s]);
      ASSERT_LE(oktest::sign_dist<double>(a, b), 1e-15) << "t " << r.times[s];
    }
  }
}

TEST(SegmentPath, SegmentsAreTheMethodsFormulas) {
  const RandomKeys k(6, 3);
  const std::vector<Q> keys = k.continuous();
  std::vector<Q> a(keys.size()), b(keys.size());
  squad_controls<double>(k.times.data(), keys.data(), keys.size(), a.data(), b.data());
  const SegmentPath slerp_path(k.times.data(), keys, InterpolationMethod::slerp);
  const SegmentPath squad_path(k.times.data(), keys, InterpolationMethod::squad);
  const SegmentPath nlerp_path(k.times.data(), keys, InterpolationMethod::nlerp);
  for (std::size_t seg = 0; seg + 1 < keys.size(); ++seg) {
    for (const double u : {0.0, 0.125, 0.5, 0.9, 1.0}) {
      const Q q0 = keys[seg], q1 = keys[seg + 1];
      // The same formulas, to the rounding of where a compiler contracts a * b + c into an FMA
      // (which may differ between two call sites of one inline function).
      EXPECT_TRUE(oktest::near(slerp_path(seg, u), slerp<double>(q0, q1, u), 4e-16));
      EXPECT_TRUE(oktest::near(squad_path(seg, u),
                               quat_normalize<double>(squad<double>(q0, a[seg], b[seg + 1], q1, u)),
                               4e-16));
      EXPECT_TRUE(oktest::near(nlerp_path(seg, u), nlerp<double>(q0, q1, u), 4e-16));
      // Closed form of nlerp on q0's side.
      const Q lin = ((1.0 - u) * q0 + u * q1).normalized();
      EXPECT_TRUE(oktest::near(nlerp_path(seg, u), lin, 4e-16));
    }
    EXPECT_NE(slerp_path.sampler(seg), nullptr);
    EXPECT_EQ(squad_path.sampler(seg), nullptr);
  }
}

TEST(SegmentPath, SpinningSegmentTurnsByItsRotationVector) {
  // Two keys 90° apart about z; the segment is told to spin 450° about z instead.
  const double times[2] = {0.0, 10.0};
  const std::vector<Q> keys = {
      quat_identity<double>(),
      quat_from_axis_angle<double>(Vec3<double>::UnitZ(), kPi<double> / 2)};
  const std::uint8_t spinning[1] = {1};
  const Vec3<double> spin[1] = {Vec3<double>(0.0, 0.0, 2.5 * kPi<double>)};
  for (const auto method :
       {InterpolationMethod::slerp, InterpolationMethod::squad, InterpolationMethod::nlerp}) {
    const SegmentPath path(times, keys, method, spinning, spin);
    EXPECT_EQ(path.sampler(0), nullptr);
    for (const double u : {0.0, 0.2, 0.5, 1.0}) {
      const Q want = quat_from_axis_angle<double>(Vec3<double>::UnitZ(), u * 2.5 * kPi<double>);
      EXPECT_TRUE(oktest::same_rotation<double>(path(0, u), want, 1e-15)) << "u " << u;
    }
  }
}

TEST(SegmentPath, SamplePathTakesTheGivenProgress) {
  const RandomKeys k(5, 11);
  const std::vector<Q> keys = k.continuous();
  const SegmentPath path(k.times.data(), keys, InterpolationMethod::slerp);
  // Before, at, inside (with a progress past the segment's end) and after the keys.
  const double x[5] = {k.times[0] - 2.0, k.times[1], (k.times[1] + k.times[2]) / 2, k.times[3],
                       k.times[4] + 1.0};
  const double progress[5] = {0.0, 0.0, 1.25, 0.0, 0.0};
  double out[20];
  sample_path(path, k.times.data(), x, 5, progress, false, batch::default_slerp_lanes(), out);
  EXPECT_TRUE(oktest::near(Eigen::Map<const Q>(out), keys[0], 0.0));
  EXPECT_TRUE(oktest::near(Eigen::Map<const Q>(out + 4), keys[1], 0.0));
  EXPECT_TRUE(oktest::near(Eigen::Map<const Q>(out + 8), path(1, 1.25), 0.0));
  EXPECT_TRUE(
      oktest::near(Eigen::Map<const Q>(out + 8), slerp<double>(keys[1], keys[2], 1.25), 4e-16));
  EXPECT_TRUE(oktest::near(Eigen::Map<const Q>(out + 12), keys[3], 0.0));
  EXPECT_TRUE(oktest::near(Eigen::Map<const Q>(out + 16), keys[4], 0.0));
}

TEST(SegmentPath, SampledRunsAgreeWithSlerpSegmentAndKeepSigns) {
  const RandomKeys k(12, 5);
  const std::vector<Q> keys = k.continuous();
  const SegmentPath path(k.times.data(), keys, InterpolationMethod::slerp);
  std::vector<double> x;
  for (double t = k.times.front() - 1.0; t < k.times.back() + 1.0; t += 0.0913) x.push_back(t);
  for (const auto lanes : {batch::SlerpLanes::vector, batch::SlerpLanes::portable}) {
    std::vector<double> out(4 * x.size());
    sample_path(path, k.times.data(), x.data(), x.size(), nullptr, true, lanes, out.data());
    std::size_t seg = 0;
    for (std::size_t s = 0; s < x.size(); ++s) {
      const Q q = Eigen::Map<const Q>(&out[4 * s]);
      if (s > 0) {
        EXPECT_GE(q.dot(Eigen::Map<const Q>(&out[4 * (s - 1)])), 0.0);
      }
      const double t = std::clamp(x[s], k.times.front(), k.times.back());
      seg = segment_of(k.times, t, seg);
      const double u = segment_fraction(t, k.times[seg], k.times[seg + 1]);
      EXPECT_TRUE(oktest::same_rotation<double>(q, path(seg, u), 1e-15)) << "t " << x[s];
    }
  }
}

}  // namespace
