"""Joining or starting Ray for the programs that use it (`agents.sweep`, `agents.evaluate
--ray`, `agents.examples.rllib_ppo`)."""

from __future__ import annotations

import socket
from typing import Any

# How long a cluster's address may take to accept a connection before it counts as unreachable.
CONNECT_TIMEOUT_S = 5.0


def ray_runtime_env() -> dict[str, Any]:
    """What Ray's workers need beyond the installed cablegym: this ``agents`` package."""
    import agents

    return {"py_modules": [agents]}


def check_address(address: str, flag: str) -> None:
    """Raise ValueError (naming ``flag``) unless something accepts a TCP connection at
    ``address`` (``HOST:PORT`` or ``ray://HOST:PORT``): without this, Ray retries a dead
    address for minutes, or answers with an authentication error about a cluster that does not
    exist."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"{flag} {address!r}: expected HOST:PORT (or ray://HOST:PORT)")
    try:
        socket.create_connection((host.strip("[]"), int(port)), CONNECT_TIMEOUT_S).close()
    except OSError as err:
        raise ValueError(f"{flag} {address}: no Ray cluster answers there ({err})") from None


def init_ray(address: str | None, flag: str = "--address") -> None:
    """``ray.init`` on the cluster at ``address`` (checked by `check_address` first; ``"auto"``
    as Ray reads it) or, with None, on a Ray started here; without the dashboard, with
    `ray_runtime_env`."""
    import ray

    if address is not None and address != "auto":
        check_address(address, flag)
    ray.init(address=address, include_dashboard=False, runtime_env=ray_runtime_env())
