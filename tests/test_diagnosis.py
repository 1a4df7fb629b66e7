"""The diagnoser (docs/diagnosis.md): the deviation and the naming against
the NumPy reference (and scikit-learn's Ledoit-Wolf), what it names on the
simulator's five faults and across loads (examples/diagnosis.py's
protocols, seeds fixed), and its interfaces: pickling, files, the stream,
the fleet, the history, the CLI and the report.

What is asserted on the simulator is what the method gives, with margin
(README, "Diagnosis"): the sensor-gain fault is named valve flow on about
a third of its spots (their signatures coincide at these severities), so
the issue's 0.95 is not met and not asserted.
"""

import json
import pickle
import subprocess
import sys

import numpy as np
import pytest

import hsa
import example_scripts
from hsa import _core
from reference import diagnosis as ref
from reference import health as ref_health

example = example_scripts.load("diagnosis")


@pytest.fixture(scope="module")
def plain():
    """A model without extra channels and a short library of three faults."""
    run = hsa.simulate("normal", duration=300.0, noise_std=2e-4, seed=1)
    model = hsa.Assessor().fit(run.r, run.y)
    library = hsa.signatures(model, faults=["amplifier", "leakage", "supply_pressure"], severities=(2, 3),
                             seed=2, duration=300.0)
    return model, library


@pytest.fixture(scope="module")
def hydraulic():
    """The simulator protocol: the library at severities 1-3 (seed 2), the
    faults between them (seed 3)."""
    model = example.healthy_model()
    library = hsa.signatures(model, severities=(1, 2, 3), seed=2)
    named = example.between_severities(model, 3)
    return model, library, named


def test_the_deviation_is_the_whitened_health_input(plain):
    model, (assessments, _) = plain
    training = model.training_
    inputs = ref_health.health_inputs(training.residual, training.threshold)
    a = assessments[0]
    expected = ref.deviations(inputs, ref_health.health_inputs(a.residual, a.threshold))
    assert a.deviation.shape == (len(a), 4)
    np.testing.assert_allclose(a.deviation, expected, rtol=1e-7, atol=1e-7 * np.abs(expected).max())
    # the healthy spots: about unit variance in every direction
    healthy = training.deviation[1:]
    assert abs(float(np.mean(np.sum(healthy**2, axis=1))) - 4) < 0.5


def test_ledoit_wolf_is_scikit_learns():
    from sklearn.covariance import ledoit_wolf

    rng = np.random.default_rng(5)
    u = rng.normal(size=(30, 6)) @ rng.normal(size=(6, 6))
    _, cov, rho = ref.ledoit_wolf(u)
    expected, shrinkage = ledoit_wolf(u)
    np.testing.assert_allclose(cov, expected, rtol=1e-12)
    assert rho == pytest.approx(shrinkage, rel=1e-12)


@pytest.mark.parametrize("all_spots", [False, True])
def test_the_diagnoser_is_the_reference(plain, all_spots):
    _, (assessments, labels) = plain
    diagnoser = hsa.Diagnoser(all_spots=all_spots).fit(assessments, labels)
    signatures = ref.fit([(l, a.deviation, a.alarm) for a, l in zip(assessments, labels)], all_spots=all_spots)
    assert diagnoser.labels_ == list(signatures) == sorted(set(labels))
    table = diagnoser.signatures_
    components = [c for label in signatures for c in signatures[label]]
    assert list(table["label"]) == [label for label in signatures for _ in signatures[label]]
    np.testing.assert_array_equal(table["spots"], [c["spots"] for c in components])
    np.testing.assert_allclose(table["shrinkage"], [c["shrinkage"] for c in components], rtol=1e-9)
    np.testing.assert_allclose(table["limit"], [c["limit"] for c in components], rtol=1e-7)
    np.testing.assert_allclose(table["direction"], [c["mean"] for c in components], rtol=1e-9, atol=1e-12)
    for a in assessments:
        names, proba = ref.name(signatures, a.deviation, a.alarm, all_spots)
        assert list(diagnoser.predict(a)) == names
        np.testing.assert_allclose(diagnoser.predict_proba(a), proba, rtol=1e-7, atol=1e-9)


def test_faults_are_named_between_the_severities_learnt(hydraulic):
    """Measured (README): 0.98-0.99 of the alarmed spots named right for
    four faults, 0.63 for the sensor gain (named valve flow), 0.91
    balanced."""
    _, library, named = hydraulic
    result = example.confusion(hsa.Diagnoser().fit(*library), *named)
    for fault in ("amplifier", "leakage", "supply_pressure", "valve_flow"):
        assert result["right"][fault] >= 0.95, (fault, result["right"])
    assert result["right"]["sensor"] >= 0.55
    assert result["balanced"] >= 0.9
    unknown = sum(row["unknown"] for row in result["counts"].values()) / sum(
        sum(row.values()) for row in result["counts"].values())
    assert unknown <= 0.03  # the stated unknown_rate is 0.01


