#include "ardrone_nav/core/tracking/initializer.h"

#include "ardrone_nav/core/tracking/pose_optimizer.h"
#include "ardrone_nav/core/tracking/se3.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <visp3/core/vpException.h>
#include <visp3/klt/vpKltOpencv.h>
#include <visp3/vision/vpHomography.h>

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

constexpr double kChi2TwoDof = 5.991;  // 95 % of a chi-square with 2 degrees of freedom
constexpr double kChi2OneDof = 3.841;
constexpr double kRadToDeg = 180.0 / M_PI;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Eigen::Vector3d homogeneous(const Eigen::Vector2d& x) { return Eigen::Vector3d(x.x(), x.y(), 1.0); }

// Squared transfer distance of x0 -> x1 under H (normalised coordinates).
inline double transfer2(const Eigen::Matrix3d& H, const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
  const Eigen::Vector3d p = H * homogeneous(from);
  if (std::abs(p.z()) < 1e-12) return 1e12;
  return (p.head<2>() / p.z() - to).squaredNorm();
}

// ORB-SLAM's score of a homography: sum over both directions of (chi2 - d^2 / sigma^2) where below chi2.
double scoreHomography(const Eigen::Matrix3d& H, const std::vector<Eigen::Vector2d>& x0,
                       const std::vector<Eigen::Vector2d>& x1, double sigma, std::vector<char>* inliers) {
  const Eigen::Matrix3d H_inv = H.inverse();
  const double inv_s2 = 1.0 / (sigma * sigma);
  double score = 0.0;
  if (inliers) inliers->assign(x0.size(), 0);
  for (std::size_t i = 0; i < x0.size(); ++i) {
    const double d1 = transfer2(H, x0[i], x1[i]) * inv_s2;
    const double d2 = transfer2(H_inv, x1[i], x0[i]) * inv_s2;
    bool in = true;
    if (d1 < kChi2TwoDof) score += kChi2TwoDof - d1; else in = false;
    if (d2 < kChi2TwoDof) score += kChi2TwoDof - d2; else in = false;
    if (inliers) (*inliers)[i] = in;
  }
  return score;
}

// The same for an essential matrix (a fundamental matrix of normalised coordinates): epipolar distances, the
// one-dof threshold, scored with the two-dof constant so that both scores compare (ORB-SLAM's choice).
double scoreEssential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector2d>& x0,
                      const std::vector<Eigen::Vector2d>& x1, double sigma, std::vector<char>* inliers) {
  const double inv_s2 = 1.0 / (sigma * sigma);
  double score = 0.0;
  if (inliers) inliers->assign(x0.size(), 0);
  for (std::size_t i = 0; i < x0.size(); ++i) {
    const Eigen::Vector3d a = homogeneous(x0[i]), b = homogeneous(x1[i]);
    const Eigen::Vector3d l1 = E * a, l0 = E.transpose() * b;
    const double num = b.dot(l1);
    const double d1 = num * num / std::max(1e-24, l1.head<2>().squaredNorm()) * inv_s2;
    const double d2 = num * num / std::max(1e-24, l0.head<2>().squaredNorm()) * inv_s2;
    bool in = true;
    if (d1 < kChi2OneDof) score += kChi2TwoDof - d1; else in = false;
    if (d2 < kChi2OneDof) score += kChi2TwoDof - d2; else in = false;
    if (inliers) (*inliers)[i] = in;
  }
  return score;
}

// Linear triangulation of x0 (camera [I|0]) and x1 (camera [R|t]); returns the point in the first camera.
Eigen::Vector3d triangulate(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Eigen::Vector2d& x0,
                            const Eigen::Vector2d& x1) {
  Eigen::Matrix<double, 3, 4> P1;
  P1.leftCols<3>() = R;
  P1.col(3) = t;
  Eigen::Matrix4d A;
  A.row(0) << -1.0, 0.0, x0.x(), 0.0;
  A.row(1) << 0.0, -1.0, x0.y(), 0.0;
  A.row(2) = x1.x() * P1.row(2) - P1.row(0);
  A.row(3) = x1.y() * P1.row(2) - P1.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X.w()) < 1e-12) return Eigen::Vector3d(0, 0, -1);
  return X.head<3>() / X.w();
}

