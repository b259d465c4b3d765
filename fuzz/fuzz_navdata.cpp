// libFuzzer: the navdata decoder on arbitrary datagrams (what the driver reads from UDP 5554).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ardrone_nav/core/protocol/navdata.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ardrone_nav::core;
  NavdataPacket packet;
  NavdataError error;
  const bool ok = decodeNavdataInto(data, size, packet, &error);
  if (!ok && error.offset > size) __builtin_trap();  // an error points inside the input
  // The lenient decoder must agree with the strict one whenever the strict one succeeds.
  NavdataDecodeOptions lenient;
  lenient.verify_checksum = false;
  lenient.require_checksum = false;
  auto relaxed = decodeNavdata(data, size, lenient);
  if (ok && !relaxed) __builtin_trap();
  if (ok) {
    // What decoded re-encodes to a packet that decodes to the same encoding (a fixed point).
    std::vector<std::uint8_t> once, twice;
    encodeNavdata(packet, packet.present, once);
    auto again = decodeNavdata(once.data(), once.size());
    if (!again) __builtin_trap();
    encodeNavdata(again.value(), again.value().present, twice);
    if (once != twice) __builtin_trap();
  }
  return 0;
}
