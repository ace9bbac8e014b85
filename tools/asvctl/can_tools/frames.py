"""Frame lengths on the bus and CANopen names of identifiers (docs/legbus-transports.md)."""


def frame_bits(data_bytes, extended=False):
    """Bits a classic CAN frame occupies on the bus in the worst case of bit stuffing, interframe space
    included (Davis, Burns, Bril, Lukkien 2007, eq. 1; the C++ worst_case_frame_bits() in
    legbus/include/asv/legbus/can_frame.hpp): 135 for 8 data bytes and an 11-bit identifier."""
    g = 54 if extended else 34
    return g + 8 * data_bytes + 13 + (g + 8 * data_bytes - 1) // 4


# CiA 301's predefined connection set: function code (bits 7..10) -> service; node ID in bits 0..6.
_SERVICES = {
    0x080: "EMCY",
    0x180: "TPDO1",
    0x200: "RPDO1",
    0x280: "TPDO2",
    0x300: "RPDO2",
    0x380: "TPDO3",
    0x400: "RPDO3",
    0x480: "TPDO4",
    0x500: "RPDO4",
    0x580: "SDO tx",
    0x600: "SDO rx",
    0x700: "heartbeat",
}


def node_role(node):
    """The leg bus's node IDs: actuator boards 1..6 (node = leg), leg controllers 0x11..0x16."""
    if 1 <= node <= 6:
        return f"actuator leg {node}"
    if 0x11 <= node <= 0x16:
        return f"leg controller {node - 0x10}"
    return "other"


def canopen_name(can_id, extended=False):
    """'NMT', 'SYNC', 'EMCY node 3', 'TPDO1 node 2', 'heartbeat node 0x11', ... ('' for extended IDs)."""
    if extended:
        return ""
    if can_id == 0x000:
        return "NMT"
    if can_id == 0x080:
        return "SYNC"
    if can_id == 0x100:
        return "TIME"
    base, node = can_id & 0x780, can_id & 0x7F
    service = _SERVICES.get(base)
    if service is None or node == 0:
        return ""
    return f"{service} node {node if node < 0x10 else hex(node)}"
