"""`make bench`: performance, measured as ratios in one run, never asserted."""
