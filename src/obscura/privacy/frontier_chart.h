#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace obscura {

// Localization recall of one scheme, as `obscura eval` writes it in metrics.json.
struct SchemeRecall {
  double coarse = 0;   // recall at (25 cm, 2 deg): "0.25m_2deg"
  double fine = 0;     // recall at (5 cm, 1 deg): "0.05m_1deg"
  std::string source;  // where the numbers come from (a metrics.json, a document)
};

// Recall per privacy-report scheme name, from a JSON file
//   {"schemes": {"NAME": {"metrics": "PATH/metrics.json"} | {"recall": {"0.25m_2deg": R, "0.05m_1deg": R},
//                         "source": "..."}, ...}}
// where a metrics path is relative to the file (eval output folders joined as they are).
// Throws naming the file and field on bad input.
std::map<std::string, SchemeRecall> read_scheme_recall(const std::filesystem::path& file);

struct FrontierPoint {
  std::string scheme;
  double words_read = 0;     // fraction of drawn words the calibrated attacker read exactly
  double objects_found = 0;  // fraction of detected persons, vehicles, screens, faces found again
  SchemeRecall recall;
};

// The points of the schemes of a privacy.json (PrivacyReport::to_json()) that have a
// recall entry, in the report's order. Words come from the calibrated attacker where the
// report has it, else from the old one.
std::vector<FrontierPoint> frontier_points(const nlohmann::json& privacy,
                                           const std::map<std::string, SchemeRecall>& recall);

// The privacy-utility frontier as one self-contained SVG: two panels, recall against
// words read and against objects found; per scheme a filled marker at (25 cm, 2 deg), a
// hollow one at (5 cm, 1 deg) joined by a line, numbered, with a legend. Up and left is
// better: accurate and private.
std::string frontier_svg(const std::vector<FrontierPoint>& points);

}  // namespace obscura
