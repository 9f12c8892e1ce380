"""Derivative cache: the generated CasADi functions of a phase, stored on disk and reused across runs.

The key is a SHA-256 of everything the compiled model is a deterministic
function of: the skeleton, load and phase sections of the resolved spec, the
files of the motionspec package (code *and* data such as anthropometric
tables), the files of every plugin package the phase uses, and the versions
of CasADi, NumPy and SciPy.  On a hit the Pyomo model is neither built nor
translated; the cached functions were derived from an identical model.

Nothing in the cache can execute code or lie:

* an entry is CasADi's own serialization of the per-class functions plus
  NumPy arrays in an ``.npz`` read with ``allow_pickle=False`` and a JSON
  header -- no pickle;
* every entry carries an HMAC-SHA256 over its cache key and its contents,
  keyed by a random secret of the cache directory (``hmac.key``, mode 600).
  A file that is edited, truncated, planted or moved to another key's name
  is a miss with a :class:`CacheWarning`, and is never deserialized;
* the directory must be owned by the user and not writable by group or
  others (it is created with mode 700), else it is ignored with a warning;
* files are created with ``O_CREAT | O_EXCL | O_NOFOLLOW`` (mode 600) under
  a random temporary name and renamed into place, so concurrent stores of one
  key are safe and a planted symlink is never followed;
* a failure to create, write or read the cache (read-only, full disk) is a
  warning and a miss, never an error;
* the entries are bounded in total size (``MOTIONSPEC_CACHE_MAX_MB``,
  default 500 MB); the least recently used are evicted first.

Location: ``$MOTIONSPEC_CACHE_DIR``, else ``$XDG_CACHE_HOME/motionspec``,
else ``~/.cache/motionspec``.  Safe to delete (``motionspec cache clear``).
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import importlib.metadata
import io
import json
import os
import secrets
import stat
import sys
import time
import warnings
import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from motionspec.nlp.oracle import GroupClass, Oracle

FORMAT = 6  # 3: cost-term weights are function inputs (the "terms" list); 4: subject parameters too; 5: lifted squares;
# 6: a lifted class's r, J_r and mu from its "first" function (no "residuals" function)
MAGIC = b"motionspec-cache 2\n"
TAG_LENGTH = 64  # hex digits of an HMAC-SHA256
SUFFIX = ".msc"
LEGACY_SUFFIX = ".pkl"  # format 1 (pickle): never read, removed by clear()
KEY_FILE = "hmac.key"
ENV_DIR = "MOTIONSPEC_CACHE_DIR"
ENV_MAX_MB = "MOTIONSPEC_CACHE_MAX_MB"
DEFAULT_MAX_MB = 500.0
STALE_TEMP_S = 3600.0  # temporary files of a crashed writer older than this are removed
ZLIB_LEVEL = 1  # entries compress ~3x; level 1 keeps store and load fast
FUNCTIONS = ("value", "first", "second", "lifted")
PATTERNS = ("res_nz", "lifted_nz")  # optional (rows, columns) pairs of a class (the lifted squares')


class CacheWarning(UserWarning):
    """The derivative cache was skipped or an entry was rejected; the solve goes on without it."""


def _warn(message: str) -> None:
    warnings.warn(f"derivative cache: {message}", CacheWarning, stacklevel=3)


# --------------------------------------------------------------------------- key
def _hash_tree(root: Path) -> str:
    """SHA-256 of every file below ``root`` (names and bytes), byte-code caches excluded."""
    digest = hashlib.sha256()
    files = [root] if root.is_file() else sorted(p for p in root.rglob("*") if p.is_file()
                                                  and "__pycache__" not in p.parts and p.suffix != ".pyc")
    for path in files:
        digest.update(path.name.encode() if path == root else path.relative_to(root).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


@lru_cache(maxsize=1)
def _motionspec_source_hash() -> str:
    return _hash_tree(Path(__file__).resolve().parents[1])


@lru_cache(maxsize=32)
def _package_hash(top_level: str) -> str:
    """Hash of a plugin's whole top-level package (its helpers and data too), plus its version."""
    module = sys.modules.get(top_level)
    origin = getattr(module, "__file__", None)
    if origin is None:
        return f"{top_level}:unknown"
    path = Path(origin).resolve()
    root = path.parent if path.name == "__init__.py" else path
    try:
        version = importlib.metadata.version(top_level.replace("_", "-"))
    except importlib.metadata.PackageNotFoundError:
        version = ""
    return f"{top_level}:{version}:{_hash_tree(root)}"


