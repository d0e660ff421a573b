#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "obscura/retrieval/global_descriptors.h"
#include "obscura/retrieval/kmeans.h"
#include "obscura/retrieval/retrieval_index.h"
#include "obscura/retrieval/vlad.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

void expect_error(const std::function<void()>& call, const std::string& part) {
  try {
    call();
    ADD_FAILURE() << "expected an error mentioning '" << part << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

RowMatrixXf random_rows(int n, int dim, uint64_t seed) {
  Random rng(seed);
  RowMatrixXf m(n, dim);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dim; ++d) m(i, d) = static_cast<float>(rng.normal());
  }
  return m;
}

TEST(KMeans, FindsSeparatedClustersDeterministically) {
  const RowMatrixXf truth = (RowMatrixXf(3, 2) << 0, 0, 10, 0, 0, 10).finished();
  RowMatrixXf data = 0.5f * random_rows(300, 2, 1);
  for (int i = 0; i < 300; ++i) data.row(i) += truth.row(i % 3);
  KMeansOptions options;
  options.clusters = 3;
  const RowMatrixXf centres = kmeans(data, options);
  for (int t = 0; t < 3; ++t) {
    float best = 1e9f;
    for (int c = 0; c < 3; ++c) best = std::min(best, (centres.row(c) - truth.row(t)).norm());
    EXPECT_LT(best, 0.2f);
  }
  EXPECT_EQ(kmeans(data, options), centres);
  const Eigen::VectorXi labels = assign_to_centres(data, centres);
  for (int i = 3; i < 300; ++i) EXPECT_EQ(labels[i], labels[i % 3]);
  options.clusters = 400;
  expect_error([&] { kmeans(data, options); }, "at least 400 training vectors");
}

// Images as bags of descriptors drawn around a few "words"; two images showing the
// same place share words.
Features bag(const RowMatrixXf& words, const std::vector<int>& which, int per_word, uint64_t seed) {
  Random rng(seed);
  Features f;
  f.extractor = "rootsift";
  f.descriptors.create(static_cast<int>(which.size()) * per_word, static_cast<int>(words.cols()), CV_32F);
  int row = 0;
  for (int w : which) {
    for (int j = 0; j < per_word; ++j, ++row) {
      for (int d = 0; d < words.cols(); ++d) {
        f.descriptors.at<float>(row, d) = words(w, d) + 0.05f * static_cast<float>(rng.normal());
      }
      f.keypoints.push_back({});
    }
  }
  return f;
}

TEST(Vlad, SimilarImagesEncodeCloseAndTheVocabularyRoundTrips) {
  const RowMatrixXf words = random_rows(40, 16, 3);
  std::vector<Features> images;
  for (int place = 0; place < 8; ++place) {
    std::vector<int> which;
    for (int w = 0; w < 5; ++w) which.push_back((place * 5 + w) % 40);
    images.push_back(bag(words, which, 20, 100 + place));
  }
  std::vector<const Features*> pointers;
  for (const Features& f : images) pointers.push_back(&f);
  VladOptions options;
  options.kmeans.clusters = 16;
  const VladVocabulary vocabulary = train_vlad(pointers, options);
  EXPECT_EQ(vocabulary.dimension(), 16 * 16);
  EXPECT_EQ(vocabulary.extractor, "rootsift");

  // A new view of place 3 (other noise, one word missing) is closest to place 3.
  const Features query = bag(words, {15, 16, 17, 18}, 20, 999);
  const Eigen::VectorXf q = vlad_encode(vocabulary, query);
  EXPECT_NEAR(q.norm(), 1.0f, 1e-5f);
  int best = -1;
  float best_score = -2;
  for (int i = 0; i < 8; ++i) {
    const float score = q.dot(vlad_encode(vocabulary, images[i]));
    if (score > best_score) {
      best_score = score;
      best = i;
    }
  }
  EXPECT_EQ(best, 3);

  const VladVocabulary back = deserialize_vlad_vocabulary(serialize_vlad_vocabulary(vocabulary), "vocabulary");
  EXPECT_EQ(vlad_encode(back, query), q);
  EXPECT_EQ(back.method(), vocabulary.method());

  // Whitening is limited by the number of map images (rank n - 1).
  options.pca_dimensions = 32;
  const VladVocabulary whitened = train_vlad(pointers, options);
  EXPECT_EQ(whitened.dimension(), 7);
  const Eigen::VectorXf wq = vlad_encode(whitened, query);
  EXPECT_NEAR(wq.norm(), 1.0f, 1e-5f);
  EXPECT_EQ(vlad_encode(deserialize_vlad_vocabulary(serialize_vlad_vocabulary(whitened), "v"), query), wq);
  EXPECT_NE(whitened.method(), vocabulary.method());

  Features orb;
  orb.extractor = "orb";
  orb.descriptors = cv::Mat(3, 32, CV_8U, cv::Scalar(0));
  orb.descriptor_kind = DescriptorKind::kBinary;
  orb.keypoints.resize(3);
  expect_error([&] { vlad_encode(vocabulary, orb); }, "real-valued descriptors");
  Features xfeat = images[0];
  xfeat.extractor = "xfeat";
  expect_error([&] { vlad_encode(vocabulary, xfeat); }, "trained on rootsift features");
  std::string blob = serialize_vlad_vocabulary(vocabulary);
  blob[blob.size() - 3] ^= 1;
  expect_error([&] { deserialize_vlad_vocabulary(blob, "map.db:vocabulary"); }, "checksum");
}

