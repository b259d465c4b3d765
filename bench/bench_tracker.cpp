// The visual tracker's figures (issue 10) on the 32 s benchmark flight in the default room (climb, then
// figure-eights with yaw: test/data/trajectories/figure8_32s.tum), rendered once in memory by the simulator's front
// camera (640x360, its plumb_bob distortion kept: the tracker undistorts features, not images):
//   BM_TrackerFrame/flat_out         per-frame tracking time, frames fed as fast as they are tracked, the mapping
//                                    thread running beside (budget: median <= 2.5 ms; PTAM 2.36 ms)
//   BM_TrackerFrame/paced            the same, frames fed at their 30 Hz timestamps (PTAM 3.20 ms)
//   BM_TrackerFrameRealCamera        paced, on the flight rendered as the real camera delivers it (rolling shutter,
//                                    motion blur, H.264 at 1000 kbit/s)
//   BM_MapperKeyframeInsertion       the mapping thread's time to take a keyframe in: its measurements, new points
//                                    by epipolar search, descriptors (budget: median <= 3 ms; PTAM 2.4-3.0 ms)
//   BM_MapperLocalBundleAdjustment   local bundle adjustment after a keyframe, at the flight's map size (PTAM's:
//                                    ~1500 points, ~19 keyframes) (budget: median <= 30 ms; PTAM 24-28 ms)
//   BM_MapperLocalBundleAdjustment50 local bundle adjustment with 50 keyframes in the map (budget: <= 100 ms)
// An iteration is one pass over the flight; its time is the median over the pass's frames (or keyframes) and the
// counters give p95, p99, max, the points searched, found and kept as inliers per frame (medians), the map size
// and keyframes.
// The tracking thread is pinned to one core (the mapping thread runs on the other).
// Run: bench_tracker --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/sequences/sequence_renderer.h"
#include "ardrone_nav/core/sequences/tracker_run.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/tracking/bundle_adjuster.h"
#include "ardrone_nav/core/tracking/tracker.h"

namespace evaluation = ardrone_nav::core::evaluation;
namespace sequences = ardrone_nav::core::sequences;
namespace sim = ardrone_nav::core::sim;
namespace tracking = ardrone_nav::core::tracking;

namespace {

const std::string kSource = ARDRONE_NAV_BENCH_SOURCE_DIR;

struct Flight {
  std::vector<cv::Mat> frames;
  std::vector<double> times;
  evaluation::Trajectory ground_truth;
  double readout = 0.0;
};

// The flight rendered once per kind (clean or as the real camera).
const Flight& flight(bool real_camera) {
  static std::unique_ptr<Flight> cache[2];
  std::unique_ptr<Flight>& f = cache[real_camera ? 1 : 0];
  if (f) return *f;
  f = std::make_unique<Flight>();
  sim::WorldLoadOptions o;
  std::string textures = sim::defaultTextureDir();
  if (textures.empty()) textures = kSource + "/.ws/textures";
  o.variables["textures"] = textures;
  auto world = sim::World::load(kSource + "/worlds/room.yaml", o);
  auto body = evaluation::readTum(kSource + "/test/data/trajectories/figure8_32s.tum");
  if (!world || !body) {
    std::fprintf(stderr, "bench_tracker: %s\n", !world ? world.error().message.c_str() : body.error().message.c_str());
    std::exit(1);
  }
  auto renderer = sequences::SequenceRenderer::create(
      world.value(), body.value(),
      real_camera ? sequences::SequenceRenderOptions{} : sequences::SequenceRenderOptions::clean());
  if (!renderer) std::exit(1);
  for (std::size_t k = 0; k < renderer.value()->frames(); ++k) {
    cv::Mat grey;
    if (!renderer.value()->render(k, grey)) std::exit(1);
    f->frames.push_back(grey);
    f->times.push_back(renderer.value()->time(k));
    f->ground_truth.push_back({f->times.back(), renderer.value()->cameraPose(k)});
  }
  f->readout = renderer.value()->readoutTime();
  return *f;
}

void pinToCore(int core) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core, &set);
  pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
}

void unpin() {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (int c = 0; c < CPU_SETSIZE && c < static_cast<int>(std::thread::hardware_concurrency()); ++c) CPU_SET(c, &set);
  pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
}

