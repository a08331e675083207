// Batch entry points (double arrays, native/src/batch.cpp): agreement with the templates,
// layouts, validation (InputError with the argument name and the first bad index), and
// piecewise interpolation (held ends, key-time checks).
#include "orientkit/batch.hpp"

#include <functional>
#include <type_traits>

#include "orientkit/interpolation.hpp"
#include "orientkit/orthonormalize.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::near;
using oktest::same_rotation;
using oktest::throws_input_error;
using oktest::ulps;

using Q = Quat<double>;
using V = Vec3<double>;
using oktest::RowMat;

// InputError is a std::invalid_argument (the binding turns it into ValueError).
static_assert(std::is_base_of_v<std::invalid_argument, InputError>);

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

/// n non-unit quaternions from the fixtures (scaled by 0.5 .. 3), flattened.
std::vector<double> quat_array(std::size_t n, std::size_t offset = 0) {
  const auto fx = oktest::rotation_fixtures();
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector4d q =
        (0.5 + 0.25 * static_cast<double>(i % 11)) * fx[(i + offset) % fx.size()].q;
    out.insert(out.end(), q.data(), q.data() + 4);
  }
  return out;
}

std::vector<double> vec_array(std::size_t n) {
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i);
    out.insert(out.end(), {0.3 + s, -1.1 + 0.5 * s, 0.7 - 0.2 * s});
  }
  return out;
}

Q quat_at(const std::vector<double>& a, std::size_t i) { return Eigen::Map<const Q>(&a[4 * i]); }
V vec_at(const std::vector<double>& a, std::size_t i) { return Eigen::Map<const V>(&a[3 * i]); }

const std::size_t kN = 40;

// ---------------------------------------------------------------------------------------------
// Agreement with the header templates, element by element.

TEST(Batch, AlgebraMatchesTemplates) {
  const std::vector<double> a = quat_array(kN), b = quat_array(kN, 7), v = vec_array(kN);
  std::vector<double> out4(4 * kN), out3(3 * kN);
  batch::quat_multiply(a.data(), b.data(), out4.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_TRUE(near(quat_at(out4, i), quat_multiply(quat_at(a, i), quat_at(b, i)), 1e-15));
  }
  batch::quat_inverse(a.data(), out4.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_TRUE(near(quat_at(out4, i), quat_inverse(quat_at(a, i)), 1e-14));
  }
  batch::quat_normalize(a.data(), out4.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_TRUE(near(quat_at(out4, i), quat_normalize(quat_at(a, i)), 1e-15));
  }
  batch::quat_rotate(a.data(), v.data(), out3.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_TRUE(near(vec_at(out3, i), quat_rotate(quat_at(a, i), vec_at(v, i)),
                     1e-14 * (1 + vec_at(v, i).norm())));
  }
}

