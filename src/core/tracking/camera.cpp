#include "ardrone_nav/core/tracking/camera.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/LU>

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

// Radial factor and its derivative with respect to r^2.
inline void radial(const CameraParameters& p, double r2, double& factor, double& dfactor_dr2) {
  factor = 1.0 + r2 * (p.k1 + r2 * (p.k2 + r2 * p.k3));
  dfactor_dr2 = p.k1 + r2 * (2.0 * p.k2 + 3.0 * r2 * p.k3);
}

// d(r * factor(r^2)) / dr: where it reaches zero the distortion folds over.
inline double radialSlope(const CameraParameters& p, double r) {
  double f, df;
  radial(p, r * r, f, df);
  return f + 2.0 * r * r * df;
}

}  // namespace

CameraParameters CameraParameters::ardroneFront() {
  CameraParameters p;
  p.k1 = -0.52;
  p.k2 = 0.27;
  return p;
}

std::string Camera::validate(const CameraParameters& p) {
  std::ostringstream why;
  if (p.width < 16 || p.height < 16 || p.width > 8192 || p.height > 8192) {
    why << "image size " << p.width << "x" << p.height << " outside 16..8192";
  } else if (!(p.fx > 1.0 && p.fy > 1.0 && std::isfinite(p.fx) && std::isfinite(p.fy))) {
    why << "focal lengths fx " << p.fx << ", fy " << p.fy << " must be finite and > 1 px";
  } else if (!(std::isfinite(p.cx) && std::isfinite(p.cy) && p.cx > -p.width && p.cx < 2.0 * p.width &&
               p.cy > -p.height && p.cy < 2.0 * p.height)) {
    why << "principal point (" << p.cx << ", " << p.cy << ") far outside the image";
  } else if (!(std::isfinite(p.k1) && std::isfinite(p.k2) && std::isfinite(p.k3) && std::isfinite(p.p1) &&
               std::isfinite(p.p2))) {
    why << "distortion coefficients must be finite";
  } else {
    // The image corners' distorted radius must be reached before the radial mapping folds over.
    double corner = 0.0;
    for (double u : {0.0, p.width - 1.0})
      for (double v : {0.0, p.height - 1.0})
        corner = std::max(corner, std::hypot((u - p.cx) / p.fx, (v - p.cy) / p.fy));
    double r = 0.0, reached = 0.0;
    const double step = 1e-3;
    while (reached < corner * 1.02 && r < 50.0) {
      if (radialSlope(p, r) <= 0.0) {
        why << "the distortion (k1 " << p.k1 << ", k2 " << p.k2 << ", k3 " << p.k3 << ") folds over at radius "
            << reached << " before reaching the image corners (" << corner << ")";
        break;
      }
      r += step;
      double f, df;
      radial(p, r * r, f, df);
      reached = r * f;
    }
  }
  return why.str();
}

Camera::Camera(const CameraParameters& parameters) : p_(parameters) {
  const std::string why = validate(p_);
  if (!why.empty()) throw std::invalid_argument("camera: " + why);
  has_distortion_ = p_.k1 != 0.0 || p_.k2 != 0.0 || p_.k3 != 0.0 || p_.p1 != 0.0 || p_.p2 != 0.0;
  // The largest undistorted radius to accept: the corners' plus a margin, but short of any fold.
  double corner = 0.0;
  for (double u : {0.0, p_.width - 1.0})
    for (double v : {0.0, p_.height - 1.0}) corner = std::max(corner, pixelToNormalised({u, v}).norm());
  double fold = 50.0;
  for (double r = 0.0; r < 50.0; r += 1e-3) {
    if (radialSlope(p_, r) <= 0.05) {
      fold = r;
      break;
    }
  }
  max_radius_ = std::min(1.25 * corner, 0.98 * fold);
}

Eigen::Vector2d Camera::distort(const Eigen::Vector2d& xn) const {
  if (!has_distortion_) return xn;
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  double f, df;
  radial(p_, r2, f, df);
  return {x * f + 2.0 * p_.p1 * x * y + p_.p2 * (r2 + 2.0 * x * x),
          y * f + p_.p1 * (r2 + 2.0 * y * y) + 2.0 * p_.p2 * x * y};
}

Eigen::Matrix2d Camera::distortJacobian(const Eigen::Vector2d& xn) const {
  if (!has_distortion_) return Eigen::Matrix2d::Identity();
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  double f, df;
  radial(p_, r2, f, df);
  Eigen::Matrix2d J;
  J(0, 0) = f + 2.0 * x * x * df + 2.0 * p_.p1 * y + 6.0 * p_.p2 * x;
  J(0, 1) = 2.0 * x * y * df + 2.0 * p_.p1 * x + 2.0 * p_.p2 * y;
  J(1, 0) = 2.0 * x * y * df + 2.0 * p_.p1 * x + 2.0 * p_.p2 * y;
  J(1, 1) = f + 2.0 * y * y * df + 6.0 * p_.p1 * y + 2.0 * p_.p2 * x;
  return J;
}

Eigen::Vector2d Camera::normalisedToPixel(const Eigen::Vector2d& xn) const {
  const Eigen::Vector2d xd = distort(xn);
  return {p_.fx * xd.x() + p_.cx, p_.fy * xd.y() + p_.cy};
}

Eigen::Matrix2d Camera::pixelJacobian(const Eigen::Vector2d& xn) const {
  Eigen::Matrix2d J = distortJacobian(xn);
  J.row(0) *= p_.fx;
  J.row(1) *= p_.fy;
  return J;
}

Eigen::Vector2d Camera::pixelToNormalised(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d xd((pixel.x() - p_.cx) / p_.fx, (pixel.y() - p_.cy) / p_.fy);
  if (!has_distortion_) return xd;
  Eigen::Vector2d xn = xd;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector2d e = distort(xn) - xd;
    const Eigen::Vector2d step = distortJacobian(xn).lu().solve(e);
    xn -= step;
    if (step.squaredNorm() < 1e-24) break;
  }
  return xn;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
