"""Just-in-time compilation of CasADi Functions through the system C compiler.

The generated C source is hashed (with the CasADi version, the flags and the processor,
since the code is built for the processor it runs on); the shared
library lives in an on-disk cache (``$RAILSTAB_CACHE``, default
``~/.cache/railstab``), so a second process that builds the same model loads it
instead of compiling.  Without a C compiler the Function runs on CasADi's virtual
machine, and a warning says so once.

A time step compiles with its own driver loop (:func:`jit_stepper`): the step is applied
n times in C, each result written straight into its column of the output, so a chunk of
any length costs one call and no copies.  ``-fno-semantic-interposition`` lets the
compiler inline CasADi's small helpers (casadi_sq, casadi_fmax) that are global symbols;
reassociation lets it vectorise and fuse the long sums of the rhs (results change at the
level of rounding, 1e-11 after 2 s of a locomotive run; the same build gives the same
numbers).
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

#: -O3 for the processor it runs on; no errno from libm; CasADi's helpers may inline; and the
#: floating-point reassociations of -ffast-math that keep NaN and Inf semantics (no
#: -ffinite-math-only): a diverging run still shows up as non-finite states
FLAGS = ("-O3", "-march=native", "-fPIC", "-shared", "-fno-math-errno", "-fno-semantic-interposition",
         "-fno-trapping-math", "-fno-signed-zeros", "-fassociative-math", "-freciprocal-math")


@lru_cache(maxsize=1)
def cpu_identity() -> str:
    """What ``-march=native`` compiles for: the processor's model and feature flags, part
    of the cache key so that a library is never loaded on a processor it was not built for."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.processor() or platform.machine()
    lines = [l for l in text.splitlines() if l.startswith(("model name", "flags", "Features", "CPU part"))]
    return "\n".join(sorted(set(lines)))


def cache_dir() -> Path:
    path = Path(os.environ.get("RAILSTAB_CACHE", Path.home() / ".cache" / "railstab"))
    path.mkdir(parents=True, exist_ok=True)
    return path


@lru_cache(maxsize=1)
def c_compiler() -> str | None:
    """The C compiler to use ($CC, else gcc, else cc), or None."""
    for candidate in (os.environ.get("CC"), "gcc", "cc"):
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    return None


_warned = False


def warn_no_compiler() -> None:
    """Say once that there is no C compiler and the virtual machine runs instead."""
    global _warned
    if not _warned:
        warnings.warn("railstab: no C compiler found; running on the CasADi virtual machine (slower)",
                      RuntimeWarning, stacklevel=3)
        _warned = True


class NativeFunction:
    """A compiled Function called through ctypes on numpy arrays: no DM conversion, the
    results are written straight into numpy buffers (dense inputs and outputs in column-
    major order, the CasADi convention)."""

    def __init__(self, fun: ca.Function, lib_path: Path):
        self._name = fun.name()
        self._lib = ctypes.CDLL(str(lib_path))
        name = fun.name()
        self._eval = getattr(self._lib, name)
        self._eval.restype = ctypes.c_int
        sizes = [ctypes.c_longlong() for _ in range(4)]
        getattr(self._lib, f"{name}_work")(*[ctypes.byref(v) for v in sizes])
        n_arg, n_res, n_iw, n_w = (v.value for v in sizes)
        self.in_shapes = [fun.size_in(i) for i in range(fun.n_in())]
        self.out_shapes = [fun.size_out(i) for i in range(fun.n_out())]
        for i in range(fun.n_in()):
            if not fun.sparsity_in(i).is_dense():
                raise ValueError(f"{name}: input {i} is not dense")
        for i in range(fun.n_out()):
            if not fun.sparsity_out(i).is_dense():
                raise ValueError(f"{name}: output {i} is not dense (densify it before compiling)")
        self._arg = (ctypes.c_void_p * max(n_arg, 1))()
        self._res = (ctypes.c_void_p * max(n_res, 1))()
        self._iw = np.zeros(max(n_iw, 1), dtype=np.int64)
        self._w = np.zeros(max(n_w, 1), dtype=np.float64)

    def name(self) -> str:
        return self._name

    def __call__(self, *args):
        inputs = []
        for i, (a, shape) in enumerate(zip(args, self.in_shapes)):
            a = np.asarray(a, dtype=np.float64)
            if a.size != shape[0] * shape[1]:
                raise ValueError(f"{self.name()}: input {i} has {a.size} values, expected shape {shape}")
            a = np.asfortranarray(a.reshape(shape, order="F") if a.ndim < 2 else a)
            inputs.append(a)
            self._arg[i] = a.ctypes.data
        outputs = [np.empty(shape, order="F") for shape in self.out_shapes]
        for i, out in enumerate(outputs):
            self._res[i] = out.ctypes.data
        if self._eval(self._arg, self._res, self._iw.ctypes.data_as(ctypes.c_void_p),
                      self._w.ctypes.data_as(ctypes.c_void_p), 0):
            raise RuntimeError(f"{self.name()}: evaluation failed")
        return outputs[0] if len(outputs) == 1 else tuple(outputs)


