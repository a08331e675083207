// orientkit — keyframed curves evaluated as Blender's F-curves evaluate their keys (see
// keyed_curves.hpp); the conversion of many owners in one call.
#include "orientkit/keyed_curves.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "orientkit/angles.hpp"
#include "orientkit/owners.hpp"
#include "orientkit/quaternion.hpp"
#include "orientkit/values.hpp"

namespace orientkit {
namespace {

constexpr float kKeyThreshold = 0.0001f;  // a time this close to a key gives the key's value
constexpr double kSmallRoot = -1.0e-10;   // roots from here to 1.000001 count as in [0, 1]

bool near_key(float a, float b) {
  return a > b ? (a - b) <= kKeyThreshold : (b - a) <= kKeyThreshold;
}

bool root_in_segment(float t) { return t >= static_cast<float>(kSmallRoot) && t <= 1.000001f; }

/// The real cube root, 0 at 0.
double cube_root(double d) {
  if (d == 0.0) return 0.0;
  if (d < 0.0) return -std::exp(std::log(-d) / 3.0);
  return std::exp(std::log(d) / 3.0);
}

/// The roots in [0, 1] (within the rounding above) of c0 + c1 t + c2 t² + c3 t³, the first in
/// o[0]; returns how many. Cardano's formula for cubics, the quadratic or linear formula for
/// lower degrees, in double precision (Blender's solve_cubic).
int solve_cubic(double c0, double c1, double c2, double c3, float* o) {
  int nr = 0;
  if (c3 != 0.0) {
    double a = c2 / c3;
    const double b = c1 / c3;
    const double c = c0 / c3;
    a = a / 3;
    double p = b / 3 - a * a;
    double q = (2 * a * a * a - a * b + c) / 2;
    const double d = q * q + p * p * p;
    if (d > 0.0) {
      const double t = std::sqrt(d);
      o[0] = static_cast<float>(cube_root(-q + t) + cube_root(-q - t) - a);
      return root_in_segment(o[0]) ? 1 : 0;
    }
    if (d == 0.0) {
      const double t = cube_root(-q);
      o[0] = static_cast<float>(2 * t - a);
      if (root_in_segment(o[0])) nr++;
      o[nr] = static_cast<float>(-t - a);
      return root_in_segment(o[nr]) ? nr + 1 : nr;
    }
    const double phi = std::acos(-q / std::sqrt(-(p * p * p)));
    const double t = std::sqrt(-p);
    p = std::cos(phi / 3);
    q = std::sqrt(3 - 3 * p * p);
    o[0] = static_cast<float>(2 * t * p - a);
    if (root_in_segment(o[0])) nr++;
    o[nr] = static_cast<float>(-t * (p + q) - a);
    if (root_in_segment(o[nr])) nr++;
    o[nr] = static_cast<float>(-t * (p - q) - a);
    return root_in_segment(o[nr]) ? nr + 1 : nr;
  }
  const double a = c2, b = c1, c = c0;
  if (a != 0.0) {
    double p = b * b - 4 * a * c;
    if (p > 0) {
      p = std::sqrt(p);
      o[0] = static_cast<float>((-b - p) / (2 * a));
      if (root_in_segment(o[0])) nr++;
      o[nr] = static_cast<float>((-b + p) / (2 * a));
      return root_in_segment(o[nr]) ? nr + 1 : nr;
    }
    if (p == 0) {
      o[0] = static_cast<float>(-b / (2 * a));
      if (root_in_segment(o[0])) return 1;
    }
    return 0;
  }
  if (b != 0.0) {
    o[0] = static_cast<float>(-c / b);
    return root_in_segment(o[0]) ? 1 : 0;
  }
  if (c == 0.0) {
    o[0] = 0.0f;
    return 1;
  }
  return 0;
}

/// The Bezier segment v1 (key), v2 (its right handle), v3 (the next key's left handle), v4 (the
/// next key), each (time, value), is flat: every point at one value (Blender's test).
bool flat_segment(const float* v1, const float* v2, const float* v3, const float* v4) {
  return std::fabs(v1[1] - v4[1]) < FLT_EPSILON && std::fabs(v2[1] - v3[1]) < FLT_EPSILON &&
         std::fabs(v3[1] - v4[1]) < FLT_EPSILON;
}

/// Handles longer (in time) than the segment shortened along their direction to it, as
/// Blender does before it evaluates the segment.
void shorten_handles(const float* v1, float v2[2], float v3[2], const float* v4) {
  const float h1[2] = {v1[0] - v2[0], v1[1] - v2[1]};
  const float h2[2] = {v4[0] - v3[0], v4[1] - v3[1]};
  const float len = v4[0] - v1[0];
  const float len1 = std::fabs(h1[0]);
  const float len2 = std::fabs(h2[0]);
  if (len1 + len2 != 0.0f) {
    if (len1 > len) {
      const float fac = len / len1;
      v2[0] = v1[0] - fac * h1[0];
      v2[1] = v1[1] - fac * h1[1];
    }
    if (len2 > len) {
      const float fac = len / len2;
      v3[0] = v4[0] - fac * h2[0];
      v3[1] = v4[1] - fac * h2[1];
    }
  }
}

/// A Bezier segment (key k to key k + 1) as Blender evaluates it, prepared once for any number of
/// times: its handles shortened (shorten_handles) and its time and value polynomials'
/// coefficients in float32, as bezier_value and bezier_piece take them.
struct BezierSegment {
  bool flat = false;  // flat_segment: the key's value everywhere (nothing else is set)
  float v1[2], v2[2], v3[2], v4[2];
  double c1 = 0.0, c2 = 0.0, c3 = 0.0;  // the time polynomial's, c0 = v1[0] - time
  float b0 = 0.0f, b1 = 0.0f, b2 = 0.0f, b3 = 0.0f;

