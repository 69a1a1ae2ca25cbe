"""Shared fixtures: build and start `morphsim serve` on free loopback ports.

Every test gets its own server with its own `--listen` port and its own `--out`
port, so tests never collide with each other or with a ground station running on
the default ports. The server is stopped with SIGINT and must exit with status 0.
"""

import os
import re
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# Rust's debug formatting leaking into an operator's text: an enum variant with its
# payload (`Fallback(SlackedStateLimits)`), an Option or Result, a struct's fields.
DEBUG_FORMAT = re.compile(r"\b[A-Z][A-Za-z0-9]*\([A-Z][A-Za-z0-9]*\)|\b(?:Some|Ok|Err)\(|\w+ \{ \w+: ")


def statustexts_in_log(log: str):
    """Every STATUSTEXT the server sent, as its log records them."""
    return [line.split("statustext:", 1)[1].strip() for line in log.splitlines() if "statustext:" in line]


def _binary() -> Path:
    explicit = os.environ.get("MORPHSIM_BIN")
    if explicit:
        return Path(explicit)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "debug" / "morphsim"


@pytest.fixture(scope="session")
def morphsim_bin() -> Path:
    """The `morphsim` binary, built once per session unless MORPHSIM_BIN is given."""
    if not os.environ.get("MORPHSIM_BIN"):
        subprocess.run(
            ["cargo", "build", "--quiet", "--bin", "morphsim"], cwd=ROOT, check=True
        )
    path = _binary()
    assert path.exists(), f"no binary at {path}"
    return path


def free_udp_port() -> int:
    """A UDP port free right now on 127.0.0.1 (the kernel picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """A running `morphsim serve`: `out_port` is where it sends telemetry (the
    client listens there), `listen_port` is where it receives."""

    def __init__(self, binary: Path, extra_args, tmp_path: Path):
        self.out_port = free_udp_port()
        self.listen_port = free_udp_port()
        self.log_path = tmp_path / "morphsim-serve.log"
        self._log = open(self.log_path, "w")
        args = [
            str(binary),
            "serve",
            "--listen",
            f"127.0.0.1:{self.listen_port}",
            "--out",
            f"127.0.0.1:{self.out_port}",
            # TCP on an ephemeral port unless the test asks otherwise (never 5760).
            *([] if "--tcp" in extra_args else ["--tcp", "127.0.0.1:0"]),
            # No ArduPlane start-up wait unless the test asks for it.
            *([] if "--prearm-wait" in extra_args else ["--prearm-wait", "0"]),
            *extra_args,
        ]
        self.proc = subprocess.Popen(
            args, stdout=self._log, stderr=subprocess.STDOUT, cwd=tmp_path
        )

    @property
    def out_url_pymavlink(self) -> str:
        return f"udpin:127.0.0.1:{self.out_port}"

    def tcp_port(self, timeout=10.0) -> int:
        """The TCP port the server bound, read from its serving log line."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            m = re.search(r"tcp=127\.0\.0\.1:(\d+)", self.log())
            if m:
                return int(m.group(1))
            time.sleep(0.05)
        raise AssertionError(f"no TCP port in the log:\n{self.log()}")

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text()

    def stop(self) -> int:
        """SIGINT (Ctrl-C), then wait; returns the exit status."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
        return self.proc.returncode


@pytest.fixture
def start_server(morphsim_bin, tmp_path):
    """Factory: start_server(*extra_args) -> Server; every server is stopped and
    must exit 0 at teardown."""
    servers = []

    def start(*extra_args):
        server = Server(morphsim_bin, list(extra_args), tmp_path)
        servers.append(server)
        # Fail fast on bad arguments instead of timing out in the client.
        time.sleep(0.2)
        assert server.proc.poll() is None, server.log()
        return server

    yield start
    for server in servers:
        code = server.stop()
        assert code == 0, f"morphsim serve exited {code}:\n{server.log()}"
        # Every text every test flight sent reads as words, not as Rust's debug output.
        leaked = [t for t in statustexts_in_log(server.log_path.read_text()) if DEBUG_FORMAT.search(t)]
        assert not leaked, leaked


@pytest.fixture
def server(start_server):
    """A server at the default speed-up."""
    return start_server()
