"""Derivative cache: size and store/load time of the delivery's entries, pickle (format 1) against the current format (3).

    python benchmarks/derivative_cache.py [--spec specs/box_delivery_2d.yaml] [--repeat 3]

Solves the spec once with a cache that records what it is asked to store, then stores and loads those
oracles with the format-1 layout (a pickle of CasADi's serialized strings, as before issue 9; written and
read here only, in a fresh temporary directory) and with ``motionspec.nlp.cache``; reports the total size,
the best of ``--repeat`` store and load times, and checks that every loaded oracle gives the same values
and derivatives.
"""

from __future__ import annotations

import argparse
import json
import pickle
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from motionspec.nlp.cache import OracleCache
from motionspec.pipeline import solve_task
from motionspec.spec.loader import load_spec


class Recorder(OracleCache):
    """Never hits; keeps every (key, oracle, x0, scales) it is asked to store."""

    def __init__(self, directory):
        super().__init__(directory)
        self.stored = []

    def load(self, key):
        return None

    def store(self, key, oracle, x0, scales):
        self.stored.append((key, oracle, np.asarray(x0).copy(), dict(scales)))
        return True


class PickleFormat:
    """Format 1 (before issue 9), for comparison only: a pickle per entry."""

    def __init__(self, directory: Path):
        self.directory = directory

    def store(self, key, oracle, x0, scales):
        data = {"n_x": oracle.n_x, "n_g": oracle.n_g, "x0": x0, "scales": scales, "terms": oracle.term_keys,
                "classes": [
            {"n_z": c.n_z, "n_rows": c.n_rows, **{k: getattr(c, k).serialize() for k in ("value", "first", "second")},
             "jac_nz": c.jac_nz, "hess_nz": c.hess_nz, "A": c.A, "C": c.C, "cols": c.cols, "rows": c.rows}
            for c in oracle.classes]}
        with (self.directory / f"{key}.pkl").open("wb") as fh:
            pickle.dump(data, fh, protocol=pickle.HIGHEST_PROTOCOL)

    def load(self, key):
        import casadi as ca

        from motionspec.nlp.oracle import GroupClass, Oracle

        with (self.directory / f"{key}.pkl").open("rb") as fh:
            d = pickle.load(fh)  # our own file, written just above
        classes = [GroupClass(c["n_z"], c["n_rows"],
                              *(ca.Function.deserialize(c[k]) for k in ("value", "first", "second")),
                              c["jac_nz"], c["hess_nz"], c["A"], c["C"], c["cols"], c["rows"]) for c in d["classes"]]
        return Oracle(d["n_x"], d["n_g"], classes, d["terms"])


def _max_difference(stored, loaded) -> float:
    rng = np.random.default_rng(0)
    worst = 0.0
    for (_, o, x0, _), e in zip(stored, loaded):
        e.set_weights(o.factors)  # weights are inputs, set per solve (as solve_phase does after a load)
        x = x0 + 1e-3 * rng.standard_normal(o.n_x)
        lam = rng.standard_normal(o.n_g)
        for f in (lambda a: np.atleast_1d(a.objective(x)), lambda a: a.constraints(x), lambda a: a.gradient(x),
                  lambda a: a.jacobian(x), lambda a: a.hessian(x, lam, 1.0)):
            worst = max(worst, float(np.max(np.abs(f(o) - f(e)), initial=0.0)))
    return worst


def _bench(make, stored, repeat: int) -> dict:
    best_store, best_load, size, loaded = np.inf, np.inf, 0, []
    for _ in range(repeat):
        directory = Path(tempfile.mkdtemp(prefix="msc-bench-"))
        cache = make(directory)
        t = time.perf_counter()
        for key, oracle, x0, scales in stored:
            cache.store(key, oracle, x0, scales)
        best_store = min(best_store, time.perf_counter() - t)
        size = sum(p.stat().st_size for p in directory.iterdir() if p.suffix in (".pkl", ".msc"))
        t = time.perf_counter()
        loaded = [cache.load(key) for key, *_ in stored]
        best_load = min(best_load, time.perf_counter() - t)
        shutil.rmtree(directory)
    loaded = [getattr(e, "oracle", e) for e in loaded]
    return {"entries": len(stored), "size_MB": round(size / 1e6, 1), "store_s": round(best_store, 2),
            "load_s": round(best_load, 2), "max_abs_difference": _max_difference(stored, loaded)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spec", default=str(Path(__file__).resolve().parents[1] / "specs" / "box_delivery_2d.yaml"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    recorder = Recorder(Path(tempfile.mkdtemp()))
    # the sequential strategy: the cache holds per-phase oracles (the simultaneous route builds its one NLP anew)
    solve_task(load_spec(args.spec, ["solve.strategy=sequential"]), cache=recorder)
    for name, make in (("pickle (format 1)", PickleFormat), ("format 3", lambda d: OracleCache(d, max_bytes=10**10))):
        print(json.dumps({"format": name, **_bench(make, recorder.stored, args.repeat)}), flush=True)


if __name__ == "__main__":
    main()
