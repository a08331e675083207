// orientkit — baking and converting rotation channel values (see bake.hpp for the rules).
#include "orientkit/bake.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "checks.hpp"
#include "continuity.hpp"
#include "orientkit/interpolation.hpp"
#include "orientkit/path.hpp"

namespace orientkit {
namespace {

using namespace orientkit::detail;
using Q = Quat<double>;
using V = Vec3<double>;
constexpr double kTwoPi = 2.0 * kPi<double>;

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

std::vector<double> bake_sample_times(const double* key_times, std::size_t n_keys,
                                      const uint8_t* stepped, const BakeOptions& opt) {
  check_key_times(key_times, n_keys);
  check_range(opt);
  // The step grid over [start, end], the end itself, and every key in the range; none strictly
  // inside a stepped segment. The grid (with the end) and the keys in the range are both sorted:
  // they are merged as they are made, a grid time before a key time equal to it.
  const auto n_grid = static_cast<std::size_t>(std::floor(step_count(opt) + 1e-9)) + 1;
  const auto grid_time = [&](std::size_t i) {
    if (i == n_grid) return opt.end;
    const double x = static_cast<double>(i);
    const double t = opt.start + x * opt.step;
    // The last grid time may round past the end (it then merges into it); i step itself may
    // overflow in a range across most of the doubles, where fma does not.
    return t <= opt.end ? t : std::min(std::fma(x, opt.step, opt.start), opt.end);
  };
  const double* k_lo = std::lower_bound(key_times, key_times + n_keys, opt.start);
  const double* const k_hi = std::upper_bound(k_lo, key_times + n_keys, opt.end);
  // Only a stepped segment drops times: with none, no time needs its segment found.
  if (stepped != nullptr &&
      std::none_of(stepped, stepped + (n_keys - 1), [](uint8_t s) { return s != 0; })) {
    stepped = nullptr;
  }
  std::vector<double> kept;
  kept.reserve(n_grid + 1 + static_cast<std::size_t>(k_hi - k_lo));
  std::size_t seg = 0, i = 0;
  double next_grid = grid_time(0);
  while (i <= n_grid || k_lo != k_hi) {
    double t;
    if (k_lo != k_hi && (i > n_grid || *k_lo < next_grid)) {
      t = *k_lo++;
    } else {
      t = next_grid;
      if (++i <= n_grid) next_grid = grid_time(i);
    }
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

namespace {

/// The keys of a bake as orientations, and per segment what its path needs.
struct BakeKeys {
  std::vector<Q> q;            // unit, sign-continuous
  std::vector<uint8_t> hold;   // stepped: the segment holds its first key
  std::vector<uint8_t> spins;  // keep_spins: the segment turns by its keyed amount (bake.hpp)
  std::vector<V> spin;         // the rotation vector of a spinning segment (body frame at q_k)
};

/// Prepare: the keys' orientations (InputError for bad rows or angles beyond kMaxBakeAngle),
/// the stepped segments and the spins, each spin the keyed turn of a segment keyed to turn more
/// than half a turn that is no wrap (is_wrap where opt.wraps; a stepped segment counts as a
/// hold).
BakeKeys prepare_keys(const double* key_times, const double* key_values, std::size_t n_keys,
                      const uint8_t* stepped, const BakeOptions& opt) {
  const Representation rep = opt.representation;
  const AxisOrder o = opt.order;
  BakeKeys keys;
  keys.q.resize(n_keys);
  for (std::size_t k = 0; k < n_keys; ++k) {
    keys.q[k] = quat_of_values(key_values, rep, o, "key_values", k);
    check_angles(key_values, rep, k);
  }
  make_continuous(keys.q.data(), n_keys);
  const std::size_t n_seg = n_keys - 1;
  keys.hold.assign(n_seg, 0);
  if (stepped != nullptr) std::copy(stepped, stepped + n_seg, keys.hold.begin());
  keys.spins.assign(n_seg, 0);
  keys.spin.assign(n_seg, V::Zero());
  if (!opt.keep_spins || rep == Representation::quaternion) return keys;
  std::vector<V> keyed(n_seg, V::Zero());
  std::vector<double> turn(n_seg, 0.0);  // keyed turn of each segment; 0 for a stepped one
  for (std::size_t k = 0; k < n_seg; ++k) {
    if (is_angles(rep)) {
      keyed[k] =
          keyed_rotation_vector(Eigen::Map<const V>(key_values + 3 * k),
                                Eigen::Map<const V>(key_values + 3 * (k + 1)), o, kind_of(rep));
    } else {
      keyed[k] = keyed_rotation_vector(key_values + 4 * k, key_values + 4 * (k + 1), keys.q[k]);
    }
    turn[k] = keys.hold[k] ? 0.0 : keyed[k].norm();
  }
  for (std::size_t k = 0; k < n_seg; ++k) {
    if (turn[k] > kPi<double> && !(opt.wraps && is_wrap(key_times, turn.data(), n_seg, k))) {
      keys.spins[k] = spin_rotation_vector(keys.q[k], keys.q[k + 1], keyed[k], keys.spin[k]);
    }
  }
  return keys;
}

/// The path methods of the bake (slerp, squad, nlerp) as SegmentPath's methods.
bool path_method(BakeMethod m, InterpolationMethod& out) {
  switch (m) {
    case BakeMethod::slerp:
      out = InterpolationMethod::slerp;
      return true;
    case BakeMethod::squad:
      out = InterpolationMethod::squad;
      return true;
    case BakeMethod::nlerp:
      out = InterpolationMethod::nlerp;
      return true;
    case BakeMethod::euler:
    case BakeMethod::axis_angle:
    case BakeMethod::expmap:
      break;
  }
  return false;
}

/// The textbook's comparison schemes (methods euler, axis_angle, expmap): the keys in the
/// scheme's own parameters, each key continuous with the previous one, interpolated linearly
/// (axis–angle: by Fig. 2.22). Method euler interpolates the owner's own angles where the
/// representation has angles (`direct`), else fixed xyz angles.
class ComparisonPath {
 public:
  ComparisonPath(const std::vector<Q>& keys, const double* key_values, const BakeOptions& opt)
      : method_(opt.method), rep_(opt.representation), order_(opt.order) {
    const std::size_t n_keys = keys.size();
    switch (method_) {
      case BakeMethod::euler:
        angles_.resize(n_keys);
        for (std::size_t k = 0; k < n_keys; ++k) {
          if (is_angles(rep_)) {
            angles_[k] = Eigen::Map<const V>(key_values + 3 * k);
          } else {
            const V a = angles_from_quat<double>(keys[k], kXyz, AngleKind::fixed);
            angles_[k] = k == 0 ? a : nearest_angles(a, angles_[k - 1], kXyz);
          }
        }
        break;
      case BakeMethod::axis_angle: {
        axes_.resize(n_keys);
        aa_angles_.resize(n_keys);
        double row[4] = {0.0, 1.0, 0.0, 0.0};
        for (std::size_t k = 0; k < n_keys; ++k) {
          write_values(keys[k], Representation::axis_angle, order_, k == 0 ? nullptr : row, row);
          if (rep_ == Representation::axis_angle) {
            std::copy(key_values + 4 * k, key_values + 4 * k + 4, row);
            if (unit_axis(row + 1).squaredNorm() == 0.0) row[1] = 1.0;  // identity
          }
          aa_angles_[k] = row[0];
          axes_[k] = unit_axis(row + 1);
        }
        break;
      }
      case BakeMethod::expmap:
        expmaps_.resize(n_keys);
        for (std::size_t k = 0; k < n_keys; ++k) {
          V v = expmap_from_quat<double>(keys[k]);
          if (k > 0 && v.norm() > 0.0) {
            // Grassia: of the equivalent vectors v (1 + 2πm/|v|), the one nearest the previous
            // key.
            const double len = v.norm();
            const V dir = v / len;
            v = nearest_turn(len, dir.dot(expmaps_[k - 1])) * dir;
          }
          expmaps_[k] = v;
        }
        break;
      case BakeMethod::slerp:
      case BakeMethod::squad:
      case BakeMethod::nlerp:
        break;
    }
  }

  /// Method euler on the owner's own angles: the interpolated angles are the baked values.
  bool direct() const { return method_ == BakeMethod::euler && is_angles(rep_); }

  /// The interpolated angles of segment k at u (method euler).
  V angles(std::size_t k, double u) const { return (1.0 - u) * angles_[k] + u * angles_[k + 1]; }

  /// Segment k at parameter u.
  Q operator()(std::size_t k, double u) const {
    switch (method_) {
      case BakeMethod::euler:
        return direct() ? quat_from_angles<double>(angles(k, u), order_, kind_of(rep_))
                        : quat_from_angles<double>(angles(k, u), kXyz, AngleKind::fixed);
      case BakeMethod::axis_angle: {
        V axis;
        double angle;
        axis_angle_lerp<double>(axes_[k], aa_angles_[k], axes_[k + 1], aa_angles_[k + 1], u, axis,
                                angle);
        return quat_from_axis_angle<double>(axis, angle);
      }
      case BakeMethod::expmap:
        return quat_from_expmap<double>((1.0 - u) * expmaps_[k] + u * expmaps_[k + 1]);
      case BakeMethod::slerp:
      case BakeMethod::squad:
      case BakeMethod::nlerp:
        break;
    }
    return quat_identity<double>();
  }

 private:
  static constexpr AxisOrder kXyz{{0, 1, 2}};
  BakeMethod method_;
  Representation rep_;
  AxisOrder order_;
  std::vector<V> angles_, axes_, expmaps_;
  std::vector<double> aa_angles_;
};

/// Where a sample time falls: `seg` the segment holding it (an interior key starts the next
/// segment; before the first key 0, after the last key the last segment found before it) and
/// `key` the key exactly at it (n_keys: none).
struct Place {
  std::size_t seg = 0, key = 0;
};

/// Places of the samples [begin, end) into `places`; `seg` carries the segment found last from
/// one block to the next (0 before the first).
void locate(const double* key_times, std::size_t n_keys, const double* times, std::size_t begin,
            std::size_t end, std::size_t& seg, Place* places) {
  for (std::size_t si = begin; si < end; ++si) {
    const double t = times[si];
    std::size_t key = n_keys;
    if (t <= key_times[0]) {
      if (t == key_times[0]) key = 0;
    } else if (t >= key_times[n_keys - 1]) {
      if (t == key_times[n_keys - 1]) key = n_keys - 1;
    } else {
      seg = find_segment(key_times, n_keys, t, seg);
      if (t == key_times[seg + 1]) ++seg;
      if (t == key_times[seg]) key = seg;
    }
    places[si - begin] = {seg, key};
  }
}

/// Whether sample `p` at t lies strictly inside its segment (not at or outside the keys).
bool inside(const Place& p, double t, const double* key_times, std::size_t n_keys) {
  return p.key == n_keys && t > key_times[0] && t < key_times[n_keys - 1];
}

/// Samples are sampled and written in blocks of this many (the orientations of a block are
/// 16 KiB: no allocation that grows with the samples besides the result).
constexpr std::size_t kBlock = 512;

/// Sample: the orientations at the sample times [begin, end) (places from locate) to q, 4
/// doubles each, on the path's own sign: the keys at and outside the key times, in between the
/// segment path (`path`: sample_path, with the slerp sampler on runs inside a segment) or else
/// the comparison scheme. With curve values a segment's parameter is its keyed progress instead
/// of the fraction of its time.
void sample_orientations(const double* key_times, const double* key_values, const BakeKeys& keys,
                         const BakeOptions& opt, const double* times, std::size_t begin,
                         std::size_t end, const Place* places, const SegmentPath* path,
                         const ComparisonPath& scheme, const double* curve_values, double* q) {
  const std::size_t n_keys = keys.q.size(), n = end - begin;
  const std::size_t width = channel_count(opt.representation);
  double progress[kBlock];
  for (std::size_t i = 0; i < n && curve_values != nullptr; ++i) {
    const std::size_t k = places[i].seg, si = begin + i;
    progress[i] = 0.0;
    if (!inside(places[i], times[si], key_times, n_keys)) continue;
    progress[i] = keyed_progress(key_values + width * k, key_values + width * (k + 1),
                                 curve_values + width * si, width,
                                 segment_fraction(times[si], key_times[k], key_times[k + 1]));
  }
  if (path != nullptr) {
    sample_path(*path, key_times, times + begin, n, curve_values != nullptr ? progress : nullptr,
                false, batch::default_slerp_lanes(), q);
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Place& p = places[i];
    const double t = times[begin + i];
    Q r;
    if (t <= key_times[0]) {
      r = keys.q[0];
    } else if (t >= key_times[n_keys - 1]) {
      r = keys.q[n_keys - 1];
    } else if (p.key < n_keys) {
      r = keys.q[p.key];
    } else {
      r = scheme(p.seg, curve_values == nullptr
                            ? segment_fraction(t, key_times[p.seg], key_times[p.seg + 1])
                            : progress[i]);
    }
    std::copy(r.data(), r.data() + 4, q + 4 * i);
  }
}

/// q, or -q (the same rotation) where its first non-zero coefficient is negative, for the
/// representations whose values do not keep a quaternion's sign: their values then do not
/// depend on which sign the keys' chain of signs gave the sample (angles from q and -q differ
/// in rounding), so a bake of the keys from any key on writes the same bits from there.
Q canonical_sign(const Q& q, Representation rep) {
  if (rep == Representation::quaternion) return q;
  for (int c = 0; c < 4; ++c) {
    if (q[c] != 0.0) return q[c] < 0.0 ? Q(-q) : q;
  }
  return q;
}

/// The rows of a bake's samples: times (n), values (n × channel_count), constant (n).
struct SampleRows {
  const double* times;
  double* values;
  uint8_t* constant;
  std::size_t n;
};

/// Post-pass: the channel values of the samples [begin, end) of res (the rows before `begin`
/// written): each row the equivalent of its orientation q (write_values) nearest the previous
/// row, through keyed spins with the keyed values' pace as the reference; at key times the keyed
/// values as their equivalent nearest the path (nearest_equivalent); method euler on the owner's
/// own angles: the interpolated angles as they are.
void write_samples(const double* key_times, const double* key_values, const BakeKeys& keys,
                   const BakeOptions& opt, std::size_t begin, std::size_t end, const Place* places,
                   const ComparisonPath& scheme, const double* q, const SampleRows& res) {
  const Representation rep = opt.representation;
  const AxisOrder o = opt.order;
  const std::size_t width = channel_count(rep), n_keys = keys.q.size(), n_seg = n_keys - 1;
  const bool direct = scheme.direct();
  const double* times = res.times;
  double first_ref[4];
  std::copy(key_values, key_values + width, first_ref);
  if (rep == Representation::quaternion) {
    // The first sample takes the first key's sign as keyed.
    const Q first =
        Eigen::Map<const Q>(key_values).dot(keys.q[0]) < 0.0 ? Q(-keys.q[0]) : keys.q[0];
    std::copy(first.data(), first.data() + 4, first_ref);
  }
  // Whether the sample starts a stepped segment.
  const auto starts_hold = [&](double t, std::size_t seg) {
    if (t <= key_times[0]) return n_seg > 0 && t == key_times[0] && keys.hold[0];
    // bake_sample_times keeps no time strictly inside a stepped segment: t is its key.
    return t < key_times[n_keys - 1] && keys.hold[seg] != 0;
  };
  if (rep == Representation::quaternion) {
    // A quaternion row is its sample's q or -q, the sign nearest the previous row (write_values'
    // rule): no spin reference and no keyed row put back at a key (angle and axis-angle rows
    // only). The previous row is carried from one sample to the next, not loaded back.
    Q last = Eigen::Map<const Q>(begin == 0 ? first_ref : &res.values[4 * (begin - 1)]);
    for (std::size_t si = begin; si < end; ++si) {
      const Eigen::Map<const Q> sample(q + 4 * (si - begin));
      last = sample.dot(last) < 0.0 ? Q(-sample) : Q(sample);
      Eigen::Map<Q>(&res.values[4 * si]) = last;
      res.constant[si] = starts_hold(times[si], places[si - begin].seg) ? 1 : 0;
    }
    return;
  }
  for (std::size_t si = begin; si < end; ++si) {
    const double t = times[si];
    const Place& place = places[si - begin];
    const std::size_t seg = place.seg, key_at = place.key;
    const bool in_segment = inside(place, t, key_times, n_keys);
    const bool constant = starts_hold(t, seg);
    const double* ref = si == 0 ? first_ref : &res.values[width * (si - 1)];
    double spin_ref[4];
    // Which keyed spin segment t is in (or ends), if any.
    std::size_t spin_seg = n_keys;
    if (in_segment && keys.spins[seg] && !keys.hold[seg]) {
      spin_seg = seg;
    } else if (key_at < n_keys && key_at > 0 && keys.spins[key_at - 1]) {
      spin_seg = key_at - 1;
    }
    if (spin_seg < n_keys && si > 0) {
      // Inside a keyed spin the samples may be half a turn or more apart, so the previous
      // sample alone cannot tell which turn comes next. The reference is the previous sample
      // moved on by what the keyed values, interpolated, do in between: the keyed turns for a
      // single-channel spin, plain continuity in small steps for any other.
      const double t0 = key_times[spin_seg], t1 = key_times[spin_seg + 1];
      const double u = std::min(1.0, segment_fraction(t, t0, t1));
      const double u_prev = std::clamp(segment_fraction(times[si - 1], t0, t1), 0.0, 1.0);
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
    write_values(canonical_sign(Eigen::Map<const Q>(q + 4 * (si - begin)), rep), rep, o, ref, row,
                 key_values + width * heading);
    if (direct && in_segment && !constant) {
      // Direct interpolation of the owner's own angles: the interpolated values are the result.
      const V a = scheme.angles(seg, segment_fraction(t, key_times[seg], key_times[seg + 1]));
      std::copy(a.data(), a.data() + 3, row);
    }
    if (key_at < n_keys && rep != Representation::quaternion) {
      // At a key, the keyed values moved to the equivalent row nearest the path (whole turns,
      // the other Euler branch, a flipped axis): the keyed values themselves where they are that
      // row (the first key, a keyed spin's end), never a wrap the curve would jump to and back.
      // Direct interpolation of the owner's angles goes through the keyed values as they are.
      const double* keyed_row = key_values + width * key_at;
      if (direct) {
        std::copy(keyed_row, keyed_row + width, row);
      } else {
        nearest_equivalent(keyed_row, rep, o, ref, row);
      }
    }
    res.constant[si] = constant ? 1 : 0;
  }
}

/// Post-pass over the whole result: angle rows continued through gimbal lock, axis–angle rows
/// at the identity given the first turned axis.
void finish_rows(const BakeOptions& opt, bool direct, const SampleRows& res) {
  const Representation rep = opt.representation;
  if (rep == Representation::axis_angle) leading_identity_axes(res.values, res.n);
  if (is_angles(rep) && !direct) {
    continue_through_gimbal_lock(res.values, res.n, opt.order, kind_of(rep));
  }
}

}  // namespace

void bake_rotation_into(const double* key_times, const double* key_values, std::size_t n_keys,
                        const uint8_t* stepped, const BakeOptions& opt, const double* curve_values,
                        const double* times, std::size_t n_times, double* values,
                        uint8_t* constant) {
  // Prepare: keys, spins, the path between the keys.
  const BakeKeys keys = prepare_keys(key_times, key_values, n_keys, stepped, opt);
  if (curve_values != nullptr) {
    const std::size_t width = channel_count(opt.representation);
    for (std::size_t si = 0; si < n_times; ++si)
      require_finite("curve_values", curve_values, width, si);
  }
  const ComparisonPath scheme(keys.q, key_values, opt);
  InterpolationMethod method{};
  std::optional<SegmentPath> path;
  if (path_method(opt.method, method)) {
    path.emplace(key_times, keys.q, method, keys.spins.data(), keys.spin.data());
  }
  // Sample, then the rows of the samples (post-pass), a block at a time; then the passes over
  // the whole result.
  const SampleRows res{times, values, constant, n_times};
  Place places[kBlock];
  double q[4 * kBlock];
  std::size_t seg = 0;
  for (std::size_t begin = 0; begin < n_times; begin += kBlock) {
    const std::size_t end = std::min(begin + kBlock, n_times);
    locate(key_times, n_keys, times, begin, end, seg, places);
    sample_orientations(key_times, key_values, keys, opt, times, begin, end, places,
                        path ? &*path : nullptr, scheme, curve_values, q);
    write_samples(key_times, key_values, keys, opt, begin, end, places, scheme, q, res);
  }
  finish_rows(opt, scheme.direct(), res);
}

BakeResult bake_rotation(const double* key_times, const double* key_values, std::size_t n_keys,
                         const uint8_t* stepped, const BakeOptions& opt,
                         const double* curve_values) {
  BakeResult res;
  res.times = bake_sample_times(key_times, n_keys, stepped, opt);
  const std::size_t n = res.times.size();
  res.values.resize(n * channel_count(opt.representation));
  res.constant.resize(n);
  bake_rotation_into(key_times, key_values, n_keys, stepped, opt, curve_values, res.times.data(), n,
                     res.values.data(), res.constant.data());
  return res;
}

}  // namespace orientkit
