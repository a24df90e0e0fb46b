"""Raw pointers and calls through function addresses, for the numba kernel.

The kernel is compiled once for every automaton: it receives the automaton's
compiled functions (C callbacks, :mod:`hybrid.native.codegen`) as *addresses* in
its integer work array and calls them with :func:`call_rows`, :func:`call_value`
and :func:`call_flag`; its work arrays travel as raw pointers (:func:`data_pointer`).
Pointers and integers are all a call passes, so calls inside the kernel cost a few
nanoseconds (arrays would be structs of seven words with reference counting), and
the compiled kernel holds no process-specific address, so numba caches it on disk.

Every callback has the C signature of :func:`hybrid.native.cache.cfunc_signature`:
``(index, t, W, offset of x, of r, of p[, of out])`` returning nothing, a double,
or an int64 (a condition: 1 true, 0 false).
"""
from __future__ import annotations

__all__ = ["data_pointer", "call_rows", "call_value", "call_flag"]

from llvmlite import ir
from numba import types
from numba.core.extending import intrinsic

_PTR = types.CPointer(types.float64)
_ARGS = (types.int64, types.int64, types.float64, _PTR, types.int64, types.int64,
         types.int64)


@intrinsic
def data_pointer(typingctx, arr):
    """The address of ``arr``'s first element as a typed pointer (the caller keeps
    the array alive and unmoved while the pointer is used)."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, signature, args):
        return context.make_array(signature.args[0])(context, builder, args[0]).data
    return types.CPointer(arr.dtype)(arr), codegen


def _caller(ret: types.Type, with_out: bool):
    """Codegen calling the address (first argument) with the remaining ones."""
    def codegen(context, builder, signature, args):
        addr, rest = args[0], args[1:]
        arg_types = [context.get_value_type(t) for t in signature.args[1:]]
        ll_ret = ir.VoidType() if ret is types.void else context.get_value_type(ret)
        fnty = ir.FunctionType(ll_ret, arg_types)
        fn = builder.inttoptr(addr, fnty.as_pointer())
        result = builder.call(fn, rest)
        return context.get_dummy_value() if ret is types.void else result
    return codegen


@intrinsic
def call_rows(typingctx, addr, index, t, w, ox, o_r, op, out):
    """Call ``void f(index, t, w, ox, o_r, op, out)`` at ``addr`` (flow, reset)."""
    return types.void(*_ARGS, types.int64), _caller(types.void, True)


@intrinsic
def call_value(typingctx, addr, index, t, w, ox, o_r, op):
    """Call ``double f(index, t, w, ox, o_r, op)`` at ``addr`` (guard, rate)."""
    return types.float64(*_ARGS), _caller(types.float64, False)


@intrinsic
def call_flag(typingctx, addr, index, t, w, ox, o_r, op):
    """Call ``int64 f(index, t, w, ox, o_r, op)`` at ``addr`` (provided,
    invariant): nonzero where the condition holds."""
    return types.int64(*_ARGS), _caller(types.int64, False)
