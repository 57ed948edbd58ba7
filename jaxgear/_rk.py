"""Tsitouras' 5(4) Runge–Kutta with its stages written out: a diffrax solver for large states.

`diffrax.Tsit5` runs its seven stages in an inner while loop with a stage
buffer. On the CPU, with the periodic solve's stacked state (~40 000
numbers), that loop cost 2.2 ms a step with a vector field that does
nothing, against 0.05 ms for a 1,400-number state (diffrax 0.7.2, 2-core
CPU): a cost that grows with the state, not with the field. `StagedTsit5`
is the same method
(diffrax's own Tsit5 Butcher tableau, FSAL, Tsit5's 5th-order dense output)
with the stages unrolled in Python, so XLA sees straight-line code. On a
fixed step grid it gives Tsit5's numbers to rounding; it has no error
control of its own (`y_error` is Tsit5's embedded estimate, for a controller
that wants it).

Reference: Ch. Tsitouras, Runge–Kutta pairs of order 5(4) satisfying only
the first column simplifying assumption, Comput. Math. Appl. 62 (2011) 770.
"""

from typing import ClassVar

import diffrax
import jax
import jax.numpy as jnp

_TABLEAU = diffrax.Tsit5.tableau


def _combine(y0, coeffs, ks):
    terms = [(float(a), k) for a, k in zip(coeffs, ks) if a != 0.0]

    def leaf(y, *kk):
        out = y
        for (a, _), k in zip(terms, kk):
            out = out + a * k
        return out

    return jax.tree_util.tree_map(leaf, y0, *[k for _, k in terms])


class StagedTsit5(diffrax.AbstractSolver):
    """Tsit5 (5th order, 7 stages, FSAL) with unrolled stages; any PyTree of arrays as state.

    Use it like `diffrax.Tsit5()`, e.g. `simulate(system, solver=StagedTsit5())`.
    """

    term_structure: ClassVar = diffrax.AbstractTerm
    interpolation_cls: ClassVar = diffrax.Tsit5.interpolation_cls

    def order(self, terms):
        return 5

    def error_order(self, terms):
        return 4

    def init(self, terms, t0, t1, y0, args):
        return terms.vf(t0, y0, args)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        f0 = jax.lax.cond(made_jump, lambda: terms.vf(t0, y0, args), lambda: solver_state)
        control = terms.contr(t0, t1)
        h = t1 - t0
        ks = [terms.prod(f0, control)]
        f1 = f0
        for c, a in zip(_TABLEAU.c, _TABLEAU.a_lower):
            yi = _combine(y0, a, ks)
            f1 = terms.vf(t0 + float(c) * h, yi, args)
            ks.append(terms.prod(f1, control))
        y1 = _combine(y0, _TABLEAU.b_sol, ks)
        y_error = _combine(jax.tree_util.tree_map(jnp.zeros_like, y0), _TABLEAU.b_error, ks)
        # FSAL: the last stage is evaluated at (t1, y1), so f1 starts the next step.
        dense_info = dict(y0=y0, y1=y1, k=jax.tree_util.tree_map(lambda *k: jnp.stack(k), *ks))
        return y1, y_error, dense_info, f1, diffrax.RESULTS.successful

    def func(self, terms, t0, y0, args):
        return terms.vf(t0, y0, args)


__all__ = ["StagedTsit5"]
