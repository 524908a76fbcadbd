"""Checkpoints: a restarted run ends bitwise in the state of an uninterrupted one."""
import numpy as np
import pytest

from sphwall import SphError, Simulation
from sphwall.checkpoint import read_checkpoint, write_checkpoint

from conftest import small_column

FIELDS = ("x", "y", "vx", "vy", "rho", "p", "mass")


def _same(a: Simulation, b: Simulation) -> None:
    assert a.step_count == b.step_count and a.time == b.time and a.last_dt == b.last_dt
    for f in FIELDS:
        assert a.field(f).tobytes() == b.field(f).tobytes(), f
    assert bytes(a.save_state()) == bytes(b.save_state())


@pytest.mark.parametrize("integrator", ["verlet", "predictor-corrector"])
def test_restart_from_a_file_is_bitwise(tmp_path, integrator):
    # 45 steps, so the Verlet run crosses its Euler step (every 40) after the restart
    case = small_column(integrator=integrator, verlet_euler_every=40)
    whole = Simulation(case)
    whole.step(45)

    first = Simulation(case)
    first.step(20)
    write_checkpoint(tmp_path / "c.npz", first, note="half way")
    del first
    second, progress = read_checkpoint(tmp_path / "c.npz")
    assert progress == {"note": "half way"}
    assert second.step_count == 20 and second.case == case
    second.step(25)
    _same(whole, second)


def test_state_bytes_round_trip(column, tmp_path):
    a = Simulation(column)
    a.step(13)
    state = a.save_state()
    b = Simulation(column)
    b.load_state(state)
    _same(a, b)
    a.step(7)
    b.step(7)
    _same(a, b)
    # the thread count is not part of the state: a restart may use other threads
    write_checkpoint(tmp_path / "c.npz", a)
    c, _ = read_checkpoint(tmp_path / "c.npz", n_threads=2)
    assert c.thread_count == 2
    a.step(3)
    c.step(3)
    _same(a, c)


def test_state_of_another_case_is_refused(column):
    a = Simulation(column)
    other = Simulation(small_column(np=98))  # 7 x 14 particles instead of 10 x 20
    with pytest.raises(SphError) as e:
        other.load_state(a.save_state())
    assert e.value.message
    # the kernel is part of the fingerprint
    with pytest.raises(SphError):
        Simulation(small_column(kernel="wendland")).load_state(a.save_state())


def test_from_arrays_cannot_checkpoint(tmp_path, column):
    pos, _, _ = column.particles()
    sim = Simulation.from_arrays(pos, d0=column.d0, walls=column.walls, n_threads=1)
    with pytest.raises(ValueError):
        write_checkpoint(tmp_path / "c.npz", sim)


def test_not_a_checkpoint(tmp_path):
    path = tmp_path / "x.npz"
    np.savez(path, something=np.arange(3))
    with pytest.raises(ValueError):
        read_checkpoint(path)
