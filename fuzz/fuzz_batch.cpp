// orientkit — libFuzzer harness over the C++ batch, bake and fit entry points (batch.hpp, bake.hpp,
// fit.hpp),
// built with AddressSanitizer and UndefinedBehaviorSanitizer (fuzz/CMakeLists.txt).
//
// The fuzz bytes pick an entry point, its options (axis order, kind, method, representation,
// range) and its sizes, and supply every double: NaN, ±inf, denormals, 1e300, zeros, values a few
// ulps from π/2 (gimbal lock) and π, raw bit patterns, or plain small numbers, and structures
// built from them (scaled unit quaternions, zero and repeated and antipodal quaternions, rotation
// matrices, drifted ones, rank-1 and singular matrices, reflections, increasing key times with
// extreme spacing). Each call must either
//   - return with every output finite and valid: unit quaternions, rotation matrices (orthonormal,
//     det +1), angles in their ranges, conversions that keep the orientation, times increasing;
//   - or throw orientkit::InputError, whose index names an element that is bad by itself while
//     every element before it is good (checked by calling again on those elements alone).
// Anything else (a crash, a sanitizer report, another exception, a NaN or inf written, an invalid
// value, an input that runs past libFuzzer's -timeout) aborts, and libFuzzer saves the input.
//
// At exit the harness prints, per entry point and input class, how many calls returned valid
// output, raised InputError or were skipped; ORIENTKIT_FUZZ_STATS=path writes that table to a
// file instead. (The 24 bugs it found, known issues K1-K24 of docs/reliability.md, are fixed:
// no input class is excused any more.)
//
// Input layout (fuzz/make_corpus.py writes seeds in it): byte 0 the entry point, bytes 1-4 its
// options, bytes 5-6 its sizes, then each array as a mode byte and its values, a value being a
// kind byte and its payload (see Bytes::value). Exhausted input reads as zero bytes.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "orientkit/bake.hpp"
#include "orientkit/batch.hpp"
#include "orientkit/fit.hpp"
#include "orientkit/names.hpp"

namespace ok = orientkit;

namespace {

using Q = ok::Quat<double>;
using V = ok::Vec3<double>;
using M = ok::Mat3<double>;
using RowM = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using Vec = std::vector<double>;
using LD = long double;  // x86 extended: 64-bit mantissa, range to 1e4932 (no overflow here)

constexpr double kPi = ok::kPi<double>;
constexpr double kMax = std::numeric_limits<double>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kUnitTol = 1e-9;  // unit norms, orthonormality, det

const double kSpecial[] = {0.0,
                           -0.0,
                           1.0,
                           -1.0,
                           0.5,
                           -0.5,
                           2.0,
                           kPi / 2,
                           -kPi / 2,
                           kPi,
                           -kPi,
                           2 * kPi,
                           4 * kPi,
                           1e-8,
                           -1e-8,
                           1e-16,
                           1e-300,
                           -1e-300,
                           1e300,
                           -1e300,
                           1e154,
                           1e-154,
                           1e-320,
                           -1e-320,
                           std::numeric_limits<double>::min(),
                           std::numeric_limits<double>::denorm_min(),
                           -std::numeric_limits<double>::denorm_min(),
                           kMax,
                           -kMax,
                           kMax / 3,
                           kNaN,
                           -kNaN,
                           kInf,
                           -kInf,
                           1 + kEps,
                           1 - kEps / 2,
                           0.7071067811865476,
                           1e16,
                           1e8,
                           -1e8,
                           3.0,
                           0.25,
                           1e-5,
                           -7.0,
                           1e200};
constexpr std::size_t kSpecialCount = sizeof(kSpecial) / sizeof(kSpecial[0]);

/// Reads the fuzz bytes front to back; exhausted input reads as zero bytes.
class Bytes {
 public:
  Bytes(const uint8_t* p, std::size_t n) : p_(p), n_(n) {}

  uint8_t byte() {
    if (n_ == 0) return 0;
    --n_;
    return *p_++;
  }

  uint64_t u64() {
    uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v |= static_cast<uint64_t>(byte()) << (8 * k);
    return v;
  }

  /// A double: kind byte
  ///   0-63     kSpecial[kind % count]
  ///   64-127   int16 (2 bytes, little endian) / 4096: plain numbers in [-8, 8)
  ///   128-191  the raw 8-byte bit pattern (any NaN payload, denormal, ...)
  ///   192-255  kSpecial[byte % count] moved by int8 (1 byte) ulps
  double value() {
    const uint8_t kind = byte();
    double x;
    if (kind < 64) {
      x = kSpecial[kind % kSpecialCount];
    } else if (kind < 128) {
      const auto lo = static_cast<uint16_t>(byte());
      const auto hi = static_cast<uint16_t>(byte());
      x = static_cast<int16_t>(static_cast<uint16_t>(lo | (hi << 8))) / 4096.0;
    } else if (kind < 192) {
      const uint64_t bits = u64();
      std::memcpy(&x, &bits, sizeof x);
    } else {
      x = kSpecial[byte() % kSpecialCount];
      const auto steps = static_cast<int8_t>(byte());
      for (int k = 0; k < std::abs(static_cast<int>(steps)); ++k) {
        x = std::nextafter(x, steps > 0 ? kInf : -kInf);
      }
    }
    note(x);
    return x;
  }

  Vec values(std::size_t n) {
    Vec v(n);
    for (double& x : v) x = value();
    return v;
  }

  // What the current call's inputs contain (for the statistics).
  bool nonfinite = false, extreme = false;

  void note(double x) {
    if (!std::isfinite(x)) {
      nonfinite = true;
    } else if (std::abs(x) > 1e150 || (x != 0.0 && std::abs(x) < 1e-150)) {
      extreme = true;
    }
  }

 private:
  const uint8_t* p_;
  std::size_t n_;
};

// ---------------------------------------------------------------------------------------------
// Statistics

enum Outcome { kValid, kRejected, kSkipped, kOutcomes };
const char* const kOutcomeNames[kOutcomes] = {"valid", "InputError", "skipped"};

bool g_verbose = false;  // ORIENTKIT_FUZZ_VERBOSE=1: print every call's arguments (to replay one)
std::map<std::string, std::array<uint64_t, kOutcomes>> g_stats;
std::string g_stats_path;  // "%p" in ORIENTKIT_FUZZ_STATS: the process id (libFuzzer -fork jobs)

/// The call in progress.
struct Call {
  const char* entry = "";
  std::string input;  // structure of the main argument
  Outcome outcome = kValid;
} g_call;

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "\norientkit fuzz: %s [%s]: %s\n", g_call.entry, g_call.input.c_str(),
               what.c_str());
  std::fflush(stderr);
  std::abort();
}

void expect(bool cond, const std::string& what) {
  if (!cond) fail(what);
}

