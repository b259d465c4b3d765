#include "ardrone_nav/core/tracking/flight_inputs.h"

#include <cmath>

namespace ardrone_nav {
namespace core {
namespace tracking {

void AttitudeAverager::add(double time, double roll, double pitch) {
  if (!std::isfinite(time) || !std::isfinite(roll) || !std::isfinite(pitch)) return;
  if (!samples_.empty() && time < samples_.back().time) samples_.clear();
  samples_.push_back({time, roll, pitch});
  while (!samples_.empty() && samples_.front().time < time - keep_) samples_.pop_front();
}

bool AttitudeAverager::mean(double until, double window, double& roll, double& pitch) const {
  double sum_roll = 0.0, sum_pitch = 0.0, first = 0.0, last = 0.0;
  int n = 0;
  for (const Sample& s : samples_) {
    if (s.time < until - window || s.time > until) continue;
    if (n == 0) first = s.time;
    last = s.time;
    sum_roll += s.roll;
    sum_pitch += s.pitch;
    ++n;
  }
  if (n == 0 || last - first < 0.9 * window) return false;
  roll = sum_roll / n;
  pitch = sum_pitch / n;
  return true;
}

Eigen::Matrix3d gravityFromCamera(double roll, double pitch, const Eigen::Isometry3d& body_from_camera) {
  const Eigen::Matrix3d level_from_body =
      (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  return level_from_body * body_from_camera.linear();
}

void PoseBuffer::add(double time, const Eigen::Isometry3d& T) {
  if (!std::isfinite(time) || !T.matrix().allFinite()) return;
  if (!poses_.empty() && time < poses_.back().time) poses_.clear();
  if (!poses_.empty() && time == poses_.back().time) poses_.pop_back();
  poses_.push_back({time, T.translation(), Eigen::Quaterniond(T.linear()).normalized()});
  while (!poses_.empty() && poses_.front().time < time - keep_) poses_.pop_front();
}

bool PoseBuffer::at(double time, Eigen::Isometry3d& out, double max_ahead, double max_gap) const {
  if (poses_.empty() || !std::isfinite(time) || time < poses_.front().time) return false;
  const auto assign = [&out](const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    out = Eigen::Isometry3d::Identity();
    out.linear() = q.toRotationMatrix();
    out.translation() = p;
  };
  if (time >= poses_.back().time) {
    if (time - poses_.back().time > max_ahead) return false;
    assign(poses_.back().position, poses_.back().orientation);
    return true;
  }
  // The first pose after the time (poses are few: ~150 in 3 s at 50 Hz; a linear scan from the back is short,
  // since images are recent).
  std::size_t i = poses_.size() - 1;
  while (i > 0 && poses_[i - 1].time > time) --i;
  const Stamped& a = poses_[i - 1];
  const Stamped& b = poses_[i];
  if (b.time - a.time > max_gap) return false;
  const double s = (time - a.time) / (b.time - a.time);
  assign(a.position + s * (b.position - a.position), a.orientation.slerp(s, b.orientation));
  return true;
}

namespace {
Eigen::Matrix3d rz(double yaw) { return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
}  // namespace

Eigen::Vector3d SlamPlacement::toWorld(const Eigen::Vector3d& p_slam) const {
  return scale * (rz(yaw) * p_slam) + translation;
}

Eigen::Isometry3d SlamPlacement::cameraInSlam(const Eigen::Isometry3d& world_from_body,
                                              const Eigen::Isometry3d& body_from_camera) const {
  const Eigen::Isometry3d world_from_camera = world_from_body * body_from_camera;  // metric
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = rz(-yaw) * world_from_camera.linear();
  out.translation() = rz(-yaw) * (world_from_camera.translation() - translation) / scale;
  return out;
}

Eigen::Matrix3d SlamPlacement::cameraRotationInSlam(const Eigen::Isometry3d& world_from_body,
                                                    const Eigen::Isometry3d& body_from_camera) const {
  return rz(-yaw) * world_from_body.linear() * body_from_camera.linear();
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
