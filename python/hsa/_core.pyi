"""Type stubs of the Rust extension module ``hsa._core``."""

import os
from typing import Any, Callable, Literal, Mapping, Sequence, SupportsIndex

import numpy as np
import numpy.typing as npt

__version__: str
_Scenario = Literal["normal", "amplifier", "sensor", "leakage"]
SCENARIOS: tuple[_Scenario, _Scenario, _Scenario, _Scenario]

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]

class HsaError(ValueError):
    """Base class of every hsa error (a ValueError)."""

class ParameterError(HsaError):
    """A parameter or setting is invalid; the message names it."""

class IntegrationError(HsaError):
    """The simulation went non-finite; the message gives the time and suggests a smaller step."""

class FileError(HsaError, OSError):
    """A file could not be read or written; the message names it."""

def simd_levels() -> list[str]:
    """The vector levels this CPU runs, lowest first; every level gives bit-identical models."""

def simd_level() -> Literal["baseline", "avx2", "avx512"]:
    """The vector level in force (the best available, or ``HSA_SIMD``)."""

class PlantParams:
    """Plant parameters in SI units (currents in mA), defaults from the paper.

    Fields: supply_pressure, tank_pressure, density, kinematic_viscosity,
    bulk_modulus, rated_flow, rated_pressure_drop, flow_coefficient_max,
    critical_flow_number, valve_natural_frequency (Hz), valve_damping,
    rated_current (mA), piston_diameter, rod_diameter, chamber_length,
    dead_volume, leakage_diameter, contact_length, clearance (on diameter),
    mass, viscous_friction, coulomb_friction, stiction, stick_velocity,
    stick_time_constant, stroke_limit, amplifier_gain (mA/m),
    force_feedback_gain (mA/N), sensor_gain, sensor_offset, force_sensor_gain.
    """

    supply_pressure: float
    tank_pressure: float
    density: float
    kinematic_viscosity: float
    bulk_modulus: float
    rated_flow: float
    rated_pressure_drop: float
    flow_coefficient_max: float
    critical_flow_number: float
    valve_natural_frequency: float
    valve_damping: float
    rated_current: float
    piston_diameter: float
    rod_diameter: float
    chamber_length: float
    dead_volume: float
    leakage_diameter: float
    contact_length: float
    clearance: float
    mass: float
    viscous_friction: float
    coulomb_friction: float
    stiction: float
    stick_velocity: float
    stick_time_constant: float
    stroke_limit: float
    amplifier_gain: float
    force_feedback_gain: float
    sensor_gain: float
    sensor_offset: float
    force_sensor_gain: float

    def __init__(self, **kwargs: float) -> None: ...
    def replace(self, **changes: float) -> PlantParams: ...
    def to_dict(self) -> dict[str, float]: ...

class Fault:
    """A parameter change at ``time`` (s). Settable: amplifier_gain,
    force_feedback_gain, sensor_gain, sensor_offset, clearance,
    supply_pressure, rated_flow, viscous_friction, coulomb_friction,
    stiction, bulk_modulus."""

    def __init__(self, time: float, **changes: float) -> None: ...
    @property
    def time(self) -> float: ...
    @property
    def changes(self) -> dict[str, float]: ...

class Command:
    """A position command r(t), m."""

    @staticmethod
    def paper() -> Command: ...
    @staticmethod
    def sine(amplitude: float | None = None, angular_frequency: float | None = None) -> Command:
        """amplitude * sin(angular_frequency * t), by default the paper's (Eq. 18)."""
    @staticmethod
    def sampled(
        values: ArrayLike,
        interval: float,
        start_time: float | None = None,
        interpolation: Literal["hold", "linear"] | None = None,
    ) -> Command: ...
    def at(self, t: float) -> float: ...

class Run:
    """A recorded run: one float64 entry per sample (SI, current in mA)."""

    t: FloatArray
    r: FloatArray
    y: FloatArray
    x: FloatArray
    force: FloatArray
    current: FloatArray
    pa: FloatArray
    pb: FloatArray
    final_state: FloatArray
    def __len__(self) -> int: ...

