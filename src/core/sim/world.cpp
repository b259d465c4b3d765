#include "ardrone_nav/core/sim/world.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <sys/stat.h>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

namespace ardrone_nav {
namespace core {
namespace sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

// splitmix64: a tiny, portable generator. std::uniform_real_distribution is implementation-defined, and world
// files must place their textures identically on every machine.
std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double uniform01(std::uint64_t& state) { return static_cast<double>(splitmix64(state) >> 11) * 0x1.0p-53; }

bool fileExists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string directoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// The flat-colour material's image: the colour plus smooth, tileable blotches of the given standard deviation
// (real paint is never perfectly uniform, but it gives a tracker almost nothing).
cv::Mat synthesiseFlatImage(const Eigen::Vector3d& rgb, double noise, std::uint64_t seed) {
  constexpr int kSize = 256;
  constexpr int kPad = 16;
  cv::Mat field(kSize, kSize, CV_32F);
  std::uint64_t state = seed;
  for (int r = 0; r < kSize; ++r) {
    float* row = field.ptr<float>(r);
    for (int c = 0; c < kSize; ++c) {
      // Box-Muller from the portable generator.
      const double u1 = std::max(uniform01(state), 1e-12);
      const double u2 = uniform01(state);
      row[c] = static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2));
    }
  }
  cv::Mat padded;
  cv::copyMakeBorder(field, padded, kPad, kPad, kPad, kPad, cv::BORDER_WRAP);  // keeps the blotches tileable
  cv::GaussianBlur(padded, padded, cv::Size(0, 0), 3.0, 3.0, cv::BORDER_REFLECT);
  field = padded(cv::Rect(kPad, kPad, kSize, kSize)).clone();
  cv::Scalar mean, stddev;
  cv::meanStdDev(field, mean, stddev);
  const double scale = stddev[0] > 0 ? noise / stddev[0] : 0.0;
  cv::Mat image(kSize, kSize, CV_8UC3);
  for (int r = 0; r < kSize; ++r) {
    const float* f = field.ptr<float>(r);
    cv::Vec3b* out = image.ptr<cv::Vec3b>(r);
    for (int c = 0; c < kSize; ++c) {
      const double n = (f[c] - mean[0]) * scale;
      for (int ch = 0; ch < 3; ++ch) {
        // OpenCV images are BGR; the file gives R, G, B.
        out[c][ch] = cv::saturate_cast<uchar>(rgb[2 - ch] + n);
      }
    }
  }
  return image;
}

// Thrown inside the loader only, turned into a Result at its boundary.
struct LoadFailure {
  WorldError error;
};

class Loader {
 public:
  Loader(std::string file, const WorldLoadOptions& options) : file_(std::move(file)), options_(options) {
    variables_ = options.variables;
    if (variables_.find("textures") == variables_.end()) {
      const std::string dir = defaultTextureDir();
      if (!dir.empty()) variables_["textures"] = dir;
    }
    variables_["world_dir"] = directoryOf(file_);
  }

  [[noreturn]] void fail(WorldErrorCode code, const YAML::Node& node, const std::string& path,
                         const std::string& what) const {
    const YAML::Mark mark = node.Mark();
    fail(code, mark.is_null() ? 0 : mark.line + 1, path, what);
  }

  [[noreturn]] void fail(WorldErrorCode code, int line, const std::string& path, const std::string& what) const {
    WorldError e;
    e.code = code;
    e.file = file_;
    e.line = line;
    e.path = path;
    std::ostringstream msg;
    msg << file_;
    if (line > 0) msg << ':' << line;
    msg << ": ";
    if (!path.empty()) msg << path << ": ";
    msg << what;
    e.message = msg.str();
    throw LoadFailure{e};
  }

