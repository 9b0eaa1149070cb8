"""Plain-dict forms of the package's dataclass configs (the walking, loop and navigator
settings), the counterpart of the core structs' own ``to_dict`` / ``from_dict``.

A config dataclass takes :class:`ConfigDict` as a base and gains :meth:`~ConfigDict.to_dict`,
:meth:`~ConfigDict.from_dict` (a key that names no field is refused by name; missing keys
keep their defaults) and pickling and copying through that dict; the dataclass itself gives
``__repr__`` and ``__eq__``. A field may hold

- plain values (numbers, strings, booleans, None, tuples as lists, mappings as dicts);
- another config (a :class:`ConfigDict` dataclass or a core struct such as
  ``PlannerConfig``, told by the field's type hint): its own dict;
- one of several configs (a hint such as ``A | B | None``, or the types listed in the
  field's ``metadata["configs"]`` when its hint is ``Any``): ``{"TypeName": {...}}``, so
  that the dict says which one.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

__all__ = ["ConfigDict"]

_ConfigT = TypeVar("_ConfigT", bound="ConfigDict")


class ConfigDict:
    """Base of a frozen dataclass config: to_dict / from_dict, pickling and copying."""

    def to_dict(self) -> dict[str, Any]:
        """Every field by name as plain values that JSON and TOML can hold, nested configs
        as dicts; :meth:`from_dict` reads it back to an equal config."""
        kinds = _field_configs(type(self))
        return {
            f.name: _plain(getattr(self, f.name), kinds[f.name])
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
        }

    @classmethod
    def from_dict(cls: type[_ConfigT], values: Mapping[str, Any]) -> _ConfigT:
        """The config with the fields ``values`` names (nested configs as dicts), the others
        at their defaults, checked as the constructor checks them.

        Raises
        ------
        ValueError
            For a key that names no field (the message names the key and the class), or a
            value the constructor refuses.
        TypeError
            For ``values`` that is not a mapping, or a value of the wrong type.
        """
        if not isinstance(values, Mapping):
            raise TypeError(f"{cls.__name__} values must be a mapping, got {type(values).__name__}")
        kinds = _field_configs(cls)
        hints = _hints(cls)
        arguments: dict[str, Any] = {}
        for key, raw in values.items():
            if key not in kinds:
                known = ", ".join(kinds)
                raise ValueError(f"{cls.__name__} has no field {key!r}; fields: {known}")
            where = f"{cls.__name__}.{key}"
            try:
                arguments[key] = _value(raw, hints[key], kinds[key], where)
            except (TypeError, ValueError) as error:
                if str(error).startswith(where):
                    raise
                raise type(error)(f"{where}: {error}") from error
        return cls(**arguments)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self.to_dict()))


def _rebuild(cls: type[_ConfigT], values: dict[str, Any]) -> _ConfigT:
    return cls.from_dict(values)


def _is_config_type(candidate: object) -> bool:
    if not isinstance(candidate, type):
        return False
    if issubclass(candidate, ConfigDict):
        return True
    return candidate.__module__ == "hpso_cpp._core" and hasattr(candidate, "from_dict")


_HINTS: dict[type, dict[str, Any]] = {}
_CONFIGS: dict[type, dict[str, tuple[type, ...]]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _field_configs(cls: type) -> dict[str, tuple[type, ...]]:
    """For each field of ``cls``, in order, the config types it may hold (none for plain
    values)."""
    if cls in _CONFIGS:
        return _CONFIGS[cls]
    hints = _hints(cls)
    kinds: dict[str, tuple[type, ...]] = {}
    for f in dataclasses.fields(cls):
        listed = f.metadata.get("configs")
        if listed is not None:
            kinds[f.name] = tuple(listed)
            continue
        hint = hints[f.name]
        union = typing.get_origin(hint) in (typing.Union, types.UnionType)
        members = typing.get_args(hint) if union else (hint,)
        kinds[f.name] = tuple(m for m in members if _is_config_type(m))
    _CONFIGS[cls] = kinds
    return kinds


def _plain(value: Any, configs: tuple[type, ...]) -> Any:
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if _is_config_type(type(value)):
        record = value.to_dict()
        return {type(value).__name__: record} if len(configs) > 1 else record
    if isinstance(value, Mapping):
        return {str(k): _plain(v, ()) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v, ()) for v in value]
    raise TypeError(f"no plain form for a {type(value).__name__}")


def _value(raw: Any, hint: Any, configs: tuple[type, ...], where: str) -> Any:
    if configs and isinstance(raw, configs):
        return raw
    if configs and isinstance(raw, Mapping):
        if len(configs) == 1:
            return configs[0].from_dict(dict(raw))  # type: ignore[attr-defined]
        names = {c.__name__: c for c in configs}
        if len(raw) != 1 or next(iter(raw)) not in names:
            raise ValueError(
                f"{where} must be a dict with one key naming its type, one of "
                f"{', '.join(names)}; got keys {', '.join(map(str, raw)) or 'none'}"
            )
        [(name, inner)] = raw.items()
        return names[name].from_dict(inner)  # type: ignore[attr-defined]
    origin = typing.get_origin(hint)
    if origin is tuple and isinstance(raw, (list, tuple)):
        return tuple(raw)
    if origin is Mapping and isinstance(raw, Mapping):
        return dict(raw)
    return raw