def test_a_fault_left_out_of_the_library_is_unknown(hydraulic):
    """Measured: supply pressure 1.00, leakage 0.85, amplifier 0.20; the
    sensor gain and the valve flow stand in for each other (0.11, 0.12)."""
    _, library, named = hydraulic
    share = example.left_out_unknown(library, named)
    assert share["supply_pressure"] >= 0.95 and share["leakage"] >= 0.5, share
    assert min(share.values()) < 0.5  # the limit of this design, stated in the README


def test_signatures_carry_over_to_another_load():
    """Learnt through the 10 kg model, named through the 40 kg one's
    (measured 0.90 balanced, the sensor gain 0.66; runs of 300 s here)."""
    result = example.load(duration=300.0)
    assert result["balanced"] >= 0.85, result["right"]
    for fault in ("amplifier", "leakage", "supply_pressure", "valve_flow"):
        assert result["right"][fault] >= 0.9, (fault, result["right"])


def test_the_stream_names_spots_as_the_batch(hydraulic):
    model, library, named = hydraulic
    diagnoser = hsa.Diagnoser().fit(*library)
    run = hsa.simulate(None, duration=200.0, noise_std=2e-4, seed=9, faults=[hsa.Fault(time=50.0, clearance=1.1e-3)])
    batch = diagnoser.predict(model.assess(run.r, run.y, aux=example._channels(run, model.channels_)))
    # the stream takes (r, y) only: a model without channels
    plain_model = hsa.Assessor().fit(*_healthy_ry())
    plain_library = hsa.signatures(plain_model, faults=["amplifier", "leakage"], severities=(2,), duration=300.0)
    plain_diagnoser = hsa.Diagnoser().fit(*plain_library)
    stream = plain_model.stream(plain_diagnoser)
    spots = stream.push_many(run.r, run.y)
    expected = plain_diagnoser.predict(plain_model.assess(run.r, run.y))
    got = [s.fault if s.fault is not None else ("normal" if s.status == "assessed" else "") for s in spots]
    assert got == list(expected)
    assert sum(f == "leakage" for f in got) >= 20
    assert (batch[10:] == "leakage").mean() > 0.9  # the leak from spot 10 (50 s)
    with pytest.raises(hsa.ParameterError, match="channels"):
        model.stream(plain_diagnoser)  # the stream is for models of (r, y) alone
    with pytest.raises(hsa.DataError, match="features"):
        plain_model.stream(diagnoser)


def _healthy_ry():
    run = hsa.simulate("normal", duration=300.0, noise_std=2e-4, seed=1)
    return run.r, run.y


def test_it_pickles_saves_and_loads(plain, tmp_path):
    _, (assessments, labels) = plain
    diagnoser = hsa.Diagnoser(unknown_rate=0.02).fit(assessments, labels)
    copy = pickle.loads(pickle.dumps(diagnoser))
    path = tmp_path / "diagnoser.json"
    diagnoser.save(path)
    loaded = hsa.Diagnoser.load(path)
    assert loaded.get_params() == diagnoser.get_params() == copy.get_params()
    for other in (copy, loaded):
        np.testing.assert_array_equal(other.predict_proba(assessments[0]), diagnoser.predict_proba(assessments[0]))
    document = json.loads(path.read_text())
    assert document["format"] == "hsa-diagnoser" and document["version"] == 2
    document["signatures"][0]["components"][0]["limit"] = -1.0
    path.write_text(json.dumps(document))
    with pytest.raises(hsa.DataError, match="damaged since it was written"):  # the checksum
        hsa.Diagnoser.load(path)
    del document["checksum"]  # edited on purpose: validated as it is
    path.write_text(json.dumps(document))
    with pytest.raises(hsa.DataError, match="out-of-range"):
        hsa.Diagnoser.load(path)
    document["version"] = 9
    path.write_text(json.dumps(document))
    with pytest.raises(hsa.DataError, match=r"invalid diagnoser file: .*diagnoser.json: version"):
        hsa.Diagnoser.load(path)


