// orientkit — slerp keys: the Bezier handles that make per-channel quaternion curves play slerp
// (see slerp_keys.hpp for the construction and its error).
#include "orientkit/slerp_keys.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "checks.hpp"
#include "orientkit/quaternion.hpp"

namespace orientkit {
namespace {
using namespace orientkit::detail;

using Q = Quat<double>;
using MapQ = Eigen::Map<const Q>;

/// The handle length of a segment of half-angle θ (in [0, π/2]), relative to the slerp end
/// slopes: the slopes' direction keeps the path on the great circle, their length sets the speed
/// along it. 1 + c1 θ² + c2 θ⁴ + c3 θ⁶ is the least-squares fit (weighted by the error at
/// length 1) of the length that minimises the largest speed error of unit keys, over 80 angles in
/// (0, π/2]: 1.00007 at 45° between the keys, 1.0009 at 90°, 1.0125 at 179°, where it takes the
/// error from 0.30° to 0.075° (slerp_keys.hpp).
double handle_scale(double theta) {
  constexpr double c1 = 1.1355e-4, c2 = 2.36795e-3, c3 = -1.3075e-4;
  const double x = theta * theta;
  return 1.0 + x * (c1 + x * (c2 + x * c3));
}

/// A quaternion's length, scaled first (the squared norm of denormal components underflows).
double length(const Q& q) {
  const double scale = q.cwiseAbs().maxCoeff();
  return scale * (q / scale).norm();
}

/// One segment between two keys of non-zero length, the second on the first's side: the unit
/// keys, their lengths, the half-angle θ and the Hermite end slopes (per unit of t in [0, 1]).
struct Segment {
  Q m0 = Q::Zero(), m1 = Q::Zero();
  double s0 = 1.0, s1 = 1.0, theta = 0.0;

  Segment(const Q& q0, const Q& q1) : s0(length(q0)), s1(length(q1)) {
    const Q u0 = q0 / s0, u1 = q1 / s1;
    // atan2 of the chords is accurate at both ends of [0, π/2] (acos of the dot is not near 0).
    theta = 2.0 * std::atan2((u1 - u0).norm(), (u1 + u0).norm());
    // u1 − cos θ u0 and u0 − cos θ u1, formed from the chords (exact differences) as
    // c − (c·u) u, so their error is relative to sin θ, not to 1 (see SlerpSegment).
    const Q c0 = u1 - u0, c1 = u0 - u1;
    const Q w0 = c0 - c0.dot(u0) * u0;
    const Q w1 = c1 - c1.dot(u1) * u1;
    const double sin_theta = w0.norm();
    Q d0, d1;
    if (sin_theta > 64.0 * std::numeric_limits<double>::epsilon()) {
      const double factor = handle_scale(theta) * theta / sin_theta;
      d0 = factor * w0;
      d1 = -factor * w1;
    } else {  // θ → 0: θ / sin θ → 1, cos θ → 1 and the scale → 1, so d0 = d1 = u1 − u0 (to θ³)
      d0 = d1 = u1 - u0;
    }
    m0 = (s1 - s0) * u0 + s0 * d0;
    m1 = (s1 - s0) * u1 + s1 * d1;
  }
};

/// The segment's curve in the plane of its keys, where u0 = (1, 0), u1 = (cos θ, sin θ),
/// d0 = λ θ (0, 1) and d1 = λ θ (−sin θ, cos θ), λ = handle_scale(θ): its Hermite coefficients,
/// computed once.
struct PlaneCurve {
  double theta, p1x, p1y, m0x, m0y, m1x, m1y, s0;

  PlaneCurve(double theta_, double s0_, double s1) : theta(theta_), s0(s0_) {
    const double arc = handle_scale(theta) * theta, c = std::cos(theta), s = std::sin(theta);
    p1x = s1 * c;
    p1y = s1 * s;
    m0x = s1 - s0;
    m0y = s0 * arc;
    m1x = (s1 - s0) * c - s1 * arc * s;
    m1y = (s1 - s0) * s + s1 * arc * c;
  }

