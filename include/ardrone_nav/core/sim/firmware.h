/**
 * @file firmware.h
 * @brief The simulated AR.Drone 2.0's firmware logic: AT command handling, configuration, the flight state
 * machine, the communication watchdog and the navdata stream's modes. No sockets and no physics here: the
 * simulator feeds it datagrams (already through the link model) and asks it for navdata and flight demands.
 *
 * Behaviour follows docs/wire-protocol.md: bootstrap navdata until general:navdata_demo is set,
 * demo mode (~15 Hz, option mask honoured) or full mode (~200 Hz, every option); CONFIG sets state bit 6 until
 * AT*CTRL=..,5; REF bit 9 takes off / lands, REF bit 8's 0 -> 1 edge toggles emergency; low battery blocks
 * take-off; FTRIM only on the ground; no AT traffic for 50 ms sets bit 30, for 250 ms while flying hovers, for
 * 2 s sets bit 13 and stops navdata until the next trigger (and lands, as the SDK's constants suggest).
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/protocol/at_commands.h"
#include "ardrone_nav/core/protocol/navdata.h"

namespace ardrone_nav {
namespace core {
namespace sim {

/// The configuration keys the simulated drone honours, in SI units (the wire uses mm, mm/s, ...).
struct FirmwareConfig {
  bool navdata_demo = true;              ///< general:navdata_demo (the drone's default after boot)
  std::uint32_t navdata_options = 0;     ///< general:navdata_options, bit 1 << tag, added to demo mode
  double altitude_max = 3.0;             ///< m (control:altitude_max, mm on the wire)
  double altitude_min = 0.05;            ///< m (control:altitude_min)
  double euler_angle_max = 0.2094;       ///< rad (control:euler_angle_max), 12 degrees
  double control_vz_max = 0.7;           ///< m/s (control:control_vz_max, mm/s on the wire)
  double control_yaw = 1.745;            ///< rad/s (control:control_yaw), 100 deg/s
  bool outdoor = false;                  ///< control:outdoor
  bool flight_without_shell = false;     ///< control:flight_without_shell (outdoor hull, lighter)
  int video_codec = 0x81;                ///< video:video_codec (0x81 H.264 360p, 0x83 720p)
  int codec_fps = 30;                    ///< video:codec_fps
  int bitrate_kbps = 1000;               ///< video:bitrate
  int video_channel = 0;                 ///< video:video_channel (0 front, 1 bottom)
  std::string owner_mac;                 ///< network:owner_mac ("" or 00:00:00:00:00:00: not paired)
  std::string session_id = "00000000";   ///< custom:session_id
  std::string profile_id = "00000000";   ///< custom:profile_id
  std::string application_id = "00000000";  ///< custom:application_id
};

/// Result of applying one AT*CONFIG key: what a real drone does silently, the simulator counts.
enum class ConfigResult { Applied, UnknownKey, BadValue };

/**
 * @brief Applies `key` = `value` as the drone would (wire units: mm, mm/s, rad, "TRUE"/"FALSE").
 *
 * Values outside the SDK's documented ranges are clamped to them (euler_angle_max 0..0.52 rad,
 * control_vz_max 0.2..2 m/s, control_yaw 0.7..6.11 rad/s); a value that does not parse is BadValue and
 * changes nothing.
 */
ConfigResult applyConfigKey(FirmwareConfig& config, const std::string& key, const std::string& value);

/// What the firmware asks of the flight control for the next physics steps.
struct FlightDemand {
  enum class Mode {
    MotorsOff,  ///< landed, or emergency (motors cut)
    TakeOff,    ///< the autonomous take-off manoeuvre
    Land,       ///< the autonomous landing manoeuvre
    Hover,      ///< hold position on the bottom camera (PCMD flag 0, or the watchdog's lost-com hover)
    Move,       ///< progressive commands: the fractions below
  };
  Mode mode = Mode::MotorsOff;
  PcmdArgs pcmd;  ///< for Move: roll, pitch, gaz, yaw fractions in [-1, 1] (clamped)
};

/// Counters of what the firmware ignored, as a real drone does silently.
struct FirmwareCounters {
  std::uint64_t at_datagrams = 0;
  std::uint64_t at_commands = 0;          ///< well-formed commands
  std::uint64_t at_malformed = 0;         ///< commands that did not parse
  std::uint64_t at_unknown_commands = 0;  ///< well-formed AT* names the drone does not know (LED, ANIM, ...)
  std::uint64_t at_stale_sequence = 0;    ///< ignored for a seq below the last valid one
  std::uint64_t at_not_owner = 0;         ///< dropped because the drone is paired with another client
  std::uint64_t config_unknown_keys = 0;
  std::uint64_t config_bad_values = 0;
  std::uint64_t takeoffs_refused_low_battery = 0;
  std::uint64_t navdata_triggers = 0;
  std::uint64_t navdata_packets = 0;
  std::uint64_t pcmd_hover = 0;  ///< AT*PCMD(_MAG) with flag 0: hover on the firmware's own loop
};

