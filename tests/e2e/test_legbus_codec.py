"""The leg bus's C++ codec and E2E CRC against cantools (docs/legbus.md, "Codec" and "E2E protection").

build/bin/asv_legbus_vectors (the C++ codec generated from legbus/asv_legbus.dbc) and cantools' Python encoder and
decoder must agree byte for byte on at least 10,000 vectors per frame kind: random values in range, the field
limits, half-LSB values and values beyond the field (compared as clamp-then-encode); the CRC with cantools.autosar.
"""

import math
import os
import random
import shutil
import subprocess
import sys
from pathlib import Path

import cantools
import cantools.autosar
import pytest
from conftest import BUILD, REPO

DBC = REPO / "legbus" / "asv_legbus.dbc"
TOOL = BUILD / "bin" / "asv_legbus_vectors"
N = 10_000  # vectors per frame kind
JOINTS = ("D1", "D2", "Theta")
BITS = {"Setpoint": ("Hold", "Support"), "Feedback": ("Holding", "Watchdog", "Fault")}
LOADS = ("F_D1", "F_D2", "Torque_Theta")


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


@pytest.fixture(scope="module")
def tool():
    if not TOOL.exists():
        pytest.fail(f"{TOOL} is missing: run ./asv build (or ./asv test, which builds first)")
    return TOOL


