"""`hsa reproduce` on one seed pair: the files it promises, with the right shape."""

import csv
import subprocess
import sys

import numpy as np
import pytest


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    proc = subprocess.run(
        [sys.executable, "-m", "hsa.cli", "reproduce", "--out", str(out), "--quiet"],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return out, proc.stdout


def test_cv_csv_has_the_promised_columns_and_rows(results):
    out, _ = results
    with open(out / "cv.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["spot", "time_s", "normal", "amplifier", "sensor", "leakage"]
    body = np.array(rows[1:], dtype=float)
    assert body.shape == (120, 6)
    np.testing.assert_array_equal(body[:, 0], np.arange(120))
    np.testing.assert_allclose(body[:, 1], 5.0 * np.arange(120))
    assert np.all((body[:, 2:] >= 0) & (body[:, 2:] <= 1))
    # the faults show: each faulty test's CV falls after its (first) fault spot
    normal, amplifier, sensor, leakage = body[:, 2:].T
    assert amplifier[40:].mean() < amplifier[1:40].mean() - 0.1
    assert sensor[40:].mean() < sensor[1:40].mean() - 0.1
    assert leakage[30:].mean() < leakage[1:30].mean() - 0.1
    assert normal[1:].mean() > 0.75


def test_fig6_is_a_real_png(results):
    out, _ = results
    data = (out / "fig6.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width >= 600 and height >= 600
    assert len(data) > 20_000  # four curves, not an empty canvas


def test_health_figure_is_a_real_png(results):
    out, _ = results
    data = (out / "health.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 20_000


def test_report_has_the_health_section_and_the_sweeps(results):
    out, _ = results
    report = (out / "report.md").read_text()
    assert "## Beyond the paper: severity, health and alarms" in report
    for label in ("| clearance (mm) |", "| Ka (mA/m) |", "| Ks |"):
        header = report.splitlines().index(next(line for line in report.splitlines() if line.startswith(label)))
        rows = report.splitlines()[header + 2 : header + 10]
        assert all(row.startswith("| ") for row in rows), label
        severity = [float(row.split("|")[2]) for row in rows]
        health = [float(row.split("|")[3]) for row in rows]
        # every sweep grades: severity up, health down, size by size
        assert all(b > a for a, b in zip(severity, severity[1:])), (label, severity)
        assert all(b < a for a, b in zip(health, health[1:])), (label, health)
    assert report.count("Monotonicity: severity 1.00, health 1.00.") == 3
    assert "False alarms: 0 in 230 healthy spots" in report


def test_report_has_every_row(results):
    out, stdout = results
    report = (out / "report.md").read_text()
    phases = [
        ("normal", "0-119"), ("amplifier", "0-39"), ("amplifier", "40-119"), ("sensor", "0-39"),
        ("sensor", "40-119"), ("leakage", "0-29"), ("leakage", "30-59"), ("leakage", "60-89"),
        ("leakage", "90-119"),
    ]
    table = [line for line in report.splitlines() if line.startswith("| ") and "|---" not in line]
    for test, spots in phases:
        assert any(line.startswith(f"| {test} |") and f"| {spots} |" in line for line in table), (test, spots)
    for needle in ("observer neurons", "threshold neurons", "shape a", "AIC order", "leakage grading"):
        assert needle in report
    # the printed table has the same nine rows
    assert sum(line.split()[0] in {"normal", "amplifier", "sensor", "leakage"} for line in stdout.splitlines()) == 9
