"""Physical quantities in specs: numbers with optional units, converted to SI.

A spec may write ``10 deg``, ``0.17 rad``, ``175 cm``, ``1.2 s``, ``10.16 kg``;
inside motionspec everything is SI (rad, m, kg, s, N, N m).  A bare number is
taken as already SI.  Parsing uses pint; its registry is built on first use so
that importing motionspec stays fast.  While a spec is loaded, a quantity may
also be an expression of the subject's landmarks and the spec's named
quantities (``0.274 stature``, ``toe_x + 8 cm``; ``motionspec.spec.quantities``):
the validation context carries them.
"""

from __future__ import annotations

import math
import os
import re
from functools import lru_cache
from pathlib import Path
from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import AfterValidator, BeforeValidator, WithJsonSchema

_EXAMPLES = {
    "radian": "10 deg",
    "meter": "175 cm",
    "kilogram": "10.16 kg",
    "second": "1.2 s",
    "newton": "200 N",
    "newton * meter": "150 N*m",
    "radian / second": "90 deg/s",
    "meter / second": "1.3 m/s",
    "meter / second ** 2": "1 m/s^2",
    "radian / second ** 2": "1 rad/s^2",
    "1 / second": "4/min",
}
_NAMES = {
    "radian": "an angle",
    "meter": "a length",
    "kilogram": "a mass",
    "second": "a time",
    "newton": "a force",
    "newton * meter": "a torque",
    "radian / second": "an angular velocity",
    "meter / second": "a velocity",
    "meter / second ** 2": "an acceleration",
    "radian / second ** 2": "an angular acceleration",
    "1 / second": "a frequency",
}
# Largest magnitude (SI) a spec may give each quantity: far beyond any human motion, small enough that
# squares and products of them stay finite (a 1e308 s duration used to overflow to inf inside the solver).
MAX_MAGNITUDE = {
    "radian": 1e3,
    "meter": 1e3,
    "kilogram": 1e4,
    "second": 1e4,
    "newton": 1e6,
    "newton * meter": 1e6,
    "radian / second": 1e4,
    "meter / second": 1e3,
    "meter / second ** 2": 1e5,
    "radian / second ** 2": 1e6,
    "1 / second": 1e3,
}


@lru_cache(maxsize=1)
def registry():
    import pint

    return pint.UnitRegistry()


def to_si(value: Any, si_unit: str, references: Mapping[str, Any] | None = None) -> float:
    """Convert a number, a '<number> <unit>' string or an expression of ``references`` to a finite float in ``si_unit``.

    NaN, infinities and magnitudes above ``MAX_MAGNITUDE[si_unit]`` are refused
    here, the one place every physical quantity of a spec passes through.
    ``references`` (name -> pint quantity: landmarks, load size, the spec's
    ``quantities:``) are the names an expression such as ``toe_x + 8 cm`` may use.
    """
    if uses_references(value, references):
        return _bounded(_in_unit(evaluate(value, references), value, si_unit), value, si_unit)
    return _bounded(_convert(value, si_unit, references), value, si_unit)


def _in_unit(quantity, text: str, si_unit: str) -> float:
    """A pint quantity (or plain number) in ``si_unit``; dimensionless values are taken as SI already."""
    import pint

    if not hasattr(quantity, "units"):  # a plain number written as a string
        return float(quantity)
    if quantity.unitless:
        return float(quantity.magnitude)
    try:
        return float(quantity.to(si_unit).magnitude)
    except pint.errors.DimensionalityError:
        raise ValueError(
            f"{text!r} is not {_NAMES[si_unit]} (it evaluates to {quantity:~.4g}); "
            f"write it in units of {_NAMES[si_unit]}, for example {_EXAMPLES[si_unit]!r}"
        ) from None


def references_of(info) -> Mapping[str, Any] | None:
    """The reference names of the spec being validated (``info.context``), if any."""
    context = getattr(info, "context", None) or {}
    return context.get(CONTEXT_KEY)


def _bounded(si: float, given: Any, si_unit: str) -> float:
    """``si`` if it is a finite number of plausible size, else a ValueError naming the limit."""
    if not math.isfinite(si):
        raise ValueError(f"{_NAMES[si_unit]} must be a finite number, got {given!r}; "
                         f"write a number such as {_EXAMPLES[si_unit]!r}")
    limit = MAX_MAGNITUDE[si_unit]
    if abs(si) > limit:
        raise ValueError(f"{given!r} is out of range for {_NAMES[si_unit]}: its magnitude must be at most "
                         f"{limit:g} {_SYMBOLS[si_unit]}")
    return si