def _plugin_source_hash(plugin_class: type) -> str:
    top = plugin_class.__module__.split(".", 1)[0]
    if top == "motionspec":
        return "motionspec"  # covered by the package hash
    return _package_hash(top)


def _versions() -> dict[str, str]:
    import scipy

    return {"casadi": ca.__version__, "numpy": np.__version__, "scipy": scipy.__version__}


# ------------------------------------------------------------------ entries
@dataclass
class CacheEntry:
    oracle: Oracle
    x0: np.ndarray  # the initial guess computed for the spec of ``guess_key``
    scales: dict[str, float]  # cost normalization computed at that guess
    load_s: float
    guess_key: str | None = None  # the full key (``oracle_key``) of the spec the guess was computed for


@dataclass
class CacheInfo:
    """What ``motionspec cache info`` prints."""

    directory: Path
    problem: str | None  # why the cache is not used; None when usable
    entries: int
    size_bytes: int
    max_bytes: int
    legacy_files: int
    oldest_use: float | None  # POSIX time of the least recently used entry
    newest_use: float | None


def _letter_tables() -> tuple[np.ndarray, np.ndarray]:
    """Lookup tables between a byte and CasADi's two letters for it ('a' + high nibble, 'a' + low nibble)."""
    a = ord("a")
    byte_to_pair = np.array([(a + (b >> 4)) | ((a + (b & 15)) << 8) for b in range(256)], dtype="<u2")
    pair_to_byte = np.full(1 << 16, 0xFFFF, dtype="<u2")
    pair_to_byte[byte_to_pair] = np.arange(256)
    return byte_to_pair, pair_to_byte


_BYTE_TO_PAIR, _PAIR_TO_BYTE = _letter_tables()


def _pack_function(fn: ca.Function) -> tuple[str, np.ndarray]:
    """CasADi's serialization of ``fn``: (encoding, bytes).

    CasADi writes each byte as two letters 'a'..'p'; when the text has that
    form it is packed back to bytes (half the size; checked, exact), else it
    is kept as text.
    """
    text = fn.serialize()
    raw = text.encode("utf-8")
    if len(raw) % 2 == 0:
        packed = _PAIR_TO_BYTE[np.frombuffer(raw, dtype="<u2")]
        if packed.size == 0 or packed.max() <= 0xFF:
            return "nibbles", packed.astype(np.uint8)
    return "text", np.frombuffer(raw, dtype=np.uint8)


def _unpack_function(encoding: str, blob: np.ndarray) -> ca.Function:
    if encoding == "nibbles":
        text = _BYTE_TO_PAIR[blob].tobytes().decode("ascii")
    elif encoding == "text":
        text = blob.tobytes().decode("utf-8")
    else:
        raise ValueError(f"unknown function encoding {encoding!r}")
    return ca.Function.deserialize(text)


