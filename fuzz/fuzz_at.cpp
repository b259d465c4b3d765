// libFuzzer: the drone-side AT command parser on arbitrary datagrams (what the simulator reads from UDP 5556).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ardrone_nav/core/protocol/at_commands.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ardrone_nav::core;
  std::vector<AtCommand> commands;
  std::vector<AtParseError> errors;
  parseAtDatagram(reinterpret_cast<const char*>(data), size, commands, errors);
  for (const auto& e : errors) {
    if (e.offset > size) __builtin_trap();  // an error must point inside the input
  }
  // Whatever parsed must encode again and parse to the same command.
  for (const auto& c : commands) {
    AtEncoder enc(c.seq);
    switch (c.type) {
      case AtCommandType::Ref: enc.ref(c.ref_bits); break;
      case AtCommandType::Pcmd: enc.pcmd(c.pcmd.flag, c.pcmd.roll, c.pcmd.pitch, c.pcmd.gaz, c.pcmd.yaw); break;
      case AtCommandType::Config:
        if (enc.config(c.key, c.value) != AtEncodeStatus::Ok) continue;
        break;
      default: continue;
    }
    auto again = parseAtCommand(enc.datagram(0).substr(0, enc.datagram(0).size() - 1));
    if (!again || again.value().seq != c.seq || again.value().type != c.type) __builtin_trap();
  }
  return 0;
}
