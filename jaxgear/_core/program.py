"""How jaxgear compiles its programs: `program`, `eqx.filter_jit` with jaxgear's XLA options.

On the CPU, XLA's MLIR fusion emitters (jaxlib 0.10's default) spend
far longer generating code for jaxgear's programs (hundreds of small
fusions: the Runge-Kutta stages, the pair tables, the ring's banded solves)
than its elemental loop emitters, for kernels about as fast: a first
periodic `load_sharing` compiles in about two thirds of the time with the
loop emitters, and warm calls run within about 15 % either way, except
multi-tangent programs (a `jacfwd` over several parameters), which run
slower warm with the option and so keep XLA's defaults
(`program(..., xla_defaults=True)`). `benchmarks/cold_start.py` times every
entry point both ways (docs/benchmarks.md).

So every jaxgear program is compiled with `COMPILER_OPTIONS`
(`xla_cpu_use_fusion_emitters=False`), given to that program alone
(`jax.jit(..., compiler_options=...)`): no global JAX or XLA setting is
touched, and the user's own programs are compiled as XLA chooses. XLA's
defaults are kept:

- where the call is staged into a caller's program: JAX takes compile options
  on the top-level program only. Under a staging trace (the caller's `jax.jit`,
  `lax.map`, `jax.checkpoint`, ...) the defaults are chosen at once (`_staged`);
  under `jax.grad`'s linearisation JAX refuses the options and the same call
  runs with the defaults. Eager `jax.vmap` and `jax.jvp` still dispatch the
  program on its own, with the options;
- off the CPU (the options are the CPU code generator's);
- where the installed jaxlib does not know the options (probed once per
  process by compiling an identity);
- where the environment has `JAXGEAR_XLA_DEFAULTS=1` (read once, at the first
  compiled call).

The two code generators round differently, nothing more: the paper stage's
coefficients agree within 1e-14, a sleeve-thickness derivative within 1e-9
relative (`tests/test_program.py` compares a pair table's program both ways).
"""

import functools
import os
import threading
import warnings
from collections.abc import Callable
from typing import Any, overload

import equinox as eqx
import jax
import numpy as np
from jax.core import Tracer

#: XLA options of every top-level jaxgear program on the CPU.
COMPILER_OPTIONS = {"xla_cpu_use_fusion_emitters": False}

#: Set to 1 to compile jaxgear's programs with XLA's default options.
XLA_DEFAULTS_ENV = "JAXGEAR_XLA_DEFAULTS"


def compiler_options() -> dict[str, Any]:
    """The XLA options jaxgear compiles its own programs with in this process (`{}`: XLA's defaults).

    `jax.jit(f, compiler_options=jaxgear.compiler_options())` gives a program of
    your own that calls jaxgear (a design loss under `jax.jit`, say) the same
    compile-time saving; jaxgear's programs inside it are then compiled as part of it.
    Returns a new dict each call.
    """
    return dict(_compiler_options())


@functools.cache
def _compiler_options() -> dict[str, Any]:
    # Decided once per process, at the first compiled call.
    if os.environ.get(XLA_DEFAULTS_ENV, "") not in ("", "0"):
        return {}
    if jax.default_backend() != "cpu":
        return {}
    try:
        jax.jit(lambda x: x, compiler_options=COMPILER_OPTIONS).lower(np.float32(0.0)).compile()
    except Exception:  # an option this jaxlib does not know: XLA's defaults
        return {}
    return dict(COMPILER_OPTIONS)


def _has_tracer(tree) -> bool:
    """True where a leaf of `tree` is a tracer: the call is under some transformation or trace."""
    return any(isinstance(x, Tracer) for x in jax.tree_util.tree_leaves(tree))


def _staged() -> bool:
    """True under a trace that stages the call into a larger program (`jax.jit`, `lax.map`,
    `lax.scan`, ...): there even a new constant is a tracer. Eager `vmap` and `jvp` do not stage
    (the program is still dispatched on its own); `grad`'s linearisation does, and is caught by
    JAX's refusal of the options instead (`_refused_options`)."""
    return isinstance(jax.numpy.zeros(()), Tracer)


def _refused_options(err: Exception) -> bool:
    # JAX's refusal of compile options on a jit staged into a larger program.
    return isinstance(err, ValueError) and "compiler_options" in str(err)