def _convert(value: Any, si_unit: str, references: Mapping[str, Any] | None = None) -> float:
    """``value`` in ``si_unit`` (unchecked magnitude); ``references`` only improve the message for an unknown name."""
    if isinstance(value, bool):
        raise ValueError(f"expected {_NAMES[si_unit]} (for example {_EXAMPLES[si_unit]!r}), got a boolean")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"expected {_NAMES[si_unit]} as a number or a string such as {_EXAMPLES[si_unit]!r}")
    import pint

    text = value.strip()
    hit = _PARSED.get((text, si_unit))
    if hit is not None:
        return hit
    try:
        quantity = registry().Quantity(text)
    except pint.errors.UndefinedUnitError as exc:
        raise ValueError(_unknown_name(text, si_unit, exc, references)) from None
    except (pint.errors.DefinitionSyntaxError, ValueError, AttributeError) as exc:
        raise ValueError(
            f"cannot read {text!r} as {_NAMES[si_unit]}: {exc}; write a number and a unit such as {_EXAMPLES[si_unit]!r}"
        ) from None
    except Exception:  # pint's tokenizer raises assorted errors on garbage
        raise ValueError(
            f"cannot read {text!r} as {_NAMES[si_unit]}; write a number and a unit such as {_EXAMPLES[si_unit]!r}"
        ) from None
    si = _in_unit(quantity, text, si_unit)
    if len(_PARSED) < PARSED_MAX:
        _PARSED[(text, si_unit)] = si
    return si


# Strings already converted in this process, (text, SI unit) -> value: a sweep's worker reads the same
# spec for every case and pint takes ~1 ms per quantity (issue 15).  Only successes are kept; a
# failure is parsed again to say why.  Text without reference names converts the same in any spec.
_PARSED: dict[tuple[str, str], float] = {}
PARSED_MAX = 20_000


def _unknown_name(text: str, si_unit: str, exc, references) -> str:
    """The message for a name that is no unit: the closest landmarks and quantities when a spec is being read."""
    plain = (f"cannot read {text!r} as {_NAMES[si_unit]}: {exc}; write a number and a unit such as "
             f"{_EXAMPLES[si_unit]!r}")
    if references is None:
        return plain
    note = unavailable_note(references)
    unknown = next((n for n in sorted(names_in(text)) if n not in registry()), None)
    if note or unknown is None:
        return plain + note
    return (f"unknown name {unknown!r} in {text!r}: not a unit, landmark or quantity of this spec; "
            f"{_suggest(unknown, references)}")


_SYMBOLS = {
    "radian": "rad", "meter": "m", "kilogram": "kg", "second": "s", "newton": "N", "newton * meter": "N m",
    "radian / second": "rad/s", "meter / second": "m/s", "meter / second ** 2": "m/s^2",
    "radian / second ** 2": "rad/s^2", "1 / second": "1/s",
}


def _quantity(si_unit: str, symbol: str):
    schema = {
        "anyOf": [{"type": "number"}, {"type": "string", "minLength": 1}],
        "description": f"{_NAMES[si_unit].capitalize()}: a number in {symbol} (SI), a string with units, e.g. "
                       f"{_EXAMPLES[si_unit]!r}, or an expression of landmarks and named quantities "
                       "(e.g. '0.27 stature', 'toe_x + 8 cm')",
    }
    return Annotated[float, BeforeValidator(lambda v, info: to_si(v, si_unit, references_of(info))),
                     WithJsonSchema(schema)]


def _resolved_dof_value(value: Any, info) -> Any:
    """A DOF value (angle or length, read later per joint): an expression over references becomes SI text."""
    references = references_of(info)
    if not uses_references(value, references):
        return value
    quantity = evaluate(value, references).to_base_units()
    return f"{float(quantity.magnitude)!r} {quantity.units}"


DofValue = Annotated[
    str | float,
    BeforeValidator(_resolved_dof_value),
    WithJsonSchema({"anyOf": [{"type": "number"}, {"type": "string", "minLength": 1}],
                    "description": "A joint value: an angle ('35 deg') for a revolute DOF, a length ('0.93 m') "
                                   "for a prismatic one, or an expression of landmarks ('hip_height')."}),
]


