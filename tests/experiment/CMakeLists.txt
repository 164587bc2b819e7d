# tests/experiment