  World load(const YAML::Node& root) {
    if (!root.IsMap()) fail(WorldErrorCode::BadValue, root, "", "expected a map with materials, planes and boxes");
    checkFields(root, "", {"name", "seed", "lighting", "materials", "planes", "boxes"});
    World world;
    std::string name;
    if (root["name"]) name = string(root["name"], "name");
    seed_ = options_.seed;
    if (root["seed"]) seed_ = static_cast<std::uint64_t>(integer(root["seed"], "seed", 0));
    if (root["lighting"]) world.setLighting(lighting(root["lighting"], "lighting"));

    const YAML::Node materials = root["materials"];
    if (!materials) fail(WorldErrorCode::MissingField, root, "materials", "missing (a map of named materials)");
    if (!materials.IsMap() || materials.size() == 0) {
      fail(WorldErrorCode::BadValue, materials, "materials", "expected a map of named materials");
    }
    for (const auto& kv : materials) {
      const std::string mname = kv.first.Scalar();
      const std::string path = "materials." + mname;
      if (world.findMaterial(mname) >= 0) {
        fail(WorldErrorCode::DuplicateName, kv.first, path, "material defined twice");
      }
      world.addMaterial(material(kv.second, path, mname, world.materials().size()));
    }

    std::set<std::string> surface_names;
    std::size_t surface_index = 0;
    if (const YAML::Node planes = root["planes"]) {
      if (!planes.IsSequence()) fail(WorldErrorCode::BadValue, planes, "planes", "expected a list of planes");
      for (std::size_t i = 0; i < planes.size(); ++i) {
        const std::string path = "planes[" + std::to_string(i) + "]";
        Surface s = plane(planes[i], path, world);
        uniqueName(s.name, planes[i]["name"], path + ".name", surface_names);
        world.addPlane(s, seed_ + 1000003ull * surface_index++);
      }
    }
    if (const YAML::Node boxes = root["boxes"]) {
      if (!boxes.IsSequence()) fail(WorldErrorCode::BadValue, boxes, "boxes", "expected a list of boxes");
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        const std::string path = "boxes[" + std::to_string(i) + "]";
        BoxSpec b = box(boxes[i], path, world);
        uniqueName(b.name, boxes[i]["name"], path + ".name", surface_names);
        world.addBox(b, seed_ + 1000003ull * surface_index++);
      }
    }
    if (world.surfaces().empty()) fail(WorldErrorCode::MissingField, root, "", "the world has no planes and no boxes");
    world.setName(name);
    return world;
  }

 private:
  void uniqueName(const std::string& name, const YAML::Node& node, const std::string& path,
                  std::set<std::string>& names) const {
    if (!names.insert(name).second) fail(WorldErrorCode::DuplicateName, node, path, "name '" + name + "' used twice");
  }

  void checkFields(const YAML::Node& map, const std::string& path, std::initializer_list<const char*> allowed) const {
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(WorldErrorCode::UnknownField, kv.first, path.empty() ? key : path + "." + key,
             "unknown field (expected one of: " + list + ")");
      }
    }
  }

  const YAML::Node required(const YAML::Node& map, const char* key, const std::string& path,
                            const std::string& what) const {
    const YAML::Node n = map[key];
    if (!n) fail(WorldErrorCode::MissingField, map, path + "." + key, "missing (" + what + ")");
    return n;
  }

  std::string string(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar() || n.Scalar().empty()) fail(WorldErrorCode::BadValue, n, path, "expected a non-empty string");
    return n.Scalar();
  }

  double number(const YAML::Node& n, const std::string& path) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      fail(WorldErrorCode::BadValue, n, path, "expected a number");
    }
    return v;
  }

  double numberIn(const YAML::Node& n, const std::string& path, double lo, double hi) const {
    const double v = number(n, path);
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << "expected a number in [" << lo << ", " << hi << "], got " << v;
      fail(WorldErrorCode::BadValue, n, path, os.str());
    }
    return v;
  }

  long long integer(const YAML::Node& n, const std::string& path, long long lo) const {
    long long v = 0;
    if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v) || v < lo) {
      fail(WorldErrorCode::BadValue, n, path, "expected an integer >= " + std::to_string(lo));
    }
    return v;
  }

  bool boolean(const YAML::Node& n, const std::string& path) const {
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
      fail(WorldErrorCode::BadValue, n, path, "expected true or false");
    }
    return v;
  }

  Eigen::VectorXd numbers(const YAML::Node& n, const std::string& path, int count, const char* what) const {
    const std::string expected = "expected " + std::to_string(count) + " " + what;
    if (!n.IsSequence() || static_cast<int>(n.size()) != count) fail(WorldErrorCode::BadValue, n, path, expected);
    Eigen::VectorXd v(count);
    for (int i = 0; i < count; ++i) {
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v[i]) || !std::isfinite(v[i])) {
        fail(WorldErrorCode::BadValue, n, path, expected);
      }
    }
    return v;
  }

  Eigen::Vector3d vec3(const YAML::Node& n, const std::string& path) const {
    return numbers(n, path, 3, "numbers");
  }

  Eigen::Vector3d positiveVec3(const YAML::Node& n, const std::string& path) const {
    const Eigen::Vector3d v = numbers(n, path, 3, "positive numbers");
    if ((v.array() <= 0.0).any()) fail(WorldErrorCode::BadValue, n, path, "expected 3 positive numbers");
    return v;
  }

  Lighting lighting(const YAML::Node& n, const std::string& path) const {
    if (!n.IsMap()) fail(WorldErrorCode::BadValue, n, path, "expected a map (direction, ambient, diffuse)");
    checkFields(n, path, {"direction", "ambient", "diffuse"});
    Lighting l;
    if (n["direction"]) {
      const Eigen::Vector3d d = vec3(n["direction"], path + ".direction");
      if (d.norm() < 1e-9) fail(WorldErrorCode::BadValue, n["direction"], path + ".direction", "must not be zero");
      l.direction = d.normalized();
    }
    if (n["ambient"]) l.ambient = numberIn(n["ambient"], path + ".ambient", 0.0, 1.0);
    if (n["diffuse"]) l.diffuse = numberIn(n["diffuse"], path + ".diffuse", 0.0, 1.0);
    if (l.ambient + l.diffuse > 1.0 + 1e-9) {
      fail(WorldErrorCode::BadValue, n, path, "ambient + diffuse must not exceed 1 (a surface cannot be brighter "
                                              "than its texture)");
    }
    return l;
  }

  std::string expandPath(const YAML::Node& n, const std::string& path, const std::string& raw) const {
    std::string out;
    std::size_t i = 0;
    while (i < raw.size()) {
      if (raw.compare(i, 2, "${") == 0) {
        const auto end = raw.find('}', i + 2);
        if (end == std::string::npos) fail(WorldErrorCode::BadValue, n, path, "unterminated ${ in '" + raw + "'");
        const std::string var = raw.substr(i + 2, end - i - 2);
        const auto it = variables_.find(var);
        if (it == variables_.end()) {
          std::string hint;
          if (var == "textures") {
            hint = " (set ARDRONE_NAV_TEXTURES or ARDRONE_NAV_WS, or pass the textures directory; "
                   "scripts/extract_textures.py fills it)";
          }
          fail(WorldErrorCode::UnknownVariable, n, path, "unknown variable ${" + var + "}" + hint);
        }
        out += it->second;
        i = end + 1;
      } else {
        out += raw[i++];
      }
    }
    // A path written relative in the file is relative to the world file; one that starts with a variable is
    // taken as the variable gives it (relative to the working directory if the value is relative).
    if (!out.empty() && out[0] != '/' && raw.compare(0, 2, "${") != 0) out = variables_.at("world_dir") + "/" + out;
    return out;
  }

  Material material(const YAML::Node& n, const std::string& path, const std::string& name, std::size_t index) {
    if (!n.IsMap()) fail(WorldErrorCode::BadValue, n, path, "expected a map (texture or colour, tile, ...)");
    checkFields(n, path, {"texture", "package", "tile", "random_offset", "random_rotation", "brightness",
                          "texture_quality", "colour", "noise"});
    Material m;
    m.name = name;
    const bool has_texture = static_cast<bool>(n["texture"]);
    const bool has_colour = static_cast<bool>(n["colour"]);
    if (has_texture == has_colour) {
      fail(has_texture ? WorldErrorCode::BadValue : WorldErrorCode::MissingField, n, path,
           "needs exactly one of texture (an image file) or colour (a flat colour)");
    }
    if (n["package"]) m.package = string(n["package"], path + ".package");
    if (has_texture) {
      const std::string raw = string(n["texture"], path + ".texture");
      m.texture_path = expandPath(n["texture"], path + ".texture", raw);
      if (n["noise"]) {
        fail(WorldErrorCode::BadValue, n["noise"], path + ".noise", "only flat-colour materials have noise");
      }
      if (!fileExists(m.texture_path)) {
        std::string from = m.package.empty() ? "" : " (from Debian package " + m.package + ")";
        fail(WorldErrorCode::TextureMissing, n["texture"], path + ".texture",
             "texture file " + m.texture_path + " not found" + from +
                 "; run scripts/setup, then scripts/extract_textures.py for textures kept in archives");
      }
      m.image = cv::imread(m.texture_path, cv::IMREAD_COLOR);
      if (m.image.empty()) {
        fail(WorldErrorCode::TextureUnreadable, n["texture"], path + ".texture",
             "texture file " + m.texture_path + " is not an image OpenCV can read");
      }
    } else {
      m.flat = true;
      m.colour = numbers(n["colour"], path + ".colour", 3, "numbers in 0..255 (R, G, B)");
      if ((m.colour.array() < 0.0).any() || (m.colour.array() > 255.0).any()) {
        fail(WorldErrorCode::BadValue, n["colour"], path + ".colour", "expected 3 numbers in 0..255 (R, G, B)");
      }
      if (n["noise"]) m.noise = numberIn(n["noise"], path + ".noise", 0.0, 64.0);
      m.image = synthesiseFlatImage(m.colour, m.noise, seed_ ^ (0xA5A5A5A5ull + index));
    }
    if (const YAML::Node t = n["tile"]) {
      if (t.IsScalar() && t.Scalar() == "fit") {
        m.fit = true;
      } else if (t.IsScalar()) {
        const double s = number(t, path + ".tile");
        if (s <= 0) {
          fail(WorldErrorCode::BadValue, t, path + ".tile", "expected a positive size in metres, [w, h] or fit");
        }
        m.tile = Eigen::Vector2d(s, s);
      } else {
        const Eigen::Vector2d s = numbers(t, path + ".tile", 2, "positive numbers (metres) or fit");
        if ((s.array() <= 0).any()) {
          fail(WorldErrorCode::BadValue, t, path + ".tile", "expected 2 positive numbers (metres) or fit");
        }
        m.tile = s;
      }
    } else if (has_texture) {
      fail(WorldErrorCode::MissingField, n, path + ".tile", "missing (metres per repeat, [w, h], or fit)");
    }
    if (n["random_offset"]) m.random_offset = boolean(n["random_offset"], path + ".random_offset");
    if (const YAML::Node r = n["random_rotation"]) {
      const std::string s = r.IsScalar() ? r.Scalar() : "";
      if (s == "none") m.random_rotation = TextureRotation::None;
      else if (s == "quarter") m.random_rotation = TextureRotation::Quarter;
      else if (s == "any") m.random_rotation = TextureRotation::Any;
      else fail(WorldErrorCode::BadValue, r, path + ".random_rotation", "expected none, quarter or any");
    }
    if (m.fit && (m.random_offset || m.random_rotation != TextureRotation::None)) {
      fail(WorldErrorCode::BadValue, n, path, "a fitted texture (tile: fit) cannot have a random offset or rotation");
    }
    if (n["brightness"]) m.brightness = numberIn(n["brightness"], path + ".brightness", 0.0, 1.0);
    m.texture_quality = n["texture_quality"] ? numberIn(n["texture_quality"], path + ".texture_quality", 0.0, 1.0)
                                             : estimateTextureQuality(m.image);
    return m;
  }

  int materialRef(const YAML::Node& n, const std::string& path, const World& world) const {
    const std::string name = string(n, path);
    const int index = world.findMaterial(name);
    if (index < 0) fail(WorldErrorCode::UnknownMaterial, n, path, "no material called '" + name + "'");
    return index;
  }

  Surface plane(const YAML::Node& n, const std::string& path, const World& world) const {
    if (!n.IsMap()) fail(WorldErrorCode::BadValue, n, path, "expected a map (name, corner or centre, u, v, material)");
    checkFields(n, path, {"name", "corner", "centre", "u", "v", "material", "two_sided"});
    Surface s;
    s.name = string(required(n, "name", path, "a unique name"), path + ".name");
    s.u = vec3(required(n, "u", path, "the first edge, 3 numbers in metres"), path + ".u");
    s.v = vec3(required(n, "v", path, "the second edge, 3 numbers in metres"), path + ".v");
    if (s.u.norm() < 1e-6) fail(WorldErrorCode::BadValue, n["u"], path + ".u", "edge must not be zero");
    if (s.v.norm() < 1e-6) fail(WorldErrorCode::BadValue, n["v"], path + ".v", "edge must not be zero");
    if (std::abs(s.u.dot(s.v)) > 1e-6 * s.u.norm() * s.v.norm()) {
      fail(WorldErrorCode::BadValue, n["v"], path + ".v", "u and v must be perpendicular (planes are rectangles)");
    }
    const bool has_corner = static_cast<bool>(n["corner"]);
    const bool has_centre = static_cast<bool>(n["centre"]);
    if (has_corner == has_centre) {
      fail(has_corner ? WorldErrorCode::BadValue : WorldErrorCode::MissingField, n, path,
           "needs exactly one of corner or centre");
    }
    if (has_corner) s.corner = vec3(n["corner"], path + ".corner");
    else s.corner = vec3(n["centre"], path + ".centre") - 0.5 * (s.u + s.v);
    s.material = materialRef(required(n, "material", path, "a material name"), path + ".material", world);
    s.two_sided = n["two_sided"] ? boolean(n["two_sided"], path + ".two_sided") : true;
    return s;
  }

  BoxSpec box(const YAML::Node& n, const std::string& path, const World& world) const {
    if (!n.IsMap()) fail(WorldErrorCode::BadValue, n, path, "expected a map (name, centre, size, material)");
    checkFields(n, path, {"name", "centre", "size", "yaw_deg", "material", "faces"});
    BoxSpec b;
    b.name = string(required(n, "name", path, "a unique name"), path + ".name");
    b.centre = vec3(required(n, "centre", path, "3 numbers in metres"), path + ".centre");
    b.size = positiveVec3(required(n, "size", path, "3 positive numbers in metres"), path + ".size");
    if (n["yaw_deg"]) b.yaw = numberIn(n["yaw_deg"], path + ".yaw_deg", -360.0, 360.0) * kPi / 180.0;
    int all = -1;
    if (n["material"]) all = materialRef(n["material"], path + ".material", world);
    std::fill(std::begin(b.face_material), std::end(b.face_material), all);
    if (const YAML::Node faces = n["faces"]) {
      if (!faces.IsMap()) fail(WorldErrorCode::BadValue, faces, path + ".faces", "expected a map of face: material");
      static const char* const kFaces[6] = {"front", "back", "left", "right", "top", "bottom"};
      checkFields(faces, path + ".faces", {"front", "back", "left", "right", "top", "bottom"});
      for (int f = 0; f < 6; ++f) {
        if (faces[kFaces[f]]) {
          b.face_material[f] = materialRef(faces[kFaces[f]], path + ".faces." + kFaces[f], world);
        }
      }
    }
    for (int f = 0; f < 6; ++f) {
      if (b.face_material[f] < 0) {
        fail(WorldErrorCode::MissingField, n, path + ".material",
             "missing (a material for all faces, or faces: for every one of front, back, left, right, top, bottom)");
      }
    }
    return b;
  }

  std::string file_;
  const WorldLoadOptions& options_;
  std::map<std::string, std::string> variables_;
  std::uint64_t seed_ = 1;
};

}  // namespace

