"""Chipmunk's C functions called from numba-compiled loops, by address (no Python per call).

pymunk exposes chipmunk through cffi; each cffi call from Python costs about as much as a
physics substep of one robot. The batched world steps N robots with 5 substeps each through
a handful of chipmunk calls per substep, so it calls them from compiled code instead: numba
intrinsics that call a function pointer taken from pymunk's cffi module.

The intrinsics spell chipmunk's signatures in LLVM types: a ``cpVect`` (two doubles) passed
or returned by value is ``{double, double}``, as clang lowers it on the System V x86-64 and
AArch64 ABIs (two floating-point registers). Other ABIs (Windows) pass it differently, so
:func:`native_calls_work` checks every call against pymunk's own accessors once per process
and the batched world falls back to pymunk's Python API where it fails.

The other way round, chipmunk calls compiled code too: :func:`install_contact_flag` makes a
numba ``cfunc`` the pre-solve callback that records robot-wall contacts (pointers only, so
it works on every ABI), where pymunk would call a Python function for every contact.
"""

from __future__ import annotations

import math
import platform
import sys
from collections.abc import Callable
from functools import cache
from typing import Any, cast

import numpy as np
import pymunk
from llvmlite import ir  # type: ignore[import-untyped]
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib

_VOID_P = ir.IntType(8).as_pointer()
_DOUBLE = ir.DoubleType()
_VECT = ir.LiteralStructType([_DOUBLE, _DOUBLE])

FUNCTION_NAMES = (
    "cpSpaceStep",
    "cpBodyGetAngle",
    "cpBodySetVelocity",
    "cpBodySetAngularVelocity",
    "cpBodyGetPosition",
    "cpBodyGetVelocity",
    "cpBodyGetAngularVelocity",
    "cpBodySetPosition",
    "cpSpaceReindexShapesForBody",
)
"""The chipmunk functions the compiled loops call, in the order of :func:`function_table`."""
SPACE_STEP, GET_ANGLE, SET_VELOCITY, SET_ANGULAR_VELOCITY, GET_POSITION, GET_VELOCITY = range(6)
GET_ANGULAR_VELOCITY, SET_POSITION, REINDEX_BODY = 6, 7, 8


@cfunc(types.void(types.voidptr, types.voidptr, types.voidptr), cache=True)
def _raise_flag(arbiter: Any, space: Any, data: Any) -> None:  # pragma: no cover - compiled
    """A chipmunk pre-solve callback: ``*(uint8 *) data = 1``; the collision goes on."""
    carray(data, 1, np.uint8)[0] = 1


def install_contact_flag(space: pymunk.Space, type_a: int, type_b: int, flag: np.ndarray) -> None:
    """Make every contact between shapes of ``type_a`` and ``type_b`` set ``flag[0] = 1``.

    The pre-solve callback is compiled C (a numba ``cfunc``), not a Python function, so a
    contact costs no Python call; it takes no part in the collision, as pymunk's Python
    pre-solve callback that only records the contact. Only pointers cross the call, so this
    works on every ABI. ``flag`` must be a C-contiguous ``uint8`` array that outlives the
    space (the callback writes through its address).

    Raises:
        ValueError: for a ``flag`` that is not a writable, contiguous uint8 array.
    """
    if not (
        isinstance(flag, np.ndarray)
        and flag.dtype == np.uint8
        and flag.size >= 1
        and flag.flags.c_contiguous
        and flag.flags.writeable
    ):
        raise ValueError("install_contact_flag: flag must be a writable contiguous uint8 array")
    handler = lib.cpSpaceAddCollisionHandler(space._space, type_a, type_b)
    handler.preSolveFunc = ffi.cast("cpCollisionPreSolveFunc", _raise_flag.address)
    handler.userData = ffi.cast("void *", flag.ctypes.data)


def address(cdata: Any) -> int:
    """The address of a cffi pointer (a ``cpSpace *``, ``cpBody *`` or function) as an int."""
    return int(ffi.cast("uintptr_t", cdata))


@cache
def function_table() -> np.ndarray:
    """Addresses of :data:`FUNCTION_NAMES`, ``uint64``, for the compiled loops."""
    return np.array([address(ffi.addressof(lib, name)) for name in FUNCTION_NAMES], dtype=np.uint64)


