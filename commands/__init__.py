"""The commands of ``roadsim``: ``REGISTRY`` maps each command's path ("drive prepare") to
its ``Command`` or ``Group`` (``protocol``), in the order ``roadsim -h`` lists them; the
parser is built from it (``roadsim.cli.build_parser``), so a command is declared in one
place: its module.

One module per command or group: ``info``, ``experiment`` (every experiment of
``roadsim.experiments.REGISTRY`` as ``experiment NAME``, and ``replicate``), ``sweep``,
``road``, ``drive``, ``vehicle``, ``rig``, ``train``, ``evaluate``, ``bench``, ``benchmark``; ``protocol`` what a command is
and the pieces they share; ``reference`` the command reference (docs/commands.md).

Layers: hydraulics -> controllers -> assets -> roads -> runs -> envs -> train ->
experiments -> commands -> cli; nothing below the commands imports them.
"""

from roadsim.commands import bench, benchmark, drive, evaluate, experiment, info, rig, road, sweep, train, vehicle

REGISTRY = {
    "info": info.COMMAND,
    "experiment": experiment.GROUP,
    **{f"experiment {name}": command for name, command in experiment.COMMANDS.items()},
    "replicate": experiment.REPLICATE,
    "sweep": sweep.COMMAND,
    "road": road.GROUP,
    "road info": road.INFO,
    "drive": drive.GROUP,
    "drive info": drive.INFO,
    "drive prepare": drive.PREPARE,
    "vehicle": vehicle.GROUP,
    "vehicle list": vehicle.LIST,
    "vehicle info": vehicle.INFO,
    "rig": rig.GROUP,
    "rig info": rig.INFO,
    "train": train.COMMAND,
    "evaluate": evaluate.COMMAND,
    "bench": bench.COMMAND,
    "benchmark": benchmark.COMMAND,
}
"""Command path -> its ``Command`` or ``Group``; a group before its subcommands."""
