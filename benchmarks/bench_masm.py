"""MASM cost per cycle beside the loop reference and a py_trees selector, interleaved.

    python -m benchmarks.bench_masm [--quick]

Rows: the paper's 4-module network (arenas/simple.toml, a realistic state), then seeded
random networks of n modules over 2n propositions (1-3 preconditions, 1-3 add entries,
0-2 delete entries each; half the propositions true; n/2 goals, n/8 of them protected).
Contenders, each through ``cycle(state, goals, protected)`` (name mappings in): the
compiled network, the numpy path (with its truth-vector cache emptied before each cycle
when the situation changes: a situation it has not seen), the plain-loop reference of the
same formulas, and a py_trees reactive selector (memory=False) over
Sequence(conditions..., action) per module (it stops at the first applicable module, so it
does less than a MASM cycle). Situations repeat, or change every cycle (64 variants of the
base state, each proposition flipped with probability 1/4).
"""

from __future__ import annotations

import argparse
import tomllib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import py_trees

from benchmarks.harness import interleave, machine, num, ratio, ratios, span, table
from cambrain.plugins.masm import MaesNetwork
from cambrain.plugins.masm.reference import ReferenceNetwork

ROOT = Path(__file__).resolve().parent.parent
PAPER = {"pi": 4.5, "theta": 3.0, "phi": 1.2, "gamma": 0.8, "delta": 1.0}


def paper_case():
    raw = tomllib.loads((ROOT / "arenas" / "simple.toml").read_text())
    lists = {n: (b.get("preconditions", []), b.get("add", []), b.get("delete", []))
             for n, b in raw["behaviors"].items()}
    state = dict.fromkeys(raw["sensors"], False) | {"light_low": True, "near_recharge": True,
                                                     "nothing_around": True}
    goals = {"full_battery": 0.6, "not_zero_battery": 0.0}
    return lists, [*raw["sensors"], *raw["goals"]], state, goals, {}


