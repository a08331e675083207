// orientkit — many owners in one call: bake_sample_times, bake_rotation, fit_keys and slerp_keys
// over the
// keys (or samples) of many owners laid out back to back, each owner's result exactly its
// one-owner call's, concatenated.
//
// Offsets split every argument that has a row per key (or per sample) into owners: O owners are
// O + 1 offsets, 0 first, each at least 1 above the one before (every owner has a row), the row
// count last; owner j's rows are offsets[j]:offsets[j+1]. Arguments with fewer rows per owner say
// where owner j's rows start (stepped: one flag fewer per owner, so at offsets[j] - j). The
// results carry the same kind of offsets for their rows (owner j's samples or keys).
//
// An owner's error is its one-owner call's InputError with the owner set and the index counted
// in the argument's rows as the caller passed them (owner_error); an argument without rows (step,
// tolerance) keeps no index. The loops run owner 0 first and stop at the first error; the
// threaded loop (for_each_owner_threaded) reports the same error: that of the lowest owner.
//
// Threads: bake_rotation, fit_keys, refine_source_samples and convert_rotation_owners run their
// owners on thread_count threads, each owner computed alone into its own slot (bake_rotation: its
// own rows of the result) and the slots concatenated in owner order, so the result is
// bit-identical to one thread's for any thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "orientkit/bake.hpp"
#include "orientkit/fit.hpp"
#include "orientkit/names.hpp"
#include "orientkit/slerp_keys.hpp"

namespace orientkit::owners {

/// The offsets of `rows` rows (the rows of the argument `rows_name`, for the message), as sizes.
/// Throws InputError("offsets") for fewer than two values (no owner: offsets_shape_error), and
/// InputError("offsets", i) at the first value i that is not 0 (i = 0), not at least 1 above the
/// one before, or (the last) not `rows`.
std::vector<std::size_t> check_offsets(const std::int64_t* offsets, std::size_t n, std::size_t rows,
                                       const char* rows_name);

/// The InputError of offsets that are not an integer array of shape (O + 1,) with O >= 1 owners.
InputError offsets_shape_error();

/// Owner `owner`'s InputError `e` as the call of many owners reports it: the owner set, the
/// index `row_base + e.index()` where the argument has rows (row_base: where the owner's rows of
/// e.argument() start) and `e` has an index, no index otherwise.
InputError owner_error(const InputError& e, std::size_t owner, std::optional<std::size_t> row_base);

/// Runs body(j) for owners j = 0..owners-1; owner j's InputError is rethrown as owner_error with
/// row_base(argument, j), where owner j's rows of that argument start (nothing if it has none).
template <class Body, class RowBase>
void for_each_owner(std::size_t owners, Body&& body, RowBase&& row_base) {
  for (std::size_t j = 0; j < owners; ++j) {
    try {
      body(j);
    } catch (const InputError& e) {
      throw owner_error(e, j, row_base(e.argument(), j));
    }
  }
}

/// Rows (samples or keys) below which one more thread costs more than it saves: the default
/// thread count gives each thread at least this many.
constexpr std::size_t kRowsPerThread = 2048;
/// The same for bake_rotation, whose samples cost a few tens of nanoseconds each: below this
/// many per thread, starting a thread costs more than the samples it takes.
constexpr std::size_t kBakeSamplesPerThread = 16384;

/// The threads a many-owner call uses for `owners` owners of `rows` rows in all: `requested` if
/// above 0 (never more than the owners); otherwise the environment's ORIENTKIT_THREADS if it is
/// a positive integer, else the machine's hardware threads (counted once per process), at most
/// one per `rows_per_thread` rows and per owner, at least 1. ORIENTKIT_THREADS=1: every loop on
/// the calling thread.
unsigned thread_count(int requested, std::size_t owners, std::size_t rows,
                      std::size_t rows_per_thread = kRowsPerThread);

/// for_each_owner on `threads` threads (the calling thread one of them): body(j) runs once for
/// every owner below the first that fails and must touch only owner j's own results. Of the
/// owners that throw, the lowest's error is rethrown (InputError as owner_error with row_base,
/// anything else as it was), as for_each_owner would.
template <class Body, class RowBase>
void for_each_owner_threaded(std::size_t owners, unsigned threads, Body&& body,
                             RowBase&& row_base) {
  if (threads <= 1 || owners <= 1) {
    for_each_owner(owners, body, row_base);
    return;
  }
  std::atomic<std::size_t> next{0}, failed{owners};
  std::mutex lock;
  std::exception_ptr error;
  const auto record = [&](std::size_t j, std::exception_ptr e) {
    const std::lock_guard<std::mutex> guard(lock);
    if (j < failed.load()) {
      failed.store(j);
      error = std::move(e);
    }
  };
  const auto work = [&] {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= owners || j > failed.load()) return;
      try {
        body(j);
      } catch (const InputError& e) {
        record(j, std::make_exception_ptr(owner_error(e, j, row_base(e.argument(), j))));
      } catch (...) {
        record(j, std::current_exception());
      }
    }
  };
  std::vector<std::thread> pool;
  const std::size_t extra = std::min<std::size_t>(threads, owners) - 1;
  pool.reserve(extra);
  for (std::size_t t = 0; t < extra; ++t) {
    try {
      pool.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // fewer threads: the ones running (and this one) take every owner
    }
  }
  work();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// The owners of a bake of many owners: their key rows, ranges and stepped flags.
