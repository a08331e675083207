// Repairing drifted and sheared matrices: orientkit's batch::orthonormalize, `nearest` and
// `cross`, against the polar factor U V^T of Eigen's JacobiSVD on the same matrices.
//
// Data (10^5 matrices each, det > 0):
//   drifted  random rotations plus independent N(0, 1e-3) noise on every entry (the
//            drifted matrices users repair: imported data, transforms accumulated by scripts)
//   sheared  random rotations times I + N(0, 0.1) (shears and non-uniform scales up to ~30%)
// Errors: `nearest` and the SVD against the long-double SVD polar factor (max entry difference);
// `cross` against the long-double Fig. 2.14 construction of the same matrix.
#include "bench_support.hpp"
#include "orientkit/batch.hpp"
#include "orientkit/orthonormalize.hpp"

namespace {

using namespace okbench;
namespace ok = orientkit;

constexpr std::size_t kN = 100000;

std::vector<double> make_matrices(double sigma, bool multiplicative, unsigned seed) {
  const std::vector<double> q = random_quats(kN, seed);
  std::mt19937_64 rng(seed + 100);
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<double> m(9 * kN);
  for (std::size_t i = 0; i < kN; ++i) {
    const Eigen::Matrix3d r =
        Eigen::Quaterniond(q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]).toRotationMatrix();
    Eigen::Matrix3d noise;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) noise(a, b) = g(rng);
    const Eigen::Matrix3d d = multiplicative
                                  ? Eigen::Matrix3d(r * (Eigen::Matrix3d::Identity() + noise))
                                  : Eigen::Matrix3d(r + noise);
    Eigen::Map<RowM> dst(&m[9 * i]);
    dst = d;
  }
  return m;
}

const std::vector<double>& drifted() {
  static const std::vector<double> m = make_matrices(1e-3, false, 11);
  return m;
}
const std::vector<double>& sheared() {
  static const std::vector<double> m = make_matrices(0.1, true, 12);
  return m;
}

/// Fig. 2.14 in long double: x = c0/|c0|, z = x × c1 / |x × c1|, y = z × x.
ML cross_ld(const ML& m) {
  using V = Eigen::Matrix<LD, 3, 1>;
  const V x = m.col(0).normalized();
  const V z = x.cross(V(m.col(1))).normalized();
  ML r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

double error_of(const std::vector<double>& in, const std::vector<double>& out, bool cross) {
  LD worst = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    const ML m = matrix_ld(&in[9 * i]);
    worst = std::max(worst, matrix_max_diff(&out[9 * i], cross ? cross_ld(m) : polar_ld(m)));
  }
  return static_cast<double>(worst);
}

void run_orientkit(benchmark::State& state, const std::vector<double>& in, ok::OrthoMethod method,
                   const char* key) {
  std::vector<double> out(in.size());
  for (auto _ : state) {
    ok::batch::orthonormalize(in.data(), method, out.data(), kN);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  report(state, kN,
         cached_error(key, [&] { return error_of(in, out, method == ok::OrthoMethod::cross); }));
}

void run_eigen(benchmark::State& state, const std::vector<double>& in, const char* key) {
  std::vector<double> out(in.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < kN; ++i) {
      Eigen::Map<RowM> o(&out[9 * i]);
      o = eigen_svd_polar(Eigen::Map<const RowM>(&in[9 * i]));
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  report(state, kN, cached_error(key, [&] { return error_of(in, out, false); }));
}

void BM_nearest_drifted_orientkit(benchmark::State& state) {
  run_orientkit(state, drifted(), ok::OrthoMethod::nearest, "nearest_drifted/orientkit");
}
void BM_nearest_drifted_eigen(benchmark::State& state) {
  run_eigen(state, drifted(), "nearest_drifted/eigen");
}
void BM_cross_drifted_orientkit(benchmark::State& state) {
  run_orientkit(state, drifted(), ok::OrthoMethod::cross, "cross_drifted/orientkit");
}
void BM_cross_drifted_eigen(benchmark::State& state) {
  run_eigen(state, drifted(), "cross_drifted/eigen");
}
void BM_nearest_sheared_orientkit(benchmark::State& state) {
  run_orientkit(state, sheared(), ok::OrthoMethod::nearest, "nearest_sheared/orientkit");
}
void BM_nearest_sheared_eigen(benchmark::State& state) {
  run_eigen(state, sheared(), "nearest_sheared/eigen");
}

}  // namespace

BENCHMARK(BM_nearest_drifted_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_nearest_drifted_eigen)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_cross_drifted_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_cross_drifted_eigen)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_nearest_sheared_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_nearest_sheared_eigen)->Unit(benchmark::kMillisecond);
