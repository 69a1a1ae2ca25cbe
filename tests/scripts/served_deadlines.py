#!/usr/bin/env python3
"""Flies a scenario served at a speed-up with the tube MPC (CTRL_TYPE = 2, from a
--params file) in AUTO for a wall-clock duration, then prints the run summary's
deadline numbers and the STATUSTEXTs seen (which tell the controller flown and the
refits). No MAVLink library: one SET_MODE frame is built by hand, STATUSTEXT is
read from its wire layout.

usage: served_deadlines.py SCENARIO SECONDS [SPEEDUP]   (run from the workspace root,
after `cargo build --release`)
"""
import json, os, signal, socket, struct, subprocess, sys, tempfile, threading, time

AUTO = 10  # ArduPlane custom mode
SET_MODE_ID, SET_MODE_CRC_EXTRA = 11, 89


def x25(data, crc=0xFFFF):
    for b in data:
        t = (b ^ crc) & 0xFF
        t = (t ^ (t << 4)) & 0xFF
        crc = ((crc >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4)) & 0xFFFF
    return crc


def set_mode_frame(custom_mode, seq=0):
    payload = struct.pack("<IBB", custom_mode, 1, 1)  # target system 1, custom mode enabled
    header = struct.pack("<BBBBBB", len(payload), 0, 0, seq, 255, 190) + SET_MODE_ID.to_bytes(3, "little")
    crc = x25(bytes([SET_MODE_CRC_EXTRA]), x25(header + payload))
    return b"\xfd" + header + payload + struct.pack("<H", crc)


STATUSTEXT_ID = 253


def collect_statustext(sock, texts, stop):
    sock.settimeout(0.2)
    while not stop.is_set():
        try:
            data, _ = sock.recvfrom(4096)
        except socket.timeout:
            continue
        i = 0
        while i + 12 <= len(data):
            if data[i] != 0xFD:
                i += 1
                continue
            n, incompat = data[i + 1], data[i + 2]
            msgid = int.from_bytes(data[i + 7:i + 10], "little")
            end = i + 10 + n + 2 + (13 if incompat & 1 else 0)
            if msgid == STATUSTEXT_ID:
                payload = data[i + 10:i + 10 + n].ljust(51, b"\0")
                texts.append(payload[1:51].split(b"\0")[0].decode("ascii", "replace"))
            i = end


def main():
    scenario, seconds = sys.argv[1], float(sys.argv[2])
    speedup = sys.argv[3] if len(sys.argv) > 3 else "1"
    tmp = tempfile.mkdtemp()
    params, summary = os.path.join(tmp, "tube.parm"), os.path.join(tmp, "summary.json")
    with open(params, "w") as f:
        f.write("CTRL_TYPE 2\n")
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client.bind(("127.0.0.1", 0))
    listen = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listen.bind(("127.0.0.1", 0))
    port = listen.getsockname()[1]
    listen.close()
    serve = subprocess.Popen(
        ["target/release/morphsim", "serve", "--scenario", scenario, "--speedup", speedup, "--params", params,
         "--summary", summary, "--listen", f"127.0.0.1:{port}", "--tcp", "127.0.0.1:0", "--out", f"127.0.0.1:{client.getsockname()[1]}"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    texts, stop = [], threading.Event()
    reader = threading.Thread(target=collect_statustext, args=(client, texts, stop))
    reader.start()
    time.sleep(2.0)
    for i in range(3):
        client.sendto(set_mode_frame(AUTO, i), ("127.0.0.1", port))
        time.sleep(0.2)
    time.sleep(seconds)
    serve.send_signal(signal.SIGTERM)
    serve.wait(timeout=30)
    stop.set()
    reader.join()
    with open(summary) as f:
        s = json.load(f)
    keep = ["wall_s", "sim_s", "speedup", "commands_accepted", "controller_fallbacks", "deadline_misses"]
    print(json.dumps({k: s[k] for k in keep}))
    for t in texts:
        if not t.startswith("SIM faults"):
            print("STATUSTEXT", t)


if __name__ == "__main__":
    main()