// Matrices are 9 doubles in row-major order.
TEST(Batch, MatricesAreRowMajor) {
  const double c = std::sqrt(0.5);
  const double qz[4] = {c, 0, 0, c};  // 90° about z: x -> y
  double m[9];
  batch::matrix_from_quat(qz, m, 1);
  const double expect[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(m[k], expect[k], 1e-15) << k;
  double q[4];
  batch::quat_from_matrix(expect, q, 1);
  EXPECT_TRUE(near(Eigen::Map<const Q>(q), Q(c, 0, 0, c), 1e-15));
  // Round trip over fixtures, against the templates.
  const std::vector<double> qs = quat_array(kN);
  std::vector<double> ms(9 * kN), back(4 * kN);
  batch::matrix_from_quat(qs.data(), ms.data(), kN);
  batch::quat_from_matrix(ms.data(), back.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    const Mat3<double> mt = matrix_from_quat(quat_at(qs, i));
    EXPECT_TRUE(near(Eigen::Map<const RowMat>(&ms[9 * i]), mt, 1e-15));
    EXPECT_GE(back[4 * i], 0.0);
    EXPECT_TRUE(same_rotation(quat_at(back, i), quat_normalize(quat_at(qs, i)), 1e-14));
  }
}

TEST(Batch, ConversionsMatchTemplates) {
  const std::vector<double> qs = quat_array(kN);
  const AxisOrder zxz = *parse_axis_order("zxz"), yxz = *parse_axis_order("yxz");
  std::vector<double> angles(3 * kN), back(4 * kN), axis(3 * kN), angle(kN), ev(3 * kN);
  for (AxisOrder o : {zxz, yxz}) {
    for (AngleKind kind : {AngleKind::fixed, AngleKind::euler}) {
      batch::angles_from_quat(qs.data(), o, kind, angles.data(), kN);
      batch::quat_from_angles(angles.data(), o, kind, back.data(), kN);
      for (std::size_t i = 0; i < kN; ++i) {
        EXPECT_TRUE(near(vec_at(angles, i), angles_from_quat(quat_at(qs, i), o, kind), 1e-14));
        EXPECT_TRUE(same_rotation(quat_at(back, i), quat_normalize(quat_at(qs, i)), 1e-14));
      }
    }
  }
  batch::axis_angle_from_quat(qs.data(), axis.data(), angle.data(), kN);
  batch::quat_from_axis_angle(axis.data(), angle.data(), back.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    V a;
    double th;
    axis_angle_from_quat(quat_at(qs, i), a, th);
    EXPECT_TRUE(near(vec_at(axis, i), a, 1e-14));
    EXPECT_NEAR(angle[i], th, 1e-14);
    EXPECT_TRUE(same_rotation(quat_at(back, i), quat_normalize(quat_at(qs, i)), 1e-14));
  }
  batch::expmap_from_quat(qs.data(), ev.data(), kN);
  batch::quat_from_expmap(ev.data(), back.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_TRUE(near(vec_at(ev, i), expmap_from_quat(quat_at(qs, i)), 1e-14));
    EXPECT_LE(vec_at(ev, i).norm(), kPi<double> * (1 + 1e-15));
    EXPECT_TRUE(same_rotation(quat_at(back, i), quat_normalize(quat_at(qs, i)), 1e-14));
  }
  // A non-unit axis is normalized; the identity gives axis (1, 0, 0).
  const double ax[3] = {0, 0, 4}, an[1] = {kPi<double> / 2};
  double q[4];
  batch::quat_from_axis_angle(ax, an, q, 1);
  EXPECT_TRUE(near(Eigen::Map<const Q>(q), Q(std::sqrt(0.5), 0, 0, std::sqrt(0.5)), 1e-15));
  const double id[4] = {-3, 0, 0, 0};
  double a3[3], a1[1];
  batch::axis_angle_from_quat(id, a3, a1, 1);
  EXPECT_EQ(V(a3[0], a3[1], a3[2]), V(1, 0, 0));
  EXPECT_EQ(a1[0], 0.0);
}

TEST(Batch, SlerpNlerpContinuousMatchTemplates) {
  const std::vector<double> q0 = quat_array(kN), q1 = quat_array(kN, 3);
  std::vector<double> t(kN), out(4 * kN);
  for (std::size_t i = 0; i < kN; ++i) t[i] = static_cast<double>(i) / (kN - 1);
  for (bool shortest : {true, false}) {
    batch::slerp(q0.data(), q1.data(), t.data(), shortest, out.data(), kN);
    for (std::size_t i = 0; i < kN; ++i) {
      EXPECT_TRUE(
          near(quat_at(out, i), slerp(quat_at(q0, i), quat_at(q1, i), t[i], shortest), 1e-14));
    }
  }
  batch::nlerp(q0.data(), q1.data(), t.data(), out.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_TRUE(near(quat_at(out, i), nlerp(quat_at(q0, i), quat_at(q1, i), t[i]), 1e-14));
  }
  std::vector<double> flipped = q0;
  for (std::size_t i = 1; i < kN; i += 2) {
    for (int k = 0; k < 4; ++k) flipped[4 * i + static_cast<std::size_t>(k)] *= -1;
  }
  batch::quat_make_continuous(flipped.data(), out.data(), kN);
  std::vector<Q> expect(kN);
  for (std::size_t i = 0; i < kN; ++i) expect[i] = quat_at(flipped, i);
  make_continuous(expect.data(), kN);
  for (std::size_t i = 0; i < kN; ++i) {
    EXPECT_TRUE(near(quat_at(out, i), expect[i], 0.0));
    if (i > 0) {
      EXPECT_GE(quat_at(out, i - 1).dot(quat_at(out, i)), 0.0);
    }
  }
}

// Extreme but valid magnitudes never give NaN: the batch layer scales by the largest component.
TEST(Batch, ExtremeMagnitudesStayFinite) {
  const Q u = Q(1, -2, 3, 0.5).normalized();
  for (double scale : {1e-310, 1e-200, 1e-30, 1e30, 1e200, 1e300}) {
    SCOPED_TRACE(scale);
    const Q q = scale * u;
    double out[4], inv[4], m[9], v[3];
    batch::quat_normalize(q.data(), out, 1);
    EXPECT_TRUE(near(Eigen::Map<const Q>(out), u, 1e-15));
    // 1e-310 has no finite inverse (1/1e-310 overflows): refused, not inf.
    if (scale >= 1e-300) {
      batch::quat_inverse(q.data(), inv, 1);
      EXPECT_TRUE(near(Eigen::Map<const Q>(inv) * scale, quat_conjugate(u), 1e-15));
    } else {
      EXPECT_THROW(batch::quat_inverse(q.data(), inv, 1), InputError);
    }
    batch::matrix_from_quat(q.data(), m, 1);
    EXPECT_TRUE(near(Eigen::Map<const RowMat>(m), matrix_from_quat(u), 1e-15));
    const double x[3] = {1, 0, 0};
    batch::quat_rotate(q.data(), x, v, 1);
    EXPECT_TRUE(near(V(v[0], v[1], v[2]), quat_rotate(u, V(1, 0, 0)), 1e-15));
  }
}

// Values near and beyond the ends of the double range: the correct value where it is
// representable, InputError where it is not.
TEST(Batch, ExtremeMagnitudesGiveTheValueOrInputError) {
  const double kMax = std::numeric_limits<double>::max();
  double out[4];
  // [1,1,1,1]^2 = [-2, 2, 2, 2]; a product beyond the range is refused.
  const Q ones(1, 1, 1, 1);
  const Q a = 1e200 * ones, b = 1e100 * ones;
  batch::quat_multiply(a.data(), b.data(), out, 1);
  EXPECT_TRUE(near(Eigen::Map<const Q>(out) / 1e300, Q(-2, 2, 2, 2), 1e-15));
  const Q c = 1e300 * ones;
  EXPECT_THROW(batch::quat_multiply(c.data(), c.data(), out, 1), InputError);
  // The inverse of 1e-308 is 1e308; that of a denormal is out of range.
  const Q small(1e-308, 0, 0, 0), denormal(5e-324, 0, 0, 0);
  batch::quat_inverse(small.data(), out, 1);
  EXPECT_NEAR(out[0], 1e308, 1e293);
  EXPECT_THROW(batch::quat_inverse(denormal.data(), out, 1), InputError);
  // A half turn about z of (1e308, 0, 0); a 45° turn of (max, max, 0) would leave the range.
  const Q half_z(0, 0, 0, 1);
  const double v[3] = {1e308, 0, 0};
  batch::quat_rotate(half_z.data(), v, out, 1);
  EXPECT_TRUE(near(V(out[0], out[1], out[2]), V(-1e308, 0, 0), 1e293));
  const Q eighth_z = quat_from_axis_angle<double>(V::UnitZ(), kPi<double> / 4);
  const double w[3] = {kMax, kMax, 0};
  EXPECT_THROW(batch::quat_rotate(eighth_z.data(), w, out, 1), InputError);
  // A scaled rotation gives the rotation's quaternion at any scale.
  const Q u = Q(0.5, -0.1, 0.7, 0.2).normalized();
  const RowMat r = matrix_from_quat(u);
  for (double scale : {1e160, 1e300, kMax / 3}) {
    const RowMat m = scale * r;
    batch::quat_from_matrix(m.data(), out, 1);
    EXPECT_TRUE(same_rotation(Q(Eigen::Map<const Q>(out)), u, 1e-15)) << scale;
  }
  // |v| beyond the double maximum: a rotation about v (one ulp of |v| is 2^971 rad here, so
  // the angle itself is as arbitrary as any angle of that size).
  batch::quat_from_expmap(w, out, 1);
  EXPECT_NEAR(Eigen::Map<const Q>(out).norm(), 1.0, 1e-15);
  EXPECT_EQ(out[1], out[2]);
  EXPECT_EQ(out[3], 0.0);
  // A vector part a denormal in size keeps its direction, as a unit axis.
  const Q tiny_v(kPi<double> / 2, -1.6304166312761136e-322, 1e-320, 0);
  double axis[3], angle;
  batch::axis_angle_from_quat(tiny_v.data(), axis, &angle, 1);
  const V dir =
      V(std::ldexp(-1.6304166312761136e-322, 1070), std::ldexp(1e-320, 1070), 0).normalized();
  EXPECT_TRUE(near(V(axis[0], axis[1], axis[2]), dir, 1e-15));
  EXPECT_NEAR(angle, 2e-320 / (kPi<double> / 2), 1e-322);
  // The sign test of tiny and huge neighbours.
  const double seq[8] = {1e-200, 0, 0, 0, -1e-200, 0, 0, 0};
  double cont[8];
  batch::quat_make_continuous(seq, cont, 2);
  EXPECT_GT(cont[4], 0.0);
  const double big[8] = {1e300, 1e300, 0, 0, 1e300, -2e300, 0, 0};  // the plain dot is NaN
  batch::quat_make_continuous(big, cont, 2);
  EXPECT_EQ(cont[5], 2e300);
}

// Slerp and nlerp far outside [0, 1], and slerp between nearly antipodal keys the long
// way round.
TEST(Batch, SlerpNlerpExtremeParameters) {
  const Q id(1, 0, 0, 0), x(0, 1, 0, 0);
  double out[4];
  const double huge = 1e300, beyond = 9007199254740996.0;
  batch::nlerp(id.data(), x.data(), &huge, out, 1);  // (1 - t, t) / |.| -> (-1, 1) / √2
  EXPECT_TRUE(near(Eigen::Map<const Q>(out), Q(-1, 1, 0, 0) / std::sqrt(2.0), 1e-15));
  batch::slerp(id.data(), id.data(), &beyond, true, out, 1);
  EXPECT_TRUE(near(Eigen::Map<const Q>(out), id, 0.0));
  batch::nlerp(id.data(), id.data(), &beyond, out, 1);
  EXPECT_TRUE(near(Eigen::Map<const Q>(out), id, 0.0));
  const Q q0 = Q(-0.5, -0.5, -0.5, -0.5 * (1 - 4e-13)).normalized(), q1(0.5, 0.5, 0.5, 0.5);
  const double theta = 2 * std::atan2((q1 - q0).norm(), (q1 + q0).norm());
  for (double t : {0.0625, 0.5, 0.9}) {
    batch::slerp(q0.data(), q1.data(), &t, false, out, 1);
    const Q r = Eigen::Map<const Q>(out);
    EXPECT_NEAR(r.norm(), 1.0, 1e-15);
    // On the great circle from q0 to q1: at t θ from q0 and (1 - t) θ from q1.
    EXPECT_NEAR(2 * std::atan2((r - q0).norm(), (r + q0).norm()), t * theta, 1e-12);
    EXPECT_NEAR(2 * std::atan2((q1 - r).norm(), (q1 + r).norm()), (1 - t) * theta, 1e-12);
  }
}

// ---------------------------------------------------------------------------------------------
// Validation: the first bad element throws InputError(argument, index).

struct BadCase {
  std::string name;
  std::string argument;
  std::string problem;
  std::function<void(std::size_t bad)> run;  // calls the batch function with element `bad` bad
};

std::vector<BadCase> bad_cases() {
  const std::size_t n = 6;
  const AxisOrder xyz = *parse_axis_order("xyz");
  auto with = [](std::vector<double> a, std::size_t width, std::size_t bad, double value) {
    for (std::size_t k = 0; k < width; ++k) a[width * bad + k] = (k == width - 1) ? value : 0.0;
    return a;
  };
  auto nan_at = [](std::vector<double> a, std::size_t width, std::size_t bad) {
    a[width * bad + width / 2] = kNaN;
    return a;
  };
  auto q = [=] { return quat_array(n); };
  auto v = [=] { return vec_array(n); };
  auto s = [=] { return std::vector<double>(n, 0.25); };
  std::vector<BadCase> c;
  c.push_back({"multiply a", "a", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_multiply(nan_at(q(), 4, k).data(), q().data(), out.data(), n);
               }});
  c.push_back({"multiply b", "b", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_multiply(q().data(), with(q(), 4, k, kInf).data(), out.data(), n);
               }});
  c.push_back({"inverse zero", "q", "zero", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_inverse(with(q(), 4, k, 0.0).data(), out.data(), n);
               }});
  c.push_back({"normalize zero", "q", "zero", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_normalize(with(q(), 4, k, 0.0).data(), out.data(), n);
               }});
  c.push_back({"normalize nan", "q", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_normalize(nan_at(q(), 4, k).data(), out.data(), n);
               }});
  c.push_back({"rotate zero q", "q", "zero", [=](std::size_t k) {
                 std::vector<double> out(3 * n);
                 batch::quat_rotate(with(q(), 4, k, 0.0).data(), v().data(), out.data(), n);
               }});
  c.push_back({"rotate nan v", "v", "finite", [=](std::size_t k) {
                 std::vector<double> out(3 * n);
                 batch::quat_rotate(q().data(), nan_at(v(), 3, k).data(), out.data(), n);
               }});
  c.push_back({"from_matrix nan", "m", "finite", [=](std::size_t k) {
                 std::vector<double> m(9 * n, 0.0), out(4 * n);
                 for (std::size_t i = 0; i < n; ++i) m[9 * i] = m[9 * i + 4] = m[9 * i + 8] = 1;
                 batch::quat_from_matrix(nan_at(m, 9, k).data(), out.data(), n);
               }});
  c.push_back({"matrix_from_quat zero", "q", "zero", [=](std::size_t k) {
                 std::vector<double> out(9 * n);
                 batch::matrix_from_quat(with(q(), 4, k, 0.0).data(), out.data(), n);
               }});
  c.push_back({"from_angles inf", "angles", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_from_angles(with(v(), 3, k, -kInf).data(), xyz, AngleKind::fixed,
                                         out.data(), n);
               }});
  c.push_back({"angles_from_quat zero", "q", "zero", [=](std::size_t k) {
                 std::vector<double> out(3 * n);
                 batch::angles_from_quat(with(q(), 4, k, 0.0).data(), xyz, AngleKind::euler,
                                         out.data(), n);
               }});
  c.push_back({"from_axis_angle zero axis", "axis", "zero", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_from_axis_angle(with(v(), 3, k, 0.0).data(), s().data(), out.data(),
                                             n);
               }});
  c.push_back({"from_axis_angle nan angle", "angle", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_from_axis_angle(v().data(), nan_at(s(), 1, k).data(), out.data(), n);
               }});
  c.push_back({"axis_angle_from_quat zero", "q", "zero", [=](std::size_t k) {
                 std::vector<double> axis(3 * n), angle(n);
                 batch::axis_angle_from_quat(with(q(), 4, k, 0.0).data(), axis.data(), angle.data(),
                                             n);
               }});
  c.push_back({"from_expmap nan", "v", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_from_expmap(nan_at(v(), 3, k).data(), out.data(), n);
               }});
  c.push_back({"expmap_from_quat zero", "q", "zero", [=](std::size_t k) {
                 std::vector<double> out(3 * n);
                 batch::expmap_from_quat(with(q(), 4, k, 0.0).data(), out.data(), n);
               }});
  c.push_back({"slerp zero q0", "q0", "zero", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::slerp(with(q(), 4, k, 0.0).data(), q().data(), s().data(), true, out.data(),
                              n);
               }});
  c.push_back({"slerp zero q1", "q1", "zero", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::slerp(q().data(), with(q(), 4, k, 0.0).data(), s().data(), false,
                              out.data(), n);
               }});
  c.push_back({"slerp nan t", "t", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::slerp(q().data(), q().data(), nan_at(s(), 1, k).data(), true, out.data(),
                              n);
               }});
  c.push_back({"nlerp nan q1", "q1", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::nlerp(q().data(), nan_at(q(), 4, k).data(), s().data(), out.data(), n);
               }});
  c.push_back({"nlerp inf t", "t", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::nlerp(q().data(), q().data(), with(s(), 1, k, kInf).data(), out.data(), n);
               }});
  c.push_back({"make_continuous nan", "q", "finite", [=](std::size_t k) {
                 std::vector<double> out(4 * n);
                 batch::quat_make_continuous(nan_at(q(), 4, k).data(), out.data(), n);
               }});
  c.push_back({"interpolate zero key", "key_quats", "zero", [=](std::size_t k) {
                 std::vector<double> times = {0, 1, 2, 3, 4, 5}, out(4 * 3);
                 const double samples[3] = {0.5, 2.5, 9};
                 batch::interpolate(times.data(), with(q(), 4, k, 0.0).data(), n, samples, 3,
                                    InterpolationMethod::squad, out.data());
               }});
  c.push_back({"interpolate nan key time", "key_times", "finite", [=](std::size_t k) {
                 std::vector<double> times = {0, 1, 2, 3, 4, 5}, out(4 * 3);
                 times[k] = kNaN;
                 const double samples[3] = {0.5, 2.5, 9};
                 batch::interpolate(times.data(), q().data(), n, samples, 3,
                                    InterpolationMethod::slerp, out.data());
               }});
  c.push_back({"interpolate nan sample", "sample_times", "finite", [=](std::size_t k) {
                 const std::vector<double> times = {0, 1, 2, 3, 4, 5};
                 std::vector<double> samples = {-1, 0.5, 1.5, 2.5, 3.5, 7}, out(4 * n);
                 samples[k] = kNaN;
                 batch::interpolate(times.data(), q().data(), n, samples.data(), n,
                                    InterpolationMethod::nlerp, out.data());
               }});
  c.push_back({"orthonormalize nan", "m", "finite", [=](std::size_t k) {
                 std::vector<double> m(9 * n, 0.0), out(9 * n);
                 for (std::size_t i = 0; i < n; ++i) m[9 * i] = m[9 * i + 4] = m[9 * i + 8] = 1;
                 batch::orthonormalize(nan_at(m, 9, k).data(), OrthoMethod::nearest, out.data(), n);
               }});
  c.push_back({"orthonormalize reflection", "m", "determinant", [=](std::size_t k) {
                 std::vector<double> m(9 * n, 0.0), out(9 * n);
                 for (std::size_t i = 0; i < n; ++i) m[9 * i] = m[9 * i + 4] = m[9 * i + 8] = 1;
                 m[9 * k + 8] = -1;
                 batch::orthonormalize(m.data(), OrthoMethod::nearest, out.data(), n);
               }});
  c.push_back({"orthonormalize singular", "m", "determinant", [=](std::size_t k) {
                 std::vector<double> m(9 * n, 0.0), out(9 * n);
                 for (std::size_t i = 0; i < n; ++i) m[9 * i] = m[9 * i + 4] = m[9 * i + 8] = 1;
                 m[9 * k + 4] = 0;
                 batch::orthonormalize(m.data(), OrthoMethod::nearest, out.data(), n);
               }});
  c.push_back({"orthonormalize cross parallel", "m", "parallel", [=](std::size_t k) {
                 std::vector<double> m(9 * n, 0.0), out(9 * n);
                 for (std::size_t i = 0; i < n; ++i) m[9 * i] = m[9 * i + 4] = m[9 * i + 8] = 1;
                 // Row-major: column 1 = (m[1], m[4], m[7]); make it 2 × column 0 = (2, 0, 0).
                 m[9 * k + 1] = 2;
                 m[9 * k + 4] = 0;
                 batch::orthonormalize(m.data(), OrthoMethod::cross, out.data(), n);
               }});
  c.push_back({"orthonormalize cross zero column", "m", "zero", [=](std::size_t k) {
                 std::vector<double> m(9 * n, 0.0), out(9 * n);
                 for (std::size_t i = 0; i < n; ++i) m[9 * i] = m[9 * i + 4] = m[9 * i + 8] = 1;
                 m[9 * k] = 0;  // column 0 = 0
                 batch::orthonormalize(m.data(), OrthoMethod::cross, out.data(), n);
               }});
  return c;
}