def random_case(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    props = [f"p{i}" for i in range(2 * n)]

    def pick(low: int, high: int) -> list[str]:
        return [str(p) for p in rng.choice(props, size=rng.integers(low, high + 1),
                                           replace=False)]
    lists = {f"m{i}": (pick(1, 3), pick(1, 3), pick(0, 2)) for i in range(n)}
    state = {p: bool(rng.random() < 0.5) for p in props}
    goals = {p: float(rng.random()) for p in rng.choice(props, size=max(1, n // 2),
                                                        replace=False).tolist()}
    protected = {p: goals[p] for p in list(goals)[: max(1, n // 8)]}
    return lists, props, state, goals, protected


class Condition(py_trees.behaviour.Behaviour):
    """A precondition check against the shared truth mapping."""

    def __init__(self, name: str, truth: dict[str, bool]) -> None:
        super().__init__(name)
        self.truth = truth

    def update(self) -> py_trees.common.Status:
        ok = self.truth.get(self.name, False)
        return py_trees.common.Status.SUCCESS if ok else py_trees.common.Status.FAILURE


class Action(py_trees.behaviour.Behaviour):
    def update(self) -> py_trees.common.Status:
        return py_trees.common.Status.SUCCESS


def py_trees_selector(lists, state) -> py_trees.behaviour.Behaviour:
    children = [
        py_trees.composites.Sequence(
            name=module, memory=False,
            children=[*(Condition(p, state) for p in pre), Action(f"{module}/act")])
        for module, (pre, _, _) in lists.items()]
    return py_trees.composites.Selector(name="root", memory=False, children=children)


def situations(names, base: dict, k: int, seed: int = 0) -> list[dict]:
    """``k`` situations: ``base`` with each proposition flipped with probability 1/4."""
    rng = np.random.default_rng(seed)
    return [{j: (not v) if rng.random() < 0.25 else v for j, v in base.items()}
            for _ in range(k)]


def cycling(step: Callable[[dict], object], states: list[dict], per_call: int = 50):
    """``per_call`` cycles a call, situation ``states[k % len]`` at cycle k."""
    state = {"k": 0}

    def work() -> float:
        k = state["k"]
        for i in range(per_call):
            step(states[(k + i) % len(states)])
        state["k"] = k + per_call
        return float(per_call)

    return work


def contenders(case, changing: bool, reference: bool = True) -> dict:
    """Work closures for the compiled network, the numpy path (for a changing situation
    with its truth-vector cache emptied before each cycle, i.e. a situation it has not
    seen), the loop reference and a py_trees selector over the same preconditions."""
    lists, names, state, goals, protected = case
    states = situations(names, state, 64) if changing else [state]
    compiled = MaesNetwork.from_lists(lists, **PAPER, names=names, seed=0, compiled=True)
    numpy_net = MaesNetwork.from_lists(lists, **PAPER, names=names, seed=0, compiled=False)

    def numpy_cycle(s):
        if changing:
            numpy_net._cache.clear()
        numpy_net.cycle(s, goals, protected)

    out = {"compiled": cycling(lambda s: compiled.cycle(s, goals, protected), states),
           "numpy": cycling(numpy_cycle, states)}
    if reference:
        ref = ReferenceNetwork(lists, **PAPER, seed=0)
        out["reference"] = cycling(lambda s: ref.cycle(s, goals, protected), states,
                                   per_call=5 if len(lists) > 16 else 50)
    truth = dict(state)
    tree = py_trees_selector(lists, truth)

    def tick(s):
        truth.update(s)
        tree.tick_once()

    out["py_trees"] = cycling(tick, states)
    return out


def paper(rounds: int, budget: float) -> str:
    rows = []
    for changing in (False, True):
        res = interleave(contenders(paper_case(), changing), rounds, budget)
        c = res["compiled"]
        rows.append(["changing every cycle" if changing else "repeating",
                     span(c.cpu_rates, num), span(c.wall_rates, num),
                     num(res["numpy"].cpu), num(res["reference"].cpu), num(res["py_trees"].cpu),
                     span(ratios(c, res["reference"]), ratio),
                     span(ratios(c, res["py_trees"]), ratio)])
    return table(["paper's network (4 modules), situation", "compiled cycles per CPU-s",
                  "per wall-s", "numpy path", "loop reference", "py_trees ticks",
                  "x reference (per round)", "x py_trees (per round)"], rows)


def sizes(ns: list[int], rounds: int, budget: float) -> tuple[str, list[tuple[int, float]]]:
    rows, costs = [], []
    for n in ns:
        case = random_case(n)
        res = interleave({**{f"changing {k}": v for k, v in
                             contenders(case, True, reference=n <= 64).items()},
                          "numpy repeating": contenders(case, False, False)["numpy"]},
                         rounds, budget)
        c = res["changing compiled"]
        costs.append((n, 1e6 / c.cpu))
        ref = res.get("changing reference")
        rows.append([str(n), span(c.cpu_rates, num), f"{1e6 / c.cpu:.1f}",
                     num(res["changing numpy"].cpu), num(res["numpy repeating"].cpu),
                     num(ref.cpu) if ref else "-", num(res["changing py_trees"].cpu)])
    return table(["modules", "compiled, changing, cycles per CPU-s", "us per cycle",
                  "numpy, changing", "numpy, repeating", "loop reference, changing",
                  "py_trees ticks, changing"], rows), costs


def report(quick: bool = False) -> tuple[str, list[tuple[int, float]]]:
    rounds, budget = (3, 0.1) if quick else (5, 0.25)
    ns = [4, 16, 64, 256] if quick else [4, 16, 64, 256, 1024, 4096]
    size_table, costs = sizes(ns, rounds, budget)
    text = "\n".join([f"Measured by `python -m benchmarks.bench_masm`: {machine()}.", "",
                      paper(rounds, budget), "", size_table])
    return text, costs


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    print(report(parser.parse_args(argv).quick)[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
