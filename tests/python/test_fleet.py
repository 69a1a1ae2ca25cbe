"""A fleet as PX4 runs one: three `serve --instance I` at once, all sending to one
ground-station socket, told apart by system id (1 + I), each answering and obeying
the commands addressed to it alone."""

import socket
import subprocess
import time

from pymavlink import mavutil

mav = mavutil.mavlink


def test_three_instances_fly_at_once_seen_by_one_ground_station_socket(morphsim_bin, tmp_path):
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    gcs.settimeout(0.5)
    port = gcs.getsockname()[1]
    servers = [
        subprocess.Popen(
            [str(morphsim_bin), "serve", "--instance", str(i), "--speedup", "10", "--out", f"127.0.0.1:{port}",
             "--listen", "127.0.0.1:0", "--tcp", "none"],
            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )
        for i in range(3)
    ]
    link = mav.MAVLink(None, srcSystem=255, srcComponent=190)
    seen, acks, altitude = {}, {}, {}

    def receive(seconds):
        deadline = time.time() + seconds
        while time.time() < deadline:
            try:
                data, addr = gcs.recvfrom(4096)
            except socket.timeout:
                continue
            for m in link.parse_buffer(data) or []:
                sysid = m.get_srcSystem()
                if m.get_type() == "HEARTBEAT":
                    seen[sysid] = addr
                elif m.get_type() == "COMMAND_ACK":
                    acks[sysid] = m.result
                elif m.get_type() == "GLOBAL_POSITION_INT":
                    altitude[sysid] = m.alt / 1000.0

    try:
        deadline = time.time() + 20
        while set(seen) != {1, 2, 3}:
            assert time.time() < deadline, f"heard {sorted(seen)}"
            receive(0.5)
        assert len(set(seen.values())) == 3, "each instance sends from its own port"
        # Vehicle 1 descends, 2 holds, 3 climbs: each obeys its own command only.
        for sysid, target_m in [(1, 4950.0), (3, 5050.0)]:
            msg = link.command_long_encode(sysid, 1, mav.MAV_CMD_DO_CHANGE_ALTITUDE, 0, target_m, mav.MAV_FRAME_GLOBAL, 0, 0, 0, 0, 0)
            gcs.sendto(msg.pack(link), seen[sysid])
        receive(3.0)
        assert acks == {1: mav.MAV_RESULT_ACCEPTED, 3: mav.MAV_RESULT_ACCEPTED}, acks
        receive(3.0)
        assert altitude[1] < 4990.0 and abs(altitude[2] - 5000.0) < 2.0 and altitude[3] > 5010.0, altitude
    finally:
        for s in servers:
            s.terminate()
        for s in servers:
            s.wait(timeout=10)
        gcs.close()


def test_an_instance_above_the_last_free_sysid_is_refused(morphsim_bin, tmp_path):
    out = subprocess.run([str(morphsim_bin), "serve", "--instance", "254", "--listen", "127.0.0.1:0", "--tcp", "none"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=30)
    assert out.returncode == 2, out.stderr
    assert "--instance 254 would be system id 255; ids above 254 are not free" in out.stderr, out.stderr


def test_the_port_convention_one_ground_station_port_an_api_port_each(morphsim_bin, tmp_path):
    for instance, outs in [(1, "127.0.0.1:14550,127.0.0.1:14541"), (12, "127.0.0.1:14550")]:
        s = subprocess.Popen([str(morphsim_bin), "serve", "--instance", str(instance), "--listen", "127.0.0.1:0",
                              "--tcp", "none", "--logs", "none"], cwd=tmp_path, stderr=subprocess.PIPE, text=True)
        try:
            line = s.stderr.readline()
            while "morphsim serving MAVLink" not in line:
                assert line, "serve ended before serving"
                line = s.stderr.readline()
            assert f"outs={outs} " in line and f"sysid={instance + 1} " in line, line
        finally:
            s.terminate()
            s.wait(timeout=10)