double Lighting::shade(const Eigen::Vector3d& facing_normal) const {
  return ambient + diffuse * std::max(0.0, -facing_normal.dot(direction));
}

std::string defaultTextureDir() {
  if (const char* t = std::getenv("ARDRONE_NAV_TEXTURES"); t != nullptr && *t != '\0') return t;
  if (const char* ws = std::getenv("ARDRONE_NAV_WS"); ws != nullptr && *ws != '\0') {
    return std::string(ws) + "/textures";
  }
  return "";
}

double estimateTextureQuality(const cv::Mat& bgr) {
  if (bgr.empty()) return 0.0;
  cv::Mat grey;
  if (bgr.channels() == 3) cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  else grey = bgr;
  // Compare at one scale: a 256-pixel texture seen from ~1 m by the bottom camera.
  const double scale = 256.0 / std::max(grey.cols, grey.rows);
  if (scale < 1.0) cv::resize(grey, grey, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Mat gx, gy, mag;
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 0.125);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 0.125);
  cv::magnitude(gx, gy, mag);
  // A mean gradient of 3 grey levels per pixel (book spines, carpet, posters, bricks) is "fully textured",
  // smooth wood grain about half that; white paint with a grey level or two of blotches scores 0.1-0.15.
  return std::clamp(cv::mean(mag)[0] / 3.0, 0.0, 1.0);
}