void report(benchmark::State& state, std::vector<double> ms, const char* prefix = "") {
  if (ms.empty()) {
    state.SkipWithError("nothing measured");
    return;
  }
  state.SetIterationTime(sequences::quantile(ms, 0.5) / 1e3);
  state.counters[std::string(prefix) + "p95_ms"] = sequences::quantile(ms, 0.95);
  state.counters[std::string(prefix) + "p99_ms"] = sequences::quantile(ms, 0.99);
  state.counters[std::string(prefix) + "max_ms"] = *std::max_element(ms.begin(), ms.end());
}

// One pass of the tracker over the flight; returns the run (per-frame results, mapping statistics).
// The tracking thread is pinned to core 0 only once the tracker has started its mapping thread: a thread inherits
// its creator's affinity, and the mapper must stay free to run on the other core as it does in flight.
sequences::TrackerRunResult pass(const Flight& f, bool realtime) {
  tracking::TrackerConfig config;
  config.readout_time = f.readout;
  unpin();
  tracking::Tracker tracker(tracking::Camera(tracking::CameraParameters::ardroneFront()), config);
  pinToCore(0);
  sequences::TrackerRunOptions options;
  options.realtime = realtime;
  options.wait_for_initial_map = !realtime;  // flat out as PTAM was measured: its first map built before going on
  auto run = sequences::runTracker(
      tracker, f.times,
      [&](std::size_t k, cv::Mat& grey) -> ardrone_nav::core::Result<bool, evaluation::EvaluationError> {
        grey = f.frames[k];
        return true;
      },
      f.ground_truth, options);
  return run ? run.value() : sequences::TrackerRunResult{};
}

// The paced passes over the clean flight, shared by BM_TrackerFrame/paced:1 and the two mapper benchmarks (a pass
// is 32 s of wall time): the n-th repetition of each reads the n-th pass.
const sequences::TrackerRunResult& pacedCleanPass(std::size_t n) {
  static std::vector<sequences::TrackerRunResult> passes;
  while (passes.size() <= n) passes.push_back(pass(flight(false), true));
  return passes[n];
}

void trackerFrames(benchmark::State& state, bool real_camera, bool realtime) {
  const Flight& f = flight(real_camera);
  static std::size_t paced_clean_repetition = 0;
  for (auto _ : state) {
    const sequences::TrackerRunResult run =
        !real_camera && realtime ? pacedCleanPass(paced_clean_repetition++) : pass(f, realtime);
    std::vector<double> ms, searched, found, inliers;
    for (const auto& r : run.frames) {
      if (!r.result.pose_valid) continue;
      ms.push_back(r.result.timings.total);
      searched.push_back(r.result.searched);
      found.push_back(r.result.found);
      inliers.push_back(r.result.inliers);
    }
    report(state, ms);
    state.counters["searched"] = sequences::quantile(searched, 0.5);
    state.counters["found"] = sequences::quantile(found, 0.5);
    state.counters["inliers"] = sequences::quantile(inliers, 0.5);
    state.counters["map_points"] = static_cast<double>(run.map_points);
    state.counters["keyframes"] = static_cast<double>(run.keyframes);
    state.counters["tracked"] = static_cast<double>(ms.size()) / static_cast<double>(run.frames.size());
    const auto ate = sequences::runAte(run, f.ground_truth);
    if (ate) state.counters["ate_mm"] = ate.value().rmse * 1e3;
  }
}

void BM_TrackerFrame(benchmark::State& state) { trackerFrames(state, false, state.range(0) == 1); }
BENCHMARK(BM_TrackerFrame)
    ->ArgName("paced")
    ->Arg(0)
    ->Arg(1)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

