"""Plugin registries: a namespace per kind, filled from entry-point groups, loaded lazily.

Built-ins register through the same entry-point groups as third-party
packages (see ``pyproject.toml``), so a plugin from another distribution is
named in a spec exactly like a built-in.  Nothing is imported until a spec
names it (or ``plugins list`` asks for summaries).  An unknown name raises
``PluginError`` with close matches and the installed names; a plugin that
fails to import is reported by name and does not break the others.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import metadata
from typing import Any

from motionspec.errors import PluginError
from motionspec.registry.plugin import ConstraintTerm, CostTerm, Plugin, SkeletonPreset
from motionspec.registry.suggest import did_you_mean


@dataclass(frozen=True)
class Entry:
    name: str
    kind: str
    target: str  # "module:attribute"
    distribution: str


class Registry:
    """All plugins of one kind, e.g. ``Registry("cost", "motionspec.costs", CostTerm)``."""

    def __init__(self, kind: str, group: str, base: type[Plugin]):
        self.kind = kind
        self.group = group
        self.base = base
        self._entries: dict[str, tuple[Entry, Any]] | None = None
        self._loaded: dict[str, type[Plugin]] = {}
        self._extra: dict[str, type[Plugin]] = {}

    # ---------------------------------------------------------------- discovery
    def _discover(self) -> dict[str, tuple[Entry, Any]]:
        if self._entries is None:
            found: dict[str, tuple[Entry, Any]] = {}
            for ep in metadata.entry_points(group=self.group):
                dist = ep.dist.name if ep.dist is not None else "?"
                found.setdefault(ep.name, (Entry(ep.name, self.kind, ep.value, dist), ep))
            self._entries = found
        return self._entries

    def names(self) -> list[str]:
        return sorted(set(self._discover()) | set(self._extra))

    def entries(self) -> list[Entry]:
        discovered = [entry for entry, _ in self._discover().values()]
        extra = [Entry(n, self.kind, f"{c.__module__}:{c.__qualname__}", "(registered at runtime)") for n, c in self._extra.items()]
        return sorted(discovered + extra, key=lambda e: e.name)

    def __contains__(self, name: str) -> bool:
        return name in self._extra or name in self._discover()

    # ------------------------------------------------------------------ loading
    def get(self, name: str) -> type[Plugin]:
        """The plugin class registered as ``name``; imports its module on first use."""
        if name in self._extra:
            return self._extra[name]
        if name in self._loaded:
            return self._loaded[name]
        entries = self._discover()
        if name not in entries:
            raise PluginError(f"unknown {self.kind} {name!r}; {did_you_mean(name, self.names(), self.kind)}")
        entry, ep = entries[name]
        try:
            cls = ep.load()
        except Exception as exc:  # a broken third-party package must not take the CLI down
            raise PluginError(
                f"{self.kind} plugin {name!r} from distribution {entry.distribution!r} failed to import "
                f"({entry.target}): {type(exc).__name__}: {exc}"
            ) from exc
        self._validate(name, cls, entry)
        self._loaded[name] = cls
        return cls

    def _validate(self, name: str, cls: Any, entry: Entry) -> None:
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise PluginError(
                f"{self.kind} plugin {name!r} ({entry.target}) must be a subclass of "
                f"motionspec.{self.base.__module__.split('.', 1)[1]}.{self.base.__name__}"
            )
        from pydantic import BaseModel

        if not (isinstance(cls.Params, type) and issubclass(cls.Params, BaseModel)):
            raise PluginError(f"{self.kind} plugin {name!r} must declare a pydantic 'Params' model")
        if not (cls.__doc__ or "").strip():
            raise PluginError(f"{self.kind} plugin {name!r} must have a docstring saying what it computes")

    def register(self, name: str, cls: type[Plugin]) -> None:
        """Register a class at runtime (tests, notebooks).  Prefer entry points for packages."""
        self._validate(name, cls, Entry(name, self.kind, cls.__qualname__, "(runtime)"))
        self._extra[name] = cls

    def unregister(self, name: str) -> None:
        self._extra.pop(name, None)


costs = Registry("cost", "motionspec.costs", CostTerm)
constraints = Registry("constraint", "motionspec.constraints", ConstraintTerm)
skeletons = Registry("skeleton", "motionspec.skeletons", SkeletonPreset)

REGISTRIES = {"cost": costs, "constraint": constraints, "skeleton": skeletons}


def find(name: str) -> list[tuple[Registry, type[Plugin]]]:
    """Every registry that has ``name`` (a name may be both a cost and a constraint)."""
    return [(reg, reg.get(name)) for reg in REGISTRIES.values() if name in reg]
