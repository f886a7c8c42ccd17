"""hrisafe.reports."""
