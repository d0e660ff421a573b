#include "obscura/map/hloc_export.h"

#include <fstream>

#include <gtest/gtest.h>

#include "obscura/features/hloc_h5.h"
#include "obscura/features/hloc_pairs.h"
#include "obscura/map/loaded_map.h"
#include "obscura/testing/hloc_files.h"
#include "obscura/testing/process.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

TEST(HlocExport, WritesNormalisedFeaturesTheRetrievalShortlistAndItsMatches) {
  OBSCURA_REQUIRE_DATA();
  const fs::path map_path = testing::small_fountain().map("original");
  const fs::path out = testing::temp_dir("hloc_export");
  HlocExportOptions options;
  options.pairs_per_reference = 2;
  const HlocExportSummary summary = export_map_for_hloc(map_path, out, options, testing::shared_models_dir());
  const LoadedMap map(map_path, testing::shared_models_dir());
  EXPECT_EQ(summary.images, 5);
  EXPECT_EQ(summary.pairs, 10);
  EXPECT_LE(summary.matched, 10);

  for (const LoadedReference& reference : map.references) {
    const Features exported = read_hloc_features(out / "features.h5", reference.name);
    ASSERT_EQ(exported.size(), reference.features.size());
    EXPECT_EQ(exported.keypoints[7].x, reference.features.keypoints[7].x);
    cv::Mat stored;  // SIFT is kept as whole bytes; hloc gets it as float
    reference.features.descriptors.convertTo(stored, CV_32F);
    for (int i = 0; i < exported.descriptors.rows; i += 97) {
      EXPECT_NEAR(cv::norm(exported.descriptors.row(i)), 1.0, 1e-5);
      EXPECT_NEAR(cv::norm(exported.descriptors.row(i) - stored.row(i) / cv::norm(stored.row(i))), 0.0, 1e-6);
    }
  }
  const HlocPairs pairs = read_hloc_pairs(out / "pairs.txt");
  ASSERT_EQ(pairs.size(), 5u);
  for (const auto& [name, shortlist] : pairs) {
    ASSERT_EQ(shortlist.size(), 2u) << name;
    // The map's own retrieval order, the reference itself left out.
    const GlobalDescriptorSet& set = map.index->descriptors();
    const auto row = std::find(set.names.begin(), set.names.end(), name) - set.names.begin();
    const auto hits = map.index->search(set.descriptors.row(row).transpose(), 2, set.method, name);
    EXPECT_EQ(shortlist[0], set.names[hits[0].index]);
    EXPECT_EQ(shortlist[1], set.names[hits[1].index]);
    for (const std::string& other : shortlist) {
      const Features& a = map.references[map.index_of.at(name)].features;
      const Features& b = map.references[map.index_of.at(other)].features;
      // A pair in both shortlists is matched once, from the reference that lists it first.
      std::vector<Match> forward = match_features(a, b, map.matcher), backward = match_features(b, a, map.matcher);
      for (Match& m : backward) std::swap(m.query, m.reference);
      const auto by_query = [](const Match& x, const Match& y) { return x.query < y.query; };
      std::sort(forward.begin(), forward.end(), by_query);
      std::sort(backward.begin(), backward.end(), by_query);
      const std::vector<Match> read = read_hloc_matches(out / "matches.h5", name, other, a.size(), b.size());
      EXPECT_GT(read.size(), 50u);
      const auto same_pairs = [&](const std::vector<Match>& expected) {
        if (expected.size() != read.size()) return false;
        for (size_t i = 0; i < read.size(); ++i) {
          if (read[i].query != expected[i].query || read[i].reference != expected[i].reference) return false;
        }
        return true;
      };
      EXPECT_TRUE(same_pairs(forward) || same_pairs(backward)) << name << " " << other;
    }
  }
}

TEST(HlocExport, TheLayoutIsHlocsAsH5pyReadsIt) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_H5PY();
  const fs::path out = testing::temp_dir("hloc_export_layout");
  export_map_for_hloc(testing::small_fountain().map("original"), out, {}, testing::shared_models_dir());
  const std::string script =
      "import h5py, numpy as np\n"
      "f = h5py.File('" + (out / "features.h5").string() + "', 'r')\n"
      "g = f['0002.jpg']\n"
      "n = g['keypoints'].shape[0]\n"
      "assert g['descriptors'].shape == (128, n), g['descriptors'].shape\n"
      "assert g['scales'].shape == (n,) and g['oris'].shape == (n,) and g['scores'].shape == (n,)\n"
      "assert abs(np.linalg.norm(g['descriptors'][:, 0]) - 1) < 1e-5\n"
      "assert float(g['keypoints'].attrs['uncertainty']) == 1.0\n"  // 384 px: below max_size
      "assert (g['scales'][()] > 0).all()\n"
      "m = h5py.File('" + (out / "matches.h5").string() + "', 'r')\n"
      "pair = next(iter(m['0002.jpg']))\n"
      "assert m['0002.jpg'][pair]['matches0'].shape == (n,)\n"
      "print('ok')\n";
  const fs::path file = out / "check.py";
  std::ofstream(file) << script;
  const testing::CommandResult result = testing::run_command("/usr/bin/python3 " + file.string() + " 2>&1");
  EXPECT_EQ(result.exit_code, 0) << result.output;
  EXPECT_EQ(result.output, "ok\n");
}

}  // namespace
}  // namespace obscura
