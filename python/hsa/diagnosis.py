"""Naming the fault of a spot in alarm (docs/diagnosis.md).

``Diagnoser`` learns a signature per fault label from labelled Assessments
(each spot's deviation from the healthy model of its own axis and
condition, ``Assessment.deviation``) and names the spots of new ones;
``signatures`` makes such Assessments from the simulator, through the
user's fitted model. The computation is in the Rust core
(``hsa_assess::diagnosis``); this module converts types.
"""

from __future__ import annotations

import json
from typing import Any, Sequence

import numpy as np

from hsa import _core
from hsa._estimators import Assessor, NotFittedError, _Estimator, _path
from hsa.assessment import Assessment

#: What a spot not in alarm is named, and a spot in alarm far from every
#: signature.
NORMAL, UNKNOWN = "normal", "unknown"

#: The simulator's hydraulic faults (``signatures``): per name, the plant
#: parameter it changes and, per severity 1, 2, 3, the value (SI).
FAULTS: dict[str, tuple[str, tuple[float, float, float]]] = {
    "amplifier": ("amplifier_gain", (35.0, 30.0, 25.0)),
    "sensor": ("sensor_gain", (0.85, 0.8, 0.75)),
    "leakage": ("clearance", (0.8e-3, 1.0e-3, 1.2e-3)),
    "supply_pressure": ("supply_pressure", (7e6, 6e6, 5e6)),
    "valve_flow": ("rated_flow", (0.9e-3, 0.8e-3, 0.7e-3)),
}


def _deviation(assessment: Assessment, what: str) -> np.ndarray:
    if not isinstance(assessment, Assessment):
        raise _core.ParameterError(f"{what} must be an hsa.Assessment, got {type(assessment).__name__}")
    if assessment.deviation is None or assessment.alarm is None:
        raise _core.DataError(
            f"{what} has no deviations: its model has no health calibration (a version-1 model file)"
        )
    return assessment.deviation