Angle = _quantity("radian", "rad")
Length = _quantity("meter", "m")
Mass = _quantity("kilogram", "kg")
Time = _quantity("second", "s")
Force = _quantity("newton", "N")
Torque = _quantity("newton * meter", "N m")
AngularVelocity = _quantity("radian / second", "rad/s")
Velocity = _quantity("meter / second", "m/s")
Acceleration = _quantity("meter / second ** 2", "m/s^2")
AngularAcceleration = _quantity("radian / second ** 2", "rad/s^2")
Frequency = _quantity("1 / second", "1/s")  # events per time: '4/min' is 1/15 s^-1


# ------------------------------------------------------------------ expressions of named quantities
CONTEXT_KEY = "references"  # the validation-context key of a spec's reference names
NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class References(dict):
    """Reference name -> pint quantity.

    ``user`` lists the spec's own ``quantities:`` names in order, ``failed``
    those that could not be evaluated (their own diagnostic says why; a use
    of them elsewhere says so instead of "not defined"); ``available`` is
    False when the skeleton or load section is itself invalid, so no
    landmark is known.
    """

    user: tuple[str, ...] = ()
    failed: frozenset[str] = frozenset()
    available: bool = True

    def resolved_user(self) -> dict[str, dict[str, Any]]:
        """The spec's quantities as {name: {value, unit}} in SI base units (for summary.json)."""
        out = {}
        for name in self.user:
            q = self[name].to_base_units()
            out[name] = {"value": float(q.magnitude), "unit": f"{q.units:~}" or "1"}
        return out


def names_in(text: str) -> set[str]:
    """The identifiers an expression uses."""
    return set(NAME.findall(text))


def evaluate(value: Any, refs: Mapping[str, Any]):
    """The pint quantity of an expression over ``refs`` (a number is dimensionless); ValueError with a hint."""
    import pint

    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise ValueError(f"expected an expression such as '0.27 stature', got {type(value).__name__}; "
                         "write a number with a unit or an expression of landmarks")
    if not isinstance(value, str):
        return registry().Quantity(float(value))
    broken = sorted(names_in(value) & set(getattr(refs, "failed", ())))
    if broken:
        raise ValueError(f"{value!r} uses the quantity {broken[0]!r}, which has an error of its own; "
                         f"fix 'quantities.{broken[0]}' (reported separately)")
    used = {name: refs[name] for name in names_in(value) if name in refs}
    try:
        result = registry().parse_expression(value, **used)
    except pint.errors.UndefinedUnitError as exc:
        unknown = str(exc.unit_names[0] if isinstance(exc.unit_names, (list, tuple)) else exc.unit_names)
        raise ValueError(f"unknown name {unknown!r} in {value!r}; {_suggest(unknown, refs)}") from None
    except Exception as exc:  # pint's tokenizer raises assorted errors on garbage
        raise ValueError(f"cannot read {value!r}: {exc}; write e.g. '0.27 stature' or 'toe_x + 8 cm'") from None
    return result if hasattr(result, "units") else registry().Quantity(float(result))


def _suggest(name: str, refs: Mapping[str, Any]) -> str:
    import difflib

    close = difflib.get_close_matches(name, list(refs), n=3, cutoff=0.6)
    hint = f"did you mean {' or '.join(repr(c) for c in close)}?" if close else "no landmark or quantity is close"
    return hint + " ('motionspec skeleton landmarks SPEC' lists them with their values)"


def uses_references(value: Any, refs: Mapping[str, Any] | None) -> bool:
    """True when ``value`` is a string that names a landmark, a load dimension or a spec quantity."""
    if not isinstance(value, str) or refs is None:
        return False
    names = names_in(value)
    return not names.isdisjoint(refs) or not names.isdisjoint(getattr(refs, "failed", ()))


UNAVAILABLE_NOTE = ("; if it names a landmark or the load's size: those are unknown until the skeleton and load "
                    "sections are valid (fix their errors first)")


def unavailable_note(refs: Any) -> str:
    """A note for a quantity that could not be read while no landmark is known (invalid skeleton or load)."""
    if refs is not None and not getattr(refs, "available", True):
        return UNAVAILABLE_NOTE
    return ""


# ------------------------------------------------------------------ files a spec names
MAX_FILE_BYTES_ENV = "MOTIONSPEC_MAX_DATA_FILE_MB"
DEFAULT_MAX_FILE_MB = 50.0


class PathNotAllowed(ValueError):
    """A spec names a file outside the folders it may read (its own folder and ``--allow-path`` ones)."""


