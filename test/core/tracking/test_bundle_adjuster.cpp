// Bundle adjustment on synthetic maps (5 keyframes, 300 points, 0.5 px noise): perturbed poses and points move
// towards the truth, the fixed first keyframe stays, the scale gauge holds, gross outliers are removed and
// counted, rolling-shutter measurements are modelled, an abort flag stops the solve, and the result is a
// stationary point of the cost (a numeric gradient check of the cost functions' Jacobians through adjust()).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <vector>

#include "ardrone_nav/core/tracking/bundle_adjuster.h"
#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/map.h"
#include "ardrone_nav/core/tracking/pose_optimizer.h"
#include "ardrone_nav/core/tracking/se3.h"

using namespace ardrone_nav::core::tracking;

namespace {

constexpr int kKeyFrames = 5;
constexpr int kPoints = 300;
constexpr double kReadout = 0.040;

struct Scene {
  Camera camera{CameraParameters::ardroneFront()};
  std::vector<Eigen::Isometry3d> poses;     // true camera_from_world
  std::vector<Vector6d> velocities;         // true left twists per second
  std::vector<Eigen::Vector3d> points;      // true positions
  Map map;                                  // measured, then perturbed
};

struct SceneOptions {
  double noise_px = 0.5;
  bool rolling_shutter = false;
  std::uint32_t seed = 41;
};

// Keyframes 0.3 m apart along the camera's x, turning slightly, looking at points 2.5-4.5 m away; every point that
// projects into a keyframe is measured there (level 0, or level 1 for every fifth, with its noise).
Scene makeScene(const SceneOptions& o) {
  Scene s;
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < kKeyFrames; ++k) {
    Vector6d xi;
    xi << -0.3 * k, 0.25 * std::sin(1.3 * k), 0.3 * std::cos(1.1 * k) - 0.3, 0.05 * std::sin(k),
        0.06 * k + 0.02 * u(rng), 0.1 * u(rng);
    s.poses.push_back(k == 0 ? Eigen::Isometry3d::Identity() : expSE3(xi));
    Vector6d v;
    v << 0.6 + 0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng), 0.5 + 0.2 * u(rng), 0.2 * u(rng);
    s.velocities.push_back(o.rolling_shutter ? v : Vector6d::Zero());
    auto kf = std::make_unique<KeyFrame>();
    kf->id = k;
    kf->fixed = k == 0;
    kf->camera_from_world = s.poses.back();
    kf->velocity = s.velocities.back();
    s.map.keyframes.push_back(std::move(kf));
  }
  s.map.next_keyframe_id = kKeyFrames;
  for (int i = 0; i < kPoints; ++i) {
    const double z = 3.5 + 1.0 * u(rng);
    const Eigen::Vector3d p(0.6 + 0.6 * z * u(rng), 0.3 * z * u(rng), z);
    MapPoint mp;
    mp.id = i;
    mp.position = p;
    s.points.push_back(p);
    s.map.points.emplace(i, mp);
    for (int k = 0; k < kKeyFrames; ++k) {
      double row_time = 0.0;
      Eigen::Vector2d pixel;
      for (int it = 0; it < 20; ++it) {
        pixel = s.camera.project(poseAt(s.poses[k], s.velocities[k], row_time) * p);
        row_time = rowTime(pixel.y(), s.camera.height(), o.rolling_shutter ? kReadout : 0.0);
      }
      if (!s.camera.inImage(pixel, 4.0)) continue;
      Measurement m;
      m.point = i;
      m.level = i % 5 == 0 ? 1 : 0;
      m.pixel = pixel + o.noise_px * double(1 << m.level) * Eigen::Vector2d(noise(rng), noise(rng));
      m.normalised = s.camera.pixelToNormalised(m.pixel);
      s.map.addMeasurement(*s.map.keyframes[static_cast<std::size_t>(k)], m);
    }
    MapPoint& stored = s.map.points.at(i);
    if (stored.observers.size() < 2) {
      s.map.removePoint(i);
      continue;
    }
    stored.source_keyframe = stored.observers.front();
  }
  s.map.next_point_id = kPoints;
  return s;
}