class Diagnoser(_Estimator):
    """Fault signatures learnt from labelled Assessments.

    Parameters
    ----------
    unknown_rate : float
        The probability that a spot of a known fault is named "unknown"
        (default 0.01): the limit of each signature is set for it out of
        sample (docs/diagnosis.md).
    confidence : float
        The confidence of that limit over the training spots (default 0.9).
    all_spots : bool
        Learn from and name every assessed spot, not only those in alarm
        (default False: a spot not in alarm is "normal").

    ``fit(assessments, labels)`` learns one signature per label (one label
    per Assessment; the Assessments may come from different models, one per
    axis or condition, with the same features). ``predict`` names each spot
    of an Assessment, ``predict_proba`` gives the labels' probabilities.
    Learned attributes: ``labels_``, ``feature_names_``, ``signatures_``
    (a dict of arrays, one entry per component of each label's
    signature), ``model_`` (the core diagnoser).
    """

    def __init__(self, unknown_rate: float = 0.01, confidence: float = 0.9, all_spots: bool = False) -> None:
        self.unknown_rate = unknown_rate
        self.confidence = confidence
        self.all_spots = all_spots

    def fit(self, assessments: Sequence[Assessment], labels: Sequence[str]) -> "Diagnoser":
        """Learns a signature per label; returns self.

        Raises ``hsa.DataError`` for a label with fewer than 5 spots to
        learn from (in alarm unless ``all_spots``), assessments of models
        with other features, or a label "normal", "unknown" or empty;
        ``hsa.ParameterError`` for a bad setting."""
        if isinstance(assessments, Assessment):
            raise _core.ParameterError("fit takes a sequence of Assessments (one label each), not one Assessment")
        assessments = _listed(assessments, "assessments")
        labels = _labels(labels)
        if len(labels) != len(assessments):
            raise _core.DataError(
                f"{len(labels)} labels for {len(assessments)} assessments: give one label per assessment"
            )
        if not assessments:
            raise _core.DataError("no assessments to learn from")
        deviations = [_deviation(a, f"assessment {i}") for i, a in enumerate(assessments)]
        names = list(assessments[0].health_feature_names)
        for i, a in enumerate(assessments):
            if list(a.health_feature_names) != names:
                raise _core.DataError(
                    f"assessment {i} has features {list(a.health_feature_names)}, assessment 0 has {names}: "
                    "a diagnoser learns from models with the same features"
                )
        self.model_ = _core.fit_diagnoser(
            names,
            labels,
            deviations,
            [a.alarm for a in assessments],
            unknown_rate=self.unknown_rate,
            confidence=self.confidence,
            all_spots=self.all_spots,
        )
        return self

    def _named(self, assessment: Assessment, all_spots: bool | None) -> tuple[list[str], np.ndarray, str | None]:
        model = self._fitted("model_")
        deviation = _deviation(assessment, "the assessment")
        model.check_features(list(assessment.health_feature_names))
        return model.name(deviation, assessment.alarm, all_spots)

    def predict(self, assessment: Assessment, all_spots: bool | None = None) -> np.ndarray:
        """One label per spot: a fault's, "unknown" (in alarm, far from
        every signature), "normal" (not in alarm, unless ``all_spots``), or
        "" (a spot not assessed)."""
        labels, _, _ = self._named(assessment, all_spots)
        return np.array(labels, dtype=object)

    def predict_proba(self, assessment: Assessment, all_spots: bool | None = None) -> np.ndarray:
        """Spots x ``labels_``: each label's probability (NaN for a spot
        not named)."""
        return self._named(assessment, all_spots)[1]

    def diagnose(self, assessment: Assessment, all_spots: bool | None = None) -> str | None:
        """The fault of the whole run: the label its named spots get most
        often ("unknown" among them), None when no spot is named (no spot
        in alarm)."""
        return self._named(assessment, all_spots)[2]

    def named(self, assessment: Assessment, all_spots: bool | None = None) -> tuple[np.ndarray, str | None]:
        """``predict`` and ``diagnose`` in one pass: the label per spot and
        the run's fault."""
        labels, _, verdict = self._named(assessment, all_spots)
        return np.array(labels, dtype=object), verdict

    @property
    def labels_(self) -> list[str]:
        return list(self._fitted("model_").labels)

    @property
    def feature_names_(self) -> list[str]:
        return list(self._fitted("model_").feature_names)

    @property
    def signatures_(self) -> dict[str, np.ndarray]:
        """A dict of arrays with one entry per component of each label's
        signature (one per Assessment it was learnt from): label, spots,
        Ledoit-Wolf shrinkage, median size |d|, the unknown limit on Q, and
        the mean direction (components x deviations)."""
        model = self._fitted("model_")
        label, spots, shrinkage, size, limit = model.signature_table()
        return {"label": np.array(label, dtype=object), "spots": spots, "shrinkage": shrinkage,
                "median_size": size, "limit": limit, "direction": model.directions()}

    def save(self, path: Any) -> None:
        """Writes the versioned JSON diagnoser file atomically."""
        self._fitted("model_").save(_path(path))

    @classmethod
    def load(cls, path: Any) -> "Diagnoser":
        """Reads a diagnoser file written by ``save``."""
        return cls._from_model(_core.Diagnoser.load(_path(path)))

    @classmethod
    def _from_model(cls, model: "_core.Diagnoser") -> "Diagnoser":
        diagnoser = cls(**json.loads(model.settings_json()))
        diagnoser.model_ = model
        return diagnoser


