#include "ardrone_nav/core/estimation/scale_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ardrone_nav {
namespace core {
namespace estimation {

double maximumLikelihoodScale(double sxx, double syy, double sxy, double sigma_x, double sigma_y) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!std::isfinite(sxx) || !std::isfinite(syy) || !std::isfinite(sxy) || !(sigma_x > 0.0) || !(sigma_y > 0.0) ||
      !std::isfinite(sigma_x) || !std::isfinite(sigma_y)) {
    return nan;
  }
  if (!(sxy > 0.0)) return nan;
  const double vx = sigma_x * sigma_x, vy = sigma_y * sigma_y;
  const double d = vx * syy - vy * sxx;
  // sqrt(d^2 + 4 vx vy sxy^2) by hypot: no overflow or cancellation for very unequal terms.
  const double root = std::hypot(d, 2.0 * sigma_x * sigma_y * sxy);
  double lambda;
  if (d >= 0.0) {
    lambda = (d + root) / (2.0 * vx * sxy);
  } else {
    // (d + root) cancels when d < 0: use the conjugate, (root^2 - d^2) / (root - d) = 4 vx vy sxy^2 / (root - d).
    lambda = (2.0 * vy * sxy) / (root - d);
  }
  return std::isfinite(lambda) && lambda > 0.0 ? lambda : nan;
}

double scaleCramerRaoBound(double lambda, double sigma_x, double sigma_y, double sum_true_visual_squared) {
  return std::sqrt(sigma_y * sigma_y + lambda * lambda * sigma_x * sigma_x) / std::sqrt(sum_true_visual_squared);
}

ScaleEstimatorOptions ScaleEstimatorOptions::tum() {
  ScaleEstimatorOptions o;
  o.sigma_visual = 0.2;
  o.sigma_metric = 0.01;
  o.weight_xy = 0.05;
  o.weight_z = 3.0;
  return o;
}

const char* ScaleEstimatorOptions::invalidReason() const {
  auto bad = [](double v) { return !std::isfinite(v) || v <= 0.0; };
  if (bad(sigma_visual)) return "sigma_visual must be > 0";
  if (bad(sigma_metric)) return "sigma_metric must be > 0";
  if (!std::isfinite(weight_xy) || weight_xy < 0.0) return "weight_xy must be >= 0";
  if (!std::isfinite(weight_z) || weight_z < 0.0) return "weight_z must be >= 0";
  if (weight_xy == 0.0 && weight_z == 0.0) return "weight_xy and weight_z cannot both be 0";
  if (!std::isfinite(min_pair_norm) || min_pair_norm < 0.0) return "min_pair_norm must be >= 0";
  if (!std::isfinite(median_gate_factor) || median_gate_factor <= 1.0) return "median_gate_factor must be > 1";
  if (max_pairs < 1) return "max_pairs must be >= 1";
  return "";
}

ScaleEstimator::ScaleEstimator(const ScaleEstimatorOptions& options) : options_(options) {}

void ScaleEstimator::setOptions(const ScaleEstimatorOptions& options) {
  options_ = options;
  // The stored pairs are weighted with the old weights: with new weights they mean something else.
  clear();
}

void ScaleEstimator::clear() {
  pairs_.clear();
  estimate_ = ScaleEstimate{};
}

ScalePairResult ScaleEstimator::add(const ScalePair& pair) {
  if (!pair.visual.allFinite() || !pair.metric.allFinite()) {
    ++rejected_;
    return ScalePairResult::NotFinite;
  }
  const double wz = pair.z_corrupted ? 0.0 : options_.weight_z;
  const Eigen::Vector3d w(options_.weight_xy, options_.weight_xy, wz);
  Weighted p;
  p.x = w.cwiseProduct(pair.visual);
  p.y = w.cwiseProduct(pair.metric);
  p.components = (options_.weight_xy > 0.0 ? 2 : 0) + (wz > 0.0 ? 1 : 0);
  // tum: "don't add samples that are way too small" - a short pair is mostly noise, and a lambda_i from it is
  // meaningless for the median.
  if (p.components == 0 || p.x.norm() < options_.min_pair_norm || p.y.norm() < options_.min_pair_norm) {
    ++rejected_;
    return ScalePairResult::TooShort;
  }
  p.single = maximumLikelihoodScale(p.x.squaredNorm(), p.y.squaredNorm(), p.x.dot(p.y), options_.sigma_visual,
                                    options_.sigma_metric);
  pairs_.push_back(p);
  if (pairs_.size() > options_.max_pairs) pairs_.erase(pairs_.begin());
  reestimate();
  return ScalePairResult::Added;
}

void ScaleEstimator::reestimate() {
  // The median of the single-pair estimates (NaN ones, anti-correlated pairs, sort last and never pass the gate).
  double median = std::numeric_limits<double>::quiet_NaN();
  const bool gate = pairs_.size() >= options_.median_gate_pairs;
  if (gate) {
    scratch_.clear();
    for (const Weighted& p : pairs_) {
      if (std::isfinite(p.single)) scratch_.push_back(p.single);
    }
    if (!scratch_.empty()) {
      const std::size_t mid = scratch_.size() / 2;
      std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(mid), scratch_.end());
      median = scratch_[mid];
    }
  }
  ScaleEstimate e;
  int components = 0;
  for (const Weighted& p : pairs_) {
    if (gate && !(p.single > median / options_.median_gate_factor && p.single < median * options_.median_gate_factor)) {
      ++e.pairs_gated;
      continue;
    }
    e.sxx += p.x.squaredNorm();
    e.syy += p.y.squaredNorm();
    e.sxy += p.x.dot(p.y);
    components += p.components;
    ++e.pairs_used;
  }
  const double lambda = maximumLikelihoodScale(e.sxx, e.syy, e.sxy, options_.sigma_visual, options_.sigma_metric);
  if (std::isfinite(lambda)) {
    e.valid = true;
    e.scale = lambda;
    // Residual scatter: y - lambda x has variance sy^2 + lambda^2 sx^2 per component, the numerator of the
    // Cramer-Rao bound; one degree of freedom goes to lambda. From a single pair the scatter itself is too
    // uncertain to be trusted alone, so the bound from the configured sigmas is a floor.
    const double prior = scaleCramerRaoBound(lambda, options_.sigma_visual, options_.sigma_metric, e.sxx);
    const int dof = components - 1;
    double residual = 0.0;
    if (dof >= 1) {
      double r2 = 0.0;
      for (const Weighted& p : pairs_) {
        if (gate && !(p.single > median / options_.median_gate_factor && p.single < median * options_.median_gate_factor)) {
          continue;
        }
        r2 += (p.y - lambda * p.x).squaredNorm();
      }
      residual = std::sqrt(r2 / dof / e.sxx);
    }
    e.sigma = e.pairs_used >= 2 && dof >= 3 ? residual : std::max(residual, prior);
  }
  estimate_ = e;
}

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
