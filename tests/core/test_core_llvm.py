"""libLLVM selection (before drjit is imported) and the Mitsuba variant choice."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sunsim._llvm import LLVMLibrary, find_llvm_libraries, llvm_major, select_llvm
from sunsim.backend import choose_variant
from sunsim.core.errors import LLVMNotFoundError, SunsimError


@pytest.mark.parametrize(
    ("name", "major"),
    [
        ("/usr/lib/x86_64-linux-gnu/libLLVM-19.so", 19),
        ("/usr/lib/x86_64-linux-gnu/libLLVM-14.0.6.so.1", 14),
        ("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1", 19),
        ("/usr/lib/llvm-22/lib/libLLVM.so", 22),
        ("/opt/homebrew/opt/llvm/lib/libLLVM-17.dylib", 17),
        ("/usr/lib/libfoo.so", None),
    ],
)
def test_version_is_read_from_the_file_name(name, major):
    assert llvm_major(name) == major


def libs(*majors):
    return [LLVMLibrary(Path(f"/fake/libLLVM-{m}.so"), m) for m in majors]


def test_newest_usable_library_is_chosen():
    assert select_llvm(env_path="", candidates=libs(22, 19, 15)).major == 22


@pytest.mark.parametrize("majors", [(), (14,), (15, 14), (16, 15, 14)])
def test_only_old_or_crashing_llvm_gives_an_error_naming_the_package(majors):
    with pytest.raises(LLVMNotFoundError, match="apt-get install -y libllvm19"):
        select_llvm(env_path="", candidates=libs(*majors))


def test_untested_versions_are_accepted_with_a_warning():
    with pytest.warns(UserWarning, match="untested"):
        assert select_llvm(env_path="", candidates=libs(17)).major == 17


def test_a_wrong_env_path_is_an_error_not_a_silently_disabled_backend(tmp_path):
    with pytest.raises(LLVMNotFoundError, match="does not exist"):
        select_llvm(env_path=str(tmp_path / "libLLVM-19.so"))
    old = tmp_path / "libLLVM-15.so"
    old.write_bytes(b"")
    with pytest.raises(LLVMNotFoundError, match="LLVM 15"):
        select_llvm(env_path=str(old))


def test_variant_choice():
    assert choose_variant("scalar") == "scalar_rgb"
    assert choose_variant("llvm", color="spectral") == "llvm_ad_spectral"
    assert choose_variant("cuda_ad_mono") == "cuda_ad_mono"
    with pytest.raises(SunsimError):
        choose_variant("opencl")


@pytest.mark.skipif(not any(lib.major >= 19 for lib in find_llvm_libraries()), reason="no libLLVM >= 19 here")
def test_llvm_backend_runs_dr_minimum_in_a_fresh_process():
    # A crashing libLLVM (15/16) aborts the whole process at the first dr.minimum, so this runs
    # in a subprocess: the test fails cleanly instead of taking pytest down.
    code = textwrap.dedent(
        """
        import os
        os.environ.pop("DRJIT_LIBLLVM_PATH", None)
        from sunsim.backend import mitsuba
        mi = mitsuba("llvm")
        import drjit as dr
        from drjit.llvm import Float
        print(mi.variant(), os.environ["DRJIT_LIBLLVM_PATH"], dr.minimum(Float([1.0, 5.0]), 2.0))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    variant, path, values = out.stdout.split(maxsplit=2)
    assert variant == "llvm_ad_rgb"
    assert llvm_major(path) >= 19
    assert values.strip() == "[1, 2]"


def test_env_path_of_unknown_version_is_used_with_a_warning(tmp_path):
    lib = tmp_path / "libcustomllvm.so"
    lib.write_bytes(b"")
    with pytest.warns(UserWarning, match="cannot tell the LLVM version"):
        assert select_llvm(env_path=str(lib)).path == lib