def encode_entry(key: str, oracle: Oracle, x0: np.ndarray, scales: dict[str, float],
                 guess_key: str | None = None) -> bytes:
    """The payload of an entry: a zlib-compressed ``.npz`` of a JSON header, the functions and the arrays."""
    arrays: dict[str, np.ndarray] = {"x0": np.asarray(x0, dtype=float)}
    classes = []
    for i, c in enumerate(oracle.classes):
        encodings = {}
        for name in FUNCTIONS:
            fn = getattr(c, name)
            if fn is not None:
                encodings[name], arrays[f"c{i}.{name}"] = _pack_function(fn)
        arrays.update({f"c{i}.jac_rows": np.asarray(c.jac_nz[0]), f"c{i}.jac_cols": np.asarray(c.jac_nz[1]),
                       f"c{i}.hess_rows": np.asarray(c.hess_nz[0]), f"c{i}.hess_cols": np.asarray(c.hess_nz[1]),
                       f"c{i}.A": np.asarray(c.A), f"c{i}.C": np.asarray(c.C),
                       f"c{i}.cols": np.asarray(c.cols), f"c{i}.rows": np.asarray(c.rows)})
        for name in PATTERNS:
            pattern = getattr(c, name)
            if pattern is not None:
                arrays[f"c{i}.{name}.rows"], arrays[f"c{i}.{name}.cols"] = (np.asarray(a) for a in pattern)
        classes.append({"n_z": int(c.n_z), "n_rows": int(c.n_rows), "functions": encodings})
    header = {"format": FORMAT, "key": key, "n_x": int(oracle.n_x), "n_g": int(oracle.n_g),
              "terms": list(oracle.term_keys), "scales": {k: float(v) for k, v in scales.items()},
              "parameters": list(oracle.parameter_names), "guess_key": guess_key, "classes": classes}
    arrays["parameters"] = np.asarray(oracle.parameters, dtype=float)
    arrays["header"] = np.frombuffer(json.dumps(header, allow_nan=False).encode(), dtype=np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return zlib.compress(buffer.getvalue(), ZLIB_LEVEL)


def decode_entry(key: str, payload: bytes) -> tuple[Oracle, np.ndarray, dict[str, float], str | None]:
    """Inverse of :func:`encode_entry` (only ever called on a verified payload); raises on anything unexpected."""
    with np.load(io.BytesIO(zlib.decompress(payload)), allow_pickle=False) as npz:
        header = json.loads(npz["header"].tobytes().decode())
        if header.get("format") != FORMAT or header.get("key") != key:
            raise ValueError("the entry belongs to another key or format")
        classes = []
        for i, c in enumerate(header["classes"]):
            fns = {name: _unpack_function(c["functions"][name], npz[f"c{i}.{name}"]) if name in c["functions"]
                   else None for name in FUNCTIONS}
            patterns = {name: (npz[f"c{i}.{name}.rows"], npz[f"c{i}.{name}.cols"]) if f"c{i}.{name}.rows" in npz
                        else None for name in PATTERNS}
            classes.append(GroupClass(int(c["n_z"]), int(c["n_rows"]), fns["value"], fns["first"], fns["second"],
                                      (npz[f"c{i}.jac_rows"], npz[f"c{i}.jac_cols"]),
                                      (npz[f"c{i}.hess_rows"], npz[f"c{i}.hess_cols"]),
                                      npz[f"c{i}.A"], npz[f"c{i}.C"], npz[f"c{i}.cols"], npz[f"c{i}.rows"],
                                      fns["lifted"], patterns["res_nz"], patterns["lifted_nz"]))
        oracle = Oracle(int(header["n_x"]), int(header["n_g"]), classes, [str(t) for t in header["terms"]],
                        [str(p) for p in header["parameters"]])
        if oracle.parameter_names:
            oracle.set_parameters(np.array(npz["parameters"], dtype=float))
        guess_key = header.get("guess_key")
        return (oracle, np.array(npz["x0"], dtype=float), {k: float(v) for k, v in header["scales"].items()},
                str(guess_key) if guess_key is not None else None)


def _tag(secret: bytes, key: str, payload: bytes) -> bytes:
    mac = hmac.new(secret, digestmod=hashlib.sha256)
    mac.update(MAGIC)
    mac.update(key.encode("ascii"))
    mac.update(b"\0")
    mac.update(payload)
    return mac.hexdigest().encode("ascii")


# -------------------------------------------------------------------- files
_CREATE = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
_READ = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)


def _read_regular(path: Path, limit: int) -> bytes:
    """A regular file's bytes (not through a symlink, at most ``limit`` bytes); ``OSError`` otherwise."""
    fd = os.open(path, _READ)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise OSError(errno.EINVAL, "not a regular file", str(path))
        if info.st_size > limit:
            raise OSError(errno.EFBIG, f"larger than {limit} bytes", str(path))
        chunks, left = [], info.st_size + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 24))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        data = b"".join(chunks)
        if len(data) > info.st_size:
            raise OSError(errno.EFBIG, "grew while being read", str(path))
        return data
    finally:
        os.close(fd)


def _write_new(path: Path, chunks) -> None:
    """Write a new file exclusively (mode 600, never through a symlink); removed again on failure."""
    fd = os.open(path, _CREATE, 0o600)
    try:
        with os.fdopen(fd, "wb") as fh:
            for chunk in chunks:
                fh.write(chunk)
    except BaseException:
        _unlink(path)
        raise


