/**
 * @file at_commands.h
 * @brief AT commands of the AR.Drone 2.0 (UDP 5556): the client-side encoder and the drone-side parser.
 *
 * Wire format (docs/wire-protocol.md): `AT*NAME=<seq>[,<arg>]*` terminated by `\r`; several commands
 * per datagram, never split, at most 1024 bytes a datagram. Integers in decimal, strings in double quotes, floats
 * as the decimal int32 reinterpretation of their IEEE-754 bits.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// The float-as-int32 encoding of AT arguments: the int32 with the same bits as f (0.5 -> 1056964608).
std::int32_t atFloatToInt(float f);
/// The inverse of atFloatToInt.
float atIntToFloat(std::int32_t i);

/// The largest datagram the drone reads.
constexpr std::size_t kAtMaxDatagram = 1024;

/// AT*REF bits. The SDK keeps bits 18, 20, 22, 24 and 28 set; the drone reads only bits 8 and 9.
constexpr std::uint32_t kRefConstantBits = 0x11540000u;
constexpr std::uint32_t kRefEmergencyBit = 1u << 8;  ///< emergency acts on the 0 -> 1 edge
constexpr std::uint32_t kRefTakeoffBit = 1u << 9;    ///< 1 take off / stay flying, 0 land

/// AT*PCMD flag bits.
constexpr std::int32_t kPcmdProgressive = 1 << 0;    ///< 0 = hover (the other arguments are ignored)
constexpr std::int32_t kPcmdCombinedYaw = 1 << 1;
constexpr std::int32_t kPcmdAbsoluteControl = 1 << 2;

/// AT*CTRL modes.
constexpr int kCtrlAck = 5;            ///< clears navdata state bit 6 (command ACK)
constexpr int kCtrlGetConfig = 4;      ///< sends the configuration file on TCP 5559
constexpr int kCtrlCustomConfigs = 6;  ///< lists the custom configurations

/// Progressive-command arguments, each a fraction in [-1, 1] of the configured limit (see the protocol doc).
struct PcmdArgs {
  std::int32_t flag = 0;
  float roll = 0.f;   ///< > 0 banks right; fraction of control:euler_angle_max
  float pitch = 0.f;  ///< < 0 nose down = forward; fraction of control:euler_angle_max
  float gaz = 0.f;    ///< > 0 climbs; fraction of control:control_vz_max
  float yaw = 0.f;    ///< > 0 turns clockwise; fraction of control:control_yaw
  float psi = 0.f;           ///< PCMD_MAG only: magnetometer heading, ±1 = ±180°
  float psi_accuracy = 0.f;  ///< PCMD_MAG only
};

/// What can be wrong with a command the encoder is asked to write.
enum class AtEncodeStatus {
  Ok,
  BadString,  ///< a string argument holds '"', '\r', '\n' or a non-printable byte and cannot be quoted
  TooLong,    ///< the command alone exceeds kAtMaxDatagram
};

/**
 * @brief Encodes AT commands with sequence numbers into datagrams of at most 1024 bytes, never splitting a command.
 *
 * Commands append to the current datagram; one that does not fit starts the next. clear() drops the datagrams
 * but keeps the sequence counter and the buffers' capacity, so a sender that clears after every send does not
 * allocate in steady state.
 */
class AtEncoder {
 public:
  explicit AtEncoder(std::uint32_t first_seq = 1) : seq_(first_seq) {}

  void ref(std::uint32_t bits);
  void takeoff() { ref(kRefConstantBits | kRefTakeoffBit); }
  void land() { ref(kRefConstantBits); }
  /// REF with the emergency bit; the drone toggles emergency on the 0 -> 1 edge, so send land() between two.
  void emergency() { ref(kRefConstantBits | kRefEmergencyBit); }
  void pcmd(std::int32_t flag, float roll, float pitch, float gaz, float yaw);
  /// PCMD with flag 0: the firmware hovers on its own (the other arguments are ignored by the drone).
  void hover() { pcmd(0, 0.f, 0.f, 0.f, 0.f); }
  void pcmdMag(std::int32_t flag, float roll, float pitch, float gaz, float yaw, float psi, float psi_accuracy);
  void ftrim();
  AtEncodeStatus config(std::string_view key, std::string_view value);
  AtEncodeStatus configIds(std::string_view session, std::string_view profile, std::string_view application);
  void comwdg();
  void ctrl(int mode, int argument = 0);
  void calib(int device);

