// Interpolation of orientations: slerp, nlerp, make_continuous, squad, axis–angle
// interpolation (textbook Fig. 2.22) and the segment search, in float and double.
#include "orientkit/interpolation.hpp"

#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::near;
using oktest::rotation_angle_between;
using oktest::same_rotation;
using oktest::ulps;

OKTEST_SCALAR_SUITE(Interpolation);

/// Consecutive fixture pairs, plus pairs with an antipodal sign and a non-unit scale.
template <class S>
std::vector<std::pair<Quat<S>, Quat<S>>> key_pairs() {
  const auto fx = oktest::rotation_fixtures();
  std::vector<std::pair<Quat<S>, Quat<S>>> pairs;
  for (size_t n = 0; n + 1 < fx.size(); ++n) {
    const Quat<S> a = oktest::to_quat<S>(fx[n].q), b = oktest::to_quat<S>(fx[n + 1].q);
    pairs.emplace_back(a, b);
    pairs.emplace_back(a, Quat<S>(S(-2.5) * b));
  }
  return pairs;
}

const double kTs[] = {0.0, 0.1, 0.25, 1.0 / 3.0, 0.5, 0.8, 0.999, 1.0};

// ---------------------------------------------------------------------------------------------
// slerp

TYPED_TEST(Interpolation, SlerpEndPoints) {
  using S = TypeParam;
  for (const auto& [a, b] : key_pairs<S>()) {
    SCOPED_TRACE(::testing::Message() << a.transpose() << " -> " << b.transpose());
    const Quat<S> u0 = quat_normalize(a);
    Quat<S> u1 = quat_normalize(b);
    if (u0.dot(u1) < S(0)) u1 = -u1;
    EXPECT_TRUE(near(slerp(a, b, S(0)), u0, ulps<S>(8)));
    EXPECT_TRUE(near(slerp(a, b, S(1)), u1, ulps<S>(8)));
  }
}

// Constant angular speed on the great circle: the rotation angle from q0 to slerp(t) is t θ and
// from slerp(t) to q1 is (1 - t) θ, where θ is the angle between the keys; and slerp(t) is the
// closed form q0 · QuatRot(t θ, axis of q0^-1 q1).
TYPED_TEST(Interpolation, SlerpConstantAngularSpeed) {
  using S = TypeParam;
  for (const auto& [a, b] : key_pairs<S>()) {
    SCOPED_TRACE(::testing::Message() << a.transpose() << " -> " << b.transpose());
    const Quat<S> u0 = quat_normalize(a), u1 = quat_normalize(b);
    const S theta = rotation_angle_between(u0, u1);
    Vec3<S> axis;
    S rel_angle;
    Quat<S> rel = quat_multiply(quat_conjugate(u0), u1);
    axis_angle_from_quat(rel, axis, rel_angle);
    for (double td : kTs) {
      const S t = static_cast<S>(td);
      const Quat<S> q = slerp(a, b, t);
      EXPECT_NEAR(q.norm(), S(1), ulps<S>(8));
      EXPECT_NEAR(rotation_angle_between(u0, q), t * theta, ulps<S>(64));
      EXPECT_NEAR(rotation_angle_between(q, u1), (S(1) - t) * theta, ulps<S>(64));
      EXPECT_TRUE(same_rotation(q, quat_multiply(u0, quat_from_axis_angle(axis, t * rel_angle)),
                                ulps<S>(32)));
    }
  }
}

// Shortest path: keys with q0·q1 < 0 are flipped; shortest=false goes the long way.
//   q0 = 1, q1 = -QuatRot(2, z) = QuatRot(2 - 2π, z).
//   shortest:  slerp(t) = QuatRot(2t, z)           (the 2 rad way round)
//   long way:  slerp(t) = QuatRot(-2t(π - 1), z)   (the 2π - 2 rad way round)
TYPED_TEST(Interpolation, SlerpShortestPathAndLongWay) {
  using S = TypeParam;
  const Vec3<S> z = Vec3<S>::UnitZ();
  const Quat<S> q0 = quat_identity<S>();
  const Quat<S> q1 = -oktest::eq229<S>(z, S(2));
  ASSERT_LT(q0.dot(q1), S(0));
  for (double td : kTs) {
    const S t = static_cast<S>(td);
    SCOPED_TRACE(t);
    EXPECT_TRUE(near(slerp(q0, q1, t), oktest::eq229<S>(z, S(2) * t), ulps<S>(16)));
    EXPECT_TRUE(near(slerp(q0, q1, t, true), slerp(q0, Quat<S>(-q1), t, true), ulps<S>(4)));
    EXPECT_TRUE(near(slerp(q0, q1, t, false), oktest::eq229<S>(z, S(-2) * t * (kPi<S> - S(1))),
                     ulps<S>(16)));
  }
  // The two halfway points are +1 rad and -(π - 1) rad about z: π rad apart.
  EXPECT_NEAR(rotation_angle_between(slerp(q0, q1, S(0.5)), slerp(q0, q1, S(0.5), false)), kPi<S>,
              ulps<S>(64));
}