def _unlink(path: Path) -> bool:
    try:
        os.unlink(path)
        return True
    except FileNotFoundError:
        return False


def _max_bytes() -> int:
    text = os.environ.get(ENV_MAX_MB, "").strip()
    if not text:
        return int(DEFAULT_MAX_MB * 1e6)
    try:
        value = float(text)
        if not (value >= 0 and np.isfinite(value)):
            raise ValueError
    except ValueError:
        _warn(f"{ENV_MAX_MB}={text!r} is not a size in MB; using {DEFAULT_MAX_MB:g}")
        return int(DEFAULT_MAX_MB * 1e6)
    return int(value * 1e6)


def _directory_problem(directory: Path) -> str | None:
    """Why ``directory`` cannot be trusted as a cache (None: it can); tightens our own 755 to 700."""
    try:
        info = os.stat(directory)
    except OSError as exc:
        return f"cannot use {directory}: {exc.strerror}"
    if not stat.S_ISDIR(info.st_mode):
        return f"{directory} is not a directory"
    if hasattr(os, "geteuid") and info.st_uid != os.geteuid():
        return f"{directory} is owned by another user (uid {info.st_uid}); ignored"
    if info.st_mode & 0o022:
        return (f"{directory} is writable by group or others (mode {stat.S_IMODE(info.st_mode):o}); ignored. "
                f"Fix: chmod 700 {directory} after checking its contents, or 'motionspec cache clear'")
    if info.st_mode & 0o077:
        try:
            os.chmod(directory, 0o700)
        except OSError:
            pass
    return None


