"""The derivative cache cannot execute code or lie: crafted, planted, edited and swapped entries are misses."""

from __future__ import annotations

import errno
import multiprocessing
import os
import pickle
import stat
import warnings

import numpy as np
import pytest

from conftest import SPECS

KEY_A = "a" * 64
KEY_B = "b" * 64


@pytest.fixture(scope="module")
def oracle():
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.nlp.build import build_oracle
    from motionspec.spec.loader import load_spec

    task = load_spec(SPECS / "lift_2d.yaml", ["phases.lift.nodes=7"])
    problem = build_problem(task, "lift")
    return build_oracle(compile_phase(problem)), problem.x0


def _cache(directory, **kwargs):
    from motionspec.nlp.cache import OracleCache

    return OracleCache(directory, **kwargs)


def _miss_with_warning(cache, key, match: str = ""):
    from motionspec.nlp.cache import CacheWarning

    with pytest.warns(CacheWarning, match=match):
        assert cache.load(key) is None


def _no_warning_load(cache, key):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return cache.load(key)


def test_round_trip_gives_identical_values_and_derivatives(oracle, tmp_path):
    o, x0 = oracle
    cache = _cache(tmp_path / "cache")
    assert cache.store(KEY_A, o, x0, {"effort": 2.5})
    entry = _no_warning_load(_cache(tmp_path / "cache"), KEY_A)  # a fresh object: nothing kept in memory
    assert entry is not None and entry.scales == {"effort": 2.5}
    np.testing.assert_array_equal(entry.x0, x0)
    lifted = [c.lifted is not None for c in o.classes]
    assert any(lifted) and [c.lifted is not None for c in entry.oracle.classes] == lifted  # the squares' functions
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = x0 + 0.01 * rng.standard_normal(o.n_x)
        lam = rng.standard_normal(o.n_g)
        assert entry.oracle.objective(x) == o.objective(x)
        for name in ("constraints", "gradient", "jacobian"):
            np.testing.assert_array_equal(getattr(entry.oracle, name)(x), getattr(o, name)(x))
        np.testing.assert_array_equal(entry.oracle.hessian(x, lam, 0.7), o.hessian(x, lam, 0.7))
    for name in ("jacobian_structure", "hessian_structure"):
        for ours, theirs in zip(getattr(entry.oracle, name)(), getattr(o, name)()):
            np.testing.assert_array_equal(ours, theirs)


def test_directory_and_files_are_private(oracle, tmp_path):
    o, x0 = oracle
    directory = tmp_path / "new" / "cache"
    _cache(directory).store(KEY_A, o, x0, {})
    assert stat.S_IMODE(directory.stat().st_mode) == 0o700
    for path in directory.iterdir():
        assert stat.S_IMODE(path.lstat().st_mode) == 0o600, path.name


