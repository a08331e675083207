// Quaternion algebra (textbook §2.2.4, Eqs. 2.24–2.33) in float and double.
#include "orientkit/quaternion.hpp"

#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::near;
using oktest::same_rotation;
using oktest::ulps;

OKTEST_SCALAR_SUITE(QuaternionAlgebra);

// Eq. 2.24 by hand: (1 + 2i + 3j + 4k)(5 + 6i + 7j + 8k) = -60 + 12i + 30j + 24k, and the reverse
// order -60 + 20i + 14j + 32k. Small integers: exact in both types.
TYPED_TEST(QuaternionAlgebra, ProductMatchesHandComputedValues) {
  using S = TypeParam;
  const Quat<S> a(1, 2, 3, 4), b(5, 6, 7, 8);
  EXPECT_EQ(quat_multiply(a, b), Quat<S>(-60, 12, 30, 24));
  EXPECT_EQ(quat_multiply(b, a), Quat<S>(-60, 20, 14, 32));
  // A non-integer pair, hand-expanded: [0.5, (1, 0, -1)][2, (0, 3, 0.25)]
  //   s = 0.5*2 - (0 + 0 - 0.25) = 1.25
  //   v = 0.5*(0, 3, 0.25) + 2*(1, 0, -1) + (1, 0, -1) x (0, 3, 0.25)
  //     = (0, 1.5, 0.125) + (2, 0, -2) + (3, -0.25, 3) = (5, 1.25, 1.125)
  EXPECT_EQ(quat_multiply(Quat<S>(S(0.5), 1, 0, -1), Quat<S>(2, 0, 3, S(0.25))),
            Quat<S>(S(1.25), 5, S(1.25), S(1.125)));
}

// Hamilton's rules: i² = j² = k² = ijk = -1, ij = k = -ji, jk = i, ki = j.
TYPED_TEST(QuaternionAlgebra, BasisUnitsFollowHamiltonsRules) {
  using S = TypeParam;
  const Quat<S> one(1, 0, 0, 0), i(0, 1, 0, 0), j(0, 0, 1, 0), k(0, 0, 0, 1);
  EXPECT_EQ(quat_multiply(i, i), Quat<S>(-one));
  EXPECT_EQ(quat_multiply(j, j), Quat<S>(-one));
  EXPECT_EQ(quat_multiply(k, k), Quat<S>(-one));
  EXPECT_EQ(quat_multiply(quat_multiply(i, j), k), Quat<S>(-one));
  EXPECT_EQ(quat_multiply(i, j), k);
  EXPECT_EQ(quat_multiply(j, i), Quat<S>(-k));
  EXPECT_EQ(quat_multiply(j, k), i);
  EXPECT_EQ(quat_multiply(k, i), j);
}

// Eq. 2.25: the product of two orthogonal pure quaternions is their cross product.
TYPED_TEST(QuaternionAlgebra, OrthogonalPureProductIsCrossProduct) {
  using S = TypeParam;
  const Vec3<S> v1(1, 2, 0), v2(-2, 1, 5);  // v1 . v2 = 0
  ASSERT_EQ(v1.dot(v2), S(0));
  const Quat<S> p = quat_multiply(make_quat<S>(0, v1), make_quat<S>(0, v2));
  EXPECT_EQ(p, Quat<S>(0, 10, -5, 5));
  EXPECT_EQ(quat_vec(p), v1.cross(v2));
}

TYPED_TEST(QuaternionAlgebra, ProductIsAssociative) {
  using S = TypeParam;
  const auto fx = oktest::rotation_fixtures();
  for (size_t n = 0; n + 2 < fx.size(); ++n) {
    SCOPED_TRACE(fx[n].name + " " + fx[n + 1].name + " " + fx[n + 2].name);
    // Non-unit factors: associativity is an algebraic identity, not a rotation property.
    const Quat<S> a = S(2) * oktest::to_quat<S>(fx[n].q);
    const Quat<S> b = S(0.5) * oktest::to_quat<S>(fx[n + 1].q);
    const Quat<S> c = S(3) * oktest::to_quat<S>(fx[n + 2].q);
    EXPECT_TRUE(near(quat_multiply(quat_multiply(a, b), c), quat_multiply(a, quat_multiply(b, c)),
                     ulps<S>(64)));
  }
}

