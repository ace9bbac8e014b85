"""The CAN tools of `./asv can` (docs/legbus-transports.md "Tools"): python-can, cantools and canopen
on a leg bus, each receiver surviving stray datagrams.

  spec       bus specs (the grammar of legbus/transport/include/asv/legbus/bus_spec.hpp), python-can's
             arguments for them, and the private-network check the C++ buses make
  receivers  a python-can listener that counts what python-can refuses instead of letting one bad
             datagram end a Notifier thread; kernel drops of a socket; a raw receiver for latencies
  frames     frame lengths on the bus (worst-case bit stuffing) and CANopen names of identifiers
  monitor, log, dump, load, nodes   the subcommands, each `python -m asvctl.can_tools.NAME`
"""