TEST(BatchValidation, BadElementReportsArgumentAndIndex) {
  for (const BadCase& c : bad_cases()) {
    for (std::size_t k : {std::size_t{0}, std::size_t{2}, std::size_t{5}}) {
      SCOPED_TRACE(c.name + " at " + std::to_string(k));
      EXPECT_TRUE(throws_input_error([&] { c.run(k); }, c.argument, k, c.problem));
    }
  }
}

// With two bad elements, the first one is reported.
TEST(BatchValidation, FirstBadElementIsReported) {
  std::vector<double> q = quat_array(8), out(4 * 8);
  for (std::size_t k : {std::size_t{3}, std::size_t{6}}) {
    for (int j = 0; j < 4; ++j) q[4 * k + static_cast<std::size_t>(j)] = 0.0;
  }
  EXPECT_TRUE(
      throws_input_error([&] { batch::quat_normalize(q.data(), out.data(), 8); }, "q", 3, "zero"));
}

// ---------------------------------------------------------------------------------------------
// Piecewise interpolation

struct Track {
  std::vector<double> times = {-1.0, 0.5, 0.9, 3.0, 4.0};
  std::vector<double> quats;  // non-unit, signs not continuous
  std::vector<Q> unit;        // normalized, sign-continuous
  Track() {
    const double data[][4] = {
        {0.3, 1, 0, 0}, {1.2, 0, 1, 0}, {2.0, 1, 1, 1}, {2.8, -1, 0, 2}, {0.1, 0, 0, 1}};
    for (std::size_t k = 0; k < times.size(); ++k) {
      const Q u = oktest::eq229<double>(V(data[k][1], data[k][2], data[k][3]), data[k][0]);
      unit.push_back(u);
      const double sign = (k % 2 == 1) ? -1.0 : 1.0;
      const Q stored = sign * (1.0 + static_cast<double>(k)) * u;
      quats.insert(quats.end(), stored.data(), stored.data() + 4);
    }
    make_continuous(unit.data(), unit.size());
  }
  std::size_t n() const { return times.size(); }
  std::vector<double> run(const std::vector<double>& samples, InterpolationMethod m) const {
    std::vector<double> out(4 * samples.size(), kNaN);
    batch::interpolate(times.data(), quats.data(), n(), samples.data(), samples.size(), m,
                       out.data());
    return out;
  }
};

