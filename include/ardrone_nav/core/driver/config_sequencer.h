/**
 * @file config_sequencer.h
 * @brief The AT*CONFIG handshake, one key at a time: CONFIG_IDS + CONFIG -> navdata state bit 6 set ->
 * AT*CTRL=..,5 -> bit 6 cleared -> next key; a timeout and retries per key, a typed result per key; and the
 * round-trip probe that repeats the handshake with a harmless key every few seconds.
 *
 * The handshake is a round trip the protocol gives for free: the time from sending a CONFIG to the arrival of
 * the first navdata packet with the ACK bit is command delay + navdata delay + the wait for the drone's next
 * navdata packet. That is what docs/method.md §6 asks the driver to measure, since one-way traffic cannot
 * separate the link delay from the clock offset.
 *
 * A pure state machine: the driver feeds it the navdata state bits (navdata thread) and calls tick() from its
 * sender thread, under one mutex. Timeouts use the steady clock; round trips are measured on the stamp clock
 * (ROS time), so that under the simulator they are in sim time like the delays it injects.
 */
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "ardrone_nav/core/driver/drone_settings.h"
#include "ardrone_nav/core/protocol/at_commands.h"

namespace ardrone_nav {
namespace core {

/// How the handshake of one key ended.
enum class ConfigOutcome : std::uint8_t {
  Pending = 0,       ///< not finished yet
  Acknowledged = 1,  ///< bit 6 set and cleared again: the drone read the key
  NoAck = 2,         ///< bit 6 never came after every attempt: the drone ignored the key (wrong CONFIG_IDS?)
  AckNotCleared = 3, ///< bit 6 came but AT*CTRL=5 did not clear it: the key was read, the handshake is stuck
};

/// A printable name ("acknowledged", "no_ack", ...).
const char* toString(ConfigOutcome outcome);

/// The result of one key.
struct ConfigKeyResult {
  std::string key;
  std::string value;
  ConfigOutcome outcome = ConfigOutcome::Pending;
  int attempts = 0;          ///< CONFIG sends
  double round_trip = -1.0;  ///< s, CONFIG -> ACK of the first attempt (-1: none measured)
};

/// Settings of the handshake.
struct ConfigSequencerOptions {
  double ack_timeout = 0.5;   ///< s (steady) to wait for bit 6 to set, and then to clear
  int max_attempts = 3;       ///< CONFIG sends per key (and CTRL sends per clear) before giving up on it
  double probe_period = 2.0;  ///< s between round-trip probes once configured; 0 disables them
  std::string session_id = "00000000";
  std::string profile_id = "00000000";
  std::string application_id = "00000000";
};

/// One round-trip measurement.
struct RoundTripSample {
  double round_trip = 0.0;  ///< s, stamp clock: CONFIG sent -> navdata with the ACK bit arrived
  double stamp = 0.0;       ///< stamp-clock time of the ACK's arrival
  bool probe = false;       ///< from a periodic probe (else from the connect-time configuration)
};

class ConfigSequencer {
 public:
  explicit ConfigSequencer(const ConfigSequencerOptions& options = {});

  /// (Re)starts the configuration with these keys; earlier results are cleared, queued extra keys dropped.
  void configure(std::vector<ConfigItem> keys);
  /// Adds one key after the current ones (e.g. a camera switch); its result joins results().
  void enqueue(ConfigItem key);
  /// The round-trip probe key; set once before probes are wanted.
  void setProbeKey(ConfigItem key) { probe_key_ = std::move(key); }

  /// A navdata packet's state word, with its arrival on the steady and the stamp clock.
  void onNavdata(std::uint32_t ardrone_state, double steady_time, double stamp_time);

  /**
   * @brief One sender tick: writes CONFIG_IDS + CONFIG or AT*CTRL=5 into `encoder` when the handshake needs it.
   * @param stamp_now the stamp-clock time at which the tick's datagram goes out (the CONFIG's send time)
   */
  void tick(double steady_now, double stamp_now, AtEncoder& encoder);

  /// True once a configure() has finished (every key has a result) and no extra key is pending.
  bool configured() const;
  /// True while a key (configuration, extra, or probe) is in its handshake or queued.
  bool busy() const;
  /// Results of the keys of the last configure() and of enqueue(), in order (probes are not included).
  const std::vector<ConfigKeyResult>& results() const { return results_; }
  /// Round-trip samples since the last call (the driver moves them into its estimator).
  std::vector<RoundTripSample> takeRoundTripSamples();

  /// Counters.
  std::uint64_t configSends() const { return config_sends_; }
  std::uint64_t ctrlSends() const { return ctrl_sends_; }
  std::uint64_t probes() const { return probes_; }
  std::uint64_t probeFailures() const { return probe_failures_; }
  std::uint64_t configurations() const { return configurations_; }

 private:
  enum class Phase {
    Idle,           // no key in progress
    ClearStale,     // bit 6 was already set before our CONFIG: clear it first
    SendConfig,     // CONFIG goes out on the next tick
    WaitAck,        // CONFIG sent, waiting for bit 6
    SendCtrl,       // bit 6 seen: CTRL=5 goes out on the next tick
    WaitClear,      // CTRL sent, waiting for bit 6 to clear
  };
  struct Active {
    ConfigItem item;
    bool probe = false;
    std::size_t result_index = 0;  // into results_ (not for probes)
    int attempts = 0;
    int ctrl_attempts = 0;
    double sent_steady = 0.0;
    double sent_stamp = 0.0;
    double ack_stamp = -1.0;
    bool forced = false;  // sent while a stale ACK bit could not be cleared: no round-trip sample
  };

  void startNext(double steady_now);
  void finish(ConfigOutcome outcome);
  void writeConfig(double steady_now, double stamp_now, AtEncoder& encoder);
  void writeCtrl(double steady_now, AtEncoder& encoder);

  ConfigSequencerOptions options_;
  ConfigItem probe_key_;
  std::deque<std::pair<ConfigItem, std::size_t>> queue_;  // key, index of its result
  std::vector<ConfigKeyResult> results_;
  std::vector<RoundTripSample> samples_;
  Phase phase_ = Phase::Idle;
  Active active_;
  bool have_state_ = false;
  bool ack_bit_ = false;
  double phase_since_ = 0.0;      // steady time the current wait started
  double last_probe_ = -1e300;    // steady
  bool configuring_ = false;      // keys of configure() are still queued or active
  std::uint64_t config_sends_ = 0, ctrl_sends_ = 0, probes_ = 0, probe_failures_ = 0, configurations_ = 0;
};

}  // namespace core
}  // namespace ardrone_nav