@intrinsic
def _call_ptr_double(typingctx: Any, fn: Any, ptr: Any, value: Any) -> Any:
    """``fn(ptr, value)`` for a C function ``void f(T *, double)``."""
    sig = types.void(types.uint64, types.uint64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(ir.VoidType(), [_VOID_P, _DOUBLE])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], _VOID_P), args[2]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_ptr_vect(typingctx: Any, fn: Any, ptr: Any, x: Any, y: Any) -> Any:
    """``fn(ptr, cpv(x, y))`` for a C function ``void f(T *, cpVect)``."""
    sig = types.void(types.uint64, types.uint64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(ir.VoidType(), [_VOID_P, _VECT])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        vect = builder.insert_value(ir.Constant(_VECT, ir.Undefined), args[2], 0)
        vect = builder.insert_value(vect, args[3], 1)
        builder.call(f, [builder.inttoptr(args[1], _VOID_P), vect])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_ptr_ptr(typingctx: Any, fn: Any, a: Any, b: Any) -> Any:
    """``fn(a, b)`` for a C function ``void f(S *, T *)``."""
    sig = types.void(types.uint64, types.uint64, types.uint64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(ir.VoidType(), [_VOID_P, _VOID_P])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], _VOID_P), builder.inttoptr(args[2], _VOID_P)])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_get_double(typingctx: Any, fn: Any, ptr: Any) -> Any:
    """``fn(ptr)`` for a C function ``double f(const T *)``."""
    sig = types.float64(types.uint64, types.uint64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(_DOUBLE, [_VOID_P])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        return builder.call(f, [builder.inttoptr(args[1], _VOID_P)])

    return sig, codegen


@intrinsic
def _call_get_vect(typingctx: Any, fn: Any, ptr: Any) -> Any:
    """``fn(ptr)`` as ``(x, y)`` for a C function ``cpVect f(const T *)``."""
    sig = types.UniTuple(types.float64, 2)(types.uint64, types.uint64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(_VECT, [_VOID_P])
        f = builder.inttoptr(args[0], fnty.as_pointer())
        vect = builder.call(f, [builder.inttoptr(args[1], _VOID_P)])
        x = builder.extract_value(vect, 0)
        y = builder.extract_value(vect, 1)
        return context.make_tuple(builder, signature.return_type, [x, y])

    return sig, codegen


# Typed for callers (mypy sees the intrinsics' typing signature otherwise); numba needs
# the intrinsic objects themselves, which these names are.
call_ptr_double = cast(Callable[[int, int, float], None], _call_ptr_double)
call_ptr_vect = cast(Callable[[int, int, float, float], None], _call_ptr_vect)
call_ptr_ptr = cast(Callable[[int, int, int], None], _call_ptr_ptr)
call_get_double = cast(Callable[[int, int], float], _call_get_double)
call_get_vect = cast(Callable[[int, int], tuple[float, float]], _call_get_vect)


@njit(cache=True)
def _exercise(
    table: np.ndarray, space: int, body: int, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Every call once, for :func:`native_calls_work`."""
    call_ptr_vect(table[SET_VELOCITY], body, 0.125, -0.375)
    call_ptr_double(table[SET_ANGULAR_VELOCITY], body, 0.75)
    out[0] = call_get_double(table[GET_ANGLE], body)
    out[1], out[2] = call_get_vect(table[GET_POSITION], body)
    out[3], out[4] = call_get_vect(table[GET_VELOCITY], body)
    out[5] = call_get_double(table[GET_ANGULAR_VELOCITY], body)
    call_ptr_double(table[SPACE_STEP], space, 0.5)
    out[6], out[7] = call_get_vect(table[GET_POSITION], body)
    out[8] = call_get_double(table[GET_ANGLE], body)
    call_ptr_vect(table[SET_POSITION], body, 4.0, 5.0)
    call_ptr_ptr(table[REINDEX_BODY], space, body)
    out[9], out[10] = call_get_vect(table[GET_POSITION], body)


@cache
def native_calls_work() -> bool:
    """Whether the compiled calls agree with pymunk's accessors on this platform (cached).

    Only tried on the ABIs the intrinsics are written for (System V x86-64, AArch64).
    """
    if sys.platform == "win32" or platform.machine().lower() not in (
        "x86_64",
        "amd64",
        "aarch64",
        "arm64",
    ):
        return False
    space = pymunk.Space()
    body = pymunk.Body(2.0, 3.0)
    body.position = (1.5, -2.25)
    body.angle = 0.3
    space.add(body, pymunk.Circle(body, 0.1))
    out = np.zeros(11)
    try:
        _exercise(function_table(), address(space._space), address(body._body), out)
    except Exception:  # pragma: no cover - a numba or LLVM that refuses the intrinsics
        return False
    expected = (0.3, 1.5, -2.25, 0.125, -0.375, 0.75)
    return bool(
        out[:6].tolist() == list(expected)
        and math.isclose(out[6], 1.5 + 0.5 * 0.125)
        and math.isclose(out[7], -2.25 - 0.5 * 0.375)
        and out[8] == body.angle
        and tuple(body.velocity) == (0.125, -0.375)
        and out[9:].tolist() == [4.0, 5.0] == list(body.position)
    )
