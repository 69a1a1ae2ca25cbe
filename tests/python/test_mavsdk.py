"""MAVSDK-Python 4.x (the native binding, no mavsdk_server) against `morphsim serve`."""

import asyncio
import math

import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.action import ActionError
from mavsdk.plugins.param import ParamError, ParamResult


async def first_value(gen, timeout, pred=lambda x: True):
    async def run():
        async for x in gen:
            if pred(x):
                return x

    return await asyncio.wait_for(run(), timeout)


async def session(server):
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    mavsdk = Mavsdk(config)
    await mavsdk.add_any_connection(f"udpin://127.0.0.1:{server.out_port}")
    system = await mavsdk.first_autopilot(timeout_s=10.0)
    assert system is not None, "MAVSDK found no autopilot:\n" + server.log()
    return mavsdk, system


def test_mavsdk_connect_health_telemetry_arm_speed_params(server):
    async def main():
        mavsdk, system = await session(server)
        try:
            telemetry = TelemetryAsync(system)
            action = ActionAsync(system)
            param = ParamAsync(system)

            assert await first_value(telemetry.subscribe_health_all_ok(), 15, bool)

            pos = await first_value(telemetry.subscribe_position(), 10)
            assert abs(pos.absolute_altitude_m - 5000.0) < 5.0
            assert abs(pos.latitude_deg - 47.397742) < 0.1
            att = await first_value(telemetry.subscribe_attitude_euler(), 10)
            assert math.isfinite(att.pitch_deg) and 0.0 < att.pitch_deg < 15.0
            assert await first_value(telemetry.subscribe_armed(), 10)

            await action.arm()
            # MAVSDK sends DO_CHANGE_SPEED with speed type 1 (ground speed).
            await action.set_current_speed(45.0)
            with pytest.raises(ActionError):
                await action.takeoff()

            rate = await param.get_param_float("MORPH_RATE")
            assert math.isclose(rate, 1.0 / 30.0, rel_tol=1e-5)
            await param.set_param_float("MORPH_RATE", 0.05)
            assert math.isclose(await param.get_param_float("MORPH_RATE"), 0.05, rel_tol=1e-6)
            assert await param.get_param_int("CTRL_TYPE") == 0
            # Refusals come back at once as the parameter protocol's errors, not timeouts.
            with pytest.raises(ParamError) as refused:
                await param.set_param_float("AIRSPEED_CRUISE", 500.0)
            assert refused.value.result == ParamResult.VALUE_OUT_OF_RANGE
            with pytest.raises(ParamError) as refused:
                await param.set_param_float("ARSPD_CRUISE", 42.0)
            assert refused.value.result == ParamResult.DOES_NOT_EXIST
            assert math.isclose(await param.get_param_float("AIRSPEED_CRUISE"), 40.0, rel_tol=1e-6)

            # Under the ArduPilot identity set_actuator is DO_SET_SERVO(index, value):
            # the morph servo (MORPH_SERVO_CH = 9) at 2000 us commands xi = 1.
            await action.set_actuator(9, 2000.0)
            assert await param.get_param_float("MORPH_XI") == 1.0
        finally:
            mavsdk.destroy()

    asyncio.run(main())