def test_bad_use_is_a_clear_error(plain, hydraulic):
    model, (assessments, labels) = plain
    with pytest.raises(hsa.NotFittedError):
        hsa.Diagnoser().predict(assessments[0])
    with pytest.raises(hsa.NotFittedError):
        hsa.signatures(hsa.Assessor())
    with pytest.raises(hsa.DataError, match="one label per assessment"):
        hsa.Diagnoser().fit(assessments, labels[:-1])
    for reserved in ("normal", "unknown", ""):
        with pytest.raises(hsa.DataError, match="fault label"):
            hsa.Diagnoser().fit(assessments[:1], [reserved])
    with pytest.raises(hsa.DataError, match="must not be empty or blank"):
        hsa.Diagnoser().fit(assessments[:1], [" "])
    # a missing label (an empty cell of a frame) is not the fault "None" or "nan"
    for missing in (None, float("nan")):
        with pytest.raises(hsa.ParameterError, match=r"labels\[1\] = .*a fault label is a name .*a missing label\?"):
            hsa.Diagnoser().fit(assessments[:2], [labels[0], missing])
    with pytest.raises(hsa.ParameterError, match=r"labels\[0\] = 1.5"):
        hsa.Diagnoser().fit(assessments[:1], [1.5])
    fitted = hsa.Diagnoser().fit(assessments, labels)
    with pytest.raises(hsa.ParameterError, match=r"an hsa.Diagnoser \(the fitted estimator itself\), got "
                                                 r"hsa._core.Diagnoser"):
        model.stream(fitted.model_)
    for rate in (0.7, 1e-17):  # 1 - 1e-17 is 1: it said the spots were too few
        with pytest.raises(hsa.ParameterError, match="unknown_rate"):
            hsa.Diagnoser(unknown_rate=rate).fit(assessments, labels)
    with pytest.raises(hsa.ParameterError, match="unknown fault"):
        hsa.signatures(model, faults=["bearing"])
    # one name is one fault, not its letters
    with pytest.raises(hsa.ParameterError, match="unknown fault 'bearing'"):
        hsa.signatures(model, faults="bearing")
    with pytest.raises(hsa.ParameterError, match="faults must be one value or a sequence"):
        hsa.signatures(model, faults=3)
    for severities in (4, 2.0, (2.0,), (True,)):
        with pytest.raises(hsa.ParameterError, match="severity must be 1, 2 or 3"):
            hsa.signatures(model, faults="leakage", severities=severities)
    # a healthy run has (nearly) no spot in alarm to learn from
    with pytest.raises(hsa.DataError, match='"healthy": 0 spots in alarm.*5 needed'):
        hsa.Diagnoser().fit([model.training_], ["healthy"])
    # a diagnoser of other features
    diagnoser = hsa.Diagnoser().fit(assessments, labels)
    other = hydraulic[2][0][0]
    with pytest.raises(hsa.DataError, match="features"):
        diagnoser.predict(other)
    with pytest.raises(hsa.DataError, match="features"):
        hsa.Diagnoser().fit([assessments[0], other], ["a", "b"])
    with pytest.raises(hsa.ParameterError, match="Assessment"):
        diagnoser.predict(np.zeros((3, 4)))


def test_the_fleet_names_faults_and_records_them(plain, tmp_path):
    pandas = pytest.importorskip("pandas")
    model, (assessments, labels) = plain
    diagnoser = hsa.Diagnoser().fit(assessments, labels)
    healthy = hsa.simulate("normal", duration=300.0, noise_std=2e-4, seed=1)
    leaking = hsa.simulate(None, duration=300.0, noise_std=2e-4, seed=4, faults=[hsa.Fault(time=0.0, clearance=1.1e-3)])
    def frame(b):
        return pandas.concat([pandas.DataFrame({"axis": "A", "t": healthy.t, "r": healthy.r, "y": healthy.y}),
                              pandas.DataFrame({"axis": "B", "t": b.t, "r": b.r, "y": b.y})])

    fleet = hsa.Fleet(by="axis").fit(frame(healthy))
    frame = frame(leaking)
    history = hsa.History(tmp_path / "plant.db")
    table = fleet.assess(frame, diagnoser=diagnoser, history=history, at=1.7e9)
    assert "fault" in table.columns
    b = table[table.axis == "B"]
    assert (b.fault == "leakage").mean() > 0.9
    assert set(table[table.axis == "A"].fault) <= {"normal", "unknown", *diagnoser.labels_}
    assert history.trend("B").diagnosis.iloc[0] == "leakage"
    assert "fault" not in fleet.assess(frame).columns


