"""The generated Python types of lcmtypes/ (build/lcmgen, package `asv`): lookup by fingerprint,
decoding to plain dicts (text arrays as strings). Run with the venv's python."""

import math

import asv  # the generated package: build/lcmgen, on the venv's path through the build's .pth

TEXT_FIELDS = ("source", "node", "name", "process", "text")


def all_types():
    out = []
    for name in dir(asv):
        t = getattr(asv, name)
        if isinstance(t, type) and hasattr(t, "_get_packed_fingerprint"):
            out.append(t)
    return out


_BY_FP = None


def by_fingerprint():
    global _BY_FP
    if _BY_FP is None:
        _BY_FP = {t._get_packed_fingerprint(): t for t in all_types()}
    return _BY_FP


def type_of(data):
    """The generated type whose 8-byte fingerprint starts data, or None."""
    if data is None or len(data) < 8:
        return None
    return by_fingerprint().get(bytes(data[:8]))


def text(arr):
    b = bytes((x & 0xFF) for x in arr)
    return b.split(b"\0", 1)[0].decode("utf-8", "replace")


def decode(data):
    """(type, message) or raises ValueError."""
    t = type_of(data)
    if t is None:
        raise ValueError("unknown fingerprint " + (bytes(data[:8]).hex() if data else "(empty)"))
    return t, t.decode(bytes(data))


def is_text_field(t, field):
    i = t.__slots__.index(field)
    dims = t.__dimensions__[i]
    return field in TEXT_FIELDS and t.__typenames__[i] == "int8_t" and dims is not None and len(dims) == 1


def to_dict(t, msg):
    """Plain dict of a message: text arrays as str, other arrays as (nested) lists."""
    d = {}
    for f in t.__slots__:
        v = getattr(msg, f)
        if is_text_field(t, f):
            v = text(v)
        elif isinstance(v, tuple):
            v = list(v)
        elif isinstance(v, (bytes, bytearray)):
            v = list(v)
        d[f] = v
    return d


def flatten(prefix, v, out):
    """CSV columns: arrays become field_0, field_0_1, ..."""
    if isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            flatten(f"{prefix}_{i}", x, out)
    else:
        out[prefix] = v
    return out


def columns(t):
    """CSV column names of a type (arrays flattened; text fields one column)."""
    cols = []
    for i, f in enumerate(t.__slots__):
        dims = t.__dimensions__[i]
        if dims is None or is_text_field(t, f):
            cols.append(f)
            continue
        idx = [[]]
        for n in dims:
            idx = [p + [k] for p in idx for k in range(n)]
        cols += [f + "".join(f"_{k}" for k in p) for p in idx]
    return cols


def number_text(v):
    """The one text form of a float in tools/: the shortest that reads back as the same float (repr),
    nan / inf / -inf for non-finite values, as in the trace CSV (C++: core/include/asv/number_text.hpp)."""
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


def json_safe(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    return v
