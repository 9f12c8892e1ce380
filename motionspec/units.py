"""Physical quantities in specs: numbers with optional units, converted to SI.

A spec may write ``10 deg``, ``0.17 rad``, ``175 cm``, ``1.2 s``, ``10.16 kg``;
inside motionspec everything is SI (rad, m, kg, s, N, N m).  A bare number is
taken as already SI.  Parsing uses pint; its registry is built on first use so
that importing motionspec stays fast.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Annotated, Any

from pydantic import BeforeValidator, WithJsonSchema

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
}


@lru_cache(maxsize=1)
def registry():
    import pint

    return pint.UnitRegistry()


def to_si(value: Any, si_unit: str) -> float:
    """Convert a number or a '<number> <unit>' string to a float in ``si_unit``."""
    if isinstance(value, bool):
        raise ValueError(f"expected {_NAMES[si_unit]} (for example {_EXAMPLES[si_unit]!r}), got a boolean")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"expected {_NAMES[si_unit]} as a number or a string such as {_EXAMPLES[si_unit]!r}")
    import pint

    text = value.strip()
    try:
        quantity = registry().Quantity(text)
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, ValueError, AttributeError) as exc:
        raise ValueError(
            f"cannot read {text!r} as {_NAMES[si_unit]}: {exc}; write a number and a unit such as {_EXAMPLES[si_unit]!r}"
        ) from None
    except Exception:  # pint's tokenizer raises assorted errors on garbage
        raise ValueError(
            f"cannot read {text!r} as {_NAMES[si_unit]}; write a number and a unit such as {_EXAMPLES[si_unit]!r}"
        ) from None
    if not hasattr(quantity, "units"):  # a plain number written as a string
        return float(quantity)
    if quantity.unitless:
        return float(quantity.magnitude)
    try:
        return float(quantity.to(si_unit).magnitude)
    except pint.errors.DimensionalityError:
        raise ValueError(
            f"{text!r} is not {_NAMES[si_unit]} (its unit is {quantity.units:~}); "
            f"write it in compatible units, for example {_EXAMPLES[si_unit]!r}"
        ) from None


def _quantity(si_unit: str, symbol: str):
    schema = {
        "anyOf": [
            {"type": "number"},
            {"type": "string", "pattern": r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*[^\s\d].*$"},
        ],
        "description": f"{_NAMES[si_unit].capitalize()}: a number in {symbol} (SI) or a string with units, e.g. {_EXAMPLES[si_unit]!r}",
    }
    return Annotated[float, BeforeValidator(lambda v: to_si(v, si_unit)), WithJsonSchema(schema)]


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


def _resolve_spec_path(value: Any, info) -> Any:
    """A relative path in a spec is relative to the spec file's folder (``context['spec_dir']``)."""
    from pathlib import Path

    path = Path(value)
    base = (info.context or {}).get("spec_dir") if info is not None else None
    if not path.is_absolute() and base is not None:
        path = Path(base) / path
    return path


from pydantic import AfterValidator  # noqa: E402

SpecPath = Annotated[
    Any,
    AfterValidator(_resolve_spec_path),
    WithJsonSchema({"type": "string", "description": "A file path; relative paths are relative to the spec file."}),
]
