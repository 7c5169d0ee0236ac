"""Compile a CasADi function to C and call it from Python with (almost) no overhead.

The function's C code is CasADi's own code generation of the symbolic expression, so a
compiled MTG is the same equations as the numpy and CasADi paths, not a re-implementation.
The shared library is cached under ``$XDG_CACHE_HOME/mtg_envs/native`` (default
``~/.cache/...``), keyed by the hash of the generated source, built with the system C
compiler (``$CC``, which may carry flags such as ``gcc -O0``, else ``cc``), checked before
it is cached (loaded in a child process and evaluated against CasADi's own evaluation of
the function at a random point: a compiler that exits 0 but writes junk poisons nothing),
written to a temporary name and renamed atomically so
parallel workers never load a half-written file. Beside it, ``<lib>.so.sha256`` holds
the library's checksum, written (atomically too) after the library: a cached library
is loaded only if it matches and its ELF header's tables lie inside the file, and
rebuilt otherwise. A library cut short (a full disk,
a killed copy) would otherwise be mapped by the dynamic loader and kill the process
with SIGBUS on first use, and again on every later run.

:class:`NativeFunction` binds the C function once to fixed numpy buffers (inputs and
outputs); each call is then one ctypes call without any conversion.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shlex
import shutil
import struct
import subprocess
import sys
import tempfile
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import casadi as ca

# CasADi is imported where code is generated: the plugin's entry point, run by every
# `import mujoco`, only checks and loads a cached library


class NativeUnavailable(RuntimeError):
    """No C compiler, or compiling failed; callers fall back to numpy."""


def _cache_dir():
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(root, "mtg_envs", "native")


def compiler() -> list[str]:
    """The C compiler command (``$CC``, which may carry flags, else ``cc``/``gcc``)."""
    cc = os.environ.get("CC", "").strip()
    command = shlex.split(cc) if cc else [c for c in (shutil.which("cc") or
                                                       shutil.which("gcc"),) if c]
    if not command or not shutil.which(command[0]):
        raise NativeUnavailable(f"no C compiler found ({'CC=' + cc if cc else 'cc, gcc'}); "
                                "set CC")
    return command


def build_library(lib: str, sources: dict, flags=(), check=None) -> str:
    """Compile the C ``sources`` (file name -> text) into the shared library ``lib``.

    Returns ``lib`` at once if a valid build is cached there. Otherwise the files are
    compiled in a temporary folder (``.c`` files compiled, the others, e.g. headers, only
    written; ``flags`` appended), ``check(path)`` may raise :class:`NativeUnavailable` on
    the fresh build (nothing is cached then), and the library and its checksum are
    written atomically (module docstring).
    """
    if cached_library_is_valid(lib):
        return lib
    command = compiler()
    folder = os.path.dirname(lib)
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in sources.items():
            with open(os.path.join(tmp, name), "w") as f:
                f.write(text)
        out = os.path.join(tmp, "lib.so")
        c_files = [os.path.join(tmp, n) for n in sources if n.endswith(".c")]
        proc = subprocess.run([*command, "-O2", "-shared", "-fPIC", "-I", tmp, "-o", out,
                               *c_files, *flags], capture_output=True, text=True)
        if proc.returncode != 0:
            raise NativeUnavailable(f"compiling {os.path.basename(lib)} failed: "
                                    f"{proc.stderr[-500:]}")
        if check is not None:
            check(out, " ".join(command))
        os.makedirs(folder, exist_ok=True)
        with open(out, "rb") as f:
            _atomic_write(lib, f.read(), folder)
        _atomic_write(lib + ".sha256", _sha256(lib).encode(), folder)
    return lib


def generate_c(funs, name: str) -> str:
    """CasADi's C code of ``funs`` (one file, ``casadi_int`` = ``long long int``)."""
    import casadi as ca

    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False,
                                             "casadi_int": "long long int"})
        for fun in funs:
            gen.add(fun)
        gen.generate(tmp + os.sep)
        with open(os.path.join(tmp, f"{name}.c")) as f:
            return f.read()


def compile_function(fun: ca.Function) -> str:
    """Path of a shared library holding ``fun`` as C (built and cached on first use)."""
    compiler()  # no compiler: say so before generating code
    source = generate_c([fun], fun.name())
    digest = hashlib.sha256(source.encode()).hexdigest()[:20]
    lib = os.path.join(_cache_dir(), f"{fun.name()}_{digest}.so")
    return build_library(lib, {f"{fun.name()}.c": source},
                         check=lambda out, command: _check_build(fun, out, command))


def _sha256(path) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def _atomic_write(path, content: bytes, folder) -> None:
    fd, partial = tempfile.mkstemp(dir=folder, suffix=".part")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(content)
        os.replace(partial, path)
    except BaseException:
        if os.path.exists(partial):
            os.unlink(partial)
        raise


def cached_library_is_valid(lib) -> bool:
    """True if ``lib`` exists, matches the checksum written beside it and is a whole ELF
    file (a checksum rewritten to match a truncated file does not pass)."""
    try:
        with open(lib + ".sha256") as f:
            expected = f.read().strip()
        return _sha256(lib) == expected and _elf_is_whole(lib)
    except OSError:
        return False


