"""BATTERY_STATUS, SYS_STATUS's battery fields and WIND, read by pymavlink the way a
ground station reads them, agree with each other and with the flight."""

import time

from pymavlink import mavutil

mav = mavutil.mavlink
UNKNOWN_MV = 65535


def connect(server, timeout=10):
    m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
    assert m.wait_heartbeat(timeout=timeout) is not None, "no heartbeat:\n" + server.log()
    return m


def set_param(m, name, value):
    m.mav.param_set_send(m.target_system, m.target_component, name.encode(), value, mav.MAV_PARAM_TYPE_REAL32)
    deadline = time.time() + 3
    while time.time() < deadline:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.3)
        if p is not None and p.param_id == name:
            return p.param_value
    raise AssertionError(f"no PARAM_VALUE for {name}")


def pack_voltage(b):
    """ArduPilot's convention without cell voltages: the pack's mV spread over the fields."""
    return sum(v for v in b.voltages if v != UNKNOWN_MV) / 1000.0


def test_battery_and_wind_messages_agree(start_server):
    server = start_server("--speedup", "20")
    m = connect(server)
    set_param(m, "SIM_WIND_SPD", 8.0)
    set_param(m, "SIM_WIND_DIR", 270.0)  # from the west
    assert set_param(m, "BATT_CAPACITY", 60000.0) == 60000.0
    seen = {}
    batteries = []
    deadline = time.time() + 5
    while time.time() < deadline and not (len(batteries) >= 3 and {"SYS_STATUS", "WIND"} <= seen.keys()):
        msg = m.recv_match(type=["BATTERY_STATUS", "SYS_STATUS", "WIND"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        seen[msg.get_type()] = msg
        if msg.get_type() == "BATTERY_STATUS":
            batteries.append(msg)
            # SYS_STATUS of the same moment (both are sent once a simulated second).
            seen["SYS_AT_BATTERY"] = seen.get("SYS_STATUS")
    assert len(batteries) >= 3 and "WIND" in seen, f"{seen.keys()} {len(batteries)}:\n{server.log()}"

    wind = seen["WIND"]
    # ArduPilot's WIND: where it blows from, in -180..180; horizontal speed; NED vertical.
    assert abs(wind.direction - (-90.0)) < 0.1 and abs(wind.speed - 8.0) < 1e-3 and wind.speed_z == 0.0, wind

    b = batteries[-1]
    volts, amps = pack_voltage(b), b.current_battery / 100.0
    # A 96-cell lithium-ion pack between its empty and full voltage, in cruise at the
    # paper's point: tens of kW.
    assert 96 * 3.3 < volts <= 96 * 4.2 + 1e-3, b
    assert 10e3 < volts * amps < 60e3, f"{volts:.1f} V x {amps:.1f} A"
    assert b.battery_function == mav.MAV_BATTERY_FUNCTION_PROPULSION and b.type == mav.MAV_BATTERY_TYPE_LION
    assert 0 < b.battery_remaining <= 100 and b.time_remaining > 0
    first = batteries[0]
    assert b.current_consumed >= first.current_consumed > 0 and b.energy_consumed > first.energy_consumed > 0
    # Energy and charge agree: hJ / (mAh x 3.6 / 1000 h) is the mean voltage, V.
    mean_v = b.energy_consumed * 100.0 / (b.current_consumed * 3.6)
    assert 96 * 3.3 < mean_v <= 96 * 4.2, mean_v
    # The time left at this current is the charge left over it.
    left_mah = 60000 - b.current_consumed
    assert abs(b.time_remaining - left_mah * 3.6 / amps) < 0.02 * b.time_remaining + 2, b

    s = seen["SYS_AT_BATTERY"] or seen["SYS_STATUS"]
    # SYS_STATUS's voltage field stops at 65.535 V: ArduPilot clamps it to UINT16_MAX,
    # the field's "not sent"; current and remaining are the same as BATTERY_STATUS's.
    assert s.voltage_battery == UNKNOWN_MV, s
    assert abs(s.current_battery - b.current_battery) <= 0.02 * b.current_battery + 5, (s, b)
    assert abs(s.battery_remaining - b.battery_remaining) <= 1, (s, b)
    assert s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY

    # A smaller pack: the same charge used is a larger share of it.
    set_param(m, "BATT_CAPACITY", 6000.0)
    deadline = time.time() + 3
    while time.time() < deadline:
        b2 = m.recv_match(type="BATTERY_STATUS", blocking=True, timeout=0.5)
        if b2 is not None and b2.current_consumed > b.current_consumed:
            expected = 100.0 * (1 - b2.current_consumed / 6000.0)
            assert abs(b2.battery_remaining - max(0.0, expected)) <= 1, (b2, expected)
            break
    else:
        raise AssertionError("no BATTERY_STATUS after BATT_CAPACITY changed")
    m.close()


def wait_text(m, start, timeout):
    """The first STATUSTEXT starting with `start` within `timeout` s, or None."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
        if t is not None and t.text.startswith(start):
            return t
    return None


def latest(m, kind, timeout=3):
    """The next `kind` message from the vehicle."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        msg = m.recv_match(type=kind, blocking=True, timeout=0.5)
        if msg is not None and msg.get_srcSystem() == m.target_system:
            return msg
    raise AssertionError(f"no {kind}")


def test_battery_failsafe_as_arduplane_low_warns_and_critical_returns(start_server):
    """ArduPlane's battery failsafe seen by a ground station (side-by-side part h):
    BATT_LOW_VOLT above the loaded voltage gives, BATT_LOW_TIMER (10 s) later, the
    WARNING "Battery 1 is low N.NNV used N mAh", the mode unchanged, HEARTBEAT
    CRITICAL, BATTERY_STATUS charge state LOW and SYS_STATUS's battery unhealthy; a
    charge left below BATT_CRT_MAH with BATT_FS_CRT_ACT 1 gives "critical", RTL and
    charge state CRITICAL."""
    server = start_server("--speedup", "20")
    m = connect(server)
    volts = pack_voltage(latest(m, "BATTERY_STATUS"))
    set_param(m, "BATT_LOW_VOLT", volts + 1.0)
    low = wait_text(m, "Battery 1 is low ", 5)
    assert low is not None and low.severity == mav.MAV_SEVERITY_WARNING, server.log()
    assert low.text.endswith(" mAh"), low.text
    b = latest(m, "BATTERY_STATUS")
    assert b.charge_state == mav.MAV_BATTERY_CHARGE_STATE_LOW, b
    hb = latest(m, "HEARTBEAT")
    assert hb.system_status == mav.MAV_STATE_CRITICAL and hb.custom_mode == 7, hb  # CRUISE stays
    s = latest(m, "SYS_STATUS")
    assert not s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY, s

    assert set_param(m, "BATT_FS_CRT_ACT", 1.0) == 1.0
    set_param(m, "BATT_CRT_MAH", 60000.0)
    critical = wait_text(m, "Battery 1 is critical ", 5)
    assert critical is not None, server.log()
    deadline = time.time() + 5
    while latest(m, "HEARTBEAT").custom_mode != 11:  # RTL
        assert time.time() < deadline, "no RTL"
    assert latest(m, "BATTERY_STATUS").charge_state == mav.MAV_BATTERY_CHARGE_STATE_CRITICAL
    m.close()


def test_batt_monitor_off_and_voltage_only_as_arduplane_sends_them(start_server):
    """ArduPilot's GCS_MAVLINK with BATT_MONITOR 0: no BATTERY_STATUS, SYS_STATUS's
    battery present but neither enabled nor healthy, 0 mV, current and charge left -1;
    with 3 (voltage only) BATTERY_STATUS carries the voltage and -1 for what needs the
    current, and SYS_STATUS the voltage with current and charge -1."""
    server = start_server("--speedup", "10")
    m = connect(server)
    battery = mav.MAV_SYS_STATUS_SENSOR_BATTERY
    assert set_param(m, "BATT_MONITOR", 0) == 0
    latest(m, "SYS_STATUS")  # one sent before the change may be in flight
    status = latest(m, "SYS_STATUS")
    assert status.onboard_control_sensors_present & battery
    assert not status.onboard_control_sensors_enabled & battery
    assert not status.onboard_control_sensors_health & battery
    assert (status.voltage_battery, status.current_battery, status.battery_remaining) == (0, -1, -1), status
    assert m.recv_match(type="BATTERY_STATUS", blocking=True, timeout=2.5) is None
    assert set_param(m, "BATT_MONITOR", 3) == 3
    b = latest(m, "BATTERY_STATUS")
    assert pack_voltage(b) > 0 and (b.current_battery, b.current_consumed, b.energy_consumed, b.battery_remaining) == (-1, -1, -1, -1), b
    latest(m, "SYS_STATUS")
    status = latest(m, "SYS_STATUS")
    assert status.onboard_control_sensors_enabled & battery and status.onboard_control_sensors_health & battery
    assert status.voltage_battery > 0 and (status.current_battery, status.battery_remaining) == (-1, -1), status