void print_stats() {
  FILE* f = !g_stats_path.empty() ? std::fopen(g_stats_path.c_str(), "w") : stderr;
  if (f == nullptr) f = stderr;
  std::fprintf(f, "\n| entry point | input | calls |");
  for (const char* name : kOutcomeNames) std::fprintf(f, " %s |", name);
  std::fprintf(f, "\n");
  std::fprintf(f, "|---|---|---:|---:|---:|---:|\n");
  for (const auto& [key, c] : g_stats) {
    const std::size_t bar = key.find('|');
    std::fprintf(f, "| %s | %s | %llu | %llu | %llu | %llu |\n", key.substr(0, bar).c_str(),
                 key.substr(bar + 1).c_str(), static_cast<unsigned long long>(c[0] + c[1] + c[2]),
                 static_cast<unsigned long long>(c[0]), static_cast<unsigned long long>(c[1]),
                 static_cast<unsigned long long>(c[2]));
  }
  if (f != stderr) {
    std::fclose(f);
    uint64_t total[kOutcomes] = {};
    for (const auto& entry : g_stats) {
      for (int o = 0; o < kOutcomes; ++o) total[o] += entry.second[o];
    }
    std::fprintf(stderr,
                 "orientkit fuzz: %llu calls: %llu valid, %llu InputError, %llu skipped "
                 "(table: %s)\n",
                 static_cast<unsigned long long>(total[0] + total[1] + total[2]),
                 static_cast<unsigned long long>(total[0]),
                 static_cast<unsigned long long>(total[1]),
                 static_cast<unsigned long long>(total[2]), g_stats_path.c_str());
  }
}

// ---------------------------------------------------------------------------------------------
// Checks