struct Reconstruction {
  int good = 0;
  double parallax_deg = 0.0;  // of the min_points-th best point
  double median_parallax_deg = 0.0;
  std::vector<Eigen::Vector3d> points;  // in the first camera, for every trail (valid where good_mask)
  std::vector<char> good_mask;
  std::vector<double> parallax;
};

Reconstruction reconstruct(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const std::vector<Eigen::Vector2d>& x0,
                           const std::vector<Eigen::Vector2d>& x1, const std::vector<char>& use, double sigma,
                           int min_points) {
  Reconstruction r;
  r.points.assign(x0.size(), Eigen::Vector3d::Zero());
  r.good_mask.assign(x0.size(), 0);
  r.parallax.assign(x0.size(), 0.0);
  const Eigen::Vector3d c1 = -R.transpose() * t;  // second camera centre in the first camera's frame
  const double max_err2 = kChi2TwoDof * sigma * sigma * 4.0;
  std::vector<double> parallaxes;
  for (std::size_t i = 0; i < x0.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector3d X = triangulate(R, t, x0[i], x1[i]);
    if (!X.allFinite() || X.z() <= 0.0) continue;
    const Eigen::Vector3d X1 = R * X + t;
    if (X1.z() <= 0.0) continue;
    const double e0 = (X.head<2>() / X.z() - x0[i]).squaredNorm();
    const double e1 = (X1.head<2>() / X1.z() - x1[i]).squaredNorm();
    if (e0 > max_err2 || e1 > max_err2) continue;
    const Eigen::Vector3d ray0 = X.normalized(), ray1 = (X - c1).normalized();
    const double parallax = std::acos(std::clamp(ray0.dot(ray1), -1.0, 1.0)) * kRadToDeg;
    r.points[i] = X;
    r.good_mask[i] = 1;
    r.parallax[i] = parallax;
    parallaxes.push_back(parallax);
    ++r.good;
  }
  if (!parallaxes.empty()) {
    std::sort(parallaxes.begin(), parallaxes.end(), std::greater<double>());
    r.parallax_deg = parallaxes[std::min<std::size_t>(parallaxes.size() - 1, std::max(0, min_points - 1))];
    r.median_parallax_deg = parallaxes[parallaxes.size() / 2];
  }
  return r;
}

Eigen::Matrix3d toEigen(const vpHomography& H) {
  Eigen::Matrix3d m;
  for (unsigned int r = 0; r < 3; ++r)
    for (unsigned int c = 0; c < 3; ++c) m(r, c) = H[r][c];
  return m;
}

}  // namespace

const char* initReasonName(InitReason reason) {
  switch (reason) {
    case InitReason::None: return "none";
    case InitReason::BlankView: return "blank_view";
    case InitReason::TrailsLost: return "trails_lost";
    case InitReason::TooLittleMotion: return "too_little_motion";
    case InitReason::PureRotation: return "pure_rotation";
    case InitReason::NoModel: return "no_model";
    case InitReason::TooLittleParallax: return "too_little_parallax";
    case InitReason::Ambiguous: return "ambiguous";
    case InitReason::TimedOut: return "timed_out";
    case InitReason::NotStarted: return "not_started";
  }
  return "unknown";
}

Initializer::Initializer(const Camera& camera, InitializerConfig config)
    : camera_(camera), config_(config), klt_(std::make_unique<vpKltOpencv>()) {}

Initializer::~Initializer() = default;

void Initializer::reset() {
  first_.reset();
  last_.reset();
  previous_pixels_.clear();
  start_pixels_.clear();
  alive_ids_.clear();
  alive_pixels_.clear();
  frames_ = 0;
  median_disparity_ = 0.0;
  first_attitude_valid_ = last_attitude_valid_ = false;
}