TYPED_TEST(Interpolation, SlerpIdenticalKeys) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    for (double td : kTs) {
      const S t = static_cast<S>(td);
      EXPECT_TRUE(near(slerp(q, q, t), q, ulps<S>(4)));
      EXPECT_TRUE(near(slerp<S>(q, S(3) * q, t), q, ulps<S>(4)));
      EXPECT_TRUE(near(slerp(q, q, t, false), q, ulps<S>(4)));
      // -q is q: with the shortest path it is flipped onto q.
      EXPECT_TRUE(near(slerp<S>(q, -q, t), q, ulps<S>(4)));
    }
    // Keys 1e-6 rad apart (the nlerp branch in float, the trigonometric one in double): the
    // midpoint is still the 5e-7 rad turn.
    const Quat<S> r = quat_multiply(q, oktest::eq229<S>(Vec3<S>(1, 1, 0), S(1e-6)));
    EXPECT_TRUE(same_rotation(slerp(q, r, S(0.5)),
                              quat_multiply(q, oktest::eq229<S>(Vec3<S>(1, 1, 0), S(5e-7))),
                              ulps<S>(8)));
  }
}

// Antipodal keys with shortest=false (q1 = -q0: the same rotation, a full 2π turn apart) have
// no unique great circle; the result must still be a unit quaternion moving at constant speed
// from q0 to -q0, never NaN.
TYPED_TEST(Interpolation, SlerpAntipodalKeysLongWay) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    for (double td : kTs) {
      const S t = static_cast<S>(td);
      const Quat<S> r = slerp<S>(q, -q, t, false);
      ASSERT_TRUE(r.allFinite());
      EXPECT_NEAR(r.norm(), S(1), ulps<S>(8));
      // Quaternion angle t π from q0: the dot product is cos(t π).
      EXPECT_NEAR(r.dot(q), std::cos(t * kPi<S>), ulps<S>(16));
    }
    EXPECT_TRUE(near(slerp<S>(q, -q, S(0), false), q, ulps<S>(4)));
    EXPECT_TRUE(near(slerp<S>(q, -q, S(1), false), Quat<S>(-q), ulps<S>(4)));
  }
}

// ---------------------------------------------------------------------------------------------
// nlerp

// nlerp is unit, hits the end points, stays on the short arc between the keys (the angles to
// the two keys add up to the angle between them), agrees with slerp at t = 1/2, and is monotone.
TYPED_TEST(Interpolation, NlerpUnitOnTheShortArc) {
  using S = TypeParam;
  for (const auto& [a, b] : key_pairs<S>()) {
    SCOPED_TRACE(::testing::Message() << a.transpose() << " -> " << b.transpose());
    const Quat<S> u0 = quat_normalize(a), u1 = quat_normalize(b);
    const S theta = rotation_angle_between(u0, u1);
    S previous = S(-1);
    for (double td : kTs) {
      const S t = static_cast<S>(td);
      const Quat<S> q = nlerp(a, b, t);
      EXPECT_NEAR(q.norm(), S(1), ulps<S>(4));
      const S d0 = rotation_angle_between(u0, q), d1 = rotation_angle_between(q, u1);
      EXPECT_NEAR(d0 + d1, theta, ulps<S>(64));
      EXPECT_GE(d0, previous - ulps<S>(64));
      previous = d0;
      // The sign of a key does not matter (unless q0·q1 = 0: then both arcs are a half turn).
      if (std::abs(u0.dot(u1)) > ulps<S>(64)) {
        EXPECT_TRUE(same_rotation(q, nlerp<S>(a, -b, t), ulps<S>(8)));
      }
    }
    EXPECT_TRUE(same_rotation(nlerp(a, b, S(0)), u0, ulps<S>(4)));
    EXPECT_TRUE(same_rotation(nlerp(a, b, S(1)), u1, ulps<S>(4)));
    EXPECT_TRUE(same_rotation(nlerp(a, b, S(0.5)), slerp(a, b, S(0.5)), ulps<S>(16)));
  }
  // Closed form: nlerp(1, QuatRot(90°, z), 1/4) is 3/4 [1, 0, 0, 0] + 1/4 [c, 0, 0, c] normalized,
  // c = cos 45°.
  const S c = std::sqrt(S(0.5));
  const Quat<S> expect = Quat<S>(S(0.75) + S(0.25) * c, 0, 0, S(0.25) * c).normalized();
  EXPECT_TRUE(near(nlerp(quat_identity<S>(), Quat<S>(c, 0, 0, c), S(0.25)), expect, ulps<S>(4)));
}

