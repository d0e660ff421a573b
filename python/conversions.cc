#include "conversions.h"

#include <algorithm>

#include <fmt/format.h>

namespace obscura::python {
namespace {

std::string shape_text(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i) text += (i ? ", " : "") + std::to_string(array.shape(i));
  return text + (array.ndim() == 1 ? ",)" : ")");
}

std::string dtype_text(const py::array& array) { return py::str(array.dtype()).cast<std::string>(); }

// Any array-like as an ndarray; objects numpy cannot turn into numbers are a TypeError.
py::array as_numeric_array(const py::handle& value, const char* name, const char* expected) {
  if (value.is_none()) throw py::type_error(fmt::format("{}: expected {}, got None", name, expected));
  py::array array = py::array::ensure(value);
  if (!array) throw py::type_error(fmt::format("{}: expected {}, got {}", name, expected, py::str(py::type::of(value)).cast<std::string>()));
  const char kind = array.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(fmt::format("{}: expected {}, got dtype {}", name, expected, dtype_text(array)));
  }
  return array;
}

FloatArray as_float64(const py::array& array, const char* name) {
  FloatArray converted = FloatArray::ensure(array);
  if (!converted) throw py::type_error(fmt::format("{}: cannot convert dtype {} to float64", name, dtype_text(array)));
  return converted;
}

}  // namespace

FloatArray float_matrix(const py::handle& value, const char* name, py::ssize_t cols) {
  const std::string expected = fmt::format("a float array of shape (N, {})", cols);
  const py::array array = as_numeric_array(value, name, expected.c_str());
  if (array.ndim() != 2 || array.shape(1) != cols) {
    throw py::value_error(fmt::format("{}: expected shape (N, {}), got {}", name, cols, shape_text(array)));
  }
  return as_float64(array, name);
}

Eigen::VectorXd float_vector(const py::handle& value, const char* name, py::ssize_t size) {
  const std::string expected = fmt::format("a float array of shape ({},)", size);
  const py::array array = as_numeric_array(value, name, expected.c_str());
  if (array.ndim() != 1 || array.shape(0) != size) {
    throw py::value_error(fmt::format("{}: expected shape ({},), got {}", name, size, shape_text(array)));
  }
  const auto data = as_float64(array, name);
  return Eigen::Map<const Eigen::VectorXd>(data.data(), size);
}

Eigen::MatrixXd float_square(const py::handle& value, const char* name, py::ssize_t size) {
  const std::string expected = fmt::format("a float array of shape ({0}, {0})", size);
  const py::array array = as_numeric_array(value, name, expected.c_str());
  if (array.ndim() != 2 || array.shape(0) != size || array.shape(1) != size) {
    throw py::value_error(fmt::format("{}: expected shape ({}, {}), got {}", name, size, size, shape_text(array)));
  }
  const auto data = as_float64(array, name);
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(data.data(), size,
                                                                                                  size);
}

std::vector<float> float_list(const py::handle& value, const char* name) {
  if (value.is_none()) return {};
  const py::array array = as_numeric_array(value, name, "a float array of shape (N,)");
  if (array.ndim() != 1) throw py::value_error(fmt::format("{}: expected shape (N,), got {}", name, shape_text(array)));
  const auto data = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(array);
  return std::vector<float>(data.data(), data.data() + data.size());
}

py::array_t<double> to_array(const Eigen::MatrixXd& matrix) {
  py::array_t<double> array({static_cast<py::ssize_t>(matrix.rows()), static_cast<py::ssize_t>(matrix.cols())});
  auto out = array.mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < matrix.rows(); ++r) {
    for (Eigen::Index c = 0; c < matrix.cols(); ++c) out(r, c) = matrix(r, c);
  }
  return array;
}

py::array_t<double> to_array(const Eigen::VectorXd& vector) {
  py::array_t<double> array(static_cast<py::ssize_t>(vector.size()));
  std::copy(vector.data(), vector.data() + vector.size(), array.mutable_data());
  return array;
}

py::array_t<bool> mask_to_array(const std::vector<char>& mask) {
  py::array_t<bool> array(static_cast<py::ssize_t>(mask.size()));
  bool* out = array.mutable_data();
  for (size_t i = 0; i < mask.size(); ++i) out[i] = mask[i] != 0;
  return array;
}