const InterpolationMethod kMethods[] = {InterpolationMethod::slerp, InterpolationMethod::squad,
                                        InterpolationMethod::nlerp};

TEST(BatchInterpolate, HoldsFirstAndLastKeyOutsideTheRange) {
  const Track tr;
  const std::vector<double> samples = {-1e9, -5.0, -1.0 - 1e-12, -1.0, 4.0, 4.0 + 1e-12, 7.0, 1e9};
  for (InterpolationMethod m : kMethods) {
    const std::vector<double> out = tr.run(samples, m);
    for (std::size_t s = 0; s < samples.size(); ++s) {
      SCOPED_TRACE(::testing::Message() << "method " << static_cast<int>(m) << " t " << samples[s]);
      const Q expect = samples[s] <= -1.0 ? tr.unit.front() : tr.unit.back();
      EXPECT_TRUE(same_rotation(quat_at(out, s), expect, 1e-15));
      EXPECT_NEAR(quat_at(out, s).norm(), 1.0, 1e-15);
    }
  }
}

// At key times the keys come back; between keys slerp/nlerp are the templates on the unit,
// sign-continuous keys and squad passes through all keys; the output is sign-continuous.
TEST(BatchInterpolate, MatchesSegmentsAndPassesThroughKeys) {
  const Track tr;
  std::vector<double> samples;
  for (int s = 0; s <= 250; ++s) samples.push_back(-1.0 + 0.02 * s);
  samples.insert(samples.end(), tr.times.begin(), tr.times.end());
  for (InterpolationMethod m : kMethods) {
    SCOPED_TRACE(static_cast<int>(m));
    const std::vector<double> out = tr.run(samples, m);
    for (std::size_t s = 0; s < samples.size(); ++s) {
      const double x = samples[s];
      const Q r = quat_at(out, s);
      ASSERT_TRUE(r.allFinite());
      EXPECT_NEAR(r.norm(), 1.0, 1e-14);
      if (s > 0) {
        EXPECT_GE(quat_at(out, s - 1).dot(r), 0.0) << x;
      }
      for (std::size_t k = 0; k < tr.n(); ++k) {
        if (x == tr.times[k]) {
          EXPECT_TRUE(same_rotation(r, tr.unit[k], 1e-14)) << "key " << k;
        }
      }
      if (x <= tr.times.front() || x >= tr.times.back()) continue;
      const std::size_t k = find_segment(tr.times.data(), tr.n(), x, 0);
      const double u = (x - tr.times[k]) / (tr.times[k + 1] - tr.times[k]);
      if (m == InterpolationMethod::slerp) {
        EXPECT_TRUE(same_rotation(r, slerp(tr.unit[k], tr.unit[k + 1], u), 1e-14)) << x;
      } else if (m == InterpolationMethod::nlerp) {
        EXPECT_TRUE(same_rotation(r, nlerp(tr.unit[k], tr.unit[k + 1], u), 1e-14)) << x;
      }
    }
  }
}

