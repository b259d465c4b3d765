#include "ardrone_nav/core/evaluation/camera_yaml.h"

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "text_fields.h"

namespace ardrone_nav {
namespace core {
namespace evaluation {

namespace {

// Thrown inside the parser only, turned into a Result at its boundary.
struct ParseFailure {
  EvaluationError error;
};

// Number of coefficients of each distortion model camera_calibration and image_geometry know.
int coefficientsOf(const std::string& model) {
  if (model == "plumb_bob") return 5;
  if (model == "rational_polynomial") return 8;
  if (model == "equidistant") return 4;
  return -1;
}

class Parser {
 public:
  explicit Parser(std::string name) : name_(std::move(name)) {}

  CameraCalibration parse(const YAML::Node& root) {
    if (!root.IsMap()) fail(root, "", "expected a map (image_width, image_height, camera_name, camera_matrix, ...)");
    static const std::initializer_list<const char*> kFields = {
        "image_width", "image_height", "camera_name", "camera_matrix", "distortion_model",
        "distortion_coefficients", "rectification_matrix", "projection_matrix"};
    for (const auto& kv : root) {
      const std::string key = kv.first.Scalar();
      if (std::none_of(kFields.begin(), kFields.end(), [&](const char* f) { return key == f; })) {
        fail(kv.first, key, "unknown field (a monocular camera_calibration file has image_width, image_height, "
                            "camera_name, camera_matrix, distortion_model, distortion_coefficients, "
                            "rectification_matrix, projection_matrix)");
      }
    }
    CameraCalibration c;
    c.width = positiveInteger(required(root, "image_width"), "image_width");
    c.height = positiveInteger(required(root, "image_height"), "image_height");
    const YAML::Node name = required(root, "camera_name");
    if (!name.IsScalar()) fail(name, "camera_name", "expected a string");
    c.camera_name = name.Scalar();

    const std::vector<double> k = matrix(root, "camera_matrix", 3, 3);
    const YAML::Node km = keyOf(root, "camera_matrix");
    if (k[1] != 0.0) fail(km, "camera_matrix", "skew (data[1]) must be 0: CameraCalibration has no skew");
    if (k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
      fail(km, "camera_matrix", "expected [fx 0 cx; 0 fy cy; 0 0 1]");
    }
    c.fx = k[0];
    c.cx = k[2];
    c.fy = k[4];
    c.cy = k[5];
    if (!(c.fx > 0.0) || !(c.fy > 0.0)) fail(km, "camera_matrix", "focal lengths must be positive");

    const YAML::Node model = required(root, "distortion_model");
    if (!model.IsScalar()) fail(model, "distortion_model", "expected a string");
    c.distortion_model = model.Scalar();
    const int n = coefficientsOf(c.distortion_model);
    if (n < 0) {
      fail(model, "distortion_model",
           "'" + c.distortion_model + "' is not one of plumb_bob, rational_polynomial, equidistant");
    }
    c.distortion = matrix(root, "distortion_coefficients", 1, n);

    const std::vector<double> r = matrix(root, "rectification_matrix", 3, 3);
    for (int i = 0; i < 9; ++i) {
      if (r[i] != (i % 4 == 0 ? 1.0 : 0.0)) {
        fail(keyOf(root, "rectification_matrix"), "rectification_matrix",
             "must be the identity: a rectified camera of a stereo pair cannot be represented");
      }
    }
    const std::vector<double> p = matrix(root, "projection_matrix", 3, 4);
    if (p[3] != 0.0 || p[7] != 0.0 || p[11] != 0.0) {
      fail(keyOf(root, "projection_matrix"), "projection_matrix",
           "the last column must be 0 (a non-zero Tx or Ty is the second camera of a stereo pair)");
    }
    return c;
  }

  [[noreturn]] void fail(const YAML::Node& node, const std::string& field, const std::string& what) const {
    const YAML::Mark mark = node.Mark();
    std::ostringstream m;
    m << name_;
    if (!mark.is_null()) m << ':' << mark.line + 1;
    m << ": ";
    if (!field.empty()) m << field << ": ";
    m << what;
    throw ParseFailure{EvaluationError{m.str()}};
  }

 private:
  YAML::Node required(const YAML::Node& map, const char* key, const std::string& path = "") const {
    const YAML::Node n = map[key];
    if (!n) fail(map, path.empty() ? key : path, "missing");
    return n;
  }

  int positiveInteger(const YAML::Node& n, const std::string& field) const {
    long long v = 0;
    if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v) || v <= 0 || v > 100000) {
      fail(n, field, "expected a positive integer (pixels), got '" + detail::printable(n.IsScalar() ? n.Scalar() : "") + "'");
    }
    return static_cast<int>(v);
  }

  double number(const YAML::Node& n, const std::string& field) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      fail(n, field, "expected a finite number");
    }
    return v;
  }

  // The key node of a field: a block map's own mark is its first entry's line, the key's is the one to name.
  static YAML::Node keyOf(const YAML::Node& map, const std::string& key) {
    for (const auto& kv : map) {
      if (kv.first.Scalar() == key) return kv.first;
    }
    return map;
  }

