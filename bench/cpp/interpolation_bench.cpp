// Sampling slerp and squad between keys: orientkit's batch::interpolate against Eigen's
// Quaternion::slerp on the same keys and sample times, and single slerp calls.
//
// Keys: 1001 unit quaternions at frames 0, 1000, ..., 10^6 (1000 key pairs), each turned 0.2 to
// 1.5 rad from the previous one about a random axis.
// Samples: 10^6, either every frame (1000 uniformly spaced samples per pair) or random sorted
// times. The Eigen rows get the segment and parameter of every sample precomputed (untimed).
#include <Eigen/Geometry>

#include "bench_support.hpp"
#include "orientkit/batch.hpp"
#include "orientkit/interpolation.hpp"

namespace {

using namespace okbench;
namespace ok = orientkit;

constexpr std::size_t kKeys = 1001;
constexpr std::size_t kPerPair = 1000;
constexpr std::size_t kSamples = (kKeys - 1) * kPerPair;

struct Data {
  std::vector<double> key_times, key_quats;
  std::vector<double> uniform, random;  // sample times
  std::vector<std::size_t> seg_u, seg_r;
  std::vector<double> par_u, par_r;  // segment parameter of each sample

  Data() : key_quats(random_walk_keys(kKeys, 1)) {
    for (std::size_t k = 0; k < kKeys; ++k) key_times.push_back(static_cast<double>(k * kPerPair));
    for (std::size_t s = 0; s < kSamples; ++s) uniform.push_back(static_cast<double>(s));
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> u(0.0, key_times.back());
    for (std::size_t s = 0; s < kSamples; ++s) random.push_back(u(rng));
    std::sort(random.begin(), random.end());
    locate(uniform, seg_u, par_u);
    locate(random, seg_r, par_r);
  }

  void locate(const std::vector<double>& x, std::vector<std::size_t>& seg,
              std::vector<double>& par) const {
    std::size_t hint = 0;
    for (double t : x) {
      hint = ok::find_segment(key_times.data(), kKeys, t, hint);
      seg.push_back(hint);
      par.push_back((t - key_times[hint]) / (key_times[hint + 1] - key_times[hint]));
    }
  }
};

const Data& data() {
  static const Data d;
  return d;
}

/// Max rotation angle between out and the long-double slerp of every sample.
double slerp_error(const std::vector<double>& out, const std::vector<std::size_t>& seg,
                   const std::vector<double>& samples) {
  const Data& d = data();
  const std::vector<QL> k = continuous_keys_ld(d.key_quats);
  LD worst = 0;
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const std::size_t i = seg[s];
    const LD u = (static_cast<LD>(samples[s]) - static_cast<LD>(d.key_times[i])) /
                 (static_cast<LD>(d.key_times[i + 1]) - static_cast<LD>(d.key_times[i]));
    worst = std::max(worst, angle_error(&out[4 * s], slerp_ld(k[i], k[i + 1], u)));
  }
  return static_cast<double>(worst);
}