class _Planted:
    """A pickle that creates a file when unpickled: what an attacker would plant."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_crafted_pickle_is_never_executed(oracle, tmp_path):
    o, x0 = oracle
    directory = tmp_path / "cache"
    _cache(directory).store(KEY_B, o, x0, {})  # a real directory with its key
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Planted(marker))
    probe = tmp_path / "probe"
    pickle.loads(pickle.dumps(_Planted(probe)))
    assert probe.exists()  # the payload does run when unpickled: the test can fail
    (directory / f"{KEY_A}.msc").write_bytes(payload)
    (directory / f"{KEY_A}.pkl").write_bytes(payload)  # the old format's name too
    cache = _cache(directory)
    _miss_with_warning(cache, KEY_A)
    assert not marker.exists()


def test_old_pickle_entries_are_ignored_with_a_warning(tmp_path):
    directory = tmp_path / "cache"
    directory.mkdir(mode=0o700)
    marker = tmp_path / "pwned"
    (directory / f"{KEY_A}.pkl").write_bytes(pickle.dumps(_Planted(marker)))
    _miss_with_warning(_cache(directory), KEY_A, match="old pickle format")
    assert not marker.exists()


def test_symlink_at_the_entry_name_is_not_followed(oracle, tmp_path):
    o, x0 = oracle
    directory = tmp_path / "cache"
    _cache(directory).store(KEY_B, o, x0, {})
    target = tmp_path / "precious.txt"
    target.write_text("keep me\n")
    entry = directory / f"{KEY_A}.msc"
    entry.symlink_to(target)
    cache = _cache(directory)
    _miss_with_warning(cache, KEY_A)
    assert cache.store(KEY_A, o, x0, {})
    assert target.read_text() == "keep me\n"
    assert not entry.is_symlink() and _no_warning_load(cache, KEY_A) is not None


def test_symlink_at_the_temporary_name_is_not_followed(oracle, tmp_path, monkeypatch):
    import motionspec.nlp.cache as cache_module
    from motionspec.nlp.cache import CacheWarning

    o, x0 = oracle
    directory = tmp_path / "cache"
    directory.mkdir(mode=0o700)
    target = tmp_path / "precious.txt"
    target.write_text("keep me\n")
    monkeypatch.setattr(cache_module.secrets, "token_hex", lambda n=16: "0" * (2 * n))  # a predictable name
    (directory / f".{KEY_A}.{'0' * 16}.tmp").symlink_to(target)
    with pytest.warns(CacheWarning, match="cannot write"):
        assert not _cache(directory).store(KEY_A, o, x0, {})
    assert target.read_text() == "keep me\n"


@pytest.mark.parametrize("damage", ["flip", "truncate", "append"])
def test_an_edited_entry_is_a_miss(oracle, tmp_path, damage):
    o, x0 = oracle
    cache = _cache(tmp_path / "cache")
    cache.store(KEY_A, o, x0, {})
    path = tmp_path / "cache" / f"{KEY_A}.msc"
    data = bytearray(path.read_bytes())
    if damage == "flip":
        data[len(data) // 2] ^= 0x01
    elif damage == "truncate":
        data = data[: len(data) - 100]
    else:
        data += b"\0"
    path.write_bytes(bytes(data))
    _miss_with_warning(_cache(tmp_path / "cache"), KEY_A, match="checksum")


def test_swapped_entries_between_two_loads_are_misses(oracle, tmp_path):
    """The issue's 20 kg spec answered with the 10 kg entry: different keys, and a swap is detected."""
    from motionspec.spec.loader import load_spec

    o, x0 = oracle
    cache = _cache(tmp_path / "cache")
    light = load_spec(SPECS / "lift_2d.yaml", ["load.mass=10 kg"])
    heavy = load_spec(SPECS / "lift_2d.yaml", ["load.mass=20 kg"])
    key_light, key_heavy = cache.key(light, "lift"), cache.key(heavy, "lift")
    assert key_light != key_heavy
    cache.store(key_light, o, x0, {"effort": 1.0})
    cache.store(key_heavy, o, x0 + 1.0, {"effort": 2.0})
    a, b = tmp_path / "cache" / f"{key_light}.msc", tmp_path / "cache" / f"{key_heavy}.msc"
    swap = a.with_suffix(".swap")
    a.rename(swap)
    b.rename(a)
    swap.rename(b)
    fresh = _cache(tmp_path / "cache")
    _miss_with_warning(fresh, key_light, match="checksum")
    _miss_with_warning(fresh, key_heavy, match="checksum")


def test_an_entry_written_with_another_directorys_key_is_a_miss(oracle, tmp_path):
    o, x0 = oracle
    _cache(tmp_path / "one").store(KEY_A, o, x0, {})
    _cache(tmp_path / "two").store(KEY_B, o, x0, {})
    (tmp_path / "two" / f"{KEY_A}.msc").write_bytes((tmp_path / "one" / f"{KEY_A}.msc").read_bytes())
    _miss_with_warning(_cache(tmp_path / "two"), KEY_A, match="checksum")


def test_the_key_covers_the_sections_and_the_package_data(tmp_path):
    from motionspec.nlp.cache import OracleCache, _hash_tree
    from motionspec.spec.loader import load_spec

    cache = OracleCache(tmp_path)
    base = cache.key(load_spec(SPECS / "lift_2d.yaml"), "lift")
    for override in ("load.mass=10.5 kg", "phases.lift.nodes=31", "skeleton.subject.mass=80 kg"):
        assert cache.key(load_spec(SPECS / "lift_2d.yaml", [override]), "lift") != base, override
    assert cache.key(load_spec(SPECS / "lift_2d.yaml", ["solver.options.max_iter=7"]), "lift") == base
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "table.csv").write_text("1,2\n")
    before = _hash_tree(package)
    (package / "table.csv").write_text("1,3\n")
    assert _hash_tree(package) != before  # data files, not only the .py sources, are key material


def test_a_directory_writable_by_others_is_ignored(oracle, tmp_path):
    from motionspec.nlp.cache import CacheWarning

    o, x0 = oracle
    directory = tmp_path / "cache"
    _cache(directory).store(KEY_A, o, x0, {})
    directory.chmod(0o777)
    with pytest.warns(CacheWarning, match="writable by group or others"):
        assert _cache(directory).load(KEY_A) is None


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="needs root to chown")
def test_a_directory_owned_by_another_user_is_ignored(oracle, tmp_path):
    from motionspec.nlp.cache import CacheWarning

    o, x0 = oracle
    directory = tmp_path / "cache"
    _cache(directory).store(KEY_A, o, x0, {})
    os.chown(directory, 65534, 65534)
    with pytest.warns(CacheWarning, match="owned by another user"):
        assert _cache(directory).load(KEY_A) is None


def test_a_full_disk_is_a_warning(oracle, tmp_path, monkeypatch):
    import motionspec.nlp.cache as cache_module
    from motionspec.nlp.cache import CacheWarning

    o, x0 = oracle
    cache = _cache(tmp_path / "cache")

    def full(*_):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(cache_module.os, "replace", full)
    with pytest.warns(CacheWarning, match="No space left"):
        assert not cache.store(KEY_A, o, x0, {})
    assert [p.name for p in (tmp_path / "cache").iterdir()] == ["hmac.key"]  # the temporary file was removed


