// Fixed and Euler angles in the 12 axis orders, in float and double.
//   fixed: R = R_o3(a3) R_o2(a2) R_o1(a1)   (textbook §2.2.1)
//   euler: R = R_o1(a1) R_o2(a2) R_o3(a3)   (textbook §2.2.2, Eq. 2.23)
#include "orientkit/angles.hpp"

#include <array>

#include "orientkit/interpolation.hpp"
#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::near;
using oktest::same_rotation;
using oktest::ulps;

const std::array<const char*, 12> kOrders = {"xyz", "xzy", "yxz", "yzx", "zxy", "zyx",
                                             "xyx", "xzx", "yxy", "yzy", "zxz", "zyz"};

AxisOrder order_of(const char* s) {
  const auto o = parse_axis_order(s);
  EXPECT_TRUE(o.has_value()) << s;
  return o.value_or(AxisOrder{{0, 1, 2}});
}

bool is_proper(AxisOrder o) { return o.axis[0] == o.axis[2]; }

const char* kind_name(AngleKind k) { return k == AngleKind::fixed ? "fixed" : "euler"; }

/// The middle angles at which `o` is in gimbal lock: 0 and π for proper Euler orders, ±π/2 for
/// Tait–Bryan ones.
template <class S>
std::vector<S> lock_angles(AxisOrder o) {
  return is_proper(o) ? std::vector<S>{S(0), kPi<S>} : std::vector<S>{kPi<S> / 2, -kPi<S> / 2};
}

/// a - b wrapped into [-π, π]: compares angles modulo 2π.
template <class S>
S angle_diff(S a, S b) {
  return std::remainder(a - b, S(2) * kPi<S>);
}

/// The rotation of `angles` in `order`/`kind` composed from hand-written elementary matrices.
template <class S>
Mat3<S> oracle_matrix(const Vec3<S>& a, AxisOrder o, AngleKind kind) {
  const Mat3<S> r1 = oktest::elementary(o.axis[0], a[0]);
  const Mat3<S> r2 = oktest::elementary(o.axis[1], a[1]);
  const Mat3<S> r3 = oktest::elementary(o.axis[2], a[2]);
  return kind == AngleKind::fixed ? Mat3<S>(r3 * r2 * r1) : Mat3<S>(r1 * r2 * r3);
}

template <class S>
::testing::AssertionResult in_ranges(const Vec3<S>& a, AxisOrder o) {
  const S pi = kPi<S>;
  const bool outer_ok = a[0] > -pi && a[0] <= pi && a[2] > -pi && a[2] <= pi;
  const bool middle_ok =
      is_proper(o) ? (a[1] >= S(0) && a[1] <= pi) : (a[1] >= -pi / 2 && a[1] <= pi / 2);
  if (outer_ok && middle_ok) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "angles out of range: " << a.transpose();
}

TEST(AxisOrderParsing, TheTwelveValidOrders) {
  for (const char* s : kOrders) {
    SCOPED_TRACE(s);
    const auto o = parse_axis_order(s);
    ASSERT_TRUE(o.has_value());
    for (int i = 0; i < 3; ++i) EXPECT_EQ(o->axis[i], s[i] - 'x');
  }
}

TEST(AxisOrderParsing, InvalidStringsAreRejected) {
  for (const char* s : {"xxy", "xyy", "zzx", "yyy", "xy", "x", "", "abc", "xyzx", "XYZ", "xYz",
                        "xy ", "wxy", "x-z"}) {
    SCOPED_TRACE(s);
    EXPECT_FALSE(parse_axis_order(s).has_value());
  }
}

TEST(AxisOrderParsing, AngleKind) {
  EXPECT_EQ(parse_angle_kind("fixed"), AngleKind::fixed);
  EXPECT_EQ(parse_angle_kind("euler"), AngleKind::euler);
  for (const char* s : {"", "Fixed", "EULER", "intrinsic", "fixed "}) {
    EXPECT_FALSE(parse_angle_kind(s).has_value()) << s;
  }
}

OKTEST_SCALAR_SUITE(Angles);

// quat_from_angles against products of hand-written elementary matrices, for all 12 orders and
// both kinds (Blender's 'XYZ' is fixed "xyz": R = Rz Ry Rx).
TYPED_TEST(Angles, DefinitionMatchesElementaryMatrices) {
  using S = TypeParam;
  const std::vector<Vec3<S>> triples = {Vec3<S>(S(0.3), S(-1.1), S(2.4)),
                                        Vec3<S>(S(-2.9), S(0.7), S(0.05)),
                                        Vec3<S>(kPi<S> / 2, kPi<S> / 2, S(1))};
  for (const char* s : kOrders) {
    for (AngleKind kind : {AngleKind::fixed, AngleKind::euler}) {
      for (const Vec3<S>& a : triples) {
        SCOPED_TRACE(::testing::Message() << s << " " << kind_name(kind) << " " << a.transpose());
        const AxisOrder o = order_of(s);
        const Quat<S> q = quat_from_angles(a, o, kind);
        EXPECT_NEAR(q.norm(), S(1), ulps<S>(8));
        EXPECT_TRUE(near(matrix_from_quat(q), oracle_matrix(a, o, kind), ulps<S>(16)));
      }
    }
  }
  // The textbook's (10, 45, 90) example: R_z(90) R_y(45) R_x(10).
  const S deg = kPi<S> / S(180);
  const Vec3<S> a(S(10) * deg, S(45) * deg, S(90) * deg);
  EXPECT_TRUE(near(matrix_from_quat(quat_from_angles(a, order_of("xyz"), AngleKind::fixed)),
                   Mat3<S>(oktest::elementary(2, a[2]) * oktest::elementary(1, a[1]) *
                           oktest::elementary(0, a[0])),
                   ulps<S>(16)));
}

