"""MAVProxy driven through its stdin console, as a user at a terminal would.

MAVProxy's exit status is always 1 here (its console ends on EOF), so the test judges
by what it prints.
"""

import math
import re
import subprocess
import sys
import threading
import time
from pathlib import Path


class Console:
    def __init__(self, args, cwd):
        self.proc = subprocess.Popen(
            args,
            cwd=cwd,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.output = ""
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.proc.stdout:
            with self._lock:
                self.output += line

    def wait_for(self, pattern, timeout):
        """Waits until the output matches the regular expression `pattern`."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            with self._lock:
                if re.search(pattern, self.output):
                    return True
            time.sleep(0.1)
        return False

    def send(self, line):
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def close(self):
        try:
            self.send("exit")
            self.proc.stdin.close()
        except (BrokenPipeError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def test_mavproxy_connects_loads_params_changes_mode(server, tmp_path):
    mavproxy = Path(sys.executable).parent / "mavproxy.py"
    console = Console(
        [sys.executable, str(mavproxy), f"--master=udpin:127.0.0.1:{server.out_port}", "--nowait"],
        cwd=tmp_path,
    )
    try:
        assert console.wait_for("online system 1", 20), console.output
        # The FTP NAK makes MAVProxy fall back to the parameter list at once.
        assert console.wait_for(r"Received \d+ parameters", 30), console.output
        console.send("mode GUIDED")
        assert console.wait_for("Got COMMAND_ACK: DO_SET_MODE: ACCEPTED", 10), console.output
        assert console.wait_for("GUIDED>", 10), console.output
        console.send("param set MORPH_RATE 0.05")
        # `param show` reads MAVProxy's cache, updated when the PARAM_VALUE arrives.
        for _ in range(20):
            console.send("param show MORPH_RATE")
            if console.wait_for(r"MORPH_RATE\s+0\.05", 0.5):
                break
        assert console.wait_for(r"MORPH_RATE\s+0\.05", 1), console.output
    finally:
        console.close()


def test_mavproxy_wp_load_and_list(server, tmp_path):
    """MAVProxy's `wp` module: upload the example WPL file, then download it again."""
    mavproxy = Path(sys.executable).parent / "mavproxy.py"
    mission = Path(__file__).resolve().parents[2] / "missions" / "examples" / "rectangle.waypoints"
    console = Console(
        [sys.executable, str(mavproxy), f"--master=udpin:127.0.0.1:{server.out_port}", "--nowait"],
        cwd=tmp_path,
    )
    try:
        assert console.wait_for("online system 1", 20), console.output
        console.send(f"wp load {mission}")
        # The vehicle's STATUSTEXT after the accepted upload, as ArduPlane's.
        assert console.wait_for("Flight plan received", 20), console.output
        console.send("wp list")
        assert console.wait_for(r"Saved 9 waypoints", 20), console.output
        # `wp save` writes what it downloaded: the file's items as loaded (home aside,
        # which is the vehicle's), relative altitudes relative.
        saved = tmp_path / "saved.waypoints"
        console.send(f"wp save {saved}")
        assert console.wait_for(f"Saved 9 waypoints to {saved}", 20), console.output
        def rows(path):
            lines = path.read_text().splitlines()[2:]
            return [[float(v) for v in line.split("\t")[2:11]] for line in lines]
        def same(a, b):
            return all((math.isnan(x) and math.isnan(y)) or math.isclose(x, y, abs_tol=1e-6) for x, y in zip(a, b))
        sent, got = rows(mission), rows(saved)
        assert len(sent) == len(got) == 8
        for i, (a, b) in enumerate(zip(sent, got)):
            assert same(a, b), (i + 1, a, b)
    finally:
        console.close()
