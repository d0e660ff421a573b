// Image files and encodings as `obscura obfuscate` and maps store them.

#include <pybind11/stl.h>

#include "bindings.h"
#include "conversions.h"
#include "obscura/io/image_codec.h"

namespace obscura::python {

void bind_images(py::module_& m) {
  m.def(
      "read_image",
      [](const std::string& path, bool keep_16bit) {
        DecodeOptions options;
        options.keep_16bit = keep_16bit;
        cv::Mat image;
        {
          py::gil_scoped_release release;
          image = read_image(path, options);
        }
        return mat_to_array(image);
      },
      py::arg("path"), py::arg("keep_16bit") = false,
      "Reads an image as the CLI does: uint8 (H, W) for grey and bilevel files (0 / 255), (H, W, 3) BGR for\n"
      "colour (uint16 (H, W) for 16-bit PNG with keep_16bit). EXIF orientation is not applied: pixels come in\n"
      "stored order, the order intrinsics refer to. JPEG, PNG, PBM, PBM+zstd and what OpenCV reads.");
  m.def(
      "decode_image",
      [](const py::bytes& data, bool keep_16bit) {
        DecodeOptions options;
        options.keep_16bit = keep_16bit;
        const std::string bytes = data;
        cv::Mat image;
        {
          py::gil_scoped_release release;
          image = decode_image(bytes, options);
        }
        return mat_to_array(image);
      },
      py::arg("data"), py::arg("keep_16bit") = false, "Decodes image bytes (see read_image).");
  m.def(
      "encode_image",
      [](const py::handle& image, const std::string& format, int jpeg_quality) {
        py::array holder;
        const cv::Mat mat = image_from_array(image, "image", &holder);
        EncodeOptions options;
        options.jpeg_quality = jpeg_quality;
        options.check();
        const ImageFormat parsed = parse_image_format(format);
        std::string bytes;
        {
          py::gil_scoped_release release;
          bytes = encode_image(mat, parsed, options);
        }
        return py::bytes(bytes);
      },
      py::arg("image"), py::arg("format"), py::arg("jpeg_quality") = 95,
      "Encodes a uint8 image as the CLI stores it: format \"jpg\", \"png\", \"bilevel-png\" or \"pbm-zst\" (the\n"
      "bilevel formats only for two-valued images). Returns bytes.");
  m.def(
      "write_image",
      [](const std::string& path, const py::handle& image, const std::string& format, int jpeg_quality) {
        py::array holder;
        const cv::Mat mat = image_from_array(image, "image", &holder);
        EncodeOptions options;
        options.jpeg_quality = jpeg_quality;
        options.check();
        const ImageFormat parsed = parse_image_format(format);
        py::gil_scoped_release release;
        write_image(path, mat, parsed, options);
      },
      py::arg("path"), py::arg("image"), py::arg("format"), py::arg("jpeg_quality") = 95,
      "encode_image, written atomically (temporary file + rename).");
  m.def(
      "is_two_valued",
      [](const py::handle& image) {
        py::array holder;
        return is_two_valued(image_from_array(image, "image", &holder));
      },
      py::arg("image"), "True when the image has one channel and every pixel is 0 or 255.");
}

}  // namespace obscura::python
