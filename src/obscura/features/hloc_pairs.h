#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace obscura {

// hloc's pairs file (pairs-*.txt): one image pair `name0 name1` per line, the query
// first; a retrieval shortlist lists each query's references best first.
using HlocPairs = std::map<std::string, std::vector<std::string>>;

// Each first name's partners in file order (a pair listed twice counts once). Blank lines
// and '#' lines are skipped; a line without exactly two names is an error naming the
// file and line.
HlocPairs read_hloc_pairs(const std::filesystem::path& file);

// Written atomically, one line per pair in the order given.
void write_hloc_pairs(const std::filesystem::path& file, const std::vector<std::pair<std::string, std::string>>& pairs);

}  // namespace obscura
