"""Process facts and signals for the launcher, the tools and the tests: the one liveness check and
the one way to stop a process group (psutil for liveness, zombies and start times).

alive(pid, start=None): the process exists, is not a zombie and (with `start`) is still the process
    that had that start time (a pid the kernel gave to another process is not alive).
start_time(pid): the process's start time (psutil create_time, seconds since the epoch) or None;
    recorded in run files so that a later command can tell a pid still names the same process.
signal_group(pid, sig): a signal to the process group whose leader is pid (every child of a set is
    the leader of its own group); no error when it is gone.
stop_group(popen, timeout): SIGTERM (and SIGCONT, for a stopped process) to its group, wait up to
    timeout, then SIGKILL; waits for it, so that no zombie is left.
udp_drops(pids): name -> datagrams the kernel dropped on that process's sockets (socket buffer
    full), from /proc/PID/net/udp (the namespace's view) matched to the socket inodes in
    /proc/PID/fd (psutil has no per-socket drop counter); {} when /proc cannot be read.
"""

import os
import signal
import subprocess

import psutil


def start_time(pid):
    try:
        return psutil.Process(pid).create_time()
    except (psutil.Error, ValueError):
        return None


def alive(pid, start=None):
    if not pid or pid <= 0:
        return False
    try:
        p = psutil.Process(pid)
        if p.status() == psutil.STATUS_ZOMBIE:
            return False
        return start is None or p.create_time() == start
    except psutil.NoSuchProcess:
        return False
    except psutil.AccessDenied:
        return True


def signal_group(pid, sig):
    """True when the signal was sent."""
    try:
        os.killpg(pid, sig)
        return True
    except (ProcessLookupError, PermissionError):
        return False


def stop_group(popen, timeout=5.0):
    """End a child started in its own process group; its exit status."""
    if popen.poll() is None:
        signal_group(popen.pid, signal.SIGTERM)
        signal_group(popen.pid, signal.SIGCONT)
        try:
            popen.wait(timeout)
        except subprocess.TimeoutExpired:
            signal_group(popen.pid, signal.SIGKILL)
            popen.wait()
    signal_group(popen.pid, signal.SIGKILL)  # what is left of its group (its own children)
    return popen.returncode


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