void Initializer::setAttitude(const Eigen::Matrix3d* world_from_camera) {
  last_attitude_valid_ = world_from_camera != nullptr;
  if (world_from_camera) last_attitude_ = *world_from_camera;
  if (frames_ == 0) {  // the first keyframe's
    first_attitude_valid_ = last_attitude_valid_;
    first_attitude_ = last_attitude_;
  }
}

bool Initializer::start(const std::shared_ptr<const Frame>& frame, const Eigen::Matrix3d& gravity_from_camera,
                        InitResult* why) {
  reset();
  const auto& corners = frame->level(0).corners;
  if (static_cast<int>(corners.size()) < config_.min_corners) {
    if (why) {
      why->ok = false;
      why->reason = InitReason::BlankView;
      std::ostringstream m;
      m << "blank view: " << corners.size() << " corners (a first keyframe needs " << config_.min_corners << ")";
      why->message = m.str();
    }
    return false;
  }
  // The strongest corners (already spread by the frame's grid).
  std::vector<int> order(corners.size());
  std::iota(order.begin(), order.end(), 0);
  const std::size_t n = std::min<std::size_t>(corners.size(), static_cast<std::size_t>(config_.max_trails));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n), order.end(),
                    [&](int a, int b) { return corners[a].score > corners[b].score; });
  std::vector<cv::Point2f> points;
  std::vector<long> ids;
  for (std::size_t i = 0; i < n; ++i) {
    const Corner& c = corners[static_cast<std::size_t>(order[i])];
    points.emplace_back(c.x, c.y);
    ids.push_back(static_cast<long>(i));
    start_pixels_.emplace_back(c.x, c.y);
  }
  klt_ = std::make_unique<vpKltOpencv>();
  klt_->setWindowSize(15);
  klt_->setPyramidLevels(3);
  klt_->setMaxFeatures(static_cast<int>(n));
  klt_->initTracking(frame->level(0).image, points, ids);
  first_ = frame;
  last_ = frame;
  gravity_from_camera_ = gravity_from_camera;
  alive_ids_.assign(ids.begin(), ids.end());
  alive_pixels_ = start_pixels_;
  return true;
}

int Initializer::track(const std::shared_ptr<const Frame>& frame) {
  if (!first_ || alive_ids_.empty()) return 0;
  try {
    klt_->track(frame->level(0).image);
  } catch (const vpException&) {
    alive_ids_.clear();
    alive_pixels_.clear();
    return 0;
  }
  // The frame before keeps its trails: the second keyframe's velocity comes from them (rolling shutter).
  previous_time_ = last_ ? last_->time() : 0.0;
  previous_pixels_.assign(start_pixels_.size(), Eigen::Vector2d(-1.0, -1.0));
  for (std::size_t i = 0; i < alive_ids_.size(); ++i)
    previous_pixels_[static_cast<std::size_t>(alive_ids_[i])] = alive_pixels_[i];
  last_ = frame;
  ++frames_;
  const std::vector<cv::Point2f> points = klt_->getFeatures();
  const std::vector<long> ids = klt_->getFeaturesId();
  alive_ids_.clear();
  alive_pixels_.clear();
  std::vector<double> disparity;
  for (std::size_t i = 0; i < points.size() && i < ids.size(); ++i) {
    const Eigen::Vector2d p(points[i].x, points[i].y);
    // KLT keeps points that slid off the image; they are useless for geometry.
    if (!camera_.inImage(p, 2.0) || ids[i] < 0 || ids[i] >= static_cast<long>(start_pixels_.size())) continue;
    alive_ids_.push_back(static_cast<int>(ids[i]));
    alive_pixels_.push_back(p);
    disparity.push_back((p - start_pixels_[static_cast<std::size_t>(ids[i])]).norm());
  }
  median_disparity_ = median(disparity);
  return static_cast<int>(alive_ids_.size());
}

