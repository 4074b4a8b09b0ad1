"""Navigator and plant co-simulated by libcosim (the Open Simulation Platform's engine)
from the shipped system structure file, target/fmu/KobukiNavigation/OspSystemStructure.xml:
the robot reaches the paper's Fig. 4 goal (4, 0) past two boxes, without collision."""

import math
import pathlib
import xml.etree.ElementTree as ET

from fmpy import read_model_description
from fmpy.validation import validate_fmu
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver


def test_plant_fmu_validates(fmu_path):
    plant = pathlib.Path(fmu_path).with_name("KobukiPlant.fmu")
    assert validate_fmu(str(plant)) == []
    names = {v.name for v in read_model_description(str(plant)).modelVariables}
    assert {"wheel.left", "wheel.right", "odom.x", "odom.y", "odom.theta", "lidar.range[360]",
            "pose.x", "pose.y", "pose.theta", "collision", "clearance"} <= names


def test_system_file_connects_name_to_name(fmu_path):
    system = pathlib.Path(fmu_path).parent / "KobukiNavigation" / "OspSystemStructure.xml"
    ns = {"osp": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
    root = ET.parse(system).getroot()
    pairs = [[(v.get("simulator"), v.get("name")) for v in c.findall("osp:Variable", ns)]
             for c in root.find("osp:Connections", ns)]
    assert all(a[1] == b[1] for a, b in pairs)
    assert len(pairs) == 3 + 360 + 2


def test_libcosim_runs_the_system_to_the_fig4_goal(fmu_path):
    log_output_level(CosimLogLevel.WARNING)
    folder = pathlib.Path(fmu_path).parent / "KobukiNavigation"
    execution = CosimExecution.from_osp_config_file(str(folder))
    assert execution.num_slaves() == 2
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    pv = {v.name: v.valueReference for v in read_model_description(str(folder / "KobukiPlant.fmu")).modelVariables}
    nv = {v.name: v.valueReference for v in read_model_description(str(folder / "KobukiNavigator.fmu")).modelVariables}
    plant = execution.slave_index_from_instance_name("plant")
    nav = execution.slave_index_from_instance_name("navigator")
    reached = False
    min_clearance = math.inf
    for _ in range(int(60 / 0.05)):
        assert execution.step()
        x, y, clearance = observer.last_real_values(plant, [pv["pose.x"], pv["pose.y"], pv["clearance"]])
        assert not observer.last_boolean_values(plant, [pv["collision"]])[0], (x, y)
        # Driving, arrived, or escaping (the planner takes the detours round the boxes).
        assert observer.last_integer_values(nav, [nv["status.code"]])[0] in (0, 1, 4)
        min_clearance = min(min_clearance, clearance)
        if math.hypot(x - 4.0, y) < 0.1:
            reached = True
            break
    assert reached, (x, y)
    assert min_clearance > 0.1
