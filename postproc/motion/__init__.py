"""Motion: smoothing (B-splines) and timing (TOPP-RA, ruckig)."""
