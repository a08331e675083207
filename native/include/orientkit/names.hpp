// orientkit — the error type of bad input and every named choice of the API, each in one table.
//
// A table row is {value, name, description}: the name is what the Python API accepts (lower
// case), the description one plain-English line. The tables are the only lists of these names:
// the parsers, name_of() and the Python module's name dictionaries (METHODS, REPRESENTATIONS,
// ...) all read them, in table order. A new method is one row here plus its case in the engine.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace orientkit {

/// Bad input: `argument` names the parameter, `index` the first offending element (none for an
/// argument that is not an array, e.g. an unknown method name). `owner` is set by the calls of
/// many owners (owners.hpp): the owner whose one-owner call failed, `index` then counted in the
/// argument's rows over all owners. `function` is the API function the error is reported from;
/// the Python binding sets it, the library leaves it empty.
class InputError : public std::invalid_argument {
 public:
  InputError(std::string argument, std::size_t index, const std::string& problem)
      : std::invalid_argument(problem), argument_(std::move(argument)), index_(index) {}
  /// An error of a whole argument, with no element index.
  InputError(std::string argument, const std::string& problem)
      : std::invalid_argument(problem), argument_(std::move(argument)) {}

  const std::string& argument() const { return argument_; }
  /// The element index (0 when the error has none; see has_index()).
  std::size_t index() const { return index_.value_or(0); }
  bool has_index() const { return index_.has_value(); }
  /// The owner of a call with many owners (0 when the error has none; see has_owner()).
  std::size_t owner() const { return owner_.value_or(0); }
  bool has_owner() const { return owner_.has_value(); }
  void set_owner(std::size_t owner) { owner_ = owner; }
  const std::string& function() const { return function_; }
  void set_function(std::string function) { function_ = std::move(function); }

 private:
  std::string argument_;
  std::optional<std::size_t> index_;
  std::optional<std::size_t> owner_;
  std::string function_;
};

/// One named choice: its value, the name the API accepts and a one-line description.
template <class T>
struct Named {
  T value;
  const char* name;
  const char* description;
};

// --- the enums and their tables ---------------------------------------------------------------

/// How a rotation is stored as channel values (bake.hpp: 4, 4, 3 and 3 values).
enum class Representation { quaternion, axis_angle, fixed, euler };

inline constexpr std::array<Named<Representation>, 4> kRepresentations{{
    {Representation::quaternion, "quaternion", "Unit quaternion [w, x, y, z]"},
    {Representation::axis_angle, "axis_angle", "Angle and unit axis [angle, x, y, z]"},
    {Representation::fixed, "fixed", "Three angles about the fixed global axes, in order"},
    {Representation::euler, "euler", "Three angles about the rotating local axes, in order"},
}};

/// How bake_rotation interpolates between keys.
enum class BakeMethod { slerp, squad, nlerp, euler, axis_angle, expmap };

inline constexpr std::array<Named<BakeMethod>, 6> kBakeMethods{{
    {BakeMethod::slerp, "slerp", "Constant-speed shortest arc between keys"},
    {BakeMethod::squad, "squad", "Smooth spherical spline through every key"},
    {BakeMethod::nlerp, "nlerp", "Normalized linear interpolation: shortest arc, uneven speed"},
    {BakeMethod::euler, "euler", "Linear interpolation of the three angles of each key"},
    {BakeMethod::axis_angle, "axis_angle",
     "The axis turns toward the next key's axis while the angle changes linearly"},
    {BakeMethod::expmap, "expmap",
     "Linear interpolation of the rotation vectors (exponential map)"},
}};

/// How interpolate() interpolates quaternion keys.
enum class InterpolationMethod { slerp, squad, nlerp };

inline constexpr std::array<Named<InterpolationMethod>, 3> kInterpolationMethods{{
    {InterpolationMethod::slerp, "slerp", "Constant-speed shortest arc between keys"},
    {InterpolationMethod::squad, "squad", "Smooth spherical spline through every key"},
    {InterpolationMethod::nlerp, "nlerp",
     "Normalized linear interpolation: shortest arc, uneven speed"},
}};

/// How orthonormalize() repairs a matrix.
enum class OrthoMethod { nearest, cross };

inline constexpr std::array<Named<OrthoMethod>, 2> kOrthoMethods{{
    {OrthoMethod::nearest, "nearest", "The closest rotation (polar decomposition)"},
    {OrthoMethod::cross, "cross",
     "Keeps the first column's direction; cross products give the rest"},
}};

/// Whether angles turn about the fixed global axes or the rotating local axes (angles.hpp).
enum class AngleKind { fixed, euler };

inline constexpr std::array<Named<AngleKind>, 2> kAngleKinds{{
    {AngleKind::fixed, "fixed", "Rotations about the fixed global axes, in sequence order"},
    {AngleKind::euler, "euler", "Rotations about the rotating local axes, in sequence order"},
}};

/// An axis sequence such as x-y-z (axes 0, 1, 2) or z-x-z (2, 0, 2).
struct AxisOrder {
  int axis[3];
};

inline constexpr bool operator==(AxisOrder a, AxisOrder b) {
  return a.axis[0] == b.axis[0] && a.axis[1] == b.axis[1] && a.axis[2] == b.axis[2];
}
inline constexpr bool operator!=(AxisOrder a, AxisOrder b) { return !(a == b); }

