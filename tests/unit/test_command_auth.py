"""asvctl.lcm_tools.command_auth: the key file, the envelope and its tag, the signer (docs/security.md
"Authenticated commands"). The same envelope is checked byte for byte against the C++ side in
tests/common/test_command_auth.cpp."""

import hashlib
import hmac
import os

import pytest
from asvctl.lcm_tools import command_auth as ca

KEY = bytes(range(32))


def test_key_formats():
    h = KEY.hex()
    assert ca.parse_key(h.encode()) == KEY
    assert ca.parse_key(b"  " + h.upper().encode() + b"\n") == KEY
    assert ca.parse_key(KEY) == KEY  # raw (not all hex digits)
    with pytest.raises(ca.CommandKeyError, match="62 hex digits are 31 bytes"):
        ca.parse_key(h[:62].encode(), "k")
    with pytest.raises(ca.CommandKeyError, match="at least 32"):
        ca.parse_key(b"short")


def test_key_file_mode_and_keygen(tmp_path):
    p = tmp_path / "k"
    ca.write_key(str(p))
    assert os.stat(p).st_mode & 0o777 == 0o600
    key = ca.load_key(str(p))
    assert len(key) == 32 and p.read_text() == key.hex() + "\n"
    with pytest.raises(FileExistsError):
        ca.write_key(str(p))  # never replaced
    os.chmod(p, 0o644)
    with pytest.raises(ca.CommandKeyError, match=r"mode 0644 .* \(chmod 600 "):
        ca.load_key(str(p))
    os.chmod(p, 0o604)
    with pytest.raises(ca.CommandKeyError, match="mode 0604"):
        ca.load_key(str(p))
    os.chmod(p, 0o400)
    assert ca.load_key(str(p)) == key
    with pytest.raises(ca.CommandKeyError, match="No such file"):
        ca.load_key(str(tmp_path / "missing"))


def test_envelope_tag_covers_every_field():
    env = ca.envelope(
        KEY, "drive", 1765000000123456789, 7, "DRIVER_COMMAND", bytes([1, 2, 3, 250, 251]), 1765000000123456
    )
    # the same bytes as tests/common/test_command_auth.cpp's EnvelopeMatchesPythonsSigner
    assert ca.key_id(KEY).hex() == "630dcd2966c43366"
    assert env.tag.hex() == "9c4fad670e96e6b805265fd1da9bf43d0a1710eceb758e375d3bbd6697ff3405"
    zeroed = env.encode()[:-32] + bytes(32)
    assert hmac.new(KEY, zeroed, hashlib.sha256).digest() == env.tag
    assert ca.verify(KEY, env, "DRIVER_COMMAND") is None
    assert ca.verify(KEY, env, "FAULT_INJECT") == "malformed envelope"
    assert ca.verify(bytes(32), env, "DRIVER_COMMAND") == "unknown key id"
    env.seq = 8
    assert ca.verify(KEY, env, "DRIVER_COMMAND") == "bad tag"


def test_signer_epoch_and_sequence():
    from asv import driver_command_t

    a = ca.Signer(KEY, "asv fault")
    e1, e2 = a.sign("FAULT_INJECT", b"\x01"), a.sign("FAULT_INJECT", driver_command_t())
    assert (e1.seq, e2.seq) == (1, 2) and e1.epoch == e2.epoch
    b = ca.Signer(KEY, "asv fault")  # a restarted sender
    assert b.epoch > a.epoch and b.sign("FAULT_INJECT", b"").seq == 1
    assert bytes(x & 0xFF for x in e2.payload[:8]) == driver_command_t._get_packed_fingerprint()
    assert ca.signed_channel("CAN_FAULT_INJECT") == "CAN_FAULT_INJECT_SIGNED"


def test_fault_command_key_matches_the_set(tmp_path):
    """./asv fault: a keyed set needs --command-key for injections carried by a message, an unkeyed one refuses it."""
    from types import SimpleNamespace

    from asvctl.commands import fault
    from asvctl.errors import UsageError

    p = tmp_path / "k"
    ca.write_key(str(p))
    delay = SimpleNamespace(inject_kind=1, can_inject_kind=None, leg_bus=False)
    kill = SimpleNamespace(inject_kind=None, can_inject_kind=None, leg_bus=False)
    keyed, plain = SimpleNamespace(id="A", command_auth=True), SimpleNamespace(id="B", command_auth=False)
    with pytest.raises(UsageError, match="give the key with ./asv fault --command-key FILE"):
        fault._command_key(SimpleNamespace(command_key=None), keyed, delay)
    assert fault._command_key(SimpleNamespace(command_key=None), keyed, kill) is None  # a signal: no message
    assert fault._command_key(SimpleNamespace(command_key=str(p)), keyed, delay) == str(p)
    with pytest.raises(UsageError, match="started without --command-key"):
        fault._command_key(SimpleNamespace(command_key=str(p)), plain, delay)
    assert fault._command_key(SimpleNamespace(command_key=None), plain, delay) is None
    os.chmod(p, 0o644)
    with pytest.raises(UsageError, match="mode 0644"):
        fault._command_key(SimpleNamespace(command_key=str(p)), keyed, delay)
