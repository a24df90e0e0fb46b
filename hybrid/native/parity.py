"""Elementary functions with numpy's exact results, for the numba backend.

numpy evaluates ``tanh``, ``exp``, ``arctan2``, ``power``, ... with its own vector
code (on x86-64 with AVX-512, the SVML routines built into numpy; elsewhere libm or
numpy's own SIMD), which rounds differently from the C library numba calls, in up to
a third of the arguments.  One ulp in a flow changes the step-size sequence and the
located event times a little, and a grazing crossing can amplify that to 1e-7 s:
the two backends would agree only to the integration tolerance.

So the backend *calibrates* once per machine (:func:`choices`): for each function it
compares numpy against the candidates, the C library (``libm``, what Python's
:mod:`math` and numba call) and numpy's exported SVML entry points (``__svml_*8`` and
``__svml_*8_ha``, only where the CPU has AVX-512), on a fixed sample of arguments,
and picks one that matches numpy bit for bit.  The generated code then calls
``math.*`` for a libm choice, or the SVML routine through :func:`svml_function` (a
numba intrinsic calling it on a broadcast vector and taking lane 0).  A function
with no exact match falls back to libm (:func:`report` lists them): results then
agree to the tolerances only where that function is used.

The choices are cached on disk next to the kernels, keyed by numpy's build, the CPU
and the C library; the SVML symbols are registered with LLVM (:func:`register`)
before any kernel is compiled or loaded from the cache.
"""
from __future__ import annotations

__all__ = ["FUNCTIONS", "choices", "register", "report", "svml_function", "definition",
           "CALIBRATION_POINTS"]

import ctypes
import hashlib
import json
import math
import os
import platform
from pathlib import Path
from typing import Callable

import numpy as np

#: The functions calibrated: name in the generated code -> (numpy ufunc, arity,
#: math-module function, SVML base name, argument sampler).
FUNCTIONS: dict[str, tuple[str, int, str, str, str]] = {
    "f_sin": ("sin", 1, "sin", "sin", "wide"), "f_cos": ("cos", 1, "cos", "cos", "wide"),
    "f_tan": ("tan", 1, "tan", "tan", "wide"),
    "f_asin": ("arcsin", 1, "asin", "asin", "unit"),
    "f_acos": ("arccos", 1, "acos", "acos", "unit"),
    "f_atan": ("arctan", 1, "atan", "atan", "wide"),
    "f_sinh": ("sinh", 1, "sinh", "sinh", "wide"),
    "f_cosh": ("cosh", 1, "cosh", "cosh", "wide"),
    "f_tanh": ("tanh", 1, "tanh", "tanh", "wide"),
    "f_exp": ("exp", 1, "exp", "exp", "wide"),
    "f_log": ("log", 1, "log", "log", "positive"),
    "f_atan2": ("arctan2", 2, "atan2", "atan2", "plane"),
    "f_pow": ("power", 2, "pow", "pow", "power"),
}
#: Arguments per function in the calibration (a fixed sample).
CALIBRATION_POINTS = 8000
#: Bumped when the calibration procedure changes (part of the cache key).
CALIBRATION_VERSION = 2
_VARIANTS = ("8_ha", "8")

_CHOICES: dict[str, str] | None = None   # per process: the calibration result
_REGISTERED: set[str] = set()


def _umath_library() -> ctypes.CDLL | None:
    try:
        import numpy._core._multiarray_umath as umath
    except ImportError:   # numpy < 2
        import numpy.core._multiarray_umath as umath   # type: ignore[no-redef]
    try:
        return ctypes.CDLL(umath.__file__)
    except OSError:
        return None


def _svml_possible() -> bool:
    """Whether SVML entry points may be called: an AVX-512 CPU (else they fault)."""
    try:
        import llvmlite.binding as llvm
        features = llvm.get_host_cpu_features()
        return bool(features.get("avx512f")) and platform.machine() in ("x86_64", "AMD64")
    except Exception:
        return False


