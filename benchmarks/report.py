"""Regenerate the measured sections of docs/performance.md in one command.

    python -m benchmarks.report [--quick] [--only codi,khepera,...] [--compare TREE]
                                [--write docs/performance.md]

Each section this command owns sits between ``<!-- begin generated: NAME -->`` and
``<!-- end generated: NAME -->``; only those blocks are replaced, everything else in the
file (hand-written explanations, sections other benchmarks own) is kept as it is. A block
missing from the file is appended at the end under its own heading. Without ``--write``
the sections are printed. Run it on a quiet machine if you can; under load, rely on the
per-round ratios and CPU-time rates, which every table gives.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable
from pathlib import Path

from benchmarks import bench_codi, bench_evolve, bench_khepera, bench_masm, bench_run, bench_scaling

ROOT = Path(__file__).resolve().parents[1]
HEADINGS = {"codi": "CoDi signalling", "khepera": "Khepera simulator", "masm": "MASM",
            "run": "A whole run", "scaling": "Scaling", "evolve": "Evolution",
            "evolve-start": "Evolution against the issue's start"}


def sections(quick: bool, only: set[str], compare: Path | None) -> dict[str, str]:
    """The generated blocks asked for, by name; a block whose peer cannot run here is left
    out (the document keeps its last one). Scaling's MASM table comes from the MASM
    measurement, so asking for scaling measures MASM too."""
    if "scaling" in only:
        only = only | {"masm"}
    out: dict[str, str] = {}
    masm_costs: list[tuple[int, float]] = []
    makers: dict[str, Callable[[], str | None]] = {
        "codi": lambda: bench_codi.report(quick),
        "khepera": lambda: bench_khepera.report(quick),
        "run": lambda: bench_run.report(2000 if quick else 20000, 1 if quick else 3, compare),
        "evolve": lambda: bench_evolve.report(quick),
        "evolve-start": lambda: bench_evolve.against_the_start(quick),
    }
    for name in ("codi", "khepera", "masm", "run", "scaling", "evolve", "evolve-start"):
        if name not in only:
            continue
        print(f"measuring {name} ...", file=sys.stderr, flush=True)
        if name == "masm":
            out[name], masm_costs = bench_masm.report(quick)
        elif name == "scaling":
            out[name] = bench_scaling.report(quick, masm_costs)
        elif (body := makers[name]()) is not None:
            out[name] = body
    return out


def splice(doc: str, name: str, body: str) -> str:
    """``doc`` with the generated block ``name`` replaced by ``body`` (or appended)."""
    begin, end = f"<!-- begin generated: {name} -->", f"<!-- end generated: {name} -->"
    block = f"{begin}\n{body.strip()}\n{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.DOTALL)
    if pattern.search(doc):
        return pattern.sub(lambda _: block, doc, count=1)
    return doc.rstrip("\n") + f"\n\n## {HEADINGS[name]}\n\n{block}\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer, shorter rounds")
    ap.add_argument("--only", default=",".join(HEADINGS), help="comma-separated sections")
    ap.add_argument("--compare", type=Path, help="another checkout for the run section")
    ap.add_argument("--write", type=Path, help="the markdown file to update in place")
    args = ap.parse_args(argv)
    only = set(args.only.split(","))
    unknown = only - set(HEADINGS)
    if unknown:
        ap.error(f"unknown sections {sorted(unknown)}; known: {', '.join(HEADINGS)}")
    out = sections(args.quick, only, args.compare)
    if args.write is None:
        for name, body in out.items():
            print(f"## {HEADINGS[name]}\n\n{body}\n")
        return 0
    doc = args.write.read_text() if args.write.exists() else "# Performance\n"
    for name, body in out.items():
        doc = splice(doc, name, body)
    args.write.write_text(doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
