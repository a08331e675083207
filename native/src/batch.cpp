// orientkit — batch entry points: validation and loops over contiguous double arrays.
#include "orientkit/batch.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "checks.hpp"
#include "orientkit/interpolation.hpp"
#include "orientkit/orthonormalize.hpp"
#include "orientkit/path.hpp"

namespace orientkit::batch {
namespace {
using namespace orientkit::detail;

using Q = Quat<double>;
using V = Vec3<double>;
using M = Mat3<double>;
using MapQ = Eigen::Map<const Q>;
using MapV = Eigen::Map<const V>;
using MapM = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
using OutQ = Eigen::Map<Q>;
using OutV = Eigen::Map<V>;
using OutM = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;

/// Calls sample(segment, u) for each sample time inside the key range and hold(key) outside.
template <class Sample, class Hold>
void for_each_sample(const double* key_times, std::size_t n_keys, const double* samples,
                     std::size_t n_samples, Sample&& sample, Hold&& hold) {
  const double first = key_times[0], last = key_times[n_keys - 1];
  std::size_t seg = 0;
  for (std::size_t s = 0; s < n_samples; ++s) {
    const double x = samples[s];
    if (x <= first) {
      hold(s, std::size_t{0});
    } else if (x >= last) {
      hold(s, n_keys - 1);
    } else {
      seg = find_segment(key_times, n_keys, x, seg);
      sample(s, seg, segment_fraction(x, key_times[seg], key_times[seg + 1]));
    }
  }
}

// Slerp sampling runs lane by lane on 4-wide vectors: GCC/Clang vector extensions where the
// compiler has them (ORIENTKIT_VECTOR_LANES), else (MSVC, or a build with ORIENTKIT_PORTABLE_LANES
// defined) Lanes4, plain loops over arrays of 4 that the compilers vectorize. Both run the same
// operations in the same order per lane; they differ only where a compiler contracts a * b + c
// to an FMA. The x86-64 Linux build compiles the vector-extension loops twice, for x86-64-v3 (AVX2
// and FMA, with a * b + c contracted to FMA by GCC) and for the baseline (SSE2), and picks one
// when the module loads (an ifunc, which needs the compiler runtime's CPU model:
// ORIENTKIT_NO_CPU_DISPATCH builds the baseline only, for toolchains without it). Either way every
// sample goes through the same instructions, wherever it sits in the batch, so a sample's value
// does not depend on the other samples.
#if defined(__GNUC__) || defined(__clang__)
#define ORIENTKIT_VECTOR_LANES 1
#endif

#if !defined(ORIENTKIT_VECTOR_LANES) || defined(ORIENTKIT_NO_CPU_DISPATCH)
#define ORIENTKIT_CLONES
#elif defined(__x86_64__) && defined(__linux__) && defined(__GNUC__) && !defined(__clang__)
#define ORIENTKIT_CLONES \
  __attribute__((target_clones("arch=x86-64-v3", "default"), optimize("fp-contract=fast")))
#elif defined(__x86_64__) && defined(__linux__) && defined(__clang__)
#define ORIENTKIT_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define ORIENTKIT_CLONES
#endif

/// Four lanes of T with the element-wise operators the samplers use; a comparison gives a mask
/// of all-ones (true) or zero lanes, as the vector extensions do.
template <class T>
struct Lanes4 {
  T v[4];
  T operator[](std::size_t i) const { return v[i]; }
  T& operator[](std::size_t i) { return v[i]; }
};
using Mask4 = Lanes4<std::uint64_t>;

template <class T, class F>
Lanes4<T> lanewise(F&& f) {
  Lanes4<T> r;
  for (std::size_t i = 0; i < 4; ++i) r.v[i] = f(i);
  return r;
}
#define ORIENTKIT_LANES4_OP(op)                                             \
  template <class T>                                                        \
  Lanes4<T> operator op(const Lanes4<T>& a, const Lanes4<T>& b) {           \
    return lanewise<T>([&](std::size_t i) { return T(a.v[i] op b.v[i]); }); \
  }                                                                         \
  template <class T>                                                        \
  Lanes4<T> operator op(const Lanes4<T>& a, T b) {                          \
    return lanewise<T>([&](std::size_t i) { return T(a.v[i] op b); });      \
  }                                                                         \
  template <class T>                                                        \
  Lanes4<T> operator op(T a, const Lanes4<T>& b) {                          \
    return lanewise<T>([&](std::size_t i) { return T(a op b.v[i]); });      \
  }
ORIENTKIT_LANES4_OP(+)
ORIENTKIT_LANES4_OP(-)
ORIENTKIT_LANES4_OP(*)
ORIENTKIT_LANES4_OP(&)
#undef ORIENTKIT_LANES4_OP
#define ORIENTKIT_LANES4_CMP(op)                                                               \
  template <class T>                                                                           \
  Mask4 operator op(const Lanes4<T>& a, T b) {                                                 \
    return lanewise<std::uint64_t>([&](std::size_t i) { return a.v[i] op b ? ~0ULL : 0ULL; }); \
  }
ORIENTKIT_LANES4_CMP(<)
ORIENTKIT_LANES4_CMP(>)
ORIENTKIT_LANES4_CMP(==)
#undef ORIENTKIT_LANES4_CMP
template <class T>
Lanes4<T>& operator|=(Lanes4<T>& a, const Lanes4<T>& b) {
  for (std::size_t i = 0; i < 4; ++i) a.v[i] |= b.v[i];
  return a;
}

struct PortableLanes {
  using D = Lanes4<double>;
  using U = Mask4;
};
#if defined(ORIENTKIT_VECTOR_LANES)
struct VectorLanes {
  using D = double __attribute__((vector_size(32)));
  using U = std::uint64_t __attribute__((vector_size(32)));
};
#endif

/// A branch-free scan of the exponent bits (the common case: all finite). It only answers:
/// an exception thrown through a target_clones function ends in std::terminate with GCC 12,
/// so the caller throws (check_sample_times).
template <class L>
EIGEN_ALWAYS_INLINE bool all_finite_lanes(const double* x, std::size_t n) {
  using U4 = typename L::U;
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ULL;  // all ones: inf or NaN
  U4 bad = U4{};
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    U4 bits;
    std::memcpy(&bits, x + i, sizeof bits);  // unaligned load without a misaligned pointer
    bad |= (bits & kExponent) == kExponent;
  }
  bool any = (bad[0] | bad[1] | bad[2] | bad[3]) != 0;
  for (; i < n; ++i) any = any || !std::isfinite(x[i]);
  return !any;
}

/// Slerp samples of one segment, from x[0] (strictly between the keys t0 < t1) as far as the
/// samples stay strictly between them, at most `n`: writes `sign` times each sample to out and
/// returns how many it wrote (>= 1).
template <class L>
EIGEN_ALWAYS_INLINE std::size_t slerp_run_lanes(const SlerpSampler<double>& g, double t0, double t1,
                                                const double* x, std::size_t n, double sign,
                                                double* out) {
  using V4 = typename L::D;
  V4 mid, tangent;
  for (int c = 0; c < 4; ++c) {
    mid[static_cast<std::size_t>(c)] = sign * g.mid[c];
    tangent[static_cast<std::size_t>(c)] = sign * g.tangent[c];
  }
  const double inv_h = 1.0 / (t1 - t0);
  auto put = [&](double c, double s, double* dst) {
    const V4 q = c * mid + (s * tangent + mid);
    std::memcpy(dst, &q, sizeof q);
  };
  // Eight samples (two vectors: independent polynomial chains to overlap) per step.
  std::size_t i = 0;
  while (i < n) {
    V4 x0, x1;
    std::size_t lanes = 8;
    if (i + 8 <= n) {
      std::memcpy(&x0, x + i, sizeof x0);
      std::memcpy(&x1, x + i + 4, sizeof x1);
    } else {
      lanes = n - i;
      double pad[8];
      for (std::size_t j = 0; j < 8; ++j) pad[j] = x[i + (j < lanes ? j : 0)];
      std::memcpy(&x0, pad, sizeof x0);
      std::memcpy(&x1, pad + 4, sizeof x1);
    }
    const auto in0 = (x0 > t0) & (x0 < t1), in1 = (x1 > t0) & (x1 < t1);
    const auto both = in0 & in1;
    if (lanes < 8 || (both[0] & both[1] & both[2] & both[3]) == 0) {
      // The run ends in this step: keep the samples up to the first one outside, and make the
      // lanes after it repeat the first sample (inside) so that no lane leaves the segment.
      std::size_t inside = 0;
      while (inside < lanes && (inside < 4 ? in0[inside] : in1[inside - 4]) != 0) ++inside;
      lanes = inside;
      double pad[8];
      for (std::size_t j = 0; j < 8; ++j) pad[j] = x[i + (j < lanes ? j : 0)];
      std::memcpy(&x0, pad, sizeof x0);
      std::memcpy(&x1, pad + 4, sizeof x1);
    }
    V4 c0, s0, c1, s1;
    g.cos_minus_one_and_sin_at((x0 - t0) * inv_h, c0, s0);
    g.cos_minus_one_and_sin_at((x1 - t0) * inv_h, c1, s1);
    double* o = out + 4 * i;
    if (lanes == 8) {
      put(c0[0], s0[0], o);
      put(c0[1], s0[1], o + 4);
      put(c0[2], s0[2], o + 8);
      put(c0[3], s0[3], o + 12);
      put(c1[0], s1[0], o + 16);
      put(c1[1], s1[1], o + 20);
      put(c1[2], s1[2], o + 24);
      put(c1[3], s1[3], o + 28);
      i += 8;
      continue;
    }
    for (std::size_t j = 0; j < lanes; ++j) {
      put(j < 4 ? c0[j] : c1[j - 4], j < 4 ? s0[j] : s1[j - 4], o + 4 * j);
    }
    return i + lanes;
  }
  return i;
}

#if defined(ORIENTKIT_VECTOR_LANES)
ORIENTKIT_CLONES
bool all_finite_samples(const double* x, std::size_t n) {
  return all_finite_lanes<VectorLanes>(x, n);
}

ORIENTKIT_CLONES
std::size_t slerp_run_vector(const SlerpSampler<double>& g, double t0, double t1, const double* x,
                             std::size_t n, double sign, double* out) {
  return slerp_run_lanes<VectorLanes>(g, t0, t1, x, n, sign, out);
}
#else
bool all_finite_samples(const double* x, std::size_t n) {
  return all_finite_lanes<PortableLanes>(x, n);
}
#endif

std::size_t slerp_run_portable(const SlerpSampler<double>& g, double t0, double t1, const double* x,
                               std::size_t n, double sign, double* out) {
  return slerp_run_lanes<PortableLanes>(g, t0, t1, x, n, sign, out);
}

using SlerpRun = std::size_t (*)(const SlerpSampler<double>&, double, double, const double*,
                                 std::size_t, double, double*);

SlerpRun slerp_run_for(SlerpLanes lanes) {
#if defined(ORIENTKIT_VECTOR_LANES)
  if (lanes == SlerpLanes::vector) return slerp_run_vector;
#endif
  (void)lanes;
  return slerp_run_portable;
}

/// check_samples, after the fast scan; check_samples itself finds the first bad index.
void check_sample_times(const double* x, std::size_t n) {
  if (!all_finite_samples(x, n)) check_samples(x, n);
}

}  // namespace

