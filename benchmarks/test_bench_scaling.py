"""Cost of a step against np: the n2 = 2 column with a finer d0, from 2,592
to 1,002,528 fluid particles, each wall method on 1 and 2 threads. Every
size starts from rest and is timed after the same WARM_STEPS steps (the
collapse has barely started: the neighbour counts are those of the lattice),
with rounds of about PS_ROUND particle-steps so that big worlds take few steps.

All sizes of one wall and thread count are one benchmark, their rounds
interleaved (round r of every size before round r + 1 of any): this host
does not hold its clock still, and a slow spell that fell on one size's
rounds alone would read as a cost of that size (issue 17's bound is on the
ratio between sizes). pytest-benchmark's own statistics are those of the
whole sweep; each size's round times are in extra_info["sizes"]."""
import os
import time

import pytest

import speed

WARM_STEPS = 5
PS_ROUND = float(os.environ.get("SPH_BENCH_PS_ROUND", "3e5"))
SCALING_ROUNDS = int(os.environ.get("SPH_BENCH_SCALING_ROUNDS", "8"))


@pytest.mark.parametrize("threads", speed.THREADS)
@pytest.mark.parametrize("wall", speed.METHODS)
def test_scaling(benchmark, load, wall, threads):
    worlds = []
    for nx in speed.NX_SCALING:
        sim = speed.sphwall.Simulation(speed.column(nx, wall), n_threads=threads)
        steps = max(1, round(PS_ROUND / sim.fluid_count))
        sim.advance(speed.FAR, WARM_STEPS + steps)  # warm-up and one untimed round
        sim.reset_profile()
        worlds.append((nx, sim, steps, []))

    def one_round():
        for _, sim, steps, seconds in worlds:
            t0 = time.perf_counter()
            sim.advance(speed.FAR, steps)
            seconds.append(time.perf_counter() - t0)

    benchmark.group = "scaling"
    benchmark.pedantic(one_round, rounds=SCALING_ROUNDS)
    benchmark.extra_info.update(
        wall=wall, threads=threads, rounds=SCALING_ROUNDS, warm_steps=WARM_STEPS, load=load.info(),
        sizes=[dict(nx=nx, fluid=sim.fluid_count, particles=sim.particle_count, steps_per_round=steps,
                    round_seconds=seconds, **speed.profile_info(sim)) for nx, sim, steps, seconds in worlds])