Result<World, WorldError> World::load(const std::string& path, const WorldLoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    WorldError e;
    e.code = WorldErrorCode::FileUnreadable;
    e.file = path;
    e.message = path + ": cannot open the world file";
    return e;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return loadFromString(text.str(), path, options);
}

Result<World, WorldError> World::loadFromString(const std::string& yaml, const std::string& file_name,
                                                const WorldLoadOptions& options) {
  Loader loader(file_name, options);
  try {
    YAML::Node root;
    try {
      root = YAML::Load(yaml);
    } catch (const YAML::ParserException& e) {
      // yaml-cpp's what() repeats the position in its own format; keep only the description.
      loader.fail(WorldErrorCode::Syntax, e.mark.is_null() ? 0 : e.mark.line + 1, "", "YAML syntax: " + e.msg);
    }
    return loader.load(root);
  } catch (const LoadFailure& f) {
    return f.error;
  } catch (const YAML::Exception& e) {  // e.g. a conversion yaml-cpp refuses deep inside a node
    WorldError err;
    err.code = WorldErrorCode::Syntax;
    err.file = file_name;
    err.line = e.mark.is_null() ? 0 : e.mark.line + 1;
    err.message = file_name + ":" + std::to_string(err.line) + ": " + e.msg;
    return err;
  }
}

