"""TOML in and out: ``tomllib`` reads; a small writer covers the nested tables of scalars our configs use.

The writer emits one ``[table]`` per nested mapping, scalars before sub-tables, so that
``tomllib.loads(dumps(d)) == d`` for any mapping of str keys to bool, int, finite float, str or such mappings.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hvisph.config.errors import ConfigError

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def read_toml(path: str | os.PathLike) -> dict[str, Any]:
    """Parse a TOML file; a file that is missing or cannot be read, bytes that are not UTF-8 and a syntax error
    become a :class:`ConfigError` naming the file and the line."""
    name = os.fspath(path)
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise ConfigError([f"{name}: no such config file"]) from None
    except OSError as exc:  # a folder, no permission
        raise ConfigError([f"{name}: cannot read the config file: {exc.strerror}"]) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ConfigError([f"{name}: not UTF-8 text, as TOML must be (byte {data[exc.start]:#04x} at line {line})"]) \
            from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # its message ends with "(at line L, column C)"
        raise ConfigError([f"{name}: TOML syntax error: {exc}"]) from None
    except ValueError:  # tomllib lets int()'s error through: more digits than sys.get_int_max_str_digits()
        limit = sys.get_int_max_str_digits()
        long_run = re.compile(rf"[0-9A-Fa-f_]{{{limit + 1},}}")
        line = next((n for n, text_line in enumerate(text.splitlines(), 1) if long_run.search(text_line)), None)
        raise ConfigError([f"{name}: TOML syntax error: an integer of more than {limit} digits (TOML integers "
                           f"are 64-bit){'' if line is None else f' (at line {line})'}"]) from None


def dumps(table: Mapping[str, Any]) -> str:
    """TOML text for a mapping of scalars and nested mappings (see module docstring)."""
    lines: list[str] = []
    _write_table(table, (), lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _write_table(table: Mapping[str, Any], prefix: tuple[str, ...], lines: list[str]) -> None:
    scalars = {k: v for k, v in table.items() if not isinstance(v, Mapping)}
    tables = {k: v for k, v in table.items() if isinstance(v, Mapping)}
    if prefix and (scalars or not tables):
        lines.extend(["", f"[{'.'.join(toml_key(k) for k in prefix)}]"])
    lines.extend(f"{toml_key(k)} = {toml_value(v)}" for k, v in scalars.items())
    for key, sub in tables.items():
        _write_table(sub, prefix + (key,), lines)


def toml_key(key: str) -> str:
    """``key`` as TOML writes it: bare, or quoted (and escaped) like a string value."""
    return key if _BARE_KEY.match(key) else toml_value(key)


def toml_value(value: Any) -> str:
    """TOML text of one scalar: bool, int, finite float or str."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write non-finite float {value!r} to a config")
        return repr(value)  # shortest round-tripping form; always has '.' or 'e', so it reads back as float
    if isinstance(value, str):
        # JSON escapes quotes, backslashes and C0 controls as TOML does; every other character that does not
        # print (DEL, C1 controls, line and paragraph separators) too, so that the text stays on its line
        return "".join(c if c.isprintable() else f"\\U{ord(c):08x}" for c in json.dumps(value, ensure_ascii=False))
    raise TypeError(f"cannot write {type(value).__name__} value {value!r} to a config (scalars and tables only)")
