"""hsa: performance assessment of hydraulic servo systems.

The simulated hydraulic servo axis of the paper (``simulate``), the whole
method (``Assessor``: fit on a healthy run, ``assess`` any later one, per
5-second spot the paper's confidence value and, beyond the paper, a
severity, a health index and an alarm), its pieces (``RBFNetwork``,
``burg``, ``aic``, ``MahalanobisSpace``, ``confidence_value``), logs of
your own axis (``read_log``, ``resample``), fleets of axes (``Fleet``;
on a Dask cluster ``import hsa.dask``) and the paper's experiment
(``reproduce``), the fault's name (``Diagnoser``, ``signatures``). Every computation is in the Rust core (``hsa._core``);
this package converts types. The ``hsa`` command (``python -m hsa``) fits,
assesses and reports from the command line. Definitions: the docs/ folder
of the source (method.md, plant.md, health.md).
"""

from hsa._core import (
    SCENARIOS,
    Calibration,
    Command,
    DataError,
    Fault,
    FileError,
    Forecast,
    HsaError,
    IntegrationError,
    ParameterError,
    PlantParams,
    Run,
    Spot,
    Stream,
    __version__,
    aic,
    aic_order,
    burg,
    calibrate,
    calibrate_shape,
    forecast,
    monotonicity,
    reflection_coefficients,
    simd_level,
    simd_levels,
    simulate,
    simulate_many,
)
from hsa._extras import MissingExtraError
from hsa.assessment import Assessment
from hsa._estimators import (
    Assessor,
    MahalanobisSpace,
    NotFittedError,
    NotSynchronousWarning,
    RBFNetwork,
    ShortTrainingWarning,
    confidence_value,
)
from hsa.diagnosis import Diagnoser, signatures
from hsa.logs import Cycle, Gap, Log, UnitsWarning, read_log, resample
from hsa.fleet import Fleet
from hsa.history import History
from hsa.experiment import reproduce

__all__ = [
    "Assessment",
    "Assessor",
    "Calibration",
    "Command",
    "Cycle",
    "DataError",
    "Diagnoser",
    "Fault",
    "FileError",
    "Fleet",
    "Forecast",
    "Gap",
    "History",
    "HsaError",
    "IntegrationError",
    "Log",
    "MahalanobisSpace",
    "MissingExtraError",
    "NotFittedError",
    "ParameterError",
    "PlantParams",
    "RBFNetwork",
    "Run",
    "SCENARIOS",
    "NotSynchronousWarning",
    "ShortTrainingWarning",
    "Spot",
    "Stream",
    "UnitsWarning",
    "__version__",
    "aic",
    "aic_order",
    "burg",
    "calibrate",
    "calibrate_shape",
    "confidence_value",
    "forecast",
    "monotonicity",
    "read_log",
    "reflection_coefficients",
    "reproduce",
    "resample",
    "simd_level",
    "simd_levels",
    "simulate",
    "signatures",
    "simulate_many",
]

