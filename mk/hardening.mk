# Hardening: sanitizers, valgrind and fuzzing (docs/hardening.md has what was
# tried and found). Included by the top-level Makefile; none of it is part of
# `make test`. .ci/run calls asan, valgrind and fuzz after `make test`.
#
#   make asan          C tests, fuzz regression inputs and the Python tests under
#                      AddressSanitizer + UndefinedBehaviorSanitizer (gcc); any report fails
#   make valgrind      C tests under valgrind memcheck on one thread ("ERROR SUMMARY: 0 errors")
#   make fuzz          the CI gate: each libFuzzer target for a fixed number of runs
#                      from a fixed seed (FUZZ_SEED, FUZZ_RUNS; clang), then the
#                      hypothesis fuzz of the case loader (FUZZ_EXAMPLES examples, seed 0):
#                      the same inputs on every run, so a red CI is a change of the code
#   make fuzz-explore  the search for new defects: FUZZ_SECONDS per target, random seeds
#                      (hypothesis too), growing a big corpus in build/fuzz-corpus/ (not in git,
#                      kept from run to run); what it finds goes to fuzz/regressions/ once fixed
#   make fuzz-regress  the committed fuzz inputs (fuzz/regressions, fuzz/corpus), gcc + sanitizers
#   make fuzz-seeds    pick fuzz/corpus again from it and build/fuzz-corpus: the FUZZ_SEEDS inputs
#                      that keep the most coverage (fuzz/tools/pick_seeds.py; by hand, then commit)

.PHONY: asan asan-c asan-py fuzz fuzz-explore fuzz-build fuzz-regress fuzz-seeds valgrind valgrind-build clean-hardening

# Every sanitizer report is fatal: -fno-sanitize-recover makes UBSan stop the
# process, halt_on_error does the same for ASan. float-cast-overflow (a double
# too large for an int) is not in gcc's -fsanitize=undefined; it is UB all the same.
SAN         := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
SAN_CFLAGS  := -O1 -g -fno-omit-frame-pointer
ASAN_BUILD  := build/asan
# OMP_WAIT_POLICY=PASSIVE, as tests/python/conftest.py sets it: on 2 shared cores
# OpenMP threads that spin at the barriers cost far more than they save (L7).
ASAN_ENV    := OMP_WAIT_POLICY=PASSIVE ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1 \
               UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
FUZZ_TARGETS := fuzz_world fuzz_state fuzz_kernel
FUZZ_SRC    := fuzz/fuzz_input.h $(SRC) $(HDR)

asan: asan-c fuzz-regress asan-py

# The C tests, built into build/asan by the top-level rules with the sanitizers
# added to the compiler (so that they reach the link line too).
asan-c:
	$(MAKE) --no-print-directory BUILD=$(ASAN_BUILD) CC="$(CC) $(SAN)" CFLAGS="$(SAN_CFLAGS)" $(ASAN_BUILD)/test_sph
	$(ASAN_ENV) ./$(ASAN_BUILD)/test_sph

# The fuzz targets without libFuzzer: fuzz/replay.c feeds them files.
$(ASAN_BUILD)/replay_%: fuzz/%.c fuzz/replay.c fuzz/fuzz_input.h $(SRC) $(HDR)
	$(MAKE) --no-print-directory BUILD=$(ASAN_BUILD) CC="$(CC) $(SAN)" CFLAGS="$(SAN_CFLAGS)" $(ASAN_BUILD)/libsph.a
	$(CC) $(SAN) $(SAN_CFLAGS) $(CSTD) $(WARN) $(OMP) $(INC) fuzz/$*.c fuzz/replay.c $(ASAN_BUILD)/libsph.a $(LDLIBS) -o $@

fuzz-regress: $(FUZZ_TARGETS:%=$(ASAN_BUILD)/replay_%)
	@for t in $(FUZZ_TARGETS); do \
	  echo "replay $$t: fuzz/regressions/$$t fuzz/corpus/$$t"; \
	  $(ASAN_ENV) ./$(ASAN_BUILD)/replay_$$t $$(ls -d fuzz/regressions/$$t fuzz/corpus/$$t 2>/dev/null) || exit 1; \
	done

