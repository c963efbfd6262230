//! \file bind_helpers.hpp
//! \brief Helpers shared by the binding files: field-by-field binding of parameter structs with
//! shape-checked Eigen fields (ValueError naming the field) and in-place numpy views.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "auvfunnel/common.hpp"
#include "auvfunnel/navigation.hpp"
#include "auvfunnel/thrusters.hpp"

namespace py = pybind11;

namespace auvfunnel::bindings {

//! Converts obj to a float64 array of the shape of T, raising ValueError naming `field`.
template <typename T>
T to_eigen(const py::handle& obj, const std::string& field) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>();
  }
  if (!a) throw py::value_error(field + ": expected an array of numbers");
  constexpr int rows = T::RowsAtCompileTime, cols = T::ColsAtCompileTime;
  const bool vector_ok = cols == 1 && a.ndim() == 1 && a.shape(0) == rows;
  const bool matrix_ok = a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols;
  if (!vector_ok && !matrix_ok) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d)
      shape += std::to_string(a.shape(d)) + (d + 1 < a.ndim() || a.ndim() == 1 ? "," : "");
    shape += ")";
    const std::string expected =
        cols == 1 ? "(" + std::to_string(rows) + ",)"
                  : "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
    throw py::value_error(field + ": expected shape " + expected + ", got " + shape);
  }
  T out;
  auto r = a.unchecked();
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) out(i, j) = a.ndim() == 1 ? r(i) : a.at(i, j);
  return out;
}

//! Binds an Eigen field: reading gives a writable numpy view into the struct, writing checks
//! the shape (ValueError naming the field).
template <typename C, typename T, typename Class>
void eigen_field(Class& cls, const char* name, T C::* member, const char* doc) {
  const std::string field = name;
  cls.def_property(
      name, [member](C& self) -> T& { return self.*member; },
      [member, field](C& self, const py::object& value) {
        self.*member = to_eigen<T>(value, field);
      },
      py::return_value_policy::reference_internal, doc);
}

//! Converts a sequence of rows (n x 6) into std::vector<Vector6>, ValueError naming field.
inline std::vector<Vector6> to_rows(const py::handle& obj, const std::string& field) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::value_error(field + ": expected an (n, 6) array of numbers");
  if (a.ndim() != 2 || a.shape(1) != 6)
    throw py::value_error(
        field + ": expected shape (n, 6), got ndim " + std::to_string(a.ndim()) +
        (a.ndim() >= 2 ? " with " + std::to_string(a.shape(1)) + " columns" : ""));
  std::vector<Vector6> rows(std::size_t(a.shape(0)));
  auto r = a.unchecked<2>();
  for (py::ssize_t k = 0; k < a.shape(0); ++k)
    for (int i = 0; i < 6; ++i) rows[std::size_t(k)](i) = r(k, i);
  return rows;
}

//! Converts a 1-D sequence of numbers into std::vector<double>, ValueError naming field.
inline std::vector<double> to_values(const py::handle& obj, const std::string& field) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) throw py::value_error(field + ": expected a 1-D array of numbers");
  std::vector<double> v(std::size_t(a.shape(0)));
  for (py::ssize_t k = 0; k < a.shape(0); ++k) v[std::size_t(k)] = a.at(k);
  return v;
}

//! Row-major (rows x width) numpy copy of a buffer; width 1 gives a 1-D array.
inline py::array_t<double> to_numpy(const double* data, py::ssize_t rows, py::ssize_t width) {
  if (width == 1) {
    py::array_t<double> a(rows);
    std::copy(data, data + rows, a.mutable_data());
    return a;
  }
  py::array_t<double> a({rows, width});
  std::copy(data, data + rows * width, a.mutable_data());
  return a;
}

//! __repr__ of a parameter struct from its bound fields.
template <typename Class>
void add_repr(Class& cls, const char* type_name) {
  // The fields are the class's properties in the order they were bound (def_readwrite and
  // def_property): one list, the binding itself, never copied by hand.
  const py::handle type = cls;
  cls.def("__repr__", [type_name, type](const py::object& self) {
    std::string out = std::string(type_name) + "(";
    bool first = true;
    for (const auto item :
         py::reinterpret_borrow<py::object>(type.attr("__dict__")).attr("items")()) {
      const py::tuple pair = py::reinterpret_borrow<py::tuple>(item);
      if (!PyObject_TypeCheck(pair[1].ptr(), &PyProperty_Type)) continue;
      const std::string field = pair[0].cast<std::string>();
      py::object v = self.attr(field.c_str());
      if (py::isinstance<py::array>(v)) v = v.attr("tolist")();
      out += std::string(first ? "" : ", ") + field + "=" + py::repr(v).cast<std::string>();
      first = false;
    }
    return out + ")";
  });
}

//! Pickling (hence copy.copy and copy.deepcopy) of a parameter struct from its bound fields, in
//! the order they were bound: the state is a dict field -> value (arrays copied), restored by
//! setting each field of a default-constructed struct (so every setter's checks apply).
template <typename T, typename Class>
void add_pickle(Class& cls) {
  const py::handle type = cls;
  cls.def(py::pickle(
      [type](const py::object& self) {
        py::dict state;
        for (const auto item :
             py::reinterpret_borrow<py::object>(type.attr("__dict__")).attr("items")()) {
          const py::tuple pair = py::reinterpret_borrow<py::tuple>(item);
          if (!PyObject_TypeCheck(pair[1].ptr(), &PyProperty_Type)) continue;
          py::object v = self.attr(pair[0]);
          if (py::isinstance<py::array>(v)) v = v.attr("copy")();
          state[pair[0]] = v;
        }
        return state;
      },
      [type](const py::dict& state) {
        py::object out = type();
        for (const auto item : state) out.attr(item.first) = item.second;
        return out.cast<T>();
      }));
}

//! The innovations of one aiding sensor as a dict of arrays: t, innovation (n x 3), nis, result
//! (bind_navigation.cpp; the loop's navigation() and NavigationFilter.innovations share it).
py::dict innovation_dict(const InnovationRecord& record);

void bind_thrusters(py::module_& m);
void bind_vehicle(py::module_& m);
void bind_environment(py::module_& m);
void bind_trajectory(py::module_& m);
void bind_funnel(py::module_& m);
void bind_observer(py::module_& m);
void bind_networks(py::module_& m);
void bind_controller(py::module_& m);
void bind_controller_interface(py::module_& m);
void bind_vector_env(py::module_& m);
void bind_batch(py::module_& m);
void bind_sensors(py::module_& m);
void bind_navigation(py::module_& m);
void bind_closed_loop(py::module_& m);
void bind_field_controllers(py::module_& m);

//! A numpy vector as a ThrusterVector (1..16 entries), ValueError naming field.
ThrusterVector thruster_vector_from(const Eigen::VectorXd& v, const char* field);

}  // namespace auvfunnel::bindings
