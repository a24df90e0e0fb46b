"""Generated modules, jitted by numba and cached on disk by their content.

Two kinds of module are generated, both as text:

* the **kernel** (:func:`kernel_source`): the constants of
  :mod:`~hybrid.native.constants` as literals, numpy's ``power`` as calibrated
  (:mod:`~hybrid.native.parity`), and the source of :mod:`~hybrid.native.scalar`,
  :mod:`~hybrid.native.numerics` and :mod:`~hybrid.native.kernel`.  It is the same
  for every automaton, so it compiles once per machine (about 10 s);
* one module per **automaton** (:func:`automaton_module_source`): its six
  dispatchers (:mod:`~hybrid.native.codegen`), compiled as C callbacks whose
  addresses the kernel calls (:mod:`~hybrid.native.ffi`), with the elementary
  functions and helpers they use (a few seconds for the robot).

A module's name and file are the sha256 of its text, so it is found again from its
content alone, and any change of the kernel, a constant, a calibration or an
expression makes a new one.  The file is written once (atomically) into
``<cache>/kernels/`` and imported with :mod:`importlib`; its functions are wrapped
in ``numba.njit(cache=True)`` / ``numba.cfunc(cache=True)``, so numba keeps the
machine code next to it (``__pycache__``) and a second process loads it instead of
compiling.  The cache directory is ``$HYBRID_VERIFY_CACHE``, else
``~/.cache/hybrid-verify``; when neither can be written (a read-only or missing
home), the module is compiled from memory, without a disk cache.

Loaded modules are kept per process in one dictionary (by hash): the only global
state besides the calibration.
"""
from __future__ import annotations

__all__ = ["cache_directory", "kernel_source", "automaton_module_source", "load_module",
           "cfunc_signature", "KernelModule", "CACHE_ENV", "KERNEL_VERSION"]

import hashlib
import importlib.util
import inspect
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Callable, Sequence

from . import codegen, parity, scalar
from .constants import kernel_constants

#: Environment variable naming the cache directory.
CACHE_ENV = "HYBRID_VERIFY_CACHE"
#: Default cache directory under the home directory.
DEFAULT_CACHE = ("~", ".cache", "hybrid-verify")
#: Bumped when the generated module's layout changes in a way its text would not
#: show (part of the hashed text).
KERNEL_VERSION = 1
#: numba options of every generated function: numpy's error model (a division by
#: zero gives inf or NaN, as in the reference, instead of raising), no fastmath
#: (the reference's rounding is kept).
JIT_OPTIONS = {"error_model": "numpy", "nogil": True}

#: The generated modules' imports (the SVML intrinsic factory when used).
_IMPORTS = ("from __future__ import annotations\n\nimport math\n\n"
            "from hybrid.native.ffi import call_flag, call_rows, call_value, "
            "data_pointer  # noqa: F401\n"
            "from hybrid.native.parity import svml_function  # noqa: F401")

_MODULES: dict[str, "KernelModule"] = {}


@dataclass(frozen=True)
class KernelModule:
    """A loaded kernel: the module, its hash, where it lives and what loading cost.

    ``path`` is None when the module was compiled from memory (no disk cache);
    ``seconds`` is the import time (compilation happens at the first call).
    """

    module: ModuleType
    digest: str
    path: Path | None
    seconds: float


def cache_directory() -> Path | None:
    """The writable kernel directory, or None when no disk cache can be used."""
    base = os.environ.get(CACHE_ENV)
    try:
        root = Path(base) if base else Path(os.path.join(*DEFAULT_CACHE)).expanduser()
        if not root.is_absolute():
            root = root.resolve()
        folder = root / "kernels"
        folder.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-", delete=True)
        probe.close()
        return folder
    except (OSError, RuntimeError):
        # RuntimeError: expanduser without a home directory.
        return None


def _sources(functions: Sequence[Callable]) -> list[str]:
    return [inspect.getsource(fn) for fn in functions]


def _names_line(label: str, names: Sequence[str]) -> str:
    return f"{label} = (\n" + "".join(f"    {n!r},\n" for n in names) + ")"


def kernel_source(found: dict[str, str]) -> str:
    """The text of the kernel module (the same for every automaton on a machine):
    constants as literals, numpy's ``power`` as calibrated (``found``,
    :func:`parity.choices`), the scalar helpers, :mod:`numerics` and :mod:`kernel`."""
    # The kernel's modules import numba (hybrid.native.ffi): only when one is built.
    from . import kernel, numerics

    constants = [f"{name} = {value!r}" for name, value in kernel_constants().items()]
    constants.append(f"SINC_ZERO = {scalar.SINC_ZERO!r}")
    kernel_helpers = [fn for fn in scalar.SCALAR_FUNCTIONS
                      if fn.__name__ in ("nan_max", "nan_min", "all_finite")]
    functions = (*kernel_helpers, *numerics.NUMERIC_FUNCTIONS, *kernel.KERNEL_FUNCTIONS)
    parts = [
        f'"""Numba kernel of hybrid.native (version {KERNEL_VERSION}): generated; do '
        f'not edit."""',
        _IMPORTS,
        "\n".join(constants),
        parity.definition("f_pow", found),
        *_sources(functions),
        _names_line("JIT_NAMES", [fn.__name__ for fn in functions]),
        "CFUNC_KINDS = {}",
        "SIGNATURES = " + repr(kernel.SIGNATURES),
        "ENTRY_POINTS = ('run_batch',)",
        "INLINE = " + repr(kernel.INLINE),
    ]
    return "\n\n\n".join(p.strip("\n") for p in parts) + "\n"


