"""Finds plugins (built-in modules and the ``cambrain`` entry-point group) and their kinds.

A plugin either loads completely or not at all: one that fails to import (whatever it
raises, ``SystemExit`` included; only ``KeyboardInterrupt`` passes through, since it is the
user's), implements a hook that does not exist or takes an argument its hook does not pass,
claims an entry-point name another distribution already uses, or raises while registering,
is unregistered and kept as a :class:`LoadFailure` of one line. Nothing here ever lets a
plugin take a command down that does not need it.

A kind registered by two plugins (or twice by one, with two factories) is a
:class:`Conflict`: neither factory is used, whatever the plugins' hook order or
``tryfirst``/``trylast``, so the built-in ``masm`` is never replaced silently. Every lookup
of such a kind, and of a kind nobody provides, fails with a message that names the plugins
involved (:meth:`Registry.unavailable`).
"""

from __future__ import annotations

import contextlib
import difflib
import importlib
import importlib.metadata as md
import re
import sys
import threading
import traceback
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import attrs
import pluggy
from pydantic import BaseModel

from . import hookspecs
from .errors import PluginError
from .params import schema_for
from .validation import show

BUILTIN_PLUGINS: tuple[str, ...] = (
    "cambrain.plugins.propositions",
    "cambrain.plugins.programmed",
    "cambrain.plugins.arbiters",
    "cambrain.plugins.masm",
    "cambrain.plugins.khepera",
    "cambrain.plugins.khepera_serial",
    "cambrain.plugins.codi",
    "cambrain.plugins.rerun",
    "cambrain.plugins.policy",
)
ENTRY_POINT_GROUP = "cambrain"
#: What the core gives every backend factory besides its table's parameters (not parameters
#: of the kind's schema), and the scenario keys they come from.
BACKEND_INPUTS = {"arena": "arena", "robot": "robot", "dt": "scenario.dt"}
CATEGORIES = tuple(hookspecs.REGISTRATION_HOOKS.values())
HOOK_NAMES = tuple(sorted(n for n in dir(hookspecs) if n.startswith("cambrain_")))
_MESSAGE_CHARS = 240  # a failure is one line; a longer exception text is cut
_FAILURES_NAMED = 2  # how many load failures an unknown-kind error names


@attrs.frozen
class KindInfo:
    kind: str
    category: str
    factory: Callable[..., Any]
    plugin: str
    params: type[BaseModel] | None = None  # the schema given to register(), if any

    @property
    def schema(self) -> type[BaseModel]:
        """The kind's parameter schema: declared, else derived (:func:`.params.schema_for`)."""
        hidden = BACKEND_INPUTS if self.category == "backends" else ()
        return schema_for(self.factory, self.params, hidden)


@attrs.frozen
class PluginInfo:
    name: str
    distribution: str | None
    version: str | None
    hooks: tuple[str, ...]
    kinds: dict[str, tuple[str, ...]]
    builtin: bool = False

    @property
    def label(self) -> str:
        return _label(self.name, self.distribution, self.version, self.builtin)


@attrs.frozen
class LoadFailure:
    """A plugin that is not loaded: its name, where it comes from, and why in one line."""

    name: str
    error: str
    distribution: str | None = None
    version: str | None = None
    builtin: bool = False

    @property
    def label(self) -> str:
        return _label(self.name, self.distribution, self.version, self.builtin)

    def __str__(self) -> str:
        return f"plugin {self.label} failed to load: {self.error}"


@attrs.frozen
class Conflict:
    """One kind registered by more than one plugin (``labels`` name them readably)."""

    category: str
    kind: str
    plugins: tuple[str, ...]
    labels: tuple[str, ...]
    distributions: tuple[str, ...] = ()  # the installed ones among them (not cambrain)

    def __str__(self) -> str:
        what = f"{self.category[:-1]} kind '{self.kind}'"
        if len(set(self.plugins)) == 1:
            by = f"twice by plugin {self.labels[0]} (with two factories)"
        else:
            by = f"by {len(self.labels)} plugins: {_and(self.labels)}"
        fix = f"uninstall or fix {' or '.join(self.distributions)}" if self.distributions \
            else "remove one of them"
        return f"{what} is registered {by}; cambrain will not guess which to use: {fix}"


