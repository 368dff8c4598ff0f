"""Browsing a `Results`: the table of its signals (``repr``, Jupyter's ``_repr_html_``) and
`to_dataframe` (pandas, one row per sample of a rate group, units in ``DataFrame.attrs``).

Every signal is listed with its shape, its rate (the period between two samples), its unit
(from the port that produced it, ``metadata["units"]``) and its sample count; the exposed
names of a sub-diagram's outputs (``pca.p_star``) are listed beside the leaf they are.
"""

from __future__ import annotations

import html
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

#: A `diagrams.results.Results` (not imported: results imports this module).
Results = Any

__all__ = ["rate_groups", "rate_text", "signal_rows", "table_html", "table_text",
           "to_dataframe"]


def rate_text(period: Fraction) -> str:
    """``"0.5 ms"``, ``"2 s"``: the period between two samples."""
    p = Fraction(period)
    return f"{float(p * 1000):g} ms" if p < 1 else f"{float(p):g} s"


def _period(res: Results, name: str) -> Fraction:
    return res.stride(name) * res.base


def rate_groups(res: Results) -> dict[Fraction, list[str]]:
    """Sample period (s) -> the signals logged at it, fastest first."""
    out: dict[Fraction, list[str]] = {}
    for name in res.names:
        out.setdefault(_period(res, name), []).append(name)
    return dict(sorted(out.items()))


def signal_rows(res: Results, names: list[str] | None = None) -> list[dict[str, Any]]:
    """One row per signal: name, other names, shape, rate, unit, samples, first and last t."""
    by_leaf: dict[str, list[str]] = {}
    for alias, leaf in sorted(res.aliases.items()):
        by_leaf.setdefault(leaf, []).append(alias)
    rows = []
    for name in names if names is not None else res.names:
        leaf = res.leaf(name)
        v, t = res[leaf], res.time(leaf)
        rows.append({
            "signal": leaf, "also": ", ".join(by_leaf.get(leaf, [])),
            "shape": "×".join(str(d) for d in v.shape[1:]) or "scalar",
            "rate": rate_text(_period(res, leaf)), "unit": res.units.get(leaf, ""),
            "samples": len(v),
            "t": f"{t[0]:g} .. {t[-1]:g} s" if len(t) else "-",
        })
    return rows


_COLUMNS = ("signal", "also", "shape", "rate", "unit", "samples", "t")


def _title(res: Results) -> str:
    m = res.metadata
    t_final = m.get("t_final")
    span = f", t = 0 .. {t_final:g} s" if isinstance(t_final, (int, float)) else ""
    stop = f", stopped: {m['stop_reason']}" if m.get("stop_reason") else ""
    return (f"Results of {m.get('diagram', '?')!r}: {len(res.names)} signals{span}, "
            f"base tick {rate_text(res.base)}{stop}")


def table_text(res: Results, names: list[str] | None = None) -> str:
    """The readable ``repr``: a title line, then an aligned table of every signal."""
    rows = signal_rows(res, names)
    cols = [c for c in _COLUMNS if c != "also" or any(r["also"] for r in rows)]
    width = {c: max([len(c)] + [len(str(r[c])) for r in rows]) for c in cols}
    lines = [_title(res), "  " + "  ".join(c.ljust(width[c]) for c in cols)]
    for r in rows:
        lines.append("  " + "  ".join(
            str(r[c]).rjust(width[c]) if c == "samples" else str(r[c]).ljust(width[c])
            for c in cols))
    return "\n".join(line.rstrip() for line in lines)


def table_html(res: Results) -> str:
    """Jupyter's rich display: the same table as HTML."""
    rows = signal_rows(res)
    head = "".join(f"<th>{c}</th>" for c in _COLUMNS)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(r[c]))}</td>" for c in _COLUMNS)
                   + "</tr>" for r in rows)
    return (f"<p><b>{html.escape(_title(res))}</b></p><table><thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table>")


def _columns(name: str, shape: tuple[int, ...]) -> list[str]:
    if not shape or shape == (1,):
        return [name]
    return [f"{name}[{','.join(str(i) for i in idx)}]" for idx in np.ndindex(*shape)]


def to_dataframe(res: Results, names: list[str] | None = None) -> pd.DataFrame:
    """The signals ``names`` as a `pandas.DataFrame`, one row per sample.

    All the signals must be logged at the same rate (one rate group: `rate_groups`); a
    vector or matrix signal gives one column per component (``"robot.q[0]"``). The index is
    the sample time ``t`` (s); ``df.attrs["units"]`` maps each column to its unit and
    ``df.attrs["signal"]`` to the signal it comes from.

    Raises
    ------
    KeyError
        A name that is not a logged signal.
    ValueError
        Signals of different rates (the message lists each one's rate), or no signal.
    """
    import pandas as pd

    if names is None:
        groups = rate_groups(res)
        if len(groups) > 1:
            raise ValueError("to_dataframe(): the signals are logged at "
                             f"{len(groups)} rates; name signals of one rate: "
                             + "; ".join(f"every {rate_text(p)}: {', '.join(n[:4])}"
                                         + (" ..." if len(n) > 4 else "")
                                         for p, n in groups.items()))
        names = res.names
    if isinstance(names, str):
        names = [names]
    if not names:
        raise ValueError("to_dataframe(): no signal named")
    leaves = [res.leaf(n) for n in names]
    periods = {n: _period(res, leaf) for n, leaf in zip(names, leaves, strict=True)}
    if len(set(periods.values())) > 1:
        raise ValueError("to_dataframe(): one row per sample needs signals of one rate; got "
                         + ", ".join(f"{n} every {rate_text(p)}" for n, p in periods.items()))
    data, units, source = {}, {}, {}
    for name, leaf in zip(names, leaves, strict=True):
        v = res[leaf]
        cols = _columns(name, v.shape[1:])
        flat = v.reshape(len(v), -1)
        for j, col in enumerate(cols):
            data[col] = flat[:, j]
            units[col], source[col] = res.units.get(leaf, ""), name
    index = pd.Index(res.time(leaves[0]), name="t")
    df = pd.DataFrame(data, index=index)
    df.attrs["units"], df.attrs["signal"] = units, source
    return df
