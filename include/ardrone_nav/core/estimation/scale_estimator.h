/**
 * @file scale_estimator.h
 * @brief The metric scale of the monocular map (docs/method.md §5): the closed-form errors-in-variables
 * maximum-likelihood estimate over displacement pairs, with tum_ardrone's pair weighting, minimum length and
 * median gating, and the estimate's accuracy.
 *
 * A pair is x_i, the body displacement measured by the visual tracker over an interval (SLAM units, in world
 * axes), and y_i, the metric displacement integrated from navdata over the same interval (m). The model is
 * y_i = lambda x_i with white noise sigma_x on each component of x_i and sigma_y on each component of y_i; with
 * s_xx = sum x_i.x_i, s_yy = sum y_i.y_i, s_xy = sum x_i.y_i the ML estimate is
 * @code
 *   lambda* = (sx^2 s_yy - sy^2 s_xx + sqrt((sx^2 s_yy - sy^2 s_xx)^2 + 4 sx^2 sy^2 s_xy^2)) / (2 sx^2 s_xy)
 * @endcode
 * Its Cramer-Rao bound at high SNR is sigma_lambda = sqrt(sy^2 + lambda^2 sx^2) / sqrt(sum |x*_i|^2), x*_i the
 * noise-free visual displacement (equivalently sigma_lambda / lambda = sqrt(sy^2 + lambda^2 sx^2) / sqrt(sum
 * |y_i|^2), method.md §5).
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace ardrone_nav {
namespace core {
namespace estimation {

/**
 * @brief The ML scale of method.md §5 from the sums (any consistent weighting applied before summing).
 * @return lambda*, or NaN when it is undefined (s_xy <= 0: no motion yet, or anti-correlated displacements,
 *         which no positive scale explains) or an input is not finite or a sigma is not positive.
 */
double maximumLikelihoodScale(double sxx, double syy, double sxy, double sigma_x, double sigma_y);

/// The Cramer-Rao bound on sigma_lambda (absolute) at high SNR: sqrt(sy^2 + l^2 sx^2) / sqrt(sum |x*_i|^2).
double scaleCramerRaoBound(double lambda, double sigma_x, double sigma_y, double sum_true_visual_squared);

/// One displacement pair, unweighted, both in world axes.
struct ScalePair {
  Eigen::Vector3d visual = Eigen::Vector3d::Zero();  ///< x_i, SLAM units
  Eigen::Vector3d metric = Eigen::Vector3d::Zero();  ///< y_i, m
  bool z_corrupted = false;  ///< the sonar jumped inside the interval: the vertical components get weight 0
  double start_time = 0.0;   ///< s (for logs)
  double end_time = 0.0;     ///< s
};

/**
 * @brief Settings. [tum] uses sigma_visual 0.2, sigma_metric 0.01, weights xy 0.05 and z 3 (method.md §5); these
 * defaults instead follow the noise of a 2 s pair (docs/estimator.md): the metric horizontal displacement is
 * the bottom camera's velocity integrated (bias ~3 cm/s and a few % of scale: ~5 cm), the vertical one a
 * difference of two sonar readings (~1.4 cm), so the horizontal weight 0.25 makes the weighted metric noise
 * about equal on all three axes (~1.4 cm); the visual displacement's noise (two tracker poses, ~1.4 cm at a
 * 2.5 m scene depth, ~0.006 SLAM units) is below it. With [tum]'s values the estimator treats the metric side as
 * exact, and on a horizontal flight the sonar's noise, weighted x3 against the horizontal x0.05, then biases the
 * scale upwards (by ~35 % on the simulator's rectangle, test_scale_sim).
 */
struct ScaleEstimatorOptions {
  double sigma_visual = 0.005;  ///< sigma_x of a weighted visual component, SLAM units ([tum] 0.2)
  double sigma_metric = 0.015;  ///< sigma_y of a weighted metric component, m ([tum] 0.01)
  double weight_xy = 0.25;      ///< weight of the horizontal components ([tum] 0.05)
  double weight_z = 1.0;        ///< weight of the vertical component ([tum] 3)
  double min_pair_norm = 0.05;  ///< a pair whose weighted visual or metric displacement is shorter is ignored

  /// [tum]'s values.
  static ScaleEstimatorOptions tum();
  std::size_t median_gate_pairs = 5;  ///< from this many pairs on, single-pair estimates far from the median drop
  double median_gate_factor = 5.0;    ///< kept: median / factor < lambda_i < median * factor
  std::size_t max_pairs = 2000;       ///< oldest pairs are forgotten beyond this

  /// Empty when valid, else a message naming the bad field.
  const char* invalidReason() const;
};

/// What the estimator believes now.
struct ScaleEstimate {
  bool valid = false;        ///< a scale has been estimated (at least one pair, s_xy > 0)
  double scale = 0.0;        ///< lambda, m per SLAM unit (0 while invalid)
  /// sigma_lambda (m per SLAM unit): from the fit's residuals (the actual scatter) once two pairs are used,
  /// from one pair at least the Cramer-Rao bound of the configured sigmas; -1 while invalid.
  double sigma = -1.0;
  std::size_t pairs_used = 0;      ///< pairs inside the median gate
  std::size_t pairs_gated = 0;     ///< pairs outside it
  double sxx = 0.0, syy = 0.0, sxy = 0.0;  ///< weighted sums over the pairs used
};

/// Why a pair was not added.
enum class ScalePairResult { Added, TooShort, NotFinite };

class ScaleEstimator {
 public:
  explicit ScaleEstimator(const ScaleEstimatorOptions& options = ScaleEstimatorOptions{});

  /// Adds a pair (weighted per the options) and re-estimates.
  ScalePairResult add(const ScalePair& pair);
  const ScaleEstimate& estimate() const { return estimate_; }
  std::size_t pairs() const { return pairs_.size(); }
  std::uint64_t rejected() const { return rejected_; }
  void clear();
  void setOptions(const ScaleEstimatorOptions& options);
  const ScaleEstimatorOptions& options() const { return options_; }

 private:
  struct Weighted {
    Eigen::Vector3d x, y;
    double single;  // the pair's own ML estimate (for the median gate)
    int components; // components with non-zero weight
  };
  void reestimate();

  ScaleEstimatorOptions options_;
  std::vector<Weighted> pairs_;
  std::vector<double> scratch_;
  ScaleEstimate estimate_;
  std::uint64_t rejected_ = 0;
};

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
