#include "obscura/testing/hloc_files.h"

#include <gtest/gtest.h>

#include "obscura/testing/process.h"

namespace obscura::testing {

bool h5py_available() {
  static const bool available =
      run_command("/usr/bin/python3 -c 'import h5py, cv2, numpy' 2>/dev/null").exit_code == 0;
  return available;
}

void write_hloc_like_files(const std::filesystem::path& images_dir, const std::filesystem::path& out_dir,
                           const std::vector<std::string>& names) {
  std::string command = "/usr/bin/python3 " +
                        shell_quote((std::filesystem::path(OBSCURA_SOURCE_DIR) / "src/obscura/testing/hloc_like_files.py")
                                        .string()) +
                        " " + shell_quote(images_dir.string()) + " " + shell_quote(out_dir.string());
  for (const std::string& name : names) command += " " + shell_quote(name);
  const CommandResult result = run_command(command + " 2>&1");
  ASSERT_EQ(result.exit_code, 0) << command << "\n" << result.output;
}

}  // namespace obscura::testing