  /// Rotation error 2 |φ(t) − t θ| at t (φ the curve's angle from u0).
  double error(double t) const {
    const double t2 = t * t, t3 = t2 * t;
    const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t;
    const double h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    const double x = h00 * s0 + h10 * m0x + h01 * p1x + h11 * m1x;
    const double y = h10 * m0y + h01 * p1y + h11 * m1y;
    return 2.0 * std::abs(std::atan2(y, x) - t * theta);
  }
};

/// The largest plane error in [a, b] around the sampled bump at x (error ex; ea at a and eb at b,
/// neither above ex): Brent's search, seeded with those three samples, of parabolic steps
/// through the three best points so far and golden sections where a parabolic step would not
/// shrink the bracket, to 1e-7 of t (the error is flat at its maximum, so far below its float32
/// storage).
double bump_maximum(const PlaneCurve& curve, double a, double x, double b, double ea, double ex,
                    double eb) {
  constexpr double kGolden = 0.3819660112501051;  // (3 − √5) / 2
  constexpr double kTol = 1e-7;
  // w the second best point so far, v the third: the parabola's other two points.
  double w = a, ew = ea, v = b, ev = eb;
  double step = b - a, before = b - a;  // the last step and the one before it
  for (int it = 0; it < 64; ++it) {
    const double mid = 0.5 * (a + b);
    if (std::abs(x - mid) <= 2.0 * kTol - 0.5 * (b - a)) break;
    bool golden = true;
    if (std::abs(before) > kTol) {
      // The vertex of the parabola through (x, ex), (w, ew), (v, ev): x + p / q.
      const double r = (x - w) * (ex - ev);
      double q = (x - v) * (ex - ew);
      double p = (x - v) * q - (x - w) * r;
      q = 2.0 * (q - r);
      if (q > 0.0) p = -p;
      q = std::abs(q);
      const double older = before;
      before = step;
      // Accepted where it lies inside the bracket and moves less than half the step before last.
      if (std::abs(p) < std::abs(0.5 * q * older) && p > q * (a - x) && p < q * (b - x)) {
        step = p / q;
        const double u = x + step;
        if (u - a < 2.0 * kTol || b - u < 2.0 * kTol) step = std::copysign(kTol, mid - x);
        golden = false;
      }
    }
    if (golden) {
      before = x >= mid ? a - x : b - x;
      step = kGolden * before;
    }
    const double u = std::abs(step) >= kTol ? x + step : x + std::copysign(kTol, step);
    const double eu = curve.error(u);
    if (eu >= ex) {
      (u >= x ? a : b) = x;
      v = w;
      ev = ew;
      w = x;
      ew = ex;
      x = u;
      ex = eu;
    } else {
      (u < x ? a : b) = u;
      if (eu >= ew || w == x) {
        v = w;
        ev = ew;
        w = u;
        ew = eu;
      } else if (eu >= ev || v == x || v == w) {
        v = u;
        ev = eu;
      }
    }
  }
  return ex;
}

/// max over t in [0, 1] of the plane error: 32 samples, then each sampled bump within 10 % of the
/// largest refined. With the tuned handle length the error has up to four bumps of nearly equal
/// height (near t = 0.08, 0.34, 0.66, 0.92), so refining only the largest sample's could report a
/// lower bump.
double max_plane_error(double theta, double s0, double s1) {
  if (!(theta > 0.0)) return 0.0;
  const PlaneCurve curve(theta, s0, s1);
  constexpr int kSamples = 32;
  double sampled[kSamples + 1];
  sampled[0] = sampled[kSamples] = 0.0;  // the keys are exact
  double best = 0.0;
  for (int i = 1; i < kSamples; ++i) {
    sampled[i] = curve.error(double(i) / kSamples);
    best = std::max(best, sampled[i]);
  }
  double result = best;
  for (int i = 1; i < kSamples; ++i) {
    const bool bump = sampled[i] >= sampled[i - 1] && sampled[i] >= sampled[i + 1];
    if (bump && sampled[i] >= 0.9 * best) {
      result = std::max(result, bump_maximum(curve, double(i - 1) / kSamples, double(i) / kSamples,
                                             double(i + 1) / kSamples, sampled[i - 1], sampled[i],
                                             sampled[i + 1]));
    }
  }
  return result;
}

double as_float(double x) { return static_cast<double>(static_cast<float>(x)); }

/// Slerp of unit keys u0, u1 (same side) at t, times the length s0 + (s1 − s0) t.
Q scaled_slerp(const Q& u0, const Q& u1, double theta, double s0, double s1, double t) {
  Q u;
  const double sin_theta = std::sin(theta);
  if (sin_theta > 1e-8) {
    u = std::sin((1.0 - t) * theta) / sin_theta * u0 + std::sin(t * theta) / sin_theta * u1;
  } else {
    u = (1.0 - t) * u0 + t * u1;
  }
  return (s0 + (s1 - s0) * t) * quat_normalize<double>(u);
}

/// The fewest equal pieces (at most n_max) of a segment whose pieces' errors are within the
/// tolerance: the error only grows with the piece's angle, so doubling then bisecting finds it.
std::size_t pieces(const Segment& seg, double tolerance, std::size_t n_max, double whole_error) {
  const auto fits = [&](std::size_t n) {
    if (n == 1) return whole_error <= tolerance;
    for (std::size_t j = 0; j < n; ++j) {
      const double a = double(j) / double(n), b = double(j + 1) / double(n);
      const double sa = seg.s0 + (seg.s1 - seg.s0) * a, sb = seg.s0 + (seg.s1 - seg.s0) * b;
      if (max_plane_error(seg.theta / double(n), sa, sb) > tolerance) return false;
      if (seg.s0 == seg.s1) return true;  // equal pieces: one stands for all
    }
    return true;
  };
  if (fits(1)) return 1;
  std::size_t bad = 1, good = 2;
  while (good < n_max && !fits(good)) {
    bad = good;
    good = std::min(2 * good, n_max);
  }
  if (good >= n_max && !fits(n_max)) return n_max;
  while (good - bad > 1) {
    const std::size_t mid = bad + (good - bad) / 2;
    (fits(mid) ? good : bad) = mid;
  }
  return good;
}

}  // namespace

double slerp_segment_error(const double* q0, const double* q1) {
  const Q a = checked_quat("q0", q0, 0);
  Q b = checked_quat("q1", q1, 0);
  if (a.dot(b) < 0.0) b = -b;
  const Segment seg(a, b);
  return max_plane_error(seg.theta, seg.s0, seg.s1);
}

SlerpKeysResult slerp_keys(const double* times, const double* quats, std::size_t k,
                           const uint8_t* slerp, const uint8_t* keep_sign,
                           const SlerpKeysOptions& options) {
  check_key_times(times, k);
  for (std::size_t i = 0; i < k; ++i) checked_quat("key_quats", quats, i);
  if (!(options.tolerance >= 0.0)) throw InputError("tolerance", "tolerance must be >= 0");
  if (!(options.min_spacing >= 0.0) || !std::isfinite(options.min_spacing)) {
    throw InputError("min_spacing", "min_spacing must be finite and >= 0");
  }
  const auto is_slerp = [&](std::size_t i) { return i + 1 < k && (!slerp || slerp[i]); };

  SlerpKeysResult r;
  r.flipped.assign(k, 0);
  r.segment_error.assign(k > 0 ? k - 1 : 0, 0.0);
  std::vector<Q> keys(k);
  for (std::size_t i = 0; i < k; ++i) {
    keys[i] = MapQ(quats + 4 * i);
    if (i == 0) continue;
    // A slerp segment is always aligned (its handles assume it), whatever keep_sign says.
    const bool keep = keep_sign && keep_sign[i - 1] && !is_slerp(i - 1);
    const bool flip = keep ? r.flipped[i - 1] != 0 : keys[i - 1].dot(keys[i]) < 0.0;
    if (flip) {
      keys[i] = -keys[i];
      r.flipped[i] = 1;
    }
  }

  // The output keys: each input key, then the keys inserted into its segment.
  std::vector<std::size_t> first_out(k, 0);  // output index of input key i
  std::vector<double> whole_error(k, 0.0);   // the error of input segment i in one piece
  const auto add = [&](double t, const Q& v, std::int64_t source, bool slerp_from) {
    r.times.push_back(t);
    for (int c = 0; c < 4; ++c) r.values.push_back(v[c]);
    r.source.push_back(source);
    r.slerp.push_back(slerp_from ? 1 : 0);
  };
  for (std::size_t i = 0; i < k; ++i) {
    first_out[i] = r.times.size();
    add(times[i], keys[i], static_cast<std::int64_t>(i), is_slerp(i));
    if (!is_slerp(i)) continue;
    const Segment seg(keys[i], keys[i + 1]);
    whole_error[i] = max_plane_error(seg.theta, seg.s0, seg.s1);
    if (!(options.tolerance > 0.0)) continue;
    const double span = times[i + 1] - times[i];
    std::size_t n_max = 4096;
    if (options.min_spacing > 0.0) {
      n_max = static_cast<std::size_t>(std::clamp(span / options.min_spacing, 1.0, 4096.0));
    }
    std::size_t n = pieces(seg, options.tolerance, n_max, whole_error[i]);
    // Inserted times must stay strictly increasing once stored as float32.
    const auto increasing = [&](std::size_t m) {
      double before = as_float(times[i]);
      for (std::size_t j = 1; j <= m; ++j) {
        const double t =
            j < m ? as_float(times[i] + span * double(j) / double(m)) : as_float(times[i + 1]);
        if (!(t > before)) return false;
        before = t;
      }
      return true;
    };
    while (n > 1 && !increasing(n)) --n;
    const Q u0 = keys[i] / seg.s0, u1 = keys[i + 1] / seg.s1;
    for (std::size_t j = 1; j < n; ++j) {
      const double f = double(j) / double(n);
      Q v = scaled_slerp(u0, u1, seg.theta, seg.s0, seg.s1, f);
      for (int c = 0; c < 4; ++c) v[c] = as_float(v[c]);
      add(as_float(times[i] + span * f), v, -1, true);
    }
  }

  const std::size_t n = r.times.size();
  r.handle_left.assign(n * 8, 0.0);
  r.handle_right.assign(n * 8, 0.0);
  r.free_left.assign(n, 0);
  r.free_right.assign(n, 0);
  const auto value = [&](std::size_t i) { return MapQ(r.values.data() + 4 * i); };
  for (std::size_t i = 0; i < n; ++i) {  // the keys themselves where nothing is written
    for (std::size_t c = 0; c < 4; ++c) {
      for (double* h : {&r.handle_left[8 * i + 2 * c], &r.handle_right[8 * i + 2 * c]}) {
        h[0] = r.times[i];
        h[1] = r.values[4 * i + c];
      }
    }
  }
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (!r.slerp[i]) continue;
    const Segment seg(value(i), value(i + 1));
    const double third = (r.times[i + 1] - r.times[i]) / 3.0;
    for (std::size_t c = 0; c < 4; ++c) {
      const auto e = static_cast<Eigen::Index>(c);
      double* right = &r.handle_right[8 * i + 2 * c];
      double* left = &r.handle_left[8 * (i + 1) + 2 * c];
      right[0] = r.times[i] + third;
      right[1] = r.values[4 * i + c] + seg.m0[e] / 3.0;
      left[0] = r.times[i + 1] - third;
      left[1] = r.values[4 * (i + 1) + c] - seg.m1[e] / 3.0;
    }
    r.free_right[i] = r.free_left[i + 1] = 1;
  }
  // The curve's outer handles mirror the inner ones.
  const auto mirror = [&](std::size_t i, std::vector<double>& to, const std::vector<double>& from) {
    for (std::size_t c = 0; c < 4; ++c) {
      to[8 * i + 2 * c] = 2.0 * r.times[i] - from[8 * i + 2 * c];
      to[8 * i + 2 * c + 1] = 2.0 * r.values[4 * i + c] - from[8 * i + 2 * c + 1];
    }
  };
  if (n > 1 && r.slerp[0]) {
    mirror(0, r.handle_left, r.handle_right);
    r.free_left[0] = 1;
  }
  if (n > 1 && r.slerp[n - 2]) {
    mirror(n - 1, r.handle_right, r.handle_left);
    r.free_right[n - 1] = 1;
  }

  // Each input segment's error: the largest of its pieces'.
  for (std::size_t i = 0; i + 1 < k; ++i) {
    if (!is_slerp(i)) continue;
    if (first_out[i + 1] - first_out[i] == 1) {  // not cut: the same keys as whole_error's
      r.segment_error[i] = whole_error[i];
      continue;
    }
    double e = 0.0;
    for (std::size_t j = first_out[i]; j < first_out[i + 1]; ++j) {
      const Segment seg(value(j), value(j + 1));
      e = std::max(e, max_plane_error(seg.theta, seg.s0, seg.s1));
    }
    r.segment_error[i] = e;
  }
  return r;
}

}  // namespace orientkit