// Textbook Eq. 2.23: Euler x-y-z with (a, b, c) equals fixed z-y-x with (c, b, a); and so for every
// order: Euler o1-o2-o3 equals fixed o3-o2-o1 with the angles reversed.
TYPED_TEST(Angles, EulerEqualsReversedFixed) {
  using S = TypeParam;
  const Vec3<S> a(S(0.4), S(-0.9), S(2.2));
  EXPECT_TRUE(near(quat_from_angles(a, order_of("xyz"), AngleKind::euler),
                   quat_from_angles(Vec3<S>(a[2], a[1], a[0]), order_of("zyx"), AngleKind::fixed),
                   ulps<S>(4)));
  for (const char* s : kOrders) {
    SCOPED_TRACE(s);
    const std::string rev = {s[2], s[1], s[0]};
    EXPECT_TRUE(
        near(quat_from_angles(a, order_of(s), AngleKind::euler),
             quat_from_angles(Vec3<S>(a[2], a[1], a[0]), order_of(rev.c_str()), AngleKind::fixed),
             ulps<S>(4)));
  }
}

// quat_from_angles(angles_from_quat(q)) reproduces q up to sign, for every fixture, order and
// kind, and the angles are in their ranges.
TYPED_TEST(Angles, RoundTripAllOrdersBothKinds) {
  using S = TypeParam;
  for (const auto& f : oktest::rotation_fixtures()) {
    const Quat<S> q = oktest::to_quat<S>(f.q);
    for (const char* s : kOrders) {
      for (AngleKind kind : {AngleKind::fixed, AngleKind::euler}) {
        SCOPED_TRACE(f.name + " " + s + " " + kind_name(kind));
        const AxisOrder o = order_of(s);
        const Vec3<S> a = angles_from_quat(q, o, kind);
        EXPECT_TRUE(in_ranges(a, o));
        EXPECT_TRUE(same_rotation(quat_from_angles(a, o, kind), q, ulps<S>(32)));
        // Non-unit input of either sign is normalized first.
        const Vec3<S> b = angles_from_quat<S>(S(-4) * q, o, kind);
        EXPECT_TRUE(in_ranges(b, o));
        EXPECT_TRUE(same_rotation(quat_from_angles(b, o, kind), q, ulps<S>(32)));
      }
    }
  }
}

// Away from gimbal lock the decomposition within the ranges is unique: angles built inside the
// ranges come back unchanged.
TYPED_TEST(Angles, RecoversAnglesInsideTheRanges) {
  using S = TypeParam;
  const S outer[] = {S(-3.0), S(-1.2), S(0), S(0.4), S(2.9), kPi<S>};
  const S middle_tb[] = {S(-1.5), S(-0.6), S(0), S(0.2), S(1.4)};
  const S middle_proper[] = {S(0.1), S(1.0), kPi<S> / 2, S(2.0), S(3.0)};
  for (const char* s : kOrders) {
    const AxisOrder o = order_of(s);
    for (AngleKind kind : {AngleKind::fixed, AngleKind::euler}) {
      for (S a1 : outer) {
        for (S a3 : outer) {
          for (int m = 0; m < 5; ++m) {
            const Vec3<S> a(a1, is_proper(o) ? middle_proper[m] : middle_tb[m], a3);
            SCOPED_TRACE(::testing::Message()
                         << s << " " << kind_name(kind) << " " << a.transpose());
            const Vec3<S> r = angles_from_quat(quat_from_angles(a, o, kind), o, kind);
            EXPECT_TRUE(in_ranges(r, o));
            // 1/sin(distance to lock) amplifies rounding of the outer angles (<= 1/sin(0.07)).
            const S tol = ulps<S>(256);
            EXPECT_NEAR(r[1], a[1], tol);
            EXPECT_NEAR(angle_diff(r[0], a[0]), S(0), tol);
            EXPECT_NEAR(angle_diff(r[2], a[2]), S(0), tol);
          }
        }
      }
    }
  }
}

