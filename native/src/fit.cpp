// orientkit — fitting the fewest Bezier keys to an orientation curve (see fit.hpp).
#include "orientkit/fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "checks.hpp"
#include "continuity.hpp"

namespace orientkit {
namespace {

using Q = Quat<double>;

constexpr double kFloatMax = std::numeric_limits<float>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Slopes (per span of the samples) are held within ±1e300: a segment of length L changes by
/// slope * L / span, and handles must stay finite doubles whatever the spacing.
constexpr double kMaxSlope = 1e300;

/// `sl` held within ±kMaxSlope (NaN, from an infinite difference of samples, as 0).
double clamp_slope(double sl) {
  if (std::abs(sl) <= kMaxSlope) return sl;
  return std::isnan(sl) ? 0.0 : std::copysign(kMaxSlope, sl);
}

/// The time unit of the slopes for samples over `range` of time: the power of two at or above
/// it (1 for none). Multiplying and dividing by a power of two is exact (within the doubles'
/// normal range), so every slope, handle and bound comes out with the same bits as with a unit
/// of 1: the fit of the samples between two consecutive required samples does not depend on how
/// many samples lie before or after them.
double slope_unit(double range) {
  if (!(range > 0.0) || !std::isfinite(range)) return 1.0;
  int exponent = 0;
  const double mantissa = std::frexp(range, &exponent);  // range = mantissa 2^exponent
  return std::ldexp(1.0, mantissa == 0.5 ? exponent - 1 : exponent);
}

/// The change from value va to vb over the time tb - ta, per `span` of time.
double secant_slope(double va, double vb, double ta, double tb, double span) {
  const double dv = vb - va;
  return dv == 0.0 ? 0.0 : dv * (span / (tb - ta));
}

/// The value Blender stores for x: x rounded to float32, ±inf beyond its range.
double stored(double x) {
  if (!(std::abs(x) <= kFloatMax)) return std::isnan(x) ? x : std::copysign(kInf, x);
  return static_cast<double>(static_cast<float>(x));
}

/// sin²(θ/2) |p|² for the rotation angle θ between the orientations of p and unit q:
/// |p ∧ q|² = Σ_{i<j} (p_i q_j − p_j q_i)², accurate to rounding for small angles.
double wedge2(const Q& p, const Q& q) {
  const double w01 = p[0] * q[1] - p[1] * q[0], w02 = p[0] * q[2] - p[2] * q[0],
               w03 = p[0] * q[3] - p[3] * q[0], w12 = p[1] * q[2] - p[2] * q[1],
               w13 = p[1] * q[3] - p[3] * q[1], w23 = p[2] * q[3] - p[3] * q[2];
  return w01 * w01 + w02 * w02 + w03 * w03 + w12 * w12 + w13 * w13 + w23 * w23;
}

/// The samples the fit works on: the input, made continuous, with midpoints inserted where a
/// single check interval cannot be fitted.
struct Samples {
  std::vector<double> t, v;  // m times, m × width values
  std::vector<uint8_t> required, constant, candidate;
  std::vector<Q> q;           // unit orientation of each sample
  std::vector<double> omega;  // angular speed of the reference on each interval (rad per time)
  std::size_t size() const { return t.size(); }

  /// q and omega of the rows. `known`: rows whose quaternion is already in q (quat_of_values of
  /// the row as it is now, so the same bits), or null for none.
  void orient(Representation rep, AxisOrder order, const std::vector<uint8_t>* known = nullptr) {
    const std::size_t m = size();
    q.resize(m);
    for (std::size_t i = 0; i < m; ++i) {
      if (known == nullptr || !(*known)[i])
        q[i] = quat_of_values(v.data(), rep, order, "values", i);
    }
    omega.assign(m > 0 ? m - 1 : 0, 0.0);
    for (std::size_t k = 0; k + 1 < m; ++k) {
      const Q& a = q[k];
      const Q b = a.dot(q[k + 1]) < 0.0 ? Q(-q[k + 1]) : q[k + 1];
      // |a - b| = 2 sin(θ/4) for unit quaternions θ apart as rotations.
      const double theta = 4.0 * std::asin(std::min(1.0, (a - b).norm() / 2.0));
      omega[k] = theta / (t[k + 1] - t[k]);
    }
  }
};

/// One segment's channels as Blender stores them (key values and handles rounded to float32),
/// y_c(u) = c0 + u (c1 + u (c2 + u c3)) for u = (time - t_a) / len in [0, 1].
struct Curve {
  double c[4][4];
  /// −c2 / (3 c3), where y_c' has its extremum (set by set_vertices; NaN where c3 = 0).
  double vertex[4];
  double len = 0.0;
  double shift = 0.0;  // largest rounding of the segment's four stored times, in u

  void set_vertices(std::size_t width) {
    for (std::size_t ch = 0; ch < width; ++ch) {
      vertex[ch] =
          c[ch][3] != 0.0 ? -c[ch][2] / (3.0 * c[ch][3]) : std::numeric_limits<double>::quiet_NaN();
    }
  }