  BezierSegment() = default;
  BezierSegment(const KeyedCurves& c, std::size_t k) {
    std::copy(c.co + 2 * k, c.co + 2 * k + 2, v1);
    std::copy(c.co + 2 * (k + 1), c.co + 2 * (k + 1) + 2, v4);
    std::copy(c.handle_right + 2 * k, c.handle_right + 2 * k + 2, v2);
    std::copy(c.handle_left + 2 * (k + 1), c.handle_left + 2 * (k + 1) + 2, v3);
    flat = flat_segment(v1, v2, v3, v4);
    if (flat) return;
    shorten_handles(v1, v2, v3, v4);
    c1 = static_cast<double>(3.0f * (v2[0] - v1[0]));
    c2 = static_cast<double>(3.0f * (v1[0] - 2.0f * v2[0] + v3[0]));
    c3 = static_cast<double>(v4[0] - v1[0] + 3.0f * (v2[0] - v3[0]));
    b0 = v1[1];
    b1 = 3.0f * (v2[1] - v1[1]);
    b2 = 3.0f * (v1[1] - 2.0f * v2[1] + v3[1]);
    b3 = v4[1] - v1[1] + 3.0f * (v2[1] - v3[1]);
    // The roots of y_u = b1 + 2 b2 u + 3 b3 u² (the value polynomial in double).
    const double qa = 3.0 * static_cast<double>(b3), qb = 2.0 * static_cast<double>(b2),
                 qc = static_cast<double>(b1);
    if (qa != 0.0) {
      const double disc = qb * qb - 4.0 * qa * qc;
      if (disc >= 0.0) {
        const double sq = std::sqrt(disc);
        extremes[extreme_count++] = (-qb - sq) / (2.0 * qa);
        extremes[extreme_count++] = (-qb + sq) / (2.0 * qa);
      }
    } else if (qb != 0.0) {
      extremes[extreme_count++] = -qc / qb;
    }
  }

  /// The first root in [0, 1] of the time polynomial at `time` (float coefficients, double
  /// solve) into `root`; false where there is none. The last few are kept (a pure function of
  /// `time`'s bits: the same root), since refine_source_samples asks for each time up to
  /// three times (its evaluation, the pieces before and after it).
  bool parameter(float time, float& root) const {
    for (const Solved& k : solved) {
      if (k.valid && std::memcmp(&k.time, &time, sizeof(float)) == 0) {
        root = k.root;
        return k.found;
      }
    }
    float roots[3];
    const bool found = solve_cubic(static_cast<double>(v1[0] - time), c1, c2, c3, roots) != 0;
    root = found ? roots[0] : 0.0f;
    solved[next_solved] = Solved{true, found, time, root};
    next_solved = (next_solved + 1) % kSolved;
    return found;
  }

  /// The roots of the value's derivative in u (0, 1 or 2 of them, where it has any).
  double extremes[2] = {0.0, 0.0};
  int extreme_count = 0;