# Python under ASan: the interpreter is not instrumented, so libasan is
# preloaded; its own allocations at exit are not ours (detect_leaks=0).
# The extension is built with the sanitizers into build/asan-py; .venv's build is not touched.
ASAN_PY     := build/asan-py
ASAN_PY_SO  := $(ASAN_PY)/.built
ASAN_PY_ENV := ASAN_OPTIONS=halt_on_error=1:detect_leaks=0 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
               LD_PRELOAD="$$($(CC) -print-file-name=libasan.so) $$($(CC) -print-file-name=libubsan.so)" \
               PYTHONPATH=$(CURDIR)/$(ASAN_PY) OMP_NUM_THREADS=2 OMP_WAIT_POLICY=PASSIVE \
               SPHWALL_EXPECT_EXTENSION=$(CURDIR)/$(ASAN_PY)

# (python.mk's variables are not set yet where this file is read: the prerequisites are spelled out)
$(ASAN_PY_SO): $(SRC) $(HDR) bindings/sphwall_build.py mk/flags.mk fuzz/tools/asan_extension.py
	$(VPY) fuzz/tools/asan_extension.py $(ASAN_PY) "$(SAN) $(SAN_CFLAGS)"
	touch $@

asan-py: setup
	$(MAKE) --no-print-directory $(ASAN_PY_SO)
	$(ASAN_PY_ENV) $(VPY) -c "import sphwall._sph as m, os; p = os.environ['SPHWALL_EXPECT_EXTENSION']; \
	  assert m.__file__.startswith(p), (m.__file__, p); print('asan extension:', m.__file__)"
	$(ASAN_PY_ENV) $(VPY) -m pytest -q -p no:cacheprovider tests/python
	$(ASAN_PY_ENV) $(VPY) -m sphwall run martin-moyce --np 200 --tank-length 0.23 --until 0.02 --quiet \
	  --checkpoint-every 20 --out $(ASAN_PY)/run

# valgrind: a plain -O1 -g build, one thread. Each C test runs on its own
# (test_main's name filter), so that a report names the test and `make -j2
# valgrind` runs two at a time. still_tank_every_method and still_tank_3d are
# skipped with VALGRIND_SKIP: some 20 minutes each under valgrind, where ASan runs
# them in a few (threads_bitwise_3d runs every 3D code path under valgrind).
# wall_integral_rect_of_quadrature too: its reference is long-double quadrature,
# which valgrind computes in double (its bound is that precision's); ASan runs it.
# repulsive_eps_z_none_settles: 4 s of a 2D tank (some 6 minutes under valgrind), on
# the code paths repulsive_potential_gives_force runs there too.
VG_BUILD    := build/valgrind
VALGRIND_SKIP ?= still_tank_every_method still_tank_3d wall_integral_rect_of_quadrature repulsive_eps_z_none_settles
C_TESTS     := $(shell sed -n 's/^ *X.\([a-z_0-9]*\),.*/\1/p' libsph/tests/test_main.c)
VG_TESTS    := $(filter-out $(VALGRIND_SKIP),$(C_TESTS))

valgrind: $(VG_TESTS:%=valgrind-%)
	@echo "valgrind: $(words $(VG_TESTS)) C tests, 0 errors (skipped: $(or $(VALGRIND_SKIP),none))"

valgrind-build:
	$(MAKE) --no-print-directory BUILD=$(VG_BUILD) CFLAGS="-O1 -g" $(VG_BUILD)/test_sph

# a test passes when it passes and valgrind counts no error (leaks: definite ones only;
# libgomp keeps its thread pool until exit). Not .PHONY (make skips pattern rules
# for those): the phony prerequisite makes it run every time.
valgrind-%: valgrind-build
	@OMP_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE valgrind --error-exitcode=99 --leak-check=full \
	  --errors-for-leak-kinds=definite --log-file=$(VG_BUILD)/$*.log ./$(VG_BUILD)/test_sph $* >$(VG_BUILD)/$*.out; \
	  rc=$$?; echo "valgrind $*: exit $$rc, $$(grep -ho 'ERROR SUMMARY: [0-9]* errors' $(VG_BUILD)/$*.log)"; \
	  if [ $$rc -ne 0 ] || ! grep -q "ERROR SUMMARY: 0 errors" $(VG_BUILD)/$*.log; then \
	    cat $(VG_BUILD)/$*.out $(VG_BUILD)/$*.log; exit 1; fi