class Program:
    """A jaxgear function compiled as `eqx.filter_jit` does, with `compiler_options()` where JAX takes them.

    Calls and `lower` go to one of two `eqx.filter_jit` wrappers of the same
    function, with and without the options; each keeps its own compiled programs.
    `xla_defaults=True`: always XLA's defaults (a program that runs measurably
    slower with the options).
    """

    def __init__(self, fun, *, xla_defaults: bool = False, **jit_kwargs):
        functools.update_wrapper(self, fun)
        self._fun = fun
        self._xla_defaults = xla_defaults
        self._jit_kwargs = jit_kwargs
        self._default = eqx.filter_jit(fun, **jit_kwargs)
        self._tuned = None

    def _jit(self, args=(), kwargs=None):
        if self._xla_defaults:
            return self._default
        options = _compiler_options()
        if not options or _staged():
            return self._default
        if self._tuned is None:
            # eqx.filter_jit passes unknown keywords on to jax.jit (its overloads do not list them).
            self._tuned = eqx.filter_jit(self._fun, compiler_options=options, **self._jit_kwargs)  # pyright: ignore[reportCallIssue]
        return self._tuned

    def __call__(self, *args, **kwargs):
        __tracebackhide__ = True
        jitted = self._jit(args, kwargs)
        threads = getattr(_AHEAD, "threads", None)
        if threads is not None and not _staged():  # `compile_ahead`'s first pass
            try:
                return _lower_ahead(jitted, args, kwargs, threads)
            except ValueError as err:
                if jitted is self._default or not _refused_options(err):
                    raise
                return _lower_ahead(self._default, args, kwargs, threads)
        try:
            return jitted(*args, **kwargs)
        except ValueError as err:
            if jitted is self._default or not _refused_options(err):
                raise
        return self._default(*args, **kwargs)  # inside a caller's trace, with concrete arguments

    def lower(self, *args, **kwargs):
        return self._jit(args, kwargs).lower(*args, **kwargs)

    def executable(self, *args):
        """The program compiled ahead of time for `args`: a callable that never traces nor compiles."""
        return self.lower(*args).compile()


@overload
def program(fun: Callable, *, xla_defaults: bool = False, **jit_kwargs) -> Program: ...


@overload
def program(
    fun: None = None, *, xla_defaults: bool = False, **jit_kwargs
) -> Callable[[Callable], Program]: ...


def program(fun: Callable | None = None, *, xla_defaults: bool = False, **jit_kwargs) -> Any:
    """Decorator: `fun` as a `Program` (`eqx.filter_jit` with jaxgear's XLA options); keywords as `eqx.filter_jit`'s."""
    if fun is None:
        return functools.partial(program, xla_defaults=xla_defaults, **jit_kwargs)
    return Program(fun, xla_defaults=xla_defaults, **jit_kwargs)


# While `compile_ahead` runs its function the first time: every program run on its own is
# lowered here, its XLA compilation started in a thread, and zeros of its outputs' shapes
# returned in place of its values.
_AHEAD = threading.local()


def lowering_ahead() -> bool:
    """True while `compile_ahead`'s first pass runs: programs return zeros in place of their values."""
    return getattr(_AHEAD, "threads", None) is not None


# Signatures (tree structure, shapes and dtypes) of the arguments `compile_ahead` has seen.
_SEEN: set = set()


def _signature(key) -> tuple:
    leaves, treedef = jax.tree_util.tree_flatten(key)
    return treedef, tuple((np.shape(x), np.dtype(x.dtype)) if eqx.is_array(x) else x for x in leaves)


def _zeros(shape, dtype, weak_type: bool):
    # Zeros of an output's shape, dtype and weak type (a weakly typed input is another signature).
    if weak_type:
        kind = np.dtype(dtype).kind
        weak = jax.numpy.asarray({"f": 0.0, "c": 0j, "i": 0, "u": 0}.get(kind, False))
        if weak.dtype == dtype:
            return jax.numpy.broadcast_to(weak, shape)
    return jax.numpy.zeros(shape, dtype)


def _output_zeros(lowered):
    """Zeros in the place of a lowered `eqx.filter_jit` program's outputs, with their weak types.

    JAX's public `Lowered.out_info` drops the weak types, and a strongly typed zero where the
    program gives a weakly typed value makes the next program's first-pass signature another
    than its real one (measured: two more compilations and a first forward sensitivity twice
    as long); so the weak types are read from the lowering's own output avals, and where that
    ever fails, the public shapes are used without them.
    """
    stage = lowered.lowered
    try:
        avals = stage._lowering.compile_args["global_out_avals"]
        out = stage.out_tree.unflatten([_zeros(a.shape, a.dtype, a.weak_type) for a in avals])
    except Exception:  # noqa: BLE001 - another JAX: the shapes without weak types
        out = jax.tree_util.tree_map(lambda a: _zeros(a.shape, a.dtype, False), stage.out_info)
    return lowered.postprocess(out)


