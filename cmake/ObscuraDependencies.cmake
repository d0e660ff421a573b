# Every dependency comes from a Debian 12 package (scripts/setup.sh installs them).
# The interface target obscura_deps bundles them so the library links one name.
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS
  core imgproc imgcodecs features2d calib3d dnn flann ximgproc video photo objdetect freetype)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(zstd REQUIRED)
find_package(OpenMP REQUIRED)
find_package(BLAS REQUIRED)
find_package(faiss REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(TESSERACT REQUIRED IMPORTED_TARGET tesseract lept)

add_library(obscura_deps INTERFACE)
target_include_directories(obscura_deps SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS} ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(obscura_deps INTERFACE
  Threads::Threads
  Eigen3::Eigen
  ${OpenCV_LIBS}
  nlohmann_json::nlohmann_json
  fmt::fmt
  SQLite::SQLite3
  PNG::PNG
  JPEG::JPEG
  $<IF:$<TARGET_EXISTS:zstd::libzstd_shared>,zstd::libzstd_shared,zstd::libzstd_static>
  faiss
  ${HDF5_C_LIBRARIES}
  OpenSSL::Crypto
  PkgConfig::HTTPLIB
  PkgConfig::TESSERACT)
