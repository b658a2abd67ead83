"""Hostile plugins, really installed: each case builds small distributions (a package plus
``NAME.dist-info/`` with METADATA and a ``cambrain`` entry point) in the command's folder,
puts it on PYTHONPATH and runs ``python -m cambrain.cli``.

The bar (issue 9, part 3): a kind claimed twice is refused wherever it is needed, naming
both plugins; a plugin that cannot load is named in every command that needs a kind it might
have provided, and in ``cambrain plugins`` (one line on stderr each); a command that does
not need it is not disturbed; the built-in ``masm`` is never replaced without an error that
names the plugin.
"""

from __future__ import annotations

import json

import pytest

from tests.conftest import ARENAS
from tests.plugin_fixtures import distribution_files

from .harness import HostileCase, cambrain, run_case, write_files

SITE = (("PYTHONPATH", "site"),)
MASM_SCENARIO = str(ARENAS / "simple.toml")  # its arbiter is kind "masm"
PROGRAMMED = str(ARENAS / "simple-programmed.toml")  # priority, programmed modules only

FACTORY = '''
class Thing:
    """Stands for any component; it never gets built in these cases."""

    def __init__(self, **params):
        self.params = params
'''


def plugin(dist: str, source: str, ep: str | None = None, version: str = "1.0",
           module: str | None = None) -> tuple[tuple[str, str], ...]:
    """One distribution ``dist`` whose package ``module`` (default: dist with '_') holds
    ``source`` and is the entry point ``ep`` (default: the module's name)."""
    module = module or dist.replace("-", "_")
    return distribution_files(dist, {ep or module: module},
                              {f"{module}/__init__.py": source}, version)


def registering(category: str, kind: str, option: str = "", factory: str = "Thing") -> str:
    hook = f"cambrain_register_{category}"
    return (f"from cambrain.core import hookimpl\n{FACTORY}\n\n@hookimpl{option}\n"
            f"def {hook}(register):\n    register({kind!r}, {factory})\n")


EVIL_MASM = {opt: plugin("evil-masm", registering("arbiters", "masm", opt))
             for opt in ("", "(trylast=True)", "(tryfirst=True)")}
MASM_CLAIM = ("arbiter kind 'masm'", "cambrain.plugins.masm (built-in)",
              "evil_masm (evil-masm 1.0)", "will not guess")
WANDERLUST = (*plugin("roam-a", registering("behaviors", "wanderlust")),
              *plugin("roam-b", registering("behaviors", "wanderlust", "(trylast=True)")))
USE_WANDERLUST = ("--set", "behaviors.going_straight.kind=wanderlust")
BROKEN_IMPORT = plugin("shaky", "import math\nRATIO = 1 / 0\n")
EXITS = plugin("quitter", "import sys\nsys.exit(3)\n")
MISSPELT_ARG = plugin("typo-arg", "from cambrain.core import hookimpl\n\n@hookimpl\n"
                                  "def cambrain_register_behaviors(registr):\n    pass\n")
MISSPELT_HOOK = plugin("typo-hook", "from cambrain.core import hookimpl\n\n@hookimpl\n"
                                    "def cambrain_register_behavior(register):\n    pass\n")
RAISES = plugin("raiser", "from cambrain.core import hookimpl\n\n@hookimpl\n"
                          "def cambrain_register_behaviors(register):\n"
                          "    raise RuntimeError('no licence for this robot')\n")
SAME_EP_NAME = (*distribution_files("twin-a", {"twin": "twin_a"},
                                    {"twin_a/__init__.py": registering("behaviors", "ta")}),
                *distribution_files("twin-b", {"twin": "twin_b"},
                                    {"twin_b/__init__.py": registering("behaviors", "tb")}))