 private:
  struct Solved {
    bool valid = false, found = false;
    float time = 0.0f, root = 0.0f;
  };
  static constexpr int kSolved = 4;
  mutable Solved solved[kSolved];
  mutable int next_solved = 0;
};

/// The value of segment `seg` at `time`.
float bezier_value(const BezierSegment& seg, float time) {
  if (seg.flat) return seg.v1[1];
  // The parameter where the time polynomial reaches `time` (float coefficients, double solve).
  float t = 0.0f;
  if (!seg.parameter(time, t)) return 0.0f;
  return seg.b0 + t * seg.b1 + t * t * seg.b2 + t * t * t * seg.b3;
}

/// The key index Blender's binary search returns for `frame` among keys first..first+n-1 (the
/// first key at or after it), `exact` when a key lies within kKeyThreshold.
std::size_t search_key(const float* co, std::size_t first, std::size_t n, float frame,
                       bool& exact) {
  exact = false;
  const auto x = [&](std::size_t i) { return co[2 * (first + i)]; };
  if (near_key(frame, x(0))) {
    exact = true;
    return 0;
  }
  if (frame < x(0)) return 0;
  if (near_key(frame, x(n - 1))) {
    exact = true;
    return n - 1;
  }
  if (frame > x(n - 1)) return n;
  std::ptrdiff_t start = 0, end = static_cast<std::ptrdiff_t>(n);
  for (std::size_t loop = 0; start <= end && loop < 2 * n; ++loop) {
    const std::ptrdiff_t mid = start + (end - start) / 2;
    const float midfra = x(static_cast<std::size_t>(mid));
    if (near_key(frame, midfra)) {
      exact = true;
      return static_cast<std::size_t>(mid);
    }
    if (frame > midfra) {
      start = mid + 1;
    } else if (frame < midfra) {
      end = mid - 1;
    }
  }
  return static_cast<std::size_t>(start);
}

void check_curves(const KeyedCurves& c) {
  const std::size_t k = c.offsets.back();
  for (std::size_t j = 0; j + 1 < c.offsets.size(); ++j) {
    if (c.offsets[j + 1] <= c.offsets[j]) throw InputError("offsets", j, "a curve has no keys");
  }
  for (std::size_t i = 0; i < k; ++i) {
    const float* arrays[3] = {c.co, c.handle_left, c.handle_right};
    const char* names[3] = {"co", "handle_left", "handle_right"};
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(arrays[a][2 * i]) || !std::isfinite(arrays[a][2 * i + 1])) {
        throw InputError(names[a], i, std::string(names[a]) + " must be finite");
      }
    }
    if (c.interpolation[i] < 0 || c.interpolation[i] > 2) {
      throw InputError("interpolation", i,
                       "interpolation must be 0 (constant), 1 (linear) or 2 (bezier)");
    }
  }
  for (std::size_t j = 0; j + 1 < c.offsets.size(); ++j) {
    for (std::size_t i = c.offsets[j] + 1; i < c.offsets[j + 1]; ++i) {
      if (c.co[2 * i] < c.co[2 * (i - 1)]) {
        throw InputError("co", i, "key times must not decrease within a curve");
      }
    }
  }
}

/// evaluate_keyed_curve with the curve's Bezier segments prepared (segments[k]: keys first + k and
/// first + k + 1), or null to prepare the one it needs.
float evaluate_curve(const KeyedCurves& c, std::size_t first, std::size_t last, double time,
                     const BezierSegment* segments) {
  const float frame = static_cast<float>(time);
  const std::size_t n = last - first;
  const float* co = c.co;
  if (co[2 * first] >= frame) return co[2 * first + 1];  // constant extrapolation
  if (co[2 * (last - 1)] <= frame) return co[2 * (last - 1) + 1];
  bool exact = false;
  const std::size_t a = search_key(co, first, n, frame, exact);
  const std::size_t next = first + a;
  if (exact) return co[2 * next + 1];
  const std::size_t prev = a > 0 ? next - 1 : next;
  if (std::fabs(co[2 * next] - frame) < 1.e-8f) return co[2 * next + 1];
  if (frame < co[2 * prev] || co[2 * next] < frame) return 0.0f;  // cannot happen: sorted keys
  const float begin = co[2 * prev + 1];
  const float change = co[2 * next + 1] - begin;
  const float duration = co[2 * next] - co[2 * prev];
  const float since = frame - co[2 * prev];
  const int32_t mode = c.interpolation[prev];
  if (mode == 0 || duration == 0.0f) return begin;
  if (mode == 1) return change * since / duration + begin;
  if (segments != nullptr) return bezier_value(segments[prev - first], frame);
  return bezier_value(BezierSegment(c, prev), frame);
}

}  // namespace

float evaluate_keyed_curve(const KeyedCurves& c, std::size_t first, std::size_t last, double time) {
  return evaluate_curve(c, first, last, time, nullptr);
}

