"""The thesis's experiments, one module each, run by ``roadsim experiment NAME``.

Every module has the shape of ``protocol`` (``Settings``, ``run``, ``table``, optionally
``plots``); ``REGISTRY`` maps each command name to its module. Ch. 3: ``open_loop_step``,
``friction``, ``line_frf``. Ch. 4: ``chirp``, ``equivalence``, ``position_step``, ``identify``,
``robustness``, ``force_step``, ``valve_aware``. Ch. 5: ``road``, ``tables``,
``spool_sweep``, ``rga``, ``thesis_gains``. Beyond the thesis: ``replicate`` (response
replication, the outer loop of a road simulator), ``replicate_task`` (the
benchmark's replicate task: a learned gain schedule against the FRF update), ``training_study`` (residual RL
training configurations against the wall time to the held-out road's target). Shared by
them: ``protocol``, ``test_system`` (the Ch. 4 plants), ``road_video``. Sweeps over them (``roadsim sweep``): ``sweep``,
``targets``, the bundled specs in ``sweeps/``. The benchmark of learning controllers on the
tasks of ``envs.tasks`` (``roadsim benchmark``): ``benchmark``.

The library packages (``hydraulics``, ``controllers``, ``assets``, ``envs``, ``metrics``) import
nothing from here.
"""

from roadsim.experiments import (
    chirp,
    equivalence,
    force_step,
    friction,
    identify,
    line_frf,
    open_loop_step,
    position_step,
    replicate,
    replicate_task,
    rga,
    road,
    robustness,
    spool_sweep,
    tables,
    thesis_gains,
    training_study,
    valve_aware,
)

REGISTRY = {module.__name__.rsplit(".", 1)[1].replace("_", "-"): module for module in (
    open_loop_step, friction, line_frf, chirp, equivalence, position_step, identify, robustness, force_step,
    road, valve_aware, tables, spool_sweep, rga, thesis_gains, replicate, replicate_task, training_study)}
"""Command name -> experiment module, in the order of the thesis (and ``roadsim experiment -h``)."""

SUPPORT = ("protocol", "test_system", "road_video", "sweep", "targets", "benchmark")
"""Modules of the package that are not experiments."""
