#include "ardrone_nav/core/sim/camera_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define ARDRONE_NAV_AVX2_DISPATCH 1  // an AVX2 variant of the blur's sampling, chosen at run time
#endif

namespace ardrone_nav {
namespace core {
namespace sim {

namespace {

constexpr int kTile = 16;            // tile edge, px: big enough to amortise culling, small enough to cull well
constexpr int kRing = kTile + 2;     // a tile with its one-pixel ring (edge detection, antialiasing)
constexpr int kMaxTextureSize = 1024;
constexpr int kNoiseBits = 20;       // 1 Mi noise samples: more than one 640x360 BGR frame, so no repeats
constexpr int kNoiseSize = 1 << kNoiseBits;
constexpr double kPi = 3.14159265358979323846;

// The per-pixel helpers must be inlined into the tile loops (GCC at -O2 keeps them out of line otherwise, which
// costs a third of the frame).
#if defined(__GNUC__) || defined(__clang__)
#define ARDRONE_NAV_HOT inline __attribute__((always_inline))
#else
#define ARDRONE_NAV_HOT inline
#endif

// ---------------------------------------------------------------------------------------------------------------
// Textures: power-of-two mip pyramids, grey (uint8) and BGRx (uint32, one load per texel).

struct MipLevel {
  int w = 1, h = 1;
  int wmask = 0, hmask = 0;
  float scale = 1.0f;  // level-0 texels -> this level's texels
  const std::uint8_t* grey = nullptr;
  const std::uint32_t* bgrx = nullptr;
  // Grey 2x2 neighbourhoods, one word per texel: bytes (x, y), (x+1, y), (x, y+1), (x+1, y+1), wrapped or clamped
  // at the edges, so a bilinear sample is one load and no edge logic for the second row and column.
  const std::uint32_t* quad = nullptr;
};

struct Texture {
  std::vector<std::uint8_t> grey;
  std::vector<std::uint32_t> bgrx;
  std::vector<std::uint32_t> quad;
  std::vector<MipLevel> levels;
  bool wrap = true;  // tiled: repeat; fitted (posters): clamp to the edge
  float max_lod = 0.0f;
};

int powerOfTwoNear(int n) {
  // Nearest power of two in log scale, so a 366-pixel rug becomes 512 and a 640-pixel poster 512.
  int p = 1;
  while (p * 2 <= n) p *= 2;
  if (p < n && static_cast<double>(n) / p > std::sqrt(2.0)) p *= 2;
  return std::clamp(p, 4, kMaxTextureSize);
}

Texture prepareTexture(const cv::Mat& image, bool wrap) {
  Texture tex;
  tex.wrap = wrap;
  const int w0 = powerOfTwoNear(image.cols), h0 = powerOfTwoNear(image.rows);
  cv::Mat level0;
  const bool shrink = w0 * h0 < image.cols * image.rows;
  cv::resize(image, level0, cv::Size(w0, h0), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_CUBIC);
  // Sizes of the whole chain, halving each dimension down to 1.
  std::vector<cv::Size> sizes{cv::Size(w0, h0)};
  while (sizes.back().width > 1 || sizes.back().height > 1) {
    sizes.emplace_back(std::max(1, sizes.back().width / 2), std::max(1, sizes.back().height / 2));
  }
  std::size_t total = 0;
  for (const auto& s : sizes) total += static_cast<std::size_t>(s.area());
  tex.grey.resize(total);
  tex.bgrx.resize(total);
  tex.quad.resize(total);
  // Level 0 from the image, then 2x2 box averages in float (no rounding drift down the chain).
  std::vector<float> cur(static_cast<std::size_t>(w0) * h0 * 3), next;
  for (int r = 0; r < h0; ++r) {
    const cv::Vec3b* row = level0.ptr<cv::Vec3b>(r);
    for (int c = 0; c < w0; ++c) {
      for (int ch = 0; ch < 3; ++ch) cur[(static_cast<std::size_t>(r) * w0 + c) * 3 + ch] = row[c][ch];
    }
  }
  std::size_t offset = 0;
  for (std::size_t l = 0; l < sizes.size(); ++l) {
    const int w = sizes[l].width, h = sizes[l].height;
    MipLevel lv;
    lv.w = w;
    lv.h = h;
    lv.wmask = w - 1;
    lv.hmask = h - 1;
    lv.scale = std::ldexp(1.0f, -static_cast<int>(l));
    for (int i = 0; i < w * h; ++i) {
      const float b = cur[i * 3], g = cur[i * 3 + 1], rr = cur[i * 3 + 2];
      const auto q = [](float v) { return static_cast<std::uint32_t>(std::clamp(v + 0.5f, 0.0f, 255.0f)); };
      tex.bgrx[offset + i] = q(b) | (q(g) << 8) | (q(rr) << 16);
      tex.grey[offset + i] = static_cast<std::uint8_t>(q(0.114f * b + 0.587f * g + 0.299f * rr));
    }
    lv.grey = tex.grey.data() + offset;
    lv.bgrx = tex.bgrx.data() + offset;
    lv.quad = tex.quad.data() + offset;
    for (int r = 0; r < h; ++r) {
      const int r1 = wrap ? (r + 1) % h : std::min(r + 1, h - 1);
      for (int c = 0; c < w; ++c) {
        const int c1 = wrap ? (c + 1) % w : std::min(c + 1, w - 1);
        const std::uint8_t* g = lv.grey;
        tex.quad[offset + static_cast<std::size_t>(r) * w + c] =
            static_cast<std::uint32_t>(g[r * w + c]) | (static_cast<std::uint32_t>(g[r * w + c1]) << 8) |
            (static_cast<std::uint32_t>(g[r1 * w + c]) << 16) | (static_cast<std::uint32_t>(g[r1 * w + c1]) << 24);
      }
    }
    tex.levels.push_back(lv);
    offset += static_cast<std::size_t>(w) * h;
    if (l + 1 == sizes.size()) break;
    const int nw = sizes[l + 1].width, nh = sizes[l + 1].height;
    next.assign(static_cast<std::size_t>(nw) * nh * 3, 0.0f);
    for (int r = 0; r < nh; ++r) {
      for (int c = 0; c < nw; ++c) {
        const int r0 = std::min(2 * r, h - 1), r1 = std::min(2 * r + 1, h - 1);
        const int c0 = std::min(2 * c, w - 1), c1 = std::min(2 * c + 1, w - 1);
        for (int ch = 0; ch < 3; ++ch) {
          next[(static_cast<std::size_t>(r) * nw + c) * 3 + ch] =
              0.25f * (cur[(r0 * w + c0) * 3 + ch] + cur[(r0 * w + c1) * 3 + ch] + cur[(r1 * w + c0) * 3 + ch] +
                       cur[(r1 * w + c1) * 3 + ch]);
        }
      }
    }
    cur.swap(next);
  }
  tex.max_lod = static_cast<float>(tex.levels.size() - 1);
  return tex;
}

// log2 from the float's bits, piecewise linear between powers of two: continuous and monotonic, which is all the
// mip level needs (no seams), at a fraction of std::log2's cost.
ARDRONE_NAV_HOT float fastLog2(float x) {
  std::int32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  return static_cast<float>(bits) * (1.0f / 8388608.0f) - 127.0f;
}

ARDRONE_NAV_HOT int floorToInt(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i));
}

ARDRONE_NAV_HOT void texelIndices(const MipLevel& lv, bool wrap, float tu, float tv, int& i00, int& i01, int& i10,
                                  int& i11, float& fx, float& fy) {
  const float x = tu * lv.scale - 0.5f, y = tv * lv.scale - 0.5f;
  int x0 = floorToInt(x), y0 = floorToInt(y);
  fx = x - static_cast<float>(x0);
  fy = y - static_cast<float>(y0);
  int x1, y1;
  if (wrap) {
    x1 = (x0 + 1) & lv.wmask;
    y1 = (y0 + 1) & lv.hmask;
    x0 &= lv.wmask;
    y0 &= lv.hmask;
  } else {
    x1 = std::clamp(x0 + 1, 0, lv.w - 1);
    y1 = std::clamp(y0 + 1, 0, lv.h - 1);
    x0 = std::clamp(x0, 0, lv.w - 1);
    y0 = std::clamp(y0, 0, lv.h - 1);
  }
  i00 = y0 * lv.w + x0;
  i01 = y0 * lv.w + x1;
  i10 = y1 * lv.w + x0;
  i11 = y1 * lv.w + x1;
}

ARDRONE_NAV_HOT float bilinearGrey(const MipLevel& lv, bool wrap, float tu, float tv) {
  const float x = tu * lv.scale - 0.5f, y = tv * lv.scale - 0.5f;
  int x0 = floorToInt(x), y0 = floorToInt(y);
  const auto fx = static_cast<std::uint32_t>((x - static_cast<float>(x0)) * 256.0f);
  const auto fy = static_cast<std::uint32_t>((y - static_cast<float>(y0)) * 256.0f);
  if (wrap) {
    x0 &= lv.wmask;
    y0 &= lv.hmask;
  } else {
    x0 = std::clamp(x0, 0, lv.w - 1);
    y0 = std::clamp(y0, 0, lv.h - 1);
  }
  const std::uint32_t q = lv.quad[y0 * lv.w + x0];
  // Both rows at once: lane 0 holds the top pair's interpolation, lane 16 the bottom pair's (each <= 255 * 256).
  const std::uint32_t rows = (q & 0x00FF00FFu) * (256u - fx) + ((q >> 8) & 0x00FF00FFu) * fx;
  const std::uint32_t v = (rows & 0xFFFFu) * (256u - fy) + (rows >> 16) * fy;
  return static_cast<float>(v) * (1.0f / 65536.0f);
}

// Per-channel linear interpolation of two BGRx texels in one 32-bit word: the B and R bytes travel in the
// 0x00FF00FF lanes, G and x in the other; each lane holds at most 255 * 256 plus rounding, so nothing carries.
ARDRONE_NAV_HOT std::uint32_t lerpBgrx(std::uint32_t a, std::uint32_t b, std::uint32_t f) {
  const std::uint32_t g = 256 - f;
  const std::uint32_t rb = ((((a & 0xFF00FFu) * g + (b & 0xFF00FFu) * f) + 0x800080u) >> 8) & 0xFF00FFu;
  const std::uint32_t ag = (((((a >> 8) & 0xFF00FFu) * g + ((b >> 8) & 0xFF00FFu) * f) + 0x800080u) >> 8) & 0xFF00FFu;
  return rb | (ag << 8);
}

ARDRONE_NAV_HOT std::uint32_t bilinearBgrx(const MipLevel& lv, bool wrap, float tu, float tv) {
  int i00, i01, i10, i11;
  float fx, fy;
  texelIndices(lv, wrap, tu, tv, i00, i01, i10, i11, fx, fy);
  const std::uint32_t* p = lv.bgrx;
  const auto ffx = static_cast<std::uint32_t>(fx * 256.0f), ffy = static_cast<std::uint32_t>(fy * 256.0f);
  return lerpBgrx(lerpBgrx(p[i00], p[i01], ffx), lerpBgrx(p[i10], p[i11], ffx), ffy);
}

// Trilinear sample: bilinear in the two mip levels around lod, blended by its fraction (a per-pixel lod, so no
// seams where the level changes: the tracker must not see edges that are not in the world).
ARDRONE_NAV_HOT float sampleGrey(const Texture& t, float tu, float tv, float lod) {
  if (lod <= 0.0f) return bilinearGrey(t.levels[0], t.wrap, tu, tv);
  if (lod >= t.max_lod) return bilinearGrey(t.levels.back(), t.wrap, tu, tv);
  const int l = static_cast<int>(lod);
  const float f = lod - static_cast<float>(l);
  const float a = bilinearGrey(t.levels[l], t.wrap, tu, tv);
  const float b = bilinearGrey(t.levels[l + 1], t.wrap, tu, tv);
  return a + f * (b - a);
}

ARDRONE_NAV_HOT std::uint32_t sampleBgrx(const Texture& t, float tu, float tv, float lod) {
  if (lod <= 0.0f) return bilinearBgrx(t.levels[0], t.wrap, tu, tv);
  if (lod >= t.max_lod) return bilinearBgrx(t.levels.back(), t.wrap, tu, tv);
  const int l = static_cast<int>(lod);
  const auto f = static_cast<std::uint32_t>((lod - static_cast<float>(l)) * 256.0f);
  return lerpBgrx(bilinearBgrx(t.levels[l], t.wrap, tu, tv), bilinearBgrx(t.levels[l + 1], t.wrap, tu, tv), f);
}

// ---------------------------------------------------------------------------------------------------------------
// Surfaces and their per-pose set-up.

struct SurfaceData {
  Eigen::Vector3d corner, u, v, normal;
  bool two_sided = true;
  int texture = 0;
  double brightness = 1.0;
  Eigen::Matrix<double, 2, 3> tex_affine;  // (a, b, 1) -> level-0 texel coordinates
};

// Per surface and pose: viewing ray r = (x, y, 1) -> g*r = (a, b, 1) / depth and t*r = texel / depth.
struct Xform {
  float g[9];
  float t[6];
  float shade;
};

// Per surface and pose, for culling: the projected (near-clipped) polygon in undistorted normalised coordinates.
struct Projected {
  bool valid = false;
  int n = 0;
  float ex[8], ey[8], ec[8];  // edge half-planes, inside when ex*x + ey*y + ec >= 0
  float xmin, xmax, ymin, ymax;
  float w0, w1, w2;  // inverse depth of the plane: w = w0*x + w1*y + w2 (affine in the normalised ray)
};

struct TileBox {
  float x0, x1, y0, y1;
};

inline bool overlaps(const Projected& p, const TileBox& b) {
  if (p.xmax < b.x0 || p.xmin > b.x1 || p.ymax < b.y0 || p.ymin > b.y1) return false;
  for (int e = 0; e < p.n; ++e) {
    // The box is outside this edge when its corner farthest inside is still outside.
    const float x = p.ex[e] > 0 ? b.x1 : b.x0;
    const float y = p.ey[e] > 0 ? b.y1 : b.y0;
    if (p.ex[e] * x + p.ey[e] * y + p.ec[e] < 0.0f) return false;
  }
  return true;
}

inline bool covers(const Projected& p, const TileBox& b) {
  for (int e = 0; e < p.n; ++e) {
    const float x = p.ex[e] > 0 ? b.x0 : b.x1;  // the box corner least inside this edge
    const float y = p.ey[e] > 0 ? b.y0 : b.y1;
    if (p.ex[e] * x + p.ey[e] * y + p.ec[e] < 0.0f) return false;
  }
  return p.n >= 3;
}

inline void wRange(const Projected& p, const TileBox& b, float& lo, float& hi) {
  const float c[4] = {p.w0 * b.x0 + p.w1 * b.y0 + p.w2, p.w0 * b.x1 + p.w1 * b.y0 + p.w2,
                      p.w0 * b.x0 + p.w1 * b.y1 + p.w2, p.w0 * b.x1 + p.w1 * b.y1 + p.w2};
  lo = std::min(std::min(c[0], c[1]), std::min(c[2], c[3]));
  hi = std::max(std::max(c[0], c[1]), std::max(c[2], c[3]));
}

struct Setup {
  std::vector<Xform> xf;
  std::vector<Projected> pr;
  std::vector<double> side;  // m: the camera's signed distance to each surface's plane (normal side positive)
};

void plumbBob(const CameraIntrinsics& k, double x, double y, double& xd, double& yd, Eigen::Matrix2d* jac) {
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  xd = x * radial + 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x);
  yd = y * radial + k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y;
  if (jac != nullptr) {
    const double dradial = k.k1 + r2 * (2.0 * k.k2 + 3.0 * r2 * k.k3);  // d radial / d r2
    (*jac)(0, 0) = radial + x * dradial * 2.0 * x + 2.0 * k.p1 * y + k.p2 * 6.0 * x;
    (*jac)(0, 1) = x * dradial * 2.0 * y + 2.0 * k.p1 * x + k.p2 * 2.0 * y;
    (*jac)(1, 0) = y * dradial * 2.0 * x + k.p1 * 2.0 * x + 2.0 * k.p2 * y;
    (*jac)(1, 1) = radial + y * dradial * 2.0 * y + k.p1 * 6.0 * y + 2.0 * k.p2 * x;
  }
}

// Ray map: for every pixel (with a one-pixel border) its undistorted normalised ray, found by Newton's method on
// the plumb_bob model, and the area a pixel covers in normalised coordinates (for the mip level).
struct RayMap {
  int w = 0, h = 0, stride = 0;  // stride = w + 2; index (row + 1) * stride + col + 1
  std::vector<float> x, y, s2;
};

std::string buildRayMap(const CameraIntrinsics& k, RayMap& map) {
  map.w = k.width;
  map.h = k.height;
  map.stride = k.width + 2;
  // Padded so the fixed-width segment loops may read past the last pixel of the last row.
  const std::size_t n = static_cast<std::size_t>(k.width + 2) * (k.height + 2) + 64;
  map.x.assign(n, 0.0f);
  map.y.assign(n, 0.0f);
  map.s2.assign(n, 0.0f);
  double r_max = 0.0;
  for (int row = -1; row <= k.height; ++row) {
    for (int col = -1; col <= k.width; ++col) {
      const double xd = (col - k.cx) / k.fx, yd = (row - k.cy) / k.fy;
      double x = xd, y = yd;
      bool converged = false;
      Eigen::Matrix2d j;
      for (int it = 0; it < 100; ++it) {
        double fx, fy;
        plumbBob(k, x, y, fx, fy, &j);
        const Eigen::Vector2d res(fx - xd, fy - yd);
        if (res.norm() < 1e-13) {
          converged = true;
          break;
        }
        const double det = j.determinant();
        if (!(det > 1e-9)) break;
        const Eigen::Vector2d step = j.inverse() * res;
        x -= step.x();
        y -= step.y();
        if (!std::isfinite(x) || !std::isfinite(y)) break;
      }
      double fx, fy;
      plumbBob(k, x, y, fx, fy, &j);
      const double det = j.determinant();
      if (!converged || !(det > 1e-6)) {
        std::ostringstream os;
        os << "the distortion model cannot be inverted at pixel (" << col << ", " << row
           << "): k1..k3, p1, p2 fold the image (choose coefficients that are monotonic over the image)";
        return os.str();
      }
      const std::size_t i = static_cast<std::size_t>(row + 1) * map.stride + (col + 1);
      map.x[i] = static_cast<float>(x);
      map.y[i] = static_cast<float>(y);
      map.s2[i] = static_cast<float>(1.0 / (k.fx * k.fy * det));
      r_max = std::max(r_max, std::hypot(x, y));
    }
  }
  // Newton found the preimage nearest the centre; make sure it is the only one (radial part monotonic on the way).
  double prev = 0.0;
  for (int i = 1; i <= 2000; ++i) {
    const double r = r_max * i / 2000.0, r2 = r * r;
    const double rd = r * (1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3)));
    if (rd <= prev) return "the radial distortion k1, k2, k3 is not monotonic over the image: it folds";
    prev = rd;
  }
  return "";
}