  double y(std::size_t ch, double u) const {
    const double* k = c[ch];
    return k[0] + u * (k[1] + u * (k[2] + u * k[3]));
  }
  /// max |y'| over [u0, u1]: max_dy_sum(ch, ch, 0, u0, u1), the same arithmetic (c + 0 · c is
  /// c for finite c), its vertex computed once per curve.
  double max_dy(std::size_t ch, double u0, double u1) const {
    const double k1 = c[ch][1], k2 = c[ch][2], k3 = c[ch][3];
    auto d = [&](double u) { return k1 + u * (2.0 * k2 + 3.0 * u * k3); };
    double m = std::max(std::abs(d(u0)), std::abs(d(u1)));
    const double v = vertex[ch];  // NaN (k3 = 0): no vertex
    if (v > u0 && v < u1) m = std::max(m, std::abs(d(v)));
    return m;
  }
  /// max |y_a' + s y_b'| over [u0, u1] (a quadratic: its ends and its vertex).
  double max_dy_sum(std::size_t a, std::size_t b, double s, double u0, double u1) const {
    const double k1 = c[a][1] + s * c[b][1], k2 = c[a][2] + s * c[b][2], k3 = c[a][3] + s * c[b][3];
    auto d = [&](double u) { return k1 + u * (2.0 * k2 + 3.0 * u * k3); };
    double m = std::max(std::abs(d(u0)), std::abs(d(u1)));
    if (k3 != 0.0) {
      const double v = -k2 / (3.0 * k3);
      if (v > u0 && v < u1) m = std::max(m, std::abs(d(v)));
    }
    return m;
  }
  /// max |y_a'' + s y_b''| over [u0, u1] (linear).
  double max_ddy_sum(std::size_t a, std::size_t b, double s, double u0, double u1) const {
    const double k2 = c[a][2] + s * c[b][2], k3 = c[a][3] + s * c[b][3];
    return std::max(std::abs(2.0 * k2 + 6.0 * u0 * k3), std::abs(2.0 * k2 + 6.0 * u1 * k3));
  }
  /// max |y''| over [u0, u1].
  double max_ddy(std::size_t ch, double u0, double u1) const {
    return max_ddy_sum(ch, ch, 0.0, u0, u1);
  }
};

/// A point of a segment: its parameter, channel values, model quaternion (Blender's orientation
/// up to scale: quaternion channels as they are, the others unit) and reference (unit, on the
/// slerp of the interval's samples).
struct Point {
  double u;
  double y[4];
  Q m, r;
  /// |m ∧ r|² and |m|², set with r (|m ∧ r| does not depend on r's sign, so they stay when r is
  /// replaced by −r, as segment_bound does).
  double w2 = 0.0, n2 = 0.0;
  /// Computed once, NaN before: axis_cosine(y[1]) (angle representations), √w2, √n2 (= |m|)
  /// and Fitter::end_angle. A point is an end of two pieces: each is computed for the first.
  mutable double s0 = std::numeric_limits<double>::quiet_NaN();
  mutable double e = std::numeric_limits<double>::quiet_NaN();
  mutable double norm = std::numeric_limits<double>::quiet_NaN();
  mutable double end = std::numeric_limits<double>::quiet_NaN();
  double off() const {
    if (std::isnan(e)) e = std::sqrt(w2);
    return e;
  }
  double size() const {
    if (std::isnan(norm)) norm = std::sqrt(n2);
    return norm;
  }
};

/// Sub-checks halve a check interval at most this often (64 pieces) in the bound of a segment.
constexpr int kMaxDepth = 6;
/// segment_bound's check pass tries every kCheckStride-th sample first.
constexpr std::size_t kCheckStride = 4;

struct Fitter {
  const Samples& s;
  std::size_t width;
  Representation rep;
  AxisOrder order;
  double span;  // time unit of the slopes: slope_unit(t[m - 1] - t[0])
  /// segment_bound's points at the samples inside the segment, from its check pass, reused by
  /// its bound (the same values: computed once).
  mutable std::vector<Point> inside{};
  /// The points of the last segment that passed try_at_samples (moved into `inside`), with what
  /// they are the points of: segment_bound of that same segment (ends, slopes, limit, the
  /// bits of each) takes them instead of computing them again.
  mutable std::vector<Point> tried{};
  mutable struct {
    bool valid = false;
    std::size_t a = 0, b = 0;
    double sa[4] = {0, 0, 0, 0}, sb[4] = {0, 0, 0, 0};
    double limit = 0.0;
  } passed{};

  const double* row(std::size_t i) const { return s.v.data() + width * i; }

  /// Slope of channel c at sample i, from the samples in [lo, hi] only, per `span` of time.
  double slope(std::size_t i, std::size_t c, std::size_t lo, std::size_t hi) const {
    const double* t = s.t.data();
    auto secant = [&](std::size_t a, std::size_t b) {
      return secant_slope(row(a)[c], row(b)[c], t[a], t[b], span);
    };
    double sl = 0.0;
    if (i > lo && i < hi) {  // central, non-uniform spacing (second order)
      const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
      sl = h1 / (h0 + h1) * secant(i - 1, i) + h0 / (h0 + h1) * secant(i, i + 1);
    } else if (i == lo && hi >= lo + 2) {  // one-sided forward, second order
      const double h0 = t[i + 1] - t[i], h1 = t[i + 2] - t[i + 1];
      const double d0 = secant(i, i + 1), d1 = secant(i + 1, i + 2);
      sl = d0 - (d1 - d0) * (h0 / (h0 + h1));
    } else if (i == hi && hi >= lo + 2) {  // one-sided backward, second order
      const double h1 = t[i] - t[i - 1], h0 = t[i - 1] - t[i - 2];
      const double d1 = secant(i - 1, i), d0 = secant(i - 2, i - 1);
      sl = d1 + (d1 - d0) * (h1 / (h0 + h1));
    } else if (hi > lo) {
      sl = secant(lo, hi);
    }
    return clamp_slope(sl);
  }

  /// End slopes (per span) of the cubic Hermite segment a -> b through the key values at a and b
  /// that is closest, in the least-squares sense over the samples strictly inside, to every
  /// channel's samples; false (sa, sb untouched) with fewer than two samples inside or a
  /// singular system. Any slopes give a valid curve: the bound is computed for the curve
  /// written, so these are only a choice of where to start, not part of the promise.
  bool fitted_slopes(std::size_t a, std::size_t b, double* sa, double* sb) const {
    // The channel count as a constant: the sums stay in registers (each channel's arithmetic,
    // and so every bit, the same for any width).
    return width == 3 ? fitted_slopes_of<3>(a, b, sa, sb) : fitted_slopes_of<4>(a, b, sa, sb);
  }

