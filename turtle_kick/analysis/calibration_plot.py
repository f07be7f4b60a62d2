"""The calibration's figure: measured against predicted initial velocity, per shot."""
from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np


def velocity_figure(table: dict, held_out: np.ndarray | None, path) -> Path:
    """PNG: measured vs predicted initial velocity per shot, before and after calibration."""
    figure = Figure(figsize=(12.0, 5.0), dpi=100, layout='constrained')
    FigureCanvasAgg(figure)
    left, right = figure.subplots(1, 2)
    shots = np.arange(len(table['measured']))
    for axis, name in zip('xyz', range(3)):
        line, = left.plot(shots, table['measured'][:, name], 'o', label=f'v{axis} measured')
        left.plot(shots, table['before'][:, name], 'x', color=line.get_color(),
                  label=f'v{axis} map')
        if 'after' in table:
            left.plot(shots, table['after'][:, name], '+', color=line.get_color(),
                      label=f'v{axis} corrected map')
    left.set(xlabel='shot', ylabel='initial velocity [m/s]',
             title='measured (flight estimate) vs predicted')
    left.legend(fontsize='small', ncols=3)
    right.plot(shots, 100 * table['error_before'], 'x', label='map (before)')
    if 'error_after' in table:
        right.plot(shots, 100 * table['error_after'], '+', label='corrected map (after)')
    if held_out is not None:
        right.plot(shots, 100 * held_out, '.', label='corrected, held out (k-fold)')
    right.set(xlabel='shot', ylabel='|v predicted - v measured| [cm/s]',
              title='initial velocity error per shot')
    right.legend(fontsize='small')
    figure.savefig(path)
    return Path(path)
