"""Write the signal table of a DBC as a C++ header (run by the build next to `cantools generate_c_source`).

The codec wrappers (legbus/protocol/src/codec.cpp) clamp a physical value to the signal's [minimum, maximum] and
compute raw = nearbyint((value - offset) / scale) with these numbers, exactly as cantools' encoder does; the
generated C code packs the raw values. Every number is written in shortest round-trip form, so C++ parses the same
double that cantools holds. Usage: gen_signal_table.py DBC OUT.hpp
"""

import re
import sys

import cantools


def ident(name):
    return re.sub(r"[^A-Za-z0-9]", "_", name)


def num(x):
    return repr(float(x))


def main(argv):
    if len(argv) != 3:
        print("usage: gen_signal_table.py DBC OUT.hpp", file=sys.stderr)
        return 2
    db = cantools.database.load_file(argv[1])
    out = [
        f"// Generated from {argv[1].replace(chr(92), '/').split('/')[-1]} by gen_signal_table.py: do not edit.",
        "#pragma once",
        "",
        "namespace asv::legbus::dbc {",
        "",
        "struct SignalSpec {",
        "  double scale;",
        "  double offset;",
        "  double minimum;  // physical range of the field: values beyond it are clamped",
        "  double maximum;",
        "  int bits;",
        "  bool is_signed;",
        "};",
        "",
    ]
    for msg in db.messages:
        for sig in msg.signals:
            # a signal without a range in the DBC ([0|0]) takes the whole range of its raw field
            raw_lo, raw_hi = (
                (-(2 ** (sig.length - 1)), 2 ** (sig.length - 1) - 1) if sig.is_signed else (0, 2**sig.length - 1)
            )
            ends = sorted((sig.offset + sig.scale * raw_lo, sig.offset + sig.scale * raw_hi))
            lo = sig.minimum if sig.minimum is not None else ends[0]
            hi = sig.maximum if sig.maximum is not None else ends[1]
            out.append(
                f"inline constexpr SignalSpec k{ident(msg.name)}_{ident(sig.name)}{{{num(sig.scale)}, "
                f"{num(sig.offset)}, {num(lo)}, {num(hi)}, {sig.length}, {'true' if sig.is_signed else 'false'}}};"
            )
    out += ["", "}  // namespace asv::legbus::dbc", ""]
    with open(argv[2], "w") as f:
        f.write("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