  template <std::size_t W>
  bool fitted_slopes_of(std::size_t a, std::size_t b, double* sa, double* sb) const {
    if (b < a + 3) return false;
    const double ta = s.t[a], len = s.t[b] - ta;
    // y(u) = h00 y0 + h01 y1 + h10 M0 + h11 M1, M the end derivatives per unit u.
    double a00 = 0.0, a01 = 0.0, a11 = 0.0, r0[4] = {0, 0, 0, 0}, r1[4] = {0, 0, 0, 0};
    const double* y0 = row(a);
    const double* y1 = row(b);
    for (std::size_t i = a + 1; i < b; ++i) {
      const double u = (s.t[i] - ta) / len, w = 1.0 - u;
      const double h01 = u * u * (3.0 - 2.0 * u), h00 = 1.0 - h01;
      const double h10 = u * w * w, h11 = -u * u * w;
      a00 += h10 * h10;
      a01 += h10 * h11;
      a11 += h11 * h11;
      const double* v = s.v.data() + W * i;
      for (std::size_t c = 0; c < W; ++c) {
        const double r = v[c] - h00 * y0[c] - h01 * y1[c];
        r0[c] += h10 * r;
        r1[c] += h11 * r;
      }
    }
    const double det = a00 * a11 - a01 * a01;
    if (!(det > 1e-12 * a00 * a11)) return false;
    const double per_span = span / len;
    for (std::size_t c = 0; c < W; ++c) {
      const double m0 = (a11 * r0[c] - a01 * r1[c]) / det, m1 = (a00 * r1[c] - a01 * r0[c]) / det;
      sa[c] = clamp_slope(m0 * per_span);
      sb[c] = clamp_slope(m1 * per_span);
    }
    return true;
  }

  /// Slopes of the straight line from sample i to i + 1 in every channel, per span.
  void secant_slopes(std::size_t i, double* out) const {
    for (std::size_t c = 0; c < width; ++c)
      out[c] = clamp_slope(secant_slope(row(i)[c], row(i + 1)[c], s.t[i], s.t[i + 1], span));
  }

  /// v1 · v3 of the angle channels' axes (see piece_bound) at middle angle a2: e_o3 · R_o2(±a2)
  /// e_o1.
  double axis_cosine(double a2) const {
    Vec3<double> e1 = Vec3<double>::Zero();
    e1[order.axis[0]] = 1.0;
    const double sign = rep == Representation::euler ? -1.0 : 1.0;
    return quat_rotate<double>(quat_about_axis<double>(order.axis[1], sign * a2),
                               e1)[order.axis[2]];
  }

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

  /// The stored curve of segment a -> b with end slopes sa, sb, exactly as fit_keys writes its
  /// keys and handles; false where a stored value is not finite.
  bool make_curve(std::size_t a, std::size_t b, const double* sa, const double* sb,
                  Curve& cv) const {
    const double ta = s.t[a], tb = s.t[b], len = tb - ta, third = len / 3.0, h3 = third / span;
    cv.len = len;
    double shift = 0.0;
    for (const double x : {ta, ta + third, tb - third, tb})
      shift = std::max(shift, std::abs(stored(x) - x));
    cv.shift = shift / len;
    for (std::size_t c = 0; c < width; ++c) {
      const double y0 = stored(row(a)[c]), y1 = stored(row(b)[c]);
      const double p1 = stored(row(a)[c] + sa[c] * h3), p2 = stored(row(b)[c] - sb[c] * h3);
      double* k = cv.c[c];
      k[0] = y0;
      k[1] = 3.0 * (p1 - y0);
      k[2] = 3.0 * (y0 - 2.0 * p1 + p2);
      k[3] = y1 - y0 + 3.0 * (p1 - p2);
      for (int j = 0; j < 4; ++j) {
        if (!std::isfinite(k[j])) return false;
      }
    }
    cv.set_vertices(width);
    return true;
  }

  Point point(const Curve& cv, double u, const Q& r) const {
    Point p;
    p.u = u;
    for (std::size_t c = 0; c < width; ++c) p.y[c] = cv.y(c, u);
    p.m = model_quat(p.y);
    p.r = r;
    p.w2 = wedge2(p.m, r);
    p.n2 = p.m.squaredNorm();
    return p;
  }

