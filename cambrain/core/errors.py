"""Errors meant for people: each names where the problem is and what is allowed."""

from __future__ import annotations

from collections.abc import Iterable


class CambrainError(Exception):
    """Base of every error cambrain raises on purpose (the CLI prints these without a traceback)."""


class ScenarioError(CambrainError):
    """A scenario file (or an override) is malformed; nothing has started."""

    def __init__(self, message: str, *, key: str | None = None, file: str | None = None) -> None:
        self.key = key
        self.file = file
        self.detail = message
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.file:
            where.append(str(self.file))
        if self.key:
            where.append(f"key '{self.key}'")
        prefix = ": ".join(where)
        return f"{prefix}: {self.detail}" if prefix else self.detail

    @property
    def errors(self) -> list[ScenarioError]:
        """Every problem this error stands for (one, unless it is a :class:`ScenarioErrors`)."""
        return [self]

    def located(self, file: str | None = None, key_prefix: str | None = None) -> ScenarioError:
        """Return a copy that also says which file and outer key it came from."""
        key = self.key
        if key_prefix:
            key = f"{key_prefix}.{key}" if key else key_prefix
        return ScenarioError(self.detail, key=key, file=file or self.file)


class ScenarioErrors(ScenarioError):
    """Several problems of one scenario, found at once (``cambrain check`` prints each on a
    line). It reads as its first problem (``key``, ``detail``), so code that handles one
    ScenarioError handles this too; ``errors`` holds them all, in the file's order."""

    def __init__(self, errors: Iterable[ScenarioError]) -> None:
        flat = [e for error in errors for e in error.errors]
        if not flat:
            raise ValueError("ScenarioErrors needs at least one error")
        self._errors = flat
        first = flat[0]
        super().__init__(first.detail, key=first.key, file=first.file)

    def _format(self) -> str:
        return "\n".join(ScenarioError._format(e) for e in self._errors)

    @property
    def errors(self) -> list[ScenarioError]:
        return list(self._errors)

    def located(self, file: str | None = None, key_prefix: str | None = None) -> ScenarioError:
        return ScenarioErrors([e.located(file, key_prefix) for e in self._errors])


def raise_all(errors: list[ScenarioError]) -> None:
    """Raise the one error, or a :class:`ScenarioErrors` of several; nothing if none."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise ScenarioErrors(errors)


class ParameterError(ScenarioError, ValueError):
    """A component refusing one of its parameters, ``key`` relative to its table
    (``ParameterError("must not exceed until", key="resume")``); the core reports it under
    the full key path. It is a ``ValueError`` too, for code that builds components directly."""


class PluginError(CambrainError):
    """A plugin is missing or broken: an unknown kind, or a plugin that failed to load."""
