"""I/O mapping, controller, module files, the ``codi`` behaviour kind and the image."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cambrain.core import Arena, BuildContext, MotorCommand, Percept, RobotSpec, default_registry
from cambrain.plugins.codi import (
    CoDiModule,
    Controller,
    IOMapping,
    ModuleFile,
    cell_type_image,
    grow,
    load_module,
    load_shipped,
    random_chromosomes,
    save_module,
    save_png,
    shipped_names,
    spike_trains,
)
from cambrain.plugins.codi.image import COLOURS
from cambrain.plugins.khepera.spec import khepera_spec

SPEC = khepera_spec()  # the modules read the backend's declaration, here the Khepera's


def context(base_dir: Path) -> BuildContext:
    return BuildContext(arena=Arena(1000, 1000), robot=RobotSpec(100, 100, 0.0), dt=0.1,
                        seed=1, base_dir=base_dir, spec=SPEC)


def percept(ir=0, light=500) -> Percept:
    return Percept({"ir": np.full(8, ir), "light": np.full(8, light)}, battery=10, battery_max=10)


def test_deterministic_rate_coding_counts_and_carries_phase():
    phase = np.zeros((1, 3))
    s = spike_trains(np.array([[0.0, 0.5, 1.0]]), phase, 8, 0.5, "deterministic", None)
    assert s.shape == (8, 1, 3)
    assert list(s.sum(axis=0)[0]) == [0, 2, 4]
    more = spike_trains(np.array([[0.0, 0.3, 1.0]]), phase, 10, 1.0, "deterministic", None)
    assert more.sum(axis=0)[0, 1] == 3


def test_bernoulli_rate_coding_is_seeded():
    a = spike_trains(np.full((2, 8), 0.5), np.zeros((2, 8)), 50, 1.0, "bernoulli",
                     np.random.default_rng(4))
    b = spike_trains(np.full((2, 8), 0.5), np.zeros((2, 8)), 50, 1.0, "bernoulli",
                     np.random.default_rng(4))
    assert (a == b).all() and 0.3 < a.mean() < 0.7


def test_stimulus_and_speed_mapping():
    io = IOMapping.default((16, 16), reading="light")
    assert np.allclose(io.stimulus(np.array([500, 275, 50, 20]), SPEC.reading("light")),
                       [0, 0.5, 1, 1])
    io = IOMapping.default((16, 16), steps_per_action=10, rate_full=0.5)
    assert np.allclose(io.speeds(np.array([[0, 5], [10, 2]]), 80), [[-80, 80], [80, -16]])
    assert np.allclose(IOMapping.default((16, 16)).stimulus(np.array([0, 1023]),
                                                            SPEC.reading("ir")), [0, 1])


def test_a_controller_takes_its_limits_from_the_spec_only():
    """No robot's numbers in the codi plugin: without the backend's reading and speed limit
    a controller is refused, with a message that says what it needs."""
    g = grow(random_chromosomes(np.random.default_rng(0), 1, (16, 16), 0.1),
             IOMapping.default((16, 16)))
    with pytest.raises(ValueError, match=r"reading 'ir'.*backend's declaration"):
        Controller(g, max_speed=None, reading=None)
    with pytest.raises(ValueError, match="take reading 'ir', not 'light'"):
        Controller(g, max_speed=80, reading=SPEC.reading("light"))
    io = IOMapping.default((16, 16), reading="light")
    assert io.pick({"ir": 1, "light": 2}) == 2


def test_io_mapping_validates():
    with pytest.raises(ValueError, match="2 output"):
        IOMapping(inputs=[(0, 0)], outputs=[(1, 1)])
    with pytest.raises(ValueError, match="outside"):
        IOMapping.default((16, 16)).check_space((8, 8))


def test_controller_is_batched_and_bounded():
    rng = np.random.default_rng(0)
    g = grow(random_chromosomes(rng, 5, (16, 16), 0.1), IOMapping.default((16, 16)))
    ctl = Controller(g, max_speed=80, reading=SPEC.reading("ir"))
    ctl.reset()
    speeds = [ctl.act(rng.integers(0, 1024, (5, 8))) for _ in range(20)]
    v = np.stack(speeds)
    assert v.shape == (20, 5, 2) and np.abs(v).max() <= 80
    silent = Controller(g, max_speed=SPEC.max_speed, reading=SPEC.reading("ir"))
    assert np.allclose(silent.act(np.zeros((5, 8))), -80)  # no input -> no spike -> full back


def random_module(tmp_path: Path, seed=0, space=(16, 16), reading="ir") -> Path:
    chrom = random_chromosomes(np.random.default_rng(seed), 1, space, 0.1)
    mf = ModuleFile(chrom, IOMapping.default(space, reading=reading),
                    made={"task": "test", "seed": seed, "command": "pytest", "fitness": 0.0})
    return save_module(tmp_path / "random.json", mf)


def test_module_file_round_trip_and_is_readable_json(tmp_path):
    path = random_module(tmp_path, space=(8, 10, 4))
    data = json.loads(path.read_text())
    assert data["format"] == "cambrain.codi.module" and data["space"] == [8, 10, 4]
    assert data["made"]["task"] == "test" and "date" in data["made"]
    mf = load_module(path)
    orig = random_chromosomes(np.random.default_rng(0), 1, (8, 10, 4), 0.1)
    assert (mf.chromosome.segments() == orig.segments()).all()
    assert mf.io == IOMapping.default((8, 10, 4))


def test_bad_module_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something else"}')
    with pytest.raises(ValueError, match="not a CoDi module file"):
        load_module(bad)


def test_codi_behaviour_from_a_module_file_runs(tmp_path):
    random_module(tmp_path)
    factory = default_registry().factory("behaviors", "codi")
    mod = factory(module="random.json")
    mod.bind(context(tmp_path))
    mod.reset(np.random.default_rng(0))
    cmds = [mod.act(percept(ir=900)) for _ in range(10)]
    assert all(isinstance(c, MotorCommand) for c in cmds)
    assert all(abs(c.left) <= 80 and abs(c.right) <= 80 for c in cmds)
    assert all(math.isfinite(c.left) for c in cmds)
    mod.reset(np.random.default_rng(0))
    again = [mod.act(percept(ir=900)) for _ in range(10)]
    assert again == cmds  # reset clears the signalling state
    assert mod.cell_type_image().shape == (16, 16, 3)


def test_light_module_reads_light(tmp_path):
    random_module(tmp_path, reading="light")
    mod = CoDiModule("random.json", max_speed=40)
    mod.bind(context(tmp_path))
    mod.reset(np.random.default_rng(0))
    assert all(abs(mod.act(percept(light=50)).left) <= 40 for _ in range(5))


def test_missing_module_names_the_shipped_ones_and_the_path(tmp_path):
    mod = CoDiModule("follow_light_does_not_exist")
    with pytest.raises(ValueError, match="shipped") as err:
        mod.bind(context(tmp_path))
    assert str(tmp_path / "follow_light_does_not_exist") in str(err.value)
    with pytest.raises(ValueError, match="no shipped CoDi module"):
        load_shipped("follow_light_does_not_exist")
    assert isinstance(shipped_names(), list)


def test_cell_type_image(tmp_path):
    space = (12, 10)
    g = grow(random_chromosomes(np.random.default_rng(1), 2, space, 0.1), IOMapping.default(space))
    img = cell_type_image(g, index=1)
    assert img.shape == (10, 12, 3) and img.dtype == np.uint8
    x, y = g.io.inputs[0]
    assert (img[10 - 1 - y, x] == COLOURS[4]).all()  # north up: row = Y-1-y
    g3 = grow(random_chromosomes(np.random.default_rng(1), 1, (6, 8, 4), 0.1))
    assert cell_type_image(g3).shape == (8, 6, 3)
    assert cell_type_image(g3, z=2).shape == (8, 6, 3)
    assert save_png(tmp_path / "m.png", g).stat().st_size > 100


ROOT = Path(__file__).resolve().parent.parent


def test_codi_behaviour_in_a_scenario(tmp_path):
    from cambrain.core import ScenarioError, load_scenario, run_scenario

    scenario_file = tmp_path / "simple.toml"
    scenario_file.write_text((ROOT / "arenas" / "simple.toml").read_text())
    random_module(tmp_path)  # next to the scenario: found through context.base_dir
    over = {"behaviors.avoiding_obstacle.kind": "codi",
            "behaviors.avoiding_obstacle.module": "random.json"}
    result = run_scenario(load_scenario(scenario_file, over), max_steps=200)
    assert result.error is None and result.steps == 200
    assert result.selections["avoiding_obstacle"] > 0
    over["behaviors.avoiding_obstacle.module"] = "nowhere.json"
    with pytest.raises(ScenarioError, match="shipped"):
        run_scenario(load_scenario(scenario_file, over), max_steps=10)


# --- reading module files strictly and within their limits (issue 9) ---

SHIPPED_DIR = ROOT / "cambrain" / "plugins" / "codi" / "shipped"


def shipped_dict(name: str = "avoid_obstacle") -> dict:
    return json.loads((SHIPPED_DIR / f"{name}.json").read_text())


def write(tmp_path: Path, d: object) -> Path:
    path = tmp_path / "m.json"
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize("name", ["avoid_obstacle", "follow_light"])
def test_shipped_modules_grow_as_before_within_the_limits(name, tmp_path):
    """The strict reader and the growth cap change nothing for the shipped modules: the
    same chromosome, mapping and grown structure as the uncapped ``grow``."""
    from cambrain.plugins.codi.behavior import grow_module
    from cambrain.plugins.codi.limits import growth_cap

    module = load_shipped(name)
    d = shipped_dict(name)
    assert module.io.to_dict() == d["io"] and list(module.space) == d["space"]
    assert growth_cap(144) == 144
    capped, free = grow_module(module), grow(module.chromosome, module.io, torus=module.torus)
    for field in ("cell_type", "gate", "inhibitory", "owner", "steps"):
        assert (getattr(capped, field) == getattr(free, field)).all()
    assert load_module(write(tmp_path, d)).chromosome.segments().tobytes() == \
        module.chromosome.segments().tobytes()


def test_growth_cap_never_cuts_spaces_up_to_4096_cells():
    from cambrain.plugins.codi.limits import MAX_GROWTH_WORK, growth_cap

    assert [growth_cap(n) for n in (144, 4096, 4097, 13_824, 16_384)] == \
        [144, 4096, MAX_GROWTH_WORK // 4097, 1213, 1024]


@pytest.mark.parametrize(("key", "value", "fragment"), [
    (("torus",), "false", "key 'torus': string \"false\" is not a boolean"),
    (("torus",), 0, "is not a boolean"),
    (("threshold",), 2.9, "key 'threshold': number 2.9 is not an integer"),
    (("threshold",), 2.0, "is not an integer"),
    (("threshold",), 0, "1..8"),
    (("version",), True, "version"),
    (("space",), [12, 12, 1, 1], "2 or 3"),
    (("space",), ["12", 12], "key 'space[0]'"),
    (("io", "steps_per_action"), 12.5, "key 'io.steps_per_action'"),
    (("io", "steps_per_action"), 0, "1..1024"),
    (("io", "rate_full"), "0.5", "key 'io.rate_full'"),
    (("io", "busy"), -1.5, "[-1.0, 1.0]"),
    (("io", "coding"), "poisson", '"deterministic" or "bernoulli"'),
    (("io", "inputs", 0), [1, 0, 0], "key 'io.inputs[0]'"),
    (("io", "inputs", 0, 1), -1, "key 'io.inputs[0][1]'"),
    (("io", "extra"), 1, "key 'io.extra': unknown key"),
    (("chromosome", "layout"), 7, "key 'chromosome.layout'"),
    (("chromosome", "data"), 5, "key 'chromosome.data'"),
    (("made",), "by hand", "key 'made'"),
])
def test_strict_conversion_names_file_key_value_and_what_is_allowed(tmp_path, key, value,
                                                                     fragment):
    from cambrain.core import CambrainError

    d = shipped_dict()
    node = d
    for part in key[:-1]:
        node = node[part]
    node[key[-1]] = value
    path = write(tmp_path, d)
    with pytest.raises(CambrainError) as err:
        load_module(path)
    message = str(err.value)
    assert message.startswith(f"module file {path}") and fragment in message, message
    assert "allowed" in message or "unknown" in message or "version" in message


def test_cost_is_checked_before_the_chromosome_is_decoded(tmp_path):
    """A 10^4 x 10^4 space with no chromosome at all: refused for its size, at once."""
    import time

    d = shipped_dict()
    d["space"] = [10_000, 10_000]
    d["chromosome"] = {"data": 17}
    start = time.monotonic()
    with pytest.raises(ValueError, match="key 'space': 10000 x 10000 is 100,000,000 cells"):
        load_module(write(tmp_path, d))
    assert time.monotonic() - start < 0.5
    d["space"] = [128, 128]
    d["io"]["steps_per_action"] = 200
    with pytest.raises(ValueError, match=r"key .io\.steps_per_action.: 200 signalling steps"):
        load_module(write(tmp_path, d))


def test_files_are_bounded_before_they_are_read(tmp_path):
    """A sparse 10 GB file is refused from its size, /dev/zero as a device; neither is read."""
    from cambrain.plugins.codi.limits import MAX_FILE_BYTES

    sparse = tmp_path / "huge.json"
    with sparse.open("wb") as fh:
        fh.truncate(10 * 2**30)
    with pytest.raises(ValueError, match="10,737,418,240 bytes; the limit is 1,048,576"):
        load_module(sparse)
    with pytest.raises(ValueError, match="character device"):
        load_module("/dev/zero")
    with pytest.raises(ValueError, match="directory"):
        load_module(tmp_path)
    at_limit = tmp_path / "padded.json"
    text = json.dumps(shipped_dict())
    at_limit.write_text(text + " " * (MAX_FILE_BYTES - len(text)))
    assert load_module(at_limit).space == (12, 12)  # exactly the limit is allowed
    at_limit.write_text(text + " " * (MAX_FILE_BYTES - len(text) + 1))
    with pytest.raises(ValueError, match="limit"):
        load_module(at_limit)


@pytest.mark.parametrize(("content", "fragment"), [
    (b"\xff\xfe{\x00}\x00", "UTF-16"),
    (b'{"format": "\xc3\x28"}', "not valid UTF-8"),
    (b"{\n  \"format\": 1,,\n}", "line 2 column"),
    (b"[" * 100_000 + b"]" * 100_000, "deep"),
    (b'{"a": -Infinity}', "-Infinity is not allowed"),
    (b'{"a": 1' + b"0" * 5000 + b"}", "digits"),
    (b'"module"', "string \"module\" is not a JSON object"),
    (b"null", "null is not a JSON object"),
])
def test_unreadable_json_is_refused_with_the_reason(tmp_path, content, fragment):
    from cambrain.plugins.codi.module_file import ModuleFileError

    path = tmp_path / "m.json"
    path.write_bytes(content)
    with pytest.raises(ModuleFileError) as err:
        load_module(path)
    assert str(path) in str(err.value) and fragment in str(err.value), str(err.value)


def test_a_serpentine_module_is_refused_at_its_growth_cap_quickly(tmp_path):
    """Growth of a 128 x 128 serpentine stops at 1,024 steps and the behaviour refuses it
    when bound (which ``cambrain check`` does), in well under a second of growth."""
    import time

    from tests.hostile.test_modules import serpentine

    save_module(tmp_path / "snake.json", serpentine((128, 128)))
    mod = CoDiModule("snake.json")
    start = time.monotonic()
    with pytest.raises(ValueError, match="key 'chromosome': still growing after 1,024"):
        mod.bind(context(tmp_path))
    assert time.monotonic() - start < 5
    save_module(tmp_path / "snake.json", serpentine((40, 40)))  # 1,482 steps: allowed
    mod.bind(context(tmp_path))
    assert mod.controller.network.grown.steps[0] >= 39 * 38


def test_steps_per_action_is_bounded_for_evolution_too():
    with pytest.raises(ValueError, match=r"steps_per_action must be in 1\.\.1024"):
        IOMapping.default((12, 12), steps_per_action=10**6)
