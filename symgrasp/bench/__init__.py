"""symgrasp.bench: the benchmark sections of `symgrasp bench` (layer 6): medians and
ratios measured side by side in one run, printed, never asserted."""
