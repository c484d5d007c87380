"""The drum physics of model.md as pure functions on floats, numpy arrays and CasADi symbols.

Imports no optimiser, pandas or matplotlib. Modules: backend (the shim), kinematics, forces,
cutting_laws, resistance, traction, power, discrete.
"""