cv::Mat image_from_array(const py::handle& value, const char* name, py::array* holder) {
  constexpr const char* kExpected = "a uint8 image of shape (H, W) or (H, W, C) with C = 1, 3 or 4 (BGR order)";
  if (value.is_none()) throw py::type_error(fmt::format("{}: expected {}, got None", name, kExpected));
  py::array array = py::array::ensure(value);
  if (!array) throw py::type_error(fmt::format("{}: expected {}, got {}", name, kExpected, py::str(py::type::of(value)).cast<std::string>()));
  if (!array.dtype().is(py::dtype::of<uint8_t>())) {
    throw py::type_error(fmt::format("{}: expected {}, got dtype {}", name, kExpected, dtype_text(array)));
  }
  const int channels = array.ndim() == 3 ? static_cast<int>(array.shape(2)) : 1;
  if ((array.ndim() != 2 && array.ndim() != 3) || (channels != 1 && channels != 3 && channels != 4)) {
    throw py::value_error(fmt::format("{}: expected {}, got shape {}", name, kExpected, shape_text(array)));
  }
  if (array.shape(0) == 0 || array.shape(1) == 0) {
    throw py::value_error(fmt::format("{}: the image is empty (shape {})", name, shape_text(array)));
  }
  *holder = py::array_t<uint8_t, py::array::c_style>::ensure(array);
  return cv::Mat(static_cast<int>(array.shape(0)), static_cast<int>(array.shape(1)), CV_8UC(channels),
                 const_cast<void*>(holder->data()));
}

py::array mat_to_array(const cv::Mat& mat) {
  py::dtype dtype;
  switch (mat.depth()) {
    case CV_8U: dtype = py::dtype::of<uint8_t>(); break;
    case CV_8S: dtype = py::dtype::of<int8_t>(); break;
    case CV_16U: dtype = py::dtype::of<uint16_t>(); break;
    case CV_16S: dtype = py::dtype::of<int16_t>(); break;
    case CV_32S: dtype = py::dtype::of<int32_t>(); break;
    case CV_32F: dtype = py::dtype::of<float>(); break;
    case CV_64F: dtype = py::dtype::of<double>(); break;
    default: throw py::type_error(fmt::format("image of OpenCV depth {} has no NumPy dtype", mat.depth()));
  }
  std::vector<py::ssize_t> shape = {mat.rows, mat.cols};
  if (mat.channels() > 1) shape.push_back(mat.channels());
  py::array array(dtype, shape);
  const size_t row_bytes = mat.cols * mat.elemSize();
  auto* out = static_cast<uint8_t*>(array.mutable_data());
  for (int r = 0; r < mat.rows; ++r) std::copy(mat.ptr<uint8_t>(r), mat.ptr<uint8_t>(r) + row_bytes, out + r * row_bytes);
  return array;
}

cv::Mat matrix_from_array(const py::handle& value, const char* name, py::array* holder) {
  py::array array = as_numeric_array(value, name, "a float32 or uint8 array of shape (N, D)");
  if (array.ndim() != 2) throw py::value_error(fmt::format("{}: expected shape (N, D), got {}", name, shape_text(array)));
  int type = 0;
  if (array.dtype().is(py::dtype::of<uint8_t>())) {
    *holder = py::array_t<uint8_t, py::array::c_style>::ensure(array);
    type = CV_8U;
  } else {
    *holder = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(array);
    type = CV_32F;
  }
  return cv::Mat(static_cast<int>(array.shape(0)), static_cast<int>(array.shape(1)), type, const_cast<void*>(holder->data()));
}

std::string param_value(const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "1" : "0";
  return py::str(value).cast<std::string>();
}

Params params_from_kwargs(const py::kwargs& kwargs, const std::vector<std::string>& known) {
  Params params;
  for (const auto& [key_handle, value] : kwargs) {
    std::string key = key_handle.cast<std::string>();
    std::string hyphenated = key;
    std::replace(hyphenated.begin(), hyphenated.end(), '_', '-');
    const bool is_known = std::find(known.begin(), known.end(), key) != known.end();
    if (!is_known && std::find(known.begin(), known.end(), hyphenated) != known.end()) key = hyphenated;
    params.set(key, param_value(value));
  }
  return params;
}

}  // namespace obscura::python