bool all_finite(const Vec& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

double max_abs(const double* p, std::size_t n) {
  double m = 0.0;
  for (std::size_t k = 0; k < n; ++k) m = std::max(m, std::abs(p[k]));
  return m;
}

Q quat_at(const Vec& a, std::size_t i) { return Eigen::Map<const Q>(a.data() + 4 * i); }
V vec_at(const Vec& a, std::size_t i) { return Eigen::Map<const V>(a.data() + 3 * i); }
M mat_at(const Vec& a, std::size_t i) { return Eigen::Map<const RowM>(a.data() + 9 * i); }

bool is_unit(const Q& q) { return std::abs(q.norm() - 1.0) <= kUnitTol; }

bool is_rotation(const M& r) {
  return ((r.transpose() * r - M::Identity()).cwiseAbs().maxCoeff() <= kUnitTol) &&
         std::abs(r.determinant() - 1.0) <= kUnitTol;
}

/// q / |q| without overflow or underflow (q finite, non-zero).
Q unit(const Q& q) {
  const double s = q.cwiseAbs().maxCoeff();
  return (q / s).normalized();
}

/// Rotation angle in [0, π] between two unit quaternions (q and -q alike).
double angle_between(const Q& a, const Q& b) {
  const Q r = ok::quat_multiply(ok::quat_conjugate(a), b);
  return 2.0 * std::atan2(V(r[1], r[2], r[3]).norm(), std::abs(r[0]));
}

std::string str(const double* p, std::size_t n) {
  std::string s = "[";
  char buf[40];
  for (std::size_t k = 0; k < n; ++k) {
    std::snprintf(buf, sizeof buf, "%s%.17g", k ? ", " : "", p[k]);
    s += buf;
  }
  return s + "]";
}

/// Prints an argument of the call in progress when verbose.
void dump(const char* name, const double* p, std::size_t n) {
  if (g_verbose) std::fprintf(stderr, "  %s = %s\n", name, str(p, n).c_str());
}

void dump(const char* name, const Vec& v) { dump(name, v.data(), v.size()); }

void dump(const char* name, const std::string& v) {
  if (g_verbose) std::fprintf(stderr, "  %s = %s\n", name, v.c_str());
}

std::string at(const char* what, std::size_t i, const double* out, std::size_t width) {
  return std::string(what) + " at element " + std::to_string(i) + ": " + str(out, width);
}

/// Runs an element-wise batch function. call(first, count) runs it on elements
/// [first, first + count) and returns the outputs; check(first, count, outputs) validates them.
/// An InputError at index i must name an element that throws alone, after elements that do not.
template <class Run, class Check>
void elementwise(std::size_t n, Run&& call, Check&& check) {
  std::size_t bad = 0;
  std::string argument;
  try {
    const auto out = call(std::size_t{0}, n);
    check(std::size_t{0}, n, out);
    return;
  } catch (const ok::InputError& e) {
    bad = e.index();
    argument = e.argument();
  }
  g_call.outcome = kRejected;
  expect(bad < n, "InputError index " + std::to_string(bad) + " >= n = " + std::to_string(n));
  try {
    call(bad, 1);
    fail("InputError names element " + std::to_string(bad) + ", which alone is accepted");
  } catch (const ok::InputError& e) {
    expect(e.argument() == argument && e.index() == 0, "element " + std::to_string(bad) +
                                                           " alone throws for " + e.argument() +
                                                           " instead of " + argument);
  }
  try {
    const auto out = call(std::size_t{0}, bad);
    check(std::size_t{0}, bad, out);
  } catch (const ok::InputError& e) {
    fail("InputError at " + std::to_string(bad) + " but element " + std::to_string(e.index()) +
         " (" + e.argument() + ") before it is bad too");
  }
}

/// An InputError from a call that is not element-wise: its argument must be one of `names`.
void rejected(const ok::InputError& e, std::initializer_list<const char*> names) {
  bool known_name = false;
  for (const char* n : names) known_name = known_name || e.argument() == n;
  expect(known_name, "InputError names unknown argument '" + e.argument() + "'");
  expect(std::string(e.what()).size() > 0, "InputError without a message");
  g_call.outcome = kRejected;
}

// ---------------------------------------------------------------------------------------------
// Inputs

// The names of the API's choices, as names.hpp tables them: a byte picks a row.
template <class T, std::size_t N>
const ok::Named<T>& row_of(const std::array<ok::Named<T>, N>& table, uint8_t b) {
  return table[b % N];
}

ok::AxisOrder order_of(uint8_t b) { return row_of(ok::kAxisOrders, b).value; }

/// n quaternions. Mode byte % 4:
///   0 raw: 4 values each
///   1 scaled: one scale value, then 4 values each: scale * unit(values) (raw if zero/non-finite)
///   2 related: per element a selector byte and 4 values: 0 raw, 1 copy of the previous,
///     2 its negation, 3 zero, 4 previous + 1e-9 values, 5 axis (3) + angle (1)
///   3 axis-angle: 4 values each, quat_from_axis_angle(values 0-2, value 3) (raw if zero axis)
Vec quats(Bytes& in, std::size_t n, std::string& label) {
  const uint8_t mode = in.byte() % 4;
  static const char* const names[] = {"raw quaternions", "scaled unit quaternions",
                                      "zero/repeated/antipodal quaternions",
                                      "axis-angle quaternions"};
  label = names[mode];
  Vec out(4 * n);
  const double scale = mode == 1 ? in.value() : 1.0;
  for (std::size_t i = 0; i < n; ++i) {
    const uint8_t sel = mode == 2 ? in.byte() % 6 : 0;
    const Vec v = in.values(4);
    Q q(v[0], v[1], v[2], v[3]);
    const bool usable = std::isfinite(q.squaredNorm()) && q.cwiseAbs().maxCoeff() > 0.0;
    const Q prev = i > 0 ? quat_at(out, i - 1) : Q(1, 0, 0, 0);
    if (mode == 1 && usable) q = scale * unit(q);
    if (mode == 2) {
      if (sel == 1) q = prev;
      if (sel == 2) q = -prev;
      if (sel == 3) q = Q::Zero();
      if (sel == 4) q = prev + 1e-9 * q;
    }
    const V axis(v[0], v[1], v[2]);
    const bool axis_ok = all_finite({v[0], v[1], v[2], v[3]}) && axis.cwiseAbs().maxCoeff() > 0;
    if ((mode == 3 || (mode == 2 && sel == 5)) && axis_ok) {
      q = ok::quat_from_axis_angle<double>(axis / axis.cwiseAbs().maxCoeff(), v[3]);
    }
    std::copy(q.data(), q.data() + 4, out.begin() + static_cast<std::ptrdiff_t>(4 * i));
  }
  dump("quaternions", out);
  return out;
}

/// n vectors of `width`. Mode byte % 2: 0 raw; 1 one scale value times raw values.
Vec vecs(Bytes& in, std::size_t n, std::size_t width) {
  const uint8_t mode = in.byte() % 2;
  const double scale = mode == 1 ? in.value() : 1.0;
  Vec out = in.values(n * width);
  for (double& x : out) x *= scale;
  dump("vectors", out);
  return out;
}

/// n row-major 3x3 matrices. Mode byte % 6, then per element:
///   0 raw: 9 values
///   1 scaled rotation: 4 values (quaternion) and a scale value
///   2 drifted rotation: 4 values (quaternion) and 9 values added times 1e-3
///   3 rank 1: 6 values, u v^T
///   4 reflection: 4 values (quaternion), a byte (column negated), a scale value
///   5 singular: 4 values (quaternion), a byte (column j replaced), 2 values a, b: column j =
///     a col(j+1) + b col(j+2)
Vec mats(Bytes& in, std::size_t n, std::string& label) {
  const uint8_t mode = in.byte() % 6;
  static const char* const names[] = {"raw matrices",    "scaled rotations", "drifted rotations",
                                      "rank-1 matrices", "reflections",      "singular matrices"};
  label = names[mode];
  Vec out(9 * n);
  auto rotation = [&in] {
    const Vec v = in.values(4);
    const Q q(v[0], v[1], v[2], v[3]);
    if (!all_finite(v) || q.cwiseAbs().maxCoeff() == 0.0) return M(M::Identity());
    return ok::matrix_from_quat<double>(unit(q));
  };
  for (std::size_t i = 0; i < n; ++i) {
    M m;
    if (mode == 0) {
      const Vec v = in.values(9);
      m = Eigen::Map<const RowM>(v.data());
    } else if (mode == 1) {
      m = rotation();
      m *= in.value();
    } else if (mode == 2) {
      m = rotation();
      const Vec v = in.values(9);
      m += 1e-3 * M(Eigen::Map<const RowM>(v.data()));
    } else if (mode == 3) {
      const Vec v = in.values(6);
      m = V(v[0], v[1], v[2]) * V(v[3], v[4], v[5]).transpose();
    } else if (mode == 4) {
      m = rotation();
      m.col(in.byte() % 3) *= -1.0;
      m *= in.value();
    } else {
      m = rotation();
      const int j = in.byte() % 3;
      const double a = in.value(), b = in.value();
      m.col(j) = a * m.col((j + 1) % 3) + b * m.col((j + 2) % 3);
    }
    Eigen::Map<RowM>(out.data() + 9 * i) = m;
  }
  dump("matrices (row-major)", out);
  return out;
}

/// k key times. Mode byte % 4:
///   0 raw: k values
///   1 increasing: a start value and k-1 values whose magnitudes are the increments
///   2 uniform: start and step values, t_i = start + i |step|
///   3 extreme spacing: a start value and k-1 bytes choosing increments from 5e-324 to 1e300
Vec key_times(Bytes& in, std::size_t k, std::string& label) {
  const uint8_t mode = in.byte() % 4;
  static const char* const names[] = {"raw key times", "increasing key times", "uniform key times",
                                      "extremely spaced key times"};
  label = names[mode];
  Vec t(k);
  if (mode == 0) t = in.values(k);
  if (mode == 0 || k == 0) {
    dump("key_times", t);
    return t;
  }
  t[0] = in.value();
  const double step = mode == 2 ? std::abs(in.value()) : 0.0;
  static const double spacing[] = {
      std::numeric_limits<double>::denorm_min(), 1e-300, 1e-9, 1.0, 1e9, 1e300};
  for (std::size_t i = 1; i < k; ++i) {
    double h = step;
    if (mode == 1) h = std::abs(in.value());
    if (mode == 3) h = spacing[in.byte() % 6];
    in.note(h);
    t[i] = mode == 2 ? t[0] + static_cast<double>(i) * h : t[i - 1] + h;
  }
  dump("key_times", t);
  return t;
}

/// s sample times. Mode byte % 3: 0 raw values; 1 a byte each, t0 + (byte / 170 - 0.25) (tk - t0)
/// (around the key range); 2 a byte each choosing a key time.
Vec sample_times(Bytes& in, std::size_t s, const Vec& keys) {
  const uint8_t mode = in.byte() % 3;
  Vec out(s);
  if (mode == 0 || keys.empty()) {
    out = in.values(s);
    dump("sample_times", out);
    return out;
  }
  for (double& x : out) {
    const uint8_t b = in.byte();
    if (mode == 1) {
      x = keys.front() + (b / 170.0 - 0.25) * (keys.back() - keys.front());
    } else {
      x = keys[b % keys.size()];
    }
  }
  dump("sample_times", out);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The entry points

namespace batch = ok::batch;

struct Header {
  uint8_t opt[4];
  uint8_t count[2];
};

std::size_t elems(const Header& h) { return h.count[0] % 33; }  // 0 .. 32

double max_norm_product(const Vec& a, const Vec& b, std::size_t i, std::size_t width) {
  return max_abs(a.data() + width * i, width) * max_abs(b.data() + width * i, width);
}

void fuzz_quat_multiply(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec a = quats(in, n, g_call.input);
  std::string lb;
  const Vec b = quats(in, n, lb);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_multiply(a.data() + 4 * f, b.data() + 4 * f, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const Q o = quat_at(out, i);
          expect(o.allFinite(), at("non-finite product", i, o.data(), 4));
          // The product in extended precision.
          const Q x = quat_at(a, f + i), y = quat_at(b, f + i);
          const LD w = LD(x[0]) * y[0] - LD(x[1]) * y[1] - LD(x[2]) * y[2] - LD(x[3]) * y[3];
          const double scale = max_norm_product(a, b, f + i, 4);
          expect(std::abs(static_cast<LD>(o[0]) - w) <= 1e-14L * scale + 4e-323L,
                 at("wrong product", i, o.data(), 4));
        }
      });
}