def _elf_is_whole(path) -> bool:
    """The ELF header's program and section header tables, and every segment, lie inside
    the file (True for a non-ELF file: other platforms' formats are not checked)."""
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        head = f.read(64)
        if head[:4] != b"\x7fELF":
            return sys.platform != "linux"
        if head[4] != 2 or len(head) < 64:  # 64-bit ELF only (what the wheels run on)
            return head[4] == 1
        end = "<" if head[5] == 1 else ">"
        phoff, shoff = struct.unpack(end + "QQ", head[0x20:0x30])
        phentsize, phnum, shentsize, shnum = struct.unpack(end + "HHHH", head[0x36:0x3E])
        if phoff + phentsize * phnum > size or shoff + shentsize * shnum > size:
            return False
        f.seek(phoff)
        for _ in range(phnum):
            ph = f.read(phentsize)
            if len(ph) < 0x28:
                return False
            p_offset, = struct.unpack(end + "Q", ph[0x08:0x10])
            p_filesz, = struct.unpack(end + "Q", ph[0x20:0x28])
            if p_offset + p_filesz > size:
                return False
    return True


_CHECK = """
import ctypes, json, sys
spec = json.loads(sys.stdin.read())
fn = getattr(ctypes.CDLL(spec["lib"]), spec["name"])
fn.restype = ctypes.c_int
fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
ins = [(ctypes.c_double * max(len(x), 1))(*x) for x in spec["inputs"]]
outs = [(ctypes.c_double * max(n, 1))() for n in spec["out_sizes"]]
P = ctypes.c_void_p
arg = (P * max(spec["sz_arg"], 1))(*[ctypes.cast(a, P) for a in ins])
res = (P * max(spec["sz_res"], 1))(*[ctypes.cast(o, P) for o in outs])
iw = (ctypes.c_longlong * max(spec["sz_iw"], 1))()
w = (ctypes.c_double * max(spec["sz_w"], 1))()
status = fn(arg, res, iw, w, 0)
print(json.dumps({"status": status, "outputs": [list(o)[:n] for o, n in zip(outs, spec["out_sizes"])]}))
"""


def run_check(code: str, spec: dict, what: str):
    """Run ``code`` in a child Python with ``spec`` as JSON on stdin; its last stdout line
    as JSON, or :class:`NativeUnavailable` naming ``what`` if the child fails (a library
    that crashes on load takes the child down, not this process)."""
    proc = subprocess.run([sys.executable, "-c", code], input=json.dumps(spec),
                          capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        raise NativeUnavailable(f"{what} does not load or crashes (exit {proc.returncode}): "
                                f"{proc.stderr.strip()[-400:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _check_build(fun: ca.Function, lib: str, compiler: str) -> None:
    """Load a freshly built library in a child process and compare one evaluation with
    CasADi's own; raise :class:`NativeUnavailable` (nothing is cached) if it differs."""
    import casadi as ca

    rng = np.random.default_rng(0)
    inputs = [rng.uniform(0.1, 0.9, fun.nnz_in(i)) for i in range(fun.n_in())]
    # nonzeros(): CasADi's column-major storage, the C function's layout (a matrix output
    # raveled row-major would read as a different library)
    expected = [np.asarray(ca.DM(v).nonzeros()) for v in
                fun.call([ca.DM(x) for x in inputs])]
    spec = {"lib": lib, "name": fun.name(), "inputs": [x.tolist() for x in inputs],
            "out_sizes": [fun.nnz_out(i) for i in range(fun.n_out())],
            "sz_arg": fun.sz_arg(), "sz_res": fun.sz_res(), "sz_iw": fun.sz_iw(),
            "sz_w": fun.sz_w()}
    what = f"the library {compiler} built for {fun.name()}"
    got = run_check(_CHECK, spec, what)
    if got["status"] != 0 or not all(
            np.allclose(g, e, rtol=1e-9, atol=1e-12) for g, e in zip(got["outputs"], expected)):
        raise NativeUnavailable(f"{what} computes other values than CasADi's own evaluation; "
                                "it is not cached")


class NativeFunction:
    """A compiled CasADi function bound to fixed float64 buffers.

    Args:
        fun: a CasADi Function with dense vector inputs and outputs.
        inputs, outputs: C-contiguous float64 numpy arrays, one per input / output, of
            the function's sizes. They must outlive this object; their *contents* are
            read and written at each call.
    """

    def __init__(self, fun: ca.Function, inputs, outputs):
        lib = ctypes.CDLL(compile_function(fun))
        self._fn = getattr(lib, fun.name())
        self._fn.restype = ctypes.c_int
        self._fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        for arrays, sizes, kind in ((inputs, [fun.nnz_in(i) for i in range(fun.n_in())], "input"),
                                    (outputs, [fun.nnz_out(i) for i in range(fun.n_out())],
                                     "output")):
            if len(arrays) != len(sizes):
                raise ValueError(f"{fun.name()} has {len(sizes)} {kind}s, got {len(arrays)}")
            for a, n in zip(arrays, sizes):
                if a.dtype != np.float64 or not a.flags.c_contiguous or a.size != n:
                    raise ValueError(f"{kind} buffers must be C-contiguous float64 of sizes "
                                     f"{sizes}; got {a.dtype}, size {a.size}")
        self._keep = (list(inputs), list(outputs))  # keep the buffers alive
        ptr = ctypes.c_void_p
        self._arg = (ptr * max(fun.sz_arg(), 1))(*[a.ctypes.data for a in inputs])
        self._res = (ptr * max(fun.sz_res(), 1))(*[a.ctypes.data for a in outputs])
        self._iw = (ctypes.c_longlong * max(fun.sz_iw(), 1))()
        self._w = (ctypes.c_double * max(fun.sz_w(), 1))()
        self._args = (self._arg, self._res, self._iw, self._w, 0)

    def __call__(self) -> None:
        if self._fn(*self._args) != 0:
            raise RuntimeError("native function returned an error")
