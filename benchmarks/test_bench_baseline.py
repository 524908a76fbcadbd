"""This tree against another ref (make bench BASELINE=<ref>): the whole-step
benchmark of test_bench_steps in two worker processes, one importing this
tree's sphwall and one the ref's (built in a temporary git worktree), in
alternating rounds so that both see the same load. The benchmark's timer is
this tree's round time (as its worker measures it); extra_info holds both
builds' rounds and the speed-up, median(ref) / median(this)."""
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

import speed


class Worker:
    def __init__(self, checkout: Path):
        env = {**os.environ, "PYTHONPATH": str(checkout / "bindings")}
        self.p = subprocess.Popen([sys.executable, str(speed.ROOT / "benchmarks" / "worker.py")], env=env,
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.seconds = []
        self.total = 0.0

    def ask(self, **req) -> dict:
        self.p.stdin.write(json.dumps(req) + "\n")
        self.p.stdin.flush()
        out = json.loads(self.p.stdout.readline())
        if "error" in out:
            raise RuntimeError(out["error"])
        return out

    def run(self, steps: int) -> None:
        s = self.ask(steps=steps)["seconds"]
        self.seconds.append(s)
        self.total += s

    def close(self) -> None:
        self.p.stdin.close()
        self.p.wait(timeout=60)


class ThisClock:
    """The benchmark's timer: the cumulative seconds of this tree's worker."""

    __name__ = "ThisClock"
    worker = None

    def __call__(self) -> float:
        return self.worker.total if self.worker else 0.0


CLOCK = ThisClock()


@pytest.fixture
def baseline_dir(request):
    d = request.config.getoption("--baseline-dir")
    if not d:
        pytest.skip("no baseline: make bench BASELINE=<git ref>")
    return Path(d)


# every wall on 1 and 2 threads with the defaults' fluid; the other fluids of
# speed.FLUIDS (Table 2's, DualSPHysics') on one thread, with their walls
CONFIGS = [(w, t, "default") for w in speed.METHODS for t in speed.THREADS] + [
    (w, 1, f) for f in ("table2", "dualsphysics") for w in speed.fluid_walls(f)]


@pytest.mark.benchmark(timer=CLOCK)
@pytest.mark.parametrize("wall,threads,fluid", CONFIGS)
def test_baseline(benchmark, load, baseline_dir, request, wall, threads, fluid):
    ref, this = Worker(baseline_dir), Worker(speed.ROOT)
    try:
        setup = dict(wall=wall, nx=speed.NX_MAIN, n2=speed.N2, threads=threads, warm_t=speed.WARM_T,
                     solver=speed.FLUIDS[fluid])
        ref_info, this_info = ref.ask(**setup), this.ask(**setup)
        for w in (ref, this):  # one untimed round each
            w.run(speed.STEPS)
            w.seconds.clear()
        CLOCK.worker = this

        def round_():
            ref.run(speed.STEPS)
            this.run(speed.STEPS)

        benchmark.group = "baseline"
        benchmark.pedantic(round_, rounds=speed.ROUNDS)
    finally:
        CLOCK.worker = None
        ref.close()
        this.close()
    m_ref, m_this = statistics.median(ref.seconds), statistics.median(this.seconds)
    benchmark.extra_info.update(
        wall=wall, threads=threads, fluid=this_info["fluid"], fluid_model=fluid, steps_per_round=speed.STEPS,
        baseline_ref=request.config.getoption("--baseline-ref"), baseline_module=ref_info["module"],
        this_module=this_info["module"], baseline_seconds=ref.seconds, this_seconds=this.seconds,
        baseline_median=m_ref, this_median=m_this, speedup=m_ref / m_this,
        speedup_best=min(ref.seconds) / min(this.seconds), load=load.info())
