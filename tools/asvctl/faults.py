"""The fault vocabulary on the Python side (docs/fault_tolerance.md), read from the binaries.

The one source is C++ (common/include/asv/fault_kinds.hpp): `asv_supervisor --fault-kinds` prints it
as JSON, and `asv_supervisor --check --scenario F` prints a scenario's faults already parsed and
normalised. This module reads both at run time and holds the pure parts that ./asv up and ./asv
fault share: the vocabulary, the faults of a scenario, parsing `./asv fault ACTION LEG [VALUE]`,
the text that announces a fault, and the FAULT_INJECT (or, for the leg bus's faults, CAN_FAULT_INJECT)
request for the LCM monitor / inject tool.
Nothing here copies a kind, a target, a range or a FAULT_INJECT number.
"""

import json
import math
import os
from dataclasses import dataclass, field

from . import paths, proc
from .errors import Failure, UsageError


@dataclass(frozen=True)
class Param:
    name: str
    required: bool
    integer: bool
    min: float
    max: float
    min_exclusive: bool
    accepted: str
    default: float | None = None
    choices: tuple = ()  # a word parameter: its words ("d1", "d2", "theta")

    def check(self, value, where):
        """value (a number, or a word of a word parameter) within range, else UsageError naming `where` and
        what is accepted. A word parameter returns the word."""
        if self.choices:
            if value not in self.choices:
                raise UsageError(f"{where} {value!r} is not accepted; {self.accepted}")
            return value
        below = not value > self.min if self.min_exclusive else not value >= self.min
        if not math.isfinite(value) or below or value > self.max or (self.integer and value != math.floor(value)):
            raise UsageError(f"{where} {_g(value)} is not accepted; {self.accepted}")
        return int(value) if self.integer else float(value)


@dataclass(frozen=True)
class Kind:
    name: str
    targets: tuple
    signal: str | None  # "SIGKILL", ... or None
    inject_kind: int | None  # fault_inject_t.KIND_* or None
    needs_fault_injection: bool
    params: tuple = field(default_factory=tuple)
    description: str = ""
    can_inject_kind: int | None = None  # can_fault_inject_t.KIND_* (the leg bus's faults) or None
    leg_bus: bool = False  # acts on the leg bus: needs a set or a run with --leg-bus

    @property
    def supervisor(self):
        return "supervisor" in self.targets


@dataclass(frozen=True)
class Vocabulary:
    kinds: dict  # name -> Kind, in the order of the C++ table
    legs: tuple

    @classmethod
    def from_json(cls, d, source="asv_supervisor --fault-kinds"):
        try:
            kinds = {}
            for k in d["kinds"]:
                params = tuple(
                    Param(
                        name=p["name"],
                        required=bool(p["required"]),
                        integer=bool(p["integer"]),
                        min=float(p["min"]),
                        max=float(p["max"]),
                        min_exclusive=bool(p["min_exclusive"]),
                        accepted=p["accepted"],
                        default=p.get("default"),
                        choices=tuple(p.get("choices") or ()),
                    )
                    for p in k["params"]
                )
                kinds[k["name"]] = Kind(
                    name=k["name"],
                    targets=tuple(k["targets"]),
                    signal=k["signal"],
                    inject_kind=k["inject_kind"],
                    needs_fault_injection=bool(k["needs_fault_injection"]),
                    params=params,
                    description=k.get("description", ""),
                    can_inject_kind=k.get("can_inject_kind"),
                    leg_bus=bool(k.get("leg_bus", False)),
                )
            legs = tuple(int(x) for x in d["legs"])
        except (KeyError, TypeError, ValueError) as e:
            raise Failure(f"{source}: not the fault vocabulary ({type(e).__name__}: {e})") from None
        if not kinds or not legs:
            raise Failure(f"{source}: an empty fault vocabulary")
        return cls(kinds, legs)

    @property
    def names(self):
        return tuple(self.kinds)

    def injected(self):
        """The kinds carried by FAULT_INJECT (they need --allow-fault-injection)."""
        return tuple(k for k in self.kinds.values() if k.needs_fault_injection and k.inject_kind is not None)

    def can_injected(self):
        """The leg bus's kinds, carried by CAN_FAULT_INJECT to asv_vehicle (they need --allow-fault-injection and
        the leg bus)."""
        return tuple(k for k in self.kinds.values() if k.can_inject_kind is not None)


_CACHE = {}


def _supervisor(bin_dir=None):
    return os.path.join(bin_dir or paths.BIN, "asv_supervisor")


def _run_supervisor(args, bin_dir=None, env=None, what=""):
    exe = _supervisor(bin_dir)
    if not os.access(exe, os.X_OK):
        raise Failure(f"{paths.rel(exe)} is missing (not built? run ./asv build); it {what}")
    return proc.capture([exe, *args], env=env, what=f"{paths.rel(exe)} {' '.join(args)}")


