"""The KH step by pass: time per particle and per pair interaction of each of the engine's passes
on the main job's numerics, beside the machine's memory bandwidth (a STREAM triad).

    python benchmarks/bench_passes.py [--n 64,128,512] [--repeats 5] [--formulation energy]
                                      [--force-pass auto] [--json out.json]

For each resolution n the KH scene's initial state (``tisph kh --n N``, the scene's defaults) is
stepped 5 times, then ``--repeats`` rounds, each running every pass three times on the same state,
timed alone, and one whole step:

* ``neighbours``: the cell grid's build (cell counts, prefix sum, reordering of the fields);
* ``density``: one density gather (with the Newton proposal for H; a step runs it one or more
  times, ``stats.density_passes``);
* ``correction``: the integral approach's matrices (``sph.gradient = linear`` alone), or
  ``correction+slopes``: with them, in the same gather, the reconstruction's slopes of v and u
  and the shock indicator (``sph.reconstruct = linear``);
* ``shock_near``: the largest shock indicator within each support;
* ``force``: the pair forces, viscosity and energy equation;
* ``integrate``: the kick-drift (the closing kick and the time-step reduction are in ``close``);
* ``step``: whole steps, for the share of Python overhead between the passes.

Reported: the median time of each pass, microseconds per particle (wall, and the process's CPU
time over both threads: their ratio is the pass's parallel efficiency), nanoseconds per pair
interaction (pairs with r < max(H_i, H_j), the gathers' count), and the pass's time against
streaming its particle fields once at the triad's bandwidth (a lower bound on its memory
traffic: ``bytes`` below).  The triad a[i] = b[i] + s c[i] runs as a Taichi kernel on float64
fields of 2^25 entries (768 MiB, beyond any cache), the bandwidth counted as STREAM does (three
arrays of 8 bytes per entry).
"""

import argparse
import json
import os
import statistics
import time

TRIAD_ENTRIES = 2 ** 25
#: Bytes of particle fields each pass reads and writes once per particle in 2D at float64 (the
#: fields named in the pass's code: position, velocity, u, m, H and the pass's own inputs and
#: outputs); a lower bound on the traffic, since a neighbour's fields may leave the cache.
PASS_BYTES_2D = {"neighbours": 8 * (2 + 2 + 2 + 6) * 2 + 8 * 4, "density": 8 * (2 + 2 + 1 + 1 + 1 + 10),
                 "correction": 8 * (2 + 1 + 1 + 1 + 4) + 1,
                 "correction+slopes": 8 * (2 + 2 + 1 + 1 + 1 + 1 + 4 + 4 + 2 + 1) + 1,
                 "shock_near": 8 * (2 + 1 + 2), "force": 8 * (2 + 2 + 1 + 1 + 1 + 1 + 1 + 4 + 4 + 2 + 1 + 6),
                 "integrate": 8 * (2 + 2 + 2 + 2 + 2 + 1 + 1 + 1 + 1 + 3)}


def triad_bandwidth(repeats: int) -> float:
    """Bytes per second of a[i] = b[i] + s c[i] over float64 fields of TRIAD_ENTRIES (median)."""
    import taichi as ti

    a, b, c = (ti.field(ti.f64, TRIAD_ENTRIES) for _ in range(3))

    @ti.kernel
    def fill():
        for i in range(TRIAD_ENTRIES):
            b[i] = 1.0
            c[i] = 2.0

    @ti.kernel
    def triad(s: ti.f64):
        for i in range(TRIAD_ENTRIES):
            a[i] = b[i] + s * c[i]

    fill()
    triad(3.0)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        triad(3.0)
        ti.sync()
        times.append(time.perf_counter() - t0)
    return 3 * 8 * TRIAD_ENTRIES / statistics.median(times)


def kh_simulation(n: int, formulation: str, steps: int = 5, force_pass: str = "auto"):
    """The KH scene at resolution ``n`` with its defaults (``tisph kh --n N``) and ``force_pass``
    (sph.force_pass), ``steps`` steps in."""
    from tisph.numerics.simulation import Simulation
    from tisph.scenes import kh
    from tisph.scenes.runs import sim_config

    params = kh.SCENE.parameters()
    params.set("run.n", n)
    params.set("sph.force_pass", force_pass)
    sim = Simulation(kh.SCENE.build(params), sim_config(kh.SCENE, params, formulation))
    for _ in range(steps):
        sim.step()
    return sim