GlobalDescriptorSet random_set(int n, int dim, uint64_t seed) {
  GlobalDescriptorSet set;
  set.method = "test";
  set.descriptors = random_rows(n, dim, seed);
  for (int i = 0; i < n; ++i) set.names.push_back("image" + std::to_string(i) + ".jpg");
  return set;
}

// SIFT is stored as whole bytes: VLAD over them is VLAD over the same numbers as floats.
TEST(Vlad, ByteSiftGivesTheVocabularyAndEncodingOfItsFloatCopy) {
  Random rng(17);
  std::vector<Features> bytes(4), floats(4);
  for (size_t i = 0; i < bytes.size(); ++i) {
    cv::Mat values(60, 16, CV_8U);
    for (int r = 0; r < values.rows; ++r) {
      for (int c = 0; c < values.cols; ++c) values.at<uint8_t>(r, c) = static_cast<uint8_t>(rng.uniform() * 256);
    }
    bytes[i].extractor = floats[i].extractor = "sift";
    bytes[i].keypoints = floats[i].keypoints = std::vector<Keypoint>(60);
    bytes[i].descriptors = values;
    bytes[i].descriptor_kind = DescriptorKind::kUint8;
    values.convertTo(floats[i].descriptors, CV_32F);
  }
  VladOptions options;
  options.kmeans.clusters = 4;
  const VladVocabulary from_bytes = train_vlad({&bytes[0], &bytes[1], &bytes[2], &bytes[3]}, options);
  const VladVocabulary from_floats = train_vlad({&floats[0], &floats[1], &floats[2], &floats[3]}, options);
  EXPECT_EQ(from_bytes.centres, from_floats.centres);
  EXPECT_EQ(vlad_encode(from_bytes, bytes[2]), vlad_encode(from_floats, floats[2]));

  Features binary = bytes[0];
  binary.descriptor_kind = DescriptorKind::kBinary;
  expect_error([&] { vlad_encode(from_bytes, binary); }, "binary");
}

