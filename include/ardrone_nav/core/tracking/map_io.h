/**
 * @file map_io.h
 * @brief The map file: a versioned little-endian binary of the camera, the keyframes (pose, motion, level-0
 * image, measurements) and the points. Loading checks every count, index and value against the bytes that are
 * there, so any file, however damaged, gives a map or an error naming what is wrong, never a crash.
 *
 * Layout (version 1): "ARDNMAP\0", u32 version, camera (i32 width, height; f64 fx fy cx cy k1 k2 p1 p2 k3),
 * i32 next keyframe id, i32 next point id, u32 keyframes, then per keyframe: i32 id, u8 fixed, f64 time,
 * f64[7] camera_from_world (translation, quaternion x y z w), f64[6] velocity, i32 width, i32 height,
 * u8[width*height] image, u32 measurements, per measurement: i32 point, f64 x, f64 y, i32 level;
 * u32 points, per point: i32 id, f64[3] position, f64[3] normal, i32 source keyframe, i32 source level,
 * f64[2] source pixel, i32 searched, i32 found, i32 outlier count.
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/frame.h"
#include "ardrone_nav/core/tracking/map.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

constexpr std::uint32_t kMapFileVersion = 1;

/// Serialises @p map. Keyframes' descriptors are not stored (they are recomputed from the images).
std::vector<std::uint8_t> encodeMap(const Map& map, const CameraParameters& camera);
/// Parses a map file's bytes into @p map and @p camera; empty on success, else what is wrong (and where).
std::string decodeMap(const std::uint8_t* data, std::size_t size, Map& map, CameraParameters& camera,
                      const FrameConfig& frame_config = {});

/// encodeMap() to a file; empty on success, else why.
std::string saveMap(const Map& map, const CameraParameters& camera, const std::string& path);
/// decodeMap() of a file; empty on success, else why (prefixed with the path).
std::string loadMap(const std::string& path, Map& map, CameraParameters& camera, const FrameConfig& frame_config = {});

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
