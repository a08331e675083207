// Repairing drifted rotation matrices: the cross-product method of textbook Fig. 2.14 and the
// nearest rotation (polar factor), in float and double.
#include "orientkit/orthonormalize.hpp"

#include <Eigen/Eigenvalues>

#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::near;
using oktest::orthonormality_error;
using oktest::ulps;

OKTEST_SCALAR_SUITE(Orthonormalize);

/// Non-orthonormal matrices with det > 0 and singular values >= 0.1 (so the polar factor is
/// well conditioned): shears, non-uniform scales, perturbed rotations, a general matrix.
std::vector<std::pair<std::string, Eigen::Matrix3d>> distorted_matrices() {
  std::vector<std::pair<std::string, Eigen::Matrix3d>> out;
  Eigen::Matrix3d m;
  m << 2, 1, 0, 0, 1, 0, 0, 0, 5;
  out.emplace_back("upper_shear", m);
  m << 1, 0.3, -0.2, 0.1, 1, 0.25, 0.05, -0.15, 1;
  out.emplace_back("near_identity", m);
  m << 0.5, 0, 0, 0, 2, 0, 0, 0, 7;
  out.emplace_back("diag_scale", m);
  m << 3, -1, 2, 1, 4, -1, 0.5, 2, 6;
  out.emplace_back("general", m);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, -2, 0.5).normalized()).matrix();
  Eigen::Matrix3d shear;
  shear << 1, 0.4, 0, 0, 1, -0.3, 0.2, 0, 1;
  out.emplace_back("rotated_shear", r * shear);
  Eigen::Matrix3d noise;
  noise << 1e-3, -2e-3, 5e-4, 3e-3, -1e-3, 2e-3, -4e-4, 1e-3, 2e-3;
  out.emplace_back("rotation_plus_noise", r + noise);
  const Eigen::Matrix3d near_pi =
      Eigen::AngleAxisd(3.141592653589793 - 1e-6, Eigen::Vector3d(1, 1, 1).normalized()).matrix();
  out.emplace_back("near_half_turn_plus_noise", near_pi + noise);
  out.emplace_back("scaled_rotation", 7.5 * r);
  return out;
}

// ---------------------------------------------------------------------------------------------
// cross (Fig. 2.14)

TYPED_TEST(Orthonormalize, CrossClosedForm) {
  using S = TypeParam;
  Mat3<S> m, out;
  // Columns (2,0,0), (1,1,0), (0,0,5): x = (1,0,0), z = x × c1 / |.| = (0,0,1), y = z × x.
  m << 2, 1, 0, 0, 1, 0, 0, 0, 5;
  ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
  EXPECT_TRUE(near(out, Mat3<S>::Identity(), S(0)));
  // Column 2 plays no part: zero or reflected, the result is the same rotation (det +1).
  m.col(2) = Vec3<S>(0, 0, -3);
  ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
  EXPECT_TRUE(near(out, Mat3<S>::Identity(), S(0)));
  m.col(2).setZero();
  ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
  EXPECT_TRUE(near(out, Mat3<S>::Identity(), S(0)));
  // Column 1 leaning back: (3,0,0), (-1,2,0) still gives the identity (y keeps c1's side).
  m << 3, -1, 0, 0, 2, 0, 0, 0, 1;
  ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
  EXPECT_TRUE(near(out, Mat3<S>::Identity(), S(0)));
  // c0 = (0,0,2), c1 = (1,0,0): x = z-axis, z = (0,0,1) × (1,0,0) = (0,1,0), y = z × x = (1,0,0).
  m << 0, 1, 0, 0, 0, 0, 2, 0, 0;
  ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
  Mat3<S> expect;
  expect << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  EXPECT_TRUE(near(out, expect, S(0)));
}

