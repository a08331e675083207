// batch::orthonormalize_scaled (native/src/orthonormalize_scaled.cpp): the repair of scaled,
// possibly mirrored matrices against an Eigen oracle (column norms, the determinant's sign, the
// JacobiSVD polar factor or the cross construction of the rotation part), and its errors.
#include <cstdint>
#include <vector>

#include "orientkit/batch.hpp"
#include "orientkit/orthonormalize.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::near;
using oktest::RowMat;
using oktest::throws_input_error;

struct Repaired {
  std::vector<RowMat> m;
  std::vector<double> before, after;
};

Repaired run(const std::vector<RowMat>& in, OrthoMethod method, bool keep_scale) {
  const std::size_t n = in.size();
  std::vector<double> flat(9 * n), out(9 * n);
  for (std::size_t i = 0; i < n; ++i) Eigen::Map<RowMat>(flat.data() + 9 * i) = in[i];
  Repaired r{std::vector<RowMat>(n), std::vector<double>(n), std::vector<double>(n)};
  batch::orthonormalize_scaled(flat.data(), method, keep_scale, out.data(), r.before.data(),
                               r.after.data(), n);
  for (std::size_t i = 0; i < n; ++i) r.m[i] = Eigen::Map<const RowMat>(out.data() + 9 * i);
  return r;
}

/// The oracle's signed column scale: column lengths, all negative for a negative determinant.
Eigen::Vector3d oracle_scale(const Eigen::Matrix3d& m) {
  const double sign = m.determinant() < 0.0 ? -1.0 : 1.0;
  return sign * m.colwise().norm().transpose();
}

Eigen::Matrix3d oracle_repair(const Eigen::Matrix3d& part, OrthoMethod method) {
  if (method == OrthoMethod::nearest) return oktest::svd_polar(part);
  const Eigen::Vector3d x = part.col(0).normalized();
  const Eigen::Vector3d z = x.cross(part.col(1)).normalized();
  Eigen::Matrix3d r;
  r << x, z.cross(x), z;
  return r;
}

/// Drifted rotations of the fixtures times column scales in [0.01, 100], every third mirrored
/// (column 1 negated).
std::vector<RowMat> scaled_matrices() {
  std::vector<RowMat> out;
  const auto fixtures = oktest::rotation_fixtures();
  for (std::size_t i = 0; i < fixtures.size(); ++i) {
    const Eigen::Vector4d& q = fixtures[i].q;
    const Eigen::Matrix3d r = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
    Eigen::Matrix3d drift;
    drift << 1, -2, 0.5, 3, -1, 2, -0.4, 1, 2;
    const double k = static_cast<double>(i);
    const Eigen::Vector3d scale(std::pow(10.0, std::fmod(0.7 * k, 4.0) - 2.0),
                                i % 3 == 0 ? -1.5 : 0.25, 3.0 + k);
    out.emplace_back((r + 1e-3 * drift) * scale.asDiagonal());
  }
  return out;
}

TEST(OrthonormalizeScaled, MatchesTheOracle) {
  const std::vector<RowMat> in = scaled_matrices();
  for (OrthoMethod method : {OrthoMethod::nearest, OrthoMethod::cross}) {
    for (bool keep_scale : {true, false}) {
      SCOPED_TRACE(::testing::Message() << (method == OrthoMethod::nearest ? "nearest" : "cross")
                                        << (keep_scale ? " keep_scale" : " unit scale"));
      const Repaired got = run(in, method, keep_scale);
      for (std::size_t i = 0; i < in.size(); ++i) {
        SCOPED_TRACE(i);
        const Eigen::Matrix3d m = in[i];
        const Eigen::Vector3d scale = oracle_scale(m);
        const Eigen::Matrix3d part = m * scale.cwiseInverse().asDiagonal();
        const Eigen::Matrix3d rotation = oracle_repair(part, method);
        const Eigen::Vector3d factor =
            keep_scale ? scale : Eigen::Vector3d::Constant(scale[0] < 0 ? -1.0 : 1.0);
        EXPECT_TRUE(near(got.m[i], Eigen::Matrix3d(rotation * factor.asDiagonal()),
                         1e-12 * scale.cwiseAbs().maxCoeff()));
        EXPECT_NEAR(got.before[i], oktest::orthonormality_error<double>(part), 1e-15);
        EXPECT_GT(got.before[i], 1e-4);
        EXPECT_LE(got.after[i], oktest::ulps<double>(8));
        // Mirrored exactly where the input is.
        EXPECT_EQ(got.m[i].determinant() < 0.0, m.determinant() < 0.0);
      }
    }
  }
}

