"""ilc: optimisation-based iterative learning control, from Python.

The workflows of the ``ilc`` command, with the command's option names and
schemas (dashes as underscores); each returns the command's summary (what
its summary.json or parameters.json holds) as a dict, whose ``logs``
attribute holds its logs as dicts of numpy arrays, and writes the command's
files only when ``out=`` is given:

    ilc.lti(config)              config: a dict (the YAML file's schema) or a path
    ilc.identify(config)
    ilc.simulate(height=6.1, seed=2, ...)
    ilc.update(design, log, state=None)
    ilc.filter(log, columns, lowpass, order=2, zero_phase=False)
    ilc.reproduce_paper(iterations=20, heights=[6.1], ...)
    ilc.compare(heights=[6.1], iterations=20, ...)
    ilc.sweep(spec, workers=None, scheduler=None, out=None)   on Dask
    ilc.sweep_plan(spec).points, ilc.sweep_point(spec, params)  its points, one run serially

and the array-level API of the libraries: StateSpace, LiftedSystem,
NormOptimal, serial_update, butterworth / SosFilter, fit_damped_sinusoid,
estimate_drive, estimate_modal_model, lift_ltv.

Errors: bad input raises ValueError with the command's message (file,
line, field); a failed computation raises ilc.ComputationError (a
RuntimeError; its ``summary`` attribute holds the summary recording it); an
output that cannot be written raises ilc.OutputError (an OSError).
"""

import os as _os
from pathlib import Path as _Path

from . import _core
from ._core import (  # noqa: F401  (the array-level API)
    ComputationError,
    LiftedSystem,
    NormOptimal,
    OutputError,
    SosFilter,
    StateSpace,
    butterworth,
    estimate_drive,
    estimate_modal_model,
    fit_damped_sinusoid,
    lift_ltv,
    serial_update,
    series,
)
from .workflows import (  # noqa: F401
    Result,
    compare,
    filter,
    identify,
    lti,
    reproduce_paper,
    simulate,
    update,
)
from .sweep import plan as sweep_plan, run_point as sweep_point, sweep  # noqa: F401

# An installed package (<prefix>/lib/python3*/dist-packages/ilc) finds the
# robot parameter file installed under <prefix>/share/ilc/robots.
_prefix = _Path(__file__).resolve().parents[4] if len(_Path(__file__).resolve().parents) > 4 else None
if _prefix is not None and (_prefix / "share" / "ilc" / "robots" / "lcd_robot.yaml").exists():
    _core.set_install_prefix(_os.fspath(_prefix))

__all__ = [
    "ComputationError", "OutputError", "Result",
    "lti", "identify", "simulate", "update", "filter", "reproduce_paper", "compare", "sweep",
    "sweep_plan", "sweep_point",
    "StateSpace", "LiftedSystem", "NormOptimal", "SosFilter", "butterworth", "serial_update",
    "fit_damped_sinusoid", "estimate_drive", "estimate_modal_model", "lift_ltv", "series",
]