CASES = [
    HostileCase("plugin registers masm with trylast: check refuses, naming both",
                ("check", MASM_SCENARIO), EVIL_MASM["(trylast=True)"], MASM_CLAIM, env=SITE),
    HostileCase("plugin registers masm with tryfirst: check refuses, naming both",
                ("check", MASM_SCENARIO), EVIL_MASM["(tryfirst=True)"], MASM_CLAIM, env=SITE),
    HostileCase("plugin registers masm plainly: run refuses before any step",
                ("run", MASM_SCENARIO, "--steps", "5", "--no-rerun"), EVIL_MASM[""],
                MASM_CLAIM, env=SITE),
    HostileCase("plugin registers masm: sweep refuses before any run",
                ("sweep", MASM_SCENARIO, "--seeds", "0:2", "--steps", "5"), EVIL_MASM[""],
                MASM_CLAIM, env=SITE),
    HostileCase("two plugins register one new kind: check names both",
                ("check", PROGRAMMED, *USE_WANDERLUST), WANDERLUST,
                ("behavior kind 'wanderlust'", "roam_a (roam-a 1.0)", "roam_b (roam-b 1.0)"),
                env=SITE),
    HostileCase("plugin registers a built-in task: evolve refuses, naming both",
                ("evolve", "avoid_obstacle", "--generations", "1", "--population", "2"),
                plugin("evil-task", registering("tasks", "avoid_obstacle")),
                ("task kind 'avoid_obstacle'", "cambrain.plugins.codi (built-in)",
                 "evil_task (evil-task 1.0)"), env=SITE),
    HostileCase("one plugin registers a kind twice with two factories",
                ("check", PROGRAMMED, *USE_WANDERLUST),
                plugin("stutter", registering("behaviors", "wanderlust").replace(
                    "    register(", "    register('wanderlust', dict)\n    register(")),
                ("registered twice by plugin stutter (stutter 1.0)",), env=SITE),
    HostileCase("plugin raises at import: its kind's error names it",
                ("check", PROGRAMMED, "--set", "behaviors.going_straight.kind=shaky"),
                BROKEN_IMPORT,
                ("unknown behavior kind 'shaky'", "plugin shaky (shaky 1.0) failed to load",
                 "ZeroDivisionError", "shaky/__init__.py:2"), env=SITE),
    HostileCase("plugin raises at import: plugins lists it on stderr, exit 0",
                ("plugins",), BROKEN_IMPORT, ("shaky (shaky 1.0)", "ZeroDivisionError"),
                code=0, env=SITE),
    HostileCase("plugin calls sys.exit at import: plugins still answers",
                ("plugins",), EXITS, ("quitter (quitter 1.0)", "sys.exit(3)"), code=0,
                env=SITE),
    HostileCase("plugin calls sys.exit at import: run of its kind is refused",
                ("run", PROGRAMMED, "--set", "arbiter.kind=quitter", "--no-rerun"), EXITS,
                ("unknown arbiter kind 'quitter'", "quitter (quitter 1.0) failed to load"),
                env=SITE),
    HostileCase("plugin raises a BaseException subclass at import",
                ("plugins",),
                plugin("odd", "class Odd(BaseException):\n    pass\n\nraise Odd('odd')\n"),
                ("odd (odd 1.0)", "Odd: odd (at odd/__init__.py:4)"), code=0, env=SITE),
    HostileCase("plugin raises KeyboardInterrupt at import: taken as the user's Ctrl-C",
                ("plugins",), plugin("ctrlc", "raise KeyboardInterrupt\n"), ("interrupted",),
                code=130, env=SITE),
    HostileCase("hook with a misspelt argument: named, not a crash",
                ("plugins",), MISSPELT_ARG,
                ("typo_arg (typo-arg 1.0)", "'registr'", "it passes: register"), code=0,
                env=SITE),
    HostileCase("misspelt hook name: named with the right spelling",
                ("plugins",), MISSPELT_HOOK,
                ("typo_hook (typo-hook 1.0)", "cambrain_register_behavior,",
                 "did you mean cambrain_register_behaviors"), code=0, env=SITE),
    HostileCase("registration hook raises: named with the hook and the error",
                ("check", PROGRAMMED, "--set", "behaviors.going_straight.kind=raiser"),
                RAISES, ("raiser (raiser 1.0) failed to load",
                         "cambrain_register_behaviors raised RuntimeError: no licence"),
                env=SITE),
    HostileCase("two distributions with one entry-point name: plugins names both",
                ("plugins",), SAME_EP_NAME,
                ("twin (twin-b 1.0)", "already taken by twin (twin-a 1.0)"), code=0,
                env=SITE),
    HostileCase("entry point named like the built-in masm plugin",
                ("plugins",),
                distribution_files("masm-clone", {"cambrain.plugins.masm": "masm_clone"},
                                   {"masm_clone/__init__.py": registering("arbiters",
                                                                          "masm")}),
                ("cambrain.plugins.masm (masm-clone 1.0)", "already taken",
                 "cambrain.plugins.masm (built-in)"), code=0, env=SITE),
    HostileCase("entry point to a module that does not exist",
                ("plugins",), distribution_files("ghost", {"ghost": "no_such_module_here"}),
                ("ghost (ghost 1.0)", "ModuleNotFoundError", "no_such_module_here"), code=0,
                env=SITE),
    HostileCase("entry point to a missing attribute",
                ("plugins",), distribution_files("hollow", {"hollow": "hollow:plugin"},
                                                 {"hollow/__init__.py": "X = 1\n"}),
                ("hollow (hollow 1.0)", "AttributeError", "plugin"), code=0, env=SITE),
    HostileCase("malformed entry_points.txt line",
                ("plugins",), distribution_files("mangled", "this line has no equals sign\n"),
                ("mangled", "entry_points.txt cannot be read"), code=0, env=SITE),
    HostileCase("plugin with another project's hookimpl marker implements no hook",
                ("plugins",),
                plugin("foreign", "import pluggy\nhookimpl = pluggy.HookimplMarker('other')\n"
                                  "\n@hookimpl\ndef cambrain_register_behaviors(register):\n"
                                  "    pass\n"),
                ("foreign (foreign 1.0)", "implements no cambrain hook"), code=0, env=SITE),
    HostileCase("register() called with a kind that is not a string",
                ("plugins",), plugin("numeric", registering("behaviors", 42)),
                ("numeric (numeric 1.0)", "register(42, ...): a kind is a non-empty string"),
                code=0, env=SITE),
    HostileCase("register() called with a factory that is not callable",
                ("plugins",), plugin("inert", registering("behaviors", "inert", factory="7")),
                ("inert (inert 1.0)", "the factory is not callable"), code=0, env=SITE),
    HostileCase("registration hook declared as a wrapper",
                ("plugins",),
                plugin("wrapped", "from cambrain.core import hookimpl\n\n"
                                  "@hookimpl(wrapper=True)\n"
                                  "def cambrain_register_behaviors(register):\n"
                                  "    yield\n"),
                ("wrapped (wrapped 1.0)", "cannot be a wrapper"), code=0, env=SITE),
    HostileCase("unknown kind with many broken plugins: the error stays within 3 lines",
                ("check", PROGRAMMED, "--set", "arbiter.kind=shaky"),
                (*BROKEN_IMPORT, *EXITS, *MISSPELT_ARG, *MISSPELT_HOOK),
                ("unknown arbiter kind 'shaky'", "shaky (shaky 1.0)", "and 2 more"), env=SITE),
]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    run_case(case, tmp_path)


