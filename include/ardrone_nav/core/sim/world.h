/**
 * @file world.h
 * @brief The simulated world: textured rectangles and boxes with named materials, loaded from a YAML file under
 * worlds/, and the geometric queries the simulated sensors need (floor height, texture quality, ray casts).
 *
 * Frames: the world frame is `map` (REP 103): x forward at the start heading, y left, z up, metres; the floor is
 * normally z = 0. The file format is documented field by field in docs/simulator-world.md.
 *
 * Every surface is a planar rectangle `corner + a*u + b*v` with (a, b) in [0, 1]^2. Its texture is mapped like an
 * OpenGL texture: u runs along the image's rows (left to right), v along its columns from the bottom row up, and
 * the side you see the image the right way round from is the side the normal `u x v` points to.
 */
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace sim {

/// What is wrong with a world file.
enum class WorldErrorCode {
  FileUnreadable,     ///< the world file cannot be opened
  Syntax,             ///< not valid YAML
  MissingField,       ///< a required field is absent
  UnknownField,       ///< a field this format does not have (usually a typo)
  BadValue,           ///< a field of the wrong type, size or range
  DuplicateName,      ///< two materials (or two surfaces) with one name
  UnknownMaterial,    ///< a surface names a material that is not defined
  UnknownVariable,    ///< a texture path uses ${name} with no value for name
  TextureMissing,     ///< a texture file does not exist
  TextureUnreadable,  ///< a texture file exists but is not an image OpenCV can read
};

/**
 * @brief A world-loading error. `message` is complete and ready to print: it names the file, the line, the YAML
 * path of the field and what is wrong, e.g. "worlds/room.yaml:23: boxes[2].size: expected 3 positive numbers".
 */
struct WorldError {
  WorldErrorCode code = WorldErrorCode::BadValue;
  std::string file;     ///< the world file as given to the loader (or the name given for a string)
  int line = 0;         ///< 1-based line of the offending node; 0 when not known (e.g. an unreadable file)
  std::string path;     ///< YAML path of the field, e.g. "boxes[2].size"; empty for file-level errors
  std::string message;  ///< "file:line: path: what"
};

/// How a texture image is laid on a surface.
enum class TextureRotation {
  None,     ///< image rows along the surface's u edge
  Quarter,  ///< a random multiple of 90 degrees per surface (boards, tiles: keeps their directions plausible)
  Any,      ///< a random angle per surface (isotropic textures: plaster, fabric)
};

/**
 * @brief A named surface appearance: a photographic texture (tiled or stretched once over the surface), or a
 * flat colour with a little noise (a poorly textured surface such as white paint).
 */
struct Material {
  std::string name;
  /// The texture, CV_8UC3 BGR as read; empty for a flat-colour material (the loader then synthesises `image` from
  /// colour and noise, so a renderer only ever sees images).
  cv::Mat image;
  std::string texture_path;  ///< resolved file path of the texture; empty for flat-colour materials
  std::string package;       ///< Debian package the texture comes from (for messages and docs); may be empty
  bool fit = false;          ///< true: the image is stretched once over each surface (posters); false: tiled
  Eigen::Vector2d tile = Eigen::Vector2d(1.0, 1.0);  ///< m: size of one repeat of the image along u and v (tiled)
  bool random_offset = false;                         ///< tiled: shift the tiling by a random amount per surface
  TextureRotation random_rotation = TextureRotation::None;  ///< tiled: rotate the tiling per surface
  double brightness = 1.0;  ///< multiplies the texture (0..1; lighting is applied on top)
  /// 0 (featureless) .. 1 (richly textured): what the bottom camera's optical flow sees on this material. Computed
  /// from the image's gradients when the file does not give it.
  double texture_quality = 1.0;
  bool flat = false;                               ///< a synthesised flat-colour material
  Eigen::Vector3d colour = Eigen::Vector3d::Zero();  ///< flat: R, G, B in 0..255
  double noise = 0.0;                              ///< flat: standard deviation of its blotchy noise, grey levels
};

/// One textured rectangle of the world (a plane from the file or a face of a box).
struct Surface {
  std::string name;  ///< "floor", or "<box name>.<face>" for box faces
  Eigen::Vector3d corner = Eigen::Vector3d::Zero();  ///< m, world frame: the (a, b) = (0, 0) corner
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();      ///< m: first edge (image rows' direction)
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();      ///< m: second edge (image columns' direction, bottom to top)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); ///< unit, u x v: the side the texture faces
  int material = 0;                                  ///< index into World::materials()
  bool two_sided = true;  ///< visible (and hit by rays) from both sides; box faces are one-sided, outwards
  /// Tiled textures: where the tiling starts and how it is turned on this surface, in metres and radians in the
  /// surface's (u, v) coordinates: texture coordinate = R(rotation) * (a |u|, b |v|) + offset.
  Eigen::Vector2d texture_offset = Eigen::Vector2d::Zero();
  double texture_rotation = 0.0;
};

/// Light of the world: a directional light plus ambient light, applied per surface (Lambert).
struct Lighting {
  Eigen::Vector3d direction = Eigen::Vector3d(0.3, 0.2, -1.0).normalized();  ///< direction the light travels
  double ambient = 0.6;  ///< brightness of a surface facing away from the light
  double diffuse = 0.4;  ///< added brightness of a surface facing the light squarely

  /// Brightness factor (0..1 when ambient + diffuse <= 1) of a surface seen from the side of @p facing_normal.
  double shade(const Eigen::Vector3d& facing_normal) const;
};

/// An axis-aligned or yawed box, before it is split into six faces.
struct BoxSpec {
  std::string name;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< m, world frame
  Eigen::Vector3d size = Eigen::Vector3d::Ones();    ///< m, along the box's own x, y, z
  double yaw = 0.0;  ///< rad, rotation of the box's x axis from the world's x axis about z
  /// Material of each face in the order front (+x), back (-x), left (+y), right (-y), top (+z), bottom (-z) of
  /// the box's own axes.
  int face_material[6] = {0, 0, 0, 0, 0, 0};
};

/// Where a ray meets the world.
struct RayHit {
  double distance = 0.0;                          ///< m along the (normalised) ray direction
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< m, world frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); ///< unit normal of the side that was hit (faces the ray)
  int surface = -1;                               ///< index into World::surfaces()
  int material = -1;                              ///< index into World::materials()
};