/// The product of finite a and b where a plain one overflowed (or cancelled infinities): of the
/// factors scaled by powers of two (exact), scaled back. False when the product itself is beyond
/// the double range.
bool scaled_product(const Q& a, const Q& b, Q& out) {
  if (a.cwiseAbs().maxCoeff() == 0.0 || b.cwiseAbs().maxCoeff() == 0.0) {
    out = Q::Zero();
    return true;
  }
  int ea = 0, eb = 0;
  const Q as = scaled_to_unit_exponent(a, ea), bs = scaled_to_unit_exponent(b, eb);
  const Q p = orientkit::quat_multiply<double>(as, bs);  // components below 16
  // Two steps: 2^(ea + eb) alone can be out of range where the product is not.
  out = p.unaryExpr([&](double c) { return std::scalbn(std::scalbn(c, ea), eb); });
  return out.allFinite();
}

void quat_multiply(const double* a, const double* b, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("a", a, 4, i);
    require_finite("b", b, 4, i);
    const MapQ ai(a + 4 * i), bi(b + 4 * i);
    Q r = orientkit::quat_multiply<double>(ai, bi);
    if (!r.allFinite() && !scaled_product(ai, bi, r)) {
      throw InputError("a", i, "the product a b is beyond the double range (|a| |b| > ~1.8e308)");
    }
    OutQ(out + 4 * i) = r;
  }
}

