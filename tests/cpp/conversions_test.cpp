// Conversions between quaternions, rotation matrices, axis–angle and the exponential map, in
// float and double, over the hard fixtures of test_support.hpp.
#include "orientkit/quaternion.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::near;
using oktest::same_rotation;
using oktest::ulps;

OKTEST_SCALAR_SUITE(Conversions);

// ---------------------------------------------------------------------------------------------
// quaternion <-> matrix

// quat -> matrix -> quat reproduces q up to sign with w >= 0, including exact half turns about
// coordinate and diagonal axes and rotations within 1e-6 of π (Shepperd's pivot keeps the error
// at a few ulps there; the trace-only formula loses about half the digits of the axis).
TYPED_TEST(Conversions, MatrixRoundTrip) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    const Mat3<S> m = matrix_from_quat(q);
    const Quat<S> back = quat_from_matrix(m);
    EXPECT_GE(back[0], S(0));
    EXPECT_NEAR(back.norm(), S(1), ulps<S>(4));
    EXPECT_TRUE(same_rotation(back, q, ulps<S>(16)));
    EXPECT_TRUE(near(matrix_from_quat(back), m, ulps<S>(16)));
    // The sign is the one with w >= 0, whenever w is not within rounding of zero.
    if (std::abs(q[0]) > ulps<S>(64)) {
      EXPECT_TRUE(near(back, Quat<S>(q[0] < 0 ? -q : q), ulps<S>(16)));
    }
  }
}

// Hand-built half-turn matrices 2 n n^T - I (exact entries) and the identity.
TYPED_TEST(Conversions, MatrixExactHalfTurns) {
  using S = TypeParam;
  EXPECT_EQ(quat_from_matrix<S>(Mat3<S>::Identity()), Quat<S>(1, 0, 0, 0));
  for (const Vec3<S>& axis :
       {Vec3<S>(1, 0, 0), Vec3<S>(0, 1, 0), Vec3<S>(0, 0, 1), Vec3<S>(1, 1, 0), Vec3<S>(1, -1, 0),
        Vec3<S>(0, 1, 1), Vec3<S>(-1, 0, 1), Vec3<S>(1, 1, 1), Vec3<S>(1, -1, 1)}) {
    SCOPED_TRACE(::testing::Message() << "axis " << axis.transpose());
    const Vec3<S> n = axis.normalized();
    // 2 a a^T / |a|^2 - I: entries exactly 0 and ±1 for |a|^2 = 1, 2; ±1/3, ±2/3 for |a|^2 = 3.
    const Mat3<S> m = (S(2) / axis.squaredNorm()) * axis * axis.transpose() - Mat3<S>::Identity();
    const Quat<S> q = quat_from_matrix(m);
    EXPECT_GE(q[0], S(0));
    EXPECT_NEAR(q[0], S(0), ulps<S>(4));
    EXPECT_TRUE(same_rotation(q, make_quat<S>(0, n), ulps<S>(8)));
  }
}

// Within 1e-6 of π the scalar part is sin(δ/2) ≈ δ/2, a tiny number that must come out with
// an absolute error of a few ulps, and the axis must be exact to a few ulps.
TYPED_TEST(Conversions, ShepperdRobustNearPi) {
  using S = TypeParam;
  const double pi = 3.141592653589793238462643383279502884;
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1),
        Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(-2, 1, 3)}) {
    for (double delta : {1e-6, 3e-7, 1e-9, 0.0, -1e-9, -1e-6}) {
      SCOPED_TRACE(::testing::Message() << "axis " << axis.transpose() << " delta " << delta);
      // The matrix is formed in double (Rodrigues) and rounded to S: an independent input.
      const Eigen::Matrix3d md = Eigen::AngleAxisd(pi - delta, axis.normalized()).matrix();
      const Quat<S> q = quat_from_matrix<S>(md.cast<S>());
      const Eigen::Vector4d expect = oktest::fixture_aa(axis, pi - delta);
      const Eigen::Vector4d e = expect[0] < 0 ? Eigen::Vector4d(-expect) : expect;
      EXPECT_GE(q[0], S(0));
      EXPECT_NEAR(q[0], S(e[0]), ulps<S>(8));
      EXPECT_TRUE(same_rotation(q, e.cast<S>().eval(), ulps<S>(8)));
    }
  }
}

