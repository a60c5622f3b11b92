"""Planning: passes (ISOvScan, zigzag, adaptive), bridging, path metrics."""
