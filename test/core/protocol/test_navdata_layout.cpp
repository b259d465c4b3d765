// Every field of every option at its SDK byte offset: the visitFields order (which the codec uses) against a
// table transcribed from the SDK's navdata_common.h (ARDroneLib 2.0.1; navdata_gps_t of firmware 2.4), offsets
// counted from the option's tag like the SDK and the "@ N" comments in navdata_options.h.
#include <gtest/gtest.h>

#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#include "ardrone_nav/core/protocol/navdata.h"

namespace ardrone_nav {
namespace core {
namespace {

struct FieldOffset {
  NavdataTag tag;
  const char* name;
  std::size_t offset;
};

// clang-format off
const std::vector<FieldOffset> kSdkOffsets = {
    // NavdataDemo
    {NavdataDemo::kTag, "ctrl_state", 4}, {NavdataDemo::kTag, "vbat_flying_percentage", 8},
    {NavdataDemo::kTag, "theta", 12}, {NavdataDemo::kTag, "phi", 16}, {NavdataDemo::kTag, "psi", 20},
    {NavdataDemo::kTag, "altitude", 24}, {NavdataDemo::kTag, "vx", 28}, {NavdataDemo::kTag, "vy", 32},
    {NavdataDemo::kTag, "vz", 36}, {NavdataDemo::kTag, "num_frames", 40},
    {NavdataDemo::kTag, "detection_camera_rot", 44}, {NavdataDemo::kTag, "detection_camera_trans", 80},
    {NavdataDemo::kTag, "detection_tag_index", 92}, {NavdataDemo::kTag, "detection_camera_type", 96},
    {NavdataDemo::kTag, "drone_camera_rot", 100}, {NavdataDemo::kTag, "drone_camera_trans", 136},
    // NavdataTime
    {NavdataTime::kTag, "time", 4},
    // NavdataRawMeasures
    {NavdataRawMeasures::kTag, "raw_accs", 4}, {NavdataRawMeasures::kTag, "raw_gyros", 10},
    {NavdataRawMeasures::kTag, "raw_gyros_110", 16}, {NavdataRawMeasures::kTag, "vbat_raw", 20},
    {NavdataRawMeasures::kTag, "us_debut_echo", 24}, {NavdataRawMeasures::kTag, "us_fin_echo", 26},
    {NavdataRawMeasures::kTag, "us_association_echo", 28}, {NavdataRawMeasures::kTag, "us_distance_echo", 30},
    {NavdataRawMeasures::kTag, "us_courbe_temps", 32}, {NavdataRawMeasures::kTag, "us_courbe_valeur", 34},
    {NavdataRawMeasures::kTag, "us_courbe_ref", 36}, {NavdataRawMeasures::kTag, "flag_echo_ini", 38},
    {NavdataRawMeasures::kTag, "nb_echo", 40}, {NavdataRawMeasures::kTag, "sum_echo", 42},
    {NavdataRawMeasures::kTag, "alt_temp_raw", 46}, {NavdataRawMeasures::kTag, "gradient", 50},
    // NavdataPhysMeasures
    {NavdataPhysMeasures::kTag, "accs_temp", 4}, {NavdataPhysMeasures::kTag, "gyro_temp", 8},
    {NavdataPhysMeasures::kTag, "phys_accs", 10}, {NavdataPhysMeasures::kTag, "phys_gyros", 22},
    {NavdataPhysMeasures::kTag, "alim3v3", 34}, {NavdataPhysMeasures::kTag, "vref_epson", 38},
    {NavdataPhysMeasures::kTag, "vref_idg", 42},
    // NavdataGyrosOffsets
    {NavdataGyrosOffsets::kTag, "offset_g", 4},
    // NavdataEulerAngles
    {NavdataEulerAngles::kTag, "theta_a", 4}, {NavdataEulerAngles::kTag, "phi_a", 8},
    // NavdataReferences
    {NavdataReferences::kTag, "ref_theta", 4}, {NavdataReferences::kTag, "ref_phi", 8},
    {NavdataReferences::kTag, "ref_theta_i", 12}, {NavdataReferences::kTag, "ref_phi_i", 16},
    {NavdataReferences::kTag, "ref_pitch", 20}, {NavdataReferences::kTag, "ref_roll", 24},
    {NavdataReferences::kTag, "ref_yaw", 28}, {NavdataReferences::kTag, "ref_psi", 32},
    {NavdataReferences::kTag, "vx_ref", 36}, {NavdataReferences::kTag, "vy_ref", 40},
    {NavdataReferences::kTag, "theta_mod", 44}, {NavdataReferences::kTag, "phi_mod", 48},
    {NavdataReferences::kTag, "k_v_x", 52}, {NavdataReferences::kTag, "k_v_y", 56},
    {NavdataReferences::kTag, "k_mode", 60}, {NavdataReferences::kTag, "ui_time", 64},
    {NavdataReferences::kTag, "ui_theta", 68}, {NavdataReferences::kTag, "ui_phi", 72},
    {NavdataReferences::kTag, "ui_psi", 76}, {NavdataReferences::kTag, "ui_psi_accuracy", 80},
    {NavdataReferences::kTag, "ui_seq", 84},
    // NavdataTrims
    {NavdataTrims::kTag, "angular_rates_trim_r", 4}, {NavdataTrims::kTag, "euler_angles_trim_theta", 8},
    {NavdataTrims::kTag, "euler_angles_trim_phi", 12},
    // NavdataRcReferences
    {NavdataRcReferences::kTag, "rc_ref_pitch", 4}, {NavdataRcReferences::kTag, "rc_ref_roll", 8},
    {NavdataRcReferences::kTag, "rc_ref_yaw", 12}, {NavdataRcReferences::kTag, "rc_ref_gaz", 16},
    {NavdataRcReferences::kTag, "rc_ref_ag", 20},
    // NavdataPwm
    {NavdataPwm::kTag, "motor", 4}, {NavdataPwm::kTag, "sat_motor", 8}, {NavdataPwm::kTag, "gaz_feed_forward", 12},
    {NavdataPwm::kTag, "gaz_altitude", 16}, {NavdataPwm::kTag, "altitude_integral", 20},
    {NavdataPwm::kTag, "vz_ref", 24}, {NavdataPwm::kTag, "u_pitch", 28}, {NavdataPwm::kTag, "u_roll", 32},
    {NavdataPwm::kTag, "u_yaw", 36}, {NavdataPwm::kTag, "yaw_u_i", 40}, {NavdataPwm::kTag, "u_pitch_planif", 44},
    {NavdataPwm::kTag, "u_roll_planif", 48}, {NavdataPwm::kTag, "u_yaw_planif", 52},
    {NavdataPwm::kTag, "u_gaz_planif", 56}, {NavdataPwm::kTag, "current_motor", 60},
    {NavdataPwm::kTag, "altitude_prop", 68}, {NavdataPwm::kTag, "altitude_der", 72},
    // NavdataAltitude
    {NavdataAltitude::kTag, "altitude_vision", 4}, {NavdataAltitude::kTag, "altitude_vz", 8},
    {NavdataAltitude::kTag, "altitude_ref", 12}, {NavdataAltitude::kTag, "altitude_raw", 16},
    {NavdataAltitude::kTag, "obs_acc_z", 20}, {NavdataAltitude::kTag, "obs_alt", 24},
    {NavdataAltitude::kTag, "obs_x", 28}, {NavdataAltitude::kTag, "obs_state", 40},
    {NavdataAltitude::kTag, "est_vb", 44}, {NavdataAltitude::kTag, "est_state", 52},
    // NavdataVisionRaw
    {NavdataVisionRaw::kTag, "vision_tx_raw", 4}, {NavdataVisionRaw::kTag, "vision_ty_raw", 8},
    {NavdataVisionRaw::kTag, "vision_tz_raw", 12},
    // NavdataVisionOf
    {NavdataVisionOf::kTag, "of_dx", 4}, {NavdataVisionOf::kTag, "of_dy", 24},
    // NavdataVision
    {NavdataVision::kTag, "vision_state", 4}, {NavdataVision::kTag, "vision_misc", 8},
    {NavdataVision::kTag, "vision_phi_trim", 12}, {NavdataVision::kTag, "vision_phi_ref_prop", 16},
    {NavdataVision::kTag, "vision_theta_trim", 20}, {NavdataVision::kTag, "vision_theta_ref_prop", 24},
    {NavdataVision::kTag, "new_raw_picture", 28}, {NavdataVision::kTag, "theta_capture", 32},
    {NavdataVision::kTag, "phi_capture", 36}, {NavdataVision::kTag, "psi_capture", 40},
    {NavdataVision::kTag, "altitude_capture", 44}, {NavdataVision::kTag, "time_capture", 48},
    {NavdataVision::kTag, "body_v", 52}, {NavdataVision::kTag, "delta_phi", 64},
    {NavdataVision::kTag, "delta_theta", 68}, {NavdataVision::kTag, "delta_psi", 72},
    {NavdataVision::kTag, "gold_defined", 76}, {NavdataVision::kTag, "gold_reset", 80},
    {NavdataVision::kTag, "gold_x", 84}, {NavdataVision::kTag, "gold_y", 88},
    // NavdataVisionPerf
    {NavdataVisionPerf::kTag, "time_szo", 4}, {NavdataVisionPerf::kTag, "time_corners", 8},
    {NavdataVisionPerf::kTag, "time_compute", 12}, {NavdataVisionPerf::kTag, "time_tracking", 16},
    {NavdataVisionPerf::kTag, "time_trans", 20}, {NavdataVisionPerf::kTag, "time_update", 24},
    {NavdataVisionPerf::kTag, "time_custom", 28},
    // NavdataTrackersSend
    {NavdataTrackersSend::kTag, "locked", 4}, {NavdataTrackersSend::kTag, "point", 124},
    // NavdataVisionDetect
    {NavdataVisionDetect::kTag, "nb_detected", 4}, {NavdataVisionDetect::kTag, "type", 8},
    {NavdataVisionDetect::kTag, "xc", 24}, {NavdataVisionDetect::kTag, "yc", 40},
    {NavdataVisionDetect::kTag, "width", 56}, {NavdataVisionDetect::kTag, "height", 72},
    {NavdataVisionDetect::kTag, "dist", 88}, {NavdataVisionDetect::kTag, "orientation_angle", 104},
    {NavdataVisionDetect::kTag, "rotation", 120}, {NavdataVisionDetect::kTag, "translation", 264},
    {NavdataVisionDetect::kTag, "camera_source", 312},
    // NavdataWatchdog
    {NavdataWatchdog::kTag, "watchdog", 4},
    // NavdataAdcDataFrame
    {NavdataAdcDataFrame::kTag, "version", 4}, {NavdataAdcDataFrame::kTag, "data_frame", 8},
    // NavdataVideoStream
    {NavdataVideoStream::kTag, "quant", 4}, {NavdataVideoStream::kTag, "frame_size", 5},
    {NavdataVideoStream::kTag, "frame_number", 9}, {NavdataVideoStream::kTag, "atcmd_ref_seq", 13},
    {NavdataVideoStream::kTag, "atcmd_mean_ref_gap", 17}, {NavdataVideoStream::kTag, "atcmd_var_ref_gap", 21},
    {NavdataVideoStream::kTag, "atcmd_ref_quality", 25}, {NavdataVideoStream::kTag, "out_bitrate", 29},
    {NavdataVideoStream::kTag, "desired_bitrate", 33}, {NavdataVideoStream::kTag, "data", 37},
    {NavdataVideoStream::kTag, "tcp_queue_level", 57}, {NavdataVideoStream::kTag, "fifo_queue_level", 61},
    // NavdataGames
    {NavdataGames::kTag, "double_tap_counter", 4}, {NavdataGames::kTag, "finish_line_counter", 8},
    // NavdataPressureRaw
    {NavdataPressureRaw::kTag, "up", 4}, {NavdataPressureRaw::kTag, "ut", 8},
    {NavdataPressureRaw::kTag, "temperature_meas", 10}, {NavdataPressureRaw::kTag, "pression_meas", 14},
    // NavdataMagneto
    {NavdataMagneto::kTag, "mx", 4}, {NavdataMagneto::kTag, "my", 6}, {NavdataMagneto::kTag, "mz", 8},
    {NavdataMagneto::kTag, "magneto_raw", 10}, {NavdataMagneto::kTag, "magneto_rectified", 22},
    {NavdataMagneto::kTag, "magneto_offset", 34}, {NavdataMagneto::kTag, "heading_unwrapped", 46},
    {NavdataMagneto::kTag, "heading_gyro_unwrapped", 50}, {NavdataMagneto::kTag, "heading_fusion_unwrapped", 54},
    {NavdataMagneto::kTag, "magneto_calibration_ok", 58}, {NavdataMagneto::kTag, "magneto_state", 59},
    {NavdataMagneto::kTag, "magneto_radius", 63}, {NavdataMagneto::kTag, "error_mean", 67},
    {NavdataMagneto::kTag, "error_var", 71},
    // NavdataWindSpeed
    {NavdataWindSpeed::kTag, "wind_speed", 4}, {NavdataWindSpeed::kTag, "wind_angle", 8},
    {NavdataWindSpeed::kTag, "wind_compensation_theta", 12}, {NavdataWindSpeed::kTag, "wind_compensation_phi", 16},
    {NavdataWindSpeed::kTag, "state_x", 20}, {NavdataWindSpeed::kTag, "magneto_debug", 44},
    // NavdataKalmanPressure
    {NavdataKalmanPressure::kTag, "offset_pressure", 4}, {NavdataKalmanPressure::kTag, "est_z", 8},
    {NavdataKalmanPressure::kTag, "est_zdot", 12}, {NavdataKalmanPressure::kTag, "est_bias_pwm", 16},
    {NavdataKalmanPressure::kTag, "est_biais_pression", 20}, {NavdataKalmanPressure::kTag, "offset_us", 24},
    {NavdataKalmanPressure::kTag, "prediction_us", 28}, {NavdataKalmanPressure::kTag, "cov_alt", 32},
    {NavdataKalmanPressure::kTag, "cov_pwm", 36}, {NavdataKalmanPressure::kTag, "cov_vitesse", 40},
    {NavdataKalmanPressure::kTag, "bool_effet_sol", 44}, {NavdataKalmanPressure::kTag, "somme_inno", 48},
    {NavdataKalmanPressure::kTag, "flag_rejet_us", 52}, {NavdataKalmanPressure::kTag, "u_multisinus", 56},
    {NavdataKalmanPressure::kTag, "gaz_altitude", 60}, {NavdataKalmanPressure::kTag, "flag_multisinus", 64},
    {NavdataKalmanPressure::kTag, "flag_multisinus_debut", 68},
    // NavdataHdvideoStream
    {NavdataHdvideoStream::kTag, "hdvideo_state", 4}, {NavdataHdvideoStream::kTag, "storage_fifo_nb_packets", 8},
    {NavdataHdvideoStream::kTag, "storage_fifo_size", 12}, {NavdataHdvideoStream::kTag, "usbkey_size", 16},
    {NavdataHdvideoStream::kTag, "usbkey_freespace", 20}, {NavdataHdvideoStream::kTag, "frame_number", 24},
    {NavdataHdvideoStream::kTag, "usbkey_remaining_time", 28},
    // NavdataWifi
    {NavdataWifi::kTag, "link_quality", 4},
    // NavdataGps
    {NavdataGps::kTag, "latitude", 4}, {NavdataGps::kTag, "longitude", 12}, {NavdataGps::kTag, "elevation", 20},
    {NavdataGps::kTag, "hdop", 28}, {NavdataGps::kTag, "data_available", 36},
    {NavdataGps::kTag, "zero_validated", 40}, {NavdataGps::kTag, "wpt_validated", 44},
    {NavdataGps::kTag, "lat0", 48}, {NavdataGps::kTag, "long0", 56}, {NavdataGps::kTag, "lat_fused", 64},
    {NavdataGps::kTag, "long_fused", 72}, {NavdataGps::kTag, "gps_state", 80}, {NavdataGps::kTag, "x_traj", 84},
    {NavdataGps::kTag, "x_ref", 88}, {NavdataGps::kTag, "y_traj", 92}, {NavdataGps::kTag, "y_ref", 96},
    {NavdataGps::kTag, "theta_p", 100}, {NavdataGps::kTag, "phi_p", 104}, {NavdataGps::kTag, "theta_i", 108},
    {NavdataGps::kTag, "phi_i", 112}, {NavdataGps::kTag, "theta_d", 116}, {NavdataGps::kTag, "phi_d", 120},
    {NavdataGps::kTag, "vdop", 124}, {NavdataGps::kTag, "pdop", 132}, {NavdataGps::kTag, "speed", 140},
    {NavdataGps::kTag, "last_frame_timestamp", 144}, {NavdataGps::kTag, "degree", 148},
    {NavdataGps::kTag, "degree_magnetic", 152}, {NavdataGps::kTag, "ehpe", 156}, {NavdataGps::kTag, "ehve", 160},
    {NavdataGps::kTag, "c_n0", 164}, {NavdataGps::kTag, "nbsat", 168}, {NavdataGps::kTag, "channels", 172},
    {NavdataGps::kTag, "is_gps_plugged", 196}, {NavdataGps::kTag, "ephemeris_status", 200},
    {NavdataGps::kTag, "vx_traj", 204}, {NavdataGps::kTag, "vy_traj", 208},
    {NavdataGps::kTag, "firmware_status", 212},
};
// clang-format on

template <typename T>
constexpr std::size_t wireSize() {
  if constexpr (std::is_arithmetic<T>::value) {
    return sizeof(T);
  } else {
    return std::tuple_size<T>::value * wireSize<typename T::value_type>();
  }
}

struct OffsetRecorder {
  std::size_t offset = kNavdataOptionHeaderSize;
  std::vector<std::pair<std::string, std::size_t>> fields;
  template <typename T>
  void operator()(const char* name, const T&) {
    fields.emplace_back(name, offset);
    offset += wireSize<T>();
  }
};

TEST(NavdataLayout, EveryFieldAtItsSdkOffset) {
  NavdataPacket packet;
  std::size_t checked = 0;
  forEachNavdataOption(packet, [&](const auto& option) {
    using Option = std::decay_t<decltype(option)>;
    SCOPED_TRACE(navdataTagName(static_cast<std::uint16_t>(Option::kTag)));
    OffsetRecorder recorder;
    Option::visitFields(recorder, option);
    EXPECT_EQ(recorder.offset, Option::kWireSize);

    std::vector<std::pair<std::string, std::size_t>> expected;
    for (const FieldOffset& row : kSdkOffsets) {
      if (row.tag == Option::kTag) expected.emplace_back(row.name, row.offset);
    }
    ASSERT_EQ(recorder.fields.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(recorder.fields[i].first, expected[i].first) << "field " << i;
      EXPECT_EQ(recorder.fields[i].second, expected[i].second) << expected[i].first;
    }
    checked += expected.size();
  });
  EXPECT_EQ(checked, kSdkOffsets.size()) << "a table row names a tag that no option has";
}

}  // namespace
}  // namespace core
}  // namespace ardrone_nav
