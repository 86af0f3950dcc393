"""The IP addresses of this machine's network interfaces: the `Host` names a server bound
to every interface (`0.0.0.0`, `::`) is reached by.

Linux lists them in `/proc/net/fib_trie` (IPv4: the `/32 host LOCAL` entries) and
`/proc/net/if_inet6` (IPv6, one hexadecimal address a line). Elsewhere the addresses the
machine's host name resolves to stand in for them.
"""

from __future__ import annotations

import ipaddress
import itertools
import socket
from pathlib import Path

_FIB_TRIE = Path("/proc/net/fib_trie")
_IF_INET6 = Path("/proc/net/if_inet6")


def machine_addresses() -> frozenset[str]:
    """Every address of this machine, loopback included, as `ipaddress` writes them."""
    addresses = {"127.0.0.1", "::1"}
    if _FIB_TRIE.is_file() or _IF_INET6.is_file():
        addresses |= _fib_trie_addresses() | _if_inet6_addresses()
    else:
        addresses |= _host_name_addresses()
    return frozenset(addresses)


def _fib_trie_addresses() -> set[str]:
    """The local IPv4 addresses of the routing table: a `|-- ADDRESS` line followed by a
    `/32 host LOCAL` line."""
    try:
        lines = _FIB_TRIE.read_text().splitlines()
    except OSError:
        return set()
    addresses = set()
    for previous, line in itertools.pairwise(lines):
        if line.strip() == "/32 host LOCAL" and previous.strip().startswith("|--"):
            address = previous.strip().removeprefix("|--").strip()
            addresses.add(str(ipaddress.IPv4Address(address)))
    return addresses


def _if_inet6_addresses() -> set[str]:
    try:
        lines = _IF_INET6.read_text().splitlines()
    except OSError:
        return set()
    return {str(ipaddress.IPv6Address(int(line.split()[0], 16))) for line in lines if line}


def _host_name_addresses() -> set[str]:
    try:
        found = socket.getaddrinfo(socket.gethostname(), None)
    except OSError:
        return set()
    return {str(ipaddress.ip_address(info[4][0].split("%")[0])) for info in found}