// Column 0 keeps its direction exactly, the result is orthonormal with det +1, column 2 is
// along c0 × c1, and column 1 lies in the plane of c0 and c1 on c1's side.
TYPED_TEST(Orthonormalize, CrossProperties) {
  using S = TypeParam;
  for (const auto& [name, md] : distorted_matrices()) {
    SCOPED_TRACE(name);
    const Mat3<S> m = md.template cast<S>();
    Mat3<S> out;
    ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
    const Vec3<S> c0 = m.col(0), c1 = m.col(1);
    EXPECT_TRUE(near(out.col(0), Vec3<S>(c0 / c0.norm()), ulps<S>(2)));
    EXPECT_LE(out.col(0).cross(c0).norm(), ulps<S>(4) * c0.norm());
    EXPECT_LE(orthonormality_error(out), ulps<S>(8));
    EXPECT_NEAR(out.determinant(), S(1), ulps<S>(8));
    EXPECT_TRUE(near(out.col(2), Vec3<S>(c0.cross(c1).normalized()), ulps<S>(8)));
    EXPECT_NEAR(out.col(1).dot(c0.cross(c1).normalized()), S(0), ulps<S>(8));
    EXPECT_GT(out.col(1).dot(c1), S(0));
  }
}

TYPED_TEST(Orthonormalize, CrossIsIdempotentOnRotations) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Mat3<S> r = matrix_from_quat(oktest::to_quat<S>(f.q));
    Mat3<S> out;
    ASSERT_EQ(orthonormalize_cross(r, out), OrthoStatus::ok);
    EXPECT_TRUE(near(out, r, ulps<S>(16)));
  }
}

TYPED_TEST(Orthonormalize, CrossReportsZeroAndParallelColumns) {
  using S = TypeParam;
  Mat3<S> m, out;
  out.setConstant(S(42));
  const Mat3<S> untouched = out;
  m << 0, 1, 0, 0, 1, 0, 0, 0, 1;  // column 0 zero
  EXPECT_EQ(orthonormalize_cross(m, out), OrthoStatus::zero_column);
  m << 1, 0, 0, 0, 0, 0, 0, 0, 1;  // column 1 zero
  EXPECT_EQ(orthonormalize_cross(m, out), OrthoStatus::zero_column);
  m << 1, 3, 0, 2, 6, 0, -1, -3, 1;  // c1 = 3 c0
  EXPECT_EQ(orthonormalize_cross(m, out), OrthoStatus::parallel_columns);
  m << 1, -2, 0, 2, -4, 0, -1, 2, 1;  // c1 = -2 c0
  EXPECT_EQ(orthonormalize_cross(m, out), OrthoStatus::parallel_columns);
  // Parallel to rounding: c1 = c0 + a relative 1e-3 ulp offset (tiny c1: the test is relative).
  m << 1, S(1e-20), 0, 0, ulps<S>(1e-3) * S(1e-20), 0, 0, 0, 1;
  EXPECT_EQ(orthonormalize_cross(m, out), OrthoStatus::parallel_columns);
  EXPECT_TRUE(near(out, untouched, S(0)));  // nothing written on failure
  // Clearly not parallel, even when small (1e-15: |c|^2 stays a normal float): ok.
  m << S(1e-15), 0, 0, 0, S(1e-15), 0, 0, 0, 0;
  EXPECT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
  EXPECT_TRUE(near(out, Mat3<S>::Identity(), ulps<S>(2)));
}

// Columns far from unit length (float: 1e-20, 1e20; double: 1e-160, 1e160), where a plain
// |c|^2 under- or overflows: still the same rotation, not a false parallel_columns.
TYPED_TEST(Orthonormalize, CrossHandlesExtremeColumnScales) {
  using S = TypeParam;
  const S tiny = sizeof(S) == sizeof(float) ? S(1e-20) : S(1e-160);
  const S huge = sizeof(S) == sizeof(float) ? S(1e20) : S(1e160);
  const Mat3<S> r = oktest::eigen_matrix<S>(Vec3<S>(1, 2, 3), S(0.7));
  for (S c : {tiny, huge}) {
    SCOPED_TRACE(c);
    Mat3<S> out;
    EXPECT_EQ(orthonormalize_cross<S>(c * r, out), OrthoStatus::ok);
    EXPECT_TRUE(near(out, r, ulps<S>(16)));
  }
}

