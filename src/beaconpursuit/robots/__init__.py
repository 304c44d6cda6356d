"""The law on real machines: a sensed-bearing controller, actuator limits, the Robotarium, export.

* :mod:`.controller` - bearings (no range) -> unicycle commands; actuator limits that keep the
  curvature; the sampled controller with the line-of-sight rate from successive bearings.
* :mod:`.robotarium` - designs that fit the Robotarium's arena and wheels; the adapter.
* :mod:`.export` - a script and a numpy-only controller file for the testbed.
* robot runs and robustness sweeps (bearing noise, delay, sample and hold, unequal speeds, a
  moving or jumping beacon), on a discrete-time unicycle simulator with exact arcs.
"""

from ._disturbances import BeaconMotion as BeaconMotion
from ._disturbances import Disturbances as Disturbances
from ._robustness import DISTURBANCE_KINDS as DISTURBANCE_KINDS
from ._robustness import DisturbanceKind as DisturbanceKind
from ._robustness import RobustnessResult as RobustnessResult
from ._robustness import parse_levels as parse_levels
from ._robustness import robustness_sweep as robustness_sweep
from ._robustness import scenario_disturbances as scenario_disturbances
from ._robustness import scenario_sweep as scenario_sweep
from ._unicycle import RobotRun as RobotRun
from ._unicycle import arc_step as arc_step
from ._unicycle import simulate_robots as simulate_robots
from .controller import ActuatorLimits as ActuatorLimits
from .controller import BeaconController as BeaconController
from .controller import Bearings as Bearings
from .controller import Commands as Commands
from .controller import ControllerMemory as ControllerMemory
from .controller import Saturation as Saturation
from .controller import SaturationStats as SaturationStats
from .controller import sense_bearings as sense_bearings
from .controller import steering_from_bearings as steering_from_bearings
from .controller import steering_from_poses as steering_from_poses
from .controller import unicycle_commands as unicycle_commands
from .export import export_robotarium as export_robotarium
from .export import robotarium_design as robotarium_design
from .robotarium import ROBOTARIUM as ROBOTARIUM
from .robotarium import RobotariumAdapter as RobotariumAdapter
from .robotarium import RobotariumRun as RobotariumRun
from .robotarium import RobotariumSpec as RobotariumSpec
from .robotarium import design_for_robotarium as design_for_robotarium
from .robotarium import fit_to_arena as fit_to_arena
from .robotarium import make_robotarium as make_robotarium
from .robotarium import run_robotarium as run_robotarium

__all__ = [
    "DISTURBANCE_KINDS",
    "ROBOTARIUM",
    "ActuatorLimits",
    "BeaconController",
    "BeaconMotion",
    "Bearings",
    "Commands",
    "ControllerMemory",
    "DisturbanceKind",
    "Disturbances",
    "RobotRun",
    "RobotariumAdapter",
    "RobotariumRun",
    "RobotariumSpec",
    "RobustnessResult",
    "Saturation",
    "SaturationStats",
    "arc_step",
    "design_for_robotarium",
    "export_robotarium",
    "fit_to_arena",
    "make_robotarium",
    "parse_levels",
    "robotarium_design",
    "robustness_sweep",
    "run_robotarium",
    "scenario_disturbances",
    "scenario_sweep",
    "sense_bearings",
    "simulate_robots",
    "steering_from_bearings",
    "steering_from_poses",
    "unicycle_commands",
]