std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

struct Motion {
  Eigen::Vector3f v = Eigen::Vector3f::Zero();  // camera velocity, optical frame
  Eigen::Vector3f w = Eigen::Vector3f::Zero();  // camera angular velocity, optical frame
};

}  // namespace

// ---------------------------------------------------------------------------------------------------------------

struct CameraRenderer::Impl {
  CameraRendererConfig config;
  Lighting lighting;
  std::vector<Texture> textures;
  std::vector<SurfaceData> surfaces;
  RayMap rays;
  int tiles_x = 0, tiles_y = 0;
  std::vector<TileBox> tile_boxes;
  std::vector<float> noise;  // kNoiseSize + one row of padding, already scaled by sigma
  std::vector<float> zeros;  // a noise row of zeros (the sharp pass before motion blur)

  // Scratch, reused frame to frame.
  Setup frame_setup, band_setup[2], reference_setup;
  std::vector<Xform> row_xf;  // rolling shutter: kTile rows x surfaces
  Eigen::Isometry3d row_poses[kTile];  // rolling shutter: a band's rows' poses, when a surface needs them
  std::vector<std::vector<std::uint16_t>> tile_cands;
  std::vector<std::uint16_t> band_surfaces;
  std::vector<std::uint8_t> band_mark;
  std::vector<float> depth;  // inverse depth per pixel, for motion blur
  std::vector<Motion> row_motion;
  std::vector<float> blur_dx, blur_dy, blur_n;  // one row's blur paths (px over the exposure) and sample counts
  std::vector<std::uint32_t> blur_quad;  // grey blur: the sharp image's 2x2 neighbourhoods, one word per pixel
  // Fast blur: per pixel, the inverse of the ray map's Jacobian (normalised image motion -> pixels), row-major
  // W x H each; made with the first blurred frame.
  std::vector<float> pix_xx, pix_xy, pix_yx, pix_yy;
  cv::Mat sharp, native;

  void build(const World& world) {
    lighting = world.lighting();
    for (const Material& m : world.materials()) textures.push_back(prepareTexture(m.image, !m.fit));
    for (const Surface& s : world.surfaces()) {
      SurfaceData d;
      d.corner = s.corner;
      d.u = s.u;
      d.v = s.v;
      d.normal = s.normal;
      d.two_sided = s.two_sided;
      d.texture = s.material;
      const Material& m = world.materials()[static_cast<std::size_t>(s.material)];
      d.brightness = m.brightness;
      const MipLevel& l0 = textures[static_cast<std::size_t>(s.material)].levels[0];
      const double W = l0.w, H = l0.h;
      if (m.fit) {
        // Once over the surface; v runs up the image, from its bottom row.
        d.tex_affine << W, 0.0, 0.0, 0.0, -H, H;
      } else {
        const double c = std::cos(s.texture_rotation), sn = std::sin(s.texture_rotation);
        const double lu = s.u.norm(), lv = s.v.norm();
        const double kx = W / m.tile.x(), ky = H / m.tile.y();
        d.tex_affine << kx * c * lu, -kx * sn * lv, kx * s.texture_offset.x(),  //
            -ky * sn * lu, -ky * c * lv, -ky * s.texture_offset.y();
      }
      surfaces.push_back(d);
    }
    if (surfaces.size() > 65535) throw std::invalid_argument("CameraRenderer: more than 65535 surfaces");
    const std::string err = buildRayMap(config.intrinsics, rays);
    if (!err.empty()) throw std::invalid_argument("CameraRenderer: " + err);
    buildTiles();
    const int w = config.intrinsics.width;
    noise.assign(static_cast<std::size_t>(kNoiseSize) + static_cast<std::size_t>(w) * 3, 0.0f);
    std::uint64_t state = config.seed * 0x9E3779B97F4A7C15ull + 12345;
    for (std::size_t i = 0; i < noise.size(); i += 2) {
      // Box-Muller on a portable generator: identical noise on every platform for one seed.
      const double u1 = std::max(static_cast<double>(mix64(++state) >> 11) * 0x1.0p-53, 1e-300);
      const double u2 = static_cast<double>(mix64(++state) >> 11) * 0x1.0p-53;
      const double r = std::sqrt(-2.0 * std::log(u1)) * config.noise_sigma;
      noise[i] = static_cast<float>(r * std::cos(2.0 * kPi * u2));
      if (i + 1 < noise.size()) noise[i + 1] = static_cast<float>(r * std::sin(2.0 * kPi * u2));
    }
    zeros.assign(static_cast<std::size_t>(w) * 3, 0.0f);
    tile_cands.resize(static_cast<std::size_t>(tiles_x) * tiles_y);
    band_mark.assign(surfaces.size(), 0);
  }