// Both lanes of the slerp sampling (the vector extensions where the compiler has them, and the
// portable loops MSVC builds) are slerp on every segment to 1e-14, and agree with each other to
// a few units in the last place; long runs (8 lanes a step), short runs and run ends included.
TEST(BatchInterpolate, SlerpLanesAgree) {
  const Track tr;
  std::vector<double> samples;
  for (int s = 0; s <= 2000; ++s) samples.push_back(-1.25 + 0.0026 * s);
  samples.insert(samples.end(), {0.5, 0.7, 3.5, 0.51, 2.0, -3.0, 0.52});  // unsorted tail
  auto run = [&](batch::SlerpLanes lanes) {
    std::vector<double> out(4 * samples.size(), kNaN);
    batch::interpolate(tr.times.data(), tr.quats.data(), tr.n(), samples.data(), samples.size(),
                       InterpolationMethod::slerp, out.data(), lanes);
    return out;
  };
  const std::vector<double> vec = run(batch::SlerpLanes::vector);
  const std::vector<double> port = run(batch::SlerpLanes::portable);
  const std::vector<double> dflt = tr.run(samples, InterpolationMethod::slerp);
  double worst = 0.0;
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const double x = samples[s];
    for (const std::vector<double>* out : {&vec, &port}) {
      const Q r = quat_at(*out, s);
      ASSERT_TRUE(r.allFinite()) << x;
      EXPECT_NEAR(r.norm(), 1.0, 1e-14) << x;
      if (x <= tr.times.front() || x >= tr.times.back()) continue;
      const std::size_t k = find_segment(tr.times.data(), tr.n(), x, 0);
      const double u = (x - tr.times[k]) / (tr.times[k + 1] - tr.times[k]);
      EXPECT_TRUE(same_rotation(r, slerp(tr.unit[k], tr.unit[k + 1], u), 1e-14)) << x;
    }
    worst = std::max(worst, (quat_at(vec, s) - quat_at(port, s)).cwiseAbs().maxCoeff());
    const std::vector<double>& same =
        batch::default_slerp_lanes() == batch::SlerpLanes::vector ? vec : port;
    EXPECT_EQ(quat_at(dflt, s), quat_at(same, s)) << x;
  }
  EXPECT_LE(worst, 4e-16);
}

