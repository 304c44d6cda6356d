"""Ensembles of runs: the table of contents.

* :mod:`.spec` - a sweep: parameter grids x replicates, and the seed of every run.
* :mod:`.run` - running a sweep (here or on Dask), reading it back, basins of one point.
* :mod:`.chunks` - one chunk of runs: simulate and classify.
* :mod:`.distributed` - the Dask scheduler and its workers.
* :mod:`.classify` - labelled outcomes of runs; :mod:`.signals` the compiled signals behind them.
* :mod:`.results` - the dataset of a sweep, with Wilson score intervals.
"""

from .chunks import RESULT_FIELDS
from .classify import (
    LABELS,
    BatchOutcome,
    ClassifyOptions,
    Outcome,
    classify_batch,
    label_code,
)
from .distributed import check_scheduler
from .results import PENDING, wilson_interval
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
from .spec import DEFAULT_CHUNK_SIZE, SWEEP_METHODS, SWEEP_PARAMETERS, SweepSpec, run_seed

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "LABELS",
    "PENDING",
    "RESULT_FIELDS",
    "SWEEP_METHODS",
    "SWEEP_PARAMETERS",
    "BasinResult",
    "BatchOutcome",
    "ClassifyOptions",
    "Outcome",
    "SweepProgress",
    "SweepRun",
    "SweepSpec",
    "basins",
    "check_scheduler",
    "classify",
    "classify_batch",
    "label_code",
    "read_sweep",
    "run_seed",
    "run_sweep",
    "sweep_layout",
    "sweep_to_netcdf",
    "wilson_interval",
]
