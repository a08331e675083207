// orientkit — fitting the fewest Bezier keys to an orientation curve (see fit.hpp).
#include "orientkit/fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "checks.hpp"

namespace orientkit {
namespace {

using Q = Quat<double>;

/// Times and values beyond this size are refused: the handles sit a third of a segment (of
/// time, and of a slope times it) away from the keys and must stay within the double range.
constexpr double kMaxMagnitude = 1e300;

struct Fitter {
  const double* t;
  const double* v;
  std::size_t m, width;
  Representation rep;
  AxisOrder order;
  double tol;
  double span;           // time unit of the slopes: t[m - 1] - t[0] (1 for a single sample)
  std::vector<Q> quats;  // the input orientation at every check time

  const double* row(std::size_t i) const { return v + width * i; }

  /// Slope of channel c at check index i, from the samples in [lo, hi] only, per `span` of time:
  /// a segment of length L changes by slope * L / span, at most |slope|, whatever the spacing
  /// (slopes per unit of time overflow for spacings near the smallest doubles). Slopes beyond
  /// the double range (spacings ~1e300 apart) are held at ±1e300: the fit measures the curves
  /// with the slopes it writes, so its error bound holds for them too.
  double slope(std::size_t i, std::size_t c, std::size_t lo, std::size_t hi) const {
    auto val = [&](std::size_t k) { return row(k)[c]; };
    // The change from sample a to b, per span: (v_b - v_a) span / (t_b - t_a).
    auto secant = [&](std::size_t a, std::size_t b) {
      const double dv = val(b) - val(a);
      return dv == 0.0 ? 0.0 : dv * (span / (t[b] - t[a]));
    };
    double s = 0.0;
    if (i > lo && i < hi) {  // central, non-uniform spacing (second order)
      const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
      s = h1 / (h0 + h1) * secant(i - 1, i) + h0 / (h0 + h1) * secant(i, i + 1);
    } else if (i == lo && hi >= lo + 2) {  // one-sided forward, second order
      const double h0 = t[i + 1] - t[i], h1 = t[i + 2] - t[i + 1];
      const double d0 = secant(i, i + 1), d1 = secant(i + 1, i + 2);
      s = d0 - (d1 - d0) * (h0 / (h0 + h1));
    } else if (i == hi && hi >= lo + 2) {  // one-sided backward, second order
      const double h1 = t[i] - t[i - 1], h0 = t[i - 1] - t[i - 2];
      const double d1 = secant(i - 1, i), d0 = secant(i - 2, i - 1);
      s = d1 + (d1 - d0) * (h1 / (h0 + h1));
    } else if (hi > lo) {
      s = secant(lo, hi);
    }
    if (!(std::abs(s) <= kMaxMagnitude)) s = std::isnan(s) ? 0.0 : std::copysign(kMaxMagnitude, s);
    return s;
  }

  /// A quaternion of the orientation Blender reads from model channel values, up to scale:
  /// quaternion channels as they are (Blender normalizes them, which changes no angle; zero
  /// holds no rotation), the others as a unit quaternion.
  Q model_quat(const double* y) const {
    switch (rep) {
      case Representation::quaternion:
        return Q(y[0], y[1], y[2], y[3]);
      case Representation::axis_angle: {
        const Vec3<double> axis(y[1], y[2], y[3]);
        const double n2 = axis.squaredNorm();
        if (!(n2 > 0.0)) return quat_identity<double>();
        return quat_from_axis_angle<double>(axis / std::sqrt(n2), y[0]);
      }
      case Representation::fixed:
      case Representation::euler:
        return quat_from_angles<double>(
            Vec3<double>(y[0], y[1], y[2]), order,
            rep == Representation::euler ? AngleKind::euler : AngleKind::fixed);
    }
    return Q::Zero();
  }

