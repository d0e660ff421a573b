#include "obscura/features/hloc_h5.h"

#include <fstream>

#include <gtest/gtest.h>
#include <hdf5.h>

#include "obscura/testing/testing.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

Features random_features(int n, int dim, bool binary, uint64_t seed) {
  Random rng(seed);
  Features f;
  f.extractor = "hloc";
  f.image_size = cv::Size(640, 480);
  for (int i = 0; i < n; ++i) {
    Keypoint kp;
    kp.x = static_cast<float>(rng.uniform(0.5, 639.5));
    kp.y = static_cast<float>(rng.uniform(0.5, 479.5));
    kp.score = static_cast<float>(rng.uniform());
    f.keypoints.push_back(kp);
  }
  f.descriptor_kind = binary ? DescriptorKind::kBinary : DescriptorKind::kFloat;
  f.descriptors.create(n, dim, descriptor_cv_type(f.descriptor_kind));
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dim; ++d) {
      if (binary) f.descriptors.at<uint8_t>(i, d) = static_cast<uint8_t>(rng.uniform_index(256));
      else f.descriptors.at<float>(i, d) = static_cast<float>(rng.normal());
    }
  }
  return f;
}

// Writes datasets the way another program would, to build files Obscura did not write.
class RawH5 {
 public:
  explicit RawH5(const fs::path& path)
      : file_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {}
  ~RawH5() { H5Fclose(file_); }

  void floats(const std::string& path, std::vector<hsize_t> dims, const std::vector<float>& data,
              hid_t file_type = H5T_IEEE_F32LE) {
    write(path, dims, file_type, H5T_NATIVE_FLOAT, data.data());
  }
  void ints(const std::string& path, std::vector<hsize_t> dims, const std::vector<int32_t>& data,
            hid_t file_type = H5T_STD_I32LE) {
    write(path, dims, file_type, H5T_NATIVE_INT32, data.data());
  }
  // A float dataset of shape `dims` that is never written: HDF5 reads it as fill values.
  void unwritten_floats(const std::string& path, std::vector<hsize_t> dims) {
    write(path, dims, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, nullptr);
  }
  // IEEE half precision, as numpy's float16 is stored by h5py.
  static hid_t half_type() {
    static hid_t type = [] {
      const hid_t t = H5Tcopy(H5T_IEEE_F32LE);
      H5Tset_fields(t, 15, 10, 5, 0, 10);
      H5Tset_size(t, 2);
      H5Tset_ebias(t, 15);
      return t;
    }();
    return type;
  }

 private:
  void write(const std::string& path, const std::vector<hsize_t>& dims, hid_t file_type,
             hid_t memory_type, const void* data) {
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t dataset = H5Dcreate2(file_, path.c_str(), file_type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (data != nullptr) H5Dwrite(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(dataset);
    H5Sclose(space);
    H5Pclose(lcpl);
  }
  hid_t file_;
};

void expect_error(const std::function<void()>& call, const std::vector<std::string>& parts) {
  try {
    call();
    ADD_FAILURE() << "expected an error mentioning " << parts.front();
  } catch (const Error& e) {
    for (const std::string& part : parts) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "'" << e.what() << "' does not mention '" << part << "'";
    }
  }
}

TEST(HlocH5, FeaturesRoundTripExactly) {
  const fs::path file = testing::temp_dir("hloc_features") / "features.h5";
  std::map<std::string, Features> written = {{"query/0001.jpg", random_features(50, 128, false, 1)},
                                             {"db_2.png", random_features(30, 32, true, 2)},
                                             {"empty.jpg", random_features(0, 64, false, 3)}};
  write_hloc_features(file, written);
  EXPECT_EQ(list_hloc_features(file),
            (std::vector<std::string>{"db_2.png", "empty.jpg", "query/0001.jpg"}));
  for (const auto& [name, expected] : written) {
    const Features read = read_hloc_features(file, name);
    ASSERT_EQ(read.size(), expected.size()) << name;
    for (size_t i = 0; i < read.size(); ++i) {
      EXPECT_EQ(read.keypoints[i].x, expected.keypoints[i].x);
      EXPECT_EQ(read.keypoints[i].y, expected.keypoints[i].y);
      EXPECT_EQ(read.keypoints[i].score, expected.keypoints[i].score);
    }
    EXPECT_EQ(read.image_size, expected.image_size);
    EXPECT_EQ(read.descriptors.type(), expected.descriptors.type()) << name;
    if (!expected.descriptors.empty()) {
      EXPECT_EQ(cv::norm(read.descriptors, expected.descriptors, cv::NORM_INF), 0.0) << name;
    }
  }
}

TEST(HlocH5, KeypointsShiftByHalfAPixelBetweenConventions) {
  const fs::path file = testing::temp_dir("hloc_convention") / "features.h5";
  {
    RawH5 raw(file);
    // hloc: (0, 0) is the centre of the top-left pixel.
    raw.floats("a.jpg/keypoints", {2, 2}, {0.0f, 0.0f, 9.25f, 3.5f});
    // hloc stores descriptors one per column (D×N), here as float16 (as_half).
    raw.floats("a.jpg/descriptors", {3, 2}, {1, 2, 3, 4, 5, 6}, RawH5::half_type());
    raw.floats("a.jpg/scores", {2}, {0.5f, 0.25f}, RawH5::half_type());
  }
  const Features f = read_hloc_features(file, "a.jpg", "superpoint");
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f.extractor, "superpoint");
  EXPECT_EQ(f.keypoints[0].x, 0.5f);
  EXPECT_EQ(f.keypoints[0].y, 0.5f);
  EXPECT_EQ(f.keypoints[1].x, 9.75f);
  EXPECT_EQ(f.keypoints[1].y, 4.0f);
  EXPECT_EQ(f.keypoints[1].score, 0.25f);
  ASSERT_EQ(f.descriptors.rows, 2);
  ASSERT_EQ(f.descriptors.cols, 3);
  EXPECT_EQ(f.descriptors.at<float>(0, 0), 1.0f);
  EXPECT_EQ(f.descriptors.at<float>(0, 2), 5.0f);
  EXPECT_EQ(f.descriptors.at<float>(1, 1), 4.0f);

