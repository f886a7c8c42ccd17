"""hrisafe: safe physical human-robot interaction for the Kinova Gen3 7-DoF arm.

Layers import downward only: models <- systems <- diagrams <- analysis <- optimization
<- reports <- cli.
"""

__version__ = "0.1.0"