// ---------------------------------------------------------------------------------------------
// axis–angle

TYPED_TEST(Conversions, AxisAngleClosedForms) {
  using S = TypeParam;
  // Eq. 2.29 with a non-unit axis: the axis is normalized.
  const S r = std::sqrt(S(0.5));
  EXPECT_TRUE(
      near(quat_from_axis_angle<S>(Vec3<S>(0, 0, 2), kPi<S> / 2), Quat<S>(r, 0, 0, r), ulps<S>(2)));
  EXPECT_TRUE(near(quat_from_axis_angle<S>(Vec3<S>(0, -3, 0), kPi<S>),
                   Quat<S>(std::cos(kPi<S> / 2), 0, -1, 0), ulps<S>(2)));
  Vec3<S> axis;
  S angle;
  // The identity (either sign) gives axis (1, 0, 0) and angle 0, exactly.
  for (const Quat<S>& id : {Quat<S>(1, 0, 0, 0), Quat<S>(-1, 0, 0, 0), Quat<S>(S(2.5), 0, 0, 0)}) {
    axis_angle_from_quat(id, axis, angle);
    EXPECT_EQ(axis, Vec3<S>(1, 0, 0));
    EXPECT_EQ(angle, S(0));
  }
  const Vec3<S> n = Vec3<S>(1, 2, 3).normalized();
  // Angle 2.5 about n; -1 about n is 1 about -n; 2π - 0.7 about n is 0.7 about -n.
  axis_angle_from_quat(oktest::eq229<S>(n, S(2.5)), axis, angle);
  EXPECT_TRUE(near(axis, n, ulps<S>(8)));
  EXPECT_NEAR(angle, S(2.5), ulps<S>(8));
  axis_angle_from_quat(oktest::eq229<S>(n, S(-1)), axis, angle);
  EXPECT_TRUE(near(axis, Vec3<S>(-n), ulps<S>(8)));
  EXPECT_NEAR(angle, S(1), ulps<S>(8));
  axis_angle_from_quat(oktest::eq229<S>(n, S(2) * kPi<S> - S(0.7)), axis, angle);
  EXPECT_TRUE(near(axis, Vec3<S>(-n), ulps<S>(16)));
  EXPECT_NEAR(angle, S(0.7), ulps<S>(32));
  // A 1e-8 rotation keeps full relative precision in both the angle and the axis.
  axis_angle_from_quat(oktest::eq229<S>(n, S(1e-8)), axis, angle);
  EXPECT_TRUE(near(axis, n, ulps<S>(8)));
  EXPECT_NEAR(angle, S(1e-8), S(1e-8) * ulps<S>(8));
  // Scale does not matter.
  axis_angle_from_quat<S>(S(40) * oktest::eq229<S>(n, S(0.3)), axis, angle);
  EXPECT_NEAR(angle, S(0.3), ulps<S>(8));
}

TYPED_TEST(Conversions, AxisAngleRoundTrip) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    Vec3<S> axis;
    S angle;
    axis_angle_from_quat(q, axis, angle);
    EXPECT_NEAR(axis.norm(), S(1), ulps<S>(4));
    EXPECT_GE(angle, S(0));
    EXPECT_LE(angle, kPi<S>);
    EXPECT_TRUE(same_rotation(quat_from_axis_angle(axis, angle), q, ulps<S>(16)));
    // Independent oracle: Eigen's AngleAxis matrix of the returned pair.
    EXPECT_TRUE(near(oktest::eigen_matrix(axis, angle), matrix_from_quat(q), ulps<S>(32)));
  }
}