# libFuzzer wants clang (.ci/run installs Debian's clang and libclang-rt-14-dev).
# The targets are built without OpenMP: one thread, so that a finding replays.
FUZZ_CC      ?= clang
FUZZ_BUILD   := build/fuzz
FUZZ_CFLAGS  := -g -O1 $(CSTD) -fsanitize=fuzzer,address,undefined,float-cast-overflow -fno-sanitize-recover=all \
                -Wno-unknown-pragmas $(INC)
FUZZ_SECONDS ?= 30
FUZZ_EXAMPLES ?= 3000
FUZZ_SEED    ?= 1
# the committed seed corpus: at most this many inputs over the three targets
FUZZ_SEEDS   ?= 100
# where fuzz-explore grows its corpus, seeded from fuzz/corpus
FUZZ_GROWN   := build/fuzz-corpus
# runs per target for `make fuzz`: about 20 s each on one core
FUZZ_RUNS    ?= fuzz_world:40000 fuzz_state:8000 fuzz_kernel:600000

$(FUZZ_BUILD)/%: fuzz/%.c $(FUZZ_SRC)
	@command -v $(FUZZ_CC) >/dev/null || { echo "make fuzz needs $(FUZZ_CC) (Debian: apt-get install clang libclang-rt-14-dev)"; exit 1; }
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) fuzz/$*.c $(SRC) -lm -o $@

fuzz-build: $(FUZZ_TARGETS:%=$(FUZZ_BUILD)/%)

# $(1): each target and how long it runs (a run count, or a time); $(2): the
# libFuzzer flags; $(3): the folder that new inputs go to (<target> under it);
# the committed corpus and regressions are read only. A finding stops make with
# the input saved under build/fuzz/artifacts/: fix, then copy it to
# fuzz/regressions/<target>/.
define fuzz_targets
	@for spec in $(1); do \
	  t=$${spec%%:*}; limit=$${spec#*:}; \
	  mkdir -p $(3)/$$t $(FUZZ_BUILD)/artifacts; \
	  echo "fuzz $$t: $(2)"; \
	  ./$(FUZZ_BUILD)/$$t $(2) -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
	    -print_final_stats=1 -artifact_prefix=$(FUZZ_BUILD)/artifacts/$$t- \
	    $(3)/$$t $$(ls -d fuzz/corpus/$$t fuzz/regressions/$$t 2>/dev/null) 2>$(FUZZ_BUILD)/$$t.log; \
	  rc=$$?; grep -E "^stat::(number_of_executed_units|peak_rss_mb)|^#[0-9]+[[:space:]]*(INITED|DONE)" $(FUZZ_BUILD)/$$t.log; \
	  if [ $$rc -ne 0 ]; then tail -60 $(FUZZ_BUILD)/$$t.log; exit 1; fi; \
	done
endef

# The gate starts from an empty build/fuzz/corpus so that the same seed runs the same inputs.
fuzz: fuzz-build setup
	rm -rf $(FUZZ_BUILD)/corpus
	$(call fuzz_targets,$(FUZZ_RUNS),-seed=$(FUZZ_SEED) -runs=$$limit,$(FUZZ_BUILD)/corpus)
	SPHWALL_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(VPY) -m pytest -q -p no:cacheprovider --hypothesis-seed=0 tests/python/test_fuzz_cases.py

fuzz-explore: fuzz-build setup
	$(call fuzz_targets,$(FUZZ_TARGETS:%=%:$(FUZZ_SECONDS)),-max_total_time=$$limit,$(FUZZ_GROWN))
	SPHWALL_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(VPY) -m pytest -q -p no:cacheprovider tests/python/test_fuzz_cases.py

fuzz-seeds: fuzz-build
	$(PYTHON) fuzz/tools/pick_seeds.py $(FUZZ_BUILD) $(FUZZ_SEEDS) $(FUZZ_TARGETS)

clean-hardening:
	rm -rf $(ASAN_BUILD) $(ASAN_PY) $(VG_BUILD) $(FUZZ_BUILD)
