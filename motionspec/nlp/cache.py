"""Derivative cache: the generated CasADi functions of a phase, stored on disk and reused across runs.

The key is a SHA-256 of everything the compiled model is a deterministic
function of: the skeleton, load and phase sections of the resolved spec, the
source of motionspec and of every plugin module the phase uses, and the
CasADi version.  On a hit the Pyomo model is neither built nor translated;
the cached functions were derived from an identical model.  Location:
``$MOTIONSPEC_CACHE_DIR`` or ``~/.cache/motionspec``; safe to delete.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import pickle
import sys
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from motionspec.nlp.oracle import GroupClass, Oracle

FORMAT = 1


@lru_cache(maxsize=1)
def _motionspec_source_hash() -> str:
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _plugin_source_hash(plugin) -> str:
    module = sys.modules.get(type(plugin).__module__)
    try:
        source = inspect.getsource(module) if module is not None else repr(type(plugin))
    except (OSError, TypeError):
        source = repr(type(plugin))
    return hashlib.sha256(source.encode()).hexdigest()


@dataclass
class CacheEntry:
    oracle: Oracle
    x0: np.ndarray  # the initial guess computed for the same spec
    scales: dict[str, float]  # cost normalization computed at that guess
    load_s: float


class OracleCache:
    def __init__(self, directory: Path):
        self.directory = Path(directory)

    def key(self, task, phase_name: str, extra_constraints=()) -> str:
        from motionspec.compile.problem import _terms

        phase = task.phases[phase_name]
        sections = {
            "skeleton": task.skeleton.model_dump(mode="json"),
            "load": task.load.model_dump(mode="json") if task.load else None,
            "phase": phase.model_dump(mode="json", exclude={"description", "reference"}),
            "objective": task.objective_of(phase_name).model_dump(mode="json"),
            "extra": [(t.key, t.name, t.plugin.params.model_dump(mode="json")) for t in extra_constraints],
        }
        terms = _terms(phase.costs, "c") + _terms(phase.constraints, "k") + list(extra_constraints)
        plugins = sorted({_plugin_source_hash(t.plugin) for t in terms})
        material = json.dumps([FORMAT, sections, plugins, _motionspec_source_hash(), ca.__version__], sort_keys=True)
        return hashlib.sha256(material.encode()).hexdigest()

    def _path(self, key: str) -> Path:
        return self.directory / f"{key}.pkl"

    def load(self, key: str) -> "CacheEntry | None":
        path = self._path(key)
        if not path.exists():
            return None
        start = time.perf_counter()
        try:
            with path.open("rb") as fh:
                data = pickle.load(fh)
            classes = [_class_from(d) for d in data["classes"]]
            oracle = Oracle(data["n_x"], data["n_g"], classes)
        except Exception:  # a corrupt or incompatible entry is a miss, never an error
            return None
        return CacheEntry(oracle, np.asarray(data["x0"]), data.get("scales", {}), time.perf_counter() - start)

    def store(self, key: str, oracle: Oracle, x0: np.ndarray, scales: dict[str, float]) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        data = {"n_x": oracle.n_x, "n_g": oracle.n_g, "x0": np.asarray(x0), "scales": dict(scales),
                "classes": [_class_to(c) for c in oracle.classes]}
        tmp = self._path(key).with_suffix(".tmp")
        with tmp.open("wb") as fh:
            pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(self._path(key))


def _class_to(c: GroupClass) -> dict:
    # The per-member functions are stored; GroupClass maps them over its members on load.
    return {
        "n_z": c.n_z, "n_rows": c.n_rows,
        **{k: getattr(c, k).serialize() for k in ("value", "first", "second")},
        "jac_nz": c.jac_nz, "hess_nz": c.hess_nz, "A": c.A, "C": c.C, "cols": c.cols, "rows": c.rows,
    }


def _class_from(d: dict) -> GroupClass:
    fns = {k: ca.Function.deserialize(d[k]) for k in ("value", "first", "second")}
    return GroupClass(d["n_z"], d["n_rows"], fns["value"], fns["first"], fns["second"],
                      tuple(np.asarray(a) for a in d["jac_nz"]), tuple(np.asarray(a) for a in d["hess_nz"]),
                      d["A"], d["C"], d["cols"], d["rows"])


def default_cache() -> OracleCache:
    base = os.environ.get("MOTIONSPEC_CACHE_DIR")
    if base:
        return OracleCache(Path(base))
    xdg = os.environ.get("XDG_CACHE_HOME")
    return OracleCache(Path(xdg) / "motionspec" if xdg else Path.home() / ".cache" / "motionspec")
