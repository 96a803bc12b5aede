"""Scene parameters: typed "section.key" values with defaults, overrides and TOML output.

Every parameter a run uses has a default in its scene; ``--set section.key=value`` overrides it.
Values keep the type of their default (bool, int, float or str); a value that does not parse
raises ValueError naming the key and the value.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, Mapping, Optional

log = logging.getLogger(__name__)

def parse_value(key: str, text: str, default: Any) -> Any:
    """Parse ``text`` as the type of ``default``; ValueError naming key and value if it does not fit."""
    kind = type(default)
    try:
        if kind is bool:
            low = text.strip().lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ValueError
        if kind is int:
            return int(text)
        if kind is float:
            value = float(text)
            if math.isnan(value):
                raise ValueError
            return value
    except ValueError:
        expected = {bool: "true or false", int: "an integer", float: "a number"}[kind]
        raise ValueError(f"invalid value for {key}: {text!r} (expected {expected})") from None
    return text


@dataclass(frozen=True)
class Param:
    """One parameter's declaration: its default, what it means (shown by ``--help``) and, for
    numbers, its allowed range (``above`` / ``at_least`` a lower bound, ``at_most`` an upper one),
    for names the ``choices``, which :meth:`Parameters.check` enforces; ``option``, where given,
    is the command-line option that sets it ("--reference FILE"; a flag for a bool)."""

    default: Any
    help: str
    above: Optional[float] = None
    at_least: Optional[float] = None
    at_most: Optional[float] = None
    any_sign: bool = False  # a number without bounds on purpose (a velocity, a colour limit); finite still
    restart_may_change: bool = False  # what a --restart may set anew (when and what the run writes)
    choices: tuple = ()
    option: str = ""

    @property
    def numeric(self) -> bool:
        return isinstance(self.default, (int, float)) and not isinstance(self.default, bool)

    @property
    def has_range(self) -> bool:
        """Whether the declaration says which numbers it takes (every numeric parameter must)."""
        return self.any_sign or any(b is not None for b in (self.above, self.at_least, self.at_most))

    def violation(self, key: str, value: Any) -> str:
        """The one-line error for a value out of range ("" when it is in range); every number
        must be finite."""
        if self.numeric and not math.isfinite(value):
            return f"{key} must be a finite number, got {value}"
        if self.choices and value not in self.choices:
            return f"unknown {key} {value!r} (choose from {', '.join(map(str, self.choices))})"
        if self.above is not None and not value > self.above:
            return f"{key} must be > {self.above:g}, got {value}"
        if self.at_least is not None and not value >= self.at_least:
            return f"{key} must be >= {self.at_least:g}, got {value}"
        if self.at_most is not None and not value <= self.at_most:
            return f"{key} must be <= {self.at_most:g}, got {value}"
        return ""

    def range_text(self) -> str:
        parts = [f"> {self.above:g}" if self.above is not None else "",
                 f">= {self.at_least:g}" if self.at_least is not None else "",
                 f"<= {self.at_most:g}" if self.at_most is not None else ""]
        return ", ".join(p for p in parts if p)


def plain(value: Any) -> str:
    """A value as a user writes it after ``--set key=``: true/false, 0.3, energy."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = f"{value:.6g}"
        return text if any(c in text for c in ".einf") else text + ".0"
    return str(value)


def set_arguments(values: Mapping[str, Any]) -> list:
    """``--set key=value`` options that give a run exactly ``values`` (floats at full precision,
    booleans as true / false): for a command line written for another run to repeat."""
    def exact(value):
        if isinstance(value, bool):
            return "true" if value else "false"
        return value if isinstance(value, str) else repr(value)

    return [arg for key, value in values.items() for arg in ("--set", f"{key}={exact(value)}")]