void fuzz_quat_inverse(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec q = quats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_inverse(q.data() + 4 * f, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const Q o = quat_at(out, i);
          expect(o.allFinite(), at("non-finite inverse", i, o.data(), 4));
          // q^-1 |q|^2 = conj(q), in extended precision.
          const Q x = quat_at(q, f + i);
          LD n2 = 0;
          for (int k = 0; k < 4; ++k) n2 += LD(x[k]) * x[k];
          const double s = x.cwiseAbs().maxCoeff();
          for (int k = 0; k < 4; ++k) {
            const LD want = k == 0 ? LD(x[0]) : -LD(x[k]);
            expect(std::abs(LD(o[k]) * n2 - want) <= 1e-13L * s + 1e-300L,
                   at("wrong inverse", i, o.data(), 4));
          }
        }
      });
}

void fuzz_quat_normalize(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec q = quats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_normalize(q.data() + 4 * f, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const Q o = quat_at(out, i);
          expect(o.allFinite() && is_unit(o), at("not a unit quaternion", i, o.data(), 4));
          expect((o - unit(quat_at(q, f + i))).cwiseAbs().maxCoeff() <= 1e-14,
                 at("not the direction of q", i, o.data(), 4));
        }
      });
}

void fuzz_quat_rotate(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec q = quats(in, n, g_call.input);
  const Vec v = vecs(in, n, 3);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(3 * c);
        batch::quat_rotate(q.data() + 4 * f, v.data() + 3 * f, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const V o = vec_at(out, i);
          const double vmax = max_abs(v.data() + 3 * (f + i), 3);
          expect(o.allFinite(), at("non-finite rotation", i, o.data(), 3));
          // R v in extended precision, from the unit quaternion.
          const M r = ok::matrix_from_quat<double>(unit(quat_at(q, f + i)));
          const V x = vec_at(v, f + i);
          for (int row = 0; row < 3; ++row) {
            LD want = 0;
            for (int k = 0; k < 3; ++k) want += LD(r(row, k)) * x[k];
            expect(std::abs(LD(o[row]) - want) <= 1e-12L * vmax + 4e-323L,
                   at("wrong rotation", i, o.data(), 3));
          }
        }
      });
}

void fuzz_quat_from_matrix(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec m = mats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_from_matrix(m.data() + 9 * f, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const Q o = quat_at(out, i);
          expect(o.allFinite() && is_unit(o) && o[0] >= 0.0,
                 at("not a unit quaternion with w >= 0", i, o.data(), 4));
          // A rotation matrix in gives its own quaternion back.
          const M r = mat_at(m, f + i);
          if (is_rotation(r) && o.allFinite()) {
            expect((ok::matrix_from_quat<double>(o) - r).cwiseAbs().maxCoeff() <= 1e-8,
                   at("not the matrix's rotation", i, o.data(), 4));
          }
        }
      });
}

void fuzz_matrix_from_quat(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec q = quats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(9 * c);
        batch::matrix_from_quat(q.data() + 4 * f, out.data(), c);
        return out;
      },
      [&](std::size_t, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          expect(is_rotation(mat_at(out, i)), at("not a rotation", i, out.data() + 9 * i, 9));
        }
      });
}

void fuzz_quat_from_angles(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const ok::AxisOrder o = order_of(h.opt[0]);
  const ok::AngleKind kind = h.opt[1] % 2 ? ok::AngleKind::euler : ok::AngleKind::fixed;
  dump("order, kind", std::string(row_of(ok::kAxisOrders, h.opt[0]).name) +
                          (h.opt[1] % 2 ? ", euler" : ", fixed"));
  const Vec a = vecs(in, n, 3);
  g_call.input = "angles";
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_from_angles(a.data() + 3 * f, o, kind, out.data(), c);
        return out;
      },
      [&](std::size_t, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          expect(is_unit(quat_at(out, i)), at("not unit", i, out.data() + 4 * i, 4));
        }
      });
}

void fuzz_angles_from_quat(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const ok::AxisOrder o = order_of(h.opt[0]);
  const ok::AngleKind kind = h.opt[1] % 2 ? ok::AngleKind::euler : ok::AngleKind::fixed;
  dump("order, kind", std::string(row_of(ok::kAxisOrders, h.opt[0]).name) +
                          (h.opt[1] % 2 ? ", euler" : ", fixed"));
  const bool proper = o.axis[0] == o.axis[2];
  const Vec q = quats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(3 * c);
        batch::angles_from_quat(q.data() + 4 * f, o, kind, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const V a = vec_at(out, i);
          expect(a.allFinite(), at("non-finite angles", i, a.data(), 3));
          const bool mid =
              proper ? (a[1] >= 0.0 && a[1] <= kPi) : (a[1] >= -kPi / 2 && a[1] <= kPi / 2);
          expect(mid && a[0] > -kPi && a[0] <= kPi && a[2] > -kPi && a[2] <= kPi,
                 at("angles out of range", i, a.data(), 3));
          const Q back = ok::quat_from_angles<double>(a, o, kind);
          expect(angle_between(back, unit(quat_at(q, f + i))) <= 1e-8,
                 at("angles of another orientation", i, a.data(), 3));
        }
      });
}

void fuzz_quat_from_axis_angle(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec axis = vecs(in, n, 3);
  const Vec angle = vecs(in, n, 1);
  g_call.input = "axes, angles";
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_from_axis_angle(axis.data() + 3 * f, angle.data() + f, out.data(), c);
        return out;
      },
      [&](std::size_t, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          expect(is_unit(quat_at(out, i)), at("not unit", i, out.data() + 4 * i, 4));
        }
      });
}

void fuzz_axis_angle_from_quat(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec q = quats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);  // 3 c axes, then c angles
        batch::axis_angle_from_quat(q.data() + 4 * f, out.data(), out.data() + 3 * c, c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const V axis = vec_at(out, i);
          const double angle = out[3 * c + i];
          expect(axis.allFinite() && std::abs(axis.norm() - 1.0) <= kUnitTol,
                 at("axis not unit", i, axis.data(), 3));
          expect(angle >= 0.0 && angle <= kPi, at("angle out of [0, pi]", i, &out[3 * c + i], 1));
          const Q back = ok::quat_from_axis_angle<double>(axis, angle);
          expect(angle_between(back, unit(quat_at(q, f + i))) <= 1e-9,
                 at("axis-angle of another orientation", i, axis.data(), 3));
        }
      });
}

