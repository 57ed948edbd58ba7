"""jaxgear's compiled programs and their XLA options (`jaxgear/_core/program.py`)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._analysis import sensitivity
from jaxgear._core import program as P
from jaxgear._dynamics.simulate import SolveOptions, solve_plan


@pytest.fixture
def fresh_options():
    # The options are decided once per process; each test here decides them again.
    P._compiler_options.cache_clear()
    yield
    P._compiler_options.cache_clear()


def _toy():
    return P.program(lambda x: jnp.sin(x) * x)


def test_options_on_the_cpu(fresh_options):
    # This jaxlib (CI's and the pinned range's) knows the option; on the CPU it is used.
    assert jax.default_backend() == "cpu"
    assert P.compiler_options() == P.COMPILER_OPTIONS


def test_environment_keeps_xla_defaults(fresh_options, monkeypatch):
    monkeypatch.setenv(P.XLA_DEFAULTS_ENV, "1")
    assert P.compiler_options() == {}
    f = _toy()
    assert float(f(0.5)) == pytest.approx(np.sin(0.5) * 0.5, rel=1e-15)
    assert f._tuned is None  # never built


def test_unknown_option_falls_back_to_xla_defaults(fresh_options, monkeypatch):
    # A jaxlib without the option: the probe's compile fails, and every program uses XLA's defaults.
    monkeypatch.setattr(P, "COMPILER_OPTIONS", {"xla_cpu_no_such_option": False})
    assert P.compiler_options() == {}
    assert float(_toy()(0.5)) == pytest.approx(np.sin(0.5) * 0.5, rel=1e-15)


TUNED, DEFAULTS, REFUSED = "tuned", "defaults", "refused"


@pytest.mark.parametrize(
    ("name", "call", "runs"),
    [
        ("eager", lambda f: f(0.7), TUNED),
        ("vmap", lambda f: jax.vmap(f)(jnp.full(3, 0.7))[0], TUNED),
        ("jvp", lambda f: jax.jvp(f, (0.7,), (1.0,))[0], TUNED),
        ("jit", lambda f: jax.jit(f)(0.7), DEFAULTS),
        ("grad", lambda f: jax.grad(f)(0.7), REFUSED),
        ("jacrev", lambda f: jax.jacrev(f)(jnp.full(2, 0.7))[0, 0], REFUSED),
        ("jit of grad", lambda f: jax.jit(jax.grad(f))(0.7), DEFAULTS),
        ("vmap of grad", lambda f: jax.vmap(jax.grad(f))(jnp.full(2, 0.7))[0], REFUSED),
        ("lax.map", lambda f: jax.lax.map(f, jnp.full(2, 0.7))[0], DEFAULTS),
        ("checkpoint", lambda f: jax.grad(jax.checkpoint(f))(0.7), DEFAULTS),
    ],
)
def test_options_only_where_jax_takes_them(fresh_options, name, call, runs):
    # JAX accepts compile options on a top-level program only (a staged one raises
    # ValueError). Under a staging trace (jit, lax.map) the program takes XLA's defaults at
    # once (checkpoint stages too); eager vmap and jvp still dispatch it on its own, with the
    # options; under grad's linearisation JAX refuses them, and the same call runs with the
    # defaults.
    f = _toy()
    chosen, ran_default = [], []
    pick, default = f._jit, f._default

    def spy(*a):
        jitted = pick(*a)
        chosen.append(jitted is f._tuned)
        return jitted

    def counted(*a, **k):
        ran_default.append(True)
        return default(*a, **k)

    f._jit = spy
    f._default = counted
    plain = lambda x: jnp.sin(x) * x  # noqa: E731
    expected = {
        "grad": jax.grad(plain)(0.7),
        "jacrev": jax.grad(plain)(0.7),
        "jit of grad": jax.grad(plain)(0.7),
        "vmap of grad": jax.grad(plain)(0.7),
        "checkpoint": jax.grad(plain)(0.7),
    }.get(name, plain(0.7))
    assert float(call(f)) == pytest.approx(float(expected), rel=1e-14)
    assert chosen, name
    if runs == TUNED:
        assert all(chosen) and not ran_default, (name, chosen, ran_default)
    elif runs == DEFAULTS:
        assert not any(chosen), (name, chosen)
    else:
        assert all(chosen) and ran_default, (name, chosen, ran_default)


def test_concrete_arguments_inside_a_callers_trace_run_with_the_defaults(fresh_options):
    # No tracer among the arguments, but a caller's jit traces the call: JAX refuses the
    # options, and the program runs staged into the caller's, with XLA's defaults.
    f = _toy()
    assert float(jax.jit(lambda: f(0.7))()) == pytest.approx(np.sin(0.7) * 0.7, rel=1e-14)
    assert float(jax.jit(lambda x: f(0.7) + x)(1.0)) == pytest.approx(np.sin(0.7) * 0.7 + 1.0, rel=1e-14)


def test_a_jaxgear_program_gives_the_same_numbers_either_way(fresh_options, monkeypatch, paper):
    # The ring mesh's stiffness over the cycle on a rigid ring (its pair table's program, ~1 s
    # to compile; the solid ring's solve would add ~3 s in each of the three ways): the two
    # code generators agree to rounding.
    def stiffness(system):
        return jg.mesh_stiffness(system, "ring", n=64, rigid_ring=True).stiffness

    tuned = np.asarray(stiffness(paper))
    # In a program of the user's own with jaxgear's options (the README's advice), jaxgear's
    # programs inside are compiled as part of it.
    inside = np.asarray(eqx.filter_jit(stiffness, compiler_options=jg.compiler_options())(paper))
    np.testing.assert_allclose(inside, tuned, rtol=1e-13, atol=0)
    jax.clear_caches()
    P._compiler_options.cache_clear()
    monkeypatch.setenv(P.XLA_DEFAULTS_ENV, "1")
    default = np.asarray(stiffness(paper))
    np.testing.assert_allclose(tuned, default, rtol=1e-13, atol=0)
    assert not np.array_equal(tuned, np.zeros_like(tuned))


def test_a_program_may_keep_xla_defaults(fresh_options):
    # `sensitivity` with several tangents runs faster warm with XLA's defaults (program.py).
    f = P.program(lambda x: jnp.sin(x) * x, xla_defaults=True)
    assert float(f(0.5)) == pytest.approx(np.sin(0.5) * 0.5, rel=1e-15)
    assert f._tuned is None and P.compiler_options() == P.COMPILER_OPTIONS
    assert sensitivity._solve_tangents._xla_defaults and sensitivity._reverse_jacobian._xla_defaults
    assert not sensitivity._tables_tangent._xla_defaults and not sensitivity._solve_tangent._xla_defaults


class _CompileLog:
    """Counts JAX's "Finished XLA compilation of jit(NAME)" log lines (`jax_log_compiles`)."""

    def __init__(self):
        import logging

        self.names: list[str] = []
        self.handler = logging.Handler()
        self.handler.emit = self._emit  # type: ignore[method-assign]

    def _emit(self, record):
        message = record.getMessage()
        if message.startswith("Finished XLA compilation of jit("):
            self.names.append(message.split("jit(")[1].split(")")[0])

    def __enter__(self):
        import logging

        logging.getLogger("jax").addHandler(self.handler)
        self._flag = jax.config.jax_log_compiles
        jax.config.update("jax_log_compiles", True)
        return self

    def __exit__(self, *exc):
        import logging

        jax.config.update("jax_log_compiles", self._flag)
        logging.getLogger("jax").removeHandler(self.handler)