/// Settings of the loader.
struct WorldLoadOptions {
  /// Values of the ${name} variables texture paths may use. When "textures" is absent it defaults to
  /// defaultTextureDir(); "world_dir" is always the directory of the world file.
  std::map<std::string, std::string> variables;
  /// Seed of the per-surface random texture offsets and rotations; the file's `seed` field overrides it.
  std::uint64_t seed = 1;
};

/**
 * @brief The directory textures extracted by scripts/extract_textures.py live in: $ARDRONE_NAV_TEXTURES if set,
 * else $ARDRONE_NAV_WS/textures if ARDRONE_NAV_WS is set, else empty (then ${textures} is an unknown variable).
 */
std::string defaultTextureDir();

/**
 * @brief The simulated world: materials, the surfaces of its planes and boxes, and lighting.
 *
 * Immutable once loaded (the queries are const and thread-safe). Worlds are built by World::load() from a file,
 * or in code (tests) with addMaterial(), addPlane() and addBox().
 */
class World {
 public:
  World() = default;

  /// Loads and validates a world file; any problem is an error naming the file, line and field.
  static Result<World, WorldError> load(const std::string& path, const WorldLoadOptions& options = {});
  /// Loads a world from YAML text; @p file_name is used in messages and to resolve ${world_dir}.
  static Result<World, WorldError> loadFromString(const std::string& yaml, const std::string& file_name,
                                                  const WorldLoadOptions& options = {});

  /// Adds a material and returns its index. A flat material (image empty) gets its image synthesised here.
  int addMaterial(Material material);
  /// Adds a rectangle `corner + a*u + b*v`; fills in normal and, from @p seed, the random texture placement.
  int addPlane(Surface surface, std::uint64_t seed = 1);
  /// Adds the six faces of a box (one-sided, outward normals) and returns the index of the first.
  int addBox(const BoxSpec& box, std::uint64_t seed = 1);

  const std::string& name() const { return name_; }
  void setName(std::string name) { name_ = std::move(name); }
  const std::vector<Material>& materials() const { return materials_; }
  const std::vector<Surface>& surfaces() const { return surfaces_; }
  const Lighting& lighting() const { return lighting_; }
  void setLighting(const Lighting& lighting) { lighting_ = lighting; }
  /// Index of the material called @p name, or -1.
  int findMaterial(const std::string& name) const;

  /**
   * @brief Nearest intersection of the ray `origin + t*dir`, 0 < t <= max_distance, with the world.
   *
   * One-sided surfaces are hit only from their front. @p dir need not be normalised; distance is in metres.
   */
  std::optional<RayHit> castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                double max_distance = 1e9) const;

  /**
   * @brief Height of the highest upward-facing surface below (x, y) at or under @p z_from: the floor, or the top
   * of a box or table under the point. What an ultrasonic altimeter at height z_from measures to (before its
   * beam width is considered); it jumps at a box's or table's edge. Empty when nothing is below.
   */
  std::optional<double> floorHeightBelow(double x, double y, double z_from = 1e9) const;

  /**
   * @brief Texture quality (0..1) of the surface floorHeightBelow() finds: how well the bottom camera's optical
   * flow works there. 0 when nothing is below.
   */
  double textureQualityBelow(double x, double y, double z_from = 1e9) const;

 private:
  std::string name_;
  std::vector<Material> materials_;
  std::vector<Surface> surfaces_;
  Lighting lighting_;
};

/// The texture-quality figure World uses for a texture image: its mean gradient magnitude, mapped to 0..1.
double estimateTextureQuality(const cv::Mat& bgr);

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