// Columns at a tiny angle α: z = x × c1 is accurate only to ε / sin α, but after the second
// projection the result is a rotation to rounding, with column 0 along c0. Columns of
// sizes 1e300 apart are scaled one by one: the same rotation as at unit sizes.
TYPED_TEST(Orthonormalize, CrossIsOrthonormalForNearlyParallelAndUnevenColumns) {
  using S = TypeParam;
  const Vec3<S> x = Vec3<S>(1, 2, 3).normalized(), n = Vec3<S>(2, -1, 0).normalized();
  const S eps = std::numeric_limits<S>::epsilon();
  for (S angle : {S(1e3) * eps, S(1e-1) * std::sqrt(eps), S(1e-3)}) {
    SCOPED_TRACE(angle);
    Mat3<S> m = Mat3<S>::Zero(), out;
    m.col(0) = x;
    m.col(1) = x + angle * n;
    ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
    EXPECT_TRUE(near(Mat3<S>(out.transpose() * out), Mat3<S>::Identity(), ulps<S>(8)));
    EXPECT_NEAR(out.determinant(), S(1), ulps<S>(8));
    EXPECT_TRUE(near(Vec3<S>(out.col(0)), x, ulps<S>(4)));
  }
  const S tiny = sizeof(S) == sizeof(float) ? S(1e-30) : S(1e-300);
  const S huge = sizeof(S) == sizeof(float) ? S(1e30) : S(1e300);
  const Mat3<S> r = oktest::eigen_matrix<S>(Vec3<S>(1, 2, 3), S(0.7));
  for (const auto& [s0, s1] : {std::pair<S, S>(tiny, huge), std::pair<S, S>(huge, tiny)}) {
    Mat3<S> m = r, out;
    m.col(0) *= s0;
    m.col(1) *= s1;
    ASSERT_EQ(orthonormalize_cross(m, out), OrthoStatus::ok);
    EXPECT_TRUE(near(out, r, ulps<S>(16)));
  }
}

// ---------------------------------------------------------------------------------------------
// nearest (polar factor)

// The polar factor against Eigen::JacobiSVD's U V^T: within 1e-12 in double; float against the
// double SVD of the same float input, within float rounding.
TYPED_TEST(Orthonormalize, NearestEqualsSvdPolarFactor) {
  using S = TypeParam;
  const double tol = sizeof(S) == sizeof(double) ? 1e-12 : 2e-6;
  for (const auto& [name, md] : distorted_matrices()) {
    SCOPED_TRACE(name);
    const Mat3<S> m = md.template cast<S>();
    Mat3<S> out;
    ASSERT_EQ(orthonormalize_nearest(m, out), OrthoStatus::ok);
    const Eigen::Matrix3d oracle = oktest::svd_polar(m.template cast<double>());
    EXPECT_TRUE(near(out.template cast<double>().eval(), oracle, tol));
    EXPECT_LE(orthonormality_error(out), ulps<S>(16));
    EXPECT_NEAR(out.determinant(), S(1), ulps<S>(16));
    // M = R P with P = R^T M symmetric positive definite.
    const Mat3<S> p = out.transpose() * m;
    EXPECT_LE(oktest::max_abs<S>(p - p.transpose()), ulps<S>(64) * oktest::max_abs<S>(m));
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3<S>>(p).eigenvalues().minCoeff(), S(0));
  }
}

// Closed forms: a symmetric positive definite matrix has polar factor I; cR has factor R for any
// c > 0, from 1e-20 to 1e20 (the iteration scales the input first).
TYPED_TEST(Orthonormalize, NearestClosedForms) {
  using S = TypeParam;
  Mat3<S> spd, out;
  spd << 4, 1, S(0.5), 1, 3, S(-0.2), S(0.5), S(-0.2), 2;
  ASSERT_EQ(orthonormalize_nearest(spd, out), OrthoStatus::ok);
  EXPECT_TRUE(near(out, Mat3<S>::Identity(), ulps<S>(16)));
  const Mat3<S> r = oktest::eigen_matrix<S>(Vec3<S>(S(0.3), S(-1), S(2)), S(2.2));
  for (S c : {S(1e-20), S(1e-3), S(1), S(42), S(1e20)}) {
    SCOPED_TRACE(c);
    ASSERT_EQ(orthonormalize_nearest<S>(c * r, out), OrthoStatus::ok);
    EXPECT_TRUE(near(out, r, ulps<S>(16)));
  }
  // R times a symmetric positive definite stretch: the factor is R.
  ASSERT_EQ(orthonormalize_nearest<S>(r * spd, out), OrthoStatus::ok);
  EXPECT_TRUE(near(out, r, ulps<S>(64)));
}