struct BakeOwners {
  /// O + 1 offsets into the key rows (key_times, key_values), as check_offsets returns them.
  std::vector<std::size_t> offsets;
  /// Owner j's range is [start[j], end[j]]; empty: each owner's first (start) or last (end) key.
  std::vector<double> start, end;
  /// start or end was given one value per owner: a range error (InputError of "start" or "end")
  /// is at the owner's row j; otherwise it has no index.
  bool range_per_owner = false;
  /// K - O flags, owner j's K_j - 1 segments from row offsets[j] - j; empty: none stepped.
  std::vector<uint8_t> stepped;

  std::size_t count() const { return offsets.size() - 1; }
};

/// bake_sample_times of every owner: owner j's are rows offsets[j]:offsets[j+1] of times.
struct SampleTimes {
  std::vector<double> times;
  std::vector<std::size_t> offsets;  // O + 1
};

/// bake_rotation of every owner: owner j's samples are rows offsets[j]:offsets[j+1].
struct BakeResult : orientkit::BakeResult {
  std::vector<std::size_t> offsets;  // O + 1
};

/// fit_keys of every curve: curve j's keys are rows offsets[j]:offsets[j+1], its bound
/// max_errors[j] (max_error: the largest of them).
struct FitResult : orientkit::FitResult {
  std::vector<double> max_errors;    // O
  std::vector<std::size_t> offsets;  // O + 1
};

/// orientkit::bake_sample_times for each owner, with `options`' start and end replaced by the
/// owner's range. Throws owner_error (key_times and key_values at the key rows, stepped at its
/// rows, start and end at the owner's row if range_per_owner).
SampleTimes bake_sample_times(const double* key_times, const BakeOwners& owners,
                              const BakeOptions& options);

/// orientkit::bake_rotation for each owner, as bake_sample_times. `curve_values`, if not null,
/// are the owners' curves at their bake_sample_times concatenated (SampleTimes::times.size() ×
/// channel_count rows), owner j's from row curve_offsets[j] (the O + 1 SampleTimes::offsets;
/// curve_values' errors are at those rows).
/// Runs on thread_count(threads, owners, samples, kBakeSamplesPerThread) threads.
BakeResult bake_rotation(const double* key_times, const double* key_values,
                         const BakeOwners& owners, const BakeOptions& options,
                         const double* curve_values = nullptr,
                         const std::size_t* curve_offsets = nullptr, int threads = 0);

/// orientkit::fit_keys for each curve j, the rows offsets[j]:offsets[j+1] (check_offsets) of
/// times, values and the flags (m flags each over all curves, or null). Throws owner_error at
/// those rows.
/// Runs on thread_count(threads, owners, rows) threads.
FitResult fit_keys(const double* times, const double* values,
                   const std::vector<std::size_t>& offsets, const uint8_t* required,
                   const uint8_t* constant, const uint8_t* candidate, const FitOptions& options,
                   int threads = 0);

/// slerp_keys of every owner: owner j's keys are rows offsets[j]:offsets[j+1] of the output
/// rows (times, values, source, slerp, the handles and free flags), its flipped flags rows
/// in_offsets[j]:in_offsets[j+1] (one per input key) and its segment errors rows
/// in_offsets[j] - j:in_offsets[j+1] - j - 1 (one per input segment). source counts in the
/// owner's own keys (0 is its first), as its one-owner call does.
struct SlerpKeysResult : orientkit::SlerpKeysResult {
  std::vector<std::size_t> offsets;     // O + 1: the output keys
  std::vector<std::size_t> in_offsets;  // O + 1: the input keys (the offsets passed)
};

/// orientkit::slerp_keys for each owner j, the rows offsets[j]:offsets[j+1] (check_offsets) of
/// times, quats (4 per row) and the flags (one per key over all owners, or null; an owner's last
/// flag is unused as in the one-owner call). Throws owner_error at those rows (tolerance and
/// min_spacing without an index).
SlerpKeysResult slerp_keys(const double* times, const double* quats,
                           const std::vector<std::size_t>& offsets, const uint8_t* slerp,
                           const uint8_t* keep_sign, const SlerpKeysOptions& options);

}  // namespace orientkit::owners
