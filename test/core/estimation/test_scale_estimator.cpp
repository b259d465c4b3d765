// The closed-form ML scale of method.md §5: the formula, its edge cases, the pair gating, and its statistics on
// 1000 synthetic trials against the Cramer-Rao bound.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "ardrone_nav/core/estimation/scale_estimator.h"

using namespace ardrone_nav::core::estimation;

namespace {

double median(std::vector<double> v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  if (v.size() % 2) return v[mid];
  const double upper = v[mid];
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid) - 1, v.end());
  return 0.5 * (upper + v[mid - 1]);
}

// 1.4826 MAD: the standard deviation of a normal sample, robust to the heavy tails of the ML slope.
double robustSigma(const std::vector<double>& v) {
  const double m = median(v);
  std::vector<double> dev(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) dev[i] = std::fabs(v[i] - m);
  return 1.4826 * median(dev);
}

ScaleEstimatorOptions unweighted(double sigma_x, double sigma_y) {
  ScaleEstimatorOptions o;
  o.sigma_visual = sigma_x;
  o.sigma_metric = sigma_y;
  o.weight_xy = 1.0;
  o.weight_z = 1.0;
  o.min_pair_norm = 0.0;
  return o;
}

struct TrialStatistics {
  double median_relative_error;
  double standard_error;     // of the median
  double robust_sigma;       // 1.4826 MAD of the relative error
  double cramer_rao;         // relative
};

// `trials` noisy realisations of one fixed design of `pairs` displacements.
TrialStatistics runTrials(double lambda, double sigma_x, double sigma_y, int pairs, int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Eigen::Vector3d> design(pairs);
  double sum_true = 0.0;
  for (auto& x : design) {
    x = 0.5 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    sum_true += x.squaredNorm();
  }
  std::vector<double> errors;
  errors.reserve(trials);
  for (int t = 0; t < trials; ++t) {
    ScaleEstimator est(unweighted(sigma_x, sigma_y));
    for (const auto& x : design) {
      ScalePair p;
      p.visual = x + sigma_x * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      p.metric = lambda * x + sigma_y * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      est.add(p);
    }
    EXPECT_TRUE(est.estimate().valid);
    errors.push_back(est.estimate().scale / lambda - 1.0);
  }
  TrialStatistics s;
  s.median_relative_error = median(errors);
  s.robust_sigma = robustSigma(errors);
  s.standard_error = 1.2533 * s.robust_sigma / std::sqrt(static_cast<double>(trials));
  s.cramer_rao = scaleCramerRaoBound(lambda, sigma_x, sigma_y, sum_true) / lambda;
  return s;
}

}  // namespace

TEST(ScaleEstimator, NoiseFreePairsGiveTheScaleExactly) {
  for (double lambda : {0.01, 0.3, 1.0, 2.7, 150.0}) {
    const double sxx = 3.7, sxy = lambda * sxx, syy = lambda * lambda * sxx;
    EXPECT_NEAR(maximumLikelihoodScale(sxx, syy, sxy, 0.2, 0.01), lambda, 1e-12 * lambda);
    EXPECT_NEAR(maximumLikelihoodScale(sxx, syy, sxy, 1e-6, 1.0), lambda, 1e-9 * lambda);
    EXPECT_NEAR(maximumLikelihoodScale(sxx, syy, sxy, 1.0, 1e-6), lambda, 1e-9 * lambda);
  }
}

TEST(ScaleEstimator, LimitsAreTheTwoRegressions) {
  // sigma_y -> 0: all noise in x, lambda = s_yy / s_xy; sigma_x -> 0: lambda = s_xy / s_xx.
  const double sxx = 2.0, syy = 9.0, sxy = 4.0;
  EXPECT_NEAR(maximumLikelihoodScale(sxx, syy, sxy, 1.0, 1e-9), syy / sxy, 1e-6);
  EXPECT_NEAR(maximumLikelihoodScale(sxx, syy, sxy, 1e-9, 1.0), sxy / sxx, 1e-6);
}

TEST(ScaleEstimator, UndefinedWithoutMotion) {
  EXPECT_TRUE(std::isnan(maximumLikelihoodScale(0.0, 0.0, 0.0, 0.2, 0.01)));
  EXPECT_TRUE(std::isnan(maximumLikelihoodScale(1.0, 1.0, -0.5, 0.2, 0.01)));  // anti-correlated
  EXPECT_TRUE(std::isnan(maximumLikelihoodScale(1.0, 1.0, 0.5, 0.0, 0.01)));
  EXPECT_TRUE(std::isnan(maximumLikelihoodScale(std::nan(""), 1.0, 0.5, 0.2, 0.01)));
  ScaleEstimator est;
  EXPECT_FALSE(est.estimate().valid);
  EXPECT_EQ(est.estimate().sigma, -1.0);
}