void quat_inverse(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Q qi = checked_quat("q", q, i);
    // Scaling by a power of two first (exact) keeps |q|^2 from underflowing or overflowing.
    int e = 0;
    const Q inv = orientkit::quat_inverse<double>(scaled_to_unit_exponent(qi, e));
    const Q r = inv.unaryExpr([e](double c) { return std::scalbn(c, -e); });
    if (!r.allFinite()) {
      throw InputError("q", i, "1/|q| is beyond the double range (|q| < ~5.6e-309)");
    }
    OutQ(out + 4 * i) = r;
  }
}

void quat_normalize(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) OutQ(out + 4 * i) = checked_unit_quat("q", q, i);
}

void quat_rotate(const double* q, const double* v, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Q u = checked_unit_quat("q", q, i);
    require_finite("v", v, 3, i);
    const MapV vi(v + 3 * i);
    const double big = vi.cwiseAbs().maxCoeff();
    if (big < 0x1p+1000 && big > 0x1p-960) {
      OutV(out + 3 * i) = orientkit::quat_rotate<double>(u, vi);
      continue;
    }
    // Near the double maximum 2 v x u overflows inside the rotation (and denormal v loses
    // digits): v is rotated at a scale near 1 (powers of two: exact) and scaled back.
    if (big == 0.0) {
      OutV(out + 3 * i) = V::Zero();
      continue;
    }
    int e = 0;
    const V r = orientkit::quat_rotate<double>(u, scaled_to_unit_exponent(vi, e));
    const V back = r.unaryExpr([e](double c) { return std::scalbn(c, e); });
    if (!back.allFinite()) {
      throw InputError("v", i, "the rotated vector is beyond the double range (|v| > ~1.8e308)");
    }
    OutV(out + 3 * i) = back;
  }
}