void fuzz_quat_from_expmap(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec v = vecs(in, n, 3);
  g_call.input = "rotation vectors";
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_from_expmap(v.data() + 3 * f, out.data(), c);
        return out;
      },
      [&](std::size_t, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          expect(is_unit(quat_at(out, i)), at("not unit", i, out.data() + 4 * i, 4));
        }
      });
}

void fuzz_expmap_from_quat(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec q = quats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(3 * c);
        batch::expmap_from_quat(q.data() + 4 * f, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const V v = vec_at(out, i);
          expect(v.allFinite() && v.norm() <= kPi * (1 + 4 * kEps),
                 at("rotation vector not finite with |v| <= pi", i, v.data(), 3));
          expect(angle_between(ok::quat_from_expmap<double>(v), unit(quat_at(q, f + i))) <= 1e-9,
                 at("rotation vector of another orientation", i, v.data(), 3));
        }
      });
}

void fuzz_slerp_nlerp(Bytes& in, const Header& h, bool nlerp) {
  const std::size_t n = elems(h);
  const bool shortest = h.opt[0] % 2 == 0;
  dump("shortest", std::string(shortest ? "true" : "false"));
  const Vec q0 = quats(in, n, g_call.input);
  std::string lb;
  const Vec q1 = quats(in, n, lb);
  const Vec t = vecs(in, n, 1);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        if (nlerp) {
          batch::nlerp(q0.data() + 4 * f, q1.data() + 4 * f, t.data() + f, out.data(), c);
        } else {
          batch::slerp(q0.data() + 4 * f, q1.data() + 4 * f, t.data() + f, shortest, out.data(), c);
        }
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const Q o = quat_at(out, i);
          expect(o.allFinite() && is_unit(o), at("not a unit quaternion", i, o.data(), 4));
          // At t = 0 and t = 1 the keys themselves (up to sign).
          if (t[f + i] == 0.0 || t[f + i] == 1.0) {
            const Q key = unit(quat_at(t[f + i] == 0.0 ? q0 : q1, f + i));
            expect(angle_between(o, key) <= 1e-9, at("end point is not the key", i, o.data(), 4));
          }
        }
      });
}

void fuzz_quat_make_continuous(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const Vec q = quats(in, n, g_call.input);
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(4 * c);
        batch::quat_make_continuous(q.data() + 4 * f, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        expect(all_finite(out), "non-finite output");
        for (std::size_t i = 0; i < c; ++i) {
          const Q o = quat_at(out, i), x = quat_at(q, f + i);
          expect(o == x || o == -x, at("not +-q", i, o.data(), 4));
          if (i == 0) continue;
          const Q p = quat_at(out, i - 1);
          LD dot = 0;
          for (int k = 0; k < 4; ++k) dot += LD(p[k]) * o[k];
          const LD scale = LD(p.cwiseAbs().maxCoeff()) * o.cwiseAbs().maxCoeff();
          expect(dot >= -1e-12L * scale, at("sign jump after", i, o.data(), 4));
        }
      });
}

/// Common checks of a piecewise interpolation's key arguments being rejected.
const std::initializer_list<const char*> kKeyedArgs = {"key_times", "key_quats",  "key_values",
                                                       "key_axes",  "key_angles", "sample_times"};

void fuzz_interpolate(Bytes& in, const Header& h) {
  const std::size_t k = h.count[0] % 17, s = h.count[1] % 33;
  const auto method = row_of(ok::kInterpolationMethods, h.opt[0]).value;
  dump("method", std::string(h.opt[0] % 3 == 0 ? "slerp" : h.opt[0] % 3 == 1 ? "squad" : "nlerp"));
  const Vec times = key_times(in, k, g_call.input);
  std::string lb;
  const Vec keys = quats(in, k, lb);
  const Vec samples = sample_times(in, s, times);
  Vec out(4 * s);
  try {
    batch::interpolate(times.data(), keys.data(), k, samples.data(), s, method, out.data());
  } catch (const ok::InputError& e) {
    rejected(e, kKeyedArgs);
    return;
  }
  for (std::size_t i = 0; i < s; ++i) {
    const Q o = quat_at(out, i);
    expect(o.allFinite() && is_unit(o), at("not a unit quaternion", i, o.data(), 4));
    if (i > 0) {
      expect(quat_at(out, i - 1).dot(o) >= -1e-12, at("sign jump", i, o.data(), 4));
    }
    // At a key time, the key (up to sign).
    const auto hit = std::find(times.begin(), times.end(), samples[i]);
    if (hit != times.end()) {
      const Q key = unit(quat_at(keys, static_cast<std::size_t>(hit - times.begin())));
      expect(angle_between(o, key) <= 1e-9,
             at("sample at a key time is not the key", i, o.data(), 4));
    }
  }
}

void fuzz_interpolate_linear(Bytes& in, const Header& h) {
  const std::size_t k = h.count[0] % 17, s = h.count[1] % 33, width = 1 + h.opt[0] % 9;
  const Vec times = key_times(in, k, g_call.input);
  const Vec values = vecs(in, k, width);
  const Vec samples = sample_times(in, s, times);
  Vec out(width * s);
  try {
    batch::interpolate_linear(times.data(), values.data(), k, width, samples.data(), s, out.data());
  } catch (const ok::InputError& e) {
    rejected(e, kKeyedArgs);
    return;
  }
  expect(all_finite(out), "non-finite output");
}

void fuzz_interpolate_axis_angle(Bytes& in, const Header& h) {
  const std::size_t k = h.count[0] % 17, s = h.count[1] % 33;
  const Vec times = key_times(in, k, g_call.input);
  const Vec axes = vecs(in, k, 3);
  const Vec angles = vecs(in, k, 1);
  const Vec samples = sample_times(in, s, times);
  Vec axis_out(3 * s), angle_out(s);
  try {
    batch::interpolate_axis_angle(times.data(), axes.data(), angles.data(), k, samples.data(), s,
                                  axis_out.data(), angle_out.data());
  } catch (const ok::InputError& e) {
    rejected(e, kKeyedArgs);
    return;
  }
  for (std::size_t i = 0; i < s; ++i) {
    const V a = vec_at(axis_out, i);
    expect(a.allFinite() && std::abs(a.norm() - 1.0) <= kUnitTol && std::isfinite(angle_out[i]),
           at("axis not unit or angle not finite", i, a.data(), 3));
  }
}

