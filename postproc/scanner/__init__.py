"""The scanner: the digitizing simulator."""
