"""Offline tools: FMU export, co-simulation, checking of programs."""