std::vector<double> evaluate_keyed_curves(const KeyedCurves& curves, const double* times,
                                          const std::vector<std::size_t>& time_offsets) {
  check_curves(curves);
  const std::size_t s = time_offsets.back();
  for (std::size_t i = 0; i < s; ++i) {
    if (!std::isfinite(times[i])) throw InputError("times", i, "times must be finite");
  }
  std::vector<double> out(s);
  for (std::size_t j = 0; j + 1 < curves.offsets.size(); ++j) {
    const std::size_t first = curves.offsets[j], last = curves.offsets[j + 1];
    for (std::size_t i = time_offsets[j]; i < time_offsets[j + 1]; ++i) {
      out[i] = static_cast<double>(evaluate_keyed_curve(curves, first, last, times[i]));
    }
  }
  return out;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kMaxChannels = 4;

/// What one channel plays on a piece [t0, t1] of one of its segments.
struct ChannelPiece {
  bool bounded = true;        // false: the piece crosses a key, or its Bezier has no root
  double a = 0.0, b = 0.0;    // the values at t0 and (the limit from the left) at t1
  double lo = 0.0, hi = 0.0;  // the value range on the piece
  double d1 = 0.0, d2 = 0.0;  // sup |v'| and sup |v''| in time on the piece (may be infinite)
};

ChannelPiece constant_piece(double v) {
  ChannelPiece p;
  p.a = p.b = p.lo = p.hi = v;
  return p;
}

/// The range of A + B u + C u² on [u0, u1] (ends and vertex).
void quadratic_range(double A, double B, double C, double u0, double u1, double& lo, double& hi) {
  const auto f = [&](double u) { return A + u * (B + u * C); };
  lo = std::min(f(u0), f(u1));
  hi = std::max(f(u0), f(u1));
  if (C != 0.0) {
    const double v = -B / (2.0 * C);
    if (v > u0 && v < u1) {
      lo = std::min(lo, f(v));
      hi = std::max(hi, f(v));
    }
  }
}

/// Bezier segment `seg` on [t0, t1] (f0, f1), its coefficients as bezier_value takes them.
ChannelPiece bezier_piece(const BezierSegment& seg, float f0, float f1) {
  if (seg.flat) return constant_piece(seg.v1[1]);
  const double c1 = seg.c1, c2 = seg.c2, c3 = seg.c3;
  float r0[1], r1[1];
  ChannelPiece p;
  if (!seg.parameter(f0, r0[0]) || !seg.parameter(f1, r1[0])) {
    p.bounded = false;
    return p;
  }
  const double b0 = seg.b0, b1 = seg.b1, b2 = seg.b2, b3 = seg.b3;
  const auto y = [&](double u) { return b0 + u * (b1 + u * (b2 + u * b3)); };
  // The parameters of t0 and t1 are float32 roots: widened by more than their rounding.
  const double ua = std::max(0.0, std::min<double>(r0[0], r1[0]) - 1e-6);
  const double ub = std::min(1.0, std::max<double>(r0[0], r1[0]) + 1e-6);
  p.a = y(r0[0]);
  p.b = y(r1[0]);
  p.lo = std::min(y(ua), y(ub));
  p.hi = std::max(y(ua), y(ub));
  // Extremes of the value inside: the roots of y_u (BezierSegment::extremes).
  for (int i = 0; i < seg.extreme_count; ++i) {
    const double root = seg.extremes[i];
    if (root > ua && root < ub) {
      p.lo = std::min(p.lo, y(root));
      p.hi = std::max(p.hi, y(root));
    }
  }
  double xu_lo, xu_hi, yu_lo, yu_hi;
  quadratic_range(c1, 2.0 * c2, 3.0 * c3, ua, ub, xu_lo, xu_hi);
  quadratic_range(b1, 2.0 * b2, 3.0 * b3, ua, ub, yu_lo, yu_hi);
  const double yu = std::max(std::fabs(yu_lo), std::fabs(yu_hi));
  const double yuu =
      std::max(std::fabs(2.0 * b2 + 6.0 * b3 * ua), std::fabs(2.0 * b2 + 6.0 * b3 * ub));
  const double xuu =
      std::max(std::fabs(2.0 * c2 + 6.0 * c3 * ua), std::fabs(2.0 * c2 + 6.0 * c3 * ub));
  if (!(xu_lo > 0.0)) {
    p.d1 = p.d2 = kInf;  // time stands still at a handle of zero duration: no finite slope
  } else {
    p.d1 = yu / xu_lo;
    p.d2 = (yuu * xu_hi + yu * xuu) / (xu_lo * xu_lo * xu_lo);
  }
  return p;
}

/// What curve rows first..last-1 play on [t0, t1] (t0 < t1); `segments` as evaluate_curve takes
/// them.
ChannelPiece channel_piece(const KeyedCurves& c, std::size_t first, std::size_t last, double t0,
                           double t1, const BezierSegment* segments) {
  const float* co = c.co;
  const float f0 = static_cast<float>(t0), f1 = static_cast<float>(t1);
  if (f1 <= co[2 * first]) return constant_piece(co[2 * first + 1]);
  if (f0 >= co[2 * (last - 1)]) return constant_piece(co[2 * (last - 1) + 1]);
  ChannelPiece crossing;
  crossing.bounded = false;
  if (f0 < co[2 * first]) return crossing;
  std::size_t lo = first, hi = last;  // the last key at or before f0: lo
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (co[2 * mid] <= f0) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const std::size_t k = lo;
  if (co[2 * (k + 1)] < f1) return crossing;
  const float begin = co[2 * k + 1];
  const float duration = co[2 * (k + 1)] - co[2 * k];
  const int32_t mode = c.interpolation[k];
  if (mode == 0 || duration == 0.0f) return constant_piece(begin);
  if (mode == 1) {
    const float change = co[2 * (k + 1) + 1] - begin;
    ChannelPiece p;
    p.a = change * (f0 - co[2 * k]) / duration + begin;
    p.b = change * (f1 - co[2 * k]) / duration + begin;
    p.lo = std::min(p.a, p.b);
    p.hi = std::max(p.a, p.b);
    p.d1 = std::fabs(static_cast<double>(change) / duration);
    return p;
  }
  if (segments != nullptr) return bezier_piece(segments[k - first], f0, f1);
  return bezier_piece(BezierSegment(c, k), f0, f1);
}

/// The rotation channel values `v` (native layout) play, as Blender turns them into a rotation;
/// continuous in the values (no sign choice). Zero: a zero quaternion or axis.
Quat<double> played_quat(Representation r, AxisOrder o, const double* v) {
  switch (r) {
    case Representation::quaternion: {
      const Quat<double> p(v[0], v[1], v[2], v[3]);
      const double n = p.norm();
      return n > 0.0 ? Quat<double>(p / n) : Quat<double>::Zero();
    }
    case Representation::axis_angle: {
      const Vec3<double> axis(v[1], v[2], v[3]);
      const double n = axis.norm();
      if (!(n > 0.0)) return Quat<double>::Zero();
      return quat_from_axis_angle<double>(axis / n, v[0]);
    }
    case Representation::fixed:
    case Representation::euler:
      return quat_from_angles<double>(
          Vec3<double>(v[0], v[1], v[2]), o,
          r == Representation::fixed ? AngleKind::fixed : AngleKind::euler);
  }
  return Quat<double>::Zero();
}

/// The distance from the origin to the box of the pieces' value ranges, channels from..to-1.
double box_distance(const ChannelPiece* p, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) {
    if (p[i].lo > 0.0) s += p[i].lo * p[i].lo;
    if (p[i].hi < 0.0) s += p[i].hi * p[i].hi;
  }
  return std::sqrt(s);
}