def _labels(labels: Any) -> list[str]:
    """The fault labels as names: str, or integer codes written as text; a
    missing label (None, NaN: an empty cell of a frame) is an error naming
    its place, not the fault "None" or "nan"."""
    labels = [labels] if isinstance(labels, str) else _listed(labels, "labels")
    for i, label in enumerate(labels):
        if not isinstance(label, (str, int, np.integer)) or isinstance(label, (bool, np.bool_)):
            missing = label is None or (isinstance(label, float) and label != label)
            raise _core.ParameterError(f"labels[{i}] = {label!r}: a fault label is a name (str) or an integer "
                                       "code" + (" (a missing label?)" if missing else ""))
    return [str(label) for label in labels]


def _listed(values: Any, what: str) -> list:
    try:
        return list(values)
    except TypeError:
        raise _core.ParameterError(f"{what} must be one value or a sequence of them, got {values!r}") from None


def signatures(
    assessor: Assessor,
    faults: Sequence[str] | None = None,
    severities: Sequence[int] | int = (1, 2, 3),
    seed: int = 1,
    duration: float = 600.0,
    noise_std: float = 2e-4,
    params: "_core.PlantParams | None" = None,
) -> tuple[list[Assessment], list[str]]:
    """Assessments of the simulator's hydraulic faults through ``assessor``,
    ready for ``Diagnoser().fit(*signatures(assessor))``.

    Each fault of ``faults`` (a name or names; default: all of ``FAULTS``:
    amplifier gain, sensor gain, leakage, supply pressure, valve rated
    flow) at each severity of ``severities`` (of 1, 2, 3: see ``FAULTS``;
    default all three, as ``hsa signatures``) is simulated
    from t = 0 for ``duration`` s with ``params`` (default: the paper's
    plant), measurement noise ``noise_std`` (m) and ``seed``, recording the
    channels the assessor's model has (``current``, ``pa``, ``pb``), and
    assessed. Returns the Assessments and their labels (the fault names).
    A user with no labelled history of their own starts from the twin.
    """
    if not isinstance(assessor, Assessor):
        raise _core.ParameterError(f"signatures takes a fitted hsa.Assessor, not {type(assessor).__name__}")
    if "model_" not in assessor.__dict__:
        raise NotFittedError("the assessor is not fitted yet: call fit() first")
    if assessor.spot_ == "cycle":
        # each simulated run would be one spot, or (with the synchronous
        # average) a cycle unlike the training move, not assessed
        raise _core.ParameterError(
            "the model takes one spot per cycle of a cyclic log; the simulator runs no such cycles: "
            "learn the signatures from logs of known faults (Diagnoser().fit, hsa signatures --learn LABEL=LOG)"
        )
    names = list(FAULTS) if faults is None else [faults] if isinstance(faults, str) else _listed(faults, "faults")
    unknown = [f for f in names if f not in FAULTS]
    if unknown:
        raise _core.ParameterError(f"unknown fault {unknown[0]!r}; the simulator's: {', '.join(FAULTS)}")
    severities = [severities] if isinstance(severities, (int, float, np.number)) else _listed(severities, "severities")
    for severity in severities:
        if not isinstance(severity, (int, np.integer)) or isinstance(severity, bool) or severity not in (1, 2, 3):
            raise _core.ParameterError(f"severity must be 1, 2 or 3, got {severity!r}")
    channels = assessor.channels_
    missing = [c for c in channels if c not in ("current", "pa", "pb", "force", "x")]
    if missing:
        raise _core.ParameterError(
            f"the simulator does not record channel {missing[0]!r} (it records current, pa, pb, force, x)"
        )
    specs, labels = [], []
    for name in names:
        parameter, values = FAULTS[name]
        for severity in severities:
            fault = _core.Fault(time=0.0, **{parameter: values[severity - 1]})
            specs.append({"duration": duration, "noise_std": noise_std, "seed": seed, "faults": [fault],
                          "params": params, "sample_time": assessor.sample_time_})
            labels.append(name)
    runs = _core.simulate_many(specs)
    assessments = [
        assessor.assess(run.r, run.y, aux={c: getattr(run, c) for c in channels} or None) for run in runs
    ]
    return assessments, labels