  // Exporting subtracts the half pixel again.
  const fs::path out = file.parent_path() / "out.h5";
  write_hloc_features(out, {{"a.jpg", f}});
  const Features again = read_hloc_features(out, "a.jpg");
  EXPECT_EQ(again.keypoints[0].x, 0.5f);
  EXPECT_EQ(again.keypoints[1].y, 4.0f);
}

TEST(HlocH5, MatchesRoundTripInBothNamings) {
  const fs::path dir = testing::temp_dir("hloc_matches");
  const std::vector<Match> matches = {{0, 4, 0.9f}, {2, 1, 0.5f}, {5, 0, 0.25f}};
  for (HlocPairNaming naming : {HlocPairNaming::kNested, HlocPairNaming::kUnderscore}) {
    const fs::path file = dir / (naming == HlocPairNaming::kNested ? "nested.h5" : "old.h5");
    write_hloc_matches(file, {{"q/a.jpg", "db/b.jpg", 6, matches}}, naming);
    EXPECT_EQ(read_hloc_matches(file, "q/a.jpg", "db/b.jpg", 6, 5), matches);
    // Asked the other way round, the same correspondences come back swapped.
    const std::vector<Match> swapped = read_hloc_matches(file, "db/b.jpg", "q/a.jpg", 5, 6);
    const std::vector<Match> expected = {{0, 5, 0.25f}, {1, 2, 0.5f}, {4, 0, 0.9f}};
    EXPECT_EQ(swapped, expected);
  }
  EXPECT_EQ(hloc_pair_name("q/a.jpg", "db/b.jpg"), "q-a.jpg/db-b.jpg");
  EXPECT_EQ(hloc_pair_name("q/a.jpg", "db/b.jpg", HlocPairNaming::kUnderscore), "q-a.jpg_db-b.jpg");
}

TEST(HlocH5, ReadsHlocInt16MatchesAndHalfScores) {
  const fs::path file = testing::temp_dir("hloc_int16") / "matches.h5";
  {
    RawH5 raw(file);
    raw.ints("a.jpg/b.jpg/matches0", {4}, {-1, 3, -1, 0}, H5T_STD_I16LE);
    raw.floats("a.jpg/b.jpg/matching_scores0", {4}, {0, 0.75f, 0, 0.5f}, RawH5::half_type());
  }
  const std::vector<Match> expected = {{1, 3, 0.75f}, {3, 0, 0.5f}};
  EXPECT_EQ(read_hloc_matches(file, "a.jpg", "b.jpg", 4, 4), expected);
}

