"""The design's verification runs in Drake, prediction beside result."""
