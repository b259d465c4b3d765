// World files: parsing, every validation error (with the file, line and field in the message), the default world,
// and the geometric queries the sensors use (floor height over boxes and table edges, texture quality, rays).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "ardrone_nav/core/sim/world.h"

using namespace ardrone_nav::core::sim;

namespace {

#ifndef ARDRONE_NAV_SOURCE_DIR
#define ARDRONE_NAV_SOURCE_DIR "."
#endif

// A scratch directory with a small texture, shared by the tests of this file.
class WorldTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/test_sim_world_XXXXXX";
    const char* dir = mkdtemp(tmpl);
    ASSERT_NE(dir, nullptr);
    dir_ = dir;
    cv::Mat tex(64, 64, CV_8UC3);
    cv::randu(tex, 0, 255);  // a busy texture
    ASSERT_TRUE(cv::imwrite(dir_ + "/busy.png", tex));
    std::ofstream(dir_ + "/not_an_image.png") << "this is text";
  }

  static WorldLoadOptions options() {
    WorldLoadOptions o;
    o.variables["textures"] = dir_;
    return o;
  }

  // Loads @p yaml and expects an error whose message starts with "test.yaml:<line>: <path>: " and contains @p what.
  static void expectError(const std::string& yaml, WorldErrorCode code, int line, const std::string& path,
                          const std::string& what) {
    const auto r = World::loadFromString(yaml, "test.yaml", options());
    ASSERT_FALSE(r.ok()) << "loaded although invalid:\n" << yaml;
    const WorldError& e = r.error();
    EXPECT_EQ(static_cast<int>(e.code), static_cast<int>(code)) << e.message;
    EXPECT_EQ(e.line, line) << e.message;
    EXPECT_EQ(e.path, path) << e.message;
    const std::string prefix = "test.yaml:" + std::to_string(line) + ": " + (path.empty() ? "" : path + ": ");
    EXPECT_EQ(e.message.rfind(prefix, 0), 0u) << e.message;
    EXPECT_NE(e.message.find(what), std::string::npos) << e.message;
  }

  static std::string dir_;
};
std::string WorldTest::dir_;

const char* const kSmallWorld = R"(name: small
materials:
  busy: {texture: "${textures}/busy.png", tile: 0.5, random_offset: true, random_rotation: quarter}
  paint: {colour: [230, 230, 225], noise: 1.0}
planes:
  - {name: floor, corner: [-5, -5, 0], u: [10, 0, 0], v: [0, 10, 0], material: busy, two_sided: false}
  - {name: ceiling, corner: [-5, -5, 3], u: [0, 10, 0], v: [10, 0, 0], material: paint, two_sided: false}
  - {name: wall, centre: [5, 0, 1.5], u: [0, -10, 0], v: [0, 0, 3], material: paint, two_sided: false}
  - {name: sheet, corner: [-4, -4, 0.5], u: [1, 0, 0], v: [0, 1, 0], material: paint}
boxes:
  - {name: table, centre: [1, 0, 0.735], size: [1.4, 0.8, 0.03], material: busy}
  - {name: crate, centre: [-2, 2, 0.25], size: [1, 0.5, 0.5], yaw_deg: 90, material: paint, faces: {top: busy}}
)";

