#include "ardrone_nav/core/control/types.h"

namespace ardrone_nav {
namespace core {

const char* toString(FlightState state) {
  switch (state) {
    case FlightState::Unknown: return "unknown";
    case FlightState::Landed: return "landed";
    case FlightState::TakingOff: return "taking_off";
    case FlightState::Flying: return "flying";
    case FlightState::Landing: return "landing";
    case FlightState::Emergency: return "emergency";
  }
  return "?";
}

}  // namespace core
}  // namespace ardrone_nav