@attrs.define
class _Loaded:
    name: str
    plugin: object
    distribution: str | None
    version: str | None
    builtin: bool
    registrations: list[tuple[str, str, Callable[..., Any], type[BaseModel] | None]]

    @property
    def label(self) -> str:
        return _label(self.name, self.distribution, self.version, self.builtin)


class Registry:
    """The plugin manager plus the kinds the plugins registered, by category."""

    def __init__(
        self,
        builtins: Iterable[str] = BUILTIN_PLUGINS,
        entry_points: bool = True,
        extra: Iterable[object] = (),
    ) -> None:
        self.pm = pluggy.PluginManager("cambrain")
        self.pm.add_hookspecs(hookspecs)
        self.failures: list[LoadFailure] = []
        self.conflicts: list[Conflict] = []
        self.kinds: dict[str, dict[str, KindInfo]] = {c: {} for c in CATEGORIES}
        self._loaded: dict[str, _Loaded] = {}
        self._offered: list[object] = []  # identity list: a second offer changes nothing
        self._claimed: dict[str, str] = {}  # entry-point or module name -> who claimed it
        version = _version("cambrain")
        for path in builtins:
            self._load_module(path, "cambrain", version)
        if entry_points:
            self._load_entry_points()
        for plugin in extra:
            self._offer(plugin, None, None, None, False)
        self._index()

    # -- loading -----------------------------------------------------------------------

    def _load_module(self, path: str, dist: str | None, version: str | None) -> None:
        self._claimed[path] = _label(path, dist, version, True)
        try:
            with _quiet():
                module = importlib.import_module(path)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # SystemExit too: a broken plugin takes nothing down
            self.failures.append(LoadFailure(path, f"import failed: {_one_line(exc)}",
                                             dist, version, True))
            return
        self._offer(module, path, dist, version, True)

    def _load_entry_points(self) -> None:
        for dist, eps in _entry_points(self.failures):
            name, version = _dist_name_version(dist)
            for ep in eps:
                here = _label(ep.name, name, version, False)
                if ep.name in self._claimed:
                    if self._claimed[ep.name] != here:  # the same distribution twice: fine
                        self.failures.append(LoadFailure(
                            ep.name, f"the plugin name '{ep.name}' is already "
                            f"taken by {self._claimed[ep.name]}; rename one entry point",
                            name, version))
                    continue
                self._claimed[ep.name] = here
                try:
                    with _quiet():
                        plugin = ep.load()
                except KeyboardInterrupt:
                    raise
                except BaseException as exc:
                    self.failures.append(LoadFailure(
                        ep.name, f"import of '{ep.value}' failed: {_one_line(exc)}",
                        name, version))
                    continue
                self._offer(plugin, ep.name, name, version, False)

    def add(self, plugin: object, name: str | None = None) -> tuple[LoadFailure, ...]:
        """Register a plugin object at run time (tests, notebooks) and return its load
        failures (also kept in :attr:`failures`). Adding the same object again changes
        nothing; only the new plugin's registration hooks are called."""
        before = len(self.failures)
        self._offer(plugin, name, None, None, False)
        self._index()
        return tuple(self.failures[before:])

    def _offer(self, plugin: object, name: str | None, dist: str | None,
               version: str | None, builtin: bool) -> None:
        if any(p is plugin for p in self._offered):
            return
        self._offered.append(plugin)
        if name is None:
            name = self._free_name(_readable_name(plugin))
        elif name in self._loaded or self.pm.has_plugin(name):
            self.failures.append(LoadFailure(
                name, f"the plugin name '{name}' is already taken by "
                f"{self._loaded[name].label if name in self._loaded else 'another plugin'}",
                dist, version, builtin))
            return
        problem = self._validate(plugin, builtin)
        if problem is None:
            problem = self._register(plugin, name)
        registrations: list[tuple[str, str, Callable[..., Any], Any]] = []
        if problem is None:
            problem = self._call_registration_hooks(plugin, registrations)
            if problem is not None:
                self.pm.unregister(plugin=plugin, name=name)
        if problem is not None:
            self.failures.append(LoadFailure(name, problem, dist, version, builtin))
            return
        self._loaded[name] = _Loaded(name, plugin, dist, version, builtin, registrations)

    def _free_name(self, base: str) -> str:
        name, n = base, 1
        while name in self._loaded or self.pm.has_plugin(name) or name in self._claimed:
            n += 1
            name = f"{base}#{n}"
        return name

    def _validate(self, plugin: object, builtin: bool) -> str | None:
        """What pluggy would refuse at ``register`` (or ``check_pending``), said in one
        line, before anything is registered; None if the plugin is fine. An installed
        plugin without hooks is refused too: it is almost always a hookimpl marker of
        another project or a misspelt one (a built-in may be listed for its module alone)."""
        try:
            impls = _hookimpls(self.pm, plugin)
        except Exception as exc:  # an attribute that raises when read
            return f"its hooks cannot be read: {_one_line(exc)}"
        if not impls and not builtin:
            return "implements no cambrain hook (mark hook functions with " \
                   "cambrain.core.hookimpl, spelt as in cambrain.core.hookspecs)"
        for hook, impl in impls:
            caller = getattr(self.pm.hook, hook, None)
            if caller is None or caller.spec is None:
                if impl.optionalhook:
                    continue
                near = difflib.get_close_matches(hook, HOOK_NAMES, n=1)
                hint = f" (did you mean {near[0]}?)" if near else ""
                return f"implements {hook}, which is not a cambrain hook{hint}"
            wanted = caller.spec.argnames
            extra = [a for a in impl.argnames if a not in wanted]
            if extra:
                return (f"{hook}() takes {_and(repr(a) for a in extra)}, which the hook "
                        f"does not pass (it passes: {', '.join(wanted) or 'nothing'})")
            if hook in hookspecs.REGISTRATION_HOOKS:
                if impl.hookwrapper or impl.wrapper:
                    return f"{hook} cannot be a wrapper (it is called once, with register)"
                if "register" not in impl.argnames:
                    return f"{hook}() does not take 'register', so it cannot register anything"
        return None

    def _register(self, plugin: object, name: str) -> str | None:
        try:
            self.pm.register(plugin, name=name)
        except Exception as exc:  # what _validate did not foresee
            with contextlib.suppress(Exception):
                self.pm.unregister(plugin=plugin, name=name)
            return f"refused by the plugin manager: {_one_line(exc, with_type=False)}"
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError as exc:
            if exc.plugin is plugin:  # (an observer of a run in progress is not ours to judge)
                self.pm.unregister(plugin=plugin, name=name)
                return f"refused by the plugin manager: {_one_line(exc, with_type=False)}"
        return None

    def _call_registration_hooks(self, plugin: object,
                                 out: list[tuple[str, str, Callable[..., Any], Any]]) -> str | None:
        for hook_name, category in hookspecs.REGISTRATION_HOOKS.items():
            for impl in getattr(self.pm.hook, hook_name).get_hookimpls():
                if impl.plugin is not plugin:
                    continue
                register, close = _registrar(category, out)
                try:
                    with _quiet():
                        impl.function(register=register)
                except KeyboardInterrupt:
                    raise
                except BaseException as exc:
                    return f"{hook_name} raised {_one_line(exc)}"
                finally:
                    close()
        return None

    def _index(self) -> None:
        """Kinds and conflicts from every loaded plugin's registrations (order-free)."""
        by_kind: dict[tuple[str, str], list[tuple[str, Callable[..., Any], Any]]] = {}
        for loaded in self._loaded.values():
            for category, kind, factory, params in loaded.registrations:
                entries = by_kind.setdefault((category, kind), [])
                if not any(p == loaded.name and f is factory for p, f, _ in entries):
                    entries.append((loaded.name, factory, params))
        self.kinds = {c: {} for c in CATEGORIES}
        self.conflicts = []
        for (category, kind), entries in by_kind.items():
            if len(entries) == 1:
                plugin, factory, params = entries[0]
                self.kinds[category][kind] = KindInfo(kind, category, factory, plugin, params)
            else:
                loaded = [self._loaded[p] for p, _, _ in entries]
                dists = dict.fromkeys(p.distribution for p in loaded
                                      if p.distribution and not p.builtin)
                self.conflicts.append(Conflict(category, kind, tuple(p.name for p in loaded),
                                               tuple(p.label for p in loaded), tuple(dists)))

    # -- lookups -----------------------------------------------------------------------

    def unavailable(self, category: str, kind: object) -> str | None:
        """Why ``kind`` cannot be used (a conflict, or unknown plus the plugins that failed
        to load, which might have provided it); None if it can."""
        if isinstance(kind, str) and kind in self.kinds.get(category, {}):
            return None
        for conflict in self.conflicts:
            if (conflict.category, conflict.kind) == (category, kind):
                return str(conflict)
        message = (f"unknown {category[:-1]} kind {show(kind)} "
                   f"(known kinds: {', '.join(self.known(category)) or 'none'})")
        return message + self._failure_note(str(kind))

    def _failure_note(self, kind: str) -> str:
        if not self.failures:
            return ""
        ranked = sorted(self.failures, key=lambda f: kind.lower() not in f.name.lower())
        shown = "; ".join(str(f) for f in ranked[:_FAILURES_NAMED])
        more = len(ranked) - _FAILURES_NAMED
        return f"\n{shown}" + (f"; and {more} more (cambrain plugins lists them)"
                               if more > 0 else "")

    def factory(self, category: str, kind: str) -> Callable[..., Any]:
        problem = self.unavailable(category, kind)
        if problem is not None:
            raise PluginError(problem)
        return self.kinds[category][kind].factory

    def schema(self, category: str, kind: str) -> type[BaseModel]:
        """The parameter schema of a usable kind (PluginError for any other)."""
        self.factory(category, kind)
        return self.kinds[category][kind].schema

    def known(self, category: str) -> list[str]:
        """The usable kinds of a category (a kind in conflict is not usable)."""
        return sorted(self.kinds.get(category, {}))

    def label(self, name: str) -> str:
        """A plugin's name as messages show it: with its distribution and version."""
        if name in self._loaded:
            return self._loaded[name].label
        return next((f.label for f in self.failures if f.name == name), name)

    def plugins(self) -> list[PluginInfo]:
        infos = []
        for name in sorted(self._loaded):
            loaded = self._loaded[name]
            hooks = tuple(sorted(h.name for h in self.pm.get_hookcallers(loaded.plugin) or []))
            kinds: dict[str, list[str]] = {}
            for category, kind, _, _ in loaded.registrations:
                if kind not in kinds.setdefault(category, []):
                    kinds[category].append(kind)
            infos.append(PluginInfo(name, loaded.distribution, loaded.version, hooks,
                                    {c: tuple(ks) for c, ks in kinds.items()}, loaded.builtin))
        return infos

    @property
    def hook(self) -> Any:
        return self.pm.hook