  std::size_t datagramCount() const { return ends_.size(); }
  /// Datagram i (0 <= i < datagramCount()), valid until the next call that changes the encoder.
  std::string_view datagram(std::size_t i) const;
  /// All datagrams as strings (convenient in tests and tools; the sender uses datagram()).
  std::vector<std::string> datagrams() const;
  /// Drops the datagrams; the sequence counter goes on.
  void clear();

  /// The sequence number the next command gets.
  std::uint32_t nextSeq() const { return seq_; }
  /// Restarts numbering (seq 1 makes the drone reset its counter).
  void setNextSeq(std::uint32_t seq) { seq_ = seq; }

 private:
  // Begins a command "AT*<name>=<seq>" in scratch_; append args, then commit().
  void begin(const char* name);
  void argInt(std::int64_t v);
  void argFloat(float f) { argInt(atFloatToInt(f)); }
  bool argString(std::string_view s);
  AtEncodeStatus commit();

  std::uint32_t seq_;
  std::string scratch_;            // the command being built
  std::string buf_;                // all datagrams back to back
  std::vector<std::size_t> ends_;  // end offset of each datagram in buf_
};

/// The commands the parser knows.
enum class AtCommandType { Ref, Pcmd, PcmdMag, Ftrim, Config, ConfigIds, Comwdg, Ctrl, Calib };

/// Name of a command type as on the wire ("REF", "PCMD", ...).
const char* atCommandName(AtCommandType type);

/// One parsed command. Only the fields of its type are meaningful.
struct AtCommand {
  AtCommandType type = AtCommandType::Comwdg;
  std::uint32_t seq = 0;
  std::uint32_t ref_bits = 0;  ///< REF
  PcmdArgs pcmd;               ///< PCMD, PCMD_MAG
  std::string key, value;      ///< CONFIG
  std::string session, profile, application;  ///< CONFIG_IDS
  int ctrl_mode = 0, ctrl_argument = 0;       ///< CTRL
  int calib_device = 0;                       ///< CALIB

  bool takeoff() const { return (ref_bits & kRefTakeoffBit) != 0; }
  bool emergency() const { return (ref_bits & kRefEmergencyBit) != 0; }
};

enum class AtParseErrc {
  NotAnAtCommand,   ///< does not start with "AT*"
  UnknownCommand,   ///< a well-formed AT* name that this drone does not know (real drones ignore these too)
  MissingEquals,
  BadSequence,      ///< the sequence number is not a decimal uint32
  BadInteger,       ///< an integer or float argument is not a decimal int32
  BadString,        ///< a string argument is not a complete "..." token
  MissingArgument,
  ExtraArgument,
  TooLong,          ///< the datagram exceeds kAtMaxDatagram
};

using AtParseError = DecodeError<AtParseErrc>;

/// Parses one command (without its terminator).
Result<AtCommand, AtParseError> parseAtCommand(std::string_view text);

/**
 * @brief Parses a datagram as real clients send it: commands separated by `\r`, `\n` or `\r\n`, the last one
 * possibly unterminated, empty lines ignored. Every good command goes to `commands`, every bad one to `errors`
 * (with its offset in the datagram); a bad command does not stop the others.
 * @return the number of commands parsed.
 */
std::size_t parseAtDatagram(const char* data, std::size_t size, std::vector<AtCommand>& commands,
                            std::vector<AtParseError>& errors);

/**
 * @brief The drone's sequence rule: a command with a seq below the last accepted one is ignored; seq 1 resets
 * the counter. Clients that start at 0 are accepted too.
 */
class AtSequenceFilter {
 public:
  /// True when the command should be executed (and then remembers its seq).
  bool accept(std::uint32_t seq) {
    if (seq == 1 || seq >= last_) {
      last_ = seq;
      return true;
    }
    return false;
  }
  void reset() { last_ = 0; }
  std::uint32_t last() const { return last_; }

 private:
  std::uint32_t last_ = 0;
};

}  // namespace core
}  // namespace ardrone_nav
