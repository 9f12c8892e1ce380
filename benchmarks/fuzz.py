"""Mutation fuzz of the bundled specs through `motionspec solve` (or `check`): the exit-code histogram.

Each mutant is a bundled spec with one or two values replaced (wrong types, extremes, negative numbers,
non-finite text such as 'nan' or '.inf'), a key deleted or renamed: the mutations of
tests/test_fuzz_check.py and tests/test_fuzz_solve.py, which run a fixed few hundred of them in CI.
Every mutant is run in-process through the command line (`solve --set solver.options.max_iter=N`);
exit 70, an escaped exception or a traceback in the output is a finding, printed with the mutation
that caused it (replayable: same spec, count and seed).  Exit status 1 if there was any finding.

Run:  python benchmarks/fuzz.py 500                      # 500 mutants of each bundled spec
      python benchmarks/fuzz.py 200 --spec lift_2d.yaml --seed 3 --check
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"
sys.path.insert(0, str(ROOT / "tests"))  # the mutation helpers of the test suite


def run(spec: Path, count: int, seed: int, check_only: bool, max_iter: int, work: Path, verbose: bool):
    """(exit-code histogram, findings, seconds) for ``count`` mutants of ``spec``."""
    from typer.testing import CliRunner

    from test_fuzz_check import check_exit
    from test_fuzz_solve import bad_outcome, mutants, solve_exit

    runner = CliRunner()
    codes: Counter = Counter()
    findings = []
    start = time.perf_counter()
    for i, (doc, what) in enumerate(mutants(spec, count, seed)):
        directory = work / spec.stem / f"m{i:05d}"
        directory.mkdir(parents=True, exist_ok=True)
        if check_only:
            code, output = check_exit(doc, directory, runner)
        else:
            code, output = solve_exit(doc, directory, runner, max_iter)
        codes[code] += 1
        if bad_outcome(code, output) or (check_only and code not in (0, 1)):
            findings.append(f"{spec.name} #{i}: exit {code} for {what}: {output.strip().splitlines()[-3:]}")
            if verbose:
                print(findings[-1], flush=True)
    return codes, findings, time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("count", type=int, help="mutants per spec")
    parser.add_argument("--spec", action="append", help="a bundled spec (repeatable; default: all of specs/)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--check", action="store_true", help="run `check` instead of `solve`")
    parser.add_argument("--max-iter", type=int, default=3, help="solver.options.max_iter (default 3)")
    parser.add_argument("-v", "--verbose", action="store_true", help="print each finding as it is found")
    args = parser.parse_args(argv)
    specs = [SPECS / name for name in args.spec] if args.spec else sorted(SPECS.glob("*.yaml"))
    all_findings = []
    with tempfile.TemporaryDirectory(prefix="motionspec-fuzz-") as tmp:
        os.environ.setdefault("MOTIONSPEC_CACHE_DIR", str(Path(tmp) / "cache"))  # not the user's cache
        for spec in specs:
            codes, findings, seconds = run(spec, args.count, args.seed, args.check, args.max_iter, Path(tmp),
                                           args.verbose)
            histogram = ", ".join(f"exit {code}: {n}" for code, n in sorted(codes.items()))
            print(f"{spec.name}: {args.count} mutants in {seconds:.1f} s ({seconds / args.count:.2f} s each): "
                  f"{histogram}", flush=True)
            all_findings += findings
    if all_findings and not args.verbose:
        print("\n".join(all_findings))
    print(f"{len(all_findings)} finding(s)")
    return 1 if all_findings else 0


if __name__ == "__main__":
    sys.exit(main())