// Moves every keyframe but the fixed one by ~2-3 cm and ~1 degree, and every point by ~5 cm. Keyframe 1 keeps
// its distance from keyframe 0 (the scale gauge) so that the truth is the adjustment's answer.
void perturb(Scene& s, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 1; k < kKeyFrames; ++k) {
    KeyFrame& kf = *s.map.keyframes[static_cast<std::size_t>(k)];
    Vector6d d;
    d << 0.02 * n(rng), 0.02 * n(rng), 0.02 * n(rng), 0.015 * n(rng), 0.015 * n(rng), 0.015 * n(rng);
    kf.camera_from_world = expSE3(d) * kf.camera_from_world;
    if (k == 1) {
      const Eigen::Vector3d c0 = s.map.keyframes[0]->centre();
      const double baseline = (s.poses[1].inverse().translation() - c0).norm();
      const Eigen::Vector3d c = kf.centre();
      const Eigen::Vector3d on_sphere = c0 + (c - c0).normalized() * baseline;
      kf.camera_from_world.translation() = -(kf.camera_from_world.linear() * on_sphere);
    }
  }
  for (auto& [id, p] : s.map.points) p.position += 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
}

struct Errors {
  double pose = 0.0;   // mean keyframe centre error, m
  double angle = 0.0;  // mean keyframe rotation error, rad
  double point = 0.0;  // mean point error, m
};

Errors errors(const Scene& s) {
  Errors e;
  for (int k = 1; k < kKeyFrames; ++k) {
    const KeyFrame& kf = *s.map.keyframes[static_cast<std::size_t>(k)];
    e.pose += (kf.centre() - s.poses[k].inverse().translation()).norm() / (kKeyFrames - 1);
    e.angle += Eigen::AngleAxisd(kf.camera_from_world.linear() * s.poses[k].linear().transpose()).angle() /
               (kKeyFrames - 1);
  }
  for (const auto& [id, p] : s.map.points) e.point += (p.position - s.points[id]).norm() / s.map.points.size();
  return e;
}

std::set<int> allButFirst() {
  std::set<int> ids;
  for (int k = 1; k < kKeyFrames; ++k) ids.insert(k);
  return ids;
}

BundleAdjusterConfig converging(double readout = 0.0) {
  BundleAdjusterConfig c;
  c.max_iterations = 50;
  c.max_seconds = 20.0;  // the iteration count is the limit here, not the machine's load
  c.readout_time = readout;
  return c;
}

// The adjustment's cost as the header describes it, computed independently: Huber on each measurement's
// reprojection error in units of its level's noise, at its row's time, plus the scale gauge.
double cost(const Map& map, const Camera& camera, const BundleAdjusterConfig& config, double baseline) {
  double total = 0.0;
  const double a2 = config.huber * config.huber;
  for (const auto& kf : map.keyframes) {
    for (const Measurement& m : kf->measurements) {
      const MapPoint& p = map.points.at(m.point);
      const double dt = rowTime(m.pixel.y(), camera.height(), config.readout_time);
      const Eigen::Vector3d c = poseAt(kf->camera_from_world, kf->velocity, dt) * p.position;
      const double s = ((c.head<2>() / c.z() - m.normalised) * camera.focal() / double(1 << m.level)).squaredNorm();
      total += 0.5 * (s <= a2 ? s : 2.0 * config.huber * std::sqrt(s) - a2);
    }
  }
  const double d = (map.keyframes[1]->centre() - map.keyframes[0]->centre()).norm();
  total += 0.5 * std::pow(1e3 / baseline * (d - baseline), 2);
  return total;
}

