# tests/learning
