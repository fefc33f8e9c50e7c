"""Configuration errors: every problem of a config in one message, one line each, naming field, value and rule.

A line reads ``field.path = value: rule``, e.g. ``projectile.d_mm = -6.0: Input should be greater than 0``.
Field-level problems come from pydantic's constraints; cross-field problems (a blocker that does not fit in the
standoff, a resolution too coarse for the projectile) are raised by the models through :func:`rule_error`, which
carries the path of the offending field so that it can be named like the others.
"""

from __future__ import annotations

import typing
from collections.abc import Sequence

from pydantic import BaseModel, ValidationError
from pydantic_core import PydanticCustomError

#: error type of the cross-field rules raised by :func:`rule_error`
RULE_ERROR = "config_rule"

#: the longest value a problem line shows whole
MAX_SHOWN = 80

Problem = tuple[str, object, str]
"""(dotted path relative to the model that raises, offending value, rule)"""


class ConfigError(ValueError):
    """A configuration that cannot be run. ``problems`` holds one ``field.path = value: rule`` line per problem."""

    def __init__(self, problems: Sequence[str], source: str | None = None):
        self.problems = list(problems)
        self.source = source
        where = f" in {source}" if source else ""
        noun = "problem" if len(self.problems) == 1 else "problems"
        header = f"{len(self.problems)} configuration {noun}{where}:"
        super().__init__("\n".join([header, *("  " + line for line in self.problems)]))


def rule_error(problems: Sequence[Problem]) -> PydanticCustomError:
    """The error a model validator raises for broken cross-field rules (all of them at once)."""
    summary = "; ".join(f"{path} = {value!r}: {rule}" for path, value, rule in problems)
    return PydanticCustomError(RULE_ERROR, "{summary}", {"summary": summary, "problems": list(problems)})


def config_error_from(exc: ValidationError, model: type[BaseModel], source: str | None = None) -> ConfigError:
    """Translate a pydantic ``ValidationError`` raised while validating ``model`` into a :class:`ConfigError`."""
    lines: list[str] = []
    for err in exc.errors():
        loc = tuple(str(part) for part in err["loc"])
        if err["type"] == RULE_ERROR:
            for path, value, rule in err["ctx"]["problems"]:
                field = f"{_dotted(loc)}.{path}" if loc else path
                lines.append(f"{field} = {_shown(value)}: {rule}")
        elif err["type"] == "missing":
            lines.append(f"{_dotted(loc)} = (missing): required key is missing")
        elif err["type"] == "extra_forbidden":
            allowed = ", ".join(_model_at(model, loc[:-1]).model_fields)
            lines.append(f"{_dotted(loc)} = {_shown(err['input'])}: unknown key; allowed keys: {allowed}")
        else:
            lines.append(f"{_dotted(loc)} = {_shown(err['input'])}: {err['msg']}")
    return ConfigError(lines, source)


def _shown(value: object) -> str:
    """``repr(value)`` for a problem line, cut in the middle past :data:`MAX_SHOWN` characters so that the line
    stays readable; an integer too long for ``repr`` (Python's digit limit) shown by its size."""
    try:
        text = repr(value)
    except ValueError:
        return f"<an integer of {value.bit_length()} bits>"
    return text if len(text) <= MAX_SHOWN else f"{text[:MAX_SHOWN - 20]}...{text[-12:]} ({len(text)} characters)"


def _dotted(loc: tuple[str, ...]) -> str:
    """``loc`` as a TOML dotted key, a key that is not bare quoted (``spc."a b"``), so that a problem stays
    one line naming its key even for an empty key or one with spaces, dots or line breaks."""
    from hvisph.config.toml_text import toml_key  # lazy: toml_text imports this module

    return ".".join(toml_key(key) for key in loc) if loc else "(top level)"


def _model_at(model: type[BaseModel], loc: tuple[str, ...]) -> type[BaseModel]:
    """The model class found by following field names ``loc`` from ``model`` (Optional[...] unwrapped)."""
    for name in loc:
        annotation = model.model_fields[name].annotation
        candidates = (annotation, *typing.get_args(annotation))
        model = next(c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel))
    return model
