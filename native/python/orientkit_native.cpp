// orientkit_native — the numpy batch API of orientkit (the one nanobind binding file).
//
// Each function takes array-likes of real numbers (float64, float32, integers, booleans),
// broadcasts their leading dimensions as numpy does, releases the GIL for the batch loop and
// returns new float64 arrays. Bad input raises orientkit_native.InputError (a ValueError) naming
// the function, the argument, the problem and the first offending index, in its message and as
// attributes. String choices are parsed by the tables of names.hpp, which the module also
// publishes as dicts (METHODS, ...). bake_rotation, bake_sample_times and fit_keys take many
// owners in one call (offsets=): the library's loops over the one-owner functions (owners.hpp),
// each owner's result exactly its one-owner call's. Nothing here computes: the binding converts
// arrays, parses arguments into the library's types and raises the library's InputError.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "orientkit/bake.hpp"
#include "orientkit/batch.hpp"
#include "orientkit/fit.hpp"
#include "orientkit/keyed_curves.hpp"
#include "orientkit/names.hpp"
#include "orientkit/owners.hpp"
#include "orientkit/slerp_keys.hpp"

namespace nb = nanobind;
namespace ok = orientkit;

namespace {

/// fit_keys' and slerp_keys' tolerance unless one is given: 0.5 degree in radians
/// (math.radians(0.5)), the add-on's default (addon/bake.py DEFAULT_TOLERANCE_DEG).
constexpr double kDefaultTolerance = 0.5 * (ok::kPi<double> / 180.0);

using Shape = std::vector<Py_ssize_t>;

/// numpy's functions and types the binding calls, looked up once when the module loads (kept
/// for the process' life: the module never unloads).
struct Numpy {
  nb::object asarray, broadcast_to, empty, ndarray;
  nb::object float64, float32, int64, int32, bool_;
};
Numpy* numpy = nullptr;

template <class T>
nb::handle dtype_of() {
  if constexpr (std::is_same_v<T, double>) return numpy->float64;
  if constexpr (std::is_same_v<T, float>) return numpy->float32;
  if constexpr (std::is_same_v<T, std::int64_t>) return numpy->int64;
  if constexpr (std::is_same_v<T, std::int32_t>) return numpy->int32;
  if constexpr (std::is_same_v<T, bool>) return numpy->bool_;
}

/// The dimensions of nanobind array view `view`.
template <class View>
Shape shape_of(const View& view) {
  Shape shape(view.ndim());
  for (size_t k = 0; k < view.ndim(); ++k) shape[k] = static_cast<Py_ssize_t>(view.shape(k));
  return shape;
}

/// The data, shape and dimensions of numpy array `obj` (C-contiguous, of the element type the
/// caller made it with); false, with no Python error set, if it exposes no buffer.
bool view_of(nb::handle obj, void*& data, Shape& shape) {
  nb::ndarray<nb::ro, nb::c_contig, nb::device::cpu> view;
  if (!nb::try_cast(obj, view, false)) {
    PyErr_Clear();
    return false;
  }
  data = const_cast<void*>(view.data());
  shape = shape_of(view);
  return true;
}

/// Any numpy array, of its own dtype: empty (false) if `obj` is not readable as one.
struct AnyArray {
  nb::object obj;
  Shape shape;

  static AnyArray ensure(nb::handle obj) {
    AnyArray a;
    try {
      a.obj = numpy->asarray(obj);
      a.shape = nb::cast<Shape>(a.obj.attr("shape"));
    } catch (nb::python_error&) {
      return AnyArray{};
    }
    return a;
  }
  explicit operator bool() const { return obj.is_valid(); }
  char kind() const { return nb::cast<std::string>(obj.attr("dtype").attr("kind"))[0]; }
  Py_ssize_t ndim() const { return static_cast<Py_ssize_t>(shape.size()); }
};

/// A C-contiguous numpy array of T and its data (cast from any array-like as numpy casts).
template <class T>
class NdArray {
 public:
  NdArray() = default;
  /// A new array of `shape`, uninitialized.
  explicit NdArray(const Shape& shape) {
    nb::tuple dims = nb::steal<nb::tuple>(PyTuple_New(static_cast<Py_ssize_t>(shape.size())));
    for (size_t k = 0; k < shape.size(); ++k) {
      PyTuple_SetItem(dims.ptr(), static_cast<Py_ssize_t>(k), PyLong_FromSsize_t(shape[k]));
    }
    set(numpy->empty(dims, dtype_of<T>()));
  }
  /// `obj` as a C-contiguous array of T (cast as numpy casts, unsafe casts included); empty
  /// (false), with no Python error set, if it cannot be one.
  static NdArray ensure(nb::handle obj) {
    NdArray a;
    try {
      a.set(numpy->asarray(obj, dtype_of<T>(), "C"));  // (ascontiguousarray makes 0-d 1-d)
    } catch (nb::python_error&) {
      return NdArray{};
    }
    return a;
  }

  /// `obj` itself when it is already a C-contiguous numpy array of T (no Python call: the
  /// common case of the add-on's calls); else empty (false), with no Python error set.
  static NdArray exact(nb::handle obj) {
    NdArray a;
    if (!nb::isinstance(obj, numpy->ndarray)) return a;
    nb::ndarray<nb::ro, T, nb::c_contig, nb::device::cpu> view;
    if (!nb::try_cast(obj, view, false)) {
      PyErr_Clear();
      return a;
    }
    a.obj_ = nb::borrow(obj);
    a.data_ = const_cast<T*>(view.data());
    a.shape_ = shape_of(view);
    return a;
  }

  explicit operator bool() const { return obj_.is_valid(); }
  operator nb::object() const { return obj_; }
  const nb::object& object() const { return obj_; }
  const T* data() const { return data_; }
  T* mutable_data() { return data_; }
  Py_ssize_t ndim() const { return static_cast<Py_ssize_t>(shape_.size()); }
  const Py_ssize_t* shape() const { return shape_.data(); }
  Py_ssize_t shape(size_t k) const { return shape_[k]; }
  Py_ssize_t size() const {
    Py_ssize_t n = 1;
    for (auto d : shape_) n *= d;
    return n;
  }

 private:
  void set(nb::object obj) {
    void* data = nullptr;
    if (!view_of(obj, data, shape_)) throw nb::type_error("numpy array without a buffer");
    obj_ = std::move(obj);
    data_ = static_cast<T*>(data);
  }
  nb::object obj_;
  T* data_ = nullptr;
  Shape shape_;
};

using Array = NdArray<double>;

std::string shape_str(const Shape& s) {
  std::ostringstream os;
  os << "(";
  for (size_t i = 0; i < s.size(); ++i) os << (i ? ", " : "") << s[i];
  if (s.size() == 1) os << ",";
  os << ")";
  return os.str();
}

/// A validation error on its way to Python, where it is raised as orientkit_native.InputError
/// (a ValueError) with these fields as attributes (None where empty).
struct ApiError {
  std::string message;  // str(ex): "<function>: <problem>[ in <argument> at index <i>]"
  std::string function;
  std::optional<std::string> argument;
  std::optional<long long> index;  // the first offending element, as passed (flat)
  std::optional<long long> owner;  // batched calls: the owner of that element
};

[[noreturn]] void fail(const char* fn, const std::string& msg, const char* argument = nullptr,
                       std::optional<long long> index = std::nullopt) {
  ApiError e{std::string(fn) + ": " + msg, fn, std::nullopt, index, std::nullopt};
  if (argument) e.argument = argument;
  throw e;
}

/// The `threads` keyword of the batched calls run over owners (owners::thread_count), at most
/// one thread per `rows` (a string literal: owners::kRowsPerThread's, or the call's own).
#define THREADS_DOC_PER(rows)                                                              \
  "threads: the threads owners run on; 0 (default): the environment's ORIENTKIT_THREADS, " \
  "else the machine's hardware threads, at most one per " rows                             \
  " and per owner. The result is the same, bit for bit, for every thread count."
#define THREADS_DOC THREADS_DOC_PER("2048 rows")

void check_threads(const char* fn, int threads) {
  if (threads < 0) {
    fail(fn, "threads must be >= 0 (0: the default), got " + std::to_string(threads), "threads");
  }
}

/// orientkit_native.InputError, created when the module loads (kept for the process' life).
PyObject* input_error_type = nullptr;

void raise_input_error(const ApiError& e) {
  nb::object ex = nb::handle(input_error_type)(nb::str(e.message.c_str()));
  ex.attr("function") = e.function;
  ex.attr("argument") = e.argument ? nb::object(nb::str(e.argument->c_str())) : nb::none();
  ex.attr("index") = e.index ? nb::object(nb::int_(*e.index)) : nb::none();
  ex.attr("owner") = e.owner ? nb::object(nb::int_(*e.owner)) : nb::none();
  PyErr_SetObject(input_error_type, ex.ptr());
}

/// One argument: a C-contiguous float64 array whose trailing dimensions are `tail`.
struct Arg {
  const char* name;
  Shape tail;
  Array arr;
  Shape lead;