void quat_from_matrix(const double* m, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("m", m, 9, i);
    const M mi = MapM(m + 9 * i);
    OutQ(out + 4 * i) = orientkit::quat_from_matrix<double>(mi);
  }
}

void matrix_from_quat(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    OutM(out + 9 * i) = orientkit::matrix_from_quat<double>(checked_unit_quat("q", q, i));
  }
}

void quat_from_angles(const double* angles, AxisOrder order, AngleKind kind, double* out,
                      std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("angles", angles, 3, i);
    OutQ(out + 4 * i) = orientkit::quat_from_angles<double>(MapV(angles + 3 * i), order, kind);
  }
}

void angles_from_quat(const double* q, AxisOrder order, AngleKind kind, double* out,
                      std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    OutV(out + 3 * i) =
        orientkit::angles_from_quat<double>(checked_unit_quat("q", q, i), order, kind);
  }
}

void quat_from_axis_angle(const double* axis, const double* angle, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("axis", axis, 3, i);
    require_finite("angle", angle, 1, i);
    const V a = MapV(axis + 3 * i);
    const double scale = a.cwiseAbs().maxCoeff();
    if (scale == 0.0) throw InputError("axis", i, "zero axis");
    OutQ(out + 4 * i) = orientkit::quat_from_axis_angle<double>(a / scale, angle[i]);
  }
}

void axis_angle_from_quat(const double* q, double* axis, double* angle, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    V a;
    double th;
    // Not normalized first: a vector part far below w would lose its digits (denormal).
    orientkit::axis_angle_from_quat<double>(checked_quat("q", q, i), a, th);
    OutV(axis + 3 * i) = a;
    angle[i] = th;
  }
}

void quat_from_expmap(const double* v, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("v", v, 3, i);
    OutQ(out + 4 * i) = orientkit::quat_from_expmap<double>(MapV(v + 3 * i));
  }
}

void expmap_from_quat(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    OutV(out + 3 * i) = orientkit::expmap_from_quat<double>(checked_quat("q", q, i));
  }
}

void slerp(const double* q0, const double* q1, const double* t, bool shortest, double* out,
           std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Q a = checked_unit_quat("q0", q0, i);
    const Q b = checked_unit_quat("q1", q1, i);
    require_finite("t", t, 1, i);
    OutQ(out + 4 * i) = SlerpSegment<double>(a, b, shortest)(t[i]);
  }
}

void nlerp(const double* q0, const double* q1, const double* t, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Q a = checked_unit_quat("q0", q0, i);
    const Q b = checked_unit_quat("q1", q1, i);
    require_finite("t", t, 1, i);
    Q r = orientkit::nlerp<double>(a, b, t[i]);
    OutQ(out + 4 * i) = r;
  }
}