void fuzz_orthonormalize(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const auto method = h.opt[0] % 2 ? ok::OrthoMethod::cross : ok::OrthoMethod::nearest;
  dump("method", std::string(h.opt[0] % 2 ? "cross" : "nearest"));
  const Vec m = mats(in, n, g_call.input);
  g_call.input += method == ok::OrthoMethod::cross ? " (cross)" : " (nearest)";
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        Vec out(9 * c);
        batch::orthonormalize(m.data() + 9 * f, method, out.data(), c);
        return out;
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        for (std::size_t i = 0; i < c; ++i) {
          const M r = mat_at(out, i), x = mat_at(m, f + i);
          const double s = x.cwiseAbs().maxCoeff();
          expect(r.allFinite() && is_rotation(r), at("not a rotation", i, r.data(), 9));
          if (method == ok::OrthoMethod::cross) {
            const V c0 = (x.col(0) / x.col(0).cwiseAbs().maxCoeff()).normalized();
            expect(r.col(0).dot(c0) >= 1.0 - 1e-12, at("column 0 turned", i, r.data(), 9));
          } else {
            // The polar factor: R^T M is symmetric.
            const M sym = r.transpose() * (x / s);
            expect((sym - sym.transpose()).cwiseAbs().maxCoeff() <= 1e-8,
                   at("not the nearest rotation (R^T M not symmetric)", i, r.data(), 9));
          }
        }
      });
}

// --- bake ---------------------------------------------------------------------------------

/// The orientation of a value row as bake.hpp defines it (zero axis: identity).
Q row_quat(const double* p, ok::Representation r, ok::AxisOrder o) {
  switch (r) {
    case ok::Representation::quaternion:
      return unit(Q(p[0], p[1], p[2], p[3]));
    case ok::Representation::axis_angle: {
      const V axis(p[1], p[2], p[3]);
      const double s = axis.cwiseAbs().maxCoeff();
      if (s == 0.0) return Q(1, 0, 0, 0);
      return ok::quat_from_axis_angle<double>(axis / s, p[0]);
    }
    case ok::Representation::fixed:
      return ok::quat_from_angles<double>(V(p[0], p[1], p[2]), o, ok::AngleKind::fixed);
    case ok::Representation::euler:
      return ok::quat_from_angles<double>(V(p[0], p[1], p[2]), o, ok::AngleKind::euler);
  }
  return Q(1, 0, 0, 0);
}

Vec rep_values(Bytes& in, std::size_t n, ok::Representation r) {
  std::string unused;
  if (r == ok::Representation::quaternion) return quats(in, n, unused);
  return vecs(in, n, ok::channel_count(r));
}

/// Reads the bake range (bytes opt[2] >> 3: 0 the key range; 1 start, end, step values;
/// 2 the key range with step = span / (1 + byte)).
void bake_range(Bytes& in, const Header& h, const Vec& times, ok::BakeOptions& opt) {
  const int mode = (h.opt[2] >> 3) % 3;
  const double first = times.empty() ? 0.0 : times.front();
  const double last = times.empty() ? 0.0 : times.back();
  opt.start = first;
  opt.end = last;
  opt.step = 1.0;
  if (mode == 1) {
    opt.start = in.value();
    opt.end = in.value();
    opt.step = in.value();
  } else if (mode == 2) {
    opt.step = (last - first) / (1.0 + in.byte());
  }
  const double range[3] = {opt.start, opt.end, opt.step};
  dump("start, end, step", range, 3);
}

/// Whether the bake range must be refused (kMaxBakeSamples or more), or is too long for a fuzz
/// call.
enum class RangeSize { ok, too_long_for_fuzzing, refused };

RangeSize range_size(const ok::BakeOptions& opt) {
  if (!(opt.step > 0.0) || !std::isfinite(opt.step) || !std::isfinite(opt.start) ||
      !std::isfinite(opt.end) || !(opt.end >= opt.start)) {
    return RangeSize::ok;  // rejected by the entry point
  }
  // (end - start) / step as bake.cpp counts it, also where end - start overflows.
  const double span = opt.end - opt.start;
  const double count =
      std::isfinite(span) ? span / opt.step : (opt.end / 2.0 - opt.start / 2.0) / opt.step * 2.0;
  if (!(count < static_cast<double>(ok::kMaxBakeSamples))) return RangeSize::refused;
  if (count > 4096) return RangeSize::too_long_for_fuzzing;
  return RangeSize::ok;
}

/// Sample-count guard shared by the two bake entry points: true when the call must not run.
bool skip_range(const ok::BakeOptions& opt) {
  if (range_size(opt) != RangeSize::too_long_for_fuzzing) return false;
  g_call.outcome = kSkipped;
  return true;
}

void check_sample_times(const Vec& t, const Vec& keys, const ok::BakeOptions& opt,
                        const std::vector<uint8_t>* stepped) {
  expect(range_size(opt) != RangeSize::refused, "a range of too many samples accepted");
  expect(all_finite(t), "non-finite sample time");
  for (std::size_t i = 0; i < t.size(); ++i) {
    expect(t[i] >= opt.start && t[i] <= opt.end, at("sample outside [start, end]", i, &t[i], 1));
    if (i > 0) expect(t[i] > t[i - 1], at("sample times not increasing", i, &t[i], 1));
  }
  // Every key in the range is a sample, unless strictly inside a stepped segment or within
  // 1e-6 step of the previous sample (then merged into it).
  for (std::size_t k = 0; k < keys.size(); ++k) {
    if (keys[k] < opt.start || keys[k] > opt.end) continue;
    if (stepped != nullptr && k > 0 && (*stepped)[k - 1]) continue;
    const bool found = std::binary_search(t.begin(), t.end(), keys[k]);
    // Keys closer than 1e-6 step merge in a chain: the last one stays.
    const double reach = 1e-6 * opt.step * static_cast<double>(keys.size());
    const bool merged =
        std::any_of(t.begin(), t.end(), [&](double x) { return std::abs(x - keys[k]) <= reach; });
    expect(found || merged, at("key time missing from the samples", k, &keys[k], 1));
  }
}

void fuzz_bake_sample_times(Bytes& in, const Header& h) {
  const std::size_t k = h.count[0] % 17;
  const Vec times = key_times(in, k, g_call.input);
  ok::BakeOptions opt;
  bake_range(in, h, times, opt);
  std::vector<uint8_t> stepped;
  const bool has_stepped = h.opt[2] & 2;
  for (std::size_t i = 0; has_stepped && i + 1 < k; ++i) stepped.push_back(in.byte() & 1);
  dump("stepped", Vec(stepped.begin(), stepped.end()));
  if (skip_range(opt)) return;
  try {
    const Vec t =
        ok::bake_sample_times(times.data(), k, has_stepped ? stepped.data() : nullptr, opt);
    check_sample_times(t, times, opt, has_stepped ? &stepped : nullptr);
  } catch (const ok::InputError& e) {
    rejected(e, {"key_times", "step", "end"});
  }
}

