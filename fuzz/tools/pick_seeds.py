"""Picks the committed seed corpus: at most N inputs over all fuzz targets that
keep as many of the fuzzer's coverage features as it can.

    python fuzz/tools/pick_seeds.py BUILD_DIR N TARGET...

For each target, the candidates are fuzz/corpus/<target> and what `make
fuzz-explore` grew in build/fuzz-corpus/<target>; fuzz/regressions/<target> is
replayed by the gate anyway, so its features count as covered from the start.
The candidates are first cut down by libFuzzer's own -merge=1; then each
remaining input's features are read from a merge control file, one input per
run (a run with several inputs lists only the features no earlier input had),
and a greedy set cover takes, over all targets together, the input that adds
the most features not yet covered until N are taken or none adds any.
fuzz/corpus/<target> is then replaced by the inputs taken.
"""
import hashlib
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# as `make fuzz` runs the targets
FLAGS = ["-max_len=4096", "-timeout=10", "-rss_limit_mb=2048"]


def inputs(*dirs: Path) -> list:
    return sorted(p for d in dirs if d.is_dir() for p in d.iterdir() if p.is_file())


def features(binary: Path, path: Path, tmp: Path) -> frozenset:
    """Every coverage feature (libFuzzer's ft) of one input."""
    one, empty, control = tmp / "one", tmp / "empty", tmp / "control"
    # merge copies the input into the first folder: emptied again, or the next
    # run would count this input's features too
    for d in (one, empty):
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir()
    shutil.copy(path, one / "input")
    control.unlink(missing_ok=True)
    subprocess.run([str(binary), "-merge=1", f"-merge_control_file={control}", *FLAGS, str(empty), str(one)],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    ft = set()
    for line in control.read_text().splitlines():
        if line.startswith("FT "):
            ft.update(int(f) for f in line.split()[2:])
    return frozenset(ft)


def merged(binary: Path, dirs: list, tmp: Path) -> list:
    """The candidates that libFuzzer's -merge=1 keeps (it drops inputs that add nothing)."""
    out = tmp / "merged"
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir()
    subprocess.run([str(binary), "-merge=1", *FLAGS, str(out), *map(str, dirs)],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return inputs(out)


def main(build: str, budget: str, targets: list) -> None:
    n = int(budget)
    covered, cands, everything = {}, [], {}
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        for target in targets:
            binary = ROOT / build / target
            dirs = [d for d in (ROOT / "fuzz" / "corpus" / target, ROOT / "build" / "fuzz-corpus" / target) if d.is_dir()]
            base = set()
            for p in inputs(ROOT / "fuzz" / "regressions" / target):
                base |= features(binary, p, tmp)
            covered[target] = base
            every = set(base)
            kept = merged(binary, dirs, tmp)
            for p in kept:
                ft = features(binary, p, tmp)
                every |= ft
                cands.append((target, p.read_bytes(), ft))
            everything[target] = every
            print(f"{target}: {len(inputs(*dirs))} inputs, {len(kept)} after -merge=1; {len(every)} features "
                  f"with the regressions ({len(base)} from the regressions alone)")
    picked = {target: [] for target in targets}
    while sum(map(len, picked.values())) < n:
        gain, best = max(((len(ft - covered[tg]), -len(data), i) for i, (tg, data, ft) in enumerate(cands)),
                         default=(0, 0, -1))[0::2]
        if gain == 0:
            break
        target, data, ft = cands.pop(best)
        covered[target] |= ft
        picked[target].append(data)
    for target in targets:
        out = ROOT / "fuzz" / "corpus" / target
        shutil.rmtree(out, ignore_errors=True)
        out.mkdir(parents=True)
        for data in picked[target]:
            (out / hashlib.sha1(data).hexdigest()).write_bytes(data)  # libFuzzer's naming
        print(f"{target}: kept {len(picked[target])} inputs, {len(covered[target])} of "
              f"{len(everything[target])} features")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3:])