def test_an_unwritable_cache_is_a_warning_and_the_solve_succeeds(tmp_path, run_cli):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory\n")
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(tmp_path / "out"), "-q",
                     env={"MOTIONSPEC_CACHE_DIR": str(blocker / "cache")})
    assert result.returncode == 0, result.stdout + result.stderr
    assert "derivative cache" in result.stderr and "cannot create" in result.stderr
    assert "Traceback" not in result.stderr
    assert (tmp_path / "out" / "summary.json").exists()


def _store_repeatedly(directory, oracle, x0, barrier, times):
    cache = _cache(directory)
    barrier.wait()
    for _ in range(times):
        cache.store(KEY_A, oracle, x0, {})


def test_concurrent_stores_of_one_key_leave_one_valid_entry(oracle, tmp_path):
    o, x0 = oracle
    directory = tmp_path / "cache"
    _cache(directory).store(KEY_B, o, x0, {})
    context = multiprocessing.get_context("fork")
    barrier = context.Barrier(2)
    workers = [context.Process(target=_store_repeatedly, args=(directory, o, x0, barrier, 4)) for _ in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(120)
        assert w.exitcode == 0
    names = sorted(p.name for p in directory.iterdir())
    assert names == sorted(["hmac.key", f"{KEY_A}.msc", f"{KEY_B}.msc"])  # no temporary file left behind
    assert _no_warning_load(_cache(directory), KEY_A) is not None


def test_eviction_keeps_the_size_under_the_bound_least_recently_used_first(oracle, tmp_path):
    o, x0 = oracle
    directory = tmp_path / "cache"
    probe = _cache(directory)
    probe.store("0" * 64, o, x0, {})
    size = (directory / f"{'0' * 64}.msc").stat().st_size
    os.unlink(directory / f"{'0' * 64}.msc")
    cache = _cache(directory, max_bytes=int(2.5 * size))
    keys = [str(i) * 64 for i in range(1, 5)]
    for n, key in enumerate(keys[:2]):
        cache.store(key, o, x0, {})
        os.utime(directory / f"{key}.msc", (1000 + n, 1000 + n))
    assert _no_warning_load(cache, keys[0]) is not None  # now the most recently used of the two
    cache.store(keys[2], o, x0, {})
    entries = {p.name[:64] for p in directory.glob("*.msc")}
    assert entries == {keys[0], keys[2]}
    assert sum(p.stat().st_size for p in directory.glob("*.msc")) <= cache.max_bytes


def test_an_entry_larger_than_the_bound_is_not_stored(oracle, tmp_path):
    from motionspec.nlp.cache import CacheWarning

    o, x0 = oracle
    with pytest.warns(CacheWarning, match="exceeds the bound"):
        assert not _cache(tmp_path / "cache", max_bytes=1000).store(KEY_A, o, x0, {})


def test_a_read_only_cache_loads_entries_and_stores_none(oracle, tmp_path):
    o, x0 = oracle
    assert _cache(tmp_path / "cache").store(KEY_A, o, x0, {})
    reader = _cache(tmp_path / "cache", read_only=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # not storing is no problem to warn about
        assert not reader.store(KEY_B, o, x0, {})
    assert sorted(p.name for p in (tmp_path / "cache").glob("*.msc")) == [f"{KEY_A}.msc"]
    assert _no_warning_load(reader, KEY_A) is not None


def test_the_bound_comes_from_the_environment(monkeypatch, tmp_path):
    from motionspec.nlp.cache import CacheWarning

    monkeypatch.setenv("MOTIONSPEC_CACHE_MAX_MB", "12.5")
    assert _cache(tmp_path).max_bytes == 12_500_000
    monkeypatch.setenv("MOTIONSPEC_CACHE_MAX_MB", "lots")
    with pytest.warns(CacheWarning, match="not a size"):
        assert _cache(tmp_path).max_bytes == 500_000_000


def test_cache_info_and_clear_commands(oracle, tmp_path, run_cli):
    o, x0 = oracle
    directory = tmp_path / "cache"
    _cache(directory).store(KEY_A, o, x0, {})
    (directory / f"{KEY_B}.pkl").write_bytes(b"old")
    env = {"MOTIONSPEC_CACHE_DIR": str(directory)}
    info = run_cli("cache", "info", env=env)
    assert info.returncode == 0, info.stderr
    assert str(directory) in info.stdout and "entries: 1" in info.stdout and "old pickle format" in info.stdout
    cleared = run_cli("cache", "clear", env=env)
    assert cleared.returncode == 0, cleared.stderr
    assert "removed 2 file(s)" in cleared.stdout
    assert not list(directory.glob("*.msc")) and not list(directory.glob("*.pkl"))
