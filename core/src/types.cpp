#include "asv/types.hpp"

namespace asv {

const char* to_string(Gait g) { return g == Gait::Creep ? "creep" : g == Gait::Ftl ? "ftl" : "wave"; }

const char* to_string(SubPhase s) {
  switch (s) {
    case SubPhase::Support:
      return "support";
    case SubPhase::Liftoff:
      return "liftoff";
    case SubPhase::Transfer:
      return "transfer";
    case SubPhase::Placement:
      return "placement";
  }
  return "?";
}

const char* to_string(WorkingVolumeMode m) { return m == WorkingVolumeMode::Full ? "full" : "constrained"; }

const char* to_string(PeriodLaw l) {
  return l == PeriodLaw::Stability ? "stability" : l == PeriodLaw::Held ? "held" : "listing";
}

const char* to_string(SteeringLaw l) { return l == SteeringLaw::Minmax ? "minmax" : "centroid"; }
const char* to_string(SteeringCentroid c) { return c == SteeringCentroid::Feet ? "feet" : "footholds"; }

}  // namespace asv
