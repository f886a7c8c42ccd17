"""hrisafe.analysis."""