def test_compile_ahead_compiles_each_program_once_and_gives_the_run():
    # The first pass lowers both programs (the second on zeros of the first's output shapes)
    # and compiles them in threads; the real run then compiles nothing more.
    first = P.program(lambda x: {"y": jnp.cos(x) + 1.0, "scale": jnp.asarray(2.0)})
    second = P.program(lambda x, t: t["y"] * x * t["scale"])
    x = jnp.linspace(0.0, 1.0, 7)

    def fn():
        return second(x, first(x))

    P.compiler_options()  # decided (its probe compiled) before the count
    with _CompileLog() as log:
        got = P.compile_ahead(fn, (x,))
        again = P.compile_ahead(fn, (x,))
    np.testing.assert_allclose(
        np.asarray(got), (np.cos(np.linspace(0, 1, 7)) + 1) * np.linspace(0, 1, 7) * 2, rtol=1e-15
    )
    np.testing.assert_array_equal(np.asarray(again), np.asarray(got))
    assert log.names.count("<lambda>") == 2, log.names  # one each, not again for the real run


def test_compile_ahead_falls_back_when_the_first_pass_fails():
    calls = []

    def fn():
        calls.append(len(calls))
        if len(calls) == 1:
            raise ValueError("a check the zeros fail")
        return 3.0

    assert P.compile_ahead(fn, ("fallback", 1)) == 3.0
    assert calls == [0, 1]
    with pytest.raises(ValueError, match="boom"):  # the real run's error is the caller's
        P.compile_ahead(lambda: (_ for _ in ()).throw(ValueError("boom")), ("fallback", 2))