// ---------------------------------------------------------------------------------------------
// make_continuous

TYPED_TEST(Interpolation, MakeContinuousFlipsSigns) {
  using S = TypeParam;
  // A slow z spin sampled every 50°: consecutive samples are close, but the stored signs
  // alternate and the third sample is past 180° (w < 0 in the continuous sequence).
  std::vector<Quat<S>> continuous, stored;
  for (int i = 0; i < 12; ++i) {
    continuous.push_back(oktest::eq229<S>(Vec3<S>::UnitZ(), S(50) * S(i) * kPi<S> / S(180)));
    Quat<S> q = continuous.back();
    if (q[0] < S(0)) q = -q;  // as if read back from a w >= 0 source
    if (i % 2 == 1) q = -q;   // and flipped again every other key
    stored.push_back(q);
  }
  make_continuous(stored.data(), stored.size());
  for (size_t i = 0; i < stored.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_TRUE(near(stored[i], continuous[i], S(0)));
    if (i > 0) {
      EXPECT_GE(stored[i - 1].dot(stored[i]), S(0));
    }
  }
  // Nothing to do for 0 or 1 elements.
  make_continuous<S>(nullptr, 0);
  Quat<S> one = -quat_identity<S>();
  make_continuous(&one, 1);
  EXPECT_EQ(one, Quat<S>(-1, 0, 0, 0));
}

// ---------------------------------------------------------------------------------------------
// squad

/// Unit, sign-continuous keys at non-uniform times, turning about changing axes.
template <class S>
struct SquadKeys {
  std::vector<double> t = {0.0, 0.4, 1.7, 2.0, 3.5, 3.6};
  std::vector<Quat<S>> q;
  std::vector<Quat<S>> a, b;
  explicit SquadKeys(double turn_scale = 1.0) {
    const double data[][4] = {{0.0, 1, 0, 0},  {0.9, 1, 0.2, 0}, {2.1, 0.3, 1, -0.5},
                              {2.6, 0, 1, -1}, {0.4, -1, 0, 2},  {0.5, -1, 0.1, 2}};
    Quat<S> prev = quat_identity<S>();
    for (const auto& d : data) {
      Quat<S> k = quat_multiply(prev, oktest::eq229<S>(Vec3<S>(S(d[1]), S(d[2]), S(d[3])),
                                                       static_cast<S>(turn_scale * d[0])));
      k.normalize();
      q.push_back(k);
      prev = k;
    }
    make_continuous(q.data(), q.size());
    a.resize(q.size());
    b.resize(q.size());
    squad_controls(t.data(), q.data(), q.size(), a.data(), b.data());
  }
  /// The piecewise squad curve at time x (x inside [t0, t_last]), evaluated in double from the
  /// S-precision keys and control points, and the segment it came from (`seg` forces one).
  Quat<double> at(double x, int seg) const {
    const size_t i = static_cast<size_t>(seg);
    const double u = (x - t[i]) / (t[i + 1] - t[i]);
    return squad<double>(q[i].template cast<double>(), a[i].template cast<double>(),
                         b[i + 1].template cast<double>(), q[i + 1].template cast<double>(), u);
  }
};