/// sup over the piece of |v(t) − v(t0)| for the channels from..to-1 (Euclidean).
double box_reach(const ChannelPiece* p, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) {
    const double d = std::max(p[i].hi - p[i].a, p[i].a - p[i].lo);
    s += d * d;
  }
  return std::sqrt(s);
}

double norm_of(const ChannelPiece* p, std::size_t from, std::size_t to, double ChannelPiece::*f) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += p[i].*f * (p[i].*f);
  return std::sqrt(s);
}

/// sup |q'|, sup |q''| of the unit quaternion the pieces play (q1, q2) and sup |q(t) − q(t0)|
/// (reach; va: the values at t0); infinite where a normalised norm may reach zero.
void played_motion(Representation r, const ChannelPiece* p, const double* va, double& q1,
                   double& q2, double& reach) {
  q1 = kInf;
  q2 = kInf;
  reach = 2.0;
  switch (r) {
    case Representation::quaternion: {
      const double n = box_distance(p, 0, 4);
      const double p1 = norm_of(p, 0, 4, &ChannelPiece::d1);
      const double p2 = norm_of(p, 0, 4, &ChannelPiece::d2);
      if (n > 0.0) {
        q1 = p1 / n;
        q2 = p2 / n + 3.0 * p1 * p1 / (n * n);
      }
      const double na = std::sqrt(va[0] * va[0] + va[1] * va[1] + va[2] * va[2] + va[3] * va[3]);
      reach = std::min(2.0, 2.0 * box_reach(p, 0, 4) / na);
      break;
    }
    case Representation::axis_angle: {
      const double n = box_distance(p, 1, 4);
      const double a1 = norm_of(p, 1, 4, &ChannelPiece::d1);
      const double a2 = norm_of(p, 1, 4, &ChannelPiece::d2);
      if (n > 0.0) {
        const double u1 = a1 / n, u2 = a2 / n + 3.0 * a1 * a1 / (n * n);
        q1 = p[0].d1 / 2.0 + u1;
        q2 = p[0].d2 / 2.0 + p[0].d1 * p[0].d1 / 4.0 + p[0].d1 * u1 + u2;
      }
      const double na = std::sqrt(va[1] * va[1] + va[2] * va[2] + va[3] * va[3]);
      reach = std::min(2.0, box_reach(p, 0, 1) / 2.0 + 2.0 * box_reach(p, 1, 4) / na);
      break;
    }
    case Representation::fixed:
    case Representation::euler: {
      // q = q3 q2 q1, each a unit quaternion about a unit axis: |qi'| = |ai'| / 2,
      // |qi''| <= |ai''| / 2 + ai'² / 4, and the product rule.
      double w1[3], sum1 = 0.0, sum2 = 0.0, cross = 0.0, turn = 0.0;
      for (std::size_t i = 0; i < 3; ++i) {
        w1[i] = p[i].d1 / 2.0;
        sum1 += w1[i];
        sum2 += p[i].d2 / 2.0 + p[i].d1 * p[i].d1 / 4.0;
        turn += std::max(p[i].hi - p[i].a, p[i].a - p[i].lo);
      }
      cross = w1[0] * w1[1] + w1[0] * w1[2] + w1[1] * w1[2];
      q1 = sum1;
      q2 = sum2 + 2.0 * cross;
      reach = std::min(2.0, turn / 2.0);
      break;
    }
  }
}

