"""Find a libLLVM that Dr.Jit's LLVM backend can use, before drjit is imported.

Dr.Jit loads the newest ``libLLVM*.so*`` it can find, or the file named by
``DRJIT_LIBLLVM_PATH``. Measured on Debian 12: LLVM 14 is refused as too old; LLVM 15 and 16
abort the whole process (uncatchable SIGABRT, "LLVM ERROR: Cannot select ... fminimum") at the first
``dr.minimum``; LLVM 19 and 22 work; 17 and 18 are untested and accepted with a warning. A wrong
path silently disables the backend. So sunsim picks the library itself, checks its version from the
file name (symlinks resolved) and sets ``DRJIT_LIBLLVM_PATH`` before the first drjit import.
"""

from __future__ import annotations

import glob
import os
import re
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from sunsim.core.errors import LLVMNotFoundError

MIN_VERSION = 19
"""Oldest LLVM major version known to work with Dr.Jit here."""
UNTESTED_VERSIONS = (17, 18)
"""Majors that may work but have not been measured: accepted with a warning."""
BROKEN_VERSIONS = (15, 16)
"""Majors that crash the process at the first ``dr.minimum``."""

_SEARCH_GLOBS = (
    "/usr/lib/x86_64-linux-gnu/libLLVM*.so*",
    "/usr/lib/aarch64-linux-gnu/libLLVM*.so*",
    "/usr/lib/llvm-*/lib/libLLVM*.so*",
    "/usr/lib64/libLLVM*.so*",
    "/usr/lib/libLLVM*.so*",
    "/usr/local/lib/libLLVM*.so*",
    "/opt/homebrew/opt/llvm/lib/libLLVM*.dylib",
    "/usr/local/opt/llvm/lib/libLLVM*.dylib",
)
_VERSION_PATTERNS = (
    re.compile(r"libLLVM-(\d+)(?:\.\d+)*(?:git)?\.(?:so|dylib)"),  # libLLVM-19.so, libLLVM-14.0.6.so.1
    re.compile(r"libLLVM\.so\.(\d+)"),  # libLLVM.so.19.1
    re.compile(r"/llvm-(\d+)/"),  # /usr/lib/llvm-19/lib/libLLVM.so
)

INSTALL_HINT = (
    "Dr.Jit's LLVM backend needs libLLVM >= 19 (15 and 16 crash, 14 is too old). "
    "On Debian/Ubuntu: `apt-get install -y libllvm19`; on macOS: `brew install llvm`; "
    "or point DRJIT_LIBLLVM_PATH at a libLLVM.so of version >= 19. "
    "The scalar_* Mitsuba variants need no LLVM (about 1000x slower): SUNSIM_VARIANT=scalar_rgb."
)


@dataclass(frozen=True)
class LLVMLibrary:
    """A libLLVM shared library on disk and its major version."""

    path: Path
    major: int


def llvm_major(path: str | Path) -> int | None:
    """LLVM major version of a library file, read from its (symlink-resolved) name, or None."""
    candidates = [str(path), os.path.realpath(path)]
    for name in candidates:
        for pattern in _VERSION_PATTERNS:
            match = pattern.search(name)
            if match:
                return int(match.group(1))
    return None


def find_llvm_libraries(globs: tuple[str, ...] = _SEARCH_GLOBS) -> list[LLVMLibrary]:
    """All libLLVM files found on the usual paths with a readable version, newest first."""
    seen: dict[str, LLVMLibrary] = {}
    for pattern in globs:
        for name in glob.glob(pattern):
            major = llvm_major(name)
            real = os.path.realpath(name)
            if major is None or not os.path.isfile(real) or real in seen:
                continue
            seen[real] = LLVMLibrary(Path(name), major)
    return sorted(seen.values(), key=lambda lib: lib.major, reverse=True)


def _usable(lib: LLVMLibrary) -> bool:
    return lib.major >= MIN_VERSION or lib.major in UNTESTED_VERSIONS


def select_llvm(
    env_path: str | None = None, candidates: list[LLVMLibrary] | None = None
) -> LLVMLibrary:
    """Choose the libLLVM for Dr.Jit.

    ``env_path`` (default: ``$DRJIT_LIBLLVM_PATH``) wins if set, but must exist and be new enough.
    Otherwise the newest usable library among ``candidates`` (default: found on disk).

    Raises
    ------
    LLVMNotFoundError
        When no usable library exists, with a message saying what to install.
    """
    if env_path is None:
        env_path = os.environ.get("DRJIT_LIBLLVM_PATH") or None
    if env_path:
        if not os.path.isfile(env_path):
            raise LLVMNotFoundError(f"DRJIT_LIBLLVM_PATH={env_path!r} does not exist. {INSTALL_HINT}")
        major = llvm_major(env_path)
        if major is None:
            warnings.warn(
                f"cannot tell the LLVM version of DRJIT_LIBLLVM_PATH={env_path!r} from its name; "
                "using it as given (LLVM 15 and 16 crash Dr.Jit)",
                stacklevel=2,
            )
            return LLVMLibrary(Path(env_path), MIN_VERSION)
        lib = LLVMLibrary(Path(env_path), major)
        if not _usable(lib):
            raise LLVMNotFoundError(f"DRJIT_LIBLLVM_PATH={env_path!r} is LLVM {major}. {INSTALL_HINT}")
        return lib
    libs = find_llvm_libraries() if candidates is None else candidates
    usable = [lib for lib in libs if _usable(lib)]
    if not usable:
        found = ", ".join(f"{lib.path} (LLVM {lib.major})" for lib in libs) or "none"
        raise LLVMNotFoundError(f"no usable libLLVM found (found: {found}). {INSTALL_HINT}")
    best = usable[0]
    if best.major in UNTESTED_VERSIONS:
        warnings.warn(f"LLVM {best.major} is untested with Dr.Jit; LLVM >= 19 is known to work", stacklevel=2)
    return best


def ensure_llvm() -> LLVMLibrary:
    """Select libLLVM and export ``DRJIT_LIBLLVM_PATH``; must run before drjit is imported.

    Raises
    ------
    LLVMNotFoundError
        If no usable library exists, or drjit was already imported (then the choice is too late).
    """
    lib = select_llvm()
    current = os.environ.get("DRJIT_LIBLLVM_PATH")
    if "drjit" in sys.modules and current != str(lib.path):
        raise LLVMNotFoundError(
            "drjit was imported before sunsim could select libLLVM; import sunsim.backend first"
        )
    os.environ["DRJIT_LIBLLVM_PATH"] = str(lib.path)
    return lib


def main(argv: list[str] | None = None) -> int:
    """``python -m sunsim._llvm``: print the libLLVM sunsim would use; exit 1 (with the hint) if none."""
    quiet = "--quiet" in (argv if argv is not None else sys.argv[1:])
    try:
        lib = select_llvm()
    except LLVMNotFoundError as exc:
        if not quiet:
            print(f"error: {exc}", file=sys.stderr)
        return 1
    if not quiet:
        print(f"{lib.path} (LLVM {lib.major})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
