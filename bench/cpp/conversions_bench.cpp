// Batch conversions: orientkit's batch functions against the equivalent Eigen calls on the same
// data (10^5 elements each). Fixed x-y-z angles are Blender's 'XYZ' mode: R = Rz(a3) Ry(a2) Rx(a1).
// Errors are rotation angles against long-double references of the same inputs.
#include "bench_support.hpp"
#include "orientkit/angles.hpp"
#include "orientkit/batch.hpp"

namespace {

using namespace okbench;
namespace ok = orientkit;

constexpr std::size_t kN = 100000;

struct Data {
  std::vector<double> quats = random_quats(kN, 21);
  std::vector<double> matrices, angles;
  Data() {
    for (std::size_t i = 0; i < kN; ++i) {
      const Eigen::Matrix3d r =
          Eigen::Quaterniond(quats[4 * i], quats[4 * i + 1], quats[4 * i + 2], quats[4 * i + 3])
              .toRotationMatrix();
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) matrices.push_back(r(a, b));
    }
    std::mt19937_64 rng(22);
    std::uniform_real_distribution<double> full(-3.14159, 3.14159), half(-1.5707, 1.5707);
    for (std::size_t i = 0; i < kN; ++i) {
      angles.push_back(full(rng));
      angles.push_back(half(rng));
      angles.push_back(full(rng));
    }
  }
};

const Data& data() {
  static const Data d;
  return d;
}

const ok::AxisOrder kXyz{{0, 1, 2}};

/// Long-double quaternion of fixed x-y-z angles (a1 about x first).
QL quat_of_angles_ld(const double* a) {
  using AA = Eigen::AngleAxis<LD>;
  using V = Eigen::Matrix<LD, 3, 1>;
  const Eigen::Quaternion<LD> q = AA(static_cast<LD>(a[2]), V::UnitZ()) *
                                  AA(static_cast<LD>(a[1]), V::UnitY()) *
                                  AA(static_cast<LD>(a[0]), V::UnitX());
  return QL(q.w(), q.x(), q.y(), q.z());
}

// The error of each kind of output, against long double.
double quats_vs_matrices(const std::vector<double>& out) {
  LD worst = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    const ML m = matrix_ld(&data().matrices[9 * i]);
    // The exact quaternion of the (double, orthonormal to rounding) input matrix: that of its
    // long-double polar factor.
    const ML r = polar_ld(m);
    const Eigen::Quaternion<LD> q(r);
    worst = std::max(worst, angle_error(&out[4 * i], QL(q.w(), q.x(), q.y(), q.z())));
  }
  return static_cast<double>(worst);
}

double matrices_vs_quats(const std::vector<double>& out) {
  LD worst = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    const QL q = quat_ld(&data().quats[4 * i]);
    const ML r = Eigen::Quaternion<LD>(q[0], q[1], q[2], q[3]).toRotationMatrix();
    worst = std::max(worst, matrix_angle_error(&out[9 * i], r));
  }
  return static_cast<double>(worst);
}

double quats_vs_angles(const std::vector<double>& out) {
  LD worst = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    worst = std::max(worst, angle_error(&out[4 * i], quat_of_angles_ld(&data().angles[3 * i])));
  }
  return static_cast<double>(worst);
}

double angles_vs_quats(const std::vector<double>& out) {
  LD worst = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    // The rotation of the output angles (in long double) against the input quaternion.
    const QL r = quat_of_angles_ld(&out[3 * i]);
    QL u = quat_ld(&data().quats[4 * i]);
    if (u.dot(r) < 0) u = -u;
    worst = std::max(worst, LD(4) * std::asin(std::min<LD>(LD(1), (u - r).norm() / LD(2))));
  }
  return static_cast<double>(worst);
}