int World::addMaterial(Material material) {
  if (material.image.empty()) {
    material.flat = true;
    material.image = synthesiseFlatImage(material.colour, material.noise, 0x5EEDull + materials_.size());
  }
  materials_.push_back(std::move(material));
  return static_cast<int>(materials_.size()) - 1;
}

int World::addPlane(Surface surface, std::uint64_t seed) {
  surface.normal = surface.u.cross(surface.v).normalized();
  const Material& m = materials_.at(static_cast<std::size_t>(surface.material));
  if (!m.fit) {
    std::uint64_t state = seed;
    if (m.random_offset) {
      surface.texture_offset = Eigen::Vector2d(uniform01(state) * m.tile.x(), uniform01(state) * m.tile.y());
    }
    switch (m.random_rotation) {
      case TextureRotation::None: break;
      case TextureRotation::Quarter: surface.texture_rotation = 0.5 * kPi * std::floor(uniform01(state) * 4.0); break;
      case TextureRotation::Any: surface.texture_rotation = 2.0 * kPi * uniform01(state); break;
    }
  }
  surfaces_.push_back(std::move(surface));
  return static_cast<int>(surfaces_.size()) - 1;
}

int World::addBox(const BoxSpec& box, std::uint64_t seed) {
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  const Eigen::Vector3d ex(c, s, 0.0), ey(-s, c, 0.0), ez = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d h = 0.5 * box.size;
  const Eigen::Vector3d& k = box.centre;
  static const char* const kFaces[6] = {"front", "back", "left", "right", "top", "bottom"};
  // Side faces: u is horizontal and runs left to right seen from outside (u = z x n), v runs up, so pictures on
  // them stand upright. Top: u along the box's x. Bottom: u along its y so that u x v points down.
  const Eigen::Vector3d corners[6] = {
      k + h.x() * ex - h.y() * ey - h.z() * ez, k - h.x() * ex + h.y() * ey - h.z() * ez,
      k + h.x() * ex + h.y() * ey - h.z() * ez, k - h.x() * ex - h.y() * ey - h.z() * ez,
      k - h.x() * ex - h.y() * ey + h.z() * ez, k - h.x() * ex - h.y() * ey - h.z() * ez};
  const Eigen::Vector3d us[6] = {ey * box.size.y(),  -ey * box.size.y(), -ex * box.size.x(),
                                 ex * box.size.x(),  ex * box.size.x(),  ey * box.size.y()};
  const Eigen::Vector3d vs[6] = {ez * box.size.z(), ez * box.size.z(), ez * box.size.z(),
                                 ez * box.size.z(), ey * box.size.y(), ex * box.size.x()};
  const int first = static_cast<int>(surfaces_.size());
  for (int f = 0; f < 6; ++f) {
    Surface face;
    face.name = box.name + "." + kFaces[f];
    face.corner = corners[f];
    face.u = us[f];
    face.v = vs[f];
    face.material = box.face_material[f];
    face.two_sided = false;
    addPlane(face, seed * 7 + static_cast<std::uint64_t>(f));
  }
  return first;
}