# -- helpers ---------------------------------------------------------------------------

def _registrar(category: str, out: list[tuple[str, str, Callable[..., Any], Any]]
               ) -> tuple[Callable[..., None], Callable[[], None]]:
    """The ``register(kind, factory, params=None)`` a hook receives, and a function that
    closes it (a plugin that keeps ``register`` and calls it later is refused, not obeyed).
    ``params`` is the kind's parameter schema, a pydantic model (``docs/plugins.md``)."""
    is_open = [True]

    def register(kind: str, factory: Callable[..., Any],
                 params: type[BaseModel] | None = None) -> None:
        if not is_open[0]:
            raise PluginError(f"register({kind!r}, ...) called after the hook returned")
        if not isinstance(kind, str) or not kind.strip():
            raise PluginError(f"register({kind!r}, ...): a kind is a non-empty string")
        if not callable(factory):
            raise PluginError(f"register({kind!r}, {type(factory).__name__}): the factory "
                              f"is not callable")
        if params is not None and not (isinstance(params, type)
                                       and issubclass(params, BaseModel)):
            raise PluginError(f"register({kind!r}, ..., params={params!r}): params is a "
                              "pydantic model class (a cambrain.core.Params subclass)")
        out.append((category, kind, factory, params))

    register.__qualname__ = "register"  # TypeErrors then read "register() missing ..."

    def close() -> None:
        is_open[0] = False

    return register, close


