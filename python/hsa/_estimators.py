"""scikit-learn style estimators over the Rust core.

``__init__`` only stores settings, ``fit`` returns ``self``, learned
attributes end in ``_`` and are read from the immutable fitted Rust object
(``model_`` / ``space_``), which pickles. These classes only convert types:
every computation is in ``hsa._core``.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import warnings
from typing import Any

import numpy as np

from hsa import _core
from hsa.assessment import Assessment
from hsa.logs import Log, rate_tolerance


#: The spec's sample time, s (method.md), for runs given as plain arrays.
SPEC_SAMPLE_TIME = 0.1
#: Fewer training spots than this warn: a Mahalanobis space of a few spots
#: is not a picture of the healthy axis.
MIN_TRAINING_SPOTS = 30


class NotSynchronousWarning(UserWarning):
    """A model of whole cycles fitted without the synchronous average its
    settings ask for: the training cycles are not all one move (one length,
    one command; docs/health.md). The message says which cycle differs."""


class ShortTrainingWarning(UserWarning):
    """A training run too short for a meaningful Mahalanobis space."""


def _signals(r: Any, y: Any, sample_time: float | None, what: str) -> tuple[Any, Any, float | None]:
    """(r, y, sample time) of ``r, y`` or of a Log given as ``r``, the
    Log's sample time checked against ``sample_time`` (None: any)."""
    if not isinstance(r, Log):
        if y is None:
            raise _core.ParameterError(f"{what} takes r and y, or a hsa.Log")
        if isinstance(y, Log):
            raise _core.ParameterError(f"{what} takes a hsa.Log alone (as its first argument), not as y")
        return r, y, sample_time
    if y is not None:
        raise _core.ParameterError(f"{what} takes a hsa.Log alone, without y")
    log = r
    if sample_time is not None and not log.sampled_every(sample_time):
        hint = _core.rate_hint(log.sample_time / sample_time)
        raise _core.DataError(
            f"the log is sampled every {log.sample_time:g} s, the model every {sample_time:g} s: "
            + (hint if hint is not None else
               "fit with sample_time=None to use the log's" if what == "fit" else
               "fit a model on logs of this rate (hsa.resample changes the noise the model sees)")
        )
    if what == "fit" and log.gaps:
        first = log.gaps[0]
        raise _core.DataError(
            f"the training log has {len(log.gaps)} gap(s), the first {first.duration:g} s missing after "
            f"{first.place(log.epoch)}: fit on a stretch of the healthy axis without gaps"
        )
    return log.r, log.y, log.sample_time


def _channels(data: Any, aux: Any, names: list[str] | None, what: str) -> tuple[list[str], list[Any]]:
    """The extra channels of a call: a Log's (``aux`` then must be None) or
    ``aux`` (a dict name -> samples), in the order of ``names`` (the
    model's; None at fit: the given order)."""
    if isinstance(data, Log):
        if aux is not None:
            raise _core.ParameterError(f"{what}: a hsa.Log brings its channels (read_log(..., aux=)); aux= is for arrays")
        given = data.aux
    else:
        if aux is not None and not isinstance(aux, dict):
            raise _core.ParameterError(f"{what}: aux is a dict of channel name -> samples, got {type(aux).__name__}")
        given = aux or {}
        named = [name for name in given if not isinstance(name, str)]
        if named:
            raise _core.ParameterError(f"{what}: aux is a dict of channel name -> samples; "
                                       f"a channel's name is a str, not {named[0]!r}")
    if names is None:
        return list(given), [given[name] for name in given]
    missing = [name for name in names if name not in given]
    if missing:
        raise _core.DataError(
            f"{what}: the model has the extra channel{'s' if len(missing) > 1 else ''} "
            f"{', '.join(map(repr, missing))}, the data does not"
            + (" (read_log(..., aux=[...]))" if isinstance(data, Log) else " (aux={...})")
        )
    extra = [name for name in given if name not in names]
    if extra:
        raise _core.DataError(f"{what}: the model has no channel {', '.join(map(repr, extra))} "
                              f"(its channels: {', '.join(names) or 'none'})")
    return list(names), [given[name] for name in names]


