"""The ``robot-stack`` command line: ``robot-stack field-trial | vmm-trial | replan-study``.

Bad input prints one line to stderr and exits 2 (``--debug`` shows the traceback). Every file
is written atomically.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rccvrptw.cli.arguments import nonnegative_float, nonnegative_int, positive_float, positive_int
from rccvrptw.cli.runner import EXIT_OK, Parser, run_command
from rccvrptw.errors import InputError
from rccvrptw.io.atomic import atomic_write_text

__all__ = ["build_parser", "main"]


def _repetitions(text: str) -> int:
    value = nonnegative_int(text)
    if value < 2:
        raise argparse.ArgumentTypeError(f"need at least 2 drives per direction, got {value}")
    return value


def _length(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of metres, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of metres, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser."""
    from importlib.metadata import version

    parser = Parser(prog="robot-stack", description="Simulated field trials of the RMP 440 delivery robot.")
    parser.add_argument("--version", action="version", version=f"robot-stack (rccvrptw {version('rccvrptw')})")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    field = sub.add_parser(
        "field-trial",
        help="calibrate, plan robustly and execute five deliveries on the parking lot",
        description="Drive every edge 10 times each way, calibrate nominal times and epsilon, plan a robust "
        "route for five customers and one robot, and execute it in closed loop.",
    )
    field.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    field.add_argument("--windows", choices=("relaxed", "strict"), default="relaxed", help="time-window set")
    field.add_argument("--output", type=Path, default=Path("field_trial"), metavar="DIR", help="output folder")
    field.add_argument("--repetitions", type=_repetitions, default=10, help="calibration drives per direction")
    field.add_argument(
        "--parcels",
        type=positive_int,
        metavar="P",
        help="the seed's conveyor: P parcels of 200 mm per trip; the robot makes trips and reloads at the depot "
        "(default: the 600 mm belt carries the five 120 mm parcels in one trip)",
    )
    field.add_argument(
        "--reload-time",
        type=nonnegative_float,
        metavar="S",
        help="seconds to reload at the depot between trips (with --parcels; default 45)",
    )
    field.add_argument(
        "--max-trips",
        type=positive_int,
        metavar="T",
        help="trips the robot may make (with --parcels; default ceil(5/P))",
    )
    field.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    field.set_defaults(func=_field_trial)

    vmm = sub.add_parser(
        "vmm-trial",
        help="50 m on the sandy strip with the vibration monitoring module off and on",
        description="Drive straight on the sandy, uneven strip with the VMM off, then on; compare time and vibration.",
    )
    vmm.add_argument("--seed", type=nonnegative_int, default=0, help="random seed (default 0)")
    vmm.add_argument("--length", type=_length, default=50.0, help="drive length in metres (default 50)")
    vmm.add_argument("--output", type=Path, default=Path("vmm_trial"), metavar="DIR", help="output folder")
    vmm.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    vmm.set_defaults(func=_vmm_trial)

    study = sub.add_parser(
        "replan-study",
        help="re-planning off and on, under disturbances beyond epsilon and under new orders",
        description="Two robots on the parking lot with trips: execute the robust plan with disturbances heavier "
        "than calibrated, or with orders arriving during execution, with live re-planning off and on; write the "
        "runs to a CSV, a summary and plots.",
    )
    study.add_argument("--seeds", type=positive_int, default=20, help="number of seeds, 0..N-1 (default 20)")
    study.add_argument("--output", type=Path, default=Path("replan_study"), metavar="DIR", help="output folder")
    study.add_argument("--repetitions", type=_repetitions, default=10, help="calibration drives per direction")
    study.add_argument("--robots", type=positive_int, default=2, help="robots (default 2)")
    study.add_argument("--parcels", type=positive_int, default=2, metavar="P", help="parcels per trip (default 2)")
    study.add_argument("--max-trips", type=positive_int, default=3, metavar="T", help="trips per robot (default 3)")
    study.add_argument(
        "--reload-time", type=nonnegative_float, default=45.0, metavar="S", help="reload at the depot (default 45 s)"
    )
    study.add_argument("--method", default="enumerate", help="rccvrptw.solve method of every plan (default enumerate)")
    study.add_argument(
        "--time-limit", type=positive_float, default=5.0, metavar="S", help="time budget of one re-plan (default 5 s)"
    )
    study.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    study.set_defaults(func=_replan_study)
    return parser


