"""The reduced model of the loop (CasADi), its closed forms and its stability bounds."""