// Keys need not be unit or sign-continuous: scaling and flipping keys changes nothing.
TEST(BatchInterpolate, KeyScaleAndSignDoNotMatter) {
  Track tr;
  std::vector<double> samples;
  for (int s = 0; s <= 60; ++s) samples.push_back(-1.5 + 0.1 * s);
  for (InterpolationMethod m : kMethods) {
    const std::vector<double> ref = tr.run(samples, m);
    Track scaled = tr;
    for (std::size_t i = 0; i < scaled.quats.size(); ++i) {
      scaled.quats[i] *= (i / 4 % 3 == 0) ? -0.01 : 250.0;
    }
    const std::vector<double> out = scaled.run(samples, m);
    for (std::size_t s = 0; s < samples.size(); ++s) {
      EXPECT_TRUE(same_rotation(quat_at(out, s), quat_at(ref, s), 1e-14)) << samples[s];
    }
  }
}

// Only the key times' ratios matter, so times scaled by a power of two (exact) to
// denormal spacing or to differences beyond the double maximum give the same samples.
TEST(BatchInterpolate, KeyTimeScaleDoesNotMatter) {
  const std::vector<double> times = {-1.75, 0.5, 1.5, 1.75};  // 2.25 2^1023 overflows
  const std::vector<double> quats = {1, 0,   0,   0, 0.6, 0.8, 0,   0,
                                     0, 0.6, 0.8, 0, 0.5, 0.5, 0.5, 0.5};
  const std::vector<double> samples = {-1.75, -0.5, 0.5, 0.75, 1.0, 1.5, 1.625, 1.75};
  auto run = [&](double scale, InterpolationMethod m) {
    std::vector<double> t = times, s = samples, out(4 * samples.size());
    for (double& x : t) x *= scale;
    for (double& x : s) x *= scale;
    batch::interpolate(t.data(), quats.data(), t.size(), s.data(), s.size(), m, out.data());
    return out;
  };
  for (InterpolationMethod m : kMethods) {
    const std::vector<double> ref = run(1.0, m);
    for (double scale : {0x1p-1040, 0x1p-1000, 0x1p1023}) {
      const std::vector<double> out = run(scale, m);
      for (std::size_t i = 0; i < samples.size(); ++i) {
        EXPECT_TRUE(same_rotation(quat_at(out, i), quat_at(ref, i), 1e-13))
            << "method " << static_cast<int>(m) << " scale " << scale << " sample " << i;
      }
    }
  }
}

