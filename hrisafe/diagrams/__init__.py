"""Drake diagrams: the Gen3 station with its controllers, the human, and the scenario wiring."""
