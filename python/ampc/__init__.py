"""ampc: the adaptive MPC research toolkit from Python.

The C++ libraries (QP backends, linear systems and MPC, the robot's models, identification,
the study engine) are in the extension module ``ampc._ampc``; everything is re-exported
here. Matrices are numpy arrays (scipy.sparse for sparse QP data); bad input raises
ValueError with the toolkit's message; long C++ work releases the GIL.

    >>> import ampc
    >>> ampc.solvers()
    ['active_set', 'admm', 'ipopt']
"""

from ampc._ampc import *  # noqa: F401,F403
from ampc._ampc import __version__  # noqa: F401


def sweep_table(sweep):
    """run_sweep's rows as a list of dicts (column → text), as results.csv holds them."""
    import csv

    columns = sweep["columns"]
    return [dict(zip(columns, row)) for row in csv.reader(sweep["rows"])]