// Squad in the batch is C¹ at interior keys: finite-difference angular velocity from both sides.
TEST(BatchInterpolate, SquadIsC1AtInteriorKeys) {
  const Track tr;
  for (std::size_t k = 1; k + 1 < tr.n(); ++k) {
    SCOPED_TRACE(k);
    const double x = tr.times[k], h = 1e-5;
    const std::vector<double> samples = {x - 2 * h, x - h, x, x + h, x + 2 * h};
    const std::vector<double> o = tr.run(samples, InterpolationMethod::squad);
    const Q q = quat_at(o, 2);
    const Q dl = (3.0 * q - 4.0 * quat_at(o, 1) + quat_at(o, 0)) / (2 * h);
    const Q dr = (-3.0 * q + 4.0 * quat_at(o, 3) - quat_at(o, 4)) / (2 * h);
    const V wl = 2.0 * quat_vec(quat_multiply(quat_conjugate(q), dl));
    const V wr = 2.0 * quat_vec(quat_multiply(quat_conjugate(q), dr));
    EXPECT_GT(wl.norm(), 0.1);
    EXPECT_TRUE(near(wl, wr, 1e-6 * (1.0 + wl.norm())));
  }
}

TEST(BatchInterpolate, OneKeyHoldsEverywhere) {
  const double t[1] = {2.0};
  const double q[4] = {0, 0, -3, 0};
  const double samples[4] = {-1, 2, 2.5, 100};
  for (InterpolationMethod m : kMethods) {
    double out[16];
    batch::interpolate(t, q, 1, samples, 4, m, out);
    for (int s = 0; s < 4; ++s) {
      EXPECT_TRUE(same_rotation(Q(Eigen::Map<const Q>(out + 4 * s)), Q(0, 0, 1, 0), 0.0));
    }
  }
}