TYPED_TEST(Interpolation, SquadPassesThroughKeys) {
  using S = TypeParam;
  const SquadKeys<S> k;
  const size_t n = k.q.size();
  EXPECT_EQ(k.a[0], k.q[0]);
  EXPECT_EQ(k.b[n - 1], k.q[n - 1]);
  for (size_t i = 0; i + 1 < n; ++i) {
    SCOPED_TRACE(i);
    EXPECT_TRUE(near(squad(k.q[i], k.a[i], k.b[i + 1], k.q[i + 1], S(0)), k.q[i], ulps<S>(8)));
    EXPECT_TRUE(near(squad(k.q[i], k.a[i], k.b[i + 1], k.q[i + 1], S(1)), k.q[i + 1], ulps<S>(8)));
    EXPECT_NEAR(k.a[i].norm(), S(1), ulps<S>(8));
    EXPECT_NEAR(k.b[i + 1].norm(), S(1), ulps<S>(8));
    // The S-precision evaluation agrees with the double one inside the segment.
    for (double u : {0.2, 0.5, 0.9}) {
      const Quat<S> qs = squad(k.q[i], k.a[i], k.b[i + 1], k.q[i + 1], static_cast<S>(u));
      EXPECT_NEAR(qs.norm(), S(1), ulps<S>(8));
      const double x = k.t[i] + u * (k.t[i + 1] - k.t[i]);
      EXPECT_TRUE(
          same_rotation(qs, k.at(x, static_cast<int>(i)).template cast<S>().eval(), ulps<S>(64)));
    }
  }
}

/// Body angular velocity 2 q^-1 dq/dt from second-order one-sided differences at time x;
/// `side` is -1 (from the left segment) or +1 (from the right one).
template <class S>
Eigen::Vector3d angular_velocity(const SquadKeys<S>& k, size_t key, int side) {
  const double x = k.t[key], h = 1e-5 * side;
  const int seg = side < 0 ? static_cast<int>(key) - 1 : static_cast<int>(key);
  const Quat<double> q0 = k.at(x, seg), q1 = k.at(x + h, seg), q2 = k.at(x + 2 * h, seg);
  const Quat<double> dq = (-3.0 * q0 + 4.0 * q1 - q2) / (2.0 * h);
  return 2.0 * quat_vec(quat_multiply(quat_conjugate(q0), dq));
}

// C¹ at the interior keys with non-uniform key times: the angular velocity from both sides
// agrees. It equals 2 T_i, Bessel's tangent of the log points, where both control offsets
// (h_i T_i - L_i)/2 and (L_{i-1} - h_{i-1} T_i)/2 are within π/2; elsewhere squad_controls
// shortens T_i, so the velocity is 2 λ T_i with 0 < λ < 1 (keys 2 to 4 of this set: large
// turns between unevenly spaced keys).
template <class S>
void check_squad_c1(const SquadKeys<S>& k, int expect_shortened) {
  // Control points rounded to float perturb the end tangents by ~1e-7 / h.
  const double tol = sizeof(S) == sizeof(float) ? 2e-5 : 1e-7;
  int shortened = 0;
  for (size_t i = 1; i + 1 < k.q.size(); ++i) {
    SCOPED_TRACE(i);
    const Eigen::Vector3d left = angular_velocity(k, i, -1), right = angular_velocity(k, i, +1);
    EXPECT_GT(left.norm(), 0.1);
    EXPECT_TRUE(near(left, right, tol * (1.0 + left.norm())));
    // Bessel's tangent from the keys.
    auto log_rel = [&](size_t j) {
      const Quat<double> qj = k.q[j].template cast<double>();
      const Quat<double> qk = k.q[j + 1].template cast<double>();
      return quat_log<double>(quat_multiply(quat_conjugate(qj), qk));
    };
    const double h0 = k.t[i] - k.t[i - 1], h1 = k.t[i + 1] - k.t[i];
    const Eigen::Vector3d l_prev = log_rel(i - 1), l_next = log_rel(i);
    const Eigen::Vector3d tangent = (h1 / h0 * l_prev + h0 / h1 * l_next) / (h0 + h1);
    const double quarter = kPi<double> / 2;
    const bool fits = ((h1 * tangent - l_next) / 2).norm() <= quarter &&
                      ((l_prev - h0 * tangent) / 2).norm() <= quarter;
    if (fits) {
      EXPECT_TRUE(near(left, Eigen::Vector3d(2.0 * tangent), tol * (1.0 + left.norm())));
    } else {
      ++shortened;
      EXPECT_LE(left.cross(tangent).norm(), tol * left.norm() * tangent.norm());
      EXPECT_GT(left.dot(tangent), 0.0);
      EXPECT_LT(left.norm(), 2.0 * tangent.norm());
    }
  }
  EXPECT_EQ(shortened, expect_shortened);
}

