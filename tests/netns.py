"""A private network namespace for cross-process tests over python-can's udp_multicast.

Multicast traffic stays on the namespace's loopback (route 224.0.0.0/4 dev lo), so nothing
leaves the machine.  Each bus gets its own group *and* its own port: Linux hands every joined
group to every socket bound to the same port.  Where a namespace cannot be made (not root, no
``ip``, a container without the capability) the tests that need it skip cleanly.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass

__all__ = ["NetNamespace", "network_namespace"]


@dataclass(frozen=True)
class NetNamespace:
    name: str

    def command(self, argv: Sequence[str]) -> list[str]:
        """``argv`` run inside the namespace."""
        return ["ip", "netns", "exec", self.name, *argv]

    def bus_specs(self, index: int = 0) -> dict[str, str]:
        """Two udp_multicast bus specs (vehicle, plant) private to this namespace."""
        base = 43114 + 2 * index
        return {
            "vehicle": f"udp_multicast:239.74.163.{2 + 2 * index},port={base}",
            "plant": f"udp_multicast:239.74.163.{3 + 2 * index},port={base + 1}",
        }


def _run(argv: Sequence[str]) -> None:
    subprocess.run(list(argv), check=True, capture_output=True, timeout=10)


@contextmanager
def network_namespace() -> Iterator[NetNamespace | str]:
    """Yield a configured namespace, or a string saying why none could be made."""
    if shutil.which("ip") is None:
        yield "the 'ip' command (iproute2) is not installed"
        return
    if os.geteuid() != 0:
        yield "creating a network namespace needs root"
        return
    name = f"dcthil-{uuid.uuid4().hex[:8]}"
    try:
        _run(["ip", "netns", "add", name])
    except (subprocess.SubprocessError, OSError) as exc:
        yield f"cannot create a network namespace: {exc}"
        return
    try:
        ns = NetNamespace(name)
        try:
            _run(ns.command(["ip", "link", "set", "lo", "up"]))
            _run(ns.command(["ip", "link", "set", "lo", "multicast", "on"]))
            _run(ns.command(["ip", "route", "add", "224.0.0.0/4", "dev", "lo"]))
        except (subprocess.SubprocessError, OSError) as exc:
            yield f"cannot configure multicast in the namespace: {exc}"
            return
        yield ns
    finally:
        subprocess.run(["ip", "netns", "del", name], check=False, capture_output=True)