def _read_only(assessment: Assessment) -> Assessment:
    """``assessment`` with its arrays made read-only (the model keeps it)."""
    for value in vars(assessment).values():
        for array in value.values() if isinstance(value, dict) else [value]:
            if isinstance(array, np.ndarray):
                array.flags.writeable = False
    return assessment


def _result(values: dict, data: Any, model: "_core.Assessor") -> Assessment:
    """The Assessment of a core result: spot times from a Log's stamps (each
    cycle's first), cycle ids from its cycles, the model's feature names."""
    cycle_index = np.asarray(values["cycle"], dtype=np.int64)
    times = values["spot_time"]
    ids: Any = cycle_index
    if isinstance(data, Log):
        if data.cycles:
            starts = np.array([c.start_time for c in data.cycles])
            times = times + starts[cycle_index]
            labels = np.empty(len(data.cycles), dtype=object)
            labels[:] = [c.id for c in data.cycles]
            ids = labels[cycle_index]
            if all(isinstance(v, int) for v in labels):
                ids = ids.astype(np.int64)
        elif len(data.t) and float(data.t[0]) != 0.0:
            times = times + float(data.t[0])
    residuals = dict(zip(model.channel_names, values["channel_residuals"]))
    return Assessment._from_core({**values, "spot_time": times, "cycle": ids, "channel_residuals": residuals,
                                  "feature_names": tuple(model.feature_names),
                                  "health_feature_names": tuple(model.health_feature_names)})


def _window(spot_seconds: Any, sample_time: float, tolerance: float = 1e-6) -> int:
    """Samples per spot of ``spot_seconds``: a whole number of sample times,
    to within ``tolerance`` of their number (a log's measured sample time
    is off by up to its :func:`hsa.logs.rate_tolerance`)."""
    try:
        ratio = float(spot_seconds) / sample_time
    except (TypeError, ValueError):
        raise _core.ParameterError(f"spot_seconds must be a number of seconds, got {spot_seconds!r}") from None
    if not (math.isfinite(ratio) and ratio > 0):
        raise _core.ParameterError(f"spot_seconds must be a finite number of seconds > 0, got {spot_seconds!r}")
    if ratio > _core.MAX_WINDOW + 0.5:
        raise _core.ParameterError(f"spot_seconds = {spot_seconds} s is {ratio:.4g} samples of {sample_time:g} s: "
                                   f"a spot holds at most {_core.MAX_WINDOW}")
    window = round(ratio)
    if window < 1 or abs(ratio - window) > tolerance * ratio:
        raise _core.ParameterError(
            f"spot_seconds = {spot_seconds} s is not a whole number of sample times of {sample_time:g} s"
        )
    return window