// A rotation times scale is repaired to itself; with unit scale to the rotation, or for a mirror
// (all three scale factors negative) to minus the proper rotation part.
TEST(OrthonormalizeScaled, ExactScaledRotationIsKept) {
  const Eigen::Matrix3d r = oktest::eigen_matrix<double>(Eigen::Vector3d(1, -2, 0.5), 2.2);
  const Eigen::Vector3d scale(0.5, 2.0, 7.0);
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, 1).asDiagonal();
  const std::vector<RowMat> in = {r * scale.asDiagonal(), r * flip * scale.asDiagonal()};
  for (OrthoMethod method : {OrthoMethod::nearest, OrthoMethod::cross}) {
    const Repaired kept = run(in, method, true);
    const Repaired unit = run(in, method, false);
    EXPECT_TRUE(near(kept.m[0], in[0], 1e-14));
    EXPECT_TRUE(near(kept.m[1], in[1], 1e-14));
    EXPECT_TRUE(near(unit.m[0], r, 1e-15));
    EXPECT_TRUE(near(unit.m[1], Eigen::Matrix3d(r * flip), 1e-15));
    EXPECT_LE(kept.before[1], 1e-15);
    EXPECT_LE(kept.after[1], 1e-15);
  }
}

// Columns near the ends of the double range: the lengths are not sqrt(c . c).
TEST(OrthonormalizeScaled, ExtremeColumnLengths) {
  const Eigen::Matrix3d r = oktest::eigen_matrix<double>(Eigen::Vector3d(1, 2, 3), 0.7);
  const Eigen::Vector3d scale(1e-200, 1e200, 1.0);
  const Repaired got = run({RowMat(r * scale.asDiagonal())}, OrthoMethod::nearest, false);
  EXPECT_TRUE(near(got.m[0], r, 1e-15));
}

TEST(OrthonormalizeScaled, ReportsTheFirstBadMatrix) {
  const RowMat good = Eigen::Matrix3d::Identity() + 0.1 * Eigen::Matrix3d::Ones();
  std::vector<double> out(9 * 6), before(6), after(6);
  auto call = [&](std::vector<RowMat> in, OrthoMethod method) {
    std::vector<double> flat(9 * in.size());
    for (std::size_t i = 0; i < in.size(); ++i) Eigen::Map<RowMat>(flat.data() + 9 * i) = in[i];
    return [=, &out, &before, &after] {
      batch::orthonormalize_scaled(flat.data(), method, true, out.data(), before.data(),
                                   after.data(), 6);
    };
  };
  for (Eigen::Index column = 0; column < 3; ++column) {
    std::vector<RowMat> in(6, good);
    in[2].col(column).setZero();
    in[4].col(column).setZero();
    EXPECT_TRUE(throws_input_error(call(in, OrthoMethod::cross), "m", 2, "zero column"));
  }
  // Zero columns are reported before any problem of the repair, whatever their index.
  std::vector<RowMat> in(6, good);
  in[1].col(1) = 2.0 * in[1].col(0);  // parallel columns
  in[3].col(2).setZero();
  EXPECT_TRUE(throws_input_error(call(in, OrthoMethod::cross), "m", 3, "zero column"));
  in[3] = good;
  EXPECT_TRUE(throws_input_error(call(in, OrthoMethod::cross), "m", 1, "parallel"));
  // Rank 2 without a zero column: nearest has no rotation part to repair.
  in = std::vector<RowMat>(6, good);
  in[5] << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  EXPECT_TRUE(throws_input_error(call(in, OrthoMethod::nearest), "m", 5, "determinant"));
  in = std::vector<RowMat>(6, good);
  in[4](1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(throws_input_error(call(in, OrthoMethod::nearest), "m", 4, "non-finite"));
  in = std::vector<RowMat>(6, good);
  in[0].col(0).setConstant(1.5e308);
  EXPECT_TRUE(throws_input_error(call(in, OrthoMethod::nearest), "m", 0, "overflows"));
}

}  // namespace

// scale_tolerance: lengths within it of 1 are drift and become exactly 1 (sign kept), larger
// differences are intended scale and stay; columns_reset counts the lengths changed.
TEST(OrthonormalizeScaled, ScaleToleranceResetsDriftOnly) {
  const Eigen::Matrix3d r = oktest::eigen_matrix<double>(Eigen::Vector3d(1, 2, 3), 0.7);
  const std::vector<Eigen::Vector3d> scales = {
      {1.0004, 0.9993, 1.0}, {2.0, 1.0002, 0.5}, {-1.0008, -3.0, -0.9995}};
  std::vector<double> flat(27), out(27), before(3), after(3);
  for (std::size_t i = 0; i < 3; ++i)
    Eigen::Map<RowMat>(flat.data() + 9 * i) = RowMat(r * scales[i].asDiagonal());
  std::vector<std::int32_t> reset(3, -1);
  batch::orthonormalize_scaled(flat.data(), OrthoMethod::nearest, true, out.data(), before.data(),
                               after.data(), 3, 1e-3, reset.data());
  EXPECT_EQ(reset[1], 1);
  EXPECT_EQ(reset[2], 2);
  EXPECT_GE(reset[0], 2);  // the third length is 1 up to rounding: reset or not, it stays 1
  const std::vector<Eigen::Vector3d> expected = {{1, 1, 1}, {2, 1, 0.5}, {-1, -3, -1}};
  for (std::size_t i = 0; i < 3; ++i) {
    const RowMat got = Eigen::Map<const RowMat>(out.data() + 9 * i);
    EXPECT_TRUE(near(got, RowMat(r * expected[i].asDiagonal()), 1e-14)) << i;
  }
}
