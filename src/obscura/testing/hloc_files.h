#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace obscura::testing {

// Debian's h5py (python3-h5py, for /usr/bin/python3) is what writes hloc-layout test
// files; false when it is not installed.
bool h5py_available();

// Runs hloc_like_files.py (beside this file; see its header for the layout) on `names`
// below `images_dir`: out_dir gets feats-superpoint-like.h5, matches-lightglue-like.h5,
// global-like.h5 and pairs.txt. Fails the test when the script fails.
void write_hloc_like_files(const std::filesystem::path& images_dir, const std::filesystem::path& out_dir,
                           const std::vector<std::string>& names);

}  // namespace obscura::testing

#define OBSCURA_REQUIRE_H5PY()                                                                               \
  do {                                                                                                       \
    if (!::obscura::testing::h5py_available())                                                               \
      GTEST_SKIP() << "h5py for /usr/bin/python3 not found (apt-get install python3-h5py to run this test)"; \
  } while (0)
