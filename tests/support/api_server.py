"""A real ``credalmap serve`` process on loopback, for the API tests.

Each server runs in its own process on a free port with its own data directory, so the
tests exercise exactly what ``make run`` runs: uvicorn, the lifespan, the store on disk.
"""

from __future__ import annotations

import os
import resource
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import httpx

from tests.support import ROOT

STARTUP_SECONDS = 60.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def cpu_seconds(pid: int) -> float:
    """CPU seconds (user and system) process ``pid`` has used so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Server:
    def __init__(self, data_dir: Path, *, sample: bool = False, watch_interval: float = 0.2,
                 env: dict[str, str] | None = None, options: Sequence[str] = (),
                 address_space: int | None = None) -> None:
        """``options``: more ``credalmap serve`` flags; ``address_space``: bytes of virtual
        memory the server process may map (``RLIMIT_AS``), None for no limit."""
        self.data_dir = data_dir
        self.sample = sample
        self.watch_interval = watch_interval
        self.env = env or {}
        self.options = list(options)
        self.address_space = address_space
        self.port = free_port()
        self.log_path = data_dir.parent / f"{data_dir.name}-server.log"
        self.process: subprocess.Popen[bytes] | None = None
        self.client = httpx.Client(base_url=self.url, timeout=30.0)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self) -> Server:
        command = [sys.executable, "-m", "api.cli", "serve", "--port", str(self.port),
                   "--data", str(self.data_dir), "--watch-interval", str(self.watch_interval),
                   "--log-level", "warning"]
        if not self.sample:
            command.append("--no-sample")
        command += self.options
        env = {k: v for k, v in os.environ.items() if not k.startswith("CREDALMAP_")}
        env.update(self.env)
        with self.log_path.open("ab") as log:
            self.process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                            env=env, cwd=ROOT,
                                            preexec_fn=self._limit_address_space)
        deadline = time.monotonic() + STARTUP_SECONDS
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"server exited with {self.process.returncode}:\n{self.log}")
            try:
                if self.client.get("/health").status_code == 200:
                    return self
            except httpx.TransportError:
                pass
            time.sleep(0.1)
        self.stop()
        raise RuntimeError(f"server did not answer /health in {STARTUP_SECONDS} s:\n{self.log}")

    def _limit_address_space(self) -> None:
        """Runs in the child before it execs the server."""
        if self.address_space is not None:
            resource.setrlimit(resource.RLIMIT_AS, (self.address_space, self.address_space))

    @property
    def log(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""

    @property
    def token(self) -> str:
        return (self.data_dir / "write-token").read_text().strip()

    def auth(self, token: str | None = None) -> dict[str, str]:
        return {"Authorization": f"Bearer {token or self.token}"}

    @property
    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def kill(self) -> None:
        """kill -9: no shutdown handler runs, as in a crash or power cut."""
        assert self.process is not None
        self.process.send_signal(signal.SIGKILL)
        self.process.wait(timeout=10)

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)

    def close(self) -> None:
        self.stop()
        self.client.close()

    def assert_no_server_errors(self) -> None:
        assert "internal error on" not in self.log, self.log


@contextmanager
def running(server: Server) -> Iterator[Server]:
    """The server started, then stopped; a server that logged an internal error fails."""
    server.start()
    try:
        yield server
    finally:
        server.close()
    server.assert_no_server_errors()