// Central-difference gradient of cost() with respect to every adjustable pose (left perturbation) and point.
Eigen::VectorXd numericGradient(Map& map, const Camera& camera, const BundleAdjusterConfig& config, double baseline) {
  std::vector<double> g;
  const double h = 1e-7;
  for (auto& kf : map.keyframes) {
    if (kf->fixed) continue;
    const Eigen::Isometry3d T = kf->camera_from_world;
    for (int k = 0; k < 6; ++k) {
      Vector6d d = Vector6d::Zero();
      d[k] = h;
      kf->camera_from_world = expSE3(d) * T;
      const double plus = cost(map, camera, config, baseline);
      kf->camera_from_world = expSE3(-d) * T;
      const double minus = cost(map, camera, config, baseline);
      g.push_back((plus - minus) / (2.0 * h));
    }
    kf->camera_from_world = T;
  }
  for (auto& [id, p] : map.points) {
    const Eigen::Vector3d X = p.position;
    for (int k = 0; k < 3; ++k) {
      p.position[k] = X[k] + h;
      const double plus = cost(map, camera, config, baseline);
      p.position[k] = X[k] - h;
      const double minus = cost(map, camera, config, baseline);
      g.push_back((plus - minus) / (2.0 * h));
      p.position[k] = X[k];
    }
  }
  return Eigen::Map<Eigen::VectorXd>(g.data(), static_cast<Eigen::Index>(g.size()));
}

}  // namespace

TEST(BundleAdjuster, MovesPerturbedPosesAndPointsTowardsTheTruth) {
  // The noisy measurements' own optimum, adjusted from the truth: what any start should end at.
  Scene reference = makeScene({});
  BundleAdjuster ba(reference.camera, converging());
  ASSERT_TRUE(ba.adjust(reference.map, allButFirst()).ran);
  const Errors noise_only = errors(reference);

  Scene s = makeScene({});
  perturb(s, 42);
  const Errors before = errors(s);
  const Eigen::Isometry3d fixed_before = s.map.keyframes[0]->camera_from_world;
  const BundleAdjustmentResult r = ba.adjust(s.map, allButFirst());
  const Errors after = errors(s);
  std::printf("[figures] BA: keyframes %.4f m / %.3f deg -> %.5f m / %.4f deg, points %.4f -> %.5f m (the "
              "measurements' optimum: %.5f m, %.5f m), cost %.0f -> %.0f in %d iterations, %.0f ms\n", before.pose,
              before.angle * 180 / M_PI, after.pose, after.angle * 180 / M_PI, before.point, after.point,
              noise_only.pose, noise_only.point, r.initial_cost, r.final_cost, r.iterations, r.ms);
  ASSERT_TRUE(r.ran);
  EXPECT_FALSE(r.aborted);
  EXPECT_EQ(r.keyframes_adjusted, kKeyFrames - 1);
  EXPECT_EQ(r.keyframes_fixed, 1);
  EXPECT_EQ(r.points_adjusted, static_cast<int>(s.map.points.size()));
  EXPECT_GT(r.measurements, 2 * r.points_adjusted);
  EXPECT_LT(r.final_cost, 0.05 * r.initial_cost);
  EXPECT_LT(after.pose, 0.2 * before.pose);
  EXPECT_LT(after.angle, 0.2 * before.angle);
  EXPECT_LT(after.point, 0.5 * before.point);
  // It ends where the measurements put it: the optimum reached from the truth.
  for (int k = 1; k < kKeyFrames; ++k) {
    EXPECT_LT((s.map.keyframes[static_cast<std::size_t>(k)]->centre() -
               reference.map.keyframes[static_cast<std::size_t>(k)]->centre()).norm(), 1e-4) << "keyframe " << k;
  }
  double point_difference = 0.0;
  for (const auto& [id, p] : s.map.points)
    point_difference += (p.position - reference.map.points.at(id).position).norm();
  EXPECT_LT(point_difference / s.map.points.size(), 1e-3);
  // The fixed keyframe has not moved by a bit.
  EXPECT_EQ(s.map.keyframes[0]->camera_from_world.matrix(), fixed_before.matrix());
  // Nothing is an outlier at 0.5 px noise.
  EXPECT_EQ(r.outliers_removed, 0);
  // The final cost is what the measurements' noise makes it: ~ (number of residuals) / 2 * 0.25.
  EXPECT_LT(r.final_cost, 0.5 * r.measurements);
}