InitResult Initializer::attempt(double min_parallax_deg) {
  const double parallax_needed = min_parallax_deg > 0.0 ? min_parallax_deg : config_.min_parallax_deg;
  const double point_parallax_share = 0.3;  // points with less parallax than this share of the needed are left out
  InitResult out;
  std::ostringstream msg;
  const auto fail = [&](InitReason reason) {
    out.ok = false;
    out.reason = reason;
    out.message = msg.str();
    return out;
  };
  if (!first_) {
    msg << "not started: no first keyframe";
    return fail(InitReason::NotStarted);
  }
  ++attempts_;
  const int n = static_cast<int>(alive_ids_.size());
  if (n < config_.min_trails) {
    msg << "trails lost: " << n << " of " << start_pixels_.size() << " left (need " << config_.min_trails << ")";
    return fail(InitReason::TrailsLost);
  }
  if (median_disparity_ < config_.min_disparity_px) {
    msg << "too little motion: the trails moved " << median_disparity_ << " px (median; need "
        << config_.min_disparity_px << ")";
    return fail(InitReason::TooLittleMotion);
  }
  const double f = camera_.focal();
  const double sigma = 1.0 / f;
  std::vector<Eigen::Vector2d> x0(static_cast<std::size_t>(n)), x1(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    x0[static_cast<std::size_t>(i)] = camera_.pixelToNormalised(start_pixels_[static_cast<std::size_t>(alive_ids_[i])]);
    x1[static_cast<std::size_t>(i)] = camera_.pixelToNormalised(alive_pixels_[static_cast<std::size_t>(i)]);
  }

  // Pure rotation: one rotation explains the trails (Kabsch on the viewing rays).
  {
    std::vector<Eigen::Vector3d> b0(x0.size()), b1(x0.size());
    for (std::size_t i = 0; i < x0.size(); ++i) {
      b0[i] = homogeneous(x0[i]).normalized();
      b1[i] = homogeneous(x1[i]).normalized();
    }
    // Fitted twice, the second time without the trails the first fit explains worst: a few KLT trails that slid
    // onto another corner pull a least-squares rotation off by a pixel everywhere (1.3 px median for a turn of
    // 5 degrees in the simulated room, where the trails themselves are good to 0.13 px).
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    std::vector<double> residual(x0.size(), 0.0);
    double med = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      const double keep = pass == 0 ? std::numeric_limits<double>::infinity() : std::max(3.0 * med, 1.0);
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      for (std::size_t i = 0; i < x0.size(); ++i)
        if (residual[i] <= keep) M += b1[i] * b0[i].transpose();
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
      R = svd.matrixU() * D * svd.matrixV().transpose();
      for (std::size_t i = 0; i < x0.size(); ++i)
        residual[i] = std::acos(std::clamp(b1[i].dot(R * b0[i]), -1.0, 1.0)) * f;
      med = median(residual);
    }
    // The gyros' relative rotation, when both frames have an attitude (second <- first).
    const bool prior = first_attitude_valid_ && last_attitude_valid_;
    const double disagreement =
        prior ? logSO3(R * (last_attitude_.transpose() * first_attitude_).transpose()).norm() * kRadToDeg : 0.0;
    if (med < config_.rotation_only_residual_px && median_disparity_ >= config_.rotation_min_disparity_px &&
        !(prior && disagreement > config_.rotation_prior_tolerance_deg)) {
      msg << "pure rotation: a rotation of " << logSO3(R).norm() * kRadToDeg << " deg explains the trails to "
          << med << " px (median), nothing to triangulate";
      if (prior) msg << " (the gyros agree to " << disagreement << " deg)";
      return fail(InitReason::PureRotation);
    }
  }

  // The homography: ViSP's DLT on minimal samples of a seeded RANSAC, then refitted on its inliers.
  std::mt19937_64 rng(config_.seed * 1000003ULL + attempts_);
  std::uniform_int_distribution<int> pick(0, n - 1);
  double best_h = -1.0;
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  std::vector<double> xa(4), ya(4), xb(4), yb(4);
  for (int it = 0; it < config_.ransac_iterations; ++it) {
    int idx[4];
    for (int k = 0; k < 4; ++k) {
      bool repeat;
      do {
        idx[k] = pick(rng);
        repeat = false;
        for (int j = 0; j < k; ++j) repeat |= idx[j] == idx[k];
      } while (repeat);
    }
    for (int k = 0; k < 4; ++k) {
      xb[k] = x0[static_cast<std::size_t>(idx[k])].x();
      yb[k] = x0[static_cast<std::size_t>(idx[k])].y();
      xa[k] = x1[static_cast<std::size_t>(idx[k])].x();
      ya[k] = x1[static_cast<std::size_t>(idx[k])].y();
    }
    vpHomography h;
    try {
      vpHomography::DLT(xb, yb, xa, ya, h, true);
    } catch (const vpException&) {
      continue;
    }
    const Eigen::Matrix3d candidate = toEigen(h);
    if (!candidate.allFinite() || std::abs(candidate.determinant()) < 1e-12) continue;
    const double s = scoreHomography(candidate, x0, x1, sigma, nullptr);
    if (s > best_h) {
      best_h = s;
      H = candidate;
    }
  }
  std::vector<char> h_inliers;
  if (best_h > 0.0) {
    scoreHomography(H, x0, x1, sigma, &h_inliers);
    std::vector<double> ia, ib, ja, jb;
    for (std::size_t i = 0; i < x0.size(); ++i) {
      if (!h_inliers[i]) continue;
      ib.push_back(x0[i].x());
      jb.push_back(x0[i].y());
      ia.push_back(x1[i].x());
      ja.push_back(x1[i].y());
    }
    if (ia.size() >= 8) {
      try {
        vpHomography h;
        vpHomography::DLT(ib, jb, ia, ja, h, true);
        const Eigen::Matrix3d refit = toEigen(h);
        if (refit.allFinite() && std::abs(refit.determinant()) > 1e-12) H = refit;
      } catch (const vpException&) {
      }
    }
    best_h = scoreHomography(H, x0, x1, sigma, &h_inliers);
  }

  // The essential matrix: OpenCV's five-point RANSAC on normalised coordinates.
  std::vector<cv::Point2d> p0(x0.size()), p1(x0.size());
  for (std::size_t i = 0; i < x0.size(); ++i) {
    p0[i] = cv::Point2d(x0[i].x(), x0[i].y());
    p1[i] = cv::Point2d(x1[i].x(), x1[i].y());
  }
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  double best_e = -1.0;
  std::vector<char> e_inliers;
  {
    cv::Mat mask;
    cv::Mat e = cv::findEssentialMat(p0, p1, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999,
                                     config_.ransac_threshold_px / f, mask);
    // findEssentialMat may return several stacked solutions: score each 3x3 block.
    for (int r = 0; r + 3 <= e.rows; r += 3) {
      Eigen::Matrix3d candidate;
      cv::cv2eigen(e.rowRange(r, r + 3), candidate);
      if (!candidate.allFinite()) continue;
      const double s = scoreEssential(candidate, x0, x1, sigma, nullptr);
      if (s > best_e) {
        best_e = s;
        E = candidate;
      }
    }
    if (best_e > 0.0) scoreEssential(E, x0, x1, sigma, &e_inliers);
  }
  // A positive score needs only one trail within the threshold; a consensus needs as many as a map needs points.
  const int h_count = static_cast<int>(std::count(h_inliers.begin(), h_inliers.end(), 1));
  const int e_count = static_cast<int>(std::count(e_inliers.begin(), e_inliers.end(), 1));
  if (std::max(h_count, e_count) < config_.min_points) {
    msg << "no model: neither a homography nor an essential matrix fits " << n << " trails (" << h_count << " and "
        << e_count << " inliers, need " << config_.min_points << ")";
    return fail(InitReason::NoModel);
  }
  const double ratio = std::max(0.0, best_h) / (std::max(0.0, best_h) + std::max(0.0, best_e));
  out.score_ratio = ratio;
  out.homography_chosen = ratio > config_.homography_ratio;

  // The decompositions of the chosen model, each reconstructed; the best must be clearly the best.
  std::vector<std::pair<Eigen::Matrix3d, Eigen::Vector3d>> motions;
  const std::vector<char>& inliers = out.homography_chosen ? h_inliers : e_inliers;
  if (out.homography_chosen) {
    cv::Mat Hcv;
    cv::eigen2cv(H, Hcv);
    std::vector<cv::Mat> Rs, ts, normals;
    cv::decomposeHomographyMat(Hcv, cv::Mat::eye(3, 3, CV_64F), Rs, ts, normals);
    for (std::size_t k = 0; k < Rs.size(); ++k) {
      Eigen::Matrix3d R;
      Eigen::Vector3d t;
      cv::cv2eigen(Rs[k], R);
      cv::cv2eigen(ts[k], t);
      if (t.norm() > 1e-9) motions.emplace_back(R, t.normalized());
    }
  } else {
    cv::Mat Ecv, R1, R2, t;
    cv::eigen2cv(E, Ecv);
    cv::decomposeEssentialMat(Ecv, R1, R2, t);
    Eigen::Matrix3d Ra, Rb;
    Eigen::Vector3d te;
    cv::cv2eigen(R1, Ra);
    cv::cv2eigen(R2, Rb);
    cv::cv2eigen(t, te);
    motions = {{Ra, te}, {Ra, -te}, {Rb, te}, {Rb, -te}};
  }
  const int inlier_count = static_cast<int>(std::count(inliers.begin(), inliers.end(), 1));
  int best = -1, second_good = 0;
  std::vector<Reconstruction> recs;
  for (const auto& [R, t] : motions) recs.push_back(reconstruct(R, t, x0, x1, inliers, sigma, config_.min_points));
  for (std::size_t k = 0; k < recs.size(); ++k)
    if (best < 0 || recs[k].good > recs[static_cast<std::size_t>(best)].good) best = static_cast<int>(k);
  for (std::size_t k = 0; k < recs.size(); ++k)
    if (static_cast<int>(k) != best) second_good = std::max(second_good, recs[k].good);
  if (best < 0 || recs[static_cast<std::size_t>(best)].good < config_.min_points) {
    msg << "too little parallax: " << (best < 0 ? 0 : recs[static_cast<std::size_t>(best)].good) << " of "
        << inlier_count << " " << (out.homography_chosen ? "homography" : "essential-matrix")
        << " inliers triangulate (need " << config_.min_points << ")";
    return fail(InitReason::TooLittleParallax);
  }
  // Two decompositions that triangulate about as well (a homography of a plane seen head-on from a small motion)
  // are told apart by the gyros when they agree with one rotation only.
  if (second_good > config_.ambiguity_ratio * recs[static_cast<std::size_t>(best)].good && first_attitude_valid_ &&
      last_attitude_valid_) {
    const Eigen::Matrix3d R_gyro = last_attitude_.transpose() * first_attitude_;
    std::vector<double> off(motions.size());
    for (std::size_t k = 0; k < motions.size(); ++k)
      off[k] = logSO3(motions[k].first * R_gyro.transpose()).norm() * kRadToDeg;
    int closest = -1;
    for (std::size_t k = 0; k < recs.size(); ++k) {
      if (recs[k].good < config_.min_points) continue;
      if (closest < 0 || off[k] < off[static_cast<std::size_t>(closest)]) closest = static_cast<int>(k);
    }
    bool alone = closest >= 0 && off[static_cast<std::size_t>(closest)] <= config_.rotation_prior_tolerance_deg;
    for (std::size_t k = 0; alone && k < recs.size(); ++k) {
      if (static_cast<int>(k) == closest || recs[k].good <= config_.ambiguity_ratio * recs[static_cast<std::size_t>(closest)].good) continue;
      alone = off[k] > 2.0 * config_.rotation_prior_tolerance_deg;
    }
    if (alone) {
      best = closest;
      second_good = 0;
    }
  }
  const Reconstruction& rec = recs[static_cast<std::size_t>(best)];
  if (second_good > config_.ambiguity_ratio * rec.good) {
    msg << "ambiguous motion: two decompositions of the " << (out.homography_chosen ? "homography" : "essential matrix")
        << " triangulate " << rec.good << " and " << second_good << " points";
    return fail(InitReason::Ambiguous);
  }
  if (rec.parallax_deg < parallax_needed) {
    msg << "too little parallax: the " << config_.min_points << "th best of " << rec.good << " points has "
        << rec.parallax_deg << " deg (need " << parallax_needed << ")";
    return fail(InitReason::TooLittleParallax);
  }
  // ORB-SLAM's test looks at the best points only; when most of the scene is far (a wall across the room behind
  // near floor points) the bulk can still have too little to fix the motion's direction, which then bends every
  // later pose (measured: a median of 1.4 deg against 2.3 for the best gave 10x the ATE).
  if (rec.median_parallax_deg < config_.median_parallax_share * parallax_needed) {
    msg << "too little parallax: the median of " << rec.good << " points has " << rec.median_parallax_deg
        << " deg (need " << config_.median_parallax_share * parallax_needed << ")";
    return fail(InitReason::TooLittleParallax);
  }

  // Accepted. Gravity: the world's z is up, its x the first camera's optical axis projected on the ground.
  const Eigen::Matrix3d& R10 = motions[static_cast<std::size_t>(best)].first;
  Eigen::Vector3d t10 = motions[static_cast<std::size_t>(best)].second;
  std::vector<double> depths;
  for (std::size_t i = 0; i < x0.size(); ++i)
    if (rec.good_mask[i] && rec.parallax[i] >= point_parallax_share * parallax_needed) depths.push_back(rec.points[i].z());
  const double scale = 1.0 / median(depths);
  const Eigen::Vector3d forward = gravity_from_camera_ * Eigen::Vector3d::UnitZ();
  const double yaw = std::hypot(forward.x(), forward.y()) > 1e-3 ? std::atan2(forward.y(), forward.x()) : 0.0;
  const Eigen::Matrix3d world_from_first = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * gravity_from_camera_;
  out.first_from_world = Eigen::Isometry3d::Identity();
  out.first_from_world.linear() = world_from_first.transpose();
  Eigen::Isometry3d second_from_first = Eigen::Isometry3d::Identity();
  second_from_first.linear() = R10;
  second_from_first.translation() = t10 * scale;
  out.second_from_world = second_from_first * out.first_from_world;
  for (std::size_t i = 0; i < x0.size(); ++i) {
    if (!rec.good_mask[i] || rec.parallax[i] < point_parallax_share * parallax_needed) continue;
    InitialPoint p;
    p.position = world_from_first * (rec.points[i] * scale);
    p.pixel_first = start_pixels_[static_cast<std::size_t>(alive_ids_[i])];
    p.pixel_second = alive_pixels_[i];
    p.parallax_deg = rec.parallax[i];
    out.points.push_back(p);
  }
  // The second keyframe was taken while moving; under a rolling shutter its rows need that motion: the pose of the
  // frame before it, from the same trails against the new points, gives it.
  if (!previous_pixels_.empty() && last_ && last_->time() - previous_time_ > 1e-3) {
    std::vector<PoseObservation> obs;
    for (std::size_t i = 0; i < x0.size(); ++i) {
      if (!rec.good_mask[i] || rec.parallax[i] < point_parallax_share * parallax_needed) continue;
      const Eigen::Vector2d& px = previous_pixels_[static_cast<std::size_t>(alive_ids_[i])];
      if (px.x() < 0.0) continue;
      PoseObservation o;
      o.point = world_from_first * (rec.points[i] * scale);
      o.measured = camera_.pixelToNormalised(px);
      o.sigma = 1.0 / camera_.focal();
      obs.push_back(o);
    }
    const PoseResult previous = optimisePose(obs, out.second_from_world);
    if (previous.ok && previous.inliers >= config_.min_points) {
      out.second_velocity = logSE3(out.second_from_world * previous.camera_from_world.inverse()) /
                            (last_->time() - previous_time_);
      out.has_second_velocity = out.second_velocity.allFinite();
    }
  }
  out.first = first_;
  out.second = last_;
  out.ok = true;
  out.reason = InitReason::None;
  msg << (out.homography_chosen ? "homography" : "essential matrix") << " (S_H/(S_H+S_E) " << ratio << "): "
      << out.points.size() << " points, parallax " << rec.parallax_deg << " deg (median " << rec.median_parallax_deg
      << ")";
  out.message = msg.str();
  return out;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