/// The bound of the largest rotation angle between the rotation the pieces play on an interval
/// of duration `delta` and the shortest slerp from s0 to s1 (unit quaternions, the samples at
/// its ends), in [0, π].
double interval_bound(Representation r, AxisOrder o, const ChannelPiece* p, std::size_t channels,
                      const Quat<double>& s0, const Quat<double>& s1, double delta) {
  for (std::size_t i = 0; i < channels; ++i) {
    if (!p[i].bounded) return kPi;
  }
  double va[kMaxChannels], vb[kMaxChannels];
  for (std::size_t i = 0; i < channels; ++i) {
    va[i] = p[i].a;
    vb[i] = p[i].b;
  }
  Quat<double> qa = played_quat(r, o, va), qb = played_quat(r, o, vb);
  if (qa.squaredNorm() == 0.0 || qb.squaredNorm() == 0.0) return kPi;
  if (qa.dot(s0) < 0.0) {
    qa = -qa;
    qb = -qb;
  }
  const double dot = s0.dot(s1);
  const Quat<double> s1p = dot < 0.0 ? Quat<double>(-s1) : s1;
  const double d0 = (qa - s0).norm(), d1 = (qb - s1p).norm();
  const double phi = std::acos(std::min(1.0, std::fabs(dot)));  // the slerp's quaternion angle
  const double omega = phi / delta;
  double q1, q2, reach;
  played_motion(r, p, va, q1, q2, reach);
  // The chord |q(t) − slerp(t)|: zeroth order (reach of both), first order (speeds from either
  // end), second order (end values and accelerations: δ²/8 sup|f''| off the chord of the ends).
  const double b0 = reach + d0 + 2.0 * std::sin(phi / 2.0);
  const double b1 = 0.5 * (d0 + d1 + delta * (q1 + omega));
  const double b2 = std::max(d0, d1) + delta * delta / 8.0 * (q2 + omega * omega);
  const double chord = std::min({b0, b1, b2});
  if (!(chord < std::sqrt(2.0))) return kPi;
  return std::min(kPi, 4.0 * std::asin(chord / 2.0));
}

/// interval_bound from the pieces of whole segments containing the interval (looser: their
/// speeds are over the whole segment) and the samples alone: the played rotation passes through
/// the samples (to Blender's float32 evaluation, outside the bound as in fit.hpp), so only the
/// second-order term remains. kPi when a piece is unbounded.
double segment_bound(Representation r, const ChannelPiece* p, std::size_t channels,
                     const Quat<double>& s0, const Quat<double>& s1, double delta) {
  double va[kMaxChannels];
  for (std::size_t i = 0; i < channels; ++i) {
    if (!p[i].bounded) return kPi;
    va[i] = p[i].a;
  }
  double q1, q2, reach;
  played_motion(r, p, va, q1, q2, reach);
  const double phi = std::acos(std::min(1.0, std::fabs(s0.dot(s1))));
  const double omega = phi / delta;
  const double chord = delta * delta / 8.0 * (q2 + omega * omega);
  if (!(chord < std::sqrt(2.0))) return kPi;
  return std::min(kPi, 4.0 * std::asin(chord / 2.0));
}

