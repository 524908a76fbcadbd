# The reference codes side by side with libsph (issue 14): experiments/peers/,
# written to reports/fidelity/. Included by the top-level Makefile.
#
#   make peers   build SPHysics 2D from the tree in SPHYSICS2D_SRC (nothing of
#                it is in this repository; a checkout of
#                https://github.com/slitvinov/sphysics2d) under build/peers/,
#                run it and libsph on the same case, one thread each, and
#                write reports/fidelity/. Finished runs are not redone
#                (experiments/runs/peers/). Without SPHYSICS2D_SRC, or
#                without gfortran, SPHysics is not run, the report says why
#                and keeps its last measured figures.
#                DUALSPHYSICS_SRC (a DualSPHysics tree, e.g. an export of
#                https://github.com/DualSPHysics/DualSPHysics): its CPU solver
#                is built by its Makefile_cpu under build/peers/dualsphysics/
#                (Chrono, WaveGen, MoorDyn+ off; g++ needed) and run on the
#                case written without GenCase (experiments/peers/dualsphysics.py),
#                DBC and mDBC, on 1 and 2 threads; and the 3D still tank, its DBC
#                beside libsph's dynamic wall (experiments/peers/still_tank_3d.py,
#                about 11 minutes; the table it prints is in docs/method.md).
#                Without it the report keeps DualSPHysics' last figures.
#                PySPH runs when the `peers` extra is installed in .venv
#                (`make peers-extra`); without it the report says so and keeps
#                PySPH's last measured figures.
#   make peers-extra  install the `peers` extra (pysph 1.0b2: about 10 minutes of compiling)
#   make peers-clean  remove the peers' runs and builds: the next `make peers` redoes all

PEERS_STAMP := $(VENV)/.sphwall-peers

.PHONY: peers peers-extra peers-clean

# pysph's build requirements first (its pyproject.toml's), as the install below builds without
# isolation (the package's own extension is built that way: mk/python.mk)
$(PEERS_STAMP): pyproject.toml | $(PY_STAMP)
	$(VPY) -m pip install --quiet Beaker "Cython>=0.20" "compyle>=0.8" cyarray mako pytools "numpy>=2.0,<3"
	$(VPY) -m pip install --quiet --no-build-isolation -e ".[test,report,peers]"
	touch $@

peers-extra: $(PEERS_STAMP)

# the report extra: report.mk's stamp, named here as that file is read after this one
peers: setup $(VENV)/.sphwall-report
	@if [ -z "$(SPHYSICS2D_SRC)" ]; then \
	  echo "make peers: SPHYSICS2D_SRC is not set, so SPHysics 2D is not run (set it to a checkout of"; \
	  echo "  https://github.com/slitvinov/sphysics2d); libsph runs, the report keeps SPHysics' last figures"; \
	fi
	@if ! $(VPY) -c "import pysph" 2>/dev/null; then \
	  echo "make peers: pysph is not installed in $(VENV), so PySPH is not run (make peers-extra installs it);"; \
	  echo "  the report keeps PySPH's last figures"; \
	fi
	OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments peers $(if $(SPHYSICS2D_SRC),--sphysics2d-src "$(SPHYSICS2D_SRC)") \
	  $(if $(DUALSPHYSICS_SRC),--dualsphysics-src "$(DUALSPHYSICS_SRC)")
	$(if $(DUALSPHYSICS_SRC),OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments.peers.still_tank_3d --dualsphysics-src "$(DUALSPHYSICS_SRC)")

peers-clean:
	rm -rf experiments/runs/peers build/peers
