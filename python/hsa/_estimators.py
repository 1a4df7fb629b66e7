"""scikit-learn style estimators over the Rust core.

``__init__`` only stores settings, ``fit`` returns ``self``, learned
attributes end in ``_`` and are read from the immutable fitted Rust object
(``model_`` / ``space_``), which pickles. These classes only convert types:
every computation is in ``hsa._core``.
"""

from __future__ import annotations

import inspect
import json
import os
from typing import Any

import numpy as np

from hsa import _core
from hsa.assessment import Assessment


class NotFittedError(_core.HsaError, AttributeError):
    """An estimator was used before ``fit`` (also an AttributeError, so
    ``hasattr(est, "centers_")`` is False before fitting)."""


class _Estimator:
    """get_params / set_params from the ``__init__`` signature."""

    @classmethod
    def _param_names(cls) -> list[str]:
        signature = inspect.signature(cls.__init__)
        return [p for p in signature.parameters if p != "self"]

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params: Any) -> "_Estimator":
        valid = self._param_names()
        for name, value in params.items():
            if name not in valid:
                raise _core.ParameterError(
                    f"{type(self).__name__} has no setting {name!r}; valid: {', '.join(valid)}"
                )
            setattr(self, name, value)
        return self

    def _fitted(self, attribute: str) -> Any:
        try:
            return self.__dict__[attribute]
        except KeyError:
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet: call fit() first"
            ) from None

    def __repr__(self) -> str:
        settings = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({settings})"


class RBFNetwork(_Estimator):
    """RBF network trained by forward OLS with MATLAB ``newrb`` semantics
    (spec method.md section 1).

    ``rank_tol`` excludes numerically dependent candidates (spec step 6);
    ``rank_tol=0`` gives newrb's behaviour, whose late picks then depend on
    rounding noise and so on the implementation. ``kernel_cache_mb``: when
    the whole kernel (about 4 Q^2 bytes) fits, it is computed once and kept
    (faster); the network is the same either way.
    """

    def __init__(
        self,
        goal: float = 0.0,
        spread: float = 1.0,
        max_neurons: int | None = None,
        goal_metric: str = "mse",
        rank_tol: float = 1e-12,
        kernel_cache_mb: int = 1024,
    ) -> None:
        self.goal = goal
        self.spread = spread
        self.max_neurons = max_neurons
        self.goal_metric = goal_metric
        self.rank_tol = rank_tol
        self.kernel_cache_mb = kernel_cache_mb

    def fit(self, X: Any, t: Any) -> "RBFNetwork":
        self.model_ = _core.train_rbf(
            X,
            t,
            goal=self.goal,
            spread=self.spread,
            max_neurons=self.max_neurons,
            goal_metric=self.goal_metric,
            rank_tol=self.rank_tol,
            kernel_cache_mb=self.kernel_cache_mb,
        )
        self.single_output_ = np.ndim(t) == 1
        return self

    def predict(self, X: Any) -> np.ndarray:
        y = self._fitted("model_").predict(X)
        return y[:, 0] if self.single_output_ else y

    @property
    def centers_(self) -> np.ndarray:
        return self._fitted("model_").centers

    @property
    def weights_(self) -> np.ndarray:
        w = self._fitted("model_").weights
        return w[:, 0] if self.single_output_ else w

    @property
    def bias_(self) -> float | np.ndarray:
        b = self._fitted("model_").bias
        return float(b[0]) if self.single_output_ else b

    @property
    def width_(self) -> float:
        return self._fitted("model_").width

    @property
    def selected_(self) -> list[int]:
        return self._fitted("model_").selected

    @property
    def mse_history_(self) -> np.ndarray:
        return self._fitted("model_").mse_history

    @property
    def stop_reason_(self) -> str:
        return self._fitted("model_").stop_reason

    @property
    def pick_scores_(self) -> np.ndarray:
        """The error-reduction score of each pick (spec method.md section 1, step 2)."""
        return self._fitted("model_").pick_scores

    @property
    def pick_tolerances_(self) -> np.ndarray:
        """The bound on the floating-point error of each pick's score."""
        return self._fitted("model_").pick_tolerances

    @property
    def pick_ties_(self) -> list[list[int]]:
        """Per pick, the candidate rows whose scores could not be told apart from
        the pick's within those bounds (a near-tie another implementation may
        split the other way), closest first, at most 8."""
        return self._fitted("model_").pick_ties

    @property
    def n_features_in_(self) -> int:
        return self._fitted("model_").n_inputs


