"""One self-contained HTML page for a maintenance engineer: the assessment
of a logged run, its figure embedded, to open in a browser and forward.

``write_report(path, assessment, ...)`` is what ``hsa assess --report``
writes. It needs matplotlib for the figure (``hsa[plot]``). No script, no
external file: the page is one file.
"""

from __future__ import annotations

import base64
import html
import io
import os
from typing import Any

import numpy as np

from hsa import _extras
from hsa._paths import write_file
from hsa.assessment import Assessment
from hsa.logs import format_time

#: Spots listed in the table of the worst ones.
WORST = 15
#: The CV the paper calls healthy ("about 0.9") and the level below which a
#: spot is listed as low.
LOW_CV = 0.5


def write_report(
    path: str | os.PathLike[str],
    assessment: Assessment,
    *,
    title: str = "hsa assessment",
    log: Any = None,
    model: Any = None,
    history: Any = None,
    axis: str | None = None,
    diagnoser: Any = None,
) -> None:
    """Writes the HTML page of ``assessment`` to ``path``.

    ``log`` (a ``hsa.Log``) adds its source, sample time and gaps; ``model``
    (a fitted ``hsa.Assessor``) its alarm limit and training summary;
    ``history`` (an ``hsa.History``) and ``axis`` a "Trend" section: the
    axis's recorded runs, the forecast of when its health reaches 0.35;
    ``diagnoser`` (a fitted ``hsa.Diagnoser``) the fault named for each
    spot to look at and for the run. Raises ``hsa.MissingExtraError`` without matplotlib.
    """
    figure = _png(assessment.plot(title=title))
    trend = _trend_section(history, axis) if history is not None and axis is not None else ""
    named = diagnoser.named(assessment) if diagnoser is not None else None
    write_file(path, _page(assessment, title, figure, log, model, trend, named))


def _trend_section(history: Any, axis: str) -> str:
    from hsa.history import DEFAULT_LIMIT, forecast_or_none, forecast_text, trend_figure

    trend = history.trend(axis)
    forecast = forecast_or_none(history, axis)
    figure = _png(trend_figure(trend, forecast, on="health", limit=DEFAULT_LIMIT, title=axis))
    e = html.escape
    return (f"<h2>Trend</h2>\n<p>{len(trend)} recorded runs of axis {e(axis)}; median health reaches "
            f"{DEFAULT_LIMIT:g}: {e(forecast_text(forecast))}.</p>\n"
            f'<img id="trend" alt="median health per recorded run, the limit and the forecast" '
            f'src="data:image/png;base64,{figure}">\n')


def _png(fig: Any) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    _extras.pyplot().close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _page(a: Assessment, title: str, figure: str, log: Any, model: Any, trend: str = "",
          named: tuple[Any, str | None] | None = None) -> str:
    e = html.escape
    epoch = log is not None and log.epoch

    def where(i: int) -> str:
        return e(place(a, i, epoch))

    assessed = a.status == "assessed"
    rows: list[tuple[str, str]] = [("spots", _spots_text(a))]
    if log is not None:
        rows.insert(0, ("log", f"{e(str(log.source))}: {len(log)} samples of {log.sample_time:g} s"))
        for gap in log.gaps:
            rows.append(("gap", e(f"{gap.duration:g} s missing after {gap.place(epoch)}")))
    not_assessed = int((~assessed).sum())
    if not_assessed:
        spots = "spot" if not_assessed == 1 else "spots"
        why = "gaps, non-finite or degenerate windows, the axis standing still"
        if (a.status == "unmatched").any():
            why += "; unmatched: cycles that are not the training move (fit with synchronous=False for different moves)"
        rows.append(("not assessed", f"{not_assessed} {spots}: {e(a.not_assessed_text())} ({why})"))
    if a.tail_samples:
        rows.append(("tail", a.tail_text()))
    verdict = "no assessed spot"
    if assessed.any():
        cv = a.cv[assessed]
        rows.append(("CV (paper)", f"mean {cv.mean():.3f}, min {cv.min():.3f} at {where(int(np.flatnonzero(assessed)[cv.argmin()]))}"))
        rows.append(("severity", f"mean {np.nanmean(a.severity):.1f} dB, max {np.nanmax(a.severity):.1f} dB"))
        if a.health is not None and np.isfinite(a.health).any():
            h = a.health
            rows.append(("health", f"mean {np.nanmean(h):.3f}, min {np.nanmin(h):.3f}"))
        if a.alarm is not None:
            n = int(a.alarm.sum())
            if n:
                first = where(int(np.argmax(a.alarm)))
                verdict = f"FAULT: {n} of {int(assessed.sum())} assessed spots in alarm, the first at {first}"
            else:
                verdict = f"healthy: no spot of {int(assessed.sum())} in alarm"
        else:
            verdict = "no alarm decision (a version-1 model has no health calibration)"
    if model is not None and getattr(model, "health_limit_", None) is not None:
        rows.append(("alarm limits", f"health below {model.health_limit_:.3f}, or severity outside "
                                     f"[{model.severity_low_limit_:.2f}, {model.alarm_limit_:.2f}] dB "
                                     f"(false-alarm rate {model.false_alarm_rate:g} per spot)"))
    elif model is not None and getattr(model, "alarm_limit_", None) is not None:
        rows.append(("alarm limit", f"severity above {model.alarm_limit_:.2f} dB "
                                    f"(false-alarm rate {model.false_alarm_rate:g} per spot)"))
    if named is not None:
        labels, fault = named
        counts = ", ".join(f"{e(str(k))} {int((labels == k).sum())}" for k in sorted(set(labels) - {"normal", ""}))
        rows.append(("fault named", f"{e(fault)} (spots in alarm named: {counts})" if fault else "none (no spot in alarm)"))
        if fault:
            verdict += f"; named {fault}"
    summary = "\n".join(f"<tr><th>{e(k)}</th><td>{v}</td></tr>" for k, v in rows)
    return _TEMPLATE.format(
        title=e(title),
        verdict_class="fault" if verdict.startswith("FAULT") else "ok",
        verdict=e(verdict),
        summary=summary,
        figure=figure,
        trend=trend,
        worst=_worst_table(a, epoch, None if named is None else named[0]),
        explanation=_EXPLANATION,
    )


