"""Statistics of a sweep: one entry per combination of swept values."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def summarise(rows: Sequence[dict[str, Any]], keys: Sequence[str]) -> list[dict[str, Any]]:
    """Per combination (in the rows' order): the swept values, ``runs``, ``errors``,
    ``alive`` (the share of runs alive at the end), ``mean_steps``, ``mean_recharges``,
    ``mean_collisions``. A run that failed is counted in ``errors``, never as alive, and
    left out of the means (None when every run of a group failed): its counts are cut
    short. Pass finished runs only (:attr:`SweepResult.finished`)."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in keys), []).append(r)
    out = []
    for values, rs in groups.items():
        n = len(rs)
        done = [r for r in rs if not r.get("error")]

        def mean(field: str, done: list = done) -> float | None:
            return sum(r[field] for r in done) / len(done) if done else None

        out.append({**dict(zip(keys, values, strict=True)), "runs": n, "errors": n - len(done),
                    "alive": sum(bool(r["alive"]) for r in done) / n,
                    "mean_steps": mean("steps"), "mean_recharges": mean("recharges"),
                    "mean_collisions": mean("collisions")})
    return out