class _NeuronCount:
    """Moves a progress bar to the neurons picked so far in both networks
    (the core reports the count of the network in training, from 0)."""

    def __init__(self, bar: Any) -> None:
        self.bar, self.before, self.last = bar, 0, 0

    def __call__(self, neurons: int) -> None:
        if neurons < self.last:  # the next network started
            self.before += self.last
        self.last = neurons
        self.bar.update(self.before + neurons - self.bar.n)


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
    (docs/method.md section 1).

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
        """The error-reduction score of each pick (docs/method.md section 1, step 2)."""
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
    """Mahalanobis-Taguchi space of reference spots (docs/method.md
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
    """The whole method of the paper (docs/method.md sections 2-7).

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
    ``sample_time`` (s) is taken from a ``hsa.Log`` at ``fit`` when None
    (0.1 s, the spec's, for plain arrays); ``spot_seconds`` gives the spot
    length in seconds instead of ``window`` in samples (5.0 is 50 samples
    at 0.1 s, 500 at 0.01 s) and then overrides ``window``. ``beta`` is
    the adaptive threshold's offset (Eq. 7) in output units, mm with the
    default ``output_scale`` of 1000 (targets and residuals are in mm).
    A training run of ``order + 1`` spots, the fewest the paper's method
    needs, is too short for this calibration: its health and alarm are None.
    With ``synchronous`` (the default), a model of whole cycles whose
    training cycles are all the same move (one length, one command)
    measures each cycle's residuals against the healthy cycle's average,
    sample by sample (``synchronous_``); a cycle of another move is then
    not assessed. See docs/health.md.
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
        sample_time: float | None = None,
        kernel_cache_mb: int = 1024,
        settle_samples: int = 3,
        health_level: float = 0.9,
        false_alarm_rate: float = 1e-3,
        alarm_confidence: float = 0.9,
        spot_seconds: float | None = None,
        spot: str = "auto",
        channel_goal: float = 0.0,
        synchronous: bool = True,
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
        self.spot_seconds = spot_seconds
        self.spot = spot
        self.channel_goal = channel_goal
        self.synchronous = synchronous

    def fit(self, r: Any, y: Any = None, progress: bool = False, aux: Any = None) -> "Assessor":
        """Fits the method on a run of the healthy axis.

        Parameters
        ----------
        r, y
            The command and the measured position, 1-D, in metres, one
            sample per ``sample_time``; or a ``hsa.Log`` (``read_log``) as
            ``r`` alone, whose sample time is then the model's. A cyclic
            Log's cycles each start at rest; with ``spot="auto"`` each
            cycle is one spot ("window": spots of ``window`` samples within
            each cycle; "cycle": one spot per cycle).
        aux
            Extra channels of plain arrays, a dict name -> samples (a Log
            brings its own): each gets an observer and features beside the
            paper's (docs/health.md).

        progress
            Show a progress bar on stderr, one step per neuron of either
            network (tqdm's if installed, else plain lines).

        Returns
        -------
        self, with ``model_``, ``training_`` (the assessment of the
        training run), ``sample_time_`` and ``window_``.

        Raises
        ------
        hsa.DataError
            Too short a run, non-finite or out-of-range samples, a Log whose
            sample time differs from a ``sample_time`` setting or that has
            gaps; a training run whose median spot distance is so small
            (at or below tan(0.05 pi) = 0.158 for ``reference_level`` 0.9)
            that no shape a >= 0 gives it the reference level (a simulated
            run without measurement noise: pass ``noise_std``, or ``shape``).
        hsa.ParameterError
            A bad setting; ``spot_seconds`` that is not a whole number of
            sample times.

        A training run of fewer than 30 spots warns (``ShortTrainingWarning``):
        the Mahalanobis space and the CV's calibration are then unreliable
        (the paper's training run has 120). A model of whole cycles whose
        training cycles are not all one move warns
        (``NotSynchronousWarning``, naming the cycle) that it is fitted
        without the synchronous average (``synchronous=False`` fits so
        without the warning).
        """
        return self._fit(r, y, progress, aux)

    def _fit(self, r: Any, y: Any, progress: bool, aux: Any, of: str = "") -> "Assessor":
        """``fit``, its warnings led by ``of`` (a fleet's "axis 'A7': ")."""
        data = r
        names, channels = _channels(data, aux, None, "fit")
        r, y, sample_time = _signals(r, y, self.sample_time, "fit")
        params = self._resolved(sample_time, rate_tolerance(data.jitter, len(data)) if isinstance(data, Log) else 1e-6)
        cyclic = isinstance(data, Log) and data.cycle_column is not None
        if self.spot not in ("auto", "window", "cycle"):
            raise _core.ParameterError(f"spot must be 'auto', 'window' or 'cycle', got {self.spot!r}")
        params["whole_cycles"] = self.spot == "cycle" or (self.spot == "auto" and cyclic)
        cycles = data.cycle_lengths() if isinstance(data, Log) else None
        names_of_cycles = data.cycle_names() if isinstance(data, Log) else None
        params.update(channel_names=names, channels=channels, cycles=cycles, cycle_names=names_of_cycles)
        if progress:
            from hsa._extras import progress as bar

            neurons = bar(params["observer_neurons"] + params["threshold_neurons"], "fit", "neuron")
            try:
                model, training, not_synchronous = _core.fit_assessor(
                    r, y, progress=_NeuronCount(neurons), **params)
                neurons.total = neurons.n  # a fit that met its goal early ends here
            finally:
                neurons.close()
        else:
            model, training, not_synchronous = _core.fit_assessor(r, y, **params)
        self.model_, self._training = model, _read_only(_result(training, data, model))
        if not_synchronous is not None:
            warnings.warn(
                f"{of}fitted without the synchronous average: {not_synchronous}; "
                "synchronous=False (hsa fit --no-synchronous) fits so without this warning",
                NotSynchronousWarning,
                stacklevel=3,
            )
        spots = len(self._training)
        if spots < MIN_TRAINING_SPOTS:
            size = ", one per cycle" if params["whole_cycles"] else f" of {params['window']} samples"
            warnings.warn(
                f"{of}the training run has {spots} spots{size}; the Mahalanobis "
                f"space needs about {MIN_TRAINING_SPOTS} to be meaningful (the paper trains on 120)",
                ShortTrainingWarning,
                stacklevel=3,
            )
        return self

    def _resolved(self, sample_time: float | None, tolerance: float = 1e-6) -> dict[str, Any]:
        """The settings for the core: the sample time (the data's, else
        the spec's 0.1 s) and the window (from ``spot_seconds`` if given,
        a whole number of sample times to ``tolerance``)."""
        params = self.get_params()
        spot_seconds = params.pop("spot_seconds")
        params.pop("spot")
        params["sample_time"] = SPEC_SAMPLE_TIME if sample_time is None else sample_time
        if spot_seconds is not None:
            params["window"] = _window(spot_seconds, params["sample_time"], tolerance)
        return params

    @property
    def sample_time_(self) -> float:
        """The model's sample time, s: data to assess must have it."""
        return float(self._settings()["sample_time"])

    @property
    def spot_(self) -> str:
        """How the model cuts spots: "cycle" (each cycle of a cyclic log is
        one spot) or "window" (``window_`` samples), as ``spot`` resolved."""
        return "cycle" if self._settings()["whole_cycles"] else "window"

    @property
    def synchronous_(self) -> bool:
        """Whether the model measures each cycle against the healthy
        cycle's average residual (``synchronous``: a model of whole cycles
        whose training cycles are all the same move; docs/health.md)."""
        return self._fitted("model_").synchronous_cycles is not None

    @property
    def window_(self) -> int:
        """Samples per spot of the model."""
        return int(self._settings()["window"])

    def _settings(self) -> dict[str, Any]:
        return json.loads(self._fitted("model_").settings_json())

    @property
    def training_(self) -> Assessment:
        """The assessment of the training run (what ``assess`` gives on it;
        its arrays are read-only: they are the model's). A model read from a
        file (``load``) has none: assess its training run again."""
        self._fitted("model_")
        if "_training" not in self.__dict__:
            raise AttributeError("training_: a model read from a file does not keep the assessment of its "
                                 "training run; assess that run again")
        return self.__dict__["_training"]

    def assess(self, r: Any, y: Any = None, strict: bool = False, aux: Any = None) -> Assessment:
        """Assesses a run with the fitted model.

        Parameters
        ----------
        r, y
            Command and measured position, 1-D, metres, at the model's
            ``sample_time_``; or a ``hsa.Log`` as ``r`` alone, whose sample
            time must be the model's (else ``hsa.resample`` it).
        strict
            Raise ``DataError`` on a non-finite sample instead of reporting
            its spot ``"invalid"``.
        aux
            The model's extra channels for plain arrays (a dict name ->
            samples); a Log brings its own.

        Returns
        -------
        Assessment
            One entry per spot of ``window_`` samples (``spot_time`` from
            a Log's first time stamp, else from 0): ``cv``, ``md``,
            ``severity``, ``health``, ``alarm``, ``status``, ...; samples
            after the last whole spot are counted in ``tail_samples``.

        Spots holding non-finite samples (or a log's gaps) are reported
        ``"invalid"`` (NaN MD and CV) and the next spot starts clean, as
        the stream does.

        Example
        -------
        >>> result = assessor.assess(test.r, test.y)          # doctest: +SKIP
        >>> result.cv.min(), result.alarm.any()               # doctest: +SKIP
        """
        model = self._fitted("model_")
        data = r
        _, channels = _channels(data, aux, model.channel_names, "assess")
        # the model's sample time (its settings' JSON) only to check a Log
        r, y, _ = _signals(r, y, self.sample_time_ if isinstance(r, Log) else None, "assess")
        if strict and isinstance(data, Log) and data.gaps:
            first = data.gaps[0]
            raise _core.DataError(
                f"strict: the log has {len(data.gaps)} gap(s), the first {first.duration:g} s ({first.missing} "
                f"samples) missing after {first.place(data.epoch)}; without strict their spots are reported invalid"
            )
        cycles, names = (data.cycle_lengths(), data.cycle_names()) if isinstance(data, Log) else (None, None)
        return _result(model.assess(r, y, strict, channels, cycles, names), data, model)

    def assess_many(self, runs: Any, strict: bool = False) -> list[Assessment]:
        """``assess`` on many runs at once, in parallel (the GIL released
        once): ``runs`` is a list of (r, y) pairs, of objects with ``r``
        and ``y`` (``hsa.Run``) or of plain ``hsa.Log``s (their sample time
        checked and their spot times from their first stamp, as ``assess``
        does). One Assessment per run, in order."""
        model = self._fitted("model_")
        if model.channel_names:
            raise _core.ParameterError(
                "assess_many takes (r, y) runs; this model has extra channels: assess each with assess()"
            )
        runs = list(runs) if not isinstance(runs, list) else runs
        for i, run in enumerate(runs):
            if isinstance(run, Log):
                if run.cycles:
                    raise _core.ParameterError(f"run {i}: a cyclic log (its cycles): assess it with assess()")
                try:
                    _signals(run, None, self.sample_time_, "assess")
                except _core.HsaError as err:
                    raise type(err)(f"run {i}: {err}") from None
        results = model.assess_many(runs, strict)
        return [_result(result, run if isinstance(run, Log) else None, model) for run, result in zip(runs, results)]

    def stream(self, diagnoser: Any = None) -> "_core.Stream":
        """A streaming assessor: ``push(r, y)`` one sample at a time, a Spot
        every ``window`` samples; equal to ``assess`` on clean data.
        ``push_many(r, y, t=stamps)`` takes logged samples with their time
        stamps, checked as ``read_log`` checks a log's (a gap's samples
        NaN, each spot at its stamp's time). With a fitted
        ``hsa.Diagnoser`` each Spot in alarm carries its ``fault``."""
        model = self._fitted("model_")
        if diagnoser is None:
            return model.stream()
        if not callable(getattr(diagnoser, "_fitted", None)):
            kind = type(diagnoser)
            raise _core.ParameterError(f"diagnoser must be an hsa.Diagnoser (the fitted estimator itself), got "
                                       f"{kind.__module__}.{kind.__qualname__}")
        return model.stream(diagnoser._fitted("model_"))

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
        settings = json.loads(model.settings_json())
        settings["spot"] = "cycle" if settings.pop("whole_cycles", False) else "window"
        assessor = cls(**settings)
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
        """The severity (dB) above which a spot is in alarm: the wider of
        the tolerance bounds on the dB values and on their cube root, k
        the one-sided normal tolerance factor for ``false_alarm_rate``/4 at
        ``alarm_confidence`` (docs/health.md "Alarm"; None for a model file
        of version 1)."""
        return self._fitted("model_").alarm_limit

    @property
    def severity_low_limit_(self) -> float | None:
        """The severity (dB) below which a spot is in alarm (a fault can
        lower the tracking error); None for a model file before version 3."""
        return self._fitted("model_").severity_low_limit

    @property
    def health_limit_(self) -> float | None:
        """The health below which a spot is in alarm: the distance of the
        health inputs beyond its limit, set out of sample (leave-one-out)
        for ``false_alarm_rate``; None for a model file before version 3."""
        return self._fitted("model_").health_limit

    @property
    def feature_names_(self) -> list[str]:
        """The names of ``Assessment.features`` and ``contributions``:
        phi1 .. phip (the paper's), then each extra channel's."""
        return list(self._fitted("model_").feature_names)

    @property
    def health_feature_names_(self) -> list[str]:
        """The names of the health inputs (``Assessment.deviation``'s
        columns): z1 .. zp (Fisher's z of the reflection coefficients;
        phi1 .. phip for a model file before version 5), severity, then
        each extra channel's (docs/health.md)."""
        return list(self._fitted("model_").health_feature_names)

    @property
    def channels_(self) -> list[str]:
        """The extra channels' names, in order."""
        return list(self._fitted("model_").channel_names)