void fuzz_bake_rotation(Bytes& in, const Header& h) {
  const std::size_t k = h.count[0] % 17;
  ok::BakeOptions opt;
  opt.representation = row_of(ok::kRepresentations, h.opt[0]).value;
  opt.method = row_of(ok::kBakeMethods, h.opt[1]).value;
  opt.order = order_of(h.opt[3]);
  opt.keep_spins = h.opt[2] & 1;
  const std::size_t width = ok::channel_count(opt.representation);
  const Vec times = key_times(in, k, g_call.input);
  g_call.input = std::string(row_of(ok::kRepresentations, h.opt[0]).name) + " " +
                 row_of(ok::kBakeMethods, h.opt[1]).name + ", " + g_call.input;
  dump("representation, method, order, keep_spins",
       std::string(row_of(ok::kRepresentations, h.opt[0]).name) + ", " +
           row_of(ok::kBakeMethods, h.opt[1]).name + ", " + row_of(ok::kAxisOrders, h.opt[3]).name +
           ", " + (opt.keep_spins ? "true" : "false"));
  const Vec values = rep_values(in, k, opt.representation);
  bake_range(in, h, times, opt);
  std::vector<uint8_t> stepped;
  const bool has_stepped = h.opt[2] & 2;
  for (std::size_t i = 0; has_stepped && i + 1 < k; ++i) stepped.push_back(in.byte() & 1);
  dump("stepped", Vec(stepped.begin(), stepped.end()));
  const uint8_t* flags = has_stepped ? stepped.data() : nullptr;
  if (skip_range(opt)) return;

  Vec samples;
  try {
    samples = ok::bake_sample_times(times.data(), k, flags, opt);
  } catch (const ok::InputError&) {
    // bake_rotation must reject these keys or this range too (checked below).
  }
  Vec curves;
  const bool has_curves = (h.opt[2] & 4) && !samples.empty();
  if (has_curves) curves = vecs(in, samples.size(), width);  // dumped as "vectors"

  ok::BakeResult res;
  try {
    res = ok::bake_rotation(times.data(), values.data(), k, flags, opt,
                            has_curves ? curves.data() : nullptr);
  } catch (const ok::InputError& e) {
    rejected(e, {"key_times", "key_values", "step", "end", "curve_values"});
    return;
  }
  const std::size_t n = res.times.size();
  expect(range_size(opt) != RangeSize::refused, "a range of too many samples accepted");
  if (opt.representation != ok::Representation::quaternion) {
    const std::size_t angles = opt.representation == ok::Representation::axis_angle ? 1 : width;
    for (std::size_t i = 0; i < k; ++i) {
      for (std::size_t c = 0; c < angles; ++c) {
        expect(std::abs(values[width * i + c]) <= ok::kMaxBakeAngle,
               at("angle key beyond kMaxBakeAngle accepted", i, &values[width * i], width));
      }
    }
  }
  expect(all_finite(curves), "non-finite curve_values accepted");
  expect(res.times == samples, "times differ from bake_sample_times");
  expect(res.values.size() == n * width && res.constant.size() == n, "result sizes differ");
  for (std::size_t i = 0; i < n; ++i) {
    const double* row = res.values.data() + width * i;
    const bool finite = all_finite(Vec(row, row + width));
    expect(finite, at("non-finite values", i, row, width));
    if (!finite) continue;
    if (opt.representation == ok::Representation::quaternion) {
      expect(is_unit(Q(row[0], row[1], row[2], row[3])),
             at("not a unit quaternion", i, row, width));
    }
    // At a key time, the key's orientation (gimbal-lock continuation moves it by <= 1e-6 rad).
    const auto hit = std::find(times.begin(), times.end(), res.times[i]);
    if (hit != times.end()) {
      const std::size_t key = static_cast<std::size_t>(hit - times.begin());
      const Q want = row_quat(values.data() + width * key, opt.representation, opt.order);
      const Q got = row_quat(row, opt.representation, opt.order);
      expect(angle_between(want, got) <= 1e-5,
             at("sample at a key time is not the key", i, row, width));
    }
  }
}

void fuzz_convert_rotation(Bytes& in, const Header& h) {
  const std::size_t n = elems(h);
  const auto from = row_of(ok::kRepresentations, h.opt[0]).value;
  const auto to = row_of(ok::kRepresentations, h.opt[1]).value;
  const ok::AxisOrder fo = order_of(h.opt[2]), to_o = order_of(h.opt[3]);
  const std::size_t wf = ok::channel_count(from), wt = ok::channel_count(to);
  dump("source, target, source_order, target_order",
       std::string(row_of(ok::kRepresentations, h.opt[0]).name) + ", " +
           row_of(ok::kRepresentations, h.opt[1]).name + ", " +
           row_of(ok::kAxisOrders, h.opt[2]).name + ", " + row_of(ok::kAxisOrders, h.opt[3]).name);
  const Vec values = rep_values(in, n, from);
  g_call.input = std::string(row_of(ok::kRepresentations, h.opt[0]).name) + " to " +
                 row_of(ok::kRepresentations, h.opt[1]).name;
  elementwise(
      n,
      [&](std::size_t f, std::size_t c) {
        return ok::convert_rotation(values.data() + wf * f, c, from, fo, to, to_o);
      },
      [&](std::size_t f, std::size_t c, const Vec& out) {
        expect(out.size() == c * wt, "wrong output size");
        for (std::size_t i = 0; i < c; ++i) {
          const double* row = out.data() + wt * i;
          expect(all_finite(Vec(row, row + wt)), at("non-finite values", i, row, wt));
          if (to == ok::Representation::quaternion) {
            expect(is_unit(Q(row[0], row[1], row[2], row[3])), at("not unit", i, row, wt));
          }
          const Q want = row_quat(values.data() + wf * (f + i), from, fo);
          if (to == ok::Representation::axis_angle) {
            expect(std::abs(V(row[1], row[2], row[3]).norm() - 1.0) <= kUnitTol,
                   at("axis not unit", i, row, wt));
          }
          expect(angle_between(want, row_quat(row, to, to_o)) <= 1e-8,
                 at("converted to another orientation", i, row, wt));
        }
      });
}

