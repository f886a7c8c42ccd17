"""hrisafe.systems."""