TYPED_TEST(Interpolation, SquadIsC1AtInteriorKeysWithNonUniformTimes) {
  using S = TypeParam;
  {
    SCOPED_TRACE("turns up to 2.6 rad: key 1 keeps Bessel's tangent, keys 2-4 are shortened");
    check_squad_c1(SquadKeys<S>(1.0), 3);
  }
  {
    SCOPED_TRACE("turns scaled by 1/4: Bessel's tangent at every interior key");
    check_squad_c1(SquadKeys<S>(0.25), 0);
  }
}

// The control points stay within a quarter turn of their key: |log(q_i^-1 a_i)| <= π/2 and
// |log(q_i^-1 b_i)| <= π/2 (the condition under which the tangent formula above holds).
TYPED_TEST(Interpolation, SquadControlOffsetsWithinQuarterTurn) {
  using S = TypeParam;
  const SquadKeys<S> k;
  for (size_t i = 1; i + 1 < k.q.size(); ++i) {
    SCOPED_TRACE(i);
    const S lim = kPi<S> / 2 * (S(1) + ulps<S>(64));
    EXPECT_LE(rotation_angle_between(k.q[i], k.a[i]) / 2, lim);
    EXPECT_LE(rotation_angle_between(k.q[i], k.b[i]) / 2, lim);
    EXPECT_GE(k.q[i].dot(k.a[i]), -ulps<S>(64));
    EXPECT_GE(k.q[i].dot(k.b[i]), -ulps<S>(64));
  }
}

// The C¹ check above can fail: Shoemake's uniform-spacing control points used with the same
// non-uniform times give angular velocities that differ by the ratio of the segment lengths.
TYPED_TEST(Interpolation, SquadC1CheckDetectsUniformControlsOnNonUniformTimes) {
  using S = TypeParam;
  SquadKeys<S> k;
  for (size_t i = 1; i + 1 < k.q.size(); ++i) {
    const Vec3<S> l_prev = quat_log<S>(quat_multiply(quat_conjugate(k.q[i - 1]), k.q[i]));
    const Vec3<S> l_next = quat_log<S>(quat_multiply(quat_conjugate(k.q[i]), k.q[i + 1]));
    k.a[i] = k.b[i] = quat_multiply(k.q[i], quat_exp<S>((l_prev - l_next) / S(4)));
  }
  // Key 1 sits between segments of length 0.4 and 1.3.
  const Eigen::Vector3d left = angular_velocity(k, 1, -1), right = angular_velocity(k, 1, +1);
  EXPECT_GT((left - right).norm(), 0.5 * left.norm());
}

// With uniform key spacing the control points are Shoemake's: a_i = b_i =
// q_i exp(-(log(q_i^-1 q_{i+1}) + log(q_i^-1 q_{i-1})) / 4).
TYPED_TEST(Interpolation, SquadUniformTimesGiveShoemakeControls) {
  using S = TypeParam;
  SquadKeys<S> k;
  for (size_t i = 0; i < k.t.size(); ++i) k.t[i] = 2.0 + 0.5 * static_cast<double>(i);
  squad_controls(k.t.data(), k.q.data(), k.q.size(), k.a.data(), k.b.data());
  for (size_t i = 1; i + 1 < k.q.size(); ++i) {
    SCOPED_TRACE(i);
    const Vec3<S> to_next = quat_log<S>(quat_multiply(quat_conjugate(k.q[i]), k.q[i + 1]));
    const Vec3<S> to_prev = quat_log<S>(quat_multiply(quat_conjugate(k.q[i]), k.q[i - 1]));
    const Quat<S> s = quat_multiply(k.q[i], quat_exp<S>(-(to_next + to_prev) / S(4)));
    EXPECT_TRUE(near(k.a[i], s, ulps<S>(32)));
    EXPECT_TRUE(near(k.b[i], s, ulps<S>(32)));
  }
}