class Parameters(Mapping):
    """An immutable-by-convention mapping "section.key" -> value, created from scene defaults."""

    def __init__(self, defaults: Mapping[str, Any], sources: Mapping[str, str] = None,
                 renamed: Mapping[str, str] = None):
        """``defaults``: key -> value, or key -> :class:`Param` (a value with its meaning);
        ``renamed``: old key -> its key now, still accepted (with a warning) by :meth:`set`."""
        self.renamed = dict(renamed or {})
        self._declared = {k: v for k, v in defaults.items() if isinstance(v, Param)}
        self._help = {k: v.help for k, v in self._declared.items()}
        defaults = {k: (v.default if isinstance(v, Param) else v) for k, v in defaults.items()}
        self._defaults = dict(defaults)
        self._values = dict(defaults)
        self._sources = {key: "default" for key in self._values}
        self._sources.update(sources or {})

    def __getitem__(self, key):
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)

    def set(self, key: str, value: Any, source: str = "set") -> None:
        """Override one parameter with an already typed value (or a string to parse); ``source``
        says where the value came from ("--set", "config FILE", "snapshot FILE", ...)."""
        key = self.current_key(key, source)
        if key not in self._defaults:
            raise ValueError(f"unknown parameter {key!r} (see --help for the list)")
        default = self._defaults[key]
        if isinstance(value, str) and not isinstance(default, str):
            value = parse_value(key, value, default)
        elif isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        elif type(value) is not type(default):
            raise ValueError(f"invalid value for {key}: {value!r} (expected {type(default).__name__})")
        self._values[key] = value
        self._sources[key] = source

    def current_key(self, key: str, source: str) -> str:
        """``key``, or the key it was renamed to (logging one line: the old name goes next release)."""
        if key not in self.renamed:
            return key
        log.warning("%s (%s) is deprecated: it is now %s", key, source, self.renamed[key])
        return self.renamed[key]

    def describe(self, key: str) -> str:
        """The one-line meaning of ``key`` and its allowed range ("" where none is declared)."""
        text = self._help.get(key, "")
        declared = self._declared.get(key)
        if declared is not None and declared.range_text() and text:
            text += f" [{declared.range_text()}]"
        return text

    def check(self) -> None:
        """ValueError naming the first value outside its declared range, by the command-line option
        that gave it where one did (``--n must be >= 1``), else by its key."""
        for key, declared in self._declared.items():
            source = self._sources[key]
            named = source if source.startswith("--") and source != "--set" else key
            message = declared.violation(named, self._values[key])
            if message:
                raise ValueError(message)

    def declaration(self, key: str) -> Optional[Param]:
        """The :class:`Param` of ``key`` (None for a key declared as a plain value)."""
        return self._declared.get(key)

    def is_default(self, key: str) -> bool:
        """Whether ``key`` holds its default (the scene's, where the scene declares one)."""
        return self._values[key] == self._defaults[key]

    def source(self, key: str) -> str:
        """Where the value of ``key`` came from: "default", "scene", or what :meth:`set` was told."""
        return self._sources[key]

    def read_toml(self, path) -> None:
        """Take every value of a config file written by a run (``config.toml``; its [sources]
        table, which records provenance, is skipped).  ValueError names an unreadable file or key."""
        import tomllib

        try:
            with open(path, "rb") as fh:
                tables = tomllib.load(fh)
        except OSError as exc:
            raise ValueError(f"cannot read config file {str(path)!r}: {exc.strerror}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"config file {str(path)!r} is not valid TOML: {exc}") from None
        for section, table in tables.items():
            if section == "sources":
                continue
            if not isinstance(table, dict):
                raise ValueError(f"config file {str(path)!r}: {section!r} is not a [section] table")
            for name, value in table.items():
                self.set(f"{section}.{name}", value, source=f"config {path}")

    def to_toml(self) -> str:
        """Every value as TOML tables, one per section, and a [sources] table saying where each
        came from (written with tomli-w; :meth:`read_toml` reads it back)."""
        import tomli_w

        tables: dict = {}
        for key in sorted(self._values):
            section, _, name = key.partition(".")
            tables.setdefault(section, {})[name] = self._values[key]
        tables["sources"] = {key: self._sources[key] for key in sorted(self._values)}
        return tomli_w.dumps(tables)

    def assign(self, text: str) -> None:
        """Apply one ``key=value`` override."""
        if "=" not in text:
            raise ValueError(f"--set expects key=value, got {text!r}")
        key, value = text.split("=", 1)
        self.set(key.strip(), value.strip(), source="--set")

    def section(self, name: str) -> dict:
        prefix = name + "."
        return {k[len(prefix):]: v for k, v in self._values.items() if k.startswith(prefix)}

    def flat_colon(self) -> dict:
        """As "Section:key" -> value, the form SWIFT snapshots store parameters in."""
        return {k.replace(".", ":", 1): v for k, v in self._values.items()}
