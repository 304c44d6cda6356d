"""The law on real machines: a sensed-bearing controller, actuator limits, the Robotarium, export.

* :mod:`.controller` - bearings (no range) -> unicycle commands; actuator limits that keep the
  curvature; the sampled controller with the line-of-sight rate from successive bearings.
* :mod:`.robotarium` - designs that fit the Robotarium's arena and wheels; the adapter.
* :mod:`.export` - a script and a numpy-only controller file for the testbed.
* robot runs and robustness sweeps (bearing noise, delay, sample and hold, unequal speeds, a
  moving or jumping beacon), on a discrete-time unicycle simulator with exact arcs.
"""

from .controller import (
    ActuatorLimits,
    BeaconController,
    Bearings,
    Commands,
    ControllerMemory,
    Saturation,
    SaturationStats,
    sense_bearings,
    steering_from_bearings,
    steering_from_poses,
    unicycle_commands,
)
from .disturbances import BeaconMotion, Disturbances
from .export import export_robotarium, robotarium_design
from .robotarium import (
    ROBOTARIUM,
    RobotariumAdapter,
    RobotariumRun,
    RobotariumSpec,
    design_for_robotarium,
    fit_to_arena,
    make_robotarium,
    run_robotarium,
)
from .robustness import (
    DISTURBANCE_KINDS,
    DisturbanceKind,
    RobustnessResult,
    parse_levels,
    robustness_sweep,
    scenario_disturbances,
    scenario_sweep,
)
from .unicycle import RobotRun, arc_step, simulate_robots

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
