#include "ardrone_nav/core/driver/config_sequencer.h"

#include "ardrone_nav/core/protocol/navdata.h"

namespace ardrone_nav {
namespace core {

const char* toString(ConfigOutcome outcome) {
  switch (outcome) {
    case ConfigOutcome::Pending: return "pending";
    case ConfigOutcome::Acknowledged: return "acknowledged";
    case ConfigOutcome::NoAck: return "no_ack";
    case ConfigOutcome::AckNotCleared: return "ack_not_cleared";
  }
  return "?";
}

ConfigSequencer::ConfigSequencer(const ConfigSequencerOptions& options) : options_(options) {}

void ConfigSequencer::configure(std::vector<ConfigItem> keys) {
  queue_.clear();
  results_.clear();
  for (auto& k : keys) {
    results_.push_back(ConfigKeyResult{k.key, k.value, ConfigOutcome::Pending, 0, -1.0});
    queue_.emplace_back(std::move(k), results_.size() - 1);
  }
  // A key caught mid-handshake (the link went away) is abandoned; a stale ACK bit is cleared before the next.
  phase_ = Phase::Idle;
  configuring_ = true;
}

void ConfigSequencer::enqueue(ConfigItem key) {
  results_.push_back(ConfigKeyResult{key.key, key.value, ConfigOutcome::Pending, 0, -1.0});
  queue_.emplace_back(std::move(key), results_.size() - 1);
}

bool ConfigSequencer::configured() const {
  return configurations_ > 0 && !configuring_ && queue_.empty() && (phase_ == Phase::Idle || active_.probe);
}

bool ConfigSequencer::busy() const { return phase_ != Phase::Idle || !queue_.empty(); }

std::vector<RoundTripSample> ConfigSequencer::takeRoundTripSamples() {
  std::vector<RoundTripSample> out;
  out.swap(samples_);
  return out;
}

void ConfigSequencer::onNavdata(std::uint32_t ardrone_state, double steady_time, double stamp_time) {
  have_state_ = true;
  const bool bit = hasNavdataState(ardrone_state, NavdataState::CommandAck);
  switch (phase_) {
    case Phase::ClearStale:
      if (!bit) phase_ = Phase::SendConfig;
      break;
    case Phase::WaitAck:
      // The packet must have arrived after the CONFIG left: the bit was clear when it was sent (ClearStale), so
      // the first packet with the bit set after the send carries this key's ACK.
      if (bit && steady_time >= active_.sent_steady) {
        active_.ack_stamp = stamp_time;
        // A stamp clock that had not started when the CONFIG left (sim time before its first /clock) or that
        // jumped back cannot time anything.
        const bool timed = active_.sent_stamp > 0.0 && stamp_time >= active_.sent_stamp;
        if (active_.attempts == 1 && !active_.forced && timed) {
          // Only a first attempt measures the round trip: a late ACK of an earlier send would read too short.
          samples_.push_back(RoundTripSample{stamp_time - active_.sent_stamp, stamp_time, active_.probe});
          if (!active_.probe) results_[active_.result_index].round_trip = stamp_time - active_.sent_stamp;
        }
        phase_ = Phase::SendCtrl;
      }
      break;
    case Phase::WaitClear:
      if (!bit) finish(ConfigOutcome::Acknowledged);
      break;
    default:
      break;
  }
  ack_bit_ = bit;
}

void ConfigSequencer::startNext(double steady_now) {
  if (!have_state_) return;  // no navdata yet: an ACK could not be seen
  if (!queue_.empty()) {
    active_ = Active{};
    active_.item = std::move(queue_.front().first);
    active_.result_index = queue_.front().second;
    queue_.pop_front();
  } else if (!configuring_ && options_.probe_period > 0.0 && !probe_key_.key.empty() &&
             steady_now - last_probe_ >= options_.probe_period) {
    active_ = Active{};
    active_.item = probe_key_;
    active_.probe = true;
    last_probe_ = steady_now;
    ++probes_;
  } else {
    return;
  }
  phase_since_ = steady_now;
  phase_ = ack_bit_ ? Phase::ClearStale : Phase::SendConfig;
}

void ConfigSequencer::finish(ConfigOutcome outcome) {
  if (active_.probe) {
    if (outcome != ConfigOutcome::Acknowledged) ++probe_failures_;
  } else {
    ConfigKeyResult& r = results_[active_.result_index];
    r.outcome = outcome;
    r.attempts = active_.attempts;
  }
  phase_ = Phase::Idle;
  if (configuring_ && queue_.empty() && !active_.probe) {
    configuring_ = false;
    ++configurations_;
  }
}

void ConfigSequencer::writeConfig(double steady_now, double stamp_now, AtEncoder& encoder) {
  if (encoder.configIds(options_.session_id, options_.profile_id, options_.application_id) != AtEncodeStatus::Ok ||
      encoder.config(active_.item.key, active_.item.value) != AtEncodeStatus::Ok) {
    // Validated settings never get here; a key that cannot be written cannot be acknowledged either.
    ++active_.attempts;
    finish(ConfigOutcome::NoAck);
    return;
  }
  ++active_.attempts;
  ++config_sends_;
  active_.sent_steady = steady_now;
  active_.sent_stamp = stamp_now;
  phase_since_ = steady_now;
  phase_ = Phase::WaitAck;
}

void ConfigSequencer::writeCtrl(double steady_now, AtEncoder& encoder) {
  encoder.ctrl(kCtrlAck, 0);
  ++active_.ctrl_attempts;
  ++ctrl_sends_;
  phase_since_ = steady_now;
}

void ConfigSequencer::tick(double steady_now, double stamp_now, AtEncoder& encoder) {
  if (phase_ == Phase::Idle) {
    startNext(steady_now);
    if (phase_ == Phase::ClearStale) {
      writeCtrl(steady_now, encoder);
      return;
    }
  }
  const bool timed_out = steady_now - phase_since_ > options_.ack_timeout;
  switch (phase_) {
    case Phase::Idle:
      break;
    case Phase::ClearStale:
      if (timed_out) {
        if (active_.ctrl_attempts >= options_.max_attempts) {
          active_.forced = true;  // the bit is stuck: try the key anyway, without trusting its timing
          writeConfig(steady_now, stamp_now, encoder);
        } else {
          writeCtrl(steady_now, encoder);
        }
      }
      break;
    case Phase::SendConfig:
      active_.ctrl_attempts = 0;
      writeConfig(steady_now, stamp_now, encoder);
      break;
    case Phase::WaitAck:
      if (timed_out) {
        if (active_.attempts >= options_.max_attempts) {
          finish(ConfigOutcome::NoAck);
        } else {
          writeConfig(steady_now, stamp_now, encoder);
        }
      }
      break;
    case Phase::SendCtrl:
      active_.ctrl_attempts = 0;
      writeCtrl(steady_now, encoder);
      phase_ = Phase::WaitClear;
      break;
    case Phase::WaitClear:
      if (timed_out) {
        if (active_.ctrl_attempts >= options_.max_attempts) {
          finish(ConfigOutcome::AckNotCleared);
        } else {
          writeCtrl(steady_now, encoder);
        }
      }
      break;
  }
}

}  // namespace core
}  // namespace ardrone_nav
