#!/usr/bin/env bash
# capture_experiments.sh ROADSIM OUTDIR: the JSON of every `roadsim experiment` at its
# default settings (each choice of a required option), of `road info default` and of the
# bundled policies' evaluation over 5 s, one file each in OUTDIR, with the console log and
# the wall time beside. The record a "behaviour stays" claim is checked on: capture with
# the installed `roadsim` of the base and of the change, then compare_results.py BASE CHANGE.
set -u
roadsim=$1 out=$2
mkdir -p "$out"
run() {
  local name=$1; shift
  /usr/bin/time -f "$name %e s" "$roadsim" "$@" --json "$out/$name.json" > "$out/$name.log" 2>&1 || echo "$name: exit status $?"
  tail -1 "$out/$name.log"
}
run open-loop-step experiment open-loop-step --quiet
run friction experiment friction --quiet
run line-frf experiment line-frf
run chirp experiment chirp --quiet
run equivalence experiment equivalence
for c in fig4.27 fig4.30 fig4.31; do run "position-step-$c" experiment position-step --case "$c"; done
run identify experiment identify
run robustness experiment robustness
run force-step experiment force-step
for c in nlc nlc_valve pid_dp; do run "road-$c" experiment road --controller "$c" --quiet; done
run valve-aware experiment valve-aware
run tables experiment tables --quiet
run spool-sweep experiment spool-sweep --quiet
for c in nlc pid_dp; do run "rga-$c" experiment rga --controller "$c" --quiet; done
run rga-nlc-spindle experiment rga --controller nlc --output spindle_accel --quiet
run thesis-gains experiment thesis-gains --quiet
run road-info road info default
for p in pid_dp nlc_mismatch; do run "evaluate-$p" evaluate --policy "bundled:$p" --seconds 5 --quiet; done
run training-study experiment training-study --runs bundled:pid_dp_10min --quiet  # its stored evaluations, no sbx needed
for s in 35 55; do for c in nlc_valve pid_dp nlc; do  # the replication table (docs/results.md)
  run "replicate-$c-$s" replicate --controller "$c" --speed-mph "$s" --iterations 10 --all-iterations --quiet
done; done