def _hookimpls(pm: pluggy.PluginManager, plugin: object) -> list[tuple[str, pluggy.HookImpl]]:
    impls = []
    for attr in dir(plugin):
        opts = pm.parse_hookimpl_opts(plugin, attr)
        if opts is None:
            continue
        opts = {"wrapper": False, "hookwrapper": False, "optionalhook": False,
                "tryfirst": False, "trylast": False, "specname": None, **opts}
        impl = pluggy.HookImpl(plugin, "", getattr(plugin, attr), opts)  # type: ignore[arg-type]
        impls.append((opts.get("specname") or attr, impl))
    return impls


def _entry_points(failures: list[LoadFailure]) -> Iterator[tuple[md.Distribution, list[Any]]]:
    """Each distribution's ``cambrain`` entry points, in ``sys.path`` order, one
    distribution once (the first, as ``import`` would find it); a distribution whose
    entry points cannot be read becomes a failure instead of breaking the others."""
    seen: set[str] = set()
    for dist in md.distributions():
        key = getattr(dist, "_normalized_name", None) or repr(dist)
        if key in seen:
            continue
        seen.add(key)
        try:
            eps = [ep for ep in dist.entry_points if ep.group == ENTRY_POINT_GROUP]
        except Exception as exc:
            name, version = _dist_name_version(dist)
            failures.append(LoadFailure(str(name or key), "its entry_points.txt cannot be "
                                        f"read: {_one_line(exc)}", name, version))
            continue
        if eps:
            yield dist, eps