def run_tool(tool, lines, timeout=120):
    r = subprocess.run([str(tool)], input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr
    out = r.stdout.splitlines()
    assert len(out) == len(lines)
    return out


def data_id(frame_id, counter):
    """The DataIDList of docs/legbus.md: 16 * slot + counter; feedback of leg n: slot n - 1, setpoint: 5 + n."""
    leg = frame_id & 0x7F
    slot = leg - 1 if frame_id & 0x780 == 0x180 else 5 + leg
    return 16 * slot + counter


def values(sig, rng, n):
    """n values for a signal: limits, half-LSB steps, random in range, and beyond the range."""
    lo, hi, s, off = sig.minimum, sig.maximum, sig.scale, sig.offset
    steps = round((hi - lo) / s)
    out = [lo, hi, lo + s, hi - s, off, 0.0]
    while len(out) < n:
        kind = rng.random()
        if kind < 0.4:
            out.append(rng.uniform(lo, hi))
        elif kind < 0.7:  # half an LSB between two raw values (as a double: close to it, either side)
            out.append(lo + (rng.randrange(steps) + 0.5) * s)
        elif kind < 0.85:
            out.append(rng.uniform(lo - (hi - lo), lo))
        else:
            out.append(rng.uniform(hi, hi + (hi - lo)))
    rng.shuffle(out)
    return out[:n]


def in_range(msg, payload, names):
    """Every raw value of `names` within the raw bounds of its DBC range (what the generated is_in_range checks)."""
    raw = msg.decode(payload, decode_choices=False, scaling=False)
    for name in names:
        s = msg.get_signal_by_name(name)
        lo, hi = round((s.minimum - s.offset) / s.scale), round((s.maximum - s.offset) / s.scale)
        if not lo <= raw[name] <= hi:
            return False
    return True


def clamp(v, sig):
    return min(max(v, sig.minimum), sig.maximum)


def test_dbc_loads_fits_and_is_what_the_generator_writes(db):
    r = subprocess.run(
        [sys.executable, str(REPO / "legbus" / "protocol" / "tools" / "make_dbc.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    for leg in range(1, 7):
        for kind, base in (("Feedback", 0x180), ("Setpoint", 0x200), ("Load", 0x280)):
            m = db.get_message_by_name(f"{kind}_{leg}")
            assert m.frame_id == base + leg and m.length == 8 and not m.is_extended_frame
            assert sum(s.length for s in m.signals) <= 64  # the bit budget (cantools also refuses overlaps)
        for kind in ("Feedback", "Setpoint"):
            m = db.get_message_by_name(f"{kind}_{leg}")
            crc, ctr = m.get_signal_by_name("CRC"), m.get_signal_by_name("Counter")
            assert (crc.start, crc.length, ctr.start, ctr.length) == (0, 8, 8, 4)  # E2E profile 2 layout
            d1, d2, th = (m.get_signal_by_name(j) for j in JOINTS)
            assert d1.scale <= 1e-5 and d2.scale <= 1e-5 and th.scale <= 1e-4
            assert d1.minimum <= -0.101785 and d1.maximum >= 0.438912  # the joint limits, docs/leg_kinematics.md
            assert d2.minimum <= -0.155 and d2.maximum >= 0.155
            assert th.minimum <= -0.608064 and th.maximum >= 0.608064
            for s in (d1, d2, th):  # the whole range is representable in the field's raw integers
                lo_raw, hi_raw = round((s.minimum - s.offset) / s.scale), round((s.maximum - s.offset) / s.scale)
                bound = (-(2 ** (s.length - 1)), 2 ** (s.length - 1) - 1) if s.is_signed else (0, 2**s.length - 1)
                assert bound[0] <= lo_raw and hi_raw <= bound[1], s.name
    assert db.get_message_by_frame_id(0x000).name == "NMT"
    assert db.get_message_by_frame_id(0x080).length == 0
    assert db.get_message_by_frame_id(0x716).name == "Heartbeat_LegController6"


@pytest.mark.parametrize("kind", ["Setpoint", "Feedback"])
def test_joint_frames_agree_with_cantools_byte_for_byte(db, tool, kind):
    rng = random.Random(20261217 + len(kind))
    m1 = db.get_message_by_name(f"{kind}_1")
    cols = {j: values(m1.get_signal_by_name(j), rng, N) for j in JOINTS}
    reqs, expect = [], []
    for i in range(N):
        leg, counter = 1 + i % 6, rng.randrange(16)
        m = db.get_message_by_name(f"{kind}_{leg}")
        bits = [rng.randrange(2) for _ in BITS[kind]]
        given_clamped = int(rng.random() < 0.05)
        v = {j: cols[j][i] for j in JOINTS}
        reqs.append(
            f"{kind.lower()} {leg} {counter} {v['D1']!r} {v['D2']!r} {v['Theta']!r} "
            + " ".join(map(str, bits))
            + f" {given_clamped}"
        )
        clamped = {j: clamp(v[j], m.get_signal_by_name(j)) for j in JOINTS}
        n_clamped = sum(clamped[j] != v[j] for j in JOINTS)
        sig = {"CRC": 0, "Counter": counter, "Clamped": int(given_clamped or n_clamped > 0), **clamped}
        sig.update(zip(BITS[kind], bits))
        payload = m.encode(sig, strict=True)
        payload = cantools.autosar.apply_profile2_crc(payload, data_id(m.frame_id, counter))
        expect.append((payload.hex().upper(), n_clamped, m, payload))
    got = run_tool(tool, reqs)
    clamps = 0
    for req, line, (hexp, n_clamped, m, payload) in zip(reqs, got, expect):
        assert line == f"{hexp} {n_clamped}", req
        assert cantools.autosar.check_profile2_crc(payload, data_id(m.frame_id, payload[1] & 0xF))
        clamps += n_clamped
    assert clamps > N // 2  # the out-of-range share was exercised
    # decoding: the C++ decoder and cantools' decoder give the same doubles, on our frames and on random payloads
    frames = [(m.frame_id, p) for _, _, m, p in expect[: N // 2]]
    frames += [(m1.frame_id + rng.randrange(6), rng.randbytes(8)) for _ in range(N // 2)]
    got = run_tool(tool, [f"decode {fid:#x} {bytes(p).hex()}" for fid, p in frames])
    for (fid, p), line in zip(frames, got):
        d = db.decode_message(fid, bytes(p), decode_choices=False)
        f = line.split()
        assert int(f[0]) == (fid & 0x7F) and int(f[1]) == d["Counter"] and int(f[2]) == d["CRC"], line
        assert [float(x) for x in f[3:6]] == [d[j] for j in JOINTS], (line, d)
        assert [int(x) for x in f[6:-1]] == [d[b] for b in BITS[kind]] + [d["Clamped"]], (line, d)
        assert int(f[-1]) == in_range(db.get_message_by_frame_id(fid), bytes(p), JOINTS), (line, d)


def test_load_frames_agree_with_cantools_byte_for_byte(db, tool):
    rng = random.Random(4711)
    m1 = db.get_message_by_name("Load_1")
    cols = {s: values(m1.get_signal_by_name(s), rng, N) for s in LOADS}
    reqs, expect = [], []
    for i in range(N):
        leg, counter = 1 + i % 6, rng.randrange(16)
        m = db.get_message_by_name(f"Load_{leg}")
        v = {s: cols[s][i] for s in LOADS}
        reqs.append(f"load {leg} {counter} {v['F_D1']!r} {v['F_D2']!r} {v['Torque_Theta']!r}")
        clamped = {s: clamp(v[s], m.get_signal_by_name(s)) for s in LOADS}
        payload = m.encode({**clamped, "Counter": counter}, strict=True)
        expect.append((payload.hex().upper(), sum(clamped[s] != v[s] for s in LOADS), m.frame_id, payload))
    got = run_tool(tool, reqs)
    for req, line, (hexp, n_clamped, _, _) in zip(reqs, got, expect):
        assert line == f"{hexp} {n_clamped}", req
    frames = [(fid, p) for _, _, fid, p in expect[: N // 2]] + [
        (0x281 + rng.randrange(6), rng.randbytes(8)) for _ in range(N // 2)
    ]
    got = run_tool(tool, [f"decode {fid:#x} {bytes(p).hex()}" for fid, p in frames])
    for (fid, p), line in zip(frames, got):
        d = db.decode_message(fid, bytes(p), decode_choices=False)
        f = line.split()
        assert int(f[0]) == fid - 0x280 and int(f[1]) == d["Counter"], line
        assert [float(x) for x in f[2:5]] == [d[s] for s in LOADS], (line, d)
        assert int(f[5]) == in_range(db.get_message_by_frame_id(fid), bytes(p), LOADS), (line, d)


def test_crc_agrees_with_cantools_autosar(tool):
    rng = random.Random(99)
    cases = [(rng.randrange(256), rng.randbytes(rng.randrange(2, 9))) for _ in range(N)]
    got = run_tool(tool, [f"crc {did} {p.hex()}" for did, p in cases])
    for (did, p), line in zip(cases, got):
        assert int(line, 16) == cantools.autosar.compute_profile2_crc(p, did), (did, p.hex())
    # the data ID table: 16 per protected frame, indexed by the counter, injective over all of them
    ids = [(fid, c) for leg in range(1, 7) for fid in (0x180 + leg, 0x200 + leg) for c in range(16)]
    got = run_tool(tool, [f"dataid {fid:#x} {c}" for fid, c in ids])
    assert [int(x) for x in got] == [data_id(fid, c) for fid, c in ids]
    assert len(set(got)) == len(ids) == 192


def test_rejects_frames_that_are_not_pdos(tool):
    got = run_tool(tool, ["decode 0x207 0011223344556677", "decode 0x201 00112233", "decode 0x80 ", "nonsense"])
    assert got[0].startswith("reject wrong_id: 0x207 [8]")
    assert got[1].startswith("reject wrong_dlc: 0x201 [4]") and "expected a data frame with DLC 8" in got[1]
    assert got[2].startswith("error: bad decode request")
    assert got[3].startswith("error: unknown request 'nonsense'")


def _site_packages():
    import cantools as c

    return str(Path(c.__file__).resolve().parents[1])


@pytest.mark.slow  # a CMake configure and build of the codec in a temp dir: about 10 s here
def test_changing_a_scale_in_the_dbc_changes_the_cpp_codec(db, tool, tmp_path):
    """Build the codec from a copy of the DBC whose D2 scale is 2e-05 with the same CMake function."""
    text = DBC.read_text()
    old = ' SG_ D2 : 33|16@1- (1e-05,0) [-0.24|0.24] "m"'
    assert text.count(old) == 12
    (tmp_path / "mod.dbc").write_text(text.replace(old, ' SG_ D2 : 33|16@1- (2e-05,0) [-0.24|0.24] "m"'))
    (tmp_path / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.16)\n"
        "project(legbus_scale_check LANGUAGES C CXX)\n"
        "set(CMAKE_CXX_STANDARD 17)\n"
        "add_compile_options(-ffp-contract=off)\n"
        f"set(REPO {REPO.as_posix()})\n"
        "add_library(asv_legbus_frame INTERFACE)\n"
        "target_include_directories(asv_legbus_frame INTERFACE ${REPO}/legbus/include)\n"
        "include(${REPO}/legbus/protocol/codec.cmake)\n"
        "asv_legbus_library(asv_legbus_mod ${CMAKE_SOURCE_DIR}/mod.dbc ${CMAKE_BINARY_DIR}/codec)\n"
        "add_executable(vectors ${REPO}/legbus/protocol/tools/asv_legbus_vectors.cpp)\n"
        "target_link_libraries(vectors PRIVATE asv_legbus_mod)\n"
    )
    env = dict(os.environ)
    if shutil.which("ccache"):
        env.setdefault("CMAKE_CXX_COMPILER_LAUNCHER", "ccache")
        env.setdefault("CMAKE_C_COMPILER_LAUNCHER", "ccache")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    b = tmp_path / "build"
    r = subprocess.run(
        ["cmake", "-S", str(tmp_path), "-B", str(b), *gen, f"-DCMAKE_PREFIX_PATH={_site_packages()}"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run(["cmake", "--build", str(b)], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    mod_tool = b / "vectors"
    mod = cantools.database.load_file(str(tmp_path / "mod.dbc"))
    rng = random.Random(5)
    d2s = [rng.uniform(-0.24, 0.24) for _ in range(200)]
    reqs = [f"setpoint 3 {i % 16} 0.1 {d2!r} 0.2 0 1 0" for i, d2 in enumerate(d2s)]
    new, orig = run_tool(mod_tool, reqs), run_tool(tool, reqs)
    m = mod.get_message_by_name("Setpoint_3")
    differ = 0
    for i, (d2, a, o) in enumerate(zip(d2s, new, orig)):
        p = m.encode(
            {"CRC": 0, "Counter": i % 16, "Hold": 0, "Support": 1, "Clamped": 0, "D1": 0.1, "D2": d2, "Theta": 0.2}
        )
        p = cantools.autosar.apply_profile2_crc(p, data_id(0x203, i % 16))
        assert a == f"{p.hex().upper()} 0", d2
        differ += a != o
        back = float(run_tool(mod_tool, [f"decode 0x203 {p.hex()}"])[0].split()[4]) if i < 5 else None
        if back is not None:
            assert math.isclose(back, m.decode(bytes(p))["D2"], rel_tol=0, abs_tol=0)
    assert differ == len(d2s)
