"""The paper's experiment (section 4): train on a normal run, assess the four
tests of Table 12, and write ``cv.csv``, ``fig6.png`` and ``report.md``;
beyond the paper, ``health.png`` (severity, health and alarms of the four
tests) and a severity sweep of each fault type in the report.

Everything computed here is a call into the library; this module only
orchestrates runs, averages phases and writes files: the design
(``design``: the tests and the paper's phases), the reproduction
(``reproduction``), the severity sweeps (``sweeps``), the figures
(``figures``) and ``report.md`` (``report``).
"""

from __future__ import annotations

from hsa.experiment.reproduction import Reproduction, SeedPair, format_table, reproduce
from hsa.experiment.sweeps import Sweep

__all__ = ["Reproduction", "SeedPair", "Sweep", "format_table", "reproduce"]
