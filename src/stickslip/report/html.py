"""The report of ``stickslip reproduce`` as one self-contained HTML page (rendering only).

Figures are embedded as base64 ``data:`` URIs and the style sheet is inline: the page loads nothing from
anywhere. :func:`render` turns a :class:`stickslip.report.data.ReportData` into the page's text.
"""

from __future__ import annotations

import base64
import html
import re
from typing import Any

from stickslip.report.captions import caption
from stickslip.report.data import ExperimentData, ReportData
from stickslip.report.tables import Cell, Table, fmt, is_number

__all__ = ["render"]

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0 auto;max-width:1200px;padding:0 1.2em 3em;
color:#1b1f24;line-height:1.45}
h1{margin-top:.8em}h2{border-bottom:2px solid #d0d7de;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.6em}
table{border-collapse:collapse;margin:.6em 0 1em;font-size:.86em;display:block;overflow-x:auto}
th,td{border:1px solid #d0d7de;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f3f5f7}th.group{text-align:center}th[title]{text-decoration:underline dotted;cursor:help}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}td:first-child{white-space:nowrap}
caption{text-align:left;font-weight:600;padding:.3em 0}
.note{font-size:.85em;color:#57606a;margin-top:-.6em}
.banner{background:#fff3cd;border:2px solid #e0a800;padding:.8em 1em;font-weight:600;margin:1em 0}
.ok{color:#1a7f37;font-weight:600}.bad{color:#cf222e;font-weight:600}
figure{display:inline-block;margin:.4em;vertical-align:top;max-width:48%;cursor:zoom-in}
figure:focus{display:block;max-width:100%;cursor:zoom-out;outline:none}
figure img{max-width:100%;height:auto;border:1px solid #d0d7de}
figcaption{font-size:.8em;color:#57606a}
pre{background:#f6f8fa;padding:.6em;overflow-x:auto;font-size:.8em;white-space:pre-wrap}
nav{font-size:.9em;border:1px solid #d0d7de;padding:.6em 1em;margin:1em 0}nav ul{margin:.2em 0}
nav .groups{columns:2}nav .groups ul{break-inside:avoid-column}nav small{color:#57606a}
a.top{position:fixed;right:1em;bottom:1em;background:#f3f5f7;border:1px solid #d0d7de;padding:.3em .6em;
font-size:.85em;text-decoration:none}code{background:#f6f8fa;padding:0 .2em}
"""


def compact_png(png: bytes) -> bytes:
    """``png`` as a 256-colour palette PNG on white (no dithering: the lines stay crisp): about a third of the
    bytes of matplotlib's full-colour RGBA PNG, so the page of every figure stays small. The figure files on disk
    keep their full colour. A PNG that cannot be read is returned unchanged."""
    import io

    from PIL import Image

    try:
        with Image.open(io.BytesIO(png)) as im:
            rgba = im.convert("RGBA")
            flat = Image.new("RGB", rgba.size, (255, 255, 255))
            flat.paste(rgba, mask=rgba.getchannel("A"))
            palette = flat.quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
            out = io.BytesIO()
            palette.save(out, format="PNG", compress_level=9)
    except (OSError, ValueError):
        return png
    small = out.getvalue()
    return small if len(small) < len(png) else png


def _first_figure(e: ExperimentData) -> int | None:
    m = re.search(r"Figs?\.?\s*(\d+)", e.paper)
    return int(m.group(1)) if m else None


def paper_order(experiments: list[ExperimentData]) -> list[ExperimentData]:
    """The experiments in the paper's order: those that reproduce a figure by its first figure's number, then
    the others (ours) in the order given."""
    order = {id(e): i for i, e in enumerate(experiments)}

    def key(e: ExperimentData) -> tuple[int, int]:
        fig = _first_figure(e)
        return (0, fig) if fig is not None else (1, order[id(e)])

    return sorted(experiments, key=key)


def _contents(experiments: list[ExperimentData]) -> str:
    """The nested table of contents: the sections, and under "Every experiment" the paper's figures, then the
    experiments beyond the paper, each with what it reproduces."""

    def item(e: ExperimentData) -> str:
        tag = e.paper[1:-1] if e.paper.startswith("(") and e.paper.endswith(")") else e.paper
        what = f" <small>({_e(tag)})</small>" if tag else ""
        return f'<li><a href="#exp-{_e(e.name)}">{_e(e.name)}</a>{what}</li>'

    paper = [item(e) for e in experiments if _first_figure(e) is not None]
    ours = [item(e) for e in experiments if _first_figure(e) is None]
    groups = ""
    if paper:
        groups += f"<li>The paper's figures<ul>{''.join(paper)}</ul></li>"
    if ours:
        groups += f"<li>Beyond the paper<ul>{''.join(ours)}</ul></li>"
    top = [("run", "The run"), ("params", "Parameter set"), ("closed-loop", "Closed-loop results"),
           ("benchmark", "Benchmark")]  # fmt: skip
    rest = [("deviations", "Deviations from the paper"), ("failed", "What failed")]
    links = "".join(f'<li><a href="#{k}">{v}</a></li>' for k, v in top)
    links += f'<li><a href="#experiments">Every experiment</a><ul class="groups">{groups}</ul></li>'
    links += "".join(f'<li><a href="#{k}">{v}</a></li>' for k, v in rest)
    nav = f'<nav id="contents"><strong>Contents</strong><ul>{links}</ul></nav>'
    return nav + '<a class="top" href="#contents">↑ contents</a>'


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _cell(c: Cell) -> str:
    return f'<td class="num">{_e(fmt(c))}</td>' if is_number(c) else f"<td>{_e(fmt(c))}</td>"


def table_html(t: Table, title: bool = True) -> str:
    """One table (cells escaped, numbers right-aligned at four significant digits), its title as caption, the
    header's groups above it, the header cells' explanations on hover, and its note below."""
    tips = t.tips or [""] * len(t.header)
    head = "".join(f'<th title="{_e(tip)}">{_e(h)}</th>' if tip else f"<th>{_e(h)}</th>"
                   for h, tip in zip(t.header, tips, strict=False))  # fmt: skip
    groups = ""
    if t.groups:
        groups = "<tr>" + "".join(f'<th colspan="{n}" class="group">{_e(g)}</th>' if n > 1 else
                                  f"<th>{_e(g)}</th>" for g, n in t.groups) + "</tr>"  # fmt: skip
    body = "".join("<tr>" + "".join(_cell(c) for c in row) + "</tr>" for row in t.rows)
    cap = f"<caption>{_e(t.title)}</caption>" if title and t.title else ""
    note = f'<p class="note">{_e(t.note)}</p>' if t.note else ""
    return f"<table>{cap}<thead>{groups}<tr>{head}</tr></thead><tbody>{body}</tbody></table>{note}"


def _status(status: str) -> str:
    cls = "ok" if status in ("complete", "kept") else "bad"
    return f'<span class="{cls}">{_e(status)}</span>'


def _experiment(e: ExperimentData) -> str:
    parts = [f'<h3 id="exp-{_e(e.name)}">{_e(e.name)}</h3>']
    paper = ""
    if e.paper:
        ours = e.paper.startswith("(")
        paper = f" — beyond the paper {_e(e.paper)}" if ours else f" — paper: {_e(e.paper)}"
    took = f", {e.elapsed:.1f} s" if e.elapsed is not None else ""
    parts.append(f"<p>{_e(e.summary)}{paper}. Status: {_status(e.status)}{took}.</p>")
    if e.status != "complete":
        parts.append(f'<p class="bad">{_e(e.reason)}</p>')
        if e.error:
            parts.append(f"<pre>{_e(e.error[-4000:])}</pre>")
    for f in e.figures:
        data = base64.b64encode(compact_png(f.png)).decode("ascii")
        parts.append(f'<figure tabindex="0" title="click to enlarge, click elsewhere to shrink">'
                     f'<img src="data:image/png;base64,{data}" alt="{_e(f.name)}">'
                     f"<figcaption>{_e(caption(e.name, f.name, e.summary))} <small>({_e(f.name)})</small>"
                     "</figcaption></figure>")  # fmt: skip
    if e.name == "benchmark" and e.status == "complete":
        parts.append('<p>Its tables: <a href="#benchmark">Benchmark</a>, above.</p>')
    parts += [table_html(t) for t in e.tables]
    if e.log.strip():
        parts.append(f"<details><summary>printed output</summary><pre>{_e(e.log[-20000:])}</pre></details>")
    return "\n".join(parts)


def _meta(m: dict[str, Any]) -> str:
    mach = m.get("machine") or {}
    wall, cpu = m.get("wall_s"), m.get("cpu_s")
    rows = [
        ("command", f"<code>{_e(m.get('command'))}</code>"),
        ("version", _e(f"stickslip {m.get('version')}")),
        ("version of the run", "quick (shortened)" if m.get("quick") else "full"),
        ("status", _status(str(m.get("status")))),
        ("started / ended (UTC)", _e(f"{m.get('started')} / {m.get('ended')}")),
        ("wall time", _e(f"{wall:.1f} s" if isinstance(wall, int | float) else "–")),
        (
            "CPU time of the experiments' processes"
            + ("" if m.get("quick") else " (not the benchmark's sweep workers)"),
            _e(f"{cpu:.1f} s" if isinstance(cpu, int | float) else "–"),
        ),
        ("worker processes", _e(m.get("workers"))),
        (
            "machine",
            _e(
                f"{mach.get('host', '?')}: {mach.get('platform', '?')}, Python {mach.get('python', '?')}, "
                f"{mach.get('cores', '?')} cores"
            ),
        ),
        ("load average (1, 5, 15 min) at start / end", _e(f"{mach.get('load_start')} / {mach.get('load_end')}")),
    ]
    body = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in rows)
    return f"<table><tbody>{body}</tbody></table>"


def render(data: ReportData) -> str:
    """The whole page: command and machine, parameter set, results, every experiment, deviations, failures."""
    m = data.meta
    quick = bool(m.get("quick"))
    title = "stickslip: reproduction report" + (" (quick version)" if quick else "")
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>{_e(title)}</title><style>{_CSS}</style></head><body>", f"<h1>{_e(title)}</h1>"]  # fmt: skip
    if quick:
        out.append('<div class="banner" id="quick-banner">QUICK VERSION: every experiment in its --quick form '
                   "(short horizons, coarse grids, few tuning runs) and the benchmark on 4 robots × 1 seed. The "
                   "numbers check that every path runs; they are not the results. Run <code>stickslip reproduce "
                   "--out DIR</code> for those.</div>")  # fmt: skip
    if data.failures:
        out.append(f'<div class="banner bad">{len(data.failures)} experiment(s) did not complete: '
                   f"{_e(', '.join(n for n, _ in data.failures))} (see “What failed”).</div>")  # fmt: skip
    experiments = paper_order(data.experiments)
    out.append(_contents(experiments))
    out.append(f'<h2 id="run">The run</h2>{_meta(m)}')
    out.append(f'<h2 id="params">Parameter set</h2>{table_html(data.params)}')
    out.append('<h2 id="closed-loop">Closed-loop results: every controller</h2>')
    out.append("<p>Neural self-tuning PID against the fixed PID tuned offline on each scenario (an oracle) and "
               "its hand-designed start; per scenario, every metric of both controllers is under its "
               "experiment below.</p>")  # fmt: skip
    out += [table_html(t) for t in data.closed_loop] or ["<p>No complete closed-loop scenario.</p>"]
    out.append('<h2 id="benchmark">Benchmark: controllers designed on the nominal robot, scored on unknown '
               "robots</h2>")  # fmt: skip
    out += [table_html(t) for t in data.benchmark] or ['<p class="bad">The benchmark did not complete.</p>']
    out.append('<h2 id="experiments">Every experiment</h2>')
    out += [_experiment(e) for e in experiments]
    out.append('<h2 id="deviations">Deviations from the paper</h2>')
    out.append("<p>Each with its reason and the measurement behind it: <em>this run</em> is measured from this "
               "folder's own files; <em>recorded</em> is the README's value (full run). Kinds: model (how the "
               "equations were completed), control (a design choice), result (a claim not "
               "reproduced).</p>")  # fmt: skip
    head = ["kind", "topic", "paper", "here", "why", "shown by", "this run", "recorded"]
    keys = ("kind", "topic", "paper", "ours", "reason", "command", "measured", "recorded")
    rows: list[list[Cell]] = [[d[k] or ("–" if k == "measured" else "") for k in keys] for d in data.deviations]
    out.append(f'<div id="deviation-table">{table_html(Table("", head, rows))}</div>')
    out.append('<h2 id="failed">What failed</h2>')
    if data.failures:
        out.append("<ul>" + "".join(f'<li class="failure"><a href="#exp-{_e(n)}">{_e(n)}</a>: {_e(why)}</li>'
                                    for n, why in data.failures) + "</ul>")  # fmt: skip
    else:
        out.append('<p class="ok">Nothing: every experiment completed.</p>')
    if m.get("missing"):
        out.append(f'<p class="bad">Not run (interrupted): {_e(", ".join(m["missing"]))}.</p>')
    out.append("</body></html>")
    return "\n".join(out) + "\n"
