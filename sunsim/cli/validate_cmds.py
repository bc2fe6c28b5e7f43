"""``validate``: compare event sequences (simulated, real, other simulators) and check Sun-E targets."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from sunsim.cli.common import FORCE_HELP, app, console, guard, number_option, scale_option, scene_arg, time_option, user_errors


@app.command()
@user_errors
def validate(
    files: Annotated[list[Path] | None, typer.Argument(help="event files; the first is the reference")] = None,
    paper: Annotated[bool, typer.Option("--paper", help="check the nine Sun-E scenes against the paper's targets")] = False,
    scenes_from: Annotated[Path | None, typer.Option("--from", help="--paper: directory with sun-e-NN.h5 files (missing ones are simulated)")] = None,
    report: Annotated[Path | None, typer.Option(help="directory for report.html, PNGs and JSON")] = None,
    offset: Annotated[float | None, typer.Option(help="known time offset [s] of the other files (default: estimated)")] = None,
    tolerances: Annotated[Path | None, typer.Option(help="tolerances TOML (default: validation/tolerances.toml)")] = None,
    benchmarks: Annotated[bool, typer.Option(help="also run the Sun-E and TFS methods")] = True,
    json_out: Annotated[Path | None, typer.Option("--json", help="write the comparison as JSON")] = None,
    start: Annotated[str | None, typer.Option(help="--paper/--v2e-style, simulated scenes: start, e.g. 25 or '25 s' (default: whole scene)")] = None,
    duration: Annotated[str | None, typer.Option(help="--paper/--v2e-style, simulated scenes: duration, e.g. 2 or '2 s' (default: whole scene)")] = None,
    scale: Annotated[float, typer.Option(help="--paper/--v2e-style, simulated scenes: resolution scale, 1/64 .. 1 (1 = 1280x720: "
                                              "the nine whole scenes take hours; 0.25 is a 16x cheaper preview)")] = 1.0,
    no_fail: Annotated[bool, typer.Option("--no-fail", help="exit 0 even when the comparison FAILED (reports only)")] = False,
    force: Annotated[bool, typer.Option(help=FORCE_HELP)] = False,
    v2e_style: Annotated[Path | None, typer.Option("--v2e-style", metavar="SCENE.toml", help="simulate SCENE with the full physics and as the v2e-style toy (no ghosts, scatter, saturation) and compare (needs --report)")] = None,
) -> None:
    """Compare sequences statistic by statistic against the first (pass/fail); one file gives its
    statistics report; --paper checks the nine Sun-E scenes against the paper's targets;
    --v2e-style SCENE measures how far a v2e-style simulation of SCENE is from the full physics."""
    from sunsim.core.errors import SunsimError
    from sunsim.io.atomic import atomic_path

    inputs = [*(files or []), tolerances, v2e_style]
    guard([(json_out, "json", "--json"), (report, "dir", "--report")], inputs, force)
    start = number_option(time_option(start, "--start"), "--start", ge=0)
    duration = number_option(time_option(duration, "--duration"), "--duration", gt=0)
    scale = scale_option(scale)
    if offset is not None:
        number_option(offset, "--offset")
    if v2e_style is not None:
        v2e_style = scene_arg(v2e_style)
        from sunsim.experiments.v2e_style import v2e_style_comparison
        from sunsim.scene import load_scene

        if report is None:
            raise SunsimError("--v2e-style needs --report DIR (the two event files and the report go there)")
        summary = v2e_style_comparison(load_scene(v2e_style), report, start or 0.0, duration, scale, benchmarks=benchmarks)
        console.print(summary.table())
        console.print(f"wrote {summary.report_path}")
        if json_out is not None:
            with atomic_path(json_out) as tmp:
                tmp.write_text(json.dumps(summary.to_json(), indent=1, default=str))
            console.print(f"wrote {json_out}")
        console.print(f"v2e-style fails: {', '.join(summary.failures)}" if summary.failures else "v2e-style passes every required check")
        return
    if paper:
        from sunsim.cli.common import err_console
        from sunsim.cli.paper import run_paper

        if scale == 1.0:
            err_console.print("note: scenes missing from --from are simulated whole at full resolution (hours each); "
                              "--scale 0.25 gives a 16x cheaper preview")

        run_paper(scenes_from, report, start, duration, scale, benchmarks, json_out)
        return
    if not files:
        raise SunsimError("give one event file (a summary report) or two or more to compare (or --paper)")
    from sunsim.validation import compare, comparison_table, write_report

    comp = compare(files, tolerances=tolerances, offset_s=offset, benchmarks=benchmarks)
    console.print(comparison_table(comp))
    if report is not None:
        path = write_report(comp, report)
        console.print(f"wrote {path}")
    if json_out is not None:
        with atomic_path(json_out) as tmp:
            tmp.write_text(json.dumps(comp.to_json(), indent=1))
        console.print(f"wrote {json_out}")
    console.print("[bold green]PASSED[/]" if comp.passed else "[bold red]FAILED[/]: see the table")
    if not comp.passed and not no_fail:
        raise typer.Exit(1)
