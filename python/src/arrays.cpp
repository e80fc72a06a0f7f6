#include "arrays.hpp"

#include <nanobind/stl/string.h>

#include <cmath>
#include <cstdint>
#include <string>

namespace ukfpano::python {
namespace {

/// A quaternion whose norm is this close to 1 is taken as it is.
constexpr double kUnitNormTolerance = 1e-12;

std::string shapeText(nb::handle array) { return text(nb::str(array.attr("shape"))); }

/// "(N, 3)" from the expected shape: free extents named by `dims`, one letter each.
std::string expectedText(std::initializer_list<std::int64_t> shape, const char* dims) {
  std::string text = "(";
  std::size_t free = 0;
  for (std::int64_t s : shape) {
    if (text.size() > 1) text += ", ";
    text += s < 0 ? std::string(1, dims[free++]) : std::to_string(s);
  }
  return text + (shape.size() == 1 ? ",)" : ")");
}

}  // namespace

template <>
const char* dtypeName<double>() {
  return "float64";
}
template <>
const char* dtypeName<std::uint8_t>() {
  return "uint8";
}
template <>
const char* dtypeName<bool>() {
  return "bool";
}

template <class T>
InArray<T> asArray(nb::handle obj, const char* name, std::initializer_list<std::int64_t> shape,
                   const char* dims) {
  const nb::module_ np = nb::module_::import_("numpy");
  nb::object array = np.attr("asarray")(obj);
  const std::string dtype = text(nb::str(array.attr("dtype")));
  if (dtype != dtypeName<T>())
    throw nb::type_error((std::string(name) + ": expected a " + dtypeName<T>() +
                          " array of shape " + expectedText(shape, dims) + ", got " + dtype)
                             .c_str());
  const auto ndim = nb::cast<std::size_t>(array.attr("ndim"));
  bool fits = ndim == shape.size();
  if (fits) {
    const nb::tuple extents = nb::cast<nb::tuple>(array.attr("shape"));
    std::size_t axis = 0;
    for (std::int64_t s : shape) {
      const auto extent = nb::cast<std::int64_t>(extents[axis++]);
      fits = fits && (s < 0 || extent == s);
    }
  }
  if (!fits)
    throw nb::value_error((std::string(name) + ": expected shape " + expectedText(shape, dims) +
                           ", got " + shapeText(array))
                              .c_str());
  if (!nb::cast<bool>(array.attr("flags")["C_CONTIGUOUS"]))
    array = np.attr("ascontiguousarray")(array);
  return nb::cast<InArray<T>>(array);
}

template InArray<double> asArray<double>(nb::handle, const char*,
                                         std::initializer_list<std::int64_t>, const char*);
template InArray<std::uint8_t> asArray<std::uint8_t>(nb::handle, const char*,
                                                     std::initializer_list<std::int64_t>,
                                                     const char*);
template InArray<bool> asArray<bool>(nb::handle, const char*, std::initializer_list<std::int64_t>,
                                     const char*);

void requireRows(const char* name, std::size_t rows, const char* ref, std::size_t n) {
  if (rows != n)
    throw nb::value_error((std::string(name) + ": has " + std::to_string(rows) + " rows, but " +
                           ref + " has " + std::to_string(n))
                              .c_str());
}

nb::ndarray<nb::numpy, double> quatArray(const std::vector<Quat>& q) {
  std::vector<double> wxyz(4 * q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    wxyz[4 * i] = q[i].w();
    wxyz[4 * i + 1] = q[i].x();
    wxyz[4 * i + 2] = q[i].y();
    wxyz[4 * i + 3] = q[i].z();
  }
  return ownedArray<double, double>(std::move(wxyz), {q.size(), 4});
}

RotationLog rotationLog(nb::handle t, nb::handle q, nb::handle valid, const char* t_name,
                        const char* q_name, const char* valid_name) {
  const InArray<double> ta = asArray<double>(t, t_name, {-1}, "N");
  const InArray<double> qa = asArray<double>(q, q_name, {-1, 4}, "N");
  const std::size_t n = ta.shape(0);
  requireRows(q_name, qa.shape(0), t_name, n);
  RotationLog log;
  log.t.assign(ta.data(), ta.data() + n);
  log.valid.assign(n, true);
  if (!valid.is_none()) {
    const InArray<bool> va = asArray<bool>(valid, valid_name, {-1}, "N");
    requireRows(valid_name, va.shape(0), t_name, n);
    log.valid.assign(va.data(), va.data() + n);
  }
  log.q_world_body.resize(n, Quat::Identity());
  const double* d = qa.data();
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0 && !(log.t[i] > log.t[i - 1]))
      throw nb::value_error(
          (std::string(t_name) + ": times must increase strictly (row " + std::to_string(i) + ")")
              .c_str());
    if (!log.valid[i]) continue;
    const Quat qi(d[4 * i], d[4 * i + 1], d[4 * i + 2], d[4 * i + 3]);
    const double norm = qi.norm();
    if (!std::isfinite(norm) || norm < 1e-9)
      throw nb::value_error((std::string(q_name) + ": row " + std::to_string(i) +
                             " is not a rotation (not finite or zero); mark it invalid")
                                .c_str());
    // Unit quaternions pass unchanged (bit for bit what the CLI's loaders give); others are
    // normalised.
    log.q_world_body[i] = std::abs(norm - 1.0) > kUnitNormTolerance ? qi.normalized() : qi;
  }
  return log;
}

nb::list faultList(const std::vector<FaultInterval>& faults) {
  nb::list list;
  for (const FaultInterval& f : faults) {
    nb::dict d;
    d["source"] = f.source;
    d["channel"] = f.channel;
    d["kind"] = f.kind;
    d["t_start"] = f.t_start;
    d["t_end"] = f.t_end;
    d["first"] = f.first;
    d["count"] = f.count;
    list.append(d);
  }
  return list;
}

}  // namespace ukfpano::python
