"""Cases an adversarial review found open: sweep and evolve outputs that clash, runs and task
parameters without bound, a Dask scheduler nobody answers at, and forged checkpoint metadata
(with a recomputed checksum, so only the range checks at load can catch it)."""

from __future__ import annotations

import pytest

from tests.conftest import ARENAS

from .harness import HostileCase, run_case
from .test_checkpoints import case as checkpoint_case
from .test_checkpoints import edit_meta

PROGRAMMED = str(ARENAS / "simple-programmed.toml")
SCENARIO = ("self.toml", (ARENAS / "simple-programmed.toml").read_text())
EVOLVE = ("evolve", "avoid_obstacle", "--population", "4", "--generations", "1",
          "--param", "steps=5", "--param", "starts=1")


def sweep(name: str, *argv: str, expect: tuple[str, ...]) -> HostileCase:
    return HostileCase(name, ("sweep", PROGRAMMED, "--seeds", "0:2", "--steps", "3", *argv),
                       expect=expect)


def evolve(name: str, *argv: str, expect: tuple[str, ...], files: tuple = ()) -> HostileCase:
    return HostileCase(name, (*EVOLVE, *argv), expect=expect, files=files)


def _set(path: str, value: object):
    def change(meta: dict) -> None:
        *parents, last = path.split(".")
        d = meta
        for p in parents:
            d = d[int(p)] if isinstance(d, list) else d[p]
        d[last] = value
    return change


def _generation(best: object) -> dict:
    return {"index": 0, "best": best, "mean": 0.0, "seconds": 0.1}


CASES = [
    HostileCase("sweep of 10^12 seeds", (
        "sweep", PROGRAMMED, "--seeds", "0:1000000000000", "--steps", "3"),
        expect=("100,000 runs",)),
    HostileCase("sweep of 1000 seeds x 200 values", (
        "sweep", PROGRAMMED, "--seeds", "0:1000", "--set",
        "arbiter.max_cycles=" + ",".join(str(i) for i in range(1, 201))),
        expect=("200,000 runs", "100,000")),
    HostileCase("sweep --out is the scenario", (
        "sweep", "self.toml", "--seeds", "0:1", "--steps", "3", "--out", "self.toml"),
        files=(SCENARIO,), expect=("--out", "scenario file")),
    HostileCase("sweep --out is the scenario by another path", (
        "sweep", "self.toml", "--seeds", "0:1", "--steps", "3", "--out", "./sub/../self.toml"),
        files=(SCENARIO, ("sub/x", "")), expect=("--out", "scenario file")),
    sweep("sweep --dask nobody answers", "--dask", "tcp://127.0.0.1:9",
          expect=("--dask", "cannot reach")),
    sweep("sweep --dask-timeout 1e308", "--dask", "tcp://127.0.0.1:9", "--dask-timeout",
          "1e308", expect=("--dask-timeout", "3600")),
    evolve("evolve --dask nobody answers (default timeout)", "--dask", "tcp://127.0.0.1:9",
           expect=("--dask", "cannot reach")),
    evolve("evolve --dask-timeout 1e308", "--dask", "tcp://127.0.0.1:9", "--dask-timeout",
           "1e308", expect=("--dask-timeout", "3600")),
    evolve("evolve --seed 2^64", "--seed", "18446744073709551616", expect=("seed", "2^63")),
    evolve("evolve --out and --checkpoint one file", "--out", "x.json", "--checkpoint",
           "x.json", expect=("--out", "--checkpoint", "one file")),
    evolve("evolve --out and --plot one file", "--out", "x.png", "--plot", "x.png",
           expect=("--out", "--plot", "one file")),
    evolve("evolve --checkpoint and --plot one file by two paths", "--checkpoint", "c.png",
           "--plot", "./c.png", expect=("--checkpoint", "--plot", "one file")),
    evolve("evolve --out under a file", "--out", "self.toml/x.json", files=(SCENARIO,),
           expect=("--out", "self.toml is a file, not a folder")),
    evolve("evolve --out /dev/full", "--out", "/dev/full", expect=("character device",)),
    evolve("evolve --plot a folder", "--plot", "sub", files=(("sub/x", ""),),
           expect=("--plot", "is a folder")),
    evolve("evolve --param steps=10^12", "--param", "steps=1000000000000",
           expect=("steps", "100,000")),
    evolve("evolve --param steps=5.5", "--param", "steps=5.5", expect=("steps", "integer")),
    evolve("evolve --param steps as a string", "--param", 'steps="5"',
           expect=("steps", "integer")),
    evolve("evolve --param starts=10^9", "--param", "starts=1000000000",
           expect=("starts", "1,000")),
    HostileCase("evolve population x starts over a million robots", (
        "evolve", "avoid_obstacle", "--population", "10000", "--param", "starts=1000"),
        expect=("robots", "1,000,000")),
    evolve("evolve --param max_speed=1e12", "--param", "max_speed=1e12",
           expect=("--param max_speed", "10000")),
    evolve("evolve space and steps_per_action a module file may not have", "--param",
           "space=[128,128]", "--param", "steps_per_action=1024",
           expect=("steps_per_action", "2,097,152")),
    evolve("evolve --param space=[200,200]", "--param", "space=[200,200]",
           expect=("space", "16,384")),
    evolve("evolve --param space=[12.5,12]", "--param", "space=[12.5,12]",
           expect=("space", "integer")),
    checkpoint_case("checkpoint: seconds of 10^400",
                    lambda: edit_meta(_set("seconds", 10**400), fresh_sum=True),
                    "'seconds'", "2^63"),
    checkpoint_case("checkpoint: best fitness of 10^400",
                    lambda: edit_meta(_set("history", [_generation(10**400)]), fresh_sum=True),
                    "history[0].best"),
    checkpoint_case("checkpoint: best fitness of 1e300",
                    lambda: edit_meta(_set("history", [_generation(1e300)]), fresh_sum=True),
                    "history[0].best", "finite"),
    checkpoint_case("checkpoint: task_params.steps of 10^12",
                    lambda: edit_meta(_set("task_params.steps", 10**12), fresh_sum=True),
                    "task_params", "100,000"),
    checkpoint_case("checkpoint: task_params.starts of 10^9",
                    lambda: edit_meta(_set("task_params.starts", 10**9), fresh_sum=True),
                    "task_params", "starts"),
    checkpoint_case("checkpoint: task_params.max_speed of 1e12",
                    lambda: edit_meta(_set("task_params.max_speed", 1e12), fresh_sum=True),
                    "task_params"),
]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    run_case(case, tmp_path)