void BM_TrackerFrameRealCamera(benchmark::State& state) { trackerFrames(state, true, true); }
BENCHMARK(BM_TrackerFrameRealCamera)->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_MapperKeyframeInsertion(benchmark::State& state) {
  static std::size_t repetition = 0;
  for (auto _ : state) {
    const sequences::TrackerRunResult& run = pacedCleanPass(repetition++);
    report(state, run.mapping.insertion_ms);
    state.counters["descriptors_ms"] = sequences::quantile(run.mapping.descriptor_ms, 0.5);
    state.counters["keyframes"] = static_cast<double>(run.mapping.insertion_ms.size());
  }
}
BENCHMARK(BM_MapperKeyframeInsertion)->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_MapperLocalBundleAdjustment(benchmark::State& state) {
  static std::size_t repetition = 0;
  for (auto _ : state) {
    const sequences::TrackerRunResult& run = pacedCleanPass(repetition++);
    report(state, run.mapping.local_ba_ms);
    state.counters["map_points"] = sequences::quantile(
        std::vector<double>(run.mapping.local_ba_points.begin(), run.mapping.local_ba_points.end()), 0.5);
    state.counters["map_keyframes"] = sequences::quantile(
        std::vector<double>(run.mapping.local_ba_keyframes.begin(), run.mapping.local_ba_keyframes.end()), 0.5);
  }
}
BENCHMARK(BM_MapperLocalBundleAdjustment)->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);

// A map of 50 keyframes on a 10 m loop around a room-sized cloud of 6000 points, each keyframe measuring what it
// sees (about 1000 points, 0.3 px noise); local adjustment of the newest keyframe and its 4 nearest, as the mapper
// runs it, on a copy of the map each time.
void BM_MapperLocalBundleAdjustment50(benchmark::State& state) {
  pinToCore(0);
  const tracking::Camera camera(tracking::CameraParameters::ardroneFront());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Eigen::Vector3d> cloud;
  for (int i = 0; i < 6000; ++i) {
    const double a = u(rng) * M_PI;
    cloud.emplace_back(5.0 * std::cos(a) + 0.3 * u(rng), 4.0 * std::sin(a) + 0.3 * u(rng), 1.2 * u(rng));
  }
  tracking::Map map;
  for (int k = 0; k < 50; ++k) {
    const double a = 2.0 * M_PI * k / 50.0;
    const Eigen::Vector3d c(1.5 * std::cos(a), 1.2 * std::sin(a), 0.0);
    // Looking outwards at the walls: optical axis along the radius, image rows level.
    const Eigen::Vector3d z = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    const Eigen::Vector3d x = Eigen::Vector3d(std::sin(a), -std::cos(a), 0.0), y = z.cross(x);
    Eigen::Matrix3d R;
    R.col(0) = x;
    R.col(1) = y;
    R.col(2) = z;
    auto kf = std::make_unique<tracking::KeyFrame>();
    kf->id = map.next_keyframe_id++;
    kf->fixed = k == 0;
    kf->camera_from_world = Eigen::Isometry3d::Identity();
    kf->camera_from_world.linear() = R.transpose();
    kf->camera_from_world.translation() = -R.transpose() * c;
    map.keyframes.push_back(std::move(kf));
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    tracking::MapPoint p;
    p.id = map.next_point_id++;
    p.position = cloud[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * 0.01;
    map.points.emplace(p.id, p);
    for (auto& kf : map.keyframes) {
      const Eigen::Vector3d Xc = kf->camera_from_world * cloud[i];
      if (Xc.z() < 0.5 || (Xc.head<2>() / Xc.z()).norm() > 0.6) continue;
      Eigen::Vector2d px = camera.project(Xc);
      if (!camera.inImage(px, 8.0)) continue;
      px += Eigen::Vector2d(noise(rng), noise(rng));
      map.addMeasurement(*kf, tracking::Measurement{p.id, px, camera.pixelToNormalised(px), 0});
      if (map.points[p.id].source_keyframe < 0) map.points[p.id].source_keyframe = kf->id;
    }
  }
  // The newest keyframe and its 4 nearest (the mapper's local window).
  std::set<int> window;
  for (int k = 45; k < 50; ++k) window.insert(k);
  tracking::BundleAdjuster ba(camera);
  std::vector<double> ms;
  std::size_t points = 0;
  for (auto _ : state) {
    for (int r = 0; r < 9; ++r) {
      tracking::Map copy;
      for (const auto& kf : map.keyframes) copy.keyframes.push_back(std::make_unique<tracking::KeyFrame>(*kf));
      copy.points = map.points;
      const auto t0 = std::chrono::steady_clock::now();
      const auto result = ba.adjust(copy, window);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      points = static_cast<std::size_t>(result.points_adjusted);
    }
    report(state, ms);
    state.counters["map_keyframes"] = 50;
    state.counters["points_adjusted"] = static_cast<double>(points);
  }
}
BENCHMARK(BM_MapperLocalBundleAdjustment50)->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
