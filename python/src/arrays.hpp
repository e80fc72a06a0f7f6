#pragma once
/// numpy in and out for the bindings: every array argument is checked here (dtype, shape, the
/// row counts that must agree) and refused with an error naming the argument, because the
/// library's contracts (UKFPANO_ENSURE) abort the process instead of raising. Arrays come in
/// without a copy when they are C-contiguous of the right dtype; results leave without one
/// where the C++ layout is numpy's (a std::vector moved into the array's owner).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "ukfpano/filter/imu_types.hpp"

namespace ukfpano::python {

namespace nb = nanobind;

/// str(obj) as UTF-8.
inline std::string text(nb::handle obj) { return nb::str(obj).c_str(); }

/// A read-only C-contiguous view of an argument, with the object that owns it.
template <class T>
using InArray = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;

/// The dtype name numpy gives T ("float64", "uint8", "bool").
template <class T>
const char* dtypeName();

/// `obj` as a C-contiguous array of T with shape `shape` (-1: any size, >= 0: exactly that);
/// lists and tuples are converted (numpy.asarray), non-contiguous arrays copied. Throws
/// TypeError for another dtype and ValueError for another shape, both naming `name` and the
/// shape expected ("N" for the free extents, in the order given by `dims`).
template <class T>
InArray<T> asArray(nb::handle obj, const char* name, std::initializer_list<std::int64_t> shape,
                   const char* dims);

/// Throws ValueError "NAME: has ROWS rows, but REF has N" unless rows == n.
void requireRows(const char* name, std::size_t rows, const char* ref, std::size_t n);

/// A numpy array of T that owns `values` (moved in: no copy), viewed with `shape` and element
/// `strides` (row-major when empty). Owner is T or a fixed-size block of T (Eigen matrices).
template <class T, class Owner>
nb::ndarray<nb::numpy, T> ownedArray(std::vector<Owner>&& values,
                                     std::initializer_list<std::size_t> shape,
                                     std::initializer_list<std::int64_t> strides = {}) {
  auto* owner = new std::vector<Owner>(std::move(values));
  nb::capsule deleter(owner, [](void* p) noexcept { delete static_cast<std::vector<Owner>*>(p); });
  return nb::ndarray<nb::numpy, T>(reinterpret_cast<T*>(owner->data()), shape.size(), shape.begin(),
                                   deleter, strides.size() ? strides.begin() : nullptr);
}

/// A zero-filled numpy array of T with `shape` (row-major), for results laid out anew.
template <class T>
nb::ndarray<nb::numpy, T> newArray(std::initializer_list<std::size_t> shape) {
  std::size_t n = 1;
  for (std::size_t s : shape) n *= s;
  // std::vector<bool> packs bits: bools are kept as bytes.
  using Storage = std::conditional_t<std::is_same_v<T, bool>, std::uint8_t, T>;
  return ownedArray<T, Storage>(std::vector<Storage>(n), shape);
}

/// (N, 4) float64 rows w, x, y, z of Hamilton quaternions (the CSV's order; Eigen stores
/// x, y, z, w, so this is a copy).
nb::ndarray<nb::numpy, double> quatArray(const std::vector<Quat>& q);

/// A rotation log from numpy: `t` (N,) s strictly increasing, `q` (N, 4) w, x, y, z (normalised
/// here), `valid` (N,) bool or None (all valid). ValueError naming the argument for a time that
/// does not increase, or a valid row that is not finite or has no norm.
RotationLog rotationLog(nb::handle t, nb::handle q, nb::handle valid, const char* t_name,
                        const char* q_name, const char* valid_name);

/// One dict per interval: source, channel, kind, t_start, t_end (s), first, count.
nb::list faultList(const std::vector<FaultInterval>& faults);

}  // namespace ukfpano::python
