"""hsa: performance assessment of hydraulic servo systems.

The simulated hydraulic servo axis of the paper (``simulate``) and the
pieces of the bi-step RBF / Burg AR / Mahalanobis assessment of its health
(``RBFNetwork``, ``burg``, ``aic``, ``MahalanobisSpace``,
``confidence_value``). Every computation is in the Rust core
(``hsa._core``); this package only converts types.
"""

from hsa._core import (
    SCENARIOS,
    Command,
    DataError,
    Fault,
    FileError,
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
    calibrate_shape,
    monotonicity,
    reflection_coefficients,
    simd_level,
    simd_levels,
    simulate,
    simulate_many,
)
from hsa.assessment import Assessment
from hsa._estimators import Assessor, MahalanobisSpace, NotFittedError, RBFNetwork, confidence_value
from hsa.experiment import reproduce

__all__ = [
    "SCENARIOS",
    "Assessment",
    "Assessor",
    "Command",
    "DataError",
    "Fault",
    "FileError",
    "HsaError",
    "IntegrationError",
    "MahalanobisSpace",
    "NotFittedError",
    "ParameterError",
    "PlantParams",
    "RBFNetwork",
    "Run",
    "Spot",
    "Stream",
    "__version__",
    "aic",
    "aic_order",
    "burg",
    "calibrate_shape",
    "confidence_value",
    "monotonicity",
    "reflection_coefficients",
    "reproduce",
    "simd_level",
    "simd_levels",
    "simulate",
    "simulate_many",
]

