#include "obscura/retrieval/vlad.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>
#include <fmt/format.h>

#include "obscura/io/blob.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

constexpr std::string_view kKind = "VLADVOC";
constexpr uint32_t kVersion = 1;

void check_features(const VladVocabulary& vocabulary, const Features& features, const char* context) {
  if (features.descriptors.empty()) return;
  if (features.descriptor_kind == DescriptorKind::kBinary) {
    fail("{}: VLAD needs real-valued descriptors, {} has binary ones", context, features.extractor);
  }
  if (!vocabulary.extractor.empty() && features.extractor != vocabulary.extractor) {
    fail("{}: the vocabulary was trained on {} features, got {} features", context,
         vocabulary.extractor, features.extractor);
  }
  if (features.descriptors.cols != vocabulary.centres.cols()) {
    fail("{}: descriptors have {} dimensions, the vocabulary {}", context,
         features.descriptors.cols, vocabulary.centres.cols());
  }
}

// The descriptors as continuous float rows (byte SIFT converted: the same whole numbers).
cv::Mat float_rows(const Features& features) {
  if (features.descriptor_kind == DescriptorKind::kUint8) {
    cv::Mat rows;
    features.descriptors.convertTo(rows, CV_32F);
    return rows;
  }
  return features.descriptors.isContinuous() ? features.descriptors : features.descriptors.clone();
}

// Row r of the descriptors as floats.
Eigen::RowVectorXf float_row(const Features& features, int r) {
  const int dim = features.descriptors.cols;
  if (features.descriptor_kind == DescriptorKind::kUint8) {
    return Eigen::Map<const Eigen::Matrix<uint8_t, 1, Eigen::Dynamic>>(features.descriptors.ptr<uint8_t>(r), dim)
        .cast<float>();
  }
  return Eigen::Map<const Eigen::RowVectorXf>(features.descriptors.ptr<float>(r), dim);
}

Eigen::Map<const RowMatrixXf> as_matrix(const cv::Mat& descriptors) {
  CV_Assert(descriptors.isContinuous());
  return {descriptors.ptr<float>(), descriptors.rows, descriptors.cols};
}

// VLAD before whitening: per-cluster sums of residuals, normalised.
Eigen::VectorXf raw_vlad(const VladVocabulary& vocabulary, const Features& features) {
  const Eigen::Index k = vocabulary.centres.rows();
  const Eigen::Index dim = vocabulary.centres.cols();
  RowMatrixXf residuals = RowMatrixXf::Zero(k, dim);
  if (features.descriptors.rows > 0) {
    const cv::Mat descriptors = float_rows(features);
    const auto data = as_matrix(descriptors);
    const Eigen::VectorXi labels = assign_to_centres(data, vocabulary.centres);
    for (Eigen::Index i = 0; i < data.rows(); ++i) {
      residuals.row(labels[i]) += data.row(i) - vocabulary.centres.row(labels[i]);
    }
  }
  if (vocabulary.intra_normalization) {
    for (Eigen::Index c = 0; c < k; ++c) {
      const float norm = residuals.row(c).norm();
      if (norm > 0) residuals.row(c) /= norm;
    }
  }
  Eigen::VectorXf v = Eigen::Map<const Eigen::VectorXf>(residuals.data(), k * dim);
  if (vocabulary.power != 1.0f) {
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      v[i] = std::copysign(std::pow(std::abs(v[i]), vocabulary.power), v[i]);
    }
  }
  const float norm = v.norm();
  if (norm > 0) v /= norm;
  return v;
}

}  // namespace

