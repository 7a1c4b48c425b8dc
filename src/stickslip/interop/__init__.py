"""Interoperability with other libraries: python-control (extra ``stickslip[control]``), in :mod:`.lti` (the
local linear and loop models) and :mod:`.averaged` (the nonlinear averaged model).

The Gymnasium environment lives in :mod:`stickslip.envs` (extra ``stickslip[rl]``). Neither library is
imported by ``import stickslip``; each module says how to install its extra when the library is missing.
"""
