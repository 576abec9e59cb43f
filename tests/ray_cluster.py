"""Run commands against a two-node Ray cluster on loopback, inside a private network namespace.

    unshare --net --pid --mount --fork --mount-proc --kill-child \\
        python tests/ray_cluster.py --port 6379 -- 'python -m agents.evaluate --ray {address} ...'

Run under ``unshare`` as above (tests/test_ray.py does), it brings up the namespace's loopback
(its only interface, so Ray binds to 127.0.0.1 and no traffic leaves it), starts a head node
(``ray start --head --block``) and a second node (``ray start --address 127.0.0.1:PORT
--block``) as child processes, waits until both have joined, then runs each command (``{address}``
replaced by the head's address) and stops the two nodes by their process ids: SIGTERM to each
``ray start --block`` (which stops the processes it started). It exits non-zero if a command
fails or if any process other than itself is still running in the namespace afterwards (those are
listed, then killed by their ids).
"""

from __future__ import annotations

import argparse
import os
import secrets
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

IP = "/usr/sbin/ip"
STARTUP_SECONDS = 120.0
STOP_SECONDS = 60.0


def ray_executable() -> str:
    beside = Path(sys.executable).with_name("ray")
    found = str(beside) if beside.is_file() else shutil.which("ray")
    if found is None:
        raise SystemExit("error: no ray executable beside the Python or on PATH")
    return found


def wait_for_port(port: int, head: subprocess.Popen[bytes], deadline: float) -> None:
    while time.monotonic() < deadline:
        if head.poll() is not None:
            raise SystemExit(f"error: the head node exited with status {head.returncode}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.5)
    raise SystemExit(f"error: the head's port {port} did not open in {STARTUP_SECONDS:.0f} s")


def wait_for_nodes(address: str, count: int, deadline: float) -> None:
    import ray

    ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        while time.monotonic() < deadline:
            alive = [n for n in ray.nodes() if n["Alive"]]
            if len(alive) >= count:
                return
            time.sleep(0.5)
        raise SystemExit(f"error: {count} Ray nodes did not join in {STARTUP_SECONDS:.0f} s")
    finally:
        ray.shutdown()


def other_processes() -> list[str]:
    """``pid: command line`` of every process in this PID namespace other than this one."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode().strip()
        except OSError:
            continue
        found.append(f"{entry.name}: {cmdline or '?'}")
    return found


def stop(process: subprocess.Popen[bytes]) -> None:
    """SIGTERM to ``process`` (by its id), SIGKILL if it has not exited in STOP_SECONDS."""
    if process.poll() is not None:
        return
    os.kill(process.pid, signal.SIGTERM)
    try:
        process.wait(timeout=STOP_SECONDS)
    except subprocess.TimeoutExpired:
        os.kill(process.pid, signal.SIGKILL)
        process.wait()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=6379, help="the head's GCS port")
    parser.add_argument("--head-cpus", type=int, default=2, help="CPUs the head node offers")
    parser.add_argument("--worker-cpus", type=int, default=1, help="CPUs the second node offers")
    parser.add_argument("commands", nargs="+", help="shell commands to run ({address}: the head)")
    args = parser.parse_args()
    if os.getpid() != 1:
        raise SystemExit("error: run this under unshare --net --pid --fork --mount-proc")
    subprocess.run([IP, "link", "set", "lo", "up"], check=True)
    address = f"127.0.0.1:{args.port}"
    ray = ray_executable()
    common = ["--block", "--disable-usage-stats", "--object-store-memory", str(200 * 2**20)]
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    # Ray's token authentication, with a token of this cluster's own (every node, driver and
    # worker reads it from the environment; nothing is written to ~/.ray).
    os.environ["RAY_AUTH_TOKEN"] = secrets.token_hex(32)
    nodes: list[subprocess.Popen[bytes]] = []
    status = 0
    # The session's files (logs, sockets) in a directory of this run's own, not /tmp/ray.
    temp_dir = tempfile.mkdtemp(prefix="ray-")
    try:
        nodes.append(
            subprocess.Popen(
                [ray, "start", "--head", "--port", str(args.port), "--include-dashboard=false"]
                + ["--num-cpus", str(args.head_cpus), "--temp-dir", temp_dir, *common]
            )
        )
        deadline = time.monotonic() + STARTUP_SECONDS
        wait_for_port(args.port, nodes[0], deadline)
        nodes.append(
            subprocess.Popen(
                [ray, "start", "--address", address, "--num-cpus", str(args.worker_cpus), *common]
            )
        )
        wait_for_nodes(address, 2, deadline)
        print(f"ray_cluster: two nodes up at {address}", flush=True)
        for command in args.commands:
            line = command.replace("{address}", address)
            print(f"ray_cluster: running {line}", flush=True)
            result = subprocess.run(shlex.split(line))
            if result.returncode != 0:
                print(f"ray_cluster: exit status {result.returncode}: {line}", flush=True)
                status = 1
                break
    finally:
        for node in reversed(nodes):
            stop(node)
        deadline = time.monotonic() + STOP_SECONDS
        while (left := other_processes()) and time.monotonic() < deadline:
            # Reap the nodes' children that were reparented to this process (pid 1).
            try:
                while os.waitpid(-1, os.WNOHANG)[0] > 0:
                    pass
            except ChildProcessError:
                pass
            time.sleep(0.5)
        if left:
            print("ray_cluster: processes left after stopping the nodes:", *left, sep="\n  ")
            for entry in left:
                try:
                    os.kill(int(entry.split(":", 1)[0]), signal.SIGKILL)
                except ProcessLookupError:
                    pass
            status = 1
        else:
            print("ray_cluster: both nodes stopped, no process left", flush=True)
        shutil.rmtree(temp_dir, ignore_errors=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