VladOptions VladOptions::from_params(const Params& params) {
  VladOptions options;
  options.kmeans.clusters = params.get_int("clusters", options.kmeans.clusters);
  options.kmeans.iterations = params.get_int("iterations", options.kmeans.iterations);
  options.kmeans.seed = static_cast<uint64_t>(params.get_int("seed", 0));
  options.max_training_descriptors = params.get_int("max_training", options.max_training_descriptors);
  options.intra_normalization = params.get_bool("intra", options.intra_normalization);
  options.power = params.get_double("power", options.power);
  options.pca_dimensions = params.get_int("pca", options.pca_dimensions);
  options.whitening_regularization = params.get_double("whitening_reg", options.whitening_regularization);
  options.check();
  return options;
}

void VladOptions::check() const {
  kmeans.check();
  if (max_training_descriptors < kmeans.clusters) {
    fail("max_training must be >= clusters ({}), got {}", kmeans.clusters, max_training_descriptors);
  }
  if (!(power > 0 && power <= 1)) fail("power must be in (0, 1], got {}", power);
  if (pca_dimensions < 0) fail("pca must be >= 0 (0: off), got {}", pca_dimensions);
  if (!(whitening_regularization >= 0)) {
    fail("whitening_reg must be >= 0, got {}", whitening_regularization);
  }
}

int VladVocabulary::dimension() const {
  return pca_mean.size() > 0 ? static_cast<int>(pca_projection.rows())
                             : static_cast<int>(centres.rows() * centres.cols());
}

std::string VladVocabulary::method() const {
  return fmt::format("vlad:{}:k={},intra={},power={},pca={}", extractor, centres.rows(),
                     intra_normalization ? 1 : 0, power,
                     pca_mean.size() > 0 ? pca_projection.rows() : 0);
}

VladVocabulary train_vlad(const std::vector<const Features*>& images, const VladOptions& options) {
  options.check();
  VladVocabulary vocabulary;
  vocabulary.intra_normalization = options.intra_normalization;
  vocabulary.power = static_cast<float>(options.power);
  if (images.empty()) fail("VLAD training needs the features of at least one image");
  int dim = -1;
  size_t total = 0;
  for (const Features* f : images) {
    if (f->descriptors.empty()) continue;
    if (dim < 0) {
      dim = f->descriptors.cols;
      vocabulary.extractor = f->extractor;
      vocabulary.centres.resize(0, dim);
    }
    check_features(vocabulary, *f, "VLAD training");
    total += f->descriptors.rows;
  }
  if (dim < 0) fail("VLAD training: none of the {} images has descriptors", images.size());

  // An even sample: each descriptor is kept with the same probability.
  const double keep = std::min(1.0, static_cast<double>(options.max_training_descriptors) / total);
  Random rng(options.kmeans.seed ^ 0x5eed);
  std::vector<std::pair<const Features*, int>> rows;
  for (const Features* f : images) {
    for (int r = 0; r < f->descriptors.rows; ++r) {
      if (keep >= 1.0 || rng.uniform() < keep) rows.emplace_back(f, r);
    }
  }
  RowMatrixXf training(static_cast<Eigen::Index>(rows.size()), dim);
  for (size_t i = 0; i < rows.size(); ++i) {
    training.row(static_cast<Eigen::Index>(i)) = float_row(*rows[i].first, rows[i].second);
  }
  vocabulary.centres = kmeans(training, options.kmeans);

  if (options.pca_dimensions > 0) {
    std::vector<Eigen::VectorXf> vectors;
    for (const Features* f : images) vectors.push_back(raw_vlad(vocabulary, *f));
    const Eigen::Index n = static_cast<Eigen::Index>(vectors.size());
    if (n < 2) fail("PCA whitening needs at least 2 map images, got {}", n);
    RowMatrixXf data(n, vectors.front().size());
    for (Eigen::Index i = 0; i < n; ++i) data.row(i) = vectors[i].transpose();
    vocabulary.pca_mean = data.colwise().mean().transpose();
    data.rowwise() -= vocabulary.pca_mean.transpose();
    const Eigen::BDCSVD<Eigen::MatrixXf> svd(data, Eigen::ComputeThinV);
    const Eigen::Index rank = std::min<Eigen::Index>({options.pca_dimensions, n - 1, svd.rank()});
    if (rank < 1) fail("PCA whitening: the map's VLAD vectors span no direction");
    const Eigen::VectorXf eigenvalues = svd.singularValues().head(rank).array().square() / (n - 1);
    const float floor = static_cast<float>(options.whitening_regularization) * eigenvalues[0];
    vocabulary.pca_projection.resize(rank, data.cols());
    for (Eigen::Index i = 0; i < rank; ++i) {
      vocabulary.pca_projection.row(i) =
          svd.matrixV().col(i).transpose() / std::sqrt(eigenvalues[i] + floor);
    }
  }
  return vocabulary;
}

