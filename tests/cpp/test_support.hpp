// orientkit C++ tests — shared helpers: scalar types and tolerances, independent oracles
// (elementary rotation matrices built by hand, Eigen::AngleAxis), the hand-picked hard
// rotation fixtures every property harness runs over, and the check of the batch functions'
// InputError.
//
// Conventions under test: quaternions are [w, x, y, z]; q and -q are the same rotation; column
// vectors premultiplied (v' = R v); angles in radians.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "orientkit/batch.hpp"
#include "orientkit/quaternion.hpp"

namespace oktest {

using orientkit::Mat3;
using orientkit::Quat;
using orientkit::Vec3;

/// Both scalar types every header-only template is instantiated with.
using ScalarTypes = ::testing::Types<float, double>;

/// Gives readable typed-test names: ".../float", ".../double".
struct ScalarNames {
  template <class S>
  static std::string GetName(int) {
    return sizeof(S) == sizeof(float) ? "float" : "double";
  }
};

/// Declares the typed test suite `Suite`, whose TYPED_TESTs run in float and in double.
#define OKTEST_SCALAR_SUITE(Suite)         \
  template <class S>                       \
  class Suite : public ::testing::Test {}; \
  TYPED_TEST_SUITE(Suite, ::oktest::ScalarTypes, ::oktest::ScalarNames)

/// A 3×3 matrix as the batch functions lay it out: 9 doubles, row-major.
using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

template <class S>
constexpr S kEps = std::numeric_limits<S>::epsilon();

/// A tolerance of k machine epsilons of S (float: 1.19e-7, double: 2.22e-16).
template <class S>
S ulps(double k) {
  return static_cast<S>(k) * kEps<S>;
}

template <class S>
constexpr S kPi = orientkit::kPi<S>;

// ---------------------------------------------------------------------------------------------
// Distances

/// Distance between two quaternions as rotations: min(|a - b|, |a + b|) (q and -q are equal).
template <class S>
S sign_dist(const Quat<S>& a, const Quat<S>& b) {
  return std::min((a - b).norm(), (a + b).norm());
}

/// Rotation angle in [0, π] of the relative rotation between two unit quaternions, from the
/// vector and scalar parts of a* b (accurate at both 0 and π).
template <class S>
S rotation_angle_between(const Quat<S>& a, const Quat<S>& b) {
  const Quat<S> r = orientkit::quat_multiply(orientkit::quat_conjugate(a), b);
  return S(2) * std::atan2(Vec3<S>(r[1], r[2], r[3]).norm(), std::abs(r[0]));
}

/// gtest predicate: |a - b|_max <= tol, printing both on failure. Works for any Eigen dense type.
template <class A, class B, class T>
::testing::AssertionResult near(const A& a, const B& b, T tol) {
  const auto err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tol) return ::testing::AssertionSuccess();
  Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "; ", "", "", "[", "]");
  return ::testing::AssertionFailure()
         << "max abs difference " << err << " > " << tol << "\n  a = " << a.format(fmt)
         << "\n  b = " << b.format(fmt);
}

/// gtest predicate: a and b are the same rotation (a = ±b) within tol.
template <class S>
::testing::AssertionResult same_rotation(const Quat<S>& a, const Quat<S>& b, S tol) {
  const S err = std::min((a - b).norm(), (a + b).norm());
  if (err <= tol) return ::testing::AssertionSuccess();
  Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "; ", "", "", "[", "]");
  return ::testing::AssertionFailure()
         << "min(|a - b|, |a + b|) = " << err << " > " << tol
         << "\n  a = " << a.transpose().format(fmt) << "\n  b = " << b.transpose().format(fmt);
}

template <class S>
S max_abs(const Mat3<S>& m) {
  return m.cwiseAbs().maxCoeff();
}

/// |R^T R - I|_max: how far a matrix is from orthonormal.
template <class S>
S orthonormality_error(const Mat3<S>& r) {
  return max_abs<S>(r.transpose() * r - Mat3<S>::Identity());
}

// ---------------------------------------------------------------------------------------------
// Independent oracles

/// Elementary rotation about coordinate axis 0, 1, 2 (x, y, z), written out by hand.
template <class S>
Mat3<S> elementary(int axis, S angle) {
  const S c = std::cos(angle), s = std::sin(angle);
  Mat3<S> m;
  switch (axis) {
    case 0:
      m << S(1), S(0), S(0), S(0), c, -s, S(0), s, c;
      break;
    case 1:
      m << c, S(0), s, S(0), S(1), S(0), -s, S(0), c;
      break;
    default:
      m << c, -s, S(0), s, c, S(0), S(0), S(0), S(1);
      break;
  }
  return m;
}

/// Rotation matrix of `angle` about `axis` by Eigen's own AngleAxis (independent of orientkit).
template <class S>
Mat3<S> eigen_matrix(const Vec3<S>& axis, S angle) {
  return Eigen::AngleAxis<S>(angle, axis.normalized()).toRotationMatrix();
}

/// Textbook Eq. 2.29 written out: [cos(θ/2), sin(θ/2) n], n = axis/|axis|.
template <class S>
Quat<S> eq229(const Vec3<S>& axis, S angle) {
  const Vec3<S> n = axis.normalized();
  const S c = std::cos(angle / S(2)), s = std::sin(angle / S(2));
  return Quat<S>(c, s * n[0], s * n[1], s * n[2]);
}

