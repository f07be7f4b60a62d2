"""``turtle-kick bench``: measure every layer on this machine and compare with the goals."""
from __future__ import annotations

import os
import platform

import numpy as np
from turtle_kick import bench
from turtle_kick.cli.common import add_json_flag, emit, UserError


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        'bench', help='benchmarks of every layer',
        description='Time the model, planner and nodes on this machine.')
    parser.add_argument('--section', action='append', choices=bench.SECTIONS,
                        help='run only this section (repeatable; default: all)')
    parser.add_argument('--quick', action='store_true', help='fewer repetitions (for smoke tests)')
    add_json_flag(parser)
    parser.set_defaults(func=run)


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo') as info:
            cpu = next(line.split(':', 1)[1].strip() for line in info
                       if line.startswith('model name'))
    except (OSError, StopIteration):
        pass
    return {'cpu': cpu, 'cores': os.cpu_count(), 'python': platform.python_version(),
            'numpy': np.__version__, 'system': platform.platform()}


def run(args) -> None:
    sections = tuple(args.section) if args.section else bench.SECTIONS
    results = bench.run(sections, quick=args.quick)
    if not results:
        raise UserError('no benchmark ran')
    host = machine()
    rows = [f'machine: {host["cpu"]}, {host["cores"]} cores, Python {host["python"]}, '
            f'numpy {host["numpy"]}']
    for r in results:
        verdict = {True: 'meets goal', False: 'MISSES goal', None: ''}[r.meets_goal]
        goal = f'(goal {"<=" if r.better == "lower" else ">="} {r.goal:g})' if r.goal else ''
        rows.append(f'[{r.section}] {r.name}: {r.value:,.4g} {r.unit} {goal} {verdict}'.rstrip())
    emit({'machine': host, 'results': [{'section': r.section, 'name': r.name, 'value': r.value,
                                        'unit': r.unit, 'goal': r.goal, 'better': r.better,
                                        'meets_goal': r.meets_goal} for r in results]},
         args.json, '\n'.join(rows))
