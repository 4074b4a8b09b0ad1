"""Where the packaged FMUs are, and the Kobuki's geometry, read from the navigator FMU's own
modelDescription.xml: one place for the facts the tests use, none typed again.

The README's test command packages the FMUs into target/fmu first; `KOBUKI_NAVIGATOR_FMU`
names another navigator FMU.
"""

import functools
import os
import pathlib
from dataclasses import dataclass

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"
NAVIGATOR = pathlib.Path(os.environ.get("KOBUKI_NAVIGATOR_FMU", FMU_DIR / "KobukiNavigator.fmu"))
PLANT = FMU_DIR / "KobukiPlant.fmu"
FMI3_DIR = FMU_DIR / "fmi3"
NAVIGATOR3 = FMI3_DIR / "KobukiNavigator.fmu"
PLANT3 = FMI3_DIR / "KobukiPlant.fmu"
SYSTEM_DIR = FMU_DIR / "KobukiNavigation"
SSP = FMU_DIR / "KobukiNavigation.ssp"


@functools.cache
def start_values(path=NAVIGATOR) -> dict:
    """Every variable's start value in the FMU at `path`, by name (Real ones as floats)."""
    from fmpy import read_model_description

    return {v.name: float(v.start) for v in read_model_description(str(path)).modelVariables
            if v.start is not None and v.type in ("Real", "Float64")}


@dataclass(frozen=True)
class Geometry:
    """The Kobuki's geometry, as the navigator FMU's parameters declare it (m)."""

    wheel_radius_m: float
    wheel_separation_m: float
    body_radius_m: float

    @property
    def half_track_m(self) -> float:
        """Half the wheel separation (m)."""
        return self.wheel_separation_m / 2


@functools.cache
def geometry() -> Geometry:
    """The geometry of the packaged navigator FMU's defaults."""
    s = start_values(NAVIGATOR)
    return Geometry(s["robot.wheel_radius"], s["robot.wheel_separation"], s["robot.radius"])
