// Many owners in one call (native/src/owners.cpp): the offsets' checks and messages, each owner's
// rows of every argument, each owner's result bit for bit its one-owner call's, and an owner's
// error with the owner and its row in the argument as passed.
#include "orientkit/owners.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <optional>
#include <random>

#include "test_support.hpp"

namespace {

using namespace orientkit;
using oktest::error_of;

/// Equal bit for bit (a -0.0 is not a 0.0).
template <class T>
bool same_bits(const T* a, const T* b, std::size_t n) {
  return n == 0 || std::memcmp(a, b, n * sizeof(T)) == 0;
}

template <class T>
::testing::AssertionResult rows_are(const std::vector<T>& all, std::size_t first, std::size_t end,
                                    std::size_t width, const std::vector<T>& one) {
  if ((end - first) * width != one.size()) {
    return ::testing::AssertionFailure()
           << (end - first) * width << " values in the rows, " << one.size() << " in one call";
  }
  if (!same_bits(all.data() + first * width, one.data(), one.size())) {
    return ::testing::AssertionFailure() << "the rows differ from the one-owner call";
  }
  return ::testing::AssertionSuccess();
}

// --- offsets ------------------------------------------------------------------------------------

struct BadOffsets {
  std::vector<std::int64_t> offsets;
  std::optional<std::size_t> index;
  const char* message;
};

TEST(Offsets, AreSizesFromZeroToTheRows) {
  const std::vector<std::int64_t> offsets{0, 3, 7, 8};
  EXPECT_EQ(owners::check_offsets(offsets.data(), offsets.size(), 8, "key_times"),
            (std::vector<std::size_t>{0, 3, 7, 8}));
  const std::vector<std::int64_t> one{0, 1};
  EXPECT_EQ(owners::check_offsets(one.data(), one.size(), 1, "times"),
            (std::vector<std::size_t>{0, 1}));
}

TEST(Offsets, NameTheFirstBadValueWithItsMessage) {
  const std::vector<BadOffsets> cases{
      {{0}, std::nullopt, "offsets must be an integer array of shape (O + 1,) with O >= 1 owners"},
      {{}, std::nullopt, "offsets must be an integer array of shape (O + 1,) with O >= 1 owners"},
      {{1, 3, 8}, 0, "the first offset must be 0, got 1"},
      {{-1, 3, 8}, 0, "the first offset must be 0, got -1"},
      {{1, 1, 9}, 0, "the first offset must be 0, got 1"},
      {{0, 3, 3, 8},
       2,
       "offsets must increase by at least 1 (every owner has a row), got 3 then 3"},
      {{0, 5, 3, 8},
       2,
       "offsets must increase by at least 1 (every owner has a row), got 5 then 3"},
      {{0, -2, 8}, 1, "offsets must increase by at least 1 (every owner has a row), got 0 then -2"},
      {{0, 3, 7}, 2, "the last offset must be the 8 rows of key_times, got 7"},
      {{0, 3, 9}, 2, "the last offset must be the 8 rows of key_times, got 9"},
  };
  for (const BadOffsets& c : cases) {
    const auto e = error_of(
        [&] { owners::check_offsets(c.offsets.data(), c.offsets.size(), 8, "key_times"); });
    ASSERT_TRUE(e.has_value()) << c.message;
    EXPECT_EQ(e->argument(), "offsets");
    EXPECT_EQ(e->has_index(), c.index.has_value()) << c.message;
    if (c.index) {
      EXPECT_EQ(e->index(), *c.index) << c.message;
    }
    EXPECT_FALSE(e->has_owner());
    EXPECT_STREQ(e->what(), c.message);
  }
  const std::vector<std::int64_t> short_of{0, 3};
  const auto e = error_of([&] { owners::check_offsets(short_of.data(), 2, 6, "times"); });
  ASSERT_TRUE(e.has_value());
  EXPECT_STREQ(e->what(), "the last offset must be the 6 rows of times, got 3");
  EXPECT_STREQ(owners::offsets_shape_error().what(),
               "offsets must be an integer array of shape (O + 1,) with O >= 1 owners");
  EXPECT_FALSE(owners::offsets_shape_error().has_index());
}

// --- owner errors -------------------------------------------------------------------------------

TEST(OwnerError, CountsTheIndexInTheArgumentsRowsAndNamesTheOwner) {
  InputError one("key_values", 2, "zero quaternion");
  one.set_function("bake_rotation");
  const InputError at = owners::owner_error(one, 1, 3);
  EXPECT_EQ(at.argument(), "key_values");
  ASSERT_TRUE(at.has_index());
  EXPECT_EQ(at.index(), 5u);
  ASSERT_TRUE(at.has_owner());
  EXPECT_EQ(at.owner(), 1u);
  EXPECT_STREQ(at.what(), "zero quaternion");
  EXPECT_EQ(at.function(), "bake_rotation");
  // An argument without rows (step, tolerance) keeps the owner alone.
  const InputError step = owners::owner_error(InputError("step", 0, "bad step"), 2, std::nullopt);
  EXPECT_EQ(step.argument(), "step");
  EXPECT_FALSE(step.has_index());
  EXPECT_EQ(step.owner(), 2u);
  const InputError whole = owners::owner_error(InputError("key_times", "no keys"), 0, 4);
  EXPECT_FALSE(whole.has_index());
  EXPECT_TRUE(whole.has_owner());
  EXPECT_EQ(whole.owner(), 0u);
}

TEST(OwnerError, ForEachOwnerStopsAtTheFirstOwnersError) {
  std::vector<std::size_t> ran;
  const auto e = error_of([&] {
    owners::for_each_owner(
        4,
        [&](std::size_t j) {
          ran.push_back(j);
          if (j >= 2) throw InputError("x", 1, "bad");
        },
        [](const std::string& argument, std::size_t j) -> std::optional<std::size_t> {
          if (argument == "x") return 10 * j;
          return std::nullopt;
        });
  });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(ran, (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(e->owner(), 2u);
  EXPECT_EQ(e->index(), 21u);
}

TEST(OwnerError, TheThreadedLoopRunsEveryOwnerOnceAndReportsTheLowestOwnersError) {
  for (unsigned threads : {1u, 2u, 3u, 8u}) {
    std::vector<int> runs(50, 0);
    owners::for_each_owner_threaded(
        runs.size(), threads, [&](std::size_t j) { ++runs[j]; },
        [](const std::string&, std::size_t) -> std::optional<std::size_t> { return std::nullopt; });
    EXPECT_EQ(runs, std::vector<int>(50, 1)) << threads << " threads";
    // Owners 7 and 30 fail: owner 7's error, as the one-thread loop reports it.
    std::vector<int> ran(50, 0);
    const auto e = error_of([&] {
      owners::for_each_owner_threaded(
          ran.size(), threads,
          [&](std::size_t j) {
            ++ran[j];
            if (j == 7 || j == 30) throw InputError("x", j, "bad");
          },
          [](const std::string& argument, std::size_t j) -> std::optional<std::size_t> {
            if (argument == "x") return 100 * j;
            return std::nullopt;
          });
    });
    ASSERT_TRUE(e.has_value()) << threads << " threads";
    EXPECT_EQ(e->owner(), 7u);
    EXPECT_EQ(e->index(), 707u);
    for (std::size_t j = 0; j <= 7; ++j) EXPECT_EQ(ran[j], 1) << "owner " << j;
  }
}

TEST(OwnerError, ThreadCountIsTheRequestOrOnePerOwnerAndRowsAtMost) {
  EXPECT_EQ(owners::thread_count(3, 10, 5), 3u);
  EXPECT_EQ(owners::thread_count(8, 2, 1 << 20), 2u);
  EXPECT_EQ(owners::thread_count(0, 1, 1 << 20), 1u);
  EXPECT_EQ(owners::thread_count(0, 100, owners::kRowsPerThread - 1), 1u);
  EXPECT_EQ(owners::thread_count(0, 100, owners::kBakeSamplesPerThread - 1,
                                 owners::kBakeSamplesPerThread),
            1u);
  EXPECT_GE(owners::thread_count(0, 100, 1 << 20), 1u);
}

// --- bakes of many owners -----------------------------------------------------------------------

/// Keys of `n` owners laid out back to back: 2 to 5 keys each at random increasing times (owners
/// may start before the owner before ends), values in `rep` (quaternions not unit, signs random).
struct Keys {
  std::vector<double> times, values;
  std::vector<std::size_t> offsets{0};
  std::vector<uint8_t> stepped;  // K - O flags
};

Keys owners_keys(std::mt19937& rng, Representation rep, std::size_t n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), gap(0.3, 4.0);
  std::uniform_int_distribution<int> count(2, 5), coin(0, 3);
  Keys k;
  const std::size_t w = channel_count(rep);
  for (std::size_t j = 0; j < n; ++j) {
    const int m = count(rng);
    double t = 5.0 * u(rng);
    for (int i = 0; i < m; ++i) {
      k.times.push_back(t);
      t += gap(rng);
      for (std::size_t c = 0; c < w; ++c) k.values.push_back(2.0 * u(rng));
      if (rep == Representation::quaternion) k.values[k.values.size() - 4] += 1.5;
      if (rep == Representation::axis_angle) k.values[k.values.size() - 4] *= 2.0;
      if (i > 0) k.stepped.push_back(coin(rng) == 0 ? 1 : 0);
    }
    k.offsets.push_back(k.times.size());
  }
  return k;
}

owners::BakeOwners bake_owners(const Keys& k) {
  owners::BakeOwners o;
  o.offsets = k.offsets;
  o.stepped = k.stepped;
  return o;
}

/// Owner j's one-owner options, as a call without offsets would take them.
BakeOptions one_owner(const Keys& k, const owners::BakeOwners& o, std::size_t j, BakeOptions opt) {
  opt.start = o.start.empty() ? k.times[k.offsets[j]] : o.start[j];
  opt.end = o.end.empty() ? k.times[k.offsets[j + 1] - 1] : o.end[j];
  return opt;
}

const uint8_t* stepped_of(const Keys& k, std::size_t j) {
  return k.stepped.data() + (k.offsets[j] - j);
}

class OwnersBake : public ::testing::TestWithParam<Representation> {};

TEST_P(OwnersBake, EachOwnersSamplesAreItsOneOwnerBake) {
  const Representation rep = GetParam();
  const std::size_t w = channel_count(rep);
  std::mt19937 rng(7);
  for (const BakeMethod method : {BakeMethod::slerp, BakeMethod::squad, BakeMethod::euler}) {
    const Keys k = owners_keys(rng, rep, 5);
    owners::BakeOwners o = bake_owners(k);
    BakeOptions opt;
    opt.representation = rep;
    opt.order = AxisOrder{{2, 0, 1}};
    opt.method = method;
    opt.step = 0.5;
    const owners::SampleTimes at = owners::bake_sample_times(k.times.data(), o, opt);
    const owners::BakeResult all = owners::bake_rotation(k.times.data(), k.values.data(), o, opt);
    ASSERT_EQ(all.offsets.size(), 6u);
    EXPECT_EQ(all.offsets, at.offsets);
    EXPECT_EQ(all.offsets.back(), all.times.size());
    EXPECT_EQ(all.values.size(), all.times.size() * w);
    for (std::size_t j = 0; j < 5; ++j) {
      const double* t = k.times.data() + k.offsets[j];
      const std::size_t n = k.offsets[j + 1] - k.offsets[j];
      const BakeOptions mine = one_owner(k, o, j, opt);
      const std::vector<double> times = bake_sample_times(t, n, stepped_of(k, j), mine);
      const orientkit::BakeResult one =
          bake_rotation(t, k.values.data() + k.offsets[j] * w, n, stepped_of(k, j), mine);
      const std::size_t a = all.offsets[j], b = all.offsets[j + 1];
      EXPECT_TRUE(rows_are(at.times, a, b, 1, times)) << j;
      EXPECT_TRUE(rows_are(all.times, a, b, 1, one.times)) << j;
      EXPECT_TRUE(rows_are(all.values, a, b, w, one.values)) << j;
      EXPECT_TRUE(rows_are(all.constant, a, b, 1, one.constant)) << j;
      EXPECT_EQ(all.times[a], t[0]);  // no range: each owner's own keys
      EXPECT_EQ(all.times[b - 1], t[n - 1]);
    }
    // Curves at the samples (here the bake itself), owner j's from its first sample row, give
    // each owner's timing-'keys' bake.
    const owners::BakeResult timed = owners::bake_rotation(k.times.data(), k.values.data(), o, opt,
                                                           all.values.data(), at.offsets.data());
    for (std::size_t j = 0; j < 5; ++j) {
      const double* t = k.times.data() + k.offsets[j];
      const std::size_t n = k.offsets[j + 1] - k.offsets[j];
      const orientkit::BakeResult one =
          bake_rotation(t, k.values.data() + k.offsets[j] * w, n, stepped_of(k, j),
                        one_owner(k, o, j, opt), all.values.data() + at.offsets[j] * w);
      EXPECT_TRUE(rows_are(timed.values, timed.offsets[j], timed.offsets[j + 1], w, one.values));
    }
  }
}

TEST_P(OwnersBake, PerOwnerRangesAreEachOwnersRange) {
  const Representation rep = GetParam();
  const std::size_t w = channel_count(rep);
  std::mt19937 rng(11);
  const Keys k = owners_keys(rng, rep, 4);
  owners::BakeOwners o = bake_owners(k);
  o.stepped.clear();  // none stepped
  o.range_per_owner = true;
  for (std::size_t j = 0; j < 4; ++j) {
    o.start.push_back(k.times[k.offsets[j]] - 1.25 * static_cast<double>(j));
    o.end.push_back(k.times[k.offsets[j + 1] - 1] + 0.75);
  }
  BakeOptions opt;
  opt.representation = rep;
  opt.step = 0.25;
  const owners::BakeResult all = owners::bake_rotation(k.times.data(), k.values.data(), o, opt);
  for (std::size_t j = 0; j < 4; ++j) {
    const std::size_t a = all.offsets[j], b = all.offsets[j + 1];
    EXPECT_EQ(all.times[a], o.start[j]);
    EXPECT_EQ(all.times[b - 1], o.end[j]);
    const orientkit::BakeResult one =
        bake_rotation(k.times.data() + k.offsets[j], k.values.data() + k.offsets[j] * w,
                      k.offsets[j + 1] - k.offsets[j], nullptr, one_owner(k, o, j, opt));
    EXPECT_TRUE(rows_are(all.values, a, b, w, one.values)) << j;
  }
}

INSTANTIATE_TEST_SUITE_P(Representations, OwnersBake,
                         ::testing::Values(Representation::quaternion, Representation::axis_angle,
                                           Representation::fixed, Representation::euler),
                         [](const auto& info) { return std::string(name_of(info.param)); });

TEST(OwnersBake, AnOwnersErrorIsAtItsRowInTheArgumentAsPassed) {
  // Owners of 3, 4 and 1 keys (rows 0, 3 and 7).
  const std::vector<double> times{0.0, 1.0, 2.0, 10.0, 11.0, 12.0, 13.0, 20.0};
  std::vector<double> values;
  for (int i = 0; i < 8; ++i) values.insert(values.end(), {0.0, 1.0, 0.0, 0.0});
  owners::BakeOwners o;
  o.offsets = {0, 3, 7, 8};
  const BakeOptions opt;

  std::vector<double> bad = values;
  std::fill(bad.begin() + 5 * 4, bad.begin() + 6 * 4, 0.0);
  auto e = error_of([&] { owners::bake_rotation(times.data(), bad.data(), o, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "key_values");
  EXPECT_EQ(e->index(), 5u);
  EXPECT_EQ(e->owner(), 1u);
  EXPECT_STREQ(e->what(), "zero quaternion");

  // Owner 2 starts before owner 1 ends: only its own rows must increase.
  const std::vector<double> late{0.0, 1.0, 2.0, 10.0, 11.0, 12.0, 13.0, -5.0, -6.0};
  std::vector<double> late_values = values;
  late_values.insert(late_values.end(), {0.0, 1.0, 0.0, 0.0});
  owners::BakeOwners lo;
  lo.offsets = {0, 3, 7, 9};
  e = error_of([&] { owners::bake_sample_times(late.data(), lo, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "key_times");
  EXPECT_EQ(e->index(), 8u);
  EXPECT_EQ(e->owner(), 2u);

  // curve_values: the owners' samples concatenated, owner 1's from its first sample row.
  const owners::SampleTimes at = owners::bake_sample_times(times.data(), o, opt);
  ASSERT_EQ(at.offsets, (std::vector<std::size_t>{0, 3, 7, 8}));
  std::vector<double> curves(at.times.size() * 4, 0.5);
  curves[4 * 4 + 2] = std::numeric_limits<double>::quiet_NaN();
  e = error_of([&] {
    owners::bake_rotation(times.data(), values.data(), o, opt, curves.data(), at.offsets.data());
  });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "curve_values");
  EXPECT_EQ(e->index(), 4u);
  EXPECT_EQ(e->owner(), 1u);

  // A range given per owner: the owner's row; otherwise (and for step) the owner alone.
  owners::BakeOwners ranged = o;
  ranged.end = {5.0, 5.0, 30.0};  // owner 1's end (5) is before its start (its first key, 10)
  ranged.range_per_owner = true;
  e = error_of([&] { owners::bake_sample_times(times.data(), ranged, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "end");
  EXPECT_EQ(e->index(), 1u);
  EXPECT_EQ(e->owner(), 1u);
  ranged.range_per_owner = false;  // one end for every owner
  ranged.end = {5.0, 5.0, 5.0};
  e = error_of([&] { owners::bake_sample_times(times.data(), ranged, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_FALSE(e->has_index());
  EXPECT_EQ(e->owner(), 1u);
  BakeOptions backwards = opt;
  backwards.step = -1.0;
  e = error_of([&] { owners::bake_rotation(times.data(), values.data(), o, backwards); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "step");
  EXPECT_FALSE(e->has_index());
  EXPECT_EQ(e->owner(), 0u);
}

TEST(OwnersBake, SteppedFlagsAreEachOwnersSegments) {
  // Owner 1's segments are flags 2..4 (K - O layout): stepping its middle segment holds its key.
  const std::vector<double> times{0.0, 1.0, 2.0, 10.0, 11.0, 12.0, 13.0, 20.0};
  std::vector<double> values;
  for (int i = 0; i < 8; ++i) values.insert(values.end(), {1.0, 0.1 * i, 0.0, 0.0});
  owners::BakeOwners o;
  o.offsets = {0, 3, 7, 8};
  o.stepped = {0, 0, 0, 1, 0};
  BakeOptions opt;
  opt.step = 0.5;
  const owners::BakeResult all = owners::bake_rotation(times.data(), values.data(), o, opt);
  const uint8_t one_flags[] = {0, 1, 0};
  BakeOptions mine = opt;
  mine.start = 10.0;
  mine.end = 13.0;
  const orientkit::BakeResult one =
      bake_rotation(times.data() + 3, values.data() + 12, 4, one_flags, mine);
  EXPECT_NE(std::find(one.constant.begin(), one.constant.end(), 1), one.constant.end());
  EXPECT_TRUE(rows_are(all.values, all.offsets[1], all.offsets[2], 4, one.values));
  EXPECT_TRUE(rows_are(all.constant, all.offsets[1], all.offsets[2], 1, one.constant));
}

// --- fits of many curves ------------------------------------------------------------------------

TEST(OwnersFit, EachCurvesKeysAreItsOneCurveFit) {
  std::mt19937 rng(3);
  for (const Representation rep : {Representation::quaternion, Representation::euler}) {
    const std::size_t w = channel_count(rep);
    const Keys k = owners_keys(rng, rep, 4);
    owners::BakeOwners o = bake_owners(k);
    BakeOptions bake;
    bake.representation = rep;
    bake.step = 0.25;
    const owners::BakeResult baked =
        owners::bake_rotation(k.times.data(), k.values.data(), o, bake);
    std::vector<uint8_t> required(baked.times.size(), 0);
    std::bernoulli_distribution sometimes(0.05);
    for (uint8_t& r : required) r = sometimes(rng) ? 1 : 0;
    FitOptions opt;
    opt.representation = rep;
    opt.tolerance = 1e-3;
    opt.min_spacing = 0.01;
    const owners::FitResult all =
        owners::fit_keys(baked.times.data(), baked.values.data(), baked.offsets, required.data(),
                         baked.constant.data(), nullptr, opt);
    ASSERT_EQ(all.offsets.size(), 5u);
    ASSERT_EQ(all.max_errors.size(), 4u);
    EXPECT_EQ(all.offsets.back(), all.times.size());
    double largest = 0.0;
    for (std::size_t j = 0; j < 4; ++j) {
      const std::size_t first = baked.offsets[j], m = baked.offsets[j + 1] - first;
      const orientkit::FitResult one =
          fit_keys(baked.times.data() + first, baked.values.data() + first * w, m,
                   required.data() + first, baked.constant.data() + first, nullptr, opt);
      const std::size_t a = all.offsets[j], b = all.offsets[j + 1];
      EXPECT_TRUE(rows_are(all.times, a, b, 1, one.times)) << j;
      EXPECT_TRUE(rows_are(all.values, a, b, w, one.values)) << j;
      EXPECT_TRUE(rows_are(all.constant, a, b, 1, one.constant)) << j;
      EXPECT_TRUE(rows_are(all.handle_left, a, b, 2 * w, one.handle_left)) << j;
      EXPECT_TRUE(rows_are(all.handle_right, a, b, 2 * w, one.handle_right)) << j;
      EXPECT_TRUE(same_bits(&all.max_errors[j], &one.max_error, 1)) << j;
      largest = std::max(largest, one.max_error);
    }
    EXPECT_EQ(all.max_error, largest);
  }
}

TEST(OwnersFit, AnOwnersErrorIsAtItsRowOfTheSamples) {
  const std::vector<double> t{0.0, 1.0, 2.0, 0.0, 1.0, 1.0};
  std::vector<double> v;
  for (int i = 0; i < 6; ++i) v.insert(v.end(), {1.0, 0.0, 0.0, 0.0});
  FitOptions opt;
  opt.tolerance = 1e-3;
  auto e = error_of([&] {
    owners::fit_keys(t.data(), v.data(), {0, 3, 6}, nullptr, nullptr, nullptr, opt);
  });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "times");
  EXPECT_EQ(e->index(), 5u);
  EXPECT_EQ(e->owner(), 1u);
  EXPECT_STREQ(e->what(), "key times must be strictly increasing");
  opt.tolerance = 0.0;
  e = error_of([&] {
    owners::fit_keys(t.data(), v.data(), {0, 2, 6}, nullptr, nullptr, nullptr, opt);
  });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "tolerance");
  EXPECT_FALSE(e->has_index());
  EXPECT_EQ(e->owner(), 0u);
}

// --- slerp_keys ---------------------------------------------------------------------------------

/// k unit quaternions turning by up to 2.5 rad between keys, every other key in the other
/// hemisphere, at times 0, 3, 6, ...
void slerp_owner(std::mt19937& rng, std::size_t k, std::vector<double>& times,
                 std::vector<double>& quats) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t i = 0; i < k; ++i) {
    times.push_back(3.0 * double(i));
    double q[4] = {n(rng), n(rng), n(rng), n(rng)};
    const double s =
        (i % 2 ? -1.0 : 1.0) / std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double x : q) quats.push_back(s * x);
  }
}

TEST(OwnersSlerpKeys, EachOwnersKeysAreItsOneOwnerCall) {
  std::mt19937 rng(11);
  const std::vector<std::size_t> sizes{2, 5, 1, 7};
  std::vector<double> t, q;
  std::vector<std::size_t> offsets{0};
  for (std::size_t k : sizes) {
    slerp_owner(rng, k, t, q);
    offsets.push_back(t.size());
  }
  std::vector<uint8_t> slerp(t.size(), 1), keep(t.size(), 0);
  slerp[offsets[1] + 2] = 0;  // owner 1's segment 2 is not slerp and keeps its signs
  keep[offsets[1] + 2] = 1;
  for (double tolerance : {0.0, 1e-3}) {
    SlerpKeysOptions opt;
    opt.tolerance = tolerance;
    opt.min_spacing = 0.01;
    const owners::SlerpKeysResult all =
        owners::slerp_keys(t.data(), q.data(), offsets, slerp.data(), keep.data(), opt);
    ASSERT_EQ(all.offsets.size(), sizes.size() + 1);
    EXPECT_EQ(all.in_offsets, offsets);
    for (std::size_t j = 0; j < sizes.size(); ++j) {
      const std::size_t a = offsets[j], k = sizes[j];
      const SlerpKeysResult one =
          slerp_keys(t.data() + a, q.data() + 4 * a, k, slerp.data() + a, keep.data() + a, opt);
      const std::size_t b = all.offsets[j], e = all.offsets[j + 1];
      EXPECT_TRUE(rows_are(all.times, b, e, 1, one.times)) << j;
      EXPECT_TRUE(rows_are(all.values, b, e, 4, one.values)) << j;
      EXPECT_TRUE(rows_are(all.source, b, e, 1, one.source)) << j;
      EXPECT_TRUE(rows_are(all.slerp, b, e, 1, one.slerp)) << j;
      EXPECT_TRUE(rows_are(all.handle_left, b, e, 8, one.handle_left)) << j;
      EXPECT_TRUE(rows_are(all.handle_right, b, e, 8, one.handle_right)) << j;
      EXPECT_TRUE(rows_are(all.free_left, b, e, 1, one.free_left)) << j;
      EXPECT_TRUE(rows_are(all.free_right, b, e, 1, one.free_right)) << j;
      EXPECT_TRUE(rows_are(all.flipped, a, a + k, 1, one.flipped)) << j;
      EXPECT_TRUE(rows_are(all.segment_error, a - j, a - j + k - 1, 1, one.segment_error)) << j;
    }
    EXPECT_EQ(all.flipped.size(), t.size());
    EXPECT_EQ(all.segment_error.size(), t.size() - sizes.size());
  }
}

TEST(OwnersSlerpKeys, AnOwnersErrorIsAtItsRowOfTheKeys) {
  std::vector<double> t{0.0, 1.0, 0.0, 1.0, 2.0};
  std::vector<double> q;
  for (int i = 0; i < 5; ++i) q.insert(q.end(), {1.0, 0.0, 0.0, 0.0});
  q[4 * 3] = 0.0;  // owner 1's second key is zero
  auto e = error_of([&] {
    owners::slerp_keys(t.data(), q.data(), {0, 2, 5}, nullptr, nullptr, {});
  });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "key_quats");
  EXPECT_EQ(e->index(), 3u);
  EXPECT_EQ(e->owner(), 1u);
  EXPECT_STREQ(e->what(), "zero quaternion");
  t[4] = 1.0;
  e = error_of([&] { owners::slerp_keys(t.data(), q.data(), {0, 2, 5}, nullptr, nullptr, {}); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "key_times");
  EXPECT_EQ(e->index(), 4u);
  EXPECT_EQ(e->owner(), 1u);
  SlerpKeysOptions opt;
  opt.tolerance = -1.0;
  e = error_of([&] { owners::slerp_keys(t.data(), q.data(), {0, 2, 5}, nullptr, nullptr, opt); });
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->argument(), "tolerance");
  EXPECT_FALSE(e->has_index());
  EXPECT_EQ(e->owner(), 0u);
}

}  // namespace