def _samples(kind: str, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """Calibration arguments: moderate magnitudes mostly, larger ones, small ones
    near zero and a few exact values, in the function's domain."""
    q = n // 8
    if kind == "unit":
        return (np.concatenate([rng.uniform(-1, 1, n - 2 * q - 4),
                                rng.uniform(0.99, 1, q), rng.uniform(-1e-3, 1e-3, q),
                                [0.0, -0.0, 1.0, -1.0]]),)
    if kind == "positive":
        return (np.concatenate([rng.uniform(0, 4, n - 2 * q - 3),
                                np.exp(rng.uniform(-30, 30, q)),
                                1 + rng.uniform(-1e-3, 1e-3, q), [1.0, 2.0, 0.5]]),)
    if kind == "plane":
        m = n - q - 4
        y = np.concatenate([rng.uniform(-4, 4, m), rng.uniform(-1e-3, 1e-3, q),
                            [0.0, 1.0, -1.0, 0.0]])
        x = np.concatenate([rng.uniform(-4, 4, m), rng.uniform(-40, 40, q),
                            [1.0, 0.0, 0.0, -1.0]])
        return y, x
    if kind == "power":
        m = n - 2 * q - 6
        base = np.concatenate([rng.uniform(0, 4, m), np.exp(rng.uniform(-5, 5, q)),
                               -rng.uniform(0.1, 4, q), [2.0, 2.0, 3.0, 0.5, 1e-3, 7.0]])
        expo = np.concatenate([rng.uniform(-4, 4, m), rng.uniform(-4, 4, q),
                               rng.integers(-4, 5, q).astype(float),
                               [3.0, -2.0, 1.0 / 3.0, -0.2, -0.125, 1.5]])
        return base, expo
    return (np.concatenate([rng.uniform(-4, 4, n - 2 * q - 3), rng.uniform(-40, 40, q),
                            rng.uniform(-1e-3, 1e-3, q), [0.0, 1e-300, -1e-8]]),)


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


def _svml_wrappers(symbols: list[tuple[str, int]]) -> tuple[object, dict[str, Callable]]:
    """A JIT-compiled scalar wrapper ``double(double[, double])`` per SVML symbol
    (the argument broadcast to 8 lanes, lane 0 returned), callable with ctypes."""
    import llvmlite.binding as llvm
    from llvmlite import ir

    mod = ir.Module(name="hybrid_native_parity")
    vec = ir.VectorType(ir.DoubleType(), 8)
    for sym, arity in symbols:
        callee = ir.Function(mod, ir.FunctionType(vec, [vec] * arity), name=sym)
        fn = ir.Function(mod, ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * arity),
                         name=f"wrap{sym}")
        b = ir.IRBuilder(fn.append_basic_block())
        args = [_splat(b, a) for a in fn.args]
        b.ret(b.extract_element(b.call(callee, args), ir.Constant(ir.IntType(32), 0)))
    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    target = llvm.Target.from_default_triple()
    machine = target.create_target_machine(cpu=llvm.get_host_cpu_name(),
                                           features=llvm.get_host_cpu_features().flatten())
    module = llvm.parse_assembly(str(mod))
    module.verify()
    engine = llvm.create_mcjit_compiler(module, machine)
    engine.finalize_object()
    out = {}
    for sym, arity in symbols:
        proto = ctypes.CFUNCTYPE(ctypes.c_double, *([ctypes.c_double] * arity))
        out[sym] = proto(engine.get_function_address(f"wrap{sym}"))
    return engine, out


def _splat(builder, value):
    from llvmlite import ir

    vec = ir.VectorType(ir.DoubleType(), 8)
    v = ir.Constant(vec, ir.Undefined)
    for i in range(8):
        v = builder.insert_element(v, value, ir.Constant(ir.IntType(32), i))
    return v


def _calibrate() -> dict[str, str]:
    """For each function the first candidate equal to numpy on every sample
    ("libm", or an SVML symbol); "libm?" when none is (no exact parity)."""
    rng = np.random.default_rng(20240607)
    samples = {name: _samples(spec[4], rng, CALIBRATION_POINTS)
               for name, spec in FUNCTIONS.items()}
    expected = {}
    with np.errstate(all="ignore"):
        for name, (ufunc, *_rest) in FUNCTIONS.items():
            expected[name] = getattr(np, ufunc)(*samples[name])
    result: dict[str, str] = {}
    for name, (_, arity, libm, _, _) in FUNCTIONS.items():
        fn = getattr(math, libm)
        got = np.array([_safe(fn, *args) for args in zip(*samples[name])])
        if _same(got, expected[name]):
            result[name] = "libm"
    missing = [n for n in FUNCTIONS if n not in result]
    lib = _umath_library() if missing and _svml_possible() else None
    if lib is not None:
        symbols = []
        for name in missing:
            for variant in _VARIANTS:
                sym = f"__svml_{FUNCTIONS[name][3]}{variant}"
                if hasattr(lib, sym):
                    symbols.append((sym, FUNCTIONS[name][1]))
        _register_symbols(lib, [s for s, _ in symbols])
        engine, wrappers = _svml_wrappers(symbols)
        for name in missing:
            for variant in _VARIANTS:
                sym = f"__svml_{FUNCTIONS[name][3]}{variant}"
                if sym in wrappers:
                    got = np.array([wrappers[sym](*args) for args in zip(*samples[name])])
                    if _same(got, expected[name]):
                        result[name] = sym
                        break
        del engine
    for name in FUNCTIONS:
        result.setdefault(name, "libm?")
    return result