// Non-increasing key times throw at the first offending index (the later key of the pair); no
// keys at all is an error too.
TEST(BatchInterpolate, NonIncreasingKeyTimesThrow) {
  const Track tr;
  const double samples[2] = {0.0, 1.0};
  double out[8];
  struct Case {
    std::vector<double> times;
    std::size_t index;
  };
  for (const Case& c :
       {Case{{0, 1, 1, 2, 3}, 2}, Case{{0, 1, 0.5, 2, 3}, 2}, Case{{5, 1, 2, 3, 4}, 1},
        Case{{0, 1, 2, 3, 3}, 4}, Case{{0, 1, 2, 3, -kInf}, 4}}) {
    for (InterpolationMethod m : kMethods) {
      SCOPED_TRACE(::testing::Message()
                   << "index " << c.index << " method " << static_cast<int>(m));
      EXPECT_TRUE(throws_input_error(
          [&] { batch::interpolate(c.times.data(), tr.quats.data(), 5, samples, 2, m, out); },
          "key_times", c.index, c.times[c.index] == -kInf ? "finite" : "increasing"));
    }
  }
  EXPECT_TRUE(throws_input_error(
      [&] {
        batch::interpolate(tr.times.data(), tr.quats.data(), 0, samples, 2,
                           InterpolationMethod::slerp, out);
      },
      "key_times", 0, "key"));
}

TEST(BatchInterpolate, LinearAndAxisAngle) {
  const double t[3] = {0.0, 2.0, 3.0};
  const double values[6] = {0.0, 10.0, 1.0, 20.0, -1.0, 0.0};  // width 2
  const double samples[6] = {-1.0, 0.0, 1.0, 2.5, 3.0, 9.0};
  double out[12];
  batch::interpolate_linear(t, values, 3, 2, samples, 6, out);
  const double expect[12] = {0, 10, 0, 10, 0.5, 15, 0, 10, -1, 0, -1, 0};
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(out[k], expect[k], 1e-15) << k;
  EXPECT_TRUE(throws_input_error(
      [&] {
        const double bad_t[3] = {0.0, 2.0, 2.0};
        batch::interpolate_linear(bad_t, values, 3, 2, samples, 6, out);
      },
      "key_times", 2, "increasing"));

  // Axis–angle: x then y axis (given non-unit), angles 1 and 2; t = 1 is the bisector.
  const double axes[9] = {2, 0, 0, 0, 5, 0, 0, 5, 0};
  const double angles[3] = {1.0, 2.0, 2.0};
  double axis_out[18], angle_out[6];
  batch::interpolate_axis_angle(t, axes, angles, 3, samples, 6, axis_out, angle_out);
  const double r = std::sqrt(0.5);
  const V expect_axis[6] = {V(1, 0, 0), V(1, 0, 0), V(r, r, 0), V(0, 1, 0), V(0, 1, 0), V(0, 1, 0)};
  const double expect_angle[6] = {1.0, 1.0, 1.5, 2.0, 2.0, 2.0};
  for (int s = 0; s < 6; ++s) {
    EXPECT_TRUE(
        near(V(axis_out[3 * s], axis_out[3 * s + 1], axis_out[3 * s + 2]), expect_axis[s], 1e-15))
        << s;
    EXPECT_NEAR(angle_out[s], expect_angle[s], 1e-15) << s;
  }
  EXPECT_TRUE(throws_input_error(
      [&] {
        const double bad_axes[9] = {2, 0, 0, 0, 0, 0, 0, 5, 0};
        batch::interpolate_axis_angle(t, bad_axes, angles, 3, samples, 6, axis_out, angle_out);
      },
      "key_axes", 1, "zero"));
}

// ---------------------------------------------------------------------------------------------
// orthonormalize

TEST(BatchOrthonormalize, MatchesTemplatesRowMajor) {
  Eigen::Matrix3d a, b;
  a << 2, 1, 0, 0, 1, 0, 0, 0, 5;
  b << 1, 0.3, -0.2, 0.1, 1, 0.25, 0.05, -0.15, 1;
  std::vector<double> m(18), out(18);
  Eigen::Map<RowMat>(m.data()) = a;
  Eigen::Map<RowMat>(m.data() + 9) = b;
  for (OrthoMethod method : {OrthoMethod::nearest, OrthoMethod::cross}) {
    batch::orthonormalize(m.data(), method, out.data(), 2);
    for (int i = 0; i < 2; ++i) {
      const Mat3<double> in = i == 0 ? a : b;
      Mat3<double> expect;
      ASSERT_EQ(method == OrthoMethod::nearest ? orthonormalize_nearest(in, expect)
                                               : orthonormalize_cross(in, expect),
                OrthoStatus::ok);
      EXPECT_TRUE(near(Eigen::Map<const RowMat>(out.data() + 9 * i), expect, 1e-15));
      if (method == OrthoMethod::nearest) {
        EXPECT_TRUE(near(expect, oktest::svd_polar(in), 1e-12));
      }
    }
  }
}

}  // namespace
