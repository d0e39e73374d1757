"""Symbolic derivation of the finite-time adaptive command-filtered backstepping controller.

Cao et al., "Finite-Time Adaptive Control for Electro-Hydraulic Braking Gear
Transmission Mechanism with Unilateral Dead Zone Nonlinearity", Machines 2024,
12, 698.  Data flows one way: :mod:`.model` (the TOML file) -> :mod:`.plant`
(eqs. 1-8) -> :mod:`.backstepping` (eqs. 9-51) -> :mod:`.lyapunov` (eqs. 53-54)
-> :mod:`.spec` (the contract later stages read).
"""