def _safe(fn: Callable, *args: float) -> float:
    """``fn(*args)`` with numpy's answers where :mod:`math` raises."""
    try:
        return fn(*(float(a) for a in args))
    except ValueError:
        return math.nan
    except OverflowError:
        return math.inf


def _fingerprint() -> str:
    """numpy's build, the CPU and the C library: what the calibration depends on."""
    import llvmlite.binding as llvm

    try:
        import numpy._core._multiarray_umath as umath
    except ImportError:
        import numpy.core._multiarray_umath as umath   # type: ignore[no-redef]
    stat = os.stat(umath.__file__)
    parts = [str(CALIBRATION_VERSION), np.__version__, umath.__file__, str(stat.st_size),
             str(int(stat.st_mtime)), llvm.get_host_cpu_name(),
             llvm.get_host_cpu_features().flatten(), "-".join(platform.libc_ver())]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:32]


def choices(folder: Path | None = None) -> dict[str, str]:
    """The implementation of each function of :data:`FUNCTIONS` ("libm", an SVML
    symbol, or "libm?" where nothing matches numpy), calibrated once per machine
    (cached in ``folder`` when given) and registered with LLVM."""
    global _CHOICES
    if _CHOICES is None:
        found = None
        path = None if folder is None else folder / f"parity-{_fingerprint()}.json"
        if path is not None and path.exists():
            try:
                found = json.loads(path.read_text(encoding="utf-8"))
                if set(found) != set(FUNCTIONS):
                    found = None
            except (OSError, ValueError):
                found = None
        if found is None:
            found = _calibrate()
            if path is not None:
                try:
                    tmp = path.with_suffix(f".{os.getpid()}.tmp")
                    tmp.write_text(json.dumps(found, sort_keys=True), encoding="utf-8")
                    os.replace(tmp, path)
                except OSError:
                    pass
        _CHOICES = found
        register(found)
    return _CHOICES


def _register_symbols(lib: ctypes.CDLL, symbols: list[str]) -> None:
    import llvmlite.binding as llvm

    for sym in symbols:
        if sym not in _REGISTERED:
            llvm.add_symbol(sym, ctypes.cast(getattr(lib, sym), ctypes.c_void_p).value)
            _REGISTERED.add(sym)


def register(found: dict[str, str]) -> None:
    """Make the chosen SVML symbols resolvable by numba's JIT linker."""
    symbols = [v for v in found.values() if v.startswith("__svml_")]
    if symbols:
        lib = _umath_library()
        if lib is None:
            raise RuntimeError("numpy's SVML routines are not loadable")
        _register_symbols(lib, symbols)


def report() -> dict[str, str]:
    """Functions without an exact numpy match on this machine (name -> why)."""
    return {name: "no implementation equal to numpy's found; libm used"
            for name, v in (choices() if _CHOICES is None else _CHOICES).items()
            if v == "libm?"}


def definition(name: str, found: dict[str, str]) -> str:
    """The generated module's line defining ``name`` (``f_tanh = ...``)."""
    choice = found[name]
    if choice.startswith("__svml_"):
        return f"{name} = svml_function({choice!r}, {FUNCTIONS[name][1]})"
    return f"{name} = math.{FUNCTIONS[name][2]}"


def svml_function(symbol: str, arity: int):
    """A numba intrinsic ``float64(float64[, float64])`` calling SVML ``symbol``
    on its arguments broadcast to 8 lanes and returning lane 0 (the other lanes
    hold the same value, so they raise no floating-point exception of their own)."""
    from numba import types
    from numba.core import cgutils
    from numba.core.extending import intrinsic
    from llvmlite import ir

    def codegen(context, builder, signature, args):
        vec = ir.VectorType(ir.DoubleType(), 8)
        fn = cgutils.get_or_insert_function(builder.module,
                                            ir.FunctionType(vec, [vec] * arity), symbol)
        r = builder.call(fn, [_splat(builder, a) for a in args])
        return builder.extract_element(r, ir.Constant(ir.IntType(32), 0))

    if arity == 1:
        def unary(typingctx, a):
            return types.float64(types.float64), codegen
        unary.__name__ = f"svml{symbol}"
        return intrinsic(unary)

    def binary(typingctx, a, b):
        return types.float64(types.float64, types.float64), codegen
    binary.__name__ = f"svml{symbol}"
    return intrinsic(binary)
