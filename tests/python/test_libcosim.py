"""The packaged KobukiNavigator.fmu in a system-level co-simulation engine: libcosim of the
Open Simulation Platform, through libcosimpy."""

import math

from fmpy import read_model_description
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimManipulator import CosimManipulator
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

from packaged import geometry


def test_libcosim_loads_steps_and_drives_the_fmu_to_the_fig2_goal(fmu_path):
    vr = {v.name: v.valueReference for v in read_model_description(fmu_path).modelVariables}
    h = 0.05
    execution = CosimExecution.from_step_size(step_size=int(h * 1e9))
    nav = execution.add_local_slave(CosimLocalSlave(fmu_path=fmu_path, instance_name="navigator"))
    assert nav == 0 and execution.num_slaves() == 1
    names = {v.name.decode() for v in execution.slave_variables(nav)}
    assert {"wheel.left", "wheel.right", "status.code", "lidar.range[360]"} <= names
    execution.real_initial_value(nav, vr["goal.x"], 3.0)
    execution.real_initial_value(nav, vr["goal.y"], 3.0)
    execution.real_initial_value(nav, vr["goal.theta"], math.pi / 2)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)

    r, sep = geometry().wheel_radius_m, geometry().wheel_separation_m
    x = y = th = 0.0
    arrived = False
    for _ in range(int(60 / h)):
        manipulator.slave_real_values(nav, [vr["odom.x"], vr["odom.y"], vr["odom.theta"]], [x, y, th])
        assert execution.step()
        left, right = observer.last_real_values(nav, [vr["wheel.left"], vr["wheel.right"]])
        if observer.last_integer_values(nav, [vr["status.code"]])[0] == 1:
            arrived = True
            break
        v, w = r * (left + right) / 2, r * (right - left) / sep
        x += v * h * math.cos(th + w * h / 2)
        y += v * h * math.sin(th + w * h / 2)
        th = math.atan2(math.sin(th + w * h), math.cos(th + w * h))
    assert arrived, (x, y, th)
    assert math.hypot(x - 3.0, y - 3.0) < 0.05
