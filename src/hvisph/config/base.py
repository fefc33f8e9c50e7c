"""The base of every config model: strict validation, TOML/dict loading, overrides, TOML dump and hash.

Conventions shared by all models:

* ``extra='forbid'``: an unknown key is refused (the error lists the allowed keys);
* strict types: ``"6"`` is not a number and ``1`` is not a bool; an int is accepted where a float is expected
  (TOML writes ``6`` for 6.0); NaN and infinities are refused, and so are integers outside 64 bits (TOML's
  range, which ``tomllib`` does not enforce, and the solver's);
* models are frozen: a config is a value; change it with :meth:`ConfigModel.with_overrides`;
* keys carry their unit (``d_mm``, ``velocity_km_s``, ``t_end_us``, ``obliquity_deg``); the SI value is the
  property with the SI suffix (``diameter_m``, ``velocity_m_s``, ``t_end_s``, ``obliquity_rad``), made by
  :func:`si` from the one table of unit factors below;
* a value left out that derives from others (a gap of half a particle spacing, a geometry set by the impact
  angles) is filled by the model's validator with :func:`fill_derived`, which does not mark it as given, so
  :meth:`ConfigModel.with_overrides` derives it again from the new values.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Annotated, Any, ClassVar, Self, TypeVar

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StringConstraints,
    ValidationError,
    field_validator,
)
from pydantic_core import PydanticCustomError

from hvisph.config.errors import config_error_from
from hvisph.config.toml_text import dumps, read_toml

#: the integers a config holds: TOML's 64-bit signed range
INT64_RANGE = (-(2**63), 2**63 - 1)

#: unit suffix of a config key -> factor to SI (longest suffix first, so "_km_s" wins over any "_s")
UNIT_TO_SI: tuple[tuple[str, float], ...] = (
    ("_km_s", 1.0e3),        # km/s -> m/s
    ("_mm", 1.0e-3),         # mm -> m
    ("_us", 1.0e-6),         # microsecond -> s
    ("_deg", math.pi / 180.0),  # degree -> radian
)


def si(field: str) -> property:
    """A read-only property giving config field ``field`` (unit in its name) in SI units."""
    for suffix, factor in UNIT_TO_SI:
        if field.endswith(suffix):
            break
    else:
        raise ValueError(f"field {field!r} has no known unit suffix ({', '.join(s for s, _ in UNIT_TO_SI)})")

    def to_si(self: BaseModel) -> float:
        return getattr(self, field) * factor

    return property(to_si, doc=f"``{field}`` in SI units (times {factor:.10g}).")


def fill_derived(model: BaseModel, **values: Any) -> None:
    """Set fields of a (frozen) model from inside its validator without marking them as given by the user."""
    model.__dict__.update(values)


def _known_material(name: str) -> str:
    from hvisph.materials.library import names  # lazy: the material library is heavier than the config layer

    known = names()
    if name not in known:
        raise PydanticCustomError(
            "unknown_material", "unknown material; known materials: {known}", {"known": ", ".join(sorted(known))}
        )
    return name


MaterialName = Annotated[str, AfterValidator(_known_material)]
"""A material name of :mod:`hvisph.materials.library`, checked at load."""

_FRACTION = re.compile(r"^\s*(\d+)\s*/\s*(\d+)\s*$")


def _ratio_text_to_float(value):
    """``"5/3"`` -> float(Fraction(5, 3)) (the double nearest 5/3), ``"1.5"`` -> 1.5 (text from the command
    line); anything else is left to the float validation."""
    if not isinstance(value, str):
        return value
    if match := _FRACTION.match(value):
        try:
            return float(Fraction(int(match.group(1)), int(match.group(2))))
        except ZeroDivisionError:
            raise ValueError("a fraction p/q needs q > 0") from None
        except ValueError:  # int() reads at most sys.get_int_max_str_digits() digits
            raise ValueError("p and q of a fraction p/q have too many digits") from None
        except OverflowError:
            raise ValueError("the fraction p/q is too large for a number") from None
    try:
        return float(value)
    except ValueError:
        raise ValueError("must be a number or a fraction p/q such as 5/3") from None


LengthOverDiameter = Annotated[float, BeforeValidator(_ratio_text_to_float), Field(gt=0.0)]
"""A length-over-diameter ratio: a number, or a fraction written as text (``"5/3"``, as the paper writes it)."""

PathString = Annotated[
    str, StringConstraints(min_length=1), BeforeValidator(lambda v: os.fspath(v) if isinstance(v, os.PathLike) else v)
]
"""A non-empty filesystem path kept as a string (a ``pathlib.Path`` is accepted and converted)."""


class ConfigModel(BaseModel):
    """Base of every config model (see module docstring)."""

    model_config = ConfigDict(strict=True, extra="forbid", frozen=True, allow_inf_nan=False)

    #: nested fields left out of :meth:`config_hash` because they do not change the results
    #: (a ``model_dump`` ``exclude`` specification)
    NOT_HASHED: ClassVar[Mapping[str, Any]] = {}

    @field_validator("*")
    @classmethod
    def _int64(cls, value: Any) -> Any:
        """Refuse an integer field's value outside :data:`INT64_RANGE` (floats are checked as finite instead)."""
        if type(value) is int and not INT64_RANGE[0] <= value <= INT64_RANGE[1]:
            raise ValueError("must be a 64-bit integer (TOML's range, -2**63 to 2**63 - 1)")
        return value

    # --- loading ---------------------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str | None = None) -> Self:
        """Validate a mapping (as read from TOML); every problem is reported at once as a :class:`ConfigError`."""
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise config_error_from(exc, cls, source) from None

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> Self:
        """Load and validate a TOML file; errors name the file (and the line of a syntax error)."""
        return cls.from_dict(read_toml(path), source=os.fspath(path))

    def with_overrides(self, **options: Any) -> Self:
        """A new config with some values replaced, validated again as a whole.

        Keys are field paths, dotted or with ``__`` between levels (``projectile__d_mm=8`` or
        ``**{"projectile.d_mm": 8}``); a value ``None`` means "not given" (an unset CLI flag) and is skipped.
        Values derived from others (see :func:`fill_derived`) and not given explicitly are derived again.
        """
        data = self.model_dump(exclude_unset=True)
        for key, value in options.items():
            if value is None:
                continue
            *parents, leaf = key.replace("__", ".").split(".")
            table = data
            for name in parents:
                if not isinstance(table.get(name), dict):  # a scalar there: validation refuses the table
                    table[name] = {}
                table = table[name]
            table[leaf] = value
        return type(self).from_dict(data, source="overrides")

    # --- writing -----------------------------------------------------------------------------------------
    def to_toml_dict(self) -> dict[str, Any]:
        """The complete config (derived values included) as nested dicts of TOML scalars; ``None`` left out."""
        return self.model_dump(mode="json", exclude_none=True)

    def to_toml(self) -> str:
        """TOML text of :meth:`to_toml_dict`; loading it gives back an equal config."""
        return dumps(self.to_toml_dict())

    def dump_toml(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_toml` to ``path`` and return the path."""
        path = Path(path)
        path.write_text(self.to_toml(), encoding="utf-8")
        return path

    def config_hash(self) -> str:
        """SHA-256 (hex) of the canonical JSON of the config: model name plus every value that shapes the results.

        Canonical: sorted keys, no whitespace, floats in their shortest round-trip form (``6`` and ``6.0``
        are the same value after validation). Fields in ``NOT_HASHED`` (output folder, thread count) are left out.
        """
        payload = {
            "model": type(self).__name__,
            "config": self.model_dump(mode="json", exclude_none=True, exclude=dict(self.NOT_HASHED)),
        }
        text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()


M = TypeVar("M", bound=ConfigModel)


def load_config(source: str | os.PathLike | Mapping[str, Any] | M, model: type[M]) -> M:
    """Load a ``model`` config from a TOML path, a mapping, or return an existing ``model`` instance as is."""
    if isinstance(source, model):
        return source
    if isinstance(source, Mapping):
        return model.from_dict(source)
    if isinstance(source, (str, os.PathLike)):
        return model.from_toml(source)
    raise TypeError(f"cannot load a {model.__name__} from {type(source).__name__}")
