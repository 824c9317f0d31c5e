"""Small helpers shared by the segment modules: comparisons with the paper, band checks and
Markdown tables."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any


def diff(ours: Mapping[str, Any], paper: Mapping[str, Any]) -> tuple[dict[str, float | None], dict[str, float | None]]:
    """``ours − paper`` and ``100 (ours − paper) / paper`` for every key the paper has a number for."""
    d: dict[str, float | None] = {}
    pct: dict[str, float | None] = {}
    for k, p in paper.items():
        o = ours.get(k)
        if not isinstance(p, int | float) or isinstance(p, bool) or p is None:
            continue
        if not isinstance(o, int | float) or isinstance(o, bool) or o is None:
            d[k] = pct[k] = None
            continue
        d[k] = float(o) - float(p)
        pct[k] = 100.0 * (float(o) - float(p)) / float(p) if p != 0 else None
    return d, pct


def check(name: str, case: str, value: Any, passed: bool, band: str) -> dict[str, Any]:
    """One acceptance-band result (docs/method.md §10 / issue 7)."""
    return {"name": name, "case": case, "value": value, "band": band, "passed": bool(passed)}


def within_pct(ours: float | None, paper: float, pct: float) -> bool:
    return ours is not None and abs(ours - paper) <= pct / 100.0 * abs(paper)


def fmt(v: Any, digits: int = 1) -> str:
    """A number with ``digits`` decimals, ``–`` for none, booleans as yes/no."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    if isinstance(v, list | tuple):
        return " ".join(str(x) for x in v) if v else "–"
    return str(v)


def pair(ours: Any, paper: Any, digits: int = 1) -> str:
    """``ours / paper``."""
    return f"{fmt(ours, digits)} / {fmt(paper, digits)}"


def md_table(header: Sequence[str], rows: Sequence[Sequence[Any]], align: str | None = None) -> str:
    """A GitHub Markdown table; ``align`` is one of ``l``/``r``/``c`` per column (default: first
    column left, the rest right)."""
    align = align or ("l" + "r" * (len(header) - 1))
    marks = {"l": ":---", "r": "---:", "c": ":---:"}
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(marks[a] for a in align) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def checks_markdown(checks: Sequence[Mapping[str, Any]]) -> str:
    """The band checks as a Markdown list, failures first."""
    if not checks:
        return ""
    failed = [c for c in checks if not c["passed"]]
    lines = [f"Acceptance bands: {len(checks) - len(failed)} of {len(checks)} checks pass."]
    if failed:
        lines.append("")
        lines.append("Failing checks:")
        lines.append("")
        lines += [f"- {c['name']} ({c['case']}): {fmt(c['value'], 2)}; band {c['band']}" for c in failed]
    return "\n".join(lines) + "\n"