def _compile_in_thread(lowered) -> tuple[threading.Thread, dict[str, Any]]:
    """`lowered.compile()` started in a thread of its own: the thread, and where its
    `"executable"` (or the `"error"` it raised) will be once the thread has ended."""
    done: dict[str, Any] = {}

    def compile_it():
        try:
            done["executable"] = lowered.compile()
        except Exception as err:  # noqa: BLE001 - the caller decides what to do with it
            done["error"] = err

    thread = threading.Thread(target=compile_it, name="jaxgear-compile", daemon=True)
    thread.start()
    return thread, done


def _lower_ahead(jitted, args, kwargs, threads: list):
    lowered = jitted.lower(*args, **kwargs)
    thread, _ = _compile_in_thread(lowered)  # an error: the call compiles it again and reports it
    threads.append(thread)
    return _output_zeros(lowered)


def compile_ahead(fn: Callable[[], Any], key) -> Any:
    """`fn()`, whose programs, on the first call of `key`'s signature, compile side by side.

    `fn` calls several programs one after another (the stiffness tables,
    then the periodic solve), each compiled on its first call. The first
    time `key` (a pytree: the arguments that fix the programs' signatures)
    is seen, run on its own (no trace stages it into a larger program),
    `fn` runs twice: once with every program lowered here (traced and
    lowered in Python, one after another) and its XLA compilation started
    in a thread of its own, zeros of its outputs' shapes standing in for
    its values; then, when they have all compiled, for real, each program
    from JAX's caches. XLA's compilation releases Python's lock, so the
    programs compile side by side and beside the next one's tracing. The
    values are the same programs' either way. Should the first pass fail
    (a check on the zeros, say), `fn` just runs.

    It shortens a first periodic `load_sharing` by about a tenth
    (docs/benchmarks.md, cold start).
    """
    if _staged() or _has_tracer(key):
        return fn()  # staged into a caller's program, or under a transformation of these values
    signature = _signature(key)
    try:
        seen = signature in _SEEN
    except TypeError:  # a static leaf that cannot be hashed: no signature to remember
        return fn()
    if getattr(_AHEAD, "threads", None) is not None:
        # Inside another's first pass (`load_sharing` around a solve's): `fn`'s programs
        # compile there, so this signature's first call is done with too.
        _SEEN.add(signature)
        return fn()
    if not seen:
        _AHEAD.threads = threads = []
        try:
            with warnings.catch_warnings():  # the run on zeros warns of nothing
                warnings.simplefilter("ignore")
                fn()
        except Exception:  # noqa: BLE001 - the real run below reports whatever it was
            pass
        finally:
            _AHEAD.threads = None
            for thread in threads:
                thread.join()
        _SEEN.add(signature)
    return fn()


class Chain:
    """Two programs as one: `last(*args, place(first(*args)))`, compiled side by side.

    `first`'s outputs (the stiffness tables of a chunk of designs, say) are
    `last`'s final argument; `place` puts them where `last` takes them (the
    chunk's sharding; default as they come). Like a `Program` to
    `chunks.run_chunks`: a call, whose first call compiles the two side by
    side (`compile_ahead`), and `executable(*args)`, both compiled ahead of
    time side by side: `first` is lowered and its XLA compilation started in
    a thread while `last` is traced, lowered on zeros of `first`'s outputs and
    compiled here.
    """

    def __init__(self, first: Program, last: Program, place: Callable[[Any], Any] | None = None):
        self.first, self.last = first, last
        self.place = place if place is not None else (lambda x: x)

    def __call__(self, *args):
        return compile_ahead(lambda: self.last(*args, self.place(self.first(*args))), args)

    def executable(self, *args):
        lowered = self.first.lower(*args)
        thread, done = _compile_in_thread(lowered)
        try:
            last = self.last.executable(*args, self.place(_output_zeros(lowered)))
        finally:
            thread.join()
        if "error" in done:
            raise done["error"]
        first, place = done["executable"], self.place
        return lambda *a: last(*a, place(first(*a)))