int World::findMaterial(const std::string& name) const {
  for (std::size_t i = 0; i < materials_.size(); ++i) {
    if (materials_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::optional<RayHit> World::castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                     double max_distance) const {
  const double len = dir.norm();
  if (!(len > 0.0)) return std::nullopt;
  const Eigen::Vector3d d = dir / len;
  std::optional<RayHit> best;
  double best_t = max_distance;
  for (std::size_t i = 0; i < surfaces_.size(); ++i) {
    const Surface& s = surfaces_[i];
    const double denom = s.normal.dot(d);
    if (std::abs(denom) < 1e-12) continue;  // parallel to the plane
    if (!s.two_sided && denom >= 0.0) continue;  // one-sided surfaces are seen (and hit) from the front only
    const double t = s.normal.dot(s.corner - origin) / denom;
    if (!(t > 1e-9) || t > best_t) continue;
    const Eigen::Vector3d p = origin + t * d;
    const Eigen::Vector3d rel = p - s.corner;
    const double a = rel.dot(s.u) / s.u.squaredNorm();
    const double b = rel.dot(s.v) / s.v.squaredNorm();
    if (a < 0.0 || a > 1.0 || b < 0.0 || b > 1.0) continue;
    best_t = t;
    RayHit hit;
    hit.distance = t;
    hit.point = p;
    hit.normal = denom < 0.0 ? s.normal : Eigen::Vector3d(-s.normal);
    hit.surface = static_cast<int>(i);
    hit.material = s.material;
    best = hit;
  }
  return best;
}

std::optional<double> World::floorHeightBelow(double x, double y, double z_from) const {
  // A vertical ray: side faces are parallel to it and never hit; one-sided faces count only when their front
  // faces up (box tops, the floor), so a ceiling (one-sided, facing down) above z_from never counts.
  const auto hit = castRay(Eigen::Vector3d(x, y, z_from + 1e-6), -Eigen::Vector3d::UnitZ());
  if (!hit) return std::nullopt;
  return hit->point.z();
}

double World::textureQualityBelow(double x, double y, double z_from) const {
  const auto hit = castRay(Eigen::Vector3d(x, y, z_from + 1e-6), -Eigen::Vector3d::UnitZ());
  if (!hit) return 0.0;
  return materials_[static_cast<std::size_t>(hit->material)].texture_quality;
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
