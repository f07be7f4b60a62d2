"""
Warnings about ROS arguments that rclpy ignores silently: unknown names, misspelled selectors.

rclpy keeps a parameter override it never declares without a word, so ``max_sensor_agee: 0.5``
in a params file, or a file whose node selector reads ``/**/kick_planer``, leaves the node at
its defaults. :func:`startup_warnings` reads the same ``--ros-args`` the node got and names them.
"""
from __future__ import annotations

import difflib

import yaml

#: The node names of this package, for telling a misspelled selector from another package's.
NODE_NAMES = ('kick_planner', 'kicker_sim')
ALL_NODES = ('*', '**')


def _ros_arguments(args) -> tuple[list[str], list[str]]:
    """Return the params files and ``-p`` parameter names of every ``--ros-args`` block."""
    files, names, inside = [], [], False
    items = iter(args)
    for item in items:
        if item == '--ros-args':
            inside = True
        elif item == '--':
            inside = False
        elif inside and item == '--params-file':
            files.append(next(items, ''))
        elif inside and item in ('-p', '--param'):
            names.append(next(items, '').split(':=', 1)[0])
    return files, names


def startup_warnings(args, node_name: str, known) -> list[str]:
    """
    Return one line for each unknown parameter of ``node_name`` and misspelled selector.

    A selector whose last part is neither a node of this package nor a wildcard, but close to
    one (difflib), counts as misspelled; others may belong to other packages' nodes.
    """
    known = set(known)
    files, names = _ros_arguments(args)
    warnings = []
    unknown = sorted(set(names) - known)
    if unknown:
        warnings.append(f'unknown parameter(s) given with -p, ignored: {", ".join(unknown)}')
    for path in files:
        try:
            with open(path) as stream:
                data = yaml.safe_load(stream)
        except (OSError, yaml.YAMLError):
            continue                     # rclpy has already refused it at rclpy.init
        for selector, section in (data or {}).items() if isinstance(data, dict) else ():
            last = str(selector).rstrip('/').rsplit('/', 1)[-1]
            if last not in NODE_NAMES + ALL_NODES:
                close = difflib.get_close_matches(last, NODE_NAMES, n=1, cutoff=0.75)
                if close:
                    warnings.append(f'{path}: node selector {selector!r} matches no node; '
                                    f'did you mean {close[0]!r}?')
                continue
            if last != node_name or not isinstance(section, dict):
                continue
            given = section.get('ros__parameters')
            unknown = sorted(set(given) - known) if isinstance(given, dict) else []
            if unknown:
                warnings.append(f'{path}: unknown parameter(s) for {node_name}, ignored: '
                                f'{", ".join(map(str, unknown))}')
    return warnings
