"""`paper`: the paper's Table II beside ours."""

import functools

import jaxgear as jg

from ._common import Output, as_floats, progress_line, to_mm


def paper_report(out: Output, ring_model: str) -> dict:

    progress_line("Table II: the load-sharing coefficients at t = 6 and 9 mm")
    print()
    table = jg.paper_table(functools.partial(jg.paper_system, ring_model=ring_model))
    print(table.format())
    print(
        f"(ring structure: the {ring_model} model; docs/validation.md F has this table for both ring models)"
    )
    d_ext = table.external[1] - table.external[0]
    d_int = table.internal[1] - table.internal[0]
    rise = "both coefficients rise, as the paper states" if min(d_ext, d_int) > 0 else "the coefficients move"
    more = "internal" if abs(d_int) > abs(d_ext) else "external"
    like = "as in Table II" if more == "internal" else "unlike Table II"
    print(
        f"From t = 6 to 9 mm {rise} (external {d_ext:+.5f}, internal {d_int:+.5f}: in our model the "
        f"{more} moves more, {like}). The sun and ring mesh of a planet carry the same mean load (planet "
        "torque balance), so the mean-based coefficients of both meshes coincide; their max-based values "
        "differ only by the meshes' dynamic fluctuation, so which one is larger and which moves more is a "
        "result of the error model and the ring model, not a law."
    )
    out.path("table_ii.txt").write_text(table.format() + "\n")
    return {
        "sleeve_thickness_mm": [to_mm(t) for t in table.thickness],
        "external": as_floats(table.external),
        "internal": as_floats(table.internal),
    }
