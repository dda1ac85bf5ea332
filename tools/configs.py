"""config/*.yaml rewritten from the parameter tables, keeping each file's values and header.

Every shipped config lists every parameter of both nodes (smoother_node: the engine table and
the node settings; plant_node: its settings and its model's parameters), each with its
description and range as a comment, so a new parameter appears in every file with its default.
``python tools/configs.py`` rewrites; ``--check`` exits 1 if a file is out of date (a test runs
it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from vib_smoother_ros.engine.config import SPECS
from vib_smoother_ros.engine.settings import NODE_SPECS
from vib_smoother_ros.plants.registry import plant_def
from vib_smoother_ros.plants.settings import PLANT_NODE_SPECS

if TYPE_CHECKING:
    from vib_smoother_ros.params import ParamSpec, Value

CONFIG = Path(__file__).resolve().parents[1] / 'config'


def _fmt(v: object) -> str:
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list | tuple):
        return '[' + ', '.join(_fmt(x) for x in v) + ']'
    return repr(v) if isinstance(v, float) else str(v)


def _comment(spec: ParamSpec) -> str:
    rng = (' (' + spec.choice_list.replace(', ', '|') + ')' if spec.choices else
           f' [{spec.lo}, {spec.hi}]' if spec.lo is not None else '')
    return f'    # {spec.description}{rng}' + (' (read-only)' if spec.read_only else '')


def _value(spec: ParamSpec, values: dict[str, object]) -> Value:
    v = values.get(spec.name, spec.default)
    return spec.coerce(list(v) if isinstance(v, tuple) else v)


def render(text: str) -> str:
    """One config file, rewritten (the header comment kept, values kept, order and comments
    from the tables)."""
    data = yaml.safe_load(text)
    header = text[:text.index('smoother:')].rstrip('\n')
    smoother = data['smoother']['ros__parameters']
    plant = data['plant']['ros__parameters']
    lines = [header, '', 'smoother:', '  ros__parameters:']
    for spec in (*SPECS, *NODE_SPECS):
        lines += [_comment(spec), f'    {spec.name}: {_fmt(_value(spec, smoother))}']
    lines += ['', 'plant:', '  ros__parameters:']
    for spec in (*PLANT_NODE_SPECS, *plant_def(str(plant['model'])).specs()):
        lines += [_comment(spec), f'    {spec.name}: {_fmt(_value(spec, plant))}']
    return '\n'.join(lines) + '\n'


def main(argv: list[str] | None = None) -> int:
    """Rewrite (default) or check (``--check``) every config file."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--check', action='store_true', help='exit 1 if a file is out of date')
    args = ap.parse_args(argv)
    stale = []
    for path in sorted(CONFIG.glob('*.yaml')):
        text = path.read_text()
        new = render(text)
        if new != text:
            stale.append(path)
            if not args.check:
                path.write_text(new)
                print(f'wrote {path.name}')
    if args.check and stale:
        for p in stale:
            print(f'{p.name} is out of date: run python tools/configs.py', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