/// One channel's pieces over each of its whole segments, and a cursor to the segment of an
/// interval (intervals visited in increasing time).
struct SegmentCursor {
  std::vector<ChannelPiece> pieces;     // segment k: keys first + k, first + k + 1
  std::vector<BezierSegment> segments;  // the same segments prepared, for evaluate_curve
  std::size_t first = 0, last = 0, k = 0;

  void reset(const KeyedCurves& c, std::size_t first_row, std::size_t last_row) {
    first = first_row;
    last = last_row;
    k = 0;
    pieces.clear();
    segments.clear();
    for (std::size_t i = first; i + 1 < last; ++i) segments.emplace_back(c, i);
    for (std::size_t i = first; i + 1 < last; ++i) {
      const double t0 = c.co[2 * i], t1 = c.co[2 * (i + 1)];
      pieces.push_back(t1 > t0 ? channel_piece(c, first, last, t0, t1, segments.data())
                               : constant_piece(c.co[2 * i + 1]));
    }
  }
  /// The piece of the segment holding [t0, t1] (constant outside the keys; unbounded when the
  /// interval crosses a key).
  ChannelPiece at(const KeyedCurves& c, double t0, double t1) {
    const float f0 = static_cast<float>(t0), f1 = static_cast<float>(t1);
    if (f1 <= c.co[2 * first]) return constant_piece(c.co[2 * first + 1]);
    if (f0 >= c.co[2 * (last - 1)]) return constant_piece(c.co[2 * (last - 1) + 1]);
    ChannelPiece crossing;
    crossing.bounded = false;
    if (f0 < c.co[2 * first]) return crossing;
    while (first + k + 2 < last && c.co[2 * (first + k + 1)] <= f0) ++k;
    const float end = c.co[2 * (first + k + 1)], next = c.co[2 * (first + k + 1) + 1];
    if (end < f1) return crossing;
    // An interval ending at the next key where the segment does not reach its value (a held
    // segment that jumps): the sample there is off the segment, which only interval_bound sees.
    if (end <= f1 && std::fabs(pieces[k].b - next) > 1e-6 * (1.0 + std::fabs(next))) {
      return crossing;
    }
    return pieces[k];
  }
};

}  // namespace