  /// Largest rotation angle between the Hermite segment (a -> b with the given end slopes) and
  /// the input at the check times strictly inside; stops early above `limit`. The comparison
  /// runs on sin²(θ/2) = |p ∧ q|² / (|p|² |q|²) (θ the rotation angle between the
  /// orientations of quaternions p and q, |p ∧ q|² = Σ_{i<j} (p_i q_j − p_j q_i)²): accurate to
  /// rounding for small angles, and without a square root or a division per check time.
  double segment_error(std::size_t a, std::size_t b, const double* sa, const double* sb,
                       double limit) const {
    const double len = t[b] - t[a], len_span = len / span;
    const double s_limit = limit >= kPi<double> ? std::numeric_limits<double>::infinity()
                                                : std::pow(std::sin(limit / 2.0), 2);
    double worst = 0.0;                 // largest sin²(θ/2)
    double c0[4], c1[4], c2[4], c3[4];  // y(u) = c0 + u (c1 + u (c2 + u c3)) per channel
    for (std::size_t c = 0; c < width; ++c) {
      const double y0 = row(a)[c], y1 = row(b)[c], m0 = len_span * sa[c], m1 = len_span * sb[c];
      c0[c] = y0;
      c1[c] = m0;
      c2[c] = 3.0 * (y1 - y0) - 2.0 * m0 - m1;
      c3[c] = 2.0 * (y0 - y1) + m0 + m1;
    }
    double y[4];
    for (std::size_t k = a + 1; k < b; ++k) {
      const double u = (t[k] - t[a]) / len;
      for (std::size_t c = 0; c < width; ++c) y[c] = c0[c] + u * (c1[c] + u * (c2[c] + u * c3[c]));
      Q p = model_quat(y);
      double n2 = p.squaredNorm();  // |q| = 1
      if (!(n2 > 1e-280 && n2 < 1e280)) {
        // Curve values so small or large that the products below would under- or overflow:
        // scaled (the same orientation). A zero or non-finite model holds no rotation: no fit.
        const double size = p.cwiseAbs().maxCoeff();
        if (!p.allFinite() || !(size > 0.0)) return kPi<double>;
        p /= size;
        n2 = p.squaredNorm();
      }
      const Q& q = quats[k];
      const double w01 = p[0] * q[1] - p[1] * q[0], w02 = p[0] * q[2] - p[2] * q[0],
                   w03 = p[0] * q[3] - p[3] * q[0], w12 = p[1] * q[2] - p[2] * q[1],
                   w13 = p[1] * q[3] - p[3] * q[1], w23 = p[2] * q[3] - p[3] * q[2];
      const double wedge = w01 * w01 + w02 * w02 + w03 * w03 + w12 * w12 + w13 * w13 + w23 * w23;
      if (wedge > worst * n2) {
        worst = wedge / n2;
        if (worst > s_limit) break;
      }
    }
    return 2.0 * std::asin(std::sqrt(std::min(worst, 1.0)));
  }
};

}  // namespace

FitResult fit_keys(const double* times, const double* values, std::size_t m,
                   const uint8_t* required, const uint8_t* constant, const uint8_t* candidate,
                   const FitOptions& opt) {
  // The times up to the first one beyond kMaxMagnitude (or NaN) must be valid; then that one is
  // the first bad time.
  std::size_t within = 0;
  while (within < m && std::abs(times[within]) <= kMaxMagnitude) ++within;
  detail::check_key_times(times, within == 0 ? m : within, "times");
  if (within < m) {
    detail::require_finite("times", times, 1, within);
    throw InputError("times", within,
                     "|time| beyond 1e300 (the handles would leave the double range)");
  }
  if (!(opt.tolerance > 0.0) || !std::isfinite(opt.tolerance)) {
    throw InputError("tolerance", 0, "tolerance must be a positive finite angle");
  }
  const std::size_t width = channel_count(opt.representation);
  const double span = m > 1 ? times[m - 1] - times[0] : 1.0;
  Fitter f{times, values, m, width, opt.representation, opt.order, opt.tolerance, span, {}};
  f.quats.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    f.quats[i] = quat_of_values(values, opt.representation, opt.order, "values", i);
    for (std::size_t c = 0; c < width; ++c) {
      if (!(std::abs(values[width * i + c]) <= kMaxMagnitude)) {
        throw InputError("values", i,
                         "|value| beyond 1e300 (the handles would leave the double range)");
      }
    }
  }
  auto is_required = [&](std::size_t i) {
    return i == 0 || i + 1 == m || (required != nullptr && required[i]) ||
           (constant != nullptr && constant[i]);
  };
  auto is_candidate = [&](std::size_t i) {
    if (is_required(i)) return true;
    if (candidate != nullptr) return candidate[i] != 0;
    return std::abs(times[i] - std::round(times[i])) < 1e-9;
  };

  // Keys as check indices, with their left and right slopes.
  std::vector<std::size_t> keys;
  std::vector<double> left, right;  // per key × width
  std::vector<uint8_t> key_constant;
  auto add_key = [&](std::size_t i) {
    keys.push_back(i);
    left.insert(left.end(), width, 0.0);
    right.insert(right.end(), width, 0.0);
    key_constant.push_back(constant != nullptr && constant[i] ? 1 : 0);
  };
  double max_error = 0.0;
  std::vector<double> sa(width), sb(width);

