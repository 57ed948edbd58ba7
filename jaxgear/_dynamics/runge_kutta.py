"""Tsitouras' 5(4) Runge–Kutta with its stages written out: a diffrax solver for large states.

`diffrax.Tsit5` runs its seven stages in an inner while loop with a stage
buffer; on the CPU, with the periodic solve's stacked state (tens of
thousands of numbers), that loop costs per step in proportion to the state,
not to the field (measured in `benchmarks/README.md`). `StagedTsit5` is the
same method
(diffrax's own Tsit5 Butcher tableau, FSAL, Tsit5's 5th-order dense output)
with the stages unrolled in Python, so XLA sees straight-line code. On a
fixed step grid it gives Tsit5's numbers to rounding; it has no error
control of its own (`y_error` is Tsit5's embedded estimate, for a controller
that wants it).

`SecondOrderTsit5` is the same method for a state `(x, v)` with `x' = v`,
its position stages formed from the stage accelerations (Runge–Kutta–Nyström
form), for the periodic solve's maps; a third part `q` with `q' = g(t, x, v)`,
not read by the field (a running integral), is summed with the method's
weights and nothing else. Its dense output (`SecondOrderInterpolation`) is
Tsit5's, written in the stage accelerations too.

Reference: Ch. Tsitouras, Runge–Kutta pairs of order 5(4) satisfying only
the first column simplifying assumption, Comput. Math. Appl. 62 (2011) 770.
"""

from typing import ClassVar

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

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


def _nystrom_tableau():
    # Tsit5 applied to x' = v, v' = a(t, x, v) with the x stages written in
    # the stage accelerations: with A the 7 x 7 strictly lower stage matrix,
    #   v_i = v0 + h (A f)_i,   x_i = x0 + h (A 1)_i v0 + h^2 (A^2 f)_i,
    # algebraically the same method (x_i = x0 + h (A v)_i).
    a = np.zeros((7, 7))
    for i, row in enumerate(_TABLEAU.a_lower):
        a[i + 1, : i + 1] = np.asarray(row, dtype=float)
    e = np.asarray(_TABLEAU.b_error, dtype=float)
    return a, a.sum(axis=1), a @ a, e, e @ a


def _tsit5_weights(theta):
    # Tsit5's dense-output weights b_i(theta), y(theta) = y0 + sum_i b_i(theta) k_i: diffrax's own
    # Tsit5 interpolation read on the identity (k_i = e_i).
    dtype = jnp.result_type(theta)
    eye = jnp.eye(7, dtype=dtype)
    interp = diffrax.Tsit5.interpolation_cls(t0=0.0, t1=1.0, y0=jnp.zeros(7, dtype=dtype), y1=None, k=eye)
    return interp.evaluate(theta)


class SecondOrderInterpolation(diffrax.AbstractLocalInterpolation):
    """Tsit5's dense output on `(x, v)` or `(x, v, q)`, written in the stage accelerations.

    With $v_i = v_0 + h\\sum_j a_{ij} f_j$, Tsit5's $x(\\theta) = x_0 + h\\sum_i
    b_i(\\theta) v_i$ is $x_0 + h B(\\theta) v_0 + h^2 \\sum_j (b(\\theta) A)_j f_j$,
    $B = \\sum_i b_i$: the stage velocities are not kept (nor stacked) for it.
    """

    t0: jax.Array
    t1: jax.Array
    y0: tuple
    h: jax.Array
    fs: tuple
    gs: tuple

    def __init__(self, *, t0, t1, y0, y1, h, fs, gs):
        del y1
        self.t0, self.t1, self.y0, self.h, self.fs, self.gs = t0, t1, y0, h, fs, gs

    def evaluate(self, t0, t1=None, left=True):
        del left
        if t1 is not None:
            a, b = self.evaluate(t0), self.evaluate(t1)
            return jax.tree_util.tree_map(lambda u, w: w - u, a, b)
        b = _tsit5_weights((t0 - self.t0) / (self.t1 - self.t0))
        a = jnp.asarray(_nystrom_tableau()[0], dtype=b.dtype)
        ba = b @ a
        x0, v0 = self.y0[:2]
        h = self.h

        def weighted(y, coeffs, fs, scale):
            def leaf(y, *ff):
                acc = y
                for i, f in enumerate(ff):
                    acc = acc + (scale * coeffs[i]) * f
                return acc

            return jax.tree_util.tree_map(leaf, y, *fs)

        x = weighted(x0, ba, self.fs, h * h)
        x = jax.tree_util.tree_map(lambda u, w: u + (h * jnp.sum(b)) * w, x, v0)
        v = weighted(v0, b, self.fs, h)
        q = tuple(weighted(self.y0[2:], b, self.gs, h))
        return (x, v, *q)


