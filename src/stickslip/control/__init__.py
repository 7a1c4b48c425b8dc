"""The closed loop of the paper's Fig. 11 as code: the network, the PIDs, identifiers and estimators, measurement,
allocation, guidance, the compiled loop kernel and its Python face, metrics, tuning and the control designs.
Imports only :mod:`stickslip.robot` and :mod:`stickslip.common`.
"""
