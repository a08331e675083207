// orientkit C++ benchmarks — shared data, long-double references and error measures.
//
// Every comparison runs orientkit and Eigen on the same data in the same binary; bench/report.py
// turns the Google Benchmark JSON into ns/op and ratios. Errors are measured once per benchmark,
// outside the timed loop, against references computed in long double.
//
// Quaternions are orientkit's [w, x, y, z] (4 doubles); matrices are 9 doubles, row-major, as in
// orientkit/batch.hpp.
#pragma once

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "orientkit/quaternion.hpp"

namespace okbench {

using LD = long double;
using QL = orientkit::Quat<LD>;
using ML = Eigen::Matrix<LD, 3, 3>;
using RowM = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

/// orientkit's [w, x, y, z] as an Eigen quaternion, and back.
inline Eigen::Quaterniond eigen_quat(const double* q) { return {q[0], q[1], q[2], q[3]}; }

inline void store(const Eigen::Quaterniond& q, double* out) {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}

/// n uniformly distributed unit quaternions [w, x, y, z] (normalized Gaussian 4-vectors).
inline std::vector<double> random_quats(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::vector<double> q(4 * n);
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector4d v(g(rng), g(rng), g(rng), g(rng));
    v.normalize();
    for (int c = 0; c < 4; ++c) q[4 * i + static_cast<std::size_t>(c)] = v[c];
  }
  return q;
}

/// n unit keys [w, x, y, z] of an animation: a random first key, then each key turned from the
/// previous one by 0.2 to 1.5 rad about a random axis (Blender users key turns well below a half
/// turn; squad's control points then stay on the keys' side, so Eigen's always-shortest slerp
/// computes the same curve).
inline std::vector<double> random_walk_keys(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> angle(0.2, 1.5);
  std::vector<double> q = random_quats(1, seed + 1);
  Eigen::Quaterniond cur(q[0], q[1], q[2], q[3]);
  for (std::size_t i = 1; i < n; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    cur = (cur * Eigen::Quaterniond(Eigen::AngleAxisd(angle(rng), axis))).normalized();
    q.insert(q.end(), {cur.w(), cur.x(), cur.y(), cur.z()});
  }
  return q;
}

inline QL quat_ld(const double* q) {
  QL r(static_cast<LD>(q[0]), static_cast<LD>(q[1]), static_cast<LD>(q[2]), static_cast<LD>(q[3]));
  return r / r.norm();
}

/// Rotation angle (rad) between the rotation of a (any non-zero quaternion) and unit r,
/// in long double: 4 asin(|â - r| / 2) with â = ±a/|a| on r's side.
inline LD angle_error(const double* a, const QL& r) {
  QL u = quat_ld(a);
  if (u.dot(r) < 0) u = -u;
  return LD(4) * std::asin(std::min<LD>(LD(1), (u - r).norm() / LD(2)));
}

/// Long-double slerp along the shorter arc between unit q0 and q1 (q1 already on q0's side).
inline QL slerp_ld(const QL& q0, const QL& q1, LD t) {
  const LD theta = LD(2) * std::atan2((q1 - q0).norm(), (q1 + q0).norm());
  if (theta < LD(1e-12)) {
    const QL q = (LD(1) - t) * q0 + t * q1;
    return q / q.norm();
  }
  const LD s = std::sin(theta);
  return (std::sin((LD(1) - t) * theta) / s) * q0 + (std::sin(t * theta) / s) * q1;
}

/// Key quaternions in long double, normalized and sign-continuous.
inline std::vector<QL> continuous_keys_ld(const std::vector<double>& q) {
  std::vector<QL> k(q.size() / 4);
  for (std::size_t i = 0; i < k.size(); ++i) {
    k[i] = quat_ld(&q[4 * i]);
    if (i > 0 && k[i - 1].dot(k[i]) < 0) k[i] = -k[i];
  }
  return k;
}

/// Rotation angle of R_ref^T R for a (nearly) orthonormal R: |vee(skew part)| is the sine of it.
inline LD matrix_angle_error(const double* m, const ML& ref) {
  ML r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = static_cast<LD>(m[3 * i + j]);
  const ML a = ref.transpose() * r;
  const Eigen::Matrix<LD, 3, 1> v(a(2, 1) - a(1, 2), a(0, 2) - a(2, 0), a(1, 0) - a(0, 1));
  return std::asin(std::min<LD>(LD(1), v.norm() / LD(2)));
}

/// max |m - ref| over the 9 entries.
inline LD matrix_max_diff(const double* m, const ML& ref) {
  LD d = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      d = std::max(d, std::abs(static_cast<LD>(m[3 * i + j]) - ref(i, j)));
    }
  return d;
}

inline ML matrix_ld(const double* m) {
  ML r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = static_cast<LD>(m[3 * i + j]);
  return r;
}

/// Polar factor U V^T of a long-double SVD: the reference nearest rotation.
inline ML polar_ld(const ML& m) {
  Eigen::JacobiSVD<ML> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

/// Eigen's polar factor by JacobiSVD (the peer of orientkit's `nearest`).
inline Eigen::Matrix3d eigen_svd_polar(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

/// The measured error of a benchmark, computed on its first run only (the benchmark function is
/// called several times while Google Benchmark sizes its loop).
template <class F>
double cached_error(const std::string& key, F&& compute) {
  static std::mutex mu;
  static std::map<std::string, double> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, static_cast<double>(compute())).first;
  return it->second;
}

/// Counters every row reports: items per iteration (ns/op = real_time / items), the max error
/// and its unit ("rad": rotation angle; "abs": max entry difference).
inline void report(benchmark::State& state, std::size_t items, double max_error) {
  state.counters["items"] = static_cast<double>(items);
  state.counters["max_error"] = max_error;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * items));
}

}  // namespace okbench