// Gimbal lock in all 12 orders and both kinds: the middle angle at ±π/2 (Tait–Bryan) or 0, π
// (proper Euler). The third angle returned is exactly 0, the middle angle is the lock value, and
// the rotation is reproduced.
TYPED_TEST(Angles, GimbalLockZeroesTheThirdAngle) {
  using S = TypeParam;
  const std::vector<std::pair<S, S>> outers = {
      {S(0.7), S(-0.4)}, {S(2.5), S(1.9)}, {S(-3.0), S(0)}, {S(0), S(0)}, {S(0), S(1.2)}};
  for (const char* s : kOrders) {
    const AxisOrder o = order_of(s);
    const std::vector<S> locks = lock_angles<S>(o);
    for (AngleKind kind : {AngleKind::fixed, AngleKind::euler}) {
      for (S mid : locks) {
        for (const auto& [a1, a3] : outers) {
          const Vec3<S> a(a1, mid, a3);
          SCOPED_TRACE(::testing::Message() << s << " " << kind_name(kind) << " " << a.transpose());
          const Quat<S> q = quat_from_angles(a, o, kind);
          const Vec3<S> r = angles_from_quat(q, o, kind);
          EXPECT_TRUE(in_ranges(r, o));
          EXPECT_EQ(r[2], S(0));
          EXPECT_NEAR(r[1], mid, ulps<S>(64));
          EXPECT_TRUE(same_rotation(quat_from_angles(r, o, kind), q, ulps<S>(32)));
        }
      }
    }
  }
}

// Just off the lock (1e-9 .. 1e-4 away) the decomposition is ill-conditioned, but the rotation
// must still be reproduced to rounding.
TYPED_TEST(Angles, NearGimbalLockReproducesRotation) {
  using S = TypeParam;
  for (const char* s : kOrders) {
    const AxisOrder o = order_of(s);
    const std::vector<S> locks = lock_angles<S>(o);
    for (AngleKind kind : {AngleKind::fixed, AngleKind::euler}) {
      for (S mid : locks) {
        for (S off : {S(1e-9), S(1e-7), S(1e-6), S(1e-4)}) {
          const S toward_inside = (mid > S(0)) ? -off : off;
          const Vec3<S> a(S(0.8), mid + toward_inside, S(-2.1));
          SCOPED_TRACE(::testing::Message() << s << " " << kind_name(kind) << " " << a.transpose());
          const Quat<S> q = quat_from_angles(a, o, kind);
          const Vec3<S> r = angles_from_quat(q, o, kind);
          EXPECT_TRUE(in_ranges(r, o));
          EXPECT_TRUE(same_rotation(quat_from_angles(r, o, kind), q, ulps<S>(32)));
        }
      }
    }
  }
}

// Seed erratum (DESIGN.md): the fixed x-y-z keys (0, 90, 0) and (90, 45, 90) differ by a 45°
// turn about the global x axis. The true halfway orientation, a 22.5° x turn from the first key,
// is (90, 67.5, 90) — not the seed's (90, 22.5, 90), which is 67.5° away from the first key.
// Direct interpolation of the angles gives (45, 67.5, 45), another orientation altogether.
TYPED_TEST(Angles, SeedErratumHalfwayOrientation) {
  using S = TypeParam;
  const S deg = kPi<S> / S(180);
  const AxisOrder xyz = order_of("xyz");
  auto fixed = [&](S a, S b, S c) {
    return quat_from_angles(Vec3<S>(a * deg, b * deg, c * deg), xyz, AngleKind::fixed);
  };
  const Quat<S> k0 = fixed(0, 90, 0), k1 = fixed(90, 45, 90);
  // k1 = R_x(±45°) k0, a turn about the global x axis.
  Vec3<S> axis;
  S angle;
  axis_angle_from_quat(quat_multiply(k1, quat_inverse(k0)), axis, angle);
  EXPECT_NEAR(angle, S(45) * deg, ulps<S>(64));
  EXPECT_NEAR(std::abs(axis[0]), S(1), ulps<S>(64));
  const Quat<S> half = slerp(k0, k1, S(0.5));
  EXPECT_TRUE(same_rotation(half, fixed(90, S(67.5), 90), ulps<S>(64)));
  EXPECT_NEAR(oktest::rotation_angle_between(k0, fixed(90, S(67.5), 90)), S(22.5) * deg,
              ulps<S>(64));
  EXPECT_NEAR(oktest::rotation_angle_between(k0, fixed(90, S(22.5), 90)), S(67.5) * deg,
              ulps<S>(64));
  // Direct interpolation of the angles does not give the halfway orientation.
  EXPECT_GT(oktest::rotation_angle_between(half, fixed(45, S(67.5), 45)), S(0.1));
  // Extracting the halfway angles from the slerp result gives (90°, 67.5°, 90°) back.
  const Vec3<S> r = angles_from_quat(half, xyz, AngleKind::fixed);
  EXPECT_TRUE(near(r, Vec3<S>(90 * deg, S(67.5) * deg, 90 * deg), ulps<S>(256)));
}

}  // namespace