  /// Upper bound of the rotation angle between the stored curve and the reference over the
  /// piece [p0.u, p1.u] (inside one check interval; omega the reference's angular speed there).
  ///
  /// With ρ(t) linear between ρ_j = m_j · r_j and e_j = |m_j − ρ_j r_j| (the part of the model
  /// quaternion off the reference), the model m(t) and ρ(t) r(t) are each within δ²/8 sup|f''| of
  /// their chords (δ the piece's duration), so |m(t) − ρ(t) r(t)| ≤ max_j (e_j + C) with
  /// C = δ²/8 (sup|m''| + sup|(ρ r)''|), and the angle is at most 2 asin((e_j + C) / ρ_j).
  /// sup|m''| from the channels' exact derivative bounds on the piece:
  ///   quaternion  |y''|                     (unnormalized: the ratio to ρ is what counts)
  ///   angles      |ω'|/2 + |ω|²/4, ω the angular velocity (each channel a rotation about a
  ///               unit axis; see below), at most Σ|a_c''|/2 + (Σ|a_c'|)²/4
  ///   axis-angle  |θ''|/2 + θ'²/4 + |θ'||n'| + |n''|, |n'| ≤ |a'|/|a|, |n''| ≤ |a''|/|a| +
  ///   3|a'|²/|a|²
  /// and |(ρ r)''| ≤ 2|ρ'| ω/2 + ρ ω²/4. Stored times move the curve by up to `shift` in u: a
  /// further angle of shift × the model's angular speed (2|y'|/|y|, Σ|a_c'|, |θ'| + 2|n'|).
  double piece_bound(const Curve& cv, const Point& p0, const Point& p1, double omega) const {
    constexpr double pi = kPi<double>;
    double rho0 = p0.m.dot(p0.r), rho1 = p1.m.dot(p1.r);
    if (rho0 < 0.0 && rho1 < 0.0) {
      rho0 = -rho0;
      rho1 = -rho1;
    }
    if (!(rho0 > 0.0 && rho1 > 0.0)) return pi;
    const double du = p1.u - p0.u, delta = du * cv.len;
    const double ue0 = std::max(0.0, p0.u - cv.shift), ue1 = std::min(1.0, p1.u + cv.shift);
    double d1[4], d2[4];
    for (std::size_t c = 0; c < width; ++c) {
      d1[c] = cv.max_dy(c, ue0, ue1);
      d2[c] = cv.max_ddy(c, ue0, ue1);
    }
    double accel = 0.0, speed = 0.0;  // sup |m''| and the angular speed, per u
    switch (rep) {
      case Representation::quaternion: {
        const double n1 = std::sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2] + d1[3] * d1[3]);
        const double least = (p0.size() + p1.size() - du * n1) / 2.0 - cv.shift * n1;
        if (!(least > 0.0)) return pi;
        accel = std::sqrt(d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2] + d2[3] * d2[3]);
        speed = 2.0 * n1 / least;
        break;
      }
      case Representation::fixed:
      case Representation::euler: {
        // The angular velocity is a1' v1 + a2' v2 + a3' v3 with unit axes v_j, v2 ⊥ v1, v3 and
        // v1 · v3 = s(a2) (fixed: e3 · R2(a2) e1, euler: e3 · R2(-a2) e1), so
        // |ω|² = a2'² + (a1' + s a3')² + (1 − s²) a3'²: next to gimbal lock (s → ±1) the outer
        // channels' speeds cancel rather than add. s moves by at most the change of a2 on the
        // piece; its derivative has the same form in a'' plus the turning of v2 and v1
        // (|v2'| ≤ |a3'|, |v1'| ≤ |a3'| √(1 − s²) + |a2'|); |m''| ≤ |ω'|/2 + |ω|²/4.
        if (std::isnan(p0.s0)) p0.s0 = axis_cosine(p0.y[1]);
        const double s0 = p0.s0, ds = d1[1] * (ue1 - ue0);
        const double lo = std::max(-1.0, s0 - ds), hi = std::min(1.0, s0 + ds);
        const double min_s2 = lo <= 0.0 && hi >= 0.0 ? 0.0 : std::min(lo * lo, hi * hi);
        const double off = 1.0 - min_s2;  // sup (1 − s²)
        const double w13 = cv.max_dy_sum(0, 2, s0, ue0, ue1) + ds * d1[2];
        speed = std::sqrt(d1[1] * d1[1] + w13 * w13 + off * d1[2] * d1[2]);
        const double a13 = cv.max_ddy_sum(0, 2, s0, ue0, ue1) + ds * d2[2];
        const double turn = d1[1] * d1[2] + d1[0] * (d1[2] * std::sqrt(off) + d1[1]);
        const double dw = d2[1] + std::sqrt(a13 * a13 + off * d2[2] * d2[2]) + turn;
        accel = dw / 2.0 + speed * speed / 4.0;
        // The plain sums bound the same quantities; keep whichever is smaller.
        const double s1 = d1[0] + d1[1] + d1[2], s2 = d2[0] + d2[1] + d2[2];
        speed = std::min(speed, s1);
        accel = std::min(accel, s2 / 2.0 + s1 * s1 / 4.0);
        break;
      }
      case Representation::axis_angle: {
        const double a1 = std::sqrt(d1[1] * d1[1] + d1[2] * d1[2] + d1[3] * d1[3]);
        const double a2 = std::sqrt(d2[1] * d2[1] + d2[2] * d2[2] + d2[3] * d2[3]);
        const double r0 = std::sqrt(p0.y[1] * p0.y[1] + p0.y[2] * p0.y[2] + p0.y[3] * p0.y[3]);
        const double r1 = std::sqrt(p1.y[1] * p1.y[1] + p1.y[2] * p1.y[2] + p1.y[3] * p1.y[3]);
        const double least = (r0 + r1 - du * a1) / 2.0 - cv.shift * a1;
        if (!(least > 0.0)) return pi;
        const double n1 = a1 / least, n2 = a2 / least + 3.0 * n1 * n1;
        accel = d2[0] / 2.0 + d1[0] * d1[0] / 4.0 + d1[0] * n1 + n2;
        speed = d1[0] + 2.0 * n1;
        break;
      }
    }
    const double ref_curve = std::abs(rho1 - rho0) * omega * delta / 8.0 +
                             std::max(rho0, rho1) * omega * omega * delta * delta / 32.0;
    const double c = du * du / 8.0 * accel + ref_curve;
    const double e0 = p0.off(), e1 = p1.off();
    const double ratio = std::max((e0 + c) / rho0, (e1 + c) / rho1);
    if (!(ratio < 1.0)) return pi;
    const double bound = 2.0 * std::asin(ratio) + cv.shift * speed;
    return bound < pi ? bound : pi;
  }

  /// A lower bound of the rotation angle between the model and the reference at a point:
  /// 2 asin(|m ∧ r| / |m|) is the angle itself, taken a little low against rounding.
  static double end_angle(const Point& p) {
    if (std::isnan(p.end)) {
      p.end = p.n2 > 0.0 ? 2.0 * std::asin(std::min(1.0, std::sqrt(p.w2 / p.n2))) * (1.0 - 1e-9)
                         : kPi<double>;
    }
    return p.end;
  }

  /// Bound over the piece, halving it (midpoint reference: the normalized sum of the ends, the
  /// slerp's midpoint) while it is above `limit`, at most kMaxDepth times.
  double interval_bound(const Curve& cv, const Point& p0, const Point& p1, double omega,
                        double limit, bool full, int depth) const {
    const double b = piece_bound(cv, p0, p1, omega);
    if (b <= limit || depth == kMaxDepth) return b;
    // Above the limit at an end already: halving cannot bring it within; the bound stays.
    if (end_angle(p0) > limit || end_angle(p1) > limit) return b;
    const Point mid =
        point(cv, (p0.u + p1.u) / 2.0, orientkit::quat_normalize<double>(p0.r + p1.r));
    const double left = interval_bound(cv, p0, mid, omega, limit, full, depth + 1);
    if (!full && left > limit) return std::min(b, left);  // above the limit either way
    const double right = interval_bound(cv, mid, p1, omega, limit, full, depth + 1);
    return std::min(b, std::max(left, right));
  }

  /// Whether the stored Hermite segment a -> b (end slopes sa, sb; its curve into `cv`) is
  /// within `limit` of the samples' orientations at every sample strictly inside it (the angle
  /// at the check times only, not between them); false where a stored value is not finite.
  /// With `Keep`, its points at those samples are left in `points` (all of them where it
  /// returns true); without, the same test, the points not stored.
  template <bool Keep>
  bool within_at_samples(std::size_t a, std::size_t b, const double* sa, const double* sb,
                         double limit, Curve& cv, std::vector<Point>& points) const {
    if (!make_curve(a, b, sa, sb, cv)) return false;
    const double ta = s.t[a];
    // Compares sin²(θ/2) = |m ∧ q|² / |m|²: no derivative terms, no arcsine.
    const double s_limit = limit >= kPi<double> ? kInf : std::pow(std::sin(limit / 2.0), 2);
    const std::size_t n = b - a - 1;
    if (Keep) points.resize(n);
    // points[k - a - 1]: the point at sample k (a < k < b).
    auto above = [&](std::size_t j) {
      const std::size_t k = a + 1 + j;
      const double u = (s.t[k] - ta) / cv.len;
      if constexpr (Keep) {
        Point& p = points[j];
        p = point(cv, u, s.q[k]);
        return p.w2 > s_limit * p.n2;
      } else {  // point()'s arithmetic
        double y[4];
        for (std::size_t c = 0; c < width; ++c) y[c] = cv.y(c, u);
        const Q m = model_quat(y);
        return wedge2(m, s.q[k]) > s_limit * m.squaredNorm();
      }
    };
    // Whether any check time is above does not depend on the order they are tried in: every
    // kCheckStride-th first (a segment that does not fit is mostly above over a stretch of
    // samples), then the others.
    for (std::size_t j = kCheckStride - 1; j < n; j += kCheckStride) {
      if (above(j)) return false;
    }
    for (std::size_t j = 0; j < n; ++j) {
      if (j % kCheckStride != kCheckStride - 1 && above(j)) return false;
    }
    return true;
  }

  /// within_at_samples, its points kept for segment_bound of the same segment where it passes,
  /// except for quaternion channels, whose points cost less to make again than to keep.
  bool try_at_samples(std::size_t a, std::size_t b, const double* sa, const double* sb,
                      double limit) const {
    Curve cv;
    if (rep == Representation::quaternion) {
      return within_at_samples<false>(a, b, sa, sb, limit, cv, tried);
    }
    if (!within_at_samples<true>(a, b, sa, sb, limit, cv, tried)) return false;
    std::swap(tried, inside);
    passed.valid = true;
    passed.a = a;
    passed.b = b;
    std::copy(sa, sa + width, passed.sa);
    std::copy(sb, sb + width, passed.sb);
    passed.limit = limit;
    return true;
  }

  /// Whether `inside` holds the points of segment a -> b with slopes sa, sb at `limit` (the
  /// same bits), from try_at_samples.
  bool passed_at_samples(std::size_t a, std::size_t b, const double* sa, const double* sb,
                         double limit) const {
    return passed.valid && passed.a == a && passed.b == b &&
           std::memcmp(passed.sa, sa, width * sizeof(double)) == 0 &&
           std::memcmp(passed.sb, sb, width * sizeof(double)) == 0 &&
           std::memcmp(&passed.limit, &limit, sizeof(double)) == 0;
  }

  /// Upper bound of the largest rotation angle, at any time in [t_a, t_b], between the stored
  /// Hermite segment (a -> b, end slopes sa, sb) and the reference (the slerp between
  /// consecutive samples); at most π. Without `full` it may stop at the first check interval
  /// above `limit` (the result is then above `limit`, not the largest).
  double segment_bound(std::size_t a, std::size_t b, const double* sa, const double* sb,
                       double limit, bool full) const {
    Curve cv;
    // Without `full`, a segment above the limit at a check time is above it: found by the
    // check pass, whose points the bound then reuses.
    const bool checked = !full;
    // A segment that passed try_at_samples passes its check pass again with the same points
    // (the same arithmetic): only its curve is made again.
    const bool known = checked && passed_at_samples(a, b, sa, sb, limit);
    passed.valid = false;
    if (known     ? !make_curve(a, b, sa, sb, cv)
        : checked ? !within_at_samples<true>(a, b, sa, sb, limit, cv, inside)
                  : !make_curve(a, b, sa, sb, cv))
      return kPi<double>;
    const double ta = s.t[a];
    Point prev = point(cv, 0.0, s.q[a]);
    double worst = 0.0;
    for (std::size_t k = a; k < b; ++k) {
      const Q& r = s.q[k + 1];
      const Q ref = prev.r.dot(r) < 0.0 ? Q(-r) : r;
      Point next;
      if (k + 1 == b) {
        next = point(cv, 1.0, ref);
      } else if (checked) {
        next = inside[k - a];
        next.r = ref;
      } else {
        next = point(cv, (s.t[k + 1] - ta) / cv.len, ref);
      }
      worst = std::max(worst, interval_bound(cv, prev, next, s.omega[k], limit, full, 0));
      if (!full && worst > limit) return worst;
      prev = next;
    }
    return worst;
  }
};

