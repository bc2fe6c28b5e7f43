"""Command-line interface: a thin layer over the Python API (``sunsim --help``).

User errors (bad configs, missing files or libraries) print one message without a traceback
and exit with status 2; nothing is written in that case. Each stage's commands live in their
own module and register on the shared :data:`app`.
"""

# Imported in pipeline order, which is the order of `sunsim --help`.
from sunsim.cli import scene_cmds  # noqa: F401, I001
from sunsim.cli import sim_cmds  # noqa: F401
from sunsim.cli import events_cmds  # noqa: F401
from sunsim.cli import io_cmds  # noqa: F401
from sunsim.cli import bench_cmds  # noqa: F401
from sunsim.cli import validate_cmds  # noqa: F401
from sunsim.cli import sweep_cmds  # noqa: F401
from sunsim.cli import dataset_cmds  # noqa: F401
from sunsim.cli.common import app


def main() -> None:
    """Entry point of the ``sunsim`` console script."""
    app()


__all__ = ["app", "main"]
