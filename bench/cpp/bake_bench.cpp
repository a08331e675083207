// Baking slerp between keys: bake_rotation of 50 owners × 4000 samples (one call per owner, as
// the add-on makes them), quaternion and fixed xyz angle keys, against the same orientations
// sampled one SlerpSegment evaluation per sample (no channel values written), in the same run.
//
// Keys: per owner 41 unit quaternions at frames 0, 100, ..., 4000, each turned 0.2 to 1.5 rad
// from the previous one about a random axis; the bake samples every frame (4001 samples).
#include "bench_support.hpp"
#include "orientkit/angles.hpp"
#include "orientkit/bake.hpp"
#include "orientkit/interpolation.hpp"

namespace {

using namespace okbench;
namespace ok = orientkit;

constexpr std::size_t kOwners = 50;
constexpr std::size_t kKeys = 41;
constexpr double kFrames = 4000.0;

struct Owners {
  std::vector<double> key_times;
  std::vector<std::vector<double>> quats, angles;  // per owner, kKeys rows

  Owners() {
    for (std::size_t k = 0; k < kKeys; ++k) {
      key_times.push_back(kFrames * static_cast<double>(k) / static_cast<double>(kKeys - 1));
    }
    const ok::AxisOrder xyz{{0, 1, 2}};
    for (std::size_t j = 0; j < kOwners; ++j) {
      quats.push_back(random_walk_keys(kKeys, static_cast<unsigned>(10 + j)));
      std::vector<double> a(3 * kKeys);
      for (std::size_t k = 0; k < kKeys; ++k) {
        const ok::Quat<double> q(quats[j][4 * k], quats[j][4 * k + 1], quats[j][4 * k + 2],
                                 quats[j][4 * k + 3]);
        const ok::Vec3<double> v = ok::angles_from_quat<double>(q, xyz, ok::AngleKind::fixed);
        for (std::size_t c = 0; c < 3; ++c) a[3 * k + c] = v[static_cast<Eigen::Index>(c)];
      }
      angles.push_back(std::move(a));
    }
  }
};

const Owners& owners() {
  static const Owners d;
  return d;
}

/// Max angle between the bake's quaternion samples and the long-double slerp of the keys.
double bake_error(const ok::BakeResult& r, const std::vector<double>& quats) {
  const Owners& d = owners();
  const std::vector<QL> k = continuous_keys_ld(quats);
  LD worst = 0;
  std::size_t seg = 0;
  for (std::size_t s = 0; s < r.times.size(); ++s) {
    const double t = r.times[s];
    seg = t >= d.key_times[kKeys - 2] ? kKeys - 2
                                      : ok::find_segment(d.key_times.data(), kKeys, t, seg);
    const LD u = (static_cast<LD>(t) - static_cast<LD>(d.key_times[seg])) /
                 (static_cast<LD>(d.key_times[seg + 1]) - static_cast<LD>(d.key_times[seg]));
    worst = std::max(worst, angle_error(&r.values[4 * s], slerp_ld(k[seg], k[seg + 1], u)));
  }
  return static_cast<double>(worst);
}

void run_bake(benchmark::State& state, ok::Representation rep, const char* key) {
  const Owners& d = owners();
  ok::BakeOptions opt;
  opt.representation = rep;
  opt.method = ok::BakeMethod::slerp;
  opt.start = 0.0;
  opt.end = kFrames;
  std::size_t samples = 0;
  for (auto _ : state) {
    samples = 0;
    for (std::size_t j = 0; j < kOwners; ++j) {
      const std::vector<double>& v =
          rep == ok::Representation::quaternion ? d.quats[j] : d.angles[j];
      const ok::BakeResult r =
          ok::bake_rotation(d.key_times.data(), v.data(), kKeys, nullptr, opt, nullptr);
      samples += r.times.size();
      benchmark::DoNotOptimize(r.values.data());
    }
    benchmark::ClobberMemory();
  }
  double err = 0.0;
  if (rep == ok::Representation::quaternion) {
    err = cached_error(key, [&] {
      double worst = 0.0;
      for (std::size_t j = 0; j < kOwners; ++j) {
        const ok::BakeResult r =
            ok::bake_rotation(d.key_times.data(), d.quats[j].data(), kKeys, nullptr, opt, nullptr);
        worst = std::max(worst, bake_error(r, d.quats[j]));
      }
      return worst;
    });
  }
  report(state, samples, err);
}

/// The orientations alone, one SlerpSegment evaluation per sample: the per-sample path of a
/// bake that does not use the slerp sampler, without its channel values.
void BM_bake_quaternion_segments(benchmark::State& state) {
  const Owners& d = owners();
  const auto n_samples = static_cast<std::size_t>(kFrames) + 1;
  std::vector<double> out(4 * n_samples);
  for (auto _ : state) {
    for (std::size_t j = 0; j < kOwners; ++j) {
      std::vector<ok::Quat<double>> keys(kKeys);
      for (std::size_t k = 0; k < kKeys; ++k) {
        keys[k] = ok::Quat<double>(d.quats[j][4 * k], d.quats[j][4 * k + 1], d.quats[j][4 * k + 2],
                                   d.quats[j][4 * k + 3]);
      }
      ok::make_continuous(keys.data(), kKeys);
      std::vector<ok::SlerpSegment<double>> segs(kKeys - 1);
      for (std::size_t k = 0; k + 1 < kKeys; ++k) segs[k] = {keys[k], keys[k + 1], true};
      std::size_t seg = 0;
      for (std::size_t s = 0; s < n_samples; ++s) {
        const double t = static_cast<double>(s);
        seg = t >= d.key_times[kKeys - 2] ? kKeys - 2
                                          : ok::find_segment(d.key_times.data(), kKeys, t, seg);
        const ok::Quat<double> q =
            segs[seg](ok::segment_fraction(t, d.key_times[seg], d.key_times[seg + 1]));
        std::copy(q.data(), q.data() + 4, &out[4 * s]);
      }
      benchmark::DoNotOptimize(out.data());
    }
    benchmark::ClobberMemory();
  }
  report(state, kOwners * n_samples, 0.0);
}

void BM_bake_quaternion_orientkit(benchmark::State& state) {
  run_bake(state, ok::Representation::quaternion, "bake_quaternion");
}
void BM_bake_euler_orientkit(benchmark::State& state) {
  run_bake(state, ok::Representation::fixed, "bake_euler");
}

}  // namespace

BENCHMARK(BM_bake_quaternion_orientkit)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_bake_quaternion_segments)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_bake_euler_orientkit)->Unit(benchmark::kMillisecond);