RERUN = [
    HostileCase(f"run --rerun with {label}", (
        "run", PROGRAMMED, "--steps", "3", "--rerun", sink),
        expect=("--rerun", "{name} and {seed}"))
    for label, sink in (("an unknown placeholder", "out/{nope}.rrd"),
                        ("an open brace", "out/{.rrd"),
                        ("an attribute in braces", "out/{name.__class__}.rrd"))
] + [
    HostileCase("run --rerun to a viewer nobody runs", (
        "run", PROGRAMMED, "--steps", "3", "--rerun", "rerun+http://127.0.0.1:9/proxy"),
        expect=("--rerun", "no viewer answers at 127.0.0.1:9")),
]
CASES += RERUN


@pytest.mark.parametrize("case", RERUN, ids=str)
def test_recording_paths_refused(case, tmp_path):
    run_case(case, tmp_path)
    assert not (tmp_path / "out").exists()


SIMPLE = str(ARENAS / "simple.toml")
CASES += [
    HostileCase("emulate --fault-seed -1", (
        "emulate", SIMPLE, "--listen", "tcp://127.0.0.1:0", "--fault-seed", "-1"),
        expect=("--fault-seed", "2^63")),
    HostileCase("emulate --seed 2^64", (
        "emulate", SIMPLE, "--listen", "tcp://127.0.0.1:0", "--seed", str(2**64)),
        expect=("--seed", "2^63")),
    HostileCase("emulate --log a folder", (
        "emulate", SIMPLE, "--listen", "tcp://127.0.0.1:0", "--log", "."),
        expect=("--log", "directory")),
    HostileCase("emulate --listen on an address not ours", (
        "emulate", SIMPLE, "--listen", "tcp://192.0.2.1:0"), expect=("--listen", "cannot listen")),
]
# a port that never opened moved no robot: one line, no retries, no stop-it-by-hand
CASES += [
    HostileCase(f"check with khepera-serial on {label}", (
        "check", SIMPLE, "--set", "backend.kind=khepera-serial", "--set",
        f'backend.port="{port}"', "--set", "backend.timeout=0.2"),
        expect=("cannot open it", port))
    for label, port in (("a device that does not exist", "/dev/ttyNOPE"),
                        ("a TCP port nobody listens at", "socket://127.0.0.1:9"))
]
CASES += [
    sweep("sweep --dask-timeout nan without --dask", "--dask-timeout", "nan",
          expect=("--dask-timeout", "3600")),
    evolve("evolve --dask-timeout -1 without --dask", "--dask-timeout", "-1",
           expect=("--dask-timeout", "3600")),
]
