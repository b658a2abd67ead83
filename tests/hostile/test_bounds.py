"""Parameters of the built-in plugins that bound the cost or the soundness of a step."""

from __future__ import annotations

import pytest

from tests.conftest import ARENAS

from .harness import HostileCase, run_case

SIMPLE = str(ARENAS / "simple.toml")

CASES = [
    HostileCase("masm max_cycles beyond its bound", (
        "check", SIMPLE, "--set", "arbiter.max_cycles=10000000000"),
        expect=("1 <= value <= 1,000",)),
    HostileCase("wheel base of 1e-300 mm", (
        "check", SIMPLE, "--set", "backend.wheel_base=1e-300"), expect=("wheel_base", "mm")),
    HostileCase("a speed that would tunnel through walls", (
        "check", SIMPLE, "--set", "backend.max_speed=9000", "--set", "backend.substeps=10"),
        expect=("per substep", "walls")),
    HostileCase("a 100 kB kind name is shortened in its message", (
        "check", SIMPLE, "--set", "arbiter.kind=" + "x" * 100_000), expect=("unknown arbiter",)),
    HostileCase("sweep --set nested 5000 deep", (
        "sweep", SIMPLE, "--seeds", "0:2", "--set", "arena.size=" + "[" * 5000),
        expect=("5002 deep",)),
]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    answer = run_case(case, tmp_path)
    assert len(answer.stderr) < 1000


CASES += [
    HostileCase("evolve population of 10^8", (
        "evolve", "avoid_obstacle", "--population", "100000000", "--generations", "1"),
        expect=("population", "10,000")),
    HostileCase("evolve generations of 10^8", (
        "evolve", "avoid_obstacle", "--generations", "100000000"), expect=("generations",)),
]


@pytest.mark.parametrize("argv", [
    ("sweep", str(ARENAS / "simple-programmed.toml"), "--seeds", "0:1", "--steps", "5",
     "--out", "{target}"),
    ("evolve", "avoid_obstacle", "--population", "4", "--generations", "1", "--param",
     "steps=5", "--param", "starts=1", "--out", "{target}", "--force"),
    ("run", str(ARENAS / "simple-programmed.toml"), "--steps", "5", "--rerun", "{target}"),
], ids=["sweep --out", "evolve --out", "run --rerun"])
def test_a_writer_never_replaces_a_fifo(argv, tmp_path):
    """Outputs are renamed into place; renaming over a FIFO (or a device: --out /dev/full)
    would destroy it, so anything but a regular file or a new name is refused."""
    import os
    import stat

    from .harness import assert_refused, cambrain

    target = tmp_path / "out.rrd"
    os.mkfifo(target)
    answer = cambrain([a.format(target=target) for a in argv], tmp_path)
    assert_refused(answer, "FIFO")
    assert stat.S_ISFIFO(os.lstat(target).st_mode)


def test_a_writer_writes_through_a_symbolic_link(tmp_path):
    from .harness import cambrain

    target, link = tmp_path / "elsewhere" / "results.csv", tmp_path / "results.csv"
    target.parent.mkdir()
    target.write_text("old\n")
    link.symlink_to(target)
    answer = cambrain(["sweep", str(ARENAS / "simple-programmed.toml"), "--seeds", "0:1",
                       "--steps", "5", "--out", str(link)], tmp_path)
    assert answer.code == 0, answer.describe()
    assert link.is_symlink() and target.read_text().startswith("seed")


CASES += [  # command-line syntax: one error line and where the help is, not a usage block
    HostileCase("--steps not a number", ("run", SIMPLE, "--steps", "abc"),
                expect=("cambrain run", "--steps", "abc", "--help")),
    HostileCase("--steps in exponent form", ("run", SIMPLE, "--steps", "1e3"),
                expect=("--steps",)),
    HostileCase("sweep without --seeds", ("sweep", SIMPLE), expect=("--seeds",)),
    HostileCase("a 5000-digit --seed is not echoed whole", ("run", SIMPLE, "--seed", "9" * 5000),
                expect=("--seed",)),
    HostileCase("an unknown command", ("frobnicate",), expect=("frobnicate", "run")),
    HostileCase("emulate without --listen or --pty", ("emulate", SIMPLE),
                expect=("--listen", "--pty")),
]

PROGRAMMED = str(ARENAS / "simple-programmed.toml")

CASES += [  # parameters of built-in kinds: a bool or a string is not a number
    HostileCase("vote resolution 6000 (36 million candidates)", (
        "check", SIMPLE, "--set", "arbiter.kind=vote", "--set", "arbiter.resolution=6000"),
        expect=("2 <= value <= 201",)),
    HostileCase("vote width of 1e-300 overflows its kernel", (
        "check", SIMPLE, "--set", "arbiter.kind=vote", "--set", "arbiter.width=1e-300"),
        expect=("width",)),
    HostileCase("vote max_speed of 1e-300", (
        "check", SIMPLE, "--set", "arbiter.kind=vote", "--set", "arbiter.max_speed=1e-300"),
        expect=("max_speed",)),
    HostileCase("a speed of true", (
        "check", PROGRAMMED, "--set", "behaviors.going_straight.speed=true"),
        expect=("behaviors.going_straight.speed", "number")),
    HostileCase("a speed written as a string", (
        "check", PROGRAMMED, "--set", 'behaviors.going_straight.speed="60"'),
        expect=("behaviors.going_straight.speed",)),
    HostileCase("a fact bound of true", (
        "check", SIMPLE, "--set", "sensors.near_recharge.value=true"),
        expect=("sensors.near_recharge.value",)),
    HostileCase("a battery fraction written as a string", (
        "check", SIMPLE, "--set", 'goals.not_zero_battery.fraction="0.5"'),
        expect=("goals.not_zero_battery.fraction",)),
    HostileCase("a turn gain of nan written as a string", (
        "check", PROGRAMMED, "--set", 'behaviors.avoiding_obstacle.turn_gain="nan"'),
        expect=("turn_gain",)),
    HostileCase("follow_light dark of -inf written as a string", (
        "check", PROGRAMMED, "--set", 'behaviors.following_light.dark="-inf"'),
        expect=("dark",)),
]


def _many_modules(n: int, steps_per_action: int) -> tuple[tuple[str, str], ...]:
    """The simple arena with ``n`` more CoDi behaviours, all naming one module file."""
    import json

    from .test_modules import SIMPLE as SIMPLE_TEXT
    from .test_modules import mutated

    extra = "".join(f'\n[behaviors.extra{i}]\nkind = "codi"\nmodule = "m.json"\n'
                    for i in range(n))
    module = json.dumps(mutated(("io", "steps_per_action"), steps_per_action))
    return (("s.toml", SIMPLE_TEXT + extra), ("m.json", module))


CASES += [  # each module within its own limit, too many together
    HostileCase("32 CoDi modules that together signal too much per step",
                ("check", "s.toml"), files=_many_modules(32, 1024),
                expect=("per control step", "a scenario may have at most")),
]


def test_many_small_modules_are_within_the_budget(tmp_path):
    from .harness import cambrain, write_files

    write_files(tmp_path, _many_modules(20, 12))
    answer = cambrain(["check", "s.toml"], tmp_path)
    assert answer.code == 0, answer.describe()