  const double* data() const { return arr.data(); }
};

/// Real numbers: numpy would also cast numeric strings, complex values (dropping the imaginary
/// part), datetimes and objects to float64; those are refused. Booleans and integers are numbers.
bool is_real(const AnyArray& a) {
  const char kind = a.kind();
  return kind == 'f' || kind == 'i' || kind == 'u' || kind == 'b';
}

/// `obj` as a C-contiguous float64 array, if it holds real numbers.
Array numbers(const char* fn, const char* name, nb::handle obj) {
  if (Array arr = Array::exact(obj)) return arr;
  const AnyArray a = AnyArray::ensure(obj);  // its own dtype; empty if unreadable
  if (a && is_real(a)) {
    Array arr = Array::ensure(a.obj);  // a real dtype always casts to float64
    if (arr) return arr;
  }
  PyErr_Clear();
  fail(fn, std::string(name) + " must be an array of numbers", name);
}

Arg take(const char* fn, const char* name, nb::handle obj, Shape tail) {
  Array arr = numbers(fn, name, obj);
  Shape shape(arr.shape(), arr.shape() + arr.ndim());
  bool ok_tail = shape.size() >= tail.size();
  for (size_t k = 0; ok_tail && k < tail.size(); ++k) {
    ok_tail = shape[shape.size() - tail.size() + k] == tail[k];
  }
  if (!ok_tail) {
    Shape want{};
    std::string w = "(...";
    for (auto d : tail) w += ", " + std::to_string(d);
    w += ")";
    fail(fn, std::string(name) + " must have shape " + w + ", got " + shape_str(shape), name);
  }
  Shape lead(shape.begin(), shape.end() - static_cast<std::ptrdiff_t>(tail.size()));
  return Arg{name, std::move(tail), std::move(arr), std::move(lead)};
}

/// Broadcasts the leading shapes of `args` as numpy does and materializes each argument at the
/// common shape (contiguous), so the batch loops index all of them alike.
Shape broadcast(const char* fn, std::vector<Arg*> args) {
  Shape out;
  for (const Arg* a : args) {
    if (a->lead.size() > out.size()) out.insert(out.begin(), a->lead.size() - out.size(), 1);
  }
  for (const Arg* a : args) {
    const size_t off = out.size() - a->lead.size();
    for (size_t k = 0; k < a->lead.size(); ++k) {
      const Py_ssize_t d = a->lead[k];
      Py_ssize_t& o = out[off + k];
      if (d == o || d == 1) continue;
      if (o == 1) {
        o = d;
        continue;
      }
      std::string names;
      for (const Arg* b : args) {
        names += (names.empty() ? "" : ", ") + std::string(b->name) + " " + shape_str(b->lead);
      }
      fail(fn, "shapes do not broadcast: leading dimensions " + names);
    }
  }
  for (Arg* a : args) {
    if (a->lead == out) continue;
    Shape full = out;
    full.insert(full.end(), a->tail.begin(), a->tail.end());
    a->arr = Array::ensure(numpy->broadcast_to(a->arr.object(), nb::cast(full)));
    a->lead = out;
  }
  return out;
}

size_t count(const Shape& lead) {
  size_t n = 1;
  for (auto d : lead) n *= static_cast<size_t>(d);
  return n;
}

Array make(const Shape& lead, const Shape& tail) {
  Shape s = lead;
  s.insert(s.end(), tail.begin(), tail.end());
  return Array(s);
}

/// Results of at most this many bytes are copied into a new numpy array rather than adopted:
/// handing numpy a vector's buffer takes a capsule, an exporter object and numpy's import of it
/// through the buffer protocol, which costs more than numpy.empty and a copy of a few KiB (a
/// call of few owners returns many such small results).
constexpr std::size_t kCopyResultBytes = 16384;

/// A writable numpy array of `shape` holding `v`: above kCopyResultBytes over `v`'s buffer,
/// taken over without a copy (the vector lives on the heap until the array is collected), so
/// that results of many samples skip a copy and the page faults of a second buffer. uint8_t
/// vectors become bool arrays.
template <class T>
nb::object adopt(std::vector<T>&& v, const Shape& shape) {
  using Elem = std::conditional_t<std::is_same_v<T, uint8_t>, bool, T>;
  static_assert(sizeof(Elem) == sizeof(T));
  if (v.size() * sizeof(T) <= kCopyResultBytes) {
    NdArray<Elem> out(shape);
    if (!v.empty()) std::memcpy(out.mutable_data(), v.data(), v.size() * sizeof(T));
    return out.object();
  }
  auto* owner = new std::vector<T>(std::move(v));
  nb::capsule release(owner, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
  std::vector<size_t> dims(shape.begin(), shape.end());
  return nb::ndarray<nb::numpy, Elem>(reinterpret_cast<Elem*>(owner->data()), dims.size(),
                                      dims.data(), release)
      .cast();
}

std::string index_str(size_t flat, const Shape& lead) {
  if (lead.size() <= 1) return std::to_string(flat);
  std::vector<size_t> idx(lead.size());
  for (size_t k = lead.size(); k-- > 0;) {
    idx[k] = flat % static_cast<size_t>(lead[k]);
    flat /= static_cast<size_t>(lead[k]);
  }
  std::string s = "(";
  for (size_t k = 0; k < idx.size(); ++k) s += (k ? ", " : "") + std::to_string(idx[k]);
  return s + ")";
}

/// Arguments that are single numbers: an error in one has no element index (None in Python).
bool is_number_argument(const std::string& argument) {
  for (const char* name : {"step", "start", "end", "tolerance", "min_spacing", "scale_tolerance"}) {
    if (argument == name) return true;
  }
  return false;
}

/// The ApiError of a library InputError: the problem, then where (when it has an index; the
/// message keeps "at index 0" of a number argument, whose index attribute is None). An owner's
/// error in a call with offsets= (owners.hpp) names its row over all owners, or the argument
/// alone where it has no rows, then the owner.
ApiError api_error(const char* fn, const ok::InputError& e, const Shape& lead) {
  ApiError out{std::string(fn) + ": " + e.what(), fn, e.argument(), std::nullopt, std::nullopt};
  if (e.has_owner()) {
    out.owner = static_cast<long long>(e.owner());
    if (e.has_index()) {
      out.index = static_cast<long long>(e.index());
      out.message += " in " + e.argument() + " at index " + std::to_string(e.index());
    } else if (!e.argument().empty()) {
      out.message += " in " + e.argument();
    }
    out.message += " (owner " + std::to_string(e.owner()) + ")";
    return out;
  }
  if (e.has_index()) {
    out.message += " in " + e.argument() + " at index " + index_str(e.index(), lead);
    if (!is_number_argument(e.argument())) out.index = static_cast<long long>(e.index());
  }
  return out;
}

/// Runs the batch loop without the GIL and turns InputError into orientkit_native.InputError.
template <class F>
void run(const char* fn, const Shape& lead, F&& body) {
  try {
    nb::gil_scoped_release release;
    body();
  } catch (ok::InputError& e) {
    e.set_function(fn);
    throw api_error(fn, e, lead);
  }
}

/// A name parsed by its table (names.hpp), or an argument checked by the library (offsets=):
/// its InputError raises naming the function.
template <class Parse>
auto parsed(const char* fn, Parse&& parse) {
  try {
    return parse();
  } catch (const ok::InputError& e) {
    throw api_error(fn, e, Shape{});
  }
}

/// A name argument (an order, a kind, a method, a representation) is a str: anything else (bytes
/// too) raises TypeError naming the function and the argument.
std::string name_text(const char* fn, const char* argument, nb::handle obj) {
  if (!PyUnicode_Check(obj.ptr())) {
    throw nb::type_error((std::string(fn) + ": " + argument + " must be a str, got " +
                          nb::cast<std::string>(obj.type().attr("__name__")))
                             .c_str());
  }
  Py_ssize_t size = 0;
  const char* text = PyUnicode_AsUTF8AndSize(obj.ptr(), &size);
  if (text == nullptr) throw nb::python_error();
  return std::string(text, static_cast<size_t>(size));
}

ok::AxisOrder order_arg(const char* fn, nb::handle obj, const char* argument = "order") {
  const std::string s = name_text(fn, argument, obj);
  return parsed(fn, [&] { return ok::parse_axis_order(s, argument); });
}

ok::AngleKind kind_arg(const char* fn, nb::handle obj) {
  const std::string s = name_text(fn, "kind", obj);
  return parsed(fn, [&] { return ok::parse_angle_kind(s, "kind"); });
}

// --- unary and binary element-wise functions -------------------------------------------

using Unary = void (*)(const double*, double*, size_t);

Array unary(const char* fn, const char* name, nb::handle x, Shape in_tail, Shape out_tail,
            Unary f) {
  Arg a = take(fn, name, x, std::move(in_tail));
  Array out = make(a.lead, out_tail);
  const size_t n = count(a.lead);
  double* o = out.mutable_data();
  run(fn, a.lead, [&] { f(a.data(), o, n); });
  return out;
}

Array binary(const char* fn, const char* na, nb::handle a, Shape ta, const char* nb, nb::handle b,
             Shape tb, Shape out_tail, void (*f)(const double*, const double*, double*, size_t)) {
  Arg x = take(fn, na, a, std::move(ta));
  Arg y = take(fn, nb, b, std::move(tb));
  const Shape lead = broadcast(fn, {&x, &y});
  Array out = make(lead, out_tail);
  const size_t n = count(lead);
  double* o = out.mutable_data();
  run(fn, lead, [&] { f(x.data(), y.data(), o, n); });
  return out;
}

Array interpolate_quats(const char* fn, Arg& keys, Arg& times, Arg& samples,
                        ok::InterpolationMethod method) {
  const size_t k = count(times.lead);
  Array out = make(samples.lead, {4});
  const size_t s = count(samples.lead);
  double* o = out.mutable_data();
  run(fn, times.lead,
      [&] { ok::batch::interpolate(times.data(), keys.data(), k, samples.data(), s, method, o); });
  return out;
}

void check_keys(const char* fn, const Arg& times, const Arg& values) {
  if (times.lead.size() != 1) {
    fail(fn, "key_times must have shape (K,), got " + shape_str(times.lead), "key_times");
  }
  if (values.lead.size() != 1 || values.lead[0] != times.lead[0]) {
    fail(fn,
         std::string(values.name) + " must have " + std::to_string(times.lead[0]) +
             " keys to match key_times, got leading shape " + shape_str(values.lead),
         values.name);
  }
  if (times.lead[0] == 0) fail(fn, "at least one key is required", times.name);
}

void check_samples(const char* fn, const Arg& samples) {
  if (samples.lead.size() != 1) {
    fail(fn, "sample_times must have shape (S,), got " + shape_str(samples.lead), "sample_times");
  }
}

ok::Representation representation_arg(const char* fn, nb::handle obj,
                                      const char* argument = "representation") {
  const std::string s = name_text(fn, argument, obj);
  return parsed(fn, [&] { return ok::parse_representation(s, argument); });
}

ok::BakeMethod bake_method_arg(const char* fn, nb::handle obj) {
  const std::string s = name_text(fn, "method", obj);
  return parsed(fn, [&] { return ok::parse_bake_method(s); });
}

ok::InterpolationMethod interpolation_method_arg(const char* fn, nb::handle obj) {
  const std::string s = name_text(fn, "method", obj);
  return parsed(fn, [&] { return ok::parse_interpolation_method(s); });
}

ok::OrthoMethod ortho_method_arg(const char* fn, nb::handle obj) {
  const std::string s = name_text(fn, "method", obj);
  return parsed(fn, [&] { return ok::parse_ortho_method(s); });
}

/// Optional (m,) boolean flags; empty when None. Booleans and integers (0 is false) are flags,
/// and so are numbers whose truth is known (not NaN); strings and other objects are not.
std::vector<uint8_t> flags_arg(const char* fn, const char* name, nb::handle obj, size_t m,
                               const std::string& shape) {
  std::vector<uint8_t> flags;
  if (obj.is_none()) return flags;
  using Flags = NdArray<bool>;
  // A C-contiguous bool array (what the add-on passes) is read as it is, without numpy's casts.
  if (const Flags exact = Flags::exact(obj);
      exact && exact.ndim() == 1 && static_cast<size_t>(exact.shape(0)) == m) {
    const auto* bytes = reinterpret_cast<const uint8_t*>(exact.data());
    flags.assign(bytes, bytes + m);
    return flags;
  }
  const std::string want = std::string(name) + " must be a boolean array of shape " + shape;
  const AnyArray a = AnyArray::ensure(obj);  // its own dtype; empty if unreadable
  const bool numeric = a && is_real(a);
  if (numeric) {
    if (a.kind() == 'f') {
      const Array values = numbers(fn, name, a.obj);
      for (Py_ssize_t i = 0; i < values.size(); ++i) {
        if (std::isnan(values.data()[i])) {
          fail(fn,
               std::string("flag is NaN (neither true nor false) in ") + name + " at index " +
                   std::to_string(i),
               name, i);
        }
      }
    }
  }
  const Flags arr = numeric ? Flags::ensure(a.obj) : Flags();
  if (!numeric || !arr || arr.ndim() != 1 || static_cast<size_t>(arr.shape(0)) != m) {
    fail(fn, want, name);
  }
  flags.assign(arr.data(), arr.data() + arr.shape(0));
  return flags;
}

std::vector<uint8_t> stepped_flags(const char* fn, nb::handle stepped, size_t k) {
  return flags_arg(fn, "stepped", stepped, k - 1, "(K - 1,) = (" + std::to_string(k - 1) + ",)");
}

/// A number argument that may be None (start, end): None gives `otherwise`.
double optional_number(const char* fn, const char* name, nb::handle obj, double otherwise) {
  if (obj.is_none()) return otherwise;
  double value = 0.0;
  if (!nb::try_cast(obj, value)) {
    PyErr_Clear();
    throw nb::type_error((std::string(fn) + ": " + name + " must be a number or None, got " +
                          nb::cast<std::string>(obj.type().attr("__name__")))
                             .c_str());
  }
  return value;
}

/// A bool argument: True, False, None (false), numpy.bool_ or any object
/// with a truth value of its number protocol (ints, floats); strings and other objects raise
/// TypeError naming the argument.
bool flag(const char* fn, const char* name, nb::handle obj) {
  if (obj.is(Py_True)) return true;
  if (obj.is(Py_False) || obj.is_none()) return false;
  PyTypeObject* type = Py_TYPE(obj.ptr());
  if (PyType_GetSlot(type, Py_nb_bool) != nullptr) {
    const int truth = PyObject_IsTrue(obj.ptr());
    if (truth < 0) throw nb::python_error();
    return truth != 0;
  }
  throw nb::type_error((std::string(fn) + ": " + name + " must be a bool, got " +
                        nb::cast<std::string>(obj.type().attr("__name__")))
                           .c_str());
}

// --- named results ------------------------------------------------------------------------------

/// bake_rotation's result: the samples of every owner, owner j's rows offsets[j]:offsets[j+1].
struct BakeOutput {
  nb::object times, values, constant, offsets;
};

/// fit_keys' result: the keys of every owner, owner j's rows offsets[j]:offsets[j+1].
struct FitOutput {
  nb::object times, values, constant, handle_left, handle_right, max_error, offsets;
};

/// slerp_keys' result: the keys of every owner, owner j's rows offsets[j]:offsets[j+1].
struct SlerpKeysOutput {
  nb::object times, values, source, slerp, handle_left, handle_right, free_left, free_right,
      flipped, segment_error, offsets;
};

struct OrthonormalizeOutput {
  nb::object matrices, error_before, error_after, columns_reset;
};

/// bake_sample_times' result with offsets=.
struct SampleTimesOutput {
  nb::object times, offsets;
};

/// refine_source_samples' result.
struct SourceSamplesOutput {
  nb::object times, offsets, deviation, values;
};

/// A result class: read-only fields `fields` (name, member) and a repr
/// "Name(field=<shape and dtype, or value>, ...)" of the same fields.
template <class T>
void result_class(nb::module_& m, const char* name, const char* doc,
                  std::initializer_list<std::pair<const char*, nb::object T::*>> fields) {
  nb::class_<T> cls(m, name, doc);
  const std::vector<std::pair<const char*, nb::object T::*>> list(fields);
  for (const auto& [field, member] : list) cls.def_ro(field, member);
  cls.def("__repr__", [name, list](const T& r) {
    std::string s = std::string(name) + "(";
    bool first = true;
    for (const auto& [field, member] : list) {
      const nb::handle value = r.*member;
      s += std::string(first ? "" : ", ") + field + "=";
      first = false;
      if (nb::isinstance(value, numpy->ndarray)) {
        s += "array" + shape_str(nb::cast<Shape>(value.attr("shape"))) + " " +
             nb::cast<std::string>(nb::steal<nb::str>(PyObject_Str(value.attr("dtype").ptr())));
      } else {
        s += nb::cast<std::string>(nb::repr(value));
      }
    }
    return s + ")";
  });
}

// --- many owners in one call --------------------------------------------------------------------

/// offsets=: (O+1,) integers, checked by the library (owners::check_offsets) against the `rows`
/// rows of `rows_name`. Owner j's rows are offsets[j]:offsets[j+1].
std::vector<std::size_t> offsets_arg(const char* fn, nb::handle obj, std::size_t rows,
                                     const char* rows_name) {
  using Int = NdArray<std::int64_t>;
  // A C-contiguous int64 array (what the add-on passes) is read as it is.
  if (const Int exact = Int::exact(obj); exact && exact.ndim() == 1) {
    const auto n = static_cast<std::size_t>(exact.shape(0));
    return parsed(fn, [&] { return ok::owners::check_offsets(exact.data(), n, rows, rows_name); });
  }
  const AnyArray a = AnyArray::ensure(obj);
  const char kind = a ? a.kind() : '?';
  if (!a || (kind != 'i' && kind != 'u') || a.ndim() != 1) {
    PyErr_Clear();
    throw api_error(fn, ok::owners::offsets_shape_error(), Shape{});
  }
  const Int v = Int::ensure(a.obj);
  const auto n = static_cast<std::size_t>(v.shape(0));
  return parsed(fn, [&] { return ok::owners::check_offsets(v.data(), n, rows, rows_name); });
}

/// Keyframed F-curves as evaluate_keyed_curves and refine_source_samples take them: co,
/// handle_left, handle_right (K, 2) float32 and interpolation (K,) int32 (converted, kept alive
/// here), curve c's keys rows offsets[c]:offsets[c+1]. Raises ValueError naming the argument.
struct KeyedCurvesArg {
  using Float = NdArray<float>;
  using Int = NdArray<std::int32_t>;
  Float co, handle_left, handle_right;
  Int modes;
  ok::KeyedCurves curves;

  KeyedCurvesArg(const char* fn, nb::handle co_, nb::handle left, nb::handle right,
                 nb::handle interpolation, nb::handle offsets)
      : co(points(fn, "co", co_)),
        handle_left(points(fn, "handle_left", left)),
        handle_right(points(fn, "handle_right", right)),
        modes(Int::ensure(interpolation)) {
    const Py_ssize_t k = co.shape(0);
    if (!modes || modes.ndim() != 1 || handle_left.shape(0) != k || handle_right.shape(0) != k ||
        modes.shape(0) != k) {
      PyErr_Clear();
      fail(fn, "co, handle_left, handle_right (K, 2) and interpolation (K,) must have the same K",
           "interpolation");
    }
    curves = ok::KeyedCurves{co.data(), handle_left.data(), handle_right.data(), modes.data(),
                             offsets_arg(fn, offsets, static_cast<std::size_t>(k), "co")};
  }

  static Float points(const char* fn, const char* name, nb::handle obj) {
    Float a = Float::ensure(obj);
    if (!a || a.ndim() != 2 || a.shape(1) != 2) {
      PyErr_Clear();
      fail(fn, std::string(name) + " must be a (K, 2) array of numbers", name);
    }
    return a;
  }
};

/// start or end in a call with offsets=: None (each owner's own key range: no values), a number
/// (every owner) or an (O,) array (per_owner), as owners::BakeOwners takes them.
std::vector<double> per_owner_number(const char* fn, const char* name, nb::handle obj,
                                     std::size_t owners, bool& per_owner) {
  per_owner = false;
  if (obj.is_none()) return {};
  const AnyArray a = AnyArray::ensure(obj);
  if (!a) PyErr_Clear();
  if (!a || a.ndim() == 0) {
    return std::vector<double>(owners, optional_number(fn, name, obj, 0.0));
  }
  const Array v = numbers(fn, name, a.obj);
  if (v.ndim() != 1 || static_cast<std::size_t>(v.shape(0)) != owners) {
    fail(fn,
         std::string(name) + " must be a number, None or an array of shape (O,) = (" +
             std::to_string(owners) + ",), got " +
             shape_str(Shape(v.shape(), v.shape() + v.ndim())),
         name);
  }
  per_owner = true;
  return std::vector<double>(v.data(), v.data() + owners);
}

nb::object offsets_array(const std::vector<std::size_t>& offsets) {
  std::vector<std::int64_t> v(offsets.begin(), offsets.end());
  const auto n = static_cast<Py_ssize_t>(v.size());
  return adopt(std::move(v), {n});
}

const uint8_t* flags_or_null(const std::vector<uint8_t>& flags) {
  return flags.empty() ? nullptr : flags.data();
}

/// The owners of a bake_rotation or bake_sample_times call: with offsets=, many (owners.hpp);
/// without, one owner (rows 0:K, its range and K - 1 stepped flags), whose errors are the
/// one-owner API's.
struct BakeOwnersArg {
  ok::owners::BakeOwners owners;
  bool batched = false;

  /// The one owner's options (without offsets=).
  ok::BakeOptions one_owner(ok::BakeOptions opt) const {
    opt.start = owners.start[0];
    opt.end = owners.end[0];
    return opt;
  }
};

BakeOwnersArg bake_owners(const char* fn, const Arg& times, nb::handle offsets, nb::handle start,
                          nb::handle end, nb::handle stepped) {
  BakeOwnersArg b;
  ok::owners::BakeOwners& o = b.owners;
  const std::size_t k = count(times.lead);
  const double* t = times.data();
  if (offsets.is_none()) {
    o.offsets = {0, k};
    o.start = {optional_number(fn, "start", start, t[0])};
    o.end = {optional_number(fn, "end", end, t[k - 1])};
    o.stepped = stepped_flags(fn, stepped, k);
    return b;
  }
  b.batched = true;
  o.offsets = offsets_arg(fn, offsets, k, "key_times");
  const std::size_t n = o.count();
  bool start_array = false, end_array = false;
  o.start = per_owner_number(fn, "start", start, n, start_array);
  o.end = per_owner_number(fn, "end", end, n, end_array);
  o.range_per_owner = start_array || end_array;
  o.stepped =
      flags_arg(fn, "stepped", stepped, k - n, "(K - O,) = (" + std::to_string(k - n) + ",)");
  return b;
}

/// The samples of every owner of a bake (owners::bake_sample_times; one owner's own call
/// without offsets=).
ok::owners::SampleTimes owners_sample_times(const char* fn, const Arg& times,
                                            const BakeOwnersArg& b, const ok::BakeOptions& opt) {
  ok::owners::SampleTimes all;
  run(fn, times.lead, [&] {
    if (b.batched) {
      all = ok::owners::bake_sample_times(times.data(), b.owners, opt);
    } else {
      all.times = ok::bake_sample_times(times.data(), count(times.lead),
                                        flags_or_null(b.owners.stepped), b.one_owner(opt));
      all.offsets = {0, all.times.size()};
    }
  });
  return all;
}

}  // namespace

namespace nanobind::detail {
/// NdArray results return their numpy array.
template <class T>
struct type_caster<NdArray<T>> {
  NB_TYPE_CASTER(NdArray<T>, const_name("numpy.ndarray"))
  bool from_python(handle, uint8_t, cleanup_list*) noexcept { return false; }
  static handle from_cpp(const NdArray<T>& a, rv_policy, cleanup_list*) noexcept {
    return a.object().inc_ref();
  }
};
}  // namespace nanobind::detail

NB_MODULE(_core, m) {
  m.doc() =
      "orientkit's native core: batch orientation mathematics on numpy arrays.\n\n"
      "Quaternions are [w, x, y, z]; angles are radians; column vectors, v' = R v; "
      "quat_multiply(b, a) applies a first. Leading dimensions broadcast; bad input raises "
      "InputError (a ValueError) naming the function, the argument and the first offending "
      "index, also as its attributes function, argument, index and owner.";
  m.attr("__version__") = ORIENTKIT_VERSION;

  {
    nb::module_ np = nb::module_::import_("numpy");
    numpy = new Numpy{np.attr("asarray"), np.attr("broadcast_to"), np.attr("empty"),
                      np.attr("ndarray"), np.attr("float64"),      np.attr("float32"),
                      np.attr("int64"),   np.attr("int32"),        np.attr("bool_")};
  }

  {
    nb::dict fields;
    for (const char* f : {"function", "argument", "index", "owner"}) fields[f] = nb::none();
    input_error_type = PyErr_NewExceptionWithDoc(
        "orientkit_native.InputError",
        "Bad input to an orientkit_native function (a ValueError). function: the function's "
        "name; argument: the parameter at fault, or None; index: the first offending element "
        "of that argument as passed (flat over its leading dimensions; in a call with offsets= "
        "the row over all owners), or None; owner: in a call with offsets=, the owner of that "
        "element, or None.",
        PyExc_ValueError, fields.ptr());
    if (!input_error_type) throw nb::python_error();
    m.attr("InputError") = nb::handle(input_error_type);  // the module keeps a reference too
  }
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ApiError& e) {
      raise_input_error(e);
    }
  });

  // The names each string argument accepts, name -> description, in the tables' order.
  const auto names = [](const auto& table) {
    nb::dict d;
    for (const auto& row : table) d[row.name] = row.description;
    return d;
  };
  m.attr("METHODS") = names(ok::kBakeMethods);
  m.attr("INTERPOLATION_METHODS") = names(ok::kInterpolationMethods);
  m.attr("REPRESENTATIONS") = names(ok::kRepresentations);
  m.attr("ORDERS") = names(ok::kAxisOrders);
  m.attr("ORTHO_METHODS") = names(ok::kOrthoMethods);

  result_class<BakeOutput>(
      m, "BakeResult",
      "bake_rotation's samples: times (S,), values (S, C), constant (S,) bool, "
      "offsets (O+1,) int64 (owner j's samples are rows offsets[j]:offsets[j+1]).",
      {{"times", &BakeOutput::times},
       {"values", &BakeOutput::values},
       {"constant", &BakeOutput::constant},
       {"offsets", &BakeOutput::offsets}});
  result_class<FitOutput>(m, "FitResult",
                          "fit_keys' keys: times (N,), values (N, C), constant (N,) bool, "
                          "handle_left and handle_right (N, C, 2), max_error (a float; (O,) with "
                          "offsets=), offsets (O+1,) int64 (curve j's keys are rows "
                          "offsets[j]:offsets[j+1]).",
                          {{"times", &FitOutput::times},
                           {"values", &FitOutput::values},
                           {"constant", &FitOutput::constant},
                           {"handle_left", &FitOutput::handle_left},
                           {"handle_right", &FitOutput::handle_right},
                           {"max_error", &FitOutput::max_error},
                           {"offsets", &FitOutput::offsets}});
  result_class<SlerpKeysOutput>(
      m, "SlerpKeysResult",
      "slerp_keys' keys: times (N,), values (N, 4), source (N,) int64 (the input key, -1 for an "
      "inserted one), slerp (N,) bool, handle_left and handle_right (N, 4, 2), free_left and "
      "free_right (N,) bool, flipped (K,) bool, segment_error (K - O,), offsets (O+1,) int64 "
      "(owner j's keys are rows offsets[j]:offsets[j+1]; its flipped flags the rows of its "
      "input keys k0:k1, its segment errors rows k0 - j:k1 - j - 1).",
      {{"times", &SlerpKeysOutput::times},
       {"values", &SlerpKeysOutput::values},
       {"source", &SlerpKeysOutput::source},
       {"slerp", &SlerpKeysOutput::slerp},
       {"handle_left", &SlerpKeysOutput::handle_left},
       {"handle_right", &SlerpKeysOutput::handle_right},
       {"free_left", &SlerpKeysOutput::free_left},
       {"free_right", &SlerpKeysOutput::free_right},
       {"flipped", &SlerpKeysOutput::flipped},
       {"segment_error", &SlerpKeysOutput::segment_error},
       {"offsets", &SlerpKeysOutput::offsets}});
  result_class<OrthonormalizeOutput>(
      m, "OrthonormalizeResult",
      "orthonormalize_scaled's repair: matrices (..., 3, 3), error_before and error_after (...), "
      "columns_reset (...) int32.",
      {{"matrices", &OrthonormalizeOutput::matrices},
       {"error_before", &OrthonormalizeOutput::error_before},
       {"error_after", &OrthonormalizeOutput::error_after},
       {"columns_reset", &OrthonormalizeOutput::columns_reset}});
  result_class<SampleTimesOutput>(
      m, "SampleTimes",
      "bake_sample_times with offsets=: times (S,), offsets (O+1,) "
      "int64 (owner j's times are rows offsets[j]:offsets[j+1]).",
      {{"times", &SampleTimesOutput::times}, {"offsets", &SampleTimesOutput::offsets}});
  result_class<SourceSamplesOutput>(
      m, "SourceSamples",
      "refine_source_samples' result: times (S,), offsets (O+1,) int64 (owner j's refined times "
      "rows offsets[j]:offsets[j+1]), deviation (O,) radians, values (S, C): the channels "
      "at the times, exactly what evaluate_keyed_curves gives there.",
      {{"times", &SourceSamplesOutput::times},
       {"offsets", &SourceSamplesOutput::offsets},
       {"deviation", &SourceSamplesOutput::deviation},
       {"values", &SourceSamplesOutput::values}});

  m.def(
      "quat_multiply",
      [](nb::handle a, nb::handle b) {
        return binary("quat_multiply", "a", a, {4}, "b", b, {4}, {4}, ok::batch::quat_multiply);
      },
      nb::arg("a").none(), nb::arg("b").none(),
      "Hamilton product a b of (..., 4) quaternions (textbook Eq. 2.24); b is applied first.");
  m.def(
      "quat_inverse",
      [](nb::handle q) { return unary("quat_inverse", "q", q, {4}, {4}, ok::batch::quat_inverse); },
      nb::arg("q").none(), "Inverse [w, -x, -y, -z] / |q|^2 of (..., 4) quaternions (Eq. 2.27).");
  m.def(
      "quat_normalize",
      [](nb::handle q) {
        return unary("quat_normalize", "q", q, {4}, {4}, ok::batch::quat_normalize);
      },
      nb::arg("q").none(), "q / |q| of (..., 4) quaternions (Eq. 2.28).");
  m.def(
      "quat_rotate",
      [](nb::handle q, nb::handle v) {
        return binary("quat_rotate", "q", q, {4}, "v", v, {3}, {3}, ok::batch::quat_rotate);
      },
      nb::arg("q").none(), nb::arg("v").none(), "Rotates (..., 3) vectors by q v q^-1 (Eq. 2.31).");
  m.def(
      "quat_from_matrix",
      [](nb::handle mat) {
        return unary("quat_from_matrix", "m", mat, {3, 3}, {4}, ok::batch::quat_from_matrix);
      },
      nb::arg("m").none(),
      "Unit quaternions (w >= 0) of (..., 3, 3) rotation matrices, by Shepperd's method.");
  m.def(
      "matrix_from_quat",
      [](nb::handle q) {
        return unary("matrix_from_quat", "q", q, {4}, {3, 3}, ok::batch::matrix_from_quat);
      },
      nb::arg("q").none(), "(..., 3, 3) rotation matrices of (..., 4) quaternions.");
  m.def(
      "quat_from_angles",
      [](nb::handle angles, nb::handle order, nb::handle kind) {
        const char* fn = "quat_from_angles";
        const ok::AxisOrder o = order_arg(fn, order);
        const ok::AngleKind k = kind_arg(fn, kind);
        Arg a = take(fn, "angles", angles, {3});
        Array out = make(a.lead, {4});
        const size_t n = count(a.lead);
        double* p = out.mutable_data();
        run(fn, a.lead, [&] { ok::batch::quat_from_angles(a.data(), o, k, p, n); });
        return out;
      },
      nb::arg("angles").none(), nb::arg("order").none() = "xyz", nb::arg("kind").none() = "fixed",
      "Quaternions of (..., 3) angles. kind='fixed': R = R_o3(a3) R_o2(a2) R_o1(a1); "
      "kind='euler': R = R_o1(a1) R_o2(a2) R_o3(a3).");
  m.def(
      "angles_from_quat",
      [](nb::handle q, nb::handle order, nb::handle kind) {
        const char* fn = "angles_from_quat";
        const ok::AxisOrder o = order_arg(fn, order);
        const ok::AngleKind k = kind_arg(fn, kind);
        Arg a = take(fn, "q", q, {4});
        Array out = make(a.lead, {3});
        const size_t n = count(a.lead);
        double* p = out.mutable_data();
        run(fn, a.lead, [&] { ok::batch::angles_from_quat(a.data(), o, k, p, n); });
        return out;
      },
      nb::arg("q").none(), nb::arg("order").none() = "xyz", nb::arg("kind").none() = "fixed",
      "(..., 3) angles of quaternions: Tait-Bryan middle angle in [-pi/2, pi/2], proper-Euler "
      "middle angle in [0, pi], outer angles in (-pi, pi]; third angle 0 at gimbal lock.");
  m.def(
      "quat_from_axis_angle",
      [](nb::handle axis, nb::handle angle) {
        return binary("quat_from_axis_angle", "axis", axis, {3}, "angle", angle, {}, {4},
                      ok::batch::quat_from_axis_angle);
      },
      nb::arg("axis").none(), nb::arg("angle").none(),
      "Quaternions of rotations by angle (...) about axis (..., 3) (Eq. 2.29).");
  m.def(
      "axis_angle_from_quat",
      [](nb::handle q) {
        const char* fn = "axis_angle_from_quat";
        Arg a = take(fn, "q", q, {4});
        Array axis = make(a.lead, {3});
        Array angle = make(a.lead, {});
        const size_t n = count(a.lead);
        double* pa = axis.mutable_data();
        double* pt = angle.mutable_data();
        run(fn, a.lead, [&] { ok::batch::axis_angle_from_quat(a.data(), pa, pt, n); });
        return nb::make_tuple(axis, angle);
      },
      nb::arg("q").none(),
      "(unit axis (..., 3), angle (...) in [0, pi]); the identity gives axis (1, 0, 0).");
  m.def(
      "quat_from_expmap",
      [](nb::handle v) {
        return unary("quat_from_expmap", "v", v, {3}, {4}, ok::batch::quat_from_expmap);
      },
      nb::arg("v").none(),
      "Quaternions of (..., 3) exponential-map rotation vectors (Grassia 1998).");
  m.def(
      "expmap_from_quat",
      [](nb::handle q) {
        return unary("expmap_from_quat", "q", q, {4}, {3}, ok::batch::expmap_from_quat);
      },
      nb::arg("q").none(), "(..., 3) rotation vectors with |v| <= pi.");
  m.def(
      "slerp",
      [](nb::handle q0, nb::handle q1, nb::handle t, nb::handle shortest_) {
        const char* fn = "slerp";
        const bool shortest = flag(fn, "shortest", shortest_);
        Arg a = take(fn, "q0", q0, {4});
        Arg b = take(fn, "q1", q1, {4});
        Arg c = take(fn, "t", t, {});
        const Shape lead = broadcast(fn, {&a, &b, &c});
        Array out = make(lead, {4});
        const size_t n = count(lead);
        double* p = out.mutable_data();
        run(fn, lead, [&] { ok::batch::slerp(a.data(), b.data(), c.data(), shortest, p, n); });
        return out;
      },
      nb::arg("q0").none(), nb::arg("q1").none(), nb::arg("t").none(),
      nb::arg("shortest").none() = true,
      "Spherical linear interpolation; shortest=True flips q1 when q0.q1 < 0.");
  m.def(
      "nlerp",
      [](nb::handle q0, nb::handle q1, nb::handle t) {
        const char* fn = "nlerp";
        Arg a = take(fn, "q0", q0, {4});
        Arg b = take(fn, "q1", q1, {4});
        Arg c = take(fn, "t", t, {});
        const Shape lead = broadcast(fn, {&a, &b, &c});
        Array out = make(lead, {4});
        const size_t n = count(lead);
        double* p = out.mutable_data();
        run(fn, lead, [&] { ok::batch::nlerp(a.data(), b.data(), c.data(), p, n); });
        return out;
      },
      nb::arg("q0").none(), nb::arg("q1").none(), nb::arg("t").none(),
      "Normalized linear interpolation along the shorter arc.");
  m.def(
      "quat_make_continuous",
      [](nb::handle q) {
        const char* fn = "quat_make_continuous";
        Arg a = take(fn, "q", q, {4});
        if (a.lead.size() != 1) fail(fn, "q must have shape (N, 4), got " + shape_str(a.lead), "q");
        Array out = make(a.lead, {4});
        const size_t n = count(a.lead);
        double* p = out.mutable_data();
        run(fn, a.lead, [&] { ok::batch::quat_make_continuous(a.data(), p, n); });
        return out;
      },
      nb::arg("q").none(), "Flips signs along an (N, 4) sequence so consecutive dots are >= 0.");
  m.def(
      "interpolate",
      [](nb::handle key_times, nb::handle key_quats, nb::handle sample_times, nb::handle method) {
        const char* fn = "interpolate";
        const ok::InterpolationMethod meth = interpolation_method_arg(fn, method);
        Arg times = take(fn, "key_times", key_times, {});
        Arg keys = take(fn, "key_quats", key_quats, {4});
        Arg samples = take(fn, "sample_times", sample_times, {});
        check_keys(fn, times, keys);
        check_samples(fn, samples);
        return interpolate_quats(fn, keys, times, samples, meth);
      },
      nb::arg("key_times").none(), nb::arg("key_quats").none(), nb::arg("sample_times").none(),
      nb::arg("method").none() = "slerp",
      "Piecewise interpolation (K,), (K, 4), (S,) -> (S, 4): 'slerp', 'squad' (C1, passes "
      "through the keys) or 'nlerp'; samples outside the keys hold the first/last key.");
  m.def(
      "interpolate_linear",
      [](nb::handle key_times, nb::handle key_values, nb::handle sample_times) {
        const char* fn = "interpolate_linear";
        Arg times = take(fn, "key_times", key_times, {});
        Arg samples = take(fn, "sample_times", sample_times, {});
        Array values = numbers(fn, "key_values", key_values);
        if (values.ndim() < 1)
          fail(fn, "key_values must be an array of shape (K, ...)", "key_values");
        Shape vshape(values.shape(), values.shape() + values.ndim());
        Shape tail(vshape.begin() + 1, vshape.end());
        Arg vals{"key_values", tail, values, Shape{vshape[0]}};
        check_keys(fn, times, vals);
        check_samples(fn, samples);
        Array out = make(samples.lead, tail);
        const size_t k = count(times.lead), s = count(samples.lead), w = count(tail);
        double* p = out.mutable_data();
        run(fn, times.lead, [&] {
          ok::batch::interpolate_linear(times.data(), vals.data(), k, w, samples.data(), s, p);
        });
        return out;
      },
      nb::arg("key_times").none(), nb::arg("key_values").none(), nb::arg("sample_times").none(),
      "Piecewise linear interpolation of (K, ...) values: the textbook's direct interpolation "
      "of angles, exponential maps or matrices.");
  m.def(
      "interpolate_axis_angle",
      [](nb::handle key_times, nb::handle key_axes, nb::handle key_angles,
         nb::handle sample_times) {
        const char* fn = "interpolate_axis_angle";
        Arg times = take(fn, "key_times", key_times, {});
        Arg axes = take(fn, "key_axes", key_axes, {3});
        Arg angles = take(fn, "key_angles", key_angles, {});
        Arg samples = take(fn, "sample_times", sample_times, {});
        check_keys(fn, times, axes);
        check_keys(fn, times, angles);
        check_samples(fn, samples);
        Array axis = make(samples.lead, {3});
        Array angle = make(samples.lead, {});
        const size_t k = count(times.lead), s = count(samples.lead);
        double* pa = axis.mutable_data();
        double* pt = angle.mutable_data();
        run(fn, times.lead, [&] {
          ok::batch::interpolate_axis_angle(times.data(), axes.data(), angles.data(), k,
                                            samples.data(), s, pa, pt);
        });
        return nb::make_tuple(axis, angle);
      },
      nb::arg("key_times").none(), nb::arg("key_axes").none(), nb::arg("key_angles").none(),
      nb::arg("sample_times").none(),
      "Axis-angle interpolation of textbook Fig. 2.22 -> (axes (S, 3), angles (S,)).");
  m.def(
      "orthonormalize",
      [](nb::handle mat, nb::handle method) {
        const char* fn = "orthonormalize";
        const ok::OrthoMethod meth = ortho_method_arg(fn, method);
        Arg a = take(fn, "m", mat, {3, 3});
        Array out = make(a.lead, {3, 3});
        const size_t n = count(a.lead);
        double* p = out.mutable_data();
        run(fn, a.lead, [&] { ok::batch::orthonormalize(a.data(), meth, p, n); });
        return out;
      },
      nb::arg("m").none(), nb::arg("method").none() = "nearest",
      "Repairs (..., 3, 3) matrices: 'cross' is textbook Fig. 2.14 on the columns (column 0 "
      "keeps its direction); 'nearest' is the closest rotation in the Frobenius norm.");
  m.def(
      "orthonormalize_scaled",
      [](nb::handle mat, nb::handle method, nb::handle keep_scale_, nb::object scale_tolerance) {
        const char* fn = "orthonormalize_scaled";
        const bool keep_scale = flag(fn, "keep_scale", keep_scale_);
        const ok::OrthoMethod meth = ortho_method_arg(fn, method);
        const bool drift = !scale_tolerance.is_none();
        const double tol = drift ? nb::cast<double>(scale_tolerance) : 0.0;
        if (!(tol >= 0.0)) fail(fn, "scale_tolerance must be >= 0 (or inf)", "scale_tolerance");
        Arg a = take(fn, "m", mat, {3, 3});
        Array out = make(a.lead, {3, 3});
        Array before = make(a.lead, {});
        Array after = make(a.lead, {});
        const size_t n = count(a.lead);
        NdArray<std::int32_t> reset(a.lead);
        double* p = out.mutable_data();
        double* pb = before.mutable_data();
        double* pa = after.mutable_data();
        std::int32_t* pr = reset.mutable_data();
        std::fill(pr, pr + n, 0);
        run(fn, a.lead, [&] {
          ok::batch::orthonormalize_scaled(a.data(), meth, keep_scale, p, pb, pa, n, tol,
                                           drift ? pr : nullptr);
        });
        return OrthonormalizeOutput{out, before, after, reset};
      },
      nb::arg("m").none(), nb::arg("method").none() = "nearest",
      nb::arg("keep_scale").none() = true, nb::arg("scale_tolerance").none() = nb::none(),
      "Repairs the rotation part of (..., 3, 3) scaled matrices (rotation times column scale) "
      "with orthonormalize(method) -> OrthonormalizeResult(matrices (..., 3, 3), error_before "
      "(...), error_after (...), columns_reset (...) int32). Column lengths are the scale, all "
      "three negative for a negative determinant (a mirror, as Blender decomposes it); "
      "keep_scale=False gives unit scale, mirror kept. The errors are max |X^T X - I| of the "
      "column-normalized rotation part before and after. With scale_tolerance (keep_scale): "
      "column lengths within it of 1 are drift and become exactly 1 (sign kept), larger "
      "differences are kept, and columns_reset counts the columns reset per matrix (all zero "
      "without scale_tolerance).");

  m.def(
      "bake_rotation",
      [](nb::handle key_times, nb::handle key_values, nb::handle representation, nb::handle order,
         nb::handle method, double step, nb::object start, nb::object end, nb::object stepped,
         nb::handle keep_spins, nb::handle wraps, nb::object curve_values, nb::object offsets,
         int threads) {
        const char* fn = "bake_rotation";
        check_threads(fn, threads);
        ok::BakeOptions opt;
        opt.representation = representation_arg(fn, representation);
        opt.order = order_arg(fn, order);
        opt.method = bake_method_arg(fn, method);
        opt.step = step;
        opt.keep_spins = flag(fn, "keep_spins", keep_spins);
        opt.wraps = flag(fn, "wraps", wraps);
        const Py_ssize_t width = static_cast<Py_ssize_t>(ok::channel_count(opt.representation));
        Arg times = take(fn, "key_times", key_times, {});
        Arg values = take(fn, "key_values", key_values, {width});
        check_keys(fn, times, values);
        const BakeOwnersArg o = bake_owners(fn, times, offsets, start, end, stepped);
        std::optional<Arg> curves;
        std::vector<std::size_t> sample_offsets;
        if (!curve_values.is_none()) {
          sample_offsets = owners_sample_times(fn, times, o, opt).offsets;
          const std::size_t s = sample_offsets.back();
          curves = take(fn, "curve_values", curve_values, {width});
          if (curves->lead != Shape{static_cast<Py_ssize_t>(s)}) {
            fail(fn,
                 "curve_values must hold the curves at the " + std::to_string(s) +
                     " bake_sample_times, got leading shape " + shape_str(curves->lead),
                 "curve_values");
          }
        }
        ok::owners::BakeResult all;
        const double* curve = curves ? curves->data() : nullptr;
        run(fn, times.lead, [&] {
          if (o.batched) {
            all = ok::owners::bake_rotation(times.data(), values.data(), o.owners, opt, curve,
                                            curve ? sample_offsets.data() : nullptr, threads);
            return;
          }
          static_cast<ok::BakeResult&>(all) =
              ok::bake_rotation(times.data(), values.data(), count(times.lead),
                                flags_or_null(o.owners.stepped), o.one_owner(opt), curve);
          all.offsets = {0, all.times.size()};
        });
        const auto s = static_cast<Py_ssize_t>(all.times.size());
        return BakeOutput{adopt(std::move(all.times), {s}),
                          adopt(std::move(all.values), {s, width}),
                          adopt(std::move(all.constant), {s}), offsets_array(all.offsets)};
      },
      nb::arg("key_times").none(), nb::arg("key_values").none(),
      nb::arg("representation").none() = "quaternion", nb::arg("order").none() = "xyz",
      nb::arg("method").none() = "slerp", nb::arg("step") = 1.0,
      nb::arg("start").none() = nb::none(), nb::arg("end").none() = nb::none(),
      nb::arg("stepped").none() = nb::none(), nb::arg("keep_spins").none() = true,
      nb::arg("wraps").none() = true, nb::arg("curve_values").none() = nb::none(),
      nb::arg("offsets").none() = nb::none(), nb::arg("threads") = 0,
      "Bakes keys (K,), (K, C) in a representation ('quaternion' [w,x,y,z], 'axis_angle' "
      "[angle,x,y,z], 'fixed' or 'euler' angles in `order`) into samples every `step` over "
      "[start, end] plus every key: returns BakeResult(times (S,), values (S, C), constant (S,) "
      "bool, offsets (O+1,) int64). Values are continuous; stepped segments (K-1 flags) hold "
      "their first key, marked constant; keep_spins keeps keyed turns of more than half a turn "
      "(wraps=False: every such turn, none taken for a wrap of dense samples, so the keys keep "
      "their angles). "
      "curve_values (S, C), the original curves at bake_sample_times, makes each segment's "
      "progress follow their easing (timing 'keys'). offsets (O+1,): many owners in one call, "
      "owner j's keys rows offsets[j]:offsets[j+1]; start/end a number or (O,), stepped (K-O,) "
      "(each owner's K_j-1 flags), curve_values the owners' samples concatenated; owner j's "
      "samples are rows result.offsets[j]:result.offsets[j+1], exactly its one-owner "
      "bake. " THREADS_DOC_PER("16384 samples"));
  m.def(
      "bake_sample_times",
      [](nb::handle key_times, double step, nb::object start, nb::object end, nb::object stepped,
         nb::object offsets) -> nb::object {
        const char* fn = "bake_sample_times";
        Arg times = take(fn, "key_times", key_times, {});
        if (times.lead.size() != 1 || times.lead[0] == 0) {
          fail(fn, "key_times must have shape (K,) with K >= 1, got " + shape_str(times.lead),
               "key_times");
        }
        ok::BakeOptions opt;
        opt.step = step;
        const BakeOwnersArg o = bake_owners(fn, times, offsets, start, end, stepped);
        ok::owners::SampleTimes out = owners_sample_times(fn, times, o, opt);
        const auto s = static_cast<Py_ssize_t>(out.times.size());
        nb::object result = adopt(std::move(out.times), {s});
        if (!o.batched) return result;
        return nb::cast(SampleTimesOutput{result, offsets_array(out.offsets)}, nb::rv_policy::move);
      },
      nb::arg("key_times").none(), nb::arg("step") = 1.0, nb::arg("start").none() = nb::none(),
      nb::arg("end").none() = nb::none(), nb::arg("stepped").none() = nb::none(),
      nb::arg("offsets").none() = nb::none(),
      "The sample times bake_rotation uses for these keys and options: an (S,) array, or with "
      "offsets= (as bake_rotation takes it) SampleTimes(times (S,), offsets (O+1,) int64).");
  m.def(
      "evaluate_keyed_curves",
      [](nb::handle co, nb::handle handle_left, nb::handle handle_right, nb::handle interpolation,
         nb::handle offsets, nb::handle times, nb::handle time_offsets) {
        const char* fn = "evaluate_keyed_curves";
        const KeyedCurvesArg keyed(fn, co, handle_left, handle_right, interpolation, offsets);
        const ok::KeyedCurves& curves = keyed.curves;
        Arg t = take(fn, "times", times, {});
        if (t.lead.size() != 1) fail(fn, "times must have shape (S,)", "times");
        const std::vector<std::size_t> per_curve =
            offsets_arg(fn, time_offsets, count(t.lead), "times");
        if (per_curve.size() != curves.offsets.size()) {
          fail(fn, "time_offsets must have one entry per entry of offsets", "time_offsets");
        }
        std::vector<double> out;
        run(fn, t.lead, [&] { out = ok::evaluate_keyed_curves(curves, t.data(), per_curve); });
        return adopt(std::move(out), {t.lead[0]});
      },
      nb::arg("co").none(), nb::arg("handle_left").none(), nb::arg("handle_right").none(),
      nb::arg("interpolation").none(), nb::arg("offsets").none(), nb::arg("times").none(),
      nb::arg("time_offsets").none(),
      "Keyframed curves evaluated as Blender's FCurve.evaluate does (constant extrapolation; "
      "interpolation 0 constant, 1 linear, 2 bezier, Blender's Keyframe codes): curve c's keys "
      "are rows offsets[c]:offsets[c+1] of co, handle_left, handle_right ((K, 2) (time, value), "
      "float32 as Blender stores them) and interpolation (K,); its times rows "
      "time_offsets[c]:time_offsets[c+1] of times (S,). Returns (S,) float64 values (the "
      "float32 results).");
  m.def(
      "refine_source_samples",
      [](nb::handle co, nb::handle handle_left, nb::handle handle_right, nb::handle interpolation,
         nb::handle offsets, nb::handle times, nb::handle time_offsets, nb::handle source,
         nb::handle order, nb::handle held, double budget, double min_interval, int threads) {
        const char* fn = "refine_source_samples";
        check_threads(fn, threads);
        const ok::Representation rep = representation_arg(fn, source, "source");
        const ok::AxisOrder o = order_arg(fn, order, "order");
        const KeyedCurvesArg keyed(fn, co, handle_left, handle_right, interpolation, offsets);
        const ok::KeyedCurves& curves = keyed.curves;
        Arg t = take(fn, "times", times, {});
        if (t.lead.size() != 1) fail(fn, "times must have shape (S,)", "times");
        const std::size_t n = count(t.lead);
        const std::vector<std::size_t> per_owner = offsets_arg(fn, time_offsets, n, "times");
        const auto flags = flags_arg(fn, "held", held, n, "(" + std::to_string(n) + ",)");
        ok::SourceSamples out;
        run(fn, t.lead, [&] {
          out = ok::refine_source_samples(curves, rep, o, t.data(), per_owner, flags_or_null(flags),
                                          budget, min_interval, threads);
        });
        const auto s = static_cast<Py_ssize_t>(out.times.size());
        const auto owners = static_cast<Py_ssize_t>(out.deviation.size());
        const auto width = static_cast<Py_ssize_t>(ok::channel_count(rep));
        return SourceSamplesOutput{adopt(std::move(out.times), {s}), offsets_array(out.offsets),
                                   adopt(std::move(out.deviation), {owners}),
                                   adopt(std::move(out.values), {s, width})};
      },
      nb::arg("co").none(), nb::arg("handle_left").none(), nb::arg("handle_right").none(),
      nb::arg("interpolation").none(), nb::arg("offsets").none(), nb::arg("times").none(),
      nb::arg("time_offsets").none(), nb::arg("source").none(), nb::arg("order").none() = "xyz",
      nb::arg("held").none() = nb::none(), nb::kw_only(), nb::arg("budget"),
      nb::arg("min_interval"), nb::arg("threads") = 0,
      "The sample times of many owners' keyed rotations refined until the rotation the curves "
      "play (as evaluate_keyed_curves evaluates them; quaternion channels and the axis-angle "
      "axis normalised, angles composed) stays within `budget` radians of the shortest slerp "
      "of consecutive samples at every time: owner j's channels are curves j*C..j*C+C-1 "
      "(C channels of `source` in its native layout and `order`), its times (strictly "
      "increasing) rows time_offsets[j]:time_offsets[j+1]. Intervals starting at a `held` "
      "sample (S,) flags are kept as they are. Intervals are halved down to min_interval. "
      "Returns SourceSamples(times, offsets (O+1,), deviation (O,), values (S, C): the "
      "channels at the times, as evaluate_keyed_curves gives them): deviation[j] a rigorous "
      "bound of the angle between owner j's played rotation and that slerp over all its "
      "intervals not held, above budget only where min_interval could not reach it. " THREADS_DOC);
  m.def(
      "convert_rotation",
      [](nb::handle values, nb::handle source, nb::handle target, nb::handle source_order,
         nb::handle target_order, nb::object offsets, int threads) {
        const char* fn = "convert_rotation";
        check_threads(fn, threads);
        const ok::Representation from = representation_arg(fn, source, "source");
        const ok::Representation to = representation_arg(fn, target, "target");
        const ok::AxisOrder fo = order_arg(fn, source_order, "source_order");
        const ok::AxisOrder to_o = order_arg(fn, target_order, "target_order");
        Arg v = take(fn, "values", values, {static_cast<Py_ssize_t>(ok::channel_count(from))});
        if (v.lead.size() != 1) fail(fn, "values must be a (N, C) sequence", "values");
        const size_t n = count(v.lead);
        std::vector<double> out;
        if (offsets.is_none()) {
          run(fn, v.lead, [&] { out = ok::convert_rotation(v.data(), n, from, fo, to, to_o); });
        } else {
          const std::vector<std::size_t> off = offsets_arg(fn, offsets, n, "values");
          run(fn, v.lead, [&] {
            out = ok::convert_rotation_owners(v.data(), off, from, fo, to, to_o, threads);
          });
        }
        return adopt(std::move(out), {v.lead[0], static_cast<Py_ssize_t>(ok::channel_count(to))});
      },
      nb::arg("values").none(), nb::arg("source").none(), nb::arg("target").none(),
      nb::arg("source_order").none() = "xyz", nb::arg("target_order").none() = "xyz",
      nb::arg("offsets").none() = nb::none(), nb::arg("threads") = 0,
      "Converts an (N, C) sequence between representations ('quaternion', 'axis_angle', "
      "'fixed', 'euler'), same orientations, values continuous along the sequence. offsets "
      "(O+1,): many owners in one call, owner j's rows offsets[j]:offsets[j+1], each continuous "
      "along its own rows, exactly its one-owner call's. " THREADS_DOC);
  m.def(
      "fit_keys",
      [](nb::handle times, nb::handle values, nb::handle representation, nb::handle order,
         double tolerance, nb::handle required, nb::handle constant, nb::handle candidate,
         double min_spacing, nb::object offsets, int threads) {
        const char* fn = "fit_keys";
        check_threads(fn, threads);
        if (!(min_spacing >= 0.0 && min_spacing <= 1e300)) {
          fail(fn, "min_spacing must be a finite time >= 0, got " + std::to_string(min_spacing),
               "min_spacing");
        }
        ok::FitOptions opt;
        opt.representation = representation_arg(fn, representation);
        opt.order = order_arg(fn, order);
        opt.tolerance = tolerance;
        opt.min_spacing = min_spacing;
        const auto width = static_cast<Py_ssize_t>(ok::channel_count(opt.representation));
        Arg t = take(fn, "times", times, {});
        Arg v = take(fn, "values", values, {width});
        check_keys(fn, t, v);
        const size_t n = count(t.lead);
        const bool batched = !offsets.is_none();
        const std::vector<std::size_t> off =
            batched ? offsets_arg(fn, offsets, n, "times") : std::vector<std::size_t>{0, n};
        const std::string shape = "(" + std::to_string(n) + ",)";
        const auto req = flags_arg(fn, "required", required, n, shape);
        const auto con = flags_arg(fn, "constant", constant, n, shape);
        const auto cand = flags_arg(fn, "candidate", candidate, n, shape);
        ok::owners::FitResult all;
        run(fn, t.lead, [&] {
          if (batched) {
            all = ok::owners::fit_keys(t.data(), v.data(), off, flags_or_null(req),
                                       flags_or_null(con), flags_or_null(cand), opt, threads);
            return;
          }
          static_cast<ok::FitResult&>(all) =
              ok::fit_keys(t.data(), v.data(), n, flags_or_null(req), flags_or_null(con),
                           flags_or_null(cand), opt);
          all.offsets = {0, all.times.size()};
        });
        const auto k = static_cast<Py_ssize_t>(all.times.size());
        const auto o = static_cast<Py_ssize_t>(off.size() - 1);
        nb::object error =
            batched ? adopt(std::move(all.max_errors), {o}) : nb::object(nb::float_(all.max_error));
        return FitOutput{adopt(std::move(all.times), {k}),
                         adopt(std::move(all.values), {k, width}),
                         adopt(std::move(all.constant), {k}),
                         adopt(std::move(all.handle_left), {k, width, 2}),
                         adopt(std::move(all.handle_right), {k, width, 2}),
                         error,
                         offsets_array(all.offsets)};
      },
      nb::arg("times").none(), nb::arg("values").none(),
      nb::arg("representation").none() = "quaternion", nb::arg("order").none() = "xyz",
      nb::arg("tolerance") = kDefaultTolerance, nb::arg("required").none() = nb::none(),
      nb::arg("constant").none() = nb::none(), nb::arg("candidate").none() = nb::none(),
      nb::arg("min_spacing") = 0.0, nb::arg("offsets").none() = nb::none(), nb::arg("threads") = 0,
      "The fewest Bezier keys reproducing a densely sampled orientation curve (M,), (M, C) "
      "within `tolerance` radians at every time (default 0.5 degree, the add-on's): returns "
      "FitResult(times (N,), values (N, C), "
      "constant (N,), handle_left (N, C, 2), handle_right (N, C, 2), max_error, offsets (O+1,) "
      "int64). Handles are (time, value) at a third of each segment, so each channel is the "
      "cubic Hermite curve Blender evaluates for BEZIER keys with FREE handles. max_error bounds, "
      "at every time, the angle between the curves as Blender stores them (float32) and the "
      "slerp between consecutive samples; finite, at most pi. required/constant/candidate: (M,) "
      "flags (default: first and last / none / integer times). Keys other than required ones "
      "are at least min_spacing apart (Blender merges keys closer than 0.01 frame). Times and "
      "values beyond float32's range are refused. offsets (O+1,): many curves in one call, "
      "curve j's samples rows offsets[j]:offsets[j+1] of every per-sample input; its keys are "
      "rows result.offsets[j]:result.offsets[j+1] and max_error is then (O,), each exactly the "
      "one-curve fit. " THREADS_DOC);
  m.def(
      "slerp_keys",
      [](nb::handle key_times, nb::handle key_quats, nb::handle slerp, nb::handle keep_sign,
         double tolerance, double min_spacing, nb::object offsets) {
        const char* fn = "slerp_keys";
        Arg t = take(fn, "key_times", key_times, {});
        Arg q = take(fn, "key_quats", key_quats, {4});
        check_keys(fn, t, q);
        const size_t k = count(t.lead);
        const bool batched = !offsets.is_none();
        const std::vector<std::size_t> off =
            batched ? offsets_arg(fn, offsets, k, "key_times") : std::vector<std::size_t>{0, k};
        const std::string shape = "(" + std::to_string(k) + ",)";
        const auto on = flags_arg(fn, "slerp", slerp, k, shape);
        const auto keep = flags_arg(fn, "keep_sign", keep_sign, k, shape);
        ok::SlerpKeysOptions opt;
        opt.tolerance = tolerance;
        opt.min_spacing = min_spacing;
        ok::owners::SlerpKeysResult r;
        run(fn, t.lead, [&] {
          if (batched) {
            r = ok::owners::slerp_keys(t.data(), q.data(), off, flags_or_null(on),
                                       flags_or_null(keep), opt);
            return;
          }
          static_cast<ok::SlerpKeysResult&>(r) =
              ok::slerp_keys(t.data(), q.data(), k, flags_or_null(on), flags_or_null(keep), opt);
          r.offsets = {0, r.times.size()};
        });
        const auto n = static_cast<Py_ssize_t>(r.times.size());
        const auto segments = static_cast<Py_ssize_t>(r.segment_error.size());
        return SlerpKeysOutput{adopt(std::move(r.times), {n}),
                               adopt(std::move(r.values), {n, 4}),
                               adopt(std::move(r.source), {n}),
                               adopt(std::move(r.slerp), {n}),
                               adopt(std::move(r.handle_left), {n, 4, 2}),
                               adopt(std::move(r.handle_right), {n, 4, 2}),
                               adopt(std::move(r.free_left), {n}),
                               adopt(std::move(r.free_right), {n}),
                               adopt(std::move(r.flipped), {static_cast<Py_ssize_t>(k)}),
                               adopt(std::move(r.segment_error), {segments}),
                               offsets_array(r.offsets)};
      },
      nb::arg("key_times").none(), nb::arg("key_quats").none(),
      nb::arg("slerp").none() = nb::none(), nb::arg("keep_sign").none() = nb::none(),
      nb::arg("tolerance") = kDefaultTolerance, nb::arg("min_spacing") = 0.0,
      nb::arg("offsets").none() = nb::none(),
      "Bezier keys whose per-channel curves play slerp between (K,) times and (K, 4) [w, x, y, "
      "z] keys of any non-zero length: returns SlerpKeysResult. Keys are sign-aligned in order "
      "(flipped), except across segments flagged keep_sign (K,); segments flagged slerp (K,; "
      "default all) get FREE handles at a third of the segment in time with the slerp end "
      "slopes d0 = theta/sin(theta) (u1 - cos(theta) u0), d1 = theta/sin(theta) (cos(theta) u1 - "
      "u0), which keep the normalized curve on slerp's great circle (speed error 0.010 deg at "
      "90 deg between keys, 0.30 deg at 179 deg); the curve's first left and last right handles "
      "mirror their keys' other ones. free_left/free_right say which handles to write (the "
      "others hold the key itself). tolerance > 0 (radians; default 0.5 degree, the add-on's; 0 "
      "adds no key): a slerp segment whose error exceeds it gets the fewest inserted keys "
      "(source -1, float32-rounded, at least "
      "min_spacing apart) that bring each piece within it; segment_error (K - 1,) is each input "
      "segment's largest error afterwards (0 where not slerp). offsets (O+1,): many owners in "
      "one call, owner j's keys rows offsets[j]:offsets[j+1] of key_times, key_quats, slerp and "
      "keep_sign; its keys are rows result.offsets[j]:result.offsets[j+1], its source indices "
      "counted in its own keys, each exactly its one-owner call.");
}
