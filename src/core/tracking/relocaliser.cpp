#include "ardrone_nav/core/tracking/relocaliser.h"

#include <algorithm>
#include <unordered_map>

#include <opencv2/features2d.hpp>
#include <visp3/core/vpException.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpPoint.h>
#include <visp3/vision/vpPose.h>

#include "ardrone_nav/core/tracking/pose_optimizer.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

double smallImageSsd(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.empty()) return 1e9;
  const cv::Mat d = a - b;
  return cv::mean(d.mul(d))[0];
}

}  // namespace

Relocaliser::Relocaliser(const Camera& camera, RelocaliserConfig config) : camera_(camera), config_(config) {}

RelocalisationResult Relocaliser::relocalise(const Frame& frame, const MapSnapshot& map) const {
  RelocalisationResult best;
  if (map.keyframes.empty() || map.points.empty()) return best;

  // Recognition: the keyframes whose small blurry image is nearest.
  std::vector<std::pair<double, int>> ranked;
  for (std::size_t i = 0; i < map.keyframes.size(); ++i) {
    const KeyFrameView& kf = map.keyframes[i];
    if (!kf.frame || !kf.descriptors || kf.descriptors->descriptors.empty()) continue;
    const double ssd = smallImageSsd(frame.smallImage(), kf.frame->smallImage());
    if (ssd <= config_.max_small_image_ssd) ranked.emplace_back(ssd, static_cast<int>(i));
  }
  if (ranked.empty()) return best;
  std::sort(ranked.begin(), ranked.end());
  if (static_cast<int>(ranked.size()) > config_.candidates) ranked.resize(static_cast<std::size_t>(config_.candidates));

  // The frame's ORB descriptors at its level-0 corners (unrotated, as the keyframes').
  std::vector<cv::KeyPoint> keypoints;
  for (const Corner& c : frame.level(0).corners) keypoints.emplace_back(cv::Point2f(c.x, c.y), 31.0f, 0.0f, c.score);
  if (keypoints.size() < static_cast<std::size_t>(config_.min_matches)) return best;
  cv::Mat descriptors;
  cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(keypoints.size()), 1.2f, 1, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31);
  orb->compute(frame.level(0).image, keypoints, descriptors);
  if (descriptors.rows < config_.min_matches) return best;

  std::unordered_map<int, const PointView*> points;
  for (const PointView& p : map.points) points.emplace(p.id, &p);
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  const double focal = camera_.focal();

  for (const auto& [ssd, index] : ranked) {
    const KeyFrameView& kf = map.keyframes[static_cast<std::size_t>(index)];
    std::vector<std::vector<cv::DMatch>> knn;
    matcher.knnMatch(descriptors, kf.descriptors->descriptors, knn, 2);
    std::vector<Eigen::Vector3d> world;
    std::vector<Eigen::Vector2d> image;
    for (const auto& m : knn) {
      if (m.empty() || m[0].distance > config_.max_hamming) continue;
      if (m.size() > 1 && m[0].distance > config_.ratio * m[1].distance) continue;
      auto it = points.find(kf.descriptors->points[static_cast<std::size_t>(m[0].trainIdx)]);
      if (it == points.end()) continue;
      const cv::KeyPoint& k = keypoints[static_cast<std::size_t>(m[0].queryIdx)];
      world.push_back(it->second->position);
      image.push_back(camera_.pixelToNormalised({k.pt.x, k.pt.y}));
    }
    if (static_cast<int>(world.size()) < config_.min_matches) continue;

    vpPose pose;
    for (std::size_t i = 0; i < world.size(); ++i) {
      vpPoint P(world[i].x(), world[i].y(), world[i].z());
      P.set_x(image[i].x());
      P.set_y(image[i].y());
      pose.addPoint(P);
    }
    pose.setRansacNbInliersToReachConsensus(static_cast<unsigned int>(std::max<std::size_t>(
        static_cast<std::size_t>(config_.min_inliers), world.size() / 2)));
    pose.setRansacThreshold(config_.ransac_threshold_px / focal);
    pose.setRansacMaxTrials(config_.ransac_trials);
    vpHomogeneousMatrix cMo;
    std::vector<unsigned int> inlier_index;
    try {
      if (!pose.computePose(vpPose::RANSAC, cMo)) continue;
      inlier_index = pose.getRansacInlierIndex();
    } catch (const vpException&) {
      continue;
    }
    if (static_cast<int>(inlier_index.size()) < config_.min_inliers) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) T.linear()(r, c) = cMo[static_cast<unsigned>(r)][static_cast<unsigned>(c)];
      T.translation()(r) = cMo[static_cast<unsigned>(r)][3];
    }
    normalise(T);
    std::vector<PoseObservation> obs;
    for (unsigned int i : inlier_index) {
      PoseObservation o;
      o.point = world[i];
      o.measured = image[i];
      o.sigma = 1.0 / focal;
      obs.push_back(o);
    }
    const PoseResult refined = optimisePose(obs, T);
    if (!refined.ok || refined.inliers < config_.min_inliers) continue;
    if (!best.ok || refined.inliers > best.inliers) {
      best.ok = true;
      best.keyframe = kf.id;
      best.small_image_ssd = ssd;
      best.matches = static_cast<int>(world.size());
      best.inliers = refined.inliers;
      best.camera_from_world = refined.camera_from_world;
    }
  }
  return best;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
