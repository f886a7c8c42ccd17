"""The gain design: the request, the NLP, its solution, its prediction and the design files."""
