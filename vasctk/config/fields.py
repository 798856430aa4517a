"""What a config field may hold, declared on the field itself: ``Literal`` types for the
settings that take one of a few words, ``ranged`` for numbers, read by
[`validate`][vasctk.config.validate.validate] when a config is built.

OmegaConf (2.3) refuses ``Literal`` annotations, so [`choices`][vasctk.config.fields.choices]
turns each into ``str`` for it after keeping the words as the field's metadata: the type
checker reads the ``Literal`` in the source, OmegaConf a ``str``, the validator the words."""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, TypeVar


class ConfigError(ValueError):
    """A value outside its allowed range or choices; the message names the key and what it
    may be."""


@dataclass(frozen=True)
class Range:
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False  # True: low itself is not allowed
    high_open: bool = False

    def allows(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        above = v > self.low if self.low_open else v >= self.low
        below = v < self.high if self.high_open else v <= self.high
        return above and below

    def __str__(self) -> str:
        lo = "" if self.low == -math.inf else f"{'>' if self.low_open else '>='} {self.low:g}"
        hi = "" if self.high == math.inf else f"{'<' if self.high_open else '<='} {self.high:g}"
        return " and ".join(s for s in (lo, hi) if s)


POSITIVE = Range(0.0, low_open=True)
AT_LEAST_1 = Range(1.0)
NON_NEGATIVE = Range(0.0)
FRACTION = Range(0.0, 1.0)
OPEN_FRACTION = Range(0.0, 1.0, low_open=True)  # (0, 1]


def ranged(default: Any, rule: Range) -> Any:
    """A numeric field whose values must lie in ``rule`` (None, where allowed, is not
    checked)."""
    return field(default=default, metadata={"range": rule})


def switch(key: str, text: str) -> bool:
    """A command line's ``key=text`` for a switch: true or false, nothing else (OmegaConf
    would read ``yes`` too); ValueError naming the key otherwise."""
    if text.lower() not in ("true", "false"):
        raise ValueError(f"{key}={text}: use true or false")
    return text.lower() == "true"


T = TypeVar("T", bound=type)


def choices(cls: T) -> T:
    """Class decorator, over ``@dataclass``: each field typed ``Literal[...]`` (or
    ``list[Literal[...]]``) keeps its words as metadata ``choices`` and is typed ``str``
    (``list[str]``) for OmegaConf."""
    hints = typing.get_type_hints(cls)
    own = cls.__dict__.get("__annotations__", {})  # noqa: RUF063 (this dict, to retype)
    for f in dataclasses.fields(cls):
        kind, listed = hints[f.name], False
        if typing.get_origin(kind) is list:
            kind, listed = typing.get_args(kind)[0], True
        if typing.get_origin(kind) is not Literal:
            continue
        f.metadata = MappingProxyType({**f.metadata, "choices": typing.get_args(kind)})
        if f.name in own:
            own[f.name] = list[str] if listed else str
            f.type = own[f.name]
    return cls
