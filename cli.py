"""The ``roadsim`` command: ``info``, ``experiment ...``, ``bench``."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys


def _info(args) -> int:
    import gymnasium
    import mujoco
    import numpy
    import scipy

    import roadsim
    from roadsim.assets import bundled_models
    from roadsim.train import evaluation
    from roadsim.hydraulics import plugin

    path = plugin.load_plugin()
    info = {
        "roadsim": roadsim.__version__,
        "python": sys.version.split()[0],
        "mujoco": mujoco.__version__,
        "plugin_built_for_mujoco": plugin.built_for_mujoco(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "plugins": list(plugin.PLUGINS),
        "plugin_library": str(path),
        "bundled_models": sorted(bundled_models()),
        "environments": sorted(k for k in gymnasium.registry if k.startswith("roadsim/")),
        "bundled_policies": ["bundled:" + p for p in evaluation.bundled()],
    }
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        for key, value in info.items():
            print(f"{key:24s} {', '.join(value) if isinstance(value, list) else value}")
    return 0


def _open_loop_step(args) -> int:
    from roadsim.hydraulics import open_loop

    result = open_loop.open_loop_step(plot_dir=args.plot_dir, progress=not args.quiet,
                                      lines=tuple(args.lines))
    print(f"{'current [mA]':>12s} {'steady v [m/s]':>15s} {'predicted [m/s]':>16s} {'error':>8s}")
    for case in result["cases"]:
        v, p = case["steady_velocity_m_s"], case["predicted_velocity_m_s"]
        print(f"{case['current_mA']:12.1f} {v:15.4f} {p:16.4f} {abs(v - p) / abs(p):8.2%}")
    nf = result["natural_frequency_hz"]
    print(f"hydraulic natural frequency at mid-stroke: measured {nf['measured']:.1f} Hz, "
          f"predicted {nf['predicted']:.1f} Hz")
    for case in result.get("ripple_cases", []):
        print(f"lines {case['lines']:>13s}, 50 mA step: supply ripple {case['supply_ripple_hz']:.1f} Hz, "
              f"{case['supply_ripple_amplitude_pa'] / 1e6:.3f} MPa; return ripple "
              f"{case['return_ripple_hz']:.1f} Hz, {case['return_ripple_amplitude_pa'] / 1e6:.3f} MPa")
    _write(result, args.json)
    if args.plot_dir:
        print(f"plots in {args.plot_dir}")
    return 0


def _line_frf(args) -> int:
    from roadsim.hydraulics import line_frf

    result = line_frf.line_frf(plot_dir=args.plot_dir)
    print("dissipative blocked-line poles (cosh Gamma = 0):")
    print(f"{'D_n':>6s} {'mode':>4s} {'w/w_lossless':>13s} {'zeta':>8s}")
    for row in result["dissipative_poles"]:
        print(f"{row['Dn']:6.3f} {row['mode']:4d} {row['omega_ratio']:13.4f} {row['zeta']:8.4f}")
    print(f"{'causality':>16s} {'correction':>11s} {'modes':>5s} {'max dB':>7s} {'max deg':>8s}  band (w/w_c)")
    for c in result["cases"]:
        lo, hi = c["band_normalized"]
        print(f"{c['causality']:>16s} {c['correction']:>11s} {c['modes']:5d} "
              f"{c['max_mag_error_db']:7.2f} {c['max_phase_error_deg']:8.1f}  {lo:.0e} - {hi:.0f}")
    band, rl = result["first_order_band"], result["rl_break"]
    print(f"R-L term alone within 1 dB of element (1,1) up to w/w_c = {band['upper_normalized']:.0f} "
          f"({band['upper_hz']:.0f} Hz) for D_n = {band['dissipation_number']:.2e}")
    print(f"R-L break, 44 cSt, 3 cm line: {rl['break_rad_s']:.2f} rad/s = {rl['break_hz']:.2f} Hz "
          f"(thesis: about 2 Hz); 1e4 w_c = {rl['band_1e4_normalized_hz']:.0f} Hz (thesis: 311 Hz)")
    _write(result, args.json)
    return 0


def _chirp(args) -> int:
    from roadsim.controllers import experiments

    result = experiments.chirp(plot_dir=args.plot_dir, progress=not args.quiet)
    print(f"{'plant':>12s} {'rate [Hz]':>9s} {'peak error':>10s} {'peak |i| [mA]':>13s} {'saturates at':>12s}")
    for c in result["cases"]:
        onset = "never" if c["saturation_onset_s"] is None else f"{c['saturation_onset_s']:.3f} s"
        print(f"{c['name']:>12s} {c['rate_hz']:9.0f} {c['peak_error_pct']:9.2f}% {c['peak_current_mA']:13.1f} {onset:>12s}")
    _write(result, args.json)
    return 0


def _equivalence(args) -> int:
    from roadsim.controllers import experiments

    result = experiments.equivalence(plot_dir=args.plot_dir)
    print(f"NLC position (poles -250) vs cascade (Eq 4.43): max |i_nlc - i_cascade| / max |i| = "
          f"{result['max_relative_current_difference']:.2e}; peak current "
          f"{result['peak_current_mA']:.1f} mA, peak error {result['peak_error_mm']:.3f} mm")
    _write(result, args.json)
    return 0


def _print_rows(rows, keys) -> None:
    print("  ".join(f"{k:>24s}" for k in keys))
    for row in rows:
        cells = []
        for k in keys:
            v = row.get(k)
            cells.append(f"{v:24.4g}" if isinstance(v, float) else f"{str(v):>24s}")
        print("  ".join(cells))


def _write(result, path) -> None:
    if path:
        out = pathlib.Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(result, indent=2))
        print(f"wrote {path}")


def _position_step(args) -> int:
    from roadsim.controllers import experiments

    result = experiments.position_step(args.case, plot_dir=args.plot_dir)
    _print_rows(result["cases"], ["controller", "peak_error_mm", "peak_current_mA", "saturated"])
    _write(result, args.json)
    return 0


def _identify(args) -> int:
    from roadsim.controllers import experiments

    result = experiments.identification()
    for label, r in (("noise-free plant data", result), ("through the measurement chain",
                                                         result["measurement_chain"])):
        print(label)
        for k, truth in r["true"].items():
            print(f"  {k:14s} true {truth:11.4g}  estimate {r['estimates'][k]:11.4g}  "
                  f"error {r['relative_error'][k]:+8.2%}")
    _write(result, args.json)
    return 0


def _robustness(args) -> int:
    from roadsim.controllers import experiments

    result = experiments.robustness_friction(plot_dir=args.plot_dir)
    _print_rows(result["cases"], ["case", "peak_error_mm", "peak_error_near_reversal_mm",
                                  "peak_error_elsewhere_mm", "peak_current_mA"])
    _write(result, args.json)
    return 0


def _force_step(args) -> int:
    from roadsim.controllers import experiments

    result = experiments.force_step(plot_dir=args.plot_dir)
    _print_rows(result["cases"], ["controller", "rise_time_s", "overshoot", "peak_current_mA"])
    _print_rows(result["sliding_mode"], ["plant", "max_abs_error_after_reaching_n", "within_boundary_layer"])
    _write(result, args.json)
    return 0


def _valve_aware(args) -> int:
    from roadsim.controllers import experiments

    result = experiments.valve_aware()
    _print_rows(result["cases"], ["test", "controller", "peak_error_pct", "peak_error_mm",
                                  "peak_current_mA", "saturation_onset_s"])
    _write(result, args.json)
    return 0


def _road_info(args) -> int:
    from roadsim.envs.road_profile import load

    profile = load(args.profile)
    left, right = profile.iri()
    result = {"length_m": profile.length, "iri_left_m_per_km": left, "iri_right_m_per_km": right,
              "spacing_m": profile.spacing, "name": profile.name}
    print(f"{profile.name}: {profile.length:.1f} m at {profile.spacing:g} m spacing; IRI left "
          f"{left:.3f} m/km ({left / 0.0254 * 1.609344:.1f} in/mi), right {right:.3f} m/km "
          f"({right / 0.0254 * 1.609344:.1f} in/mi)")
    _write(result, args.json)
    return 0


def _print_road(result) -> None:
    thesis = result["thesis_euclidean_position_error_mm"]
    print(f"{result['controller']} at {result['speed_mph']:g} mph, spool {result['spool_frequency_hz']:g} Hz, "
          f"over {result['duration_s']:.1f} s (real-time factor {result['realtime_factor']:.1f})")
    print(f"{'post':>5s} {'Euclidean error [mm]':>21s} {'thesis [mm]':>12s}")
    for wheel, value in result["euclidean_position_error_mm"].items():
        ref = thesis[wheel]
        print(f"{wheel:>5s} {value:21.4f} {('%.3f' % ref) if ref is not None else '-':>12s}")
    print(f"{'rms accel [g]':>16s} {'rig':>8s} {'road':>8s} {'thesis rig':>11s} {'thesis road':>12s}")
    for key, value in result["rms_accel_g"].items():
        t_rig, t_road = result["thesis_rms_accel_g"][key], result["thesis_rms_accel_on_road_g"][key]
        print(f"{key:>16s} {value:8.4f} {result['rms_accel_on_road_g'][key]:8.4f} "
              f"{('%.4f' % t_rig) if t_rig is not None else '-':>11s} {('%.4f' % t_road) if t_road is not None else '-':>12s}")
    t_psd = result["thesis_psd_euclidean_error"]
    print(f"sprung-mass PSD Euclidean error {result['psd_euclidean_error'] * 1e6:.4f} x 1e-6 g^2/Hz"
          f" (thesis {('%.4f' % (t_psd * 1e6)) if t_psd else '-'})")


def _road(args) -> int:
    from roadsim.envs import road_evaluation, video

    stride = video.frame_stride(2e-4) if args.video else None
    result = road_evaluation.evaluate(args.controller, args.speed_mph, road=args.road, progress=not args.quiet,
                                      spool_frequency=args.spool_frequency, state_every=stride)
    if args.plot_dir:
        road_evaluation.plot(result, args.plot_dir)
    _print_road(result)
    if args.video:
        frames = video.write(result, args.video, seconds=args.video_seconds, progress=not args.quiet)
        print(f"wrote {args.video} ({frames} frames)")
    _write(road_evaluation.without_traces(result), args.json)
    return 0


def _tables(args) -> int:
    from roadsim.envs import road_evaluation

    result = road_evaluation.tables(args.speeds, road=args.road, progress=not args.quiet, plot_dir=args.plot_dir)
    runs = result["runs"]
    print("Table 5-1: Euclidean position error [mm] (ours / thesis)")
    print(f"{'mph':>4s} {'controller':>10s} " + " ".join(f"{w:>15s}" for w in ("FL", "FR", "RR", "RL")))
    for name, r in runs.items():
        thesis = r["thesis_euclidean_position_error_mm"]
        cells = [f"{r['euclidean_position_error_mm'][w]:7.4f}/{('%.3f' % thesis[w]) if thesis[w] is not None else '  -  ':>7s}"
                 for w in ("FL", "FR", "RR", "RL")]
        print(f"{r['speed_mph']:4g} {r['controller']:>10s} " + " ".join(f"{c:>15s}" for c in cells))
    print("Table 5-2: rms accelerations [g] (ours / thesis), rig and road")
    for name, r in runs.items():
        row = []
        for k in ("sprung", "front_unsprung", "rear_unsprung"):
            t = r["thesis_rms_accel_g"][k]
            row.append(f"{k} {r['rms_accel_g'][k]:.4f}/{('%.4f' % t) if t is not None else '-'}")
        print(f"{r['speed_mph']:4g} {r['controller']:>10s}  " + "  ".join(row))
    for speed in args.speeds:
        r = runs[f"pid_dp_{speed:g}mph"]
        row = [f"{k} {r['rms_accel_on_road_g'][k]:.4f}/{r['thesis_rms_accel_on_road_g'][k]:.4f}"
               for k in ("sprung", "front_unsprung", "rear_unsprung")]
        print(f"{speed:4g} {'road':>10s}  " + "  ".join(row))
    print("Table 5-3: Euclidean error of the sprung-mass acceleration PSD [1e-6 g^2/Hz] (ours / thesis)")
    for name, r in runs.items():
        t = r["thesis_psd_euclidean_error"]
        print(f"{r['speed_mph']:4g} {r['controller']:>10s} {r['psd_euclidean_error'] * 1e6:10.4f} / "
              f"{('%.4f' % (t * 1e6)) if t else '-'}")
    print("NLC against PID+Delta p (thesis: position error -62..89 % at 35 mph, -55..80 % at 55 mph; PSD -52/-73 %)")
    for name, c in result["claims"].items():
        red = " ".join(f"{w} {v:+.0f}%" for w, v in c["position_error_reduction_pct"].items())
        print(f"{name:>18s}: position error reduction {red}; PSD error reduction {c['psd_error_reduction_pct']:+.0f}%;"
              f" sprung rms closer to road: {c['sprung_rms_closer_to_road']}")
    _write(result, args.json)
    return 0


def _spool_sweep(args) -> int:
    from roadsim.envs import road_evaluation

    result = road_evaluation.spool_sweep(args.frequencies, args.speed_mph, road=args.road, progress=not args.quiet)
    if args.plot_dir:
        road_evaluation.plot_spool_sweep(result, args.plot_dir)
    print(f"Euclidean position error [mm] at {args.speed_mph:g} mph against the spool natural frequency")
    print(f"{'controller':>10s} {'spool [Hz]':>10s} " + " ".join(f"{w:>8s}" for w in ("FL", "FR", "RR", "RL")))
    for r in result["rows"]:
        print(f"{r['controller']:>10s} {r['spool_frequency_hz']:10g} "
              + " ".join(f"{v:8.4f}" for v in r["euclidean_position_error_mm"].values()))
    _write(result, args.json)
    return 0


def _rga(args) -> int:
    from roadsim.envs import interaction

    result = interaction.run(args.controller, args.output, progress=not args.quiet)
    if args.plot_dir:
        interaction.plot(result, args.plot_dir)
    stats = interaction.summary(result)
    print(f"RGA of {args.controller} with {args.output} outputs (80 mm smooth steps, T = 0.05 s, one post at a time)")
    for key, value in stats.items():
        print(f"  {key}: {value}")
    _write({**result, "summary": stats}, args.json)
    return 0


def _bench(args) -> int:
    from roadsim.benchmarks import env_step, plugin_step

    result = {**plugin_step.run(steps=args.steps, repeats=args.repeats), **env_step.run()}
    for key, value in result.items():
        print(f"{key:28s} {value:.4g}" if isinstance(value, float) else f"{key:28s} {value}")
    _write(result, args.json)
    return 0


def _train(args) -> int:
    from roadsim.train import residual

    config = residual.train(args.base, args.algo, args.timesteps, args.out, n_envs=args.n_envs, seed=args.seed,
                            randomize=args.randomize, mismatch=args.mismatch, eval_every=args.eval_every,
                            progress=not args.quiet, agent_rate_hz=args.agent_rate_hz,
                            residual_fraction=args.residual_fraction, minutes=args.minutes,
                            tracking_scale_mm=args.tracking_scale_mm)
    print(f"trained {args.algo} residual on {args.base} for {config['timesteps']} steps in {config['wall_s']:.0f} s; "
          f"wrote {args.out}/policy.zip, config.json, logs/, eval/, checkpoints/, learning_curve.png")
    return 0


def _evaluate(args) -> int:
    from roadsim.train import evaluation

    result = evaluation.evaluate(args.policy, args.base, args.speed_mph, args.road, progress=not args.quiet,
                                 plot_dir=args.plot_dir, seconds=args.seconds)
    print(f"{result['base_controller']} alone against + residual {args.policy} on {args.road} at "
          f"{args.speed_mph:g} mph" + (f", plant {result['plant']}" if result["plant"] else ""))
    print(f"{'post':>5s} {'base [mm]':>10s} {'residual [mm]':>14s} {'change':>8s}")
    for w in result["base"]["euclidean_position_error_mm"]:
        b, r = result["base"]["euclidean_position_error_mm"][w], result["residual"]["euclidean_position_error_mm"][w]
        print(f"{w:>5s} {b:10.4f} {r:14.4f} {100 * (r / b - 1):+7.0f}%")
    print(f"sprung PSD error [1e-6 g^2/Hz]: base {result['base']['psd_euclidean_error'] * 1e6:.4f}, "
          f"residual {result['residual']['psd_euclidean_error'] * 1e6:.4f}")
    if "mismatch_recovery_pct" in result:
        nominal = result["base_nominal_plant"]["euclidean_position_error_mm"]
        print("base on the nominal plant [mm]: " + ", ".join(f"{w} {v:.4f}" for w, v in nominal.items()))
        print("share of the mismatch's error increase recovered: "
              + ", ".join(f"{w} {v:.0f}%" for w, v in result["mismatch_recovery_pct"].items()))
    _write(result, args.json)
    return 0


# experiment name: (handler, help, writes plots, has a progress bar)
EXPERIMENTS = {
    "open-loop-step": (_open_loop_step, "open-loop current steps, blocked-actuator ringing, line ripple (Sec. 3.4.1)", True, True),
    "line-frf": (_line_frf, "modal line models against the exact four-pole equations (Sec. 3.2)", True, False),
    "chirp": (_chirp, "NLC position on a 10 mm chirp, three plants, 1 and 10 kHz (Figs 4.7-4.9)", True, True),
    "equivalence": (_equivalence, "NLC position against the cascade controller (Sec. 4.1.3.2)", True, False),
    "position-step": (_position_step, "smooth -30/30/-30 mm steps, NLC vs PID (Figs 4.27, 4.30, 4.31)", True, False),
    "identify": (_identify, "grey-box identification of beta_e, C_v,i, C_L (App. B)", False, False),
    "robustness": (_robustness, "friction uncertainty and estimate models (Figs 4.32-4.33)", True, False),
    "force-step": (_force_step, "force steps on the specimen: NLC, PI, LSFI, sliding mode (Sec. 4.2.1)", True, False),
    "road": (_road, "the bus on the rig tracking a road, against the bus on the road (Sec. 5.5)", True, True),
    "valve-aware": (_valve_aware, "the thesis's NLC against the valve-aware NLC with a 140 Hz spool", False, False),
    "tables": (_tables, "Tables 5-1 to 5-3: NLC, valve-aware NLC and PID+Delta p on the road at 35 and 55 mph", True, True),
    "spool-sweep": (_spool_sweep, "road tracking against the spool natural frequency (66 to 1056 Hz)", True, True),
    "rga": (_rga, "time-domain RGA of the decentralized post loops (Sec. 5.3-5.4, Eq 5.10-5.13)", True, True),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="roadsim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    info = sub.add_parser("info", help="versions, plugin library, bundled models")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(func=_info)

    experiment = sub.add_parser("experiment", help="reproduce a thesis experiment")
    experiments = experiment.add_subparsers(dest="experiment", required=True)
    commands = {}
    for name, (func, help_text, plots, progress) in EXPERIMENTS.items():
        cmd = experiments.add_parser(name, help=help_text)
        cmd.add_argument("--json", metavar="PATH", help="write the results as JSON")
        if plots:
            cmd.add_argument("--plot-dir", metavar="DIR", help="write PNG plots here")
        if progress:
            cmd.add_argument("--quiet", action="store_true", help="no progress bar")
        cmd.set_defaults(func=func)
        commands[name] = cmd
    commands["open-loop-step"].add_argument(
        "--lines", nargs="+", default=["none"], choices=["none", "close_coupled", "full"],
        help="supply/return line layouts: the first runs the current steps, each one other "
             "than none also the 50 mA ripple step (default: none)")
    commands["position-step"].add_argument("--case", required=True, choices=["fig4.27", "fig4.30", "fig4.31"])
    commands["road"].add_argument("--controller", required=True, choices=["nlc", "nlc_valve", "pid_dp"])
    commands["road"].add_argument("--speed-mph", type=float, default=35.0, help="vehicle speed (default 35)")
    commands["road"].add_argument("--road", default="default", help="'default' or a profile file")
    commands["road"].add_argument("--spool-frequency", type=float, default=None,
                                  help="spool natural frequency of plant and controllers [Hz] (default 66)")
    commands["road"].add_argument("--video", metavar="PATH", help="write an MP4 of the bus on the rig (needs MUJOCO_GL=egl headless)")
    commands["road"].add_argument("--video-seconds", type=float, default=10.0, help="length of the video [s] (default 10)")
    for name in ("tables", "spool-sweep"):
        commands[name].add_argument("--road", default="default", help="'default' or a profile file")
    commands["tables"].add_argument("--speeds", type=float, nargs="+", default=[35.0, 55.0], help="speeds [mph]")
    commands["spool-sweep"].add_argument("--speed-mph", type=float, default=35.0)
    commands["spool-sweep"].add_argument("--frequencies", type=float, nargs="+",
                                         default=[66.0, 132.0, 264.0, 528.0, 1056.0])
    commands["rga"].add_argument("--controller", required=True, choices=["nlc", "pid_dp"])
    commands["rga"].add_argument("--output", default="position", choices=["position", "spindle_accel"])

    road = sub.add_parser("road", help="road profiles")
    roads = road.add_subparsers(dest="road", required=True)
    info_road = roads.add_parser("info", help="length and IRI (ASTM E1926) of a profile file or the bundled default")
    info_road.add_argument("profile", help="'default', a CSV/whitespace table or an ERD file")
    info_road.add_argument("--json", metavar="PATH", help="write the results as JSON")
    info_road.set_defaults(func=_road_info)

    train = sub.add_parser("train", help="train a residual policy on the batched four-poster (extra 'train')")
    train.add_argument("--base", required=True, choices=["pid_dp", "nlc", "nlc_valve"])
    train.add_argument("--algo", default="sac", choices=["sac", "td3", "ppo"])
    train.add_argument("--timesteps", type=int, required=True, help="environment steps, all simulations counted")
    train.add_argument("--out", required=True, metavar="DIR")
    train.add_argument("--n-envs", type=int, default=8, help="batched simulations (default 8)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--eval-every", type=int, default=25000, help="steps between evaluations on the held-out road")
    train.add_argument("--randomize", action="store_true", help="randomize beta_e, C_v, C_L, friction (Ch. 4 ranges)")
    train.add_argument("--mismatch", action="store_true", help="plant beta_e -50 %%, C_v +15 %% against the controller")
    train.add_argument("--agent-rate-hz", type=float, default=500.0, help="agent steps per second (default 500)")
    train.add_argument("--residual-fraction", type=float, default=0.1, help="residual range as a fraction of i_max")
    train.add_argument("--minutes", type=float, default=None, help="stop after this much wall time")
    train.add_argument("--tracking-scale-mm", type=float, default=None,
                       help="reward error scale [mm] (default: each post's base-loop error on training roads)")
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(func=_train)

    evaluate = sub.add_parser("evaluate", help="base loop alone against base + residual on the held-out road")
    evaluate.add_argument("--policy", required=True, help="a training DIR or bundled:<name> (pid_dp, nlc_mismatch)")
    evaluate.add_argument("--base", default=None, choices=["pid_dp", "nlc", "nlc_valve"], help="default: the policy's")
    evaluate.add_argument("--speed-mph", type=float, default=35.0)
    evaluate.add_argument("--road", default="default")
    evaluate.add_argument("--seconds", type=float, default=None, help="only the road's first seconds (default: all)")
    evaluate.add_argument("--json", metavar="PATH", help="write the results as JSON")
    evaluate.add_argument("--plot-dir", metavar="DIR", help="write PNG plots here")
    evaluate.add_argument("--quiet", action="store_true", help="no progress bar")
    evaluate.set_defaults(func=_evaluate)

    bench = sub.add_parser("bench", help="plugin overhead, speed against the SciPy reference, road-run and env speed")
    bench.add_argument("--json", metavar="PATH", help="write the results as JSON")
    bench.add_argument("--steps", type=int, default=20000, help="mj_step calls per timing")
    bench.add_argument("--repeats", type=int, default=5, help="timings per model (best is kept)")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
