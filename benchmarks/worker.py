"""A whole-step benchmark worker, for comparing two builds in one run
(test_bench_baseline): started with PYTHONPATH=<checkout>/bindings, it
imports that checkout's sphwall and answers JSON lines on stdin:
    {"wall": ..., "nx": ..., "n2": ..., "threads": ..., "warm_t": ..., "solver": {...}}
                                                                     -> builds and warms a world
    {"steps": N}                                                     -> steps, answers the seconds
Only the public API is used, with fallbacks for older checkouts."""
import json
import sys
import time

import sphwall

WIDTH = 0.05715


def build(req):
    case = sphwall.martin_moyce(n2=req["n2"], d0=WIDTH / req["nx"], wall=req["wall"], **req.get("solver", {}))
    warm = sphwall.Simulation(case, n_threads=1)
    warm.advance(req["warm_t"])
    sim = sphwall.Simulation(case, n_threads=req["threads"])
    try:
        sim.load_state(warm.save_state())  # the same state on any thread count
    except AttributeError:
        sim = warm
    return sim


def main():
    sim = None
    for line in sys.stdin:
        req = json.loads(line)
        try:
            if "wall" in req:
                sim = build(req)
                out = {"fluid": sim.fluid_count, "threads": getattr(sim, "thread_count", None),
                       "module": sphwall.__file__, "time": sim.time}
            else:
                t0 = time.perf_counter()
                sim.advance(1e9, req["steps"])
                out = {"seconds": time.perf_counter() - t0}
                if hasattr(sim, "profile"):
                    p = sim.profile()
                    out["profile"] = {"seconds": p.seconds, "steps": p.steps, "fluid_pairs": p.fluid_pairs}
        except Exception as e:  # reported to the test, which fails with it
            out = {"error": f"{type(e).__name__}: {e}"}
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
