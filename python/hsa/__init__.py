"""hsa: performance assessment of hydraulic servo systems.

The simulated hydraulic servo axis of the paper (``simulate``) and, as the
library grows, the bi-step RBF / Burg AR / Mahalanobis assessment of its
health as a confidence value per five-second spot. Every computation is in
the Rust core (``hsa._core``); this package only re-exports it.
"""

from hsa._core import (
    SCENARIOS,
    Command,
    Fault,
    HsaError,
    IntegrationError,
    ParameterError,
    PlantParams,
    Run,
    __version__,
    simulate,
)

__all__ = [
    "SCENARIOS",
    "Command",
    "Fault",
    "HsaError",
    "IntegrationError",
    "ParameterError",
    "PlantParams",
    "Run",
    "__version__",
    "simulate",
]
