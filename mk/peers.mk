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
#                DBC and mDBC, on 1 and 2 threads. Without it the report keeps
#                DualSPHysics' last figures.
#   make peers-clean  remove the peers' runs and builds: the next `make peers` redoes all

.PHONY: peers peers-clean

# the report extra: report.mk's stamp, named here as that file is read after this one
peers: setup $(VENV)/.sphwall-report
	@if [ -z "$(SPHYSICS2D_SRC)" ]; then \
	  echo "make peers: SPHYSICS2D_SRC is not set, so SPHysics 2D is not run (set it to a checkout of"; \
	  echo "  https://github.com/slitvinov/sphysics2d); libsph runs, the report keeps SPHysics' last figures"; \
	fi
	OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments peers $(if $(SPHYSICS2D_SRC),--sphysics2d-src "$(SPHYSICS2D_SRC)") \
	  $(if $(DUALSPHYSICS_SRC),--dualsphysics-src "$(DUALSPHYSICS_SRC)")

peers-clean:
	rm -rf experiments/runs/peers build/peers
