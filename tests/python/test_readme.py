"""The README's client snippets, run as a user would paste them, against `morphsim serve`.

Each snippet is the fenced block after a `<!-- snippet: NAME -->` line in README.md.
The only change made to it is the ports: the fixture's server sends to its own free
port instead of 14550/14540, and the gRPC MAVSDK's mavsdk_server listens on a free port
instead of its default 50051 (the tests run in parallel). The gRPC MAVSDK runs as PyPI's `mavsdk-grpc`, which
imports beside MAVSDK 4 in the one venv setup-venv.sh makes.
"""

import re
import socket
import subprocess
import sys

from conftest import ROOT


def snippet(name):
    text = (ROOT / "README.md").read_text()
    m = re.search(rf"<!-- snippet: {re.escape(name)} -->\n```\w*\n(.*?)```", text, re.S)
    assert m, f"README.md has no snippet {name}"
    return m.group(1)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(python, code, server, timeout=60):
    code = code.replace("14550", str(server.out_port)).replace("14540", str(server.out_port))
    code = code.replace("System()", f"System(port={free_port()})")
    p = subprocess.run([str(python), "-c", code], capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    assert p.returncode == 0, f"snippet failed:\n{p.stdout}\n{p.stderr}\n{server.log()}"
    return p.stdout


def test_pymavlink_snippet(server):
    out = run(sys.executable, snippet("pymavlink"), server)
    assert "DO_CHANGE_ALTITUDE ACCEPTED" in out and "DO_SET_ACTUATOR ACCEPTED" in out, out


def test_mavsdk4_snippet(server):
    out = run(sys.executable, snippet("mavsdk4"), server)
    assert re.search(r"altitude 50\d\d\.\d m", out), out
    assert "morph commanded" in out, out


def test_mavsdk_grpc_snippet(server):
    out = run(sys.executable, snippet("mavsdk-grpc"), server, timeout=90)
    assert re.search(r"altitude 50\d\d\.\d m", out), out
    assert "morph commanded" in out, out