// Keyframes outside the adjustable set are constraints: they stay where they are, as the fixed one does.
TEST(BundleAdjuster, OnlyTheAdjustableKeyFramesMove) {
  Scene s = makeScene({});
  perturb(s, 43);
  std::vector<Eigen::Matrix4d> before;
  for (const auto& kf : s.map.keyframes) before.push_back(kf->camera_from_world.matrix());
  BundleAdjuster ba(s.camera, converging());
  const BundleAdjustmentResult r = ba.adjust(s.map, {0, 2, 3});  // 0 is fixed whatever the set says
  ASSERT_TRUE(r.ran);
  EXPECT_EQ(r.keyframes_adjusted, 2);
  EXPECT_EQ(r.keyframes_fixed, 3);
  for (int k : {0, 1, 4})
    EXPECT_EQ(s.map.keyframes[static_cast<std::size_t>(k)]->camera_from_world.matrix(), before[k]);
  for (int k : {2, 3}) EXPECT_NE(s.map.keyframes[static_cast<std::size_t>(k)]->camera_from_world.matrix(), before[k]);
}

// A map that is the truth scaled by 1.3 about the first keyframe (and then perturbed) is adjusted at that scale:
// the gauge (the distance from the first keyframe to the oldest other one) holds it, nothing drags it to 1.
TEST(BundleAdjuster, HoldsTheScaleGauge) {
  Scene s = makeScene({});
  const double scale = 1.3;
  for (auto& kf : s.map.keyframes) kf->camera_from_world.translation() *= scale;
  for (auto& [id, p] : s.map.points) p.position *= scale;
  for (auto& p : s.points) p *= scale;
  for (auto& T : s.poses) T.translation() *= scale;
  perturb(s, 44);
  const double baseline = (s.map.keyframes[1]->centre() - s.map.keyframes[0]->centre()).norm();
  BundleAdjuster ba(s.camera, converging());
  const BundleAdjustmentResult r = ba.adjust(s.map, allButFirst());
  ASSERT_TRUE(r.ran);
  const double after = (s.map.keyframes[1]->centre() - s.map.keyframes[0]->centre()).norm();
  EXPECT_NEAR(after / baseline, 1.0, 1e-4);
  EXPECT_LT(errors(s).pose, 0.2 * 0.03);  // the scaled truth, to a fraction of the perturbation
  // Without keyframe 1 in the adjustable set the gauge is the fixed keyframe 1 itself.
  Scene t = makeScene({});
  perturb(t, 45);
  t.map.keyframes[1]->camera_from_world = t.poses[1];
  const BundleAdjustmentResult r2 = ba.adjust(t.map, {2, 3, 4});
  ASSERT_TRUE(r2.ran);
  EXPECT_EQ(r2.keyframes_fixed, 2);
  EXPECT_LT(errors(t).pose, 0.2 * 0.03);
}