  void buildTiles() {
    const int w = rays.w, h = rays.h;
    tiles_x = (w + kTile - 1) / kTile;
    tiles_y = (h + kTile - 1) / kTile;
    tile_boxes.resize(static_cast<std::size_t>(tiles_x) * tiles_y);
    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        TileBox b{1e30f, -1e30f, 1e30f, -1e30f};
        // Every ray the tile may use: its pixels, their one-pixel ring (edge tests, antialiasing subsamples).
        const int c0 = tx * kTile - 1, c1 = std::min(tx * kTile + kTile, w);
        const int r0 = ty * kTile - 1, r1 = std::min(ty * kTile + kTile, h);
        for (int r = r0; r <= r1; ++r) {
          for (int c = c0; c <= c1; ++c) {
            const std::size_t i = static_cast<std::size_t>(r + 1) * rays.stride + (c + 1);
            b.x0 = std::min(b.x0, rays.x[i]);
            b.x1 = std::max(b.x1, rays.x[i]);
            b.y0 = std::min(b.y0, rays.y[i]);
            b.y1 = std::max(b.y1, rays.y[i]);
          }
        }
        // A margin for float rounding in the culling tests (never drop a surface that touches a pixel).
        const float m = 1e-4f;
        b.x0 -= m;
        b.x1 += m;
        b.y0 -= m;
        b.y1 += m;
        tile_boxes[static_cast<std::size_t>(ty) * tiles_x + tx] = b;
      }
    }
  }

  void xformFor(const SurfaceData& s, const Eigen::Matrix3d& rt, const Eigen::Vector3d& c, Xform& xf,
                Projected* pr) const {
    if (pr != nullptr) pr->valid = false;
    const double side = s.normal.dot(c - s.corner);
    // Back faces of one-sided surfaces are never seen; a plane seen exactly edge-on covers no pixel.
    if ((!s.two_sided && side <= 0.0) || std::abs(side) < 1e-9) {
      std::fill(std::begin(xf.g), std::end(xf.g), 0.0f);  // w = 0 everywhere: never visible
      std::fill(std::begin(xf.t), std::end(xf.t), 0.0f);
      xf.shade = 0.0f;
      return;
    }
    const Eigen::Vector3d oc = rt * (s.corner - c), uc = rt * s.u, vc = rt * s.v;
    Eigen::Matrix3d hm;
    hm.col(0) = uc;
    hm.col(1) = vc;
    hm.col(2) = oc;
    const Eigen::Matrix3d g = hm.inverse();
    const Eigen::Matrix<double, 2, 3> t = s.tex_affine * g;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) xf.g[r * 3 + k] = static_cast<float>(g(r, k));
    }
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k < 3; ++k) xf.t[r * 3 + k] = static_cast<float>(t(r, k));
    }
    const Eigen::Vector3d facing = side > 0.0 ? s.normal : Eigen::Vector3d(-s.normal);
    xf.shade = static_cast<float>(std::min(1.0, s.brightness * lighting.shade(facing)));
    if (pr == nullptr) return;

    // Near-plane clip of the rectangle (Sutherland-Hodgman against z >= near), then projection.
    const double near = config.near_clip;
    const Eigen::Vector3d quad[4] = {oc, oc + uc, oc + uc + vc, oc + vc};
    Eigen::Vector3d poly[8];
    int n = 0;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d& a = quad[i];
      const Eigen::Vector3d& b = quad[(i + 1) % 4];
      const bool ain = a.z() >= near, bin = b.z() >= near;
      if (ain) poly[n++] = a;
      if (ain != bin) poly[n++] = a + (b - a) * ((near - a.z()) / (b.z() - a.z()));
    }
    if (n < 3) return;
    float px[8], py[8];
    float area = 0.0f;
    for (int i = 0; i < n; ++i) {
      px[i] = static_cast<float>(poly[i].x() / poly[i].z());
      py[i] = static_cast<float>(poly[i].y() / poly[i].z());
    }
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      area += px[i] * py[j] - px[j] * py[i];
    }
    if (std::abs(area) < 1e-12f) return;
    const float sgn = area > 0 ? 1.0f : -1.0f;
    pr->n = n;
    pr->xmin = pr->ymin = 1e30f;
    pr->xmax = pr->ymax = -1e30f;
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      // Inside is to the left of each edge for a counter-clockwise polygon (sgn flips clockwise ones).
      const float dx = px[j] - px[i], dy = py[j] - py[i];
      pr->ex[i] = -dy * sgn;
      pr->ey[i] = dx * sgn;
      pr->ec[i] = -(pr->ex[i] * px[i] + pr->ey[i] * py[i]);
      pr->xmin = std::min(pr->xmin, px[i]);
      pr->xmax = std::max(pr->xmax, px[i]);
      pr->ymin = std::min(pr->ymin, py[i]);
      pr->ymax = std::max(pr->ymax, py[i]);
    }
    pr->w0 = xf.g[6];
    pr->w1 = xf.g[7];
    pr->w2 = xf.g[8];
    pr->valid = true;
  }

  void makeSetup(const Eigen::Isometry3d& pose, Setup& s) const {
    s.xf.resize(surfaces.size());
    s.pr.resize(surfaces.size());
    s.side.resize(surfaces.size());
    const Eigen::Matrix3d rt = pose.linear().transpose();
    const Eigen::Vector3d c = pose.translation();
    for (std::size_t i = 0; i < surfaces.size(); ++i) {
      xformFor(surfaces[i], rt, c, s.xf[i], &s.pr[i]);
      s.side[i] = surfaces[i].normal.dot(c - surfaces[i].corner);
    }
  }

  double rowTime(double time, int row) const {
    if (!config.rolling_shutter || rays.h < 2) return time;
    return time + (static_cast<double>(row) / (rays.h - 1) - 0.5) * config.readout_time;
  }

  static Motion motionAt(const CameraTrajectory& traj, double t) {
    constexpr double h = 1e-3;
    const Eigen::Isometry3d a = traj(t - h), b = traj(t + h), m = traj(t);
    Motion mo;
    mo.v = (m.linear().transpose() * ((b.translation() - a.translation()) / (2.0 * h))).cast<float>();
    const Eigen::AngleAxisd rel(a.linear().transpose() * b.linear());
    mo.w = (rel.axis() * (rel.angle() / (2.0 * h))).cast<float>();
    return mo;
  }

  // Candidates of the tiles of one band (tile row), from one setup (no rolling shutter) or two (the band's first
  // and last rows' poses: a surface is a candidate when it may be seen under either).
  void binBand(int ty, const Setup* const* setups, int nsetups) {
    band_surfaces.clear();
    for (int tx = 0; tx < tiles_x; ++tx) tile_cands[static_cast<std::size_t>(ty) * tiles_x + tx].clear();
    float band_y0 = 1e30f, band_y1 = -1e30f;
    for (int tx = 0; tx < tiles_x; ++tx) {
      const TileBox& b = tile_boxes[static_cast<std::size_t>(ty) * tiles_x + tx];
      band_y0 = std::min(band_y0, b.y0);
      band_y1 = std::max(band_y1, b.y1);
    }
    for (std::size_t s = 0; s < surfaces.size(); ++s) {
      bool any = false;
      for (int k = 0; k < nsetups; ++k) {
        const Projected& p = setups[k]->pr[s];
        if (p.valid && p.ymax >= band_y0 && p.ymin <= band_y1) any = true;
      }
      if (!any) continue;
      bool used = false;
      for (int tx = 0; tx < tiles_x; ++tx) {
        const TileBox& b = tile_boxes[static_cast<std::size_t>(ty) * tiles_x + tx];
        bool hit = false;
        for (int k = 0; k < nsetups && !hit; ++k) {
          const Projected& p = setups[k]->pr[s];
          hit = p.valid && overlaps(p, b);
        }
        if (hit) {
          tile_cands[static_cast<std::size_t>(ty) * tiles_x + tx].push_back(static_cast<std::uint16_t>(s));
          used = true;
        }
      }
      if (used) band_surfaces.push_back(static_cast<std::uint16_t>(s));
    }
  }

  // Drops the candidates a surface covering the whole tile hides everywhere in it; returns the surface that then
  // alone covers the tile, or -1 when per-pixel visibility is needed.
  int cullTile(std::vector<std::uint16_t>& cands, const TileBox& b, const Setup* const* setups, int nsetups) const {
    int front = -1;
    float front_lo[2] = {0, 0};
    float best = 0.0f;
    for (const std::uint16_t s : cands) {
      bool all = true;
      float lo[2] = {0, 0}, hi;
      for (int k = 0; k < nsetups && all; ++k) {
        const Projected& p = setups[k]->pr[s];
        all = p.valid && covers(p, b);
        if (all) wRange(p, b, lo[k], hi);
      }
      if (!all) continue;
      const float m = nsetups == 2 ? std::min(lo[0], lo[1]) : lo[0];
      if (m > best) {
        best = m;
        front = s;
        front_lo[0] = lo[0];
        front_lo[1] = lo[1];
      }
    }
    if (front < 0) return -1;
    std::size_t kept = 0;
    for (const std::uint16_t s : cands) {
      bool hidden = s != front;
      for (int k = 0; k < nsetups && hidden; ++k) {
        const Projected& p = setups[k]->pr[s];
        if (!p.valid) continue;
        float lo, hi;
        wRange(p, b, lo, hi);
        hidden = hi < front_lo[k];  // nearer everywhere in the tile means a larger inverse depth
      }
      if (!hidden) cands[kept++] = s;
    }
    cands.resize(kept);
    return cands.size() == 1 ? front : -1;
  }

  template <int C>
  void render(const CameraTrajectory& traj, double time, bool moving, cv::Mat& out);
  // Motion blur of the sharp image into dest, after render's sharp pass (depth and row_motion filled).
  template <int C>
  void blurFast(std::size_t noise_offset, cv::Mat& dest);
  template <int C>
  void blurReference(std::size_t noise_offset, cv::Mat& dest) const;

  template <int C>
  ARDRONE_NAV_HOT void shadeAt(const Xform& f, int texture, float x, float y, float s2, float* value) const;
};

// The colour of a surface seen along the ray (x, y, 1), without noise: value[0..C-1] in grey levels (B, G, R).
template <int C>
ARDRONE_NAV_HOT void CameraRenderer::Impl::shadeAt(const Xform& f, int texture, float x, float y, float s2,
                                          float* value) const {
  const float w = f.g[6] * x + f.g[7] * y + f.g[8];
  const float iw = 1.0f / w;
  const float tu = (f.t[0] * x + f.t[1] * y + f.t[2]) * iw;
  const float tv = (f.t[3] * x + f.t[4] * y + f.t[5]) * iw;
  // Texel footprint of one pixel: derivatives of the homography, scaled by the pixel's size in ray space.
  const float dux = (f.t[0] - f.g[6] * tu) * iw, duy = (f.t[1] - f.g[7] * tu) * iw;
  const float dvx = (f.t[3] - f.g[6] * tv) * iw, dvy = (f.t[4] - f.g[7] * tv) * iw;
  const float rho2 = std::max(dux * dux + dvx * dvx, duy * duy + dvy * dvy) * s2;
  const float lod = 0.5f * fastLog2(rho2);
  const Texture& tex = textures[static_cast<std::size_t>(texture)];
  if constexpr (C == 1) {
    value[0] = sampleGrey(tex, tu, tv, lod) * f.shade;
  } else {
    const std::uint32_t p = sampleBgrx(tex, tu, tv, lod);
    value[0] = static_cast<float>(p & 0xFFu) * f.shade;
    value[1] = static_cast<float>((p >> 8) & 0xFFu) * f.shade;
    value[2] = static_cast<float>((p >> 16) & 0xFFu) * f.shade;
  }
}

namespace {

ARDRONE_NAV_HOT std::uint8_t toByte(float v) { return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 255.0f) + 0.5f); }

// Nearest candidate that each of four rays (x, y, 1) meets inside its rectangle, or -1 (the four antialiasing
// samples of a pixel; one SIMD lane per ray). No division: (a, b) in [0, 1]^2 is tested in homogeneous form,
// 0 <= a*w' <= w' with w' > 0; nearer means a larger inverse depth w'.
ARDRONE_NAV_HOT void visible4(const Xform* xf, const std::uint16_t* cands, std::size_t n, const float* x,
                              const float* y, float w_max, std::int32_t* out) {
  float bw[4] = {0, 0, 0, 0};
  std::int32_t id[4] = {-1, -1, -1, -1};
  for (std::size_t k = 0; k < n; ++k) {
    const Xform& f = xf[cands[k]];
    const std::int32_t c = cands[k];
    for (int q = 0; q < 4; ++q) {
      const float w = f.g[6] * x[q] + f.g[7] * y[q] + f.g[8];
      const float a = f.g[0] * x[q] + f.g[1] * y[q] + f.g[2];
      const float b = f.g[3] * x[q] + f.g[4] * y[q] + f.g[5];
      const bool ok = (w > bw[q]) & (w <= w_max) & (a >= 0.0f) & (a <= w) & (b >= 0.0f) & (b <= w);
      bw[q] = ok ? w : bw[q];
      id[q] = ok ? c : id[q];
    }
  }
  for (int q = 0; q < 4; ++q) out[q] = id[q];
}

}  // namespace

// Texture coordinates, inverse depth and mip level of kTile consecutive pixels of a row on one surface. A fixed
// trip count and no branches, so the compiler vectorises it (the division and the log included).
struct SegmentCoords {
  alignas(32) float tu[kTile];
  alignas(32) float tv[kTile];
  alignas(32) float lod[kTile];
  alignas(32) float w[kTile];
};

ARDRONE_NAV_HOT void segmentCoords(const Xform& f, const float* __restrict rx, const float* __restrict ry,
                                   const float* __restrict s2, SegmentCoords& out) {
  const float g6 = f.g[6], g7 = f.g[7], g8 = f.g[8];
  const float t0 = f.t[0], t1 = f.t[1], t2 = f.t[2], t3 = f.t[3], t4 = f.t[4], t5 = f.t[5];
  for (int i = 0; i < kTile; ++i) {
    const float x = rx[i], y = ry[i];
    const float w = g6 * x + g7 * y + g8;
    const float iw = 1.0f / w;
    const float tu = (t0 * x + t1 * y + t2) * iw;
    const float tv = (t3 * x + t4 * y + t5) * iw;
    const float dux = (t0 - g6 * tu) * iw, duy = (t1 - g7 * tu) * iw;
    const float dvx = (t3 - g6 * tv) * iw, dvy = (t4 - g7 * tv) * iw;
    const float ax = dux * dux + dvx * dvx, ay = duy * duy + dvy * dvy;
    const float rho2 = (ax > ay ? ax : ay) * s2[i];
    std::int32_t bits;
    std::memcpy(&bits, &rho2, sizeof bits);
    out.tu[i] = tu;
    out.tv[i] = tv;
    out.lod[i] = 0.5f * (static_cast<float>(bits) * (1.0f / 8388608.0f) - 127.0f);
    out.w[i] = w;
  }
}

