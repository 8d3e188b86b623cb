"""The registered problem families, by name: the one list every layer iterates over.

The built-in families (reduced, op3, lifting) are registered on import; another family is one module
that declares a `Family` and calls `register`. A worker process finds a family it does not know by
importing the module its job names (`ensure`).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator

from .conditions import Condition, stable_hash
from .families import lifting, op3, reduced
from .family import Family

_FAMILIES: dict[str, Family] = {}


class UnknownFamily(KeyError):
    """No family of that name is registered in this process."""

    def __str__(self) -> str:
        return f"unknown model {self.args[0]!r}"


def register(family: Family) -> Family:
    """Register (or replace) a family under its name; returns it."""
    _FAMILIES[family.name] = family
    return family


def unregister(name: str) -> None:
    """Remove a family registered with `register` (a plugin that goes away, or a test's)."""
    _FAMILIES.pop(name, None)


def get(name: str) -> Family:
    """The family `name`; raises UnknownFamily."""
    try:
        return _FAMILIES[name]
    except KeyError:
        raise UnknownFamily(name) from None


def ensure(name: str, module: str | None) -> Family:
    """The family `name`, importing `module` first if this process has not registered it yet."""
    if name not in _FAMILIES and module:
        importlib.import_module(module)
    return get(name)


def names() -> tuple[str, ...]:
    """The registered families' names, in registration order."""
    return tuple(_FAMILIES)


def families() -> Iterator[Family]:
    """The registered families, in registration order."""
    return iter(tuple(_FAMILIES.values()))


def warm_ups() -> tuple[str, ...]:
    """The registered families' warm-up import paths (`Family.warm_up`), in registration order."""
    return tuple(f.warm_up for f in _FAMILIES.values() if f.warm_up)


def parse_condition(model: str, fields: dict) -> Condition:
    """Validate `fields` as a condition of the family `model`; raises UnknownFamily."""
    return get(model).parse(fields)


def settings(model: str) -> dict:
    """The solver settings of `model`'s results: part of every storage key."""
    return get(model).settings()


def settings_hash(model: str) -> str:
    """The hash of `settings(model)`, the column every stored row of the model is filtered on."""
    return stable_hash(settings(model))


for _builtin in (reduced.FAMILY, op3.FAMILY, lifting.FAMILY):
    register(_builtin)