def resolve_spec_path(value: Any, spec_dir: str | None, allow_paths: "tuple[str, ...] | list[str]" = ()) -> Path:
    """The real path of a file a spec names, if the spec may read it; else ``PathNotAllowed``.

    A relative path is relative to ``spec_dir`` (the current directory for a
    spec given as text).  Symbolic links and '..' are resolved first, so the
    result must lie inside ``spec_dir`` or inside one of ``allow_paths``
    (folders the user allowed on the command line, ``--allow-path``).
    """
    if not isinstance(value, (str, os.PathLike)) or not str(value).strip():
        raise ValueError("expected a file path (a non-empty string)")
    text = str(value)
    if "\x00" in text or len(text) > 4096:
        raise ValueError("not a usable file path (a NUL character, or longer than 4096 characters)")
    base = Path(os.path.realpath(spec_dir if spec_dir is not None else os.getcwd()))
    given = Path(text)
    real = Path(os.path.realpath(given if given.is_absolute() else base / given))
    roots = [base, *(Path(os.path.realpath(a)) for a in allow_paths)]
    if not any(real == root or real.is_relative_to(root) for root in roots):
        allowed = "" if len(roots) == 1 else f" or the allowed folder(s) {', '.join(str(r) for r in roots[1:])}"
        plain = os.path.normpath(given if given.is_absolute() else base / given)
        via = "" if str(real) == plain else f" (through a symbolic link it is {real})"
        raise PathNotAllowed(
            f"{text!r}{via} is outside the spec's folder {base}{allowed}; a spec reads files only inside its own "
            "folder: move the file there, or allow its folder with --allow-path DIR "
            "(Python: load_spec(..., allow_paths=[DIR]))"
        )
    return real


def _resolve_spec_path(value: Any, info) -> Any:
    """Validator of ``SpecPath``: confine the path when a spec is being loaded (``context['spec_dir']``).

    Parameters built in Python code (no validation context) keep their path as given.
    """
    context = (info.context or {}) if info is not None else {}
    if "spec_dir" not in context:
        return Path(value)
    return resolve_spec_path(value, context["spec_dir"], tuple(context.get("allow_paths") or ()))


def max_file_bytes() -> int:
    """Largest data file a spec may name, in bytes (``MOTIONSPEC_MAX_DATA_FILE_MB``, default 50 MB)."""
    text = os.environ.get(MAX_FILE_BYTES_ENV, "")
    try:
        megabytes = float(text) if text.strip() else DEFAULT_MAX_FILE_MB
    except ValueError:
        megabytes = DEFAULT_MAX_FILE_MB
    return int(max(megabytes, 0.0) * 1e6) if math.isfinite(megabytes) else int(DEFAULT_MAX_FILE_MB * 1e6)


def read_data_file(path: str | os.PathLike, max_bytes: int | None = None) -> str:
    """The UTF-8 text of a data file a spec names (corridors, measured motions), read safely.

    Only a regular file is opened (no FIFO, device, ``/dev/stdin``: reading
    one could block or never end), without blocking, and only up to
    ``max_bytes`` (default ``max_file_bytes()``).  Every failure is an
    ``OSError`` or ``ValueError`` whose message names the file but never
    quotes its contents.
    """
    import stat

    limit = max_file_bytes() if max_bytes is None else max_bytes
    name = os.fspath(path)
    info = os.stat(name)  # FileNotFoundError, PermissionError: an OSError naming the file
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"{name} is not a regular file ({_file_kind(info.st_mode)}); name a data file")
    if info.st_size > limit:
        raise ValueError(f"{name} is {info.st_size / 1e6:.1f} MB, above the {limit / 1e6:g} MB limit for data "
                         f"files; raise it with the environment variable {MAX_FILE_BYTES_ENV}")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(name, flags)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):  # replaced between the stat and the open
            raise ValueError(f"{name} is not a regular file; name a data file")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    finally:
        os.close(fd)
    if size > limit:
        raise ValueError(f"{name} grew above the {limit / 1e6:g} MB limit for data files while being read")
    try:
        return b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{name} is not UTF-8 text (invalid byte at offset {exc.start})") from None


def _file_kind(mode: int) -> str:
    import stat

    for test, kind in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a pipe"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a plain file"


def excerpt(line: str, limit: int = 40) -> str:
    """A short, escaped piece of a data file's line for an error message (never the whole file)."""
    shown = line[:limit]
    return repr(shown) + ("..." if len(line) > limit else "")


SpecPath = Annotated[
    Any,
    AfterValidator(_resolve_spec_path),
    WithJsonSchema({"type": "string", "description": "A file path, relative to the spec file's folder; files "
                    "outside it need --allow-path."}),
]
