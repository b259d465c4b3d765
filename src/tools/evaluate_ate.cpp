// evaluate_ate: the absolute trajectory error of an estimated trajectory against ground truth, both TUM files
// (docs/evaluation.md): association by timestamp, Umeyama alignment, statistics of the translation residuals.
//
//   evaluate_ate --ground-truth GT.txt --estimate EST.txt [--align sim3|se3|none] [--max-diff S] [--interpolate]
//
// --align sim3 (default; a monocular estimate of arbitrary scale, evo_ape -as), se3 (evo_ape -a) or none.
// --max-diff: nearest-timestamp association within S seconds (default 0.02, TUM's associate.py; evo's is 0.01).
// --interpolate: the ground truth interpolated at each estimate time instead (gaps over 0.1 s are not bridged).
// Prints one line of `name value` pairs: pairs, scale, rmse, mean, median, max (metres), then the alignment
// (ground truth <- estimate: translation and quaternion x y z w).
// Exit status: 0 computed, 1 a file is unreadable or the error cannot be computed (no pairs, degenerate), 2 bad
// arguments.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "ardrone_nav/core/evaluation/alignment.h"
#include "ardrone_nav/core/evaluation/tum.h"

namespace evaluation = ardrone_nav::core::evaluation;

namespace {

void usage() {
  std::cerr << "usage: evaluate_ate --ground-truth GT.txt --estimate EST.txt [--align sim3|se3|none]\n"
               "                    [--max-diff SECONDS] [--interpolate]\n";
}

[[noreturn]] void badArgument(const std::string& what) {
  std::cerr << "evaluate_ate: " << what << "\n";
  usage();
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string gt_path, est_path, align = "sim3";
  evaluation::AteOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    }
    if (a == "--interpolate") {
      options.association.interpolate_ground_truth = true;
      continue;
    }
    if (a != "--ground-truth" && a != "--estimate" && a != "--align" && a != "--max-diff") {
      badArgument("unknown argument " + a);
    }
    if (i + 1 >= argc) badArgument(a + " needs a value");
    const std::string v = argv[++i];
    if (a == "--ground-truth") {
      gt_path = v;
    } else if (a == "--estimate") {
      est_path = v;
    } else if (a == "--align") {
      align = v;
    } else {
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(d >= 0.0) || !std::isfinite(d)) {
        badArgument("--max-diff must be a number of seconds >= 0, got '" + v + "'");
      }
      options.association.max_time_difference = d;
    }
  }
  if (align == "sim3") {
    options.alignment = evaluation::AlignmentKind::kSim3;
  } else if (align == "se3") {
    options.alignment = evaluation::AlignmentKind::kSE3;
  } else if (align == "none") {
    options.alignment = evaluation::AlignmentKind::kNone;
  } else {
    badArgument("--align must be sim3, se3 or none, got '" + align + "'");
  }
  if (gt_path.empty() || est_path.empty()) badArgument("--ground-truth and --estimate are required");
  const auto gt = evaluation::readTum(gt_path);
  if (!gt) {
    std::cerr << "evaluate_ate: " << gt.error().message << "\n";
    return 1;
  }
  const auto est = evaluation::readTum(est_path);
  if (!est) {
    std::cerr << "evaluate_ate: " << est.error().message << "\n";
    return 1;
  }
  const auto ate = evaluation::absoluteTrajectoryError(est.value(), gt.value(), options);
  if (!ate) {
    std::cerr << "evaluate_ate: " << ate.error().message << "\n";
    return 1;
  }
  const evaluation::AteResult& r = ate.value();
  const Eigen::Quaterniond q(r.alignment.rotation());
  const Eigen::Vector3d t = r.alignment.translation();
  std::printf("pairs %zu scale %.9g rmse %.9g mean %.9g median %.9g max %.9g "
              "translation %.9g %.9g %.9g rotation %.9g %.9g %.9g %.9g\n",
              r.pairs, r.scale, r.rmse, r.mean, r.median, r.max, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
  return 0;
}