// Texel addresses and filter weights of a segment, computed for all its pixels in one vectorisable loop: the two
// mip levels around each pixel's lod, the indices of their 2x2 neighbourhoods and the bilinear and trilinear
// weights (0..256). Float arithmetic for the integer parts is exact here (textures have at most 2^20 texels) and
// avoids integer instructions SSE2 lacks.
struct SegmentTexels {
  alignas(32) std::int32_t lvl[2][kTile];
  alignas(32) std::int32_t idx[2][4][kTile];  // [level][00, 01, 10, 11][pixel]; grey needs only 00 (quad layout)
  alignas(32) std::int32_t fx[2][kTile];
  alignas(32) std::int32_t fy[2][kTile];
  alignas(32) std::int32_t ft[kTile];
};

ARDRONE_NAV_HOT float floorFloat(float x) {
  // In the integer domain: GCC vectorises this form (a float select of the same thing it does not).
  std::int32_t i = static_cast<std::int32_t>(x);
  i -= static_cast<std::int32_t>(x < static_cast<float>(i));
  return static_cast<float>(i);
}

// One mip level's part of segmentTexels for pixel i.
template <bool kWrap, bool kAllFour>
[[maybe_unused]] ARDRONE_NAV_HOT void levelTexels(std::int32_t l, float w0, float h0, float tu, float tv, int i, int k,
                                 SegmentTexels& out) {
  out.lvl[k][i] = l;
  const std::int32_t scale_bits = (127 - l) << 23;  // 2^-l
  float scale;
  std::memcpy(&scale, &scale_bits, sizeof scale);
  float wl = w0 * scale, hl = h0 * scale;
  wl = wl < 1.0f ? 1.0f : wl;
  hl = hl < 1.0f ? 1.0f : hl;
  const float x = tu * scale - 0.5f, y = tv * scale - 0.5f;
  float x0 = floorFloat(x), y0 = floorFloat(y);
  out.fx[k][i] = static_cast<std::int32_t>((x - x0) * 256.0f);
  out.fy[k][i] = static_cast<std::int32_t>((y - y0) * 256.0f);
  float x1, y1;
  if (kWrap) {
    x0 -= floorFloat(x0 * (1.0f / wl)) * wl;  // 1 / wl is exact: wl is a power of two
    y0 -= floorFloat(y0 * (1.0f / hl)) * hl;
    x1 = x0 + 1.0f >= wl ? 0.0f : x0 + 1.0f;
    y1 = y0 + 1.0f >= hl ? 0.0f : y0 + 1.0f;
  } else {
    x0 = x0 < 0.0f ? 0.0f : (x0 > wl - 1.0f ? wl - 1.0f : x0);
    y0 = y0 < 0.0f ? 0.0f : (y0 > hl - 1.0f ? hl - 1.0f : y0);
    x1 = x0 + 1.0f > wl - 1.0f ? wl - 1.0f : x0 + 1.0f;
    y1 = y0 + 1.0f > hl - 1.0f ? hl - 1.0f : y0 + 1.0f;
  }
  out.idx[k][0][i] = static_cast<std::int32_t>(y0 * wl + x0);
  if (kAllFour) {
    out.idx[k][1][i] = static_cast<std::int32_t>(y0 * wl + x1);
    out.idx[k][2][i] = static_cast<std::int32_t>(y1 * wl + x0);
    out.idx[k][3][i] = static_cast<std::int32_t>(y1 * wl + x1);
  }
}

template <bool kWrap, bool kAllFour>
ARDRONE_NAV_HOT void segmentTexels(const Texture& tex, const SegmentCoords& sc, SegmentTexels& out) {
  const float max_lod = tex.max_lod;
  const std::int32_t max_level = static_cast<std::int32_t>(tex.levels.size()) - 1;
  const float w0 = static_cast<float>(tex.levels[0].w), h0 = static_cast<float>(tex.levels[0].h);
#if defined(__SSE2__)
  // GCC does not if-convert the scalar loop below (too many selects), so the x86-64 baseline gets it by hand.
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), half = _mm_set1_ps(0.5f);
  const __m128 k256 = _mm_set1_ps(256.0f), vmax_lod = _mm_set1_ps(max_lod);
  const __m128 vmax_level = _mm_set1_ps(static_cast<float>(max_level));
  const __m128 vw0 = _mm_set1_ps(w0), vh0 = _mm_set1_ps(h0);
  const __m128i k127 = _mm_set1_epi32(127);
  const auto floorPs = [](__m128 x) {
    const __m128i i = _mm_cvttps_epi32(x);
    const __m128 t = _mm_cvtepi32_ps(i);
    return _mm_add_ps(t, _mm_and_ps(_mm_cmplt_ps(x, t), _mm_set1_ps(-1.0f)));
  };
  for (int i = 0; i < kTile; i += 4) {
    const __m128 lod = _mm_min_ps(_mm_max_ps(_mm_load_ps(sc.lod + i), zero), vmax_lod);
    const __m128 l0 = floorPs(lod);
    const __m128 l1 = _mm_min_ps(_mm_add_ps(l0, one), vmax_level);
    _mm_store_si128(reinterpret_cast<__m128i*>(out.ft + i), _mm_cvttps_epi32(_mm_mul_ps(_mm_sub_ps(lod, l0), k256)));
    const __m128 tu = _mm_load_ps(sc.tu + i), tv = _mm_load_ps(sc.tv + i);
    const __m128 ls[2] = {l0, l1};
    for (int k = 0; k < 2; ++k) {
      const __m128i l = _mm_cvttps_epi32(ls[k]);
      _mm_store_si128(reinterpret_cast<__m128i*>(out.lvl[k] + i), l);
      const __m128 scale = _mm_castsi128_ps(_mm_slli_epi32(_mm_sub_epi32(k127, l), 23));  // 2^-l
      const __m128 wl = _mm_max_ps(_mm_mul_ps(vw0, scale), one), hl = _mm_max_ps(_mm_mul_ps(vh0, scale), one);
      const __m128 x = _mm_sub_ps(_mm_mul_ps(tu, scale), half), y = _mm_sub_ps(_mm_mul_ps(tv, scale), half);
      __m128 x0 = floorPs(x), y0 = floorPs(y);
      _mm_store_si128(reinterpret_cast<__m128i*>(out.fx[k] + i), _mm_cvttps_epi32(_mm_mul_ps(_mm_sub_ps(x, x0), k256)));
      _mm_store_si128(reinterpret_cast<__m128i*>(out.fy[k] + i), _mm_cvttps_epi32(_mm_mul_ps(_mm_sub_ps(y, y0), k256)));
      __m128 x1, y1;
      if (kWrap) {
        // 1 / wl is exact (a power of two), so is the whole modulo in float.
        x0 = _mm_sub_ps(x0, _mm_mul_ps(floorPs(_mm_div_ps(x0, wl)), wl));
        y0 = _mm_sub_ps(y0, _mm_mul_ps(floorPs(_mm_div_ps(y0, hl)), hl));
        x1 = _mm_add_ps(x0, one);
        y1 = _mm_add_ps(y0, one);
        x1 = _mm_andnot_ps(_mm_cmpge_ps(x1, wl), x1);
        y1 = _mm_andnot_ps(_mm_cmpge_ps(y1, hl), y1);
      } else {
        const __m128 wm = _mm_sub_ps(wl, one), hm = _mm_sub_ps(hl, one);
        x0 = _mm_min_ps(_mm_max_ps(x0, zero), wm);
        y0 = _mm_min_ps(_mm_max_ps(y0, zero), hm);
        x1 = _mm_min_ps(_mm_add_ps(x0, one), wm);
        y1 = _mm_min_ps(_mm_add_ps(y0, one), hm);
      }
      const __m128 r0 = _mm_mul_ps(y0, wl);
      _mm_store_si128(reinterpret_cast<__m128i*>(out.idx[k][0] + i), _mm_cvttps_epi32(_mm_add_ps(r0, x0)));
      if (kAllFour) {
        const __m128 r1 = _mm_mul_ps(y1, wl);
        _mm_store_si128(reinterpret_cast<__m128i*>(out.idx[k][1] + i), _mm_cvttps_epi32(_mm_add_ps(r0, x1)));
        _mm_store_si128(reinterpret_cast<__m128i*>(out.idx[k][2] + i), _mm_cvttps_epi32(_mm_add_ps(r1, x0)));
        _mm_store_si128(reinterpret_cast<__m128i*>(out.idx[k][3] + i), _mm_cvttps_epi32(_mm_add_ps(r1, x1)));
      }
    }
  }
#else
  for (int i = 0; i < kTile; ++i) {
    float lod = sc.lod[i];
    lod = lod < 0.0f ? 0.0f : lod;
    lod = lod > max_lod ? max_lod : lod;
    const std::int32_t l0 = static_cast<std::int32_t>(lod);
    const std::int32_t l1 = l0 + 1 > max_level ? max_level : l0 + 1;
    out.ft[i] = static_cast<std::int32_t>((lod - static_cast<float>(l0)) * 256.0f);
    levelTexels<kWrap, kAllFour>(l0, w0, h0, sc.tu[i], sc.tv[i], i, 0, out);
    levelTexels<kWrap, kAllFour>(l1, w0, h0, sc.tu[i], sc.tv[i], i, 1, out);
  }
#endif
}

template <int C>
ARDRONE_NAV_HOT void segmentTexelsFor(const Texture& tex, const SegmentCoords& sc, SegmentTexels& out) {
  if (tex.wrap) segmentTexels<true, C == 3>(tex, sc, out);
  else segmentTexels<false, C == 3>(tex, sc, out);
}

// Bilinear grey sample from a quad word: 65536 x the grey level (0 .. 255 * 65536).
ARDRONE_NAV_HOT std::uint32_t quadBilinear(std::uint32_t q, std::uint32_t fx, std::uint32_t fy) {
  // Both rows at once: bits 0-15 hold the top pair's interpolation, bits 16-31 the bottom pair's (<= 255 * 256).
  const std::uint32_t rows = (q & 0x00FF00FFu) * (256u - fx) + ((q >> 8) & 0x00FF00FFu) * fx;
  return (rows & 0xFFFFu) * (256u - fy) + (rows >> 16) * fy;
}

// Trilinear sample of pixel i of a segment, times the surface's shade, without noise: C grey levels (B, G, R).
template <int C>
ARDRONE_NAV_HOT void pixelValue(const Texture& tex, const SegmentTexels& st, int i, float shade, float* v) {
  const MipLevel& a = tex.levels[static_cast<std::size_t>(st.lvl[0][i])];
  const MipLevel& b = tex.levels[static_cast<std::size_t>(st.lvl[1][i])];
  const auto ft = static_cast<std::uint32_t>(st.ft[i]);
  if constexpr (C == 1) {
    const std::uint32_t va = quadBilinear(a.quad[st.idx[0][0][i]], st.fx[0][i], st.fy[0][i]);
    const std::uint32_t vb = quadBilinear(b.quad[st.idx[1][0][i]], st.fx[1][i], st.fy[1][i]);
    const float fa = static_cast<float>(va);
    const float blended = fa + static_cast<float>(ft) * (1.0f / 256.0f) * (static_cast<float>(vb) - fa);
    v[0] = blended * (shade * (1.0f / 65536.0f));
  } else {
    const auto fxa = static_cast<std::uint32_t>(st.fx[0][i]), fya = static_cast<std::uint32_t>(st.fy[0][i]);
    const auto fxb = static_cast<std::uint32_t>(st.fx[1][i]), fyb = static_cast<std::uint32_t>(st.fy[1][i]);
    const std::uint32_t pa = lerpBgrx(lerpBgrx(a.bgrx[st.idx[0][0][i]], a.bgrx[st.idx[0][1][i]], fxa),
                                      lerpBgrx(a.bgrx[st.idx[0][2][i]], a.bgrx[st.idx[0][3][i]], fxa), fya);
    const std::uint32_t pb = lerpBgrx(lerpBgrx(b.bgrx[st.idx[1][0][i]], b.bgrx[st.idx[1][1][i]], fxb),
                                      lerpBgrx(b.bgrx[st.idx[1][2][i]], b.bgrx[st.idx[1][3][i]], fxb), fyb);
    const std::uint32_t p = lerpBgrx(pa, pb, ft);
    v[0] = static_cast<float>(p & 0xFFu) * shade;
    v[1] = static_cast<float>((p >> 8) & 0xFFu) * shade;
    v[2] = static_cast<float>((p >> 16) & 0xFFu) * shade;
  }
}