/// The 12 valid orders: no axis repeated next to itself (six Tait–Bryan, six proper Euler).
inline constexpr std::array<Named<AxisOrder>, 12> kAxisOrders{{
    {{{0, 1, 2}}, "xyz", "Axes x, y, z (Tait-Bryan)"},
    {{{0, 2, 1}}, "xzy", "Axes x, z, y (Tait-Bryan)"},
    {{{1, 0, 2}}, "yxz", "Axes y, x, z (Tait-Bryan)"},
    {{{1, 2, 0}}, "yzx", "Axes y, z, x (Tait-Bryan)"},
    {{{2, 0, 1}}, "zxy", "Axes z, x, y (Tait-Bryan)"},
    {{{2, 1, 0}}, "zyx", "Axes z, y, x (Tait-Bryan)"},
    {{{0, 1, 0}}, "xyx", "Axes x, y, x (proper Euler)"},
    {{{0, 2, 0}}, "xzx", "Axes x, z, x (proper Euler)"},
    {{{1, 0, 1}}, "yxy", "Axes y, x, y (proper Euler)"},
    {{{1, 2, 1}}, "yzy", "Axes y, z, y (proper Euler)"},
    {{{2, 0, 2}}, "zxz", "Axes z, x, z (proper Euler)"},
    {{{2, 1, 2}}, "zyz", "Axes z, y, z (proper Euler)"},
}};

// --- lookups ----------------------------------------------------------------------------------

namespace detail {

template <class T, std::size_t N>
std::optional<T> find_name(const std::array<Named<T>, N>& table, std::string_view name) {
  for (const Named<T>& row : table) {
    if (name == row.name) return row.value;
  }
  return std::nullopt;
}

template <class T, std::size_t N>
const char* name_in(const std::array<Named<T>, N>& table, T value) {
  for (const Named<T>& row : table) {
    if (row.value == value) return row.name;
  }
  return "";
}

/// "'a', 'b', 'c'": the names of a table, quoted, in table order.
template <class T, std::size_t N>
std::string quoted_names(const std::array<Named<T>, N>& table) {
  std::string s;
  for (const Named<T>& row : table) s += (s.empty() ? "'" : ", '") + std::string(row.name) + "'";
  return s;
}

/// Throws InputError(argument) "invalid <what> '<name>' (one of ...)" unless `name` is in `table`.
template <class T, std::size_t N>
T parse_name(const std::array<Named<T>, N>& table, std::string_view name, const char* argument,
             const char* what) {
  if (const auto v = find_name(table, name)) return *v;
  throw InputError(argument, std::string("invalid ") + what + " '" + std::string(name) +
                                 "' (one of " + quoted_names(table) + ")");
}

}  // namespace detail

/// The value named `name`; throws InputError naming `argument` and listing the valid names.
inline Representation parse_representation(std::string_view name,
                                           const char* argument = "representation") {
  return detail::parse_name(kRepresentations, name, argument, "representation");
}
inline BakeMethod parse_bake_method(std::string_view name, const char* argument = "method") {
  return detail::parse_name(kBakeMethods, name, argument, "method");
}
inline InterpolationMethod parse_interpolation_method(std::string_view name,
                                                      const char* argument = "method") {
  return detail::parse_name(kInterpolationMethods, name, argument, "method");
}
inline OrthoMethod parse_ortho_method(std::string_view name, const char* argument = "method") {
  return detail::parse_name(kOrthoMethods, name, argument, "method");
}
inline AngleKind parse_angle_kind(std::string_view name, const char* argument) {
  return detail::parse_name(kAngleKinds, name, argument, "kind");
}
/// Orders are listed unquoted: "invalid order 'xzz' (one of xyz xzy ..., lower case)".
inline AxisOrder parse_axis_order(std::string_view name, const char* argument) {
  if (const auto o = detail::find_name(kAxisOrders, name)) return *o;
  std::string names;
  for (const auto& row : kAxisOrders) names += (names.empty() ? "" : " ") + std::string(row.name);
  throw InputError(argument,
                   "invalid order '" + std::string(name) + "' (one of " + names + ", lower case)");
}

/// The value named `name`, or nothing.
inline std::optional<AxisOrder> parse_axis_order(std::string_view name) {
  return detail::find_name(kAxisOrders, name);
}
inline std::optional<AngleKind> parse_angle_kind(std::string_view name) {
  return detail::find_name(kAngleKinds, name);
}

/// The name of a value, as its table spells it.
inline const char* name_of(Representation v) { return detail::name_in(kRepresentations, v); }
inline const char* name_of(BakeMethod v) { return detail::name_in(kBakeMethods, v); }
inline const char* name_of(InterpolationMethod v) {
  return detail::name_in(kInterpolationMethods, v);
}
inline const char* name_of(OrthoMethod v) { return detail::name_in(kOrthoMethods, v); }
inline const char* name_of(AngleKind v) { return detail::name_in(kAngleKinds, v); }
inline const char* name_of(AxisOrder v) { return detail::name_in(kAxisOrders, v); }

}  // namespace orientkit
