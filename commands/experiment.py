"""``roadsim experiment NAME`` and ``roadsim replicate``: the thesis's experiments as commands.

An experiment module (``roadsim.experiments.protocol``) declares nothing for the command
line besides its ``Settings``: the options every experiment command takes besides those
depend on what the module does (``--plot-dir`` where it plots, ``--allow-faults`` where
it reports faults), so its command's settings dataclass is made from the module
(``settings_type``), and a new experiment is a command once it is in
``roadsim.experiments.REGISTRY``.
"""

from __future__ import annotations

import dataclasses
import functools

from roadsim.commands.protocol import (
    RUN_FAILURES,
    Command,
    Group,
    allow_faults_option,
    json_option,
    plot_dir_option,
    marked_failed,
    quiet_option,
    require_followed,
    require_integrated,
    Stopped,
    write_json,
)
from roadsim.experiments import REGISTRY

GROUP = Group("reproduce a thesis experiment (Ch. 3-5)",
              ("roadsim experiment open-loop-step --json out/open_loop.json --plot-dir out",),
              "Reproduce a thesis experiment; each has its own options (roadsim experiment NAME -h).", metavar="NAME")


def settings_type(module) -> type:
    """The settings of ``module``'s command: its ``Settings`` (field ``experiment``), then
    ``--json``, ``--plot-dir`` (if it plots), ``--quiet``, ``--allow-faults`` (if it
    reports faults; its help naming runs that end early where it has ``ended_early``)."""
    fields = [("experiment", module.Settings), ("json", str | None, json_option())]
    if hasattr(module, "plots"):
        fields.append(("plot_dir", str | None, plot_dir_option()))
    fields.append(("quiet", bool, quiet_option()))
    if getattr(module, "REPORTS_FAULTS", False):
        fields.append(("allow_faults", bool, allow_faults_option(hasattr(module, "ended_early"))))
    return dataclasses.make_dataclass("ExperimentSettings", fields, frozen=True, kw_only=True)


def run(module, settings) -> int:
    """Runs ``module`` on ``settings.experiment``, writes its JSON (a failed run's saying
    so, ``marked_failed``), prints its table, then writes its plots and other outputs (a
    video); then ``require_integrated``'s refusal where a run could not be integrated,
    else the result's exit status, else ``require_followed``'s refusal where a run
    touched an end stop or ended early (unless ``--allow-faults``)."""
    progress = not settings.quiet
    try:
        result = module.run(settings.experiment, progress=progress)
    except RUN_FAILURES as e:  # the JSON says so too, then main's one line and status
        write_json({"run_failed": f"{type(e).__name__}: {e}", "settings": dataclasses.asdict(settings.experiment)},
                   settings.json)
        raise
    write_json(marked_failed(result), settings.json)
    print(module.table(result))
    plot_dir = getattr(settings, "plot_dir", None)
    if plot_dir:
        module.plots(result, plot_dir)
        print(f"plots in {plot_dir}")
    for path in module.outputs(result, settings.experiment, progress=progress) if hasattr(module, "outputs") else ():
        print(f"wrote {path}")
    require_integrated(result)
    if result.exit_status:
        if result.message:
            raise Stopped(result.message, result.exit_status)
        return result.exit_status
    require_followed(result, module.ended_early(result) if hasattr(module, "ended_early") else (),
                     getattr(settings, "allow_faults", True))
    return 0


def command(name: str, module, examples: tuple[str, ...] = ()) -> Command:
    """``module``'s command ``name``: its docstring's first line the help, the whole the
    description; ``examples`` (default: its ``EXAMPLE``, else the command with ``--json``
    and, if it plots, ``--plot-dir``)."""
    doc = module.__doc__.strip()
    plots = " --plot-dir out" if hasattr(module, "plots") else ""
    default = f"roadsim experiment {name} --json out/{name}.json{plots}"
    return Command(doc.splitlines()[0], settings_type(module), functools.partial(run, module),
                   examples or (getattr(module, "EXAMPLE", default),), doc)


COMMANDS = {name: command(name, module) for name, module in REGISTRY.items()}
"""``roadsim experiment NAME``: experiment name -> its command, in ``REGISTRY``'s order."""

REPLICATE = command("replicate", REGISTRY["replicate"], (
    "roadsim replicate --controller nlc_valve --speed-mph 35 --json out/replicate.json --plot-dir out",
    "roadsim replicate --controller pid_dp --target onroad:iso8608:C:2026 --speed-mph 45 --drive-out out/drive.drv"))
"""``roadsim replicate``: ``roadsim experiment replicate`` under a name of its own."""