// Samples pixel i of a segment and writes it with its noise.
template <int C>
ARDRONE_NAV_HOT void writePixel(const Texture& tex, const SegmentTexels& st, int i, float shade, const float* nz,
                                std::uint8_t* dst) {
  float v[C];
  pixelValue<C>(tex, st, i, shade, v);
  for (int ch = 0; ch < C; ++ch) dst[i * C + ch] = toByte(v[ch] + nz[i * C + ch]);
}

// Nearest candidate per pixel for kRingPad consecutive rays (a tile row and its ring): branch-free selects.
constexpr int kRingPad = 20;  // kRing rounded up to a multiple of 4 lanes
constexpr int kVectorMin = 6;     // pixels of a row on one surface from which the vectorised set-up pays
constexpr float kEdgeStep = 6.0f; // grey levels: a smaller step between surfaces needs no antialiasing

ARDRONE_NAV_HOT void segmentVisibility(const Xform* xf, const std::uint16_t* cands, std::size_t n,
                                       const float* __restrict rx, const float* __restrict ry, float w_max,
                                       std::int32_t* __restrict id, float* __restrict bw) {
  for (int i = 0; i < kRingPad; ++i) {
    id[i] = -1;
    bw[i] = 0.0f;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const Xform& f = xf[cands[k]];
    const float g0 = f.g[0], g1 = f.g[1], g2 = f.g[2], g3 = f.g[3], g4 = f.g[4], g5 = f.g[5];
    const float g6 = f.g[6], g7 = f.g[7], g8 = f.g[8];
    const std::int32_t c = cands[k];
    for (int i = 0; i < kRingPad; ++i) {
      const float x = rx[i], y = ry[i];
      const float w = g6 * x + g7 * y + g8;
      const float a = g0 * x + g1 * y + g2;
      const float b = g3 * x + g4 * y + g5;
      // Inside the rectangle in homogeneous form (0 <= a/w <= 1 with w > 0), nearer than the best so far.
      const bool ok = (w > bw[i]) & (w <= w_max) & (a >= 0.0f) & (a <= w) & (b >= 0.0f) & (b <= w);
      bw[i] = ok ? w : bw[i];
      id[i] = ok ? c : id[i];
    }
  }
}

template <int C>
void CameraRenderer::Impl::render(const CameraTrajectory& traj, double time, bool moving, cv::Mat& out) {
  const int W = rays.w, H = rays.h;
  const bool rs = moving && config.rolling_shutter;
  const bool blur = moving && config.motion_blur && config.exposure_time > 0.0;
  const bool stream = config.stream_width > 0 && (config.stream_width != W || config.stream_height != H);
  cv::Mat& target = blur ? sharp : (stream ? native : out);
  target.create(H, W, C == 1 ? CV_8UC1 : CV_8UC3);
  if (blur) depth.resize(static_cast<std::size_t>(W) * H);  // every tile writes its part (0 where nothing is seen)
  const float w_max = static_cast<float>(1.0 / config.near_clip);
  const std::size_t ns = surfaces.size();

  // Noise: a window of the seeded table chosen by (seed, time), so a frame is a pure function of pose and time.
  std::uint64_t time_bits;
  std::memcpy(&time_bits, &time, sizeof time_bits);
  const std::size_t noise_offset = static_cast<std::size_t>(mix64(config.seed ^ mix64(time_bits))) & (kNoiseSize - 1);
  const auto noiseRow = [&](int row) -> const float* {
    if (blur || config.noise_sigma <= 0.0) return zeros.data();
    return noise.data() + ((noise_offset + static_cast<std::size_t>(row) * W * C) & (kNoiseSize - 1));
  };

  if (!rs) makeSetup(traj(time), frame_setup);
  if (rs) row_xf.resize(static_cast<std::size_t>(kTile) * ns);

  for (int ty = 0; ty < tiles_y; ++ty) {
    const int row0 = ty * kTile, rows = std::min(kTile, H - row0);
    const Setup* setups[2] = {&frame_setup, &frame_setup};
    int nsetups = 1;
    // Rolling shutter: the band is set up at its first row's pose and at the next band's first row's (the last
    // row's for the last band), and the next band reuses the latter.
    const int row_b = std::min(row0 + kTile, H - 1);
    if (rs) {
      if (ty == 0) makeSetup(traj(rowTime(time, row0)), band_setup[1]);
      std::swap(band_setup[0], band_setup[1]);
      makeSetup(traj(rowTime(time, row_b)), band_setup[1]);
      setups[0] = &band_setup[0];
      setups[1] = &band_setup[1];
      nsetups = 2;
    }
    binBand(ty, setups, nsetups);
    // Per-row transforms under rolling shutter (for this band's surfaces), else the frame's. Each row's matrices
    // are interpolated between the two set-ups: over a band's ~1.8 ms the camera's motion is linear to well
    // below a hundredth of a pixel, and a 3x3 inverse per surface and row would cost more than the frame (the
    // reference, config.reference_effects, does just that: every row's matrices from its own pose).
    if (rs && config.reference_effects) {
      for (int r = 0; r < rows; ++r) {
        makeSetup(traj(rowTime(time, row0 + r)), reference_setup);
        for (const std::uint16_t s : band_surfaces) {
          row_xf[static_cast<std::size_t>(r) * ns + s] = reference_setup.xf[s];
        }
      }
    } else if (rs) {
      const float span = static_cast<float>(std::max(1, row_b - row0));
      bool have_row_poses = false;
      for (const std::uint16_t s : band_surfaces) {
        // Not where the camera comes within a few centimetres of the surface's plane: there the matrices
        // (which scale with 1 / distance) are not linear over the band, and a one-sided face may turn
        // towards the camera within it. Such surfaces (a plane seen nearly edge-on) get every row's own set-up.
        const double sa = band_setup[0].side[s], sb = band_setup[1].side[s];
        if (sa * sb <= 0.0 || std::abs(sb - sa) > 0.01 * std::min(std::abs(sa), std::abs(sb))) {
          if (!have_row_poses) {
            for (int r = 0; r < rows; ++r) row_poses[static_cast<std::size_t>(r)] = traj(rowTime(time, row0 + r));
            have_row_poses = true;
          }
          for (int r = 0; r < rows; ++r) {
            const Eigen::Isometry3d& pose = row_poses[static_cast<std::size_t>(r)];
            xformFor(surfaces[s], pose.linear().transpose(), pose.translation(),
                     row_xf[static_cast<std::size_t>(r) * ns + s], nullptr);
          }
          continue;
        }
        for (int r = 0; r < rows; ++r) {
          const float alpha = static_cast<float>(r) / span;
          const Xform& a = band_setup[0].xf[s];
          const Xform& b = band_setup[1].xf[s];
          Xform& o = row_xf[static_cast<std::size_t>(r) * ns + s];
          for (int k = 0; k < 9; ++k) o.g[k] = a.g[k] + alpha * (b.g[k] - a.g[k]);
          for (int k = 0; k < 6; ++k) o.t[k] = a.t[k] + alpha * (b.t[k] - a.t[k]);
          o.shade = a.shade;
        }
      }
    }
    const auto xfRow = [&](int r) -> const Xform* {  // r relative to row0, clamped to the band
      if (!rs) return frame_setup.xf.data();
      return row_xf.data() + static_cast<std::size_t>(std::clamp(r, 0, rows - 1)) * ns;
    };

    for (int tx = 0; tx < tiles_x; ++tx) {
      const int col0 = tx * kTile, cols = std::min(kTile, W - col0);
      auto& cands = tile_cands[static_cast<std::size_t>(ty) * tiles_x + tx];
      const TileBox& box = tile_boxes[static_cast<std::size_t>(ty) * tiles_x + tx];
      const int single = cands.empty() ? -1 : cullTile(cands, box, setups, nsetups);

      if (cands.empty()) {
        for (int r = 0; r < rows; ++r) {
          std::uint8_t* dst = target.ptr<std::uint8_t>(row0 + r) + col0 * C;
          const float* nz = noiseRow(row0 + r) + col0 * C;
          for (int i = 0; i < cols * C; ++i) dst[i] = toByte(config.background + nz[i]);
          if (blur) std::fill_n(depth.data() + static_cast<std::size_t>(row0 + r) * W + col0, cols, 0.0f);
        }
        continue;
      }

      if (single >= 0) {
        // One surface covers the tile and hides everything else: no visibility tests.
        const Texture& tex = textures[static_cast<std::size_t>(surfaces[static_cast<std::size_t>(single)].texture)];
        for (int r = 0; r < rows; ++r) {
          const Xform& f = xfRow(r)[single];
          const int row = row0 + r;
          const std::size_t base = static_cast<std::size_t>(row + 1) * rays.stride + (col0 + 1);
          SegmentCoords sc;
          segmentCoords(f, rays.x.data() + base, rays.y.data() + base, rays.s2.data() + base, sc);
          SegmentTexels st;
          segmentTexelsFor<C>(tex, sc, st);
          std::uint8_t* dst = target.ptr<std::uint8_t>(row) + col0 * C;
          const float* nz = noiseRow(row) + col0 * C;
          for (int i = 0; i < cols; ++i) writePixel<C>(tex, st, i, f.shade, nz, dst);
          if (blur) std::copy(sc.w, sc.w + cols, depth.data() + static_cast<std::size_t>(row) * W + col0);
        }
        continue;
      }

      // Several surfaces may be seen: nearest per pixel, over the tile and its one-pixel ring (edge detection).
      std::int32_t ids[kRing * kRingPad];
      float wv[kRing * kRingPad];
      float blended[kTile][kTile * C];
      std::uint32_t blend_mask[kTile] = {};
      for (int r = -1; r <= rows; ++r) {
        const std::size_t m = static_cast<std::size_t>(row0 + r + 1) * rays.stride + col0;  // pixel col0 - 1
        segmentVisibility(xfRow(r), cands.data(), cands.size(), rays.x.data() + m, rays.y.data() + m, w_max,
                          ids + (r + 1) * kRingPad, wv + (r + 1) * kRingPad);
      }
      // Pass 1: the centre sample of every pixel. A surface seen by many pixels of a row gets the vectorised
      // set-up; one seen by a few is shaded pixel by pixel (cheaper than the set-up of 16 lanes).
      float val[kTile][kTile * C];
      for (int r = 0; r < rows; ++r) {
        const Xform* xf = xfRow(r);
        const std::size_t base = static_cast<std::size_t>(row0 + r + 1) * rays.stride + (col0 + 1);
        const std::int32_t* id = ids + (r + 1) * kRingPad + 1;  // id[i] is pixel col0 + i; id[-1], id[cols] ring
        float* v = val[r];
        for (const std::uint16_t s : cands) {
          int count = 0;
          for (int i = 0; i < cols; ++i) count += id[i] == s;
          if (count == 0) continue;
          const Xform& f = xf[s];
          const int texture = surfaces[s].texture;
          if (count < kVectorMin) {
            for (int i = 0; i < cols; ++i) {
              if (id[i] == s) shadeAt<C>(f, texture, rays.x[base + i], rays.y[base + i], rays.s2[base + i], v + i * C);
            }
            continue;
          }
          SegmentCoords sc;
          segmentCoords(f, rays.x.data() + base, rays.y.data() + base, rays.s2.data() + base, sc);
          const Texture& tex = textures[static_cast<std::size_t>(texture)];
          SegmentTexels st;
          segmentTexelsFor<C>(tex, sc, st);
          for (int i = 0; i < cols; ++i) {
            if (id[i] == s) pixelValue<C>(tex, st, i, f.shade, v + i * C);
          }
        }
        for (int i = 0; i < cols; ++i) {
          if (id[i] < 0) {
            for (int ch = 0; ch < C; ++ch) v[i * C + ch] = config.background;
          }
        }
      }
      // Pass 2: edge pixels (another surface next to them, and a visible step: within the tile the neighbours'
      // centre values tell) get their coverage from four visibility samples at (+-1/4, +-1/4) px. The centre's
      // surface keeps its centre sample; any other surface seen is shaded once, at the centre of its samples,
      // and weighted by its share (an edge has two surfaces, rarely more).
      if (config.antialias_edges) {
        for (int r = 0; r < rows; ++r) {
          const Xform* xf = xfRow(r);
          const std::size_t base = static_cast<std::size_t>(row0 + r + 1) * rays.stride + (col0 + 1);
          const std::int32_t* id = ids + (r + 1) * kRingPad + 1;
          for (int i = 0; i < cols; ++i) {
            const int nb[4][3] = {{i - 1, r, -1}, {i + 1, r, 1}, {i, r - 1, -kRingPad}, {i, r + 1, kRingPad}};
            bool edge = false;
            for (const auto& q : nb) {
              if (id[i + q[2]] == id[i]) continue;
              if (q[0] < 0 || q[0] >= cols || q[1] < 0 || q[1] >= rows) {
                edge = true;  // the neighbour is in another tile: its value is not known here
                break;
              }
              float step = 0.0f;
              for (int ch = 0; ch < C; ++ch) {
                step = std::max(step, std::abs(val[q[1]][q[0] * C + ch] - val[r][i * C + ch]));
              }
              if (step > kEdgeStep) {
                edge = true;
                break;
              }
            }
            if (!edge) continue;
            const std::size_t m = base + static_cast<std::size_t>(i);
            const float gxx = 0.5f * (rays.x[m + 1] - rays.x[m - 1]);
            const float gxy = 0.5f * (rays.x[m + rays.stride] - rays.x[m - rays.stride]);
            const float gyx = 0.5f * (rays.y[m + 1] - rays.y[m - 1]);
            const float gyy = 0.5f * (rays.y[m + rays.stride] - rays.y[m - rays.stride]);
            static const float kOff[4][2] = {{-0.25f, -0.25f}, {0.25f, -0.25f}, {-0.25f, 0.25f}, {0.25f, 0.25f}};
            float sx[4], sy[4];
            for (int q = 0; q < 4; ++q) {
              sx[q] = rays.x[m] + kOff[q][0] * gxx + kOff[q][1] * gxy;
              sy[q] = rays.y[m] + kOff[q][0] * gyx + kOff[q][1] * gyy;
            }
            std::int32_t sid[4];
            visible4(xf, cands.data(), cands.size(), sx, sy, w_max, sid);
            float acc[3] = {0, 0, 0};
            bool done[4] = {false, false, false, false};
            for (int q = 0; q < 4; ++q) {
              if (done[q]) continue;
              int count = 0;
              float cx = 0.0f, cy = 0.0f;
              for (int q2 = q; q2 < 4; ++q2) {
                if (sid[q2] != sid[q]) continue;
                done[q2] = true;
                cx += sx[q2];
                cy += sy[q2];
                ++count;
              }
              // The colour of each surface seen: this pixel's centre value for its own surface, a neighbour's
              // centre value (one pixel away, inside the tile) for the surface next to it, else a fresh sample.
              const float* src = nullptr;
              if (sid[q] == id[i]) {
                src = val[r] + i * C;
              } else {
                for (const auto& nq : nb) {
                  if (nq[0] >= 0 && nq[0] < cols && nq[1] >= 0 && nq[1] < rows && id[i + nq[2]] == sid[q]) {
                    src = val[nq[1]] + nq[0] * C;
                    break;
                  }
                }
              }
              float sv[3] = {0, 0, 0};
              if (src != nullptr) {
                for (int ch = 0; ch < C; ++ch) sv[ch] = src[ch];
              } else if (sid[q] >= 0) {
                shadeAt<C>(xf[sid[q]], surfaces[static_cast<std::size_t>(sid[q])].texture, cx / count, cy / count,
                           rays.s2[m], sv);
              } else {
                sv[0] = sv[1] = sv[2] = config.background;
              }
              for (int ch = 0; ch < C; ++ch) acc[ch] += 0.25f * static_cast<float>(count) * sv[ch];
            }
            // Written to a copy so that later pixels compare against centre values, not blended ones.
            for (int ch = 0; ch < C; ++ch) blended[r][i * C + ch] = acc[ch];
            blend_mask[r] |= 1u << i;
          }
        }
      }
      // Pass 3: out with noise.
      for (int r = 0; r < rows; ++r) {
        const int row = row0 + r;
        std::uint8_t* dst = target.ptr<std::uint8_t>(row) + col0 * C;
        const float* nz = noiseRow(row) + col0 * C;
        for (int i = 0; i < cols; ++i) {
          const float* v = (blend_mask[r] >> i) & 1u ? blended[r] + i * C : val[r] + i * C;
          for (int ch = 0; ch < C; ++ch) dst[i * C + ch] = toByte(v[ch] + nz[i * C + ch]);
        }
        blend_mask[r] = 0;
        if (blur) {
          const float* w = wv + (r + 1) * kRingPad + 1;
          std::copy(w, w + cols, depth.data() + static_cast<std::size_t>(row) * W + col0);
        }
      }
    }
  }

  if (blur) {
    // Motion blur in the image: each pixel averages the sharp image along the path its scene point travels
    // during the exposure (first order in the camera's velocity and angular velocity at the row's time).
    cv::Mat& dest = stream ? native : out;
    dest.create(H, W, C == 1 ? CV_8UC1 : CV_8UC3);
    row_motion.resize(static_cast<std::size_t>(H));
    for (int r = 0; r < H; r += 8) {
      const Motion mo = motionAt(traj, rowTime(time, r));
      for (int k = r; k < std::min(H, r + 8); ++k) row_motion[static_cast<std::size_t>(k)] = mo;
    }
    if (config.reference_effects) blurReference<C>(noise_offset, dest);
    else blurFast<C>(noise_offset, dest);
  }
  if (stream) {
    // The drone streams its bottom camera's small image upscaled to the video size.
    cv::resize(native, out, cv::Size(config.stream_width, config.stream_height), 0, 0, cv::INTER_LINEAR);
  }
}