// The product is not commutative: 90° about x then 90° about y, and the other way round.
//   qx(90) qy(90) = [1/2, (1/2, 1/2, 1/2)],  qy(90) qx(90) = [1/2, (1/2, 1/2, -1/2)].
// Rotations about one axis commute.
TYPED_TEST(QuaternionAlgebra, ProductIsNotCommutative) {
  using S = TypeParam;
  const S h = std::sqrt(S(0.5));
  const Quat<S> qx(h, h, 0, 0), qy(h, 0, h, 0);
  const S half = S(0.5);
  EXPECT_TRUE(near(quat_multiply(qx, qy), Quat<S>(half, half, half, half), ulps<S>(4)));
  EXPECT_TRUE(near(quat_multiply(qy, qx), Quat<S>(half, half, half, -half), ulps<S>(4)));
  EXPECT_GT((quat_multiply(qx, qy) - quat_multiply(qy, qx)).norm(), S(0.99));
  const Quat<S> a = oktest::eq229<S>(Vec3<S>(1, 2, 3), S(0.4));
  const Quat<S> b = oktest::eq229<S>(Vec3<S>(1, 2, 3), S(-1.3));
  EXPECT_TRUE(near(quat_multiply(a, b), quat_multiply(b, a), ulps<S>(8)));
  EXPECT_TRUE(near(quat_multiply(a, b), oktest::eq229<S>(Vec3<S>(1, 2, 3), S(-0.9)), ulps<S>(8)));
}

// Eq. 2.26: [1, 0] is the two-sided identity, exactly.
TYPED_TEST(QuaternionAlgebra, IdentityIsExact) {
  using S = TypeParam;
  EXPECT_EQ(quat_identity<S>(), Quat<S>(1, 0, 0, 0));
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = S(1.7) * oktest::to_quat<S>(f.q);
    EXPECT_EQ(quat_multiply(q, quat_identity<S>()), q);
    EXPECT_EQ(quat_multiply(quat_identity<S>(), q), q);
  }
}

// Eq. 2.27: q^-1 = [s, -v] / |q|^2 for a non-unit q, and q q^-1 = q^-1 q = [1, 0].
TYPED_TEST(QuaternionAlgebra, InverseOfNonUnitQuaternion) {
  using S = TypeParam;
  const Quat<S> q(1, 2, 3, 4);  // |q|^2 = 30
  EXPECT_TRUE(near(quat_inverse(q), Quat<S>(1, -2, -3, -4) / S(30), ulps<S>(2) / S(30)));
  EXPECT_TRUE(near(quat_multiply(q, quat_inverse(q)), quat_identity<S>(), ulps<S>(8)));
  EXPECT_TRUE(near(quat_multiply(quat_inverse(q), q), quat_identity<S>(), ulps<S>(8)));
  EXPECT_EQ(quat_conjugate(q), Quat<S>(1, -2, -3, -4));
  for (const auto& f : oktest::rotation_fixtures()) {
    for (S scale : {S(1e-3), S(0.25), S(1), S(7.5), S(1e3)}) {
      SCOPED_TRACE(f.name + " scale " + std::to_string(scale));
      const Quat<S> p = scale * oktest::to_quat<S>(f.q);
      EXPECT_TRUE(near(quat_multiply(p, quat_inverse(p)), quat_identity<S>(), ulps<S>(16)));
      EXPECT_TRUE(near(quat_multiply(quat_inverse(p), p), quat_identity<S>(), ulps<S>(16)));
    }
  }
}

// Eq. 2.28: q / |q|, for magnitudes from 1e-10 to 1e10; the sign is kept.
TYPED_TEST(QuaternionAlgebra, Normalization) {
  using S = TypeParam;
  const S r30 = std::sqrt(S(30));
  EXPECT_TRUE(near(quat_normalize(Quat<S>(1, 2, 3, 4)), Quat<S>(1, 2, 3, 4) / r30, ulps<S>(2)));
  EXPECT_TRUE(near(quat_normalize(Quat<S>(0, 0, -5, 0)), Quat<S>(0, 0, -1, 0), S(0)));
  for (const auto& f : oktest::rotation_fixtures()) {
    const Quat<S> u = oktest::to_quat<S>(f.q);
    for (S scale : {S(1e-10), S(1e-3), S(1), S(42), S(1e10)}) {
      SCOPED_TRACE(f.name + " scale " + std::to_string(scale));
      const Quat<S> n = quat_normalize<S>(scale * u);
      EXPECT_NEAR(n.norm(), S(1), ulps<S>(4));
      EXPECT_TRUE(near(n, u, ulps<S>(4)));
      EXPECT_TRUE(near(quat_normalize<S>(-scale * u), Quat<S>(-n), ulps<S>(4)));
    }
  }
}

