"""The benchmark machinery (not its timings): interleaving, growth exponents, and the
report command's splicing, which must keep every section it does not own."""

from __future__ import annotations

import pytest

from benchmarks.bench_scaling import slope
from benchmarks.harness import interleave, ratios, span
from benchmarks.peers import ir_response
from benchmarks.report import main, splice
from cambrain.plugins.khepera.ir_models import khepera_response

DOC = """# Performance

## Logging

hand-written, owned by bench_logging

<!-- begin generated: codi -->
old figures
<!-- end generated: codi -->

## Evolution

also someone else's
"""


def test_splice_replaces_only_its_block_and_appends_missing_ones():
    doc = splice(DOC, "codi", "| new | table |")
    assert "old figures" not in doc and "| new | table |" in doc
    assert doc.replace("| new | table |", "old figures") == DOC
    doc = splice(doc, "scaling", "exponents")
    assert doc.startswith(DOC.replace("old figures", "| new | table |").rstrip("\n"))
    assert doc.rstrip().endswith("exponents\n<!-- end generated: scaling -->")
    assert splice(doc, "scaling", "again").count("begin generated: scaling") == 1


def test_report_refuses_unknown_sections(capsys):
    with pytest.raises(SystemExit):
        main(["--only", "codi,nonsense"])
    assert "unknown sections ['nonsense']" in capsys.readouterr().err


def test_interleave_runs_every_contender_every_round():
    calls = []
    res = interleave({"a": lambda: calls.append("a") or 2.0,
                      "b": lambda: calls.append("b") or 1.0}, rounds=3, budget=0.002)
    assert len(res["a"].cpu_rates) == len(res["b"].cpu_rates) == 3
    assert calls[:2] == ["a", "b"]  # warm-up, in order
    assert all(r > 0 for r in ratios(res["a"], res["b"]))
    assert span([1.0, 2.0, 3.0], str) == "2.0 (1.0-3.0)"


def test_growth_exponent():
    assert slope([1, 10, 100], [3, 30, 300]) == pytest.approx(1.0)
    assert slope([4, 16, 64], [5, 5, 5]) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("d", [0.0, 10.0, 26.0, 27.3, 30.0, 44.5, 58.0, 59.9, 60.0, 100.0])
def test_the_plain_peer_reads_the_same_ir_table(d):
    assert ir_response(d) == pytest.approx(float(khepera_response(d)))