def place(a: Assessment, i: int, epoch: bool = False) -> str:
    """Where spot ``i`` is, in words: its time, and its cycle's id where
    the spots come from several cycles (time restarts at each)."""
    at = f"t = {format_time(float(a.spot_time[i]), epoch)}"
    return f"cycle {a.cycle[i]}, {at}" if a.cyclic else at


def _spots_text(a: Assessment) -> str:
    """How many spots, and of what: their length, or the cycles they are in."""
    if a.cyclic:
        return f"{len(a)} in {len(np.unique(a.cycle))} cycles"
    if len(a) > 1:
        return f"{len(a)} of {float(a.spot_time[1] - a.spot_time[0]):g} s"
    return f"{len(a)}"


def _worst_table(a: Assessment, epoch: bool = False, faults: Any = None) -> str:
    """The spots in alarm or below LOW_CV, worst health (else CV) first,
    with the feature that dominates each one's MD (and the fault named,
    given ``faults``, a label per spot)."""
    assessed = a.status == "assessed"
    listed = assessed & (a.cv < LOW_CV)
    if a.alarm is not None:
        listed |= a.alarm
    index = np.flatnonzero(listed)
    if index.size == 0:
        return "<p>No spot in alarm or with a CV below 0.5.</p>"
    score = a.health if a.health is not None else a.cv
    index = index[np.argsort(score[index], kind="stable")][:WORST]
    cyclic = a.cyclic
    lines = [
        f"<table class='spots'><tr><th>spot</th>{'<th>cycle</th>' if cyclic else ''}"
        f"<th>{'time' if epoch else 'time, s'}</th><th>CV</th><th>health</th>"
        "<th>severity, dB</th><th>alarm</th><th>MD dominated by</th>"
        + ("<th>fault</th>" if faults is not None else "") + "</tr>"
    ]
    for i in index:
        terms = a.contributions[i]
        j = int(np.argmax(np.abs(terms)))
        share = abs(terms[j]) / max(float(np.abs(terms).sum()), 1e-300)
        health = f"{a.health[i]:.3f}" if a.health is not None else "–"
        alarm = "yes" if a.alarm is not None and a.alarm[i] else ""
        lines.append(
            f"<tr><td>{i}</td>{f'<td>{html.escape(str(a.cycle[i]))}</td>' if cyclic else ''}<td>{format_time(float(a.spot_time[i]), epoch) if epoch else f'{a.spot_time[i]:g}'}</td>"
            f"<td>{a.cv[i]:.3f}</td><td>{health}</td>"
            f"<td>{a.severity[i]:.1f}</td><td>{alarm}</td><td>{_feature_text(a.feature_names[j])} ({share:.0%})</td>"
            + (f"<td class='fault'>{html.escape(str(faults[i]))}</td>" if faults is not None else "") + "</tr>"
        )
    lines.append("</table>")
    more = int(listed.sum()) - len(index)
    if more > 0:
        lines.append(f"<p>and {more} more.</p>")
    return "\n".join(lines)


def _feature_text(name: str) -> str:
    """A feature's name in words: phi2 is "AR coefficient 2"."""
    return f"AR coefficient {name[3:]}" if name.startswith("phi") else html.escape(name)


_EXPLANATION = """
<p><b>CV</b> is the paper's confidence value: about 0.9 while the tracking
error looks like the healthy training run, lower when its shape changed.
<b>Severity</b> is the tracking error's power over the adaptive threshold's,
in dB (about &minus;4 dB on a healthy axis; +10 dB is ten times the power),
so it grades how large a fault is. <b>Health</b> (0 to 1) combines both:
0.9 is a typical healthy spot and it keeps falling as a fault grows.
<b>Alarm</b> is the decision: the health below, or the severity outside,
limits set from the training run so that a healthy spot is in alarm at
most at the stated false-alarm rate.</p>
<p><b>MD dominated by</b> names the feature that contributes most to the
spot's Mahalanobis distance, with its share of the distance: one of the
paper's (phi1, phi2, &hellip;: the difference of an AR coefficient between
the residual and the threshold) or an extra channel's (current:phi1,
&hellip;, current:power, current:level: its residual's AR coefficients,
power and level).
<b>Fault</b> (with a diagnoser) is the fault signature closest to the
direction in which the spot left the healthy range, or "unknown" when it is
far from every signature the diagnoser knows.</p>
"""

_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; color: #222; }}
.verdict {{ font-size: 1.3em; padding: 0.5em 0.8em; border-radius: 4px; }}
.ok {{ background: #e3f4e3; }}
.fault {{ background: #fbe1e1; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
th, td {{ text-align: left; padding: 0.2em 0.8em; border-bottom: 1px solid #ddd; }}
img {{ max-width: 100%; }}
</style>
</head>
<body>
<h1>{title}</h1>
<p class="verdict {verdict_class}" id="verdict">{verdict}</p>
<table class="summary">
{summary}
</table>
<img id="figure" alt="CV, health and severity per spot" src="data:image/png;base64,{figure}">
{trend}<h2>Spots to look at</h2>
{worst}
<h2>What the numbers mean</h2>
{explanation}
</body>
</html>
"""
