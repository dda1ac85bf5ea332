"""Parameters declared once: a dataclass field *is* its parameter (default, description, range).

Configuration dataclasses (the smoother's :class:`~vib_smoother_ros.engine.config.SmootherConfig`,
each plant's parameters, the node settings) declare their fields with :func:`param`;
:func:`specs_of` reads the table back for the ROS parameter descriptors, the config files, the
command line and README, and :func:`build` makes an instance from loose values (YAML, ``--set``,
ROS parameters) with one set of rules:

* an unknown name is an error that names it and lists the valid ones;
* integers are accepted for floats, and ``"true"``/``"false"`` strings for booleans;
* numbers must be finite and inside the declared range; choices must be one of the choices.

Standard library only.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from collections.abc import Mapping

Value = bool | int | float | str | tuple[float, ...] | tuple[str, ...]
T = TypeVar('T')


class ParamError(ValueError):
    """A parameter value or name is invalid; the message names the parameter."""


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One parameter: name, default, description with unit, range or choices."""

    name: str
    default: Value
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False

    @property
    def choice_list(self) -> str:
        """The choices, comma-separated ('""' for the empty one)."""
        return ', '.join(c or '""' for c in self.choices or ())

    def coerce(self, value: object) -> Value:
        """``value`` as this parameter's type, checked against its range and choices.

        Raises
        ------
        ParamError
            Naming the parameter, the value and what was expected.
        """
        d = self.default
        if isinstance(d, tuple):
            if isinstance(value, str) or not isinstance(value, list | tuple) or (
                    len(d) and len(value) != len(d) and not isinstance(d[0], str)):
                raise ParamError(f'{self.name} must be a list of {len(d)} values, got {value!r}')
            if (d and isinstance(d[0], str)) or not d:
                return tuple(self._one(str, v) for v in value)  # type: ignore[misc]
            return tuple(self._one(float, v) for v in value)  # type: ignore[misc]
        return self._one(type(d), value)

    def _one(self, kind: type, value: object) -> Value:
        if kind is bool:
            if isinstance(value, str) and value.lower() in ('true', 'false'):
                return value.lower() == 'true'
            if not isinstance(value, bool):
                raise ParamError(f'{self.name} must be true or false, got {value!r}')
            return value
        if kind is str:
            if not isinstance(value, str):
                raise ParamError(f'{self.name} must be a string, got {value!r}')
            if self.choices is not None and value not in self.choices:
                raise ParamError(f'{self.name} = {value!r} is not one of {self.choice_list}')
            return value
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise ParamError(f'{self.name} must be a number, got {value!r}')
        if kind is int and isinstance(value, float):  # (int(inf) raised OverflowError)
            raise ParamError(f'{self.name} must be an integer, got {value!r}')
        try:
            x = float(value) if kind is float else int(value)
        except ValueError:
            raise ParamError(f'{self.name} must be a number, got {value!r}') from None
        if not math.isfinite(x) or (self.lo is not None and x < self.lo) or (
                self.hi is not None and x > self.hi):
            raise ParamError(f'{self.name} = {value!r} is outside [{self.lo}, {self.hi}]')
        return x


def param(default: Any, description: str, *, lo: float | None = None, hi: float | None = None,
          choices: tuple[str, ...] | None = None, read_only: bool = False) -> Any:
    """A dataclass field that is also a parameter (see the module docstring)."""
    return dataclasses.field(default=default, metadata={
        'param': (description, lo, hi, choices, read_only)})


def check(obj: object) -> None:
    """Validate (and coerce in place) every :func:`param` field of a frozen dataclass instance;
    call it from ``__post_init__`` so that direct construction is checked too.

    Raises
    ------
    ParamError
        Naming the first invalid field.
    """
    for spec in specs_of(type(obj)):
        object.__setattr__(obj, spec.name, spec.coerce(getattr(obj, spec.name)))


def specs_of(cls: type) -> tuple[ParamSpec, ...]:
    """The parameter table of a dataclass declared with :func:`param`, in field order."""
    return tuple(ParamSpec(f.name, f.default, *f.metadata['param'])  # type: ignore[arg-type]
                 for f in dataclasses.fields(cls) if 'param' in f.metadata)


def unknown_names(specs: tuple[ParamSpec, ...], values: Mapping[str, object], what: str
                  ) -> ParamError | None:
    """The error for names in ``values`` that ``specs`` does not declare, or None."""
    names = {s.name for s in specs}
    unknown = sorted(set(values) - names)
    if not unknown:
        return None
    return ParamError(f'unknown parameter(s) for {what}: {", ".join(unknown)}; valid: '
                      f'{", ".join(s.name for s in specs)}')


def build(cls: type[T], values: Mapping[str, object], *, what: str) -> T:
    """An instance of ``cls`` from loose values, with the module's rules (missing: defaults).

    Raises
    ------
    ParamError
        For an unknown name or an invalid value (the class's own checks may raise more).
    """
    specs = specs_of(cls)
    err = unknown_names(specs, values, what)
    if err is not None:
        raise err
    by_name = {s.name: s for s in specs}
    return cls(**{k: by_name[k].coerce(v) for k, v in values.items()})


def defaults(cls: type) -> dict[str, Value]:
    """Every parameter of ``cls`` at its default."""
    return {s.name: s.default for s in specs_of(cls)}
