"""symgrasp.running: many tasks at once (layer 5): the evaluation's plan and batch, the
results file (resume, lock), crash-isolated worker processes, the Ray backend, progress,
clearing batches and the friction sweep."""