/// Inserted samples halve check intervals down to this length (times in frames: 1/16384 frame,
/// exact in float32 below frame 1024), at most kMaxHalvings times.
constexpr double kMinInterval = 1.0 / 16384.0;
constexpr int kMaxHalvings = 16;
constexpr std::size_t kMaxInsertedPerSample = 32;
/// Rounds of refinement and fitting again (fit_keys).
constexpr int kMaxRefits = 4;

/// Samples continuous along the sequence: each row the equivalent of itself nearest the previous
/// row (continuity.hpp); continuous input stays exactly as it is.
/// `unchanged`, if given, flags each row that kept its bits (the first row always does).
void make_continuous_rows(Samples& s, Representation rep, AxisOrder order, std::size_t width,
                          std::vector<uint8_t>* unchanged = nullptr) {
  double out[4];
  if (unchanged != nullptr) unchanged->assign(s.size(), 1);
  for (std::size_t i = 1; i < s.size(); ++i) {
    double* row = s.v.data() + width * i;
    detail::nearest_equivalent(row, rep, order, row - width, out);
    if (unchanged != nullptr && std::memcmp(out, row, width * sizeof(double)) != 0) {
      (*unchanged)[i] = 0;
    }
    std::copy(out, out + width, row);
  }
}

/// Whether a row's angles are small enough (kMaxBakeAngle) to write a midpoint next to it by
/// whole turns.
bool unwrappable(const double* row, Representation rep) {
  if (rep == Representation::quaternion) return true;
  const std::size_t n = rep == Representation::axis_angle ? 1 : 3;
  for (std::size_t c = 0; c < n; ++c) {
    if (!(std::abs(row[c]) <= kMaxBakeAngle)) return false;
  }
  return true;
}

