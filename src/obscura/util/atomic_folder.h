#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace obscura {

// Replaces the files of folder `dir` as one unit: `write` fills a fresh staging folder
// beside `dir`; the entries of the old `dir` that are not named in `owned` (the files this
// kind of writer may produce) and that `write` did not produce are carried over (hard
// links, so a large map costs nothing); then the staging folder and `dir` swap places
// in one rename (RENAME_EXCHANGE) and the old contents are removed. A reader, or a run
// killed at any point, sees either every file of the previous run or every file of the new
// one, never a mix, and no temporary file inside `dir`. Staging folders left behind by a
// killed run are removed by the next call for the same `dir`.
void replace_folder_atomic(const std::filesystem::path& dir, const std::vector<std::string>& owned,
                           const std::function<void(const std::filesystem::path& staging)>& write);

}  // namespace obscura
