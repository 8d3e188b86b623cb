"""The constraint Jacobian and Lagrangian Hessian of a sampled NLP, assembled from one sample's.

In the OP3 BSB NLP (`problems.op3_bsb`) every constraint sample imposes the same rows on its own
lifted vector w_k (coordinates, rates, accelerations and contact split at t_k), which is linear in the
decision vector x. CasADi's own derivatives of the expanded NLP are one straight-line program (4
million instructions for the Hessian) that its virtual machine runs in 20 ms per IPOPT iteration and
that is too long to compile. Here one sample's derivatives are built once per kind of sample,
compiled (`native`), mapped over the samples, and scattered into place by the constant linear map
dw_k/dx; the other rows (boundary conditions, linear rows) keep CasADi's derivatives. The result is
the same matrices (same sparsity, values to rounding), which IPOPT takes through nlpsol's `jac_g`
and `hess_lag` options.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from bsb_explorer import native


def derivatives(nlp: dict, w: ca.SX, rows_at: list[list[int]], kinds: list[int], rows: list[ca.Function],
                name: str) -> dict[str, ca.Function]:
    """nlpsol's `jac_g` and `hess_lag` for the SX NLP `nlp` (x, p, f, g), whose rows g[rows_at[k]] are
    `rows[kinds[k]](w[:, k], p)`, with `w` an expression linear in x (one column per sample)."""
    x, p, g, f = nlp["x"], nlp["p"], nlp["g"], nlp["f"]
    nw = w.shape[0]
    dw = ca.jacobian(ca.vec(w), x)
    if ca.depends_on(dw, x):
        raise ValueError("the samples' vectors must be linear in x")
    dw = ca.evalf(dw)
    place = [dw[k * nw:(k + 1) * nw, :] for k in range(w.shape[1])]

    ws, ps = ca.SX.sym("w", nw), ca.SX.sym("p", p.numel())
    kinds_built = []
    for i, function in enumerate(rows):
        r = function(ws, ps)
        lam = ca.SX.sym("lam", r.numel())
        jac = ca.jacobian(r, ws)
        hess = ca.triu(ca.hessian(ca.dot(lam, r), ws)[0])
        kinds_built.append({
            "n": r.numel(), "jac_sp": jac.sparsity(), "hess_sp": hess.sparsity(),
            "jac": ca.Function(f"{name}_jac{i}", [ws, ps], [ca.vertcat(*jac.nonzeros())]),
            "hess": ca.Function(f"{name}_hess{i}", [ws, ps, lam], [ca.vertcat(*hess.nonzeros())]),
        })
    fast = native.compiled([fn for kind in kinds_built for fn in (kind["jac"], kind["hess"])], name)
    for i, kind in enumerate(kinds_built):
        kind["jac"], kind["hess"] = fast[2 * i], fast[2 * i + 1]
    columns = [[k for k, kind in enumerate(kinds) if kind == i] for i in range(len(rows))]

    sampled = np.zeros(g.numel(), dtype=bool)
    for k, at in enumerate(rows_at):
        if len(at) != kinds_built[kinds[k]]["n"]:
            raise ValueError(f"sample {k}: {len(at)} rows, its function has {kinds_built[kinds[k]]['n']}")
        sampled[at] = True
    rest = [int(i) for i in np.flatnonzero(~sampled)]

    # the assembly: placeholders for the samples' nonzeros, one matrix (nonzeros x samples) per kind
    holders_j = [ca.SX.sym(f"j{i}", kind["jac_sp"].nnz(), len(columns[i])) for i, kind in enumerate(kinds_built)]
    holders_h = [ca.SX.sym(f"h{i}", kind["hess_sp"].nnz(), len(columns[i])) for i, kind in enumerate(kinds_built)]
    slot = [(kinds[k], columns[kinds[k]].index(k)) for k in range(len(rows_at))]
    blocks, order = [ca.jacobian(g[rest], x)], list(rest)
    for k, (i, j) in enumerate(slot):
        blocks.append(ca.mtimes(ca.SX(kinds_built[i]["jac_sp"], holders_j[i][:, j]), place[k]))
        order += list(rows_at[k])
    jacobian = ca.vertcat(*blocks)[[int(r) for r in np.argsort(order)], :]  # rows back in g's order
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.numel())
    hess = ca.hessian(lam_f * f + ca.dot(lam_g[rest], g[rest]), x)[0]
    # One product over all samples: added one sample at a time, each sum copied the growing matrix
    # (0.8 s of a 2.1 s build).
    blocks = [ca.triu2symm(ca.SX(kinds_built[i]["hess_sp"], holders_h[i][:, j])) for i, j in slot]
    stacked = ca.vertcat(*place)
    hess += ca.mtimes([stacked.T, ca.diagcat(*blocks), stacked])
    assemble_jac = ca.Function(f"{name}_assemble_jac", [x, p, *holders_j], [jacobian])
    assemble_hess = ca.Function(f"{name}_assemble_hess", [x, p, lam_f, lam_g, *holders_h], [ca.triu(hess)])

    X, P = ca.MX.sym("x", x.numel()), ca.MX.sym("p", p.numel())
    LF, LG = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
    W = ca.Function(f"{name}_w", [x], [w])(X)
    jacs, hessians = [], []
    for i, kind in enumerate(kinds_built):
        cols = columns[i]
        Wi = W[:, cols]
        jacs.append(kind["jac"].map(len(cols))(Wi, ca.repmat(P, 1, len(cols))))
        index = [int(r) for k in cols for r in rows_at[k]]
        lam = ca.reshape(LG[index], kind["n"], len(cols))
        hessians.append(kind["hess"].map(len(cols))(Wi, ca.repmat(P, 1, len(cols)), lam))
    g_fun = ca.Function(f"{name}_g", [x, p], [g])
    jac_g = ca.Function(f"{name}_jac_g", [X, P], [g_fun(X, P), assemble_jac(X, P, *jacs)], ["x", "p"],
                        ["g", "jac_g_x"])
    hess_lag = ca.Function(f"{name}_hess_lag", [X, P, LF, LG], [assemble_hess(X, P, LF, LG, *hessians)],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return {"jac_g": jac_g, "hess_lag": hess_lag}