// Keys on one great circle at constant angular speed, non-uniform times: every control point is
// its key, and the squad curve is exactly the constant-speed turn QuatRot(ω t, axis).
TYPED_TEST(Interpolation, SquadReproducesConstantSpeedTurn) {
  using S = TypeParam;
  const Vec3<S> axis = Vec3<S>(1, -2, 2) / S(3);
  const double omega = 0.8;
  const std::vector<double> t = {0.0, 0.3, 1.5, 1.9, 3.0};
  std::vector<Quat<S>> q, a(t.size()), b(t.size());
  for (double ti : t) q.push_back(oktest::eq229<S>(axis, static_cast<S>(omega * ti)));
  squad_controls(t.data(), q.data(), q.size(), a.data(), b.data());
  for (size_t i = 0; i + 1 < t.size(); ++i) {
    EXPECT_TRUE(near(a[i], q[i], ulps<S>(16)));          // a_i leaves key i (a_{n-1} is unused)
    EXPECT_TRUE(near(b[i + 1], q[i + 1], ulps<S>(16)));  // b_i arrives at key i (b_0 unused)
  }
  for (size_t i = 0; i + 1 < t.size(); ++i) {
    for (double u : {0.1, 0.5, 0.75}) {
      const double x = t[i] + u * (t[i + 1] - t[i]);
      SCOPED_TRACE(x);
      EXPECT_TRUE(near(squad(q[i], a[i], b[i + 1], q[i + 1], static_cast<S>(u)),
                       oktest::eq229<S>(axis, static_cast<S>(omega * x)), ulps<S>(32)));
    }
  }
}

// One key: both controls are the key. Two keys: the controls are the keys and squad is slerp.
TYPED_TEST(Interpolation, SquadOneAndTwoKeys) {
  using S = TypeParam;
  const double t[] = {1.0, 2.5};
  const Quat<S> q[] = {oktest::eq229<S>(Vec3<S>(1, 2, 3), S(0.4)),
                       oktest::eq229<S>(Vec3<S>(-1, 0, 1), S(1.9))};
  Quat<S> a[2], b[2];
  squad_controls<S>(t, q, 1, a, b);
  EXPECT_EQ(a[0], q[0]);
  EXPECT_EQ(b[0], q[0]);
  squad_controls<S>(t, q, 2, a, b);
  EXPECT_EQ(a[0], q[0]);
  EXPECT_EQ(b[1], q[1]);
  for (double u : kTs) {
    const S s = static_cast<S>(u);
    EXPECT_TRUE(near(squad(q[0], a[0], b[1], q[1], s), slerp(q[0], q[1], s), ulps<S>(16)));
  }
}

// ---------------------------------------------------------------------------------------------
// axis–angle interpolation (Fig. 2.22)