@pytest.mark.slow  # ~14 s: a new periodic program's compile
def test_first_periodic_solve_compiles_its_program_once():
    # The periodic solve's first call (a signature not compiled before: 3 saves a period)
    # compiles `_periodic` once, in the first pass, not again when it runs.
    system = jg.paper_system()
    with _CompileLog() as log:
        ls = jg.load_sharing(system, method=jg.Periodic(saves_per_period=3))
    assert log.names.count("_periodic") == 1, log.names
    # The coefficients' program compiled beside it (`load_sharing`'s first pass holds the
    # solve's), and the solve's own signature counts as seen: `simulate` compiles nothing more.
    assert log.names.count("coefficients") <= 1, log.names
    assert bool(ls.status == jg.STATUS.successful)
    with _CompileLog() as again:
        sim = jg.simulate(system, method=jg.Periodic(saves_per_period=3))
    assert "_periodic" not in again.names
    assert (
        P._signature((system, solve_plan(system, SolveOptions(jg.Periodic(saves_per_period=3)))[1]))
        in P._SEEN
    )
    assert float(jg.coefficients(sim).internal) == float(ls.internal)


def test_a_chain_runs_and_compiles_as_its_two_programs():
    # `Chain(first, last, place)`: last(*args, place(first(*args))), by a call (its first call
    # compiles both in `compile_ahead`'s first pass) and by `executable` (both compiled ahead,
    # side by side, then run without tracing), the same numbers either way.
    first = P.program(lambda x, k: (jnp.cos(x) * k, jnp.asarray(3.0)))
    last = P.program(lambda x, k, t: t[0] * x + t[1] + k)
    chain = P.Chain(first, last, place=lambda t: (t[0] + 1.0, t[1]))
    x = jnp.linspace(0.0, 1.0, 5)
    expected = (np.cos(np.linspace(0, 1, 5)) * 2.0 + 1.0) * np.linspace(0, 1, 5) + 3.0 + 2.0
    P.compiler_options()
    with _CompileLog() as log:
        called = chain(x, 2.0)
        run = chain.executable(x, 2.0)
        ahead = run(x, 2.0)
        again = run(x + 0.5, 2.0)  # the executables take any values of the same shapes
    np.testing.assert_allclose(np.asarray(called), expected, rtol=1e-15)
    np.testing.assert_array_equal(np.asarray(ahead), np.asarray(called))
    x2 = np.linspace(0, 1, 5) + 0.5
    np.testing.assert_allclose(np.asarray(again), (np.cos(x2) * 2.0 + 1.0) * x2 + 5.0, rtol=1e-15)
    assert log.names.count("<lambda>") == 2, log.names  # each once: the executable reuses them
    broken = P.Chain(P.program(lambda x: x[10]), last)  # an out-of-range index: a lowering error
    with pytest.raises(Exception):
        broken.executable(x)