class MahalanobisSpace(_Estimator):
    """Mahalanobis-Taguchi space of reference spots (spec method.md
    section 5): mean, sample std, correlation; scaled distance z'C^-1 z / k."""

    def __init__(self) -> None:
        pass

    def fit(self, F: Any) -> "MahalanobisSpace":
        self.space_ = _core.fit_mahalanobis(F)
        return self

    def distance(self, F: Any) -> np.ndarray:
        return self._fitted("space_").distance(F)

    def contributions(self, F: Any) -> np.ndarray:
        return self._fitted("space_").contributions(F)

    @property
    def mean_(self) -> np.ndarray:
        return self._fitted("space_").mean

    @property
    def std_(self) -> np.ndarray:
        return self._fitted("space_").std

    @property
    def correlation_(self) -> np.ndarray:
        return self._fitted("space_").correlation

    @property
    def n_features_in_(self) -> int:
        return self._fitted("space_").n_features


def confidence_value(d: Any, a: float) -> Any:
    """CV = 1 - (atan(d + a) - atan(a)) / (pi/2 - atan(a)) (paper Eq. 17);
    a float for a float, an array of the same shape for an array. Distances
    must be >= 0 (inf gives 0), the shape ``a`` finite."""
    values = np.asarray(d)
    cv = _core.confidence_values(values.reshape(-1), a)
    return float(cv[0]) if values.ndim == 0 else cv.reshape(values.shape)


def _path(path: Any) -> str:
    """A file path as text (str, bytes or os.PathLike)."""
    try:
        return os.fsdecode(os.fspath(path))
    except TypeError:
        raise _core.FileError(f"a path must be a str, bytes or os.PathLike, got {path!r}") from None


