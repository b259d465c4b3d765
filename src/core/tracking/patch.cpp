#include "ardrone_nav/core/tracking/patch.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

// Template offsets: pixel k of a row sits at k - 4 from the centre (k = 0..7), the same offsets an image patch
// around an integer corner uses, so that a found corner is the point's position.
constexpr int kHalf = kPatchSize / 2;

inline float bilinear(const cv::Mat& image, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const std::uint8_t* a = image.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* b = a + image.step[0];
  return (1.0f - fy) * ((1.0f - fx) * a[0] + fx * a[1]) + fy * ((1.0f - fx) * b[0] + fx * b[1]);
}

}  // namespace

bool patchWarp(const Camera& camera, const Eigen::Isometry3d& source_from_world,
               const Eigen::Isometry3d& current_from_world, const Eigen::Vector3d& point,
               const Eigen::Vector3d& normal, Eigen::Matrix2d& warp) {
  const Eigen::Vector3d ps = source_from_world * point;
  const Eigen::Vector3d pc = current_from_world * point;
  if (ps.z() <= 1e-6 || pc.z() <= 1e-6) return false;
  const Eigen::Vector3d ns = source_from_world.linear() * normal;
  const Eigen::Vector3d r(ps.x() / ps.z(), ps.y() / ps.z(), 1.0);
  const double nr = ns.dot(r);
  // A plane seen almost edge-on from the source camera gives no usable warp.
  if (std::abs(nr) < 0.1 * r.norm()) return false;
  const double d = ns.dot(ps);
  const double s = d / nr;
  // dY/dr on the plane, then through the relative rotation, then projected.
  const Eigen::Matrix3d dY_dr = s * (Eigen::Matrix3d::Identity() - r * ns.transpose() / nr);
  const Eigen::Matrix3d R_cs = current_from_world.linear() * source_from_world.linear().transpose();
  Eigen::Matrix<double, 2, 3> dproj;
  dproj << 1.0 / pc.z(), 0.0, -pc.x() / (pc.z() * pc.z()), 0.0, 1.0 / pc.z(), -pc.y() / (pc.z() * pc.z());
  const Eigen::Vector2d xn_c(pc.x() / pc.z(), pc.y() / pc.z());
  const Eigen::Vector2d xn_s = r.head<2>();
  const Eigen::Matrix<double, 3, 2> dr_dxn = Eigen::Matrix<double, 3, 2>::Identity();
  const Eigen::Matrix2d dxn_dpix_s = camera.pixelJacobian(xn_s).inverse();
  warp = camera.pixelJacobian(xn_c) * dproj * R_cs * dY_dr * dr_dxn * dxn_dpix_s;
  return warp.allFinite();
}

int searchLevel(double det, int source_level) {
  // Level L divides each side by 2^L: the determinant by 4^L.
  if (!(det > 0.0)) return source_level;
  const int shift = static_cast<int>(std::lround(std::log(det) / std::log(4.0)));
  return std::clamp(source_level + shift, 0, kPyramidLevels - 1);
}

void makeWarpedPatch(const Frame& source, int source_level, const Eigen::Vector2d& source_pixel,
                     const Eigen::Matrix2d& warp, int level, WarpedPatch& patch) {
  patch.valid = false;
  patch.level = level;
  patch.warp = warp;
  // Current-level offsets -> source-level offsets.
  const Eigen::Matrix2d A = warp * std::ldexp(1.0, source_level - level);
  const double det = A.determinant();
  if (!(std::abs(det) > 1e-6)) return;
  const Eigen::Matrix2d A_inv = A.inverse();
  const cv::Mat& image = source.level(source_level).image;
  const Eigen::Vector2d c(zeroToLevel(source_pixel.x(), source_level), zeroToLevel(source_pixel.y(), source_level));
  // The sampled 10x10 area (offsets -5..4) must lie inside the source image for bilinear interpolation.
  const int n = kPatchSize + 2;
  for (int corner = 0; corner < 4; ++corner) {
    const Eigen::Vector2d o((corner & 1) ? kHalf : -kHalf - 1, (corner & 2) ? kHalf : -kHalf - 1);
    const Eigen::Vector2d s = c + A_inv * o;
    if (s.x() < 0.0 || s.y() < 0.0 || s.x() >= image.cols - 1.001 || s.y() >= image.rows - 1.001) return;
  }
  float sample[n * n];
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      const Eigen::Vector2d s = c + A_inv * Eigen::Vector2d(u - kHalf - 1, v - kHalf - 1);
      sample[v * n + u] = bilinear(image, s.x(), s.y());
    }
  }
  double sum = 0.0;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int v = 0; v < kPatchSize; ++v) {
    for (int u = 0; u < kPatchSize; ++u) {
      const int k = v * kPatchSize + u;
      const int s = (v + 1) * n + (u + 1);
      patch.value[k] = sample[s];
      patch.gx[k] = 0.5f * (sample[s + 1] - sample[s - 1]);
      patch.gy[k] = 0.5f * (sample[s + n] - sample[s - n]);
      sum += sample[s];
      const Eigen::Vector3d J(patch.gx[k], patch.gy[k], 1.0);
      H += J * J.transpose();
    }
  }
  const double mean = sum / kPatchPixels;
  patch.zero_mean_sum = 0;
  patch.zero_mean_sq = 0;
  for (int k = 0; k < kPatchPixels; ++k) {
    const int z = static_cast<int>(std::lround(patch.value[k] - mean));
    patch.zero_mean[k] = static_cast<std::int16_t>(z);
    patch.zero_mean_sum += z;
    patch.zero_mean_sq += z * z;
  }
  // No texture: the gradient part of the Hessian is singular (flat or a straight edge).
  const Eigen::Matrix2d G = H.topLeftCorner<2, 2>();
  const double lambda_min = 0.5 * (G.trace() - std::sqrt(std::pow(G(0, 0) - G(1, 1), 2) + 4.0 * G(0, 1) * G(0, 1)));
  if (lambda_min < 4.0 * kPatchPixels) return;  // an eigenvalue of < 2 grey levels per px of gradient
  patch.hessian_inverse = H.inverse();
  patch.valid = patch.hessian_inverse.allFinite();
}

