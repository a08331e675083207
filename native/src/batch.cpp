// orientkit — batch entry points: validation and loops over contiguous double arrays.
#include "orientkit/batch.hpp"

#include <Eigen/Core>
#include <vector>

#include "checks.hpp"
#include "orientkit/interpolation.hpp"
#include "orientkit/orthonormalize.hpp"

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
      const double u = (x - key_times[seg]) / (key_times[seg + 1] - key_times[seg]);
      sample(s, seg, u);
    }
  }
}

}  // namespace

void quat_multiply(const double* a, const double* b, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("a", a, 4, i);
    require_finite("b", b, 4, i);
    OutQ(out + 4 * i) = orientkit::quat_multiply<double>(MapQ(a + 4 * i), MapQ(b + 4 * i));
  }
}

void quat_inverse(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Q qi = checked_quat("q", q, i);
    // Dividing by the largest component first keeps |q|^2 from underflowing or overflowing.
    const double scale = qi.cwiseAbs().maxCoeff();
    OutQ(out + 4 * i) = orientkit::quat_inverse<double>(qi / scale) / scale;
  }
}

void quat_normalize(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) OutQ(out + 4 * i) = checked_unit_quat("q", q, i);
}

void quat_rotate(const double* q, const double* v, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const Q u = checked_unit_quat("q", q, i);
    require_finite("v", v, 3, i);
    OutV(out + 3 * i) = orientkit::quat_rotate<double>(u, MapV(v + 3 * i));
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
    orientkit::axis_angle_from_quat<double>(checked_unit_quat("q", q, i), a, th);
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
    OutV(out + 3 * i) = orientkit::expmap_from_quat<double>(checked_unit_quat("q", q, i));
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

void quat_make_continuous(const double* q, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    require_finite("q", q, 4, i);
    OutQ(out + 4 * i) = MapQ(q + 4 * i);
    if (i > 0 && MapQ(out + 4 * (i - 1)).dot(MapQ(out + 4 * i)) < 0.0) {
      OutQ(out + 4 * i) = -MapQ(out + 4 * i);
    }
  }
}

void interpolate(const double* key_times, const double* key_quats, std::size_t n_keys,
                 const double* sample_times, std::size_t n_samples, InterpolationMethod method,
                 double* out) {
  check_key_times(key_times, n_keys);
  check_samples(sample_times, n_samples);
  std::vector<Q> keys(n_keys);
  for (std::size_t k = 0; k < n_keys; ++k) keys[k] = checked_unit_quat("key_quats", key_quats, k);
  // Consecutive keys on the same side: every segment then takes the shortest path and the
  // output has no sign jumps at keys.
  make_continuous(keys.data(), n_keys);
  auto hold = [&](std::size_t s, std::size_t k) { OutQ(out + 4 * s) = keys[k]; };

  switch (method) {
    case InterpolationMethod::slerp: {
      std::vector<SlerpSegment<double>> segs(n_keys > 0 ? n_keys - 1 : 0);
      for (std::size_t k = 0; k + 1 < n_keys; ++k) segs[k] = {keys[k], keys[k + 1], true};
      for_each_sample(
          key_times, n_keys, sample_times, n_samples,
          [&](std::size_t s, std::size_t k, double u) { OutQ(out + 4 * s) = segs[k](u); }, hold);
      break;
    }
    case InterpolationMethod::nlerp:
      for_each_sample(
          key_times, n_keys, sample_times, n_samples,
          [&](std::size_t s, std::size_t k, double u) {
            OutQ(out + 4 * s) =
                orientkit::quat_normalize<double>((1.0 - u) * keys[k] + u * keys[k + 1]);
          },
          hold);
      break;
    case InterpolationMethod::squad: {
      std::vector<Q> a(n_keys), b(n_keys);
      squad_controls<double>(key_times, keys.data(), n_keys, a.data(), b.data());
      for_each_sample(
          key_times, n_keys, sample_times, n_samples,
          [&](std::size_t s, std::size_t k, double u) {
            OutQ(out + 4 * s) = orientkit::quat_normalize<double>(
                squad<double>(keys[k], a[k], b[k + 1], keys[k + 1], u));
          },
          hold);
      break;
    }
  }
  // Samples are independent; make the output sequence itself sign-continuous (unsorted sample
  // times are allowed, so this is a pass over the output, not over segments).
  for (std::size_t s = 1; s < n_samples; ++s) {
    if (MapQ(out + 4 * (s - 1)).dot(MapQ(out + 4 * s)) < 0.0) OutQ(out + 4 * s) *= -1.0;
  }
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
        OutRow(out + width * s, w) =
            (1.0 - u) * Row(key_values + width * k, w) + u * Row(key_values + width * (k + 1), w);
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
        angle_out[s] = angle;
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
