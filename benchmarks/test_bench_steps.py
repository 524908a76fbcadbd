"""Whole steps of the Martin & Moyce column (n2 = 2, np = 10,082) with each
wall method on 1 and 2 threads, after a warm-up of the collapse. Each round
is STEPS steps in one C call (Simulation.advance); the library's profile of
the timed rounds goes to extra_info, per fluid particle-step. test_steps_fluid:
the same with Table 2's fluid and DualSPHysics' (speed.FLUIDS), one thread."""
import os
import re
import subprocess

import pytest

import speed


def _steps(benchmark, load, wall, threads, fluid):
    sim = speed.warmed(wall, threads, fluid=fluid)
    t0 = sim.time
    sim.advance(speed.FAR, speed.STEPS)  # one untimed round: caches, scratch, threads
    sim.reset_profile()
    benchmark.group = "steps" if fluid == "default" else f"steps-{fluid}"
    benchmark.pedantic(sim.advance, args=(speed.FAR, speed.STEPS), rounds=speed.ROUNDS)
    info = speed.profile_info(sim)
    # the fluid loop's lanes at the final state, against its pairs in support
    lanes = speed.candidates(sim)
    sim.reset_profile()
    sim.step(1)
    inside = sim.profile().fluid_pairs / 2.0  # unordered pairs, each computed once
    benchmark.extra_info.update(
        wall=wall, threads=sim.thread_count, fluid=sim.fluid_count, particles=sim.particle_count,
        nx=speed.NX_MAIN, steps_per_round=speed.STEPS, rounds=speed.ROUNDS, warm_t=speed.WARM_T,
        warm_seconds_1thread=speed.warm_state(wall)[1], t_start=t0, t_end=sim.time, dt=sim.last_dt,
        lanes_per_evaluation=lanes, inside_fraction=inside / lanes, load=load.info(), fluid_model=fluid, **info)


@pytest.mark.parametrize("threads", speed.THREADS)
@pytest.mark.parametrize("wall", speed.METHODS)
def test_steps(benchmark, load, wall, threads):
    _steps(benchmark, load, wall, threads, "default")


@pytest.mark.parametrize("wall,fluid", [(w, f) for f in ("table2", "dualsphysics") for w in speed.fluid_walls(f)])
def test_steps_fluid(benchmark, load, wall, fluid):
    """The other fluids of speed.FLUIDS, one thread: Table 2's (laminar + SPS, Shepard
    every 30 steps, Verlet), the configuration reports/martin_moyce runs the particle
    walls with; DualSPHysics' (its pair forms and step), the peers' as-dualsphysics."""
    _steps(benchmark, load, wall, 1, fluid)


_C = re.compile(r"(\d+) steps in ([0-9.]+) s, ([0-9.e+]+) particle-steps/s, ([0-9.e+]+) pairs/s")


@pytest.mark.parametrize("wait", ["default", "passive"])
@pytest.mark.parametrize("threads", speed.THREADS)
def test_c_driver(benchmark, load, threads, wait):
    """The C driver (libsph/bench/column.c, the Makefile's build of the library)
    on the same column, non-discrete wall: whole process, steps timed inside it.
    wait = passive runs it with OMP_WAIT_POLICY=passive (threads sleep at once
    at a barrier instead of spinning: it matters when the cores are shared)."""
    env = dict(os.environ)
    if wait == "passive":
        env["OMP_WAIT_POLICY"] = "passive"
    exe = speed.ROOT / "build" / "bench_column"
    steps = 4 * speed.STEPS
    runs = []

    def run():
        r = subprocess.run([str(exe), str(speed.NX_MAIN), str(speed.N2), str(steps), str(threads)],
                           check=True, capture_output=True, text=True, env=env)
        m = _C.search(r.stdout)
        runs.append({"seconds": float(m.group(2)), "particle_steps_per_second": float(m.group(3)),
                     "pairs_per_second_step": float(m.group(4)), "output": r.stdout})

    benchmark.group = "c-driver"
    benchmark.pedantic(run, rounds=3)
    rates = sorted(r["particle_steps_per_second"] for r in runs)
    benchmark.extra_info.update(wall="nondiscrete", threads=threads, wait=wait, fluid=speed.fluid_count(speed.NX_MAIN),
                                steps=steps, runs=runs, best_particle_steps_per_second=rates[-1],
                                median_particle_steps_per_second=rates[len(rates) // 2], load=load.info())