// Gross errors on a few measurements (30-60 px) are removed after the adjustment, counted, and taken out of the
// points' observers; a point whose source measurement (its patch) is the outlier goes with it. The rest of the map
// is as good as without them.
TEST(BundleAdjuster, RemovesGrossOutliers) {
  Scene s = makeScene({});
  perturb(s, 46);
  std::mt19937 rng(47);
  std::uniform_real_distribution<double> size(30.0, 60.0), angle(0.0, 2.0 * M_PI);
  std::vector<std::pair<int, int>> corrupted;  // (keyframe, point) measured elsewhere than the source
  int corrupted_source = -1;
  std::set<int> used;  // one corrupted measurement per point
  for (int k = 1; k < kKeyFrames && corrupted.size() < 12; ++k) {
    KeyFrame& kf = *s.map.keyframes[static_cast<std::size_t>(k)];
    for (Measurement& m : kf.measurements) {
      MapPoint& p = s.map.points.at(m.point);
      if (p.observers.size() < 3 || m.level != 0 || !used.insert(m.point).second) continue;
      if (corrupted_source < 0) {
        // This keyframe becomes the point's source: its patch would be the one corrupted.
        p.source_keyframe = k;
        corrupted_source = m.point;
      } else if (corrupted.size() < 12 && m.point % 7 == 0) {
        corrupted.emplace_back(k, m.point);
      } else {
        continue;
      }
      const double a = angle(rng);
      m.pixel += size(rng) * Eigen::Vector2d(std::cos(a), std::sin(a));
      m.pixel = m.pixel.cwiseMax(Eigen::Vector2d(0, 0)).cwiseMin(Eigen::Vector2d(639, 359));
      m.normalised = s.camera.pixelToNormalised(m.pixel);
    }
  }
  ASSERT_EQ(corrupted.size(), 12u);
  ASSERT_GE(corrupted_source, 0);
  const std::size_t points_before = s.map.points.size();
  BundleAdjuster ba(s.camera, converging());
  const BundleAdjustmentResult r = ba.adjust(s.map, allButFirst());
  ASSERT_TRUE(r.ran);
  EXPECT_EQ(r.outliers_removed, 13);
  for (const auto& [k, id] : corrupted) {
    const KeyFrame& kf = *s.map.keyframes[static_cast<std::size_t>(k)];
    EXPECT_TRUE(std::none_of(kf.measurements.begin(), kf.measurements.end(),
                             [id = id](const Measurement& m) { return m.point == id; }))
        << "keyframe " << k << " still measures point " << id;
    const MapPoint* p = s.map.point(id);
    ASSERT_NE(p, nullptr) << id;
    EXPECT_EQ(std::count(p->observers.begin(), p->observers.end(), k), 0);
    EXPECT_GE(p->observers.size(), 2u);
    EXPECT_EQ(p->outlier_count, 1);
  }
  EXPECT_EQ(s.map.point(corrupted_source), nullptr);
  EXPECT_EQ(s.map.points.size(), points_before - 1);
  for (const auto& kf : s.map.keyframes)
    for (const Measurement& m : kf->measurements) EXPECT_NE(m.point, corrupted_source);
  EXPECT_LT(errors(s).pose, 0.2 * 0.03);
}

// Measurements of moving keyframes with a rolling shutter: with the keyframes' true velocities the adjustment
// lands on the truth; with zero velocities (a global-shutter model of the same measurements) it is clearly worse.
TEST(BundleAdjuster, ModelsTheRollingShutter) {
  SceneOptions o;
  o.rolling_shutter = true;
  o.noise_px = 0.3;
  Scene with_velocity = makeScene(o);
  perturb(with_velocity, 48);
  Scene without = makeScene(o);
  perturb(without, 48);
  for (auto& kf : without.map.keyframes) kf->velocity.setZero();
  BundleAdjuster ba(with_velocity.camera, converging(kReadout));
  const BundleAdjustmentResult a = ba.adjust(with_velocity.map, allButFirst());
  const BundleAdjustmentResult b = ba.adjust(without.map, allButFirst());
  ASSERT_TRUE(a.ran);
  ASSERT_TRUE(b.ran);
  const Errors ea = errors(with_velocity), eb = errors(without);
  std::printf("[figures] BA rolling shutter: true velocities %.5f m, %.5f m (points); zero velocities %.5f m, "
              "%.5f m; outliers %d vs %d\n", ea.pose, ea.point, eb.pose, eb.point, a.outliers_removed,
              b.outliers_removed);
  EXPECT_LT(ea.pose, 0.2 * 0.03);
  EXPECT_LT(ea.pose, 0.5 * eb.pose);
  EXPECT_LT(ea.point, 0.5 * eb.point);
  EXPECT_LT(a.final_cost, 0.5 * b.final_cost);
  EXPECT_EQ(a.outliers_removed, 0);
}