namespace {

// The image path of the scene point seen at a pixel over the exposure, in pixels, and the number of samples
// along it. The scene point moves by Xdot = -v - omega x X relative to the camera; its normalised image point by
// (Xdot_xy - x Xdot_z) / Z; the pixel by the local inverse of the ray map's Jacobian (central differences: the
// distortion's Jacobian at this pixel). Samples: the midpoints of n equal parts of the path (the midpoint rule
// for the exposure's box average), at most 1.5 px apart (bilinear sampling smooths between them) and at most 32.
// This form is the reference's (blurReference); blurFast computes the same path rearranged (blurPathFast).
struct BlurPath {
  float dx, dy;
  int n;
};

ARDRONE_NAV_HOT BlurPath blurPath(const float* rx, const float* ry, std::size_t m, std::size_t stride, float w,
                                  const Motion& mo, float exposure) {
  const float vx = mo.v.x(), vy = mo.v.y(), vz = mo.v.z();
  const float wx = mo.w.x(), wy = mo.w.y(), wz = mo.w.z();
  const float x = rx[m], y = ry[m];
  const float z = w > 1e-4f ? 1.0f / w : 1e4f;
  const float X = x * z, Y = y * z;
  const float xd = -vx - (wy * z - wz * Y), yd = -vy - (wz * X - wx * z), zd = -vz - (wx * Y - wy * X);
  const float ux = (xd - x * zd) / z * exposure, uy = (yd - y * zd) / z * exposure;
  const float a = 0.5f * (rx[m + 1] - rx[m - 1]), b = 0.5f * (rx[m + stride] - rx[m - stride]);
  const float c = 0.5f * (ry[m + 1] - ry[m - 1]), d = 0.5f * (ry[m + stride] - ry[m - stride]);
  const float det = a * d - b * c;
  BlurPath p;
  p.dx = (d * ux - b * uy) / det;
  p.dy = (a * uy - c * ux) / det;
  const float len = std::sqrt(p.dx * p.dx + p.dy * p.dy);
  p.n = len < 0.25f ? 1 : static_cast<int>(std::min(std::trunc(std::min(len * (1.0f / 1.5f), 64.0f)) + 1.0f, 32.0f));
  return p;
}

// blurPath as blurFast's SSE2 lanes compute it (their scalar twin, for the row's last W % 4 pixels and targets
// without SSE2): the image motion is w (x vz - vx, y vz - vy) plus the rotation's part, which does not depend on
// depth, and the pixel's inverse Jacobian (pix) is kept, so there is no division.
ARDRONE_NAV_HOT BlurPath blurPathFast(float x, float y, float w, const float* pix, const Motion& mo, float exposure) {
  const float vx = mo.v.x(), vy = mo.v.y(), vz = mo.v.z();
  const float wx = mo.w.x(), wy = mo.w.y(), wz = mo.w.z();
  const float we = std::max(w, 1e-4f) * exposure, xy = x * y;
  const float rot_x = wx * xy - wy * (1.0f + x * x) + wz * y;
  const float rot_y = wx * (1.0f + y * y) - wy * xy - wz * x;
  const float ux = we * (x * vz - vx) + rot_x * exposure, uy = we * (y * vz - vy) + rot_y * exposure;
  BlurPath p;
  p.dx = pix[0] * ux + pix[1] * uy;
  p.dy = pix[2] * ux + pix[3] * uy;
  const float len = std::sqrt(p.dx * p.dx + p.dy * p.dy);
  p.n = len < 0.25f ? 1 : static_cast<int>(std::min(std::trunc(std::min(len * (1.0f / 1.5f), 64.0f)) + 1.0f, 32.0f));
  return p;
}

// One pixel of the fast blur, scalar (BGR, the row's last W % 4 pixels, targets without SSE2): the samples at
// the path's midpoints, bilinear in fixed point (weights in 1/256, sums in 1/32768 grey level), as blurFast's
// SSE2 lanes do.
template <int C>
ARDRONE_NAV_HOT void blurPixelFixed(const std::uint8_t* img, std::size_t sstep, int W, int H, int col, int row,
                                    float dx, float dy, int n, const float* nz, std::uint8_t* dst) {
  std::uint32_t acc[C] = {};
  const float step = 1.0f / static_cast<float>(n);
  const float xmax = static_cast<float>(W) - 1.001f, ymax = static_cast<float>(H) - 1.001f;
  for (int k = 0; k < n; ++k) {
    const float f = (static_cast<float>(k) + 0.5f) * step - 0.5f;
    const float sx = std::clamp(static_cast<float>(col) + f * dx, 0.0f, xmax);
    const float sy = std::clamp(static_cast<float>(row) + f * dy, 0.0f, ymax);
    const int x0 = static_cast<int>(sx), y0 = static_cast<int>(sy);
    const auto fx = static_cast<std::uint32_t>((sx - static_cast<float>(x0)) * 256.0f + 0.5f);
    const auto fy = static_cast<std::uint32_t>((sy - static_cast<float>(y0)) * 256.0f + 0.5f);
    const std::uint8_t* p0 = img + static_cast<std::size_t>(y0) * sstep + static_cast<std::size_t>(x0) * C;
    const std::uint8_t* p1 = p0 + sstep;
    for (int ch = 0; ch < C; ++ch) {
      const std::uint32_t top = (p0[ch] * (256u - fx) + p0[ch + C] * fx) >> 1;
      const std::uint32_t bot = (p1[ch] * (256u - fx) + p1[ch + C] * fx) >> 1;
      acc[ch] += top * (256u - fy) + bot * fy;
    }
  }
  for (int ch = 0; ch < C; ++ch) {
    dst[ch] = toByte(static_cast<float>(acc[ch]) * (1.0f / 32768.0f) / static_cast<float>(n) + nz[ch]);
  }
}

// The 2x2 neighbourhood of every pixel of a grey image in one word: bytes (x, y), (x+1, y), (x, y+1),
// (x+1, y+1), the last column and row repeated; so a bilinear sample is one load (and one gather lane).
void buildQuads(const cv::Mat& grey, std::vector<std::uint32_t>& quad) {
  const int W = grey.cols, H = grey.rows;
  quad.resize(static_cast<std::size_t>(W) * H);
  for (int y = 0; y < H; ++y) {
    const std::uint8_t* r0 = grey.ptr<std::uint8_t>(y);
    const std::uint8_t* r1 = grey.ptr<std::uint8_t>(std::min(y + 1, H - 1));
    std::uint32_t* q = quad.data() + static_cast<std::size_t>(y) * W;
    int x = 0;
#if defined(__SSE2__)
    for (; x + 17 <= W; x += 16) {
      const __m128i a0 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r0 + x));
      const __m128i a1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r0 + x + 1));
      const __m128i b0 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r1 + x));
      const __m128i b1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(r1 + x + 1));
      const __m128i top_lo = _mm_unpacklo_epi8(a0, a1), top_hi = _mm_unpackhi_epi8(a0, a1);
      const __m128i bot_lo = _mm_unpacklo_epi8(b0, b1), bot_hi = _mm_unpackhi_epi8(b0, b1);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(q + x), _mm_unpacklo_epi16(top_lo, bot_lo));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(q + x + 4), _mm_unpackhi_epi16(top_lo, bot_lo));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(q + x + 8), _mm_unpacklo_epi16(top_hi, bot_hi));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(q + x + 12), _mm_unpackhi_epi16(top_hi, bot_hi));
    }
#endif
    for (; x < W; ++x) {
      const int x1 = std::min(x + 1, W - 1);
      q[x] = static_cast<std::uint32_t>(r0[x]) | (static_cast<std::uint32_t>(r0[x1]) << 8) |
             (static_cast<std::uint32_t>(r1[x]) << 16) | (static_cast<std::uint32_t>(r1[x1]) << 24);
    }
  }
}

