"""What /proc says about the processes of a set (shared by the tests and ./asv reliability).

alive(pid): the process exists and is not a zombie.
udp_drops(pids): name -> datagrams the kernel dropped on that process's sockets (socket buffer
full), from /proc/PID/net/udp (the namespace's view) matched to the socket inodes in /proc/PID/fd;
{} when /proc cannot be read.
"""

import os


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def udp_drops(pids):
    out = {}
    try:
        any_pid = next(iter(pids.values()))
        by_inode = {}
        with open(f"/proc/{any_pid}/net/udp") as f:
            for ln in f.readlines()[1:]:
                w = ln.split()
                by_inode[w[9]] = int(w[-1])
    except (OSError, StopIteration, IndexError, ValueError):
        return out
    for name, pid in pids.items():
        n = 0
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if link.startswith("socket:["):
                n += by_inode.get(link[8:-1], 0)
        out[name] = n
    return out
