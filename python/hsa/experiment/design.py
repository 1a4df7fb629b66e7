"""The paper's experiment as designed (section 4, Table 12): the four tests,
their length, and the phases the paper reports a CV for."""

from __future__ import annotations

DURATION = 600.0
TESTS = ("normal", "amplifier", "sensor", "leakage")

# Phases of each test as spot ranges [start, stop), with what the paper's
# section 4.3 reports for them (None: the paper gives no number).
PHASES: dict[str, list[tuple[str, int, int, float | None, str]]] = {
    "normal": [("whole run", 0, 120, 0.9, "about 0.9 throughout")],
    "amplifier": [
        ("before the fault", 0, 40, 0.9, "fluctuates around 0.9"),
        ("after Ka = 30 at 200 s", 40, 120, None, "abrupt drop at spot 40"),
    ],
    "sensor": [
        ("before the fault", 0, 40, 0.9, "about 0.9"),
        ("after Ks = 0.75 at 200 s", 40, 120, 0.7, "drops to 0.7"),
    ],
    "leakage": [
        ("before the first fault", 0, 30, 0.9, "about 0.9"),
        ("clearance 1.0 mm from 150 s", 30, 60, 0.6, "0.6"),
        ("clearance 1.1 mm from 300 s", 60, 90, 0.55, "about 0.55"),
        ("clearance 1.2 mm from 450 s", 90, 120, 0.4, "about 0.4"),
    ],
}
FAULT_SPOTS = {"normal": [], "amplifier": [40], "sensor": [40], "leakage": [30, 60, 90]}
