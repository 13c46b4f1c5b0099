"""The processes a test starts and the sockets they hold, read from /proc (Linux): for the
tests that start Ray (``tests/test_ray_security.py``, ``tests/test_cluster_slow.py``), which
end every Ray process they started by its PID and check where the local instance listens."""

from __future__ import annotations

import contextlib
import ipaddress
import os
import signal
import socket
import time
from pathlib import Path


def _stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command's name (state first), or None."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def descendants(root: int) -> dict[int, str]:
    """Every process below ``root`` (Ray's GCS and raylet are its children, workers theirs),
    each with its start time: a PID alone may name another process once this one is gone."""
    children: dict[int, list[int]] = {}
    started: dict[int, str] = {}
    for entry in os.listdir("/proc"):
        fields = _stat(int(entry)) if entry.isdigit() else None
        if fields is not None:
            children.setdefault(int(fields[1]), []).append(int(entry))
            started[int(entry)] = fields[19]
    found, todo = {}, [root]
    while todo:
        for child in children.get(todo.pop(), []):
            found[child] = started[child]
            todo.append(child)
    return found


def end(processes: dict[int, str]) -> None:
    """End the processes (PID: start time, from :func:`descendants`) that outlived their
    shutdown, by PID: SIGTERM, then SIGKILL. A PID that now names another process is left."""

    def alive(pid: int) -> bool:
        fields = _stat(pid)
        return fields is not None and fields[0] != "Z" and fields[19] == processes[pid]

    pids = sorted(processes)
    for sig in (signal.SIGTERM, signal.SIGKILL):
        pids = [pid for pid in pids if alive(pid)]
        for pid in pids:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)
        deadline = time.time() + 5
        while pids and time.time() < deadline:
            time.sleep(0.1)
            pids = [pid for pid in pids if alive(pid)]


def sockets(pids: list[int]) -> list[tuple[str, str, int, int]]:
    """``(protocol, address, port, pid)`` of every listening TCP socket and bound UDP socket
    these processes hold, from /proc/net (IPv4 and IPv6)."""
    owner = {}
    for pid in pids:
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
                owner.setdefault(int(link[8:-1]), pid)
    found = []
    for proto in ("tcp", "tcp6", "udp", "udp6"):
        for line in Path(f"/proc/net/{proto}").read_text().splitlines()[1:]:
            fields = line.split()
            inode, state = int(fields[9]), fields[3]
            if inode in owner and (state == "0A" or proto.startswith("udp")):  # 0A: LISTEN
                address, port = parse_address(fields[1])
                found.append((proto, address, port, owner[inode]))
    return found


def parse_address(text: str) -> tuple[str, int]:
    """/proc/net's ``0100007F:1F90`` as ``('127.0.0.1', 8080)`` (its words are little-endian)."""
    hex_address, hex_port = text.split(":")
    raw = bytes.fromhex(hex_address)
    raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    family = socket.AF_INET if len(raw) == 4 else socket.AF_INET6
    return socket.inet_ntop(family, raw), int(hex_port, 16)


def command(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0].decode()[-40:]
    except OSError:
        return "?"


def is_loopback(address: str) -> bool:
    ip = ipaddress.ip_address(address)
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        ip = ip.ipv4_mapped  # ::ffff:127.0.0.1, an IPv6 socket bound to IPv4 loopback
    return ip.is_loopback
