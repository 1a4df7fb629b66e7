"""Optional extras missing: plain progress lines, and a clear error naming
the extra for figures (issue 13). The packages are hidden by putting None
into sys.modules, which makes their import raise ImportError. The whole
`hsa reproduce` without any extra runs in CI's core-only environment
(`.ci/core-only`)."""

import sys

import pytest

import hsa
from hsa import _extras


@pytest.fixture
def without(monkeypatch):
    def hide(*packages):
        for name in packages:
            for loaded in [m for m in sys.modules if m == name or m.startswith(name + ".")]:
                monkeypatch.delitem(sys.modules, loaded)
            monkeypatch.setitem(sys.modules, name, None)

    return hide


def test_progress_without_tqdm_prints_plain_lines(without, capsys):
    without("tqdm")
    bar = _extras.progress(3, "seed pairs", "pair", enabled=True)
    for _ in range(3):
        bar.update(1)
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    # at most one line a second, and always the last
    assert 1 <= len(lines) <= 3
    assert lines[-1].startswith("seed pairs: 3/3 pair")


def test_progress_without_tqdm_is_silent_when_disabled(without, capsys):
    without("tqdm")
    bar = _extras.progress(2, "seed pairs", "pair", enabled=False)
    bar.update(2)
    bar.close()
    assert capsys.readouterr().err == ""


def test_progress_uses_tqdm_when_installed():
    import tqdm
    bar = _extras.progress(1, "x", "it", enabled=False)
    assert isinstance(bar, tqdm.tqdm)
    bar.close()


def test_plotting_without_matplotlib_names_the_extra(without):
    without("matplotlib")
    with pytest.raises(_extras.MissingExtraError, match=r"pip install 'hsa\[plot\]'") as err:
        _extras.pyplot()
    # an hsa error (a ValueError) and an ImportError both
    assert isinstance(err.value, hsa.HsaError) and isinstance(err.value, ImportError)
    assert hsa.MissingExtraError is _extras.MissingExtraError


def test_the_figures_of_reproduce_are_skipped_with_one_line(without, tmp_path, monkeypatch):
    # the figure writers of hsa reproduce without matplotlib; the run itself
    # is replaced by one the figures never get to read
    from hsa.experiment import reproduction as experiment

    without("matplotlib")
    monkeypatch.setattr(experiment, "_run_pair", lambda i, noise: None)
    monkeypatch.setattr(experiment, "_write_csv", lambda result, path: path.write_text("csv"))
    monkeypatch.setattr(experiment, "markdown_report", lambda result, noise: "report")
    with pytest.warns(UserWarning) as caught:
        result = experiment.reproduce(tmp_path, progress=False)
    assert result.notes == ["fig6.png not written: install hsa[plot]",
                            "health.png not written: install hsa[plot]"]
    assert [str(w.message) for w in caught] == result.notes
    assert result.written == ["cv.csv", "report.md"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cv.csv", "report.md"]


@pytest.mark.parametrize("option", ["--plot", "--report"])
def test_assess_without_matplotlib_stops_before_any_work(without, tmp_path, capsys, option):
    # the figure's extra is checked first: no spot CSV written, then an error
    from hsa import cli

    without("matplotlib")
    log, model = tmp_path / "log.csv", tmp_path / "m.json"
    log.write_text("t,r,y\n0,0,0\n")
    model.write_text("{}")  # never read
    code = cli.main(["assess", str(model), str(log), "-o", str(tmp_path / "s.csv"), option, str(tmp_path / "f")])
    assert code == 2 and "pip install 'hsa[plot]'" in capsys.readouterr().err
    assert not (tmp_path / "s.csv").exists()
