// orientkit — baking and converting rotation channel values (see bake.hpp for the rules).
#include "orientkit/bake.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "checks.hpp"
#include "continuity.hpp"
#include "orientkit/interpolation.hpp"

namespace orientkit {
namespace {

using namespace orientkit::detail;
using Q = Quat<double>;
using V = Vec3<double>;
constexpr double kTwoPi = 2.0 * kPi<double>;

AngleKind kind_of(Representation r) {
  return r == Representation::euler ? AngleKind::euler : AngleKind::fixed;
}

bool is_angles(Representation r) {
  return r == Representation::fixed || r == Representation::euler;
}

/// A unit axis from an axis-angle row's axis of any finite size (zero stays zero).
V unit_axis(const double* p) {
  const V axis(p[0], p[1], p[2]);
  const double scale = axis.cwiseAbs().maxCoeff();
  return scale > 0.0 ? V((axis / scale).normalized()) : V::Zero();
}

double nearest_turn(double a, double ref) { return a + kTwoPi * std::round((ref - a) / kTwoPi); }

/// Of the angle triples equal to `a` (the other branch of the middle angle, and whole turns of
/// every angle), the one nearest `ref`.
V nearest_angles(const V& a, const V& ref, AxisOrder o, const double* tie_ref = nullptr) {
  const bool proper = o.axis[0] == o.axis[2];
  const V dual(a[0] + kPi<double>, proper ? -a[1] : kPi<double> - a[1], a[2] + kPi<double>);
  V cand[2];
  double dist[2];
  int i = 0;
  for (const V& c : {a, dual}) {
    for (int k = 0; k < 3; ++k) cand[i][k] = nearest_turn(c[k], ref[k]);
    dist[i] = (cand[i] - ref).norm();
    ++i;
  }
  // Next to gimbal lock both branches can be (nearly) as close to the reference; rounding
  // alone would then choose. `tie_ref` (where the path is heading) decides instead.
  if (tie_ref != nullptr && std::abs(dist[0] - dist[1]) < 1e-3) {
    const Eigen::Map<const V> t(tie_ref);
    return (cand[0] - t).norm() <= (cand[1] - t).norm() ? cand[0] : cand[1];
  }
  return dist[0] <= dist[1] ? cand[0] : cand[1];
}

/// Body-frame rotation vector of the keyed channel changes between two angle keys:
/// Σ_j Δa_j n_j, n_j the axis of channel j expressed in the body frame at key a0.
V keyed_rotation_vector(const V& a0, const V& a1, AxisOrder o, AngleKind kind) {
  Q factors[3];
  for (int j = 0; j < 3; ++j) factors[j] = quat_about_axis<double>(o.axis[j], a0[j]);
  V w = V::Zero();
  for (int j = 0; j < 3; ++j) {
    // The rotations applied after channel j's (in the body frame) turn its axis.
    Q after = quat_identity<double>();
    if (kind == AngleKind::fixed) {
      // R = A3 A2 A1: channel j's axis in the body frame is (A_{j-1} ... A_1)^T e_j.
      for (int k = j - 1; k >= 0; --k) after = quat_multiply(after, factors[k]);
    } else {
      // R = A1 A2 A3: channel j's axis in the body frame is (A_{j+1} ... A_3)^T e_j.
      for (int k = j + 1; k < 3; ++k) after = quat_multiply(after, factors[k]);
    }
    V e = V::Zero();
    e[o.axis[j]] = 1.0;
    w += (a1[j] - a0[j]) * quat_rotate<double>(quat_conjugate(after), e);
  }
  return w;
}

/// Body-frame rotation vector keyed between two axis–angle keys: exact for a shared axis.
V keyed_rotation_vector(const double* k0, const double* k1, const Q& q0) {
  const V n0 = unit_axis(k0 + 1), n1 = unit_axis(k1 + 1);
  return quat_rotate<double>(quat_conjugate(q0), k1[0] * n1 - k0[0] * n0);
}

/// Evenly spaced segments: durations within this factor of each other.
constexpr double kEvenSpacing = 1.5;

/// Whether segment k, keyed to turn more than half a turn (turn[k] > π, times in frames), is a
/// wrap of the channel values between samples rather than an animator's spin (see bake.hpp):
/// more than half a turn per frame, or evenly spaced neighbours that move and all turn less
/// than half of this segment's keyed turn. A segment between holds or among uneven keys is a
/// spin below half a turn per frame.
bool is_wrap(const double* key_times, const double* turn, std::size_t n_seg, std::size_t k) {
  const double d = key_times[k + 1] - key_times[k];
  if (turn[k] > kPi<double> * d) return true;
  bool even = false, moving = false, small = true;
  for (const std::size_t j : {k - 1, k + 1}) {
    if (j >= n_seg) continue;  // k - 1 wraps around for k = 0
    const double dj = key_times[j + 1] - key_times[j];
    if (!(dj <= kEvenSpacing * d && d <= kEvenSpacing * dj)) continue;
    even = true;
    moving = moving || turn[j] > 0.0;
    small = small && turn[j] < turn[k] / 2.0;
  }
  return even && moving && small;
}

/// The spin of a segment: rotation vector (body frame at q0) of the turn to take, or none.
bool spin_rotation_vector(const Q& q0, const Q& q1, const V& keyed, V& rotvec) {
  if (keyed.norm() <= kPi<double>) return false;
  const Q rel = quat_multiply(quat_conjugate(q0), q1);
  V axis;
  double theta;
  axis_angle_from_quat<double>(rel, axis, theta);
  if (theta < 1e-9) axis = keyed.normalized();
  const double phi = theta + kTwoPi * std::round((axis.dot(keyed) - theta) / kTwoPi);
  rotvec = phi * axis;
  return true;
}

/// Axis–angle rows [angle, x, y, z] that start a sequence at the identity have an arbitrary
/// axis; they take the axis of the first turned row, so that linear interpolation of the
/// channels does not blend two axes as the turn begins.
void leading_identity_axes(double* rows, std::size_t n) {
  std::size_t first = 0;
  while (first < n && rows[4 * first] == 0.0) ++first;
  if (first == 0 || first == n) return;
  for (std::size_t i = 0; i < first; ++i)
    std::copy(rows + 4 * first + 1, rows + 4 * first + 4, rows + 4 * i + 1);
}

/// Timing 'keys': how far the original channel curves have gone from key k0 toward key k1, as
/// the change of every channel toward its next key value weighted by the size of that change:
/// p = Σ sign(Δc) (f_c - k0_c) / Σ |Δc|. It is u when the curves are linear, and follows their
/// easing (and overshoot) otherwise; a segment with no change keeps u.
/// Bound of keyed_progress: a thousand times the key change either way.
constexpr double kMaxProgress = 1e3;

double keyed_progress(const double* k0, const double* k1, const double* curve, std::size_t width,
                      double u) {
  double num = 0.0, den = 0.0;
  for (std::size_t c = 0; c < width; ++c) {
    const double delta = k1[c] - k0[c];
    num += (delta < 0.0 ? -1.0 : 1.0) * (curve[c] - k0[c]) * (delta != 0.0 ? 1.0 : 0.0);
    den += std::abs(delta);
  }
  if (!(den > 0.0)) return u;
  // Curves far outside their keys (or whose differences overflow) are no pace a path can
  // follow: the progress stays within kMaxProgress key changes, inf / inf keeps u.
  const double p = num / den;
  return std::isnan(p) ? u : std::clamp(p, -kMaxProgress, kMaxProgress);
}

/// (end - start) / step, also where end - start overflows (a range across most of the doubles).
double step_count(const BakeOptions& opt) {
  const double span = opt.end - opt.start;
  if (std::isfinite(span)) return span / opt.step;
  return (opt.end / 2.0 - opt.start / 2.0) / opt.step * 2.0;
}

void check_range(const BakeOptions& opt) {
  if (!(opt.step > 0.0) || !std::isfinite(opt.step)) {
    throw InputError("step", 0, "step must be a positive finite number");
  }
  if (!std::isfinite(opt.start) || !std::isfinite(opt.end) || !(opt.end >= opt.start)) {
    throw InputError("end", 0, "the range needs finite start <= end");
  }
  if (!(step_count(opt) < static_cast<double>(kMaxBakeSamples))) {
    throw InputError("step", 0,
                     "(end - start) / step must be below " + std::to_string(kMaxBakeSamples) +
                         " (samples per call)");
  }
}

/// Angle values (fixed/euler angles, the axis-angle angle) beyond kMaxBakeAngle are refused: the
/// bake unwraps angles by whole turns, and a double that large keeps too few digits of the
/// angle within a turn to do it.
void check_angles(const double* values, Representation r, std::size_t k) {
  if (r == Representation::quaternion) return;
  const std::size_t width = channel_count(r), n = r == Representation::axis_angle ? 1 : width;
  for (std::size_t c = 0; c < n; ++c) {
    if (!(std::abs(values[width * k + c]) <= kMaxBakeAngle)) {
      throw InputError("key_values", k,
                       "angle beyond 1e9 rad (too few digits left to unwrap by whole turns)");
    }
  }
}

/// At gimbal lock only one combination of the outer angles is fixed: (a1 + δ, a2, a3 + σδ) is the
/// same orientation for every δ (σ = ±1 by order and branch). Linear curves through a locked
/// sample that keeps arbitrary outer angles swing them by up to 180° within one frame, so a
/// locked sample takes the member of its family nearest the next sample (the last one: the
/// previous sample). The orientation moves by at most 1e-6 rad, below float32 key storage for a
/// locked key.
void continue_through_gimbal_lock(double* rows, std::size_t n, AxisOrder o, AngleKind kind) {
  const bool proper = o.axis[0] == o.axis[2];
  for (std::size_t i = 0; i < n && n > 1; ++i) {
    V a = Eigen::Map<const V>(rows + 3 * i);
    const double off_lock = proper ? std::abs(std::sin(a[1])) : std::abs(std::cos(a[1]));
    // Keys stored as float32 sit up to ~1e-7 rad off the exact lock; so does the move below.
    if (off_lock > 1e-6) continue;
    const Eigen::Map<const V> next(rows + 3 * (i + 1 < n ? i + 1 : i - 1));
    const Q q = quat_from_angles<double>(a, o, kind);
    auto turn = [&](const V& b) {
      return std::abs(quat_multiply(quat_conjugate(q), quat_from_angles<double>(b, o, kind))[0]);
    };
    const double sigma = turn(a + V(0.1, 0.0, 0.1)) > turn(a + V(0.1, 0.0, -0.1)) ? 1.0 : -1.0;
    const double delta = ((next[0] - a[0]) + sigma * (next[2] - a[2])) / 2.0;
    const V moved(a[0] + delta, a[1], a[2] + sigma * delta);
    if (turn(moved) < 1.0 - 1.25e-13) continue;  // |w| = cos(θ/2): accept θ <= 1e-6 rad
    std::copy(moved.data(), moved.data() + 3, rows + 3 * i);
  }
}

}  // namespace

namespace detail {

void write_values(const Q& q, Representation r, AxisOrder o, const double* ref, double* out,
                  const double* tie_ref) {
  switch (r) {
    case Representation::quaternion: {
      Q u = q;
      if (ref != nullptr && u.dot(Eigen::Map<const Q>(ref)) < 0.0) u = -u;
      std::copy(u.data(), u.data() + 4, out);
      return;
    }
    case Representation::axis_angle: {
      V axis;
      double angle;
      axis_angle_from_quat<double>(q, axis, angle);
      if (ref != nullptr) {
        const V ref_axis = unit_axis(ref + 1);
        if (angle == 0.0 && ref_axis.squaredNorm() > 0.0) {
          axis = ref_axis;  // identity: keep the axis where it was
        } else if (axis.dot(ref_axis) < 0.0) {
          axis = -axis;
          angle = -angle;
        }
        angle = nearest_turn(angle, ref[0]);
      }
      out[0] = angle;
      out[1] = axis[0];
      out[2] = axis[1];
      out[3] = axis[2];
      return;
    }
    case Representation::fixed:
    case Representation::euler: {
      V a = angles_from_quat<double>(q, o, kind_of(r));
      if (ref != nullptr) a = nearest_angles(a, Eigen::Map<const V>(ref), o, tie_ref);
      std::copy(a.data(), a.data() + 3, out);
      return;
    }
  }
}

void nearest_equivalent(const double* row, Representation r, AxisOrder o, const double* ref,
                        double* out) {
  const std::size_t width = channel_count(r), angles = r == Representation::axis_angle ? 1 : width;
  for (std::size_t c = 0; c < angles && r != Representation::quaternion; ++c) {
    if (!(std::abs(row[c]) <= kMaxBakeAngle && std::abs(ref[c]) <= kMaxBakeAngle)) {
      // Too few digits to move such angles by whole turns: the row as it is.
      std::copy(row, row + width, out);
      return;
    }
  }
  switch (r) {
    case Representation::quaternion: {
      const double sign = Eigen::Map<const Q>(row).dot(Eigen::Map<const Q>(ref)) < 0.0 ? -1.0 : 1.0;
      for (int c = 0; c < 4; ++c) out[c] = sign * row[c];
      return;
    }
    case Representation::axis_angle: {
      const V axis(row[1], row[2], row[3]);
      const double flip = axis.dot(unit_axis(ref + 1)) < 0.0 ? -1.0 : 1.0;
      out[0] = nearest_turn(flip * row[0], ref[0]);
      for (int c = 1; c < 4; ++c) out[c] = flip * row[c];
      return;
    }
    case Representation::fixed:
    case Representation::euler: {
      const V a = nearest_angles(Eigen::Map<const V>(row), Eigen::Map<const V>(ref), o, row);
      std::copy(a.data(), a.data() + 3, out);
      return;
    }
  }
}

}  // namespace detail

/// Unit quaternion of the i-th value row of a representation.
Quat<double> quat_of_values(const double* v, Representation r, AxisOrder o, const char* argument,
                            std::size_t i) {
  switch (r) {
    case Representation::quaternion:
      return checked_unit_quat(argument, v, i);
    case Representation::axis_angle: {
      require_finite(argument, v, 4, i);
      const double* p = v + 4 * i;
      const V axis(p[1], p[2], p[3]);
      const double scale = axis.cwiseAbs().maxCoeff();
      if (scale == 0.0) return quat_identity<double>();
      return quat_from_axis_angle<double>(axis / scale, p[0]);
    }
    case Representation::fixed:
    case Representation::euler:
      require_finite(argument, v, 3, i);
      return quat_from_angles<double>(Eigen::Map<const V>(v + 3 * i), o, kind_of(r));
  }
  return quat_identity<double>();
}

std::size_t channel_count(Representation r) { return is_angles(r) ? 3 : 4; }

std::vector<double> bake_sample_times(const double* key_times, std::size_t n_keys,
                                      const uint8_t* stepped, const BakeOptions& opt) {
  check_key_times(key_times, n_keys);
  check_range(opt);
  // The step grid over [start, end], the end itself, and every key in the range; none strictly
  // inside a stepped segment.
  std::vector<double> times;
  const auto n_grid = static_cast<std::size_t>(std::floor(step_count(opt) + 1e-9)) + 1;
  times.reserve(n_grid + n_keys + 1);
  for (std::size_t i = 0; i < n_grid; ++i) {
    const double x = static_cast<double>(i);
    double t = opt.start + x * opt.step;
    // The last grid time may round past the end (it then merges into it); i step itself may
    // overflow in a range across most of the doubles, where fma does not.
    if (!(t <= opt.end)) t = std::min(std::fma(x, opt.step, opt.start), opt.end);
    times.push_back(t);
  }
  times.push_back(opt.end);
  // The grid is sorted, and so are the keys in the range: one merge, no sort.
  const double* k_lo = std::lower_bound(key_times, key_times + n_keys, opt.start);
  const double* k_hi = std::upper_bound(k_lo, key_times + n_keys, opt.end);
  const auto grid_end = static_cast<std::ptrdiff_t>(times.size());
  times.insert(times.end(), k_lo, k_hi);
  std::inplace_merge(times.begin(), times.begin() + grid_end, times.end());
  std::vector<double> kept;
  kept.reserve(times.size());
  std::size_t seg = 0;
  for (double t : times) {
    // Equal times merge also where 1e-6 step underflows to 0 (a denormal step).
    if (!kept.empty() && (t - kept.back() < 1e-6 * opt.step || t == kept.back())) {
      // A key time wins over a grid time it nearly coincides with.
      if (std::binary_search(key_times, key_times + n_keys, t)) kept.back() = t;
      continue;
    }
    if (stepped != nullptr && t > key_times[0] && t < key_times[n_keys - 1]) {
      seg = find_segment(key_times, n_keys, t, seg);
      if (stepped[seg] && t > key_times[seg] && t < key_times[seg + 1]) continue;
    }
    kept.push_back(t);
  }
  return kept;
}

BakeResult bake_rotation(const double* key_times, const double* key_values, std::size_t n_keys,
                         const uint8_t* stepped, const BakeOptions& opt,
                         const double* curve_values) {
  check_key_times(key_times, n_keys);
  check_range(opt);
  const Representation rep = opt.representation;
  const std::size_t width = channel_count(rep);
  const AxisOrder o = opt.order;

  // Key orientations, sign-continuous.
  std::vector<Q> keys(n_keys);
  for (std::size_t k = 0; k < n_keys; ++k) {
    keys[k] = quat_of_values(key_values, rep, o, "key_values", k);
    check_angles(key_values, rep, k);
  }
  make_continuous(keys.data(), n_keys);

  const std::size_t n_seg = n_keys - 1;
  std::vector<uint8_t> hold(n_seg, 0);
  if (stepped != nullptr) std::copy(stepped, stepped + n_seg, hold.begin());

  // Per-segment path data.
  std::vector<SlerpSegment<double>> slerps(n_seg);
  std::vector<uint8_t> spins(n_seg, 0);
  std::vector<V> spin_vec(n_seg);
  std::vector<V> keyed(n_seg, V::Zero());
  std::vector<double> turn(n_seg, 0.0);  // keyed turn of each segment; 0 for a stepped one
  const bool spins_possible = opt.keep_spins && rep != Representation::quaternion;
  for (std::size_t k = 0; k < n_seg; ++k) {
    slerps[k] = SlerpSegment<double>(keys[k], keys[k + 1], true);
    if (!spins_possible) continue;
    if (is_angles(rep)) {
      keyed[k] =
          keyed_rotation_vector(Eigen::Map<const V>(key_values + 3 * k),
                                Eigen::Map<const V>(key_values + 3 * (k + 1)), o, kind_of(rep));
    } else {
      keyed[k] = keyed_rotation_vector(key_values + 4 * k, key_values + 4 * (k + 1), keys[k]);
    }
    turn[k] = hold[k] ? 0.0 : keyed[k].norm();
  }
  for (std::size_t k = 0; k < n_seg && spins_possible; ++k) {
    if (turn[k] > kPi<double> && !is_wrap(key_times, turn.data(), n_seg, k)) {
      spins[k] = spin_rotation_vector(keys[k], keys[k + 1], keyed[k], spin_vec[k]);
    }
  }
  std::vector<Q> sa, sb;
  if (opt.method == BakeMethod::squad) {
    sa.resize(n_keys);
    sb.resize(n_keys);
    squad_controls<double>(key_times, keys.data(), n_keys, sa.data(), sb.data());
  }
  // Keys in the comparison schemes' own parameters, each continuous with the previous key.
  std::vector<V> key_angles, key_axes, key_expmaps;
  std::vector<double> key_aa_angles;
  const bool own_angles = is_angles(rep);
  const bool direct_angles = own_angles && opt.method == BakeMethod::euler;
  const AxisOrder xyz{{0, 1, 2}};
  if (opt.method == BakeMethod::euler) {
    key_angles.resize(n_keys);
    for (std::size_t k = 0; k < n_keys; ++k) {
      if (own_angles) {
        key_angles[k] = Eigen::Map<const V>(key_values + 3 * k);
      } else {
        V a = angles_from_quat<double>(keys[k], xyz, AngleKind::fixed);
        key_angles[k] = k == 0 ? a : nearest_angles(a, key_angles[k - 1], xyz);
      }
    }
  } else if (opt.method == BakeMethod::axis_angle) {
    key_axes.resize(n_keys);
    key_aa_angles.resize(n_keys);
    double row[4] = {0.0, 1.0, 0.0, 0.0};
    for (std::size_t k = 0; k < n_keys; ++k) {
      write_values(keys[k], Representation::axis_angle, o, k == 0 ? nullptr : row, row);
      if (rep == Representation::axis_angle) {
        std::copy(key_values + 4 * k, key_values + 4 * k + 4, row);
        if (unit_axis(row + 1).squaredNorm() == 0.0) row[1] = 1.0;  // identity
      }
      key_aa_angles[k] = row[0];
      key_axes[k] = unit_axis(row + 1);
    }
  } else if (opt.method == BakeMethod::expmap) {
    key_expmaps.resize(n_keys);
    for (std::size_t k = 0; k < n_keys; ++k) {
      V v = expmap_from_quat<double>(keys[k]);
      if (k > 0 && v.norm() > 0.0) {
        // Grassia: of the equivalent vectors v (1 + 2πm/|v|), the one nearest the previous key.
        const double len = v.norm();
        const V dir = v / len;
        const double along = dir.dot(key_expmaps[k - 1]);
        v = nearest_turn(len, along) * dir;
      }
      key_expmaps[k] = v;
    }
  }

  auto orientation = [&](std::size_t k, double u) -> Q {
    if (spins[k] && (opt.method == BakeMethod::slerp || opt.method == BakeMethod::squad ||
                     opt.method == BakeMethod::nlerp)) {
      return quat_multiply(keys[k], quat_from_expmap<double>(u * spin_vec[k]));
    }
    switch (opt.method) {
      case BakeMethod::slerp:
        return slerps[k](u);
      case BakeMethod::nlerp:
        return orientkit::quat_normalize<double>((1.0 - u) * keys[k] + u * keys[k + 1]);
      case BakeMethod::squad:
        return orientkit::quat_normalize<double>(
            squad<double>(keys[k], sa[k], sb[k + 1], keys[k + 1], u));
      case BakeMethod::euler: {
        const V a = (1.0 - u) * key_angles[k] + u * key_angles[k + 1];
        return own_angles ? quat_from_angles<double>(a, o, kind_of(rep))
                          : quat_from_angles<double>(a, xyz, AngleKind::fixed);
      }
      case BakeMethod::axis_angle: {
        V axis;
        double angle;
        axis_angle_lerp<double>(key_axes[k], key_aa_angles[k], key_axes[k + 1],
                                key_aa_angles[k + 1], u, axis, angle);
        return quat_from_axis_angle<double>(axis, angle);
      }
      case BakeMethod::expmap:
        return quat_from_expmap<double>((1.0 - u) * key_expmaps[k] + u * key_expmaps[k + 1]);
    }
    return keys[k];
  };

  std::vector<double> kept = bake_sample_times(key_times, n_keys, stepped, opt);
  if (curve_values != nullptr) {
    for (std::size_t si = 0; si < kept.size(); ++si)
      require_finite("curve_values", curve_values, width, si);
  }

  // One output row per sample time, written in place.
  BakeResult res;
  res.values.resize(kept.size() * width);
  res.constant.resize(kept.size());
  std::size_t seg = 0;
  double first_ref[4];
  std::copy(key_values, key_values + width, first_ref);
  if (rep == Representation::quaternion) {
    // The first sample takes the first key's sign as keyed.
    const Q first = Eigen::Map<const Q>(key_values).dot(keys[0]) < 0.0 ? Q(-keys[0]) : keys[0];
    std::copy(first.data(), first.data() + 4, first_ref);
  }
  for (std::size_t si = 0; si < kept.size(); ++si) {
    const double t = kept[si];
    // Segment and parameter; times outside the keys hold the end keys.
    Q q;
    bool constant = false;
    std::size_t key_at = n_keys;  // index of a key exactly at t, if any
    if (t <= key_times[0]) {
      q = keys[0];
      if (t == key_times[0]) key_at = 0;
      constant = n_seg > 0 && t == key_times[0] && hold[0];
    } else if (t >= key_times[n_keys - 1]) {
      q = keys[n_keys - 1];
      if (t == key_times[n_keys - 1]) key_at = n_keys - 1;
    } else {
      seg = find_segment(key_times, n_keys, t, seg);
      if (t == key_times[seg + 1]) ++seg;  // an interior key starts the next segment
      if (t == key_times[seg]) key_at = seg;
      if (hold[seg]) {
        // bake_sample_times keeps no time strictly inside a stepped segment: t is its key.
        constant = true;
        q = keys[seg];
      } else {
        double u = segment_fraction(t, key_times[seg], key_times[seg + 1]);
        if (curve_values != nullptr && key_at != seg) {
          u = keyed_progress(key_values + width * seg, key_values + width * (seg + 1),
                             curve_values + width * si, width, u);
        }
        q = key_at == seg ? keys[seg] : orientation(seg, u);
        constant = false;
      }
    }
    const double* ref = si == 0 ? first_ref : &res.values[width * (si - 1)];
    double spin_ref[4];
    // Which keyed spin segment t is in (or ends), if any.
    std::size_t spin_seg = n_keys;
    if (key_at == n_keys && t > key_times[0] && t < key_times[n_keys - 1] && spins[seg] &&
        !hold[seg]) {
      spin_seg = seg;
    } else if (key_at < n_keys && key_at > 0 && spins[key_at - 1]) {
      spin_seg = key_at - 1;
    }
    if (spin_seg < n_keys && si > 0) {
      // Inside a keyed spin the samples may be half a turn or more apart, so the previous
      // sample alone cannot tell which turn comes next. The reference is the previous sample
      // moved on by what the keyed values, interpolated, do in between: the keyed turns for a
      // single-channel spin, plain continuity in small steps for any other.
      const double t0 = key_times[spin_seg], t1 = key_times[spin_seg + 1];
      const double u = std::min(1.0, segment_fraction(t, t0, t1));
      const double u_prev = std::clamp(segment_fraction(kept[si - 1], t0, t1), 0.0, 1.0);
      for (std::size_t c = 0; c < width; ++c) {
        const double change =
            key_values[width * (spin_seg + 1) + c] - key_values[width * spin_seg + c];
        spin_ref[c] = ref[c] + (u - u_prev) * change;
      }
      ref = spin_ref;
    }
    double* row = &res.values[width * si];
    // Ties between Euler branches go to the keyed values the path is heading for.
    std::size_t heading = key_at < n_keys ? key_at : std::min(seg + 1, n_keys - 1);
    if (t <= key_times[0]) heading = 0;
    write_values(q, rep, o, ref, row, key_values + width * heading);
    if (direct_angles && key_at == n_keys && !constant && t > key_times[0] &&
        t < key_times[n_keys - 1]) {
      // Direct interpolation of the owner's own angles: the interpolated values are the result.
      const double u = segment_fraction(t, key_times[seg], key_times[seg + 1]);
      const V a = (1.0 - u) * key_angles[seg] + u * key_angles[seg + 1];
      std::copy(a.data(), a.data() + 3, row);
    }
    if (key_at < n_keys && rep != Representation::quaternion) {
      // At a key, the keyed values moved to the equivalent row nearest the path (whole turns,
      // the other Euler branch, a flipped axis): the keyed values themselves where they are that
      // row (the first key, a keyed spin's end), never a wrap the curve would jump to and back.
      // Direct interpolation of the owner's angles goes through the keyed values as they are.
      const double* keyed_row = key_values + width * key_at;
      if (direct_angles) {
        std::copy(keyed_row, keyed_row + width, row);
      } else {
        nearest_equivalent(keyed_row, rep, o, ref, row);
      }
    }
    res.constant[si] = constant ? 1 : 0;
  }
  res.times = std::move(kept);
  if (rep == Representation::axis_angle) leading_identity_axes(res.values.data(), res.times.size());
  if (is_angles(rep) && !direct_angles) {
    continue_through_gimbal_lock(res.values.data(), res.times.size(), o, kind_of(rep));
  }
  return res;
}

std::vector<double> convert_rotation(const double* values, std::size_t n, Representation from,
                                     AxisOrder from_order, Representation to, AxisOrder to_order) {
  const std::size_t width = channel_count(to);
  std::vector<double> out(n * width);
  for (std::size_t i = 0; i < n; ++i) {
    const Q q = quat_of_values(values, from, from_order, "values", i);
    write_values(q, to, to_order, i == 0 ? nullptr : &out[(i - 1) * width], &out[i * width]);
  }
  if (to == Representation::axis_angle) leading_identity_axes(out.data(), n);
  return out;
}

}  // namespace orientkit