#if defined(ARDRONE_NAV_AVX2_DISPATCH)
// blurFast's grey sampling eight pixels at a time, with AVX2 gathers from the quad image: the same arithmetic as
// its SSE2 lanes (no FMA, so the same rounding). Returns the first column it did not do.
__attribute__((target("avx2"))) int blurRowGreyAvx2(const std::uint32_t* quad, int W, int H, int row,
                                                    const float* bdx, const float* bdy, const float* bn,
                                                    const float* nz, std::uint8_t* dst) {
  const __m256 xmax = _mm256_set1_ps(static_cast<float>(W) - 1.001f);
  const __m256 ymax = _mm256_set1_ps(static_cast<float>(H) - 1.001f);
  const __m256 zero = _mm256_setzero_ps(), half = _mm256_set1_ps(0.5f), k256 = _mm256_set1_ps(256.0f);
  const __m256 vw = _mm256_set1_ps(static_cast<float>(W)), vrow = _mm256_set1_ps(static_cast<float>(row));
  const __m256i mask8 = _mm256_set1_epi32(0x00FF00FF), w256 = _mm256_set1_epi32(256);
  const __m256i w256x2 = _mm256_set1_epi16(256);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  int col = 0;
  for (; col + 8 <= W; col += 8) {
    const __m256 dx = _mm256_loadu_ps(bdx + col), dy = _mm256_loadu_ps(bdy + col);
    const __m256 nf = _mm256_loadu_ps(bn + col);
    const __m256i ni = _mm256_cvttps_epi32(nf);
    const __m256 step = _mm256_div_ps(_mm256_set1_ps(1.0f), nf);
    const __m256 vcol = _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(col), lane));
    alignas(32) float lanes[8];
    _mm256_store_ps(lanes, nf);
    float nmax = lanes[0];
    for (int l = 1; l < 8; ++l) nmax = std::max(nmax, lanes[l]);
    __m256i acc = _mm256_setzero_si256();
    for (int k = 0; k < static_cast<int>(nmax); ++k) {
      const __m256 f = _mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(static_cast<float>(k) + 0.5f), step), half);
      const __m256 sx = _mm256_min_ps(_mm256_max_ps(_mm256_add_ps(vcol, _mm256_mul_ps(f, dx)), zero), xmax);
      const __m256 sy = _mm256_min_ps(_mm256_max_ps(_mm256_add_ps(vrow, _mm256_mul_ps(f, dy)), zero), ymax);
      const __m256 x0 = _mm256_cvtepi32_ps(_mm256_cvttps_epi32(sx)), y0 = _mm256_cvtepi32_ps(_mm256_cvttps_epi32(sy));
      const __m256i fx = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(sx, x0), k256), half));
      const __m256i fy = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(sy, y0), k256), half));
      const __m256i idx = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(y0, vw), x0));
      const __m256i qv = _mm256_i32gather_epi32(reinterpret_cast<const int*>(quad), idx, 4);
      const __m256i left = _mm256_and_si256(qv, mask8), right = _mm256_and_si256(_mm256_srli_epi32(qv, 8), mask8);
      const __m256i wxr = _mm256_or_si256(fx, _mm256_slli_epi32(fx, 16));
      const __m256i wxl = _mm256_sub_epi16(w256x2, wxr);
      const __m256i rows =
          _mm256_srli_epi16(_mm256_add_epi16(_mm256_mullo_epi16(left, wxl), _mm256_mullo_epi16(right, wxr)), 1);
      const __m256i wy = _mm256_or_si256(_mm256_sub_epi32(w256, fy), _mm256_slli_epi32(fy, 16));
      const __m256i v = _mm256_madd_epi16(rows, wy);
      acc = _mm256_add_epi32(acc, _mm256_and_si256(v, _mm256_cmpgt_epi32(ni, _mm256_set1_epi32(k))));
    }
    __m256 val = _mm256_div_ps(_mm256_mul_ps(_mm256_cvtepi32_ps(acc), _mm256_set1_ps(1.0f / 32768.0f)), nf);
    val = _mm256_add_ps(val, _mm256_loadu_ps(nz + col));
    val = _mm256_add_ps(_mm256_min_ps(_mm256_max_ps(val, zero), _mm256_set1_ps(255.0f)), half);
    const __m256i ints = _mm256_cvttps_epi32(val);
    const __m128i lo = _mm256_castsi256_si128(ints), hi = _mm256_extracti128_si256(ints, 1);
    const __m128i words = _mm_packs_epi32(lo, hi);
    const __m128i bytes = _mm_packus_epi16(words, words);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst + col), bytes);
  }
  return col;
}

bool haveAvx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
#endif

}  // namespace

// The fast blur: per row, the paths of all pixels (four at a time with SSE2), then the samples of eight (AVX2,
// when the CPU has it) or four (SSE2) neighbouring pixels in the lanes, each lane stopping at its own sample
// count, so the samples are those of one pixel at a time; grey samples are one load (a gather lane) from the quad
// image and bilinear in 16-bit fixed point. The same samples as blurReference up to float rounding of the paths;
// the bilinear weights are rounded to 1/256 (test: FastEffectsMatchTheReference).
template <int C>
void CameraRenderer::Impl::blurFast(std::size_t noise_offset, cv::Mat& dest) {
  const int W = rays.w, H = rays.h;
  const float exposure = 2.0f * static_cast<float>(0.5 * config.exposure_time);
  const std::size_t stride = static_cast<std::size_t>(rays.stride);
  const float* rx = rays.x.data();
  const float* ry = rays.y.data();
  const std::uint8_t* img = sharp.data;
  const std::size_t sstep = sharp.step;
  blur_dx.resize(static_cast<std::size_t>(W) + 4);
  blur_dy.resize(static_cast<std::size_t>(W) + 4);
  blur_n.resize(static_cast<std::size_t>(W) + 4);
  if constexpr (C == 1) buildQuads(sharp, blur_quad);
  if (pix_xx.empty()) {
    const std::size_t n = static_cast<std::size_t>(W) * H;
    pix_xx.resize(n);
    pix_xy.resize(n);
    pix_yx.resize(n);
    pix_yy.resize(n);
    for (int row = 0; row < H; ++row) {
      for (int col = 0; col < W; ++col) {
        const std::size_t m = static_cast<std::size_t>(row + 1) * stride + static_cast<std::size_t>(col + 1);
        const float a = 0.5f * (rx[m + 1] - rx[m - 1]), b = 0.5f * (rx[m + stride] - rx[m - stride]);
        const float c = 0.5f * (ry[m + 1] - ry[m - 1]), d = 0.5f * (ry[m + stride] - ry[m - stride]);
        const float det = a * d - b * c;
        const std::size_t i = static_cast<std::size_t>(row) * W + static_cast<std::size_t>(col);
        pix_xx[i] = d / det;
        pix_xy[i] = -b / det;
        pix_yx[i] = -c / det;
        pix_yy[i] = a / det;
      }
    }
  }
  [[maybe_unused]] const std::uint32_t* quad = blur_quad.data();  // grey: the SIMD lanes sample it
  for (int row = 0; row < H; ++row) {
    const Motion& mo = row_motion[static_cast<std::size_t>(row)];
    std::uint8_t* dst = dest.ptr<std::uint8_t>(row);
    const float* nz = config.noise_sigma > 0.0
                          ? noise.data() + ((noise_offset + static_cast<std::size_t>(row) * W * C) & (kNoiseSize - 1))
                          : zeros.data();
    const float* wrow = depth.data() + static_cast<std::size_t>(row) * W;
    const std::size_t mrow = static_cast<std::size_t>(row + 1) * stride + 1;  // pixel (row, 0) in the ray map
    int col = 0;
#if defined(__SSE2__)
    {
      // blurPathFast, four pixels at a time.
      const __m128 vx = _mm_set1_ps(mo.v.x()), vy = _mm_set1_ps(mo.v.y()), vz = _mm_set1_ps(mo.v.z());
      const __m128 wx = _mm_set1_ps(mo.w.x()), wy = _mm_set1_ps(mo.w.y()), wz = _mm_set1_ps(mo.w.z());
      const __m128 one = _mm_set1_ps(1.0f), eps = _mm_set1_ps(1e-4f), vexp = _mm_set1_ps(exposure);
      const std::size_t prow = static_cast<std::size_t>(row) * W;
      for (; col + 4 <= W; col += 4) {
        const std::size_t m = mrow + static_cast<std::size_t>(col), pm = prow + static_cast<std::size_t>(col);
        const __m128 x = _mm_loadu_ps(rx + m), y = _mm_loadu_ps(ry + m);
        const __m128 w = _mm_mul_ps(_mm_max_ps(_mm_loadu_ps(wrow + col), eps), vexp);
        const __m128 xy = _mm_mul_ps(x, y);
        // ux = w (x vz - vx) + wx x y - wy (1 + x^2) + wz y;  uy = w (y vz - vy) + wx (1 + y^2) - wy x y - wz x
        const __m128 xx1 = _mm_add_ps(one, _mm_mul_ps(x, x)), yy1 = _mm_add_ps(one, _mm_mul_ps(y, y));
        const __m128 rot_x = _mm_add_ps(_mm_sub_ps(_mm_mul_ps(wx, xy), _mm_mul_ps(wy, xx1)), _mm_mul_ps(wz, y));
        const __m128 rot_y = _mm_sub_ps(_mm_sub_ps(_mm_mul_ps(wx, yy1), _mm_mul_ps(wy, xy)), _mm_mul_ps(wz, x));
        const __m128 ux = _mm_add_ps(_mm_mul_ps(w, _mm_sub_ps(_mm_mul_ps(x, vz), vx)), _mm_mul_ps(rot_x, vexp));
        const __m128 uy = _mm_add_ps(_mm_mul_ps(w, _mm_sub_ps(_mm_mul_ps(y, vz), vy)), _mm_mul_ps(rot_y, vexp));
        const __m128 dx = _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(pix_xx.data() + pm), ux),
                                     _mm_mul_ps(_mm_loadu_ps(pix_xy.data() + pm), uy));
        const __m128 dy = _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(pix_yx.data() + pm), ux),
                                     _mm_mul_ps(_mm_loadu_ps(pix_yy.data() + pm), uy));
        const __m128 len = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)));
        const __m128 q = _mm_min_ps(_mm_mul_ps(len, _mm_set1_ps(1.0f / 1.5f)), _mm_set1_ps(64.0f));
        __m128 n = _mm_min_ps(_mm_add_ps(_mm_cvtepi32_ps(_mm_cvttps_epi32(q)), one), _mm_set1_ps(32.0f));
        const __m128 short_path = _mm_cmplt_ps(len, _mm_set1_ps(0.25f));
        n = _mm_or_ps(_mm_and_ps(short_path, one), _mm_andnot_ps(short_path, n));
        _mm_storeu_ps(blur_dx.data() + col, dx);
        _mm_storeu_ps(blur_dy.data() + col, dy);
        _mm_storeu_ps(blur_n.data() + col, n);
      }
    }
#endif
    for (; col < W; ++col) {
      const std::size_t m = mrow + static_cast<std::size_t>(col), pm = static_cast<std::size_t>(row) * W + col;
      const float pix[4] = {pix_xx[pm], pix_xy[pm], pix_yx[pm], pix_yy[pm]};
      const BlurPath p = blurPathFast(rx[m], ry[m], wrow[col], pix, mo, exposure);
      blur_dx[static_cast<std::size_t>(col)] = p.dx;
      blur_dy[static_cast<std::size_t>(col)] = p.dy;
      blur_n[static_cast<std::size_t>(col)] = static_cast<float>(p.n);
    }

    col = 0;
#if defined(ARDRONE_NAV_AVX2_DISPATCH)
    if constexpr (C == 1) {
      if (haveAvx2()) {
        col = blurRowGreyAvx2(quad, W, H, row, blur_dx.data(), blur_dy.data(), blur_n.data(), nz, dst);
      }
    }