def vocabulary(bin_dir=None, env=None):
    """The fault vocabulary of the built asv_supervisor (read once per binary)."""
    exe = _supervisor(bin_dir)
    if exe in _CACHE:
        return _CACHE[exe]
    r = _run_supervisor(["--fault-kinds"], bin_dir, env, what="prints the fault vocabulary (--fault-kinds)")
    if r.returncode != 0:
        raise Failure(f"{paths.rel(exe)} --fault-kinds failed (exit {r.returncode}): {r.stderr.strip()}")
    try:
        d = json.loads(r.stdout)
    except ValueError as e:
        raise Failure(f"{paths.rel(exe)} --fault-kinds printed no JSON ({e})") from None
    _CACHE[exe] = Vocabulary.from_json(d, f"{paths.rel(exe)} --fault-kinds")
    return _CACHE[exe]


def check_scenario(scenario, clock_args=(), bin_dir=None, env=None):
    """`asv_supervisor --check --scenario F`: the scenario parsed by C++, as a dict (its options with
    the normalised faults, auto_resume, auto_restart, duration, ...). UsageError with the parser's
    message when it refuses the file; Failure when the binary fails otherwise."""
    r = _run_supervisor(
        ["--check", "--scenario", scenario, *clock_args], bin_dir, env, what="checks scenarios (--check)"
    )
    exe = paths.rel(_supervisor(bin_dir))
    if r.returncode == 2:
        raise UsageError(r.stderr.strip() or r.stdout.strip() or f"{scenario}: refused by {exe} --check")
    if r.returncode != 0:
        status = f"exit status {r.returncode}" if r.returncode >= 0 else f"killed by signal {-r.returncode}"
        raise Failure(f"{exe} --check failed ({status}): " + (r.stderr.strip() or r.stdout.strip()))
    try:
        options = json.loads(r.stdout)
    except ValueError as e:
        raise Failure(f"{exe} --check --scenario {scenario} printed no JSON ({e})") from None
    if not isinstance(options, dict) or not isinstance(options.get("faults"), list):
        raise Failure(f"{exe} --check --scenario {scenario}: no \"faults\" list in its output")
    return options


# ------------------------------------------------------------------------------------ the faults


def fault(kind, leg=0, supervisor=False, i=0, t=None, **params):
    """One fault as ./asv up and ./asv fault carry it: {"i", "t", "fault", "leg", "supervisor", and
    every parameter name of the vocabulary (None when not given)}."""
    return {"i": i, "t": t, "fault": kind, "leg": leg, "supervisor": supervisor, **params}


def scenario_faults(options, vocab):
    """The faults of `asv_supervisor --check`'s output, sorted by t (then position), each a fault()."""
    param_names = sorted({p.name for k in vocab.kinds.values() for p in k.params})
    out = []
    for i, f in enumerate(options.get("faults") or []):
        kind = vocab.kinds.get(f.get("fault"))
        if kind is None:  # the parser and the vocabulary disagree: a build mixing two versions
            raise Failure(f"asv_supervisor --check: faults[{i}]: kind {f.get('fault')!r} is not in --fault-kinds")
        sup = f.get("target") == "supervisor"
        out.append(
            fault(
                kind.name,
                leg=0 if sup else int(f["leg"]),
                supervisor=sup,
                i=i,
                t=float(f["t"]),
                **{n: f.get(n) for n in param_names},
            )
        )
    out.sort(key=lambda f: (f["t"], f["i"]))
    return out


def needs_injection(faults, vocab):
    """Whether some fault is carried by FAULT_INJECT (then the legs need --allow-fault-injection)."""
    return any(vocab.kinds[f["fault"]].needs_fault_injection for f in faults)


def describe(f, vocab):
    """'kill leg 3 (SIGKILL)', 'delay leg 2 200 ms', 'drop leg 1 fraction 0.5 seed 1', 'kill supervisor (SIGKILL)'."""
    kind = vocab.kinds[f["fault"]]
    if f.get("supervisor"):
        return f"{kind.name} supervisor" + (f" ({kind.signal})" if kind.signal else "")
    what = f"{kind.name} leg {f['leg']}"
    if kind.signal:
        return f"{what} ({kind.signal})"
    for p in kind.params:
        v = f.get(p.name)
        if v is None:
            v = p.default if p.default is not None else 0
        if v is None and not p.required and p.name == "duration":
            continue  # a CAN fault without a duration lasts until can-clear
        if p.name == "id" and v is not None:
            what += f" id 0x{int(v):03x}"
        elif p.name == "duration":
            what += f" for {_g(v)} s" if v else " until can-clear"
        else:
            what += f" {_g(v)} ms" if p.name == "ms" else f" {p.name} {_g(v)}"
    return what


