# learning: dataset, encoders, CQL, evaluation (libtorch). Not built yet: the engine
# (terrain, propagation, coverage, relay) comes first. See learning/README.md.
