# tests/perception