int zeroMeanSsd(const WarpedPatch& patch, const cv::Mat& image, int x, int y) {
  std::int32_t s1 = 0, s2 = 0, sc = 0;
  for (int v = 0; v < kPatchSize; ++v) {
    const std::uint8_t* row = image.ptr<std::uint8_t>(y + v - kHalf) + (x - kHalf);
    const std::int16_t* z = patch.zero_mean.data() + v * kPatchSize;
    for (int u = 0; u < kPatchSize; ++u) {
      const std::int32_t i = row[u];
      s1 += i;
      s2 += i * i;
      sc += i * z[u];
    }
  }
  // Zero-mean SSD of d = I - z: sum d^2 - (sum d)^2 / N.
  const std::int32_t d1 = s1 - patch.zero_mean_sum;
  return s2 - 2 * sc + patch.zero_mean_sq - (d1 * d1) / kPatchPixels;
}

bool searchCorners(const WarpedPatch& patch, const PyramidLevel& level, const Eigen::Vector2d& predicted,
                   double radius, int max_ssd, Eigen::Vector2d& found, int& ssd) {
  const cv::Mat& image = level.image;
  const int y0 = static_cast<int>(std::floor(predicted.y() - radius));
  const int y1 = static_cast<int>(std::ceil(predicted.y() + radius));
  int begin, end;
  level.rowsRange(std::max(y0, kHalf), std::min(y1, image.rows - kHalf - 1), begin, end);
  const double r2 = radius * radius;
  int best = max_ssd;
  int best_i = -1;
  for (int i = begin; i < end; ++i) {
    const Corner& c = level.corners[static_cast<std::size_t>(i)];
    const double dx = c.x - predicted.x();
    if (dx * dx > r2) continue;
    const double dy = c.y - predicted.y();
    if (dx * dx + dy * dy > r2) continue;
    if (c.x < kHalf || c.x > image.cols - kHalf - 1) continue;
    const int s = zeroMeanSsd(patch, image, c.x, c.y);
    if (s < best) {
      best = s;
      best_i = i;
    }
  }
  if (best_i < 0) return false;
  const Corner& c = level.corners[static_cast<std::size_t>(best_i)];
  found = Eigen::Vector2d(c.x, c.y);
  ssd = best;
  return true;
}

bool refineSubPixel(const WarpedPatch& patch, const cv::Mat& image, Eigen::Vector2d& position, int iterations,
                    double& mse) {
  // Written as eight independent lanes per row so that the compiler vectorises it without reassociating sums.
  float offset = 0.0f;
  const Eigen::Vector2d start = position;
  Eigen::Vector2d p = position;
  mse = std::numeric_limits<double>::infinity();
  const std::size_t step = image.step[0];
  for (int it = 0; it < iterations; ++it) {
    if (p.x() < kHalf || p.y() < kHalf || p.x() >= image.cols - kHalf - 1.001 ||
        p.y() >= image.rows - kHalf - 1.001) {
      return false;
    }
    const int x0 = static_cast<int>(p.x()), y0 = static_cast<int>(p.y());
    const float fx = static_cast<float>(p.x() - x0), fy = static_cast<float>(p.y() - y0);
    const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
    float a0[kPatchSize] = {}, a1[kPatchSize] = {}, a2[kPatchSize] = {}, a3[kPatchSize] = {};
    for (int v = 0; v < kPatchSize; ++v) {
      const std::uint8_t* a = image.ptr<std::uint8_t>(y0 + v - kHalf) + (x0 - kHalf);
      const std::uint8_t* b = a + step;
      const float* t = patch.value.data() + v * kPatchSize;
      const float* gx = patch.gx.data() + v * kPatchSize;
      const float* gy = patch.gy.data() + v * kPatchSize;
      for (int u = 0; u < kPatchSize; ++u) {
        const float i = w00 * float(a[u]) + w01 * float(a[u + 1]) + w10 * float(b[u]) + w11 * float(b[u + 1]);
        const float e = i - t[u] - offset;
        a0[u] += gx[u] * e;
        a1[u] += gy[u] * e;
        a2[u] += e;
        a3[u] += e * e;
      }
    }
    double b0 = 0, b1 = 0, b2 = 0, sse = 0;
    for (int u = 0; u < kPatchSize; ++u) {
      b0 += a0[u];
      b1 += a1[u];
      b2 += a2[u];
      sse += a3[u];
    }
    mse = sse / kPatchPixels;
    const Eigen::Vector3d delta = patch.hessian_inverse * Eigen::Vector3d(b0, b1, b2);
    if (!delta.allFinite() || delta.head<2>().squaredNorm() > 100.0) return false;
    p -= delta.head<2>();
    offset += static_cast<float>(delta.z());
    if (delta.head<2>().squaredNorm() < 0.03 * 0.03) {
      // The error after this last step (the Gauss-Newton model's: sse - b.delta), so that a brightness offset
      // found only now is not counted as mismatch.
      mse = std::max(0.0, sse - Eigen::Vector3d(b0, b1, b2).dot(delta)) / kPatchPixels;
      // A refinement that wandered more than 2 px from where it started locked on something else.
      position = p;
      return (p - start).squaredNorm() < 4.0;
    }
  }
  return false;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
