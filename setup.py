"""Build hook: the repository's data folders go into the wheel as ``sunsim/_data/``.

scenes/, lens_models/, sensors/ and validation/ stay at the top of the repository (the README,
the Makefile and the tests use those paths); a built package carries a copy under
``sunsim/_data/``, which :mod:`sunsim.core.data` finds with ``importlib.resources``. An editable
install reads the checkout's folders directly. Everything else is in pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

DATA_DIRS = ("scenes", "lens_models", "sensors", "validation")
SUFFIXES = (".toml", ".json", ".md", ".csv")


class build_py_with_data(build_py):  # noqa: N801 - setuptools command naming
    """build_py that also copies the data folders (their TOML, JSON, CSV and Markdown files)."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:
            return
        root = Path(__file__).resolve().parent
        for name in DATA_DIRS:
            for src in sorted((root / name).rglob("*")):
                if src.is_file() and src.suffix in SUFFIXES:
                    dst = Path(self.build_lib) / "sunsim" / "_data" / src.relative_to(root)
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(src, dst)


setup(cmdclass={"build_py": build_py_with_data})
