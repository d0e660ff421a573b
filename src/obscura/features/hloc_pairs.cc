#include "obscura/features/hloc_pairs.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {

HlocPairs read_hloc_pairs(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) fail("{}: cannot open the pairs file", file.string());
  HlocPairs pairs;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream fields(line);
    std::string name0, name1, extra;
    if (!(fields >> name0) || name0[0] == '#') continue;
    if (!(fields >> name1) || (fields >> extra)) {
      fail("{}:{}: expected two image names 'name0 name1', got '{}'", file.string(), number, line);
    }
    std::vector<std::string>& partners = pairs[name0];
    if (std::find(partners.begin(), partners.end(), name1) == partners.end()) partners.push_back(name1);
  }
  return pairs;
}

void write_hloc_pairs(const std::filesystem::path& file, const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::string text;
  for (const auto& [name0, name1] : pairs) {
    if (name0.find_first_of(" \t\n") != std::string::npos || name1.find_first_of(" \t\n") != std::string::npos) {
      fail("{}: image names with spaces cannot be written to a pairs file ('{}', '{}')", file.string(), name0, name1);
    }
    text += name0 + " " + name1 + "\n";
  }
  write_file_atomic(file, text);
}

}  // namespace obscura
