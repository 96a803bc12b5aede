"""The symmetric pass of the integral approach's matrices and the reconstruction's slopes (with
``sph.force_pass = symmetric`` and ``sph.reconstruct = linear``): each pair once, for both particles.

A particle's sums are tau_i = sum_j V_j x_ji x_ji^T W(r, H_i) and the slopes' moments
sum_j V_j (f_j - f_i) x_ji W(r, H_i) over its own support (:meth:`tisph.numerics.engine.Engine.
correction_slope_pass`).  Seen from j the pair's outer products are the same (x_ij = -x_ji and
f_i - f_j = -(f_j - f_i) change sign together), only the weight differs, V_i W(r, H_j): the pair
visited once (from its particle of the lower index, :mod:`tisph.numerics.colouring`) forms the
products once and adds them with each side's weight, i's into its running sum, j's into the
store's ``moments`` field, in the colouring's fixed order.
"""
import taichi as ti


def symmetric_moment_body(engine):
    """The pair body: adds j's share into ``engine.moments[j]`` (plain loads and stores, private to
    one thread by the colouring) and returns i's, laid out as the gather's moment_slope_pair
    (tau (d*d), the moments of v (d*d) and of u (d))."""
    st, d, kernel, moments = engine.store, engine.key.dim, engine.kernel, engine.moments

    @ti.func
    def body(i, j, dx, r):
        s = ti.static(d * d)
        out = ti.Vector([0.0] * (2 * d * d + d))
        Hi = st.h[i]
        Hj = st.h[j]
        if r > 0.0 and (r < Hi or r < Hj):
            dv = st.vp[j] - st.vp[i]
            du = st.up[j] - st.up[i]
            terms = ti.Vector([0.0] * (2 * d * d + d))
            for a in ti.static(range(d)):
                for b in ti.static(range(d)):
                    terms[a * d + b] = dx[a] * dx[b]
                    terms[s + a * d + b] = -dv[a] * dx[b]
                terms[s + s + a] = -du * dx[a]
            if r < Hi:
                out = (kernel.w(r, Hi) * (st.m[j] / st.rho[j])) * terms
            if r < Hj:
                moments[j] = moments[j] + (kernel.w(r, Hj) * (st.m[i] / st.rho[i])) * terms
        return out

    return body