template <class F>
void timed(benchmark::State& state, std::vector<double>& out, F&& body) {
  for (auto _ : state) {
    body();
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}

void BM_quat_from_matrix_orientkit(benchmark::State& state) {
  std::vector<double> out(4 * kN);
  timed(state, out, [&] { ok::batch::quat_from_matrix(data().matrices.data(), out.data(), kN); });
  report(state, kN,
         cached_error("quat_from_matrix/orientkit", [&] { return quats_vs_matrices(out); }));
}
void BM_quat_from_matrix_eigen(benchmark::State& state) {
  std::vector<double> out(4 * kN);
  timed(state, out, [&] {
    for (std::size_t i = 0; i < kN; ++i) {
      const Eigen::Matrix3d m = Eigen::Map<const RowM>(&data().matrices[9 * i]);
      store(Eigen::Quaterniond(m), &out[4 * i]);
    }
  });
  report(state, kN, cached_error("quat_from_matrix/eigen", [&] { return quats_vs_matrices(out); }));
}

void BM_matrix_from_quat_orientkit(benchmark::State& state) {
  std::vector<double> out(9 * kN);
  timed(state, out, [&] { ok::batch::matrix_from_quat(data().quats.data(), out.data(), kN); });
  report(state, kN,
         cached_error("matrix_from_quat/orientkit", [&] { return matrices_vs_quats(out); }));
}
void BM_matrix_from_quat_eigen(benchmark::State& state) {
  std::vector<double> out(9 * kN);
  timed(state, out, [&] {
    for (std::size_t i = 0; i < kN; ++i) {
      Eigen::Map<RowM> o(&out[9 * i]);
      o = eigen_quat(&data().quats[4 * i]).normalized().toRotationMatrix();
    }
  });
  report(state, kN, cached_error("matrix_from_quat/eigen", [&] { return matrices_vs_quats(out); }));
}

void BM_quat_from_angles_orientkit(benchmark::State& state) {
  std::vector<double> out(4 * kN);
  timed(state, out, [&] {
    ok::batch::quat_from_angles(data().angles.data(), kXyz, ok::AngleKind::fixed, out.data(), kN);
  });
  report(state, kN,
         cached_error("quat_from_angles/orientkit", [&] { return quats_vs_angles(out); }));
}
void BM_quat_from_angles_eigen(benchmark::State& state) {
  std::vector<double> out(4 * kN);
  timed(state, out, [&] {
    for (std::size_t i = 0; i < kN; ++i) {
      const double* a = &data().angles[3 * i];
      const Eigen::Quaterniond q = Eigen::AngleAxisd(a[2], Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(a[1], Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(a[0], Eigen::Vector3d::UnitX());
      store(q, &out[4 * i]);
    }
  });
  report(state, kN, cached_error("quat_from_angles/eigen", [&] { return quats_vs_angles(out); }));
}

void BM_angles_from_quat_orientkit(benchmark::State& state) {
  std::vector<double> out(3 * kN);
  timed(state, out, [&] {
    ok::batch::angles_from_quat(data().quats.data(), kXyz, ok::AngleKind::fixed, out.data(), kN);
  });
  report(state, kN,
         cached_error("angles_from_quat/orientkit", [&] { return angles_vs_quats(out); }));
}
void BM_angles_from_quat_eigen(benchmark::State& state) {
  std::vector<double> out(3 * kN);
  timed(state, out, [&] {
    for (std::size_t i = 0; i < kN; ++i) {
      // eulerAngles(2, 1, 0): R = Rz(e0) Ry(e1) Rx(e2), so the x-y-z angles are reversed.
      const Eigen::Vector3d e =
          eigen_quat(&data().quats[4 * i]).normalized().toRotationMatrix().eulerAngles(2, 1, 0);
      out[3 * i] = e[2];
      out[3 * i + 1] = e[1];
      out[3 * i + 2] = e[0];
    }
  });
  report(state, kN, cached_error("angles_from_quat/eigen", [&] { return angles_vs_quats(out); }));
}

}  // namespace

BENCHMARK(BM_quat_from_matrix_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_quat_from_matrix_eigen)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_matrix_from_quat_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_matrix_from_quat_eigen)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_quat_from_angles_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_quat_from_angles_eigen)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_angles_from_quat_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_angles_from_quat_eigen)->Unit(benchmark::kMillisecond);
