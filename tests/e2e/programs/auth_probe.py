"""The authenticated-commands test's probe: joins a running set (asvctl.runs.enter) and answers commands on stdin.

    .venv/bin/python tests/e2e/programs/auth_probe.py RUN_ID KEY WRONG_KEY MAX_SECONDS

One JSON line per command line:
  snap                    latest BODY_STATE (input_vx, input_seq, input_source), LEG_STATE_3's warnings and the
                          INPUT_REJECTIONS count of every process, each published after the request
  events                  every EVENT heard so far (kind, process, leg, text, at: monotonic s)
  signed VX               a DRIVER_COMMAND vx=VX signed with KEY (source "authtest", this probe's epoch)
  unsigned VX             the same, plain, on DRIVER_COMMAND
  badtag VX               signed, then one bit of its tag flipped
  wrongkey VX             signed with WRONG_KEY
  hold VX                 signs one with KEY but keeps it (sent later by `replay held`)
  restart                 a new signer: a new, larger epoch (a restarted sender)
  replay last|held        the last signed envelope sent again, or the held one (an older epoch after `restart`)
  flood N                 N refused commands as fast as possible, alternately unsigned and with a bad tag
  quit
"""

import sys
import time

import lcm
from asv import body_state_t, event_t, input_rejections_t, leg_state_t
from asvctl import runs
from asvctl.lcm_tools import command_auth
from asvctl.lcm_tools.asvtypes import text
from line_server import DriverCommands, serve

run = runs.select(sys.argv[1])
runs.enter(run)
key = command_auth.load_key(sys.argv[2])
wrong = command_auth.load_key(sys.argv[3])
lc = lcm.LCM(run.lcm_url)
body, leg3, rej, events = {}, {}, {}, []
signer = [command_auth.Signer(key, "authtest")]
last, held = [None], [None]


def on_body(ch, data):
    b = body_state_t.decode(data)
    body.update(
        tick=b.tick, input_vx=b.input_vx, input_seq=b.input_seq, input_source=b.input_source, at=time.monotonic()
    )


def on_leg3(ch, data):
    m = leg_state_t.decode(data)
    leg3.update(warnings=m.warnings, tick=m.tick, at=time.monotonic())


def on_rej(ch, data):
    m = input_rejections_t.decode(data)
    rej[text(m.name)] = dict(count=list(m.count), received=m.received, at=time.monotonic())


def on_event(ch, data):
    e = event_t.decode(data)
    events.append(dict(kind=e.kind, process=text(e.process), leg=e.leg, text=text(e.text), at=time.monotonic()))


lc.subscribe("BODY_STATE", on_body)
lc.subscribe("LEG_STATE_3", on_leg3)
lc.subscribe("INPUT_REJECTIONS", on_rej)
lc.subscribe("EVENT", on_event)


commands = DriverCommands("authtest")


def command(vx):
    return commands.next(vx)


def send_env(env):
    lc.publish("DRIVER_COMMAND_SIGNED", env.encode())


def pump(t):
    end = time.monotonic() + t
    while time.monotonic() < end:
        lc.handle_timeout(max(1, int((end - time.monotonic()) * 1000)))


def do(w):
    op = w[0]
    if op == "snap":
        t0 = time.monotonic()
        names = ("supervisor", "leg3", "vehicle")
        while time.monotonic() - t0 < 5 and not (
            body.get("at", 0) > t0 and leg3.get("at", 0) > t0 and all(rej.get(n, {}).get("at", 0) > t0 for n in names)
        ):
            pump(0.05)
        return {"body": dict(body), "leg3": dict(leg3), "rej": {n: rej.get(n) for n in rej}}
    if op == "events":
        return {"events": events, "now": time.monotonic()}
    if op in ("signed", "badtag", "wrongkey", "hold"):
        s = signer[0] if op != "wrongkey" else command_auth.Signer(wrong, "authtest")
        env = s.sign("DRIVER_COMMAND", command(float(w[1])))
        if op == "badtag":
            env.tag = bytes([env.tag[0] ^ 1]) + env.tag[1:]
        if op == "hold":
            held[0] = env
            return {"held": env.seq, "epoch": env.epoch}
        send_env(env)
        if op == "signed":
            last[0] = env
        return {"seq": env.seq, "epoch": env.epoch}
    if op == "unsigned":
        lc.publish("DRIVER_COMMAND", command(float(w[1])).encode())
        return {"ok": True}
    if op == "restart":
        old = signer[0].epoch
        time.sleep(0.001)
        signer[0] = command_auth.Signer(key, "authtest")
        assert signer[0].epoch > old
        return {"epoch": signer[0].epoch, "old": old}
    if op == "replay":
        env = last[0] if w[1] == "last" else held[0]
        send_env(env)
        return {"seq": env.seq, "epoch": env.epoch}
    if op == "flood":
        n = int(w[1])
        t0 = time.monotonic()
        for i in range(n):
            if i % 2:
                lc.publish("DRIVER_COMMAND", command(0.45).encode())
            else:
                env = signer[0].sign("DRIVER_COMMAND", command(0.45))
                env.tag = bytes(32)
                send_env(env)
            if i % 50 == 49:
                lc.handle_timeout(0)
                time.sleep(0.002)  # the kernel's socket buffers, not a rate to pass the budget
        return {"sent": n, "seconds": time.monotonic() - t0}
    return {"error": f"unknown command {op!r}"}


serve(lc, do, sys.argv[4])
