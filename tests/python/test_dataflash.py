"""DataFlash logs as ArduPilot keeps them: `serve` writes `logs/0000000N.BIN`, lists and
sends them over MAVLink (LOG_REQUEST_LIST / LOG_REQUEST_DATA), and pymavlink's DFReader
and mavlogdump.py read the downloaded file; a headless `fly` writes one per controller."""

import subprocess
import sys
import time

from pymavlink import DFReader, mavutil

from conftest import ROOT
from test_missions import circuit_int, upload
from test_pymavlink import connect

mav = mavutil.mavlink
LOGGED = {"FMT", "PARM", "MSG", "MODE", "CMD", "ATT", "CTUN", "NTUN", "GPS", "BAT", "MRPH"}


def log_list(m, timeout=5):
    m.mav.log_request_list_send(m.target_system, m.target_component, 0, 0xFFFF)
    entries = {}
    deadline = time.time() + timeout
    while time.time() < deadline:
        e = m.recv_match(type="LOG_ENTRY", blocking=True, timeout=1)
        if e is None:
            # As MAVProxy's `log list`, ask again after a second of silence (UDP).
            m.mav.log_request_list_send(m.target_system, m.target_component, 0, 0xFFFF)
            continue
        if e.num_logs == 0:
            return {}
        entries[e.id] = e
        if len(entries) == e.num_logs:
            return entries
    raise AssertionError(f"LOG_ENTRY: {entries}")


def log_download(m, log_id, size, timeout=30):
    m.mav.log_request_data_send(m.target_system, m.target_component, log_id, 0, size)
    data = bytearray(size)
    got = set()
    deadline = time.time() + timeout
    while len(got) < (size + 89) // 90 and time.time() < deadline:
        d = m.recv_match(type="LOG_DATA", blocking=True, timeout=1)
        if d is None or d.id != log_id:
            continue
        data[d.ofs:d.ofs + d.count] = bytes(d.data[:d.count])
        got.add(d.ofs)
    m.mav.log_request_end_send(m.target_system, m.target_component)
    assert len(got) == (size + 89) // 90, f"{len(got)} chunks of {(size + 89) // 90}"
    return bytes(data)


def types_in(path):
    log = DFReader.DFReader_binary(str(path))
    types = {}
    while (msg := log.recv_msg()) is not None:
        types[msg.get_type()] = msg
    return types


def test_a_served_flight_log_is_listed_downloaded_and_read_by_dfreader(start_server, tmp_path):
    server = start_server("--start", "ground", "--speedup", "5")
    m = connect(server)
    assert upload(m, circuit_int(m))[0] == mav.MAV_MISSION_ACCEPTED
    m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    time.sleep(1.5)
    entries = log_list(m)
    assert list(entries) == [1], entries
    data = log_download(m, 1, entries[1].size)
    path = tmp_path / "downloaded.BIN"
    path.write_bytes(data)
    assert data == (tmp_path / "logs" / "00000001.BIN").read_bytes()[:len(data)]
    types = types_in(path)
    assert LOGGED <= set(types), sorted(types)
    assert abs(types["GPS"].Lat - 47.397742) < 0.01 and types["GPS"].Status == 3
    assert types["CMD"].CTot == 6
    dump = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", "MSG", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0 and "Throttle armed" in dump.stdout, dump.stdout + dump.stderr
    # Another run writes the next log; LOG_ERASE leaves only the one being written.
    m.close()
    assert server.stop() == 0
    server = start_server("--speedup", "5")
    m = connect(server)
    assert sorted(log_list(m)) == [1, 2]
    m.mav.log_erase_send(m.target_system, m.target_component)
    time.sleep(0.5)
    assert sorted(log_list(m)) == [2]
    m.close()


def test_fly_writes_a_log_per_controller(morphsim_bin, tmp_path):
    out = tmp_path / "out"
    run = subprocess.run([str(morphsim_bin), "fly", str(ROOT / "missions" / "examples" / "takeoff.toml"),
                          "--controller", "mpc", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode in (0, 1), run.stderr
    types = types_in(out / "flight-mpc.BIN")
    assert {"FMT", "MSG", "ATT", "CTUN", "NTUN", "GPS", "MRPH"} <= set(types), sorted(types)
    assert types["CTUN"].As > 20


def test_mavsdk_log_files_download_as_its_logfile_download_example(start_server, tmp_path):
    import asyncio

    from mavsdk.asyncio.plugins.log_files import LogFilesAsync
    from test_mavsdk import session

    server = start_server("--speedup", "5")
    time.sleep(1.0)

    async def main():
        mavsdk, system = await session(server)
        try:
            log_files = LogFilesAsync(system)
            entries = await asyncio.wait_for(log_files.get_entries(), 15)
            assert len(entries) == 1, entries
            entry = entries[-1]
            path = tmp_path / "mavsdk.BIN"
            async for _result, _progress in log_files.download_log_file(entry, str(path)):
                pass
            return entry, path
        finally:
            mavsdk.destroy()

    entry, path = asyncio.run(asyncio.wait_for(main(), 60))
    assert path.stat().st_size == entry.size_bytes
    assert {"FMT", "PARM", "ATT", "GPS", "MRPH"} <= set(types_in(path))


def test_mavproxy_log_list_and_log_download_latest_read_by_mavlogdump(start_server, tmp_path):
    """MAVProxy's `log list` and `log download latest` (what MAVExplorer users run to
    fetch a log), then mavlogdump.py reads the file."""
    from pathlib import Path

    from test_mavproxy import Console

    server = start_server("--speedup", "5")
    time.sleep(1.0)
    mavproxy = Path(sys.executable).parent / "mavproxy.py"
    console = Console([sys.executable, str(mavproxy), f"--master=udpin:127.0.0.1:{server.out_port}", "--nowait"],
                      cwd=tmp_path)
    path = tmp_path / "latest.BIN"
    try:
        assert console.wait_for("online system 1", 20), console.output
        console.send("log list")
        assert console.wait_for(r"Log 1 +numLogs 1 lastLog 1 size \d+", 20), console.output
        console.send(f"log download latest {path}")
        assert console.wait_for(r"Finished downloading", 60), console.output
    finally:
        console.close()
    assert {"FMT", "PARM", "ATT", "GPS", "MRPH"} <= set(types_in(path))
    dump = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", "PARM", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0 and "CTRL_TYPE" in dump.stdout, dump.stdout[-2000:] + dump.stderr
