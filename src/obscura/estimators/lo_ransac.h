#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <limits>
#include <string>
#include <vector>

#include "obscura/estimators/ransac_options.h"
#include "obscura/estimators/ransac_sampler.h"

namespace obscura {

// MSAC score of a model: the sum over data of min(error², threshold²) (lower is better)
// and the number of data within the threshold.
struct RansacScore {
  double cost = std::numeric_limits<double>::infinity();
  int num_inliers = 0;
};

// A RansacScore summed datum by datum. A model is abandoned (infinite cost, as a default
// RansacScore) as soon as its cost passes `bound`, the best model's so far: it cannot win.
class MsacScore {
 public:
  MsacScore(double threshold2, double bound) : threshold2_(threshold2), bound_(bound) {}

  // Adds one datum's squared error; false once the model is abandoned.
  bool add(double squared_error) {
    if (squared_error < threshold2_) {
      score_.cost += squared_error;
      ++score_.num_inliers;
    } else {
      score_.cost += threshold2_;
    }
    return score_.cost <= bound_;
  }
  RansacScore result() const { return score_.cost <= bound_ ? score_ : RansacScore{}; }

 private:
  double threshold2_, bound_;
  RansacScore score_{0, 0};
};

// What LO-RANSAC needs from a problem.
//   sample_size()       data per minimal sample (sets the iteration bound)
//   num_data()          data points scored
//   ordered_by_score()  whether the data are ordered best first (enables PROSAC)
//   draw_sample(s, &x)  a minimal sample; false when no valid sample exists
//   generate(x, &ms)    appends every model the minimal solver finds for x
//   score(m, bound)     MSAC score; may stop early and return an infinite cost once the
//                       cost exceeds `bound`
//   refine(m, n)        the model after n Levenberg-Marquardt iterations on m's inliers
template <typename P>
concept RansacProblem = requires(P& problem, const P& const_problem, RansacSampler& sampler, typename P::Sample* sample,
                                 const typename P::Sample& const_sample, std::vector<typename P::Model>* models,
                                 const typename P::Model& model, double bound, int iterations) {
  { const_problem.sample_size() } -> std::convertible_to<int>;
  { const_problem.num_data() } -> std::convertible_to<int>;
  { const_problem.ordered_by_score() } -> std::convertible_to<bool>;
  { problem.draw_sample(sampler, sample) } -> std::same_as<bool>;
  { problem.generate(const_sample, models) };
  { const_problem.score(model, bound) } -> std::same_as<RansacScore>;
  { problem.refine(model, iterations) } -> std::same_as<typename P::Model>;
};

// Optionally, a problem whose sampler is not uniform over its data (several groups of
// data, each sample drawn within some of them) gives the probability that one sample is
// all inliers of a model:
//   all_inlier_probability(m)
// The stopping rule then uses it instead of (inliers / data)^sample_size.
template <typename P>
concept KnowsAllInlierProbability = requires(const P& problem, const typename P::Model& model) {
  { problem.all_inlier_probability(model) } -> std::convertible_to<double>;
};

template <typename Model>
struct RansacResult {
  bool success = false;
  std::string failure_reason;
  Model model;
  RansacStatistics statistics;
};

// Samples needed to draw one all-inlier sample with probability `confidence`, when one
// sample is all inliers with probability `all_inliers`.
inline double ransac_iterations_needed(double all_inliers, double confidence) {
  if (all_inliers >= 1) return 0;
  if (all_inliers <= 0) return std::numeric_limits<double>::infinity();
  return std::log(1 - confidence) / std::log1p(-all_inliers);
}

// The same for samples of `sample_size` data drawn uniformly, `inlier_ratio` of them inliers.
inline double ransac_iterations_needed(double inlier_ratio, int sample_size, double confidence) {
  return ransac_iterations_needed(std::pow(inlier_ratio, sample_size), confidence);
}

// LO-RANSAC (Chum, Matas & Kittler, DAGM 2003; Lebeda, Matas & Chum, BMVC 2012): each
// model that beats the best so far is locally optimised on its inliers; the number of
// iterations follows the best inlier ratio and `confidence`, within [min, max]
// iterations; the winner gets a final refinement. Deterministic for a given seed.
template <RansacProblem P>
RansacResult<typename P::Model> run_lo_ransac(P& problem, const RansacOptions& options) {
  using Model = typename P::Model;
  options.check();
  RansacResult<Model> result;
  RansacStatistics& statistics = result.statistics;
  const int num_data = problem.num_data();
  const int sample_size = problem.sample_size();
  if (num_data < sample_size) {
    result.failure_reason = "too few data for a minimal sample";
    return result;
  }
  statistics.used_prosac = options.use_prosac && problem.ordered_by_score();
  RansacSampler sampler(options.seed, statistics.used_prosac, options.prosac_iterations);

  Model best{};
  RansacScore best_score;
  bool have_model = false;
  auto improve = [&](const Model& candidate, const RansacScore& score) {
    if (score.cost < best_score.cost) {
      best = candidate;
      best_score = score;
      return true;
    }
    return false;
  };
  auto local_optimize = [&]() {
    ++statistics.local_optimizations;
    for (int round = 0; round < options.lo_rounds; ++round) {
      const Model refined = problem.refine(best, options.lo_iterations);
      if (!improve(refined, problem.score(refined, best_score.cost))) break;
    }
  };

  std::vector<Model> models;
  typename P::Sample sample;
  long required = options.max_iterations;
  for (int iteration = 0; iteration < required; ++iteration) {
    sampler.set_iteration(iteration);
    if (!problem.draw_sample(sampler, &sample)) {
      result.failure_reason = "no valid minimal sample can be drawn";
      return result;
    }
    ++statistics.iterations;
    models.clear();
    problem.generate(sample, &models);
    for (const Model& model : models) {
      ++statistics.num_models;
      if (improve(model, problem.score(model, best_score.cost))) {
        have_model = true;
        local_optimize();
        double needed;
        if constexpr (KnowsAllInlierProbability<P>) {
          needed = ransac_iterations_needed(problem.all_inlier_probability(best), options.confidence);
        } else {
          needed = ransac_iterations_needed(static_cast<double>(best_score.num_inliers) / num_data, sample_size,
                                            options.confidence);
        }
        required = static_cast<long>(std::clamp(std::ceil(needed), static_cast<double>(options.min_iterations),
                                                static_cast<double>(options.max_iterations)));
      }
    }
  }
  if (!have_model) {
    result.failure_reason = "no minimal sample gave a model";
    return result;
  }
  // Final refinement: like local optimisation, but with more iterations, and repeated
  // while re-collecting the inliers still lowers the cost.
  for (int round = 0; round < std::max(1, options.lo_rounds) && options.final_iterations > 0; ++round) {
    const Model refined = problem.refine(best, options.final_iterations);
    if (!improve(refined, problem.score(refined, std::numeric_limits<double>::infinity()))) break;
  }
  result.success = true;
  result.model = best;
  statistics.num_inliers = best_score.num_inliers;
  statistics.inlier_ratio = static_cast<double>(best_score.num_inliers) / num_data;
  statistics.cost = best_score.cost;
  return result;
}

}  // namespace obscura
