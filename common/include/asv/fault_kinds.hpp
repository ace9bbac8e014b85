// The fault vocabulary (docs/fault_tolerance.md): every fault that a scenario's "faults", ./asv up
// and ./asv fault can inject, whom it targets, whether the leg controllers obey it only when started
// with --allow-fault-injection, the FAULT_INJECT kind or the signal that carries it out, and its
// parameters with their accepted ranges. This table is the one source: the scenario parser
// (common/src/scenario.cpp) and asv_sim use it, and `asv_supervisor --fault-kinds` prints it as
// JSON for the launcher (tools/asvctl/faults.py reads it at run time).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "asv/fault_inject_t.hpp"

namespace asv {

// KillSupervisor is the "kill" fault with "target": "supervisor"; every other kind acts on a leg.
enum class FaultKind { Kill, Freeze, Thaw, Delay, Drop, Garble, Clear, Restart, KillSupervisor };

// A parameter of a fault (a key of the scenario's fault object, a value of ./asv fault).
struct FaultParam {
  const char* name;
  bool required;
  bool integer;
  double min, max;       // accepted: min <= v <= max (min < v when min_exclusive)
  bool min_exclusive;    //
  double fallback;       // the value when it is absent (only for a parameter that is not required)
  const char* accepted;  // "ms is the delay ...": the end of every error message about it
};

struct FaultKindInfo {
  const char* name;            // "kill", "delay", ...
  FaultKind kind;              // the kind when it targets a leg
  bool supervisor;             // also accepts "target": "supervisor" (FaultKind::KillSupervisor)
  const char* signal;          // the signal the launcher sends to the leg's process group, "" if none
  int inject_kind;             // fault_inject_t::KIND_* it publishes on FAULT_INJECT, -1 if none
  bool needs_fault_injection;  // the legs obey it only with --allow-fault-injection
  std::size_t param_count;
  FaultParam params[2];
  const char* description;
};

inline constexpr int kNoInject = -1;
inline constexpr double kMaxFaultDelayMs = 10000.0;
inline constexpr double kMaxFaultSeed = 9.0e15;  // exactly representable in the JSON's doubles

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

// The table as JSON (asv_supervisor --fault-kinds): {"legs": [1..6], "kinds": [{"name", "targets",
// "signal", "inject_kind", "needs_fault_injection", "params": [{"name", "required", "integer", "min",
// "max", "min_exclusive", "default", "accepted"}], "description"}]}; signal and inject_kind are null
// when the kind has none, "default" only for a parameter that is not required.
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
      params.push_back(q);
    }
    o["params"] = params;
    o["description"] = k.description;
    kinds.push_back(o);
  }
  return {{"legs", {1, 2, 3, 4, 5, 6}}, {"kinds", kinds}};
}

}  // namespace asv
