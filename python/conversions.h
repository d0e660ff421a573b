#pragma once

// NumPy <-> library types for the bindings. Every converter names the argument in its
// errors: a wrong dtype raises TypeError, a wrong shape ValueError.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "obscura/util/params.h"

namespace obscura::python {

namespace py = pybind11;

using FloatArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// An (N, cols) array of numbers as a row-major float64 array (ints are converted).
FloatArray float_matrix(const py::handle& value, const char* name, py::ssize_t cols);

// The rows of an (N, D) array as D-vectors.
template <int D>
std::vector<Eigen::Matrix<double, D, 1>> rows_of(const py::handle& value, const char* name) {
  const auto array = float_matrix(value, name, D);
  const auto data = array.unchecked<2>();
  std::vector<Eigen::Matrix<double, D, 1>> rows(static_cast<size_t>(array.shape(0)));
  for (py::ssize_t i = 0; i < array.shape(0); ++i) {
    for (int d = 0; d < D; ++d) rows[i](d) = data(i, d);
  }
  return rows;
}

// Exactly N rows of an (N, D) array, for the minimal solvers.
template <int N, int D>
std::array<Eigen::Matrix<double, D, 1>, N> fixed_rows_of(const py::handle& value, const char* name) {
  const auto array = float_matrix(value, name, D);
  if (array.shape(0) != N) {
    throw py::value_error(std::string(name) + ": expected " + std::to_string(N) + " rows of " + std::to_string(D) +
                          " values, got " + std::to_string(array.shape(0)) + " rows");
  }
  const auto data = array.unchecked<2>();
  std::array<Eigen::Matrix<double, D, 1>, N> rows;
  for (int i = 0; i < N; ++i) {
    for (int d = 0; d < D; ++d) rows[i](d) = data(i, d);
  }
  return rows;
}

// A vector of exactly `size` numbers (shape (size,)).
Eigen::VectorXd float_vector(const py::handle& value, const char* name, py::ssize_t size);
// A square matrix of shape (size, size).
Eigen::MatrixXd float_square(const py::handle& value, const char* name, py::ssize_t size);
// A 1-D array of any length as floats (confidences, scores); None gives an empty vector.
std::vector<float> float_list(const py::handle& value, const char* name);

template <int D>
py::array_t<double> to_array(const std::vector<Eigen::Matrix<double, D, 1>>& rows) {
  py::array_t<double> array({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(D)});
  auto out = array.mutable_unchecked<2>();
  for (size_t i = 0; i < rows.size(); ++i) {
    for (int d = 0; d < D; ++d) out(i, d) = rows[i](d);
  }
  return array;
}
py::array_t<double> to_array(const Eigen::MatrixXd& matrix);
py::array_t<double> to_array(const Eigen::VectorXd& vector);
py::array_t<bool> mask_to_array(const std::vector<char>& mask);

// An image argument: uint8, shape (H, W) or (H, W, C) with C in {1, 3, 4} (OpenCV's BGR
// order, as cv2.imread gives). The Mat shares `holder`'s memory, which must outlive it.
cv::Mat image_from_array(const py::handle& value, const char* name, py::array* holder);
// A copy of `mat` as an ndarray: (H, W) for one channel, (H, W, C) otherwise.
py::array mat_to_array(const cv::Mat& mat);
// An ndarray of any numeric dtype as a Mat sharing `holder`'s memory (descriptors).
cv::Mat matrix_from_array(const py::handle& value, const char* name, py::array* holder);

// Keyword arguments as library parameters: True/False become 1/0, everything else str().
// A key that is not in `known` but whose underscores written as '-' is (text_filter for
// text-filter) takes that spelling, so every parameter can be passed as a keyword.
Params params_from_kwargs(const py::kwargs& kwargs, const std::vector<std::string>& known = {});
// The keyword's value as a string: True/False become "1"/"0".
std::string param_value(const py::handle& value);

}  // namespace obscura::python
