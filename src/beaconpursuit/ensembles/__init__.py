"""Ensembles of runs: the table of contents.

* :mod:`.spec` - a sweep: parameter grids x replicates, and the seed of every run.
* :mod:`.setups` - the law setup of a sweep as data, and the axes over it (beacon_speed).
* :mod:`.run` - running a sweep (here or on Dask), reading it back, basins of one point.
* :mod:`.chunks` - one chunk of runs: simulate and classify.
* :mod:`.distributed` - the Dask scheduler and its workers.
* :mod:`.classify` - labelled outcomes of runs (periodic ones named by their orbit);
  :mod:`.signals` the compiled signals behind them, :mod:`.beacon_frame` those of any graph
  and beacons (each agent's own beacon frame).
* :mod:`.results` - the dataset of a sweep, with Wilson score intervals.
"""

from .chunks import RESULT_FIELDS
from .classify import (
    LABELS,
    BatchOutcome,
    ClassifyOptions,
    NamedOrbit,
    OrbitNames,
    Outcome,
    classify_batch,
    label_code,
    name_orbits,
    orbits_apply,
)
from .distributed import check_scheduler
from .results import PENDING, wilson_interval, with_orbit_names
from .run import (
    BasinResult,
    SweepProgress,
    SweepRun,
    basins,
    read_sweep,
    run_sweep,
    sweep_layout,
    sweep_to_netcdf,
)
from .setups import SETUP_AXES, setup_from_table, setup_to_table, with_beacon_speed
from .spec import (
    DEFAULT_CHUNK_SIZE,
    SWEEP_AXES,
    SWEEP_METHODS,
    SWEEP_PARAMETERS,
    SweepSpec,
    run_seed,
)

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "LABELS",
    "PENDING",
    "RESULT_FIELDS",
    "SETUP_AXES",
    "SWEEP_AXES",
    "SWEEP_METHODS",
    "SWEEP_PARAMETERS",
    "BasinResult",
    "BatchOutcome",
    "ClassifyOptions",
    "NamedOrbit",
    "OrbitNames",
    "Outcome",
    "SweepProgress",
    "SweepRun",
    "SweepSpec",
    "basins",
    "check_scheduler",
    "classify",
    "classify_batch",
    "label_code",
    "name_orbits",
    "orbits_apply",
    "read_sweep",
    "run_seed",
    "run_sweep",
    "setup_from_table",
    "setup_to_table",
    "sweep_layout",
    "sweep_to_netcdf",
    "wilson_interval",
    "with_beacon_speed",
    "with_orbit_names",
]
