// orientkit — batch entry points over contiguous double arrays.
//
// Every function reads n elements laid out back to back (a quaternion is 4 doubles
// [w, x, y, z], a vector 3, a matrix 9 in row-major order, a scalar 1) and writes n results.
// Inputs are validated element by element as the loop runs; the first bad element throws
// InputError naming the argument, what is wrong and the element's index, and whatever was written
// to the output by then must be discarded by the caller. No element ever produces NaN.
#pragma once

#include <cstddef>
#include <cstdint>

#include "orientkit/angles.hpp"
#include "orientkit/names.hpp"

namespace orientkit {

namespace batch {

void quat_multiply(const double* a, const double* b, double* out, std::size_t n);
void quat_inverse(const double* q, double* out, std::size_t n);
void quat_normalize(const double* q, double* out, std::size_t n);
void quat_rotate(const double* q, const double* v, double* out, std::size_t n);
void quat_from_matrix(const double* m, double* out, std::size_t n);
void matrix_from_quat(const double* q, double* out, std::size_t n);
void quat_from_angles(const double* angles, AxisOrder order, AngleKind kind, double* out,
                      std::size_t n);
void angles_from_quat(const double* q, AxisOrder order, AngleKind kind, double* out, std::size_t n);
void quat_from_axis_angle(const double* axis, const double* angle, double* out, std::size_t n);
void axis_angle_from_quat(const double* q, double* axis, double* angle, std::size_t n);
void quat_from_expmap(const double* v, double* out, std::size_t n);
void expmap_from_quat(const double* q, double* out, std::size_t n);
void slerp(const double* q0, const double* q1, const double* t, bool shortest, double* out,
           std::size_t n);
void nlerp(const double* q0, const double* q1, const double* t, double* out, std::size_t n);

/// Flips signs along the sequence q[0..n) so that consecutive quaternions have a dot >= 0.
void quat_make_continuous(const double* q, double* out, std::size_t n);

/// Piecewise interpolation through n_keys keys at strictly increasing times; samples outside
/// the key range hold the first/last key. Keys need not be unit or sign-continuous.
void interpolate(const double* key_times, const double* key_quats, std::size_t n_keys,
                 const double* sample_times, std::size_t n_samples, InterpolationMethod method,
                 double* out);

/// How interpolate() and bake_rotation() (sample_path, path.hpp) compute slerp samples, four at
/// a time. `vector`: GCC/Clang vector extensions (on x86-64 Linux built for AVX2/FMA and for the
/// baseline, one picked when the module loads); `portable`: plain loops over arrays of four (any
/// C++17 compiler, MSVC's only choice; asking for `vector` where the compiler has no vector
/// extensions gets it). Both run the same operations per lane and agree to a few units in the last
/// place (FMA contraction), well within slerp's stated error; a sample's value never depends on the
/// other samples.
enum class SlerpLanes { vector, portable };

/// What the 7-argument interpolate() uses: `vector` where the compiler has vector extensions,
/// unless the library was built with ORIENTKIT_PORTABLE_LANES (CMake option of the same name).
SlerpLanes default_slerp_lanes();

/// interpolate() with the slerp sampling's lanes chosen by the caller (other methods ignore it).
void interpolate(const double* key_times, const double* key_quats, std::size_t n_keys,
                 const double* sample_times, std::size_t n_samples, InterpolationMethod method,
                 double* out, SlerpLanes lanes);

/// Piecewise linear interpolation of `width` components per key (angles, exponential maps,
/// matrices: the textbook's direct interpolation schemes); constant outside the key range.
void interpolate_linear(const double* key_times, const double* key_values, std::size_t n_keys,
                        std::size_t width, const double* sample_times, std::size_t n_samples,
                        double* out);

/// Piecewise axis–angle interpolation of textbook Fig. 2.22.
void interpolate_axis_angle(const double* key_times, const double* key_axes,
                            const double* key_angles, std::size_t n_keys,
                            const double* sample_times, std::size_t n_samples, double* axis_out,
                            double* angle_out);

void orthonormalize(const double* m, OrthoMethod method, double* out, std::size_t n);

/// Repairs the rotation part of n scaled matrices (an owner's 3×3 basis: rotation times scale),
/// keeping each column's length as the scale. The scale of column j is |c_j|; a matrix with a
/// negative determinant (a mirror) takes it as all three scale factors negative, as Blender
/// decomposes such a matrix, so the rotation part M / scale is proper. That part is repaired by
/// `orthonormalize` (`method`); the result is the repaired part times the signed scale
/// (keep_scale) or times the mirror's sign alone (unit scale, mirror kept). error_before[i] and
/// error_after[i] are max |XᵀX − I| of the part before and after the repair. Zero columns
/// (InputError "zero column") are reported, for the whole batch, before any repair problem.
///
/// scale_tolerance > 0 tells drift from intended scale (with keep_scale): a column whose length
/// differs from 1 by at most scale_tolerance is drift, and its scale becomes exactly ±1 (the
/// mirror's sign kept); a larger difference is intended and kept. columns_reset[i] (if not null)
/// counts the columns of matrix i whose length was changed that way (a length of exactly 1 is
/// not counted).
void orthonormalize_scaled(const double* m, OrthoMethod method, bool keep_scale, double* out,
                           double* error_before, double* error_after, std::size_t n,
                           double scale_tolerance = 0.0, std::int32_t* columns_reset = nullptr);

}  // namespace batch
}  // namespace orientkit