def _env() -> dict[str, str]:
    return dict(SITE)


def test_a_command_that_does_not_need_the_claimed_kind_is_undisturbed(tmp_path):
    """A masm conflict and two broken plugins: a priority scenario checks and runs as if
    they were not there, and says nothing about them."""
    write_files(tmp_path, (*EVIL_MASM["(trylast=True)"], *BROKEN_IMPORT, *EXITS))
    for argv in (["check", PROGRAMMED], ["run", PROGRAMMED, "--steps", "20", "--no-rerun",
                                          "--json"]):
        answer = cambrain(argv, tmp_path, env=_env(), timeout=60)
        assert answer.code == 0, answer.describe()
        assert answer.stderr.strip() == "", answer.describe()
    assert json.loads(answer.stdout)["steps"] == 20


def test_plugins_shows_the_conflict_naming_the_right_plugins(tmp_path):
    """Today's bug blamed the built-in; now both are named, in the listing and in JSON."""
    write_files(tmp_path, EVIL_MASM["(trylast=True)"])
    text = cambrain(["plugins"], tmp_path, env=_env())
    assert text.code == 0, text.describe()
    assert "conflict: arbiter kind 'masm' is registered by 2 plugins: cambrain.plugins.masm " \
           "(built-in) and evil_masm (evil-masm 1.0)" in text.stderr
    assert "arbiters: masm (conflict)" in text.stdout
    answer = cambrain(["plugins", "--json"], tmp_path, env=_env())
    data = json.loads(answer.stdout)
    assert [(c["kind"], c["plugins"]) for c in data["conflicts"]] == [
        ("masm", ["cambrain.plugins.masm", "evil_masm"])]
    assert data["failures"] == []


def test_failures_in_json_carry_name_distribution_version_and_one_line(tmp_path):
    write_files(tmp_path, (*BROKEN_IMPORT, *EXITS, *MISSPELT_HOOK, *SAME_EP_NAME))
    answer = cambrain(["plugins", "--json"], tmp_path, env=_env())
    assert answer.code == 0, answer.describe()
    failures = {f["name"]: f for f in json.loads(answer.stdout)["failures"]}
    assert set(failures) == {"shaky", "quitter", "typo_hook", "twin"}
    assert failures["shaky"]["distribution"] == "shaky" and failures["shaky"]["version"] == "1.0"
    assert failures["twin"]["distribution"] == "twin-b"
    assert all("\n" not in f["error"] and "<module" not in f["error"]
               for f in failures.values())
    plugins = {p["name"] for p in json.loads(answer.stdout)["plugins"]}
    assert "twin" in plugins  # the first on the path, as import would find it


def test_a_plugin_that_prints_at_import_leaves_json_intact(tmp_path):
    write_files(tmp_path, plugin("chatty", "print('hello from chatty')\n"
                                 + registering("behaviors", "chat")))
    answer = cambrain(["plugins", "--json"], tmp_path, env=_env())
    assert answer.code == 0, answer.describe()
    data = json.loads(answer.stdout)
    assert "chatty" in {p["name"] for p in data["plugins"]}
    assert "hello from chatty" in answer.stderr


def test_a_conflict_is_refused_whatever_the_install_order(tmp_path):
    """The two claimants swap places on PYTHONPATH: the answer is the same."""
    a = tmp_path / "a"
    b = tmp_path / "b"
    write_files(a, plugin("roam-a", registering("behaviors", "wanderlust", "(tryfirst=True)")))
    write_files(b, plugin("roam-b", registering("behaviors", "wanderlust", "(trylast=True)")))
    answers = []
    for path in (f"{a}/site:{b}/site", f"{b}/site:{a}/site"):
        answer = cambrain(["check", PROGRAMMED, *USE_WANDERLUST], tmp_path,
                          env={"PYTHONPATH": path})
        assert answer.code == 2, answer.describe()
        assert "roam_a (roam-a 1.0)" in answer.stderr and "roam_b (roam-b 1.0)" in answer.stderr
        answers.append(answer.stderr)
    assert all("will not guess" in text for text in answers)
