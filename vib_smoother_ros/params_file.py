"""The one loader of ROS params files, for every command and both nodes.

A params file is a YAML mapping of sections, each ``{ros__parameters: {name: value, ...}}``.  The
rules (README, "Params files"):

* the sections that apply to a node are ``/**``, its bare name (``smoother``, in any namespace),
  its fully qualified name (``/shaped/smoother``) and ``/<namespace>/*``; when several set a name,
  the later section in the file wins (as rclpy merges them);
* ``-p name:=value`` overrides from the command line come last;
* values are checked against the node's parameter table: integers are accepted for floats;
* an unknown name in one of the node's own sections (or a ``-p``) is an error that names it; an
  unknown name in ``/**`` (which every node reads) is only a warning.

Malformed files (not a mapping, a section that is not a mapping, ``ros__parameters`` that is not a
mapping) give one line naming the file and the section.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from vib_smoother_ros.params import ParamError

if TYPE_CHECKING:
    from collections.abc import Iterable, Mapping, Sequence

    from vib_smoother_ros.params import ParamSpec, Value

ROS_RESERVED = frozenset({'use_sim_time', 'start_type_description_service'})


class ParamsFileError(ValueError):
    """A params file cannot be used (one line, names the file)."""


Sections = list[tuple[str, dict[str, object]]]


def read(path: str | Path) -> Sections:
    """The sections of a params file, in file order.

    Raises
    ------
    ParamsFileError
        Missing or unreadable file, invalid YAML, or a malformed structure.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ParamsFileError(f'{path}: no such params file') from None
    except yaml.MarkedYAMLError as err:  # the line and the problem, not only the context
        mark = err.problem_mark
        where = f'line {mark.line + 1}, column {mark.column + 1}: ' if mark else ''
        raise ParamsFileError(f'{path}: {where}{err.problem or err.context}') from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ParamsFileError(f'{path}: {err}'.splitlines()[0]) from None
    if data is None:
        return []
    if not isinstance(data, dict):
        raise ParamsFileError(f'{path}: a params file is a mapping of node sections, got '
                              f'{type(data).__name__}')
    out: Sections = []
    for name, section in data.items():
        if not isinstance(section, dict) or set(section) - {'ros__parameters'}:
            raise ParamsFileError(f'{path}: section {name!r} must be a mapping with only '
                                  'ros__parameters')
        params = section.get('ros__parameters') or {}
        if not isinstance(params, dict):
            raise ParamsFileError(f'{path}: {name}.ros__parameters must be a mapping, got '
                                  f'{type(params).__name__}')
        out.append((str(name), {str(k): v for k, v in params.items()}))
    return out


def _applies(section: str, name: str, namespace: str) -> tuple[bool, bool]:
    """(applies, own): whether a section applies to the node, and whether it names it.

    A bare name (``smoother``) names the node in any namespace.  Any other key is a fully
    qualified pattern, as rcl matches them: ``*`` stands for one token, ``**`` for any number
    (``/**/smoother``, ``/crane1/*``, ``/**``).  A pattern names the node when its last token is
    the node's name; one that ends in a wildcard applies to other nodes too."""
    if section == name:
        return True, True
    fq = f'{namespace.rstrip("/")}/{name}'
    tokens = section.strip('/').split('/')
    hit = section.startswith('/') and _matches(tokens, fq.strip('/').split('/'))
    return hit, hit and tokens[-1] == name


def _matches(pattern: list[str], tokens: list[str]) -> bool:
    """Whether name ``tokens`` match ``pattern`` tokens (``*`` one token, ``**`` any number)."""
    if not pattern:
        return not tokens
    if pattern[0] == '**':
        return any(_matches(pattern[1:], tokens[i:]) for i in range(len(tokens) + 1))
    return bool(tokens) and pattern[0] in ('*', tokens[0]) and _matches(pattern[1:], tokens[1:])


@dataclass(slots=True)
class Loaded:
    """The merged, checked values for one node, and the warnings to show."""

    values: dict[str, Value] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def load(files: Sequence[str | Path], specs: Iterable[ParamSpec], *, node: str,
         namespace: str = '/', overrides: Mapping[str, object] | None = None,
         extra_known: Iterable[str] = ()) -> Loaded:
    """Merge the sections of ``files`` (and ``overrides``) that apply to ``node`` and check them.

    ``extra_known`` names parameters that are accepted but not in ``specs`` (another table
    read from the same section, such as the plant's model-dependent parameters).

    Raises
    ------
    ParamsFileError
        For a malformed file, an unknown name in the node's own section or an override, or an
        invalid value (naming the file, the parameter and the value).
    """
    by_name = {s.name: s for s in specs}
    known = set(by_name) | set(extra_known) | ROS_RESERVED
    valid = ', '.join(sorted(set(by_name) | set(extra_known)))
    out = Loaded()
    origin: dict[str, str] = {}
    for path in files:
        sections = read(path)
        if not any(_applies(section, node, namespace)[0] for section, _ in sections):
            out.warnings.append(f'{path}: no section applies to {node} (sections: '
                                f'{", ".join(s for s, _ in sections) or "none"}): nothing '
                                'in it is read')
        for section, params in sections:
            applies, own = _applies(section, node, namespace)
            if not applies:
                continue
            for key, value in params.items():
                if key not in known:
                    msg = (f'{path}: unknown parameter {key!r} in section {section!r}; valid: '
                           f'{valid}')
                    if own:
                        raise ParamsFileError(msg)
                    out.warnings.append(msg + f' (ignored: {section} applies to other nodes too)')
                    continue
                out.values[key] = value  # type: ignore[assignment]
                origin[key] = f'{path} ({section})'
    for key, value in (overrides or {}).items():
        if key not in known:
            raise ParamsFileError(f'-p {key}: unknown parameter; valid: {valid}')
        out.values[key] = value  # type: ignore[assignment]
        origin[key] = '-p'
    for key, value in list(out.values.items()):
        spec = by_name.get(key)
        if spec is None:
            continue
        try:
            out.values[key] = spec.coerce(value)
        except ParamError as err:
            raise ParamsFileError(f'{origin[key]}: {err}') from None
    return out


def parse_value(text: str) -> object:
    """A value given on a command line (``-p name:=value``, ``--set NAME=VALUE``), read as
    YAML as ROS reads ``-p`` (``[1, 2]`` is a list, ``3`` a number); text that is not YAML stays
    text."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def ros_args(argv: Sequence[str]) -> tuple[list[str], dict[str, object]]:
    """The ``--params-file`` paths and ``-p name:=value`` overrides of a ROS command line.

    Raises
    ------
    ParamsFileError
        For a ``-p`` item that is not ``name:=value``.
    """
    files: list[str] = []
    overrides: dict[str, object] = {}
    inside = False
    it = iter(argv)
    for arg in it:
        if arg == '--ros-args':
            inside = True
        elif arg == '--':
            inside = False
        elif inside and arg == '--params-file':
            files.append(next(it, ''))
        elif inside and arg in ('-p', '--param'):
            item = next(it, '')
            name, sep, value = item.partition(':=')
            if not sep or not name:
                raise ParamsFileError(f'-p {item!r}: expected name:=value')
            overrides[name] = parse_value(value)
    return files, overrides