def _dist_name_version(dist: md.Distribution) -> tuple[str | None, str | None]:
    try:
        meta = dist.metadata
        return meta["Name"] or None, meta["Version"] or None
    except Exception:  # unreadable METADATA: the entry point is still named
        return None, None


def _readable_name(plugin: object) -> str:
    """A module's path, or ``module.Class`` for a class or an instance: never a repr."""
    if isinstance(plugin, type(sys)):
        return plugin.__name__
    owner = plugin if isinstance(plugin, type) or (callable(plugin) and hasattr(
        plugin, "__qualname__")) else type(plugin)
    module = getattr(owner, "__module__", None) or "plugin"
    qualname = getattr(owner, "__qualname__", None) or type(owner).__name__
    return f"{module}.{qualname.replace('.<locals>', '')}"


def _label(name: str, dist: str | None, version: str | None, builtin: bool) -> str:
    if builtin:
        return f"{name} (built-in)"
    if dist:
        return f"{name} ({dist} {version})" if version else f"{name} ({dist})"
    return name


def _and(items: Iterable[str]) -> str:
    items = list(items)
    return ", ".join(items[:-1]) + f" and {items[-1]}" if len(items) > 1 else "".join(items)


def _one_line(exc: BaseException, with_type: bool = True) -> str:
    """``Type: message (at file.py:line)`` on one line, cut to a readable length."""
    if isinstance(exc, SystemExit):
        text = f"called sys.exit({exc.code!r})"
    else:
        text = " ".join(str(exc).split())
        if with_type:
            text = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    if len(text) > _MESSAGE_CHARS:
        text = text[:_MESSAGE_CHARS - 3] + "..."
    where = _where(exc)
    return f"{text} (at {where})" if where else text


_NOT_THE_PLUGIN = re.compile(r"(^<frozen |[/\\](importlib|pluggy)[/\\]|core[/\\]registry\.py$)")


def _where(exc: BaseException) -> str | None:
    """The innermost frame of the plugin's own code: ``folder/file.py:line``."""
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if not _NOT_THE_PLUGIN.search(f.filename)]
    if not frames:
        return None
    path = Path(frames[-1].filename)
    return f"{'/'.join(path.parts[-2:])}:{frames[-1].lineno}"


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """A plugin's prints go to stderr while it loads, so ``--json`` stays JSON."""
    with contextlib.redirect_stdout(sys.stderr):
        yield


def _version(dist: str) -> str | None:
    try:
        return md.version(dist)
    except md.PackageNotFoundError:
        return None


_default: Registry | None = None
_default_lock = threading.Lock()


def default_registry() -> Registry:
    """The process-wide registry of built-in and installed plugins (created on first use,
    once even when two threads ask at the same time)."""
    global _default
    with _default_lock:
        if _default is None:
            _default = Registry()
        return _default