// An abort flag already set stops the solve after its first iteration (the callback runs after iteration 0). An
// aborted adjustment has not ended, so it removes nothing: its errors are still the unadjusted ones. The map is
// left as it was, and a later adjustment does the job.
TEST(BundleAdjuster, AbortFlagStopsAfterTheFirstIteration) {
  Scene s = makeScene({});
  perturb(s, 49);
  const Errors before = errors(s);
  std::size_t measurements = 0;
  for (const auto& kf : s.map.keyframes) measurements += kf->measurements.size();
  const std::size_t points = s.map.points.size();
  std::atomic<bool> abort{true};
  BundleAdjuster ba(s.camera, converging());
  const BundleAdjustmentResult r = ba.adjust(s.map, allButFirst(), &abort);
  ASSERT_TRUE(r.ran);
  EXPECT_TRUE(r.aborted);
  EXPECT_FALSE(r.converged);
  EXPECT_LE(r.iterations, 1);
  EXPECT_LE(r.final_cost, r.initial_cost);
  EXPECT_EQ(r.outliers_removed, 0);
  std::size_t measurements_after = 0;
  for (const auto& kf : s.map.keyframes) measurements_after += kf->measurements.size();
  EXPECT_EQ(measurements_after, measurements);
  EXPECT_EQ(s.map.points.size(), points);
  const Errors after = errors(s);
  EXPECT_LE(after.pose, before.pose + 1e-12);
  for (const auto& kf : s.map.keyframes) EXPECT_TRUE(kf->camera_from_world.matrix().allFinite());
  // The same adjuster runs to the end once the flag is clear, as if the aborted one had not run.
  abort = false;
  const BundleAdjustmentResult again = ba.adjust(s.map, allButFirst(), &abort);
  EXPECT_FALSE(again.aborted);
  EXPECT_GT(again.iterations, 1);
  EXPECT_NEAR(again.initial_cost, r.initial_cost, 1e-6 * r.initial_cost);
  EXPECT_LT(errors(s).pose, 0.5 * before.pose);
}

// The cost functions' Jacobians are in the module's anonymous namespace, so they are checked through adjust():
// Ceres stops where the gradient it computes from them vanishes, and that must be where the gradient of the cost,
// computed here independently by central differences, vanishes too. Measured on this scene: 4e5 -> ~3 with the
// module's Jacobians; 20-50 (and a failure here) with the rotation block scaled by 0.9, the point block by 1.02 or
// the rolling-shutter factor left out.
TEST(BundleAdjuster, EndsAtAStationaryPointOfTheCost) {
  for (const bool rolling : {false, true}) {
    SceneOptions o;
    o.rolling_shutter = rolling;
    Scene s = makeScene(o);
    perturb(s, 50);
    const double baseline = (s.map.keyframes[1]->centre() - s.map.keyframes[0]->centre()).norm();
    const BundleAdjusterConfig config = converging(rolling ? kReadout : 0.0);
    const Eigen::VectorXd g0 = numericGradient(s.map, s.camera, config, baseline);
    BundleAdjuster ba(s.camera, config);
    BundleAdjustmentResult r;
    // Ceres stops on a relative cost change of 1e-6; a few more runs from where it stopped polish the optimum.
    for (int run = 0; run < 3; ++run) {
      r = ba.adjust(s.map, allButFirst());
      ASSERT_TRUE(r.ran);
      ASSERT_EQ(r.outliers_removed, 0);
    }
    // Our cost is Ceres's, evaluated independently.
    EXPECT_NEAR(cost(s.map, s.camera, config, baseline), r.final_cost, 1e-6 * r.final_cost + 1e-9);
    const Eigen::VectorXd g1 = numericGradient(s.map, s.camera, config, baseline);
    std::printf("[figures] BA %s shutter: cost gradient norm %.3g -> %.3g\n", rolling ? "rolling" : "global", g0.norm(),
                g1.norm());
    EXPECT_LT(g1.norm(), 2e-5 * g0.norm()) << (rolling ? "rolling shutter" : "global shutter");
  }
}