/// Whether p·q < 0, for finite p and q of any magnitude: where the plain dot product is not
/// finite or is so small that it may have underflowed (beyond ~1e±150), the sign is taken from
/// the factors scaled near 1 (a positive factor each: the sign is the same).
bool negative_dot(const Q& p, const Q& q) {
  const double d = p.dot(q);
  if (std::isfinite(d) && std::abs(d) > 0x1p-900) return d < 0.0;
  if (p.cwiseAbs().maxCoeff() == 0.0 || q.cwiseAbs().maxCoeff() == 0.0) return false;
  int ep = 0, eq = 0;
  return scaled_to_unit_exponent(p, ep).dot(scaled_to_unit_exponent(q, eq)) < 0.0;
}

void quat_make_continuous(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("q", q, 4, i);
    OutQ(out + 4 * i) = MapQ(q + 4 * i);
    if (i > 0 && negative_dot(MapQ(out + 4 * (i - 1)), MapQ(out + 4 * i))) {
      OutQ(out + 4 * i) = -MapQ(out + 4 * i);
    }
  }
}

SlerpLanes default_slerp_lanes() {
#if defined(ORIENTKIT_VECTOR_LANES) && !defined(ORIENTKIT_PORTABLE_LANES)
  return SlerpLanes::vector;
#else
  return SlerpLanes::portable;
#endif
}

void interpolate(const double* key_times, const double* key_quats, std::size_t n_keys,
                 const double* sample_times, std::size_t n_samples, InterpolationMethod method,
                 double* out) {
  interpolate(key_times, key_quats, n_keys, sample_times, n_samples, method, out,
              default_slerp_lanes());
}

void interpolate(const double* key_times, const double* key_quats, std::size_t n_keys,
                 const double* sample_times, std::size_t n_samples, InterpolationMethod method,
                 double* out, SlerpLanes lanes) {
  check_key_times(key_times, n_keys);
  check_sample_times(sample_times, n_samples);
  std::vector<Q> keys(n_keys);
  for (std::size_t k = 0; k < n_keys; ++k) keys[k] = checked_unit_quat("key_quats", key_quats, k);
  // Consecutive keys on the same side: every segment then takes the shortest path and the
  // output has no sign jumps at keys.
  make_continuous(keys.data(), n_keys);
  const SegmentPath path(key_times, std::move(keys), method);
  sample_path(path, key_times, sample_times, n_samples, nullptr, true, lanes, out);
}

/// (1 - u) a + u b for u in [0, 1], finite for finite a and b: near ± the double maximum it can
/// round past it, where the halves do not; the value lies between a and b.
double lerp_between(double a, double b, double u) {
  const double r = (1.0 - u) * a + u * b;
  if (std::isfinite(r)) return r;
  const double half = (1.0 - u) * (a / 2) + u * (b / 2);
  return std::clamp(2 * half, std::min(a, b), std::max(a, b));
}

void interpolate_linear(const double* key_times, const double* key_values, std::size_t n_keys,
                        std::size_t width, const double* sample_times, std::size_t n_samples,
                        double* out) {
  check_key_times(key_times, n_keys);
  check_samples(sample_times, n_samples);
  for (std::size_t k = 0; k < n_keys; ++k) require_finite("key_values", key_values, width, k);
  using Row = Eigen::Map<const Eigen::VectorXd>;
  using OutRow = Eigen::Map<Eigen::VectorXd>;
  const auto w = static_cast<Eigen::Index>(width);
  for_each_sample(
      key_times, n_keys, sample_times, n_samples,
      [&](std::size_t s, std::size_t k, double u) {
        OutRow row(out + width * s, w);
        row = (1.0 - u) * Row(key_values + width * k, w) + u * Row(key_values + width * (k + 1), w);
        if (row.allFinite()) return;
        for (std::size_t c = 0; c < width; ++c) {
          row[static_cast<Eigen::Index>(c)] =
              lerp_between(key_values[width * k + c], key_values[width * (k + 1) + c], u);
        }
      },
      [&](std::size_t s, std::size_t k) {
        OutRow(out + width * s, w) = Row(key_values + width * k, w);
      });
}

