"""Robot and human models: the Gen3 model file, its loader, and the body-region tables."""
