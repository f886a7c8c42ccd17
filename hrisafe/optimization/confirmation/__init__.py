"""The design in Drake: its confirmation (three runs, the re-design loop), fronts, neighbours."""