/// Flags of the samples next to check steps that do not fit (and of inserted midpoints): the
/// step on the sample's left, on its right, or both.
constexpr uint8_t kFreshLeft = 1, kFreshRight = 2, kFreshBoth = 3;

/// Index of the first required sample at or after each sample.
std::vector<std::size_t> next_required(const Samples& s) {
  std::vector<std::size_t> next(s.size());
  std::size_t n = s.size() - 1;
  for (std::size_t i = s.size(); i-- > 0;) {
    if (s.required[i]) n = i;
    next[i] = n;
  }
  return next;
}

/// Inserts a midpoint into every check interval next to a `fresh` sample of its own required
/// segment (at first: the ends of the steps the fit could not fit there) whose single Hermite step
/// (the slopes the fit uses there) and whose straight step are both above the tolerance, again next
/// to the new samples, until every such step fits, is at the minimum length or has a midpoint
/// that float32 (Blender's key times) does not store strictly between its ends: the midpoint is
/// the slerp of the interval's ends, written continuous with the sample before it and, for
/// quaternions, of the ends' average size.
///   `budget` caps the samples in `s` (fit_keys passes the same cap to every round, so the rounds
/// together stay within kMaxInsertedPerSample per input sample).
void refine(Samples& s, std::vector<uint8_t> fresh, const FitOptions& opt, std::size_t width,
            double span, std::size_t budget) {
  const double shortest = std::max(kMinInterval, opt.min_spacing);
  std::vector<double> sa(width), sb(width);
  for (int pass = 0; pass < kMaxHalvings; ++pass) {
    s.orient(opt.representation, opt.order);
    const Fitter f{s, width, opt.representation, opt.order, span};
    const std::vector<std::size_t> next = next_required(s);
    const std::size_t m = s.size();
    Samples out;
    bool inserted = false;
    std::vector<uint8_t> out_fresh;
    std::size_t lo = 0;
    auto keep = [&](std::size_t i) {
      out.t.push_back(s.t[i]);
      out.v.insert(out.v.end(), s.v.begin() + static_cast<std::ptrdiff_t>(width * i),
                   s.v.begin() + static_cast<std::ptrdiff_t>(width * (i + 1)));
      out.required.push_back(s.required[i]);
      out.constant.push_back(s.constant[i]);
      out.candidate.push_back(s.candidate[i]);
      out_fresh.push_back(0);
    };
    for (std::size_t i = 0; i + 1 < m; ++i) {
      if (s.required[i]) lo = i;
      keep(i);
      const std::size_t hi = next[i + 1];
      // Only the flags of this required segment [lo, hi] count: its ends count for the steps on
      // their side inside it, so a segment is refined by what fails inside it alone.
      bool near_fresh = false;
      for (std::size_t j = std::max(i > 0 ? i - 1 : 0, lo); j <= std::min(i + 2, hi); ++j) {
        const uint8_t side = j == lo ? kFreshRight : j == hi ? kFreshLeft : kFreshBoth;
        near_fresh = near_fresh || (fresh[j] & side) != 0;
      }
      const double h = s.t[i + 1] - s.t[i];
      if (s.constant[lo] || !near_fresh || !(h >= 2.0 * shortest)) continue;
      // A midpoint's key time, as Blender stores it (float32), is strictly between its ends'.
      const double t_mid = s.t[i] + h / 2.0;
      if (!(stored(t_mid) > stored(s.t[i]) && stored(t_mid) < stored(s.t[i + 1]))) continue;
      if (m + out.size() - (i + 1) >= budget) continue;
      if (!unwrappable(f.row(i), opt.representation) ||
          !unwrappable(f.row(i + 1), opt.representation))
        continue;
      for (std::size_t c = 0; c < width; ++c) {
        sa[c] = f.slope(i, c, lo, hi);
        sb[c] = f.slope(i + 1, c, lo, hi);
      }
      if (f.segment_bound(i, i + 1, sa.data(), sb.data(), opt.tolerance, false) <= opt.tolerance)
        continue;
      f.secant_slopes(i, sa.data());
      if (f.segment_bound(i, i + 1, sa.data(), sa.data(), opt.tolerance, false) <= opt.tolerance)
        continue;
      const Q mid = orientkit::quat_normalize<double>(
          s.q[i] + (s.q[i].dot(s.q[i + 1]) < 0.0 ? Q(-s.q[i + 1]) : s.q[i + 1]));
      double vals[4];
      detail::write_values(mid, opt.representation, opt.order, f.row(i), vals);
      if (opt.representation == Representation::quaternion) {
        const double size =
            (Eigen::Map<const Q>(f.row(i)).norm() + Eigen::Map<const Q>(f.row(i + 1)).norm()) / 2.0;
        for (int c = 0; c < 4; ++c) vals[c] *= size;
      }
      out.t.push_back(t_mid);
      out.v.insert(out.v.end(), vals, vals + width);
      out.required.push_back(0);
      out.constant.push_back(0);
      out.candidate.push_back(0);
      out_fresh.push_back(kFreshBoth);
      inserted = true;
    }
    keep(m - 1);
    if (!inserted) break;
    out_fresh.back() = 0;
    s.t = std::move(out.t);
    s.v = std::move(out.v);
    // The midpoints follow the sample before them; the sample after them (and so the rest) may
    // now be continuous with them only as another equivalent row (past gimbal lock: the other
    // Euler branch).
    make_continuous_rows(s, opt.representation, opt.order, width);
    s.required = std::move(out.required);
    s.constant = std::move(out.constant);
    s.candidate = std::move(out.candidate);
    fresh = std::move(out_fresh);
  }
  s.orient(opt.representation, opt.order);
}

/// Refuses row i of `argument` where a value is beyond float32's range: Blender stores keys and
/// handles as float32.
void check_storable(const char* argument, const double* row, std::size_t width, std::size_t i) {
  if (!detail::all_finite(row, width)) throw InputError(argument, i, "non-finite value");
  for (std::size_t c = 0; c < width; ++c) {
    if (!(std::abs(row[c]) <= kFloatMax)) {
      throw InputError(argument, i,
                       "beyond float32's range (|x| > 3.4e38): Blender cannot store it");
    }
  }
}