// ---------------------------------------------------------------------------------------------
// exponential map

TYPED_TEST(Conversions, ExpmapTinyVectorsAreExact) {
  using S = TypeParam;
  EXPECT_EQ(quat_from_expmap<S>(Vec3<S>::Zero()), Quat<S>(1, 0, 0, 0));
  EXPECT_EQ(expmap_from_quat<S>(Quat<S>(1, 0, 0, 0)), Vec3<S>::Zero());
  EXPECT_EQ(expmap_from_quat<S>(Quat<S>(-1, 0, 0, 0)), Vec3<S>::Zero());
  for (const Vec3<S>& v : {Vec3<S>(S(1e-8), 0, 0), Vec3<S>(S(1e-8), S(-2e-8), S(3e-8)),
                           Vec3<S>(0, S(-1e-12), 0), Vec3<S>(S(1e-30), S(1e-30), S(-1e-30))}) {
    SCOPED_TRACE(::testing::Message() << "v " << v.transpose());
    const Quat<S> q = quat_from_expmap(v);
    EXPECT_NEAR(q[0], S(1), ulps<S>(1));
    // Relative accuracy in the vector part: q ≈ [1, v/2].
    EXPECT_TRUE(near(quat_vec(q), Vec3<S>(v / S(2)), v.stableNorm() * ulps<S>(2)));
    // Back again, with relative accuracy (even where float's |v|^2 would underflow).
    EXPECT_TRUE(near(expmap_from_quat(q), v, v.stableNorm() * ulps<S>(4)));
  }
}

// The series branch (|v| < 0.01) and the sin branch agree with Eq. 2.29 on both sides of the
// switch.
TYPED_TEST(Conversions, ExpmapMatchesAxisAngleAcrossSeriesSwitch) {
  using S = TypeParam;
  const Vec3<S> n = Vec3<S>(S(0.3), S(-0.5), S(0.8)).normalized();
  for (S theta : {S(1e-5), S(0.005), S(0.0099999), S(0.01), S(0.0100001), S(0.02), S(1), S(2.5),
                  kPi<S> - S(1e-6), kPi<S>}) {
    SCOPED_TRACE(theta);
    EXPECT_TRUE(near(quat_from_expmap<S>(theta * n), oktest::eq229<S>(n, theta), ulps<S>(4)));
  }
}

TYPED_TEST(Conversions, ExpmapRoundTripWithinPi) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    const Vec3<S> v = expmap_from_quat(q);
    EXPECT_LE(v.norm(), kPi<S> * (S(1) + ulps<S>(4)));
    EXPECT_TRUE(same_rotation(quat_from_expmap(v), q, ulps<S>(16)));
    // |v| is the rotation angle, v/|v| the axis (compare with axis_angle_from_quat).
    Vec3<S> axis;
    S angle;
    axis_angle_from_quat(q, axis, angle);
    EXPECT_NEAR(v.norm(), angle, ulps<S>(16));
    if (angle > S(0)) {
      EXPECT_TRUE(near(v, Vec3<S>(angle * axis), ulps<S>(16)));
    }
  }
}

