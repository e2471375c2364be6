"""``roadsim evaluate``: the base loop alone against base + residual on a road.

Its settings are ``roadsim.train.settings.EvaluateSettings`` (the ``evaluate`` sweep
target's too) and the command's outputs; the table is the console's view of
``roadsim.train.evaluation``'s record.
"""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.commands.protocol import (
    Command,
    allow_faults_option,
    json_option,
    plot_dir_option,
    marked_failed,
    quiet_option,
    require_followed,
    require_integrated,
    write_json,
)
from roadsim.train.settings import EvaluateSettings


@dataclass(frozen=True, kw_only=True)
class Settings:
    """The options of ``roadsim evaluate``."""

    evaluate: EvaluateSettings
    json: str | None = json_option()
    plot_dir: str | None = plot_dir_option()
    quiet: bool = quiet_option()
    allow_faults: bool = allow_faults_option(ends_early=True)


def _cell(value, spec: str, suffix: str = "") -> str:
    """``value`` in the format ``spec`` (e.g. "10.4f") with ``suffix``, or "-" in the
    same width where it is None (a metric of a run that ended before the metrics start)."""
    if value is None:
        return "-".rjust(int(spec.lstrip("+").split(".")[0] or 0) + len(suffix))
    return f"{value:{spec}}{suffix}"


def run(settings: Settings) -> int:
    """Evaluates; the JSON (``marked_failed``), the table, the plots, then
    ``require_integrated``'s refusal where a run could not be integrated, then
    ``require_followed``'s where a run ended early (``evaluation.ended_early``) unless
    ``--allow-faults``."""
    from roadsim.train import evaluation

    s = settings.evaluate
    result, runs = evaluation.Evaluator(s.base, s.speed_mph, s.road, s.seconds, progress=not settings.quiet,
                                        vehicle=s.vehicle, rig=s.rig)(s.policy)
    write_json(marked_failed(result), settings.json)
    print(f"{result['base_controller']} alone against + residual {s.policy} on {s.road} at {s.speed_mph:g} mph"
          + (f" with the {result['vehicle']}" if "vehicle" in result else "")
          + (f", plant {result['plant']}" if result["plant"] else ""))
    print(f"{'post':>5s} {'base [mm]':>10s} {'residual [mm]':>14s} {'reduction':>10s}")
    for w in result["base"]["euclidean_position_error_mm"]:
        b, r = result["base"]["euclidean_position_error_mm"][w], result["residual"]["euclidean_position_error_mm"][w]
        reduction = result["position_error_reduction_pct"][w]
        print(f"{w:>5s} {_cell(b, '10.4f')} {_cell(r, '14.4f')} {_cell(reduction, '+9.0f', '%')}")
    psd = {name: result[name]["psd_euclidean_error"] for name in ("base", "residual")}
    psd = {name: None if v is None else v * 1e6 for name, v in psd.items()}
    print(f"sprung PSD error [1e-6 g^2/Hz]: base {_cell(psd['base'], '.4f')}, residual {_cell(psd['residual'], '.4f')}")
    if "mismatch_recovery_pct" in result:
        nominal = result["base_nominal_plant"]["euclidean_position_error_mm"]
        print("base on the nominal plant [mm]: " + ", ".join(f"{w} {_cell(v, '.4f')}" for w, v in nominal.items()))
        print("share of the mismatch's error increase recovered: "
              + ", ".join(f"{w} {_cell(v, '.0f', '%')}" for w, v in result["mismatch_recovery_pct"].items()))
    ended = evaluation.ended_early(result)
    for line in ended:
        print(f"ended early, the rig could not follow: {line}")
    for name in (n for n in evaluation.RUNS if n in result):
        if result[name]["psd_euclidean_error"] is None:
            print(f"the {name.replace('_', ' ')} run has no metrics: {result[name]['psd_euclidean_error_reason']}")
    if settings.plot_dir:
        evaluation.plot(runs, result, settings.plot_dir)
        print(f"plots in {settings.plot_dir}")
    require_integrated(result)
    require_followed(result, ended, settings.allow_faults)
    return 0


COMMAND = Command("base loop alone against base + residual on a road (Tables 5-1, 5-3)", Settings, run,
                  ("roadsim evaluate --policy bundled:pid_dp --seconds 5 --json out/evaluate.json --plot-dir out",))