TEST_F(WorldTest, LoadsASmallWorld) {
  const auto r = World::loadFromString(kSmallWorld, "small.yaml", options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  const World& w = r.value();
  EXPECT_EQ(w.name(), "small");
  ASSERT_EQ(w.materials().size(), 2u);
  EXPECT_FALSE(w.materials()[0].flat);
  EXPECT_TRUE(w.materials()[1].flat);
  EXPECT_FALSE(w.materials()[1].image.empty());  // flat materials get a synthesised image
  ASSERT_EQ(w.surfaces().size(), 4u + 12u);      // 4 planes + 2 boxes x 6 faces
  EXPECT_EQ(w.surfaces()[0].name, "floor");
  EXPECT_EQ(w.surfaces()[4].name, "table.front");
  EXPECT_EQ(w.surfaces()[8].name, "table.top");
  // centre: is converted to the corner; the normal is u x v.
  EXPECT_TRUE(w.surfaces()[2].corner.isApprox(Eigen::Vector3d(5, 5, 0)));
  EXPECT_TRUE(w.surfaces()[2].normal.isApprox(Eigen::Vector3d(-1, 0, 0)));
  EXPECT_FALSE(w.surfaces()[0].two_sided);
  EXPECT_TRUE(w.surfaces()[3].two_sided);  // the default
  // Box faces point outwards, and their u x v is their normal.
  for (int f = 4; f < 16; ++f) {
    const Surface& s = w.surfaces()[f];
    EXPECT_TRUE(s.u.cross(s.v).normalized().isApprox(s.normal)) << s.name;
    EXPECT_FALSE(s.two_sided);
  }
  EXPECT_TRUE(w.surfaces()[4].normal.isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(w.surfaces()[9].normal.isApprox(-Eigen::Vector3d::UnitZ()));
  // The yawed crate: its front (+x of the box) faces world +y.
  EXPECT_TRUE(w.surfaces()[10].normal.isApprox(Eigen::Vector3d::UnitY(), 1e-9));
  EXPECT_EQ(w.surfaces()[14].material, 0);  // crate top: busy
  EXPECT_EQ(w.surfaces()[10].material, 1);  // other faces: paint
  // Random texture placement: a quarter turn and an offset inside one tile.
  const Surface& floor = w.surfaces()[0];
  EXPECT_NEAR(std::fmod(floor.texture_rotation, M_PI / 2), 0.0, 1e-12);
  EXPECT_GE(floor.texture_offset.x(), 0.0);
  EXPECT_LT(floor.texture_offset.x(), 0.5);
}

TEST_F(WorldTest, RandomPlacementIsDeterministicPerSeed) {
  const auto a = World::loadFromString(kSmallWorld, "small.yaml", options());
  const auto b = World::loadFromString(kSmallWorld, "small.yaml", options());
  WorldLoadOptions other = options();
  other.seed = 99;
  const auto c = World::loadFromString(kSmallWorld, "small.yaml", other);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a.value().surfaces()[0].texture_offset, b.value().surfaces()[0].texture_offset);
  EXPECT_NE(a.value().surfaces()[0].texture_offset, c.value().surfaces()[0].texture_offset);
}

TEST_F(WorldTest, FloorHeightJumpsOverATableEdge) {
  const auto r = World::loadFromString(kSmallWorld, "small.yaml", options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  const World& w = r.value();
  // The table top spans x in [0.3, 1.7], y in [-0.4, 0.4], its top at 0.75.
  EXPECT_NEAR(*w.floorHeightBelow(1.0, 0.0, 1.5), 0.75, 1e-9);
  EXPECT_NEAR(*w.floorHeightBelow(1.69, 0.39, 1.5), 0.75, 1e-9);
  EXPECT_NEAR(*w.floorHeightBelow(1.71, 0.0, 1.5), 0.0, 1e-9);  // just past the edge: the floor
  EXPECT_NEAR(*w.floorHeightBelow(1.0, 0.41, 1.5), 0.0, 1e-9);
  // Under the table (a drone below its top), the floor.
  EXPECT_NEAR(*w.floorHeightBelow(1.0, 0.0, 0.5), 0.0, 1e-9);
  // The one-sided ceiling faces down: never a floor, even from above the room.
  EXPECT_NEAR(*w.floorHeightBelow(3.0, 3.0), 0.0, 1e-9);
  // The yawed crate: 1 m along world y, 0.5 m along world x, 0.5 m high.
  EXPECT_NEAR(*w.floorHeightBelow(-2.0, 2.45, 2.0), 0.5, 1e-9);
  EXPECT_NEAR(*w.floorHeightBelow(-2.2, 2.0, 2.0), 0.5, 1e-9);
  EXPECT_NEAR(*w.floorHeightBelow(-2.3, 2.0, 2.0), 0.0, 1e-9);
  // A two-sided sheet at 0.5 m counts from above.
  EXPECT_NEAR(*w.floorHeightBelow(-3.5, -3.5, 2.0), 0.5, 1e-9);
  // Outside the floor: nothing below.
  EXPECT_FALSE(w.floorHeightBelow(20.0, 0.0, 2.0).has_value());
  // A sweep across the table edge changes height in one step, where the edge is.
  double last = *w.floorHeightBelow(1.0, 0.0, 1.5);
  int jumps = 0;
  for (double x = 1.0; x < 2.5; x += 0.01) {
    const double h = *w.floorHeightBelow(x, 0.0, 1.5);
    if (std::abs(h - last) > 0.5) {
      ++jumps;
      EXPECT_NEAR(x, 1.7, 0.011);
    }
    last = h;
  }
  EXPECT_EQ(jumps, 1);
}

TEST_F(WorldTest, TextureQualityBelow) {
  const auto r = World::loadFromString(kSmallWorld, "small.yaml", options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  const World& w = r.value();
  const double busy = w.textureQualityBelow(3.0, 3.0, 1.0);  // floor: random texture
  EXPECT_GT(busy, 0.8);
  EXPECT_NEAR(busy, w.materials()[0].texture_quality, 1e-12);
  // The paint material is a flat colour with a little noise: poor texture.
  EXPECT_LT(w.materials()[1].texture_quality, 0.15);
  EXPECT_NEAR(w.textureQualityBelow(-3.5, -3.5, 1.0), w.materials()[1].texture_quality, 1e-12);  // the sheet
  EXPECT_NEAR(w.textureQualityBelow(-3.5, -3.5, 0.4), busy, 1e-12);  // under the sheet: the floor
  EXPECT_NEAR(w.textureQualityBelow(-2.0, 2.0, 1.0), busy, 1e-12);   // the crate's top
  EXPECT_EQ(w.textureQualityBelow(50.0, 0.0), 0.0);
}

TEST_F(WorldTest, CastRay) {
  const auto r = World::loadFromString(kSmallWorld, "small.yaml", options());
  ASSERT_TRUE(r.ok()) << r.error().message;
  const World& w = r.value();
  const auto hit = w.castRay(Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(2, 0, 0));  // not normalised
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 5.0, 1e-9);
  EXPECT_EQ(w.surfaces()[hit->surface].name, "wall");
  EXPECT_TRUE(hit->normal.isApprox(Eigen::Vector3d(-1, 0, 0)));
  // From behind a one-sided wall the ray passes through it.
  EXPECT_FALSE(w.castRay(Eigen::Vector3d(6, 0, 1.5), Eigen::Vector3d(-1, 0, 0), 0.5).has_value());
  // The table's side face occludes the wall; max_distance cuts the ray short.
  const auto t = w.castRay(Eigen::Vector3d(-1, 0, 0.735), Eigen::Vector3d(1, 0, 0));
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->distance, 1.3, 1e-9);
  EXPECT_EQ(w.surfaces()[t->surface].name, "table.back");
  EXPECT_FALSE(w.castRay(Eigen::Vector3d(-1, 0, 0.735), Eigen::Vector3d(1, 0, 0), 1.2).has_value());
  // Straight up hits the ceiling's front side.
  const auto up = w.castRay(Eigen::Vector3d(3, 3, 1), Eigen::Vector3d(0, 0, 1));
  ASSERT_TRUE(up.has_value());
  EXPECT_NEAR(up->point.z(), 3.0, 1e-9);
}

TEST_F(WorldTest, DefaultWorldLoadsAndIsPlausible) {
  // Extract the archived textures the way scripts/setup does, into a scratch directory.
  const std::string out = dir_ + "/textures";
  const std::string cmd = "/usr/bin/python3 " + std::string(ARDRONE_NAV_SOURCE_DIR) +
                          "/scripts/extract_textures.py --out " + out + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "scripts/extract_textures.py failed (are the texture packages installed?)";
  WorldLoadOptions o;
  o.variables["textures"] = out;
  const auto r = World::load(std::string(ARDRONE_NAV_SOURCE_DIR) + "/worlds/room.yaml", o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const World& w = r.value();
  EXPECT_EQ(w.name(), "room");
  // About 8 x 6 x 2.8 m: floor at 0 everywhere in the room, ceiling at 2.8.
  EXPECT_NEAR(*w.floorHeightBelow(-2.5, -2.5, 2.0), 0.0, 1e-3);
  EXPECT_NEAR(*w.floorHeightBelow(4.4, 2.9, 2.0), 0.0, 1e-3);
  const auto up = w.castRay(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1));
  ASSERT_TRUE(up.has_value());
  EXPECT_NEAR(up->point.z(), 2.8, 1e-9);
  const auto lamp = w.castRay(Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(0, 0, 1));
  ASSERT_TRUE(lamp.has_value());
  EXPECT_NEAR(lamp->point.z(), 2.74, 1e-9);  // the ceiling lamp hangs 6 cm
  // The table top and the ultrasonic jump at its edge.
  EXPECT_NEAR(*w.floorHeightBelow(2.6, -1.5, 1.5), 0.75, 1e-3);
  EXPECT_NEAR(*w.floorHeightBelow(2.6, -0.9, 1.5), 0.0, 1e-9);      // beside the table
  EXPECT_NEAR(*w.floorHeightBelow(1.3, 0.2, 1.5), 0.004, 1e-9);     // the rug, 4 mm thick
  // Walls all round: a horizontal ray from the centre hits something within the room in every direction.
  for (int k = 0; k < 36; ++k) {
    const double a = k * M_PI / 18.0;
    const auto h = w.castRay(Eigen::Vector3d(1, 0, 1.2), Eigen::Vector3d(std::cos(a), std::sin(a), 0));
    ASSERT_TRUE(h.has_value()) << "no wall at " << k * 10 << " deg";
    EXPECT_LT(h->distance, 5.0);
  }
  // Poor-texture regions exist (white paint) next to rich ones (parquet, books, posters).
  int poor = 0, rich = 0;
  for (const Material& m : w.materials()) {
    if (m.texture_quality < 0.2) ++poor;
    if (m.texture_quality > 0.6) ++rich;
  }
  EXPECT_GE(poor, 2);
  EXPECT_GE(rich, 10);
  EXPECT_GT(w.textureQualityBelow(0.0, -2.0, 1.0), 0.4);  // parquet
  // The floor-only world.
  const auto empty = World::load(std::string(ARDRONE_NAV_SOURCE_DIR) + "/worlds/empty.yaml", o);
  ASSERT_TRUE(empty.ok()) << empty.error().message;
  EXPECT_EQ(empty.value().surfaces().size(), 1u);
  EXPECT_NEAR(*empty.value().floorHeightBelow(15.0, -15.0, 3.0), 0.0, 1e-9);
  EXPECT_GT(w.textureQualityBelow(1.3, 0.2, 1.0), 0.9);   // the rug
}

// ---------------------------------------------------------------------------------------------------------------
// Validation: each error names the file, the line of the offending node, the field's path and what is wrong.

const char* const kMat = "materials:\n  m: {colour: [1, 2, 3]}\n";

TEST_F(WorldTest, ErrorSyntax) {
  expectError("materials:\n  m: {colour: [1, 2, 3]\nplanes: []\n", WorldErrorCode::Syntax, 3, "", "YAML syntax");
}

TEST_F(WorldTest, ErrorFileUnreadable) {
  const auto r = World::load("/nonexistent/room.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, WorldErrorCode::FileUnreadable);
  EXPECT_EQ(r.error().message, "/nonexistent/room.yaml: cannot open the world file");
}

TEST_F(WorldTest, ErrorRootNotAMap) {
  expectError("- 1\n- 2\n", WorldErrorCode::BadValue, 1, "", "expected a map");
}

TEST_F(WorldTest, ErrorUnknownTopLevelField) {
  expectError(std::string(kMat) + "plane:\n  - {}\n", WorldErrorCode::UnknownField, 3, "plane", "unknown field");
}

TEST_F(WorldTest, ErrorMissingMaterials) {
  expectError("name: x\nplanes: []\n", WorldErrorCode::MissingField, 1, "materials", "missing");
}

TEST_F(WorldTest, ErrorNoSurfaces) {
  expectError(kMat, WorldErrorCode::MissingField, 1, "", "no planes and no boxes");
}

TEST_F(WorldTest, ErrorMaterialNeedsTextureOrColour) {
  expectError("materials:\n  m: {tile: 1}\n", WorldErrorCode::MissingField, 2, "materials.m",
              "exactly one of texture");
  expectError("materials:\n  m: {colour: [1, 2, 3], texture: a.png, tile: 1}\n", WorldErrorCode::BadValue, 2,
              "materials.m", "exactly one of texture");
}

TEST_F(WorldTest, ErrorUnknownMaterialField) {
  expectError("materials:\n  m:\n    colour: [1, 2, 3]\n    colur: 4\n", WorldErrorCode::UnknownField, 4,
              "materials.m.colur", "unknown field");
}

TEST_F(WorldTest, ErrorDuplicateMaterial) {
  expectError("materials:\n  m: {colour: [1, 2, 3]}\n  m: {colour: [1, 2, 3]}\n", WorldErrorCode::DuplicateName, 3,
              "materials.m", "defined twice");
}

TEST_F(WorldTest, ErrorBadColour) {
  expectError("materials:\n  m: {colour: [1, 2, 300]}\n", WorldErrorCode::BadValue, 2, "materials.m.colour",
              "0..255");
  expectError("materials:\n  m: {colour: [1, 2]}\n", WorldErrorCode::BadValue, 2, "materials.m.colour",
              "expected 3 numbers");
}

TEST_F(WorldTest, ErrorBadTile) {
  expectError("materials:\n  m: {texture: \"${textures}/busy.png\", tile: -1}\n", WorldErrorCode::BadValue, 2,
              "materials.m.tile", "positive");
  expectError("materials:\n  m: {texture: \"${textures}/busy.png\", tile: [1, 0]}\n", WorldErrorCode::BadValue, 2,
              "materials.m.tile", "2 positive numbers");
  expectError("materials:\n  m: {texture: \"${textures}/busy.png\"}\n", WorldErrorCode::MissingField, 2,
              "materials.m.tile", "missing");
}

TEST_F(WorldTest, ErrorBadRandomRotation) {
  expectError("materials:\n  m: {texture: \"${textures}/busy.png\", tile: 1,\n      random_rotation: sometimes}\n",
              WorldErrorCode::BadValue, 3, "materials.m.random_rotation", "none, quarter or any");
}

TEST_F(WorldTest, ErrorFitWithRandomPlacement) {
  expectError("materials:\n  m: {texture: \"${textures}/busy.png\", tile: fit, random_offset: true}\n",
              WorldErrorCode::BadValue, 2, "materials.m", "cannot have a random offset");
}

TEST_F(WorldTest, ErrorBrightnessOutOfRange) {
  expectError("materials:\n  m: {colour: [1, 2, 3], brightness: 1.5}\n", WorldErrorCode::BadValue, 2,
              "materials.m.brightness", "[0, 1]");
}

TEST_F(WorldTest, ErrorTextureMissingNamesFileAndPackage) {
  expectError("materials:\n  m: {texture: /usr/share/nothing/here.jpg, package: opencv-doc, tile: 1}\n",
              WorldErrorCode::TextureMissing, 2, "materials.m.texture",
              "texture file /usr/share/nothing/here.jpg not found (from Debian package opencv-doc)");
}

TEST_F(WorldTest, ErrorTextureUnreadable) {
  expectError("materials:\n  m: {texture: \"${textures}/not_an_image.png\", tile: 1}\n",
              WorldErrorCode::TextureUnreadable, 2, "materials.m.texture", "not an image");
}

TEST_F(WorldTest, ErrorUnknownVariable) {
  expectError("materials:\n  m: {texture: \"${texturez}/busy.png\", tile: 1}\n", WorldErrorCode::UnknownVariable, 2,
              "materials.m.texture", "unknown variable ${texturez}");
}

TEST_F(WorldTest, TexturePathsRelativeToTheWorldFile) {
  const std::string yaml = "materials:\n  m: {texture: busy.png, tile: 1}\n"
                           "planes:\n  - {name: p, corner: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], material: m}\n";
  const auto r = World::loadFromString(yaml, dir_ + "/w.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().materials()[0].texture_path, dir_ + "/busy.png");
}

TEST_F(WorldTest, ErrorPlaneFields) {
  const std::string head = kMat;
  expectError(head + "planes:\n  - {name: p, corner: [0, 0, 0], v: [0, 1, 0], material: m}\n",
              WorldErrorCode::MissingField, 4, "planes[0].u", "missing");
  expectError(head + "planes:\n  - {name: p, corner: [0, 0], u: [1, 0, 0], v: [0, 1, 0], material: m}\n",
              WorldErrorCode::BadValue, 4, "planes[0].corner", "expected 3 numbers");
  expectError(head + "planes:\n  - {name: p, corner: [0, 0, 0], centre: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0],\n"
                     "     material: m}\n",
              WorldErrorCode::BadValue, 4, "planes[0]", "exactly one of corner or centre");
  expectError(head + "planes:\n  - {name: p, corner: [0, 0, 0], u: [1, 0, 0],\n     v: [1, 1, 0], material: m}\n",
              WorldErrorCode::BadValue, 5, "planes[0].v", "perpendicular");
  expectError(head + "planes:\n  - {name: p, corner: [0, 0, 0], u: [0, 0, 0], v: [0, 1, 0], material: m}\n",
              WorldErrorCode::BadValue, 4, "planes[0].u", "must not be zero");
  expectError(head + "planes:\n  - {name: p, corner: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0],\n     material: n}\n",
              WorldErrorCode::UnknownMaterial, 5, "planes[0].material", "no material called 'n'");
  expectError(head + "planes:\n  - {name: p, corner: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], material: m,\n"
                     "     two_sided: maybe}\n",
              WorldErrorCode::BadValue, 5, "planes[0].two_sided", "true or false");
  expectError(head + "planes:\n  - {name: p, corner: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], material: m}\n"
                     "  - {name: p, corner: [0, 0, 1], u: [1, 0, 0], v: [0, 1, 0], material: m}\n",
              WorldErrorCode::DuplicateName, 5, "planes[1].name", "used twice");
  expectError(head + "planes: {a: 1}\n", WorldErrorCode::BadValue, 3, "planes", "expected a list");
}

TEST_F(WorldTest, ErrorBoxFields) {
  const std::string head = std::string(kMat) +
                           "planes:\n  - {name: floor, corner: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], material: m}\n"
                           "boxes:\n"
                           "  - {name: a, centre: [0, 0, 0], size: [1, 1, 1], material: m}\n"
                           "  - {name: b, centre: [0, 0, 0], size: [1, 1, 1], material: m}\n";
  // The brief's example: line of the field, path with the index, what is wrong.
  expectError(head + "  - {name: c, centre: [0, 0, 0],\n     size: [1, -2, 1], material: m}\n",
              WorldErrorCode::BadValue, 9, "boxes[2].size", "expected 3 positive numbers");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1], material: m}\n", WorldErrorCode::BadValue, 8,
              "boxes[2].size", "expected 3 positive numbers");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1, x], material: m}\n", WorldErrorCode::BadValue,
              8, "boxes[2].size", "expected 3 positive numbers");
  expectError(head + "  - {name: c, size: [1, 1, 1], material: m}\n", WorldErrorCode::MissingField, 8,
              "boxes[2].centre", "missing");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1, 1]}\n", WorldErrorCode::MissingField, 8,
              "boxes[2].material", "missing");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1, 1], faces: {top: m}}\n",
              WorldErrorCode::MissingField, 8, "boxes[2].material", "every one of front");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1, 1], material: m, faces: {roof: m}}\n",
              WorldErrorCode::UnknownField, 8, "boxes[2].faces.roof", "unknown field");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1, 1], material: m, faces: {top: x}}\n",
              WorldErrorCode::UnknownMaterial, 8, "boxes[2].faces.top", "no material called 'x'");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1, 1], material: m, yaw_deg: 400}\n",
              WorldErrorCode::BadValue, 8, "boxes[2].yaw_deg", "[-360, 360]");
  expectError(head + "  - {name: c, centre: [0, 0, 0], size: [1, 1, 1], material: m, yaw: 4}\n",
              WorldErrorCode::UnknownField, 8, "boxes[2].yaw", "unknown field");
  expectError(head + "  - {name: a, centre: [0, 0, 0], size: [1, 1, 1], material: m}\n",
              WorldErrorCode::DuplicateName, 8, "boxes[2].name", "used twice");
  expectError(head + "  - {name: floor, centre: [0, 0, 0], size: [1, 1, 1], material: m}\n",
              WorldErrorCode::DuplicateName, 8, "boxes[2].name", "used twice");
}

TEST_F(WorldTest, ErrorLighting) {
  const std::string tail = "planes:\n  - {name: p, corner: [0, 0, 0], u: [1, 0, 0], v: [0, 1, 0], material: m}\n";
  expectError(std::string(kMat) + "lighting: {ambient: 0.8, diffuse: 0.4}\n" + tail, WorldErrorCode::BadValue, 3,
              "lighting", "must not exceed 1");
  expectError(std::string(kMat) + "lighting: {direction: [0, 0, 0]}\n" + tail, WorldErrorCode::BadValue, 3,
              "lighting.direction", "must not be zero");
  expectError(std::string(kMat) + "lighting: {ambient: high}\n" + tail, WorldErrorCode::BadValue, 3,
              "lighting.ambient", "expected a number");
  expectError(std::string(kMat) + "lighting: {sun: 1}\n" + tail, WorldErrorCode::UnknownField, 3, "lighting.sun",
              "unknown field");
}

TEST_F(WorldTest, ErrorSeed) {
  expectError(std::string(kMat) + "seed: -3\n", WorldErrorCode::BadValue, 3, "seed", "integer >= 0");
}

}  // namespace