class SecondOrderTsit5(StagedTsit5):
    """`StagedTsit5` for a state `(x, v)` whose field is `(v, a)`: the x stages from the accelerations.

    The same method, to rounding (Tsit5 written as a Runge–Kutta–Nyström
    scheme), for the periodic solve's large linear states: the position
    stages are formed from the stage accelerations and the start state, so
    the stage velocities are not kept for them (on the CPU, XLA otherwise
    materialised every stage velocity and read them back: a third of the
    elementwise traffic of a step). `y = (x, v)` with `x`, `v` PyTrees of
    the same structure; the field's first output must be `v` itself (it is
    not used).

    `y = (x, v, q)`, the field `(v, a, g)`: `q` is a running integral,
    $q' = g(t, x, v)$, that the field does not read (it is given the step's
    start value at every stage). Only its end is formed, $q_1 = q_0 +
    h\\sum_i b_i g_i$, Tsit5's weights: what Tsit5 on the whole state gives
    it, with none of the stage sums a field that read `q` would need.
    """

    interpolation_cls: ClassVar = SecondOrderInterpolation

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        f_start = jax.lax.cond(made_jump, lambda: terms.vf(t0, y0, args), lambda: solver_state)
        a, rows, a2, e, ea = _nystrom_tableau()
        x0, v0 = y0[:2]
        rest = tuple(y0[2:])  # (q0,) or ()
        h = terms.contr(t0, t1)
        fs, gs, out = [f_start[1]], [f_start[2:]], f_start
        for i in range(1, 7):
            # Stage i: v0 + h sum_k a_ik f_k, x0 + h r_i v0 + h^2 sum_k (a^2)_ik f_k.
            vi = _scaled_sum(v0, h, a[i, :i], fs)
            xi = _second_order_sum(x0, h, [(rows[i], v0)], a2[i, : i - 1], fs[: i - 1])
            out = terms.vf(t0 + float(_TABLEAU.c[i - 1]) * (t1 - t0), (xi, vi, *rest), args)
            fs.append(out[1])
            gs.append(out[2:])
        # Tsit5 is FSAL: its last stage is the step's end (a[6] = b), so (xi, vi) is y1.
        q1 = tuple(_scaled_sum(rest, h, _TABLEAU.b_sol, gs))
        y1 = (xi, vi, *q1)
        zeros = jax.tree_util.tree_map(jnp.zeros_like, x0)
        y_error = (
            _second_order_sum(zeros, h, [(np.sum(e), v0)], ea, fs),
            _scaled_sum(zeros, h, e, fs),
            *_scaled_sum(jax.tree_util.tree_map(jnp.zeros_like, rest), h, e, gs),
        )
        dense = dict(y0=y0, y1=y1, h=h, fs=tuple(fs), gs=tuple(gs))
        return y1, y_error, dense, out, diffrax.RESULTS.successful


def _scaled_sum(y, h, coeffs, fs):
    # y + h sum_k coeffs_k f_k (zero coefficients skipped), leafwise.
    terms = [(float(c), f) for c, f in zip(coeffs, fs) if c != 0.0]

    def leaf(y, *ff):
        acc = None
        for (c, _), f in zip(terms, ff):
            acc = c * f if acc is None else acc + c * f
        return y if acc is None else y + h * acc

    return jax.tree_util.tree_map(leaf, y, *[f for _, f in terms])


def _second_order_sum(y, h, first, coeffs, fs):
    # y + h sum_(c, u) c u + h^2 sum_k coeffs_k f_k, leafwise (`first`: (c, u) pairs).
    out = _scaled_sum(y, h * h, coeffs, fs)
    for c, u in first:
        out = jax.tree_util.tree_map(lambda o, u, c=float(c): o + (h * c) * u, out, u)
    return out