Eigen::VectorXf vlad_encode(const VladVocabulary& vocabulary, const Features& features) {
  check_features(vocabulary, features, "VLAD encoding");
  Eigen::VectorXf v = raw_vlad(vocabulary, features);
  if (vocabulary.pca_mean.size() > 0) {
    v = vocabulary.pca_projection * (v - vocabulary.pca_mean);
    const float norm = v.norm();
    if (norm > 0) v /= norm;
  }
  return v;
}

std::string serialize_vlad_vocabulary(const VladVocabulary& vocabulary) {
  ByteWriter writer;
  writer.string(vocabulary.extractor);
  writer.u8(vocabulary.intra_normalization ? 1 : 0);
  writer.f32(vocabulary.power);
  writer.u32(static_cast<uint32_t>(vocabulary.centres.rows()));
  writer.u32(static_cast<uint32_t>(vocabulary.centres.cols()));
  writer.raw(vocabulary.centres.data(), sizeof(float) * vocabulary.centres.size());
  writer.u32(static_cast<uint32_t>(vocabulary.pca_projection.rows()));
  writer.raw(vocabulary.pca_mean.data(), sizeof(float) * vocabulary.pca_mean.size());
  writer.raw(vocabulary.pca_projection.data(), sizeof(float) * vocabulary.pca_projection.size());
  return seal_blob(kKind, kVersion, writer.bytes());
}

VladVocabulary deserialize_vlad_vocabulary(std::string_view blob, std::string_view context) {
  ByteReader reader(open_blob(blob, kKind, kVersion, context), context);
  VladVocabulary vocabulary;
  vocabulary.extractor = reader.string();
  vocabulary.intra_normalization = reader.u8() != 0;
  vocabulary.power = reader.f32();
  const uint32_t k = reader.u32();
  const uint32_t dim = reader.u32();
  if (k == 0 || dim == 0 || static_cast<uint64_t>(k) * dim * 4 > reader.remaining()) {
    reader.fail_here(fmt::format("vocabulary of {}×{} does not fit", k, dim));
  }
  vocabulary.centres.resize(k, dim);
  reader.raw(vocabulary.centres.data(), sizeof(float) * vocabulary.centres.size());
  const uint32_t pca = reader.u32();
  const uint64_t full = static_cast<uint64_t>(k) * dim;
  if (static_cast<uint64_t>(pca + 1) * full * 4 != reader.remaining() && pca != 0) {
    reader.fail_here(fmt::format("PCA of {} dimensions does not match the bytes left", pca));
  }
  if (pca > 0) {
    vocabulary.pca_mean.resize(static_cast<Eigen::Index>(full));
    reader.raw(vocabulary.pca_mean.data(), sizeof(float) * full);
    vocabulary.pca_projection.resize(pca, static_cast<Eigen::Index>(full));
    reader.raw(vocabulary.pca_projection.data(), sizeof(float) * vocabulary.pca_projection.size());
  }
  reader.expect_end();
  if (!(vocabulary.power > 0 && vocabulary.power <= 1) || !vocabulary.centres.allFinite()) {
    fail("{}: the vocabulary holds invalid values", context);
  }
  return vocabulary;
}

}  // namespace obscura