class OracleCache:
    """Entries ``<key>.msc`` in one directory (see the module docstring for the guarantees)."""

    def __init__(self, directory: Path, max_bytes: int | None = None, read_only: bool = False):
        self.directory = Path(directory)
        self.max_bytes = _max_bytes() if max_bytes is None else int(max_bytes)
        self.read_only = read_only  # load entries, never store one (a sweep case no other case shares)
        self._problem: str | None = None
        self._checked = False
        self._secret_value: bytes | None = None
        self._legacy_warned = False

    # -------------------------------------------------------------- key
    def key(self, task, phase_name: str, extra_constraints=()) -> str:
        return oracle_key(task, phase_name, extra_constraints)

    def _path(self, key: str) -> Path:
        if len(key) != 64 or any(ch not in "0123456789abcdef" for ch in key):
            raise ValueError(f"not a cache key: {key!r}")
        return self.directory / f"{key}{SUFFIX}"

    # -------------------------------------------------------- directory
    def _usable(self, create: bool) -> bool:
        """Create (mode 700) and check the directory once; warn once if it cannot be used."""
        if self._checked:
            return self._problem is None
        if not self.directory.exists() and not create:
            return False
        self._checked = True
        try:
            self.directory.mkdir(mode=0o700, parents=True, exist_ok=True)
        except OSError as exc:
            self._problem = f"cannot create {self.directory}: {exc.strerror or exc}"
        else:
            self._problem = _directory_problem(self.directory)
        if self._problem is not None:
            _warn(f"{self._problem}; solving without it")
        return self._problem is None

    def _secret(self, create: bool) -> bytes | None:
        """The directory's HMAC key: 32 random bytes in a mode-600 file we own (made atomically)."""
        if self._secret_value is not None:
            return self._secret_value
        path = self.directory / KEY_FILE
        try:
            secret = self._read_secret(path)
        except FileNotFoundError:
            if not create:
                return None
            tmp = self.directory / f".{KEY_FILE}.{secrets.token_hex(8)}.tmp"
            _write_new(tmp, [secrets.token_hex(32).encode()])
            try:
                os.link(tmp, path)  # never replaces a key another process made meanwhile
            except FileExistsError:
                pass
            finally:
                _unlink(tmp)
            secret = self._read_secret(path)
        self._secret_value = secret
        return secret

    @staticmethod
    def _read_secret(path: Path) -> bytes:
        fd = os.open(path, _READ)
        try:
            info = os.fstat(fd)
            if (not stat.S_ISREG(info.st_mode) or info.st_mode & 0o077
                    or (hasattr(os, "geteuid") and info.st_uid != os.geteuid())):
                raise PermissionError(errno.EACCES, "the cache key must be a regular mode-600 file of yours",
                                      str(path))
            secret = os.read(fd, 256).strip()
        finally:
            os.close(fd)
        if len(secret) < 32:
            raise PermissionError(errno.EINVAL, "the cache key file is damaged; run 'motionspec cache clear'",
                                  str(path))
        return secret

    def _warn_legacy(self) -> None:
        if self._legacy_warned:
            return
        self._legacy_warned = True
        try:
            n = sum(1 for name in os.listdir(self.directory) if name.endswith(LEGACY_SUFFIX))
        except OSError:
            return
        if n:
            _warn(f"ignoring {n} file(s) of the old pickle format in {self.directory} (never loaded); "
                  "'motionspec cache clear' removes them")

    # ------------------------------------------------------------- load
    def load(self, key: str) -> "CacheEntry | None":
        """The entry of ``key``, or None (absent, rejected with a warning, or the cache is unusable)."""
        path = self._path(key)
        if not self._usable(create=False):
            return None
        self._warn_legacy()
        start = time.perf_counter()
        try:
            data = _read_regular(path, max(self.max_bytes, 1) + len(MAGIC) + TAG_LENGTH + 1)
        except FileNotFoundError:
            return None
        except OSError as exc:
            _warn(f"cannot read {path.name}: {exc.strerror or exc}; rebuilding")
            return None
        try:
            secret = self._secret(create=False)
        except OSError as exc:
            _warn(f"cannot read {KEY_FILE}: {exc.strerror or exc}; rebuilding")
            return None
        head = len(MAGIC) + TAG_LENGTH + 1
        tag, payload = data[len(MAGIC):head - 1], data[head:]
        if (secret is None or not data.startswith(MAGIC) or data[head - 1:head] != b"\n"
                or not hmac.compare_digest(tag, _tag(secret, key, payload))):
            _warn(f"rejected {path.name}: its checksum does not match its key and contents (edited, "
                  "truncated, moved or not written by motionspec); rebuilding")
            return None
        try:
            oracle, x0, scales, guess_key = decode_entry(key, payload)
        except Exception as exc:  # noqa: BLE001 - a verified but unreadable entry is still only a miss
            _warn(f"cannot decode {path.name} ({type(exc).__name__}: {exc}); rebuilding")
            return None
        try:
            os.utime(path)  # the modification time orders eviction: least recently used first
        except OSError:
            pass
        return CacheEntry(oracle, x0, scales, time.perf_counter() - start, guess_key)

    # ------------------------------------------------------------ store
    def store(self, key: str, oracle: Oracle, x0: np.ndarray, scales: dict[str, float],
              guess_key: str | None = None) -> bool:
        """Write the entry of ``key``; False (with a warning) when it could not be stored, False without one
        for a ``read_only`` cache.  ``guess_key``: the full key of the spec ``x0`` and ``scales`` belong to,
        when ``key`` is a structure key shared by other subjects (``subject_structure_key``)."""
        path = self._path(key)
        if self.read_only or not self._usable(create=True):
            return False
        payload = encode_entry(key, oracle, x0, scales, guess_key)
        size = len(MAGIC) + TAG_LENGTH + 1 + len(payload)
        if size > self.max_bytes:
            _warn(f"an entry of {size / 1e6:.1f} MB exceeds the bound of {self.max_bytes / 1e6:.1f} MB "
                  f"({ENV_MAX_MB}); not stored")
            return False
        tmp = self.directory / f".{key}.{secrets.token_hex(8)}.tmp"
        try:
            secret = self._secret(create=True)
            _write_new(tmp, [MAGIC, _tag(secret, key, payload), b"\n", payload])
            os.replace(tmp, path)
        except OSError as exc:
            _unlink_quietly(tmp)
            _warn(f"cannot write to {self.directory}: {exc.strerror or exc}; solving without storing")
            return False
        self._evict(keep=path)
        return True

    # --------------------------------------------------------- eviction
    def _listing(self) -> tuple[list[tuple[float, int, Path]], list[Path], list[Path]]:
        """(entries as (last use, size, path), temporary files, legacy pickle files)."""
        entries, temps, legacy = [], [], []
        try:
            names = os.listdir(self.directory)
        except OSError:
            return entries, temps, legacy
        for name in names:
            path = self.directory / name
            try:
                info = os.lstat(path)
            except OSError:
                continue
            if not stat.S_ISREG(info.st_mode) and not stat.S_ISLNK(info.st_mode):
                continue
            if name.endswith(SUFFIX):
                entries.append((info.st_mtime, info.st_size, path))
            elif name.endswith(".tmp") and name.startswith("."):
                temps.append(path)
                if time.time() - info.st_mtime > STALE_TEMP_S:
                    _unlink_quietly(path)
            elif name.endswith(LEGACY_SUFFIX):
                legacy.append(path)
        return entries, temps, legacy

    def _evict(self, keep: Path) -> None:
        """Remove the least recently used entries until the total is within the bound."""
        entries, _, _ = self._listing()
        total = sum(size for _, size, _ in entries)
        for _, size, path in sorted(entries, key=lambda e: e[0]):
            if total <= self.max_bytes:
                break
            if path == keep:
                continue
            _unlink_quietly(path)
            total -= size

    # ---------------------------------------------------- info and clear
    def info(self) -> CacheInfo:
        problem = None
        if self.directory.exists():
            problem = _directory_problem(self.directory)
        entries, _, legacy = self._listing() if problem is None else ([], [], [])
        uses = [t for t, _, _ in entries]
        return CacheInfo(self.directory, problem, len(entries), sum(s for _, s, _ in entries), self.max_bytes,
                         len(legacy), min(uses) if uses else None, max(uses) if uses else None)

    def clear(self) -> tuple[int, int]:
        """Remove every entry, temporary and old-format file: (files removed, bytes freed).

        Raises ``PermissionError`` for a directory that is not the user's own (never touched).
        """
        if not self.directory.exists():
            return 0, 0
        problem = _directory_problem(self.directory)
        if problem is not None and "writable by group" not in problem:
            raise PermissionError(problem)
        entries, temps, legacy = self._listing()
        removed, freed = 0, 0
        for path in [p for _, _, p in entries] + temps + legacy:
            try:
                size = os.lstat(path).st_size
                os.unlink(path)
            except OSError:
                continue
            removed += 1
            freed += size
        return removed, freed


