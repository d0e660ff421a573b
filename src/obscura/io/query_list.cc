#include "obscura/io/query_list.h"

#include <fstream>
#include <map>

#include "obscura/util/error.h"

namespace obscura {

std::vector<ListedQuery> read_query_list_with_intrinsics(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) fail("{}: cannot open the query list", file.string());
  std::vector<ListedQuery> queries;
  std::map<std::string, int> line_of;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    const size_t name_end = line.find_first_of(" \t\r", start);
    ListedQuery query;
    query.name = line.substr(start, name_end == std::string::npos ? std::string::npos : name_end - start);
    query.line = number;
    const size_t intrinsics_start = line.find_first_not_of(" \t\r", name_end);
    if (intrinsics_start == std::string::npos) {
      fail("{}:{}: expected 'name MODEL WIDTH HEIGHT PARAMS...', found only the name '{}'", file.string(), number,
           query.name);
    }
    try {
      query.camera = Camera::parse(line.substr(intrinsics_start, line.find_last_not_of(" \t\r") + 1 - intrinsics_start));
    } catch (const Error& error) {
      fail("{}:{}: query {}: {}", file.string(), number, query.name, error.what());
    }
    const auto [previous, inserted] = line_of.emplace(query.name, number);
    if (!inserted) fail("{}:{}: query {} is already listed on line {}", file.string(), number, query.name, previous->second);
    queries.push_back(std::move(query));
  }
  if (queries.empty()) fail("{}: lists no queries", file.string());
  return queries;
}

}  // namespace obscura