TYPED_TEST(Interpolation, AxisAngleLerpClosedForms) {
  using S = TypeParam;
  Vec3<S> axis;
  S angle;
  // Same axis (one given non-unit): the axis stays, the angle is interpolated linearly.
  const Vec3<S> n = Vec3<S>(2, -1, 2) / S(3);
  for (double td : kTs) {
    const S t = static_cast<S>(td);
    axis_angle_lerp<S>(n, S(0.3), S(5) * n, S(2.7), t, axis, angle);
    EXPECT_TRUE(near(axis, n, ulps<S>(4)));
    EXPECT_NEAR(angle, S(0.3) + t * S(2.4), ulps<S>(8));
  }
  // Perpendicular axes x and y: the axis turns in the x-y plane by t·90°; at t = 1/2 it is the
  // bisector (1, 1, 0)/√2.
  for (double td : kTs) {
    const S t = static_cast<S>(td);
    SCOPED_TRACE(t);
    axis_angle_lerp<S>(Vec3<S>::UnitX(), S(1), Vec3<S>(0, 3, 0), S(2), t, axis, angle);
    const S phi = t * kPi<S> / S(2);
    EXPECT_TRUE(near(axis, Vec3<S>(std::cos(phi), std::sin(phi), 0), ulps<S>(8)));
    EXPECT_NEAR(angle, S(1) + t, ulps<S>(8));
  }
  axis_angle_lerp<S>(Vec3<S>::UnitX(), S(1), Vec3<S>::UnitY(), S(2), S(0.5), axis, angle);
  EXPECT_TRUE(near(axis, Vec3<S>(1, 1, 0).normalized(), ulps<S>(4)));
  EXPECT_NEAR(angle, S(1.5), ulps<S>(4));
  // General axes: end points, unit axis, and the axis angle grows linearly with t.
  const Vec3<S> a0 = Vec3<S>(1, 2, 3).normalized(), a1 = Vec3<S>(-2, 0.5, 1).normalized();
  const S between = std::acos(a0.dot(a1));
  for (double td : kTs) {
    const S t = static_cast<S>(td);
    axis_angle_lerp<S>(a0, S(0.2), a1, S(-0.4), t, axis, angle);
    EXPECT_NEAR(axis.norm(), S(1), ulps<S>(4));
    EXPECT_NEAR(std::atan2(a0.cross(axis).norm(), a0.dot(axis)), t * between, ulps<S>(32));
    EXPECT_NEAR(std::atan2(axis.cross(a1).norm(), axis.dot(a1)), (S(1) - t) * between, ulps<S>(32));
    // ... staying in the plane of a0 and a1.
    EXPECT_NEAR(axis.dot(a0.cross(a1).normalized()), S(0), ulps<S>(16));
  }
  axis_angle_lerp<S>(a0, S(0.2), a1, S(-0.4), S(1), axis, angle);
  EXPECT_TRUE(near(axis, a1, ulps<S>(8)));
  // Antiparallel axes: some perpendicular turning plane; still a unit axis going from a0 to -a0,
  // perpendicular to both at t = 1/2.
  axis_angle_lerp<S>(a0, S(1), Vec3<S>(-a0), S(1), S(0.5), axis, angle);
  EXPECT_NEAR(axis.norm(), S(1), ulps<S>(4));
  EXPECT_NEAR(axis.dot(a0), S(0), ulps<S>(8));
  axis_angle_lerp<S>(a0, S(1), Vec3<S>(-a0), S(1), S(1), axis, angle);
  EXPECT_TRUE(near(axis, Vec3<S>(-a0), ulps<S>(8)));
}

// ---------------------------------------------------------------------------------------------
// find_segment

TEST(FindSegment, ReturnsTheSegmentHoldingX) {
  const double times[] = {0.0, 1.0, 2.5, 4.0, 10.0};
  const size_t n = 5;
  struct Case {
    double x;
    size_t expect;
  };
  for (const Case& c : {Case{1e-12, 0}, Case{0.5, 0}, Case{1.5, 1}, Case{2.6, 2}, Case{3.99, 2},
                        Case{4.5, 3}, Case{10.0 - 1e-12, 3}}) {
    for (size_t hint = 0; hint < n + 2; ++hint) {
      SCOPED_TRACE(::testing::Message() << "x " << c.x << " hint " << hint);
      EXPECT_EQ(find_segment(times, n, c.x, hint), c.expect);
    }
  }
  // A key time is the end of one segment and the start of the next: either is right.
  for (size_t k = 1; k + 1 < n; ++k) {
    for (size_t hint = 0; hint < n; ++hint) {
      SCOPED_TRACE(::testing::Message() << "key " << k << " hint " << hint);
      const size_t i = find_segment(times, n, times[k], hint);
      ASSERT_LT(i + 1, n);
      EXPECT_LE(times[i], times[k]);
      EXPECT_GE(times[i + 1], times[k]);
    }
  }
  // A sorted sample stream with the previous answer as hint.
  size_t hint = 0;
  for (int s = 1; s < 1000; ++s) {
    const double x = 0.01 * s;
    hint = find_segment(times, n, x, hint);
    ASSERT_LT(hint + 1, n);
    EXPECT_LE(times[hint], x);
    EXPECT_GE(times[hint + 1], x);
  }
  // Two keys: the only segment.
  const double two[] = {-1.0, 3.0};
  EXPECT_EQ(find_segment(two, 2, 0.0, 0), 0u);
  EXPECT_EQ(find_segment(two, 2, 0.0, 7), 0u);
}

}  // namespace