TEST(ScaleEstimator, ShortAndNonFinitePairsAreRefused) {
  ScaleEstimator est(ScaleEstimatorOptions::tum());  // weights xy x0.05, z x3, minimum weighted norm 0.05
  ScalePair p;
  p.visual = Eigen::Vector3d(0.5, 0.5, 0.0);  // weighted norm 0.035: too short
  p.metric = 2.0 * p.visual;
  EXPECT_EQ(est.add(p), ScalePairResult::TooShort);
  p.visual = Eigen::Vector3d(0.0, 0.0, 0.3);
  p.metric = Eigen::Vector3d(0.0, 0.0, 0.6);
  p.z_corrupted = true;  // vertical weight 0: nothing left
  EXPECT_EQ(est.add(p), ScalePairResult::TooShort);
  p.z_corrupted = false;
  p.metric.x() = std::nan("");
  EXPECT_EQ(est.add(p), ScalePairResult::NotFinite);
  EXPECT_EQ(est.rejected(), 3u);
  p.metric.x() = 0.0;
  EXPECT_EQ(est.add(p), ScalePairResult::Added);
  EXPECT_NEAR(est.estimate().scale, 2.0, 1e-12);
  EXPECT_GT(est.estimate().sigma, 0.0);
}

TEST(ScaleEstimator, MedianGateDropsWildPairs) {
  ScaleEstimator est(unweighted(0.01, 0.01));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    ScalePair p;
    p.visual = Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    // Every fifth pair is a tracking failure: a displacement 8x too long.
    p.metric = (i % 5 == 4 ? 8.0 : 1.0) * 1.5 * p.visual;
    est.add(p);
  }
  EXPECT_EQ(est.estimate().pairs_gated, 4u);
  EXPECT_EQ(est.estimate().pairs_used, 16u);
  EXPECT_NEAR(est.estimate().scale, 1.5, 1e-9);
}

// 1000 trials of 20 pairs at a per-component SNR of rms(y*) / sqrt(sigma_y^2 + lambda^2 sigma_x^2) = 35 (high
// SNR, where the bound is tight): the median relative error is below max(0.2 %, 3 standard errors of the
// median) and the robust spread is within 1.2x of the Cramer-Rao bound.
TEST(ScaleEstimator, ThousandTrialsMatchTheCramerRaoBound) {
  const double lambda = 2.0, sigma_x = 0.01, sigma_y = 0.02;
  const TrialStatistics s = runTrials(lambda, sigma_x, sigma_y, 20, 1000, 42);
  std::printf("scale, 1000 trials, SNR 35: median relative error %.4f %%, 1.4826 MAD %.4f %%, Cramer-Rao %.4f %%, "
              "ratio %.3f\n", 100 * s.median_relative_error, 100 * s.robust_sigma, 100 * s.cramer_rao,
              s.robust_sigma / s.cramer_rao);
  EXPECT_LT(std::fabs(s.median_relative_error), std::max(0.002, 3.0 * s.standard_error));
  EXPECT_LT(s.robust_sigma, 1.2 * s.cramer_rao);
  EXPECT_GT(s.robust_sigma, s.cramer_rao / 1.2);
}

// The same at SNR 3.5 (ten times the noise): the ML slope's tails grow, the MAD-based spread still follows the
// bound.
TEST(ScaleEstimator, ThousandTrialsAtModerateSnr) {
  const double lambda = 2.0, sigma_x = 0.1, sigma_y = 0.2;
  const TrialStatistics s = runTrials(lambda, sigma_x, sigma_y, 20, 1000, 43);
  std::printf("scale, 1000 trials, SNR 3.5: median relative error %.4f %%, 1.4826 MAD %.4f %%, Cramer-Rao %.4f %%, "
              "ratio %.3f\n", 100 * s.median_relative_error, 100 * s.robust_sigma, 100 * s.cramer_rao,
              s.robust_sigma / s.cramer_rao);
  EXPECT_LT(std::fabs(s.median_relative_error), std::max(0.002, 3.0 * s.standard_error));
  EXPECT_LT(s.robust_sigma, 1.2 * s.cramer_rao);
  EXPECT_GT(s.robust_sigma, s.cramer_rao / 1.2);
}

// The published sigma_lambda (from the residuals) agrees with the actual scatter across trials.
TEST(ScaleEstimator, PublishedSigmaMatchesTheScatter) {
  const double lambda = 2.0, sigma_x = 0.01, sigma_y = 0.02;
  std::mt19937_64 rng(44);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<double> estimates, sigmas;
  for (int t = 0; t < 500; ++t) {
    ScaleEstimator est(unweighted(sigma_x, sigma_y));
    std::mt19937_64 design(7);  // the same design every trial
    std::normal_distribution<double> d01(0.0, 1.0);
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d x = 0.5 * Eigen::Vector3d(d01(design), d01(design), d01(design));
      ScalePair p;
      p.visual = x + sigma_x * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      p.metric = lambda * x + sigma_y * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      est.add(p);
    }
    estimates.push_back(est.estimate().scale);
    sigmas.push_back(est.estimate().sigma);
  }
  const double scatter = robustSigma(estimates);
  const double published = median(sigmas);
  EXPECT_NEAR(published / scatter, 1.0, 0.15) << published << " vs " << scatter;
}
