#include "ardrone_nav/core/driver/navdata_receiver.h"

namespace ardrone_nav {
namespace core {

NavdataReceiver::NavdataReceiver(const NavdataReceiverOptions& options)
    : options_(options), clock_(options.clock) {
  sample_.packet = &packet_;
}

const NavdataSample* NavdataReceiver::process(const std::uint8_t* data, std::size_t size, std::size_t original_size,
                                              const Endpoint& source, double arrival) {
  ++counters_.datagrams;
  if (source != options_.expected_source) {
    ++counters_.spoofed;
    return nullptr;
  }
  if (original_size > size) {
    ++counters_.truncated;
    return nullptr;
  }
  if (!decodeNavdataInto(data, size, packet_, &error_, options_.decode)) {
    ++counters_.malformed;
    if (error_.code == NavdataErrc::ChecksumMismatch) ++counters_.checksum_errors;
    counters_.last_error = error_.message;
    return nullptr;
  }

  const std::uint32_t seq = packet_.sequence;
  if (have_sequence_ && seq <= last_sequence_) {
    if (arrival - last_arrival_ <= options_.sequence_reset_gap) {
      ++counters_.out_of_order;
      return nullptr;
    }
    // A lower sequence after a silence: the drone restarted its navdata (a reboot); its clock restarted too.
    ++counters_.sequence_restarts;
    clock_.reset();
    unwrapper_.reset();
  } else if (have_sequence_ && seq > last_sequence_ + 1) {
    counters_.lost += seq - last_sequence_ - 1;
  }
  have_sequence_ = true;
  last_sequence_ = seq;
  last_arrival_ = arrival;

  ++counters_.accepted;
  if (packet_.state(NavdataState::NavdataBootstrap)) ++counters_.bootstrap;
  sample_.arrival = arrival;
  if (packet_.has(NavdataTag::Time) && arrival > 0.0) {
    sample_.drone_time = unwrapper_.unwrap(packet_.time.time);
    sample_.stamp = clock_.update(sample_.drone_time, arrival);
    sample_.stamped_from_drone_clock = true;
  } else {
    // No drone clock in the packet, or no stamp clock yet (sim time before the first /clock): the arrival is all
    // there is, and it must not enter the mapping.
    ++counters_.without_time;
    sample_.drone_time = -1.0;
    sample_.stamp = arrival;
    sample_.stamped_from_drone_clock = false;
  }
  return &sample_;
}

}  // namespace core
}  // namespace ardrone_nav
