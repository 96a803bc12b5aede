"""The symmetric force pass against the gather, interleaved in one run: the KH scene's defaults
(``tisph kh --n N``: the energy form, Wendland C4, linear gradients, the reconstruction, the
viscosity switch), and a bare engine of 1M particles (standard SPH, cubic kernel, no switch).

    python benchmarks/bench_symmetric.py [--n 64,128,512] [--rounds 7] [--steps 3] [--bare 1000000]
                                         [--json out.json]

For each n, one simulation per force pass (``sph.force_pass`` gather and symmetric) from the same
state, 5 steps in; then ``--rounds`` rounds, each timing the force pass alone three times and
``--steps`` whole steps on each simulation, alternating.  Reported: the medians (wall) in
microseconds per particle and nanoseconds per pair interaction (r < max(H_i, H_j), each pair
counted from both sides as the gather visits it), and the ratio symmetric / gather.
"""

import argparse
import json
import os
import statistics
import time

PASSES = ("gather", "symmetric")


def kh_simulations(n: int, formulation: str):
    """Two KH simulations at ``n`` with the scene's defaults, one per force pass, 5 steps in."""
    from tisph.numerics.simulation import Simulation
    from tisph.scenes import kh
    from tisph.scenes.runs import sim_config

    sims = {}
    for force_pass in PASSES:
        params = kh.SCENE.parameters()
        params.set("run.n", n)
        params.set("sph.force_pass", force_pass)
        sims[force_pass] = sim = Simulation(kh.SCENE.build(params), sim_config(kh.SCENE, params, formulation))
        for _ in range(5):
            sim.step()
    return sims


def bare_simulations(n: int):
    """Two standard-SPH simulations of a jittered periodic 2D lattice of about ``n`` particles at
    rest but for a small random velocity, one per force pass."""
    import numpy as np

    from tisph.numerics.config import SimConfig
    from tisph.numerics.simulation import Simulation
    from tisph.numerics.state import ParticleState, support_radius

    side = int(round(n ** 0.5))
    rng = np.random.default_rng(1)
    g = (np.arange(side) + 0.5) / side
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    x += rng.uniform(-0.1, 0.1, x.shape) / side
    m = np.full(len(x), 1.0 / len(x))
    state = ParticleState(x=x % 1.0, v=rng.normal(0.0, 0.01, x.shape), m=m, u=np.full(len(x), 1.5),
                          h=support_radius(m, 1.2, 2), box=(1.0, 1.0))
    return {fp: Simulation(state, SimConfig(formulation="standard", force_pass=fp)) for fp in PASSES}


def measure(sims: dict, rounds: int, steps: int) -> dict:
    """Median seconds of the force pass alone and of one step, per force pass, interleaved."""
    force = {fp: [] for fp in PASSES}
    step = {fp: [] for fp in PASSES}
    for sim in sims.values():
        sim.step()
    for _ in range(rounds):
        for fp, sim in sims.items():
            for _ in range(3):
                t0 = time.perf_counter()
                sim.engine.force_pass()
                force[fp].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            for _ in range(steps):
                sim.step()
            step[fp].append((time.perf_counter() - t0) / steps)
    sim = sims["gather"]
    pairs = int(sim.store.arrays(("ngb",))["ngb"].sum())
    out = {"particles": sim.n, "pairs": pairs}
    for fp in PASSES:
        f, s = statistics.median(force[fp]), statistics.median(step[fp])
        out[fp] = {"force_us_per_particle": 1e6 * f / sim.n, "force_ns_per_pair": 1e9 * f / pairs,
                   "step_us_per_particle": 1e6 * s / sim.n}
    out["force_ratio"] = out["symmetric"]["force_us_per_particle"] / out["gather"]["force_us_per_particle"]
    out["step_ratio"] = out["symmetric"]["step_us_per_particle"] / out["gather"]["step_us_per_particle"]
    return out


def report(label: str, r: dict) -> None:
    print(f"{label}: {r['particles']} particles, {r['pairs'] / r['particles']:.1f} pairs per particle")
    for fp in PASSES:
        p = r[fp]
        print(f"  {fp:9s} force {p['force_us_per_particle']:7.3f} us/particle {p['force_ns_per_pair']:6.2f} "
              f"ns/pair   step {p['step_us_per_particle']:7.3f} us/particle")
    print(f"  symmetric / gather: force {r['force_ratio']:.3f}, step {r['step_ratio']:.3f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", default="64,128,512", help="KH resolutions, comma-separated ('' for none)")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--formulation", default="energy")
    parser.add_argument("--bare", type=int, default=1_000_000, help="particles of the bare engine (0: none)")
    parser.add_argument("--threads", type=int, default=None, help="CPU threads (default: all)")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args()

    from tisph import backend

    backend.init(threads=args.threads)
    print(f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    results = {}
    for n in (int(s) for s in args.n.split(",") if s):
        results[f"kh{n}"] = r = measure(kh_simulations(n, args.formulation), args.rounds, args.steps)
        report(f"KH n = {n}", r)
    if args.bare:
        results["bare"] = r = measure(bare_simulations(args.bare), args.rounds, 1)
        report("bare engine (standard, cubic)", r)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"load": os.getloadavg()[0], "results": results}, fh, indent=1)


if __name__ == "__main__":
    main()
