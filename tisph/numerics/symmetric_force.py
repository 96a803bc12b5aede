"""The symmetric force pass (``sph.force_pass = symmetric``): each pair's force terms once, for both
particles, written without atomics through the grid's cell colouring (:mod:`tisph.numerics.colouring`).

The gather force pass visits every pair from both sides, so it evaluates each pair's two kernel
gradients, its reconstruction, viscosity and conductivity twice.  Here the particle of the lower
index evaluates them once and adds its partner's share as well: the partner's terms are those the
gather would compute from the partner's side (the gradients negated, grad_j W(r, H_j) = -grad_i
W(r, H_j); the viscosity's Pi_ij, the switch, the limiter and the shock factor symmetric in i and
j), so every pair term is the number the gather computes for it, given the pair's separation
negated (which a pair across the periodic boundary rounds differently from either side, by an
ulp), and the order of each particle's sum is what changes.  What a formulation shares between
the two sides is its own (``force_pair_both``).
"""
import taichi as ti


@ti.func
def both_sides(a_i, du_i, a_j, du_j):
    """[acc_i (d), du_i/dt, acc_j (d), du_j/dt]: the layout of the pair terms of both particles
    (``force_pair_both``, the viscosity's and the conductivity's ``pair_both``)."""
    d = ti.static(a_i.n)
    out = ti.Vector([0.0] * (2 * d + 2))
    for k in ti.static(range(d)):
        out[k] = a_i[k]
        out[d + 1 + k] = a_j[k]
    out[d] = du_i
    out[2 * d + 1] = du_j
    return out


def symmetric_force_body(engine, reconstruct: bool):
    """The pair body of the symmetric force pass: adds j's share into store.acc, udot and vsig (plain
    loads and stores, which the colouring keeps private to one thread) and returns i's
    [acc (d), du/dt, signal velocity] as the gather's body does."""
    form, visc, cond, st, d = engine.form, engine.visc, engine.cond, engine.store, engine.key.dim
    viscous, conducting = engine.key.viscous, cond is not None
    reconstructed_w, reconstructed_du, shock_factor = engine._reconstruction_terms()

    @ti.func
    def add_to_partner(j, both, signal):
        a = ti.Vector([0.0] * d)
        for k in ti.static(range(d)):
            a[k] = both[d + 1 + k]
        st.acc[j] = st.acc[j] + a
        st.udot[j] = st.udot[j] + both[2 * d + 1]
        st.vsig[j] = ti.max(st.vsig[j], signal)

    @ti.func
    def body(i, j, dx, r):
        out = ti.Vector([0.0] * (d + 2))
        if r > 0.0:
            gi = form.support_gradient(i, dx, r)
            gj = form.support_gradient(j, dx, r)
            grad = 0.5 * (gi + gj)  # grad_i Wbar_ij; j's is -grad
            both = form.force_pair_both(i, j, dx, r, gi, gj)
            c_i = st.cs[i]
            c_j = st.cs[j]
            w = (st.vp[i] - st.vp[j]).dot(dx) * (1.0 / r)
            signal = c_i + c_j - st.constant("beta") * ti.min(w, 0.0)
            kept = 1.0
            if ti.static(reconstruct):
                kept = shock_factor(i, j)
            if ti.static(viscous):
                w_visc = reconstructed_w(i, j, dx, r, w, kept)
                if w_visc < 0.0:
                    both += visc.pair_both(i, j, dx, r, grad, c_i, c_j, w_visc)
            if ti.static(conducting):
                heat = cond.pair_both(i, j, dx, r, grad, reconstructed_du(i, j, dx, kept))
                both[d] += heat[0]
                both[2 * d + 1] += heat[1]
            add_to_partner(j, both, signal)
            for k in ti.static(range(d + 1)):
                out[k] = both[k]
            out[d + 1] = signal
        return out

    return body