  add_key(0);
  std::vector<std::size_t> cands;  // candidate key indices of the current segment
  // Every segment that fits was measured in full (segment_error stops early only above the
  // tolerance), so its error is kept rather than measured again.
  std::vector<std::pair<std::size_t, double>> measured;  // (end, error) of fitting ends
  std::size_t seg_lo = 0;
  while (seg_lo + 1 < m) {
    std::size_t seg_hi = seg_lo + 1;
    while (!is_required(seg_hi)) ++seg_hi;
    if (constant != nullptr && constant[seg_lo]) {
      add_key(seg_hi);  // stepped: hold to the next required key
      seg_lo = seg_hi;
      continue;
    }
    // Candidates within (seg_lo, seg_hi].
    cands.clear();
    for (std::size_t i = seg_lo + 1; i <= seg_hi; ++i) {
      if (is_candidate(i)) cands.push_back(i);
    }
    std::size_t cur = seg_lo;
    for (std::size_t c = 0; c < width; ++c)
      right[right.size() - width + c] = f.slope(cur, c, seg_lo, seg_hi);
    while (cur < seg_hi) {
      const double* s_cur = &right[right.size() - width];
      auto slopes_at = [&](std::size_t end, double* out) {
        for (std::size_t c = 0; c < width; ++c) out[c] = f.slope(end, c, seg_lo, seg_hi);
      };
      measured.clear();
      auto fits = [&](std::size_t end) {
        slopes_at(end, sb.data());
        const double e = f.segment_error(cur, end, s_cur, sb.data(), opt.tolerance);
        if (e <= opt.tolerance) measured.emplace_back(end, e);
        return e <= opt.tolerance;
      };
      // First candidate after cur; if even it fails, fall back to check times.
      std::size_t lo_idx = static_cast<std::size_t>(
          std::upper_bound(cands.begin(), cands.end(), cur) - cands.begin());
      std::size_t next;
      if (fits(cands.back())) {
        next = cands.back();  // the common case for smooth motion: one key per segment
      } else if (!fits(cands[lo_idx])) {
        next = cur + 1;
        while (next < cands[lo_idx] && fits(next + 1)) ++next;
      } else {
        std::size_t lo = lo_idx, hi = cands.size() - 1;  // cands[lo] fits
        while (lo < hi) {
          const std::size_t mid = (lo + hi + 1) / 2;
          if (fits(cands[mid])) {
            lo = mid;
          } else {
            hi = mid - 1;
          }
        }
        next = cands[lo];
      }
      slopes_at(next, sb.data());
      // A single check step, taken without a fit test, has no check time inside: error 0.
      for (const auto& [end, e] : measured) {
        if (end == next) max_error = std::max(max_error, e);
      }
      add_key(next);
      std::copy(sb.begin(), sb.end(), left.end() - static_cast<std::ptrdiff_t>(width));
      if (next < seg_hi) {
        std::copy(sb.begin(), sb.end(), right.end() - static_cast<std::ptrdiff_t>(width));
      }
      cur = next;
    }
    seg_lo = seg_hi;
  }

  FitResult res;
  const std::size_t n = keys.size();
  res.times.resize(n);
  res.values.resize(n * width);
  res.handle_left.resize(n * width * 2);
  res.handle_right.resize(n * width * 2);
  res.constant = key_constant;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = keys[k];
    res.times[k] = times[i];
    const double len_l =
        k > 0 ? times[i] - times[keys[k - 1]] : times[keys[std::min(k + 1, n - 1)]] - times[i];
    const double len_r = k + 1 < n ? times[keys[k + 1]] - times[i] : len_l;
    for (std::size_t c = 0; c < width; ++c) {
      const double y = values[width * i + c];
      res.values[width * k + c] = y;
      // A key at an end has no segment on that side: its handle mirrors the other one.
      const double ml = k > 0 ? left[width * k + c] : right[width * k + c];
      const double mr = k + 1 < n ? right[width * k + c] : ml;
      const double hl = (len_l > 0.0 ? len_l : 1.0) / 3.0, hr = (len_r > 0.0 ? len_r : 1.0) / 3.0;
      res.handle_left[2 * (width * k + c)] = times[i] - hl;
      res.handle_left[2 * (width * k + c) + 1] = y - ml * (hl / span);
      res.handle_right[2 * (width * k + c)] = times[i] + hr;
      res.handle_right[2 * (width * k + c) + 1] = y + mr * (hr / span);
    }
  }
  res.max_error = max_error;
  return res;
}

}  // namespace orientkit
