"""``roadsim bench``: the speed benchmarks (``roadsim.benchmarks``) in one table."""

from __future__ import annotations

from dataclasses import dataclass

from roadsim.commands.protocol import Command, json_option, write_json
from roadsim.settings import Range, option


@dataclass(frozen=True, kw_only=True)
class Settings:
    """The options of ``roadsim bench``."""

    json: str | None = json_option()
    steps: int = option(4000, "mj_step calls per timing of the single-actuator rigs", allowed=Range(1))
    rounds: int = option(25, "interleaved rounds of those rigs, the median ratio kept", allowed=Range(1))


def run(settings: Settings) -> int:
    """Runs the benchmarks; prints (and writes as JSON) their numbers."""
    from roadsim.benchmarks import env_step, multirate, plugin_step, replication, rig_step, training

    result = {**plugin_step.run(steps=settings.steps, rounds=settings.rounds), **rig_step.run(), **env_step.run(),
              **multirate.run(), **replication.run(), **training.run()}
    for key, value in result.items():
        print(f"{key:28s} {value:.4g}" if isinstance(value, float) else f"{key:28s} {value}")
    write_json(result, settings.json)
    return 0


COMMAND = Command("plugin overhead, speed against the SciPy reference, road-run (single- and multi-rate, four and six "
                  "posts), env and replication speed, the residual's training time (from its run's log)", Settings, run,
                  ("roadsim bench --json out/bench.json",))
