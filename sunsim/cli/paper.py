"""``sunsim validate --paper``: the nine Sun-E scenes against the paper's targets."""

from __future__ import annotations

import io
import json
from pathlib import Path

from rich.console import Console

from sunsim.cli.common import console, err_console

def scene_file(i: int) -> Path:
    """The shipped scene file of Sun-E scene ``i`` (:func:`sunsim.core.data.data_dir`)."""
    from sunsim.core.data import data_dir

    return data_dir("scenes") / f"sun-e-{i:02d}.toml"


def run_paper(
    scenes_from: Path | None,
    report: Path | None,
    start: float | None,
    duration: float | None,
    scale: float,
    benchmarks: bool,
    json_out: Path | None,
) -> None:
    """Read (or simulate) the nine scenes, summarise them and print/write the target table."""
    from sunsim.analysis import summarize
    from sunsim.cli.sim_cmds import run_simulation
    from sunsim.io.atomic import atomic_path
    from sunsim.scene import load_scene
    from sunsim.validation import check_targets, targets_table

    out_dir = report or Path("out") / "paper"
    stats = {}
    for i in range(1, 10):
        path = (scenes_from / f"sun-e-{i:02d}.h5") if scenes_from is not None else None
        if path is None or not path.is_file():
            path = out_dir / f"sun-e-{i:02d}.h5"
            if not path.is_file():
                scene = load_scene(scene_file(i))
                err_console.print(f"simulating scene {i} → {path}")
                run_simulation(scene, path, start or 0.0, duration, scale, resume=False)
        err_console.print(f"summarising scene {i}: {path}")
        stats[i] = summarize(path, label=f"scene {i}", benchmarks=benchmarks)
    results = check_targets(stats)
    table = targets_table(results, title="Sun-E targets (paper Table 1 and §3 phenomena)")
    console.print(table)
    out_dir.mkdir(parents=True, exist_ok=True)
    recorder = Console(record=True, width=160, file=io.StringIO())
    recorder.print(table)
    with atomic_path(out_dir / "paper-targets.html") as tmp:
        tmp.write_text(recorder.export_html(inline_styles=True))
    payload = {
        "targets": [r.__dict__ for r in results],
        "scenes": {i: s.to_json() if hasattr(s, "to_json") else str(s) for i, s in stats.items()},
    }
    from sunsim.validation.figures import plot_paper_rates
    from sunsim.validation.targets import load_targets

    table1 = {sc.id: sc.mean_event_rate_kev_s for sc in load_targets().scene}
    fig = plot_paper_rates(stats, table1, out_dir / "paper-rates.png")
    err_console.print(f"wrote {fig}")
    target = json_out or out_dir / "paper-targets.json"
    with atomic_path(target) as tmp:
        tmp.write_text(json.dumps(payload, indent=1, default=str))
    console.print(f"wrote {out_dir / 'paper-targets.html'} and {target}")