/// The firmware's navdata modes.
enum class NavdataMode { Off, Bootstrap, Demo, Full };

class Firmware {
 public:
  /// Major control states (the high 16 bits of ctrl_state), as in the SDK's control_states.h.
  using CtrlState = NavdataCtrlState;

  explicit Firmware(FirmwareConfig config = FirmwareConfig{});

  /// Any datagram on the navdata port: (re)starts navdata towards its source (in bootstrap the first time).
  void onNavdataTrigger(double t, const Endpoint& from);
  /// One AT datagram from `from`, delivered at simulated time t.
  void onAtDatagram(double t, const Endpoint& from, const char* data, std::size_t size);

  /**
   * @brief Advances the state machine and the watchdog to time t.
   * @param altitude_above_ground  m, true height of the body above what is below it
   * @param battery_fraction       0..1
   * @param take_off_complete      the flight control reports the take-off manoeuvre done
   * @param on_ground              the body rests on the ground (ends landing, or a fall in emergency)
   */
  void update(double t, double altitude_above_ground, double battery_fraction, bool take_off_complete,
              bool on_ground);

  /// What the flight control should do now.
  FlightDemand demand() const;

  /// The navdata stream: when the next packet is due, and building it.
  NavdataMode navdataMode() const;
  /// Seconds between packets in the current mode (5 ms full, 1/15 s demo and bootstrap).
  double navdataPeriod() const;
  /// Where navdata goes (valid when navdataMode() != Off).
  const Endpoint& navdataClient() const { return navdata_client_; }
  /**
   * @brief Writes the header, state bits, ctrl_state and battery into `packet` (whose sensor fields and
   * vision_defined the caller has filled), encodes it with the current mode's option mask into `out`, and counts it.
   * @return false when no navdata is to be sent (mode Off).
   */
  bool buildNavdata(double t, double battery_fraction, NavdataPacket& packet, std::vector<std::uint8_t>& out);

  /// The current navdata state word (bits of NavdataState).
  std::uint32_t stateBits(double t) const;
  /// ctrl_state word: major << 16 | minor.
  std::uint32_t ctrlState() const;
  CtrlState majorState() const { return major_; }

  const FirmwareConfig& config() const { return config_; }
  /// The last AT*PCMD (or PCMD_MAG) accepted, as decoded.
  const PcmdArgs& lastPcmd() const { return last_pcmd_; }
  const FirmwareCounters& counters() const { return counters_; }
  /// Set after AT*FTRIM on the ground; the simulator re-zeroes the attitude sensor bias and clears it.
  bool takeFlatTrimRequest();
  /// Set after AT*CALIB=..,0 in flight; cleared by the simulator once done.
  bool takeMagnetometerCalibrationRequest();
  /// Low battery threshold (fraction of full); below it bit 15 is set and take-off is refused.
  void setLowBatteryThreshold(double fraction) { low_battery_threshold_ = fraction; }

  // Watchdog timings (s), from the protocol doc.
  static constexpr double kComWatchdogFlag = 0.050;
  static constexpr double kComWatchdogHover = 0.250;
  static constexpr double kComLost = 2.0;

 private:
  void handleCommand(double t, const Endpoint& from, const AtCommand& cmd);
  bool ownerAccepts(const Endpoint& from) const;

  FirmwareConfig config_;
  FirmwareCounters counters_;
  AtSequenceFilter seq_filter_;
  std::vector<AtCommand> commands_;       // scratch, reused
  std::vector<AtParseError> errors_;      // scratch, reused

  NavdataMode navdata_mode_ = NavdataMode::Off;
  bool bootstrap_ = true;                 // until general:navdata_demo is set once
  Endpoint navdata_client_;
  std::uint32_t navdata_sequence_ = 0;

  bool ack_ = false;                      // state bit 6
  bool have_at_traffic_ = false;
  double last_at_time_ = 0.0;
  double last_trigger_time_ = 0.0;
  bool com_lost_ = false;                 // state bit 13 (set after 2 s without AT traffic)

  CtrlState major_ = CtrlState::Landed;
  std::uint16_t minor_ = 0;
  bool takeoff_bit_ = false;              // last REF bit 9
  bool emergency_bit_ = false;            // last REF bit 8 (for the edge)
  bool emergency_ = false;                // state bit 31
  bool low_battery_ = false;
  bool takeoff_refused_ = false;        // a take-off asked on low battery stays refused until REF bit 9 drops
  double low_battery_threshold_ = 0.2;
  PcmdArgs last_pcmd_;                    // last progressive command
  bool flat_trim_request_ = false;
  bool magneto_calibration_request_ = false;
  bool paired_ = false;
  Endpoint owner_;                        // on loopback the MAC pairing is emulated by the pairing client's endpoint
};

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