TEST(RetrievalIndex, FaissFlatAgreesWithBruteForceAndIvfFindsMost) {
  const GlobalDescriptorSet set = random_set(3000, 32, 4);
  RetrievalOptions brute_options;
  brute_options.backend = "brute";
  RetrievalOptions flat_options;
  flat_options.backend = "faiss";
  flat_options.faiss_index = "flat";
  RetrievalOptions ivf_options;
  ivf_options.backend = "faiss";
  const RetrievalIndex brute(set, brute_options), flat(set, flat_options), ivf(set, ivf_options);
  EXPECT_FALSE(brute.uses_faiss());
  EXPECT_TRUE(flat.uses_faiss());
  const RowMatrixXf queries = random_rows(20, 32, 5);
  int ivf_found = 0;
  for (int q = 0; q < 20; ++q) {
    const Eigen::VectorXf query = queries.row(q).transpose();
    const auto a = brute.search(query, 10, "test");
    const auto b = flat.search(query, 10, "test");
    ASSERT_EQ(a.size(), 10u);
    ASSERT_EQ(b.size(), 10u);
    for (int i = 0; i < 10; ++i) {
      EXPECT_EQ(a[i].index, b[i].index);
      EXPECT_NEAR(a[i].score, b[i].score, 1e-4);
    }
    EXPECT_TRUE(std::is_sorted(a.begin(), a.end(), [](auto& x, auto& y) { return x.score > y.score; }));
    std::set<int> truth;
    for (const auto& hit : a) truth.insert(hit.index);
    for (const auto& hit : ivf.search(query, 10, "test")) ivf_found += truth.count(hit.index);
  }
  EXPECT_GE(ivf_found, 0.8 * 200);
}

TEST(RetrievalIndex, ExcludesChecksMethodAndDimension) {
  const GlobalDescriptorSet set = random_set(5, 8, 6);
  const RetrievalIndex index(set);
  const Eigen::VectorXf query = set.descriptors.row(2).transpose();
  auto hits = index.search(query, 2, "test");
  EXPECT_EQ(hits[0].index, 2);
  EXPECT_NEAR(hits[0].score, 1.0f, 1e-5f);
  hits = index.search(query, 10, "test", "image2.jpg");
  EXPECT_EQ(hits.size(), 4u);
  for (const auto& h : hits) EXPECT_NE(h.index, 2);
  expect_error([&] { index.search(query, 3, "netvlad"); }, "the map's descriptors are 'test'");
  expect_error([&] { index.search(Eigen::VectorXf::Ones(7), 3, "test"); }, "7 dimensions");
  expect_error([&] { index.search(query, 0, "test"); }, "k must be");
}

TEST(GlobalDescriptors, RoundTripThroughBlobFileAndHloc) {
  GlobalDescriptorSet set = random_set(4, 6, 7);
  set.method = "eigenplaces";
  set.source = "original";
  set.names[1] = "db/sub/image1.jpg";
  const GlobalDescriptorSet back = deserialize_global_descriptors(serialize_global_descriptors(set), "blob");
  EXPECT_EQ(back.names, set.names);
  EXPECT_EQ(back.descriptors, set.descriptors);
  EXPECT_EQ(back.method, "eigenplaces");

  const auto dir = testing::temp_dir("global_descriptors");
  write_global_descriptors(dir / "map.gdesc", set);
  EXPECT_EQ(read_global_descriptors(dir / "map.gdesc").descriptors, set.descriptors);

  export_hloc_global_descriptors(dir / "global.h5", set);
  const GlobalDescriptorSet imported = import_hloc_global_descriptors(dir / "global.h5", "eigenplaces", "canny");
  EXPECT_EQ(imported.source, "canny");
  ASSERT_EQ(imported.size(), 4u);
  for (size_t i = 0; i < set.size(); ++i) {
    const int row = imported.find(set.names[i]);
    ASSERT_GE(row, 0) << set.names[i];
    EXPECT_EQ(imported.descriptors.row(row), set.descriptors.row(static_cast<Eigen::Index>(i)));
  }

  std::string bytes = read_file(dir / "map.gdesc");
  bytes.resize(bytes.size() - 4);
  write_file_atomic(dir / "short.gdesc", bytes);
  expect_error([&] { read_global_descriptors(dir / "short.gdesc"); }, "short.gdesc");
  GlobalDescriptorSet duplicate = set;
  duplicate.names[0] = duplicate.names[2];
  expect_error([&] { serialize_global_descriptors(duplicate); }, "appears twice");
}

}  // namespace
}  // namespace obscura
