"""The open-loop robot: parameters (Table 1), motors (eq 20), the compiled plant step (eqs 17–21), simulation,
its results, steady rates and the motion and phase maps. Imports only :mod:`stickslip.common`.
"""