TEST(HlocH5, KeypointScoresAndAbsentPairs) {
  const fs::path file = testing::temp_dir("hloc_keypoint_scores") / "features.h5";
  {
    RawH5 raw(file);
    raw.floats("a.jpg/keypoints", {2, 2}, {1, 2, 3, 4}, RawH5::half_type());
    raw.floats("a.jpg/keypoint_scores", {2}, {0.25f, 0.5f}, RawH5::half_type());
    raw.floats("a.jpg/descriptors", {3, 2}, {1, 0, 0, 1, 0, 0});
  }
  const Features read = read_hloc_features(file, "a.jpg");
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read.keypoints[1].score, 0.5f);
  EXPECT_EQ(read.keypoints[1].x, 3.5f);
  // Not a matches file at all: no pair is found, and only read_hloc_matches calls that an error.
  EXPECT_FALSE(find_hloc_matches(file, "a.jpg", "b.jpg"));
  expect_error([&] { read_hloc_matches(file, "a.jpg", "b.jpg"); }, {"no matches for pair (a.jpg, b.jpg)"});
}

TEST(HlocH5, ExportOptionsNormaliseAndAddScalesOrientationsAndUncertainty) {
  const fs::path file = testing::temp_dir("hloc_export_options") / "features.h5";
  Features features = random_features(5, 8, false, 4);
  for (Keypoint& keypoint : features.keypoints) keypoint.scale = 3;
  HlocFeatureWriteOptions options;
  options.normalize_descriptors = true;
  options.keypoint_geometry = true;
  options.uncertainty["a.jpg"] = 1.5;
  write_hloc_features(file, {{"a.jpg", features}}, options);
  const Features read = read_hloc_features(file, "a.jpg");
  EXPECT_NEAR(cv::norm(read.descriptors.row(2)), 1.0, 1e-6);
  EXPECT_NEAR(cv::norm(read.descriptors.row(2) * cv::norm(features.descriptors.row(2)) - features.descriptors.row(2)),
              0.0, 1e-4);
  const hid_t h5 = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GT(H5Lexists(h5, "a.jpg/scales", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(h5, "a.jpg/oris", H5P_DEFAULT), 0);
  double uncertainty = 0;
  const hid_t attribute = H5Aopen_by_name(h5, "a.jpg/keypoints", "uncertainty", H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(attribute, 0);
  H5Aread(attribute, H5T_NATIVE_DOUBLE, &uncertainty);
  H5Aclose(attribute);
  H5Fclose(h5);
  EXPECT_EQ(uncertainty, 1.5);
}

TEST(HlocH5, MalformedFilesNameTheFileAndDataset) {
  const fs::path dir = testing::temp_dir("hloc_bad");
  const fs::path file = dir / "bad.h5";
  {
    RawH5 raw(file);
    raw.floats("no_kp.jpg/scores", {2}, {1, 2});
    raw.floats("three.jpg/keypoints", {2, 3}, {1, 2, 3, 4, 5, 6});
    raw.floats("transposed.jpg/keypoints", {2, 2}, {1, 2, 3, 4});
    raw.floats("transposed.jpg/descriptors", {2, 3}, {1, 2, 3, 4, 5, 6});
    raw.floats("scores.jpg/keypoints", {2, 2}, {1, 2, 3, 4});
    raw.floats("scores.jpg/scores", {3}, {1, 2, 3});
    raw.ints("a.jpg/b.jpg/matches0", {3}, {0, 7, -1});
    raw.floats("a.jpg/c.jpg/matches0", {3}, {0, 1, -1});
    raw.ints("a.jpg/d.jpg/other", {1}, {0});
  }
  expect_error([&] { read_hloc_features(file, "missing.jpg"); }, {"bad.h5", "missing.jpg", "no such image"});
  expect_error([&] { read_hloc_features(file, "no_kp.jpg"); }, {"bad.h5", "no_kp.jpg", "keypoints"});
  expect_error([&] { read_hloc_features(file, "three.jpg"); }, {"three.jpg/keypoints", "(2, 3)", "(N, 2)"});
  expect_error([&] { read_hloc_features(file, "transposed.jpg"); },
               {"transposed.jpg/descriptors", "(D, 2)", "transposed"});
  expect_error([&] { read_hloc_features(file, "scores.jpg"); }, {"scores.jpg/scores", "(3,)"});
  expect_error([&] { read_hloc_matches(file, "a.jpg", "b.jpg", 3, 5); },
               {"a.jpg/b.jpg/matches0", "entry 1 is 7", "0..4"});
  expect_error([&] { read_hloc_matches(file, "a.jpg", "b.jpg", 4, 8); }, {"3 entries", "(4)"});
  expect_error([&] { read_hloc_matches(file, "a.jpg", "c.jpg"); }, {"a.jpg/c.jpg/matches0", "integers"});
  expect_error([&] { read_hloc_matches(file, "a.jpg", "d.jpg"); }, {"a.jpg/d.jpg", "matches0"});
  expect_error([&] { read_hloc_matches(file, "a.jpg", "zzz.jpg"); }, {"bad.h5", "no matches", "zzz.jpg"});

  const fs::path text = dir / "text.h5";
  std::ofstream(text) << "not hdf5";
  expect_error([&] { list_hloc_features(text); }, {"text.h5", "not a readable HDF5"});
  expect_error([&] { read_hloc_features(dir / "absent.h5", "a"); }, {"absent.h5", "no such file"});
}

// Fuzzing found it (hloc_h5, 2026-12-17): a 7 KB file whose `scores` declared 4,294,967,300
// values made the reader allocate 17 GB and fill it; shapes are now bounded and checked
// against the bytes the file stores, before any allocation.
TEST(HlocH5, DatasetsLargerThanTheFileOrTheBoundAreRefusedBeforeReading) {
  const fs::path file = testing::temp_dir("hloc_huge") / "huge.h5";
  {
    RawH5 raw(file);
    for (const std::string image : {"found.jpg", "unwritten.jpg", "overflow.jpg", "bounded.jpg"}) {
      raw.floats(image + "/keypoints", {2, 2}, {1, 2, 3, 4});
      raw.floats(image + "/descriptors", {4, 2}, {1, 2, 3, 4, 5, 6, 7, 8});
    }
    raw.unwritten_floats("found.jpg/scores", {4294967300});
    raw.unwritten_floats("unwritten.jpg/scores", {hsize_t{1} << 20});
    raw.unwritten_floats("overflow.jpg/scores", {hsize_t{1} << 40, hsize_t{1} << 30});
    raw.unwritten_floats("bounded.jpg/scores", {(hsize_t{1} << 28) + 1});
  }
  for (const std::string image : {"found.jpg", "overflow.jpg", "bounded.jpg"}) {
    expect_error([&] { read_hloc_features(file, image); }, {image + "/scores", "more than 268435456 values"});
  }
  expect_error([&] { read_hloc_features(file, "unwritten.jpg"); },
               {"unwritten.jpg/scores", "(1048576,)", "declares 4194304 bytes", "stores 0"});
}

TEST(HlocH5, WritingRejectsMatchesOutsideTheKeypoints) {
  const fs::path file = testing::temp_dir("hloc_write_bad") / "m.h5";
  expect_error([&] { write_hloc_matches(file, {{"a", "b", 2, {{3, 0, 1.0f}}}}); }, {"outside the 2 keypoints"});
  expect_error([&] { write_hloc_matches(file, {{"a", "b", 2, {{1, 0, 1.0f}, {1, 2, 1.0f}}}}); }, {"twice"});
  EXPECT_FALSE(fs::exists(file));
}

TEST(HlocH5, GlobalDescriptorsRoundTrip) {
  const fs::path dir = testing::temp_dir("hloc_global");
  const fs::path file = dir / "global.h5";
  std::map<std::string, Eigen::VectorXf> written;
  written["db/1.jpg"] = Eigen::VectorXf::LinSpaced(16, -1, 1);
  written["q.jpg"] = Eigen::VectorXf::Constant(16, 0.25f);
  write_hloc_global_descriptors(file, written);
  const auto read = read_hloc_global_descriptors(file);
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read.at("db/1.jpg"), written["db/1.jpg"]);
  EXPECT_EQ(read.at("q.jpg"), written["q.jpg"]);

  const fs::path bad = dir / "mixed.h5";
  {
    RawH5 raw(bad);
    raw.floats("a.jpg/global_descriptor", {4}, {1, 2, 3, 4});
    raw.floats("b.jpg/global_descriptor", {3}, {1, 2, 3});
  }
  expect_error([&] { read_hloc_global_descriptors(bad); }, {"b.jpg/global_descriptor", "3 dimensions"});
  expect_error([&] { read_hloc_global_descriptors(file.parent_path() / "none.h5"); }, {"no such file"});
}

}  // namespace
}  // namespace obscura
