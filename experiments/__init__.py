"""The paper's studies (Petkovsek et al. 2010), each a module that runs it and
one that writes its report from the runs only; `python -m experiments STUDY`
(__main__) runs a study, then writes its report.

    martin_moyce, martin_moyce_report   Figs. 2-4: the collapse with each wall method (reports/martin_moyce)
    artefacts, artefacts_report         Figs. 5-7: the wall artefacts measured (reports/artefacts)
    calibration, calibration_report     Figs. 8-10: np, b and the calibration of b (reports/calibration)
    folder_runs                         runs in folders of their own: result.json, locks, the pool
    reference, analysis                 the measured points, and errors against them
"""
