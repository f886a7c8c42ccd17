"""hrisafe.optimization."""