def inject_request(f, vocab, source):
    """The FAULT_INJECT fields of a fault carried by FAULT_INJECT (asvctl.lcm_tools.inject / monitor)."""
    kind = vocab.kinds[f["fault"]]
    if kind.inject_kind is None:
        raise ValueError(f"{kind.name} is not carried by FAULT_INJECT")
    defaults = {p.name: p.default for p in kind.params}

    def value(name):
        v = f.get(name)
        return defaults.get(name) if v is None else v

    return {
        "leg": f["leg"],
        "kind": kind.inject_kind,
        "delay_s": float(value("ms") or 0) / 1000.0,
        "fraction": float(value("fraction") or 0.0),
        "seed": int(value("seed") or 0),
        "source": source,
    }


def can_inject_request(f, vocab, source):
    """The CAN_FAULT_INJECT fields of a leg-bus fault (asvctl.lcm_tools.inject --can-fault)."""
    kind = vocab.kinds[f["fault"]]
    if kind.can_inject_kind is None:
        raise ValueError(f"{kind.name} is not carried by CAN_FAULT_INJECT")
    params = {p.name: p for p in kind.params}

    def value(name, fallback):
        v = f.get(name)
        if v is None and name in params:
            v = params[name].default
        return fallback if v is None else v

    joint = value("joint", None)
    return {
        "leg": f["leg"],
        "kind": kind.can_inject_kind,
        "joint": params["joint"].choices.index(joint) if joint is not None and "joint" in params else 0,
        "fraction": float(value("fraction", 0.0)),
        "id": int(value("id", 1)),
        "duration_s": float(value("duration", 0.0)),
        "seed": int(value("seed", 1)),
        "source": source,
    }


def parse_command(vocab, action, target, value=None, seed=None, **options):
    """`./asv fault ACTION LEG [VALUE] [--seed S] [--duration S] [--id ID]` -> fault(); UsageError naming the
    value and what is accepted. VALUE is the kind's first parameter, --seed its parameter "seed", the keyword
    `options` (duration, id) the parameters of those names."""
    kind = vocab.kinds.get(action)
    if kind is None:
        sup = [k.name for k in vocab.kinds.values() if k.supervisor]
        raise UsageError(
            f"ACTION {action!r}: accepted are {', '.join(vocab.names)}"
            + (f" (and `{' / '.join(sup)} supervisor`)" if sup else "")
        )
    legs = f"{vocab.legs[0]}..{vocab.legs[-1]}"
    if target == "supervisor":
        if not kind.supervisor:
            only = ", ".join(f"`{k.name} supervisor`" for k in vocab.kinds.values() if k.supervisor) or "nothing"
            raise UsageError(f"`{action} supervisor`: only {only} acts on the supervisor; {action} takes a LEG {legs}")
        f = fault(kind.name, supervisor=True)
    else:
        try:
            leg = int(target)
        except (TypeError, ValueError):
            leg = None
        if leg not in vocab.legs:
            raise UsageError(f"LEG {target!r}: accepted are {legs}" + (" or supervisor" if kind.supervisor else ""))
        f = fault(kind.name, leg=leg)
    for p in _all_params(vocab):
        f.setdefault(p, None)
    params = list(kind.params)
    positional = params[0] if params else None
    if positional is None:
        if value is not None:
            raise UsageError(f"{action} takes no value after LEG (got {value!r})")
    elif value is None:
        if positional.required:
            raise UsageError(
                f"{action} LEG {positional.name.upper()}: {positional.name} is missing; {positional.accepted}"
            )
    else:
        where = f"{action} {positional.name.upper()}"
        if positional.choices:
            f[positional.name] = positional.check(value, where)
        else:
            try:
                number = float(value)
            except ValueError:
                raise UsageError(f"{where} {value!r}: {positional.accepted}") from None
            f[positional.name] = positional.check(number, where)
    for name, given in options.items():
        if given is None:
            continue
        param = next((p for p in params if p.name == name), None)
        if param is None:
            with_it = [k.name for k in vocab.kinds.values() if any(p.name == name for p in k.params)]
            raise UsageError(f"--{name} goes with {' / '.join(with_it) or 'no fault'} only")
        if param is positional:
            raise UsageError(f"{action}: give {name} once (as the value after LEG or as --{name})")
        try:
            number = float(int(given, 0)) if param.integer and isinstance(given, str) else float(given)
        except ValueError:
            raise UsageError(f"--{name} {given!r}: {param.accepted}") from None
        f[name] = param.check(number, f"--{name}")
    seed_param = next((p for p in params if p.name == "seed"), None)
    if seed is not None:
        if seed_param is None:
            with_seed = [k.name for k in vocab.kinds.values() if any(p.name == "seed" for p in k.params)]
            raise UsageError(f"--seed goes with {' / '.join(with_seed) or 'no fault'} only")
        try:
            s = int(seed)
        except ValueError:
            raise UsageError(f"--seed {seed!r}: {seed_param.accepted}") from None
        f["seed"] = seed_param.check(s, "--seed")
    elif seed_param is not None:
        f["seed"] = int(seed_param.default if seed_param.default is not None else 0)
    return f


def _all_params(vocab):
    return sorted({p.name for k in vocab.kinds.values() for p in k.params})


def _g(v):
    return f"{v:g}" if isinstance(v, float) else str(v)