def test_the_cli_learns_names_and_reports(plain, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    from test_cli import write_log
    from hsa.cli import ALARM_STATUS, main

    model, _ = plain
    model_path = tmp_path / "model.json"
    model.save(model_path)
    library = tmp_path / "signatures.json"
    assert main(["signatures", str(model_path), "-o", str(library), "--faults", "amplifier,leakage",
                 "--severities", "2", "--quiet"]) == 0
    assert hsa.Diagnoser.load(library).labels_ == ["amplifier", "leakage"]
    run = hsa.simulate(None, duration=200.0, noise_std=2e-4, seed=6, faults=[hsa.Fault(time=0.0, clearance=1.0e-3)])
    log = tmp_path / "leak.csv"
    write_log(log, run)
    out = tmp_path / "spots.csv"
    assert main(["diagnose", str(model_path), str(library), str(log), "-o", str(out), "--quiet",
                 "--fail-on-alarm"]) == ALARM_STATUS
    lines = out.read_text().splitlines()
    assert lines[0].endswith(",fault") and sum(line.endswith(",leakage") for line in lines) >= 30
    # several logs are several runs: a healthy one is not given the leak's fault
    healthy = tmp_path / "healthy.csv"
    write_log(healthy, hsa.simulate("normal", duration=100.0, noise_std=2e-4, seed=7))
    done = subprocess.run([sys.executable, "-m", "hsa", "diagnose", str(model_path), str(library), str(healthy),
                           str(log), "--fail-on-alarm"], capture_output=True, text=True, timeout=300)
    assert done.returncode == ALARM_STATUS, done.stderr
    assert f"{healthy}: fault: none named (no spot in alarm)" in done.stdout, done.stdout
    assert f"{log}: fault: leakage" in done.stdout, done.stdout
    # from labelled logs
    learnt = tmp_path / "learnt.json"
    assert main(["signatures", str(model_path), "-o", str(learnt), "--learn", f"leak={log}", "--quiet"]) == 0
    assert hsa.Diagnoser.load(learnt).labels_ == ["leak"]
    capsys.readouterr()
    assert main(["signatures", str(model_path), "-o", str(learnt), "--learn", f"leak={log}", "--learn",
                 f"other={log}", "--quiet"]) == 2
    assert "is given twice" in capsys.readouterr().err
    report = tmp_path / "report.html"
    assert main(["assess", str(model_path), str(log), "--diagnoser", str(library), "--report", str(report),
                 "--quiet"]) == 0
    page = report.read_text()
    assert "named leakage" in page and "<th>fault</th>" in page
    assert main(["signatures", str(model_path), "-o", str(learnt), "--learn", "no-equals-sign", "--quiet"]) == 2


def test_a_version_1_model_has_no_deviation(plain):
    model, (assessments, labels) = plain
    from test_health import _version_1

    old = hsa.Assessor._from_model(_core.Assessor(_version_1(model.model_.to_json())))
    run = hsa.simulate(None, duration=100.0, noise_std=2e-4, seed=3)
    result = old.assess(run.r, run.y)
    assert result.deviation is None
    diagnoser = hsa.Diagnoser().fit(assessments, labels)
    with pytest.raises(hsa.DataError, match="no deviations"):
        diagnoser.predict(result)


def test_a_diagnoser_names_only_through_a_model_of_its_health_features(plain):
    """A version-4 model file's health inputs are the AR coefficients, a
    version-5 model's Fisher's z of the reflection coefficients: a
    diagnoser learnt through one does not name through the other."""
    model, (assessments, labels) = plain
    document = json.loads(model.model_.to_json())
    del document["checksum"]  # came with version 6
    document["version"] = 4
    del document["health"]["ar_feature"]
    old = hsa.Assessor._from_model(_core.Assessor(json.dumps(document)))
    assert old.health_feature_names_ == ["phi1", "phi2", "phi3", "severity"]
    assert model.health_feature_names_ == ["z1", "z2", "z3", "severity"]
    run = hsa.simulate("leakage", duration=300.0, noise_std=2e-4, seed=4)
    new_result, old_result = model.assess(run.r, run.y), old.assess(run.r, run.y)
    assert old_result.health_feature_names == ("phi1", "phi2", "phi3", "severity")
    diagnoser = hsa.Diagnoser().fit(assessments, labels)
    assert diagnoser.feature_names_ == ["z1", "z2", "z3"]
    assert (diagnoser.predict(new_result) == "leakage").sum() > 0
    with pytest.raises(hsa.DataError, match=r"\[z1, z2, z3\].*\[phi1, phi2, phi3\].*learn the signatures"):
        diagnoser.predict(old_result)
    # learnt through the old model, it names through it (a diagnoser file of
    # version 1 kept exactly these names)
    old_diagnoser = hsa.Diagnoser(all_spots=True).fit([old_result], ["leakage"])
    assert old_diagnoser.feature_names_ == ["phi1", "phi2", "phi3"]
    assert set(old_diagnoser.predict(old_result, all_spots=True)) <= {"leakage", "unknown", "normal", ""}
