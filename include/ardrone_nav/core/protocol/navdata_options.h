/**
 * @file navdata_options.h
 * @brief The navdata option blocks of AR.Drone 2.0 firmware (tags 0..27), field by field, in wire units.
 *
 * Each struct holds the payload of one option (the 4-byte `{uint16 tag, uint16 size}` prefix is not stored) in
 * the field order of the SDK's `Soft/Common/navdata_common.h` (ARDroneLib 2.0.1, plus the 216-byte GPS block
 * that firmware 2.4 sends under tag 27). The "@ N" in each comment is the field's byte offset from the start of
 * the option, tag included, as the SDK header and the protocol notes count it.
 *
 * Values are exactly what the drone sends (raw wire units, noted per field); conversions to SI live in
 * units.h only. Wire `bool_t` fields are 32-bit integers and stay integers here, so that a decoded value is
 * always the wire value and never an invalid `bool`.
 *
 * Every struct has a static `visitFields(visitor, objects...)` that names its fields in wire order. It is the
 * single source of truth for the layout: the codec decodes, encodes and sizes options through it (and checks
 * at compile time that each option's encoded size equals kWireSize), and tools can use it to print or compare
 * every field without repeating the list. The visitor is called as `visitor("name", object.field...)` once per
 * field, with one field reference per object passed; a field is an arithmetic type or a (nested) std::array of
 * one, and its wire encoding is its elements in index order, each little-endian with sizeof(element) bytes.
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace ardrone_nav {
namespace core {

/// Option tags of SDK 2.0 (`navdata_tag_t`); the value is also the bit index in `general:navdata_options`.
enum class NavdataTag : std::uint16_t {
  Demo = 0,
  Time = 1,
  RawMeasures = 2,
  PhysMeasures = 3,
  GyrosOffsets = 4,
  EulerAngles = 5,
  References = 6,
  Trims = 7,
  RcReferences = 8,
  Pwm = 9,
  Altitude = 10,
  VisionRaw = 11,
  VisionOf = 12,
  Vision = 13,
  VisionPerf = 14,
  TrackersSend = 15,
  VisionDetect = 16,
  Watchdog = 17,
  AdcDataFrame = 18,
  VideoStream = 19,
  Games = 20,
  PressureRaw = 21,
  Magneto = 22,
  WindSpeed = 23,
  KalmanPressure = 24,
  HdvideoStream = 25,
  Wifi = 26,
  Gps = 27,  ///< "zimmu_3000" in the SDK 2.0 headers; firmware >= 2.4 sends the 216-byte GPS block here
  Checksum = 0xFFFF,
};

/// Number of option tags this codec knows (0..27); tags from kNavdataNumTags up are skipped by size.
constexpr std::size_t kNavdataNumTags = 28;

/// Wire size of each option (tag and size fields included), indexed by tag, as a real full-mode packet has them.
constexpr std::array<std::uint16_t, kNavdataNumTags> kNavdataOptionSizes = {
    148, 8, 52, 46, 16, 12, 88, 16, 24, 76, 56, 16, 44, 92, 108, 364, 328, 8, 40, 65, 12, 18, 75, 56, 72, 32, 8, 216};

/// Size of the checksum option (tag 0xFFFF), the last option of every packet.
constexpr std::uint16_t kNavdataChecksumSize = 8;

/// The SDK's bit for a tag in an option mask (`NAVDATA_OPTION_MASK`).
constexpr std::uint32_t navdataOptionBit(NavdataTag tag) { return std::uint32_t{1} << static_cast<unsigned>(tag); }

// Shorthands for the fixed-size arrays of the SDK structs.
using NavdataVector2f = std::array<float, 2>;   ///< SDK vector21_t: x, y
using NavdataVector3f = std::array<float, 3>;   ///< SDK vector31_t: x, y, z
using NavdataMatrix33f = std::array<float, 9>;  ///< SDK matrix33_t: m11, m12, m13, m21, ..., m33 (row-major)

/// Tag 0 (148 bytes): the minimal navigation data sent in demo mode (and in full mode).
struct NavdataDemo {
  static constexpr NavdataTag kTag = NavdataTag::Demo;
  static constexpr std::uint16_t kWireSize = 148;

  std::uint32_t ctrl_state = 0;              ///< @ 4: major state << 16 | minor state (see NavdataCtrlState)
  std::uint32_t vbat_flying_percentage = 0;  ///< @ 8: battery, percent
  float theta = 0;                           ///< @ 12: pitch, millidegrees
  float phi = 0;                             ///< @ 16: roll, millidegrees
  float psi = 0;                             ///< @ 20: yaw, millidegrees (+-180000)
  std::int32_t altitude = 0;                 ///< @ 24: altitude, mm (the SDK comment says cm; the firmware sends mm)
  float vx = 0;                              ///< @ 28: body-frame velocity x, mm/s
  float vy = 0;                              ///< @ 32: body-frame velocity y, mm/s
  float vz = 0;                              ///< @ 36: body-frame velocity z, mm/s
  std::uint32_t num_frames = 0;              ///< @ 40: streamed frame index
  NavdataMatrix33f detection_camera_rot{};   ///< @ 44: deprecated
  NavdataVector3f detection_camera_trans{};  ///< @ 80: deprecated
  std::uint32_t detection_tag_index = 0;     ///< @ 92: deprecated
  std::uint32_t detection_camera_type = 0;   ///< @ 96: type of tag searched in detection
  NavdataMatrix33f drone_camera_rot{};       ///< @ 100: deprecated
  NavdataVector3f drone_camera_trans{};      ///< @ 136: deprecated

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("ctrl_state", s.ctrl_state...);
    v("vbat_flying_percentage", s.vbat_flying_percentage...);
    v("theta", s.theta...);
    v("phi", s.phi...);
    v("psi", s.psi...);
    v("altitude", s.altitude...);
    v("vx", s.vx...);
    v("vy", s.vy...);
    v("vz", s.vz...);
    v("num_frames", s.num_frames...);
    v("detection_camera_rot", s.detection_camera_rot...);
    v("detection_camera_trans", s.detection_camera_trans...);
    v("detection_tag_index", s.detection_tag_index...);
    v("detection_camera_type", s.detection_camera_type...);
    v("drone_camera_rot", s.drone_camera_rot...);
    v("drone_camera_trans", s.drone_camera_trans...);
  }
};

/// Tag 1 (8 bytes): the drone's clock.
struct NavdataTime {
  static constexpr NavdataTag kTag = NavdataTag::Time;
  static constexpr std::uint16_t kWireSize = 8;

  std::uint32_t time = 0;  ///< @ 4: 11 high bits seconds, 21 low bits microseconds (units.h: navdataTimeToSeconds)

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("time", s.time...);
  }
};

/// Tag 2 (52 bytes): raw sensor measurements.
struct NavdataRawMeasures {
  static constexpr NavdataTag kTag = NavdataTag::RawMeasures;
  static constexpr std::uint16_t kWireSize = 52;

  std::array<std::uint16_t, 3> raw_accs{};     ///< @ 4: filtered accelerometers x, y, z, LSB
  std::array<std::int16_t, 3> raw_gyros{};     ///< @ 10: filtered gyrometers x, y, z, LSB
  std::array<std::int16_t, 2> raw_gyros_110{}; ///< @ 16: gyrometers x, y in the 110 deg/s range, LSB
  std::uint32_t vbat_raw = 0;                  ///< @ 20: battery voltage, mV
  std::uint16_t us_debut_echo = 0;             ///< @ 24: ultrasound echo start
  std::uint16_t us_fin_echo = 0;               ///< @ 26: ultrasound echo end
  std::uint16_t us_association_echo = 0;       ///< @ 28
  std::uint16_t us_distance_echo = 0;          ///< @ 30
  std::uint16_t us_courbe_temps = 0;           ///< @ 32
  std::uint16_t us_courbe_valeur = 0;          ///< @ 34
  std::uint16_t us_courbe_ref = 0;             ///< @ 36
  std::uint16_t flag_echo_ini = 0;             ///< @ 38
  std::uint16_t nb_echo = 0;                   ///< @ 40
  std::uint32_t sum_echo = 0;                  ///< @ 42
  std::int32_t alt_temp_raw = 0;               ///< @ 46: ultrasound altitude, mm
  std::int16_t gradient = 0;                   ///< @ 50

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("raw_accs", s.raw_accs...);
    v("raw_gyros", s.raw_gyros...);
    v("raw_gyros_110", s.raw_gyros_110...);
    v("vbat_raw", s.vbat_raw...);
    v("us_debut_echo", s.us_debut_echo...);
    v("us_fin_echo", s.us_fin_echo...);
    v("us_association_echo", s.us_association_echo...);
    v("us_distance_echo", s.us_distance_echo...);
    v("us_courbe_temps", s.us_courbe_temps...);
    v("us_courbe_valeur", s.us_courbe_valeur...);
    v("us_courbe_ref", s.us_courbe_ref...);
    v("flag_echo_ini", s.flag_echo_ini...);
    v("nb_echo", s.nb_echo...);
    v("sum_echo", s.sum_echo...);
    v("alt_temp_raw", s.alt_temp_raw...);
    v("gradient", s.gradient...);
  }
};

/// Tag 3 (46 bytes): calibrated inertial measurements.
struct NavdataPhysMeasures {
  static constexpr NavdataTag kTag = NavdataTag::PhysMeasures;
  static constexpr std::uint16_t kWireSize = 46;

  float accs_temp = 0;              ///< @ 4: accelerometer temperature
  std::uint16_t gyro_temp = 0;      ///< @ 8: gyrometer temperature
  NavdataVector3f phys_accs{};      ///< @ 10: accelerations x, y, z, mg
  NavdataVector3f phys_gyros{};     ///< @ 22: angular rates x, y, z, deg/s
  std::uint32_t alim3v3 = 0;        ///< @ 34: 3.3 V supply, LSB (SDK alim3V3)
  std::uint32_t vref_epson = 0;     ///< @ 38: Epson gyro reference voltage, LSB (SDK vrefEpson)
  std::uint32_t vref_idg = 0;       ///< @ 42: IDG gyro reference voltage, LSB (SDK vrefIDG)

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("accs_temp", s.accs_temp...);
    v("gyro_temp", s.gyro_temp...);
    v("phys_accs", s.phys_accs...);
    v("phys_gyros", s.phys_gyros...);
    v("alim3v3", s.alim3v3...);
    v("vref_epson", s.vref_epson...);
    v("vref_idg", s.vref_idg...);
  }
};

/// Tag 4 (16 bytes): gyrometer offsets.
struct NavdataGyrosOffsets {
  static constexpr NavdataTag kTag = NavdataTag::GyrosOffsets;
  static constexpr std::uint16_t kWireSize = 16;

  NavdataVector3f offset_g{};  ///< @ 4: offsets x, y, z

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("offset_g", s.offset_g...);
  }
};

/// Tag 5 (12 bytes): accelerometer-derived Euler angles.
struct NavdataEulerAngles {
  static constexpr NavdataTag kTag = NavdataTag::EulerAngles;
  static constexpr std::uint16_t kWireSize = 12;

  float theta_a = 0;  ///< @ 4: pitch, millidegrees
  float phi_a = 0;    ///< @ 8: roll, millidegrees

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("theta_a", s.theta_a...);
    v("phi_a", s.phi_a...);
  }
};

/// Tag 6 (88 bytes): control references.
struct NavdataReferences {
  static constexpr NavdataTag kTag = NavdataTag::References;
  static constexpr std::uint16_t kWireSize = 88;

  std::int32_t ref_theta = 0;     ///< @ 4: millidegrees
  std::int32_t ref_phi = 0;       ///< @ 8: millidegrees
  std::int32_t ref_theta_i = 0;   ///< @ 12: (SDK ref_theta_I)
  std::int32_t ref_phi_i = 0;     ///< @ 16: (SDK ref_phi_I)
  std::int32_t ref_pitch = 0;     ///< @ 20
  std::int32_t ref_roll = 0;      ///< @ 24
  std::int32_t ref_yaw = 0;       ///< @ 28
  std::int32_t ref_psi = 0;       ///< @ 32
  float vx_ref = 0;               ///< @ 36
  float vy_ref = 0;               ///< @ 40
  float theta_mod = 0;            ///< @ 44
  float phi_mod = 0;              ///< @ 48
  float k_v_x = 0;                ///< @ 52
  float k_v_y = 0;                ///< @ 56
  std::uint32_t k_mode = 0;       ///< @ 60
  float ui_time = 0;              ///< @ 64
  float ui_theta = 0;             ///< @ 68
  float ui_phi = 0;               ///< @ 72
  float ui_psi = 0;               ///< @ 76
  float ui_psi_accuracy = 0;      ///< @ 80
  std::int32_t ui_seq = 0;        ///< @ 84

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("ref_theta", s.ref_theta...);
    v("ref_phi", s.ref_phi...);
    v("ref_theta_i", s.ref_theta_i...);
    v("ref_phi_i", s.ref_phi_i...);
    v("ref_pitch", s.ref_pitch...);
    v("ref_roll", s.ref_roll...);
    v("ref_yaw", s.ref_yaw...);
    v("ref_psi", s.ref_psi...);
    v("vx_ref", s.vx_ref...);
    v("vy_ref", s.vy_ref...);
    v("theta_mod", s.theta_mod...);
    v("phi_mod", s.phi_mod...);
    v("k_v_x", s.k_v_x...);
    v("k_v_y", s.k_v_y...);
    v("k_mode", s.k_mode...);
    v("ui_time", s.ui_time...);
    v("ui_theta", s.ui_theta...);
    v("ui_phi", s.ui_phi...);
    v("ui_psi", s.ui_psi...);
    v("ui_psi_accuracy", s.ui_psi_accuracy...);
    v("ui_seq", s.ui_seq...);
  }
};

/// Tag 7 (16 bytes): trims.
struct NavdataTrims {
  static constexpr NavdataTag kTag = NavdataTag::Trims;
  static constexpr std::uint16_t kWireSize = 16;

  float angular_rates_trim_r = 0;     ///< @ 4
  float euler_angles_trim_theta = 0;  ///< @ 8: millidegrees
  float euler_angles_trim_phi = 0;    ///< @ 12: millidegrees

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("angular_rates_trim_r", s.angular_rates_trim_r...);
    v("euler_angles_trim_theta", s.euler_angles_trim_theta...);
    v("euler_angles_trim_phi", s.euler_angles_trim_phi...);
  }
};

/// Tag 8 (24 bytes): radio-control references.
struct NavdataRcReferences {
  static constexpr NavdataTag kTag = NavdataTag::RcReferences;
  static constexpr std::uint16_t kWireSize = 24;

  std::int32_t rc_ref_pitch = 0;  ///< @ 4
  std::int32_t rc_ref_roll = 0;   ///< @ 8
  std::int32_t rc_ref_yaw = 0;    ///< @ 12
  std::int32_t rc_ref_gaz = 0;    ///< @ 16
  std::int32_t rc_ref_ag = 0;     ///< @ 20

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("rc_ref_pitch", s.rc_ref_pitch...);
    v("rc_ref_roll", s.rc_ref_roll...);
    v("rc_ref_yaw", s.rc_ref_yaw...);
    v("rc_ref_gaz", s.rc_ref_gaz...);
    v("rc_ref_ag", s.rc_ref_ag...);
  }
};

/// Tag 9 (76 bytes): motor commands. Later ARDroneLib headers append motorN_status (92 bytes); 2.x firmware
/// sends 76, and a longer block decodes as this prefix (see NavdataPacket::oversized).
struct NavdataPwm {
  static constexpr NavdataTag kTag = NavdataTag::Pwm;
  static constexpr std::uint16_t kWireSize = 76;

  std::array<std::uint8_t, 4> motor{};           ///< @ 4: PWM of motors 1..4 (SDK motor1..motor4)
  std::array<std::uint8_t, 4> sat_motor{};       ///< @ 8: saturated PWM of motors 1..4 (SDK sat_motor1..4)
  float gaz_feed_forward = 0;                    ///< @ 12
  float gaz_altitude = 0;                        ///< @ 16
  float altitude_integral = 0;                   ///< @ 20
  float vz_ref = 0;                              ///< @ 24
  std::int32_t u_pitch = 0;                      ///< @ 28
  std::int32_t u_roll = 0;                       ///< @ 32
  std::int32_t u_yaw = 0;                        ///< @ 36
  float yaw_u_i = 0;                             ///< @ 40: (SDK yaw_u_I)
  std::int32_t u_pitch_planif = 0;               ///< @ 44
  std::int32_t u_roll_planif = 0;                ///< @ 48
  std::int32_t u_yaw_planif = 0;                 ///< @ 52
  float u_gaz_planif = 0;                        ///< @ 56
  std::array<std::uint16_t, 4> current_motor{};  ///< @ 60: currents of motors 1..4 (SDK current_motor1..4)
  float altitude_prop = 0;                       ///< @ 68
  float altitude_der = 0;                        ///< @ 72

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("motor", s.motor...);
    v("sat_motor", s.sat_motor...);
    v("gaz_feed_forward", s.gaz_feed_forward...);
    v("gaz_altitude", s.gaz_altitude...);
    v("altitude_integral", s.altitude_integral...);
    v("vz_ref", s.vz_ref...);
    v("u_pitch", s.u_pitch...);
    v("u_roll", s.u_roll...);
    v("u_yaw", s.u_yaw...);
    v("yaw_u_i", s.yaw_u_i...);
    v("u_pitch_planif", s.u_pitch_planif...);
    v("u_roll_planif", s.u_roll_planif...);
    v("u_yaw_planif", s.u_yaw_planif...);
    v("u_gaz_planif", s.u_gaz_planif...);
    v("current_motor", s.current_motor...);
    v("altitude_prop", s.altitude_prop...);
    v("altitude_der", s.altitude_der...);
  }
};

/// Tag 10 (56 bytes): altitude estimation.
struct NavdataAltitude {
  static constexpr NavdataTag kTag = NavdataTag::Altitude;
  static constexpr std::uint16_t kWireSize = 56;

  std::int32_t altitude_vision = 0;  ///< @ 4: mm
  float altitude_vz = 0;             ///< @ 8: mm/s
  std::int32_t altitude_ref = 0;     ///< @ 12: mm
  std::int32_t altitude_raw = 0;     ///< @ 16: mm
  float obs_acc_z = 0;               ///< @ 20: (SDK obs_accZ)
  float obs_alt = 0;                 ///< @ 24
  NavdataVector3f obs_x{};           ///< @ 28
  std::uint32_t obs_state = 0;       ///< @ 40
  NavdataVector2f est_vb{};          ///< @ 44
  std::uint32_t est_state = 0;       ///< @ 52

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("altitude_vision", s.altitude_vision...);
    v("altitude_vz", s.altitude_vz...);
    v("altitude_ref", s.altitude_ref...);
    v("altitude_raw", s.altitude_raw...);
    v("obs_acc_z", s.obs_acc_z...);
    v("obs_alt", s.obs_alt...);
    v("obs_x", s.obs_x...);
    v("obs_state", s.obs_state...);
    v("est_vb", s.est_vb...);
    v("est_state", s.est_state...);
  }
};

/// Tag 11 (16 bytes): raw vision translation.
struct NavdataVisionRaw {
  static constexpr NavdataTag kTag = NavdataTag::VisionRaw;
  static constexpr std::uint16_t kWireSize = 16;

  float vision_tx_raw = 0;  ///< @ 4
  float vision_ty_raw = 0;  ///< @ 8
  float vision_tz_raw = 0;  ///< @ 12

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("vision_tx_raw", s.vision_tx_raw...);
    v("vision_ty_raw", s.vision_ty_raw...);
    v("vision_tz_raw", s.vision_tz_raw...);
  }
};

/// Tag 12 (44 bytes): optical flow.
struct NavdataVisionOf {
  static constexpr NavdataTag kTag = NavdataTag::VisionOf;
  static constexpr std::uint16_t kWireSize = 44;

  std::array<float, 5> of_dx{};  ///< @ 4
  std::array<float, 5> of_dy{};  ///< @ 24

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("of_dx", s.of_dx...);
    v("of_dy", s.of_dy...);
  }
};

/// Tag 13 (92 bytes): vision state and the attitude at picture capture.
struct NavdataVision {
  static constexpr NavdataTag kTag = NavdataTag::Vision;
  static constexpr std::uint16_t kWireSize = 92;

  std::uint32_t vision_state = 0;    ///< @ 4
  std::int32_t vision_misc = 0;      ///< @ 8
  float vision_phi_trim = 0;         ///< @ 12
  float vision_phi_ref_prop = 0;     ///< @ 16
  float vision_theta_trim = 0;       ///< @ 20
  float vision_theta_ref_prop = 0;   ///< @ 24
  std::int32_t new_raw_picture = 0;  ///< @ 28
  float theta_capture = 0;           ///< @ 32: millidegrees
  float phi_capture = 0;             ///< @ 36: millidegrees
  float psi_capture = 0;             ///< @ 40: millidegrees
  std::int32_t altitude_capture = 0; ///< @ 44: mm
  std::uint32_t time_capture = 0;    ///< @ 48: same 11/21-bit format as NavdataTime::time
  NavdataVector3f body_v{};          ///< @ 52: body-frame velocity x, y, z, mm/s
  float delta_phi = 0;               ///< @ 64
  float delta_theta = 0;             ///< @ 68
  float delta_psi = 0;               ///< @ 72
  std::uint32_t gold_defined = 0;    ///< @ 76
  std::uint32_t gold_reset = 0;      ///< @ 80
  float gold_x = 0;                  ///< @ 84
  float gold_y = 0;                  ///< @ 88

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("vision_state", s.vision_state...);
    v("vision_misc", s.vision_misc...);
    v("vision_phi_trim", s.vision_phi_trim...);
    v("vision_phi_ref_prop", s.vision_phi_ref_prop...);
    v("vision_theta_trim", s.vision_theta_trim...);
    v("vision_theta_ref_prop", s.vision_theta_ref_prop...);
    v("new_raw_picture", s.new_raw_picture...);
    v("theta_capture", s.theta_capture...);
    v("phi_capture", s.phi_capture...);
    v("psi_capture", s.psi_capture...);
    v("altitude_capture", s.altitude_capture...);
    v("time_capture", s.time_capture...);
    v("body_v", s.body_v...);
    v("delta_phi", s.delta_phi...);
    v("delta_theta", s.delta_theta...);
    v("delta_psi", s.delta_psi...);
    v("gold_defined", s.gold_defined...);
    v("gold_reset", s.gold_reset...);
    v("gold_x", s.gold_x...);
    v("gold_y", s.gold_y...);
  }
};

/// Tag 14 (108 bytes): vision pipeline timings.
struct NavdataVisionPerf {
  static constexpr NavdataTag kTag = NavdataTag::VisionPerf;
  static constexpr std::uint16_t kWireSize = 108;

  float time_szo = 0;                    ///< @ 4
  float time_corners = 0;                ///< @ 8
  float time_compute = 0;                ///< @ 12
  float time_tracking = 0;               ///< @ 16
  float time_trans = 0;                  ///< @ 20
  float time_update = 0;                 ///< @ 24
  std::array<float, 20> time_custom{};   ///< @ 28 (NAVDATA_MAX_CUSTOM_TIME_SAVE = 20)

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("time_szo", s.time_szo...);
    v("time_corners", s.time_corners...);
    v("time_compute", s.time_compute...);
    v("time_tracking", s.time_tracking...);
    v("time_trans", s.time_trans...);
    v("time_update", s.time_update...);
    v("time_custom", s.time_custom...);
  }
};

/// Tag 15 (364 bytes): the 6 x 5 = 30 vision trackers.
struct NavdataTrackersSend {
  static constexpr NavdataTag kTag = NavdataTag::TrackersSend;
  static constexpr std::uint16_t kWireSize = 364;
  static constexpr std::size_t kNumTrackers = 30;  ///< DEFAULT_NB_TRACKERS_WIDTH (6) * _HEIGHT (5)

  std::array<std::int32_t, kNumTrackers> locked{};                    ///< @ 4
  std::array<std::array<std::int32_t, 2>, kNumTrackers> point{};      ///< @ 124: screen_point_t {x, y}, pixels

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("locked", s.locked...);
    v("point", s.point...);
  }
};

/// Tag 16 (328 bytes): tag detection results (up to 4).
struct NavdataVisionDetect {
  static constexpr NavdataTag kTag = NavdataTag::VisionDetect;
  static constexpr std::uint16_t kWireSize = 328;
  static constexpr std::size_t kNumResults = 4;  ///< NB_NAVDATA_DETECTION_RESULTS

  using U32x4 = std::array<std::uint32_t, kNumResults>;

  std::uint32_t nb_detected = 0;                                ///< @ 4
  U32x4 type{};                                                 ///< @ 8
  U32x4 xc{};                                                   ///< @ 24: centre x, 0..1000 of the image
  U32x4 yc{};                                                   ///< @ 40: centre y, 0..1000 of the image
  U32x4 width{};                                                ///< @ 56: 0..1000 of the image
  U32x4 height{};                                               ///< @ 72: 0..1000 of the image
  U32x4 dist{};                                                 ///< @ 88: cm
  std::array<float, kNumResults> orientation_angle{};          ///< @ 104: degrees
  std::array<NavdataMatrix33f, kNumResults> rotation{};        ///< @ 120
  std::array<NavdataVector3f, kNumResults> translation{};      ///< @ 264
  U32x4 camera_source{};                                        ///< @ 312

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("nb_detected", s.nb_detected...);
    v("type", s.type...);
    v("xc", s.xc...);
    v("yc", s.yc...);
    v("width", s.width...);
    v("height", s.height...);
    v("dist", s.dist...);
    v("orientation_angle", s.orientation_angle...);
    v("rotation", s.rotation...);
    v("translation", s.translation...);
    v("camera_source", s.camera_source...);
  }
};

/// Tag 17 (8 bytes): watchdog.
struct NavdataWatchdog {
  static constexpr NavdataTag kTag = NavdataTag::Watchdog;
  static constexpr std::uint16_t kWireSize = 8;

  std::int32_t watchdog = 0;  ///< @ 4

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("watchdog", s.watchdog...);
  }
};

/// Tag 18 (40 bytes): raw ADC frame.
struct NavdataAdcDataFrame {
  static constexpr NavdataTag kTag = NavdataTag::AdcDataFrame;
  static constexpr std::uint16_t kWireSize = 40;

  std::uint32_t version = 0;                  ///< @ 4
  std::array<std::uint8_t, 32> data_frame{};  ///< @ 8

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("version", s.version...);
    v("data_frame", s.data_frame...);
  }
};

/// Tag 19 (65 bytes): video encoder and link statistics.
struct NavdataVideoStream {
  static constexpr NavdataTag kTag = NavdataTag::VideoStream;
  static constexpr std::uint16_t kWireSize = 65;

  std::uint8_t quant = 0;                   ///< @ 4: quantiser reference of the frame [1, 31]
  std::uint32_t frame_size = 0;             ///< @ 5: bytes
  std::uint32_t frame_number = 0;           ///< @ 9
  std::uint32_t atcmd_ref_seq = 0;          ///< @ 13
  std::uint32_t atcmd_mean_ref_gap = 0;     ///< @ 17: ms
  float atcmd_var_ref_gap = 0;              ///< @ 21
  std::uint32_t atcmd_ref_quality = 0;      ///< @ 25
  std::uint32_t out_bitrate = 0;            ///< @ 29: measured TCP video throughput
  std::uint32_t desired_bitrate = 0;        ///< @ 33
  std::array<std::int32_t, 5> data{};       ///< @ 37: SDK data1..data5
  std::uint32_t tcp_queue_level = 0;        ///< @ 57
  std::uint32_t fifo_queue_level = 0;       ///< @ 61

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("quant", s.quant...);
    v("frame_size", s.frame_size...);
    v("frame_number", s.frame_number...);
    v("atcmd_ref_seq", s.atcmd_ref_seq...);
    v("atcmd_mean_ref_gap", s.atcmd_mean_ref_gap...);
    v("atcmd_var_ref_gap", s.atcmd_var_ref_gap...);
    v("atcmd_ref_quality", s.atcmd_ref_quality...);
    v("out_bitrate", s.out_bitrate...);
    v("desired_bitrate", s.desired_bitrate...);
    v("data", s.data...);
    v("tcp_queue_level", s.tcp_queue_level...);
    v("fifo_queue_level", s.fifo_queue_level...);
  }
};

/// Tag 20 (12 bytes): game counters.
struct NavdataGames {
  static constexpr NavdataTag kTag = NavdataTag::Games;
  static constexpr std::uint16_t kWireSize = 12;

  std::uint32_t double_tap_counter = 0;   ///< @ 4
  std::uint32_t finish_line_counter = 0;  ///< @ 8

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("double_tap_counter", s.double_tap_counter...);
    v("finish_line_counter", s.finish_line_counter...);
  }
};

/// Tag 21 (18 bytes): raw barometer.
struct NavdataPressureRaw {
  static constexpr NavdataTag kTag = NavdataTag::PressureRaw;
  static constexpr std::uint16_t kWireSize = 18;

  std::int32_t up = 0;                ///< @ 4: uncompensated pressure, LSB
  std::int16_t ut = 0;                ///< @ 8: uncompensated temperature, LSB
  std::int32_t temperature_meas = 0;  ///< @ 10: 0.1 degC (SDK Temperature_meas)
  std::int32_t pression_meas = 0;     ///< @ 14: Pa (SDK Pression_meas)

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("up", s.up...);
    v("ut", s.ut...);
    v("temperature_meas", s.temperature_meas...);
    v("pression_meas", s.pression_meas...);
  }
};

/// Tag 22 (75 bytes): magnetometer. Later ARDroneLib headers append error_mean/var_background (83 bytes).
struct NavdataMagneto {
  static constexpr NavdataTag kTag = NavdataTag::Magneto;
  static constexpr std::uint16_t kWireSize = 75;

  std::int16_t mx = 0;                        ///< @ 4: raw, LSB
  std::int16_t my = 0;                        ///< @ 6
  std::int16_t mz = 0;                        ///< @ 8
  NavdataVector3f magneto_raw{};              ///< @ 10: body frame, mG
  NavdataVector3f magneto_rectified{};        ///< @ 22: mG
  NavdataVector3f magneto_offset{};           ///< @ 34: mG
  float heading_unwrapped = 0;                ///< @ 46: degrees
  float heading_gyro_unwrapped = 0;           ///< @ 50: degrees
  float heading_fusion_unwrapped = 0;         ///< @ 54: degrees
  std::uint8_t magneto_calibration_ok = 0;    ///< @ 58: SDK char, nonzero = calibrated
  std::uint32_t magneto_state = 0;            ///< @ 59
  float magneto_radius = 0;                   ///< @ 63
  float error_mean = 0;                       ///< @ 67
  float error_var = 0;                        ///< @ 71

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("mx", s.mx...);
    v("my", s.my...);
    v("mz", s.mz...);
    v("magneto_raw", s.magneto_raw...);
    v("magneto_rectified", s.magneto_rectified...);
    v("magneto_offset", s.magneto_offset...);
    v("heading_unwrapped", s.heading_unwrapped...);
    v("heading_gyro_unwrapped", s.heading_gyro_unwrapped...);
    v("heading_fusion_unwrapped", s.heading_fusion_unwrapped...);
    v("magneto_calibration_ok", s.magneto_calibration_ok...);
    v("magneto_state", s.magneto_state...);
    v("magneto_radius", s.magneto_radius...);
    v("error_mean", s.error_mean...);
    v("error_var", s.error_var...);
  }
};

/// Tag 23 (56 bytes): wind estimation. Later ARDroneLib headers append state_x7, state_x8 (64 bytes).
struct NavdataWindSpeed {
  static constexpr NavdataTag kTag = NavdataTag::WindSpeed;
  static constexpr std::uint16_t kWireSize = 56;

  float wind_speed = 0;                    ///< @ 4: m/s
  float wind_angle = 0;                    ///< @ 8: rad, North-East frame
  float wind_compensation_theta = 0;       ///< @ 12
  float wind_compensation_phi = 0;         ///< @ 16
  std::array<float, 6> state_x{};          ///< @ 20: SDK state_x1..state_x6
  std::array<float, 3> magneto_debug{};    ///< @ 44: SDK magneto_debug1..3

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("wind_speed", s.wind_speed...);
    v("wind_angle", s.wind_angle...);
    v("wind_compensation_theta", s.wind_compensation_theta...);
    v("wind_compensation_phi", s.wind_compensation_phi...);
    v("state_x", s.state_x...);
    v("magneto_debug", s.magneto_debug...);
  }
};

/// Tag 24 (72 bytes): barometric altitude filter.
struct NavdataKalmanPressure {
  static constexpr NavdataTag kTag = NavdataTag::KalmanPressure;
  static constexpr std::uint16_t kWireSize = 72;

  float offset_pressure = 0;                ///< @ 4
  float est_z = 0;                          ///< @ 8
  float est_zdot = 0;                       ///< @ 12
  float est_bias_pwm = 0;                   ///< @ 16: (SDK est_bias_PWM)
  float est_biais_pression = 0;             ///< @ 20
  float offset_us = 0;                      ///< @ 24: (SDK offset_US)
  float prediction_us = 0;                  ///< @ 28: (SDK prediction_US)
  float cov_alt = 0;                        ///< @ 32
  float cov_pwm = 0;                        ///< @ 36: (SDK cov_PWM)
  float cov_vitesse = 0;                    ///< @ 40
  std::int32_t bool_effet_sol = 0;          ///< @ 44: bool_t
  float somme_inno = 0;                     ///< @ 48
  std::int32_t flag_rejet_us = 0;           ///< @ 52: bool_t (SDK flag_rejet_US)
  float u_multisinus = 0;                   ///< @ 56
  float gaz_altitude = 0;                   ///< @ 60
  std::int32_t flag_multisinus = 0;         ///< @ 64: bool_t (SDK Flag_multisinus)
  std::int32_t flag_multisinus_debut = 0;   ///< @ 68: bool_t (SDK Flag_multisinus_debut)

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("offset_pressure", s.offset_pressure...);
    v("est_z", s.est_z...);
    v("est_zdot", s.est_zdot...);
    v("est_bias_pwm", s.est_bias_pwm...);
    v("est_biais_pression", s.est_biais_pression...);
    v("offset_us", s.offset_us...);
    v("prediction_us", s.prediction_us...);
    v("cov_alt", s.cov_alt...);
    v("cov_pwm", s.cov_pwm...);
    v("cov_vitesse", s.cov_vitesse...);
    v("bool_effet_sol", s.bool_effet_sol...);
    v("somme_inno", s.somme_inno...);
    v("flag_rejet_us", s.flag_rejet_us...);
    v("u_multisinus", s.u_multisinus...);
    v("gaz_altitude", s.gaz_altitude...);
    v("flag_multisinus", s.flag_multisinus...);
    v("flag_multisinus_debut", s.flag_multisinus_debut...);
  }
};

/// Tag 25 (32 bytes): HD recording to USB.
struct NavdataHdvideoStream {
  static constexpr NavdataTag kTag = NavdataTag::HdvideoStream;
  static constexpr std::uint16_t kWireSize = 32;

  std::uint32_t hdvideo_state = 0;            ///< @ 4: bit 0 FIFO full, 8 USB key present, 9 recording, 10 key full
  std::uint32_t storage_fifo_nb_packets = 0;  ///< @ 8
  std::uint32_t storage_fifo_size = 0;        ///< @ 12
  std::uint32_t usbkey_size = 0;              ///< @ 16: kbytes, 0 without a key
  std::uint32_t usbkey_freespace = 0;         ///< @ 20: kbytes, 0 without a key
  std::uint32_t frame_number = 0;             ///< @ 24: PaVE frame_number of the frame being encoded for HD
  std::uint32_t usbkey_remaining_time = 0;    ///< @ 28: s

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("hdvideo_state", s.hdvideo_state...);
    v("storage_fifo_nb_packets", s.storage_fifo_nb_packets...);
    v("storage_fifo_size", s.storage_fifo_size...);
    v("usbkey_size", s.usbkey_size...);
    v("usbkey_freespace", s.usbkey_freespace...);
    v("frame_number", s.frame_number...);
    v("usbkey_remaining_time", s.usbkey_remaining_time...);
  }
};

/// Tag 26 (8 bytes): Wi-Fi link quality.
struct NavdataWifi {
  static constexpr NavdataTag kTag = NavdataTag::Wifi;
  static constexpr std::uint16_t kWireSize = 8;

  std::uint32_t link_quality = 0;  ///< @ 4

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("link_quality", s.link_quality...);
  }
};

/// Tag 27 (216 bytes): the GPS block (Flight Recorder) of firmware >= 2.4 (`navdata_gps_t`).
struct NavdataGps {
  static constexpr NavdataTag kTag = NavdataTag::Gps;
  static constexpr std::uint16_t kWireSize = 216;
  static constexpr std::size_t kNumChannels = 12;

  double latitude = 0;                  ///< @ 4: degrees
  double longitude = 0;                 ///< @ 12: degrees
  double elevation = 0;                 ///< @ 20: m
  double hdop = 0;                      ///< @ 28
  std::uint32_t data_available = 0;     ///< @ 36
  std::int32_t zero_validated = 0;      ///< @ 40: bool_t
  std::int32_t wpt_validated = 0;       ///< @ 44: bool_t
  double lat0 = 0;                      ///< @ 48: degrees
  double long0 = 0;                     ///< @ 56: degrees
  double lat_fused = 0;                 ///< @ 64: degrees
  double long_fused = 0;                ///< @ 72: degrees
  std::uint32_t gps_state = 0;          ///< @ 80
  float x_traj = 0;                     ///< @ 84: (SDK X_traj)
  float x_ref = 0;                      ///< @ 88: (SDK X_ref)
  float y_traj = 0;                     ///< @ 92: (SDK Y_traj)
  float y_ref = 0;                      ///< @ 96: (SDK Y_ref)
  float theta_p = 0;                    ///< @ 100
  float phi_p = 0;                      ///< @ 104
  float theta_i = 0;                    ///< @ 108
  float phi_i = 0;                      ///< @ 112
  float theta_d = 0;                    ///< @ 116
  float phi_d = 0;                      ///< @ 120
  double vdop = 0;                      ///< @ 124
  double pdop = 0;                      ///< @ 132
  float speed = 0;                      ///< @ 140: m/s
  std::uint32_t last_frame_timestamp = 0;  ///< @ 144: (SDK lastFrameTimestamp)
  float degree = 0;                     ///< @ 148: course over ground, degrees
  float degree_magnetic = 0;            ///< @ 152: degrees
  float ehpe = 0;                       ///< @ 156: estimated horizontal position error
  float ehve = 0;                       ///< @ 160: estimated vertical position error
  float c_n0 = 0;                       ///< @ 164: signal to noise ratio of the four best satellites, dB-Hz
  std::uint32_t nbsat = 0;              ///< @ 168: acquired satellites
  /// @ 172: per channel {satellite id, C/N0 in dB-Hz}
  std::array<std::array<std::uint8_t, 2>, kNumChannels> channels{};
  std::int32_t is_gps_plugged = 0;      ///< @ 196: bool_t
  std::uint32_t ephemeris_status = 0;   ///< @ 200: (SDK ephemerisStatus)
  float vx_traj = 0;                    ///< @ 204
  float vy_traj = 0;                    ///< @ 208
  std::uint32_t firmware_status = 0;    ///< @ 212: (SDK firmwareStatus)

  template <typename Visitor, typename... Self>
  static constexpr void visitFields(Visitor&& v, Self&... s) {
    v("latitude", s.latitude...);
    v("longitude", s.longitude...);
    v("elevation", s.elevation...);
    v("hdop", s.hdop...);
    v("data_available", s.data_available...);
    v("zero_validated", s.zero_validated...);
    v("wpt_validated", s.wpt_validated...);
    v("lat0", s.lat0...);
    v("long0", s.long0...);
    v("lat_fused", s.lat_fused...);
    v("long_fused", s.long_fused...);
    v("gps_state", s.gps_state...);
    v("x_traj", s.x_traj...);
    v("x_ref", s.x_ref...);
    v("y_traj", s.y_traj...);
    v("y_ref", s.y_ref...);
    v("theta_p", s.theta_p...);
    v("phi_p", s.phi_p...);
    v("theta_i", s.theta_i...);
    v("phi_i", s.phi_i...);
    v("theta_d", s.theta_d...);
    v("phi_d", s.phi_d...);
    v("vdop", s.vdop...);
    v("pdop", s.pdop...);
    v("speed", s.speed...);
    v("last_frame_timestamp", s.last_frame_timestamp...);
    v("degree", s.degree...);
    v("degree_magnetic", s.degree_magnetic...);
    v("ehpe", s.ehpe...);
    v("ehve", s.ehve...);
    v("c_n0", s.c_n0...);
    v("nbsat", s.nbsat...);
    v("channels", s.channels...);
    v("is_gps_plugged", s.is_gps_plugged...);
    v("ephemeris_status", s.ephemeris_status...);
    v("vx_traj", s.vx_traj...);
    v("vy_traj", s.vy_traj...);
    v("firmware_status", s.firmware_status...);
  }
};

}  // namespace core
}  // namespace ardrone_nav
