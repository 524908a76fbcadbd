# The paper reproduction: the Martin & Moyce collapse of Petkovsek et al.
# (2010), Figs. 2-4, with the three wall methods (experiments/), written to
# reports/martin_moyce/. Included by the top-level Makefile.
#
#   make report        run what is not run yet (two runs at a time, one thread each),
#                      then write the reports; after a kill it resumes from the checkpoints:
#                      Figs. 2-4 (reports/martin_moyce), the wall artefacts of Figs. 5-7
#                      (reports/artefacts), Figs. 8-10 on the `report` grid (reports/calibration),
#                      the wall benchmark suite on its `report` grid (reports/suite)
#   make report-full   the same, then Figs. 8-10 on the `full` grid
#   make report-clean  remove the runs (experiments/runs/): the next `make report` redoes all
#
# REPORT_JOBS and REPORT_THREADS set runs at a time and OpenMP threads per run;
# the results do not depend on either.

REPORT_JOBS    ?= 2
REPORT_THREADS ?= 1
REPORT_STAMP   := $(VENV)/.sphwall-report

.PHONY: report report-full report-clean

# pandas, matplotlib and pyarrow (the `report` extra), once per venv and
# again when pyproject.toml changes; after setup, which builds the package.
$(REPORT_STAMP): pyproject.toml | $(PY_STAMP)
	$(VPY) -m pip install --quiet --no-build-isolation -e ".[test,report]"
	touch $@

report: setup $(REPORT_STAMP)
	OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments martin_moyce --jobs $(REPORT_JOBS) --threads $(REPORT_THREADS)
	OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments artefacts --jobs $(REPORT_JOBS) --threads $(REPORT_THREADS)
	OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments calibration --grid report --jobs $(REPORT_JOBS) --threads $(REPORT_THREADS)
	OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments suite --grid report --jobs $(REPORT_JOBS) --threads $(REPORT_THREADS)

# Figs. 8-10 on the full grid (np to 40,000 in the calibration, 80,000 in Fig. 8: about a
# day of one core); the runs of the smaller grid are in the same store and are not redone.
report-full: report
	OMP_WAIT_POLICY=PASSIVE $(VPY) -m experiments calibration --grid full --jobs $(REPORT_JOBS) --threads $(REPORT_THREADS)

report-clean:
	rm -rf experiments/runs