/// Nearest rotation by SVD: U V^T of Eigen::JacobiSVD (computed in double).
inline Eigen::Matrix3d svd_polar(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

// ---------------------------------------------------------------------------------------------
// Fixtures: unit quaternions, defined in double and rounded to S.

struct RotFixture {
  std::string name;
  Eigen::Vector4d q;  // [w, x, y, z], unit
};

inline Eigen::Vector4d fixture_aa(const Eigen::Vector3d& axis, double angle) {
  const Eigen::Vector3d n = axis.normalized();
  return Eigen::Vector4d(std::cos(angle / 2), std::sin(angle / 2) * n[0],
                         std::sin(angle / 2) * n[1], std::sin(angle / 2) * n[2]);
}

/// Exactly 180° about `axis`: [0, n], w is exactly zero.
inline Eigen::Vector4d fixture_half_turn(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d n = axis.normalized();
  return Eigen::Vector4d(0.0, n[0], n[1], n[2]);
}

/// The hard cases: identity, 1e-8 angles, exact half turns about coordinate and diagonal axes,
/// rotations within 1e-6 of π (where the trace-based matrix→quaternion formula cancels), quarter
/// turns, negative-w representatives, and a few generic rotations; then seeded uniform samples.
inline std::vector<RotFixture> rotation_fixtures() {
  using V = Eigen::Vector3d;
  const double pi = 3.141592653589793238462643383279502884;
  std::vector<RotFixture> f;
  f.push_back({"identity", Eigen::Vector4d(1, 0, 0, 0)});
  f.push_back({"tiny_x", fixture_aa(V::UnitX(), 1e-8)});
  f.push_back({"tiny_y", fixture_aa(V::UnitY(), 1e-8)});
  f.push_back({"tiny_z", fixture_aa(V::UnitZ(), -1e-8)});
  f.push_back({"tiny_123", fixture_aa(V(1, 2, 3), 1e-8)});
  f.push_back({"small_1m11", fixture_aa(V(1, -1, 1), 1e-4)});
  f.push_back({"quarter_x", fixture_aa(V::UnitX(), pi / 2)});
  f.push_back({"quarter_y", fixture_aa(V::UnitY(), pi / 2)});
  f.push_back({"quarter_z", fixture_aa(V::UnitZ(), -pi / 2)});
  f.push_back({"half_x", fixture_half_turn(V::UnitX())});
  f.push_back({"half_y", fixture_half_turn(V::UnitY())});
  f.push_back({"half_z", fixture_half_turn(V::UnitZ())});
  f.push_back({"half_110", fixture_half_turn(V(1, 1, 0))});
  f.push_back({"half_101", fixture_half_turn(V(1, 0, 1))});
  f.push_back({"half_011", fixture_half_turn(V(0, 1, 1))});
  f.push_back({"half_1m10", fixture_half_turn(V(1, -1, 0))});
  f.push_back({"half_111", fixture_half_turn(V(1, 1, 1))});
  f.push_back({"half_m12m3", fixture_half_turn(V(-1, 2, -3))});
  f.push_back({"near_half_x", fixture_aa(V::UnitX(), pi - 1e-6)});
  f.push_back({"near_half_y", fixture_aa(V::UnitY(), pi - 1e-6)});
  f.push_back({"near_half_z", fixture_aa(V::UnitZ(), pi - 1e-6)});
  f.push_back({"near_half_111", fixture_aa(V(1, 1, 1), pi - 1e-6)});
  f.push_back({"near_half_1m23", fixture_aa(V(1, -2, 3), pi - 1e-6)});
  f.push_back({"past_half_110", fixture_aa(V(1, 1, 0), pi + 1e-6)});           // w < 0
  f.push_back({"negw_generic", fixture_aa(V(0.3, -0.5, 0.8), 2 * pi - 0.7)});  // w < 0
  f.push_back({"generic_123", fixture_aa(V(1, 2, 3), 0.3)});
  f.push_back({"generic_m3105", fixture_aa(V(-3, 1, 0.5), 2.0)});
  f.push_back({"generic_3rad", fixture_aa(V(0.2, -0.9, 0.4), 3.0)});
  f.push_back({"generic_mz", fixture_aa(V(0, 0, -1), 1.0)});
  std::mt19937 rng(20240601u);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 24; ++i) {
    Eigen::Vector4d q(normal(rng), normal(rng), normal(rng), normal(rng));
    f.push_back({"random_" + std::to_string(i), q.normalized()});
  }
  return f;
}

template <class S>
Quat<S> to_quat(const Eigen::Vector4d& q) {
  return q.cast<S>();
}

// ---------------------------------------------------------------------------------------------
// Batch validation

/// The InputError f throws, if any.
inline std::optional<orientkit::InputError> error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const orientkit::InputError& e) {
    return e;
  }
  return std::nullopt;
}

/// Runs f and expects an InputError naming `argument` and `index`, whose message contains
/// `problem`.
inline ::testing::AssertionResult throws_input_error(const std::function<void()>& f,
                                                     const std::string& argument, std::size_t index,
                                                     const std::string& problem) {
  try {
    f();
  } catch (const orientkit::InputError& e) {
    const std::string what = e.what();
    if (e.argument() != argument || e.index() != index || what.find(problem) == std::string::npos) {
      return ::testing::AssertionFailure()
             << "InputError(argument=\"" << e.argument() << "\", index=" << e.index() << ", \""
             << what << "\"), expected (\"" << argument << "\", " << index << ", \"" << problem
             << "\")";
    }
    return ::testing::AssertionSuccess();
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "other exception: " << e.what();
  }
  return ::testing::AssertionFailure() << "no exception";
}

}  // namespace oktest
