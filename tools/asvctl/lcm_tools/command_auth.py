"""Authenticated commands, the Python side (docs/security.md "Authenticated commands").

With a command key (`./asv up --command-key FILE`) the supervisor takes DRIVER_COMMAND, the legs FAULT_INJECT and
asv_vehicle CAN_FAULT_INJECT only inside a signed envelope (asv.signed_command_t) on CHANNEL_SIGNED. This module
is the one place the tools sign (./asv drive, ./asv fault, the launcher's monitor); it mirrors
common/src/command_auth.cpp, which verifies (and tests/e2e/test_command_auth.py holds the two to each other):

- the key file: a regular file of mode 0600 or 0400 (neither its group nor others may read or write it), hex
  (only hex digits, an even count, at least 64, whitespace around them) or else raw bytes (at least 32);
- key_id: the first 8 bytes of SHA-256 of the key;
- tag: HMAC-SHA256 under the key of the envelope's LCM encoding with its tag set to 32 zero bytes;
- epoch: the signer's wall clock at its start [ns], so that a restarted sender's epoch is larger; seq rises
  from 1 per (source, epoch).
"""

import hashlib
import hmac
import os
import secrets
import stat
import time

MIN_KEY_BYTES = 32
MAX_KEY_FILE_BYTES = 4096
MAX_PAYLOAD = 4096
MAX_AGE_US = 10_000_000  # the receivers refuse an envelope signed more than 10 s from their clock
SIGNED_SUFFIX = "_SIGNED"
CHANNELS = ("DRIVER_COMMAND", "FAULT_INJECT", "CAN_FAULT_INJECT")  # the channels taken only signed with a key


class CommandKeyError(ValueError):
    """A key file that cannot be used; the message names the file and the fix."""


def signed_channel(channel):
    return channel + SIGNED_SUFFIX


def parse_key(data, what="command key"):
    """The key bytes of a key file's contents (bytes): hex or raw (see the module doc)."""
    text = data.strip()
    is_hex = len(text) > 0 and len(text) % 2 == 0 and all(c in b"0123456789abcdefABCDEF" for c in text)
    if is_hex:
        key = bytes.fromhex(text.decode("ascii"))
        if len(key) < MIN_KEY_BYTES:
            raise CommandKeyError(
                f"{what}: {len(text)} hex digits are {len(key)} bytes; a command key needs at least {MIN_KEY_BYTES} "
                "random bytes (64 hex digits; ./asv keygen FILE writes one)"
            )
        return key
    if len(data) < MIN_KEY_BYTES:
        raise CommandKeyError(
            f"{what}: {len(data)} bytes (not hex); a command key needs at least {MIN_KEY_BYTES} random bytes, raw "
            "or as 64+ hex digits (./asv keygen FILE writes one)"
        )
    return bytes(data)


def load_key(path):
    """The key in `path`, checked as asv_supervisor --command-key checks it; CommandKeyError naming the problem."""
    what = f"command key {path}"
    try:
        st = os.stat(path)
    except OSError as e:
        raise CommandKeyError(f"{what}: {e.strerror} (./asv keygen FILE writes one)") from None
    if not stat.S_ISREG(st.st_mode):
        raise CommandKeyError(f"{what}: not a regular file")
    if st.st_mode & 0o077:
        raise CommandKeyError(
            f"{what}: mode {stat.S_IMODE(st.st_mode):04o} lets its group or others read or write it; a command key "
            f"must be private to its owner (chmod 600 {path})"
        )
    if st.st_size > MAX_KEY_FILE_BYTES:
        raise CommandKeyError(f"{what}: {st.st_size} bytes; a key file has at most {MAX_KEY_FILE_BYTES}")
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise CommandKeyError(f"{what}: cannot be read: {e.strerror}") from None
    return parse_key(data, what)


def write_key(path):
    """A new key file: 32 random bytes (secrets) as 64 hex digits and a newline, mode 0600; refuses to replace a file."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(MIN_KEY_BYTES) + "\n")
    os.chmod(path, 0o600)  # whatever the umask


def key_id(key):
    return hashlib.sha256(key).digest()[:8]


def _int8(b):
    return [x - 256 if x > 127 else x for x in b]


def _text(s, n):
    b = str(s).encode("utf-8")[: n - 1]
    return _int8(b) + [0] * (n - len(b))


def tag_of(key, env):
    """HMAC-SHA256 of env's encoding with its tag zeroed."""
    saved = env.tag
    env.tag = bytes(32)
    try:
        data = env.encode()
    finally:
        env.tag = saved
    return hmac.new(key, data, hashlib.sha256).digest()


def envelope(key, source, epoch, seq, channel, payload, utime_us=None):
    """An asv.signed_command_t of `payload` (the encoded inner message of `channel`), tagged."""
    from asv import signed_command_t

    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f"payload of {len(payload)} bytes (at most {MAX_PAYLOAD})")
    m = signed_command_t()
    m.utime = int(time.time() * 1e6) if utime_us is None else int(utime_us)
    m.source = _text(source, 24)
    m.epoch = int(epoch)
    m.seq = int(seq)
    m.key_id = _int8(key_id(key))
    m.channel = _text(channel, 32)
    m.length = len(payload)
    m.payload = bytes(payload)
    m.tag = tag_of(key, m)
    return m


def verify(key, env, channel):
    """Tag and key id of an envelope for `channel` (the receivers' first checks; no replay window): None or why not."""
    if bytes(x & 0xFF for x in env.key_id) != key_id(key):
        return "unknown key id"
    if bytes(x & 0xFF for x in env.channel).split(b"\0")[0].decode("utf-8", "replace") != channel:
        return "malformed envelope"
    if not hmac.compare_digest(tag_of(key, env), bytes(env.tag)):
        return "bad tag"
    return None


class Signer:
    """One sender: its source name, its epoch (wall clock ns at creation: a restarted sender's is larger) and its
    sequence number, rising from 1 over every envelope it signs."""

    def __init__(self, key, source, epoch=None):
        self.key = key
        self.source = source
        self.epoch = time.time_ns() if epoch is None else int(epoch)
        self.seq = 0

    def sign(self, channel, msg):
        """The envelope of `msg` (an LCM message or its encoded bytes) for `channel`."""
        payload = msg if isinstance(msg, (bytes, bytearray)) else msg.encode()
        self.seq += 1
        return envelope(self.key, self.source, self.epoch, self.seq, channel, payload)

    def publish(self, lc, channel, msg):
        """Publishes `msg` signed on CHANNEL_SIGNED; returns the envelope."""
        env = self.sign(channel, msg)
        lc.publish(signed_channel(channel), env.encode())
        return env


def publisher(key_path, source):
    """publish(lc, channel, msg): signed with the key in key_path (a Signer of `source`), plain without one."""
    if not key_path:
        return lambda lc, channel, msg: lc.publish(channel, msg if isinstance(msg, bytes) else msg.encode())
    signer = Signer(load_key(key_path), source)
    return signer.publish
