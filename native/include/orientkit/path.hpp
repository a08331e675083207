// orientkit — the piecewise path through rotation keys that interpolate() and bake_rotation()
// sample: one segment evaluation per method (slerp, squad, nlerp) and per spin, and one loop that
// samples it (with the trigonometry-free slerp sampler on runs of samples inside a segment).
//
// Quaternions are [w, x, y, z]; the keys are unit and sign-continuous (q_k·q_{k+1} >= 0, see
// make_continuous), at strictly increasing times.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "orientkit/batch.hpp"
#include "orientkit/interpolation.hpp"

namespace orientkit {

/// The path through n unit, sign-continuous keys q_k at strictly increasing times t_k. Segment k
/// (from q_k to q_{k+1}) at parameter u (0 at q_k, 1 at q_{k+1}) is
///   slerp  SlerpSegment(q_k, q_{k+1})(u): the shorter great arc at constant angular speed;
///   squad  normalize(squad(q_k, a_k, b_{k+1}, q_{k+1}, u)), a and b the squad_controls of the
///          keys (C¹ at interior keys for any key spacing);
///   nlerp  lerp_normalized(q_k, q_{k+1}, u);
/// and, whatever the method, a spinning segment (given a rotation vector w_k in the body frame
/// at q_k) is q_k exp(u w_k): a turn by |w_k| at constant angular speed, which ends at q_{k+1}
/// (up to sign) when w_k is one of the rotation vectors from q_k to q_{k+1}. Parameters outside
/// [0, 1] continue the same formulas.
class SegmentPath {
 public:
  /// `spinning` (n - 1 flags, or null) marks the spinning segments, `spin` (n - 1 vectors, or
  /// null when `spinning` is) their rotation vectors.
  SegmentPath(const double* key_times, std::vector<Quat<double>> keys, InterpolationMethod method,
              const std::uint8_t* spinning = nullptr, const Vec3<double>* spin = nullptr)
      : keys_(std::move(keys)), method_(method) {
    const std::size_t n = keys_.size(), n_seg = n > 0 ? n - 1 : 0;
    spinning_.assign(n_seg, 0);
    spin_.assign(n_seg, Vec3<double>::Zero());
    if (spinning != nullptr) {
      for (std::size_t k = 0; k < n_seg; ++k) {
        spinning_[k] = spinning[k];
        if (spinning[k]) spin_[k] = spin[k];
      }
    }
    switch (method_) {
      case InterpolationMethod::slerp:
        arcs_.resize(n_seg);
        samplers_.resize(n_seg);
        sampled_.assign(n_seg, 0);
        one_sign_.assign(n_seg, 0);
        for (std::size_t k = 0; k < n_seg; ++k) {
          arcs_[k] = SlerpSegment<double>(keys_[k], keys_[k + 1], true);
          const double h = key_times[k + 1] - key_times[k];
          // Keys so close (a denormal apart) that 1 / h overflows, or so far apart (near ± the
          // double maximum) that h does, are left to SlerpSegment, as is the linear form.
          if (arcs_[k].linear || spinning_[k] || !std::isfinite(h) || !std::isfinite(1.0 / h)) {
            continue;
          }
          samplers_[k] = SlerpSampler<double>(arcs_[k]);
          sampled_[k] = 1;
          one_sign_[k] = keys_[k].dot(keys_[k + 1]) > 1e-12;
        }
        break;
      case InterpolationMethod::squad: {
        std::vector<Quat<double>> a(n), b(n);
        squad_controls<double>(key_times, keys_.data(), n, a.data(), b.data());
        // The two inner slerps of every segment, along the great circles as given.
        arcs_.resize(n_seg);
        inner_.resize(n_seg);
        for (std::size_t k = 0; k < n_seg; ++k) {
          arcs_[k] = SlerpSegment<double>(keys_[k], keys_[k + 1], false);
          inner_[k] = SlerpSegment<double>(a[k], b[k + 1], false);
        }
        break;
      }
      case InterpolationMethod::nlerp:
        break;
    }
  }

  std::size_t size() const { return keys_.size(); }
  const Quat<double>& key(std::size_t k) const { return keys_[k]; }

  /// Segment k at parameter u (unit; on q_k's side for u in [0, 1]).
  Quat<double> operator()(std::size_t k, double u) const {
    if (spinning_[k]) return quat_multiply(keys_[k], quat_from_expmap<double>(u * spin_[k]));
    switch (method_) {
      case InterpolationMethod::slerp:
        return arcs_[k](u);
      case InterpolationMethod::squad:
        return quat_normalize<double>(squad<double>(arcs_[k], inner_[k], u));
      case InterpolationMethod::nlerp:
        return lerp_normalized<double>(keys_[k], keys_[k + 1], u);
    }
    return keys_[k];
  }

  /// The slerp sampler of segment k where its samples strictly between its key times are
  /// computed by SlerpSampler (within 1e-14 rad of slerp), else null: other methods,
  /// spinning segments, the linear form, key times whose difference or its reciprocal overflows.
  const SlerpSampler<double>* sampler(std::size_t k) const {
    return !sampled_.empty() && sampled_[k] ? &samplers_[k] : nullptr;
  }

  /// Whether every two points of sampled segment k have a positive dot (θ below a quarter turn
  /// by more than 1e-12), so that a run of its samples takes one sign.
  bool one_sign(std::size_t k) const { return one_sign_[k] != 0; }

 private:
  std::vector<Quat<double>> keys_;
  InterpolationMethod method_;
  std::vector<std::uint8_t> spinning_;
  std::vector<Vec3<double>> spin_;
  std::vector<SlerpSegment<double>> arcs_;   // slerp: the segment; squad: slerp(p, q) inside
  std::vector<SlerpSegment<double>> inner_;  // squad: slerp(a, b) inside
  std::vector<SlerpSampler<double>> samplers_;
  std::vector<std::uint8_t> sampled_, one_sign_;
};

/// The path at n sample times x (any order, finite), n × 4 doubles to `out`: q_0 at and before
/// the first key time, q_{n-1} at and after the last, q_k at key time t_k, and strictly inside
/// segment k the segment at u = progress[s] (where `progress` is not null) or at
/// u = segment_fraction(x, t_k, t_{k+1}). Without `progress`, runs of samples inside a sampled
/// segment (SegmentPath::sampler) go through the slerp sampler's lanes (`lanes`, see
/// SlerpLanes): a sample's value never depends on the other samples. `continuous`: each sample
/// takes the sign with a non-negative dot with the previous one; otherwise the path's own sign.
void sample_path(const SegmentPath& path, const double* key_times, const double* x, std::size_t n,
                 const double* progress, bool continuous, batch::SlerpLanes lanes, double* out);

}  // namespace orientkit
