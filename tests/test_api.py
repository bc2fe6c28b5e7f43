"""The README's worked example runs as written with ``import sunsim`` only (smaller and shorter)."""

from __future__ import annotations

import re

from sunsim_testpaths import REPO

README = REPO / "README.md"


def _example() -> str:
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Worked example"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_example_imports_only_sunsim():
    imports = [line.strip() for line in _example().splitlines() if re.match(r"\s*(import|from)\s", line)]
    assert imports == ["import sunsim"]


def test_the_readme_example_runs(tmp_path, monkeypatch):
    code = _example()
    # a shorter window at a coarser preview, scene files from the repository
    code = code.replace('"scenes/', f'"{(REPO / "scenes").as_posix()}/')
    code = code.replace("duration=1, resolution_scale=0.25", "duration=0.1, resolution_scale=0.0625")
    code = code.replace("duration=0.1, resolution_scale=0.25", "duration=0.05, resolution_scale=0.0625")
    code = code.replace("29.5, resolution_scale=0.25", "29.5, resolution_scale=0.0625")
    assert "resolution_scale=0.25" not in code
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, str(README), "exec"), namespace)
    assert (tmp_path / "scene01.h5").is_file() and (tmp_path / "scene01-v2e.h5").is_file()
    assert namespace["events"].size > 0
    assert namespace["comparison"].passed
    assert set(namespace["result"].methods) == {"sun-e", "tfs"}
    assert namespace["result"].methods["tfs"].track.method == "tfs"