def automaton_module_source(dispatchers: str, helpers: Sequence[str],
                            elementary: Sequence[str], found: dict[str, str],
                            title: str) -> str:
    """The text of an automaton's module: the calibrated elementary functions and
    scalar helpers it calls (jitted) and its dispatchers (compiled as C callbacks,
    :func:`cfunc_signature`)."""
    wanted = set(helpers)
    if "wrap_angle" in wanted:
        wanted.add("_mod")
    used = [fn for fn in scalar.SCALAR_FUNCTIONS if fn.__name__ in wanted]
    kinds = {name: kind for name, _, kind in codegen.DISPATCHERS}
    parts = [
        f'"""Compiled functions of the automaton {title!r}: generated by hybrid.native '
        f'(version {KERNEL_VERSION}); do not edit."""',
        _IMPORTS,
        f"SINC_ZERO = {scalar.SINC_ZERO!r}",
        "\n".join(parity.definition(name, found) for name in elementary),
        *_sources(used),
        dispatchers,
        _names_line("JIT_NAMES", [fn.__name__ for fn in used]),
        "CFUNC_KINDS = " + repr(kinds),
        "SIGNATURES = {}",
        "ENTRY_POINTS = ()",
        "INLINE = ()",
    ]
    return "\n\n\n".join(p.strip("\n") for p in parts if p) + "\n"


def _write_once(folder: Path, digest: str, source: str) -> Path:
    """The module file of ``digest`` in ``folder``, written atomically if missing.

    An existing file is never rewritten (numba's cache keys on its modification
    time), unless its content is not the expected one.
    """
    path = folder / f"hv_{digest[:32]}.py"
    if path.exists():
        try:
            if path.read_text(encoding="utf-8") == source:
                return path
        except OSError:
            pass
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".hv-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(source)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def cfunc_signature(kind: str):
    """The C signature of a dispatcher of ``kind`` ("rows", "value" or "bool"):
    (index, t, address of W, offsets of x, r, p[, out]), returning nothing, a
    double or an int64 (1 where a condition holds, 0 where not)."""
    from numba import types

    ptr = types.CPointer(types.float64)
    head = (types.int64, types.float64, ptr, types.int64, types.int64, types.int64)
    if kind == "rows":
        return types.void(*head, types.int64)
    return (types.float64 if kind == "value" else types.int64)(*head)


def _numba_type(kind: str):
    """The numba type of an argument kind of :data:`kernel.SIGNATURES`."""
    from numba import types

    return {"W": types.CPointer(types.float64), "I": types.CPointer(types.int64),
            "Ip": types.CPointer(types.int64), "int": types.int64,
            "bool": types.boolean, "float": types.float64}[kind]


def _jit(module: ModuleType, cache: bool) -> None:
    """Wrap ``module.JIT_NAMES`` in ``numba.njit`` (with the explicit signature of
    ``module.SIGNATURES`` where given) and ``module.CFUNC_KINDS`` in ``numba.cfunc``.
    Functions resolve each other through the module's globals when compiled, and
    the names are in callee-first order, so every callee is wrapped first."""
    import numba
    from numba import types

    for name in module.JIT_NAMES:
        fn = getattr(module, name)
        # On disk only what a later process loads: the entry points, and the
        # functions with a signature (compiled, so loaded, when the module is
        # imported).  Other callees are compiled into their callers' machine code;
        # writing their own would only cost time.
        kept = name in module.ENTRY_POINTS or name in module.SIGNATURES
        options = dict(JIT_OPTIONS, cache=cache and kept)
        if name not in module.ENTRY_POINTS:
            # Called only from compiled code: no Python or C wrapper to generate.
            options.update(no_cpython_wrapper=True, no_cfunc_wrapper=True)
        if name in module.INLINE:
            options["inline"] = "always"
        kinds = module.SIGNATURES.get(name)
        if kinds is None:
            setattr(module, name, numba.njit(**options)(fn))
        else:
            sig = types.void(*[_numba_type(k) for k in kinds])
            setattr(module, name, numba.njit(sig, **options)(fn))
    for name, kind in module.CFUNC_KINDS.items():
        fn = numba.cfunc(cfunc_signature(kind), cache=cache, **JIT_OPTIONS)
        setattr(module, name, fn(getattr(module, name)))


def load_module(source: str) -> KernelModule:
    """Import (once per process) and jit the generated module of ``source``."""
    digest = hashlib.sha256(source.encode("utf-8")).hexdigest()
    known = _MODULES.get(digest)
    if known is not None:
        return known
    t0 = time.perf_counter()
    name = f"_hybrid_native_{digest[:32]}"
    folder = cache_directory()
    path = None
    if folder is not None:
        try:
            path = _write_once(folder, digest, source)
        except OSError:
            path = None
    if path is not None:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    else:
        module = ModuleType(name)
        module.__file__ = f"<{name}>"
        exec(compile(source, f"<{name}>", "exec"), module.__dict__)  # noqa: S102 - our own generated text
        sys.modules[name] = module
    _jit(module, cache=path is not None)
    loaded = KernelModule(module, digest, path, time.perf_counter() - t0)
    _MODULES[digest] = loaded
    return loaded