def simulate(
    scenario: _Scenario | None = None,
    *,
    duration: float | None = None,
    dt: float | None = None,
    sample_time: float | None = None,
    noise_std: float | None = None,
    seed: SupportsIndex | None = None,
    params: PlantParams | None = None,
    faults: Sequence[Fault] | None = None,
    command: Command | ArrayLike | None = None,
    progress: bool | None = None,
    start_time: float | None = None,
    initial_state: ArrayLike | None = None,
) -> Run:
    """Simulate the closed-loop hydraulic servo axis (docs/plant.md).

    scenario: one of SCENARIOS (Table 12) or None for no scheduled fault;
    ``faults`` are added to the scenario's. ``noise_std`` (m) is added to
    the recorded y only, from a generator seeded by ``seed`` (None: from the
    OS). A command array holds each sample for ``sample_time`` from
    ``start_time``. ``initial_state`` is [x, v, pa, pb, xs, vs]; with
    ``start_time`` and a previous run's ``final_state`` it resumes that run
    exactly. The GIL is released; Ctrl-C stops the run.
    """

def simulate_many(specs: Sequence[Mapping[str, Any]]) -> list[Run]:
    """``simulate`` on many specs (dicts of its keyword arguments, with
    ``scenario``) in parallel, the GIL released once; Ctrl-C stops them all."""

class DataError(HsaError):
    """Input data that cannot be used (non-finite, too short, zero energy, singular)."""

class RbfNetwork:
    """A trained RBF network (immutable; pickles through its JSON form)."""

    def __init__(self, json: str) -> None: ...
    def predict(self, x: ArrayLike) -> FloatArray: ...
    @property
    def centers(self) -> FloatArray: ...
    @property
    def weights(self) -> FloatArray: ...
    @property
    def bias(self) -> FloatArray: ...
    @property
    def width(self) -> float: ...
    @property
    def selected(self) -> list[int]: ...
    @property
    def mse_history(self) -> FloatArray: ...
    @property
    def stop_reason(self) -> Literal["goal", "neuron_limit", "no_independent_candidate"]: ...
    @property
    def n_inputs(self) -> int: ...
    @property
    def pick_scores(self) -> FloatArray:
        """The error-reduction score of each pick."""
    @property
    def pick_tolerances(self) -> FloatArray:
        """Bound on the error of each pick's score."""
    @property
    def pick_ties(self) -> list[list[int]]:
        """Per pick, the candidates tied with it within the bounds."""
    def to_json(self) -> str: ...

def train_rbf(
    x: ArrayLike,
    t: ArrayLike,
    *,
    goal: float,
    spread: float,
    max_neurons: int | None,
    goal_metric: Literal["mse", "sse"],
    rank_tol: float,
    kernel_cache_mb: int,
) -> RbfNetwork:
    """Forward OLS with newrb semantics (docs/method.md section 1); GIL released."""

def burg(x: ArrayLike, order: SupportsIndex, demean: bool | None = None) -> tuple[FloatArray, float]:
    """MATLAB arburg: phi with x_t = sum phi_i x_{t-i} + a_t, and the noise variance."""

def reflection_coefficients(x: ArrayLike, order: SupportsIndex) -> FloatArray: ...
def aic(x: ArrayLike, max_order: SupportsIndex) -> FloatArray:
    """AIC(n) = N ln sigma^2(n) + 2n for n = 1..max_order (paper Eq. 9)."""

def aic_order(x: ArrayLike, max_order: SupportsIndex) -> int: ...

class MahalanobisSpace:
    """A fitted Mahalanobis space (immutable; pickles through its JSON form)."""

    def __init__(self, json: str) -> None: ...
    def distance(self, spots: ArrayLike) -> FloatArray: ...
    def contributions(self, spots: ArrayLike) -> FloatArray: ...
    @property
    def mean(self) -> FloatArray: ...
    @property
    def std(self) -> FloatArray: ...
    @property
    def correlation(self) -> FloatArray: ...
    @property
    def inverse(self) -> FloatArray: ...
    @property
    def n_features(self) -> int: ...
    def to_json(self) -> str: ...

def fit_mahalanobis(spots: ArrayLike) -> MahalanobisSpace: ...
def confidence_values(distances: ArrayLike, shape: float) -> FloatArray: ...
def calibrate_shape(reference_distances: ArrayLike, level: float | None = None) -> float:
    """a >= 0 with CV(median(d_ref), a) = level."""

def monotonicity(values: ArrayLike) -> float:
    """|#increases - #decreases| / (n - 1): 1 for a strictly monotone sequence."""

