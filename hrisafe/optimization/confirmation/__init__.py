"""The design's confirmation runs in Drake, prediction beside result."""