def _unlink_quietly(path: Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def oracle_key(task, phase_name: str, extra_constraints=()) -> str:
    """What determines a phase's oracle: its spec sections, plugin sources, motionspec and library versions.

    Cost weights and the objective's normalization are left out: they are
    inputs of the oracle's functions (``Oracle.set_weights``), so the anchors,
    the weighted solve and every weight of a sweep share one entry.
    """
    return key_of(*key_sections(task, phase_name, extra_constraints))


def key_sections(task, phase_name: str, extra_constraints=()) -> tuple[dict, list]:
    """The spec sections an oracle's key hashes (the phase without its cost weights), and the plugin classes
    whose sources it hashes; ``nlp.subject.structure_key`` takes the subject out of the same sections."""
    phase = task.phases[phase_name]
    dumped = phase.model_dump(mode="json", exclude={"description", "reference", "objective"})
    for cost in dumped.get("costs", []):
        cost.pop("weight", None)
    sections = {
        "skeleton": task.skeleton.model_dump(mode="json"),
        "load": task.load.model_dump(mode="json") if task.load else None,
        "phase": dumped,
        "extra": [(t.key, t.name, t.plugin.params.model_dump(mode="json")) for t in extra_constraints],
    }
    classes = [e.plugin_class for e in (*phase.costs, *phase.constraints) if e.enabled]
    classes += [type(t.plugin) for t in extra_constraints]
    return sections, classes


def key_of(sections: dict, classes: list, *tags: str) -> str:
    """SHA-256 of the cache format, ``tags``, ``sections``, the plugins' and motionspec's sources and the
    library versions."""
    plugins = sorted({_plugin_source_hash(c) for c in classes if c is not None})
    material = json.dumps([FORMAT, *tags, sections, plugins, _motionspec_source_hash(), _versions()], sort_keys=True)
    return hashlib.sha256(material.encode()).hexdigest()


def default_directory() -> Path:
    base = os.environ.get(ENV_DIR, "").strip()
    if base:
        return Path(base).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    return Path(xdg) / "motionspec" if xdg else Path.home() / ".cache" / "motionspec"


def default_cache(read_only: bool = False) -> OracleCache:
    return OracleCache(default_directory(), read_only=read_only)
