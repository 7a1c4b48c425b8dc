"""Studies: what is run, on which robot, scored how — the control design, the scenario catalogue and tuning.

The experiments (:mod:`stickslip.experiments`) register these as commands and write their files.
"""
