"""The `canopen` package's view of a leg bus (./asv can nodes): the nodes seen by heartbeat, their
NMT states (canopen's NmtMaster, fed by the heartbeats), their EMCY history (canopen's
EmcyConsumer) and the NMT commands seen (ID 0x000: "stop all nodes" is the bus-wide ESTOP).

One canopen.Network per bus, a RemoteNode (empty object dictionary: nothing is read by SDO) for every
node ID 1..127 so that no heartbeat or EMCY is missed; the Network's Notifier also gets a Counting
listener, whose on_error keeps it alive through stray datagrams."""

import json
import logging
import sys
import threading
import time

from . import common, frames, receivers

NMT_COMMANDS = {0x01: "start", 0x02: "stop", 0x80: "enter pre-operational", 0x81: "reset node", 0x82: "reset comms"}


def emcy_history(node, t0):
    """canopen's EMCY log of a node: code, error register, manufacturer bytes, description, time."""
    return [
        {
            "code": e.code,
            "register": e.register,
            "data": bytes(e.data).hex(),
            "description": e.get_desc(),
            "t": round(e.timestamp - t0, 6),
        }
        for e in node.emcy.log
    ]


class BusView:
    def __init__(self, name, spec):
        import canopen

        from . import spec as specs

        specs.check_usable(spec)  # the check every tool makes, before canopen opens python-can's bus
        self.name, self.spec = name, spec
        self.lock = threading.Lock()
        self.heartbeats = {}  # node -> [count, first, last]
        self.nmt = []  # (time, command, target)
        self.network = canopen.Network()
        self.counting = receivers.Counting()
        self.network.listeners.append(self.counting)
        self.nodes = {}
        for node_id in range(1, 128):
            node = canopen.RemoteNode(node_id, canopen.ObjectDictionary())
            self.network.add_node(node)
            self.nodes[node_id] = node
            self.network.subscribe(0x700 + node_id, self._heartbeat)
        self.network.subscribe(0x000, self._nmt)
        self.network.connect(**spec.python_can_kwargs())
        receivers.set_receive_buffer(receivers.udp_socket_of(self.network.bus))

    def _heartbeat(self, can_id, data, timestamp):
        with self.lock:
            h = self.heartbeats.setdefault(can_id - 0x700, [0, timestamp, timestamp])
            h[0] += 1
            h[2] = timestamp

    def _nmt(self, can_id, data, timestamp):
        if len(data) == 2:
            with self.lock:
                self.nmt.append((timestamp, NMT_COMMANDS.get(data[0], f"0x{data[0]:02X}"), data[1]))

    def close(self):
        receivers.drain(receivers.udp_socket_of(self.network.bus))
        drops = receivers.kernel_drops(receivers.udp_socket_of(self.network.bus))
        # the Notifier keeps the last exception even when a listener's on_error took it (all of them were
        # counted by self.counting); canopen's disconnect() would raise it again
        if getattr(self.network, "notifier", None) is not None:
            self.network.notifier.exception = None
        self.network.disconnect()
        return drops

    def report(self, t0, drops):
        nodes = []
        with self.lock:
            seen = sorted(self.heartbeats.items())
            nmt = list(self.nmt)
        now = time.time()
        for node_id, (count, _first, last) in seen:
            node = self.nodes[node_id]
            nodes.append(
                {
                    "node": node_id,
                    "role": frames.node_role(node_id),
                    "state": node.nmt.state,
                    "heartbeats": count,
                    "last_heartbeat_ago": round(now - last, 3),
                    "emcy": emcy_history(node, t0),
                }
            )
        # EMCY from nodes that sent no heartbeat are shown too
        for node_id, node in self.nodes.items():
            if node.emcy.log and node_id not in dict(seen):
                nodes.append(
                    {
                        "node": node_id,
                        "role": frames.node_role(node_id),
                        "state": None,
                        "heartbeats": 0,
                        "last_heartbeat_ago": None,
                        "emcy": emcy_history(node, t0),
                    }
                )
        return {
            "bus": self.name,
            "spec": self.spec.canonical(),
            "nodes": nodes,
            "nmt": [{"t": round(t - t0, 6), "command": c, "target": n} for t, c, n in nmt],
            "frames": self.counting.received,
            "refused": dict(self.counting.errors),
            "kernel_drops": drops,
        }


def main(argv):
    # canopen logs every frame its services cannot parse (an EMCY of 3 bytes, say) at ERROR: on a bus
    # with stray frames that is a flood; they are frames all the same and counted as such
    logging.getLogger("canopen").setLevel(logging.CRITICAL)
    ap = common.parser("nodes", "the canopen package's view: nodes, NMT states, EMCY history")
    ap.add_argument("--duration", type=common.seconds(0, 3600), default=3.0, metavar="S", help="listen S s (default 3)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    stop = common.Stop()
    views = []
    try:
        for name, spec in args.buses:
            if spec.kind == "inproc":
                raise common.UsageError("inproc exists only inside asv_sim")
            views.append(BusView(name, spec))
            common.listening(name, spec)
        t0 = time.time()
        stop.wait(args.duration)
        reports = [v.report(t0, v.close()) for v in views]
        views = []
    finally:
        for v in views:
            v.close()
    if args.json:
        print(json.dumps(reports))
        return 0
    for r in reports:
        refused = ", ".join(f"{k} {v}" for k, v in sorted(r["refused"].items())) or "none"
        print(f"{r['bus']} ({r['spec']}): {len(r['nodes'])} nodes, {r['frames']} frames, refused datagrams: {refused}")
        print(f"  {'node':>5}  {'role':<18} {'NMT state':<16} {'heartbeats':>10} {'last [s ago]':>12}  EMCY")
        for n in r["nodes"]:
            ago = "-" if n["last_heartbeat_ago"] is None else f"{n['last_heartbeat_ago']:.2f}"
            emcy = "; ".join(
                f"0x{e['code']:04X} {e['description'] or '?'} (register 0x{e['register']:02X}) at {e['t']:.3f} s"
                for e in n["emcy"]
            )
            node = f"{n['node']}" if n["node"] < 0x10 else f"0x{n['node']:X}"
            print(
                f"  {node:>5}  {n['role']:<18} {n['state'] or '-':<16} {n['heartbeats']:>10} {ago:>12}  {emcy or '-'}"
            )
        for c in r["nmt"]:
            target = "all nodes" if c["target"] == 0 else f"node {c['target']}"
            print(f"  NMT {c['command']} {target} at {c['t']:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(common.run_main(main, sys.argv[1:]))