TYPED_TEST(Orthonormalize, NearestIsIdempotentOnRotations) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    SCOPED_TRACE(f.name);
    const Mat3<S> r = matrix_from_quat(oktest::to_quat<S>(f.q));
    Mat3<S> out, again;
    ASSERT_EQ(orthonormalize_nearest(r, out), OrthoStatus::ok);
    EXPECT_TRUE(near(out, r, ulps<S>(16)));
    ASSERT_EQ(orthonormalize_nearest(out, again), OrthoStatus::ok);
    EXPECT_TRUE(near(again, out, ulps<S>(16)));
  }
}

TYPED_TEST(Orthonormalize, NearestReportsNonPositiveDeterminant) {
  using S = TypeParam;
  Mat3<S> out;
  out.setConstant(S(42));
  const Mat3<S> untouched = out;
  const Mat3<S> r = oktest::eigen_matrix<S>(Vec3<S>(1, 2, 3), S(0.7));
  Mat3<S> reflect = Mat3<S>::Identity();
  reflect(2, 2) = S(-1);
  Mat3<S> rank2;
  rank2 << 1, 2, 3, 4, 5, 6, 7, 8, 9;  // det 0
  Mat3<S> rank1 = Vec3<S>(1, 2, 3) * Vec3<S>(1, -1, 2).transpose();
  for (const Mat3<S>& m : {Mat3<S>(Mat3<S>::Zero()), reflect, Mat3<S>(-r), Mat3<S>(r * reflect),
                           rank2, rank1, Mat3<S>(S(1e-30) * reflect)}) {
    SCOPED_TRACE(::testing::Message() << m);
    EXPECT_EQ(orthonormalize_nearest(m, out), OrthoStatus::non_positive_determinant);
  }
  EXPECT_TRUE(near(out, untouched, S(0)));
}

// A rotation matrix accumulated in float over 100000 small incremental rotations drifts away
// from orthonormal. Both repairs give a rotation; the nearest one is at least as close to the
// drifted matrix as the true rotation is (it is the closest rotation), and both stay within the
// drift of the true rotation.
TYPED_TEST(Orthonormalize, RepairsMatricesDriftedByIncrementalRotations) {
  using S = TypeParam;
  const int steps = 100000;
  const double step_angle = 1e-3;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.4, 0.866).normalized();
  const Eigen::Matrix3f inc = Eigen::AngleAxisd(step_angle, axis).matrix().cast<float>();
  Eigen::Matrix3f shear_inc = Eigen::Matrix3f::Identity();
  shear_inc(0, 1) = 1e-4f;  // 200 of these: a 2% shear
  shear_inc(2, 0) = -5e-5f;
  Eigen::Matrix3f acc = Eigen::Matrix3f::Identity();
  for (int i = 0; i < steps; ++i) acc = inc * acc;
  for (int pass = 0; pass < 2; ++pass) {
    // Pass 1 adds a slow shear on top of the rounding drift.
    if (pass == 1) {
      for (int i = 0; i < 200; ++i) acc = shear_inc * acc;
    }
    SCOPED_TRACE(pass == 0 ? "rounding drift" : "rounding drift and shear");
    const Mat3<S> m = acc.cast<S>();
    const Mat3<S> truth = Eigen::AngleAxisd(steps * step_angle, axis).matrix().cast<S>();
    const S drift = (m - truth).norm();
    EXPECT_GT(orthonormality_error(m), S(1e-5));  // the drift is real
    Mat3<S> nearest, cross;
    ASSERT_EQ(orthonormalize_nearest(m, nearest), OrthoStatus::ok);
    ASSERT_EQ(orthonormalize_cross(m, cross), OrthoStatus::ok);
    for (const Mat3<S>* rep : {&nearest, &cross}) {
      EXPECT_LE(orthonormality_error(*rep), ulps<S>(16));
      EXPECT_NEAR(rep->determinant(), S(1), ulps<S>(16));
      EXPECT_LE((*rep - truth).norm(), S(2) * drift + ulps<S>(16));
    }
    EXPECT_LE((nearest - m).norm(), (truth - m).norm() + ulps<S>(16));
    EXPECT_LE((nearest - m).norm(), (cross - m).norm() + ulps<S>(16));
    EXPECT_TRUE(near(cross.col(0), Vec3<S>(m.col(0).normalized()), ulps<S>(4)));
  }
}

}  // namespace
