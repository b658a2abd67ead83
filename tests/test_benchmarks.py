"""The benchmark machinery (not its timings): interleaving, growth exponents, and the
report command's splicing, which must keep every section it does not own."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from benchmarks import bench_evolve
from benchmarks.baseline import REPO, PastCommit, Unavailable
from benchmarks.bench_scaling import slope
from benchmarks.harness import interleave, ratios, span
from benchmarks.peers import ir_response
from benchmarks.report import main, splice
from cambrain.plugins.codi.tasks import AvoidObstacle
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


def worktrees() -> set[Path]:
    listed = subprocess.run(["git", "-C", str(REPO), "worktree", "list", "--porcelain"],
                            capture_output=True, text=True, check=True).stdout
    return {Path(line.split(" ", 1)[1]).resolve() for line in listed.splitlines()
            if line.startswith("worktree ")}


def test_a_past_commit_runs_its_own_code_beside_todays(tmp_path):
    """bench_evolve's peer: the issue's starting commit, checked out in a worktree and run
    in its own process, evaluates a small generation; today's code gives its fitness
    values bit for bit (the same population for the same seed), and the worktree is gone
    afterwards, from git's list too."""
    params = {"starts": 2, "steps": 15}
    genomes = AvoidObstacle(**params).random_genomes(np.random.default_rng(1), 10)
    np.save(tmp_path / "g.npy", genomes)
    worker = Path(bench_evolve.__file__).with_name("evolve_worker.py")
    try:
        with PastCommit(bench_evolve.ISSUE_START, worker) as past:
            tree = past.tree.resolve()
            assert tree in worktrees()
            answer = past.ask({"ask": "generation", "genomes": str(tmp_path / "g.npy"),
                               "seed": 3, "chunk": 4, "params": params})
    except Unavailable as exc:  # a shallow clone has no history to check out
        pytest.skip(str(exc))
    now = np.concatenate(AvoidObstacle(**params).evaluate_many(
        [(genomes[i:i + 4], i // 4) for i in range(0, 10, 4)], 3))
    assert answer["cpu"] > 0 and np.array_equal(np.array(answer["fitness"]), now)
    assert tree not in worktrees()


def test_a_worker_that_hangs_or_dies_is_stopped_and_its_worktree_removed(tmp_path):
    """A worker that never answers is killed after its timeout; one that dies is reported
    with its exit code; either way the worktree goes (HEAD: any clone has it)."""
    hangs, dies = tmp_path / "hangs.py", tmp_path / "dies.py"
    hangs.write_text("import sys, time\nsys.stdin.readline()\ntime.sleep(600)\n")
    dies.write_text("import sys\nsys.stdin.readline()\nsys.exit(3)\n")
    before = worktrees()
    for worker, timeout, error in ((hangs, 1.0, "no answer to 'where' in 1 s; killed"),
                                   (dies, 60.0, r"stopped \(exit 3\)")):
        with pytest.raises(RuntimeError, match=error):
            PastCommit("HEAD", worker, timeout).__enter__()
    assert worktrees() == before
    with pytest.raises(Unavailable, match="no-such-commit"):
        PastCommit("no-such-commit", dies).__enter__()