#endif
#if defined(__SSE2__)
    if constexpr (C == 1) {
      const __m128 xmax = _mm_set1_ps(static_cast<float>(W) - 1.001f);
      const __m128 ymax = _mm_set1_ps(static_cast<float>(H) - 1.001f);
      const __m128 zero = _mm_setzero_ps(), half = _mm_set1_ps(0.5f), k256 = _mm_set1_ps(256.0f);
      const __m128 vw = _mm_set1_ps(static_cast<float>(W)), vrow = _mm_set1_ps(static_cast<float>(row));
      const __m128i mask8 = _mm_set1_epi32(0x00FF00FF), w256 = _mm_set1_epi32(256);
      const __m128i w256x2 = _mm_set1_epi16(256);
      for (; col + 4 <= W; col += 4) {
        const __m128 dx = _mm_loadu_ps(blur_dx.data() + col), dy = _mm_loadu_ps(blur_dy.data() + col);
        const __m128 nf = _mm_loadu_ps(blur_n.data() + col);
        const __m128i ni = _mm_cvttps_epi32(nf);
        const __m128 step = _mm_div_ps(_mm_set1_ps(1.0f), nf);
        const __m128 vcol = _mm_cvtepi32_ps(_mm_setr_epi32(col, col + 1, col + 2, col + 3));
        alignas(16) float nmax_lanes[4];
        _mm_store_ps(nmax_lanes, nf);
        const int nmax = static_cast<int>(std::max(std::max(nmax_lanes[0], nmax_lanes[1]),
                                                   std::max(nmax_lanes[2], nmax_lanes[3])));
        __m128i acc = _mm_setzero_si128();
        for (int k = 0; k < nmax; ++k) {
          const __m128 f = _mm_sub_ps(_mm_mul_ps(_mm_set1_ps(static_cast<float>(k) + 0.5f), step), half);
          const __m128 sx = _mm_min_ps(_mm_max_ps(_mm_add_ps(vcol, _mm_mul_ps(f, dx)), zero), xmax);
          const __m128 sy = _mm_min_ps(_mm_max_ps(_mm_add_ps(vrow, _mm_mul_ps(f, dy)), zero), ymax);
          const __m128 x0 = _mm_cvtepi32_ps(_mm_cvttps_epi32(sx)), y0 = _mm_cvtepi32_ps(_mm_cvttps_epi32(sy));
          const __m128i fx = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(_mm_sub_ps(sx, x0), k256), half));
          const __m128i fy = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(_mm_sub_ps(sy, y0), k256), half));
          alignas(16) std::int32_t off[4];
          _mm_store_si128(reinterpret_cast<__m128i*>(off), _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(y0, vw), x0)));
          const __m128i qv = _mm_setr_epi32(static_cast<int>(quad[off[0]]), static_cast<int>(quad[off[1]]),
                                            static_cast<int>(quad[off[2]]), static_cast<int>(quad[off[3]]));
          // 16-bit lanes: the left texels of both rows, then the right ones; weights 256 - fx and fx in both.
          const __m128i left = _mm_and_si128(qv, mask8), right = _mm_and_si128(_mm_srli_epi32(qv, 8), mask8);
          const __m128i wxr = _mm_or_si128(fx, _mm_slli_epi32(fx, 16));
          const __m128i wxl = _mm_sub_epi16(w256x2, wxr);
          // Each row's interpolation (<= 255 * 256), halved so that the signed 16-bit multiply-add takes it.
          const __m128i rows = _mm_srli_epi16(
              _mm_add_epi16(_mm_mullo_epi16(left, wxl), _mm_mullo_epi16(right, wxr)), 1);
          const __m128i wy = _mm_or_si128(_mm_sub_epi32(w256, fy), _mm_slli_epi32(fy, 16));
          const __m128i v = _mm_madd_epi16(rows, wy);  // top * (256 - fy) + bottom * fy
          acc = _mm_add_epi32(acc, _mm_and_si128(v, _mm_cmplt_epi32(_mm_set1_epi32(k), ni)));
        }
        __m128 val = _mm_div_ps(_mm_mul_ps(_mm_cvtepi32_ps(acc), _mm_set1_ps(1.0f / 32768.0f)), nf);
        val = _mm_add_ps(val, _mm_loadu_ps(nz + col));
        val = _mm_add_ps(_mm_min_ps(_mm_max_ps(val, zero), _mm_set1_ps(255.0f)), half);
        const __m128i bytes = _mm_cvttps_epi32(val);
        const __m128i packed = _mm_packus_epi16(_mm_packs_epi32(bytes, bytes), bytes);
        const std::int32_t four = _mm_cvtsi128_si32(packed);
        std::memcpy(dst + col, &four, sizeof four);
      }
    }
#endif
    for (; col < W; ++col) {
      const auto c = static_cast<std::size_t>(col);
      blurPixelFixed<C>(img, sstep, W, H, col, row, blur_dx[c], blur_dy[c], static_cast<int>(blur_n[c]), nz + c * C,
                        dst + c * C);
    }
  }
}

// The reference blur, the straightforward loop the fast one is checked against (config.reference_effects, for
// tests): one pixel at a time, float bilinear samples.
template <int C>
void CameraRenderer::Impl::blurReference(std::size_t noise_offset, cv::Mat& dest) const {
  const int W = rays.w, H = rays.h;
  const float exposure = 2.0f * static_cast<float>(0.5 * config.exposure_time);
  const std::size_t stride = static_cast<std::size_t>(rays.stride);
  for (int row = 0; row < H; ++row) {
    const Motion& mo = row_motion[static_cast<std::size_t>(row)];
    std::uint8_t* dst = dest.ptr<std::uint8_t>(row);
    const float* nz = config.noise_sigma > 0.0
                          ? noise.data() + ((noise_offset + static_cast<std::size_t>(row) * W * C) & (kNoiseSize - 1))
                          : zeros.data();
    for (int col = 0; col < W; ++col) {
      const std::size_t m = static_cast<std::size_t>(row + 1) * stride + (col + 1);
      const BlurPath p = blurPath(rays.x.data(), rays.y.data(), m, stride,
                                  depth[static_cast<std::size_t>(row) * W + col], mo, exposure);
      const int n = p.n;
      const float step = 1.0f / static_cast<float>(n);
      float acc[3] = {0, 0, 0};
      const std::uint8_t* img = sharp.data;
      const std::size_t sstep = sharp.step;
      for (int k = 0; k < n; ++k) {
        const float f = (static_cast<float>(k) + 0.5f) * step - 0.5f;
        // Clamped into [0, W - 1.001] so that the right and lower neighbours exist (edge pixels repeat).
        const float sx = std::clamp(col + f * p.dx, 0.0f, W - 1.001f);
        const float sy = std::clamp(row + f * p.dy, 0.0f, H - 1.001f);
        const int x0 = static_cast<int>(sx), y0 = static_cast<int>(sy);
        const float fx = sx - static_cast<float>(x0), fy = sy - static_cast<float>(y0);
        const std::uint8_t* p0 = img + static_cast<std::size_t>(y0) * sstep + static_cast<std::size_t>(x0) * C;
        const std::uint8_t* p1 = p0 + sstep;
        for (int ch = 0; ch < C; ++ch) {
          const float top = p0[ch] + fx * (p0[ch + C] - p0[ch]);
          const float bot = p1[ch] + fx * (p1[ch + C] - p1[ch]);
          acc[ch] += top + fy * (bot - top);
        }
      }
      for (int ch = 0; ch < C; ++ch) dst[col * C + ch] = toByte(acc[ch] / n + nz[col * C + ch]);
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------

Eigen::Vector2d CameraIntrinsics::distort(const Eigen::Vector2d& p) const {
  double xd, yd;
  plumbBob(*this, p.x(), p.y(), xd, yd, nullptr);
  return Eigen::Vector2d(xd, yd);
}

Eigen::Vector2d CameraIntrinsics::project(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d d = distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
}

CameraRendererConfig CameraRendererConfig::ardroneFront() {
  CameraRendererConfig c;
  // Optical axes in the body frame: z_opt = x_body (forward), x_opt = -y_body (right), y_opt = -z_body (down).
  Eigen::Matrix3d r;
  r.col(0) = -Eigen::Vector3d::UnitY();
  r.col(1) = -Eigen::Vector3d::UnitZ();
  r.col(2) = Eigen::Vector3d::UnitX();
  c.body_from_camera = Eigen::Isometry3d::Identity();
  c.body_from_camera.linear() = r;
  c.body_from_camera.translation() = Eigen::Vector3d(0.21, 0.0, 0.0);
  return c;
}

CameraRendererConfig CameraRendererConfig::ardroneBottom() {
  CameraRendererConfig c;
  c.intrinsics.width = 320;
  c.intrinsics.height = 180;
  c.intrinsics.fx = c.intrinsics.fy = 350.0;  // 700 px at the streamed 640x360 (ardrone_autonomy, IRLL, USMA fits)
  c.intrinsics.cx = 160.0;
  c.intrinsics.cy = 90.0;
  c.intrinsics.k1 = 0.018;  // ardrone_autonomy's bottom fit; scale-free in normalised coordinates
  c.intrinsics.k2 = 0.052;
  c.intrinsics.p1 = c.intrinsics.p2 = c.intrinsics.k3 = 0.0;
  // Looking down: z_opt = -z_body, image top towards the nose: y_opt = -x_body, x_opt = -y_body.
  Eigen::Matrix3d r;
  r.col(0) = -Eigen::Vector3d::UnitY();
  r.col(1) = -Eigen::Vector3d::UnitX();
  r.col(2) = -Eigen::Vector3d::UnitZ();
  c.body_from_camera = Eigen::Isometry3d::Identity();
  c.body_from_camera.linear() = r;
  c.body_from_camera.translation() = Eigen::Vector3d(0.0, -0.02, 0.0);  // ardrone_autonomy's TF
  c.stream_width = 640;
  c.stream_height = 360;
  return c;
}

std::string CameraRenderer::validate(const CameraRendererConfig& config) {
  const CameraIntrinsics& k = config.intrinsics;
  std::ostringstream os;
  if (k.width < 2 || k.height < 2 || k.width > 8192 || k.height > 8192) {
    os << "image size " << k.width << "x" << k.height << " outside 2..8192";
  } else if (!(k.fx > 0.0) || !(k.fy > 0.0)) {
    os << "focal lengths must be positive (fx " << k.fx << ", fy " << k.fy << ")";
  } else if (!std::isfinite(k.cx) || !std::isfinite(k.cy) || !std::isfinite(k.k1) || !std::isfinite(k.k2) ||
             !std::isfinite(k.k3) || !std::isfinite(k.p1) || !std::isfinite(k.p2)) {
    os << "principal point and distortion coefficients must be finite";
  } else if ((config.stream_width > 0) != (config.stream_height > 0) || config.stream_width < 0 ||
             config.stream_height < 0) {
    os << "stream size " << config.stream_width << "x" << config.stream_height << ": give both or neither";
  } else if (!(config.noise_sigma >= 0.0) || !(config.readout_time >= 0.0) || !(config.exposure_time >= 0.0)) {
    os << "noise_sigma, readout_time and exposure_time must not be negative";
  } else if (!(config.near_clip > 0.0)) {
    os << "near_clip must be positive";
  } else if (!config.body_from_camera.linear().isUnitary(1e-6)) {
    os << "body_from_camera must be a rigid transform";
  } else {
    RayMap map;
    return buildRayMap(k, map);
  }
  return os.str();
}

CameraRenderer::CameraRenderer(const World& world, CameraRendererConfig config) : impl_(std::make_unique<Impl>()) {
  const std::string err = validate(config);
  if (!err.empty()) throw std::invalid_argument("CameraRenderer: " + err);
  impl_->config = std::move(config);
  impl_->build(world);
}

CameraRenderer::~CameraRenderer() = default;
CameraRenderer::CameraRenderer(CameraRenderer&&) noexcept = default;
CameraRenderer& CameraRenderer::operator=(CameraRenderer&&) noexcept = default;

void CameraRenderer::renderGrey(const Eigen::Isometry3d& pose, double time, cv::Mat& out) {
  impl_->render<1>([&pose](double) { return pose; }, time, false, out);
}

void CameraRenderer::renderBgr(const Eigen::Isometry3d& pose, double time, cv::Mat& out) {
  impl_->render<3>([&pose](double) { return pose; }, time, false, out);
}

void CameraRenderer::renderGrey(const CameraTrajectory& trajectory, double time, cv::Mat& out) {
  impl_->render<1>(trajectory, time, true, out);
}

void CameraRenderer::renderBgr(const CameraTrajectory& trajectory, double time, cv::Mat& out) {
  impl_->render<3>(trajectory, time, true, out);
}

Eigen::Isometry3d CameraRenderer::cameraPose(const Eigen::Isometry3d& world_from_body) const {
  return world_from_body * impl_->config.body_from_camera;
}

const Eigen::Isometry3d& CameraRenderer::bodyFromCamera() const { return impl_->config.body_from_camera; }

const CameraRendererConfig& CameraRenderer::config() const { return impl_->config; }

CameraTrajectory CameraRenderer::trajectoryFromTruth(const DroneTruth& truth,
                                                     const Eigen::Isometry3d& body_from_camera) {
  return [truth, body_from_camera](double t) {
    const double dt = t - truth.time;
    Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
    body.translation() = truth.position + truth.velocity * dt;
    const Eigen::Vector3d rot = truth.angular_velocity * dt;  // body frame: right-multiplied
    const double angle = rot.norm();
    const Eigen::Quaterniond dq =
        angle > 1e-12 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, rot / angle)) : Eigen::Quaterniond::Identity();
    body.linear() = (truth.orientation * dq).normalized().toRotationMatrix();
    return body * body_from_camera;
  };
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