void run_orientkit(benchmark::State& state, const std::vector<double>& samples,
                   const std::vector<std::size_t>& seg, const char* key,
                   ok::InterpolationMethod method) {
  const Data& d = data();
  std::vector<double> out(4 * samples.size());
  for (auto _ : state) {
    ok::batch::interpolate(d.key_times.data(), d.key_quats.data(), kKeys, samples.data(),
                           samples.size(), method, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  double err;
  if (method == ok::InterpolationMethod::slerp) {
    err = cached_error(key, [&] { return slerp_error(out, seg, samples); });
  } else {
    err = cached_error(key, [&] {
      // Long-double squad with long-double control points.
      const std::vector<QL> k = continuous_keys_ld(d.key_quats);
      std::vector<QL> a(kKeys), b(kKeys);
      ok::squad_controls<LD>(d.key_times.data(), k.data(), kKeys, a.data(), b.data());
      LD worst = 0;
      for (std::size_t s = 0; s < samples.size(); ++s) {
        const std::size_t i = seg[s];
        const LD u = (static_cast<LD>(samples[s]) - static_cast<LD>(d.key_times[i])) /
                     (static_cast<LD>(d.key_times[i + 1]) - static_cast<LD>(d.key_times[i]));
        const QL r = ok::squad<LD>(k[i], a[i], b[i + 1], k[i + 1], u);
        worst = std::max(worst, angle_error(&out[4 * s], QL(r / r.norm())));
      }
      return worst;
    });
  }
  report(state, samples.size(), err);
}

void run_eigen_slerp(benchmark::State& state, const std::vector<std::size_t>& seg,
                     const std::vector<double>& par, const std::vector<double>& samples,
                     const char* key) {
  const Data& d = data();
  std::vector<Eigen::Quaterniond> keys(kKeys);
  for (std::size_t k = 0; k < kKeys; ++k) keys[k] = eigen_quat(&d.key_quats[4 * k]);
  std::vector<double> out(4 * seg.size());
  for (auto _ : state) {
    for (std::size_t s = 0; s < seg.size(); ++s) {
      store(keys[seg[s]].slerp(par[s], keys[seg[s] + 1]), &out[4 * s]);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  report(state, seg.size(), cached_error(key, [&] { return slerp_error(out, seg, samples); }));
}

void BM_slerp_uniform_orientkit(benchmark::State& state) {
  run_orientkit(state, data().uniform, data().seg_u, "slerp_uniform/orientkit",
                ok::InterpolationMethod::slerp);
}
void BM_slerp_uniform_eigen(benchmark::State& state) {
  run_eigen_slerp(state, data().seg_u, data().par_u, data().uniform, "slerp_uniform/eigen");
}
void BM_slerp_random_orientkit(benchmark::State& state) {
  run_orientkit(state, data().random, data().seg_r, "slerp_random/orientkit",
                ok::InterpolationMethod::slerp);
}
void BM_slerp_random_eigen(benchmark::State& state) {
  run_eigen_slerp(state, data().seg_r, data().par_r, data().random, "slerp_random/eigen");
}

// Squad: Eigen has none; its row is Shoemake's formula from three Eigen slerps, with orientkit's
// control points (computed untimed).
void BM_squad_uniform_orientkit(benchmark::State& state) {
  run_orientkit(state, data().uniform, data().seg_u, "squad_uniform/orientkit",
                ok::InterpolationMethod::squad);
}
void BM_squad_uniform_eigen(benchmark::State& state) {
  const Data& d = data();
  std::vector<ok::Quat<double>> k(kKeys), a(kKeys), b(kKeys);
  for (std::size_t i = 0; i < kKeys; ++i)
    k[i] = Eigen::Map<const ok::Quat<double>>(&d.key_quats[4 * i]);
  ok::make_continuous(k.data(), kKeys);
  ok::squad_controls<double>(d.key_times.data(), k.data(), kKeys, a.data(), b.data());
  std::vector<Eigen::Quaterniond> ek(kKeys), ea(kKeys), eb(kKeys);
  for (std::size_t i = 0; i < kKeys; ++i) {
    ek[i] = eigen_quat(k[i].data());
    ea[i] = eigen_quat(a[i].data());
    eb[i] = eigen_quat(b[i].data());
  }
  const auto& seg = d.seg_u;
  const auto& par = d.par_u;
  std::vector<double> out(4 * seg.size());
  for (auto _ : state) {
    for (std::size_t s = 0; s < seg.size(); ++s) {
      const std::size_t i = seg[s];
      const double t = par[s];
      const Eigen::Quaterniond pq = ek[i].slerp(t, ek[i + 1]);
      const Eigen::Quaterniond ab = ea[i].slerp(t, eb[i + 1]);
      store(pq.slerp(2.0 * t * (1.0 - t), ab), &out[4 * s]);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  const double err = cached_error("squad_uniform/eigen", [&] {
    const std::vector<QL> kl = continuous_keys_ld(d.key_quats);
    std::vector<QL> al(kKeys), bl(kKeys);
    ok::squad_controls<LD>(d.key_times.data(), kl.data(), kKeys, al.data(), bl.data());
    LD worst = 0;
    for (std::size_t s = 0; s < seg.size(); ++s) {
      const std::size_t i = seg[s];
      const QL r = ok::squad<LD>(kl[i], al[i], bl[i + 1], kl[i + 1], static_cast<LD>(par[s]));
      worst = std::max(worst, angle_error(&out[4 * s], QL(r / r.norm())));
    }
    return worst;
  });
  report(state, seg.size(), err);
}

// Single calls: a new key pair and parameter every call (nothing to reuse per segment).
struct Calls {
  std::vector<double> q0 = random_quats(kSamples, 3), q1 = random_quats(kSamples, 4);
  std::vector<double> t;
  Calls() {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t s = 0; s < kSamples; ++s) t.push_back(u(rng));
  }
};
const Calls& calls() {
  static const Calls c;
  return c;
}

double calls_error(const std::vector<double>& out) {
  const Calls& c = calls();
  LD worst = 0;
  for (std::size_t s = 0; s < kSamples; ++s) {
    const QL a = quat_ld(&c.q0[4 * s]);
    QL b = quat_ld(&c.q1[4 * s]);
    if (a.dot(b) < 0) b = -b;
    worst = std::max(worst, angle_error(&out[4 * s], slerp_ld(a, b, static_cast<LD>(c.t[s]))));
  }
  return static_cast<double>(worst);
}

void BM_slerp_call_orientkit(benchmark::State& state) {
  const Calls& c = calls();
  std::vector<double> out(4 * kSamples);
  for (auto _ : state) {
    for (std::size_t s = 0; s < kSamples; ++s) {
      Eigen::Map<ok::Quat<double>> o(&out[4 * s]);
      o = ok::slerp<double>(Eigen::Map<const ok::Quat<double>>(&c.q0[4 * s]),
                            Eigen::Map<const ok::Quat<double>>(&c.q1[4 * s]), c.t[s]);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  report(state, kSamples, cached_error("slerp_call/orientkit", [&] { return calls_error(out); }));
}

void BM_slerp_call_eigen(benchmark::State& state) {
  const Calls& c = calls();
  std::vector<double> out(4 * kSamples);
  for (auto _ : state) {
    for (std::size_t s = 0; s < kSamples; ++s) {
      store(eigen_quat(&c.q0[4 * s]).slerp(c.t[s], eigen_quat(&c.q1[4 * s])), &out[4 * s]);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  report(state, kSamples, cached_error("slerp_call/eigen", [&] { return calls_error(out); }));
}

}  // namespace

BENCHMARK(BM_slerp_uniform_orientkit)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_slerp_uniform_eigen)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_slerp_random_orientkit)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_slerp_random_eigen)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_squad_uniform_orientkit)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_squad_uniform_eigen)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_slerp_call_orientkit)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_slerp_call_eigen)->Unit(benchmark::kMillisecond)->UseRealTime();