SourceSamples refine_source_samples(const KeyedCurves& curves, Representation source,
                                    AxisOrder order, const double* times,
                                    const std::vector<std::size_t>& time_offsets,
                                    const uint8_t* held, double budget, double min_interval,
                                    int threads) {
  check_curves(curves);
  if (!(budget > 0.0) || !std::isfinite(budget)) {
    throw InputError("budget", "budget must be a finite angle > 0 (radians)");
  }
  if (!(min_interval > 0.0) || !std::isfinite(min_interval)) {
    throw InputError("min_interval", "min_interval must be a finite time > 0");
  }
  const std::size_t channels = channel_count(source);
  const std::size_t owners = time_offsets.size() - 1;
  if (curves.offsets.size() - 1 != owners * channels) {
    throw InputError("offsets", "the curves must be " + std::to_string(channels) +
                                    " per owner (one per channel of the source)");
  }
  SourceSamples out;
  out.offsets.push_back(0);
  out.deviation.assign(owners, 0.0);
  // Owner j's refined times and values, made alone (any thread), concatenated in owner order.
  std::vector<std::vector<double>> refined(owners), refined_values(owners);
  owners::for_each_owner_threaded(
      owners, owners::thread_count(threads, owners, time_offsets.back()),
      [&](std::size_t j) {
        std::vector<double>& out_times = refined[j];
        std::vector<double>& out_values = refined_values[j];
        std::vector<SegmentCursor> cursors(channels);
        const std::size_t begin = time_offsets[j], end = time_offsets[j + 1];
        const std::size_t* rows = curves.offsets.data() + j * channels;
        // A time with the channels' values there and the rotation they play.
        struct End {
          double t;
          Quat<double> q;
          double v[kMaxChannels];
        };
        const auto played = [&](double t, std::size_t row) {
          End e;
          e.t = t;
          for (std::size_t c = 0; c < channels; ++c) {
            e.v[c] = evaluate_curve(curves, rows[c], rows[c + 1], t, cursors[c].segments.data());
          }
          e.q = played_quat(source, order, e.v);
          if (e.q.squaredNorm() == 0.0) {
            throw InputError("times", row - begin, "the rotation played at this time is zero");
          }
          return e;
        };
        const auto keep = [&](const End& e) {
          out_times.push_back(e.t);
          out_values.insert(out_values.end(), e.v, e.v + channels);
        };
        for (std::size_t i = begin; i < end; ++i) {
          if (!std::isfinite(times[i])) {
            throw InputError("times", i - begin, "times must be finite");
          }
          if (i > begin && !(times[i] > times[i - 1])) {
            throw InputError("times", i - begin, "times must increase within an owner");
          }
        }
        out_times.reserve(end - begin);
        out_values.reserve((end - begin) * channels);
        double& deviation = out.deviation[j];
        ChannelPiece pieces[kMaxChannels];
        for (std::size_t c = 0; c < channels; ++c) cursors[c].reset(curves, rows[c], rows[c + 1]);
        // Depth-first halving of one interval: its ends on a stack.
        std::vector<End> stack;
        End prev = played(times[begin], begin);
        keep(prev);
        for (std::size_t i = begin; i + 1 < end; ++i) {
          const End next = played(times[i + 1], i + 1);
          if (held != nullptr && held[i]) {
            keep(next);
            prev = next;
            continue;
          }
          // Most intervals pass on their segments' bounds alone, without solving for them.
          for (std::size_t c = 0; c < channels; ++c) {
            pieces[c] = cursors[c].at(curves, times[i], times[i + 1]);
          }
          const double cheap =
              segment_bound(source, pieces, channels, prev.q, next.q, times[i + 1] - times[i]);
          if (cheap <= budget) {
            deviation = std::max(deviation, cheap);
            keep(next);
            prev = next;
            continue;
          }
          End left = prev;
          stack.assign(1, next);
          while (!stack.empty()) {
            const End right = stack.back();
            const double delta = right.t - left.t;
            for (std::size_t c = 0; c < channels; ++c) {
              pieces[c] = channel_piece(curves, rows[c], rows[c + 1], left.t, right.t,
                                        cursors[c].segments.data());
            }
            const double bound =
                interval_bound(source, order, pieces, channels, left.q, right.q, delta);
            const double mid = left.t + delta / 2.0;
            const bool splittable = delta / 2.0 >= min_interval &&
                                    static_cast<float>(mid) > static_cast<float>(left.t) &&
                                    static_cast<float>(mid) < static_cast<float>(right.t);
            if (bound <= budget || !splittable) {
              deviation = std::max(deviation, bound);
              keep(right);
              left = right;
              stack.pop_back();
            } else {
              stack.push_back(played(mid, i));
            }
          }
          prev = next;
        }
      },
      [&](const std::string& argument, std::size_t j) -> std::optional<std::size_t> {
        if (argument == "times") return time_offsets[j];
        return std::nullopt;
      });
  std::size_t total = 0;
  for (const std::vector<double>& t : refined) total += t.size();
  out.times.reserve(total);
  out.values.reserve(total * channels);
  for (std::size_t j = 0; j < owners; ++j) {
    out.times.insert(out.times.end(), refined[j].begin(), refined[j].end());
    out.values.insert(out.values.end(), refined_values[j].begin(), refined_values[j].end());
    out.offsets.push_back(out.times.size());
    std::vector<double>().swap(refined[j]);
    std::vector<double>().swap(refined_values[j]);
  }
  return out;
}

std::vector<double> convert_rotation_owners(const double* values,
                                            const std::vector<std::size_t>& offsets,
                                            Representation from, AxisOrder from_order,
                                            Representation to, AxisOrder to_order, int threads) {
  const std::size_t in = channel_count(from), width = channel_count(to);
  const std::size_t owners = offsets.size() - 1;
  std::vector<double> out(offsets.back() * width);
  owners::for_each_owner_threaded(
      owners, owners::thread_count(threads, owners, offsets.back()),
      [&](std::size_t j) {
        const std::vector<double> part = convert_rotation(
            values + offsets[j] * in, offsets[j + 1] - offsets[j], from, from_order, to, to_order);
        std::copy(part.begin(), part.end(), out.data() + offsets[j] * width);
      },
      [&](const std::string& argument, std::size_t j) -> std::optional<std::size_t> {
        if (argument == "values") return offsets[j];
        return std::nullopt;
      });
  return out;
}

}  // namespace orientkit