def _library(name: str, source: str) -> Path:
    """The shared library built from ``source`` (cached on disk by a hash of the source,
    the CasADi version, the flags and the processor)."""
    cc = c_compiler()
    key = hashlib.sha256("\n".join((ca.__version__, " ".join(FLAGS), cpu_identity(), source)).encode()).hexdigest()[:20]
    lib = cache_dir() / f"{name}_{key}.so"
    if not lib.exists():
        with tempfile.TemporaryDirectory(dir=cache_dir()) as tmp:
            src = Path(tmp) / f"{name}.c"
            src.write_text(source)
            out = Path(tmp) / lib.name
            result = subprocess.run([cc, *FLAGS, str(src), "-o", str(out), "-lm"], capture_output=True, text=True)
            if result.returncode != 0:
                raise RuntimeError(f"C compilation of {name} failed:\n{result.stderr[-2000:]}")
            os.replace(out, lib)  # atomic: concurrent builders never see a partial library
    return lib


def _source(fun: ca.Function) -> str:
    cg = ca.CodeGenerator(f"{fun.name()}.c", {"with_header": False})
    cg.add(fun)
    return cg.dump()


def jit(fun: ca.Function):
    """``fun`` compiled to native code (cached on disk) as a :class:`NativeFunction`, or
    ``fun`` itself without a compiler."""
    if c_compiler() is None:
        warn_no_compiler()
        return fun
    return NativeFunction(fun, _library(fun.name(), _source(fun)))


_DRIVER = """
/* railstab: the step applied n times, column k of XZ = step(column k-1, U[:, k], p) */
CASADI_SYMBOL_EXPORT int {name}_run(const casadi_real* xz0, const casadi_real* U, const casadi_real* p,
                                    casadi_real* XZ, casadi_int n, casadi_int* iw, casadi_real* w) {{
  const casadi_real* arg[{n_arg}];
  casadi_real* res[{n_res}];
  const casadi_real* previous = xz0;
  casadi_int k;
  for (k = 0; k < n; ++k) {{
    arg[0] = previous; arg[1] = U + k * {nu}; arg[2] = p;
    res[0] = XZ + k * {nxz};
    if ({name}(arg, res, iw, w, 0)) return 1;
    previous = res[0];
  }}
  return 0;
}}
"""


class NativeStepper:
    """A step Function (xz, u, p) -> xz_next compiled with a C loop over samples:
    ``stepper(xz0, U, p)`` returns XZ, column k the state after sample k, for U of any
    number of columns (inputs held over each sample)."""

    def __init__(self, step: ca.Function, lib_path: Path):
        self._name = step.name()
        self._lib = ctypes.CDLL(str(lib_path))
        self._run = getattr(self._lib, f"{self._name}_run")
        self._run.restype = ctypes.c_int
        self._run.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_longlong] + [ctypes.c_void_p] * 2
        self.nxz, self.nu, self.np = (step.size1_in(i) for i in range(3))
        self._iw = np.zeros(max(step.sz_iw(), 1), dtype=np.int64)
        self._w = np.zeros(max(step.sz_w(), 1), dtype=np.float64)

    def name(self) -> str:
        return self._name

    def __call__(self, xz0, U, p) -> np.ndarray:
        xz0 = np.ascontiguousarray(xz0, dtype=np.float64).ravel()
        p = np.ascontiguousarray(p, dtype=np.float64).ravel()
        U = np.asfortranarray(U, dtype=np.float64)
        if xz0.size != self.nxz or p.size != self.np or U.ndim != 2 or U.shape[0] != self.nu:
            raise ValueError(f"{self._name}: expected xz0 of {self.nxz}, U of {self.nu} rows, p of {self.np}; "
                             f"got {xz0.size}, {U.shape}, {p.size}")
        n = U.shape[1]
        XZ = np.empty((self.nxz, n), order="F")
        if self._run(xz0.ctypes.data, U.ctypes.data, p.ctypes.data, XZ.ctypes.data, n,
                     self._iw.ctypes.data, self._w.ctypes.data):
            raise RuntimeError(f"{self._name}: evaluation failed")
        return XZ


def jit_stepper(step: ca.Function) -> NativeStepper:
    """``step`` (xz, u, p) -> xz_next with its C driver loop, compiled and cached (the
    caller checks for a C compiler first)."""
    name = step.name()
    driver = _DRIVER.format(name=name, n_arg=max(step.sz_arg(), 1), n_res=max(step.sz_res(), 1),
                            nu=step.size1_in(1), nxz=step.size1_in(0))
    return NativeStepper(step, _library(name, _source(step) + driver))