def profile(n: int, formulation: str, repeats: int, bandwidth: float, force_pass: str = "auto") -> dict:
    """The median seconds of each pass at resolution ``n`` (module docstring)."""
    sim = kh_simulation(n, formulation, force_pass=force_pass)
    engine, config = sim.engine, sim.config
    dt = sim.timestep()
    passes = {"neighbours": sim.grid.build,
              "density": lambda: engine.density_pass(1, 0, config.h_tol)}
    if config.uses_correction:
        if config.reconstruct == "linear":
            passes["correction+slopes"] = lambda: engine.correction_slope_pass(config.gradient_condition)
        else:
            passes["correction"] = lambda: engine.correction_pass(config.gradient_condition)
    if config.reconstruct == "linear":
        passes["shock_near"] = engine.shock_pass
    passes["force"] = engine.force_pass
    times = {name: [] for name in passes}
    cpu = {name: [] for name in passes}
    steps = []
    pairs = int(sim.store.arrays(("ngb",))["ngb"].sum())
    for _ in range(repeats):
        for name, run in passes.items():
            for _ in range(3):
                t0, c0 = time.perf_counter(), time.process_time()
                run()
                times[name].append(time.perf_counter() - t0)
                cpu[name].append(time.process_time() - c0)
        t0 = time.perf_counter()
        sim.step(dt)
        steps.append(time.perf_counter() - t0)
    seconds_step = statistics.median(steps)
    density_passes_per_step = sim.stats.density_passes / max(sim.stats.steps, 1)
    result = {"n": n, "particles": sim.n, "pairs": pairs, "step_seconds": seconds_step,
              "step_us_per_particle": 1e6 * seconds_step / sim.n,
              "density_passes_per_step": density_passes_per_step, "passes": {}}
    for name, values in times.items():
        seconds = statistics.median(values)
        stream = PASS_BYTES_2D[name] * sim.n / bandwidth
        result["passes"][name] = {"seconds": seconds, "us_per_particle": 1e6 * seconds / sim.n,
                                  "cpu_us_per_particle": 1e6 * statistics.median(cpu[name]) / sim.n,
                                  "ns_per_pair": (1e9 * seconds / pairs
                                                  if name not in ("neighbours",) else None),
                                  "bytes_per_particle": PASS_BYTES_2D[name], "over_stream": seconds / stream}
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", default="64,128,512", help="resolutions, comma-separated")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--formulation", default="energy")
    parser.add_argument("--force-pass", default="auto", help="sph.force_pass: auto, gather or symmetric")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args()

    from tisph import backend

    backend.init()
    bandwidth = triad_bandwidth(args.repeats)
    print(f"triad bandwidth {bandwidth / 1e9:.2f} GB/s "
          f"({os.cpu_count()} cores, load {os.getloadavg()[0]:.1f})")
    results = []
    for n in (int(s) for s in args.n.split(",")):
        r = profile(n, args.formulation, args.repeats, bandwidth, args.force_pass)
        results.append(r)
        per_step = r["step_us_per_particle"]
        print(f"n = {n}: {r['particles']} particles, {r['pairs'] / r['particles']:.1f} pairs per particle, "
              f"step {per_step:.2f} us/particle ({r['density_passes_per_step']:.2f} density passes per step)")
        print(f"  {'pass':17s} {'us/particle':>11s} {'cpu us':>7s} {'ns/pair':>8s} {'x stream':>9s}")
        for name, p in r["passes"].items():
            pair = f"{p['ns_per_pair']:8.2f}" if p["ns_per_pair"] is not None else f"{'':8s}"
            print(f"  {name:17s} {p['us_per_particle']:11.3f} {p['cpu_us_per_particle']:7.3f} {pair} "
                  f"{p['over_stream']:9.0f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"bandwidth": bandwidth, "load": os.getloadavg()[0], "results": results}, fh, indent=1)


if __name__ == "__main__":
    main()
