"""Geometry: read, repair and select the part mesh; flatten it (LSCM)."""
