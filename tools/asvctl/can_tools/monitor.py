"""`cantools monitor` on a leg bus, decoded with the DBC (./asv can monitor).

cantools' Monitor is a python-can Listener without on_error: one datagram that python-can cannot
unpack would end its Notifier thread and freeze the screen, and one that python-can takes with odd
field types (arbitration_id 1.5) would end the monitor. Here it gets an on_error, and a guard in
front of on_message_received, that count such datagrams in the monitor's "Errors" figure;
everything else is cantools monitor unchanged.
"""

import sys

from . import common, receivers


def _on_error(self, exc):
    self._errors += 1  # shown in the status line: "Received: N, Discarded: N, Errors: N"
    self._modified = True


def _guarded(on_message_received):
    def on_message(self, msg):
        if not receivers.plausible(msg):  # python-can took it, cantools' formatting would not
            _on_error(self, None)
            return
        on_message_received(self, msg)

    return on_message


def main(argv):
    ap = common.parser("monitor", "cantools monitor on one leg bus")
    ap.add_argument("--dbc", default=common.DEFAULT_DBC)
    args = ap.parse_args(argv)
    if len(args.buses) != 1:
        raise common.UsageError("monitor shows one bus: give one --bus")
    _, spec = args.buses[0]
    common.load_dbc(args.dbc, required=True)
    from . import spec as specs

    specs.check_usable(spec)
    import cantools
    from cantools.subparsers import monitor

    monitor.Monitor.on_error = _on_error
    monitor.Monitor.on_message_received = _guarded(monitor.Monitor.on_message_received)
    sys.argv = ["cantools", "monitor", args.dbc, *spec.cli_args()]
    cantools._main()
    return 0


if __name__ == "__main__":
    sys.exit(common.run_main(main, sys.argv[1:]))
