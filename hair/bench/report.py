"""The quality benchmark's text report: the overall table, the tables by condition group, and ``hair``'s
verdicts against each estimator, as ``hair bench quality`` prints them (here, so tests and scripts reach
them without the command line)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hair.bench.quality import best_threshold, label, summarise
from hair.bench.verdicts import MIN_REACHES, verdicts_against

__all__ = ["by_group_report", "overall_report", "verdict_report"]


def overall_report(overall: Sequence[dict[str, Any]]) -> str:
    """One line per estimator (and peer threshold): final accuracy, median lock, wrong commits, mean lock."""
    lines = [f"\n{'estimator':<24}{'final acc':>10}{'median lock':>13}{'wrong':>8}{'mean lock':>11}"]
    for r in overall:
        lines.append(f"{r['estimator']:<24}{r['final_accuracy']:>10.3f}{r['median_lock_fraction']:>13.3f}"
                     f"{r['wrong_commits']:>8.3f}{r['mean_lock_fraction']:>11.3f}")
    return "\n".join(lines)


def by_group_report(rows: Sequence[dict[str, Any]], overall: Sequence[dict[str, Any]], reaches: Sequence
                    ) -> tuple[str, list[dict[str, Any]]]:
    """A table per condition group of the reaches (every source's), peers at their best threshold; and
    the summary rows behind it."""
    groups = tuple(dict.fromkeys(g for r in reaches for g in r.condition.groups()))
    keep = {r["estimator"] for r in best_threshold(overall).values()}
    by_group = [r for g in groups for r in summarise([x for x in rows if label(x) in keep], by=g)]
    lines = []
    for g in groups:
        lines.append(f"\nby {g} (peers at their best threshold): final acc / median lock / wrong")
        values = sorted({r["group"] for r in by_group if r["group"] in {x[g] for x in rows if g in x}})
        width = max([20, *(len(v) + 2 for v in values)])
        lines.append(f"{'':<24}" + "".join(f"{v:>{width}}" for v in values))
        for name in sorted(keep):
            cells = {r["group"]: r for r in by_group if r["estimator"] == name and r["group"] in values}
            lines.append(f"{name:<24}" + "".join(
                f"{cells[v]['final_accuracy']:>{width - 12}.2f}/{cells[v]['median_lock_fraction']:.2f}/"
                f"{cells[v]['wrong_commits']:.2f}" if v in cells else f"{'':>{width}}" for v in values))
    return "\n".join(lines), by_group


def verdict_report(rows: Sequence[dict[str, Any]], overall: Sequence[dict[str, Any]], n_reaches: int
                   ) -> tuple[str, list[dict[str, Any]]]:
    """``hair`` against each other estimator at its best threshold, with the rows of the verdicts'
    intervals; empty when ``hair`` is not compared with anything."""
    best = best_threshold(overall)
    if "hair" not in best or len(best) < 2:
        return "", []
    lines = ["\nhair against each estimator at its best threshold (accuracy / lock / wrong):"]
    verdict_rows: list[dict[str, Any]] = []
    for v in verdicts_against(rows, overall, n_reaches):
        verdict_rows += v.rows()
        lines.append(f"  vs {v.against:<22} " + " / ".join(x + "*" * v.sure[k] for k, x in v.verdicts.items())
                     + f"  -> {v.summary()}")
    lines.append("  (*: significant, the 95% paired-bootstrap interval of the difference over the reaches excludes 0;\n"
                 f"   otherwise the reaches cannot tell the two apart on that measure; under {MIN_REACHES} reaches, 'too few reaches to call')")
    return "\n".join(lines), verdict_rows