  // The field @p field of @p map: a {rows, cols, data} matrix of the given shape.
  std::vector<double> matrix(const YAML::Node& map, const std::string& field, int rows, int cols) const {
    const YAML::Node n = required(map, field.c_str());
    const YAML::Node key = keyOf(map, field);
    if (!n.IsMap()) fail(key, field, "expected {rows, cols, data}");
    for (const auto& kv : n) {
      const std::string key = kv.first.Scalar();
      if (key != "rows" && key != "cols" && key != "data") {
        fail(kv.first, field + "." + key, "unknown field (expected rows, cols, data)");
      }
    }
    const int r = positiveInteger(required(n, "rows", field + ".rows"), field + ".rows");
    const int c = positiveInteger(required(n, "cols", field + ".cols"), field + ".cols");
    const YAML::Node data = required(n, "data", field + ".data");
    if (!data.IsSequence()) fail(data, field + ".data", "expected a list of numbers");
    if (data.size() != static_cast<std::size_t>(r) * static_cast<std::size_t>(c)) {
      fail(data, field + ".data",
           "has " + std::to_string(data.size()) + " numbers, rows x cols is " + std::to_string(r * c));
    }
    if (r != rows || c != cols) {
      fail(key, field, "expected " + std::to_string(rows) + " x " + std::to_string(cols) + ", got " +
                         std::to_string(r) + " x " + std::to_string(c));
    }
    std::vector<double> v(data.size());
    for (std::size_t i = 0; i < data.size(); ++i) v[i] = number(data[i], field + ".data[" + std::to_string(i) + "]");
    return v;
  }

  std::string name_;
};

// The shortest decimal that reads back as the same double, with a ".0" on integers so YAML keeps them floats.
std::string exact(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + exact(v[i]);
  return s + "]";
}

// A camera_name as a YAML scalar: plain when it is a simple word YAML cannot take for something else, otherwise
// double-quoted with escapes (control bytes as \xNN; bytes of UTF-8 sequences as they are).
std::string yamlString(const std::string& s) {
  const auto word = [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' ||
           ch == '-' || ch == '.' || ch == '/';
  };
  static const char* const kSpecial[] = {"null", "Null", "NULL", "true", "True", "TRUE", "false", "False", "FALSE",
                                         "yes", "Yes", "YES", "no", "No", "NO", "on", "On", "ON", "off", "Off", "OFF",
                                         "y", "Y", "n", "N"};
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), word) && ((s[0] >= 'a' && s[0] <= 'z') ||
                     (s[0] >= 'A' && s[0] <= 'Z') || s[0] == '_') &&
                     std::none_of(std::begin(kSpecial), std::end(kSpecial), [&](const char* k) { return s == k; });
  if (plain) return s;
  static const char* hex = "0123456789abcdef";
  std::string q = "\"";
  for (char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      q += '\\';
      q += ch;
    } else if (c < 0x20 || c == 0x7f) {
      q += "\\x";
      q += hex[c >> 4];
      q += hex[c & 15];
    } else {
      q += ch;
    }
  }
  return q + "\"";
}

}  // namespace

Result<CameraCalibration, EvaluationError> parseCameraYaml(const std::string& text, const std::string& name) {
  Parser parser(name);
  try {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      return EvaluationError{name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg};
    }
    return parser.parse(root);
  } catch (const ParseFailure& f) {
    return f.error;
  } catch (const YAML::Exception& e) {  // a conversion yaml-cpp refuses deep inside a node
    return EvaluationError{name + ": " + e.what()};
  }
}

Result<CameraCalibration, EvaluationError> readCameraYaml(const std::string& path) {
  std::string text;
  if (!detail::readFile(path, text)) {
    return EvaluationError{path + ": cannot read the calibration file (" + std::strerror(errno) + ")"};
  }
  return parseCameraYaml(text, path);
}

std::string validateCalibration(const CameraCalibration& c) {
  if (c.width <= 0 || c.height <= 0) return "image_width, image_height: must be positive";
  if (!(c.fx > 0.0) || !(c.fy > 0.0) || !std::isfinite(c.fx) || !std::isfinite(c.fy)) {
    return "camera_matrix: focal lengths must be positive and finite";
  }
  if (!std::isfinite(c.cx) || !std::isfinite(c.cy)) return "camera_matrix: principal point must be finite";
  const int n = coefficientsOf(c.distortion_model);
  if (n < 0) return "distortion_model: '" + c.distortion_model + "' is not one of plumb_bob, rational_polynomial, equidistant";
  if (c.distortion.size() != static_cast<std::size_t>(n)) {
    return "distortion_coefficients: " + c.distortion_model + " has " + std::to_string(n) + " coefficients, got " +
           std::to_string(c.distortion.size());
  }
  for (double d : c.distortion) {
    if (!std::isfinite(d)) return "distortion_coefficients: must be finite";
  }
  return "";
}

std::string formatCameraYaml(const CameraCalibration& c) {
  std::ostringstream y;
  y << "image_width: " << c.width << "\n"
    << "image_height: " << c.height << "\n"
    << "camera_name: " << yamlString(c.camera_name) << "\n"
    << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: "
    << list({c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0}) << "\n"
    << "distortion_model: " << c.distortion_model << "\n"
    << "distortion_coefficients:\n  rows: 1\n  cols: " << c.distortion.size() << "\n  data: " << list(c.distortion)
    << "\n"
    << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: " << list({1, 0, 0, 0, 1, 0, 0, 0, 1}) << "\n"
    << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: "
    << list({c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0}) << "\n";
  return y.str();
}

std::optional<EvaluationError> writeCameraYaml(const std::string& path, const CameraCalibration& calibration) {
  const std::string invalid = validateCalibration(calibration);
  if (!invalid.empty()) return EvaluationError{path + ": not written: " + invalid};
  std::ofstream out(path, std::ios::binary);
  if (out) out << formatCameraYaml(calibration);
  out.close();
  if (!out) return EvaluationError{path + ": cannot write the calibration file (" + std::strerror(errno) + ")"};
  return std::nullopt;
}

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
