"""The second thread's gain on a small world (issue 17: at least 1.8x at
np = 5,000): the column of test_steps at 50 x 100 particles, warmed as
there, each wall method on 1 and on 2 threads. The two worlds start from the
same state and their rounds alternate, so that both see the same host; the
ratio is taken within this one run. pytest-benchmark's statistics are those
of the pair of rounds; each world's round times are in extra_info."""
import time

import pytest

import speed

NX_SMALL = 50  # 50 x 100 = 5,000 fluid particles


@pytest.mark.parametrize("wall", speed.METHODS)
def test_second_thread(benchmark, load, wall):
    worlds = [(threads, speed.warmed(wall, threads, nx=NX_SMALL), []) for threads in speed.THREADS]
    for _, sim, _ in worlds:
        sim.advance(speed.FAR, speed.STEPS)  # one untimed round: caches, scratch, threads

    def one_round():
        for _, sim, seconds in worlds:
            t0 = time.perf_counter()
            sim.advance(speed.FAR, speed.STEPS)
            seconds.append(time.perf_counter() - t0)

    benchmark.group = "second-thread"
    benchmark.pedantic(one_round, rounds=2 * speed.ROUNDS)
    sim = worlds[0][1]
    benchmark.extra_info.update(
        wall=wall, nx=NX_SMALL, fluid=sim.fluid_count, particles=sim.particle_count, steps_per_round=speed.STEPS,
        warm_t=speed.WARM_T, load=load.info(),
        round_seconds={str(threads): seconds for threads, _, seconds in worlds})