void interpolate_axis_angle(const double* key_times, const double* key_axes,
                            const double* key_angles, std::size_t n_keys,
                            const double* sample_times, std::size_t n_samples, double* axis_out,
                            double* angle_out) {
  check_key_times(key_times, n_keys);
  check_samples(sample_times, n_samples);
  std::vector<V> axes(n_keys);
  for (std::size_t k = 0; k < n_keys; ++k) {
    require_finite("key_axes", key_axes, 3, k);
    require_finite("key_angles", key_angles, 1, k);
    const V a = MapV(key_axes + 3 * k);
    const double scale = a.cwiseAbs().maxCoeff();
    if (scale == 0.0) throw InputError("key_axes", k, "zero axis");
    axes[k] = (a / scale).normalized();
  }
  for_each_sample(
      key_times, n_keys, sample_times, n_samples,
      [&](std::size_t s, std::size_t k, double u) {
        V axis;
        double angle;
        axis_angle_lerp<double>(axes[k], key_angles[k], axes[k + 1], key_angles[k + 1], u, axis,
                                angle);
        OutV(axis_out + 3 * s) = axis;
        angle_out[s] =
            std::isfinite(angle) ? angle : lerp_between(key_angles[k], key_angles[k + 1], u);
      },
      [&](std::size_t s, std::size_t k) {
        OutV(axis_out + 3 * s) = axes[k];
        angle_out[s] = key_angles[k];
      });
}

void orthonormalize(const double* m, OrthoMethod method, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("m", m, 9, i);
    const M mi = MapM(m + 9 * i);
    M r;
    const OrthoStatus status = method == OrthoMethod::cross ? orthonormalize_cross<double>(mi, r)
                                                            : orthonormalize_nearest<double>(mi, r);
    switch (status) {
      case OrthoStatus::ok:
        break;
      case OrthoStatus::zero_column:
        throw InputError("m", i, "zero column");
      case OrthoStatus::parallel_columns:
        throw InputError("m", i, "parallel columns 0 and 1");
      case OrthoStatus::non_positive_determinant:
        throw InputError("m", i, "determinant <= 0 (singular or a reflection)");
    }
    OutM(out + 9 * i) = r;
  }
}

}  // namespace orientkit::batch

namespace orientkit {

void sample_path(const SegmentPath& path, const double* key_times, const double* x, std::size_t n,
                 const double* progress, bool continuous, batch::SlerpLanes lanes, double* out) {
  using batch::MapQ, batch::OutQ, batch::Q;
  const batch::SlerpRun slerp_run = batch::slerp_run_for(lanes);
  const std::size_t n_keys = path.size();
  const double first = key_times[0], last = key_times[n_keys - 1];
  std::size_t seg = 0;
  Q prev = Q::Zero();
  auto put = [&](std::size_t s, Q q) {
    if (continuous && prev.dot(q) < 0.0) q = -q;
    OutQ(out + 4 * s) = q;
    prev = q;
  };
  for (std::size_t s = 0; s < n;) {
    const double t = x[s];
    if (t <= first || t >= last) {
      put(s++, path.key(t <= first ? 0 : n_keys - 1));
      continue;
    }
    seg = find_segment(key_times, n_keys, t, seg);
    const double t0 = key_times[seg], t1 = key_times[seg + 1];
    if (t == t0 || t == t1) {
      put(s++, path.key(t == t0 ? seg : seg + 1));
      continue;
    }
    const SlerpSampler<double>* sampler = progress == nullptr ? path.sampler(seg) : nullptr;
    if (sampler == nullptr) {
      put(s, path(seg, progress != nullptr ? progress[s] : segment_fraction(t, t0, t1)));
      ++s;
      continue;
    }
    // A run of samples inside the segment, all on the side of its first one: every two points
    // of the segment's arc have a positive dot (θ <= π/2; segments within 1e-12 of π/2 have
    // runs of one sample).
    const std::size_t avail = path.one_sign(seg) ? n - s : 1;
    double head[4];
    slerp_run(*sampler, t0, t1, x + s, 1, 1.0, head);
    const double sign = continuous && prev.dot(MapQ(head)) < 0.0 ? -1.0 : 1.0;
    const std::size_t end = s + slerp_run(*sampler, t0, t1, x + s, avail, sign, out + 4 * s);
    prev = MapQ(out + 4 * (end - 1));
    s = end;
  }
}

}  // namespace orientkit
