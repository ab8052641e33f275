"""The installed extension is one abi3 module that links nothing beyond the C runtime (no
libpython, no BLAS, no libstdc++), so one wheel serves every CPython from the version that
built it on (a wheel built by 3.9, cp39-abi3, serves every CPython >= 3.9 on the platform)."""

import re
import shutil
import subprocess
import sys

import pytest

import poekin
import poekin._poekin as ext

C_RUNTIME = {
    "libc.so.6",
    "libm.so.6",
    "libgcc_s.so.1",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
    "ld-linux-x86-64.so.2",
    "ld-linux-aarch64.so.1",
}


@pytest.mark.skipif(
    not sys.platform.startswith("linux") or shutil.which("readelf") is None,
    reason="reads the ELF dynamic section with readelf (Linux)",
)
def test_extension_links_only_the_c_runtime():
    assert ".abi3." in ext.__file__
    out = subprocess.run(
        ["readelf", "-d", ext.__file__], capture_output=True, text=True, check=True
    ).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", out))
    assert needed, out
    assert needed <= C_RUNTIME, needed - C_RUNTIME


def test_version_is_the_crates():
    assert re.fullmatch(r"\d+\.\d+\.\d+", poekin.__version__)