// A vector longer than π is the same rotation as the shorter vector |v| - 2π along the same
// direction; expmap_from_quat returns that shorter vector.
TYPED_TEST(Conversions, ExpmapLongerThanPiIsSameRotation) {
  using S = TypeParam;
  const Vec3<S> n = Vec3<S>(1, -2, 2) / S(3);
  const S two_pi = S(2) * kPi<S>;
  struct Case {
    S length;
    S wrapped;  // equivalent signed length in [-π, π]
  };
  for (const Case& c :
       {Case{kPi<S> + S(0.5), S(0.5) - kPi<S>}, Case{two_pi - S(0.1), S(-0.1)}, Case{two_pi, S(0)},
        Case{two_pi + S(0.3), S(0.3)}, Case{S(2) * two_pi + S(0.3), S(0.3)},
        Case{S(3) * kPi<S> - S(1), kPi<S> - S(1)}}) {
    SCOPED_TRACE(c.length);
    const Quat<S> q = quat_from_expmap<S>(c.length * n);
    EXPECT_NEAR(q.norm(), S(1), ulps<S>(4));
    const S tol = ulps<S>(16) * (S(1) + c.length);
    EXPECT_TRUE(same_rotation(q, oktest::eq229<S>(n, c.length), tol));
    EXPECT_TRUE(same_rotation(q, quat_from_expmap<S>(c.wrapped * n), tol));
    EXPECT_TRUE(near(expmap_from_quat(q), Vec3<S>(c.wrapped * n), tol));
  }
}

// quat_log / quat_exp (used by squad): log [cos a, sin a n] = a n for a in [0, π/2], and exp
// inverts it.
TYPED_TEST(Conversions, LogExpInverse) {
  using S = TypeParam;
  const Vec3<S> n = Vec3<S>(2, 1, -2) / S(3);
  for (S a : {S(0), S(1e-8), S(0.25), S(1), kPi<S> / 2}) {
    SCOPED_TRACE(a);
    const Quat<S> u = make_quat<S>(std::cos(a), std::sin(a) * n);
    EXPECT_TRUE(near(quat_log(u), Vec3<S>(a * n), ulps<S>(4)));
    EXPECT_TRUE(near(quat_exp<S>(a * n), u, ulps<S>(4)));
  }
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    Quat<S> u = oktest::to_quat<S>(f.q);
    if (u[0] < 0) u = -u;
    const Vec3<S> l = quat_log(u);
    EXPECT_LE(l.norm(), kPi<S> / 2 * (S(1) + ulps<S>(4)));
    EXPECT_TRUE(near(quat_exp(l), u, ulps<S>(8)));
  }
}

// Magnitudes where a plain |v|^2 under- or overflows (float: 1e-30, 1e30; double: 1e-170,
// 1e170): tiny rotation vectors and axis-angle vector parts keep full relative accuracy; huge
// expmap vectors still give a finite unit quaternion.
TYPED_TEST(Conversions, ExtremeMagnitudes) {
  using S = TypeParam;
  const bool is_float = sizeof(S) == sizeof(float);
  const S tiny = is_float ? S(1e-30) : S(1e-170), huge = is_float ? S(1e30) : S(1e170);
  const Vec3<S> n = Vec3<S>(2, -1, 2) / S(3);
  const Vec3<S> v = tiny * n;
  const Quat<S> q = quat_from_expmap(v);
  EXPECT_EQ(q[0], S(1));
  EXPECT_TRUE(near(quat_vec(q), Vec3<S>(v / S(2)), tiny * ulps<S>(2)));
  EXPECT_TRUE(near(expmap_from_quat(q), v, tiny * ulps<S>(4)));
  Vec3<S> axis;
  S angle;
  axis_angle_from_quat(q, axis, angle);
  EXPECT_TRUE(near(axis, n, ulps<S>(4)));
  EXPECT_NEAR(angle, tiny, tiny * ulps<S>(4));
  EXPECT_TRUE(near(quat_log(q), Vec3<S>(v / S(2)), tiny * ulps<S>(4)));
  const Quat<S> big = quat_from_expmap<S>(huge * n);
  ASSERT_TRUE(big.allFinite());
  EXPECT_NEAR(big.norm(), S(1), ulps<S>(4));
  // Its rotation axis is still ±n (whatever angle sin/cos of a huge argument give).
  const Vec3<S> bv = quat_vec(big);
  if (bv.norm() > ulps<S>(64)) {
    EXPECT_LE(bv.normalized().cross(n).norm(), ulps<S>(64));
  }
}

}  // namespace