def _check_output(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise InputError(f"--output {folder}: exists and is not a folder; choose another path")


def _dump(obj: Any) -> str:
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"


def _field_trial(args: argparse.Namespace) -> int:
    from rccvrptw.io import write_json
    from robot_stack.mission import mission_to_ros_yaml, missions_to_json
    from robot_stack.trials import run_field_trial

    _check_output(args.output)
    if args.parcels is None:
        for flag, value in (("--reload-time", args.reload_time), ("--max-trips", args.max_trips)):
            if value is not None:
                raise InputError(f"{flag}: applies only to multi-trip trials; give --parcels P too")
    trial = run_field_trial(
        seed=args.seed,
        windows=args.windows,
        repetitions=args.repetitions,
        parcels=args.parcels,
        reload_time=args.reload_time,
        max_trips=args.max_trips,
    )
    out: Path = args.output
    ex = trial.execution
    atomic_write_text(out / "summary.json", _dump(trial.summary))
    atomic_write_text(out / "calibration.json", trial.calibration.to_json())
    atomic_write_text(out / "calibration_drives.csv", trial.samples.to_csv(index=False))
    atomic_write_text(out / "plan.json", _dump(trial.result.to_dict()))
    write_json(trial.result.data, out / "instance.json")  # the planned instance, e.g. for `rccvrptw pareto`
    atomic_write_text(out / "missions.json", missions_to_json(trial.missions))
    for mission in trial.missions:
        atomic_write_text(out / f"mission_{mission.robot}.yaml", mission_to_ros_yaml(mission))
    atomic_write_text(out / "stops.csv", ex.stops.to_csv(index=False))
    atomic_write_text(out / "legs.csv", ex.legs.to_csv(index=False))
    atomic_write_text(out / "events.csv", ex.events.to_csv(index=False))
    atomic_write_text(out / "trips.csv", ex.trips.to_csv(index=False))
    atomic_write_text(out / "trace.csv", ex.trace.to_csv(index=False))
    if not args.no_plots:
        from robot_stack.plotting import save_field_trial_plots

        save_field_trial_plots(trial, out)
    s = trial.summary
    if args.parcels is None:
        print(f"field trial ({s['windows']} windows, seed {s['seed']}): route {s['route'][0]}")
    else:
        print(f"field trial ({s['windows']} windows, seed {s['seed']}, {args.parcels} parcels per trip):")
        for robot, trips in s["trips"].items():
            for trip in trips:
                print(
                    f"  robot {robot} trip {trip['trip']}: {trip['customers']}, leaves {trip['departure']:.1f} s "
                    f"(planned {trip['planned_departure']:.1f} s), back {trip['return']:.1f} s"
                )
    print(
        f"  customers {s['customers']}, window violations {s['window_violations']}, idle time {s['idle_time']:.2f} s, "
        f"total latency {s['total_latency']:.2f} s (promised {s['planned_total_latency']:.2f} s)"
    )
    print(
        f"  max deviation from nominal {s['max_deviation_s']:.2f} s, largest calibrated epsilon "
        f"{s['max_epsilon_s']:.2f} s, pedestrian stops {s['pedestrian_stops']}"
    )
    if "compare" in s:
        one = s["compare"]["single_trip"]
        print(
            f"  single trip (600 mm belt): idle time {one['idle_time']:.2f} s, total latency "
            f"{one['total_latency']:.2f} s, window violations {one['window_violations']}"
        )
    print(f"  wrote {out}/summary.json and more")
    return EXIT_OK


def _vmm_trial(args: argparse.Namespace) -> int:
    from robot_stack.trials import run_vmm_trial

    _check_output(args.output)
    trial = run_vmm_trial(seed=args.seed, length_m=args.length)
    out: Path = args.output
    atomic_write_text(out / "summary.json", _dump(trial.summary))
    atomic_write_text(out / "trace_off.csv", trial.off.trace.to_csv(index=False))
    atomic_write_text(out / "trace_on.csv", trial.on.trace.to_csv(index=False))
    if not args.no_plots:
        from robot_stack.plotting import save_vmm_trial_plots

        save_vmm_trial_plots(trial, out)
    s = trial.summary
    print(f"VMM trial, {s['length_m']:g} m on the sandy strip (roughness {s['mean_roughness_m'] * 100:.1f} cm):")
    print(f"  time       off {s['time_off_s']:.1f} s   on {s['time_on_s']:.1f} s")
    print(
        f"  vibration  off {s['vibration_off']:.3f}   on {s['vibration_on']:.3f} m/s² RMS "
        f"({100 * s['vibration_reduction']:.0f} % less)"
    )
    print(f"  wrote {out}/summary.json and more")
    return EXIT_OK


def _replan_study(args: argparse.Namespace) -> int:
    from dataclasses import replace

    import pandas as pd

    from robot_stack.replan import ReplanPolicy, ReplanScenario, run_replan_study

    _check_output(args.output)
    out: Path = args.output
    scenario = ReplanScenario(
        robots=args.robots,
        parcels=args.parcels,
        max_trips=args.max_trips,
        reload_time_s=args.reload_time,
    )
    scenario = replace(scenario, policy=ReplanPolicy(method=args.method, time_limit_s=args.time_limit))
    csv = out / "replan_study.csv"

    def write_rows(rows: pd.DataFrame) -> None:
        atomic_write_text(csv, rows.to_csv(index=False))

    frame, summary = run_replan_study(
        range(args.seeds), scenario=scenario, repetitions=args.repetitions, on_rows=write_rows
    )
    write_rows(frame)
    atomic_write_text(out / "summary.json", _dump(summary))
    if not args.no_plots:
        from robot_stack.plotting import save_replan_study_plots

        save_replan_study_plots(frame, out)
    print(f"re-planning study, {args.seeds} seeds, {args.robots} robots, {args.parcels} parcels per trip:")
    print(
        f"  {'setting':<14}{'re-planning':<13}{'violations':>11}{'lateness (s)':>14}{'latency (s)':>13}"
        f"{'served':>8}{'re-plans':>10}"
    )
    for setting, policies in summary["settings"].items():
        for policy, m in policies.items():
            print(
                f"  {setting:<14}{policy:<13}{m['window_violations']:>11.2f}{m['max_lateness_s']:>14.1f}"
                f"{m['total_latency']:>13.1f}{m['served']:>8.2f}{m['replans']:>10.2f}"
            )
    print(f"  wrote {csv}, {out}/summary.json" + ("" if args.no_plots else f" and {out}/replan_study.png"))
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``robot-stack`` console script; returns the exit code."""
    return run_command(build_parser(), argv, "robot-stack")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