void fuzz_fit_keys(Bytes& in, const Header& h) {
  const std::size_t m = h.count[0] % 33;
  ok::FitOptions opt;
  opt.representation = row_of(ok::kRepresentations, h.opt[0]).value;
  opt.order = order_of(h.opt[3]);
  static const double tolerances[] = {1e-6, 1e-4, 1e-2, 0.3};
  opt.tolerance = h.opt[1] & 1 ? in.value() : tolerances[(h.opt[1] >> 1) % 4];
  const std::size_t width = ok::channel_count(opt.representation);
  const Vec times = key_times(in, m, g_call.input);
  g_call.input = std::string(row_of(ok::kRepresentations, h.opt[0]).name) + ", " + g_call.input;
  dump("representation, order", std::string(row_of(ok::kRepresentations, h.opt[0]).name) + ", " +
                                    row_of(ok::kAxisOrders, h.opt[3]).name);
  dump("tolerance", &opt.tolerance, 1);
  const Vec values = rep_values(in, m, opt.representation);
  std::vector<uint8_t> flags[3];  // required, constant, candidate
  for (int f = 0; f < 3; ++f) {
    if (!(h.opt[2] & (1 << f))) continue;
    for (std::size_t i = 0; i < m; ++i) flags[f].push_back(in.byte() % 3 == 0);
    dump(f == 0   ? "required"
         : f == 1 ? "constant"
                  : "candidate",
         Vec(flags[f].begin(), flags[f].end()));
  }
  auto ptr = [&](int f) { return flags[f].empty() ? nullptr : flags[f].data(); };
  if ((h.opt[2] & 8) && m >= 2 && std::isfinite(times.back() - times.front())) {
    opt.min_spacing = (times.back() - times.front()) / 16.0;
    dump("min_spacing", &opt.min_spacing, 1);
  }
  ok::FitResult res;
  try {
    res = ok::fit_keys(times.data(), values.data(), m, ptr(0), ptr(1), ptr(2), opt);
  } catch (const ok::InputError& e) {
    rejected(e, {"times", "values", "tolerance"});
    return;
  }
  const std::size_t n = res.times.size();
  expect(n >= 1 && res.values.size() == n * width && res.handle_left.size() == 2 * n * width &&
             res.handle_right.size() == 2 * n * width && res.constant.size() == n,
         "result sizes differ");
  expect(res.times.front() == times.front() && res.times.back() == times.back(),
         "the fitted keys do not start and end with the samples");
  // The bound is finite and at most π: above the tolerance only where a check step cannot be
  // fitted even at the minimum interval (tests/python/test_fit.py measures it).
  expect(std::isfinite(res.max_error) && res.max_error >= 0.0 && res.max_error <= ok::kPi<double>,
         "max_error " + std::to_string(res.max_error) + " not finite within [0, pi]");
  std::size_t next = 0;  // keys in order: samples (the same orientation) or midpoints between
  for (std::size_t k = 0; k < n; ++k) {
    expect(k == 0 || res.times[k] > res.times[k - 1],
           at("key times not increasing", k, &res.times[k], 1));
    while (next < m && times[next] < res.times[k]) ++next;
    expect(next < m, at("key time beyond the samples", k, &res.times[k], 1));
    if (times[next] != res.times[k]) continue;
    const Q want = ok::quat_of_values(values.data(), opt.representation, opt.order, "values", next);
    const Q got = ok::quat_of_values(res.values.data(), opt.representation, opt.order, "values", k);
    expect(angle_between(want, got) <= 1e-6,
           at("key values are not the sample's orientation", k, &res.values[width * k], width));
  }
  auto is_required = [&](std::size_t i) {
    return i == 0 || i + 1 == m || (ptr(0) != nullptr && flags[0][i]) ||
           (ptr(1) != nullptr && flags[1][i]);
  };
  for (std::size_t i = 0; i < m; ++i) {
    if (is_required(i)) {
      expect(std::binary_search(res.times.begin(), res.times.end(), times[i]),
             at("required sample is not a key", i, &times[i], 1));
    }
  }
  // Keys closer than min_spacing: only two required ones.
  for (std::size_t k = 1; k < n; ++k) {
    if (res.times[k] - res.times[k - 1] >= opt.min_spacing) continue;
    const auto a = std::lower_bound(times.begin(), times.end(), res.times[k - 1]);
    const auto b = std::lower_bound(times.begin(), times.end(), res.times[k]);
    const bool both = a != times.end() && *a == res.times[k - 1] && b != times.end() &&
                      *b == res.times[k] &&
                      is_required(static_cast<std::size_t>(a - times.begin())) &&
                      is_required(static_cast<std::size_t>(b - times.begin()));
    expect(both, at("keys closer than min_spacing", k, &res.times[k], 1));
  }
  expect(all_finite(res.handle_left) && all_finite(res.handle_right), "non-finite handles");
}

struct Entry {
  const char* name;
  void (*run)(Bytes&, const Header&);
};

const Entry kEntries[] = {
    {"quat_multiply", fuzz_quat_multiply},
    {"quat_inverse", fuzz_quat_inverse},
    {"quat_normalize", fuzz_quat_normalize},
    {"quat_rotate", fuzz_quat_rotate},
    {"quat_from_matrix", fuzz_quat_from_matrix},
    {"matrix_from_quat", fuzz_matrix_from_quat},
    {"quat_from_angles", fuzz_quat_from_angles},
    {"angles_from_quat", fuzz_angles_from_quat},
    {"quat_from_axis_angle", fuzz_quat_from_axis_angle},
    {"axis_angle_from_quat", fuzz_axis_angle_from_quat},
    {"quat_from_expmap", fuzz_quat_from_expmap},
    {"expmap_from_quat", fuzz_expmap_from_quat},
    {"slerp", [](Bytes& in, const Header& h) { fuzz_slerp_nlerp(in, h, false); }},
    {"nlerp", [](Bytes& in, const Header& h) { fuzz_slerp_nlerp(in, h, true); }},
    {"quat_make_continuous", fuzz_quat_make_continuous},
    {"interpolate", fuzz_interpolate},
    {"interpolate_linear", fuzz_interpolate_linear},
    {"interpolate_axis_angle", fuzz_interpolate_axis_angle},
    {"orthonormalize", fuzz_orthonormalize},
    {"bake_sample_times", fuzz_bake_sample_times},
    {"bake_rotation", fuzz_bake_rotation},
    {"convert_rotation", fuzz_convert_rotation},
    {"fit_keys", fuzz_fit_keys},
};
constexpr std::size_t kEntryCount = sizeof(kEntries) / sizeof(kEntries[0]);

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* path = std::getenv("ORIENTKIT_FUZZ_STATS")) {
    g_stats_path = path;
    const std::size_t p = g_stats_path.find("%p");
    if (p != std::string::npos) g_stats_path.replace(p, 2, std::to_string(getpid()));
  }
  const char* verbose = std::getenv("ORIENTKIT_FUZZ_VERBOSE");
  g_verbose = verbose != nullptr && std::string(verbose) == "1";
  std::atexit(print_stats);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const Entry& entry = kEntries[in.byte() % kEntryCount];
  Header h{};
  for (uint8_t& b : h.opt) b = in.byte();
  for (uint8_t& b : h.count) b = in.byte();
  g_call = Call{entry.name, "", kValid};
  if (g_verbose) std::fprintf(stderr, "%s:\n", entry.name);
  entry.run(in, h);
  const char* cls = in.nonfinite ? "NaN/inf" : in.extreme ? "extreme magnitudes" : "ordinary";
  ++g_stats[std::string(entry.name) + "|" + g_call.input + " · " + cls][g_call.outcome];
  return 0;
}