// matrix_from_quat against Eigen's own quaternion-to-matrix conversion (an independent oracle),
// and against Eigen::AngleAxis for rotations given by axis and angle.
TYPED_TEST(QuaternionAlgebra, MatrixFromQuatMatchesEigen) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    const Mat3<S> m = matrix_from_quat(q);
    const Mat3<S> oracle = Eigen::Quaternion<S>(q[0], q[1], q[2], q[3]).toRotationMatrix();
    EXPECT_TRUE(near(m, oracle, ulps<S>(8)));
    EXPECT_LE(oktest::orthonormality_error(m), ulps<S>(16));
    EXPECT_NEAR(m.determinant(), S(1), ulps<S>(16));
    // Any non-zero multiple is the same rotation (Eq. 2.30 and the remark after Eq. 2.33).
    EXPECT_TRUE(near(matrix_from_quat<S>(S(-3.5) * q), m, ulps<S>(16)));
  }
  const Vec3<S> axis(S(0.2), S(-0.9), S(0.4));
  for (S angle : {S(0), S(1e-8), S(0.5), S(2), S(3), kPi<S>}) {
    SCOPED_TRACE(angle);
    EXPECT_TRUE(near(matrix_from_quat(oktest::eq229(axis, angle)),
                     oktest::eigen_matrix(axis, angle), ulps<S>(16)));
  }
  // 90° about z maps x to y (right-handed, column vectors).
  const Quat<S> qz = oktest::eq229<S>(Vec3<S>::UnitZ(), kPi<S> / 2);
  EXPECT_TRUE(near(matrix_from_quat(qz) * Vec3<S>::UnitX(), Vec3<S>::UnitY(), ulps<S>(4)));
}

// Eq. 2.31: quat_rotate(q, v) = q [0, v] q^-1 = matrix_from_quat(q) v, any magnitude of q.
TYPED_TEST(QuaternionAlgebra, RotateEqualsMatrixTimesVector) {
  using S = TypeParam;
  const std::vector<Vec3<S>> vs = {Vec3<S>::UnitX(), Vec3<S>::UnitY(), Vec3<S>::UnitZ(),
                                   Vec3<S>(1, -2, 3), Vec3<S>(S(-0.25), S(0.5), S(1e-3))};
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    const Mat3<S> m = matrix_from_quat(q);
    for (const auto& v : vs) {
      const S tol = ulps<S>(16) * (S(1) + v.norm());
      const Vec3<S> r = quat_rotate(q, v);
      EXPECT_TRUE(near(r, Vec3<S>(m * v), tol));
      const Quat<S> sandwich = quat_multiply(quat_multiply(q, make_quat<S>(0, v)), quat_inverse(q));
      EXPECT_NEAR(sandwich[0], S(0), tol);
      EXPECT_TRUE(near(r, quat_vec(sandwich), tol));
      EXPECT_TRUE(near(quat_rotate<S>(S(12.5) * q, v), r, tol));
      EXPECT_TRUE(near(quat_rotate<S>(-q, v), r, tol));
      EXPECT_NEAR(r.norm(), v.norm(), tol);
    }
  }
}

// Eq. 2.32: rotating by p then by q is rotating by q p; Eq. 2.33: q^-1 undoes q.
TYPED_TEST(QuaternionAlgebra, ConcatenationOrder) {
  using S = TypeParam;
  const auto fx = oktest::rotation_fixtures();
  const Vec3<S> v(S(0.3), S(-1.2), S(2.0));
  const S tol = ulps<S>(32) * v.norm();
  for (size_t n = 0; n + 1 < fx.size(); ++n) {
    SCOPED_TRACE(fx[n].name + " then " + fx[n + 1].name);
    const Quat<S> p = oktest::to_quat<S>(fx[n].q), q = oktest::to_quat<S>(fx[n + 1].q);
    const Quat<S> qp = quat_multiply(q, p);
    EXPECT_TRUE(near(quat_rotate(q, quat_rotate(p, v)), quat_rotate(qp, v), tol));
    EXPECT_TRUE(near(matrix_from_quat(qp), Mat3<S>(matrix_from_quat(q) * matrix_from_quat(p)),
                     ulps<S>(32)));
    EXPECT_TRUE(near(quat_rotate(quat_inverse(q), quat_rotate(q, v)), v, tol));
  }
  // With non-commuting factors the other order is a different rotation: 90° about x, then 90°
  // about z sends y to z and then z stays: R_z R_x y = z; R_x R_z y = R_x(-x) = -x.
  const Quat<S> px = oktest::eq229<S>(Vec3<S>::UnitX(), kPi<S> / 2);
  const Quat<S> qz = oktest::eq229<S>(Vec3<S>::UnitZ(), kPi<S> / 2);
  EXPECT_TRUE(
      near(quat_rotate<S>(quat_multiply(qz, px), Vec3<S>::UnitY()), Vec3<S>::UnitZ(), ulps<S>(8)));
  EXPECT_TRUE(
      near(quat_rotate<S>(quat_multiply(px, qz), Vec3<S>::UnitY()), Vec3<S>(-1, 0, 0), ulps<S>(8)));
}

// Eq. 2.30: q and -q give bit-identical matrices (every entry is a product of two components).
TYPED_TEST(QuaternionAlgebra, NegationIsTheSameRotation) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Quat<S> q = oktest::to_quat<S>(f.q);
    EXPECT_TRUE(near(matrix_from_quat<S>(-q), matrix_from_quat(q), S(0)));
    EXPECT_TRUE(same_rotation(quat_normalize<S>(-q), q, ulps<S>(4)));
  }
}

}  // namespace