/// The greedy fit over prepared samples; flags in `unfit` the ends of check steps that do not
/// fit. Unless `final_fit`, the bound of such a step is only known to be above the tolerance
/// (the fit runs again after refinement).
FitResult fit_samples(const Samples& s, const FitOptions& opt, std::size_t width, double span,
                      std::vector<uint8_t>& unfit, bool final_fit) {
  const Fitter f{s, width, opt.representation, opt.order, span};
  const std::size_t n_s = s.size();

  // Keys as sample indices, with their left and right slopes.
  std::vector<std::size_t> keys;
  std::vector<double> left, right;  // per key × width
  auto add_key = [&](std::size_t i) {
    keys.push_back(i);
    left.insert(left.end(), width, 0.0);
    right.insert(right.end(), width, 0.0);
  };
  double max_error = 0.0;
  std::vector<double> lin(width);

  add_key(0);
  std::vector<std::size_t> cands;  // candidate key indices of the current segment
  // Every segment that fits was bounded in full (segment_bound stops early only above the
  // tolerance), so its bound and slopes are kept rather than computed again.
  struct Fitted {
    std::size_t end;
    double bound;
    double sa[4], sb[4];
  };
  std::vector<Fitted> measured;  // fitting ends from the current key
  std::vector<double> sa(width), sb(width);
  std::size_t seg_lo = 0;
  while (seg_lo + 1 < n_s) {
    std::size_t seg_hi = seg_lo + 1;
    while (!s.required[seg_hi]) ++seg_hi;
    if (s.constant[seg_lo]) {
      add_key(seg_hi);  // stepped: hold to the next required key
      seg_lo = seg_hi;
      continue;
    }
    // A key at sample i after the key at `from`: min_spacing away from it and from the segment's
    // required end (which is always a key).
    auto spaced = [&](std::size_t from, std::size_t i) {
      return i == seg_hi ||
             (s.t[i] - s.t[from] >= opt.min_spacing && s.t[seg_hi] - s.t[i] >= opt.min_spacing);
    };
    cands.clear();
    for (std::size_t i = seg_lo + 1; i <= seg_hi; ++i) {
      if (s.candidate[i] && spaced(seg_lo, i)) cands.push_back(i);
    }
    std::size_t cur = seg_lo;
    while (cur < seg_hi) {
      // Finite-difference slopes at both ends of cur -> end (the fallback and the slopes of
      // short segments).
      auto difference_slopes = [&](std::size_t end, double* a, double* b) {
        for (std::size_t c = 0; c < width; ++c) {
          a[c] = f.slope(cur, c, seg_lo, seg_hi);
          b[c] = f.slope(end, c, seg_lo, seg_hi);
        }
      };
      // Whether cur -> end fits with the least-squares slopes or, failing that, with the
      // finite-difference ones: each segment has its own slopes (FREE handles, the left and
      // right one of a key apart). `sampled`: whether it is within the tolerance at its check
      // times (its bound, which costs most of a segment that fits, left out); otherwise its
      // bound is.
      auto fits = [&](std::size_t end, bool sampled) {
        auto within = [&](double& e) {
          if (sampled) {
            e = f.try_at_samples(cur, end, sa.data(), sb.data(), opt.tolerance) ? 0.0 : kInf;
          } else {
            e = f.segment_bound(cur, end, sa.data(), sb.data(), opt.tolerance, false);
          }
          return e <= opt.tolerance;
        };
        auto record = [&](double e) {
          Fitted fit{end, e, {0, 0, 0, 0}, {0, 0, 0, 0}};
          std::copy(sa.begin(), sa.end(), fit.sa);
          std::copy(sb.begin(), sb.end(), fit.sb);
          measured.push_back(fit);
          return true;
        };
        double e = kInf;
        if (f.fitted_slopes(cur, end, sa.data(), sb.data()) && within(e)) return record(e);
        difference_slopes(end, sa.data(), sb.data());
        return within(e) && record(e);
      };
      // The farthest candidate that fits (first candidate after cur; if even it fails, check
      // times), with `fits(·, sampled)`.
      auto search = [&](bool sampled) {
        measured.clear();
        auto lo_idx = static_cast<std::size_t>(std::upper_bound(cands.begin(), cands.end(), cur) -
                                               cands.begin());
        while (!spaced(cur, cands[lo_idx])) ++lo_idx;  // the last, seg_hi, always is
        std::size_t end;
        if (!fits(cands[lo_idx], sampled)) {
          end = cur + 1;
          while (!spaced(cur, end)) ++end;
          while (end < cands[lo_idx] && spaced(cur, end + 1) && fits(end + 1, sampled)) ++end;
          return end;
        }
        // Galloping, then bisection: the least-squares slopes cost the whole segment's samples
        // even where it fails, so candidates far beyond the reach are not tried.
        std::size_t lo = lo_idx, hi = cands.size() - 1;  // cands[lo] fits
        for (std::size_t step = 1; lo < hi; step *= 2) {
          const std::size_t probe = std::min(hi, lo_idx + step);
          if (!fits(cands[probe], sampled)) {
            hi = probe - 1;
            break;
          }
          lo = probe;
        }
        while (lo < hi) {
          const std::size_t mid = (lo + hi + 1) / 2;
          if (fits(cands[mid], sampled)) {
            lo = mid;
          } else {
            hi = mid - 1;
          }
        }
        return cands[lo];
      };
      auto fitted_to = [&](std::size_t end) {
        Fitted* known = nullptr;
        for (Fitted& fit : measured) {
          if (fit.end == end) known = &fit;
        }
        return known;
      };
      // The search at the check times, then the bound of the segment it ends on; where that is
      // above the tolerance, the search again with the bound of every segment it tries. Either
      // way a segment kept as fitting has its bound within the tolerance.
      std::size_t next = search(true);
      Fitted* known = fitted_to(next);
      if (known != nullptr) {
        known->bound = f.segment_bound(cur, next, known->sa, known->sb, opt.tolerance, false);
        if (!(known->bound <= opt.tolerance)) {
          next = search(false);
          known = fitted_to(next);
        }
      }
      const std::size_t at_cur = right.size() - width;  // add_key may move the vectors
      add_key(next);
      double* right_cur = &right[at_cur];
      double* left_next = &left[left.size() - width];
      if (known != nullptr) {
        max_error = std::max(max_error, known->bound);
        std::copy(known->sa, known->sa + width, right_cur);
        std::copy(known->sb, known->sb + width, left_next);
      } else {
        // A single check step that does not fit with smooth slopes: straight channels between
        // its ends (the reference has a corner at every sample), or, where neither fits even
        // at the minimum interval, the smaller bound, in full, the honest one.
        difference_slopes(next, sa.data(), sb.data());
        double hb = f.segment_bound(cur, next, sa.data(), sb.data(), opt.tolerance, false);
        if (hb > opt.tolerance) {
          f.secant_slopes(cur, lin.data());
          double lb = f.segment_bound(cur, next, lin.data(), lin.data(), opt.tolerance, false);
          if (lb > opt.tolerance && final_fit) {  // neither fits: both bounds in full
            hb = f.segment_bound(cur, next, sa.data(), sb.data(), opt.tolerance, true);
            lb = f.segment_bound(cur, next, lin.data(), lin.data(), opt.tolerance, true);
          }
          if (lb < hb) {
            hb = lb;
            std::copy(lin.begin(), lin.end(), sa.begin());
            std::copy(lin.begin(), lin.end(), sb.begin());
          }
        }
        if (hb > opt.tolerance) {
          unfit[cur] |= kFreshRight;
          unfit[next] |= kFreshLeft;
        }
        max_error = std::max(max_error, hb);
        std::copy(sa.begin(), sa.end(), right_cur);
        std::copy(sb.begin(), sb.end(), left_next);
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
  res.constant.resize(n);
  const std::vector<double>& t = s.t;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = keys[k];
    res.times[k] = t[i];
    res.constant[k] = s.constant[i];
    const double len_l = k > 0 ? t[i] - t[keys[k - 1]] : t[keys[std::min(k + 1, n - 1)]] - t[i];
    const double len_r = k + 1 < n ? t[keys[k + 1]] - t[i] : len_l;
    for (std::size_t c = 0; c < width; ++c) {
      const double y = s.v[width * i + c];
      res.values[width * k + c] = y;
      // A key at an end has no segment on that side: its handle mirrors the other one.
      const double ml = k > 0 ? left[width * k + c] : right[width * k + c];
      const double mr = k + 1 < n ? right[width * k + c] : ml;
      const double hl = (len_l > 0.0 ? len_l : 1.0) / 3.0, hr = (len_r > 0.0 ? len_r : 1.0) / 3.0;
      res.handle_left[2 * (width * k + c)] = t[i] - hl;
      res.handle_left[2 * (width * k + c) + 1] = y - ml * (hl / span);
      res.handle_right[2 * (width * k + c)] = t[i] + hr;
      res.handle_right[2 * (width * k + c) + 1] = y + mr * (hr / span);
    }
  }
  res.max_error = max_error;
  return res;
}

}  // namespace

FitResult fit_keys(const double* times, const double* values, std::size_t m,
                   const uint8_t* required, const uint8_t* constant, const uint8_t* candidate,
                   const FitOptions& opt) {
  // The times up to the first one beyond float32's range (or NaN) must be valid; then that one
  // is the first bad time.
  std::size_t within = 0;
  while (within < m && std::abs(times[within]) <= kFloatMax) ++within;
  detail::check_key_times(times, within == 0 ? m : within, "times");
  if (within < m) {
    detail::require_finite("times", times, 1, within);
    check_storable("times", times + within, 1, within);
  }
  if (!(opt.tolerance > 0.0) || !std::isfinite(opt.tolerance)) {
    throw InputError("tolerance", 0, "tolerance must be a positive finite angle");
  }
  const std::size_t width = channel_count(opt.representation);
  Samples s;
  // The rows' quaternions, checked here, are the samples' wherever continuity keeps the row.
  s.q.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    s.q[i] = quat_of_values(values, opt.representation, opt.order, "values", i);
    check_storable("values", values + width * i, width, i);
  }
  const double span = slope_unit(m > 1 ? times[m - 1] - times[0] : 0.0);

  s.t.assign(times, times + m);
  s.v.assign(values, values + m * width);
  s.required.resize(m);
  s.constant.resize(m);
  s.candidate.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    s.constant[i] = constant != nullptr && constant[i] ? 1 : 0;
    s.required[i] = i == 0 || i + 1 == m || (required != nullptr && required[i]) || s.constant[i];
    s.candidate[i] =
        s.required[i] || (candidate != nullptr ? candidate[i] != 0
                                               : std::abs(times[i] - std::round(times[i])) < 1e-9);
  }
  std::vector<uint8_t> unchanged;
  make_continuous_rows(s, opt.representation, opt.order, width, &unchanged);
  s.orient(opt.representation, opt.order, &unchanged);
  // Samples are inserted only next to the check steps that do not fit; then the fit runs again.
  std::vector<uint8_t> unfit(m, 0);
  // Each segment's slopes come from the samples inside it, so the samples inserted for one
  // step move the keys of the fit after it, which may meet other steps that do not fit: those
  // are refined in turn, a few rounds at most.
  FitResult res = fit_samples(s, opt, width, span, unfit, false);
  // Where nothing fits (a tolerance below what float32 can store, times float32 cannot tell
  // apart) every half fails again: at most kMaxInsertedPerSample samples per input sample, over
  // all the rounds together.
  const std::size_t budget = m * (kMaxInsertedPerSample + 1);
  for (int round = 0; round < kMaxRefits; ++round) {
    if (std::find_if(unfit.begin(), unfit.end(), [](uint8_t u) { return u != 0; }) == unfit.end())
      break;
    const std::size_t before = s.size();
    refine(s, std::move(unfit), opt, width, span, budget);
    unfit.assign(s.size(), 0);
    const bool last = s.size() == before || round + 1 == kMaxRefits;
    res = fit_samples(s, opt, width, span, unfit, last);
    if (last) break;
  }
  return res;
}

}  // namespace orientkit
