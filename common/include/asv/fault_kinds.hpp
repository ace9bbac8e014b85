// The fault vocabulary (docs/fault_tolerance.md): every fault that a scenario's "faults", ./asv up
// and ./asv fault can inject, whom it targets, whether the leg controllers obey it only when started
// with --allow-fault-injection, the FAULT_INJECT kind or the signal that carries it out, and its
// parameters with their accepted ranges. This table is the one source: the scenario parser
// (common/src/scenario.cpp) and asv_sim use it, and `asv_supervisor --fault-kinds` prints it as
// JSON for the launcher (tools/asvctl/faults.py reads it at run time). The CAN kinds (docs/legbus.md
// "Faults") act on the leg bus: they need --leg-bus and are carried by CAN_FAULT_INJECT
// (can_fault_inject_t), which asv_vehicle obeys only with --allow-fault-injection.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "asv/can_fault_inject_t.hpp"
#include "asv/fault_inject_t.hpp"

namespace asv {

// KillSupervisor is the "kill" fault with "target": "supervisor"; every other kind acts on a leg.
enum class FaultKind {
  Kill,
  Freeze,
  Thaw,
  Delay,
  Drop,
  Garble,
  Clear,
  Restart,
  KillSupervisor,
  CanSilence,
  CanStuck,
  CanCorrupt,
  CanStale,
  CanBabble,
  CanBusOff,
  CanClear
};

// A parameter of a fault (a key of the scenario's fault object, a value of ./asv fault).
struct FaultParam {
  const char* name;
  bool required;
  bool integer;
  double min, max;                // accepted: min <= v <= max (min < v when min_exclusive)
  bool min_exclusive;             //
  double fallback;                // the value when it is absent (only for a parameter that is not required)
  const char* accepted;           // "ms is the delay ...": the end of every error message about it
  const char* choices = nullptr;  // a word parameter: "d1|d2|theta" (the value is the word's index); min, max
                                  // then bound the index
};

struct FaultKindInfo {
  const char* name;            // "kill", "delay", ...
  FaultKind kind;              // the kind when it targets a leg
  bool supervisor;             // also accepts "target": "supervisor" (FaultKind::KillSupervisor)
  const char* signal;          // the signal the launcher sends to the leg's process group, "" if none
  int inject_kind;             // fault_inject_t::KIND_* it publishes on FAULT_INJECT, -1 if none
  bool needs_fault_injection;  // the legs obey it only with --allow-fault-injection
  std::size_t param_count;
  FaultParam params[3];
  const char* description;
  int can_inject_kind = -1;  // can_fault_inject_t::KIND_* it publishes on CAN_FAULT_INJECT, -1 if none
  bool leg_bus = false;      // acts on the leg bus: needs --leg-bus
};

inline constexpr int kNoInject = -1;
inline constexpr double kMaxFaultDelayMs = 10000.0;
inline constexpr double kMaxFaultSeed = 9.0e15;         // exactly representable in the JSON's doubles
inline constexpr double kMaxCanFaultDuration = 3600.0;  // s
inline constexpr double kDefaultBusOffDuration = 0.5;   // s off the bus before the node rejoins
inline constexpr int kDefaultBabbleId = 0x001;          // below SYNC (0x080): it beats every frame but NMT
// The parameters the CAN kinds share.
inline constexpr FaultParam kCanDuration{
    "duration",
    false,
    false,
    0.0,
    kMaxCanFaultDuration,
    false,
    0.0,
    "duration is how long the fault lasts [s], a number from 0 to 3600 (0 or absent: until can-clear)"};
inline constexpr FaultParam kCanSeed{"seed",        false, true, 0.0,
                                     kMaxFaultSeed, false, 1.0,  "seed is the random seed, an integer >= 0"};

inline constexpr FaultKindInfo kFaultKinds[] = {
    {"kill", FaultKind::Kill, true, "SIGKILL", kNoInject, false, 0, {}, "the process ends at once"},
    {"freeze", FaultKind::Freeze, false, "SIGSTOP", kNoInject, false, 0, {}, "the process stops (until thaw)"},
    {"thaw", FaultKind::Thaw, false, "SIGCONT", kNoInject, false, 0, {}, "a frozen process goes on"},
    {"delay",
     FaultKind::Delay,
     false,
     "",
     fault_inject_t::KIND_DELAY,
     true,
     1,
     {{"ms", true, false, 0.0, kMaxFaultDelayMs, true, 0.0,
       "ms is the delay added before each leg state [ms], a number > 0 and <= 10000"}},
     "the leg holds each state that long before sending it"},
    {"drop",
     FaultKind::Drop,
     false,
     "",
     fault_inject_t::KIND_DROP,
     true,
     2,
     {{"fraction", true, false, 0.0, 1.0, false, 0.0,
       "fraction is the share of leg states not sent, a number from 0 to 1"},
      {"seed", false, true, 0.0, kMaxFaultSeed, false, 1.0, "seed is the random seed, an integer >= 0"}},
     "the leg does not send a state with that probability"},
    {"garble",
     FaultKind::Garble,
     false,
     "",
     fault_inject_t::KIND_GARBLE,
     true,
     0,
     {},
     "the leg sends its states with NaN foot positions"},
    {"clear", FaultKind::Clear, false, "", fault_inject_t::KIND_CLEAR, true, 0, {}, "delay, drop and garble end"},
    {"restart",
     FaultKind::Restart,
     false,
     "",
     kNoInject,
     false,
     0,
     {},
     "a fresh process of the leg (a live one is killed first)"},
    {"can-silence",
     FaultKind::CanSilence,
     false,
     "",
     kNoInject,
     true,
     1,
     {kCanDuration},
     "the leg's actuator node sends nothing (feedback, heartbeat, EMCY)",
     can_fault_inject_t::KIND_SILENCE,
     true},
    {"can-stuck",
     FaultKind::CanStuck,
     false,
     "",
     kNoInject,
     true,
     2,
     {{"joint", true, false, 0.0, 2.0, false, 0.0, "joint is the actuator that freezes: \"d1\", \"d2\" or \"theta\"",
       "d1|d2|theta"},
      kCanDuration},
     "one actuator of the leg freezes where it stands",
     can_fault_inject_t::KIND_STUCK,
     true},
    {"can-corrupt",
     FaultKind::CanCorrupt,
     false,
     "",
     kNoInject,
     true,
     3,
     {{"fraction", true, false, 0.0, 1.0, false, 0.0,
       "fraction is the share of the node's protected frames sent with a bad CRC, a number from 0 to 1"},
      kCanSeed,
      kCanDuration},
     "the leg's actuator node sends that share of its feedback frames with a bad CRC",
     can_fault_inject_t::KIND_CORRUPT,
     true},
    {"can-stale",
     FaultKind::CanStale,
     false,
     "",
     kNoInject,
     true,
     1,
     {kCanDuration},
     "the E2E counter of the leg's actuator node stops",
     can_fault_inject_t::KIND_STALE,
     true},
    {"can-babble",
     FaultKind::CanBabble,
     false,
     "",
     kNoInject,
     true,
     2,
     {{"duration", true, false, 0.0, kMaxCanFaultDuration, true, 0.0,
       "duration is how long the node floods the bus [s], a number > 0 and <= 3600"},
      {"id", false, true, 0.0, 2047.0, false, static_cast<double>(kDefaultBabbleId),
       "id is the 11-bit identifier it floods, an integer 0..2047 (default 1: it beats every frame but NMT)"}},
     "the leg's actuator node floods its bus with one identifier",
     can_fault_inject_t::KIND_BABBLE,
     true},
    {"can-busoff",
     FaultKind::CanBusOff,
     false,
     "",
     kNoInject,
     true,
     1,
     {{"duration", false, false, 0.0, kMaxCanFaultDuration, true, kDefaultBusOffDuration,
       "duration is the time off the bus before the node rejoins [s], a number > 0 and <= 3600 (default 0.5)"}},
     "the leg's actuator node leaves the bus (error counter past 255) and rejoins after the duration",
     can_fault_inject_t::KIND_BUSOFF,
     true},
    {"can-clear",
     FaultKind::CanClear,
     false,
     "",
     kNoInject,
     true,
     0,
     {},
     "every CAN fault of the leg's actuator node ends",
     can_fault_inject_t::KIND_CLEAR,
     true},
};

// The entry of a kind name, or nullptr.
inline const FaultKindInfo* find_fault_kind(const std::string& name) {
  for (const FaultKindInfo& k : kFaultKinds)
    if (name == k.name) return &k;
  return nullptr;
}

// The entry of a kind (KillSupervisor: "kill").
inline const FaultKindInfo& fault_kind_info(FaultKind kind) {
  const FaultKind k = kind == FaultKind::KillSupervisor ? FaultKind::Kill : kind;
  for (const FaultKindInfo& e : kFaultKinds)
    if (e.kind == k) return e;
  return kFaultKinds[0];  // unreachable: every FaultKind has an entry
}

// "kill", "freeze", ... (KillSupervisor: "kill supervisor").
inline const char* fault_kind_name(FaultKind kind) {
  return kind == FaultKind::KillSupervisor ? "kill supervisor" : fault_kind_info(kind).name;
}

// The words of a word parameter ("d1|d2|theta" -> ["d1", "d2", "theta"]).
inline std::vector<std::string> fault_param_choices(const FaultParam& p) {
  std::vector<std::string> out;
  if (!p.choices) return out;
  std::string w;
  for (const char* c = p.choices;; ++c) {
    if (*c == '|' || *c == '\0') {
      out.push_back(w);
      w.clear();
      if (*c == '\0') break;
    } else {
      w += *c;
    }
  }
  return out;
}

// The table as JSON (asv_supervisor --fault-kinds): {"legs": [1..6], "kinds": [{"name", "targets",
// "signal", "inject_kind", "needs_fault_injection", "params": [{"name", "required", "integer", "min",
// "max", "min_exclusive", "default", "accepted", "choices"}], "description", "can_inject_kind",
// "leg_bus"}]}; signal and inject_kind are null when the kind has none, "default" only for a parameter
// that is not required, "choices" only for a word parameter, "can_inject_kind" and "leg_bus" only for
// the CAN kinds.
inline nlohmann::json fault_kinds_json() {
  nlohmann::json kinds = nlohmann::json::array();
  for (const FaultKindInfo& k : kFaultKinds) {
    nlohmann::json o;
    o["name"] = k.name;
    o["targets"] = k.supervisor ? nlohmann::json{"leg", "supervisor"} : nlohmann::json{"leg"};
    o["signal"] = *k.signal ? nlohmann::json(k.signal) : nlohmann::json(nullptr);
    o["inject_kind"] = k.inject_kind == kNoInject ? nlohmann::json(nullptr) : nlohmann::json(k.inject_kind);
    o["needs_fault_injection"] = k.needs_fault_injection;
    nlohmann::json params = nlohmann::json::array();
    for (std::size_t i = 0; i < k.param_count; ++i) {
      const FaultParam& p = k.params[i];
      nlohmann::json q{{"name", p.name}, {"required", p.required},           {"integer", p.integer},  {"min", p.min},
                       {"max", p.max},   {"min_exclusive", p.min_exclusive}, {"accepted", p.accepted}};
      if (!p.required) q["default"] = p.fallback;
      if (p.choices) q["choices"] = fault_param_choices(p);
      params.push_back(q);
    }
    o["params"] = params;
    o["description"] = k.description;
    if (k.leg_bus) {  // only the CAN kinds carry these keys: the others' entries stay as they were
      o["can_inject_kind"] = k.can_inject_kind;
      o["leg_bus"] = true;
    }
    kinds.push_back(o);
  }
  return {{"legs", {1, 2, 3, 4, 5, 6}}, {"kinds", kinds}};
}

}  // namespace asv