class Assessor:
    """A fitted assessor (immutable); ``Assessor(json)`` reads a model file's text."""

    def __init__(self, json: str) -> None: ...
    @staticmethod
    def load(path: str | os.PathLike[str]) -> Assessor:
        """Reads a model file (validated)."""
    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the model file atomically (the old file or the whole new one)."""
    def assess(
        self,
        r: ArrayLike,
        y: ArrayLike,
        strict: bool | None = None,
        channels: Sequence[ArrayLike] | None = None,
        cycles: Sequence[int] | None = None,
        cycle_names: Sequence[str] | None = None,
    ) -> dict[str, Any]:
        """The fields of an ``hsa.Assessment``, by name (``cycle``: the
        spot's cycle index); GIL released. ``channels``: the model's extra
        channels in its order; ``cycles``: the cycles' lengths,
        ``cycle_names`` what an error calls them."""
    def assess_many(self, runs: Sequence[Any], strict: bool | None = None) -> list[dict[str, Any]]: ...
    def to_json(self) -> str: ...
    def settings_json(self) -> str: ...
    @property
    def observer(self) -> RbfNetwork: ...
    @property
    def threshold(self) -> RbfNetwork: ...
    @property
    def space(self) -> MahalanobisSpace: ...
    @property
    def shape(self) -> float: ...
    @property
    def alarm_limit(self) -> float | None: ...
    @property
    def severity_low_limit(self) -> float | None: ...
    @property
    def health_limit(self) -> float | None: ...
    @property
    def synchronous_cycles(self) -> int | None: ...
    @property
    def file_version(self) -> int: ...
    @property
    def feature_names(self) -> list[str]: ...
    @property
    def channel_names(self) -> list[str]: ...
    @property
    def health_feature_names(self) -> list[str]: ...
    def stream(self, diagnoser: Diagnoser | None = None) -> Stream: ...

class Diagnoser:
    """Fault signatures (immutable); ``Diagnoser(json)`` reads a diagnoser file's text."""

    def __init__(self, json: str) -> None: ...
    @staticmethod
    def load(path: str | os.PathLike[str]) -> Diagnoser: ...
    def save(self, path: str | os.PathLike[str]) -> None: ...
    def to_json(self) -> str: ...
    def settings_json(self) -> str: ...
    def name(
        self, deviation: ArrayLike, alarm: Sequence[bool], all_spots: bool | None = None
    ) -> tuple[list[str], FloatArray, str | None]:
        """One label per spot, the probabilities (spots x labels), the run's fault."""
    def check_features(self, feature_names: Sequence[str]) -> None: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def feature_names(self) -> list[str]: ...
    def signature_table(self) -> tuple[list[str], Any, FloatArray, FloatArray, FloatArray]: ...
    def directions(self) -> FloatArray: ...

def fit_diagnoser(
    feature_names: Sequence[str],
    labels: Sequence[str],
    deviations: Sequence[ArrayLike],
    alarms: Sequence[Sequence[bool]],
    *,
    unknown_rate: float | None = None,
    confidence: float | None = None,
    all_spots: bool | None = None,
) -> Diagnoser:
    """Learns fault signatures from labelled deviations (docs/diagnosis.md); GIL released."""

def fit_assessor(
    r: ArrayLike,
    y: ArrayLike,
    progress: Callable[[int], object] | None = None,
    channel_names: Sequence[str] | None = None,
    channels: Sequence[ArrayLike] | None = None,
    cycles: Sequence[int] | None = None,
    cycle_names: Sequence[str] | None = None,
    **settings: Any,
) -> tuple[Assessor, dict[str, Any], str | None]:
    """Fits the whole method on a normal run (docs/method.md section 7); GIL
    released; ``progress(neurons)`` after every neuron of any network.
    ``channel_names``/``channels``: extra channels; ``cycles``: the cycles'
    lengths (each starts at rest), ``cycle_names`` what an error calls
    them. Returns the model, the training run's
    assessment and why the model has no synchronous average though the
    settings ask for one (None if it has one or was not asked)."""

def write_atomically(path: str | os.PathLike[str], data: str | bytes) -> None:
    """Writes ``text`` to ``path`` atomically (temporary file, fsync, rename)."""

def fill_gaps(t: ArrayLike, signals: Sequence[ArrayLike], jitter: float) -> dict[str, Any]:
    """Sample time (median step) and gaps of time stamps ``t`` (s); ``t``
    and each signal with the gaps filled (regular stamps, NaN samples):
    {"sample_time", "jitter", "gaps": [(index, after_s, missing)], "t",
    "signals"}; jitter is the largest deviation of a step from the grid, in
    sample times."""

def find_column(header: Sequence[str], name: str, named_with: str | None = None) -> int:
    """The index of column ``name``: the exact name, else the one column
    differing only in case; DataError naming the columns otherwise (and
    ``named_with``, the option that named a column other than t, r, y)."""

def delimiter(header: str) -> str:
    """The field separator of a header line: ",", else ";" or a tab."""

def rate_hint(ratio: float) -> str | None:
    """What stamps ``ratio`` model sample times apart suggest (a time
    unit), or None."""

#: Metres per unit of r and y.
LENGTH_UNITS: dict[str, float]
#: Seconds per unit of t.
TIME_UNITS: dict[str, float]
#: The default tolerance of a stamp off its grid, in sample times.
DEFAULT_JITTER: float
#: A logger's jitter above this (sample times) is reported.
REPORTED_JITTER: float
#: The most samples a spot (``window``) may hold.
MAX_WINDOW: int

def decimate(x: ArrayLike, factor: int) -> FloatArray:
    """Anti-aliased decimation: a windowed-sinc low-pass (cut-off 0.8 of
    the new Nyquist frequency), then every ``factor``-th sample."""

class Spot:
    """One spot of a stream; md, cv, severity and health are NaN and alarm
    False unless status == "assessed"; health and alarm are None for a
    version-1 model (no health calibration)."""

    index: int
    time: float
    md: float
    cv: float
    severity: float
    health: float | None
    alarm: bool | None
    status: Literal["assessed", "invalid", "degenerate", "standing", "unmatched"]
    #: Samples of the spot that were not finite, or that took its span of r
    #: or y beyond 100 times the training run's (a glitch, or another unit):
    #: the spot is "invalid" when there are any.
    bad_samples: int
    #: The fault a stream with a diagnoser names the spot with (a label or
    #: "unknown"); None without one or for a spot it does not name.
    fault: str | None

class Forecast:
    """When an axis reaches a limit (docs/prognosis.md)."""

    def __init__(
        self,
        times: tuple[float | None, float | None, float | None, float | None],
        reached: bool,
        confidence: float,
        levels: tuple[float, float],
        rates: tuple[float, float],
        shape: tuple[float, float],
        runs: int,
        last: float,
    ) -> None:
        """The fields as ``__reduce__`` gives them (unpickling); ``hsa.forecast`` makes one."""

    @property
    def time(self) -> float | None: ...
    @property
    def low(self) -> float | None: ...
    @property
    def high(self) -> float | None: ...
    @property
    def remaining(self) -> float | None: ...
    @property
    def reached(self) -> bool:
        """The limit is reached already: the last run is at or past it."""
    @property
    def confidence(self) -> float: ...
    @property
    def levels(self) -> tuple[float, float]: ...
    @property
    def rate(self) -> float: ...
    @property
    def rate_se(self) -> float: ...
    @property
    def power(self) -> float: ...
    @property
    def logarithmic(self) -> float: ...
    @property
    def runs(self) -> int: ...
    @property
    def last(self) -> float: ...
    @property
    def model(self) -> str: ...

class Calibration:
    """The interval's levels learned from axes that reached the limit (docs/prognosis.md)."""

    def __init__(
        self,
        levels: tuple[float, float],
        limit: float,
        on: Literal["health", "severity"],
        confidence: float,
        forecasts: int,
        axes: int,
        median: float = 0.5,
    ) -> None: ...
    @property
    def levels(self) -> tuple[float, float]: ...
    @property
    def median(self) -> float:
        """The probability the forecast's time is taken at."""
    @property
    def confidence(self) -> float: ...
    @property
    def forecasts(self) -> int: ...
    @property
    def axes(self) -> int: ...
    @property
    def limit(self) -> float: ...
    @property
    def on(self) -> Literal["health", "severity"]: ...

def forecast(
    times: ArrayLike,
    values: ArrayLike,
    *,
    limit: float,
    on: Literal["health", "severity"] | None = None,
    confidence: float | None = None,
    calibration: Calibration | None = None,
) -> Forecast: ...
def calibrate(
    axes: Sequence[tuple[ArrayLike, ArrayLike]],
    *,
    limit: float,
    on: Literal["health", "severity"] | None = None,
    confidence: float | None = None,
) -> Calibration: ...

class Stream:
    """Sample-by-sample assessment with a fitted model (bounded memory)."""

    def push(self, r: float, y: float) -> Spot | None: ...
    def push_many(self, r: ArrayLike, y: ArrayLike, t: ArrayLike | None = None) -> list[Spot]:
        """Many samples, with their time stamps (s) or none; the spots they complete."""
