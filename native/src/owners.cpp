// orientkit — many owners in one call: the offsets, the loops over owners and their errors.
#include "orientkit/owners.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <thread>
#include <utility>

namespace orientkit::owners {
namespace {

template <class T>
void append(std::vector<T>& to, const std::vector<T>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

/// The caller's layout of `o` (sizes of start, end and stepped), a programming error if wrong.
void check_layout(const BakeOwners& o) {
  if (o.offsets.size() < 2) throw std::invalid_argument("BakeOwners: no owner");
  const std::size_t n = o.count();
  const std::size_t k = o.offsets.back();
  if ((!o.start.empty() && o.start.size() != n) || (!o.end.empty() && o.end.size() != n) ||
      (!o.stepped.empty() && o.stepped.size() != k - n)) {
    throw std::invalid_argument("BakeOwners: start, end or stepped of the wrong size");
  }
}

std::size_t keys_of(const BakeOwners& o, std::size_t j) { return o.offsets[j + 1] - o.offsets[j]; }

const uint8_t* stepped_of(const BakeOwners& o, std::size_t j) {
  return o.stepped.empty() ? nullptr : o.stepped.data() + (o.offsets[j] - j);
}

/// `options` with owner j's range.
BakeOptions options_of(const BakeOwners& o, const double* key_times, std::size_t j,
                       BakeOptions options) {
  options.start = o.start.empty() ? key_times[o.offsets[j]] : o.start[j];
  options.end = o.end.empty() ? key_times[o.offsets[j + 1] - 1] : o.end[j];
  return options;
}

/// Where owner j's rows of `argument` start (curve_offsets: of curve_values, if given).
std::optional<std::size_t> bake_row_base(const BakeOwners& o, const std::string& argument,
                                         std::size_t j, const std::size_t* curve_offsets) {
  if (argument == "key_times" || argument == "key_values") return o.offsets[j];
  if (argument == "stepped") return o.offsets[j] - j;
  if (argument == "curve_values" && curve_offsets) return curve_offsets[j];
  if ((argument == "start" || argument == "end") && o.range_per_owner) return j;
  return std::nullopt;
}

}  // namespace

unsigned thread_count(int requested, std::size_t owners, std::size_t rows,
                      std::size_t rows_per_thread) {
  const std::size_t most = std::max<std::size_t>(owners, 1);
  if (requested > 0)
    return static_cast<unsigned>(std::min(static_cast<std::size_t>(requested), most));
  // At most one thread per rows_per_thread rows and per owner: for a small call that is one,
  // found without asking the environment or the system (which reads a file for the count).
  const std::size_t cap = std::min(most, std::max<std::size_t>(rows / rows_per_thread, 1));
  if (cap == 1) return 1;
  std::size_t threads = 0;
  if (const char* env = std::getenv("ORIENTKIT_THREADS")) {
    char* end = nullptr;
    const long value = std::strtol(env, &end, 10);
    if (end != env && *end == '\0' && value > 0) threads = static_cast<std::size_t>(value);
  }
  if (threads == 0) {
    static const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
    threads = hardware;
  }
  threads = std::min(threads, cap);
  return static_cast<unsigned>(threads);
}

InputError offsets_shape_error() {
  return InputError("offsets",
                    "offsets must be an integer array of shape (O + 1,) with O >= 1 owners");
}

std::vector<std::size_t> check_offsets(const std::int64_t* offsets, std::size_t n, std::size_t rows,
                                       const char* rows_name) {
  if (n < 2) throw offsets_shape_error();
  std::vector<std::size_t> out(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::int64_t x = offsets[j];
    const std::int64_t before = j ? offsets[j - 1] : 0;
    if (j == 0 && x != 0) {
      throw InputError("offsets", 0, "the first offset must be 0, got " + std::to_string(x));
    }
    if (j > 0 && x <= before) {
      throw InputError("offsets", j,
                       "offsets must increase by at least 1 (every owner has a row), got " +
                           std::to_string(before) + " then " + std::to_string(x));
    }
    out[j] = static_cast<std::size_t>(x);
  }
  if (out.back() != rows) {
    throw InputError("offsets", n - 1,
                     "the last offset must be the " + std::to_string(rows) + " rows of " +
                         rows_name + ", got " + std::to_string(out.back()));
  }
  return out;
}

InputError owner_error(const InputError& e, std::size_t owner,
                       std::optional<std::size_t> row_base) {
  InputError out = row_base && e.has_index()
                       ? InputError(e.argument(), *row_base + e.index(), e.what())
                       : InputError(e.argument(), e.what());
  out.set_owner(owner);
  out.set_function(e.function());
  return out;
}

SampleTimes bake_sample_times(const double* key_times, const BakeOwners& owners,
                              const BakeOptions& options) {
  check_layout(owners);
  SampleTimes all;
  all.offsets.assign(1, 0);
  for_each_owner(
      owners.count(),
      [&](std::size_t j) {
        const std::vector<double> s = orientkit::bake_sample_times(
            key_times + owners.offsets[j], keys_of(owners, j), stepped_of(owners, j),
            options_of(owners, key_times, j, options));
        append(all.times, s);
        all.offsets.push_back(all.times.size());
      },
      [&](const std::string& argument, std::size_t j) {
        return bake_row_base(owners, argument, j, nullptr);
      });
  return all;
}

BakeResult bake_rotation(const double* key_times, const double* key_values,
                         const BakeOwners& owners, const BakeOptions& options,
                         const double* curve_values, const std::size_t* curve_offsets,
                         int threads) {
  check_layout(owners);
  if (curve_values && !curve_offsets) {
    throw std::invalid_argument("bake_rotation: curve_values without curve_offsets");
  }
  const std::size_t w = channel_count(options.representation), n = owners.count();
  const auto row_base = [&](const std::string& argument, std::size_t j) {
    return bake_row_base(owners, argument, j, curve_values ? curve_offsets : nullptr);
  };
  const auto curve_of = [&](std::size_t j) {
    return curve_values ? curve_values + curve_offsets[j] * w : nullptr;
  };
  // First every owner's sample times: they size the result, and each owner's bake writes its
  // own rows of it.
  BakeResult all;
  try {
    SampleTimes times = bake_sample_times(key_times, owners, options);
    all.times = std::move(times.times);
    all.offsets = std::move(times.offsets);
  } catch (const InputError& e) {
    // The owners run in order: a lower owner's failing bake is the error raised.
    for_each_owner(
        e.owner(),
        [&](std::size_t j) {
          orientkit::bake_rotation(
              key_times + owners.offsets[j], key_values + owners.offsets[j] * w, keys_of(owners, j),
              stepped_of(owners, j), options_of(owners, key_times, j, options), curve_of(j));
        },
        row_base);
    throw;
  }
  const std::size_t s = all.times.size();
  all.values.resize(s * w);
  all.constant.resize(s);
  for_each_owner_threaded(
      n, thread_count(threads, n, s, kBakeSamplesPerThread),
      [&](std::size_t j) {
        const std::size_t first = all.offsets[j];
        orientkit::bake_rotation_into(
            key_times + owners.offsets[j], key_values + owners.offsets[j] * w, keys_of(owners, j),
            stepped_of(owners, j), options_of(owners, key_times, j, options), curve_of(j),
            &all.times[first], all.offsets[j + 1] - first, &all.values[first * w],
            &all.constant[first]);
      },
      row_base);
  return all;
}

FitResult fit_keys(const double* times, const double* values,
                   const std::vector<std::size_t>& offsets, const uint8_t* required,
                   const uint8_t* constant, const uint8_t* candidate, const FitOptions& options,
                   int threads) {
  if (offsets.size() < 2) throw std::invalid_argument("fit_keys: no curve");
  const std::size_t w = channel_count(options.representation);
  const std::size_t curves = offsets.size() - 1;
  const auto flags_of = [&](const uint8_t* f, std::size_t j) {
    return f ? f + offsets[j] : nullptr;
  };
  std::vector<orientkit::FitResult> parts(curves);
  for_each_owner_threaded(
      curves, thread_count(threads, curves, offsets.back()),
      [&](std::size_t j) {
        parts[j] = orientkit::fit_keys(times + offsets[j], values + offsets[j] * w,
                                       offsets[j + 1] - offsets[j], flags_of(required, j),
                                       flags_of(constant, j), flags_of(candidate, j), options);
      },
      [&](const std::string& argument, std::size_t j) -> std::optional<std::size_t> {
        if (argument == "times" || argument == "values" || argument == "required" ||
            argument == "constant" || argument == "candidate") {
          return offsets[j];
        }
        return std::nullopt;
      });
  FitResult all;
  all.offsets.assign(1, 0);
  all.max_errors.reserve(curves);
  for (std::size_t j = 0; j < curves; ++j) {
    orientkit::FitResult& r = parts[j];
    all.max_errors.push_back(r.max_error);
    if (j == 0) {
      static_cast<orientkit::FitResult&>(all) = std::move(r);
    } else {
      append(all.times, r.times);
      append(all.values, r.values);
      append(all.constant, r.constant);
      append(all.handle_left, r.handle_left);
      append(all.handle_right, r.handle_right);
      all.max_error = std::max(all.max_error, r.max_error);
    }
    all.offsets.push_back(all.times.size());
    r = orientkit::FitResult();
  }
  return all;
}

SlerpKeysResult slerp_keys(const double* times, const double* quats,
                           const std::vector<std::size_t>& offsets, const uint8_t* slerp,
                           const uint8_t* keep_sign, const SlerpKeysOptions& options) {
  if (offsets.size() < 2) throw std::invalid_argument("slerp_keys: no owner");
  const auto flags_of = [&](const uint8_t* f, std::size_t j) {
    return f ? f + offsets[j] : nullptr;
  };
  SlerpKeysResult all;
  all.offsets.assign(1, 0);
  all.in_offsets = offsets;
  for_each_owner(
      offsets.size() - 1,
      [&](std::size_t j) {
        orientkit::SlerpKeysResult r = orientkit::slerp_keys(
            times + offsets[j], quats + 4 * offsets[j], offsets[j + 1] - offsets[j],
            flags_of(slerp, j), flags_of(keep_sign, j), options);
        if (j == 0) {
          static_cast<orientkit::SlerpKeysResult&>(all) = std::move(r);
        } else {
          append(all.times, r.times);
          append(all.values, r.values);
          append(all.source, r.source);
          append(all.slerp, r.slerp);
          append(all.handle_left, r.handle_left);
          append(all.handle_right, r.handle_right);
          append(all.free_left, r.free_left);
          append(all.free_right, r.free_right);
          append(all.flipped, r.flipped);
          append(all.segment_error, r.segment_error);
        }
        all.offsets.push_back(all.times.size());
      },
      [&](const std::string& argument, std::size_t j) -> std::optional<std::size_t> {
        if (argument == "key_times" || argument == "key_quats" || argument == "slerp" ||
            argument == "keep_sign") {
          return offsets[j];
        }
        return std::nullopt;
      });
  return all;
}

}  // namespace orientkit::owners
