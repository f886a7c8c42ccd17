"""The gain design: the request, the NLP, its solution, fronts and the design files."""