class Assessor(_Estimator):
    """The whole method of the paper (spec method.md sections 2-7).

    ``fit(r, y)`` on a normal run (SI units) trains the observer and the
    threshold network, builds the Mahalanobis space of the training spots
    and calibrates the shape a; ``assess(r, y)`` gives residual, threshold,
    features, MD and CV per spot. Defaults are the spec's.

    Beyond the paper, each spot also gets a severity (dB), a health index
    and an alarm: ``health_level`` is the health of the median training
    spot; the alarm limit is set so that a healthy spot is in alarm with
    probability at most ``false_alarm_rate``, with confidence
    ``alarm_confidence`` over training runs; ``settle_samples`` are left
    out of the first spot after a start for these (the start-up transient).
    A training run of ``order + 1`` spots, the fewest the paper's method
    needs, is too short for this calibration: its health and alarm are None.
    See docs/health.md.
    """

    def __init__(
        self,
        input_lags: int = 2,
        output_lags: int = 2,
        output_scale: float = 1000.0,
        observer_goal: float = 0.08,
        observer_spread: float = 2.0,
        observer_neurons: int = 50,
        threshold_goal: float = 0.001,
        threshold_spread: float = 2.0,
        threshold_neurons: int = 30,
        rank_tol: float = 1e-12,
        beta: float = 0.2,
        window: int = 50,
        order: int = 3,
        shape: float | None = None,
        reference_level: float = 0.9,
        sample_time: float = 0.1,
        kernel_cache_mb: int = 1024,
        settle_samples: int = 3,
        health_level: float = 0.9,
        false_alarm_rate: float = 1e-3,
        alarm_confidence: float = 0.9,
    ) -> None:
        self.input_lags = input_lags
        self.output_lags = output_lags
        self.output_scale = output_scale
        self.observer_goal = observer_goal
        self.observer_spread = observer_spread
        self.observer_neurons = observer_neurons
        self.threshold_goal = threshold_goal
        self.threshold_spread = threshold_spread
        self.threshold_neurons = threshold_neurons
        self.rank_tol = rank_tol
        self.beta = beta
        self.window = window
        self.order = order
        self.shape = shape
        self.reference_level = reference_level
        self.sample_time = sample_time
        self.kernel_cache_mb = kernel_cache_mb
        self.settle_samples = settle_samples
        self.health_level = health_level
        self.false_alarm_rate = false_alarm_rate
        self.alarm_confidence = alarm_confidence

    def fit(self, r: Any, y: Any) -> "Assessor":
        model, training = _core.fit_assessor(r, y, **self.get_params())
        self.model_, self._training = model, Assessment._from_core(training)
        return self

    @property
    def training_(self) -> Assessment:
        """The assessment of the training run (what ``assess`` gives on it)."""
        return self._fitted("_training")

    def assess(self, r: Any, y: Any, strict: bool = False) -> Assessment:
        """Assesses a run (r, y: 1-D, SI). Spots holding non-finite samples
        are reported ``"invalid"`` (NaN MD and CV) and the next spot starts
        clean, as the stream does; ``strict=True`` raises ``DataError``
        instead."""
        return Assessment._from_core(self._fitted("model_").assess(r, y, strict))

    def assess_many(self, runs: Any, strict: bool = False) -> list[Assessment]:
        """``assess`` on many runs at once, in parallel (the GIL released
        once): ``runs`` is a list of (r, y) pairs or of objects with ``r``
        and ``y`` (``hsa.Run``). One Assessment per run, in order."""
        results = self._fitted("model_").assess_many(runs, strict)
        return [Assessment._from_core(result) for result in results]

    def stream(self) -> "_core.Stream":
        """A streaming assessor: ``push(r, y)`` one sample at a time, a Spot
        every ``window`` samples; equal to ``assess`` on clean data."""
        return self._fitted("model_").stream()

    def save(self, path: Any) -> None:
        """Writes the versioned JSON model file (every setting and the fitted
        model) atomically: ``path`` holds the old file or the whole new one,
        never a part (an unfitted assessor raises before touching it)."""
        self._fitted("model_").save(_path(path))

    @classmethod
    def load(cls, path: Any) -> "Assessor":
        """Reads a model file written by ``save`` (or by the Rust crate)."""
        return cls._from_model(_core.Assessor.load(_path(path)))

    @classmethod
    def _from_model(cls, model: "_core.Assessor") -> "Assessor":
        assessor = cls(**json.loads(model.settings_json()))
        assessor.model_ = model
        return assessor

    @property
    def observer_(self) -> RBFNetwork:
        return self._network(self._fitted("model_").observer, "observer")

    @property
    def threshold_net_(self) -> RBFNetwork:
        return self._network(self._fitted("model_").threshold, "threshold")

    def _network(self, model: "_core.RbfNetwork", prefix: str) -> RBFNetwork:
        net = RBFNetwork(
            goal=getattr(self, f"{prefix}_goal"),
            spread=getattr(self, f"{prefix}_spread"),
            max_neurons=getattr(self, f"{prefix}_neurons"),
            rank_tol=self.rank_tol,
            kernel_cache_mb=self.kernel_cache_mb,
        )
        net.model_, net.single_output_ = model, True
        return net

    @property
    def space_(self) -> MahalanobisSpace:
        space = MahalanobisSpace()
        space.space_ = self._fitted("model_").space
        return space

    @property
    def shape_(self) -> float:
        return self._fitted("model_").shape

    @property
    def alarm_limit_(self) -> float | None:
        """The severity (dB) above which a spot is in alarm: the training
        spots' mean plus k standard deviations, k the one-sided normal
        tolerance factor for ``false_alarm_rate`` at ``alarm_confidence``
        (None for a model file of version 1)."""
        return self._fitted("model_").alarm_limit
